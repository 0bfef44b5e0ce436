//! The integrators side by side with the `ode_solvers` crate on the same equations, and the
//! benchmark problem of `BENCHMARKS.md` at several tolerances.
//!
//! Per-step costs: each tool integrates the same span of the inertial model (eq. 4, through
//! springsat's right-hand side) recording every step; divide the time by the steps that
//! `steps-per-run` prints for each (both tools count accepted steps).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ode_solvers::{OutputType, SVector};
use springsat::model::{Inertial, Relative};
use springsat::ode::{AdaptiveOptions, Dop853, Dopri5, Integrator, Output, Rk4, Rkn12, Tolerance};
use springsat::{Formulation, Initial, Method, SimulationOptions, simulate};
use springsat_benches::{ForOdeSolvers, Problem, VARIANTS};

const RK4_STEPS: usize = 1000;
const RK4_DT: f64 = 1.0;
/// Tolerances of the per-step comparison of the adaptive methods: scalar, on positions of
/// 7e6 m and speeds of 7.5e3 m/s, as a user of either crate would set them.
const RTOL: f64 = 1e-10;
const ATOL: f64 = 1e-6;

fn ode_solvers_start(problem: &Problem) -> SVector<f64, 12> {
    SVector::<f64, 12>::from_column_slice(&problem.inertial_start())
}

/// Steps each tool takes on the per-step problems, printed once so that the criterion
/// times can be turned into costs per step.
fn print_steps(problem: &Problem) {
    let model = Inertial::new(problem.params);
    let y0 = problem.inertial_start();
    let span = (0.0, problem.span / 10.0);
    let ours = |s: springsat::ode::Solution<12>| s.stats.accepted_steps;
    let dopri5 = ours(
        Dopri5::with_tolerances(RTOL, ATOL)
            .solve(&model, span, y0, &Output::Steps, &[])
            .unwrap(),
    );
    let dop853 = ours(
        Dop853::with_tolerances(RTOL, ATOL)
            .solve(&model, span, y0, &Output::Steps, &[])
            .unwrap(),
    );
    let rkn12 = ours(
        Rkn12::with_tolerances(RTOL, ATOL)
            .solve(&model, span, y0, &Output::Steps, &[])
            .unwrap(),
    );
    let mut theirs5 = ode_solvers::Dopri5::new(
        ForOdeSolvers(model.clone()),
        span.0,
        span.1,
        1.0,
        ode_solvers_start(problem),
        RTOL,
        ATOL,
    );
    theirs5.set_output(OutputType::Sparse);
    let theirs5 = theirs5.integrate().unwrap().accepted_steps;
    let mut theirs8 = ode_solvers::Dop853::new(
        ForOdeSolvers(model.clone()),
        span.0,
        span.1,
        1.0,
        ode_solvers_start(problem),
        RTOL,
        ATOL,
    );
    theirs8.set_output(OutputType::Sparse);
    let theirs8 = theirs8.integrate().unwrap().accepted_steps;
    eprintln!(
        "steps-per-run: rk4 {RK4_STEPS} both; dopri5 springsat {dopri5}, ode_solvers {theirs5}; \
         dop853 springsat {dop853}, ode_solvers {theirs8}; rkn12 springsat {rkn12} (no peer)"
    );
}

fn steps(c: &mut Criterion) {
    let problem = Problem::new(VARIANTS[0]);
    print_steps(&problem);
    let model = Inertial::new(problem.params);
    let y0 = problem.inertial_start();
    let rk4_span = (0.0, RK4_STEPS as f64 * RK4_DT);
    let adaptive_span = (0.0, problem.span / 10.0);

    let mut group = c.benchmark_group("steps");
    group.bench_function("rk4/springsat", |b| {
        b.iter(|| {
            Rk4::new(RK4_DT)
                .solve(&model, rk4_span, black_box(y0), &Output::Steps, &[])
                .unwrap()
        })
    });
    let end_only = Output::Times(vec![rk4_span.1]);
    group.bench_function("rk4/springsat-end-only", |b| {
        b.iter(|| {
            Rk4::new(RK4_DT)
                .solve(&model, rk4_span, black_box(y0), &end_only, &[])
                .unwrap()
        })
    });
    group.bench_function("rk4/ode_solvers", |b| {
        b.iter(|| {
            let mut s = ode_solvers::Rk4::new(
                ForOdeSolvers(model.clone()),
                rk4_span.0,
                black_box(ode_solvers_start(&problem)),
                rk4_span.1,
                RK4_DT,
            );
            s.integrate().unwrap();
            s
        })
    });
    group.bench_function("dopri5/springsat", |b| {
        b.iter(|| {
            Dopri5::with_tolerances(RTOL, ATOL)
                .solve(&model, adaptive_span, black_box(y0), &Output::Steps, &[])
                .unwrap()
        })
    });
    group.bench_function("dopri5/ode_solvers", |b| {
        b.iter(|| {
            let mut s = ode_solvers::Dopri5::new(
                ForOdeSolvers(model.clone()),
                adaptive_span.0,
                adaptive_span.1,
                1.0,
                black_box(ode_solvers_start(&problem)),
                RTOL,
                ATOL,
            );
            s.set_output(OutputType::Sparse);
            s.integrate().unwrap();
            s
        })
    });
    group.bench_function("dop853/springsat", |b| {
        b.iter(|| {
            Dop853::with_tolerances(RTOL, ATOL)
                .solve(&model, adaptive_span, black_box(y0), &Output::Steps, &[])
                .unwrap()
        })
    });
    group.bench_function("dop853/ode_solvers", |b| {
        b.iter(|| {
            let mut s = ode_solvers::Dop853::new(
                ForOdeSolvers(model.clone()),
                adaptive_span.0,
                adaptive_span.1,
                1.0,
                black_box(ode_solvers_start(&problem)),
                RTOL,
                ATOL,
            );
            s.set_output(OutputType::Sparse);
            s.integrate().unwrap();
            s
        })
    });
    // RKN12 has no counterpart in ode_solvers: beside DOP853 for its cost per step.
    group.bench_function("rkn12/springsat", |b| {
        b.iter(|| {
            Rkn12::with_tolerances(RTOL, ATOL)
                .solve(&model, adaptive_span, black_box(y0), &Output::Steps, &[])
                .unwrap()
        })
    });
    group.finish();
}

