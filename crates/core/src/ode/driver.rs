//! The one integration loop behind every method: a [`Stepper`] (the method's formulas) under
//! a step control ([`Control`]: adaptive, or a fixed grid), with everything else in one place.
//!
//! The driver validates the problem (`t_span`, `y0`, the output grid, the control's
//! settings), records the output ([`Output`]: every step, or given times on each step's
//! interpolant), locates events, keeps the dense solution, tells the one progress/interrupt
//! hook ([`Progress`]) how far it is every [`INTERRUPT_INTERVAL`] attempts, stops at the
//! step limit, refuses non-finite states, calls [`OdeSystem::check_step`] on every accepted
//! step, stops when the output cannot grow, and counts the evaluations of the right-hand
//! side by wrapping the system (a stepper never counts). A stepper only computes: its
//! start, one attempted step, its acceptance, and the interpolant of the step it just took.
//!
//! The calling order of one step is fixed here: [`Stepper::attempt`], then (if the control
//! accepts the step and the system its new state) [`Stepper::interpolant`] when the
//! recording needs one, then [`Stepper::accept`]. A rejected attempt is followed by another
//! attempt from the same state with a shorter step.

pub(crate) mod lanes;

use std::cell::Cell;
use std::ops::ControlFlow;

use super::OdeSystem;
use super::events::{Event, NoObserver, Recorder, StepObserver, StepView};
use super::settings::{
    AdaptiveOptions, DifferenceTolerance, Output, PiController, check_max_steps, validate_start,
};
use super::solution::{Failure, InterpolantKind, Solution, Stats, Status};
use crate::error::{Error, Result};

/// How often (in step attempts) the driver asks whether to stop.
pub const INTERRUPT_INTERVAL: usize = 64;

/// The one progress/interrupt hook of a run, shared by threads: the driver calls
/// [`Progress::report`] every [`INTERRUPT_INTERVAL`] step attempts with `done = |t - t0|`
/// and `total = |t_end - t0|` (s), and once when the run ends with the time reached;
/// [`ControlFlow::Break`] stops the run with [`Failure::Interrupted`] and what it computed
/// so far (the final call's answer is ignored). An ensemble calls it with the runs done and
/// the runs in all. It should be cheap.
///
/// Any `Fn(f64, f64) -> ControlFlow<()> + Sync` closure is a `Progress`; [`NoProgress`]
/// never stops.
pub trait Progress: Sync {
    /// Learns that `done` of `total` is done; `Break` asks to stop.
    fn report(&self, done: f64, total: f64) -> ControlFlow<()>;
}

impl<F: Fn(f64, f64) -> ControlFlow<()> + Sync + ?Sized> Progress for F {
    fn report(&self, done: f64, total: f64) -> ControlFlow<()> {
        self(done, total)
    }
}

/// The [`Progress`] that never stops a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn report(&self, _: f64, _: f64) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// The driver's hook as one run sees it (not shared, so it may hold an `FnMut`): called as
/// [`Progress::report`] is.
pub(crate) type Hook<'a> = dyn FnMut(f64, f64) -> ControlFlow<()> + 'a;

/// The hook of a [`Progress`].
pub(crate) fn progress_hook(progress: &dyn Progress) -> impl FnMut(f64, f64) -> ControlFlow<()> {
    move |done, total| progress.report(done, total)
}

/// The hook of an interrupt closure (`true` stops), which ignores the progress.
pub(crate) fn interrupt_hook(
    interrupt: &mut dyn FnMut() -> bool,
) -> impl FnMut(f64, f64) -> ControlFlow<()> {
    move |_, _| {
        if interrupt() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// One integration method's formulas, for systems of dimension `N`, driven by [`solve`] (or
/// by the integrators of this module, which are each one `Stepper`).
///
/// A stepper owns what its method carries from step to step (the derivative at the current
/// state, a summation carry, a multistep history); the driver owns the time and the state.
/// Every evaluation of the system goes through the `system` argument, which the driver
/// counts. A stepper must not allocate.
pub trait Stepper<const N: usize> {
    /// The interpolation formula of the interpolants [`Stepper::interpolant`] returns.
    const INTERPOLATION: InterpolantKind;

    /// The power of `h` in the leading term of the error estimate that
    /// [`Stepper::attempt`] returns (5 for Dormand–Prince 5(4)); 0 for a method without an
    /// estimate, which only a fixed grid can drive.
    const ERROR_ORDER: u32 = 0;

    /// The step-size controller's gains when the user sets none.
    fn default_controller() -> PiController {
        PiController::for_order(Self::ERROR_ORDER.max(1))
    }

    /// Refuses settings of the method itself that cannot work for dimension `N` (an order
    /// out of range, an odd dimension for a second-order method), naming the setting. Called
    /// before anything is evaluated; the default accepts everything.
    fn check(&self) -> Result<()> {
        Ok(())
    }

    /// Begins the integration at `start` (the system's derivative there included); may
    /// evaluate the system (a multistep method computes its first steps here) and refuse a
    /// system the method cannot integrate.
    fn start<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        start: StepStart<'_, N>,
    ) -> Result<()>;

    /// Attempts `step` from the state `y` at `step.t`, writing the new state into `y_new`,
    /// and returns the RMS norm of its error estimate weighted by the tolerances given at the
    /// start (1 is the tolerance; `None` for a method without an estimate). A non-finite
    /// attempt must show in `y_new` or in a norm that is not finite.
    fn attempt<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &mut [f64; N],
    ) -> Option<f64>;

    /// Whether the attempt just made is finite (its new state and whatever else the method
    /// carries on); the default checks the new state.
    fn is_finite(&self, y_new: &[f64; N]) -> bool {
        all_finite(y_new)
    }

    /// The interpolant of the step just attempted, from `y` to `y_new` (called at most once
    /// per accepted step, before [`Stepper::accept`]).
    fn interpolant<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &[f64; N],
    ) -> StepView<'_, N>;

    /// Makes the attempted step the current one: the next attempt starts from `y_new` at
    /// `step.t_new`.
    fn accept<S: OdeSystem<N> + ?Sized>(&mut self, system: &S, step: Step, y_new: &[f64; N]);

    /// The time (the start of a step) from which the method found its steps limited by its
    /// stability rather than by its accuracy, if it did ([`super::Solution::stiff_at`]);
    /// the default never does.
    fn stiff_at(&self) -> Option<f64> {
        None
    }
}

