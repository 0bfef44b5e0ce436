//! Simulations of the satellite: one call from an initial state to a trajectory, in the
//! formulation, frame and method asked for, with the satellite's derived quantities.
//!
//! The default formulation is [`Formulation::Relative`] (centre of mass and separation),
//! which keeps the separation's digits: at 7000 km from the planet a 2 m satellite's
//! separation is 3e-7 of its position, and absolute coordinates round it to about 1e-9 m
//! per step, more than a stiff spring's extension. Use [`Formulation::Inertial`] (eq. 4) or
//! [`Formulation::Rotating`] (eq. 20) to compare with the paper's equations as written, and
//! [`Formulation::Deviation`] for motions near a stationary motion when the last digits of
//! the separation, the extension or the centre of mass matter (precision studies, stiff
//! springs, soft springs whose stretch follows the orbit's radius).
//!
//! ```
//! use springsat::{Initial, Method, Params, SimulationOptions, radial, simulate};
//!
//! let p = Params { k: 0.07, mu: 0.01, ..Params::default() };
//! let eq = radial(&p, 7_000_002.0)?;
//! let mut start = eq.relative_state();             // the separation's digits, exactly
//! start.separation_velocity.z += 1e-4;             // a small roll, in the separation itself
//! let period = 2.0 * std::f64::consts::PI / eq.omega();
//! let options = SimulationOptions::default().with_method(Method::Dop853).with_rtol(1e-11);
//! let run = simulate(&p, &Initial::Relative(start), (0.0, 3.0 * period), &options)?;
//! println!("{} after {} steps", run.status, run.stats.accepted_steps);
//! for a in run.attitudes(&p).iter().step_by(100) {  // separation, extension, pitch, roll, rates
//!     println!("{:.15} m  {:+.3e} rad", a.separation, a.roll);
//! }
//! assert!(run.success());
//! # Ok::<(), springsat::Error>(())
//! ```

use std::ops::ControlFlow;

mod tolerances;

pub use tolerances::{DefaultTolerances, SEPARATION_FLOOR};

use crate::dense::DenseTrajectory;
use crate::error::{Error, Result};
use crate::events::output_state;
use crate::frames::{inertial_to_rotating, rotating_to_inertial};
use crate::model::norm3;
use crate::model::{
    Attitude, Deviation, Inertial, Model, Reference, Relative, RelativeState, Rotating, attitude,
};
use crate::ode::driver::{Hook, interrupt_hook, progress_hook};
use crate::ode::events::{NoObserver, StepObserver, StepView};
use crate::ode::settings::{check_max_steps, validate_problem};
use crate::ode::validate_multistep;
use crate::ode::{
    AdaptiveOptions, DifferenceTolerance, Dop853, Dopri5, Event, Failure, Output, Progress, Rk4,
    Rkn12, Solution, Stats, Status, Stormer, Tolerance,
};
use crate::params::Params;
use crate::physics::{AddedForces, Force, Satellite};
use crate::state::{FlatState, State};

/// Which equations of motion are integrated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum Formulation {
    /// Centre of mass and separation in the inertial frame, with the difference of the two
    /// gravities computed without cancellation (the [`Relative`] model): the separation and
    /// the spring's extension keep full relative precision.
    #[default]
    Relative,
    /// Both points in the inertial frame, paper eq. (4) (the [`Inertial`] model).
    Inertial,
    /// Both points in axes turning about `Oz`, paper eq. (20) (the [`Rotating`] model); the
    /// rate is [`SimulationOptions::rotating_omega`].
    Rotating,
    /// Centre of mass and separation as their deviations from a reference that turns rigidly
    /// about `Oz` (the [`Deviation`] model of the [`Reference`]; a stationary motion's, from
    /// [`crate::Equilibrium::reference`], for motions near it): started on it, the separation
    /// stays within a few ulps over 10 orbits for any stiffness from 1e-4 to 1e6 and the
    /// centre of mass within an ulp of the orbit, where [`Formulation::Relative`] drifts by
    /// tens to thousands of ulps. The tolerances apply to the deviations: the default
    /// absolute tolerances are a 64th of an ulp of the orbit's radius and of the separation
    /// ([`DefaultTolerances::default_atol`] of [`Deviation`]), and `rtol` is relative to the
    /// deviations' size. Away from the reference that is a tighter control than the relative
    /// formulation's, and costs more steps (BENCHMARKS.md). A reference that does not fit the
    /// simulation's parameters is an
    /// error naming `reference` ([`Deviation::new`]).
    Deviation(Reference),
}

/// What makes an acceleration of the motion of `params` in `formulation` with the added
/// `forces` depend on the velocities, if anything: a force (the capabilities of
/// [`Satellite`], then the added forces') or the frame.
fn velocity_dependence(
    params: &Params,
    formulation: &Formulation,
    forces: &AddedForces,
) -> Option<String> {
    if let Some(force) = Satellite::new(params).capabilities().velocity_dependent {
        return Some(force.to_string());
    }
    if let Some(force) = forces.velocity_dependent() {
        return Some(format!("the added force {force:?}"));
    }
    formulation
        .frame_depends_on_velocity()
        .then(|| "the rotating formulation's Coriolis force".to_string())
}

impl Formulation {
    /// Whether the formulation's own frame terms depend on the velocities: the rotating
    /// formulation's Coriolis force does; the other formulations are inertial.
    pub const fn frame_depends_on_velocity(&self) -> bool {
        matches!(self, Formulation::Rotating)
    }

    /// The formulations' names, in the order of the enum (see [`Formulation::as_str`]).
    pub const NAMES: [&'static str; 4] = ["relative", "inertial", "rotating", "deviation"];

    /// The formulation's name, as in Python (`formulation=`) and the command line
    /// (`--formulation`): `relative`, `inertial`, `rotating`, `deviation`.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Formulation::Relative => Self::NAMES[0],
            Formulation::Inertial => Self::NAMES[1],
            Formulation::Rotating => Self::NAMES[2],
            Formulation::Deviation(_) => Self::NAMES[3],
        }
    }
}

/// A frame in which states are given or returned.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Frame {
    /// The inertial frame `Oxyz` of the planet's centre.
    #[default]
    Inertial,
    /// Axes turning about `Oz` at `omega` (rad/s), which coincide with the inertial ones at
    /// `t = 0` (paper eqs. 15-16).
    Rotating {
        /// Rotation rate, rad/s.
        omega: f64,
    },
}

impl Frame {
    /// The frames' names, in the order of the enum (see [`Frame::as_str`]).
    pub const NAMES: [&'static str; 2] = ["inertial", "rotating"];

    /// The frame's name, as in Python (`frame=`): `inertial`, `rotating`.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Frame::Inertial => Self::NAMES[0],
            Frame::Rotating { .. } => Self::NAMES[1],
        }
    }
}

/// The initial state of a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Initial {
    /// Positions and velocities of both points in `frame`.
    State {
        /// The frame of `state`.
        frame: Frame,
        /// Positions (m) and velocities (m/s).
        state: State,
    },
    /// Centre of mass and separation in the inertial frame, for example an equilibrium
    /// plus a perturbation of the separation: the separation's digits are kept, where
    /// [`Initial::State`] would round it to the precision of the absolute positions.
    Relative(RelativeState),
}

