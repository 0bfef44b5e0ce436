//! S3, along the radius: both points on one radius, the spring stretched; the family's
//! threshold stiffness (its fold) and its member with the least extension.

use nalgebra::Vector3;

use super::{Equilibrium, EquilibriumKind, finite_equilibrium, invalid, no_equilibrium};
use crate::error::{Error, Result};
use crate::params::Params;
use crate::physics::{Central, Gravity, Satellite};
use crate::roots::{Bracket, Search, bracketed_root};

/// The radial balance of eq. (12) with `w^2` eliminated, for fixed `r1` (m):
/// `g = k e (1/(m1 r1) + 1/(m2 r2)) - GM (1/r2^3 - 1/r1^3)` (1/s^2 per m), a function of the
/// extension `e = r1 - r2 - l` (separation `s = l + e`). `1/r2^3 - 1/r1^3` is evaluated as
/// `s (r1^2 + r1 r2 + r2^2)/(r1^3 r2^3)`, which has no cancellation.
pub(super) struct RadialBalance {
    gravity: Central<f64>,
    m1: f64,
    m2: f64,
    l: f64,
    r1: f64,
}

impl RadialBalance {
    pub(super) fn new(p: &Params, r1: f64) -> Self {
        Self {
            gravity: Satellite::new(p).gravity,
            m1: p.m1,
            m2: p.m2,
            l: p.l,
            r1,
        }
    }

    /// `A = 1/(m1 r1) + 1/(m2 r2)`, 1/(kg m).
    pub(super) fn a(&self, r2: f64) -> f64 {
        1.0 / (self.m1 * self.r1) + 1.0 / (self.m2 * r2)
    }

    /// `B = GM (1/r2^3 - 1/r1^3)` from the separation `s`, 1/s^2: the gravity's
    /// [`Gravity::equatorial_rate2_difference`].
    pub(super) fn b(&self, s: f64) -> f64 {
        self.gravity.equatorial_rate2_difference(self.r1, s)
    }

    /// The stiffness (kg/s^2) for which the extension `e` (m) balances: `K(e) = B/(e A)`.
    pub(super) fn stiffness(&self, e: f64) -> f64 {
        let s = self.l + e;
        self.b(s) / (e * self.a(self.r1 - s))
    }

    /// `d ln K / d r2` at the extension `e` (1/m): zero at the fold of the family.
    pub(super) fn log_slope(&self, e: f64) -> f64 {
        let s = self.l + e;
        let r2 = self.r1 - s;
        1.0 / e
            + 1.0 / (self.m2 * r2 * r2 * self.a(r2))
            + self.gravity.circular_rate2_slope_over(r2, self.b(s))
    }

    /// `g(e) = k e A - B` (1/s^2): negative for small extensions, zero at an equilibrium.
    pub(super) fn balance(&self, k: f64, e: f64) -> f64 {
        let s = self.l + e;
        k * e * self.a(self.r1 - s) - self.b(s)
    }

    /// `w^2` from eq. (13), 1/s^2: the gravity's [`Gravity::radial_pair_rate2`].
    pub(super) fn omega2(&self, r2: f64) -> f64 {
        self.gravity
            .radial_pair_rate2(self.m1, self.r1, self.m2, r2)
    }
}

/// A root of `f` in `[lo, hi]` where `f(lo)` and `f(hi)` have opposite signs, to the last
/// bit: [`crate::roots::bracketed_root`] with bisection steps, down to adjacent doubles (or an
/// exact zero), the end the secant favours ([`crate::roots::Narrowed::favoured`]).
pub(super) fn last_bit_root(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let bracket = Bracket {
        a: lo,
        fa: f(lo),
        b: hi,
        fb: f(hi),
    };
    bracketed_root(f, bracket, &LAST_BIT).favoured()
}

/// The search of [`last_bit_root`]: to the last bit, safeguarded by bisection, at most 2000
/// steps (a bracket of positive numbers takes about 130 at most; one from zero about two per
/// binade down to its root).
const LAST_BIT: Search = Search {
    relative_width: 0.0,
    absolute_width: 0.0,
    bisect: true,
    max_iterations: 2000,
};

/// The least stiffness for which a radial equilibrium exists at this `r1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialThreshold {
    /// The threshold stiffness `k*`, kg/s^2.
    pub k: f64,
    /// Separation `r1 - r2` there, m.
    pub separation: f64,
    /// Extension `r1 - r2 - l` there, m.
    pub extension: f64,
    /// Distance of `A2` from the planet's centre there, m.
    pub r2: f64,
    /// `true` when the threshold is the fold of the family (two physical roots meet; for
    /// `k > k*` there are two physical equilibria); `false` when the fold lies below the
    /// planet's surface and the threshold is the stiffness that puts `A2` on the surface (a
    /// limit: for `k > k*` there is one physical equilibrium, and none at `k*` itself).
    pub fold: bool,
}

