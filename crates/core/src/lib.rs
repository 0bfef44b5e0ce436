#![doc = include_str!("../README.md")]
//!
//! ## The crate's layers
//!
//! - [`params`]: the physical parameters ([`Params`], validated).
//! - [`state`]: the state of both points ([`State`]) and its flat layout of 12 numbers
//!   `[r1, r2, v1, v2]` (m, m/s).
//! - [`roots`]: roots of a real function in a bracket where it changes sign (the event
//!   locator's and the stationary motions' one root-finder).
//! - [`ode`]: integrators for any system `y' = f(t, y)` of fixed dimension (fixed-step RK4,
//!   the adaptive Dormand–Prince pairs, Störmer's and Adams' multistep methods), with output
//!   times, events and dense output; nothing in it knows the satellite.
//! - [`model`]: the equations of motion in four formulations (relative, inertial, rotating,
//!   deviation from a stationary motion), the invariants (energy, angular momentum, Jacobi
//!   integral, dissipation rate) and the attitude (separation, extension, pitch, roll).
//! - [`frames`]: the map between the inertial and the rotating frame.
//! - [`equilibria`]: the three stationary motions ([`along_track`], [`orbit_normal`],
//!   [`radial`]), every real root of the radial quartic with its classification
//!   ([`radial_roots`]), the radial family's threshold stiffness ([`radial_threshold`]).
//! - [`stability`](mod@stability): the analytic Jacobian of the rotating-frame equations,
//!   its eigenvalues with the orbit's own neutral modes removed, and a [`Verdict`].
//! - [`simulate`](mod@simulate): one call from an initial state to a [`Trajectory`]
//!   ([`simulate()`]), with the satellite's [`events`] and the run as a function of time
//!   ([`dense`]).
//! - [`ensemble`]: many simulations at once, on every core ([`ensemble::simulate_many`]).
//! - [`maps`]: one family's stationary motion and its stability over many cells of
//!   parameters, in parallel ([`maps::stability_cells`]).
//! - [`error`]: the one error type of the crate ([`Error`]); an integration that stops early
//!   is not an error, its [`Trajectory::status`] says why.

pub mod dense;
mod eigen;
pub mod ensemble;
pub mod equilibria;
pub mod error;
pub mod events;
pub mod frames;
pub mod maps;
pub mod model;
pub mod ode;
pub mod params;
pub mod physics;
pub mod roots;
pub mod simd;
pub mod simulate;
pub mod stability;
pub mod state;

/// The linear algebra crate whose types (`Vector3<f64>`, matrices) are in this crate's public
/// API, re-exported so that users name the same version: `springsat::nalgebra::Vector3`.
pub use nalgebra;

pub use equilibria::{
    Equilibrium, EquilibriumKind, EquilibriumParts, RadialRoot, RadialThreshold, RootClass,
    along_track, along_track_with_omega, orbit_normal, orbit_normal_with_radius, radial,
    radial_roots, radial_threshold,
};
pub use error::{Error, UnknownName};
pub use model::Reference;
pub use params::Params;
pub use simulate::{
    AbsoluteTolerance, BuiltinEvent, DEFAULT_MAX_OUTPUT_POINTS, DEFAULT_RTOL,
    DEFAULT_STORMER_ORDER, DOP853_FRICTION_STEP, Formulation, Frame, Initial, Method,
    OUTPUT_POINT_BYTES, SatelliteEvent, SimulationOptions, Trajectory, TrajectoryEvent, simulate,
    simulate_with, simulate_with_interrupt, simulate_with_progress,
};
pub use stability::{
    EQUILIBRIUM_RESIDUAL_LIMIT, Mode, ModeClass, ModeName, ModeRate, RateStatus, Stability,
    Verdict, stability,
};
pub use state::State;

/// The version of this crate.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
