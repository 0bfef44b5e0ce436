//! # springsat
//!
//! Dynamics of a satellite made of two mass points `A1` (mass `m1`) and `A2` (mass `m2`)
//! joined by a spring (stiffness `k`, natural length `l`) with viscous friction (coefficient
//! `mu`) along the line between them, orbiting a spherical planet (gravitational parameter
//! `GM`, radius `R`). The model and its equations are in `docs/PHYSICS.md` of the repository.
//!
//! Units are SI throughout: metres, seconds, kilograms, radians.
//!
//! - [`params`]: the physical parameters.
//! - [`state`]: the state of both points and its flat layout of 12 numbers.
//! - [`model`]: the equations of motion in the inertial and the rotating frame, and the
//!   invariants (energy, angular momentum, Jacobi integral, dissipation rate).
//! - [`frames`]: the map between the inertial and the rotating frame.
//! - [`ode`]: integrators generic over any fixed-size ODE system.
//! - [`simulate`]: one call from an initial state to a trajectory, in the relative
//!   formulation by default.
//! - [`error`]: the one error type of the crate.

pub mod error;
pub mod frames;
pub mod model;
pub mod ode;
pub mod params;
pub mod simulate;
pub mod state;

pub use error::Error;
pub use params::Params;
pub use simulate::{
    BuiltinEvent, Formulation, Frame, Initial, Method, SimulationOptions, Trajectory,
    TrajectoryEvent, simulate, simulate_with_interrupt,
};
pub use state::State;

/// The version of this crate.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
