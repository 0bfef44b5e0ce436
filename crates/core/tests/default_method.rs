//! The default method is [`Method::Auto`]: a run with the default options is the run with
//! `Method::Auto` given, bit for bit, and that is the run of the method
//! [`Method::resolved`] names: RKN12 without friction outside the rotating frame (relative,
//! inertial and deviation formulations), DOP853 with friction or in the rotating frame, with
//! dense output, events and step bounds; in an ensemble each run resolves its own, alone or
//! in SIMD lanes.

use nalgebra::Vector3;
use springsat::ensemble::{Control, EnsembleOptions, Run, simulate_many};
use springsat::model::RelativeState;
use springsat::{
    Formulation, Initial, Method, Params, SatelliteEvent, SimulationOptions, Trajectory, radial,
    simulate,
};

const R1: f64 = 7_000_002.0;

/// The radial stationary motion at 7000 km with a push of 1 mm/s on A1: tumbling a little.
fn start(p: &Params) -> (RelativeState, f64, f64) {
    let eq = radial(p, R1).unwrap();
    let mut start = eq.relative_state();
    let dv = Vector3::new(0.001, 0.001, 0.0005);
    start.com_velocity += dv * (p.m2 / p.total_mass());
    start.separation_velocity -= dv;
    (start, eq.omega(), 2.0 * std::f64::consts::PI / eq.omega())
}

fn undamped() -> Params {
    Params {
        k: 1e-3,
        mu: 0.0,
        ..Params::default()
    }
}

fn damped() -> Params {
    Params {
        mu: 0.01,
        ..undamped()
    }
}

/// Equal to the last bit: `Debug` prints every `f64` in its shortest round-trip form
/// (signed zeros apart), so equal texts are equal trajectories, dense output and events
/// included.
fn same_bits(a: &Trajectory, b: &Trajectory) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// The method that Auto must run: RKN12 needs accelerations that do not depend on the
/// velocities, which friction and the Coriolis force break.
fn expected(p: &Params, formulation: &Formulation) -> Method {
    if p.mu == 0.0 && *formulation != Formulation::Rotating {
        Method::Rkn12
    } else {
        Method::Dop853
    }
}

#[test]
fn the_default_method_is_auto() {
    assert_eq!(Method::default(), Method::Auto);
    assert_eq!(SimulationOptions::default().method, Method::Auto);
}

#[test]
fn a_default_run_is_the_auto_run_and_its_resolved_methods_bit_for_bit() {
    for p in [undamped(), damped()] {
        let (s, omega, period) = start(&p);
        let eq = radial(&p, R1).unwrap();
        let span = (0.0, 2.0 * period);
        for formulation in [
            Formulation::Relative,
            Formulation::Inertial,
            Formulation::Deviation(eq.reference()),
            Formulation::Rotating,
        ] {
            // Everything but the method: dense output, events beside the default impact,
            // the step's bounds, a tolerance.
            let options = SimulationOptions::default()
                .with_formulation(formulation)
                .with_rotating_omega(omega)
                .with_rtol(1e-10)
                .with_first_step(5.0)
                .with_max_step(period / 40.0)
                .with_dense(true)
                .with_events(vec![
                    SatelliteEvent::impact(),
                    SatelliteEvent::periapsis(),
                    SatelliteEvent::apoapsis(),
                ]);
            let method = expected(&p, &formulation);
            assert_eq!(Method::Auto.resolved(&p, &formulation), method);
            let run = |options: &SimulationOptions| {
                let run = simulate(&p, &Initial::Relative(s), span, options).unwrap();
                assert!(run.success(), "{}", run.status);
                run
            };
            let default = run(&options);
            let auto = run(&options.clone().with_method(Method::Auto));
            let resolved = run(&options.clone().with_method(method));
            let what = format!("mu = {}, {formulation:?}", p.mu);
            assert!(same_bits(&default, &auto), "{what}");
            assert!(same_bits(&default, &resolved), "{what}");
            assert!(!default.events.is_empty(), "{what}");
            assert!(default.dense.is_some(), "{what}");
            // Not the former default.
            let dopri5 = run(&options.clone().with_method(Method::Dopri5));
            assert_ne!(default.stats, dopri5.stats, "{what}");
        }
    }
}

#[test]
fn each_run_of_an_ensemble_resolves_auto_for_itself() {
    let (s, omega, period) = start(&undamped());
    let eq = radial(&undamped(), R1).unwrap();
    let run = |params: Params, formulation: Option<Formulation>| Run {
        params,
        initial: Initial::Relative(s),
        formulation,
    };
    let stiffer = Params {
        k: 2e-3,
        ..undamped()
    };
    let softer = Params {
        k: 5e-4,
        ..undamped()
    };
    let more_damped = Params {
        mu: 0.02,
        ..undamped()
    };
    // Relative runs with and without friction interleaved (so that lanes of 4 hold both),
    // then the other formulations.
    let runs = [
        run(undamped(), None),
        run(damped(), None),
        run(stiffer, None),
        run(more_damped, None),
        run(softer, None),
        run(stiffer, None),
        run(undamped(), Some(Formulation::Inertial)),
        run(undamped(), Some(Formulation::Deviation(eq.reference()))),
        run(undamped(), Some(Formulation::Rotating)),
        run(damped(), Some(Formulation::Deviation(eq.reference()))),
    ];
    let span = (0.0, period);
    let times: Vec<f64> = (0..=10).map(|i| period * f64::from(i) / 10.0).collect();
    let options = SimulationOptions::default()
        .with_rotating_omega(omega)
        .with_t_eval(times.clone());
    // Alone, and in SIMD lanes (which take the runs that resolve to RKN12 in the relative
    // formulation, and leave the others to run alone).
    for lanes in [1, 4, 8] {
        let ensemble = simulate_many(
            &runs,
            span,
            &options,
            &EnsembleOptions::default().with_threads(2).with_lanes(lanes),
            &Control::new(),
        )
        .unwrap();
        check_runs(&ensemble, &runs, span, &options, &times, lanes);
    }
}

/// Each run of `ensemble` is its serial simulation by the method Auto resolves to, bit for bit.
fn check_runs(
    ensemble: &springsat::ensemble::Ensemble,
    runs: &[Run],
    span: (f64, f64),
    options: &SimulationOptions,
    times: &[f64],
    lanes: usize,
) {
    let bits = |y: &[f64]| y.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for (i, r) in runs.iter().enumerate() {
        let formulation = r.formulation.unwrap_or(options.formulation);
        let method = expected(&r.params, &formulation);
        let serial = simulate(
            &r.params,
            &r.initial,
            span,
            &options
                .clone()
                .with_formulation(formulation)
                .with_method(method),
        )
        .unwrap();
        assert!(serial.success(), "run {i}: {}", serial.status);
        assert_eq!(ensemble.lengths[i], times.len(), "run {i}");
        let n = times.len();
        let flat = |y: &[[f64; 12]]| y.iter().flatten().copied().collect::<Vec<_>>();
        assert_eq!(
            bits(&flat(&ensemble.y[i * n..(i + 1) * n])),
            bits(&flat(&serial.y)),
            "run {i} ({method:?}), lanes {lanes}"
        );
        assert_eq!(
            ensemble.stats[i], serial.stats,
            "run {i} ({method:?}), lanes {lanes}"
        );
        assert_eq!(
            ensemble.status[i],
            Ok(serial.status.clone()),
            "run {i}, lanes {lanes}"
        );
    }
}
