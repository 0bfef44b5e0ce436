//! The continuous trajectory of a simulation (scipy's `dense_output=True`): the state, the
//! relative state, the extension and the attitude at any time of the run, from every step's
//! interpolant, in the simulation's output frame.

use crate::error::Result;
use crate::events::output_state;
use crate::model::attitude;
use crate::model::{Attitude, Deviation, Inertial, Model, Relative, RelativeState, Rotating};
use crate::ode::DenseSolution;
use crate::params::Params;
use crate::simulate::{Formulation, Frame};
use crate::state::FlatState;

/// The model a trajectory was integrated with, whatever its type.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum AnyModel {
    Relative(Relative),
    Inertial(Inertial),
    Rotating(Rotating),
    Deviation(Deviation),
}

impl AnyModel {
    /// The model of `formulation` with `params` (`omega`, rad/s, the rotating one's rate);
    /// an error for a deviation's reference that does not fit `params` ([`Deviation::new`]).
    pub(crate) fn new(params: Params, formulation: Formulation, omega: f64) -> Result<Self> {
        Ok(match formulation {
            Formulation::Relative => AnyModel::Relative(Relative::new(params)),
            Formulation::Inertial => AnyModel::Inertial(Inertial::new(params)),
            Formulation::Rotating => AnyModel::Rotating(Rotating::new(params, omega)),
            Formulation::Deviation(reference) => {
                AnyModel::Deviation(Deviation::new(params, &reference)?)
            }
        })
    }

    fn with<R>(&self, f: impl FnOnce(&dyn ModelView) -> R) -> R {
        match self {
            AnyModel::Relative(m) => f(m),
            AnyModel::Inertial(m) => f(m),
            AnyModel::Rotating(m) => f(m),
            AnyModel::Deviation(m) => f(m),
        }
    }
}

/// What the dense trajectory asks of a model, object-safe.
trait ModelView {
    fn output(&self, frame: Frame, t: f64, y: &FlatState) -> FlatState;
    fn relative(&self, t: f64, y: &FlatState) -> RelativeState;
    fn extension_at(&self, t: f64, y: &FlatState) -> f64;
}

impl<M: Model> ModelView for M {
    fn output(&self, frame: Frame, t: f64, y: &FlatState) -> FlatState {
        output_state(self, frame, t, y)
    }
    fn relative(&self, t: f64, y: &FlatState) -> RelativeState {
        self.relative_state(t, y)
    }
    fn extension_at(&self, t: f64, y: &FlatState) -> f64 {
        self.extension(t, y)
    }
}

/// A simulation's trajectory as a function of time over the span it covered (from the start
/// to its last state: the end of the span, a terminal event, or where it stopped), built from
/// every accepted step's interpolant: the values are those a `t_eval` output of the same run
/// gives at the same times, bit for bit, at the interpolant's accuracy (near the tolerance
/// asked). Every method returns `None` for a time outside the span covered (or NaN).
///
/// # Examples
/// ```
/// use springsat::{Initial, Params, SimulationOptions, radial, simulate};
///
/// let p = Params { k: 0.07, mu: 0.01, ..Params::default() };
/// let eq = radial(&p, 7_000_002.0)?;
/// let mut start = eq.relative_state();
/// start.separation_velocity.x += 1e-2; // the spring oscillates, m/s
/// let t_eval = vec![0.0, 123.4, 600.0];
/// let options = SimulationOptions::default().with_dense(true).with_t_eval(t_eval);
/// let run = simulate(&p, &Initial::Relative(start), (0.0, 600.0), &options)?;
/// let dense = run.dense.as_ref().expect("asked for");
/// assert_eq!(dense.span(), Some((0.0, 600.0)));
/// // At an output time, the dense trajectory gives the output's values, bit for bit.
/// assert_eq!(dense.state(123.4), Some(run.y[1]));
/// assert_eq!(dense.extension(123.4), Some(run.extension[1]));
/// // Anywhere else in the span too; outside it, nothing.
/// let a = dense.attitude(300.0).expect("in the span");
/// println!("at 300 s: extension {:.3e} m, pitch {:.3e} rad", a.extension, a.pitch);
/// assert_eq!(dense.state(601.0), None);
/// # Ok::<(), springsat::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DenseTrajectory {
    pub(crate) params: Params,
    pub(crate) formulation: Formulation,
    pub(crate) rotating_omega: f64,
    pub(crate) frame: Frame,
    pub(crate) model: AnyModel,
    pub(crate) solution: DenseSolution<12>,
}

impl DenseTrajectory {
    pub(crate) fn new(
        params: Params,
        formulation: Formulation,
        rotating_omega: f64,
        frame: Frame,
        solution: DenseSolution<12>,
    ) -> Result<Self> {
        Ok(Self {
            params,
            formulation,
            rotating_omega,
            frame,
            model: AnyModel::new(params, formulation, rotating_omega)?,
            solution,
        })
    }

    /// The span covered, `(start, end)` in the order of integration (s); `None` if the run
    /// took no step.
    pub fn span(&self) -> Option<(f64, f64)> {
        self.solution.span()
    }

    /// The formulation's own state at time `t` (s).
    fn model_state(&self, t: f64) -> Option<FlatState> {
        self.solution.evaluate(t)
    }

    /// The state `[r1, r2, v1, v2]` (m, m/s) in the output frame at time `t` (s).
    pub fn state(&self, t: f64) -> Option<FlatState> {
        let y = self.model_state(t)?;
        Some(self.model.with(|m| m.output(self.frame, t, &y)))
    }

    /// Centre of mass and separation (inertial frame) at time `t` (s), at the formulation's
    /// precision.
    pub fn relative(&self, t: f64) -> Option<RelativeState> {
        let y = self.model_state(t)?;
        Some(self.model.with(|m| m.relative(t, &y)))
    }

    /// The spring's extension `|d| - l` (m) at time `t` (s), at the formulation's precision.
    pub fn extension(&self, t: f64) -> Option<f64> {
        let y = self.model_state(t)?;
        Some(self.model.with(|m| m.extension_at(t, &y)))
    }

    /// Separation, extension, pitch and roll (and rates) at time `t` (s), as
    /// [`crate::Trajectory::attitudes`] gives them at output times.
    pub fn attitude(&self, t: f64) -> Option<Attitude> {
        let y = self.model_state(t)?;
        let (relative, extension) = self
            .model
            .with(|m| (m.relative(t, &y), m.extension_at(t, &y)));
        Some(Attitude {
            extension,
            ..attitude(&self.params, &relative)
        })
    }

    /// The parameters of the run.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The formulation integrated.
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// The rate of the rotating formulation's axes, rad/s (0 for the other formulations).
    pub fn rotating_omega(&self) -> f64 {
        self.rotating_omega
    }

    /// The output frame of [`DenseTrajectory::state`].
    pub fn frame(&self) -> Frame {
        self.frame
    }

    /// The continuous solution of the formulation's own state.
    pub fn solution(&self) -> &DenseSolution<12> {
        &self.solution
    }

    /// The dense trajectory of these parts (as [`DenseTrajectory::params`],
    /// [`DenseTrajectory::formulation`], ... return them), for storing and reloading one.
    ///
    /// Errors: `InvalidSetting` naming `reference` for a deviation's reference that does not
    /// fit `params` ([`Deviation::new`]).
    pub fn from_parts(
        params: Params,
        formulation: Formulation,
        rotating_omega: f64,
        frame: Frame,
        solution: DenseSolution<12>,
    ) -> Result<Self> {
        Self::new(params, formulation, rotating_omega, frame, solution)
    }
}
