//! The step loop shared by the embedded Runge–Kutta pairs: error control, step-size
//! control, the first step, output, events and failures.

use super::OdeSystem;
use super::events::{Event, Recorder, StepObserver};
use super::settings::{AdaptiveOptions, Output, PiController, validate_start};
use super::solution::{Failure, InterpolantKind, Solution, Stats, Status, StepInterpolant};
use crate::error::Result;

/// The constructors and the [`super::Integrator`] impl of an adaptive method `$method<N>`
/// (a struct with one field, `options: AdaptiveOptions<N>`) driven by the pair `$pair<N>`
/// (which has `fn new() -> Self`): the same for every embedded pair.
macro_rules! adaptive_method {
    ($method:ident, $pair:ident) => {
        impl<const N: usize> $method<N> {
            /// The integrator with these options.
            pub fn new(options: AdaptiveOptions<N>) -> Self {
                Self { options }
            }

            /// The integrator with tolerances `rtol` (dimensionless) and `atol` (units of
            /// `y`), other options at their defaults.
            pub fn with_tolerances(
                rtol: impl Into<Tolerance<N>>,
                atol: impl Into<Tolerance<N>>,
            ) -> Self {
                Self::new(AdaptiveOptions::with_tolerances(rtol, atol))
            }

            /// [`Integrator::solve_with_interrupt`], showing every accepted step to
            /// `observer`.
            #[allow(clippy::too_many_arguments)] // the integration's inputs, and its observer
            pub(crate) fn solve_observed<S, O>(
                &self,
                system: &S,
                t_span: (f64, f64),
                y0: [f64; N],
                output: &Output,
                events: &[Event<N>],
                interrupt: &mut dyn FnMut() -> bool,
                observer: &mut O,
            ) -> Result<Solution<N>>
            where
                S: OdeSystem<N> + ?Sized,
                O: super::events::StepObserver<N> + ?Sized,
            {
                let mut pair = $pair::<N>::new();
                integrate(
                    &mut pair,
                    &self.options,
                    system,
                    t_span,
                    y0,
                    output,
                    events,
                    interrupt,
                    observer,
                )
            }
        }

        impl<const N: usize> Integrator<N> for $method<N> {
            fn solve_with_interrupt<S: OdeSystem<N> + ?Sized>(
                &self,
                system: &S,
                t_span: (f64, f64),
                y0: [f64; N],
                output: &Output,
                events: &[Event<N>],
                interrupt: &mut dyn FnMut() -> bool,
            ) -> Result<Solution<N>> {
                self.solve_observed(
                    system,
                    t_span,
                    y0,
                    output,
                    events,
                    interrupt,
                    &mut super::events::NoObserver,
                )
            }
        }
    };
}
pub(crate) use adaptive_method;

/// How often (in step attempts) the step loop asks whether to stop.
pub(crate) const INTERRUPT_INTERVAL: usize = 64;

/// One embedded Runge–Kutta pair: a step with its error estimate, and its interpolant.
/// `K` is the number of coefficient vectors of one step's interpolant.
pub(crate) trait EmbeddedPair<const N: usize, const K: usize> {
    /// The power of `h` in the error estimate (order of the lower-order solution + 1).
    const ERROR_ORDER: u32;
    /// Right-hand side evaluations per attempt, the first stage being reused.
    const EVALUATIONS_PER_ATTEMPT: usize;
    /// Extra evaluations to build one step's interpolant.
    const EVALUATIONS_PER_INTERPOLANT: usize;
    /// The interpolation formula.
    const KIND: InterpolantKind;

    /// The step-size controller's gains when the user sets none.
    fn default_controller() -> PiController {
        PiController::for_order(Self::ERROR_ORDER)
    }

