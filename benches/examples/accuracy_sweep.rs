//! The accuracy sweep: every formulation and error-controlled method over a grid of
//! friction rates `mu/m_red` and spring rates `k/m_red`, each run compared with a much
//! tighter run of the relative formulation, as the ratio of its actual error to the error it
//! was asked for. Run outside CI (the whole grid at three tolerances takes some 8 minutes of
//! one core, BENCHMARKS.md; `--threads` shares the cells among threads):
//!
//! ```text
//! cargo run --release -p springsat-benches --example accuracy_sweep -- [--rtol 1e-6,1e-9,1e-12] [--quick] [--cell K,c] [--runs] [--threads N]
//! cargo run --release -p springsat-benches --example accuracy_sweep -- --benchmark-problem [--rtol ...]
//! cargo run --release -p springsat-benches --example accuracy_sweep -- --help
//! ```
//!
//! The grid: `mu/m_red` in {0, 1e-4, 1e-3, 1e-2, 0.1, 1, 10} 1/s and `k/m_red` in {1e-5,
//! 1e-4, ..., 1e6} 1/s^2 (m1 = m2 = 10 kg, l = 2 m), and the hostile trial's stiff link
//! (k = 1e6, mu = 2.5: 447 rad/s, friction 0.5 1/s). Each cell starts near its radial
//! stationary motion at r1 = 7000002 m (the along-track one at 7000 km where the spring is
//! too soft for a radial one), the separation moved by 1 cm along itself and 10 cm across
//! (along the track for the radial motion), and its velocity by 0.1 mm/s out of the orbit's
//! plane; it runs for one orbit, or 300 s for links faster than 1 rad/s (the orbit would
//! take millions of steps at their stability limit). `--quick` keeps every other spring
//! rate and the friction rates 0, 1e-2 and 1; `--cell K,c` runs one cell; `--runs` prints
//! every run's ratios, where and what they were. `--benchmark-problem` prints instead the
//! cost and the separation error of the benchmark problem of BENCHMARKS.md at each rtol.
//!
//! Each run is compared at 41 times with the relative formulation's DOP853 at rtol 1e-14
//! (its steps at most half a radian of the fastest internal rate, well inside the stability
//! limit), whose own error is taken as its difference from the same at 1e-13, and at least
//! 1e-14 of the block, in the blocks of the relative state (inertial frame): `com`,
//! `separation_vector`, `com_velocity`, `separation_velocity`. The requested error of a block
//! at a time is `rtol |block| + atol`, `|block|` its largest magnitude over the run so far (a
//! global error is made of the local errors of every step before, each relative to the block
//! then: an oscillation's velocity passing through zero does not make the error asked of it
//! vanish) and `atol` the run's own default for it: for the relative formulation its
//! blocks'; for the deviation formulation its deviations' (and `|block|` the deviation from
//! the reference motion); for the inertial and rotating ones, the centre of mass and its
//! velocity at the points' tolerances, the separation and its velocity at the relative
//! formulation's, at least `SEPARATION_FLOOR` eps |r| (times the fastest internal rate for
//! the velocity), what their step control holds them to
//! (`DefaultTolerances::separation_tolerance`). A ratio is "undetermined" when the
//! reference's own error exceeds a tenth of the error measured.
//!
//! Prints, per rtol, formulation and method, the worst ratio of each block over the grid
//! with its cell and the run's accepted steps, the worst ratio per accepted step (what
//! global accumulation explains is up to one: each accepted step errs by at most its
//! tolerance, and in these neutral or damped motions the errors add up at most linearly),
//! the runs that Hairer's test found stiff, and the worst ratio per cell at each rtol.

use nalgebra::Vector3;
use springsat::frames::inertial_to_rotating;
use springsat::model::{Deviation, Inertial, Reference, Relative, RelativeState, Rotating};
use springsat::simulate::{DefaultTolerances, SEPARATION_FLOOR};
use springsat::{
    Equilibrium, Formulation, Initial, Method, Params, SimulationOptions, Trajectory, along_track,
    radial, simulate,
};
use std::fmt::Write as _;