/// Checks `params` and `r1` for the radial family.
fn check_radial_input(params: &Params, r1: f64) -> Result<()> {
    params.validate()?;
    if !r1.is_finite() || r1 <= 0.0 {
        return Err(invalid("r1", r1, "must be a positive finite number"));
    }
    if params.l == 0.0 {
        return Err(no_equilibrium(
            EquilibriumKind::Radial,
            "l = 0 is not treated: the radial family needs a positive natural length".into(),
        ));
    }
    if r1 - params.l <= params.planet_radius {
        return Err(no_equilibrium(
            EquilibriumKind::Radial,
            format!(
                "r1 - l = {:?} m is not above the planet's surface (radius {:?} m), so A2 cannot be",
                r1 - params.l,
                params.planet_radius
            ),
        ));
    }
    Ok(())
}

/// The fold of `K(e)`: the extension where `d ln K/d r2 = 0`, searched over
/// `r2 in (0, r1 - l)`; `None` if `K` has no interior minimum there.
pub(super) fn radial_fold(bal: &RadialBalance) -> Option<f64> {
    // d ln K / d r2 is +inf as e -> 0 (r2 -> r1 - l) and about -2/r2 < 0 as r2 -> 0. Scan
    // the extension on a geometric grid from the small-extension end and take the first
    // sign change: K decreases from +inf until there.
    let e_max = bal.r1 - bal.l;
    let mut e_prev = e_max * 1e-15;
    let mut s_prev = bal.log_slope(e_prev);
    let n = 400;
    for i in 1..n {
        let e = e_max * 1e-15_f64.powf(1.0 - i as f64 / n as f64);
        let e = e.min(e_max * (1.0 - 1e-12));
        let s = bal.log_slope(e);
        // K decreases with e while d ln K/d r2 > 0 (r2 falls as e grows).
        if s_prev > 0.0 && s <= 0.0 {
            return Some(last_bit_root(e_prev, e, |x| bal.log_slope(x)));
        }
        e_prev = e;
        s_prev = s;
    }
    None
}

/// The least stiffness `k*` (kg/s^2) for which a physical radial equilibrium (S3) exists with
/// `A1` at `r1` (m); `params.k` is ignored. `k*` is the minimum over the extension `e` of
/// `K(e) = GM (1/r2^3 - 1/r1^3) / (e (1/(m1 r1) + 1/(m2 r2)))`, the stiffness that balances
/// eq. (12) at `e`: at the fold `dK/de = 0`, found to the last bit by root-finding on
/// `d ln K/d r2`. If the fold lies below the planet's surface, the threshold is `K` with `A2`
/// on the surface ([`RadialThreshold::fold`] says which).
///
/// # Examples
/// ```
/// use springsat::{Params, radial, radial_threshold};
///
/// let p = Params::default();
/// let t = radial_threshold(&p, 7_000_002.0)?; // p.k is ignored
/// assert!(radial(&Params { k: 1.001 * t.k, ..p }, 7_000_002.0).is_ok());
/// assert!(radial(&Params { k: 0.999 * t.k, ..p }, 7_000_002.0).is_err());
/// # Ok::<(), springsat::Error>(())
/// ```
///
/// # Errors
/// - [`Error::InvalidParameter`](crate::Error::InvalidParameter) for invalid `params` or `r1`.
/// - [`Error::NoEquilibrium`](crate::Error::NoEquilibrium) when `r1 - l` is not above the surface
///   or `l = 0` (not treated: the family then has no fold).
pub fn radial_threshold(params: &Params, r1: f64) -> Result<RadialThreshold> {
    finite_threshold(
        "radial",
        (|| -> Result<RadialThreshold> {
            check_radial_input(params, r1)?;
            let bal = RadialBalance::new(params, r1);
            let surface_e = r1 - params.planet_radius - params.l;
            let threshold_at = |e: f64, fold: bool| {
                let s = params.l + e;
                RadialThreshold {
                    k: bal.stiffness(e),
                    separation: s,
                    extension: e,
                    r2: r1 - s,
                    fold,
                }
            };
            match radial_fold(&bal) {
                Some(e) if e < surface_e => Ok(threshold_at(e, true)),
                _ if params.planet_radius > 0.0 => Ok(threshold_at(surface_e, false)),
                _ => Err(no_equilibrium(
                    EquilibriumKind::Radial,
                    "the stiffness K(e) has no minimum above the centre".into(),
                )),
            }
        })(),
    )
}

