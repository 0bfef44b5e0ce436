//! The tolerance conventions of `simulate`: a scalar `atol` keeps the separation's default
//! precision, per-block tolerances apply to their blocks, defaults resolve per method, and a
//! setting a fixed-step method does not use is an error naming it.

mod common;

use common::paper::{R1, damped_example};
use springsat::model::RelativeState;
use springsat::ode::Status;
use springsat::{
    AbsoluteTolerance, Error, Formulation, Initial, Method, Params, SimulationOptions, Trajectory,
    radial, simulate,
};

/// The radial stationary motion at 7000 km, its spring stretched by 1 cm and A1 pushed
/// 10 cm along the track: a tumbling, oscillating satellite.
fn start(p: &Params) -> (RelativeState, f64) {
    let eq = radial(p, R1).unwrap();
    let mut s = eq.relative_state();
    s.separation_vector.x += 0.01;
    s.separation_vector.y += 0.1;
    (s, 2.0 * std::f64::consts::PI / eq.omega())
}

fn run(p: &Params, s: &RelativeState, span: f64, options: SimulationOptions) -> Trajectory {
    let run = simulate(p, &Initial::Relative(*s), (0.0, span), &options).unwrap();
    assert_eq!(run.status, Status::Finished);
    run
}

/// Largest distance (m) between the separations of `run` and `reference` at the same times.
fn separation_error(run: &Trajectory, reference: &Trajectory) -> f64 {
    run.relative
        .iter()
        .zip(&reference.relative)
        .map(|(a, b)| (a.separation_vector - b.separation_vector).norm())
        .fold(0.0, f64::max)
}

/// One orbit of [`start`], sampled 200 times, with `atol` over dopri5's defaults (Dopri5
/// given explicitly: the figures measured below are its own, and the default method,
/// [`Method::Auto`], resolves to Dop853 with this friction).
fn orbit(atol: Option<AbsoluteTolerance>) -> (Trajectory, Trajectory) {
    let p = damped_example();
    let (s, period) = start(&p);
    let base = SimulationOptions::default()
        .with_method(Method::Dopri5)
        .with_t_eval(
            (0..=200)
                .map(|i| period * f64::from(i) / 200.0)
                .collect::<Vec<_>>(),
        );
    // Dop853 at rtol 1e-13, some four orders of magnitude below dopri5's default errors.
    let reference = run(
        &p,
        &s,
        period,
        base.clone().with_method(Method::Dop853).with_rtol(1e-13),
    );
    (run(&p, &s, period, base.with_atol(atol)), reference)
}

#[test]
fn a_scalar_atol_keeps_the_separations_default_precision() {
    let (default, reference) = orbit(None);
    let (scalar, _) = orbit(Some(AbsoluteTolerance::Scalar(1e-6)));
    let (everywhere, _) = orbit(Some(AbsoluteTolerance::Components([1e-6; 12])));
    let default_error = separation_error(&default, &reference);
    // Dopri5 keeps the separation to about rtol (|d| + l) = 4e-9 m per step; over some 4500
    // steps the errors add up to at most 4500 times that (measured: 4.0e-9 m).
    let steps = default.stats.accepted_steps as f64;
    assert!(default_error < steps * 1e-9 * 4.2, "{default_error:e}");
    // The scalar changes the centre of mass's control only: the separation's error stays
    // at the default's level (measured 4.018e-9 against 4.019e-9 m) ...
    let scalar_error = separation_error(&scalar, &reference);
    assert!(
        scalar_error < 1.5 * default_error,
        "{scalar_error:e} vs {default_error:e}"
    );
    // ... where 1e-6 m on every component, as solve_ivp reads a scalar, loses the
    // separation's digits to the orbit-sized tolerance (measured 1.2e-4 m).
    let everywhere_error = separation_error(&everywhere, &reference);
    assert!(
        everywhere_error > 100.0 * default_error,
        "{everywhere_error:e} vs {default_error:e}"
    );
}