/// One step as the driver attempts it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Its start (time units).
    pub t: f64,
    /// Its signed length (time units).
    pub h: f64,
    /// Its end: `t + h`, except the last step's, which is exactly the span's end.
    pub t_new: f64,
    /// Whether it is the last step of the span (if accepted).
    pub last: bool,
    /// Its index: the number of steps accepted before it.
    pub index: usize,
}

/// Where an integration begins, as a [`Stepper`] is given it.
#[derive(Debug, Clone, Copy)]
pub struct StepStart<'a, const N: usize> {
    /// The start time.
    pub t0: f64,
    /// The initial state.
    pub y0: &'a [f64; N],
    /// The system's derivative at `(t0, y0)`.
    pub f0: &'a [f64; N],
    /// The fixed grid of the steps, under a fixed-step control.
    pub grid: Option<&'a FixedGrid>,
    /// The tolerances per component, under the adaptive control.
    pub weights: Option<&'a ErrorWeights<N>>,
}

/// The step control of an integration.
#[derive(Debug, Clone, Copy)]
pub enum Control<'a, const N: usize> {
    /// Error-controlled steps: the tolerances, the PI controller, the first step of Hairer,
    /// Nørsett and Wanner, `max_step`, `max_steps` and `dense` of these options.
    Adaptive(&'a AdaptiveOptions<N>),
    /// Steps on the [`FixedGrid`] of a step `dt`.
    Fixed(FixedStep),
}

/// The settings of a fixed-step integration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct FixedStep {
    /// The longest step (time units, positive; the sign follows the span): see
    /// [`FixedGrid`] for the steps taken.
    pub dt: f64,
    /// The most steps before the integration stops with a failure.
    pub max_steps: usize,
    /// Whether the solution carries a [`super::DenseSolution`].
    pub dense: bool,
}

impl FixedStep {
    /// The step `dt` (time units, positive) with the step limit `max_steps`, without dense
    /// output (set [`FixedStep::dense`] for it). A struct literal cannot build it outside
    /// this crate, so that later fields are no breaking change.
    pub const fn new(dt: f64, max_steps: usize) -> Self {
        Self {
            dt,
            max_steps,
            dense: false,
        }
    }
}

/// The steps of every fixed-step method: the span divided into `n` equal steps of at most
/// `dt`, `n = ceil(|t_end - t0| / dt)` (at least 1), where a span that exceeds a whole
/// number of steps only by rounding (by less than 4 ulps of the quotient) counts as that
/// whole number. Step `i` ends at `t0 + i h` with `h = (t_end - t0) / n` (computed from
/// `t0`, so that rounding does not accumulate), the last exactly at `t_end`. A span that is
/// a multiple of `dt` is therefore stepped by exactly `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedGrid {
    t0: f64,
    t_end: f64,
    h: f64,
    steps: usize,
}

impl FixedGrid {
    /// The grid of step `dt` (positive) over `(t0, t_end)`.
    pub fn new((t0, t_end): (f64, f64), dt: f64) -> Self {
        let whole = ((t_end - t0).abs() / dt * (1.0 - 4.0 * f64::EPSILON)).ceil();
        let steps = if whole >= 1.0 { whole } else { 1.0 };
        Self {
            t0,
            t_end,
            h: (t_end - t0) / steps,
            // Saturating: a grid of more steps than a usize counts is stopped by the step
            // limit long before its end.
            steps: steps as usize,
        }
    }

    /// The number of steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The end of step `i` (`time(0)` is the start, `time(steps())` the end of the span).
    #[inline]
    pub fn time(&self, i: usize) -> f64 {
        if i >= self.steps {
            self.t_end
        } else {
            self.t0 + i as f64 * self.h
        }
    }
}

/// The tolerances per component, from which each step's error weights are made, and the
/// differences of components controlled beside them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ErrorWeights<const N: usize> {
    /// Relative tolerance of each component (dimensionless).
    pub rtol: [f64; N],
    /// Absolute tolerance of each component (its units).
    pub atol: [f64; N],
    /// The differences of components controlled too ([`DifferenceTolerance`]).
    pub differences: DifferenceTolerance<N>,
}

