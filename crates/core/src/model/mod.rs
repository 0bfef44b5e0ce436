//! The equations of motion of the two-point satellite and their invariants.
//!
//! Four formulations of the same motion, each an [`OdeSystem`] of dimension 12 and a
//! [`Model`]:
//! - [`Inertial`]: paper eq. (4), positions and velocities of both points in the inertial frame;
//! - [`Rotating`]: paper eq. (20), the same in axes turning about `Oz` at a constant rate;
//! - [`Relative`]: centre of mass and separation, with the difference of the two gravities
//!   computed without cancellation, so that the separation keeps its digits;
//! - [`Deviation`]: both as deviations from a [`Reference`] that turns rigidly about `Oz`
//!   (a stationary motion's, for motions near it), with the separation and the extension to
//!   a few ulps.
//!
//! This layer stands on `params`, `state`, `error` and `ode` only: the stationary motions
//! ([`crate::equilibria`]) hand it their [`Reference`], and the simulations
//! ([`simulate`](mod@crate::simulate)) choose its tolerances.

mod attitude;
pub(crate) mod deviation;
mod inertial;
mod invariants;
mod lanes;
mod reference;
mod relative;
pub(crate) mod rotating;

pub use attitude::{Attitude, attitude, orbital_angles};
pub use deviation::Deviation;
pub use inertial::Inertial;
pub use invariants::{angular_momentum, dissipation_rate, energy, jacobi_integral};
pub(crate) use lanes::LanedModel;
pub use reference::Reference;
pub use relative::{Relative, RelativeState, tidal_difference};
pub use rotating::Rotating;

use nalgebra::Vector3;

use crate::ode::OdeSystem;
use crate::params::Params;
use crate::physics::{AddedForces, Dual, Link, Real, Satellite, Vec3};
use crate::state::{FlatState, Matrix12, State};

/// A formulation of the satellite's equations of motion: an ODE system of dimension 12
/// whose state maps to and from the inertial positions and velocities of both points, and
/// to the quantities the events and the trajectory read (radii, separation, extension,
/// relative state). The tolerances a simulation uses by default are
/// [`crate::simulate::DefaultTolerances`]'.
pub trait Model: OdeSystem<12> {
    /// The physical parameters.
    fn params(&self) -> &Params;

    /// The satellite's physics (forces and masses) that the formulation integrates: what a
    /// method or an analysis asks about the forces ([`Satellite::capabilities`]).
    fn satellite(&self) -> &Satellite<f64>;

    /// The forces added to the satellite's own ([`crate::SimulationOptions::forces`]).
    fn forces(&self) -> &AddedForces;

    /// The inertial state of both points at time `t` (s) for the model's state `y`.
    fn to_inertial(&self, t: f64, y: &FlatState) -> State;

    /// The model's state at time `t` (s) for the inertial state `s`.
    fn state_from_inertial(&self, t: f64, s: &State) -> FlatState;

    /// The Jacobian `d f / d y` of the formulation's right-hand side at time `t` (s) and
    /// state `y` (units of 1/s and 1/s^2 by block), from the same right-hand side evaluated
    /// on dual numbers: exact to rounding, never a difference quotient.
    fn jacobian(&self, t: f64, y: &FlatState) -> Matrix12;

    /// Distances of `A1` and `A2` from the planet's centre, m, for the model's state `y` at
    /// time `t` (s).
    fn radii(&self, t: f64, y: &FlatState) -> (f64, f64);

    /// The square of the smaller of [`Model::radii`], m^2: what the impact event watches on
    /// every step, without the square roots.
    fn lowest_radius_squared(&self, t: f64, y: &FlatState) -> f64 {
        let (r1, r2) = self.radii(t, y);
        let lowest = r1.min(r2);
        lowest * lowest
    }

    /// Separation vector `d = r1 - r2`, m, in the model's frame, for the state `y` at time
    /// `t` (s).
    fn separation_vector(&self, t: f64, y: &FlatState) -> Vector3<f64>;

    /// The spring's extension `|d| - l`, m, for the state `y` at time `t` (s), at the
    /// precision the formulation carries (the default takes it from
    /// [`Model::separation_vector`]).
    fn extension(&self, t: f64, y: &FlatState) -> f64 {
        self.separation_vector(t, y).norm() - self.params().l
    }

    /// Centre of mass and separation (inertial frame) at time `t` (s) for the state `y`. The
    /// default goes through the absolute positions, which rounds the separation to their
    /// precision; [`Relative`] returns its own state.
    fn relative_state(&self, t: f64, y: &FlatState) -> RelativeState {
        RelativeState::from_state(self.params(), &self.to_inertial(t, y))
    }
}