/// The integration method. The default is [`Method::Auto`] (also that of
/// [`SimulationOptions::default`]): on every variant of the benchmark problem it takes less
/// time than [`Method::Dopri5`] for the same separation error (BENCHMARKS.md); pass
/// `Method::Dopri5` for the former default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum Method {
    /// Dormand–Prince 5(4), adaptive ([`Dopri5`]); the default before [`Method::Auto`].
    Dopri5,
    /// Dormand–Prince 8(5,3), adaptive ([`Dop853`]): fewer steps at tight tolerances.
    Dop853,
    /// Dormand, El-Mikkawy and Prince's Runge–Kutta–Nyström pair 12(10), adaptive
    /// ([`Rkn12`]), for motions without friction (`mu = 0`) in the relative, inertial or
    /// deviation formulation (an error otherwise): on the benchmark problem the least work
    /// of the error-controlled methods for a given separation error, with no step to tune.
    Rkn12,
    /// [`Method::Rkn12`] where the accelerations do not depend on the velocities (`mu = 0`, any
    /// formulation but the rotating one), [`Method::Dop853`] otherwise
    /// ([`Method::resolved`] says which): the error-controlled method with the least work for
    /// a given separation error on the benchmark problem, measured in BENCHMARKS.md. The
    /// default method. Each run resolves it from its own parameters and formulation, so an
    /// ensemble may run both.
    #[default]
    Auto,
    /// The classical Runge–Kutta method with the fixed step `dt` (s) ([`Rk4`]).
    Rk4 {
        /// The step, s.
        dt: f64,
    },
    /// Störmer's method of order `order` (2 to 12) with a uniform step of at most `dt` (s)
    /// ([`Stormer`]), for motions without friction (`mu = 0`) in the relative, inertial or
    /// deviation formulation (an error otherwise): one evaluation per step, the least work
    /// for a given separation error on the benchmark problem (BENCHMARKS.md). It has no error
    /// control and is stable only while `dt` times the fastest rate `w` of the motion stays
    /// below the limit of its order, [`Stormer`]'s limit of `h w` (0.2 at the default order
    /// 10); `w` is the extension's `sqrt(k/m_red + 3 n^2)` (`n` the orbital rate), or `2 n`
    /// (the roll) for springs softer than `k = m_red n^2`. A run that blows up beyond the
    /// limit fails with [`Failure::UnstableStep`], which names a step that would do.
    Stormer {
        /// The longest step, s.
        dt: f64,
        /// The order.
        order: usize,
    },
}

/// Störmer's order when none is given ([`Method::stormer`]): 10, the highest order stable
/// at the steps that separation errors of 1e-7 to 1e-9 m need on the benchmark problem
/// (BENCHMARKS.md); order 12 is stable only at steps half as long ([`Stormer`]'s limits).
pub const DEFAULT_STORMER_ORDER: usize = 10;

impl Method {
    /// The methods' names, in the order of the enum (see [`Method::as_str`]).
    pub const NAMES: [&'static str; 6] = ["dopri5", "dop853", "rkn12", "auto", "rk4", "stormer"];

    /// The method's name, as in Python (`method=`) and the command line (`--method`):
    /// `dopri5`, `dop853`, `rkn12`, `auto`, `rk4`, `stormer`.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Method::Dopri5 => Self::NAMES[0],
            Method::Dop853 => Self::NAMES[1],
            Method::Rkn12 => Self::NAMES[2],
            Method::Auto => Self::NAMES[3],
            Method::Rk4 { .. } => Self::NAMES[4],
            Method::Stormer { .. } => Self::NAMES[5],
        }
    }

    /// The method that runs for `params` in `formulation`: [`Method::Auto`]'s choice, any
    /// other method itself. `Auto` asks the forces ([`Satellite::capabilities`]) and the
    /// formulation's frame whether an acceleration depends on the velocities: RKN12 where
    /// none does, DOP853 otherwise.
    pub fn resolved(self, params: &Params, formulation: &Formulation) -> Method {
        self.resolved_with(params, formulation, &AddedForces::none())
    }

    /// [`Method::resolved`] for the model of `params` with the forces `forces` added
    /// ([`SimulationOptions::forces`]): `Auto` takes DOP853 also when an added force depends
    /// on the velocities.
    pub fn resolved_with(
        self,
        params: &Params,
        formulation: &Formulation,
        forces: &AddedForces,
    ) -> Method {
        match self {
            Method::Auto if velocity_dependence(params, formulation, forces).is_none() => {
                Method::Rkn12
            }
            Method::Auto => Method::Dop853,
            method => method,
        }
    }

    /// Störmer's method with the longest step `dt` (s) and the order `order`, 2 to
    /// [`crate::ode::MAX_MULTISTEP_ORDER`] ([`DEFAULT_STORMER_ORDER`] when `None`).
    ///
    /// Errors: `InvalidSetting` naming `order` for an order outside that range (the step is
    /// checked with the run, as for every method).
    pub fn stormer(dt: f64, order: Option<usize>) -> Result<Self> {
        let order = order.unwrap_or(DEFAULT_STORMER_ORDER);
        let max = crate::ode::MAX_MULTISTEP_ORDER;
        if !(2..=max).contains(&order) {
            return Err(Error::InvalidSetting {
                name: "order",
                rule: format!("Störmer's method's order must be 2 to {max}; got {order}"),
            });
        }
        Ok(Method::Stormer { dt, order })
    }
}

pub use crate::events::{BuiltinEvent, SatelliteEvent};

/// The relative tolerance of the adaptive methods when none is given (dimensionless).
pub const DEFAULT_RTOL: f64 = 1e-9;

/// The absolute tolerances of the adaptive methods, in the units of the formulation's state
/// (m for positions, m/s for velocities), by the blocks of three components named by
/// [`Formulation::state_blocks`]. What is not given keeps its default (see
/// [`SimulationOptions::atol`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AbsoluteTolerance {
    /// One value for the blocks at the orbit's scale, the habit of `solve_ivp`'s scalar
    /// `atol` made safe: the centre of mass and its velocity (`com`, `com_velocity`) in the
    /// relative and deviation formulations, where the separation's blocks keep their
    /// defaults (a metre-sized separation would lose its digits to an orbit-sized
    /// tolerance), and every block (`r1`, `r2`, `v1`, `v2`) in the inertial and rotating
    /// ones, whose blocks are all at the orbit's scale (their separation `r1 - r2` keeps its
    /// own tolerance, [`DefaultTolerances::separation_tolerance`]).
    Scalar(f64),
    /// One value per block, in the order of [`Formulation::state_blocks`]; `None` keeps
    /// that block's default.
    Blocks([Option<f64>; 4]),
    /// One value per component of the formulation's state, replacing every default (but
    /// the absolute formulations' tolerance of the separation,
    /// [`DefaultTolerances::separation_tolerance`]).
    Components([f64; 12]),
}

impl AbsoluteTolerance {
    /// The tolerance of each component: these values over `defaults` (the formulation's
    /// default tolerances), blocks in the layout of `formulation`.
    pub fn over(&self, defaults: [f64; 12], formulation: &Formulation) -> [f64; 12] {
        let blocks = match *self {
            AbsoluteTolerance::Components(values) => return values,
            AbsoluteTolerance::Blocks(blocks) => blocks,
            AbsoluteTolerance::Scalar(value) => match formulation {
                Formulation::Relative | Formulation::Deviation(_) => {
                    [Some(value), None, Some(value), None]
                }
                Formulation::Inertial | Formulation::Rotating => [Some(value); 4],
            },
        };
        std::array::from_fn(|i| blocks[i / 3].unwrap_or(defaults[i]))
    }
}

impl Formulation {
    /// The names of the four blocks of three components of the formulation's state, in its
    /// order: `com`, `separation_vector`, `com_velocity`, `separation_velocity` (centre of
    /// mass and separation, inertial frame; their deviations from the reference for
    /// [`Formulation::Deviation`]), or `r1`, `r2`, `v1`, `v2` (both points, in the
    /// formulation's frame).
    pub fn state_blocks(&self) -> [&'static str; 4] {
        match self {
            Formulation::Relative | Formulation::Deviation(_) => [
                "com",
                "separation_vector",
                "com_velocity",
                "separation_velocity",
            ],
            Formulation::Inertial | Formulation::Rotating => ["r1", "r2", "v1", "v2"],
        }
    }
}