impl<const N: usize> ErrorWeights<N> {
    /// The weights of the tolerances `rtol` and `atol` per component, without differences.
    pub const fn new(rtol: [f64; N], atol: [f64; N]) -> Self {
        Self {
            rtol,
            atol,
            differences: DifferenceTolerance::NONE,
        }
    }

    /// The scale of component `i`'s error over a step from `y` to `y_new`:
    /// `atol + rtol max(|y|, |y_new|)`.
    #[inline(always)]
    pub fn scale(&self, i: usize, y: &[f64; N], y_new: &[f64; N]) -> f64 {
        self.atol[i] + self.rtol[i] * y[i].abs().max(y_new[i].abs())
    }

    /// The RMS norm of `error` weighted by [`ErrorWeights::scale`] (see [`weighted`] for a
    /// zero scale), or, if larger, the RMS norm of the errors of the
    /// [`ErrorWeights::differences`] weighted by theirs.
    pub fn norm(&self, error: &[f64; N], y: &[f64; N], y_new: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for (i, &error) in error.iter().enumerate() {
            let e = weighted(error, self.scale(i, y, y_new));
            sum += e * e;
        }
        let components = (sum / N as f64).sqrt();
        let differences = &self.differences;
        if differences.is_empty() {
            return components;
        }
        let mut sum = 0.0;
        for k in 0..differences.len() {
            let (i, j) = differences.pair(k);
            let e = weighted(error[i] - error[j], differences.scale(k, y, y_new));
            sum += e * e;
        }
        components.max((sum / differences.len() as f64).sqrt())
    }
}

/// `error / scale`, with a zero scale (`atol = 0` and a component that is exactly zero)
/// defined: an error of zero there counts as zero (the component is exact), any other as
/// infinite (no step meets a zero tolerance, so the step is rejected and shortened).
#[inline(always)]
pub fn weighted(error: f64, scale: f64) -> f64 {
    if scale > 0.0 {
        error / scale
    } else if error == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// `y + increment` with Kahan's compensated summation: `carry` is what earlier sums lost to
/// rounding; returns the sum and what this one lost. Over millions of steps the rounding of
/// the state then stays at a few ulps instead of growing as the square root of the steps.
#[inline(always)]
pub fn compensated_sum(y: f64, increment: f64, carry: f64) -> (f64, f64) {
    let corrected = increment + carry;
    let sum = y + corrected;
    (sum, corrected - (sum - y))
}

/// Whether every value is finite, without a branch or a dependent chain per value (a
/// per-value test cost a tenth of a Störmer step). A double is infinite or NaN exactly when
/// its exponent field is all ones, and adding one unit of the exponent to that field then
/// carries into the sign bit; an OR over the values (associative, so it vectorises) keeps
/// any such carry.
#[inline(always)]
pub fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    const ONE_UNIT: u64 = 1 << 52;
    let carries = values
        .iter()
        .fold(0u64, |any, v| any | ((v.to_bits() & EXPONENT) + ONE_UNIT));
    carries >> 63 == 0
}

/// The system with its evaluations counted: what the driver gives the stepper.
struct Counted<'a, S: ?Sized> {
    system: &'a S,
    evaluations: Cell<usize>,
}

impl<const N: usize, S: OdeSystem<N> + ?Sized> OdeSystem<N> for Counted<'_, S> {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]) {
        self.evaluations.set(self.evaluations.get() + 1);
        self.system.rhs(t, y, dydt);
    }

    fn check_state(&self, t: f64, y: &[f64; N]) -> std::result::Result<(), String> {
        self.system.check_state(t, y)
    }

    #[inline]
    fn check_step(
        &self,
        t: f64,
        y: &[f64; N],
        t_new: f64,
        y_new: &[f64; N],
    ) -> std::result::Result<(), String> {
        self.system.check_step(t, y, t_new, y_new)
    }
}

/// An initial value problem: the system, the span, the initial state, what to record and
/// the events to watch.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a, S: ?Sized, const N: usize> {
    /// The system.
    pub system: &'a S,
    /// `(t0, t_end)` (time units); `t_end < t0` integrates backward.
    pub t_span: (f64, f64),
    /// The state at `t0`.
    pub y0: [f64; N],
    /// The states to record.
    pub output: &'a Output,
    /// The events to locate.
    pub events: &'a [Event<N>],
}

/// Integrates `problem` with `stepper` under `control`, asking `interrupt` every
/// [`INTERRUPT_INTERVAL`] attempts whether to stop: the contract of
/// [`super::Integrator::solve_with_interrupt`], for any method written as a [`Stepper`].
///
/// # Errors
/// Those of [`super::Integrator::solve_with_interrupt`], and what the stepper's own check
/// refuses (its settings, or a system it cannot integrate).
pub fn solve<const N: usize, P, S>(
    stepper: &mut P,
    control: Control<'_, N>,
    problem: &Problem<'_, S, N>,
    interrupt: &mut dyn FnMut() -> bool,
) -> Result<Solution<N>>
where
    P: Stepper<N>,
    S: OdeSystem<N> + ?Sized,
{
    drive(
        stepper,
        control,
        problem,
        &mut interrupt_hook(interrupt),
        &mut NoObserver,
    )
}

