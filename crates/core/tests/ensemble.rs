//! Ensembles: each run exactly its serial simulation (bit for bit, with 1 and 2 threads),
//! per-run parameters, starts and formulations, early stops and refused inputs confined to
//! their run, extremes against a dense sample of the same run, one interrupt for all.

mod common;

use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use common::problems::tumbling_start;
use nalgebra::Vector3;
use springsat::ensemble::{
    Control, Ensemble, EnsembleOptions, Extreme, Run, simulate_many, simulate_many_with_progress,
};
use springsat::model::RelativeState;
use springsat::ode::{Failure, INTERRUPT_INTERVAL, Status};
use springsat::{
    Error, Formulation, Initial, Method, Params, SatelliteEvent, SimulationOptions, Trajectory,
    radial, simulate,
};

fn params(k: f64) -> Params {
    Params {
        k,
        mu: 0.01,
        ..Params::default()
    }
}

/// Near a circular orbit at 7000 km, stretched, tilted and tumbling a little.
/// The shared tumbling start ([`tumbling_start`]) with `kick` m/s more of separation
/// velocity along the track.
fn start(kick: f64) -> RelativeState {
    tumbling_start(Params::default().gm, kick)
}

fn runs(count: usize) -> Vec<Run> {
    (0..count)
        .map(|i| Run {
            params: params(0.02 + 0.01 * i as f64),
            initial: Initial::Relative(start(1e-4 * i as f64)),
            formulation: None,
        })
        .collect()
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

fn threads(count: usize, extremes: bool) -> EnsembleOptions {
    EnsembleOptions::default()
        .with_threads(count)
        .with_extremes(extremes)
}

/// Run `i` of `ensemble` is `serial`, bit for bit.
fn assert_run_is(ensemble: &Ensemble, i: usize, serial: &Trajectory) {
    let n = ensemble.t.len();
    let length = ensemble.lengths[i];
    let block = i * n..i * n + length;
    if n > 0 {
        assert_eq!(bits(&ensemble.t[..length]), bits(&serial.t), "run {i}");
    } else {
        assert_eq!(length, 0);
    }
    let flat: Vec<f64> = ensemble.y[block.clone()]
        .iter()
        .flatten()
        .copied()
        .collect();
    let serial_flat: Vec<f64> = serial.y.iter().flatten().copied().collect();
    if n > 0 {
        assert_eq!(bits(&flat), bits(&serial_flat), "run {i}");
        let relative: Vec<f64> = ensemble.relative[block.clone()]
            .iter()
            .flat_map(|r| r.to_flat())
            .collect();
        let serial_relative: Vec<f64> = serial.relative.iter().flat_map(|r| r.to_flat()).collect();
        assert_eq!(bits(&relative), bits(&serial_relative), "run {i}");
        assert_eq!(
            bits(&ensemble.extension[block]),
            bits(&serial.extension),
            "run {i}"
        );
        // NaN after the run's last point.
        let rest = i * n + length..(i + 1) * n;
        assert!(
            ensemble.y[rest.clone()]
                .iter()
                .flatten()
                .all(|v| v.is_nan())
        );
        assert!(ensemble.extension[rest].iter().all(|v| v.is_nan()));
    }
    assert_eq!(
        ensemble.t_final[i].to_bits(),
        serial.t_final.to_bits(),
        "run {i}"
    );
    assert_eq!(bits(&ensemble.y_final[i]), bits(&serial.y_final), "run {i}");
    assert_eq!(
        bits(&ensemble.relative_final[i].to_flat()),
        bits(&serial.relative_final.to_flat()),
        "run {i}"
    );
    assert_eq!(ensemble.status[i], Ok(serial.status.clone()), "run {i}");
    // Extremes make every step build its interpolant: Dop853's costs three evaluations.
    let cost = |s: &springsat::ode::Stats| (s.accepted_steps, s.rejected_steps);
    assert_eq!(cost(&ensemble.stats[i]), cost(&serial.stats), "run {i}");
    if ensemble.extremes.is_none() {
        assert_eq!(ensemble.stats[i], serial.stats, "run {i}");
    }
    assert_eq!(ensemble.events[i], serial.events, "run {i}");
}

fn serial(run: &Run, t_span: (f64, f64), options: &SimulationOptions) -> Trajectory {
    let options = options
        .clone()
        .with_formulation(run.formulation.unwrap_or(options.formulation));
    simulate(&run.params, &run.initial, t_span, &options).unwrap()
}

#[test]
fn every_run_is_its_serial_simulation_bit_for_bit_whatever_the_threads() {
    let mut runs = runs(5);
    // A run with its own formulation: the deviation from its own radial motion.
    let p = params(0.05);
    let eq = radial(&p, 7_000_002.0).unwrap();
    let mut near = eq.relative_state();
    near.separation_velocity.z += 1e-4;
    runs.push(Run {
        params: p,
        initial: Initial::Relative(near),
        formulation: Some(Formulation::Deviation(eq.reference())),
    });
    let span = (0.0, 600.0);
    for (method, t_eval) in [
        (
            Method::Dopri5,
            Some((0..=12).map(|i| 50.0 * f64::from(i)).collect()),
        ),
        (Method::Dop853, None),
        (Method::Rk4 { dt: 3.0 }, Some(vec![0.0, 1.5, 300.0, 599.0])),
    ] {
        let adaptive = !matches!(method, Method::Rk4 { .. });
        let options = SimulationOptions::default()
            .with_method(method)
            .with_rtol(adaptive.then_some(1e-10))
            .with_t_eval(t_eval);
        let serial: Vec<Trajectory> = runs.iter().map(|r| serial(r, span, &options)).collect();
        for (count, extremes) in [(1, false), (2, false), (2, true)] {
            let control = Control::new();
            let ensemble =
                simulate_many(&runs, span, &options, &threads(count, extremes), &control).unwrap();
            assert_eq!(ensemble.runs(), runs.len());
            assert_eq!(control.done(), runs.len());
            for (i, s) in serial.iter().enumerate() {
                assert!(s.success());
                assert_run_is(&ensemble, i, s);
            }
        }
    }
}

#[test]
fn an_impact_stops_its_run_only_and_keeps_its_partial_output() {
    let mut runs = runs(3);
    // Dropped from 1 km above the surface, at rest: it falls in about 15 s.
    let low = 6_372_000.0;
    runs.insert(
        1,
        Run {
            params: params(0.05),
            initial: Initial::Relative(RelativeState {
                com: Vector3::new(low, 0.0, 0.0),
                com_velocity: Vector3::zeros(),
                ..start(0.0)
            }),
            formulation: None,
        },
    );
    let span = (0.0, 100.0);
    let options = SimulationOptions::default()
        .with_t_eval((0..=20).map(|i| 5.0 * f64::from(i)).collect::<Vec<_>>());
    let ensemble =
        simulate_many(&runs, span, &options, &threads(2, false), &Control::new()).unwrap();
    for (i, run) in runs.iter().enumerate() {
        let s = serial(run, span, &options);
        assert_run_is(&ensemble, i, &s);
        if i == 1 {
            assert!(matches!(s.status, Status::Event { index: 0, .. }));
            assert!(ensemble.lengths[1] > 1 && ensemble.lengths[1] < 21);
            assert!(ensemble.t_final[1] > 5.0 && ensemble.t_final[1] < 30.0);
        } else {
            assert_eq!(s.status, Status::Finished);
            assert_eq!(ensemble.lengths[i], 21);
        }
    }
    let impacts = ensemble.first_event_times("impact");
    assert_eq!(impacts[1], Some(ensemble.events[1][0].t));
    assert_eq!(ensemble.events[1][0].t, ensemble.t_final[1]);
    assert!(
        impacts
            .iter()
            .enumerate()
            .all(|(i, t)| t.is_some() == (i == 1))
    );
}

#[test]
fn a_refused_input_fails_its_run_only() {
    let mut runs = runs(3);
    runs[1].initial = Initial::Relative(RelativeState {
        separation_vector: Vector3::zeros(),
        ..start(0.0)
    });
    runs[2].params.k = -1.0;
    runs.push(runs[0]);
    let span = (0.0, 200.0);
    let options = SimulationOptions::default().with_t_eval(vec![0.0, 100.0, 200.0]);
    let ensemble =
        simulate_many(&runs, span, &options, &threads(2, true), &Control::new()).unwrap();
    assert!(
        matches!(&ensemble.status[1], Err(Error::InvalidState { name, .. }) if name == "separation")
    );
    assert!(matches!(
        &ensemble.status[2],
        Err(Error::InvalidParameter { .. })
    ));
    for i in [1, 2] {
        assert_eq!(ensemble.lengths[i], 0);
        assert!(ensemble.t_final[i].is_nan() && ensemble.y_final[i].iter().all(|v| v.is_nan()));
        assert!(ensemble.extremes.as_ref().unwrap()[i].roll.max.is_nan());
    }
    for i in [0, 3] {
        assert_eq!(ensemble.status[i], Ok(Status::Finished));
        assert_eq!(ensemble.lengths[i], 3);
    }
}

#[test]
fn shared_settings_that_break_a_rule_are_errors() {
    let runs = runs(2);
    let many = vec![runs[0]; 1 << 16];
    let default = SimulationOptions::default();
    // (runs, span, options, threads, the setting the error must name)
    let cases: [(&[Run], f64, SimulationOptions, usize, &str); 5] = [
        (&runs, 10.0, default.clone(), 0, "threads"),
        (
            &runs,
            10.0,
            default.clone().with_t_eval(vec![0.0, 20.0]),
            1,
            "t_eval",
        ),
        (&runs, 10.0, default.clone().with_rtol(0.0), 1, "rtol"),
        (
            &runs,
            10.0,
            default
                .clone()
                .with_method(Method::Stormer { dt: 1.0, order: 20 }),
            1,
            "order",
        ),
        // An output grid too large to allocate is an error, not an abort.
        (
            &many,
            11.0,
            default.with_t_eval(
                (0..1 << 20)
                    .map(|i| f64::from(i) * 1e-5)
                    .collect::<Vec<_>>(),
            ),
            1,
            "t_eval",
        ),
    ];
    for (runs, end, options, count, setting) in cases {
        let error = simulate_many(
            runs,
            (0.0, end),
            &options,
            &threads(count, false),
            &Control::new(),
        )
        .unwrap_err();
        assert!(
            matches!(error, Error::InvalidSetting { name, .. } if name == setting),
            "{setting}: {error}"
        );
    }
}

#[test]
fn output_sizes_are_checked_for_the_whole_ensemble_before_it_runs() {
    let runs = runs(3);
    let grid: Vec<f64> = (0..5).map(|i| 2.0 * f64::from(i)).collect();
    let options = SimulationOptions::default().with_t_eval(grid.clone());
    let refuse = |options: &SimulationOptions, ensemble: &EnsembleOptions| {
        simulate_many(&runs, (0.0, 8.0), options, ensemble, &Control::new()).unwrap_err()
    };
    // A grid above each run's limit refuses the ensemble before anything is allocated (the
    // grid is every run's).
    let error = refuse(
        &options.clone().with_max_output_points(4),
        &threads(1, false),
    );
    let text = error.to_string();
    assert!(
        matches!(error, Error::InvalidSetting { name: "t_eval", .. })
            && text.contains("max_output_points = 4"),
        "{text}"
    );
    // Each run within its limit, 3 runs x 5 times = 15 points above a total of 14.
    let total = |points| threads(1, false).with_max_total_output_points(points);
    let error = refuse(&options, &total(14));
    let text = error.to_string();
    assert!(
        matches!(error, Error::InvalidSetting { name: "t_eval", .. })
            && text.contains("3 runs of 5 output times")
            && text.contains("max_total_output_points = 14"),
        "{text}"
    );
    // At the limit they run; no grid holds no point, whatever the runs.
    let ensemble = simulate_many(&runs, (0.0, 8.0), &options, &total(15), &Control::new())
        .expect("15 points within a limit of 15");
    assert_eq!(ensemble.lengths, vec![5; 3]);
    let no_grid = SimulationOptions::default();
    simulate_many(&runs, (0.0, 8.0), &no_grid, &total(0), &Control::new())
        .expect("no output times: no output point");
    assert_eq!(
        springsat::ensemble::DEFAULT_MAX_TOTAL_OUTPUT_POINTS,
        springsat::DEFAULT_MAX_OUTPUT_POINTS
    );
}

#[test]
fn a_method_that_cannot_integrate_a_run_refuses_the_ensemble_naming_the_run() {
    // RKN12 takes no friction: runs 0 and 1 are without, run 2 is the first with.
    let mut runs = runs(4);
    runs[0].params.mu = 0.0;
    runs[1].params.mu = 0.0;
    let options = SimulationOptions::default().with_method(Method::Rkn12);
    let error = simulate_many(
        &runs,
        (0.0, 10.0),
        &options,
        &threads(1, false),
        &Control::new(),
    )
    .unwrap_err();
    let text = error.to_string();
    assert!(
        matches!(error, Error::InvalidSetting { name: "method", .. }) && text.contains("run 2 "),
        "{text}"
    );
    // "auto" chooses for each run: RKN12 for runs 0 and 1, DOP853 for the others.
    let auto = SimulationOptions::default().with_method(Method::Auto);
    let ensemble = simulate_many(
        &runs,
        (0.0, 10.0),
        &auto,
        &threads(1, false),
        &Control::new(),
    )
    .expect("auto integrates every run");
    assert!(ensemble.status.iter().all(Result::is_ok));
}

#[test]
fn one_interrupt_stops_every_run() {
    // Runs of ten million steps each, and one interrupt, from inside whichever run first
    // reaches `t = 1000` s (an event function that never crosses zero but watches the time):
    // every run is then either under way, and stops at its next question (every
    // INTERRUPT_INTERVAL steps), or not yet started, and stops at its start. Each run
    // reaches 1000 s only if no other interrupted before, so each ends by 1000 s plus one
    // interval, however fast or slow the machine.
    let runs = runs(4);
    let control = Arc::new(Control::new());
    let fired = Arc::new(AtomicBool::new(false));
    let interrupter = {
        let (control, fired) = (Arc::clone(&control), Arc::clone(&fired));
        SatelliteEvent::on_state("interrupter", move |t, _| {
            if t >= 1000.0 && !fired.swap(true, Ordering::SeqCst) {
                control.interrupt();
            }
            1.0
        })
    };
    let dt = 1.0;
    let options = SimulationOptions::default()
        .with_method(Method::Rk4 { dt })
        .with_max_steps(20_000_000)
        .with_t_eval(vec![0.0, 1.0e7])
        .with_events(vec![interrupter]);
    let ensemble =
        simulate_many(&runs, (0.0, 1.0e7), &options, &threads(2, false), &control).unwrap();
    assert!(fired.load(Ordering::SeqCst) && control.is_interrupted());
    assert_eq!(control.done(), runs.len());
    let latest = 1000.0 + INTERRUPT_INTERVAL as f64 * dt;
    for i in 0..runs.len() {
        let t = ensemble.t_final[i];
        assert_eq!(
            ensemble.status[i],
            Ok(Status::Failed(Failure::Interrupted { t })),
            "run {i}"
        );
        assert!(t <= latest && ensemble.lengths[i] == 1, "run {i}: {t}");
    }
    // Interrupted before it starts: every run stops at its start.
    let ensemble =
        simulate_many(&runs, (0.0, 1.0e7), &options, &threads(1, true), &control).unwrap();
    for i in 0..runs.len() {
        assert_eq!(
            ensemble.status[i],
            Ok(Status::Failed(Failure::Interrupted { t: 0.0 }))
        );
        let roll = ensemble.extremes.as_ref().unwrap()[i].roll;
        assert_eq!((roll.t_min, roll.t_max), (0.0, 0.0));
    }
}

#[test]
fn one_progress_hook_shared_by_the_threads_counts_the_runs_and_stops_every_run() {
    let runs = runs(4);
    let total = runs.len() as f64;
    // Counting: told 0 before the runs and each count of runs done once, up to all.
    let seen = Mutex::new(Vec::new());
    let record = |done: f64, all: f64| {
        assert_eq!(all, total);
        seen.lock().unwrap().push(done);
        ControlFlow::Continue(())
    };
    let options = SimulationOptions::default().with_t_eval(vec![0.0, 300.0, 600.0]);
    let control = Control::new();
    let counted = simulate_many_with_progress(
        &runs,
        (0.0, 600.0),
        &options,
        &threads(2, false),
        &control,
        &record,
    )
    .unwrap();
    let plain = simulate_many(
        &runs,
        (0.0, 600.0),
        &options,
        &threads(2, false),
        &Control::new(),
    );
    assert_eq!(counted, plain.unwrap());
    let mut seen = seen.into_inner().unwrap();
    assert_eq!(seen[0], 0.0);
    seen.sort_by(f64::total_cmp);
    assert_eq!(seen, [0.0, 1.0, 2.0, 3.0, 4.0]);
    assert!(!control.is_interrupted());
    // Stopping: `Break` interrupts the control, which every run's driver polls.
    let calls = AtomicUsize::new(0);
    let stop = |_: f64, _: f64| {
        calls.fetch_add(1, Ordering::Relaxed);
        ControlFlow::Break(())
    };
    let control = Control::new();
    let long = SimulationOptions::default()
        .with_method(Method::Rk4 { dt: 1.0 })
        .with_max_steps(20_000_000)
        .with_t_eval(vec![0.0, 1.0e7]);
    let stopped = simulate_many_with_progress(
        &runs,
        (0.0, 1.0e7),
        &long,
        &threads(2, false),
        &control,
        &stop,
    )
    .unwrap();
    assert!(control.is_interrupted());
    assert_eq!(calls.load(Ordering::Relaxed), runs.len() + 1);
    for i in 0..runs.len() {
        assert_eq!(
            stopped.status[i],
            Ok(Status::Failed(Failure::Interrupted { t: 0.0 })),
            "run {i}"
        );
    }
}

/// The values of one quantity over a sample, and its run's extreme.
struct Quantity<'a> {
    name: &'a str,
    sample: Vec<f64>,
    reference: Vec<f64>,
    extreme: Extreme,
}