/// How a simulation runs and what it returns.
///
/// Built from [`SimulationOptions::default`], then changed by setting its public fields or
/// by the chained `with_*` setters, one per field (a struct literal cannot build it outside
/// this crate, so that later fields are no breaking change):
///
/// ```
/// use springsat::{Method, SimulationOptions};
///
/// let options = SimulationOptions::default().with_method(Method::Dop853).with_rtol(1e-11);
/// let mut same = SimulationOptions::default();
/// same.method = Method::Dop853;
/// same.rtol = Some(1e-11);
/// assert_eq!(options, same);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SimulationOptions {
    /// The equations integrated.
    pub formulation: Formulation,
    /// The integration method; [`Method::Auto`] by default, resolved for each run
    /// ([`Method::resolved`]).
    pub method: Method,
    /// Relative tolerance of the adaptive methods (dimensionless); `None` is
    /// [`DEFAULT_RTOL`]. An error with `Rk4` and `Stormer`, which have no error control.
    pub rtol: Option<f64>,
    /// Absolute tolerances of the adaptive methods in the units of the formulation's state
    /// (blocks named by [`Formulation::state_blocks`]). The default of each block is `rtol`
    /// times the model's state scale at the start (for the relative model: the orbit for
    /// `com`, its speed for `com_velocity`, the satellite's size `max(|d|, l)` for
    /// `separation_vector` and that size times the orbital rate, the speed at which it turns
    /// with the orbit, for `separation_velocity`, both at least their rounding floor
    /// ([`SEPARATION_FLOOR`]); the orbit and its speed for `r1, r2, v1, v2`), and for the
    /// deviation formulation a 64th of an ulp of the reference's orbit and separation
    /// ([`DefaultTolerances::default_atol`]); [`AbsoluteTolerance`] replaces some or all of
    /// them. The inertial and rotating formulations also hold the separation `r1 - r2` and
    /// its velocity `v1 - v2` to the relative formulation's default tolerances, never below
    /// `SEPARATION_FLOOR` eps `|r|` ([`DefaultTolerances::separation_tolerance`]), whatever
    /// `atol` gives their blocks. An error with `Rk4` and `Stormer`.
    pub atol: Option<AbsoluteTolerance>,
    /// First step of the adaptive method, s; `None` chooses it. An error with `Rk4` and
    /// `Stormer`.
    pub first_step: Option<f64>,
    /// Longest step of the adaptive method, s; `None` is no limit (but DOP853 with friction
    /// takes steps of at most [`DOP853_FRICTION_STEP`] `m_red/mu` whatever this says). An
    /// error with `Rk4` and `Stormer`.
    pub max_step: Option<f64>,
    /// The most steps before the simulation stops with a failure.
    pub max_steps: usize,
    /// Output times (s), strictly monotonic in the direction of integration; `None` returns
    /// every step.
    pub t_eval: Option<Vec<f64>>,
    /// The frame of the returned states.
    pub output_frame: Frame,
    /// Rate of the frame of [`Formulation::Rotating`] (rad/s); `None` takes the rate of the
    /// output frame if it rotates, else that of the initial state's frame.
    pub rotating_omega: Option<f64>,
    /// Events to watch ([`SatelliteEvent`]: built-in or the caller's own functions of the
    /// state), each with its direction and the occurrence that stops the run.
    pub events: Vec<SatelliteEvent>,
    /// Whether the trajectory keeps every step's interpolant ([`Trajectory::dense`]), to
    /// evaluate the state anywhere in the span covered. Costs memory (a few dozen numbers
    /// per step and component) and, for Dop853, three evaluations of the system per step.
    pub dense: bool,
    /// The most output points a simulation may return ([`DEFAULT_MAX_OUTPUT_POINTS`] by
    /// default; each takes [`OUTPUT_POINT_BYTES`] bytes in a [`Trajectory`]). The output's
    /// size is estimated before integrating, `t_eval`'s length or, with output at every
    /// step, `max_steps + 1`, and a simulation above the limit is refused with an error
    /// naming `t_eval` or `max_steps`; raise this to allow it.
    pub max_output_points: usize,
    /// Forces added to the model's own ([`crate::physics::Force`], a Rust user's); none by
    /// default.
    pub forces: AddedForces,
}

/// The default of [`SimulationOptions::max_output_points`]: ten million points, about 2.1 GB
/// of trajectory.
pub const DEFAULT_MAX_OUTPUT_POINTS: usize = 10_000_000;

/// The bytes one output point takes in a [`Trajectory`]: the time, the state in the output
/// frame, the relative state and the extension (`8 + 96 + 96 + 8`).
pub const OUTPUT_POINT_BYTES: usize = std::mem::size_of::<f64>()
    + std::mem::size_of::<FlatState>()
    + std::mem::size_of::<RelativeState>()
    + std::mem::size_of::<f64>();

impl Default for SimulationOptions {
    /// The relative formulation with [`Method::Auto`] (Rkn12 without friction, Dop853 with
    /// it) at the default tolerances, a million steps, output at every step in the inertial
    /// frame, the impact event, no dense output, and at most [`DEFAULT_MAX_OUTPUT_POINTS`]
    /// output points.
    fn default() -> Self {
        Self {
            formulation: Formulation::Relative,
            method: Method::Auto,
            rtol: None,
            atol: None,
            first_step: None,
            max_step: None,
            max_steps: 1_000_000,
            t_eval: None,
            output_frame: Frame::Inertial,
            rotating_omega: None,
            events: vec![SatelliteEvent::impact()],
            dense: false,
            max_output_points: DEFAULT_MAX_OUTPUT_POINTS,
            forces: AddedForces::none(),
        }
    }
}

impl SimulationOptions {
    /// These options with `force` added to the model's forces, [`SimulationOptions::forces`].
    #[must_use]
    pub fn with_force(mut self, force: impl Force) -> Self {
        self.forces = self.forces.with(force);
        self
    }

    /// These options with the equations integrated, [`SimulationOptions::formulation`].
    #[must_use]
    pub fn with_formulation(mut self, formulation: Formulation) -> Self {
        self.formulation = formulation;
        self
    }

    /// These options with the integration method, [`SimulationOptions::method`].
    #[must_use]
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// These options with the relative tolerance, [`SimulationOptions::rtol`] (a value or
    /// `None`).
    #[must_use]
    pub fn with_rtol(mut self, rtol: impl Into<Option<f64>>) -> Self {
        self.rtol = rtol.into();
        self
    }

    /// These options with the absolute tolerances, [`SimulationOptions::atol`] (a value or
    /// `None`).
    #[must_use]
    pub fn with_atol(mut self, atol: impl Into<Option<AbsoluteTolerance>>) -> Self {
        self.atol = atol.into();
        self
    }

    /// These options with the first step (s) of the adaptive method,
    /// [`SimulationOptions::first_step`] (a value or `None`).
    #[must_use]
    pub fn with_first_step(mut self, first_step: impl Into<Option<f64>>) -> Self {
        self.first_step = first_step.into();
        self
    }

    /// These options with the longest step (s) of the adaptive method,
    /// [`SimulationOptions::max_step`] (a value or `None`).
    #[must_use]
    pub fn with_max_step(mut self, max_step: impl Into<Option<f64>>) -> Self {
        self.max_step = max_step.into();
        self
    }

    /// These options with the step limit, [`SimulationOptions::max_steps`].
    #[must_use]
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// These options with the output times (s), [`SimulationOptions::t_eval`] (a value or
    /// `None`).
    #[must_use]
    pub fn with_t_eval(mut self, t_eval: impl Into<Option<Vec<f64>>>) -> Self {
        self.t_eval = t_eval.into();
        self
    }

    /// These options with the frame of the returned states,
    /// [`SimulationOptions::output_frame`].
    #[must_use]
    pub fn with_output_frame(mut self, output_frame: Frame) -> Self {
        self.output_frame = output_frame;
        self
    }

    /// These options with the rate (rad/s) of the rotating formulation's frame,
    /// [`SimulationOptions::rotating_omega`] (a value or `None`).
    #[must_use]
    pub fn with_rotating_omega(mut self, rotating_omega: impl Into<Option<f64>>) -> Self {
        self.rotating_omega = rotating_omega.into();
        self
    }

    /// These options with the events watched, [`SimulationOptions::events`].
    #[must_use]
    pub fn with_events(mut self, events: Vec<SatelliteEvent>) -> Self {
        self.events = events;
        self
    }

    /// These options with whether the trajectory keeps every step's interpolant,
    /// [`SimulationOptions::dense`].
    #[must_use]
    pub fn with_dense(mut self, dense: bool) -> Self {
        self.dense = dense;
        self
    }

    /// These options with the limit of output points, [`SimulationOptions::max_output_points`].
    #[must_use]
    pub fn with_max_output_points(mut self, max_output_points: usize) -> Self {
        self.max_output_points = max_output_points;
        self
    }
}

/// An event that occurred during a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryEvent {
    /// The event's place in [`SimulationOptions::events`].
    pub index: usize,
    /// The event's name.
    pub name: String,
    /// Its time, s.
    pub t: f64,
    /// The state then, `[r1, r2, v1, v2]` in the output frame.
    pub y: FlatState,
    /// Centre of mass and separation then, inertial frame.
    pub relative: RelativeState,
}

