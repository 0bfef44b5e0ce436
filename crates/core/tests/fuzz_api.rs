//! A fuzz-style property test of the public API: every public entry point over
//! arbitrary doubles (any bit pattern: NaN payloads, subnormals, +-0, +-inf, the extremes)
//! mixed with plausible values, so that calls also get past validation into the numerics.
//! Each call must return (every call is bounded: simulations take at most a few hundred
//! steps over short spans), never panic, and an `Ok` result must hold no NaN (and, for the
//! stationary motions and their stability, only finite numbers).
//!
//! CI runs 256 cases; `PROPTEST_CASES=100000 cargo test -p springsat --test fuzz_api --
//! --nocapture` is the deep run, which prints how many calls each function handled with
//! `Ok` and with `Err`.

use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::BTreeMap;

use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
use springsat::frames::{
    inertial_to_rotating, point_to_inertial, point_to_rotating, rotating_to_inertial,
};
use springsat::model::{
    RelativeState, angular_momentum, attitude, dissipation_rate, energy, jacobi_integral,
};
use springsat::{
    AbsoluteTolerance, Equilibrium, EquilibriumParts, Formulation, Frame, Initial, Method, Params,
    SimulationOptions, State, Trajectory, along_track, along_track_with_omega, orbit_normal,
    orbit_normal_with_radius, radial, radial_roots, radial_threshold, simulate, stability,
};

/// Any double: every bit pattern, the special values, and the edges of the range.
fn any_double() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => any::<u64>().prop_map(f64::from_bits),
        1 => prop::sample::select(vec![
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001), // a signalling NaN payload
            f64::from_bits(0xfff8_dead_beef_0001), // a negative quiet NaN with a payload
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::EPSILON,
            1e308,
            1e-308,
        ]),
    ]
}

/// A plausible value near `typical` (a few decades either way, either sign rarely), or any
/// double.
fn near(typical: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => (-3.0f64..3.0).prop_map(move |e| typical * 10f64.powf(e)),
        4 => Just(typical),
        1 => any_double(),
    ]
}

fn params() -> impl Strategy<Value = Params> {
    (
        near(3.986005e14),
        near(10.0),
        near(10.0),
        near(1e-3),
        near(2.0),
        prop_oneof![3 => Just(0.0), 1 => near(1e-2)],
        near(6.371e6),
    )
        .prop_map(|(gm, m1, m2, k, l, mu, planet_radius)| Params {
            gm,
            m1,
            m2,
            k,
            l,
            mu,
            planet_radius,
        })
}

fn vector(typical: f64) -> impl Strategy<Value = Vector3<f64>> {
    (near(typical), near(typical), near(typical)).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn relative_state() -> impl Strategy<Value = RelativeState> {
    (vector(7e6), vector(2.0), vector(7.5e3), vector(1e-3)).prop_map(|(com, d, v, dv)| {
        RelativeState {
            com,
            separation_vector: d,
            com_velocity: v,
            separation_velocity: dv,
        }
    })
}

fn state() -> impl Strategy<Value = State> {
    (vector(7e6), vector(7e6), vector(7.5e3), vector(7.5e3)).prop_map(|(r1, r2, v1, v2)| State {
        r1,
        r2,
        v1,
        v2,
    })
}

fn method() -> impl Strategy<Value = Method> {
    prop_oneof![
        Just(Method::Dopri5),
        Just(Method::Dop853),
        near(10.0).prop_map(|dt| Method::Rk4 { dt }),
        (near(10.0), 0usize..15).prop_map(|(dt, order)| Method::Stormer { dt, order }),
    ]
}

/// One case: parameters, radii and rates for the families, a start, and the settings of a
/// short simulation.
#[derive(Debug, Clone)]
struct Case {
    params: Params,
    r: f64,
    omega: f64,
    start: RelativeState,
    inertial: State,
    t_end: f64,
    method: Method,
    rtol: f64,
    atol: Option<f64>,
    t_eval: Option<Vec<f64>>,
    frame_omega: f64,
    formulation: usize,
    use_equilibrium: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (params(), near(7e6), near(1.1e-3), relative_state(), state()),
        (
            near(100.0),
            method(),
            near(1e-8),
            prop::option::of(near(1e-3)),
            prop::option::of(prop::collection::vec(near(10.0), 0..5)),
            near(1e-3),
            0usize..4,
            any::<bool>(),
        ),
    )
        .prop_map(
            |(
                (params, r, omega, start, inertial),
                (t_end, method, rtol, atol, t_eval, frame_omega, formulation, use_equilibrium),
            )| Case {
                params,
                r,
                omega,
                start,
                inertial,
                t_end,
                method,
                rtol,
                atol,
                t_eval,
                frame_omega,
                formulation,
                use_equilibrium,
            },
        )
}