/// Euclidean norm of the three components of `y` starting at `offset`.
#[inline]
pub(crate) fn norm3(y: &[f64], offset: usize) -> f64 {
    (y[offset] * y[offset] + y[offset + 1] * y[offset + 1] + y[offset + 2] * y[offset + 2]).sqrt()
}

/// The Jacobian of `f` at `y`: `f` evaluated once on dual numbers seeded along every
/// component of the state.
#[inline]
pub(crate) fn dual_jacobian(
    y: &FlatState,
    f: impl FnOnce(&[Dual<f64, 12>; 12], &mut [Dual<f64, 12>; 12]),
) -> Matrix12 {
    let seeded: [Dual<f64, 12>; 12] = std::array::from_fn(|i| Dual::variable(y[i], i));
    let mut out = [Dual::constant(0.0); 12];
    f(&seeded, &mut out);
    Matrix12::from_fn(|row, column| out[row].eps[column])
}

/// The link's coefficient `F` of paper eq. (19) for the separation `d = r1 - r2` (m) and its
/// rate `d_dot = v1 - v2` (m/s): the force on `A1` from the link is `-F d` and on `A2`
/// `+F d` (kg/s^2; the projection `d_dot . d` is the same in every frame of the model). The
/// extension is `|d| - l` of `d` itself, exact when `|d|` is near `l`.
#[inline(always)]
pub(crate) fn separation_coupling<S: Real>(
    satellite: &Satellite<S>,
    d: &Vec3<S>,
    d_dot: &Vec3<S>,
) -> S {
    let rho2 = d.norm_squared();
    let rho = rho2.sqrt();
    let link = &satellite.link;
    link.coefficient(rho - link.natural_length(), rho, rho2, d_dot.dot(d))
}

/// The message of the failure when the separation vanishes (the model's singularity).
#[inline]
pub(crate) fn check_separation(d: &Vector3<f64>) -> Result<(), String> {
    if d.norm_squared() > 0.0 {
        Ok(())
    } else {
        Err(collapsed_separation())
    }
}

#[cold]
fn collapsed_separation() -> String {
    "the separation |r1 - r2| collapsed to zero, where the spring's direction is undefined \
     (a singularity of the model)"
        .to_string()
}

/// The message of the failure when the separation passes through zero during a step (the
/// points passing through each other), which [`check_separation`] cannot see: it looks at the
/// chord from `d` to `d_new` (the separation at both ends of the step) and fails when the
/// chord passes within 1e-3 of the longer end's length from zero. A smooth motion that the
/// error control follows turns the separation by far less than the nearly half a turn per
/// step that a chord that close to zero would take.
#[inline]
pub(crate) fn check_separation_step(d: &Vector3<f64>, d_new: &Vector3<f64>) -> Result<(), String> {
    // A chord that close to zero joins nearly opposite ends: ends less than a right angle
    // apart (every step of a smooth motion) need no more.
    if d.dot(d_new) > 0.0 {
        return Ok(());
    }
    check_separation_turn(d, d_new)
}

