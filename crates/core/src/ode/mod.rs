//! Integrators for any system of ordinary differential equations `y' = f(t, y)` of a fixed
//! dimension `N`, so that other tools can integrate their own models with them.
//!
//! - [`Rk4`]: the classical fixed-step method.
//! - [`Adams`]: Adams–Bashforth–Moulton of order 2 to 12 with a fixed step, two evaluations
//!   per step at any order, for any first-order system (friction included); not offered by
//!   `simulate`, where DOP853 is faster on the satellite.
//! - [`Stormer`]: Störmer's method of order 2 to 12 with a fixed step for `q'' = a(t, q)`,
//!   one evaluation per step: the cheapest per unit of accuracy for undamped oscillations.
//! - [`Dopri5`]: Dormand–Prince 5(4), adaptive, with per-component tolerances, a PI
//!   step-size controller, an automatic first step and its own dense output.
//! - [`Dop853`]: Dormand–Prince 8(5,3) with the same options and a seventh-order dense
//!   output: fewer steps at tight tolerances.
//! - [`Rkn12`]: Dormand, El-Mikkawy and Prince's Runge–Kutta–Nyström pair 12(10), adaptive,
//!   for `q'' = a(t, q)`: the least work per unit of accuracy for the satellite without
//!   friction.
//! - [`Event`]: zeros of a function of `(t, y)`, located on the dense output; terminal or not.
//! - [`Solution`]: the output states, the [`Status`] (finished, stopped by an event, or failed
//!   with a reason: a failure keeps everything computed before it), the [`Stats`], and on
//!   request a [`DenseSolution`] that can be evaluated anywhere in the span.
//!
//! Every method runs in one loop, the [`driver`]: a [`Stepper`] (the method's formulas: its
//! start, an attempted step with an optional error estimate, its acceptance, the interpolant
//! of the step taken) under a [`Control`] (adaptive, with the PI controller and the
//! tolerances, or the [`FixedGrid`] of a step `dt`, the same for every fixed-step method).
//! The driver owns everything else: validation, output, events, the dense solution, the
//! progress/interrupt hook ([`Progress`]), the step limit, finiteness,
//! [`OdeSystem::check_step`], and the count of evaluations (it wraps the system). A new
//! method is one `Stepper`, run by [`driver::solve`].
//!
//! Integration runs forward or backward in time (`t_span.1 < t_span.0`). The step loop
//! allocates nothing on the heap beyond appending to the output.
//!
//! ```
//! use springsat::ode::{Dopri5, Integrator, OdeSystem, Output};
//!
//! /// The harmonic oscillator x'' = -x.
//! struct Oscillator;
//! impl OdeSystem<2> for Oscillator {
//!     fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
//!         *dydt = [y[1], -y[0]];
//!     }
//! }
//!
//! let solver = Dopri5::with_tolerances(1e-10, 1e-12);
//! let solution = solver
//!     .solve(&Oscillator, (0.0, std::f64::consts::PI), [1.0, 0.0], &Output::Steps, &[])
//!     .unwrap();
//! let end = solution.y.last().unwrap();
//! assert!((end[0] + 1.0).abs() < 1e-8);
//! ```

pub(crate) mod dop853;
pub(crate) mod dopri5;
pub mod driver;
pub(crate) mod events;
mod multistep;
mod rk4;
mod rkn12;
pub(crate) mod settings;
mod solution;
mod stiffness;

pub use dop853::Dop853;
pub(crate) use dop853::Stages as Dop853Stages;
pub use dopri5::Dopri5;
pub use driver::{
    Control, ErrorWeights, FixedGrid, FixedStep, INTERRUPT_INTERVAL, NoProgress, Problem, Progress,
    Step, StepStart, Stepper,
};
pub use events::{
    Direction, EXTREMUM_EVALUATIONS, Event, EventFunction, EventFunctionFilter, StepView,
    sample_intervals,
};
pub(crate) use multistep::validate_multistep;
pub use multistep::{Adams, MAX_ORDER as MAX_MULTISTEP_ORDER, Stormer};
pub use rk4::Rk4;
pub use rkn12::Rkn12;
pub(crate) use rkn12::Stages as Rkn12Stages;
pub use settings::{AdaptiveOptions, DifferenceTolerance, Output, PiController, Tolerance};
pub use solution::{
    DenseSolution, EventHit, Failure, InterpolantKind, Solution, Stats, Status, message,
};

use crate::error::Result;