/// The result of a simulation: every state computed, whatever the status.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Output times, s.
    pub t: Vec<f64>,
    /// States `[r1, r2, v1, v2]` (m, m/s) in the output frame.
    pub y: Vec<FlatState>,
    /// Centre of mass and separation (inertial frame) at the same times, at the precision of
    /// the formulation integrated: full precision of the separation for the relative one.
    pub relative: Vec<RelativeState>,
    /// The spring's extension `|d| - l` (m) at the same times, at the precision of the
    /// formulation integrated: to an ulp of `|d|` for the relative one; from the deviation
    /// itself, to about an ulp of `|d|` however small the extension, for
    /// [`Formulation::Deviation`].
    pub extension: Vec<f64>,
    /// How the simulation ended.
    pub status: Status,
    /// What it cost.
    pub stats: Stats,
    /// Events that occurred, in time order.
    pub events: Vec<TrajectoryEvent>,
    /// The time of the last state reached, s: the end of the span, a terminal event's time,
    /// or where a failure or an interrupt stopped the integration (the start if no step was
    /// taken), whether or not an output time fell there.
    pub t_final: f64,
    /// The last state reached, at [`Trajectory::t_final`], `[r1, r2, v1, v2]` (m, m/s) in the
    /// output frame: a run stopped by the step limit can be restarted from it.
    pub y_final: FlatState,
    /// Centre of mass and separation (inertial frame) at [`Trajectory::t_final`], at the
    /// precision of the formulation integrated.
    pub relative_final: RelativeState,
    /// The trajectory at any time of the span covered, with [`SimulationOptions::dense`].
    pub dense: Option<DenseTrajectory>,
    /// The time (s, the start of a step) from which the method found its steps limited by
    /// its stability rather than by its accuracy, if it did ([`crate::ode::Solution::stiff_at`]:
    /// Hairer's test, made by Dopri5 and Dop853). The run went on to its end and its status
    /// does not change.
    pub stiff_at: Option<f64>,
}

impl Trajectory {
    /// Separation, extension, pitch and roll (and rates) at every output time.
    pub fn attitudes(&self, params: &Params) -> Vec<Attitude> {
        self.relative
            .iter()
            .zip(&self.extension)
            .map(|(s, &extension)| Attitude {
                extension,
                ..attitude(params, s)
            })
            .collect()
    }

    /// [`Trajectory::attitudes`] with its buffer reserved fallibly: an allocation failure is
    /// `Error::OutOfMemory`, not an abort.
    pub fn try_attitudes(&self, params: &Params) -> Result<Vec<Attitude>> {
        let mut attitudes = Vec::new();
        attitudes
            .try_reserve_exact(self.relative.len())
            .map_err(|_| Error::OutOfMemory {
                what: "the trajectory's attitudes",
                bytes: self
                    .relative
                    .len()
                    .saturating_mul(std::mem::size_of::<Attitude>()),
            })?;
        attitudes.extend(
            self.relative
                .iter()
                .zip(&self.extension)
                .map(|(s, &extension)| Attitude {
                    extension,
                    ..attitude(params, s)
                }),
        );
        Ok(attitudes)
    }

    /// Whether the simulation reached the end of its span or a terminal event.
    pub fn success(&self) -> bool {
        self.status.is_success()
    }

    /// Whether the method found the run stiff ([`Trajectory::stiff_at`]).
    pub fn stiff(&self) -> bool {
        self.stiff_at.is_some()
    }

    /// What the status says, and, if the run became stiff, a sentence naming the time.
    pub fn message(&self) -> String {
        crate::ode::message(&self.status, self.stiff_at)
    }
}

/// Simulates the satellite with `params` from `initial` at `t_span.0` to `t_span.1` (s).
///
/// An integration that cannot go on (an impact, the step limit, a state that is no longer
/// finite) is not an error: it returns its trajectory so far, with a [`Trajectory::status`]
/// that says why.
///
/// # Examples
/// ```
/// use springsat::{Error, Initial, Params, SimulationOptions, radial, simulate};
///
/// let p = Params::default();
/// let eq = radial(&p, 7_000_002.0)?;
/// let start = Initial::Relative(eq.relative_state());
/// let run = simulate(&p, &start, (0.0, 600.0), &SimulationOptions::default())?;
/// assert!(run.success());
/// // Started on the stationary motion, the satellite stays on it: its separation keeps the
/// // equilibrium's to about rtol = 1e-9 of it.
/// let separation = run.relative_final.separation_vector.norm();
/// assert!((separation - eq.separation()).abs() < 1e-9 * eq.separation());
///
/// // A span that is not finite is an error naming it.
/// let bad = simulate(&p, &start, (0.0, f64::NAN), &SimulationOptions::default());
/// assert!(matches!(bad, Err(Error::InvalidSetting { name: "t_span", .. })));
/// # Ok::<(), Error>(())
/// ```
///
/// # Errors
/// Each error names the input and the rule it broke:
/// - [`Error::InvalidParameter`]: `params` breaks a rule of [`Params::validate`].
/// - [`Error::InvalidState`]: the initial state is not finite, its points coincide, or its
///   default absolute tolerance overflows.
/// - [`Error::InvalidSetting`]: the span, the formulation (a deviation's reference), the
///   method's step or order, a tolerance (also one
///   given to a fixed-step method), the output times, a frame's rate, an event, `max_steps`,
///   or an output larger than [`SimulationOptions::max_output_points`].
/// - [`Error::OutOfMemory`]: the trajectory's buffers could not be allocated.
pub fn simulate(
    params: &Params,
    initial: &Initial,
    t_span: (f64, f64),
    options: &SimulationOptions,
) -> Result<Trajectory> {
    simulate_with_interrupt(params, initial, t_span, options, &mut || false)
}

/// [`simulate`], asking `interrupt` every few dozen steps whether to stop (for example on
/// Ctrl-C); it stops with [`crate::ode::Failure::Interrupted`] and the trajectory so far.
pub fn simulate_with_interrupt(
    params: &Params,
    initial: &Initial,
    t_span: (f64, f64),
    options: &SimulationOptions,
    interrupt: &mut dyn FnMut() -> bool,
) -> Result<Trajectory> {
    simulate_observed(
        params,
        initial,
        t_span,
        options,
        options.formulation,
        &mut interrupt_hook(interrupt),
        None,
    )
}

/// [`simulate`] under the driver's one progress/interrupt hook ([`Progress`]): `progress`
/// is told `(done, total)`, the simulated time covered so far and the span's length (s,
/// both positive), every [`crate::ode::INTERRUPT_INTERVAL`] step attempts and once at the
/// end with the time reached; [`ControlFlow::Break`] stops the run as an interrupt does
/// ([`crate::ode::Failure::Interrupted`]), keeping the trajectory so far.
///
/// # Errors
/// Those of [`simulate`].
pub fn simulate_with_progress(
    params: &Params,
    initial: &Initial,
    t_span: (f64, f64),
    options: &SimulationOptions,
    progress: &dyn Progress,
) -> Result<Trajectory> {
    simulate_observed(
        params,
        initial,
        t_span,
        options,
        options.formulation,
        &mut progress_hook(progress),
        None,
    )
}

/// [`simulate_with_interrupt`], telling `progress` how far the run has come: it is called as
/// `progress(done, total)` with `done` the simulated time covered so far and `total` the
/// span's length (s, both positive), every few dozen steps (when `interrupt` is asked) and
/// once at the end with the time covered by the last state; returning `false` stops the run
/// as an interrupt does ([`crate::ode::Failure::Interrupted`]). The `FnMut` form of
/// [`simulate_with_progress`].
pub fn simulate_with(
    params: &Params,
    initial: &Initial,
    t_span: (f64, f64),
    options: &SimulationOptions,
    interrupt: &mut dyn FnMut() -> bool,
    progress: &mut dyn FnMut(f64, f64) -> bool,
) -> Result<Trajectory> {
    let mut hook = |done: f64, total: f64| {
        // Both are asked every time, so that `progress` also sees the end.
        let keep_going = progress(done, total);
        if interrupt() || !keep_going {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    simulate_observed(
        params,
        initial,
        t_span,
        options,
        options.formulation,
        &mut hook,
        None,
    )
}

/// The satellite along one accepted step of a simulation, as a [`RunObserver`] sees it.
/// The step starts where the previous one ended (the first at the run's start).
pub(crate) struct SatelliteStep<'s> {
    /// The step's end, s (a terminal event's time when one cut the step).
    pub(crate) t_new: f64,
    state_at: &'s dyn Fn(f64) -> Option<(RelativeState, f64)>,
}

impl SatelliteStep<'_> {
    /// Centre of mass and separation (inertial frame) and the extension (m) at time `t`
    /// (s) of the step, at the formulation's precision: exact at the step's end, else on
    /// the step's interpolant (`None` if the step has none).
    pub(crate) fn at(&self, t: f64) -> Option<(RelativeState, f64)> {
        (self.state_at)(t)
    }
}

