//! A force added by a crate that uses springsat (only the public API): a linear drag on both
//! points, written once over the scalar. It runs in every formulation (checked against an
//! independent integration written here), with events and dense output, in ensembles and in
//! SIMD lanes (the same bits as alone), and has a Jacobian (checked against differences).

use springsat::ensemble::{Control, EnsembleOptions, Run, simulate_many};
use springsat::events::SatelliteEvent;
use springsat::model::{Deviation, Inertial, Model, Relative, Rotating};
use springsat::physics::{AddedForces, Force, ForceCapabilities, Points, Real, Vec3};
use springsat::simd::SimdPath;
use springsat::{Formulation, Initial, Method, Params, SimulationOptions, radial, simulate};

/// `a_i = -c_i v_i` on each point, 1/s: a drag in a still atmosphere, linear in the speed.
struct LinearDrag {
    rates: [f64; 2],
}

impl Force for LinearDrag {
    fn name(&self) -> &str {
        "linear drag"
    }

    fn accelerations<S: Real>(&self, _t: S, points: &Points<S>) -> [Vec3<S>; 2] {
        [0, 1].map(|i| points.velocities[i].scale(S::constant(-self.rates[i])))
    }
}

/// A constant push on `A1` along `y`, m/s^2: independent of the velocities.
struct Push(f64);

impl Force for Push {
    fn name(&self) -> &str {
        "push"
    }

    fn accelerations<S: Real>(&self, _t: S, _points: &Points<S>) -> [Vec3<S>; 2] {
        let zero = S::constant(0.0);
        [Vec3::new(zero, S::constant(self.0), zero), Vec3::zero()]
    }

    fn capabilities(&self) -> ForceCapabilities {
        ForceCapabilities {
            velocity_dependent: false,
            conservative: true,
        }
    }
}

/// The drag rates of `A1` and `A2`, 1/s: at orbital speed, 1.5e-5 and 3.8e-5 m/s^2, which
/// moves the centre of mass by tens of metres in the tests' spans and shifts the spring's
/// extension by about 2e-3 m.
const DRAG: [f64; 2] = [2e-9, 5e-9];

fn params() -> Params {
    Params {
        k: 0.07,
        mu: 0.0,
        ..Params::default()
    }
}

/// Paper eq. (4) with the drag, written out here: the independent truth.
fn inertial_with_drag(p: &Params, y: &[f64; 12]) -> [f64; 12] {
    let v = |i: usize| [y[i], y[i + 1], y[i + 2]];
    let (r1, r2, v1, v2) = (v(0), v(3), v(6), v(9));
    let d: [f64; 3] = std::array::from_fn(|i| r1[i] - r2[i]);
    let rho = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let f = p.k * (rho - p.l) / rho;
    let n1 = (r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2]).sqrt();
    let n2 = (r2[0] * r2[0] + r2[1] * r2[1] + r2[2] * r2[2]).sqrt();
    let mut out = [0.0; 12];
    for i in 0..3 {
        out[i] = v1[i];
        out[3 + i] = v2[i];
        out[6 + i] = -p.gm * r1[i] / (n1 * n1 * n1) - f * d[i] / p.m1 - DRAG[0] * v1[i];
        out[9 + i] = -p.gm * r2[i] / (n2 * n2 * n2) + f * d[i] / p.m2 - DRAG[1] * v2[i];
    }
    out
}

