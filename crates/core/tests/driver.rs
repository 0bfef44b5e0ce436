//! The driver admits methods beyond the built-in ones, each written as one `Stepper`:
//! a variable-step multistep method under the adaptive control (its history re-derived on
//! every change of step), and a batch of trajectories integrated as one system in lanes
//! with a common step, each lane controlled to its own tolerance. And the one rule of the
//! fixed grid, the same for every fixed-step method.

use springsat::error::Result;
use springsat::ode::driver::solve;
use springsat::ode::{
    Adams, AdaptiveOptions, Control, ErrorWeights, Failure, FixedGrid, INTERRUPT_INTERVAL,
    Integrator, InterpolantKind, OdeSystem, Output, Problem, Rk4, Status, Step, StepStart,
    StepView, Stepper, Stormer,
};
use std::ops::ControlFlow;
use std::sync::Mutex;

mod common;
use common::problems::{Oscillator, Oscillators, oscillator_exact as exact};

/// The cubic Hermite interpolant's coefficient vectors of a step (see [`InterpolantKind`]).
fn hermite<const N: usize>(
    h: f64,
    y: &[f64; N],
    y_new: &[f64; N],
    f: &[f64; N],
    f_new: &[f64; N],
) -> [[f64; N]; 4] {
    let mut c = [[0.0; N]; 4];
    for i in 0..N {
        c[0][i] = y[i];
        c[1][i] = y_new[i] - y[i];
        c[2][i] = h * f[i];
        c[3][i] = h * f_new[i];
    }
    c
}

/// The variable-step Adams–Bashforth method of order 2 with the trapezoidal corrector,
/// PECE: predict `y + h ((1 + r/2) f_n - (r/2) f_{n-1})` with `r = h / h_{n-1}` (the
/// interpolation polynomial through the last two derivatives, re-derived for every step
/// length, so a rejected or changed step needs no restart), evaluate, correct
/// `y + h/2 (f_n + f_p)`, evaluate. Milne's device estimates the error as a sixth of the
/// corrector minus the predictor (`C_corrector / (C_corrector - C_predictor)`, -1/12 over
/// -1/12 - 5/12). The first step has no history: Euler predicts (Heun's method, a seventh).
struct AdamsBashforth2<const N: usize> {
    weights: ErrorWeights<N>,
    f: [f64; N],
    f_previous: [f64; N],
    h_previous: Option<f64>,
    f_new: [f64; N],
    interpolant: [[f64; N]; 4],
}

impl<const N: usize> AdamsBashforth2<N> {
    fn new() -> Self {
        Self {
            weights: ErrorWeights::new([0.0; N], [1.0; N]),
            f: [0.0; N],
            f_previous: [0.0; N],
            h_previous: None,
            f_new: [0.0; N],
            interpolant: [[0.0; N]; 4],
        }
    }
}

impl<const N: usize> Stepper<N> for AdamsBashforth2<N> {
    const INTERPOLATION: InterpolantKind = InterpolantKind::Hermite;
    const ERROR_ORDER: u32 = 3;

    fn start<S: OdeSystem<N> + ?Sized>(
        &mut self,
        _system: &S,
        start: StepStart<'_, N>,
    ) -> Result<()> {
        self.f = *start.f0;
        self.weights = *start.weights.expect("an adaptive control");
        Ok(())
    }

    fn attempt<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &mut [f64; N],
    ) -> Option<f64> {
        let h = step.h;
        let (now, before, milne) = match self.h_previous {
            Some(h_previous) => {
                let r = h / h_previous;
                (1.0 + 0.5 * r, -0.5 * r, 1.0 / 6.0)
            }
            None => (1.0, 0.0, 1.0 / 7.0),
        };
        let predicted: [f64; N] =
            std::array::from_fn(|i| y[i] + h * (now * self.f[i] + before * self.f_previous[i]));
        let mut f_predicted = [0.0; N];
        system.rhs(step.t_new, &predicted, &mut f_predicted);
        for i in 0..N {
            y_new[i] = y[i] + 0.5 * h * (self.f[i] + f_predicted[i]);
        }
        system.rhs(step.t_new, y_new, &mut self.f_new);
        let error: [f64; N] = std::array::from_fn(|i| milne * (y_new[i] - predicted[i]));
        Some(self.weights.norm(&error, y, y_new))
    }

    fn interpolant<S: OdeSystem<N> + ?Sized>(
        &mut self,
        _system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &[f64; N],
    ) -> StepView<'_, N> {
        self.interpolant = hermite(step.h, y, y_new, &self.f, &self.f_new);
        StepView::new(InterpolantKind::Hermite, step.t, step.h, &self.interpolant)
    }

    fn accept<S: OdeSystem<N> + ?Sized>(&mut self, _system: &S, step: Step, _y_new: &[f64; N]) {
        self.f_previous = self.f;
        self.f = self.f_new;
        self.h_previous = Some(step.h);
    }
}