/// The relative state's blocks, as the tables name them.
const BLOCKS: [&str; 4] = ["com", "d", "V", "d'"];

/// One cell of the grid.
#[derive(Debug, Clone, Copy)]
struct Cell {
    /// `k/m_red`, 1/s^2.
    spring: f64,
    /// `mu/m_red`, 1/s.
    friction: f64,
}

impl Cell {
    fn params(&self) -> Params {
        let p = Params::default();
        let m_red = p.reduced_mass();
        Params {
            k: self.spring * m_red,
            mu: self.friction * m_red,
            ..p
        }
    }

    fn name(&self) -> String {
        format!("K={:.0e} c={}", self.spring, friction_name(self.friction))
    }
}

fn friction_name(c: f64) -> String {
    if c == 0.0 {
        "0".into()
    } else {
        format!("{c:.0e}")
    }
}

/// The stationary motion a cell starts near, and the start.
fn start(p: &Params) -> (Equilibrium, RelativeState) {
    let eq = radial(p, 7_000_002.0)
        .or_else(|_| along_track(p, 7.0e6))
        .expect("a radial or an along-track stationary motion");
    let mut s = eq.relative_state();
    let d = s.separation_vector;
    let along = d / d.norm();
    let across = Vector3::z().cross(&along);
    s.separation_vector += 0.01 * along + 0.1 * across;
    s.separation_velocity.z += 1e-4;
    (eq, s)
}

/// One run's ratios, per block: the worst over the output times of the error over the
/// requested error, and whether the reference could tell it.
#[derive(Debug, Clone, Copy)]
struct Ratios {
    worst: [f64; 4],
    /// Where (time, s) and what (error, requested error) each worst ratio was.
    at: [(f64, f64, f64); 4],
    determined: [bool; 4],
    steps: usize,
    stiff: Option<f64>,
}

/// What a run was asked for: per block, `rtol |block| + atol`, where `|block|` is measured on
/// the run's own variables.
struct Requested {
    rtol: f64,
    atol: [f64; 4],
    /// The deviation formulation's reference motion, whose deviations carry the tolerance.
    reference: Option<Reference>,
}

impl Requested {
    /// The magnitudes of the blocks at `t`, on the run's own variables.
    fn magnitudes(&self, t: f64, state: &RelativeState) -> [f64; 4] {
        match &self.reference {
            Some(reference) => {
                let r = reference.state_at(t);
                [
                    (state.com - r.com).norm(),
                    (state.separation_vector - r.separation_vector).norm(),
                    (state.com_velocity - r.com_velocity).norm(),
                    (state.separation_velocity - r.separation_velocity).norm(),
                ]
            }
            None => [
                state.com.norm(),
                state.separation_vector.norm(),
                state.com_velocity.norm(),
                state.separation_velocity.norm(),
            ],
        }
    }

    /// The requested error for blocks whose magnitudes over the run so far reached `largest`.
    fn at(&self, largest: &[f64; 4]) -> [f64; 4] {
        std::array::from_fn(|b| self.rtol * largest[b] + self.atol[b])
    }
}

fn blocks(s: &RelativeState) -> [Vector3<f64>; 4] {
    [
        s.com,
        s.separation_vector,
        s.com_velocity,
        s.separation_velocity,
    ]
}