/// An observer of every accepted step of a simulation (the ensemble's extremes).
pub(crate) trait RunObserver {
    /// Whether [`RunObserver::step`] needs the state inside each step (the interpolant).
    fn needs_interpolant(&self) -> bool;
    /// The start of the run at `t` (s): its relative state and extension (m).
    fn start(&mut self, t: f64, relative: &RelativeState, extension: f64);
    /// One accepted step, in the order of integration.
    fn step(&mut self, step: &SatelliteStep<'_>);
}

/// The [`crate::ode::StepObserver`] of a simulation's model state that shows its steps to a
/// [`RunObserver`] in relative form.
pub(crate) struct Mapped<'o, M> {
    model: &'o M,
    observer: &'o mut dyn RunObserver,
}

impl<M: Model> StepObserver<12> for Mapped<'_, M> {
    fn needs_interpolant(&self) -> bool {
        self.observer.needs_interpolant()
    }

    fn step(&mut self, t_new: f64, y_new: &FlatState, interpolant: Option<&StepView<'_, 12>>) {
        let model = self.model;
        let state_at = |t: f64| {
            let y = if t == t_new {
                *y_new
            } else {
                interpolant?.evaluate(t)
            };
            Some((model.relative_state(t, &y), model.extension(t, &y)))
        };
        self.observer.step(&SatelliteStep {
            t_new,
            state_at: &state_at,
        });
    }
}

/// [`simulate_with_interrupt`] of `formulation` (in place of `options.formulation`), showing
/// every accepted step to `observer` if given.
pub(crate) fn simulate_observed(
    params: &Params,
    initial: &Initial,
    t_span: (f64, f64),
    options: &SimulationOptions,
    formulation: Formulation,
    hook: &mut Hook<'_>,
    mut observer: Option<&mut dyn RunObserver>,
) -> Result<Trajectory> {
    let (output, start) = checked_start(params, initial, t_span, options, formulation)?;
    let t0 = t_span.0;
    let mut trajectory = match formulation {
        Formulation::Relative => {
            let model = Relative::new(*params).with_forces(options.forces.clone());
            let y0 = start.relative.to_flat();
            run(
                model,
                (formulation, 0.0),
                y0,
                t_span,
                &output,
                options,
                hook,
                observer.take(),
            )
        }
        Formulation::Inertial => {
            let model = Inertial::new(*params).with_forces(options.forces.clone());
            let y0 = start.inertial.to_flat();
            run(
                model,
                (formulation, 0.0),
                y0,
                t_span,
                &output,
                options,
                hook,
                observer.take(),
            )
        }
        Formulation::Rotating => {
            let omega = rotating_rate(initial, options)?;
            let model = Rotating::new(*params, omega).with_forces(options.forces.clone());
            let y0 = rotating_start(initial, &start, omega, t0);
            run(
                model,
                (formulation, omega),
                y0,
                t_span,
                &output,
                options,
                hook,
                observer.take(),
            )
        }
        Formulation::Deviation(reference) => {
            let model = Deviation::new(*params, &reference)?.with_forces(options.forces.clone());
            let y0 = model.state_from_relative(t0, &start.relative);
            run(
                model,
                (formulation, 0.0),
                y0,
                t_span,
                &output,
                options,
                hook,
                observer.take(),
            )
        }
    }?;
    diagnose_fixed_step(params, &start.relative, options, &mut trajectory.status);
    Ok(trajectory)
}

/// The rotating formulation's start at `t0` in axes turning at `omega`.
fn rotating_start(initial: &Initial, start: &StartState, omega: f64, t0: f64) -> FlatState {
    match initial {
        // Already in these axes: no round trip through the inertial frame.
        Initial::State {
            frame: Frame::Rotating { omega: w },
            state,
        } if *w == omega => state.to_flat(),
        _ => inertial_to_rotating(&start.inertial, omega, t0).to_flat(),
    }
}

/// The checks of a simulation's inputs that come before its model is made, in the order
/// [`simulate_observed`] makes them: the output it records and its start in every form.
fn checked_start(
    params: &Params,
    initial: &Initial,
    t_span: (f64, f64),
    options: &SimulationOptions,
    formulation: Formulation,
) -> Result<(Output, StartState)> {
    params.validate()?;
    check_frame("output_frame", options.output_frame)?;
    if let Initial::State { frame, .. } = initial {
        check_frame("initial frame", *frame)?;
    }
    let output = match &options.t_eval {
        Some(times) => Output::Times(times.clone()),
        None => Output::Steps,
    };
    // The span first, since the start time enters the frame conversions.
    validate_problem(t_span, &[0.0; 12], &output)?;
    check_method(params, options.method, formulation, &options.forces)?;
    check_atol(options.atol.as_ref(), &formulation)?;
    for (index, event) in options.events.iter().enumerate() {
        event.check(index)?;
    }
    check_output_size(options)?;
    let t0 = t_span.0;
    let start = StartState::new(params, initial, t0)?;
    Ok((output, start))
}

/// A run of an ensemble that its lanes can integrate (RKN12 or DOP853, no dense output) in
/// the formulation `M`: its method, model, start, events and step control, checked as
/// [`simulate_observed`] checks them.
pub(crate) struct LaneRun<M> {
    /// [`Method::Rkn12`] or [`Method::Dop853`].
    pub(crate) method: Method,
    pub(crate) model: M,
    pub(crate) y0: FlatState,
    pub(crate) output: Output,
    pub(crate) events: Vec<Event<12>>,
    pub(crate) adaptive: AdaptiveOptions<12>,
}

/// A [`LaneRun`] of one of the formulations.
pub(crate) enum AnyLaneRun {
    Relative(LaneRun<Relative>),
}

/// The run for lanes, `None` if lanes cannot integrate it (it then runs alone), or the
/// error [`simulate_observed`] would give for it.
pub(crate) fn lane_run(
    params: &Params,
    initial: &Initial,
    t_span: (f64, f64),
    options: &SimulationOptions,
    formulation: Formulation,
) -> Result<Option<AnyLaneRun>> {
    let method = options
        .method
        .resolved_with(params, &formulation, &options.forces);
    if options.dense || !matches!(method, Method::Rkn12 | Method::Dop853) {
        return Ok(None);
    }
    let (output, start) = checked_start(params, initial, t_span, options, formulation)?;
    fn laned<M: DefaultTolerances + Model + Clone + Send + Sync + 'static>(
        method: Method,
        model: M,
        y0: FlatState,
        output: Output,
        options: &SimulationOptions,
        formulation: &Formulation,
    ) -> Result<LaneRun<M>> {
        let events = ode_events(&model, options);
        let adaptive = adaptive_options(&model, y0, options, formulation, method)?;
        Ok(LaneRun {
            method,
            model,
            y0,
            output,
            events,
            adaptive,
        })
    }
    Ok(Some(match formulation {
        Formulation::Relative => {
            let model = Relative::new(*params).with_forces(options.forces.clone());
            let y0 = start.relative.to_flat();
            AnyLaneRun::Relative(laned(method, model, y0, output, options, &formulation)?)
        }
        // The other formulations' runs go alone: each laned formulation adds its integrators'
        // lane code for both lane counts and three instruction sets to the compilation
        // (docs/DESIGN.md, "The physics layer").
        Formulation::Inertial | Formulation::Rotating | Formulation::Deviation(_) => {
            return Ok(None);
        }
    }))
}

/// The trajectory of a [`LaneRun`] from its solution.
pub(crate) fn lane_trajectory<M: Model>(
    run: &LaneRun<M>,
    solution: Solution<12>,
    options: &SimulationOptions,
) -> Result<Trajectory> {
    Ok(trajectory(&run.model, solution, options.output_frame)?.0)
}

/// The step observer that shows a run's steps to `observer`, after telling it the start
/// `(t0, y0)` of the run of `model`.
pub(crate) fn mapped_observer<'o, M: Model>(
    model: &'o M,
    t0: f64,
    y0: &FlatState,
    observer: &'o mut dyn RunObserver,
) -> Mapped<'o, M> {
    observer.start(t0, &model.relative_state(t0, y0), model.extension(t0, y0));
    Mapped { model, observer }
}