/// The extremes of a run against a dense sample of the same run (the same steps and
/// interpolants, on a grid of spacing `delta`) and against a far more accurate run on the
/// grid: no sample exceeds them by more than the interpolant's measured error, they exceed
/// the samples by at most that plus what the grid can miss (an eighth of the largest second
/// difference), and their times are within a spacing of samples as extreme. Returns whether
/// the extension's extremes fall inside steps, beyond every step end.
fn assert_extremes_match_a_dense_sample(
    run: &Run,
    span: (f64, f64),
    options: &SimulationOptions,
) -> bool {
    let ensemble =
        simulate_many(&[*run], span, options, &threads(1, true), &Control::new()).unwrap();
    let extremes = ensemble.extremes.unwrap()[0];
    let delta = 0.25;
    let count = ((span.1 - span.0) / delta).round() as usize;
    let times: Vec<f64> = (0..=count).map(|i| span.0 + delta * i as f64).collect();
    let sampled = |options: &SimulationOptions| {
        let o = options.clone().with_t_eval(times.clone());
        let s = simulate(&run.params, &run.initial, span, &o).unwrap();
        assert_eq!(s.t.len(), times.len());
        s
    };
    let sample = sampled(options);
    let reference = sampled(
        &SimulationOptions::default()
            .with_method(Method::Dop853)
            .with_rtol(1e-13),
    );
    let steps = simulate(
        &run.params,
        &run.initial,
        span,
        &options.clone().with_t_eval(None),
    )
    .unwrap();
    let (a, b) = (
        sample.attitudes(&run.params),
        reference.attitudes(&run.params),
    );
    // The tension k x + mu |d|', N.
    let p = run.params;
    let tension = |extension: &[f64], attitudes: &[springsat::model::Attitude]| -> Vec<f64> {
        extension
            .iter()
            .zip(attitudes)
            .map(|(x, a)| p.k * x + p.mu * a.separation_rate)
            .collect()
    };
    let quantities = [
        Quantity {
            name: "separation",
            sample: a.iter().map(|x| x.separation).collect(),
            reference: b.iter().map(|x| x.separation).collect(),
            extreme: extremes.separation,
        },
        Quantity {
            name: "extension",
            sample: sample.extension.clone(),
            reference: reference.extension.clone(),
            extreme: extremes.extension,
        },
        Quantity {
            name: "tension",
            sample: tension(&sample.extension, &a),
            reference: tension(&reference.extension, &b),
            extreme: extremes.tension,
        },
        Quantity {
            name: "pitch",
            sample: a.iter().map(|x| x.pitch).collect(),
            reference: b.iter().map(|x| x.pitch).collect(),
            extreme: extremes.pitch,
        },
        Quantity {
            name: "roll",
            sample: a.iter().map(|x| x.roll).collect(),
            reference: b.iter().map(|x| x.roll).collect(),
            extreme: extremes.roll,
        },
    ];
    for q in &quantities {
        let scale = q.sample.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let error = q
            .sample
            .iter()
            .zip(&q.reference)
            .fold(0.0f64, |m, (s, r)| m.max((s - r).abs()))
            + 4.0 * f64::EPSILON * scale;
        let missed = q
            .sample
            .windows(3)
            .fold(0.0f64, |m, w| m.max((w[0] - 2.0 * w[1] + w[2]).abs()))
            / 8.0;
        let (lowest, highest) = q
            .sample
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let e = q.extreme;
        let name = q.name;
        assert!(
            lowest >= e.min - error,
            "{name}: sample {lowest} below min {}",
            e.min
        );
        assert!(
            highest <= e.max + error,
            "{name}: sample {highest} above max {}",
            e.max
        );
        assert!(
            e.min >= lowest - missed - error,
            "{name}: min {} vs {lowest} ({missed})",
            e.min
        );
        assert!(
            e.max <= highest + missed + error,
            "{name}: max {} vs {highest} ({missed})",
            e.max
        );
        // Near the extreme's time there is a sample as extreme as every other.
        let near = |t: f64| {
            q.sample
                .iter()
                .zip(&times)
                .filter(move |(_, s)| (**s - t).abs() <= delta)
                .map(|(v, _)| *v)
        };
        assert!(
            near(e.t_min).fold(f64::INFINITY, f64::min) <= lowest + missed + 2.0 * error,
            "{name}: t_min {}",
            e.t_min
        );
        assert!(
            near(e.t_max).fold(f64::NEG_INFINITY, f64::max) >= highest - missed - 2.0 * error,
            "{name}: t_max {}",
            e.t_max
        );
        assert!(e.t_min >= span.0 && e.t_min <= span.1 && e.t_max >= span.0 && e.t_max <= span.1);
    }
    // Whether an extension extreme lies strictly inside a step, beyond all step ends.
    let e = extremes.extension;
    let error = quantities[1]
        .sample
        .iter()
        .zip(&quantities[1].reference)
        .fold(0.0f64, |m, (s, r)| m.max((s - r).abs()));
    let ends = &steps.extension;
    let (end_lo, end_hi) = ends
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    (e.max > end_hi + error && !steps.t.contains(&e.t_max))
        || (e.min < end_lo - error && !steps.t.contains(&e.t_min))
}

