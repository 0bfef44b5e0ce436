//! Runs one integrator on the benchmark problem many times, for a profiler:
//! `valgrind --tool=callgrind target/release/examples/profile rk4 springsat` counts the
//! instructions of 1000 steps, repeatably on a busy machine.
//!
//! Arguments: `rk4 | dopri5 | dop853 | rkn12 | stormer | stormer-simulate | dop853-relative |
//! rkn12-relative | dop853-rotating | dop853-deviation | rkn12-deviation | lanes-rkn12-1 |
//! lanes-rkn12-4 | lanes-rkn12-8 | lanes-dop853-1 | lanes-dop853-4 | lanes-dop853-8 | rhs |
//! rhs-relative | rhs-rotating | rhs-deviation | events-METHOD-WATCHED` (all but the first
//! three springsat only), then `springsat | ode_solvers`, then repetitions.
//! `stormer-simulate` runs Störmer order 10 through
//! `simulate`, as the criterion case `ten_orbits/A/stormer10-w-dt/0.16`; the `-relative` cases
//! run the 10 orbits of variant A on the bare relative model at rtol 1e-10 with `simulate`'s
//! default per-component tolerances, as the criterion case `ten_orbits/A/dop853-bare/1e-10`;
//! `rhs` and `rhs-relative` evaluate the inertial or relative model's right-hand side 1000
//! times in a dependent chain (the instructions of one evaluation, for the costs per stage).
//! `-rotating` and `-deviation` run the same 10 orbits in the rotating formulation (at the
//! radial motion's rate) and as the deviation from the radial motion, through `simulate` at
//! rtol 1e-10 with the formulation's default absolute tolerances; `lanes-<method>-<L>` runs 16
//! perturbed starts of variant A (B for dop853) over one orbit through `simulate_many` on one
//! thread with `L` lanes (1: each run alone).
//! `events-METHOD-WATCHED` runs `simulate` (relative formulation, METHOD `dop853` or
//! `rkn12`, rtol 1e-10, output at the span's end) on the 10 orbits of variant A, or of B
//! (friction) for `dop853-b`, with the events WATCHED: `none`, `impact` (the default),
//! `slack` (impact and slack), or `callable` (impact and a closure of the relative state that
//! never vanishes, which is searched on every step): the cost of the events per step.
//! It prints the accepted and rejected steps and the right-hand side's evaluations of all the
//! repetitions together, to turn instruction counts into costs per step and per evaluation.
//! Störmer's order goes through `black_box`, as `simulate` receives it at run time: a
//! literal order lets the compiler unroll the method's sums for that order alone.