/// The requested errors of a run of `formulation` at `rtol` from `s`.
fn requested(p: &Params, formulation: &Formulation, rtol: f64, s: &RelativeState) -> Requested {
    let per_block = |atol: [f64; 12]| -> [f64; 4] { std::array::from_fn(|b| atol[3 * b]) };
    match formulation {
        Formulation::Relative => Requested {
            rtol,
            atol: per_block(
                Relative::new(*p)
                    .default_atol(rtol, &s.to_flat())
                    .components(),
            ),
            reference: None,
        },
        Formulation::Deviation(reference) => {
            let model = Deviation::new(*p, reference).expect("the stationary motion's reference");
            let y0 = model.state_from_relative(0.0, s);
            Requested {
                rtol,
                atol: per_block(model.default_atol(rtol, &y0).components()),
                reference: Some(*reference),
            }
        }
        Formulation::Inertial | Formulation::Rotating => {
            // The centre of mass and its velocity at the points' tolerances; the separation
            // and its velocity at the relative formulation's, never below their floor (what
            // `DefaultTolerances::separation_tolerance` holds them to).
            let inertial = s.to_state(p);
            let atol = if *formulation == Formulation::Inertial {
                Inertial::new(*p)
                    .default_atol(rtol, &inertial.to_flat())
                    .components()
            } else {
                let omega = rotating_omega(p, s);
                let y0 = inertial_to_rotating(&inertial, omega, 0.0).to_flat();
                Rotating::new(*p, omega)
                    .default_atol(rtol, &y0)
                    .components()
            };
            let relative = Relative::new(*p)
                .default_atol(rtol, &s.to_flat())
                .components();
            let radius = inertial.r1.norm().max(inertial.r2.norm());
            let floor = SEPARATION_FLOOR * f64::EPSILON * radius;
            Requested {
                rtol,
                atol: [
                    atol[0],
                    relative[3].max(floor),
                    atol[6],
                    relative[9].max(floor * internal_rate(p, s.com.norm())),
                ],
                reference: None,
            }
        }
        _ => unreachable!("the four formulations"),
    }
}

/// The fastest rate of the internal motion at `radius` (m): the orbital rate, the spring's
/// or the friction's, 1/s.
fn internal_rate(p: &Params, radius: f64) -> f64 {
    let m_red = p.reduced_mass();
    (p.gm / radius.powi(3))
        .sqrt()
        .max((p.k / m_red).sqrt())
        .max(p.mu / m_red)
}

/// The orbital rate of the start, the rotating formulation's frame rate.
fn rotating_omega(p: &Params, s: &RelativeState) -> f64 {
    let r = s.com.norm();
    (p.gm / (r * r * r)).sqrt()
}

fn options(times: &[f64]) -> SimulationOptions {
    SimulationOptions::default()
        .with_t_eval(times.to_vec())
        .with_max_steps(20_000_000)
        .with_events(Vec::new())
}

fn run_ratios(
    run: &Trajectory,
    reference: &Trajectory,
    check: &Trajectory,
    asked: &Requested,
) -> Ratios {
    let mut worst = [0.0f64; 4];
    let mut at = [(0.0, 0.0, 0.0); 4];
    let mut determined = [true; 4];
    let mut largest = [0.0f64; 4];
    for i in 0..reference.t.len() {
        let now = asked.magnitudes(reference.t[i], &run.relative[i]);
        for b in 0..4 {
            largest[b] = largest[b].max(now[b]);
        }
        let req = asked.at(&largest);
        let (got, want, other) = (
            blocks(&run.relative[i]),
            blocks(&reference.relative[i]),
            blocks(&check.relative[i]),
        );
        for b in 0..4 {
            let error = (got[b] - want[b]).norm();
            // The reference's own error: at least its difference from the looser check, and
            // at least its tolerance, 1e-14 of the block (the two references' errors may
            // agree, the centre of mass's most).
            let bound = (other[b] - want[b]).norm().max(1e-14 * want[b].norm());
            let ratio = error / req[b];
            if ratio > worst[b] {
                worst[b] = ratio;
                at[b] = (reference.t[i], error, req[b]);
                determined[b] = bound <= 0.1 * error;
            }
        }
    }
    Ratios {
        worst,
        at,
        determined,
        steps: run.stats.accepted_steps,
        stiff: run.stiff_at,
    }
}

