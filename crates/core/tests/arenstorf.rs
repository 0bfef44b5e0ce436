//! Regression pins of the adaptive controller against Hairer's codes on their own drivers'
//! problems, with the published counts: a change to the step-size control, the error norm or
//! the first step shows here.
//!
//! Sources of the published figures (facts, not code):
//! - `dopri5.f` on the Arenstorf orbit of `dr_dopri5.f` (rtol = atol = 1e-7 over one period,
//!   Hairer's initial values), with the automatic first step: "fcn= 1442 step= 240 accpt=
//!   216 rejct= 22", the output of `dr_dopri5.f` quoted in deSolve's comparison script
//!   (R package deSolve, `inst/doc/examples/Arenstorf.R`);
//! - the same problem with the first step `h = 1e-4`: 1430 evaluations, 238 steps, 217
//!   accepted, 21 rejected (russell_ode, `data/fortran_dopri5_arenstorf.txt`, a run of
//!   `dopri5.f`);
//! - `dop853.f` on the Van der Pol oscillator of `dr_dop853.f` (`eps = 1e-3`, `y0 = (2, 0)`
//!   over `[0, 2]`) at rtol = atol = 1e-9 with the first step `h = 1e-6` and dense output:
//!   21553 evaluations, 1469 steps, 1348 accepted, 121 rejected (russell_ode,
//!   `data/logs/fortran_dop853_van_der_pol.txt`).
//!
//! How Hairer counts: his `rejct` leaves out the rejections before the first accepted step
//! (`step` = `accpt` + `rejct` + those), his `fcn` counts two evaluations at the start (one
//! for the first step's estimate, made or not), and `dop853.f` evaluates `f` at a step's new
//! state only once the step is accepted (11 evaluations per attempt, 1 per accepted step)
//! where [`Dop853`] evaluates it in every attempt (12), to report a derivative that is not
//! finite. The comparisons below convert between the two counts, nothing else.

// Hairer's values as his drivers print them.
#![allow(clippy::excessive_precision)]

use springsat::ode::{AdaptiveOptions, Dop853, Dopri5, Integrator, OdeSystem, Output, Status};

mod common;
use common::problems::{ARENSTORF_PERIOD as PERIOD, ARENSTORF_START as START, Arenstorf};

/// The Van der Pol oscillator of `dr_dop853.f`, `eps y'' = (1 - y^2) y' eps - y` in
/// Hairer's scaling: `y1' = y2`, `y2' = ((1 - y1^2) y2 - y1) / eps`.
struct VanDerPol;

const EPS: f64 = 1e-3;

impl OdeSystem<2> for VanDerPol {
    fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        dydt[0] = y[1];
        dydt[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / EPS;
    }
}

fn options<const N: usize>(tol: f64, first_step: Option<f64>, dense: bool) -> AdaptiveOptions<N> {
    AdaptiveOptions::with_tolerances(tol, tol)
        .with_first_step(first_step)
        .with_dense(dense)
}

/// Evaluations as Hairer's codes count them: two at the start, and for `dop853.f` one fewer
/// per rejected attempt.
fn hairer_fcn(ours: usize, rejected_attempts_without_f_new: usize) -> usize {
    ours + 1 - rejected_attempts_without_f_new
}

/// The evaluations of the stiffness test over `accepted` steps of a run never found stiff:
/// one every 100th accepted step (ode/stiffness.rs), which Hairer's test does not make.
fn stiffness_tests(accepted: usize) -> usize {
    accepted / 100
}

#[test]
fn dopri5_on_the_arenstorf_orbit_takes_the_steps_of_dopri5_f() {
    let solution = Dopri5::new(options(1e-7, Some(1e-4), false))
        .solve(&Arenstorf, (0.0, PERIOD), START, &Output::Steps, &[])
        .unwrap();
    assert_eq!(solution.status, Status::Finished);
    let stats = solution.stats;
    assert_eq!((stats.accepted_steps, stats.rejected_steps), (217, 21));
    assert_eq!(
        hairer_fcn(stats.rhs_evaluations - stiffness_tests(217), 0),
        1430
    );
    assert_eq!(solution.stiff_at, None);
    // The final state of dopri5.f, to the rounding that 238 steps of a different summation
    // order accumulate (the orbit's sensitivity near the Earth multiplies it).
    let published = [
        9.940021704030663e-1,
        9.040891036151961e-6,
        1.459758305600828e-3,
        -2.001245515834718,
    ];
    for (ours, theirs) in solution.y_final.iter().zip(published) {
        assert!((ours - theirs).abs() < 1e-9, "{ours} vs {theirs}");
    }
}