/// The integrator's events of the satellite events of `options`, for `model`.
fn ode_events<M: Model + Clone + Send + Sync + 'static>(
    model: &M,
    options: &SimulationOptions,
) -> Vec<Event<12>> {
    options
        .events
        .iter()
        .map(|e| e.ode_event(model.clone(), options.output_frame))
        .collect()
}

/// The largest `h mu/m_red` of DOP853's steps in a simulation with friction (whatever
/// [`SimulationOptions::max_step`]): below it DOP853's error estimate sees the error of an
/// overdamped friction mode, which at larger steps (still below the method's stability
/// limit on the real axis, 6.4) it underestimates. The figures that chose the value are in
/// BENCHMARKS.md ("What the fixes of issue 20 (items 2 and 4) change, measured").
pub const DOP853_FRICTION_STEP: f64 = 3.0;

/// The adaptive step control of `options` for `model` from `y0` under `method`: the
/// tolerances with each formulation's defaults, checked, and for DOP853 with friction steps
/// of at most [`DOP853_FRICTION_STEP`] `m_red/mu`.
fn adaptive_options<M: DefaultTolerances>(
    model: &M,
    y0: FlatState,
    options: &SimulationOptions,
    formulation: &Formulation,
    method: Method,
) -> Result<AdaptiveOptions<12>> {
    let rtol = options.rtol.unwrap_or(DEFAULT_RTOL);
    let defaults = model.default_atol(rtol, &y0);
    let atol = match options.atol {
        None => defaults,
        Some(given) => Tolerance::PerComponent(given.over(defaults.components(), formulation)),
    };
    // The given values are finite (checked up front): a tolerance that is not comes from a
    // default, whose cause is named.
    check_default_atol(model, rtol, formulation, &atol, &y0)?;
    let params = model.params();
    let friction_step = DOP853_FRICTION_STEP * params.reduced_mass() / params.mu;
    let max_step = match (method, options.max_step) {
        (Method::Dop853, given) if params.mu > 0.0 && friction_step.is_finite() => {
            Some(given.map_or(friction_step, |h| h.min(friction_step)))
        }
        (_, given) => given,
    };
    Ok(AdaptiveOptions {
        rtol: Tolerance::Scalar(rtol),
        atol,
        first_step: options.first_step,
        max_step,
        max_steps: options.max_steps,
        dense: options.dense,
        controller: None,
        differences: if rtol.is_finite() && rtol >= f64::EPSILON {
            model.separation_tolerance(rtol, &y0)
        } else {
            // A bad rtol is reported as such by the integrator.
            DifferenceTolerance::NONE
        },
    })
}

/// Refuses a simulation whose output would exceed [`SimulationOptions::max_output_points`]:
/// `t_eval`'s length, or `max_steps + 1` with output at every step.
pub(crate) fn check_output_size(options: &SimulationOptions) -> Result<()> {
    let limit = options.max_output_points;
    let (name, points) = match &options.t_eval {
        Some(times) => ("t_eval", times.len()),
        None => ("max_steps", options.max_steps.saturating_add(1)),
    };
    if points <= limit {
        return Ok(());
    }
    let bytes = points as f64 * OUTPUT_POINT_BYTES as f64;
    let rule = if name == "t_eval" {
        format!(
            "has {points} times, whose output would take {bytes:.3e} bytes ({OUTPUT_POINT_BYTES} \
             per point), above max_output_points = {limit}: ask for fewer output times, or raise \
             max_output_points"
        )
    } else {
        format!(
            "= {} with output at every step could return up to {points} points ({bytes:.3e} \
             bytes, {OUTPUT_POINT_BYTES} per point), above max_output_points = {limit}: lower \
             max_steps, give t_eval, or raise max_output_points",
            options.max_steps
        )
    };
    Err(Error::InvalidSetting { name, rule })
}

/// The stability limits of `w dt` of the fixed-step methods on an undamped oscillation of
/// rate `w` (the imaginary axis): RK4's is `2 sqrt(2)` (2.8 here, a hair inside), Störmer's
/// from its documentation where it is known.
fn stability_limit(method: Method) -> Option<(&'static str, f64, f64)> {
    match method {
        Method::Rk4 { dt } => Some(("RK4", dt, 2.8)),
        Method::Stormer { dt, order } => {
            let limit = match order {
                2 => 2.0,
                8 => 0.4,
                10 => 0.2,
                12 => 0.1,
                _ => return None,
            };
            Some(("Störmer's method", dt, limit))
        }
        Method::Dopri5 | Method::Dop853 | Method::Rkn12 | Method::Auto => None,
    }
}

/// The motion's fastest rate, rad/s: the extension's `sqrt(k/m_red + 3 n^2)` (`n` the orbital
/// rate at the start), the roll's `2 n`, or the friction's `mu/m_red` if larger.
fn fastest_rate(params: &Params, start: &RelativeState) -> f64 {
    let r = start.com.norm();
    let n2 = params.gm / (r * r * r);
    let m_red = params.reduced_mass();
    (params.k / m_red + 3.0 * n2)
        .sqrt()
        .max(2.0 * n2.sqrt())
        .max(params.mu / m_red)
}

/// A fixed-step run that failed (non-finite state, or the separation collapsed) with a step
/// beyond its method's stability limit for the motion's fastest rate: the real cause is the
/// step, and the status says so, with a step that would do.
fn diagnose_fixed_step(
    params: &Params,
    start: &RelativeState,
    options: &SimulationOptions,
    status: &mut Status,
) {
    let Some((method, dt, limit)) = stability_limit(options.method) else {
        return;
    };
    let t = match status {
        Status::Failed(Failure::NonFinite { t } | Failure::InvalidState { t, .. }) => *t,
        _ => return,
    };
    let rate = fastest_rate(params, start);
    if rate.is_finite() && rate * dt > limit {
        *status = Status::Failed(Failure::UnstableStep {
            t,
            method,
            dt,
            rate,
            stable_dt: limit / rate,
        });
    }
}

/// The initial state in both inertial forms, validated.
struct StartState {
    inertial: State,
    relative: RelativeState,
}

impl StartState {
    fn new(params: &Params, initial: &Initial, t0: f64) -> Result<Self> {
        let start = Self::converted(params, initial, t0)?;
        start.check_magnitudes(matches!(initial, Initial::Relative(_)))?;
        Ok(start)
    }

    /// Refuses a start with a position or velocity whose square overflows the range of
    /// doubles (a component near `1.3e154` or more, or a rotating frame's transport velocity
    /// that overflows): neither the equations of motion, nor the state's scale, nor the
    /// trajectory's derived quantities are finite there.
    /// The blocks of the form given are checked first, so that the error names one of them.
    fn check_magnitudes(&self, relative_first: bool) -> Result<()> {
        let s = &self.inertial;
        let r = &self.relative;
        let inertial = [("r1", s.r1), ("r2", s.r2), ("v1", s.v1), ("v2", s.v2)];
        let relative = [
            ("com", r.com),
            ("separation", r.separation_vector),
            ("com_velocity", r.com_velocity),
            ("separation_velocity", r.separation_velocity),
        ];
        let (first, second) = if relative_first {
            (relative, inertial)
        } else {
            (inertial, relative)
        };
        for (name, v) in first.into_iter().chain(second) {
            if !v.norm_squared().is_finite() {
                let largest = v.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
                return Err(Error::InvalidState {
                    name: name.into(),
                    rule: format!(
                        "its magnitude (a component of {largest:?} in the inertial frame) \
                         overflows the range of doubles when squared, so neither the equations \
                         of motion nor the state's scale (from which the default atol comes) \
                         are finite; use units in which the state's squares are finite"
                    ),
                });
            }
        }
        Ok(())
    }

    fn converted(params: &Params, initial: &Initial, t0: f64) -> Result<Self> {
        match initial {
            Initial::State { frame, state } => {
                state.validate(params)?;
                let inertial = match frame {
                    Frame::Inertial => *state,
                    Frame::Rotating { omega } => rotating_to_inertial(state, *omega, t0),
                };
                Ok(Self {
                    inertial,
                    relative: RelativeState::from_state(params, &inertial),
                })
            }
            Initial::Relative(relative) => {
                let y = relative.to_flat();
                let names = ["com", "separation", "com_velocity", "separation_velocity"];
                if let Some(i) = y.iter().position(|v| !v.is_finite()) {
                    return Err(Error::InvalidState {
                        name: names[i / 3].to_string(),
                        rule: format!("component {} is {:?}, must be a finite number", i % 3, y[i]),
                    });
                }
                let inertial = relative.to_state(params);
                if relative.separation_vector.norm_squared() == 0.0 {
                    return Err(Error::InvalidState {
                        name: "separation".into(),
                        rule: "is zero; the spring's direction is undefined at zero separation"
                            .into(),
                    });
                }
                // Only the surface remains to check: the absolute positions may round a tiny
                // separation to zero, which the relative formulation does not mind.
                for (name, r) in [("r1", inertial.r1), ("r2", inertial.r2)] {
                    let radius = r.norm();
                    if radius <= params.planet_radius {
                        return Err(Error::InvalidState {
                            name: name.into(),
                            rule: format!(
                                "|{name}| = {radius:?} m is not above the planet's surface (radius {:?} m)",
                                params.planet_radius
                            ),
                        });
                    }
                }
                Ok(Self {
                    inertial,
                    relative: *relative,
                })
            }
        }
    }
}