/// One configuration: a formulation, a method and a tolerance.
#[derive(Debug, Clone)]
struct Config {
    formulation: &'static str,
    method: Method,
    rtol: f64,
}

struct Outcome {
    config: usize,
    cell: Cell,
    result: Result<Ratios, String>,
}

/// `--benchmark-problem`: the benchmark problem of BENCHMARKS.md (variants A, B, C over ten
/// orbits, relative formulation, default atol) at each rtol and method: accepted and
/// rejected steps, evaluations, and the separation's largest error at 101 times against
/// DOP853 at rtol 1e-14.
fn benchmark_problem(rtols: &[f64]) {
    println!("| variant | method | rtol | steps | rejected | evaluations | separation error |");
    println!("|---|---|---|---|---|---|---|");
    for variant in springsat_benches::VARIANTS {
        let problem = springsat_benches::Problem::new(variant);
        let span = problem.span;
        // Within the span however `span * i / 100` rounds.
        let times: Vec<f64> = (0..=100)
            .map(|i| (span * f64::from(i) / 100.0).min(span))
            .collect();
        let base = SimulationOptions::default()
            .with_t_eval(times)
            .with_max_steps(20_000_000);
        let initial = Initial::Relative(problem.start);
        let reference = simulate(
            &problem.params,
            &initial,
            (0.0, span),
            &base.clone().with_method(Method::Dop853).with_rtol(1e-14),
        )
        .expect("valid settings");
        assert!(reference.success(), "{}", reference.message());
        for method in [Method::Auto, Method::Dop853, Method::Dopri5] {
            for &rtol in rtols {
                let run = simulate(
                    &problem.params,
                    &initial,
                    (0.0, span),
                    &base.clone().with_method(method).with_rtol(rtol),
                )
                .expect("valid settings");
                let error = run
                    .relative
                    .iter()
                    .zip(&reference.relative)
                    .map(|(a, b)| (a.separation_vector - b.separation_vector).norm())
                    .fold(0.0, f64::max);
                println!(
                    "| {} | {} | {rtol:.0e} | {} | {} | {} | {error:.2e} m |",
                    variant.name,
                    method
                        .resolved(&problem.params, &Formulation::Relative)
                        .as_str(),
                    run.stats.accepted_steps,
                    run.stats.rejected_steps,
                    run.stats.rhs_evaluations
                );
            }
        }
    }
}

/// The command line's usage, printed by `--help` and with a refusal.
const USAGE: &str = "\
usage: accuracy_sweep [--rtol R1,R2,...] [--quick] [--cell K,c] [--runs] [--threads N]
       accuracy_sweep --benchmark-problem [--rtol R1,R2,...]

  --rtol R1,R2,...     relative tolerances of the runs (default 1e-6,1e-9,1e-12)
  --quick              every other spring rate, friction rates 0, 1e-2 and 1 only
  --cell K,c           one cell: k/m_red = K (1/s^2), mu/m_red = c (1/s)
  --runs               print every run's ratios, where and what they were
  --threads N          cells computed by N threads at once (default 1; the results do not
                       depend on it)
  --benchmark-problem  the cost and separation error of BENCHMARKS.md's benchmark problem
  --help               this text

Prints, per rtol, formulation and method, the worst ratio of actual to requested error of
each block of the relative state over the grid, the worst ratio per accepted step, the runs
Hairer's test found stiff, and the worst ratio per cell.";

/// Exits with the usage after saying what is wrong with the command line.
fn refuse(why: &str) -> ! {
    eprintln!("accuracy_sweep: {why}\n\n{USAGE}");
    std::process::exit(2)
}