use ode_solvers::{OutputType, SVector};
use springsat::model::{Inertial, Relative};
use springsat::ode::{
    AdaptiveOptions, Dop853, Dopri5, Integrator, OdeSystem, Output, Rk4, Rkn12, Stats, Stormer,
    Tolerance,
};
use springsat_benches::{ForOdeSolvers, Problem, VARIANTS};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let method = args.get(1).map_or("rk4", String::as_str);
    let tool = args.get(2).map_or("springsat", String::as_str);
    let repetitions: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10);
    let problem = Problem::new(VARIANTS[0]);
    let model = Inertial::new(problem.params);
    let y0 = problem.inertial_start();
    let start = SVector::<f64, 12>::from_column_slice(&y0);
    let (rtol, atol) = (1e-10, 1e-6);
    let span = if method == "rk4" || method == "stormer" {
        1000.0
    } else {
        problem.span / 10.0
    };
    let relative = Relative::new(problem.params);
    let relative_y0 = problem.start.to_flat();
    let scales = springsat::simulate::DefaultTolerances::state_scales(&relative, &relative_y0);
    let relative_options =
        AdaptiveOptions::with_tolerances(rtol, Tolerance::PerComponent(scales.map(|s| rtol * s)));
    let relative_output = Output::Times(vec![problem.span]);
    let mut total = Stats::default();
    for _ in 0..repetitions {
        let stats = match (method, tool) {
            ("rk4", "springsat") => {
                Rk4::new(1.0)
                    .solve(&model, (0.0, span), y0, &Output::Steps, &[])
                    .unwrap()
                    .stats
            }
            ("dopri5", "springsat") => {
                Dopri5::with_tolerances(rtol, atol)
                    .solve(&model, (0.0, span), y0, &Output::Steps, &[])
                    .unwrap()
                    .stats
            }
            ("dop853", "springsat") => {
                Dop853::with_tolerances(rtol, atol)
                    .solve(&model, (0.0, span), y0, &Output::Steps, &[])
                    .unwrap()
                    .stats
            }
            ("rkn12", "springsat") => {
                Rkn12::with_tolerances(rtol, atol)
                    .solve(&model, (0.0, span), y0, &Output::Steps, &[])
                    .unwrap()
                    .stats
            }
            ("dop853-relative", "springsat") => {
                Dop853::new(relative_options.clone())
                    .solve(
                        &relative,
                        (0.0, problem.span),
                        relative_y0,
                        &relative_output,
                        &[],
                    )
                    .unwrap()
                    .stats
            }
            ("rkn12-relative", "springsat") => {
                Rkn12::new(relative_options.clone())
                    .solve(
                        &relative,
                        (0.0, problem.span),
                        relative_y0,
                        &relative_output,
                        &[],
                    )
                    .unwrap()
                    .stats
            }
            ("dop853-rotating" | "dop853-deviation" | "rkn12-deviation", "springsat") => {
                formulation_run(&problem, method)
            }
            (lanes, "springsat") if lanes.starts_with("lanes-") => lanes_run(lanes),
            (case, "springsat") if case.starts_with("events-") => events_case(case),
            ("rhs", "springsat") => chain(&model, y0),
            ("rhs-relative", "springsat") => chain(&relative, relative_y0),
            ("rhs-rotating", "springsat") => {
                let eq = springsat::radial(&problem.params, springsat_benches::R1).unwrap();
                let rotating = springsat::model::Rotating::new(problem.params, eq.omega());
                chain(&rotating, y0)
            }
            ("rhs-deviation", "springsat") => {
                let eq = springsat::radial(&problem.params, springsat_benches::R1).unwrap();
                let deviation =
                    springsat::model::Deviation::new(problem.params, &eq.reference()).unwrap();
                let mut start = [0.0; 12];
                start[7] = 1e-3;
                start[10] = -1e-3;
                chain(&deviation, start)
            }
            ("stormer", "springsat") => {
                Stormer::new(1.0, std::hint::black_box(10))
                    .solve(&model, (0.0, span), y0, &Output::Steps, &[])
                    .unwrap()
                    .stats
            }
            ("stormer-simulate", "springsat") => {
                // The criterion case ten_orbits/A/stormer10-w-dt/0.16 through `simulate`.
                let rate = (problem.params.k / problem.params.reduced_mass()).sqrt();
                let options = springsat::SimulationOptions::default()
                    .with_method(springsat::Method::Stormer {
                        dt: 0.16 / rate,
                        order: std::hint::black_box(10),
                    })
                    .with_t_eval(vec![problem.span]);
                let initial = springsat::Initial::Relative(problem.start);
                springsat::simulate(&problem.params, &initial, (0.0, problem.span), &options)
                    .unwrap()
                    .stats
            }
            ("rk4", "ode_solvers") => {
                let mut s =
                    ode_solvers::Rk4::new(ForOdeSolvers(model.clone()), 0.0, start, span, 1.0);
                theirs(s.integrate().unwrap())
            }
            ("dopri5", "ode_solvers") => {
                let mut s = ode_solvers::Dopri5::new(
                    ForOdeSolvers(model.clone()),
                    0.0,
                    span,
                    1.0,
                    start,
                    rtol,
                    atol,
                );
                s.set_output(OutputType::Sparse);
                theirs(s.integrate().unwrap())
            }
            ("dop853", "ode_solvers") => {
                let mut s = ode_solvers::Dop853::new(
                    ForOdeSolvers(model.clone()),
                    0.0,
                    span,
                    1.0,
                    start,
                    rtol,
                    atol,
                );
                s.set_output(OutputType::Sparse);
                theirs(s.integrate().unwrap())
            }
            other => panic!("unknown method and tool {other:?}"),
        };
        total.accepted_steps += stats.accepted_steps;
        total.rejected_steps += stats.rejected_steps;
        total.rhs_evaluations += stats.rhs_evaluations;
    }
    println!(
        "{method} {tool}: {} steps, {} rejected, {} right-hand side evaluations",
        total.accepted_steps, total.rejected_steps, total.rhs_evaluations
    );
}