    /// Attempts the step from `(t, y)` of signed length `h`, where `f = f(t, y)`. Writes the
    /// new state, summed with compensation (`carry` holds the low-order part of `y` lost to
    /// rounding so far; the new one goes to `carry_new`), and `f(t + h, y_new)`, and returns the RMS norm of the error estimate
    /// weighted by `atol + rtol max(|y|, |y_new|)` (1 is the tolerance; NaN if not finite).
    #[allow(clippy::too_many_arguments)]
    fn attempt<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        y: &[f64; N],
        f: &[f64; N],
        h: f64,
        carry: &[f64; N],
        y_new: &mut [f64; N],
        carry_new: &mut [f64; N],
        f_new: &mut [f64; N],
        tolerances: &Weights<N>,
    ) -> f64;

    /// The interpolant of the step last attempted, once accepted (some methods need more
    /// evaluations of the system for it).
    #[allow(clippy::too_many_arguments)]
    fn interpolant<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        y: &[f64; N],
        y_new: &[f64; N],
        f: &[f64; N],
        f_new: &[f64; N],
    ) -> StepInterpolant<N, K>;
}

/// `y + increment` with Kahan's compensated summation: `carry` is what earlier sums lost to
/// rounding; returns the sum and what this one lost. Over millions of steps the rounding of
/// the state then stays at a few ulps instead of growing as the square root of the steps.
#[inline(always)]
pub(crate) fn compensated_sum(y: f64, increment: f64, carry: f64) -> (f64, f64) {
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
pub(crate) fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    const ONE_UNIT: u64 = 1 << 52;
    let carries = values
        .iter()
        .fold(0u64, |any, v| any | ((v.to_bits() & EXPONENT) + ONE_UNIT));
    carries >> 63 == 0
}

/// The tolerances per component, from which each step's error weights are made.
pub(crate) struct Weights<const N: usize> {
    pub(crate) rtol: [f64; N],
    pub(crate) atol: [f64; N],
}

impl<const N: usize> Weights<N> {
    /// The RMS norm of `error` weighted by `atol + rtol max(|y|, |y_new|)` (see [`weighted`]
    /// for a zero weight).
    pub(crate) fn norm(&self, error: &[f64; N], y: &[f64; N], y_new: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let scale = self.atol[i] + self.rtol[i] * y[i].abs().max(y_new[i].abs());
            let e = weighted(error[i], scale);
            sum += e * e;
        }
        (sum / N as f64).sqrt()
    }
}

