//! The scalar the physics is written over, and its three kinds: `f64`; [`Lanes`], one
//! `f64` per SIMD lane (several runs at once); and [`Dual`], a number with its derivatives
//! along `M` directions (forward-mode differentiation, for Jacobians and variational
//! equations).
//!
//! Every operation of [`Real`] is the same IEEE operation on each lane and on each dual
//! number's value, so a force written once over `S: Real` computes, for each lane and for a
//! dual's value, exactly the bits it computes for `f64`: no fused multiply-add, no
//! reassociation. That is what keeps a run in lanes bit-identical to the run alone.

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real scalar of the physics layer: `f64`, [`Lanes`] or [`Dual`].
///
/// Mixed operations take the `f64` on the right (`x * 2.0`, `q + 3.0`): IEEE addition and
/// multiplication commute, so `x * 2.0` is the bits of `2.0 * x`.
pub trait Real:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The constant `x` (on every lane; with zero derivatives).
    fn constant(x: f64) -> Self;

    /// The square root (of each lane; the derivative `x' / (2 sqrt(x))`).
    fn sqrt(self) -> Self;

    /// The cube root (of each lane; the derivative `x' / (3 cbrt(x)^2)`).
    fn cbrt(self) -> Self;

    /// `1 / self`, the bits of `Self::constant(1.0) / self`.
    #[inline(always)]
    fn recip(self) -> Self {
        Self::constant(1.0) / self
    }
}

impl Real for f64 {
    #[inline(always)]
    fn constant(x: f64) -> Self {
        x
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }

    #[inline(always)]
    fn cbrt(self) -> Self {
        f64::cbrt(self)
    }
}

/// `L` doubles, one per SIMD lane: every operation acts on each lane alone, as the same
/// `f64` operation, so LLVM compiles it to one vector instruction per operation where the
/// instruction set has them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const L: usize>(pub [f64; L]);

impl<const L: usize> Lanes<L> {
    /// Lane `lane`'s value.
    #[inline(always)]
    pub fn lane(&self, lane: usize) -> f64 {
        self.0[lane]
    }
}

macro_rules! lanes_binary {
    ($trait:ident, $method:ident, $op:tt) => {
        // The operator is the macro's argument: its compound form is another token.
        #[allow(clippy::assign_op_pattern)]
        impl<const L: usize> $trait for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let mut out = self.0;
                for (o, b) in out.iter_mut().zip(other.0) {
                    *o = *o $op b;
                }
                Lanes(out)
            }
        }
        #[allow(clippy::assign_op_pattern)]
        impl<const L: usize> $trait<f64> for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: f64) -> Self {
                let mut out = self.0;
                for o in out.iter_mut() {
                    *o = *o $op other;
                }
                Lanes(out)
            }
        }
    };
}

lanes_binary!(Add, add, +);
lanes_binary!(Sub, sub, -);
lanes_binary!(Mul, mul, *);
lanes_binary!(Div, div, /);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Lanes(self.0.map(|x| -x))
    }
}

impl<const L: usize> Real for Lanes<L> {
    #[inline(always)]
    fn constant(x: f64) -> Self {
        Lanes([x; L])
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f64::sqrt))
    }

    #[inline(always)]
    fn cbrt(self) -> Self {
        Lanes(self.0.map(f64::cbrt))
    }
}

/// A dual number: a value `re` and its derivatives `eps` along `M` directions, over any
/// [`Real`] `S` (`f64`, or [`Lanes`] for derivatives of several runs at once).
///
/// The value is computed by exactly the operations the same expression performs on `S`,
/// so a function evaluated on duals returns the bits of its value on `S` together with its
/// derivatives, exact to rounding (forward-mode automatic differentiation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<S, const M: usize> {
    /// The value.
    pub re: S,
    /// The derivatives along the `M` seed directions.
    pub eps: [S; M],
}

impl<S: Real, const M: usize> Dual<S, M> {
    /// The number `re` with derivatives `eps`.
    #[inline(always)]
    pub fn new(re: S, eps: [S; M]) -> Self {
        Self { re, eps }
    }

    /// The variable `re` seeded along direction `direction` (derivative 1 there, 0 elsewhere).
    #[inline(always)]
    pub fn variable(re: S, direction: usize) -> Self {
        let mut eps = [S::constant(0.0); M];
        eps[direction] = S::constant(1.0);
        Self { re, eps }
    }