/// Counts of `Ok` and `Err` per function.
#[derive(Default)]
struct Tally(BTreeMap<&'static str, (usize, usize)>);

impl Tally {
    fn note<T, E>(&mut self, name: &'static str, result: &Result<T, E>) {
        let entry = self.0.entry(name).or_default();
        if result.is_ok() {
            entry.0 += 1;
        } else {
            entry.1 += 1;
        }
    }
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

fn check_equilibrium(what: &str, eq: &Equilibrium) -> Result<(), TestCaseError> {
    let mut numbers = eq.state().to_flat().to_vec();
    numbers.extend([
        eq.omega(),
        eq.separation(),
        eq.extension(),
        eq.r1(),
        eq.r2(),
    ]);
    numbers.extend(eq.com().iter().chain(eq.separation_vector().iter()));
    prop_assert!(finite(&numbers), "{what}: not finite: {eq:?}");
    prop_assert!(
        eq.omega() > 0.0 && eq.separation() > 0.0,
        "{what}: degenerate: {eq:?}"
    );
    Ok(())
}

fn no_nan_in_trajectory(run: &Trajectory) -> Result<(), TestCaseError> {
    let mut numbers: Vec<f64> = run.t.clone();
    numbers.extend(run.y.iter().flatten());
    numbers.extend(run.relative.iter().flat_map(|r| r.to_flat()));
    numbers.extend(&run.extension);
    for event in &run.events {
        numbers.push(event.t);
        numbers.extend(event.y);
        numbers.extend(event.relative.to_flat());
    }
    prop_assert!(
        numbers.iter().all(|v| !v.is_nan()),
        "NaN in a trajectory: {run:?}"
    );
    Ok(())
}

fn exercise(case: &Case, tally: &mut Tally) -> Result<(), TestCaseError> {
    let p = &case.params;
    let validated = p.validate();
    tally.note("Params::validate", &validated);
    if validated.is_ok() {
        prop_assert!(p.total_mass().is_finite() && p.reduced_mass() > 0.0);
        prop_assert!((1.0 / p.reduced_mass()).is_finite());
    }

    // The stationary motions and their stability.
    let mut equilibria: Vec<Equilibrium> = Vec::new();
    let families: [(&'static str, springsat::error::Result<Equilibrium>); 5] = [
        ("radial", radial(p, case.r)),
        ("along_track", along_track(p, case.r)),
        (
            "along_track_with_omega",
            along_track_with_omega(p, case.omega),
        ),
        ("orbit_normal", orbit_normal(p, case.omega)),
        (
            "orbit_normal_with_radius",
            orbit_normal_with_radius(p, case.r),
        ),
    ];
    for (name, result) in families {
        tally.note(name, &result);
        if let Ok(eq) = result {
            check_equilibrium(name, &eq)?;
            equilibria.push(eq);
        }
    }
    let threshold = radial_threshold(p, case.r);
    tally.note("radial_threshold", &threshold);
    if let Ok(t) = threshold {
        prop_assert!(finite(&[t.k, t.separation, t.extension, t.r2]), "{t:?}");
        prop_assert!(t.k > 0.0 && t.separation > 0.0, "{t:?}");
    }
    let roots = radial_roots(p, case.r);
    tally.note("radial_roots", &roots);
    if let Ok(roots) = roots {
        for root in roots {
            prop_assert!(
                finite(&[root.r2, root.separation, root.extension]),
                "{root:?}"
            );
            prop_assert!(
                root.omega.is_none_or(|w| w.is_finite() && w > 0.0),
                "{root:?}"
            );
        }
    }
    for eq in &equilibria {
        let result = stability(p, eq);
        tally.note("stability", &result);
        if let Ok(st) = result {
            let mut numbers: Vec<f64> = st.eigenvalues.iter().flat_map(|z| [z.re, z.im]).collect();
            numbers.extend(
                st.modes
                    .iter()
                    .flat_map(|m| [m.eigenvalue.re, m.eigenvalue.im]),
            );
            numbers.push(st.growth_rate);
            prop_assert!(finite(&numbers), "stability not finite: {st:?}");
            prop_assert!(
                st.tolerance >= 0.0 && st.modes.iter().all(|m| m.tolerance >= 0.0),
                "tolerances: {st:?}"
            );
        }
    }
    // An equilibrium of other parameters, or one with a hostile rate.
    if let Some(eq) = equilibria.first() {
        let hostile = Equilibrium::from_parts(&EquilibriumParts {
            omega: case.omega,
            ..eq.parts()
        });
        tally.note("equilibrium from parts (hostile rate)", &hostile);
        if let Ok(hostile) = hostile {
            let result = stability(&Params::default(), &hostile);
            tally.note("stability (foreign eq)", &result);
            if let Ok(st) = result {
                prop_assert!(st.growth_rate.is_finite(), "{st:?}");
            }
        }
    }

    // Frames and invariants: pure functions. A NaN among the inputs shows in the output (no
    // silent number); inputs of moderate size (no product can overflow: components below
    // 1e100, a rate and a time whose product is below 1e100) give finite outputs, and a
    // frame's round trip gives back the state to rounding.
    let s = case.inertial;
    let state_numbers = |s: &State| -> Vec<f64> {
        [s.r1, s.r2, s.v1, s.v2]
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect()
    };
    let inputs = state_numbers(&s);
    let (w, t) = (case.frame_omega, case.t_end);
    let any_nan = |values: &[f64]| values.iter().any(|v| v.is_nan());
    let moderate = |values: &[f64]| values.iter().all(|v| v.is_finite() && v.abs() < 1e100);
    let frames_moderate = moderate(&inputs) && moderate(&[w, t, w * t]);
    let rotated = inertial_to_rotating(&s, w, t);
    let back = rotating_to_inertial(&rotated, w, t);
    let (p_in, v_in) = point_to_inertial(&s.r1, &s.v1, w, t);
    let (p_rot, v_rot) = point_to_rotating(&s.r1, &s.v1, w, t);
    let frame_outputs: Vec<f64> = state_numbers(&rotated)
        .into_iter()
        .chain(
            p_in.iter()
                .chain(&v_in)
                .chain(&p_rot)
                .chain(&v_rot)
                .copied(),
        )
        .collect();
    if any_nan(&inputs) || w.is_nan() || t.is_nan() {
        prop_assert!(
            any_nan(&state_numbers(&rotated)),
            "NaN in, a number out: {rotated:?}"
        );
    }
    if frames_moderate {
        prop_assert!(
            finite(&frame_outputs),
            "finite in, not finite out: {frame_outputs:?}"
        );
        let scale = inputs.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        // Each component goes through two rotations and the frame's w x r terms: a few
        // roundings of the largest of the position, the velocity and w |r|.
        let allowed = 16.0 * f64::EPSILON * (scale + w.abs() * scale);
        for (a, b) in inputs.iter().zip(state_numbers(&back)) {
            prop_assert!((a - b).abs() <= allowed, "round trip {a:e} -> {b:e}");
        }
    }
    let invariants = [
        energy(p, &s),
        dissipation_rate(p, &s),
        jacobi_integral(p, &s, w),
    ];
    let momentum = angular_momentum(p, &s);
    let numbers_of_params = [p.gm, p.m1, p.m2, p.k, p.l, p.mu];
    if any_nan(&inputs) {
        prop_assert!(any_nan(&invariants[..1]) && momentum.iter().any(|v| v.is_nan()));
    }
    let separated = (s.r1 - s.r2).norm() > 1e-100 && s.r1.norm() > 1e-100 && s.r2.norm() > 1e-100;
    let bounded = moderate(&inputs) && inputs.iter().all(|v| v.abs() < 1e30);
    if bounded
        && separated
        && moderate(&numbers_of_params)
        && w.abs() < 1e30
        && p.validate().is_ok()
    {
        prop_assert!(finite(&invariants), "invariants not finite: {invariants:?}");
        prop_assert!(
            finite(momentum.as_slice()),
            "momentum not finite: {momentum:?}"
        );
        prop_assert!(invariants[1] >= 0.0, "dissipation {} < 0", invariants[1]);
    }
    let a = attitude(p, &case.start);
    let start_numbers: Vec<f64> = [
        case.start.com,
        case.start.separation_vector,
        case.start.com_velocity,
        case.start.separation_velocity,
    ]
    .iter()
    .flat_map(|v| v.iter().copied())
    .collect();
    if any_nan(&start_numbers) {
        let out = [
            a.separation,
            a.extension,
            a.separation_rate,
            a.pitch,
            a.roll,
            a.pitch_rate,
            a.roll_rate,
        ];
        prop_assert!(any_nan(&out), "NaN in, numbers out: {a:?}");
    }
    let _ = (case.start.energy(p), case.start.angular_momentum(p));
    // validate: a state it accepts is finite, with separate points above the surface.
    if s.validate(p).is_ok() {
        prop_assert!(finite(&inputs), "validate accepted {s:?}");
        prop_assert!(
            s.r1 != s.r2 && s.r1.norm() > p.planet_radius && s.r2.norm() > p.planet_radius
        );
    } else {
        prop_assert!(
            !finite(&inputs)
                || s.r1 == s.r2
                || s.r1.norm().partial_cmp(&p.planet_radius) != Some(Ordering::Greater)
                || s.r2.norm().partial_cmp(&p.planet_radius) != Some(Ordering::Greater),
            "validate refused a valid state {s:?}"
        );
    }

    // A short simulation from a hostile start, or from an equilibrium.
    let initial = match (case.use_equilibrium, equilibria.first()) {
        (true, Some(eq)) => Initial::Relative(eq.relative_state()),
        _ if case.formulation.is_multiple_of(2) => Initial::Relative(case.start),
        _ => Initial::State {
            frame: if case.formulation == 3 {
                Frame::Rotating {
                    omega: case.frame_omega,
                }
            } else {
                Frame::Inertial
            },
            state: case.inertial,
        },
    };
    let formulation = match case.formulation {
        0 => Formulation::Relative,
        1 => Formulation::Inertial,
        2 => Formulation::Rotating,
        _ => match equilibria.first() {
            Some(eq) => Formulation::Deviation(eq.reference()),
            None => Formulation::Relative,
        },
    };
    // The tolerances go to the adaptive methods only: the fixed-step ones refuse them, and
    // the fuzzing is of their integrations.
    let adaptive = matches!(case.method, Method::Dopri5 | Method::Dop853);
    let options = SimulationOptions::default()
        .with_formulation(formulation)
        .with_method(case.method)
        .with_rtol(adaptive.then_some(case.rtol))
        .with_atol(
            case.atol
                .filter(|_| adaptive)
                .map(AbsoluteTolerance::Scalar),
        )
        .with_max_steps(200)
        .with_t_eval(case.t_eval.clone())
        .with_output_frame(if case.formulation == 2 {
            Frame::Rotating {
                omega: case.frame_omega,
            }
        } else {
            Frame::Inertial
        })
        .with_rotating_omega((case.formulation == 2).then_some(case.frame_omega));
    let result = simulate(p, &initial, (0.0, case.t_end), &options);
    tally.note("simulate", &result);
    if let Ok(run) = &result {
        no_nan_in_trajectory(run)?;
        prop_assert!(run.stats.accepted_steps <= 200);
        let attitudes = run.attitudes(p);
        prop_assert_eq!(attitudes.len(), run.t.len());
    }
    Ok(())
}

/// The cases to run: 256 in CI, `PROPTEST_CASES` for a deep run.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

#[test]
fn the_public_api_survives_arbitrary_doubles() {
    // A failure's seed is saved beside this file (fuzz_api.proptest-regressions) and tried
    // first on every later run.
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        source_file: Some(file!()),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("regressions"))),
        ..Config::default()
    });
    let tally = RefCell::new(Tally::default());
    let started = std::time::Instant::now();
    let outcome = runner.run(&case(), |case| exercise(&case, &mut tally.borrow_mut()));
    eprintln!(
        "fuzz_api: {} cases in {:.1} s; calls per function (Ok, Err):",
        cases(),
        started.elapsed().as_secs_f64()
    );
    for (name, (ok, err)) in &tally.borrow().0 {
        eprintln!("  {name:26} {ok:8} {err:8}");
    }
    if let Err(failure) = outcome {
        panic!("{failure}");
    }
}