#[test]
fn per_block_tolerances_apply_to_their_blocks_only() {
    let (default, reference) = orbit(None);
    // No block named: the defaults, to the bit.
    let (unnamed, _) = orbit(Some(AbsoluteTolerance::Blocks([None; 4])));
    assert_eq!(unnamed.relative, default.relative);
    assert_eq!(unnamed.stats, default.stats);
    // The separation's blocks at 1e-13 (m, m/s), 20000 and 22 times below their defaults
    // (2e-9 m, and the separation's turning speed 2.2e-3 m/s times rtol): more steps, and a
    // separation error smaller by more than two (measured: 5929 steps against 4531, 1.4e-9 m
    // against 4.0e-9 m; tighter still, the error stays at 1.3e-9 m, the reference's).
    let (tight, _) = orbit(Some(AbsoluteTolerance::Blocks([
        None,
        Some(1e-13),
        None,
        Some(1e-13),
    ])));
    assert!(tight.stats.accepted_steps > default.stats.accepted_steps * 6 / 5);
    let (tight_error, default_error) = (
        separation_error(&tight, &reference),
        separation_error(&default, &reference),
    );
    assert!(tight_error < default_error / 2.0, "{tight_error:e}");
    // The same blocks loosened to 1e-6 (m, m/s), 500 and 5e5 times their defaults: fewer steps.
    let (loose, _) = orbit(Some(AbsoluteTolerance::Blocks([
        None,
        Some(1e-6),
        None,
        Some(1e-6),
    ])));
    assert!(loose.stats.accepted_steps < default.stats.accepted_steps);
}

#[test]
fn a_scalar_applies_to_every_block_of_the_absolute_formulations() {
    let p = damped_example();
    let (s, _) = start(&p);
    let with = |atol| {
        SimulationOptions::default()
            .with_formulation(Formulation::Inertial)
            .with_atol(atol)
    };
    let scalar = simulate(
        &p,
        &Initial::Relative(s),
        (0.0, 600.0),
        &with(AbsoluteTolerance::Scalar(1e-4)),
    )
    .unwrap();
    let components = simulate(
        &p,
        &Initial::Relative(s),
        (0.0, 600.0),
        &with(AbsoluteTolerance::Components([1e-4; 12])),
    )
    .unwrap();
    assert_eq!(scalar.y, components.y);
    let relative = Formulation::Relative;
    assert_eq!(
        AbsoluteTolerance::Scalar(1.0).over([0.5; 12], &relative),
        [1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5]
    );
    assert_eq!(relative.state_blocks()[1], "separation_vector");
    assert_eq!(
        Formulation::Rotating.state_blocks(),
        ["r1", "r2", "v1", "v2"]
    );
}

#[test]
fn settings_a_fixed_step_method_does_not_use_are_errors_naming_them() {
    let p = damped_example();
    let (s, _) = start(&p);
    let p0 = Params { mu: 0.0, ..p };
    for method in [
        Method::Rk4 { dt: 1.0 },
        Method::Stormer { dt: 1.0, order: 8 },
    ] {
        for (name, options) in [
            ("rtol", SimulationOptions::default().with_rtol(1e-9)),
            (
                "atol",
                SimulationOptions::default().with_atol(AbsoluteTolerance::Scalar(1e-6)),
            ),
            ("max_step", SimulationOptions::default().with_max_step(1.0)),
        ] {
            let options = options.clone().with_method(method);
            match simulate(&p0, &Initial::Relative(s), (0.0, 10.0), &options) {
                Err(Error::InvalidSetting { name: got, rule }) => {
                    assert_eq!(got, name, "{rule}");
                    assert!(rule.contains("adaptive methods only"), "{rule}");
                }
                other => panic!("{method:?} with {name}: {other:?}"),
            }
        }
        // The defaults (None) are not "given": the run goes.
        let options = SimulationOptions::default().with_method(method);
        assert!(
            simulate(&p0, &Initial::Relative(s), (0.0, 10.0), &options)
                .unwrap()
                .success()
        );
    }
}

#[test]
fn given_tolerances_are_checked_and_named() {
    let p = damped_example();
    let (s, _) = start(&p);
    for atol in [
        AbsoluteTolerance::Scalar(f64::NAN),
        AbsoluteTolerance::Blocks([None, Some(-1.0), None, None]),
        AbsoluteTolerance::Components([f64::INFINITY; 12]),
    ] {
        let options = SimulationOptions::default().with_atol(atol);
        let error = simulate(&p, &Initial::Relative(s), (0.0, 10.0), &options).unwrap_err();
        assert!(
            matches!(error, Error::InvalidSetting { name: "atol", .. }),
            "{error}"
        );
        let named = match atol {
            AbsoluteTolerance::Blocks(_) => "for block separation_vector",
            AbsoluteTolerance::Components(_) => "for component 0 (block com)",
            _ => "got NaN",
        };
        assert!(error.to_string().contains(named), "{error}");
    }
    let options = SimulationOptions::default().with_rtol(0.0);
    let error = simulate(&p, &Initial::Relative(s), (0.0, 10.0), &options).unwrap_err();
    assert!(
        matches!(error, Error::InvalidSetting { name: "rtol", .. }),
        "{error}"
    );
}