/// The value after option `name`, if it is given, parsed by `parse`.
fn value<T>(args: &[String], name: &str, parse: impl Fn(&str) -> Option<T>) -> Option<T> {
    let i = args.iter().position(|a| a == name)?;
    let text = args
        .get(i + 1)
        .unwrap_or_else(|| refuse(&format!("{name} takes a value")));
    Some(parse(text).unwrap_or_else(|| refuse(&format!("{name} {text}: not a valid value"))))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
        return;
    }
    let mut expect_value = false;
    for a in &args {
        if expect_value {
            expect_value = false;
        } else if matches!(a.as_str(), "--rtol" | "--cell" | "--threads") {
            expect_value = true;
        } else if !matches!(a.as_str(), "--quick" | "--runs" | "--benchmark-problem") {
            refuse(&format!("unknown argument {a}"));
        }
    }
    let quick = args.iter().any(|a| a == "--quick");
    let rtols: Vec<f64> = value(&args, "--rtol", |list| {
        list.split(',')
            .map(|v| v.parse().ok().filter(|r: &f64| *r > 0.0 && r.is_finite()))
            .collect()
    })
    .unwrap_or_else(|| vec![1e-6, 1e-9, 1e-12]);
    let threads: usize =
        value(&args, "--threads", |n| n.parse().ok().filter(|&n| n > 0)).unwrap_or(1);
    if args.iter().any(|a| a == "--benchmark-problem") {
        benchmark_problem(&rtols);
        return;
    }
    let springs: Vec<f64> = (-5..=6)
        .filter(|e| !quick || e % 2 == 0)
        .map(|e| 10f64.powi(e))
        .collect();
    let frictions: Vec<f64> = if quick {
        vec![0.0, 1e-2, 1.0]
    } else {
        vec![0.0, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0]
    };
    let only: Option<(f64, f64)> = value(&args, "--cell", |v| {
        let (k, c) = v.split_once(',')?;
        Some((k.parse().ok()?, c.parse().ok()?))
    });
    let mut cells: Vec<Cell> = springs
        .iter()
        .flat_map(|&spring| {
            frictions
                .iter()
                .map(move |&friction| Cell { spring, friction })
        })
        .collect();
    // The hostile trial: k = 1e6, mu = 2.5 at m_red = 5 kg.
    cells.push(Cell {
        spring: 2e5,
        friction: 0.5,
    });
    if let Some((spring, friction)) = only {
        cells = vec![Cell { spring, friction }];
    }
    let methods = [Method::Dopri5, Method::Dop853, Method::Rkn12, Method::Auto];
    let mut configs = Vec::new();
    for &rtol in &rtols {
        for formulation in ["relative", "inertial", "rotating", "deviation"] {
            for method in methods {
                configs.push(Config {
                    formulation,
                    method,
                    rtol,
                });
            }
        }
    }
    let started = std::time::Instant::now();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut per_cell: Vec<(usize, Vec<Outcome>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(cell) = cells.get(i) else {
                            return done;
                        };
                        done.push((i, run_cell(cell, &configs)));
                        eprintln!(
                            "{} done after {:.0} s",
                            cell.name(),
                            started.elapsed().as_secs_f64()
                        );
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a cell's thread panicked"))
            .collect()
    });
    // The cells' order, whatever the threads.
    per_cell.sort_by_key(|(i, _)| *i);
    let outcomes: Vec<Outcome> = per_cell.into_iter().flat_map(|(_, o)| o).collect();
    if args.iter().any(|a| a == "--runs") {
        for o in &outcomes {
            let c = &configs[o.config];
            match &o.result {
                Ok(r) => println!(
                    "run {:.0e} {} {} {}: com {:.2} d {:.2} V {:.2} d' {:.2} (determined {:?}, at {:?}), {} steps, stiff {:?}",
                    c.rtol,
                    c.formulation,
                    c.method.as_str(),
                    o.cell.name(),
                    r.worst[0],
                    r.worst[1],
                    r.worst[2],
                    r.worst[3],
                    r.determined,
                    r.at,
                    r.steps,
                    r.stiff
                ),
                Err(e) => println!(
                    "run {:.0e} {} {} {}: {e}",
                    c.rtol,
                    c.formulation,
                    c.method.as_str(),
                    o.cell.name()
                ),
            }
        }
    }
    print!("{}", report(&configs, &outcomes, &rtols));
}

