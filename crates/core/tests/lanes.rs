//! Lanes (`EnsembleOptions::lanes`): every run of an ensemble integrated in lanes (RKN12 and
//! DOP853 in the relative formulation) is the same bits as the run alone, on every instruction
//! set this processor has, whatever the lanes and the threads; runs lanes cannot integrate go
//! alone; one interrupt stops every lane.

mod common;

use std::ops::ControlFlow;

use common::problems::tumbling_start;
use springsat::ensemble::{
    Control, Ensemble, EnsembleOptions, Run, simulate_many, simulate_many_with_progress,
};
use springsat::ode::{Failure, Status};
use springsat::simd::SimdPath;
use springsat::{
    Error, Formulation, Initial, Method, Params, SatelliteEvent, SimulationOptions, radial,
    simulate,
};

/// Thirteen runs (not a multiple of the lanes), varied stiffness, masses and kicks, without
/// friction (RKN12 in lanes), with two runs with friction (DOP853 in lanes), one deviation
/// run (alone) and one refused run among them.
fn mixed_runs() -> Vec<Run> {
    let base = Params::default();
    let mut runs: Vec<Run> = (0..13)
        .map(|i| {
            let f = i as f64;
            Run {
                params: Params {
                    k: 0.001 + 0.01 * f,
                    mu: 0.0,
                    m1: base.m1 * (1.0 + 0.1 * f),
                    ..base
                },
                initial: Initial::Relative(tumbling_start(base.gm, 1e-4 * f)),
                formulation: None,
            }
        })
        .collect();
    runs[3].params.mu = 0.01;
    runs[8].params.mu = 0.002;
    runs[5].params.m2 = -1.0;
    let p = runs[10].params;
    let eq = radial(&p, 7_000_002.0).unwrap();
    runs[10].initial = Initial::Relative(eq.relative_state());
    runs[10].formulation = Some(Formulation::Deviation(eq.reference()));
    runs
}

fn options() -> SimulationOptions {
    SimulationOptions::default()
        .with_method(Method::Auto)
        .with_rtol(1e-10)
        .with_t_eval(vec![0.0, 100.0, 250.0, 1000.0, 2500.0, 4000.0])
        .with_events(vec![
            SatelliteEvent::impact(),
            // Ends the stiffest runs early, so that lanes refill mid-run.
            SatelliteEvent::separation(2.0 + 0.05).terminal(true),
            SatelliteEvent::slack(),
        ])
}

/// The ensemble's every number and status, as text (Debug prints the shortest decimal that
/// reads back to the same double, so equal text is equal bits, NaN aside).
fn fingerprint(ensemble: &Ensemble) -> String {
    format!("{ensemble:?}")
}

const SPAN: (f64, f64) = (0.0, 4000.0);

#[test]
fn every_run_in_lanes_is_the_same_bits_as_alone_on_every_instruction_set() {
    let runs = mixed_runs();
    let options = options();
    for extremes in [false, true] {
        let alone = EnsembleOptions::default()
            .with_threads(1)
            .with_extremes(extremes);
        let reference = simulate_many(&runs, SPAN, &options, &alone, &Control::new()).unwrap();
        let expected = fingerprint(&reference);
        assert!(matches!(
            reference.status[5],
            Err(Error::InvalidParameter { name: "m2", .. })
        ));
        assert!(
            reference
                .status
                .iter()
                .flatten()
                .any(|s| matches!(s, Status::Event { .. })),
            "some run ends at the terminal event"
        );
        for path in SimdPath::available() {
            for lanes in [4, 8] {
                for threads in [1, 2] {
                    let ensemble = alone
                        .with_lanes(lanes)
                        .with_threads(threads)
                        .with_simd(path);
                    let result =
                        simulate_many(&runs, SPAN, &options, &ensemble, &Control::new()).unwrap();
                    assert_eq!(
                        fingerprint(&result),
                        expected,
                        "{} with {lanes} lanes, {threads} threads, extremes {extremes}",
                        path.as_str()
                    );
                }
            }
        }
    }
}

#[test]
fn a_run_in_lanes_is_its_simulation() {
    let runs = mixed_runs();
    let options = options();
    let ensemble = EnsembleOptions::default().with_lanes(4);
    let result = simulate_many(&runs, SPAN, &options, &ensemble, &Control::new()).unwrap();
    for i in [0, 1, 12] {
        let alone = simulate(&runs[i].params, &runs[i].initial, SPAN, &options).unwrap();
        assert_eq!(result.t_final[i].to_bits(), alone.t_final.to_bits());
        assert_eq!(
            format!("{:?}", result.y_final[i]),
            format!("{:?}", alone.y_final)
        );
        assert_eq!(result.stats[i], alone.stats, "run {i}");
        assert_eq!(result.events[i], alone.events, "run {i}");
        let n = result.t.len();
        assert_eq!(
            format!("{:?}", &result.y[i * n..i * n + result.lengths[i]]),
            format!("{:?}", alone.y)
        );
    }
}

