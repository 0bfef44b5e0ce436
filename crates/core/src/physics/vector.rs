//! Three-vectors over any [`Real`], with nalgebra's order of operations (so that on `f64`
//! they give the bits of `nalgebra::Vector3`'s): `dot` is `(a0 b0 + a1 b1) + a2 b2`, `norm`
//! is the square root of `dot(self, self)`, and scaling multiplies each component.

use std::ops::{Add, Mul, Neg, Sub};

use nalgebra::Vector3;

use super::scalar::Real;

/// A vector of three [`Real`] components (m, m/s, m/s^2, ... as the context says).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3<S>(pub [S; 3]);

impl<S: Real> Vec3<S> {
    /// The vector `(x, y, z)`.
    #[inline(always)]
    pub fn new(x: S, y: S, z: S) -> Self {
        Self([x, y, z])
    }

    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Self([S::constant(0.0); 3])
    }

    /// The three components starting at `offset` of `y`.
    #[inline(always)]
    pub fn at(y: &[S], offset: usize) -> Self {
        Self([y[offset], y[offset + 1], y[offset + 2]])
    }

    /// Writes the components into `y` from `offset`.
    #[inline(always)]
    pub fn put(&self, y: &mut [S], offset: usize) {
        y[offset..offset + 3].copy_from_slice(&self.0);
    }

    /// The `x` component.
    #[inline(always)]
    pub fn x(&self) -> S {
        self.0[0]
    }

    /// The `y` component.
    #[inline(always)]
    pub fn y(&self) -> S {
        self.0[1]
    }

    /// The `z` component.
    #[inline(always)]
    pub fn z(&self) -> S {
        self.0[2]
    }

    /// `(a0 b0 + a1 b1) + a2 b2`.
    #[inline(always)]
    pub fn dot(&self, other: &Self) -> S {
        self.0[0] * other.0[0] + self.0[1] * other.0[1] + self.0[2] * other.0[2]
    }

    /// `dot(self, self)`.
    #[inline(always)]
    pub fn norm_squared(&self) -> S {
        self.dot(self)
    }

    /// The Euclidean norm.
    #[inline(always)]
    pub fn norm(&self) -> S {
        self.norm_squared().sqrt()
    }

    /// Each component times `factor`.
    #[inline(always)]
    pub fn scale(&self, factor: S) -> Self {
        Self(self.0.map(|c| c * factor))
    }

    /// The cross product `self x other`.
    #[inline(always)]
    pub fn cross(&self, other: &Self) -> Self {
        let (a, b) = (&self.0, &other.0);
        Self([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }

    /// Each component mapped by `f`.
    #[inline(always)]
    pub fn map<T>(&self, f: impl Fn(S) -> T) -> Vec3<T> {
        Vec3(self.0.map(f))
    }
}

impl Vec3<f64> {
    /// As nalgebra's vector.
    #[inline(always)]
    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::from(self.0)
    }

    /// From nalgebra's vector.
    #[inline(always)]
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Self([v.x, v.y, v.z])
    }
}

impl<S: Real> Add for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl<S: Real> Sub for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}

impl<S: Real> Neg for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(self.0.map(|c| -c))
    }
}

impl<S: Real> Mul<S> for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, factor: S) -> Self {
        self.scale(factor)
    }
}
