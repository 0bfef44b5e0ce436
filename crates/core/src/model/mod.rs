//! The equations of motion of the two-point satellite and their invariants.
//!
//! Three formulations of the same motion, each an [`OdeSystem`] of dimension 12:
//! - [`Inertial`]: paper eq. (4), positions and velocities of both points in the inertial frame;
//! - [`Rotating`]: paper eq. (20), the same in axes turning about `Oz` at a constant rate;
//! - [`Relative`]: centre of mass and separation, with the difference of the two gravities
//!   computed without cancellation, so that the separation keeps its digits.

mod inertial;
mod invariants;
mod relative;
mod rotating;

pub use inertial::Inertial;
pub use invariants::{angular_momentum, dissipation_rate, energy, jacobi_integral};
pub use relative::{Relative, RelativeState, tidal_difference};
pub use rotating::Rotating;

use nalgebra::Vector3;

use crate::ode::OdeSystem;
use crate::params::Params;
use crate::state::{FlatState, State};

/// A formulation of the satellite's equations of motion: an ODE system of dimension 12
/// whose state maps to and from the inertial positions and velocities of both points.
pub trait Model: OdeSystem<12> {
    /// The physical parameters.
    fn params(&self) -> &Params;

    /// The inertial state of both points at time `t` (s) for the model's state `y`.
    fn to_inertial(&self, t: f64, y: &FlatState) -> State;

    /// The model's state at time `t` (s) for the inertial state `s`.
    fn from_inertial(&self, t: f64, s: &State) -> FlatState;

    /// Distances of `A1` and `A2` from the planet's centre, m, for the model's state `y`.
    fn radii(&self, y: &FlatState) -> (f64, f64);

    /// Separation vector `d = r1 - r2`, m, in the model's frame, for the state `y`.
    fn separation_vector(&self, y: &FlatState) -> Vector3<f64>;
}

/// The coefficient `F` of paper eq. (19): the force on `A1` from the spring and the friction
/// is `-F d` and the force on `A2` is `+F d`, where `d = r1 - r2` and `d_dot = v1 - v2` (the
/// projection `d_dot . d` is the same in every frame of the model). Unit: kg/s^2.
///
/// `k (1 - l/rho)` is computed as `k (rho - l)/rho`: `rho - l` is exact when `rho` is near
/// `l`, which keeps the spring force's digits when the extension is small.
#[inline(always)]
pub(crate) fn coupling_coefficient(params: &Params, d: &Vector3<f64>, d_dot: &Vector3<f64>) -> f64 {
    let rho2 = d.norm_squared();
    let rho = rho2.sqrt();
    params.k * (rho - params.l) / rho + params.mu * d_dot.dot(d) / rho2
}

/// The message of the failure when the separation vanishes (the model's singularity).
pub(crate) fn check_separation(d: &Vector3<f64>) -> Result<(), String> {
    if d.norm_squared() > 0.0 {
        Ok(())
    } else {
        Err(
            "the separation |r1 - r2| collapsed to zero, where the spring's direction is \
             undefined (a singularity of the model)"
                .to_string(),
        )
    }
}