/// The outcomes of every configuration in `cell`.
fn run_cell(cell: &Cell, configs: &[Config]) -> Vec<Outcome> {
    let mut outcomes = Vec::new();
    let p = cell.params();
    let (eq, s) = start(&p);
    let omega = rotating_omega(&p, &s);
    let fast = (cell.spring.sqrt()).max(cell.friction);
    let span = if fast > 1.0 {
        300.0
    } else {
        2.0 * std::f64::consts::PI / omega
    };
    let times: Vec<f64> = (0..=40)
        .map(|i| (span * f64::from(i) / 40.0).min(span))
        .collect();
    let initial = Initial::Relative(s);
    // The references' steps are held to half a radian of the fastest internal rate,
    // a twelfth of DOP853's stability limit: at that limit a stiff link's references
    // (both of them alike) rang at a hundred times their tolerance.
    let reference_step = 0.5 / internal_rate(&p, s.com.norm());
    let reference_run = |rtol: f64| {
        simulate(
            &p,
            &initial,
            (0.0, span),
            &options(&times)
                .with_method(Method::Dop853)
                .with_rtol(rtol)
                .with_max_step(reference_step),
        )
        .expect("the reference's settings are valid")
    };
    let reference = reference_run(1e-14);
    let check = reference_run(1e-13);
    assert!(reference.success() && check.success(), "{}", cell.name());
    for (index, config) in configs.iter().enumerate() {
        let formulation = match config.formulation {
            "relative" => Formulation::Relative,
            "inertial" => Formulation::Inertial,
            "rotating" => Formulation::Rotating,
            _ => Formulation::Deviation(eq.reference()),
        };
        if config.method == Method::Rkn12 && (p.mu != 0.0 || formulation == Formulation::Rotating) {
            continue;
        }
        let mut o = options(&times)
            .with_method(config.method)
            .with_rtol(config.rtol)
            .with_formulation(formulation);
        o.rotating_omega = Some(omega);
        let result = match simulate(&p, &initial, (0.0, span), &o) {
            Ok(run) if run.success() => Ok(run_ratios(
                &run,
                &reference,
                &check,
                &requested(&p, &formulation, config.rtol, &s),
            )),
            Ok(run) => Err(run.message()),
            Err(error) => Err(error.to_string()),
        };
        outcomes.push(Outcome {
            config: index,
            cell: *cell,
            result,
        });
    }
    outcomes
}

/// A ratio with its cell and steps, as the tables print it.
fn cell_ratio(o: &Outcome, r: &Ratios, b: usize) -> String {
    format!("{:.2} {} ({} steps)", r.worst[b], o.cell.name(), r.steps)
}