fn check_frame(name: &'static str, frame: Frame) -> Result<()> {
    match frame {
        Frame::Rotating { omega } if !omega.is_finite() => Err(Error::InvalidSetting {
            name,
            rule: format!("the frame's rate omega must be finite; got {omega:?}"),
        }),
        _ => Ok(()),
    }
}

fn rotating_rate(initial: &Initial, options: &SimulationOptions) -> Result<f64> {
    let omega = match (options.rotating_omega, options.output_frame, initial) {
        (Some(omega), _, _) => omega,
        (None, Frame::Rotating { omega }, _) => omega,
        (
            None,
            _,
            Initial::State {
                frame: Frame::Rotating { omega },
                ..
            },
        ) => *omega,
        _ => {
            return Err(Error::InvalidSetting {
                name: "rotating_omega",
                rule: "the rotating formulation needs its frame's rate: set it, or give the \
                       initial state or the output in a rotating frame"
                    .into(),
            });
        }
    };
    if !omega.is_finite() {
        return Err(Error::InvalidSetting {
            name: "rotating_omega",
            rule: format!("must be finite; got {omega:?}"),
        });
    }
    Ok(omega)
}

/// Störmer's method and RKN12 integrate `q'' = a(t, q)`: friction and the rotating frame's
/// Coriolis force make the accelerations depend on the velocities.
pub(crate) fn check_method(
    params: &Params,
    method: Method,
    formulation: Formulation,
    forces: &AddedForces,
) -> Result<()> {
    let name = match method {
        Method::Stormer { .. } => "Störmer's method",
        Method::Rkn12 => "RKN12",
        _ => return Ok(()),
    };
    let Some(reason) = velocity_dependence(params, &formulation, forces) else {
        return Ok(());
    };
    Err(Error::InvalidSetting {
        name: "method",
        rule: format!(
            "{name} needs accelerations that do not depend on the velocities, and {reason} \
             makes them; use Dop853 or Dopri5"
        ),
    })
}

#[allow(clippy::too_many_arguments)] // the pieces of one simulation, passed on once
fn run<M>(
    model: M,
    (formulation, rotating_omega): (Formulation, f64),
    y0: FlatState,
    t_span: (f64, f64),
    output: &Output,
    options: &SimulationOptions,
    hook: &mut Hook<'_>,
    observer: Option<&mut dyn RunObserver>,
) -> Result<Trajectory>
where
    M: DefaultTolerances + Clone + Send + Sync + 'static,
{
    let events = ode_events(&model, options);
    let solution = match observer {
        None => solve(
            &model,
            y0,
            t_span,
            output,
            options,
            &formulation,
            &events,
            hook,
            &mut NoObserver,
        )?,
        Some(observer) => {
            let mut mapped = mapped_observer(&model, t_span.0, &y0, observer);
            solve(
                &model,
                y0,
                t_span,
                output,
                options,
                &formulation,
                &events,
                hook,
                &mut mapped,
            )?
        }
    };
    let (mut trajectory, dense) = trajectory(&model, solution, options.output_frame)?;
    if let Some(dense) = dense {
        trajectory.dense = Some(DenseTrajectory::new(
            *model.params(),
            formulation,
            rotating_omega,
            options.output_frame,
            dense,
        )?);
    }
    Ok(trajectory)
}

/// Integrates `model` with the method of `options`, showing its steps to `observer`.
#[allow(clippy::too_many_arguments)] // the pieces of one simulation, passed on once
fn solve<M, O>(
    model: &M,
    y0: FlatState,
    t_span: (f64, f64),
    output: &Output,
    options: &SimulationOptions,
    formulation: &Formulation,
    events: &[Event<12>],
    hook: &mut Hook<'_>,
    observer: &mut O,
) -> Result<Solution<12>>
where
    M: DefaultTolerances,
    O: StepObserver<12> + ?Sized,
{
    let method = options
        .method
        .resolved_with(model.params(), formulation, &options.forces);
    Ok(match method {
        Method::Dopri5 | Method::Dop853 | Method::Rkn12 | Method::Auto => {
            let adaptive = adaptive_options(model, y0, options, formulation, method)?;
            match method {
                Method::Dopri5 => Dopri5::new(adaptive)
                    .solve_observed(model, t_span, y0, output, events, hook, observer)?,
                Method::Dop853 => Dop853::new(adaptive)
                    .solve_observed(model, t_span, y0, output, events, hook, observer)?,
                _ => Rkn12::new(adaptive)
                    .solve_observed(model, t_span, y0, output, events, hook, observer)?,
            }
        }
        Method::Rk4 { dt } => {
            check_fixed_step(options)?;
            Rk4 {
                dt,
                max_steps: options.max_steps,
                dense: options.dense,
            }
            .solve_observed(model, t_span, y0, output, events, hook, observer)?
        }
        Method::Stormer { dt, order } => {
            check_fixed_step(options)?;
            Stormer {
                dt,
                order,
                max_steps: options.max_steps,
                dense: options.dense,
            }
            .solve_observed(model, t_span, y0, output, events, hook, observer)?
        }
    })
}

/// Refuses the settings of `options` that break a rule whatever the run (the span, the output
/// times and frame, the method's settings), so that many runs sharing them can be refused
/// once; what depends on a run's parameters, start or formulation is checked by its own
/// simulation.
pub(crate) fn check_shared_settings(t_span: (f64, f64), options: &SimulationOptions) -> Result<()> {
    check_frame("output_frame", options.output_frame)?;
    for (index, event) in options.events.iter().enumerate() {
        event.check(index)?;
    }
    let output = match &options.t_eval {
        Some(times) => Output::Times(times.clone()),
        None => Output::Steps,
    };
    validate_problem(t_span, &[0.0; 12], &output)?;
    check_atol(options.atol.as_ref(), &options.formulation)?;
    match options.method {
        Method::Dopri5 | Method::Dop853 | Method::Rkn12 | Method::Auto => {
            // The defaults are not negative: the given values are what is checked.
            let atol = options
                .atol
                .map_or([0.0; 12], |a| a.over([0.0; 12], &options.formulation));
            AdaptiveOptions {
                rtol: Tolerance::Scalar(options.rtol.unwrap_or(DEFAULT_RTOL)),
                atol: Tolerance::PerComponent(atol),
                first_step: options.first_step,
                max_step: options.max_step,
                max_steps: options.max_steps,
                dense: false,
                controller: None,
                differences: DifferenceTolerance::NONE,
            }
            .validated(t_span.1 - t_span.0)?;
        }
        Method::Rk4 { dt } => {
            check_fixed_step(options)?;
            if !(dt.is_finite() && dt > 0.0) {
                return Err(Error::InvalidSetting {
                    name: "dt",
                    rule: format!("must be positive and finite; got {dt:e}"),
                });
            }
            check_max_steps(options.max_steps)?;
        }
        Method::Stormer { dt, order } => {
            check_fixed_step(options)?;
            validate_multistep("Störmer's method", dt, order, options.max_steps)?;
        }
    }
    Ok(())
}