/// [`solve`] telling `progress` the time covered and the span (`(|t - t0|, |t_end - t0|)`)
/// every [`INTERRUPT_INTERVAL`] attempts and at the end: the contract of
/// [`super::Integrator::solve_with_progress`], for any method written as a [`Stepper`].
///
/// # Errors
/// Those of [`solve`].
pub fn solve_with_progress<const N: usize, P, S>(
    stepper: &mut P,
    control: Control<'_, N>,
    problem: &Problem<'_, S, N>,
    progress: &dyn Progress,
) -> Result<Solution<N>>
where
    P: Stepper<N>,
    S: OdeSystem<N> + ?Sized,
{
    drive(
        stepper,
        control,
        problem,
        &mut progress_hook(progress),
        &mut NoObserver,
    )
}

/// The step control's part of the loop, chosen at compile time.
trait StepSizes<const N: usize> {
    /// The step from `t` (`index` steps accepted so far), or the status that ends the
    /// integration before it.
    fn next(&mut self, t: f64, index: usize) -> std::result::Result<Step, Status>;

    /// Whether the attempt with error estimate `error` is accepted; `finite` says whether
    /// it is finite. `Err` ends the integration.
    fn judge(
        &mut self,
        step: &Step,
        error: Option<f64>,
        finite: impl FnOnce() -> bool,
    ) -> std::result::Result<bool, Status>;

    /// After an accepted step (before the next `next`).
    fn accepted(&mut self, error: Option<f64>);
}

/// The adaptive control: Hairer, Nørsett and Wanner's PI step-size control.
struct Adaptive {
    controller: PiController,
    t_end: f64,
    direction: f64,
    max_step: f64,
    /// The unsigned step to attempt next.
    h: f64,
    previous_error: f64,
    after_rejection: bool,
    last_error_finite: bool,
}

impl<const N: usize> StepSizes<N> for Adaptive {
    #[inline(always)]
    fn next(&mut self, t: f64, index: usize) -> std::result::Result<Step, Status> {
        // Below this, t + h rounds to a time too close to t for the step to mean anything.
        let least_step = (16.0 * f64::EPSILON * t.abs()).max(f64::MIN_POSITIVE);
        if self.h < least_step {
            return Err(Status::Failed(if self.last_error_finite {
                Failure::StepSizeTooSmall {
                    t,
                    h: self.direction * self.h,
                }
            } else {
                Failure::NonFinite { t }
            }));
        }
        let remaining = (self.t_end - t).abs();
        // Stretch the step to the end rather than leave a sliver for the last one.
        let last = 1.01 * self.h >= remaining;
        if last {
            self.h = remaining;
        }
        let t_new = if last {
            self.t_end
        } else {
            t + self.direction * self.h
        };
        // The step is the difference of the two times, which is exact once |h| <= |t|
        // (Sterbenz's lemma): the state then advances by exactly the time that passes. With
        // `h` itself, the rounding of `t + h` (up to half an ulp of `t` per step) would
        // accumulate into a lag of the time behind the state, a random walk of about
        // sqrt(steps) ulps of `t`, or a drift when the steps are all alike (`max_step`).
        Ok(Step {
            t,
            h: t_new - t,
            t_new,
            last,
            index,
        })
    }

    #[inline(always)]
    fn judge(
        &mut self,
        _step: &Step,
        error: Option<f64>,
        finite: impl FnOnce() -> bool,
    ) -> std::result::Result<bool, Status> {
        let error = error.unwrap_or(f64::NAN);
        // `error <= 1` is false for NaN: a non-finite step is rejected and retried shorter.
        if error <= 1.0 {
            return Ok(true);
        }
        self.after_rejection = true;
        // What the failure will say if the step cannot shrink further: the state or its
        // derivative not finite, or (finite, with an error beyond any step, such as a zero
        // tolerance's) a step too small.
        self.last_error_finite = finite();
        self.h *= self.controller.rejected_factor(error);
        Ok(false)
    }

    #[inline(always)]
    fn accepted(&mut self, error: Option<f64>) {
        let error = error.unwrap_or(f64::NAN);
        let factor =
            self.controller
                .accepted_factor(error, self.previous_error, self.after_rejection);
        self.previous_error = error.max(1e-4);
        self.after_rejection = false;
        self.last_error_finite = true;
        self.h = (self.h * factor).min(self.max_step);
    }
}

impl<const N: usize> StepSizes<N> for FixedGrid {
    #[inline(always)]
    fn next(&mut self, t: f64, index: usize) -> std::result::Result<Step, Status> {
        let last = index + 1 >= self.steps;
        let t_new = self.time(index + 1);
        Ok(Step {
            t,
            h: t_new - t,
            t_new,
            last,
            index,
        })
    }

    #[inline(always)]
    fn judge(
        &mut self,
        step: &Step,
        _error: Option<f64>,
        finite: impl FnOnce() -> bool,
    ) -> std::result::Result<bool, Status> {
        if finite() {
            Ok(true)
        } else {
            Err(Status::Failed(Failure::NonFinite { t: step.t }))
        }
    }