#[test]
fn extremes_match_a_dense_sample_of_the_run() {
    let run = runs(1)[0];
    let span = (0.0, 1500.0);
    // Steps of 2 s on an extension oscillating at about 0.09 rad/s: extrema inside steps.
    let rk4 = SimulationOptions::default().with_method(Method::Rk4 { dt: 2.0 });
    assert!(assert_extremes_match_a_dense_sample(&run, span, &rk4));
    let dop853 = SimulationOptions::default()
        .with_method(Method::Dop853)
        .with_rtol(1e-10);
    assert!(assert_extremes_match_a_dense_sample(&run, span, &dop853));
    let undamped = Run {
        params: Params {
            mu: 0.0,
            ..run.params
        },
        ..run
    };
    let stormer = SimulationOptions::default().with_method(Method::Stormer { dt: 1.0, order: 10 });
    assert!(assert_extremes_match_a_dense_sample(
        &undamped, span, &stormer
    ));
    // Librating about the radial motion: pitch and roll turn back inside the span.
    let eq = radial(&run.params, 7_000_002.0).unwrap();
    let mut librating = eq.relative_state();
    librating.separation_velocity += Vector3::new(1e-4, 1e-3, 1e-3);
    let librating = Run {
        initial: Initial::Relative(librating),
        ..run
    };
    assert_extremes_match_a_dense_sample(&librating, span, &dop853);
    let extremes = simulate_many(
        &[librating],
        span,
        &dop853,
        &threads(1, true),
        &Control::new(),
    )
    .unwrap()
    .extremes
    .unwrap()[0];
    for (name, e) in [("pitch", extremes.pitch), ("roll", extremes.roll)] {
        let inside = |t: f64| t > 100.0 && t < 1400.0;
        assert!(inside(e.t_min) || inside(e.t_max), "{name}: {e:?}");
    }
}
