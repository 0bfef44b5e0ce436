//! S2, across the orbit plane: the points on either side of it, the spring compressed; the
//! closed form for equal masses, Newton's method (continued in the mass ratio) for others.

use nalgebra::{Matrix4, Vector3, Vector4};

use super::{Equilibrium, EquilibriumKind, finite_equilibrium, invalid, no_equilibrium};
use crate::error::{Error, Result};
use crate::model::rotating::RotatingRelative;
use crate::params::Params;
use crate::physics::{Gravity, Satellite, Vec3};

/// The closed form (22) for equal masses `m`: `z1 = k l/(m w^2 + 2k)` and the extension
/// `2 z1 - l = -l m w^2/(m w^2 + 2k)` computed without cancellation. Returns `(z1, extension)`.
fn equal_mass_normal(k: f64, l: f64, m: f64, omega: f64) -> (f64, f64) {
    let mw2 = m * omega * omega;
    let denominator = mw2 + 2.0 * k;
    (k * l / denominator, -l * mw2 / denominator)
}

/// Unknowns of S2 for any masses: the centre of mass `(X, 0, Z)` and the separation
/// `(l + e)(sin t, 0, cos t)`; `x = [X, Z, e, t]`. Returns the four scaled residuals of eq.
/// (20): centre of mass (x, z) divided by `GM/X^2`, separation (x, z) divided by `w^2 l`.
fn normal_residual(p: &Params, omega: f64, x: &Vector4<f64>) -> Vector4<f64> {
    let (com, d, rho, e) = normal_geometry(p, x);
    let satellite = Satellite::new(p);
    let (com_v, d_v, rest) = (Vec3::from_vector(&com), Vec3::from_vector(&d), Vec3::zero());
    let at = RotatingRelative::at(
        &satellite, omega, &com_v, &rest, &d_v, &rest, &d_v, &rest, e,
    );
    let w2 = omega * omega;
    let (com_accel, sep_accel) = (at.com, at.separation + at.link);
    let com_scale = satellite.gravity.acceleration(&com_v).norm();
    let sep_scale = w2 * p.l.max(rho);
    Vector4::new(
        com_accel.x() / com_scale,
        com_accel.z() / com_scale,
        sep_accel.x() / sep_scale,
        sep_accel.z() / sep_scale,
    )
}

/// Centre of mass, separation vector, separation and extension for the unknowns `x`.
fn normal_geometry(p: &Params, x: &Vector4<f64>) -> (Vector3<f64>, Vector3<f64>, f64, f64) {
    let e = x[2];
    let rho = p.l + e;
    let (sin, cos) = x[3].sin_cos();
    (
        Vector3::new(x[0], 0.0, x[1]),
        Vector3::new(rho * sin, 0.0, rho * cos),
        rho,
        e,
    )
}

/// Newton's method on [`normal_residual`] from `x0`, with a forward-difference Jacobian.
/// Converged when the scaled residual is below `64 eps` and the last step changed every
/// unknown by less than `1e-12` of its scale. Returns the solution and the iterations used.
fn normal_newton(
    p: &Params,
    omega: f64,
    x0: Vector4<f64>,
    max_iterations: usize,
) -> Result<(Vector4<f64>, usize)> {
    let mut x = x0;
    let mut f = normal_residual(p, omega, &x);
    let scales = |x: &Vector4<f64>| {
        Vector4::new(
            x[0].abs().max(p.l),
            x[0].abs().max(p.l) * 1e-6,
            x[2].abs().max(1e-300),
            1.0,
        )
    };
    let mut last_step = f64::INFINITY;
    for iteration in 1..=max_iterations {
        let s = scales(&x);
        let mut jac = Matrix4::zeros();
        for j in 0..4 {
            let h = 1e-7 * s[j].max(x[j].abs());
            let mut xh = x;
            xh[j] += h;
            let fh = normal_residual(p, omega, &xh);
            jac.set_column(j, &((fh - f) / (xh[j] - x[j])));
        }
        let Some(step) = jac.lu().solve(&(-f)) else {
            return Err(Error::NotConverged {
                what: "orbit-normal Newton iteration",
                iterations: iteration,
                reason: "singular Jacobian".into(),
            });
        };
        x += step;
        if !x.iter().all(|v| v.is_finite()) || p.l + x[2] <= 0.0 {
            return Err(Error::NotConverged {
                what: "orbit-normal Newton iteration",
                iterations: iteration,
                reason: format!(
                    "left the domain at X = {:?} m, Z = {:?} m, extension {:?} m, angle {:?} rad",
                    x[0], x[1], x[2], x[3]
                ),
            });
        }
        f = normal_residual(p, omega, &x);
        let s = scales(&x);
        last_step = (0..4).map(|j| step[j].abs() / s[j]).fold(0.0, f64::max);
        if f.amax() < 64.0 * f64::EPSILON && last_step < 1e-12 {
            return Ok((x, iteration));
        }
    }
    Err(Error::NotConverged {
        what: "orbit-normal Newton iteration",
        iterations: max_iterations,
        reason: format!(
            "scaled residual {:e}, last relative step {last_step:e}",
            f.amax()
        ),
    })
}