fn run<P: Stepper<2>>(
    stepper: &mut P,
    options: &AdaptiveOptions<2>,
    rate: f64,
    end: f64,
) -> (f64, usize, usize, usize) {
    let system = Oscillators { rates: [rate] };
    let output = Output::Steps;
    let problem = Problem {
        system: &system,
        t_span: (0.0, end),
        y0: [1.0, 0.0],
        output: &output,
        events: &[],
    };
    let solution = solve(stepper, Control::Adaptive(options), &problem, &mut || false).unwrap();
    assert_eq!(solution.status, Status::Finished);
    let error = solution
        .t
        .iter()
        .zip(&solution.y)
        .map(|(&t, y)| {
            let e = exact(rate, t);
            (y[0] - e[0]).abs().max((y[1] - e[1]).abs() / rate)
        })
        .fold(0.0, f64::max);
    let stats = solution.stats;
    (
        error,
        stats.accepted_steps,
        stats.accepted_steps + stats.rejected_steps,
        stats.rhs_evaluations,
    )
}

/// Under the adaptive control the variable-step method converges at its order: the global
/// error falls as the square of the steps taken (slope -2 of log error over log steps, within
/// what the controller's rounding of step counts allows), at two evaluations per attempt.
#[test]
fn a_variable_step_multistep_method_converges_at_its_order_under_the_adaptive_control() {
    let mut points = Vec::new();
    for exponent in [5, 6, 7, 8, 9] {
        let tol = 10f64.powi(-exponent);
        let options = AdaptiveOptions::with_tolerances(tol, tol);
        let mut stepper = AdamsBashforth2::<2>::new();
        let (error, steps, attempts, evaluations) = run(&mut stepper, &options, 1.0, 20.0);
        // Under error-per-step control a method of order p takes steps of the length whose
        // local error is the tolerance, h ~ tol^(1/(p+1)), so the global error, steps
        // times tol, goes as tol^(p/(p+1)): measured 10 tol^(2/3) over these 3 periods.
        assert!(
            error < 20.0 * tol.powf(2.0 / 3.0),
            "tol {tol:e}: error {error:e}"
        );
        points.push(((steps as f64).ln(), error.ln()));
        // One for the start, one for the first step's estimate, two per attempt.
        assert_eq!(evaluations, 2 + 2 * attempts, "tol {tol:e}");
    }
    // The least-squares slope of log error over log steps.
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let slope = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / points.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    assert!(
        (slope + 2.0).abs() < 0.25,
        "slope {slope}, points {points:?}"
    );
}

/// A batch of oscillators in lanes: one embedded pair (Bogacki–Shampine 3(2), FSAL) on the
/// whole state, each lane's error norm taken over its own components, the step controlled by
/// the worst lane. `L` lanes, `N = 2 L` components laid out as in [`Oscillators`].
struct Lanes<const L: usize, const N: usize> {
    weights: ErrorWeights<N>,
    f: [f64; N],
    f_new: [f64; N],
    interpolant: [[f64; N]; 4],
}

impl<const L: usize, const N: usize> Lanes<L, N> {
    fn new() -> Self {
        assert_eq!(N, 2 * L);
        Self {
            weights: ErrorWeights::new([0.0; N], [1.0; N]),
            f: [0.0; N],
            f_new: [0.0; N],
            interpolant: [[0.0; N]; 4],
        }
    }
}

impl<const L: usize, const N: usize> Stepper<N> for Lanes<L, N> {
    const INTERPOLATION: InterpolantKind = InterpolantKind::Hermite;
    const ERROR_ORDER: u32 = 3;

    fn start<S: OdeSystem<N> + ?Sized>(
        &mut self,
        _system: &S,
        start: StepStart<'_, N>,
    ) -> Result<()> {
        self.f = *start.f0;
        self.weights = *start.weights.expect("an adaptive control");
        Ok(())
    }