    #[inline(always)]
    fn accepted(&mut self, _error: Option<f64>) {}
}

/// A first step for a method whose error behaves as `h^order`, after Hairer, Nørsett and
/// Wanner (Solving ODEs I, II.4): a step that makes the Euler step's error about 1 percent of
/// the tolerance, estimated from `f` at the start and after a trial step, with RMS norms (as
/// scipy's `solve_ivp`; Hairer's codes use Euclidean ones). Returns the step (positive, time
/// units).
fn initial_step<const N: usize, S: OdeSystem<N> + ?Sized>(
    system: &S,
    start: &StepStart<'_, N>,
    direction: f64,
    order: u32,
    max_step: f64,
) -> f64 {
    let (t0, y0, f0) = (start.t0, start.y0, start.f0);
    let Some(weights) = start.weights else {
        return max_step;
    };
    let weighted_rms = |v: &[f64; N]| {
        let mut sum = 0.0;
        for i in 0..N {
            let scale = weights.atol[i] + weights.rtol[i] * y0[i].abs();
            let e = weighted(v[i], scale);
            sum += e * e;
        }
        (sum / N as f64).sqrt()
    };
    let size = weighted_rms(y0);
    let slope = weighted_rms(f0);
    // A zero weight (atol = 0 on a zero component with a nonzero slope) makes the slope
    // infinite and the ratio zero: no estimate then, the fallback step.
    let ratio = size / slope;
    let mut h0 = if size < 1e-5 || slope < 1e-5 || !(ratio.is_finite() && ratio > 0.0) {
        1e-6
    } else {
        0.01 * ratio
    };
    h0 = h0.min(max_step);
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] = y0[i] + direction * h0 * f0[i];
    }
    let mut f1 = [0.0; N];
    system.rhs(t0 + direction * h0, &y1, &mut f1);
    let mut change = [0.0; N];
    for i in 0..N {
        change[i] = f1[i] - f0[i];
    }
    let curvature = weighted_rms(&change) / h0;
    let largest = slope.max(curvature);
    let h1 = if !largest.is_finite() {
        h0
    } else if largest <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / largest).powf(1.0 / f64::from(order))
    };
    (100.0 * h0).min(h1).min(max_step)
}

/// [`solve`], showing every accepted step to `observer`.
pub(crate) fn drive<const N: usize, P, S, O>(
    stepper: &mut P,
    control: Control<'_, N>,
    problem: &Problem<'_, S, N>,
    hook: &mut Hook<'_>,
    observer: &mut O,
) -> Result<Solution<N>>
where
    P: Stepper<N>,
    S: OdeSystem<N> + ?Sized,
    O: StepObserver<N> + ?Sized,
{
    let Problem {
        system,
        t_span,
        y0,
        output,
        events,
    } = *problem;
    validate_start(system, t_span, &y0, output)?;
    let (t0, t_end) = t_span;
    let system = Counted {
        system,
        evaluations: Cell::new(0),
    };
    match control {
        Control::Adaptive(options) => {
            match begin_adaptive(
                stepper, options, &system, t_span, &y0, output, events, observer,
            )? {
                Begun::Ended(solution) => Ok(solution),
                Begun::Running(mut sizes, mut recorder) => {
                    let (status, stats) = run(
                        stepper,
                        &system,
                        &mut sizes,
                        &mut recorder,
                        (t0, y0, (t_end - t0).abs()),
                        options.max_steps,
                        hook,
                    );
                    let ended = (status, stats, stepper.stiff_at());
                    Ok(finish(recorder, ended, &system, hook, t_span))
                }
            }
        }
        Control::Fixed(fixed) => {
            if !(fixed.dt.is_finite() && fixed.dt > 0.0) {
                return Err(Error::InvalidSetting {
                    name: "dt",
                    rule: format!("must be positive and finite; got {:e}", fixed.dt),
                });
            }
            check_max_steps(fixed.max_steps)?;
            stepper.check()?;
            let mut grid = FixedGrid::new(t_span, fixed.dt);
            let mut f0 = [0.0; N];
            system.rhs(t0, &y0, &mut f0);
            stepper.start(
                &system,
                StepStart {
                    t0,
                    y0: &y0,
                    f0: &f0,
                    grid: Some(&grid),
                    weights: None,
                },
            )?;
            let mut recorder = Recorder::new(
                output,
                events,
                t_span,
                &y0,
                fixed.dense.then_some(P::INTERPOLATION),
                observer,
            );
            let (status, stats) = run(
                stepper,
                &system,
                &mut grid,
                &mut recorder,
                (t0, y0, (t_end - t0).abs()),
                fixed.max_steps,
                hook,
            );
            let ended = (status, stats, stepper.stiff_at());
            Ok(finish(recorder, ended, &system, hook, t_span))
        }
    }
}

/// How the start of an adaptive integration ended: already (the derivative at the start is not
/// finite), or with the step control and the recorder of the steps to come.
#[allow(clippy::large_enum_variant)] // made and taken apart once per run
enum Begun<'a, const N: usize, O: StepObserver<N> + ?Sized> {
    Ended(Solution<N>),
    Running(Adaptive, Recorder<'a, N, O>),
}