#[test]
fn dop853_runs_with_friction_in_lanes_are_the_same_bits_as_alone() {
    let base = Params::default();
    let runs: Vec<Run> = (0..11)
        .map(|i| Run {
            params: Params {
                k: 0.002 + 0.01 * i as f64,
                mu: 0.001 * (1 + i % 4) as f64,
                ..base
            },
            initial: Initial::Relative(tumbling_start(base.gm, 2e-4 * i as f64)),
            formulation: None,
        })
        .collect();
    for method in [Method::Auto, Method::Dop853] {
        let options = options().with_method(method);
        for extremes in [false, true] {
            let alone = EnsembleOptions::default().with_extremes(extremes);
            let reference = simulate_many(&runs, SPAN, &options, &alone, &Control::new()).unwrap();
            assert!(reference.status.iter().all(|s| s.is_ok()));
            for path in SimdPath::available() {
                for lanes in [4, 8] {
                    let ensemble = alone.with_lanes(lanes).with_simd(path);
                    let result =
                        simulate_many(&runs, SPAN, &options, &ensemble, &Control::new()).unwrap();
                    assert_eq!(
                        fingerprint(&result),
                        fingerprint(&reference),
                        "{method:?} on {} with {lanes} lanes, extremes {extremes}",
                        path.as_str()
                    );
                }
            }
        }
    }
}

#[test]
fn many_runs_fill_the_lanes_of_every_group() {
    // More runs than one group holds, so that several groups share the threads.
    let base = Params {
        mu: 0.0,
        ..Params::default()
    };
    let runs: Vec<Run> = (0..300)
        .map(|i| Run {
            params: Params {
                k: 1e-3 * (1.0 + (i % 7) as f64),
                ..base
            },
            initial: Initial::Relative(tumbling_start(base.gm, 1e-6 * i as f64)),
            formulation: None,
        })
        .collect();
    let options = SimulationOptions::default()
        .with_method(Method::Rkn12)
        .with_rtol(1e-9);
    let span = (0.0, 300.0);
    let alone = simulate_many(
        &runs,
        span,
        &options,
        &EnsembleOptions::default(),
        &Control::new(),
    )
    .unwrap();
    let lanes = EnsembleOptions::default().with_lanes(8).with_threads(2);
    let result = simulate_many(&runs, span, &options, &lanes, &Control::new()).unwrap();
    assert_eq!(fingerprint(&result), fingerprint(&alone));
    assert!(
        result
            .status
            .iter()
            .all(|s| s.as_ref().is_ok_and(Status::is_success))
    );
}

#[test]
fn an_interrupt_stops_every_lane_and_keeps_what_each_computed() {
    let runs: Vec<Run> = mixed_runs()
        .into_iter()
        .filter(|r| r.params.mu == 0.0 && r.params.m2 > 0.0 && r.formulation.is_none())
        .collect();
    let options = SimulationOptions::default()
        .with_method(Method::Rkn12)
        .with_rtol(1e-12);
    let control = Control::new();
    // Stops everything as soon as the first run reports (before any run ends).
    let stop = |_: f64, _: f64| -> ControlFlow<()> { ControlFlow::Break(()) };
    let ensemble = EnsembleOptions::default().with_lanes(4).with_threads(1);
    let result =
        simulate_many_with_progress(&runs, (0.0, 1e6), &options, &ensemble, &control, &stop)
            .unwrap();
    assert!(control.is_interrupted());
    for (i, status) in result.status.iter().enumerate() {
        let status = status.as_ref().unwrap();
        assert!(
            matches!(status, Status::Failed(Failure::Interrupted { .. })),
            "run {i}: {status:?}"
        );
        assert!(result.t_final[i].is_finite() && result.t_final[i] < 1e6);
    }
    assert_eq!(control.done(), runs.len());
}

#[test]
fn lanes_other_than_1_4_and_8_are_refused_by_name() {
    let runs = mixed_runs();
    for lanes in [0, 2, 3, 16] {
        let ensemble = EnsembleOptions::default().with_lanes(lanes);
        let error = simulate_many(&runs, SPAN, &options(), &ensemble, &Control::new()).unwrap_err();
        assert!(
            matches!(error, Error::InvalidSetting { name: "lanes", .. }),
            "{error}"
        );
    }
    for path in SimdPath::ALL.into_iter().filter(|p| !p.is_available()) {
        let ensemble = EnsembleOptions::default().with_lanes(4).with_simd(path);
        let error = simulate_many(&runs, SPAN, &options(), &ensemble, &Control::new()).unwrap_err();
        assert!(
            matches!(error, Error::InvalidSetting { name: "simd", .. }),
            "{error}"
        );
    }
}