    fn attempt<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &mut [f64; N],
    ) -> Option<f64> {
        let (t, h, k1) = (step.t, step.h, self.f);
        let (mut k2, mut k3) = ([0.0; N], [0.0; N]);
        let stage: [f64; N] = std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]);
        system.rhs(t + 0.5 * h, &stage, &mut k2);
        let stage: [f64; N] = std::array::from_fn(|i| y[i] + 0.75 * h * k2[i]);
        system.rhs(t + 0.75 * h, &stage, &mut k3);
        for i in 0..N {
            y_new[i] = y[i] + h * (2.0 / 9.0 * k1[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i]);
        }
        system.rhs(step.t_new, y_new, &mut self.f_new);
        let k4 = &self.f_new;
        // Third- minus second-order weights.
        let error: [f64; N] = std::array::from_fn(|i| {
            h * ((2.0 / 9.0 - 7.0 / 24.0) * k1[i]
                + (1.0 / 3.0 - 0.25) * k2[i]
                + (4.0 / 9.0 - 1.0 / 3.0) * k3[i]
                - 0.125 * k4[i])
        });
        // Each lane's RMS norm over its components; the worst lane decides.
        let mut worst: f64 = 0.0;
        for lane in 0..L {
            let mut sum = 0.0;
            for i in [lane, L + lane] {
                let e = error[i] / self.weights.scale(i, y, y_new);
                sum += e * e;
            }
            worst = worst.max((sum / 2.0).sqrt());
        }
        Some(worst)
    }

    fn interpolant<S: OdeSystem<N> + ?Sized>(
        &mut self,
        _system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &[f64; N],
    ) -> StepView<'_, N> {
        self.interpolant = hermite(step.h, y, y_new, &self.f, &self.f_new);
        StepView::new(InterpolantKind::Hermite, step.t, step.h, &self.interpolant)
    }

    fn accept<S: OdeSystem<N> + ?Sized>(&mut self, _system: &S, _step: Step, _y_new: &[f64; N]) {
        self.f = self.f_new;
    }
}

/// Four oscillators of different rates integrated as one system with a common step, in
/// lanes: each lane matches its own scalar run, and the exact solution, to the accuracy the
/// tolerance gives (the common step is at most each lane's own, so each lane is at least as
/// accurate as alone); the batch takes as many steps as its hardest lane alone, not the sum.
#[test]
fn a_batch_of_trajectories_in_lanes_with_a_common_step() {
    const RATES: [f64; 4] = [0.5, 1.0, 2.0, 3.0];
    let tol = 1e-8;
    let end = 10.0;
    let options = AdaptiveOptions::with_tolerances(tol, tol);
    let batch = Oscillators { rates: RATES };
    let mut y0 = [0.0; 8];
    y0[..4].copy_from_slice(&[1.0; 4]);
    let times: Vec<f64> = (1..=20).map(|i| f64::from(i) * 0.5).collect();
    let output = Output::Times(times.clone());
    let problem = Problem {
        system: &batch,
        t_span: (0.0, end),
        y0,
        output: &output,
        events: &[],
    };
    let mut lanes = Lanes::<4, 8>::new();
    let options8 = AdaptiveOptions::with_tolerances(tol, tol);
    let together = solve(
        &mut lanes,
        Control::Adaptive(&options8),
        &problem,
        &mut || false,
    )
    .unwrap();
    assert_eq!(together.status, Status::Finished);
    assert_eq!(together.t, times);
    let mut most_steps = 0;
    for (lane, &rate) in RATES.iter().enumerate() {
        let single = Oscillators { rates: [rate] };
        let problem = Problem {
            system: &single,
            t_span: (0.0, end),
            y0: [1.0, 0.0],
            output: &output,
            events: &[],
        };
        let mut stepper = Lanes::<1, 2>::new();
        let alone = solve(
            &mut stepper,
            Control::Adaptive(&options),
            &problem,
            &mut || false,
        )
        .unwrap();
        most_steps = most_steps.max(alone.stats.accepted_steps);
        // Global error of a method with error per step `tol`: some hundred times `tol` over
        // these ten radians for the fastest lane (a few periods), measured 2e-7 at most.
        let accuracy = 1e3 * tol;
        for ((t, y), y_alone) in together.t.iter().zip(&together.y).zip(&alone.y) {
            let e = exact(rate, *t);
            let position = (y[lane] - e[0]).abs();
            let velocity = (y[4 + lane] - e[1]).abs() / rate;
            assert!(position.max(velocity) < accuracy, "lane {lane} at t = {t}");
            let apart = (y[lane] - y_alone[0])
                .abs()
                .max((y[4 + lane] - y_alone[1]).abs() / rate);
            assert!(
                apart < accuracy,
                "lane {lane} at t = {t}: {apart:e} from alone"
            );
        }
    }
    // The common step is the hardest lane's: within the controller's rounding of its
    // sequence, not the sum over lanes.
    let steps = together.stats.accepted_steps;
    assert!(
        steps >= most_steps && steps <= most_steps + most_steps / 10,
        "{steps} vs {most_steps}"
    );
}