/// The first step of Hairer's `HINIT` (`dopri5.f`, order 5): the estimate of Hairer,
/// Nørsett and Wanner with Euclidean norms, where [`Dopri5`]'s own estimate takes RMS norms
/// (as scipy's does).
fn hairer_first_step(tol: f64) -> f64 {
    let y0 = START;
    let mut f0 = [0.0; 4];
    Arenstorf.rhs(0.0, &y0, &mut f0);
    let scale: [f64; 4] = std::array::from_fn(|i| tol + tol * y0[i].abs());
    let norm = |v: &[f64; 4]| {
        (0..4)
            .map(|i| (v[i] / scale[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (dnf, dny) = (norm(&f0).powi(2), norm(&y0).powi(2));
    let h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    let h = h.min(PERIOD);
    let y1: [f64; 4] = std::array::from_fn(|i| y0[i] + h * f0[i]);
    let mut f1 = [0.0; 4];
    Arenstorf.rhs(h, &y1, &mut f1);
    let change: [f64; 4] = std::array::from_fn(|i| f1[i] - f0[i]);
    let der12 = (norm(&change) / h).max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(0.2)
    };
    (100.0 * h).min(h1).min(PERIOD)
}

#[test]
fn dopri5_from_hinit_s_first_step_is_dr_dopri5_f() {
    let solution = Dopri5::new(options(1e-7, Some(hairer_first_step(1e-7)), false))
        .solve(&Arenstorf, (0.0, PERIOD), START, &Output::Steps, &[])
        .unwrap();
    assert_eq!(solution.status, Status::Finished);
    let stats = solution.stats;
    assert_eq!((stats.accepted_steps, stats.rejected_steps), (216, 22 + 2));
    // HINIT's evaluation is made in the test here, not by the integrator.
    assert_eq!(stats.rhs_evaluations - stiffness_tests(216) + 1, 1442);
    // X = XEND, Y = 0.9940021016E+00 0.8911185692E-05: the same steps, to half a unit of the
    // first value's last digit printed (5e-11) plus 1e-12 of the orbit's unit length (the
    // rounding of 240 steps in another compiler's order, amplified by the passage near the
    // Earth; another step sequence differs by the tolerance, 1e-8 here: the next test).
    let y = solution.y_final;
    for (ours, theirs) in y.iter().zip([0.9940021016, 0.8911185692e-5]) {
        assert!((ours - theirs).abs() < 1e-12 + 5e-11, "{y:?}");
    }
}

#[test]
fn dopri5_with_its_own_first_step_takes_the_steps_of_dr_dopri5_f() {
    let solution = Dopri5::new(options(1e-7, None, false))
        .solve(&Arenstorf, (0.0, PERIOD), START, &Output::Steps, &[])
        .unwrap();
    assert_eq!(solution.status, Status::Finished);
    let stats = solution.stats;
    // step= 240 accpt= 216 rejct= 22, and two rejections of the first step that rejct
    // leaves out.
    assert_eq!(stats.accepted_steps + stats.rejected_steps, 240);
    assert_eq!((stats.accepted_steps, stats.rejected_steps), (216, 22 + 2));
    // Its first-step estimate costs one evaluation, which Hairer counts at the start.
    assert_eq!(stats.rhs_evaluations - stiffness_tests(216), 1442);
    // The first step differs from HINIT's (its norms are RMS ones, half the Euclidean norms
    // of HINIT for four components), so the steps are others, with the same counts: the
    // final state agrees with dopri5.f's to the tolerance, not to rounding.
    let y = solution.y_final;
    assert!((y[0] - 0.9940021016).abs() < 1e-7, "{y:?}");
    assert!((y[1] - 0.8911185692e-5).abs() < 1e-7, "{y:?}");
}

#[test]
fn dop853_on_the_van_der_pol_oscillator_takes_the_steps_of_dop853_f() {
    let solution = Dop853::new(options(1e-9, Some(1e-6), true))
        .solve(&VanDerPol, (0.0, 2.0), [2.0, 0.0], &Output::Steps, &[])
        .unwrap();
    assert_eq!(solution.status, Status::Finished);
    let stats = solution.stats;
    assert_eq!(stats.accepted_steps + stats.rejected_steps, 1469);
    assert_eq!((stats.accepted_steps, stats.rejected_steps), (1348, 121));
    // Dense output: three more evaluations per accepted step, as dop853.f's; and one per
    // stiffness test, every 100th accepted step (ode/stiffness.rs), which dop853.f's test
    // does not make (none is stiff, so no test follows one).
    assert_eq!(
        hairer_fcn(
            stats.rhs_evaluations - stiffness_tests(1348),
            stats.rejected_steps
        ),
        21553
    );
    assert_eq!(solution.stiff_at, None);
    let published = [1.763234540172087, -8.356886819301910e-1];
    for (ours, theirs) in solution.y_final.iter().zip(published) {
        assert!((ours - theirs).abs() < 1e-12, "{ours} vs {theirs}");
    }
}