    /// The constant `re` (zero derivatives).
    #[inline(always)]
    pub fn from_value(re: S) -> Self {
        Self {
            re,
            eps: [S::constant(0.0); M],
        }
    }
}

impl<S: Real, const M: usize> Add for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e = *e + b;
        }
        Self {
            re: self.re + o.re,
            eps,
        }
    }
}

impl<S: Real, const M: usize> Sub for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e = *e - b;
        }
        Self {
            re: self.re - o.re,
            eps,
        }
    }
}

impl<S: Real, const M: usize> Mul for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e = *e * o.re + self.re * b;
        }
        Self {
            re: self.re * o.re,
            eps,
        }
    }
}

impl<S: Real, const M: usize> Div for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let re = self.re / o.re;
        let mut eps = self.eps;
        // (a/b)' = (a' - (a/b) b') / b
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e = (*e - re * b) / o.re;
        }
        Self { re, eps }
    }
}

impl<S: Real, const M: usize> Neg for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            re: -self.re,
            eps: self.eps.map(|e| -e),
        }
    }
}

impl<S: Real, const M: usize> Add<f64> for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Self {
            re: self.re + o,
            eps: self.eps,
        }
    }
}

impl<S: Real, const M: usize> Sub<f64> for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Self {
            re: self.re - o,
            eps: self.eps,
        }
    }
}

impl<S: Real, const M: usize> Mul<f64> for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        Self {
            re: self.re * o,
            eps: self.eps.map(|e| e * o),
        }
    }
}

impl<S: Real, const M: usize> Div<f64> for Dual<S, M> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        Self {
            re: self.re / o,
            eps: self.eps.map(|e| e / o),
        }
    }
}

impl<S: Real, const M: usize> Real for Dual<S, M> {
    #[inline(always)]
    fn constant(x: f64) -> Self {
        Self::from_value(S::constant(x))
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        let re = self.re.sqrt();
        let half = (re * 2.0).recip();
        Self {
            re,
            eps: self.eps.map(|e| e * half),
        }
    }

    #[inline(always)]
    fn cbrt(self) -> Self {
        let re = self.re.cbrt();
        let third = (re * re * 3.0).recip();
        Self {
            re,
            eps: self.eps.map(|e| e * third),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A function written once over `Real`.
    fn f<S: Real>(x: S, y: S) -> S {
        let r = (x * x + y * y).sqrt();
        (x * 3.0 - y) / r + (S::constant(1.0) - x * y).recip()
    }

    #[test]
    fn lanes_compute_each_lane_as_f64_does() {
        let xs = [0.3, -1.7, 2.5e6, 1e-300];
        let ys = [1.1, 0.2, -3.0, 7.0];
        let lanes = f(Lanes(xs), Lanes(ys));
        for l in 0..4 {
            assert_eq!(
                lanes.lane(l).to_bits(),
                f(xs[l], ys[l]).to_bits(),
                "lane {l}"
            );
        }
    }

    #[test]
    fn duals_give_the_value_bits_and_the_derivatives() {
        let (x, y) = (0.7, -0.4);
        let d = f(Dual::<f64, 2>::variable(x, 0), Dual::variable(y, 1));
        assert_eq!(d.re.to_bits(), f(x, y).to_bits());
        // Against the derivatives written out: r = sqrt(x^2 + y^2), g = (3x - y)/r,
        // h = 1/(1 - xy).
        let r = (x * x + y * y).sqrt();
        let g = (3.0 * x - y) / r;
        let h2 = 1.0 / ((1.0 - x * y) * (1.0 - x * y));
        let dx = 3.0 / r - g * x / (r * r) + y * h2;
        let dy = -1.0 / r - g * y / (r * r) + x * h2;
        assert!(
            (d.eps[0] - dx).abs() < 4.0 * f64::EPSILON * dx.abs(),
            "{d:?} {dx}"
        );
        assert!(
            (d.eps[1] - dy).abs() < 4.0 * f64::EPSILON * dy.abs(),
            "{d:?} {dy}"
        );
        // Duals over lanes: each lane's value and derivatives are those of f64 duals.
        let dl = f(
            Dual::<Lanes<2>, 2>::variable(Lanes([x, 2.0]), 0),
            Dual::variable(Lanes([y, 0.5]), 1),
        );
        assert_eq!(dl.re.lane(0).to_bits(), d.re.to_bits());
        assert_eq!(dl.eps[1].lane(0).to_bits(), d.eps[1].to_bits());
    }
}