/// A system of `N` first-order ordinary differential equations `y' = f(t, y)`.
///
/// Implementations must not allocate in [`OdeSystem::rhs`]: the integrators call it in
/// their step loop.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, y)` into `dydt`.
    fn rhs(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]);

    /// Says why `y` is outside the system's domain (for example a singular configuration),
    /// or `Ok(())` if it is inside. The integrators call it on every accepted step and stop
    /// with a failure status carrying the message; the default accepts every state.
    fn check_state(&self, _t: f64, _y: &[f64; N]) -> std::result::Result<(), String> {
        Ok(())
    }

    /// Says why the step from `(t, y)` to `(t_new, y_new)` left the system's domain, for
    /// singularities that a step can jump over without ever landing on them (two points
    /// passing through each other). The integrators call it on every accepted step; the
    /// default checks only the new state with [`OdeSystem::check_state`].
    fn check_step(
        &self,
        _t: f64,
        _y: &[f64; N],
        t_new: f64,
        y_new: &[f64; N],
    ) -> std::result::Result<(), String> {
        self.check_state(t_new, y_new)
    }
}

/// An integration method for systems of dimension `N`.
pub trait Integrator<const N: usize> {
    /// Integrates `system` from `y0` at `t_span.0` to `t_span.1`, recording `output` and
    /// watching `events`, and asks `interrupt` about every 64 steps whether to stop (it should
    /// be cheap; returning `true` ends the integration with [`Failure::Interrupted`]).
    ///
    /// Returns an error only for invalid settings or inputs (naming which and why); an
    /// integration that cannot go on is a [`Solution`] whose status says why, holding every
    /// state computed before.
    ///
    /// # Errors
    /// - [`Error::InvalidSetting`](crate::Error::InvalidSetting) naming `t_span` (an end not
    ///   finite, or an empty span), `t_eval` (output times outside the span, or not strictly
    ///   monotonic in the direction of integration), or the method's setting that breaks its
    ///   rule (`dt`, `order`, `rtol`, `atol`, `first_step`, `max_step`, `max_steps`, the
    ///   controller's gains; `method` for a system the method cannot integrate).
    /// - [`Error::InvalidState`](crate::Error::InvalidState) naming `y0` when a component is
    ///   not finite or [`OdeSystem::check_state`] refuses it.
    fn solve_with_interrupt<S: OdeSystem<N> + ?Sized>(
        &self,
        system: &S,
        t_span: (f64, f64),
        y0: [f64; N],
        output: &Output,
        events: &[Event<N>],
        interrupt: &mut dyn FnMut() -> bool,
    ) -> Result<Solution<N>>;

    /// [`Integrator::solve_with_interrupt`], with `progress` in place of the interrupt: it
    /// is told `(|t - t0|, |t_end - t0|)` every [`INTERRUPT_INTERVAL`] attempts and once at
    /// the end, and [`std::ops::ControlFlow::Break`] stops the integration with
    /// [`Failure::Interrupted`].
    ///
    /// # Errors
    /// Those of [`Integrator::solve_with_interrupt`].
    fn solve_with_progress<S: OdeSystem<N> + ?Sized>(
        &self,
        system: &S,
        t_span: (f64, f64),
        y0: [f64; N],
        output: &Output,
        events: &[Event<N>],
        progress: &dyn Progress,
    ) -> Result<Solution<N>>;

    /// [`Integrator::solve_with_interrupt`] without interruption.
    ///
    /// # Examples
    /// ```
    /// use springsat::Error;
    /// use springsat::ode::{Integrator, OdeSystem, Output, Rk4};
    ///
    /// struct Growth;
    /// impl OdeSystem<1> for Growth {
    ///     fn rhs(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
    ///         dydt[0] = y[0];
    ///     }
    /// }
    ///
    /// let solution = Rk4::new(0.01).solve(&Growth, (0.0, 1.0), [1.0], &Output::Steps, &[])?;
    /// assert!(solution.status.is_success());
    /// assert!((solution.y_final[0] - std::f64::consts::E).abs() < 1e-9);
    ///
    /// // A step that is not positive is an error naming it.
    /// let refused = Rk4::new(0.0).solve(&Growth, (0.0, 1.0), [1.0], &Output::Steps, &[]);
    /// assert!(matches!(refused, Err(Error::InvalidSetting { name: "dt", .. })));
    /// # Ok::<(), Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of [`Integrator::solve_with_interrupt`].
    fn solve<S: OdeSystem<N> + ?Sized>(
        &self,
        system: &S,
        t_span: (f64, f64),
        y0: [f64; N],
        output: &Output,
        events: &[Event<N>],
    ) -> Result<Solution<N>> {
        self.solve_with_interrupt(system, t_span, y0, output, events, &mut || false)
    }
}