/// The slow path of [`check_separation_step`]: ends at least a right angle apart.
#[cold]
fn check_separation_turn(d: &Vector3<f64>, d_new: &Vector3<f64>) -> Result<(), String> {
    check_separation(d_new)?;
    let chord = d_new - d;
    let length2 = chord.norm_squared();
    if length2 == 0.0 {
        return Ok(());
    }
    let along = (-d.dot(&chord) / length2).clamp(0.0, 1.0);
    let closest = (d + along * chord).norm();
    if closest < 1e-3 * d.norm().max(d_new.norm()) {
        Err(format!(
            "the separation collapsed: it went from {:e} m to {:e} m through (nearly) zero, \
             where the spring's direction is undefined (a singularity of the model)",
            d.norm(),
            d_new.norm()
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames;

    /// A state of moderate magnitudes, so that derivatives can be compared without the
    /// cancellation that orbital magnitudes bring.
    fn unit_scale_params() -> Params {
        Params {
            gm: 1.0,
            m1: 1.5,
            m2: 0.7,
            k: 0.8,
            l: 0.3,
            mu: 0.25,
            planet_radius: 0.1,
        }
    }

    fn unit_scale_state() -> State {
        State {
            r1: Vector3::new(1.1, 0.2, -0.1),
            r2: Vector3::new(0.9, -0.15, 0.05),
            v1: Vector3::new(-0.1, 0.9, 0.2),
            v2: Vector3::new(0.05, 1.1, -0.1),
        }
    }

    fn rhs_state<M: Model>(model: &M, t: f64, s: &State) -> (FlatState, FlatState) {
        let y = model.state_from_inertial(t, s);
        let mut dydt = [0.0; 12];
        model.rhs(t, &y, &mut dydt);
        (y, dydt)
    }

    fn inertial_accelerations(p: &Params, s: &State) -> (Vector3<f64>, Vector3<f64>) {
        let (_, f) = rhs_state(&Inertial::new(*p), 0.0, s);
        (
            Vector3::new(f[6], f[7], f[8]),
            Vector3::new(f[9], f[10], f[11]),
        )
    }

    #[test]
    fn inertial_forces_follow_the_physics_page() {
        // Independent of the implementation: spring and friction forces written out from
        // PHYSICS.md section 2, gravity as -GM r/|r|^3.
        let p = unit_scale_params();
        let s = unit_scale_state();
        let d = s.r1 - s.r2;
        let rho = d.norm();
        let e = d / rho;
        let spring_on_1 = -p.k * (1.0 - p.l / rho) * d;
        let friction_on_2 = p.mu * e * e.dot(&(s.v1 - s.v2));
        let a1 = (-p.gm * p.m1 * s.r1 / s.r1.norm().powi(3) + spring_on_1 - friction_on_2) / p.m1;
        let a2 = (-p.gm * p.m2 * s.r2 / s.r2.norm().powi(3) - spring_on_1 + friction_on_2) / p.m2;
        let (b1, b2) = inertial_accelerations(&p, &s);
        assert!((a1 - b1).norm() < 1e-15, "{a1} vs {b1}");
        assert!((a2 - b2).norm() < 1e-15, "{a2} vs {b2}");
    }

    #[test]
    fn a_stretched_spring_pulls_the_points_together() {
        // Guards the sign misprint of the paper's eq. (4) (PHYSICS.md section 6).
        let p = Params {
            gm: 1e-30,
            mu: 0.0,
            ..unit_scale_params()
        };
        let mut s = unit_scale_state();
        s.r2 = s.r1 - Vector3::new(2.0 * p.l, 0.0, 0.0);
        let (a1, a2) = inertial_accelerations(&p, &s);
        assert!(a1.x < 0.0 && a2.x > 0.0, "stretched: {a1} {a2}");
        s.r2 = s.r1 - Vector3::new(0.5 * p.l, 0.0, 0.0);
        let (a1, a2) = inertial_accelerations(&p, &s);
        assert!(a1.x > 0.0 && a2.x < 0.0, "compressed: {a1} {a2}");
    }

    #[test]
    fn rotating_model_is_the_inertial_one_seen_from_turning_axes() {
        // At t = 0 the frames coincide in position; the inertial acceleration is the
        // rotating one plus Coriolis and centripetal terms.
        let p = unit_scale_params();
        let omega = 0.37;
        let s = unit_scale_state();
        let rotating = Rotating::new(p, omega);
        let (y, f) = rhs_state(&rotating, 0.0, &s);
        let w = Vector3::new(0.0, 0.0, omega);
        let (a1, a2) = inertial_accelerations(&p, &s);
        for (i, a) in [(0, a1), (1, a2)] {
            let r = Vector3::new(y[3 * i], y[3 * i + 1], y[3 * i + 2]);
            let v = Vector3::new(y[6 + 3 * i], y[7 + 3 * i], y[8 + 3 * i]);
            let a_rot = Vector3::new(f[6 + 3 * i], f[7 + 3 * i], f[8 + 3 * i]);
            let back = a_rot + 2.0 * w.cross(&v) + w.cross(&w.cross(&r));
            assert!((back - a).norm() < 1e-14, "point {i}: {back} vs {a}");
        }
        // At a later time the same holds after rotating the vectors back.
        let t = 2.5;
        let (y, f) = rhs_state(&rotating, t, &s);
        let back_state = rotating.to_inertial(t, &y);
        assert!((back_state.r1 - s.r1).norm() < 1e-14);
        let a_rot1 = Vector3::new(f[6], f[7], f[8]);
        let v_rot1 = Vector3::new(y[6], y[7], y[8]);
        let r_rot1 = Vector3::new(y[0], y[1], y[2]);
        let a_in_rot_axes = a_rot1 + 2.0 * w.cross(&v_rot1) + w.cross(&w.cross(&r_rot1));
        let (rotated, _) = frames::point_to_inertial(&a_in_rot_axes, &Vector3::zeros(), omega, t);
        assert!((rotated - a1).norm() < 1e-14, "{rotated} vs {a1}");
    }

    #[test]
    fn relative_model_moves_the_centre_of_mass_and_separation_as_the_points_move() {
        let p = unit_scale_params();
        let s = unit_scale_state();
        let (a1, a2) = inertial_accelerations(&p, &s);
        let (y, f) = rhs_state(&Relative::new(p), 0.0, &s);
        let total = p.total_mass();
        let com_accel = (p.m1 * a1 + p.m2 * a2) / total;
        let d_accel = a1 - a2;
        assert_eq!(&f[0..3], &y[6..9]);
        assert_eq!(&f[3..6], &y[9..12]);
        assert!((Vector3::new(f[6], f[7], f[8]) - com_accel).norm() < 1e-14);
        assert!((Vector3::new(f[9], f[10], f[11]) - d_accel).norm() < 1e-14);
        let back = Relative::new(p).to_inertial(0.0, &y);
        assert!((back.r1 - s.r1).norm() < 1e-15 && (back.v2 - s.v2).norm() < 1e-15);
    }

    #[test]
    fn energy_falls_at_the_dissipation_rate_and_angular_momentum_is_constant() {
        // dE/dt = grad E . f and dL/dt = sum m r x a, evaluated from the right-hand side.
        let p = unit_scale_params();
        let s = unit_scale_state();
        let (a1, a2) = inertial_accelerations(&p, &s);
        let d = s.separation_vector();
        let rho = d.norm();
        let d_dot = s.relative_velocity();
        let de_dt = p.m1 * s.v1.dot(&a1)
            + p.m2 * s.v2.dot(&a2)
            + p.gm * p.m1 * s.r1.dot(&s.v1) / s.r1.norm().powi(3)
            + p.gm * p.m2 * s.r2.dot(&s.v2) / s.r2.norm().powi(3)
            + p.k * (rho - p.l) * d.dot(&d_dot) / rho;
        let dissipation = dissipation_rate(&p, &s);
        assert!(dissipation > 0.0);
        assert!(
            (de_dt + dissipation).abs() < 1e-14,
            "{de_dt} vs {}",
            -dissipation
        );
        let dl_dt = p.m1 * s.r1.cross(&a1) + p.m2 * s.r2.cross(&a2);
        assert!(dl_dt.norm() < 1e-15, "{dl_dt}");
    }

    #[test]
    fn jacobi_integral_is_constant_along_the_rotating_flow() {
        // dC/dt = dE/dt - omega dLz/dt = 0 for mu = 0, for any omega.
        let p = Params {
            mu: 0.0,
            ..unit_scale_params()
        };
        let s = unit_scale_state();
        let (a1, a2) = inertial_accelerations(&p, &s);
        let h = 1e-6;
        let advance = |sign: f64| State {
            r1: s.r1 + sign * h * s.v1 + 0.5 * h * h * a1,
            r2: s.r2 + sign * h * s.v2 + 0.5 * h * h * a2,
            v1: s.v1 + sign * h * a1,
            v2: s.v2 + sign * h * a2,
        };
        let omega = 0.6;
        let rate = (jacobi_integral(&p, &advance(1.0), omega)
            - jacobi_integral(&p, &advance(-1.0), omega))
            / (2.0 * h);
        // Central differences of a second-order Taylor step: error O(h^2) * derivatives ~ 1e-9.
        assert!(rate.abs() < 1e-8, "{rate}");
        let relative = RelativeState::from_state(&p, &s);
        assert!((relative.energy(&p) - energy(&p, &s)).abs() < 1e-14);
        assert!((relative.angular_momentum(&p) - angular_momentum(&p, &s)).norm() < 1e-14);
    }

    #[test]
    fn check_state_reports_the_singularity() {
        let p = unit_scale_params();
        let mut s = unit_scale_state();
        s.r2 = s.r1;
        let y = s.to_flat();
        let message = Inertial::new(p).check_state(0.0, &y).unwrap_err();
        assert!(message.contains("separation"), "{message}");
        assert!(Rotating::new(p, 1.0).check_state(0.0, &y).is_err());
        let rel = Relative::new(p).state_from_inertial(0.0, &s);
        assert!(Relative::new(p).check_state(0.0, &rel).is_err());
        assert!(
            Relative::new(p)
                .check_state(
                    0.0,
                    &Relative::new(p).state_from_inertial(0.0, &unit_scale_state())
                )
                .is_ok()
        );
    }
}