/// The `events-METHOD-WATCHED` case: one `simulate` of the 10 orbits with those events.
fn events_case(case: &str) -> Stats {
    use springsat::events::SatelliteEvent;
    let parts: Vec<&str> = case.split('-').collect();
    let (method, variant, watched) = match parts[..] {
        ["events", "dop853", "b", watched] => (springsat::Method::Dop853, VARIANTS[1], watched),
        ["events", "dop853", watched] => (springsat::Method::Dop853, VARIANTS[0], watched),
        ["events", "rkn12", watched] => (springsat::Method::Rkn12, VARIANTS[0], watched),
        _ => panic!("unknown events case {case}"),
    };
    let problem = Problem::new(variant);
    let events = match watched {
        "none" => vec![],
        "impact" => vec![SatelliteEvent::impact()],
        "slack" => vec![SatelliteEvent::impact(), SatelliteEvent::slack()],
        "callable" => vec![
            SatelliteEvent::impact(),
            SatelliteEvent::on_relative("far", |_, s| s.separation_vector.norm() + 1.0),
        ],
        other => panic!("unknown events {other}"),
    };
    let options = springsat::SimulationOptions::default()
        .with_method(method)
        .with_rtol(1e-10)
        .with_t_eval(vec![problem.span])
        .with_events(events);
    let initial = springsat::Initial::Relative(problem.start);
    springsat::simulate(&problem.params, &initial, (0.0, problem.span), &options)
        .unwrap()
        .stats
}

/// 1000 evaluations of `system`'s right-hand side in a dependent chain: each one's input depends
/// on the last one's output, as in a step's stages; the tiny factor keeps the state near `y0`.
fn chain<S: OdeSystem<12>>(system: &S, y0: [f64; 12]) -> Stats {
    let mut y = y0;
    let mut f = [0.0; 12];
    for _ in 0..1000 {
        system.rhs(0.0, std::hint::black_box(&y), &mut f);
        for (yi, fi) in y.iter_mut().zip(&f) {
            *yi += 1e-12 * fi;
        }
    }
    std::hint::black_box(&y);
    let mut stats = Stats::default();
    stats.rhs_evaluations = 1000;
    stats
}

/// The 10 orbits of variant A through `simulate` in the rotating or the deviation formulation
/// (`dop853-rotating`, `dop853-deviation`, `rkn12-deviation`), at rtol 1e-10.
fn formulation_run(problem: &Problem, case: &str) -> Stats {
    let eq = springsat::radial(&problem.params, springsat_benches::R1).unwrap();
    let (method, formulation) = match case {
        "dop853-rotating" => (springsat::Method::Dop853, springsat::Formulation::Rotating),
        "dop853-deviation" => (
            springsat::Method::Dop853,
            springsat::Formulation::Deviation(eq.reference()),
        ),
        _ => (
            springsat::Method::Rkn12,
            springsat::Formulation::Deviation(eq.reference()),
        ),
    };
    let options = springsat::SimulationOptions::default()
        .with_method(method)
        .with_formulation(formulation)
        .with_rotating_omega(eq.omega())
        .with_rtol(1e-10)
        .with_t_eval(vec![problem.span]);
    let initial = springsat::Initial::Relative(problem.start);
    springsat::simulate(&problem.params, &initial, (0.0, problem.span), &options)
        .unwrap()
        .stats
}

/// `lanes-<method>-<L>`: 16 starts near variant A's (B's for dop853) over one orbit through
/// `simulate_many` on one thread in `L` lanes, at rtol 1e-10; the counts are summed over runs.
fn lanes_run(case: &str) -> Stats {
    let mut parts = case.split('-').skip(1);
    let method = parts.next().unwrap_or("rkn12");
    let lanes: usize = parts.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let (variant, method) = if method == "dop853" {
        (VARIANTS[1], springsat::Method::Dop853)
    } else {
        (VARIANTS[0], springsat::Method::Rkn12)
    };
    let problem = Problem::new(variant);
    let runs: Vec<springsat::ensemble::Run> = (0..16)
        .map(|i| {
            let mut start = problem.start;
            start.separation_velocity.x += 1e-5 * f64::from(i);
            springsat::ensemble::Run {
                params: problem.params,
                initial: springsat::Initial::Relative(start),
                formulation: None,
            }
        })
        .collect();
    let options = springsat::SimulationOptions::default()
        .with_method(method)
        .with_rtol(1e-10)
        .with_t_eval(vec![problem.span / 10.0]);
    let ensemble = springsat::ensemble::simulate_many(
        &runs,
        (0.0, problem.span / 10.0),
        &options,
        &springsat::ensemble::EnsembleOptions::default()
            .with_threads(1)
            .with_lanes(lanes),
        &springsat::ensemble::Control::new(),
    )
    .unwrap();
    let mut total = Stats::default();
    for stats in &ensemble.stats {
        total.accepted_steps += stats.accepted_steps;
        total.rejected_steps += stats.rejected_steps;
        total.rhs_evaluations += stats.rhs_evaluations;
    }
    total
}

/// `ode_solvers`' counts as springsat's.
fn theirs(stats: ode_solvers::dop_shared::Stats) -> Stats {
    let mut out = Stats::default();
    out.rhs_evaluations = stats.num_eval as usize;
    out.accepted_steps = stats.accepted_steps as usize;
    out.rejected_steps = stats.rejected_steps as usize;
    out
}