/// Classical RK4 at a fixed step over `span`: the test's own integrator.
fn rk4(p: &Params, mut y: [f64; 12], span: f64, steps: usize) -> [f64; 12] {
    let h = span / steps as f64;
    for _ in 0..steps {
        let add = |a: &[f64; 12], k: &[f64; 12], c: f64| -> [f64; 12] {
            std::array::from_fn(|i| a[i] + c * k[i])
        };
        let k1 = inertial_with_drag(p, &y);
        let k2 = inertial_with_drag(p, &add(&y, &k1, h / 2.0));
        let k3 = inertial_with_drag(p, &add(&y, &k2, h / 2.0));
        let k4 = inertial_with_drag(p, &add(&y, &k3, h));
        y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    y
}

fn start(p: &Params) -> (springsat::Equilibrium, Initial) {
    let eq = radial(p, 7_000_002.0).expect("a radial motion");
    let mut s = eq.relative_state();
    s.separation_velocity.y += 1e-3;
    (eq, Initial::Relative(s))
}

#[test]
fn the_drag_runs_in_every_formulation_and_matches_an_independent_integration() {
    let p = params();
    let (eq, initial) = start(&p);
    let span = 2000.0;
    let y0 = match initial {
        Initial::Relative(s) => s.to_state(&p).to_flat(),
        _ => unreachable!(),
    };
    // RK4 at 0.5 s: its error, h^4 times the fifth derivative over the span, is below 1e-7 m
    // on these motions (halving the step changes the result by less than that).
    let truth = rk4(&p, y0, span, 4000);
    let half = rk4(&p, y0, span, 8000);
    let truth_error = (0..6)
        .map(|i| (truth[i] - half[i]).abs())
        .fold(0.0, f64::max);
    assert!(truth_error < 1e-7, "RK4's own error {truth_error:e} m");
    let drag_free = simulate(
        &p,
        &initial,
        (0.0, span),
        &SimulationOptions::default().with_rtol(1e-12),
    )
    .unwrap();
    for formulation in [
        Formulation::Relative,
        Formulation::Inertial,
        Formulation::Rotating,
        Formulation::Deviation(eq.reference()),
    ] {
        let options = SimulationOptions::default()
            .with_formulation(formulation)
            .with_rotating_omega(eq.omega())
            .with_rtol(1e-12)
            .with_force(LinearDrag { rates: DRAG });
        let run = simulate(&p, &initial, (0.0, span), &options).unwrap();
        assert!(run.success(), "{}: {:?}", formulation.as_str(), run.status);
        // rtol 1e-12 on positions of 7e6 m: a few 1e-5 m in the absolute formulations.
        let error = (0..6)
            .map(|i| (run.y_final[i] - truth[i]).abs())
            .fold(0.0, f64::max);
        assert!(
            error < 1e-4,
            "{}: {error:e} m from the truth",
            formulation.as_str()
        );
        // The drag changes the motion by far more than that: the force is applied.
        let moved = (0..6)
            .map(|i| (run.y_final[i] - drag_free.y_final[i]).abs())
            .fold(0.0, f64::max);
        assert!(
            moved > 1.0,
            "{}: the drag moved it {moved:e} m",
            formulation.as_str()
        );
    }
}

#[test]
fn auto_asks_the_added_force_whether_it_depends_on_the_velocities() {
    let p = params();
    let drag = AddedForces::none().with(LinearDrag { rates: DRAG });
    let push = AddedForces::none().with(Push(1e-6));
    let f = Formulation::Relative;
    assert_eq!(Method::Auto.resolved_with(&p, &f, &drag), Method::Dop853);
    assert_eq!(Method::Auto.resolved_with(&p, &f, &push), Method::Rkn12);
    // RKN12 with a velocity-dependent added force is refused, naming the force.
    let (_, initial) = start(&p);
    let options = SimulationOptions::default()
        .with_method(Method::Rkn12)
        .with_force(LinearDrag { rates: DRAG });
    let error = simulate(&p, &initial, (0.0, 10.0), &options).unwrap_err();
    assert!(error.to_string().contains("linear drag"), "{error}");
    // With the push, RKN12 runs and agrees with DOP853 on it.
    let rkn = SimulationOptions::default()
        .with_method(Method::Rkn12)
        .with_rtol(1e-12)
        .with_force(Push(1e-6));
    let dop = rkn.clone().with_method(Method::Dop853);
    let a = simulate(&p, &initial, (0.0, 3000.0), &rkn).unwrap();
    let b = simulate(&p, &initial, (0.0, 3000.0), &dop).unwrap();
    let gap = (0..6)
        .map(|i| (a.y_final[i] - b.y_final[i]).abs())
        .fold(0.0, f64::max);
    assert!(gap < 1e-4, "RKN12 and DOP853 differ by {gap:e} m");
}

#[test]
fn the_drag_runs_with_events_and_dense_output() {
    let p = params();
    let (eq, initial) = start(&p);
    let options = SimulationOptions::default()
        .with_rtol(1e-11)
        .with_dense(true)
        .with_force(LinearDrag { rates: DRAG })
        .with_events(vec![SatelliteEvent::extension(eq.extension())]);
    let run = simulate(&p, &initial, (0.0, 1000.0), &options).unwrap();
    assert!(
        !run.events.is_empty(),
        "the extension crosses its equilibrium value"
    );
    let dense = run.dense.as_ref().unwrap();
    for event in &run.events {
        let extension = dense.extension(event.t).unwrap();
        // The event sits at the zero of extension - x_eq, located to rounding on the same
        // interpolant that the dense output evaluates.
        assert!(
            (extension - eq.extension()).abs() < 1e-12,
            "{} m at the event",
            extension - eq.extension()
        );
    }
}

#[test]
fn runs_with_the_drag_in_lanes_are_the_bits_of_the_runs_alone() {
    let p = params();
    let (eq, _) = start(&p);
    let runs: Vec<Run> = (0..11)
        .map(|i| {
            let mut s = eq.relative_state();
            s.separation_velocity.x += 1e-4 * f64::from(i);
            Run {
                params: Params {
                    mu: if i % 3 == 0 { 0.01 } else { 0.0 },
                    ..p
                },
                initial: Initial::Relative(s),
                formulation: (i % 4 == 1).then(|| Formulation::Deviation(eq.reference())),
            }
        })
        .collect();
    for force in [0, 1] {
        let options = SimulationOptions::default().with_rtol(1e-10);
        let options = if force == 0 {
            options.with_force(LinearDrag { rates: DRAG })
        } else {
            options.with_force(Push(1e-6))
        };
        let alone = simulate_many(
            &runs,
            (0.0, 1500.0),
            &options,
            &EnsembleOptions::default().with_threads(1),
            &Control::new(),
        )
        .unwrap();
        for simd in SimdPath::available() {
            for lanes in [4, 8] {
                let laned = simulate_many(
                    &runs,
                    (0.0, 1500.0),
                    &options,
                    &EnsembleOptions::default()
                        .with_threads(1)
                        .with_lanes(lanes)
                        .with_simd(simd),
                    &Control::new(),
                )
                .unwrap();
                assert_eq!(
                    format!("{laned:?}"),
                    format!("{alone:?}"),
                    "{simd:?} x{lanes}"
                );
            }
        }
    }
}

#[test]
fn every_formulation_has_the_jacobian_of_its_right_hand_side_with_the_drag() {
    let p = Params {
        mu: 0.01,
        ..params()
    };
    let (eq, initial) = start(&p);
    let forces = AddedForces::none().with(LinearDrag { rates: DRAG });
    let state = match initial {
        Initial::Relative(s) => s,
        _ => unreachable!(),
    };
    let t = 123.0;
    let models: Vec<(&str, Box<dyn Model>, [f64; 12])> = vec![
        (
            "relative",
            Box::new(Relative::new(p).with_forces(forces.clone())),
            state.to_flat(),
        ),
        (
            "inertial",
            Box::new(Inertial::new(p).with_forces(forces.clone())),
            state.to_state(&p).to_flat(),
        ),
        (
            "rotating",
            Box::new(Rotating::new(p, eq.omega()).with_forces(forces.clone())),
            state.to_state(&p).to_flat(),
        ),
        (
            "deviation",
            Box::new(
                Deviation::new(p, &eq.reference())
                    .unwrap()
                    .with_forces(forces.clone()),
            ),
            [
                1.0, -2.0, 0.5, 1e-3, 2e-3, -1e-3, 1e-3, 0.0, -2e-3, 1e-4, -1e-4, 2e-4,
            ],
        ),
    ];
    for (name, model, y) in models {
        let j = model.jacobian(t, &y);
        for c in 0..12 {
            // Central differences with a step of 1e-6 (m or m/s), far below the separation
            // (2 m) over which the spring's direction turns, so that the truncation (h^2
            // f''') is below 1e-6 of a column's largest entry; a centre of mass's position
            // (the relative and deviation formulations' first block) moves the points
            // together and takes 1 m. Each entry's rounding, 4 eps |f| / h, is allowed on top.
            let com_block = c < 3 && (name == "relative" || name == "deviation");
            let h = if com_block { 1.0 } else { 1e-6 };
            let (mut plus, mut minus) = (y, y);
            plus[c] += h;
            minus[c] -= h;
            // The steps as the doubles took them (y + h is rounded to y's ulp).
            let width = plus[c] - minus[c];
            let (mut fp, mut fm) = ([0.0; 12], [0.0; 12]);
            model.rhs(t, &plus, &mut fp);
            model.rhs(t, &minus, &mut fm);
            let column: Vec<f64> = (0..12).map(|r| (fp[r] - fm[r]) / width).collect();
            let size = column
                .iter()
                .chain((0..12).map(|r| &j[(r, c)]))
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            for r in 0..12 {
                let gap = (column[r] - j[(r, c)]).abs();
                let rounding = 4.0 * f64::EPSILON * fp[r].abs().max(fm[r].abs()) / h;
                assert!(
                    gap <= 1e-6 * size + rounding,
                    "{name}: d f_{r}/d y_{c} = {} by duals, {} by differences",
                    j[(r, c)],
                    column[r]
                );
            }
        }
    }
}

#[test]
fn the_jacobian_carries_the_added_force_exactly() {
    // In the inertial formulation the drag adds -c_i I to d a_i / d v_i and nothing else.
    let p = params();
    let (_, initial) = start(&p);
    let y = match initial {
        Initial::Relative(s) => s.to_state(&p).to_flat(),
        _ => unreachable!(),
    };
    let plain = Inertial::new(p).jacobian(0.0, &y);
    let dragged = Inertial::new(p)
        .with_forces(AddedForces::none().with(LinearDrag { rates: DRAG }))
        .jacobian(0.0, &y);
    for r in 0..12 {
        for c in 0..12 {
            let expected = match (r, c) {
                (6..=8, 6..=8) if r == c => -DRAG[0],
                (9..=11, 9..=11) if r == c => -DRAG[1],
                _ => 0.0,
            };
            let added = dragged[(r, c)] - plain[(r, c)];
            // The subtraction's rounding: an ulp of the entry.
            let allowed = 2.0 * f64::EPSILON * plain[(r, c)].abs();
            assert!(
                (added - expected).abs() <= allowed,
                "({r}, {c}): the drag adds {added:e}, expected {expected:e}"
            );
        }
    }
}
