//! The classical fourth-order Runge–Kutta method with a fixed step.

use super::adaptive::{INTERRUPT_INTERVAL, all_finite, compensated_sum};
use super::events::{Event, NoObserver, Recorder, StepObserver};
use super::settings::{Output, check_max_steps, validate_start};
use super::solution::{Failure, InterpolantKind, Solution, Stats, Status, StepInterpolant};
use super::{Integrator, OdeSystem};
use crate::error::{Error, Result};

/// The classical Runge–Kutta method of order 4 with a fixed step `dt`.
///
/// Step `i` ends at `t0 + i dt` (computed from `t0`, so that rounding does not accumulate) and
/// the last step ends exactly at the end of the span, shorter if the span is not a multiple of
/// `dt`. Four evaluations of the right-hand side per step. Between steps (for output times,
/// events and the dense solution) the state is the cubic Hermite interpolant of the step's
/// ends, accurate to third order, which costs nothing more: the slope at a step's end is the
/// next step's first stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// The step (time units, positive; the sign follows the span).
    pub dt: f64,
    /// The most steps before the integration stops with a failure.
    pub max_steps: usize,
    /// Whether the solution carries a [`super::DenseSolution`].
    pub dense: bool,
}

impl Rk4 {
    /// The method with step `dt`, at most ten million steps, no dense solution.
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            max_steps: 10_000_000,
            dense: false,
        }
    }
}

impl Rk4 {
    /// [`Integrator::solve_with_interrupt`], showing every accepted step to `observer`.
    #[allow(clippy::too_many_arguments)] // the integration's inputs, and its observer
    pub(crate) fn solve_observed<const N: usize, S, O>(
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
        O: StepObserver<N> + ?Sized,
    {
        validate_start(system, t_span, &y0, output)?;
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::InvalidSetting {
                name: "dt",
                rule: format!("must be positive and finite; got {:e}", self.dt),
            });
        }
        check_max_steps(self.max_steps)?;
        let (t0, t_end) = t_span;
        let direction = (t_end - t0).signum();
        // Steps needed; a span a hair over a whole number of steps (by rounding) gets no
        // sliver of a last step.
        let whole = ((t_end - t0).abs() / self.dt * (1.0 - 4.0 * f64::EPSILON)).ceil();
        let steps = if whole >= 1.0 { whole } else { 1.0 };

        let mut recorder = Recorder::new(
            output,
            events,
            t_span,
            &y0,
            self.dense.then_some(InterpolantKind::Hermite),
            observer,
        );
        let mut stats = Stats::default();
        let mut t = t0;
        let mut y = y0;
        let mut k1 = [0.0; N];
        system.rhs(t, &y, &mut k1);
        stats.rhs_evaluations += 1;
        let (mut k2, mut k3, mut k4) = ([0.0; N], [0.0; N], [0.0; N]);
        let mut stage = [0.0; N];
        let mut y_new = [0.0; N];
        let mut carry = [0.0; N];
        let mut carry_new = [0.0; N];
        let mut step_index = 0usize;
        let status = loop {
            if step_index.is_multiple_of(INTERRUPT_INTERVAL) && interrupt() {
                break Status::Failed(Failure::Interrupted { t });
            }
            if let Some(points) = recorder.out_of_memory() {
                break Status::Failed(Failure::OutOfMemory { t, points });
            }
            if step_index >= self.max_steps {
                break Status::Failed(Failure::MaxSteps {
                    t,
                    steps: step_index,
                });
            }
            let last = (step_index + 1) as f64 >= steps;
            let t_new = if last {
                t_end
            } else {
                t0 + direction * (step_index + 1) as f64 * self.dt
            };
            let h = t_new - t;
            let half = 0.5 * h;
            for i in 0..N {
                stage[i] = y[i] + half * k1[i];
            }
            system.rhs(t + half, &stage, &mut k2);
            for i in 0..N {
                stage[i] = y[i] + half * k2[i];
            }
            system.rhs(t + half, &stage, &mut k3);
            for i in 0..N {
                stage[i] = y[i] + h * k3[i];
            }
            system.rhs(t_new, &stage, &mut k4);
            stats.rhs_evaluations += 3;
            for i in 0..N {
                let increment = h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                (y_new[i], carry_new[i]) = compensated_sum(y[i], increment, carry[i]);
            }
            if !all_finite(&y_new) {
                break Status::Failed(Failure::NonFinite { t });
            }
            if let Err(reason) = system.check_step(t, &y, t_new, &y_new) {
                break Status::Failed(Failure::InvalidState { t, reason });
            }
            step_index += 1;
            stats.accepted_steps += 1;
            // The next step's first stage, and this step's slope at its end.
            let interpolate = recorder.needs_interpolant_for(t_new, &y_new);
            let mut f_new = [0.0; N];
            if !last || interpolate {
                system.rhs(t_new, &y_new, &mut f_new);
                stats.rhs_evaluations += 1;
            }
            if interpolate {
                let mut c = [[0.0; N]; 4];
                for i in 0..N {
                    c[0][i] = y[i];
                    c[1][i] = y_new[i] - y[i];
                    c[2][i] = h * k1[i];
                    c[3][i] = h * f_new[i];
                }
                let step = StepInterpolant {
                    kind: InterpolantKind::Hermite,
                    t,
                    h,
                    coefficients: c,
                };
                if let Some((index, t_event)) = recorder.step(&step, t_new, &y_new) {
                    break Status::Event { index, t: t_event };
                }
            } else {
                recorder.push_step(t_new, &y_new);
            }
            t = t_new;
            y = y_new;
            carry = carry_new;
            k1 = f_new;
            if last {
                break Status::Finished;
            }
        };
        Ok(recorder.finish(status, stats))
    }
}

impl<const N: usize> Integrator<N> for Rk4 {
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
            &mut NoObserver,
        )
    }
}