/// The worst ratio of block `b` over `runs` that the reference could tell, and the worst it
/// could not, if higher.
fn worst_of<'a>(runs: &[&'a Outcome], b: usize) -> (Option<(&'a Outcome, Ratios)>, Option<f64>) {
    let ok = || {
        runs.iter()
            .filter_map(|o| o.result.as_ref().ok().map(|r| (*o, *r)))
    };
    let determined = ok()
        .filter(|(_, r)| r.determined[b])
        .max_by(|x, y| x.1.worst[b].total_cmp(&y.1.worst[b]));
    let undetermined = ok()
        .filter(|(_, r)| !r.determined[b])
        .map(|(_, r)| r.worst[b])
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
        .filter(|&u| determined.is_none_or(|(_, r)| u > r.worst[b]));
    (determined, undetermined)
}

fn report(configs: &[Config], outcomes: &[Outcome], rtols: &[f64]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| rtol | formulation | method | worst com | worst d | worst V | worst d' | worst ratio / steps | runs (stiff) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    for (index, config) in configs.iter().enumerate() {
        let runs: Vec<&Outcome> = outcomes.iter().filter(|o| o.config == index).collect();
        if runs.is_empty() {
            continue;
        }
        let mut line = format!(
            "| {:.0e} | {} | {} |",
            config.rtol,
            config.formulation,
            config.method.as_str()
        );
        for b in 0..4 {
            let (determined, undetermined) = worst_of(&runs, b);
            let text = determined.map_or_else(|| "-".to_string(), |(o, r)| cell_ratio(o, &r, b));
            let beyond =
                undetermined.map_or_else(String::new, |u| format!(" (undetermined up to {u:.2})"));
            let _ = write!(line, " {text}{beyond} |");
        }
        let per_step = runs
            .iter()
            .filter_map(|o| o.result.as_ref().ok().map(|r| (*o, *r)))
            .flat_map(|(o, r)| {
                (0..4)
                    .filter(move |&b| r.determined[b])
                    .map(move |b| (o, r, b, r.worst[b] / r.steps as f64))
            })
            .max_by(|x, y| x.3.total_cmp(&y.3));
        match per_step {
            Some((o, _, b, v)) => {
                let _ = write!(line, " {v:.1e} ({} {}) |", BLOCKS[b], o.cell.name());
            }
            None => line.push_str(" - |"),
        }
        let failed = runs.iter().filter(|o| o.result.is_err()).count();
        let stiff = runs
            .iter()
            .filter(|o| o.result.as_ref().is_ok_and(|r| r.stiff.is_some()))
            .count();
        let _ = writeln!(
            line,
            " {}{} ({stiff}) |",
            runs.len(),
            if failed > 0 {
                format!(", {failed} failed")
            } else {
                String::new()
            }
        );
        out.push_str(&line);
    }
    let _ = writeln!(out, "\nFailures:");
    for o in outcomes {
        if let Err(message) = &o.result {
            let c = &configs[o.config];
            let _ = writeln!(
                out,
                "- {:.0e} {} {} {}: {message}",
                c.rtol,
                c.formulation,
                c.method.as_str(),
                o.cell.name()
            );
        }
    }
    let _ = writeln!(out, "\nStiff (Hairer's test), first detected at t:");
    for o in outcomes {
        if let Ok(r) = &o.result
            && let Some(t) = r.stiff
        {
            let c = &configs[o.config];
            let _ = writeln!(
                out,
                "- {:.0e} {} {} {}: t = {t:.1} s, {} steps, worst ratio {:.2}",
                c.rtol,
                c.formulation,
                c.method.as_str(),
                o.cell.name(),
                r.steps,
                r.worst.iter().cloned().fold(0.0, f64::max)
            );
        }
    }
    let mut cells: Vec<Cell> = Vec::new();
    for o in outcomes {
        if !cells
            .iter()
            .any(|c| c.spring == o.cell.spring && c.friction == o.cell.friction)
        {
            cells.push(o.cell);
        }
    }
    for &rtol in rtols {
        let _ = writeln!(
            out,
            "\nWorst ratio the reference can tell, over the blocks, formulations and methods, per cell, rtol {rtol:.0e}:"
        );
        for cell in &cells {
            let runs: Vec<&Outcome> = outcomes
                .iter()
                .filter(|o| {
                    configs[o.config].rtol == rtol
                        && o.cell.spring == cell.spring
                        && o.cell.friction == cell.friction
                })
                .collect();
            let worst = (0..4)
                .filter_map(|b| worst_of(&runs, b).0.map(|(o, r)| (o, r, b)))
                .max_by(|x, y| x.1.worst[x.2].total_cmp(&y.1.worst[y.2]));
            if let Some((o, r, b)) = worst {
                let c = &configs[o.config];
                let _ = writeln!(
                    out,
                    "- {}: {:.2} ({} {} {}, {} steps)",
                    cell.name(),
                    r.worst[b],
                    c.formulation,
                    c.method.as_str(),
                    BLOCKS[b],
                    r.steps
                );
            }
        }
    }
    out
}