/// The one rule of the fixed grid: every fixed-step method takes the same steps,
/// `ceil(span / dt)` equal ones, exactly `dt` when the span is a multiple of it.
#[test]
fn every_fixed_step_method_takes_the_steps_of_the_fixed_grid() {
    for (span, dt, steps) in [
        ((0.0, 1.0), 0.3, 4),
        ((0.0, 3.0), 0.5, 6),
        ((0.7, 0.0), 0.1, 7),
        ((0.0, 10.0), 0.1, 100),
        ((2.0, -1.0), 0.7, 5),
    ] {
        let grid = FixedGrid::new(span, dt);
        assert_eq!(grid.steps(), steps, "{span:?} {dt}");
        let expected: Vec<f64> = (0..=steps).map(|i| grid.time(i)).collect();
        assert_eq!(expected[steps], span.1);
        let h = (span.1 - span.0) / steps as f64;
        assert!(h.abs() <= dt * (1.0 + 1e-15), "{span:?} {dt}");
        for (i, t) in expected.iter().enumerate().take(steps) {
            assert_eq!(*t, span.0 + i as f64 * h);
        }
        let rk4 = Rk4::new(dt)
            .solve(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[])
            .unwrap();
        let adams = Adams::new(dt, 4)
            .solve(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[])
            .unwrap();
        let stormer = Stormer::new(dt, 4)
            .solve(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[])
            .unwrap();
        for (name, solution) in [("rk4", rk4), ("adams", adams), ("stormer", stormer)] {
            assert_eq!(solution.t, expected, "{name} {span:?} {dt}");
        }
    }
    // A multiple of dt is stepped by exactly dt: the grid is t0 + i dt.
    let grid = FixedGrid::new((0.0, 600.0), 1.0);
    assert!((0..=600).all(|i| grid.time(i) == i as f64));
}

#[test]
fn the_progress_hook_is_told_the_time_covered_every_interval_and_at_the_end() {
    // Backwards, so that `done` and `total` are lengths: 1000 fixed steps of 0.01.
    let seen = Mutex::new(Vec::new());
    let record = |done: f64, total: f64| {
        seen.lock().unwrap().push((done, total));
        ControlFlow::Continue(())
    };
    let rk4 = Rk4::new(0.01);
    let span = (10.0, 0.0);
    let solution = rk4
        .solve_with_progress(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[], &record)
        .unwrap();
    assert_eq!(solution.status, Status::Finished);
    let plain = rk4
        .solve(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[])
        .unwrap();
    assert_eq!(solution.y, plain.y);
    let seen = seen.into_inner().unwrap();
    // Asked before attempts 0, 64, ... 960, then once at the end.
    assert_eq!(seen.len(), 1000usize.div_ceil(INTERRUPT_INTERVAL) + 1);
    assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "{seen:?}");
    assert!(seen.iter().all(|&(_, total)| total == 10.0));
    assert_eq!(seen[0].0, 0.0);
    assert_eq!(seen.last().unwrap().0, 10.0);
    // `Break` at the second question stops the run where it was, with the steps so far.
    let stop = |done: f64, _: f64| {
        if done > 0.0 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let stopped = rk4
        .solve_with_progress(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[], &stop)
        .unwrap();
    assert_eq!(
        stopped.status,
        Status::Failed(Failure::Interrupted { t: stopped.t_final })
    );
    assert_eq!(stopped.t.len(), INTERRUPT_INTERVAL + 1);
    assert_eq!(stopped.y[..], plain.y[..=INTERRUPT_INTERVAL]);
}

/// A method of one's own (the variable-step Adams–Bashforth 2 above) gets the driver's
/// progress hook through `driver::solve_with_progress`: told the time covered, monotone,
/// ending at the span, with the same steps as without the hook.
#[test]
fn a_method_of_ones_own_gets_the_progress_hook_from_the_driver() {
    let system = Oscillators { rates: [1.0] };
    let output = Output::Steps;
    let problem = Problem {
        system: &system,
        t_span: (0.0, 20.0),
        y0: [1.0, 0.0],
        output: &output,
        events: &[],
    };
    let options = AdaptiveOptions::with_tolerances(1e-8, 1e-8);
    let seen = Mutex::new(Vec::new());
    let record = |done: f64, total: f64| {
        seen.lock().unwrap().push((done, total));
        ControlFlow::Continue(())
    };
    let mut stepper = AdamsBashforth2::<2>::new();
    let told = springsat::ode::driver::solve_with_progress(
        &mut stepper,
        Control::Adaptive(&options),
        &problem,
        &record,
    )
    .unwrap();
    let mut stepper = AdamsBashforth2::<2>::new();
    let plain = solve(
        &mut stepper,
        Control::Adaptive(&options),
        &problem,
        &mut || false,
    )
    .unwrap();
    assert_eq!(told.status, Status::Finished);
    assert_eq!(told.y, plain.y);
    let seen = seen.into_inner().unwrap();
    let attempts = told.stats.accepted_steps + told.stats.rejected_steps;
    assert_eq!(seen.len(), attempts.div_ceil(INTERRUPT_INTERVAL) + 1);
    assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "{seen:?}");
    assert!(seen.iter().all(|&(_, total)| total == 20.0));
    assert_eq!(seen.last().unwrap().0, 20.0);
}