/// The start of an adaptive integration of `system` from `(t_span.0, y0)` under `options`:
/// the settings checked, the recorder made, `f(t0, y0)`, the first step, and
/// [`Stepper::start`].
#[allow(clippy::too_many_arguments)] // the problem's parts, borrowed by the recorder
fn begin_adaptive<'a, const N: usize, P, S, O>(
    stepper: &mut P,
    options: &AdaptiveOptions<N>,
    system: &Counted<'_, S>,
    t_span: (f64, f64),
    y0: &[f64; N],
    output: &'a Output,
    events: &'a [Event<N>],
    observer: &'a mut O,
) -> Result<Begun<'a, N, O>>
where
    P: Stepper<N>,
    S: OdeSystem<N> + ?Sized,
    O: StepObserver<N> + ?Sized,
{
    let (t0, t_end) = t_span;
    let (rtol, atol) = options.validated(t_end - t0)?;
    if P::ERROR_ORDER == 0 {
        return Err(Error::InvalidSetting {
            name: "method",
            rule: "a method without an error estimate needs a fixed step dt".into(),
        });
    }
    stepper.check()?;
    let weights = ErrorWeights {
        rtol,
        atol,
        differences: options.differences,
    };
    let direction = (t_end - t0).signum();
    let span = (t_end - t0).abs();
    let max_step = options.max_step.unwrap_or(f64::INFINITY).min(span);
    let recorder = Recorder::new(
        output,
        events,
        t_span,
        y0,
        options.dense.then_some(P::INTERPOLATION),
        observer,
    );
    let mut f0 = [0.0; N];
    system.rhs(t0, y0, &mut f0);
    if !all_finite(&f0) {
        let stats = Stats {
            rhs_evaluations: system.evaluations.get(),
            ..Stats::default()
        };
        let status = Status::Failed(Failure::NonFinite { t: t0 });
        return Ok(Begun::Ended(recorder.finish(status, stats)));
    }
    let start = StepStart {
        t0,
        y0,
        f0: &f0,
        grid: None,
        weights: Some(&weights),
    };
    let h = match options.first_step {
        Some(h) => h.abs().min(max_step),
        None => initial_step(system, &start, direction, P::ERROR_ORDER, max_step),
    };
    stepper.start(system, start)?;
    let sizes = Adaptive {
        controller: options.controller.unwrap_or_else(P::default_controller),
        t_end,
        direction,
        max_step,
        h,
        previous_error: 1e-4,
        after_rejection: false,
        last_error_finite: true,
    };
    Ok(Begun::Running(sizes, recorder))
}

/// The solution, with the evaluations counted, the steps of `status` and the time from which
/// the stepper found the run stiff ([`Stepper::stiff_at`]), after telling `hook` the time
/// reached.
fn finish<const N: usize, S: ?Sized, O: StepObserver<N> + ?Sized>(
    recorder: Recorder<'_, N, O>,
    (status, steps, stiff_at): (Status, Stats, Option<f64>),
    system: &Counted<'_, S>,
    hook: &mut Hook<'_>,
    (t0, t_end): (f64, f64),
) -> Solution<N> {
    let stats = Stats {
        rhs_evaluations: system.evaluations.get(),
        ..steps
    };
    let mut solution = recorder.finish(status, stats);
    solution.stiff_at = stiff_at;
    // The run is over: its answer changes nothing.
    let _ = hook((solution.t_final - t0).abs(), (t_end - t0).abs());
    solution
}

/// What the driver keeps of one run between attempts: the steps counted, the time and the
/// state reached, the span covered so far measured from `t0`, and the step limit.
struct Progression<const N: usize> {
    stats: Stats,
    t: f64,
    y: [f64; N],
    t0: f64,
    total: f64,
    max_steps: usize,
}

impl<const N: usize> Progression<N> {
    fn new((t0, y0, total): (f64, [f64; N], f64), max_steps: usize) -> Self {
        Self {
            stats: Stats::default(),
            t: t0,
            y: y0,
            t0,
            total,
            max_steps,
        }
    }

    /// The part of one step before the attempt: the hook every [`INTERRUPT_INTERVAL`]
    /// attempts, the output's memory, the step limit, and the step the control proposes;
    /// `Err` is how the run ends instead.
    #[inline(always)]
    fn propose<C, O>(
        &mut self,
        sizes: &mut C,
        recorder: &Recorder<'_, N, O>,
        hook: &mut Hook<'_>,
    ) -> std::result::Result<Step, Status>
    where
        C: StepSizes<N>,
        O: StepObserver<N> + ?Sized,
    {
        let (t, stats) = (self.t, &self.stats);
        let attempts = stats.accepted_steps + stats.rejected_steps;
        if attempts.is_multiple_of(INTERRUPT_INTERVAL)
            && hook((t - self.t0).abs(), self.total).is_break()
        {
            return Err(Status::Failed(Failure::Interrupted { t }));
        }
        if let Some(points) = recorder.out_of_memory() {
            return Err(Status::Failed(Failure::OutOfMemory { t, points }));
        }
        if stats.accepted_steps >= self.max_steps {
            return Err(Status::Failed(Failure::MaxSteps {
                t,
                steps: stats.accepted_steps,
            }));
        }
        sizes.next(t, stats.accepted_steps)
    }