/// S3, the radial stationary motion (paper eqs. 11-14, 23) with `A1` at `(r1, 0, 0)` (m):
/// the physical root on the branch that continues to `r2 -> r1 - l` as `k -> inf` (the root
/// with the least extension), `w` from eq. (13).
///
/// The extension `e = r1 - r2 - l` is the unknown: the balance
/// `k e (1/(m1 r1) + 1/(m2 r2)) = GM s (r1^2 + r1 r2 + r2^2)/(r1^3 r2^3)` (eq. 12 with `w^2`
/// eliminated, `s = l + e`) is solved for `e` between 0 and the fold by a bracketed
/// root-finder to the last bit, so `e` has full relative precision for any `k` (up to 1e9
/// and beyond); `r2 = r1 - s`.
///
/// # Examples
/// ```
/// use springsat::{Error, Params, radial};
///
/// let p = Params::default(); // the paper's example, k = 0.001 kg/s^2
/// let s3 = radial(&p, 7_000_002.0)?;
/// assert_eq!((s3.separation() * 1e3).round(), 2035.0); // the paper's r1 - r2 = 2.035 m
/// // Eq. (12) for A1: w^2 r1 = GM / r1^2 + k (r1 - r2 - l) / m1.
/// let r1 = s3.r1();
/// let residual = s3.omega().powi(2) * r1 - p.gm / (r1 * r1) - p.k * s3.extension() / p.m1;
/// assert!(residual.abs() < 1e-13 * p.gm / (r1 * r1));
/// // Too soft a spring: no radial motion.
/// let soft = radial(&Params { k: 1e-6, ..p }, 7_000_002.0);
/// assert!(matches!(soft, Err(Error::NoEquilibrium { .. })));
/// # Ok::<(), Error>(())
/// ```
///
/// # Errors
/// - [`Error::InvalidParameter`](crate::Error::InvalidParameter) for invalid `params` or `r1`.
/// - [`Error::NoEquilibrium`](crate::Error::NoEquilibrium) when `k` is below the family's threshold
///   (the message gives it, see [`radial_threshold`]) or `r1 - l` is not above the planet's
///   surface.
pub fn radial(params: &Params, r1: f64) -> Result<Equilibrium> {
    finite_equilibrium(
        EquilibriumKind::Radial,
        (|| -> Result<Equilibrium> {
            check_radial_input(params, r1)?;
            let p = params;
            let kind = EquilibriumKind::Radial;
            let threshold = radial_threshold(p, r1)?;
            if p.k <= threshold.k {
                let what = if threshold.fold {
                    "the fold of the family"
                } else {
                    "the stiffness that puts A2 on the planet's surface"
                };
                return Err(no_equilibrium(
                    kind,
                    format!(
                        "k = {:e} kg/s^2 is not above the threshold k* = {:e} kg/s^2 for r1 = {r1:?} m \
                     ({what}; separation {:?} m there)",
                        p.k, threshold.k, threshold.separation
                    ),
                ));
            }
            let bal = RadialBalance::new(p, r1);
            // balance(e) = e A (k - K(e)) < 0 for small e, > 0 at the threshold's extension.
            let e = last_bit_root(0.0, threshold.extension, |e| {
                if e == 0.0 {
                    -bal.b(p.l)
                } else {
                    bal.balance(p.k, e)
                }
            });
            if e <= 0.0 {
                return Err(no_equilibrium(
                    kind,
                    format!("the extension underflowed to zero for k = {:?}", p.k),
                ));
            }
            let s = p.l + e;
            let r2 = r1 - s;
            let omega = bal.omega2(r2).sqrt();
            let com = Vector3::new(r1 - (p.m2 / p.total_mass()) * s, 0.0, 0.0);
            let mut eq = Equilibrium::assemble(p, kind, omega, com, Vector3::new(s, 0.0, 0.0), e);
            eq.positions = [Vector3::new(r1, 0.0, 0.0), Vector3::new(r2, 0.0, 0.0)];
            eq.r1 = r1;
            eq.r2 = r2;
            Ok(eq)
        })(),
    )
}

/// Refuses a threshold with a non-finite or degenerate number in it (see
/// [`finite_equilibrium`]): the stiffness and the separation must be finite and positive.
fn finite_threshold(
    family: &'static str,
    result: Result<RadialThreshold>,
) -> Result<RadialThreshold> {
    let t = result?;
    let finite = [t.k, t.separation, t.extension, t.r2]
        .iter()
        .all(|v| v.is_finite());
    let reason = if !finite {
        format!(
            "no finite threshold: the computation overflowed the range of doubles (k = {:?})",
            t.k
        )
    } else if !(t.k > 0.0 && t.separation > 0.0) {
        format!(
            "the threshold is degenerate: stiffness {:?} kg/s^2, separation {:?} m (a quantity \
             underflowed)",
            t.k, t.separation
        )
    } else {
        return Ok(t);
    };
    Err(Error::NoEquilibrium { family, reason })
}