/// Given absolute tolerances must be finite and not negative; the error names the block (by
/// `formulation`'s [`Formulation::state_blocks`]) or the component.
fn check_atol(atol: Option<&AbsoluteTolerance>, formulation: &Formulation) -> Result<()> {
    let blocks = formulation.state_blocks();
    let bad = |v: f64| !(v.is_finite() && v >= 0.0);
    let found = match atol {
        None => None,
        Some(AbsoluteTolerance::Scalar(v)) => bad(*v).then(|| format!("{v:e}")),
        Some(AbsoluteTolerance::Blocks(values)) => {
            values.iter().zip(blocks).find_map(|(v, name)| {
                v.filter(|&v| bad(v))
                    .map(|v| format!("{v:e} for block {name}"))
            })
        }
        Some(AbsoluteTolerance::Components(values)) => values
            .iter()
            .enumerate()
            .find(|(_, v)| bad(**v))
            .map(|(i, v)| format!("{v:e} for component {i} (block {})", blocks[i / 3])),
    };
    match found {
        None => Ok(()),
        Some(what) => Err(Error::InvalidSetting {
            name: "atol",
            rule: format!("must be finite and not negative; got {what}"),
        }),
    }
}

/// A default absolute tolerance that is not finite is not a bad setting (the user set none):
/// it is the state's scale, from which it comes, that overflows. Names the input that makes
/// it overflow: a block of the start whose square overflows, a centre of mass at the
/// planet's centre (where the orbital rate is infinite), or a rate of the spring or the
/// friction that overflows (masses too small for `k` or `mu`).
fn check_default_atol<M: DefaultTolerances>(
    model: &M,
    rtol: f64,
    formulation: &Formulation,
    atol: &Tolerance<12>,
    y0: &FlatState,
) -> Result<()> {
    // A bad rtol is reported as such by the integrator.
    if !(rtol.is_finite() && rtol >= f64::EPSILON)
        || atol.components().iter().all(|a| a.is_finite())
    {
        return Ok(());
    }
    let blocks = match formulation {
        Formulation::Relative | Formulation::Deviation(_) => {
            ["com", "separation", "com_velocity", "separation_velocity"]
        }
        Formulation::Inertial | Formulation::Rotating => ["r1", "r2", "v1", "v2"],
    };
    let scales = model.state_scales(y0);
    let advice = "the default atol is rtol times the state's scale; give `atol` explicitly";
    if let Some(b) = (0..4).find(|&b| !norm3(y0, 3 * b).is_finite()) {
        let largest = y0[3 * b..3 * b + 3]
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        return Err(Error::InvalidState {
            name: blocks[b].to_string(),
            rule: format!(
                "its size overflows the range of doubles when squared (a component of \
                 {largest:?}), so the state's scale is not finite ({advice}, and use units \
                 in which the state's squares are finite)"
            ),
        });
    }
    let p = model.params();
    let m_red = p.reduced_mass();
    if blocks[0] == "com" && norm3(y0, 0) == 0.0 {
        return Err(Error::InvalidState {
            name: blocks[0].to_string(),
            rule: format!(
                "is at the planet's centre, where the orbital rate sqrt(GM/r^3) and with it the \
                 state's scale (velocities) are infinite ({advice})"
            ),
        });
    }
    let (name, value, rule) = if !(p.k / m_red).sqrt().is_finite() {
        (
            "k",
            p.k,
            "the spring's rate sqrt(k/m_red) overflows the range of doubles (the masses are too \
             small for this stiffness), and with it the state's scale from which the default \
             atol comes",
        )
    } else if !(p.mu / m_red).is_finite() {
        (
            "mu",
            p.mu,
            "the friction's rate mu/m_red overflows the range of doubles (the masses are too \
             small for this friction), and with it the state's scale from which the default \
             atol comes",
        )
    } else {
        let i = scales.iter().position(|s| !s.is_finite()).unwrap_or(0);
        return Err(Error::InvalidState {
            name: blocks[i / 3].to_string(),
            rule: format!("its scale is {:?}, not finite ({advice})", scales[i]),
        });
    };
    Err(Error::InvalidParameter { name, value, rule })
}

/// The adaptive methods' settings are errors with a fixed-step method, not silently ignored.
fn check_fixed_step(options: &SimulationOptions) -> Result<()> {
    for (name, set) in [
        ("rtol", options.rtol.is_some()),
        ("atol", options.atol.is_some()),
        ("first_step", options.first_step.is_some()),
        ("max_step", options.max_step.is_some()),
    ] {
        if set {
            return Err(Error::InvalidSetting {
                name,
                rule: "applies to the adaptive methods only; Rk4 and Stormer take the fixed \
                       step dt and have no error control"
                    .into(),
            });
        }
    }
    Ok(())
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The trajectory from the solution, converted in place: the states become the output
/// frame's in the solution's own buffer after the relative states and extensions are taken
/// from them, so that no second copy of the states is ever held (peak memory is the
/// returned trajectory's, [`OUTPUT_POINT_BYTES`] per point). The derived quantities'
/// buffers are reserved fallibly: an allocation failure is an error, not an abort. Returns
/// the dense solution too, if the run kept one (cut where the trajectory is).
fn trajectory<M: Model>(
    model: &M,
    solution: Solution<12>,
    frame: Frame,
) -> Result<(Trajectory, Option<crate::ode::DenseSolution<12>>)> {
    let in_frame = |t: f64, y: &FlatState| output_state(model, frame, t, y);
    let Solution {
        mut t,
        mut y,
        mut status,
        stats,
        events: hits,
        t_final,
        y_final,
        mut dense,
        stiff_at,
    } = solution;
    // Output at every step grows by doubling: give back the slack first.
    t.shrink_to_fit();
    y.shrink_to_fit();
    let n = t.len();
    let mut relative: Vec<RelativeState> = Vec::new();
    let mut extension: Vec<f64> = Vec::new();
    if relative.try_reserve_exact(n).is_err() || extension.try_reserve_exact(n).is_err() {
        return Err(Error::OutOfMemory {
            what: "the trajectory's relative states and extensions",
            bytes: n.saturating_mul(std::mem::size_of::<RelativeState>() + 8),
        });
    }
    // A finite state can still be too large for its derived quantities (a blow-up to 1e284
    // m, whose square overflows): the trajectory ends at the last state whose every number
    // is finite, and the status says why.
    let mut cut = None;
    for (i, (&time, state)) in t.iter().zip(y.iter_mut()).enumerate() {
        let r = model.relative_state(time, state);
        let e = model.extension(time, state);
        let converted = in_frame(time, state);
        if !(all_finite(&r.to_flat()) && e.is_finite() && all_finite(&converted)) {
            cut = Some(i);
            break;
        }
        relative.push(r);
        extension.push(e);
        *state = converted;
    }
    // Events at or after the cut did not happen on the trajectory returned.
    let mut before_cut: Box<dyn Fn(f64) -> bool> = Box::new(|_| true);
    if let Some(i) = cut {
        let (start, end) = (t[0], t[i]);
        before_cut = if i == 0 {
            Box::new(|_| false)
        } else if end > start {
            Box::new(move |time| time < end)
        } else {
            Box::new(move |time| time > end)
        };
        t.truncate(i);
        y.truncate(i);
        if !matches!(status, Status::Failed(Failure::UnstableStep { .. })) {
            status = Status::Failed(Failure::InvalidState {
                t: end,
                reason: "the state's magnitudes left the range of doubles (their squares \
                         overflow), so its derived quantities are not finite"
                    .into(),
            });
        }
    }
    let events = hits
        .iter()
        .filter(|hit| before_cut(hit.t))
        .map(|hit| TrajectoryEvent {
            index: hit.index,
            name: hit.name.clone(),
            t: hit.t,
            y: in_frame(hit.t, &hit.y),
            relative: model.relative_state(hit.t, &hit.y),
        })
        .filter(|event| all_finite(&event.y) && all_finite(&event.relative.to_flat()))
        .collect();
    // The last state reached, in the output frame; if its derived quantities are not finite
    // (a blow-up past the last output point), the last output point instead.
    let (mut t_final, mut y_final, mut relative_final) = (
        t_final,
        in_frame(t_final, &y_final),
        model.relative_state(t_final, &y_final),
    );
    if cut.is_some() || !(all_finite(&y_final) && all_finite(&relative_final.to_flat())) {
        let Some(&last) = t.last() else {
            return Err(Error::InvalidState {
                name: "y0".into(),
                rule: "the motion left the range of doubles (the squares of its state overflow) \
                       before the first output time"
                    .into(),
            });
        };
        let i = t.len() - 1;
        (t_final, y_final, relative_final) = (last, y[i], relative[i]);
        if let Some(dense) = &mut dense {
            dense.end_at(t_final);
        }
    }
    let trajectory = Trajectory {
        t,
        y,
        relative,
        extension,
        t_final,
        y_final,
        relative_final,
        status,
        stats,
        events,
        dense: None,
        stiff_at,
    };
    Ok((trajectory, dense))
}