/// `error / scale`, with a zero scale (`atol = 0` and a component that is exactly zero)
/// defined: an error of zero there counts as zero (the component is exact), any other as
/// infinite (no step meets a zero tolerance, so the step is rejected and shortened).
#[inline(always)]
pub(crate) fn weighted(error: f64, scale: f64) -> f64 {
    if scale > 0.0 {
        error / scale
    } else if error == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// A first step for a method whose error behaves as `h^order`, after Hairer, Nørsett and
/// Wanner (Solving ODEs I, II.4): a step that makes the Euler step's error about 1 percent of
/// the tolerance, estimated from `f` at the start and after a trial step. Returns the step
/// (positive, time units) and the evaluations it cost.
#[allow(clippy::too_many_arguments)] // each is a distinct fact of the problem
fn initial_step<const N: usize, S: OdeSystem<N> + ?Sized>(
    system: &S,
    t0: f64,
    y0: &[f64; N],
    f0: &[f64; N],
    direction: f64,
    order: u32,
    max_step: f64,
    weights: &Weights<N>,
) -> (f64, usize) {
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
    ((100.0 * h0).min(h1).min(max_step), 1)
}

/// Integrates `system` over `t_span` from `y0` with the pair `pair`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate<const N: usize, const K: usize, P, S, O>(
    pair: &mut P,
    options: &AdaptiveOptions<N>,
    system: &S,
    t_span: (f64, f64),
    y0: [f64; N],
    output: &Output,
    events: &[Event<N>],
    interrupt: &mut dyn FnMut() -> bool,
    observer: &mut O,
) -> Result<Solution<N>>
where
    P: EmbeddedPair<N, K>,
    S: OdeSystem<N> + ?Sized,
    O: StepObserver<N> + ?Sized,
{
    validate_start(system, t_span, &y0, output)?;
    let (t0, t_end) = t_span;
    let (rtol, atol) = options.validated(t_end - t0)?;
    let weights = Weights { rtol, atol };
    let controller = options.controller.unwrap_or_else(P::default_controller);
    let direction = (t_end - t0).signum();
    let span = (t_end - t0).abs();
    let max_step = options.max_step.unwrap_or(f64::INFINITY).min(span);

    let mut recorder = Recorder::new(
        output,
        events,
        t_span,
        &y0,
        options.dense.then_some(P::KIND),
        observer,
    );
    let mut stats = Stats::default();
    let mut t = t0;
    let mut y = y0;
    let mut f = [0.0; N];
    system.rhs(t, &y, &mut f);
    stats.rhs_evaluations += 1;
    if f.iter().any(|v| !v.is_finite()) {
        return Ok(recorder.finish(Status::Failed(Failure::NonFinite { t }), stats));
    }
    let mut h = match options.first_step {
        Some(h) => h.abs().min(max_step),
        None => {
            let (h, evaluations) = initial_step(
                system,
                t0,
                &y0,
                &f,
                direction,
                P::ERROR_ORDER,
                max_step,
                &weights,
            );
            stats.rhs_evaluations += evaluations;
            h
        }
    };

    let mut y_new = [0.0; N];
    let mut f_new = [0.0; N];
    let mut carry = [0.0; N];
    let mut carry_new = [0.0; N];
    let mut previous_error = 1e-4;
    let mut after_rejection = false;
    let mut last_error_finite = true;
    let status = loop {
        let attempts = stats.accepted_steps + stats.rejected_steps;
        if attempts.is_multiple_of(INTERRUPT_INTERVAL) && interrupt() {
            break Status::Failed(Failure::Interrupted { t });
        }
        if let Some(points) = recorder.out_of_memory() {
            break Status::Failed(Failure::OutOfMemory { t, points });
        }
        if stats.accepted_steps >= options.max_steps {
            break Status::Failed(Failure::MaxSteps {
                t,
                steps: stats.accepted_steps,
            });
        }
        // Below this, t + h rounds to a time too close to t for the step to mean anything.
        let least_step = (16.0 * f64::EPSILON * t.abs()).max(f64::MIN_POSITIVE);
        if h < least_step {
            break Status::Failed(if last_error_finite {
                Failure::StepSizeTooSmall {
                    t,
                    h: direction * h,
                }
            } else {
                Failure::NonFinite { t }
            });
        }
        let remaining = (t_end - t).abs();
        // Stretch the step to the end rather than leave a sliver for the last one.
        let last = 1.01 * h >= remaining;
        if last {
            h = remaining;
        }
        let signed_h = direction * h;
        let error = pair.attempt(
            system,
            t,
            &y,
            &f,
            signed_h,
            &carry,
            &mut y_new,
            &mut carry_new,
            &mut f_new,
            &weights,
        );
        stats.rhs_evaluations += P::EVALUATIONS_PER_ATTEMPT;
        // `error <= 1` is false for NaN: a non-finite step is rejected and retried shorter.
        if error <= 1.0 {
            let t_new = if last { t_end } else { t + signed_h };
            if let Err(reason) = system.check_step(t, &y, t_new, &y_new) {
                break Status::Failed(Failure::InvalidState { t, reason });
            }
            stats.accepted_steps += 1;
            if recorder.needs_interpolant_for(t_new, &y_new) {
                let step = pair.interpolant(system, t, signed_h, &y, &y_new, &f, &f_new);
                stats.rhs_evaluations += P::EVALUATIONS_PER_INTERPOLANT;
                if let Some((index, t_event)) = recorder.step(&step, t_new, &y_new) {
                    break Status::Event { index, t: t_event };
                }
            } else {
                recorder.push_step(t_new, &y_new);
            }
            let factor = controller.accepted_factor(error, previous_error, after_rejection);
            previous_error = error.max(1e-4);
            after_rejection = false;
            last_error_finite = true;
            t = t_new;
            y = y_new;
            f = f_new;
            carry = carry_new;
            if last {
                break Status::Finished;
            }
            h = (h * factor).min(max_step);
        } else {
            stats.rejected_steps += 1;
            after_rejection = true;
            // What the failure will say if the step cannot shrink further: the state or its
            // derivative not finite, or (finite, with an error beyond any step, such as a
            // zero tolerance's) a step too small.
            last_error_finite = all_finite(&y_new) && all_finite(&f_new);
            h *= controller.rejected_factor(error);
        }
    };
    Ok(recorder.finish(status, stats))
}
