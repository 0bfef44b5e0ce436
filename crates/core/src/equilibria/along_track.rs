//! S1, along the orbit: both points on one circle, the spring unstressed.

use nalgebra::Vector3;

use super::{Equilibrium, EquilibriumKind, finite_equilibrium, invalid, no_equilibrium};
use crate::error::Result;
use crate::params::Params;
use crate::physics::{Gravity, Satellite};

/// S1, the along-track stationary motion (paper eqs. 5, 21) on the circular orbit of radius
/// `r` (m) in the plane `z = 0`: `w^2 = GM/r^3`, the spring unstressed (`|r1 - r2| = l`),
/// `A2 = (r, 0, 0)` and `A1 = (r - l^2/(2r), l sqrt(1 - l^2/(4 r^2)), 0)` ahead of it.
///
/// # Examples
/// ```
/// use springsat::{Params, along_track};
///
/// let p = Params::default();
/// let s1 = along_track(&p, 7.0e6)?;
/// // Kepler's rate for the circle, and the spring at its natural length.
/// let kepler = (p.gm / 7.0e6_f64.powi(3)).sqrt();
/// assert!((s1.omega() - kepler).abs() <= 1e-14 * kepler);
/// assert!((s1.separation() - p.l).abs() <= 1e-14 * p.l);
/// // A chord as long as the circle's diameter does not fit on it.
/// assert!(along_track(&Params { l: 1.4e7, ..p }, 7.0e6).is_err());
/// # Ok::<(), springsat::Error>(())
/// ```
///
/// # Errors
/// - [`Error::InvalidParameter`](crate::Error::InvalidParameter) for invalid `params` or a
///   non-finite or non-positive `r`.
/// - [`Error::NoEquilibrium`](crate::Error::NoEquilibrium) when `l = 0` (the points would
///   coincide), `l >= 2r` (the chord does not fit on the circle), or `r` is not above the planet's
///   surface.
pub fn along_track(params: &Params, r: f64) -> Result<Equilibrium> {
    finite_equilibrium(
        EquilibriumKind::AlongTrack,
        (|| -> Result<Equilibrium> {
            params.validate()?;
            let kind = EquilibriumKind::AlongTrack;
            if !r.is_finite() || r <= 0.0 {
                return Err(invalid(
                    "r",
                    r,
                    "the orbit radius must be a positive finite number",
                ));
            }
            if r <= params.planet_radius {
                return Err(no_equilibrium(
                    kind,
                    format!(
                        "the orbit radius r = {r:?} m is not above the planet's surface (radius {:?} m)",
                        params.planet_radius
                    ),
                ));
            }
            let l = params.l;
            if l <= 0.0 {
                return Err(no_equilibrium(
                    kind,
                    "the natural length l = 0 puts both points at one place (a singularity)".into(),
                ));
            }
            if l >= 2.0 * r {
                return Err(no_equilibrium(
                    kind,
                    format!(
                        "the natural length l = {l:?} m does not fit as a chord of the orbit of radius r = {r:?} m (needs l < 2r)"
                    ),
                ));
            }
            let omega = Satellite::new(params).gravity.circular_rate2(r).sqrt();
            let q = l / (2.0 * r);
            let d = Vector3::new(-l * q, l * (1.0 - q * q).sqrt(), 0.0);
            let r2 = Vector3::new(r, 0.0, 0.0);
            let com = r2 + (params.m1 / params.total_mass()) * d;
            let mut eq = Equilibrium::assemble(params, kind, omega, com, d, 0.0);
            // Both points lie on the circle: set A2 exactly and keep |A1| = r to rounding.
            eq.positions[1] = r2;
            eq.r2 = r;
            eq.r1 = r;
            eq.separation = l;
            Ok(eq)
        })(),
    )
}

/// S1 for the orbital rate `omega` (rad/s) instead of the radius: [`along_track`] at
/// `r = (GM/w^2)^(1/3)`.
///
/// # Errors
/// As [`along_track`], and [`Error::InvalidParameter`](crate::Error::InvalidParameter) for a
/// non-finite or non-positive `omega`.
pub fn along_track_with_omega(params: &Params, omega: f64) -> Result<Equilibrium> {
    finite_equilibrium(
        EquilibriumKind::AlongTrack,
        (|| -> Result<Equilibrium> {
            params.validate()?;
            if !omega.is_finite() || omega <= 0.0 {
                return Err(invalid("omega", omega, "must be a positive finite number"));
            }
            let radius = Satellite::new(params)
                .gravity
                .circular_radius(omega * omega);
            let mut eq = along_track(params, radius)?;
            eq.omega = omega;
            Ok(eq)
        })(),
    )
}