    /// The part of one step after the attempt `step` from `self.y` to `y_new` with error
    /// `error`: [`Progression::judge`], then [`Progression::record`] with the interpolant
    /// built when needed. `Some` is how the run ends; `None` goes on (after an accepted or a
    /// rejected attempt).
    #[allow(clippy::too_many_arguments)] // the parts of one step, each owned elsewhere
    #[inline(always)]
    fn conclude<P, S, C, O>(
        &mut self,
        stepper: &mut P,
        system: &Counted<'_, S>,
        sizes: &mut C,
        recorder: &mut Recorder<'_, N, O>,
        step: Step,
        error: Option<f64>,
        y_new: &[f64; N],
    ) -> Option<Status>
    where
        P: Stepper<N>,
        S: OdeSystem<N> + ?Sized,
        C: StepSizes<N>,
        O: StepObserver<N> + ?Sized,
    {
        match self.judge(stepper, system, sizes, recorder, step, error, y_new) {
            Judged::Rejected => None,
            Judged::Ended(status) => Some(status),
            Judged::Accepted { interpolant } => self.record(
                stepper,
                system,
                sizes,
                recorder,
                step,
                error,
                y_new,
                interpolant,
            ),
        }
    }

    /// The first part of [`Progression::conclude`]: the control's judgement of the attempt,
    /// [`OdeSystem::check_step`], and whether the recording needs the step's interpolant.
    #[allow(clippy::too_many_arguments)] // the parts of one step, each owned elsewhere
    #[inline(always)]
    fn judge<P, S, C, O>(
        &mut self,
        stepper: &P,
        system: &Counted<'_, S>,
        sizes: &mut C,
        recorder: &mut Recorder<'_, N, O>,
        step: Step,
        error: Option<f64>,
        y_new: &[f64; N],
    ) -> Judged
    where
        P: Stepper<N>,
        S: OdeSystem<N> + ?Sized,
        C: StepSizes<N>,
        O: StepObserver<N> + ?Sized,
    {
        match sizes.judge(&step, error, || stepper.is_finite(y_new)) {
            Ok(true) => {}
            Ok(false) => {
                self.stats.rejected_steps += 1;
                return Judged::Rejected;
            }
            Err(status) => return Judged::Ended(status),
        }
        let t = self.t;
        if let Err(reason) = system.check_step(t, &self.y, step.t_new, y_new) {
            return Judged::Ended(Status::Failed(Failure::InvalidState { t, reason }));
        }
        self.stats.accepted_steps += 1;
        Judged::Accepted {
            interpolant: recorder.needs_interpolant_for(step.t_new, y_new),
        }
    }

    /// The second part of [`Progression::conclude`], for an accepted step: the recording
    /// (with [`Stepper::interpolant`] if `interpolant`), the control's and the stepper's
    /// acceptance. `Some` is how the run ends.
    #[allow(clippy::too_many_arguments)] // the parts of one step, each owned elsewhere
    #[inline(always)]
    fn record<P, S, C, O>(
        &mut self,
        stepper: &mut P,
        system: &Counted<'_, S>,
        sizes: &mut C,
        recorder: &mut Recorder<'_, N, O>,
        step: Step,
        error: Option<f64>,
        y_new: &[f64; N],
        interpolant: bool,
    ) -> Option<Status>
    where
        P: Stepper<N>,
        S: OdeSystem<N> + ?Sized,
        C: StepSizes<N>,
        O: StepObserver<N> + ?Sized,
    {
        if interpolant {
            let interpolant = stepper.interpolant(system, step, &self.y, y_new);
            if let Some((index, t_event)) = recorder.step(&interpolant, step.t_new, y_new) {
                return Some(Status::Event { index, t: t_event });
            }
        } else {
            recorder.push_step(step.t_new, y_new);
        }
        sizes.accepted(error);
        stepper.accept(system, step, y_new);
        self.t = step.t_new;
        self.y = *y_new;
        step.last.then_some(Status::Finished)
    }
}

/// What [`Progression::judge`] made of an attempt.
enum Judged {
    /// Rejected: the next attempt starts from the same state.
    Rejected,
    /// The run ends here.
    Ended(Status),
    /// Accepted; the recording needs the step's interpolant, or not.
    Accepted { interpolant: bool },
}

/// The step loop: returns how the integration ended and the steps it took.
#[inline(always)]
fn run<const N: usize, P, S, C, O>(
    stepper: &mut P,
    system: &Counted<'_, S>,
    sizes: &mut C,
    recorder: &mut Recorder<'_, N, O>,
    start: (f64, [f64; N], f64),
    max_steps: usize,
    hook: &mut Hook<'_>,
) -> (Status, Stats)
where
    P: Stepper<N>,
    S: OdeSystem<N> + ?Sized,
    C: StepSizes<N>,
    O: StepObserver<N> + ?Sized,
{
    let mut run = Progression::new(start, max_steps);
    let mut y_new = [0.0; N];
    let status = loop {
        let step = match run.propose(sizes, recorder, hook) {
            Ok(step) => step,
            Err(status) => break status,
        };
        let error = stepper.attempt(system, step, &run.y, &mut y_new);
        if let Some(status) = run.conclude(stepper, system, sizes, recorder, step, error, &y_new) {
            break status;
        }
    };
    (status, run.stats)
}