/// S2, the orbit-normal stationary motion (paper eqs. 6-10, 22) with orbital rate `omega`
/// (rad/s).
///
/// Equal masses: the closed form (22), the points at `(rho, 0, +-z1)`. Unequal masses: the
/// four equations (10), solved for the centre of mass `(X, 0, Z)` and the separation
/// `(l + e)(sin t, 0, cos t)` (so that the extension `e` keeps its digits) by Newton's method
/// started from the equal-mass solution with the same reduced mass, continued in the mass
/// ratio when a direct start does not converge.
///
/// # Examples
/// ```
/// use springsat::{Params, orbit_normal};
///
/// let p = Params::default(); // m1 = m2: the closed form of eq. (22)
/// let w = 1.078e-3; // rad/s
/// let s2 = orbit_normal(&p, w)?;
/// let z1 = p.k * p.l / (p.m1 * w * w + 2.0 * p.k); // m, each point's height over the plane
/// assert!((s2.separation() - 2.0 * z1).abs() < 1e-12 * p.l);
/// assert!(s2.extension() < 0.0); // the spring compressed
/// # Ok::<(), springsat::Error>(())
/// ```
///
/// # Errors
/// - [`Error::InvalidParameter`](crate::Error::InvalidParameter) for invalid `params` or a bad
///   `omega`.
/// - [`Error::NoEquilibrium`](crate::Error::NoEquilibrium) when `k = 0` or `l = 0` (the points
///   would coincide), when `rho^2 = (GM/w^2)^(2/3) - z1^2 <= 0`, or when a point is not above the
///   planet's surface.
/// - [`Error::NotConverged`](crate::Error::NotConverged) when Newton's method fails (unequal
///   masses).
pub fn orbit_normal(params: &Params, omega: f64) -> Result<Equilibrium> {
    finite_equilibrium(
        EquilibriumKind::OrbitNormal,
        (|| -> Result<Equilibrium> {
            params.validate()?;
            let kind = EquilibriumKind::OrbitNormal;
            if !omega.is_finite() || omega <= 0.0 {
                return Err(invalid("omega", omega, "must be a positive finite number"));
            }
            let p = params;
            if p.k == 0.0 || p.l == 0.0 {
                return Err(no_equilibrium(
                    kind,
                    format!(
                        "with k = {:?} and l = {:?} the spring cannot hold the points apart (they coincide)",
                        p.k, p.l
                    ),
                ));
            }
            // Equal-mass solution with the same reduced mass (exact when m1 = m2).
            let m = 2.0 * p.reduced_mass();
            let (z1, extension) = equal_mass_normal(p.k, p.l, m, omega);
            let radius = Satellite::new(p).gravity.circular_radius(omega * omega);
            let rho2 = radius * radius - z1 * z1;
            if rho2 <= 0.0 {
                return Err(no_equilibrium(
                    kind,
                    format!("rho^2 = (GM/w^2)^(2/3) - z1^2 = {rho2:e} m^2 is not positive"),
                ));
            }
            let x0 = Vector4::new(rho2.sqrt(), 0.0, extension, 0.0);
            let x = if p.m1 == p.m2 {
                x0
            } else {
                match normal_newton(p, omega, x0, 30) {
                    Ok((x, _)) => x,
                    Err(direct) => normal_continuation(p, omega, x0).map_err(|_| direct)?,
                }
            };
            let (com, d, _, e) = normal_geometry(p, &x);
            let eq = Equilibrium::assemble(p, kind, omega, com, d, e);
            for (name, r) in [("A1", eq.r1), ("A2", eq.r2)] {
                if r <= p.planet_radius {
                    return Err(no_equilibrium(
                        kind,
                        format!(
                            "{name} would be at {r:?} m from the centre, not above the planet's surface (radius {:?} m)",
                            p.planet_radius
                        ),
                    ));
                }
            }
            Ok(eq)
        })(),
    )
}