/// The 10-orbit problem through the public API (relative formulation, end state only) at
/// several tolerances, each variant.
fn ten_orbits(c: &mut Criterion) {
    let mut group = c.benchmark_group("ten_orbits");
    group.sample_size(20);
    for variant in VARIANTS {
        let problem = Problem::new(variant);
        let initial = Initial::Relative(problem.start);
        let mut methods = vec![(Method::Dopri5, "dopri5"), (Method::Dop853, "dop853")];
        if variant.mu == 0.0 {
            // RKN12 needs accelerations that do not depend on the velocities.
            methods.push((Method::Rkn12, "rkn12"));
        }
        for (method, name) in methods {
            for rtol in [1e-8, 1e-10, 1e-12] {
                let options = SimulationOptions::default()
                    .with_method(method)
                    .with_rtol(rtol)
                    .with_t_eval(vec![problem.span])
                    .with_formulation(Formulation::Relative);
                group.bench_with_input(
                    BenchmarkId::new(format!("{}/{name}", variant.name), rtol),
                    &options,
                    |b, options| {
                        b.iter(|| {
                            simulate(&problem.params, &initial, (0.0, problem.span), options)
                                .unwrap()
                        })
                    },
                );
            }
        }
        if variant.mu == 0.0 {
            // Störmer, order 10, at w dt = 0.24 / 0.16 / 0.1 for the spring's rate w: separation
            // errors of about 1e-6 / 1e-8 / 1e-10 m (benches/python/results.md).
            let rate = (problem.params.k / problem.params.reduced_mass()).sqrt();
            for w_dt in [0.24, 0.16, 0.1] {
                let options = SimulationOptions::default()
                    .with_method(Method::Stormer {
                        dt: w_dt / rate,
                        order: 10,
                    })
                    .with_t_eval(vec![problem.span]);
                group.bench_with_input(
                    BenchmarkId::new(format!("{}/stormer10-w-dt", variant.name), w_dt),
                    &options,
                    |b, options| {
                        b.iter(|| {
                            simulate(&problem.params, &initial, (0.0, problem.span), options)
                                .unwrap()
                        })
                    },
                );
            }
        }
    }
    group.finish();
}

/// The same integration without the simulate layer: the integrator on the relative model
/// alone, to show what the API costs.
fn bare_relative(c: &mut Criterion) {
    let problem = Problem::new(VARIANTS[0]);
    let model = Relative::new(problem.params);
    let y0 = problem.start.to_flat();
    let scales = springsat::simulate::DefaultTolerances::state_scales(&model, &y0);
    let rtol = 1e-10;
    let options =
        AdaptiveOptions::with_tolerances(rtol, Tolerance::PerComponent(scales.map(|s| rtol * s)));
    let output = Output::Times(vec![problem.span]);
    c.bench_function("ten_orbits/A/dop853-bare/1e-10", |b| {
        b.iter(|| {
            Dop853::new(options.clone())
                .solve(&model, (0.0, problem.span), black_box(y0), &output, &[])
                .unwrap()
        })
    });
    c.bench_function("ten_orbits/A/rkn12-bare/1e-10", |b| {
        b.iter(|| {
            Rkn12::new(options.clone())
                .solve(&model, (0.0, problem.span), black_box(y0), &output, &[])
                .unwrap()
        })
    });
}

criterion_group!(benches, steps, ten_orbits, bare_relative);
criterion_main!(benches);