/// `solve_observed` (the driver with an observer, as `simulate` calls it) and the
/// [`super::Integrator`] impl of an integrator of this module whose `parts(&self)` returns its
/// stepper and its control: `driven_method!(adaptive Dopri5, Stages)` for an adaptive method
/// `Dopri5<N> { options }` run by the stepper `Stages<N>` (with its constructors),
/// `driven_method!(Rk4)` for a fixed-step method.
macro_rules! driven_method {
    (adaptive $method:ident, $stepper:ident) => {
        impl<const N: usize> $method<N> {
            /// The integrator with these options.
            pub fn new(options: $crate::ode::AdaptiveOptions<N>) -> Self {
                Self { options }
            }

            /// The integrator with tolerances `rtol` (dimensionless) and `atol` (units of
            /// `y`), other options at their defaults.
            pub fn with_tolerances(
                rtol: impl Into<$crate::ode::Tolerance<N>>,
                atol: impl Into<$crate::ode::Tolerance<N>>,
            ) -> Self {
                Self::new($crate::ode::AdaptiveOptions::with_tolerances(rtol, atol))
            }

            fn parts(&self) -> ($stepper<N>, $crate::ode::Control<'_, N>) {
                ($stepper::new(), $crate::ode::Control::Adaptive(&self.options))
            }


            /// [`Integrator::solve_with_interrupt`], showing every accepted step to
            /// `observer`.
            #[allow(clippy::too_many_arguments)] // the integration's inputs, and its observer
            pub(crate) fn solve_observed<S, O>(
                &self,
                system: &S,
                t_span: (f64, f64),
                y0: [f64; N],
                output: &$crate::ode::Output,
                events: &[$crate::ode::Event<N>],
                hook: &mut $crate::ode::driver::Hook<'_>,
                observer: &mut O,
            ) -> $crate::error::Result<$crate::ode::Solution<N>>
            where
                S: $crate::ode::OdeSystem<N> + ?Sized,
                O: $crate::ode::events::StepObserver<N> + ?Sized,
            {
                let (mut stepper, control) = self.parts();
                let problem = $crate::ode::driver::Problem {
                    system,
                    t_span,
                    y0,
                    output,
                    events,
                };
                $crate::ode::driver::drive(&mut stepper, control, &problem, hook, observer)
            }
        }

        $crate::ode::driver::driven_method!(@integrator $method<N>);
    };
    ($method:ident) => {
        impl $method {
            /// [`Integrator::solve_with_interrupt`], showing every accepted step to
            /// `observer`.
            #[allow(clippy::too_many_arguments)] // the integration's inputs, and its observer
            pub(crate) fn solve_observed<const N: usize, S, O>(
                &self,
                system: &S,
                t_span: (f64, f64),
                y0: [f64; N],
                output: &$crate::ode::Output,
                events: &[$crate::ode::Event<N>],
                hook: &mut $crate::ode::driver::Hook<'_>,
                observer: &mut O,
            ) -> $crate::error::Result<$crate::ode::Solution<N>>
            where
                S: $crate::ode::OdeSystem<N> + ?Sized,
                O: $crate::ode::events::StepObserver<N> + ?Sized,
            {
                let (mut stepper, control) = self.parts::<N>();
                let problem = $crate::ode::driver::Problem {
                    system,
                    t_span,
                    y0,
                    output,
                    events,
                };
                $crate::ode::driver::drive(&mut stepper, control, &problem, hook, observer)
            }
        }

        $crate::ode::driver::driven_method!(@integrator $method);
    };
    (@integrator $ty:ty) => {
        impl<const N: usize> $crate::ode::Integrator<N> for $ty {
            fn solve_with_interrupt<S: $crate::ode::OdeSystem<N> + ?Sized>(
                &self,
                system: &S,
                t_span: (f64, f64),
                y0: [f64; N],
                output: &$crate::ode::Output,
                events: &[$crate::ode::Event<N>],
                interrupt: &mut dyn FnMut() -> bool,
            ) -> $crate::error::Result<$crate::ode::Solution<N>> {
                self.solve_observed(
                    system,
                    t_span,
                    y0,
                    output,
                    events,
                    &mut $crate::ode::driver::interrupt_hook(interrupt),
                    &mut $crate::ode::events::NoObserver,
                )
            }

            fn solve_with_progress<S: $crate::ode::OdeSystem<N> + ?Sized>(
                &self,
                system: &S,
                t_span: (f64, f64),
                y0: [f64; N],
                output: &$crate::ode::Output,
                events: &[$crate::ode::Event<N>],
                progress: &dyn $crate::ode::Progress,
            ) -> $crate::error::Result<$crate::ode::Solution<N>> {
                self.solve_observed(
                    system,
                    t_span,
                    y0,
                    output,
                    events,
                    &mut $crate::ode::driver::progress_hook(progress),
                    &mut $crate::ode::events::NoObserver,
                )
            }
        }
    };
}
pub(crate) use driven_method;