/// Newton continued from equal masses to `p`'s masses at a fixed reduced mass, in 16 steps of
/// the mass ratio.
fn normal_continuation(p: &Params, omega: f64, x0: Vector4<f64>) -> Result<Vector4<f64>> {
    let reduced = p.reduced_mass();
    let target = (p.m1 / p.m2).ln();
    let steps = 16;
    let mut x = x0;
    for i in 1..=steps {
        let ratio = (target * i as f64 / steps as f64).exp();
        // m1 = ratio m2 and m1 m2/(m1 + m2) = reduced.
        let m2 = reduced * (1.0 + ratio) / ratio;
        let q = if i == steps {
            *p
        } else {
            Params {
                m1: ratio * m2,
                m2,
                ..*p
            }
        };
        x = normal_newton(&q, omega, x, 30)?.0;
    }
    Ok(x)
}

/// S2 with the centre of mass's orbit radius `radius` (m, its distance from the planet's
/// centre) fixed instead of the rate: the rate is found by the secant method on
/// `|R(w)| = radius` from `w = sqrt(GM/radius^3)` (exact for equal masses, where the centre
/// of mass is at `rho` and each point at `(GM/w^2)^(1/3)`, so it is solved in one step).
///
/// # Errors
/// As [`orbit_normal`], [`Error::InvalidParameter`](crate::Error::InvalidParameter) for a bad
/// `radius`, [`Error::NotConverged`](crate::Error::NotConverged) when the secant method fails.
pub fn orbit_normal_with_radius(params: &Params, radius: f64) -> Result<Equilibrium> {
    finite_equilibrium(
        EquilibriumKind::OrbitNormal,
        (|| -> Result<Equilibrium> {
            params.validate()?;
            if !radius.is_finite() || radius <= 0.0 {
                return Err(invalid(
                    "radius",
                    radius,
                    "must be a positive finite number",
                ));
            }
            let p = params;
            let g = |omega: f64| -> Result<(Equilibrium, f64)> {
                let eq = orbit_normal(p, omega)?;
                let miss = eq.com.norm() / radius - 1.0;
                Ok((eq, miss))
            };
            // For equal masses |R| = rho = sqrt(r^2 - z1^2) with r = (GM/w^2)^(1/3): the rate that
            // gives |R| = radius solves r^2 = radius^2 + z1(w)^2; z1 hardly depends on w, so a
            // fixed-point start is already close.
            let m = 2.0 * p.reduced_mass();
            let gravity = Satellite::new(p).gravity;
            let mut omega0 = gravity.circular_rate2(radius).sqrt();
            for _ in 0..3 {
                let (z1, _) = equal_mass_normal(p.k, p.l, m, omega0);
                let r = (radius * radius + z1 * z1).sqrt();
                omega0 = gravity.circular_rate2(r).sqrt();
            }
            let (mut eq0, mut f0) = g(omega0)?;
            if f0.abs() <= 4.0 * f64::EPSILON {
                return Ok(eq0);
            }
            let mut omega1 = omega0 * (1.0 + 1.5 * f0);
            let (mut eq1, mut f1) = g(omega1)?;
            for _ in 0..40 {
                if f1.abs() <= 4.0 * f64::EPSILON || f1 == f0 {
                    return Ok(eq1);
                }
                let next = omega1 - f1 * (omega1 - omega0) / (f1 - f0);
                omega0 = omega1;
                f0 = f1;
                eq0 = eq1;
                omega1 = next;
                (eq1, f1) = g(omega1)?;
            }
            let _ = eq0;
            Err(Error::NotConverged {
                what: "orbit-normal rate for a given radius (secant method)",
                iterations: 40,
                reason: format!("relative radius miss {f1:e} at omega = {omega1:e} rad/s"),
            })
        })(),
    )
}
