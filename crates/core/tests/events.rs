//! Events on the satellite's state, dense output and progress of `simulate`, checked against
//! the trajectory sampled densely (the occurrences are the sign changes of the quantity
//! computed independently from the attitude, and the located times are its roots), against
//! `t_eval` output of the same run, and against each other (terminal counts, directions).

mod common;

use common::paper::{R1, damped_example};
use std::f64::consts::PI;

use springsat::events::SatelliteEvent;
use springsat::model::{Attitude, RelativeState};
use springsat::ode::{Direction, Failure, Status};
use springsat::{
    BuiltinEvent, Error, Formulation, Frame, Initial, Method, Params, SimulationOptions,
    Trajectory, radial, simulate, simulate_with,
};

/// The radial equilibrium at 7000 km, its spring oscillating (period ~53 s, amplitude ~8 mm,
/// more than the equilibrium's stretch, so the spring goes slack), pitching and rolling a
/// little, on a slightly eccentric orbit.
fn start(p: &Params) -> (RelativeState, f64) {
    let eq = radial(p, R1).unwrap();
    let mut s = eq.relative_state();
    s.separation_velocity.x += 1e-3;
    s.separation_velocity.y += 1e-3;
    s.separation_velocity.z += 1e-3;
    s.com_velocity *= 1.001;
    (s, eq.extension())
}

const SPAN: (f64, f64) = (0.0, 7000.0);

fn run(p: &Params, events: Vec<SatelliteEvent>, span: (f64, f64)) -> Trajectory {
    let (s, _) = start(p);
    let options = SimulationOptions::default()
        .with_method(Method::Dop853)
        .with_rtol(1e-11)
        .with_events(events)
        .with_dense(true);
    let run = simulate(p, &Initial::Relative(s), span, &options).unwrap();
    assert!(run.success(), "{}", run.status);
    run
}

/// Tension of the spring, N, from the attitude (independent of the event's own formula).
fn tension(p: &Params, a: &Attitude) -> f64 {
    p.k * (a.separation - p.l) + p.mu * a.separation_rate
}

/// The sign changes of `q` sampled every `dt` on the dense trajectory, in `direction`, each
/// refined by bisection on the dense trajectory to the last bit of time.
fn roots(run: &Trajectory, q: &dyn Fn(f64) -> f64, direction: Direction, dt: f64) -> Vec<f64> {
    let dense = run.dense.as_ref().unwrap();
    let (t0, t1) = dense.span().unwrap();
    let n = ((t1 - t0).abs() / dt).ceil() as usize;
    let times: Vec<f64> = (0..=n)
        .map(|i| {
            if i == n {
                t1
            } else {
                t0 + (t1 - t0) * i as f64 / n as f64
            }
        })
        .collect();
    let mut found = Vec::new();
    for w in times.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (qa, qb) = (q(a), q(b));
        let rising = qa < 0.0 && qb >= 0.0;
        let falling = qa > 0.0 && qb <= 0.0;
        let counts = match direction {
            Direction::Any => rising || falling,
            Direction::Rising => rising,
            Direction::Falling => falling,
        };
        if !counts {
            continue;
        }
        let (mut lo, mut hi) = (a, b);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid == lo || mid == hi {
                break;
            }
            if (q(mid) > 0.0) == (qa > 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        found.push(hi);
    }
    found
}

/// Every occurrence of `event` is a sign change of the independently computed `q` on the
/// dense trajectory and the other way round (sampled every 0.5 s, a hundredth of the
/// spring's period: no two crossings of one sampling interval at these rates), at its root.
///
/// The event and the bisection work on the same interpolant, so the times differ by the
/// rounding of the two formulas of the quantity (`16 eps scale`, `scale` the size of the
/// terms it is computed from) over its rate there, plus the root-finder's few ulps of `t`.
#[allow(clippy::too_many_arguments)] // one case of the check, spelled out at each call
fn check_against_sampling(
    p: &Params,
    span: (f64, f64),
    label: &str,
    event: SatelliteEvent,
    q: impl Fn(&Params, &Attitude) -> f64,
    scale: f64,
    direction: Direction,
    expected_at_least: usize,
) {
    let trajectory = run(p, vec![event], span);
    let dense = trajectory.dense.as_ref().unwrap();
    let quantity = |t: f64| q(p, &dense.attitude(t).unwrap());
    let expected = roots(&trajectory, &quantity, direction, 0.5);
    let located: Vec<f64> = trajectory.events.iter().map(|e| e.t).collect();
    assert!(
        expected.len() >= expected_at_least,
        "{label}: only {} crossings sampled",
        expected.len()
    );
    assert_eq!(
        located.len(),
        expected.len(),
        "{label}: {located:?} vs {expected:?}"
    );
    for (i, (t, root)) in located.iter().zip(&expected).enumerate() {
        let h = 1e-3;
        let rate = (quantity(root + h) - quantity(root - h)) / (2.0 * h);
        let bound = 16.0 * f64::EPSILON * scale / rate.abs() + T_ULPS;
        assert!(
            (t - root).abs() <= bound,
            "{label} {i}: event at {t} s, root of the sampled quantity at {root} s (bound {bound:e} s)"
        );
    }
    for e in &trajectory.events {
        assert_eq!(e.index, 0);
        assert_eq!(e.relative, dense.relative(e.t).unwrap(), "{label}");
    }
}

/// A few ulps of the times of the span (s): the root-finder's bracket.
const T_ULPS: f64 = 16.0 * f64::EPSILON * 7000.0;

#[test]
fn extension_and_separation_events_are_the_roots_of_the_sampled_quantity() {
    // Without friction the oscillation keeps its amplitude: no crossing grazes the value (two
    // zeros within one step, which no detection at the steps' ends sees).
    let p = Params {
        mu: 0.0,
        ..damped_example()
    };
    let span = SPAN;
    // A millimetre above the start's extension (at which the run starts, exactly or not).
    let (_, eq_extension) = start(&p);
    let eq_extension = eq_extension + 1e-3;
    check_against_sampling(
        &p,
        span,
        "extension",
        SatelliteEvent::extension(eq_extension),
        move |_, a| a.extension - eq_extension,
        p.l,
        Direction::Any,
        50,
    );
    check_against_sampling(
        &p,
        span,
        "separation rising",
        SatelliteEvent::separation(p.l + 0.004).direction(Direction::Rising),
        move |p, a| a.separation - (p.l + 0.004),
        p.l,
        Direction::Rising,
        10,
    );
}

#[test]
fn slack_is_the_tension_falling_through_zero() {
    // Over the first 1500 s, while the damped oscillation (e-folding in ~1000 s) stays well
    // beyond the equilibrium's stretch.
    let p = damped_example();
    let span = (0.0, 1500.0);
    check_against_sampling(
        &p,
        span,
        "slack",
        SatelliteEvent::slack(),
        tension,
        damped_example().k * damped_example().l,
        Direction::Falling,
        20,
    );
    // Without friction the slack is the extension falling through zero.
    let p = Params {
        mu: 0.0,
        ..damped_example()
    };
    let slack = run(&p, vec![SatelliteEvent::slack()], (0.0, 500.0));
    let extension = run(
        &p,
        vec![SatelliteEvent::extension(0.0).direction(Direction::Falling)],
        (0.0, 500.0),
    );
    let times = |r: &Trajectory| r.events.iter().map(|e| e.t).collect::<Vec<_>>();
    assert!(slack.events.len() >= 8);
    assert_eq!(times(&slack), times(&extension));
}

#[test]
fn pitch_and_roll_events_are_the_roots_of_the_sampled_angles() {
    let p = damped_example();
    let span = SPAN;
    let trajectory = run(&p, vec![], SPAN);
    let dense = trajectory.dense.as_ref().unwrap();
    // Angles the motion crosses several times: a fifth of the way between the extremes.
    let sampled: Vec<Attitude> = (0..=7000)
        .map(|i| dense.attitude(f64::from(i)).unwrap())
        .collect();
    let between = |f: fn(&Attitude) -> f64| {
        let (lo, hi) = sampled
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        lo + 0.8 * (hi - lo)
    };
    let pitch = between(|a| a.pitch);
    let roll = between(|a| a.roll);
    assert!(pitch.abs() < 1.0 && roll.abs() < 1.0, "{pitch} {roll}");
    check_against_sampling(
        &p,
        span,
        "pitch",
        SatelliteEvent::pitch(pitch),
        move |_, a| a.pitch - pitch,
        PI,
        Direction::Any,
        2,
    );
    check_against_sampling(
        &p,
        span,
        "roll falling",
        SatelliteEvent::roll(roll).direction(Direction::Falling),
        move |_, a| a.roll - roll,
        PI,
        Direction::Falling,
        1,
    );
}

#[test]
fn a_pitch_through_the_opposite_angle_is_no_occurrence() {
    // The pitch librates about 0, crossing it: sin(pitch - pi) changes sign at every one of
    // those crossings, and none is a pitch of pi.
    let p = damped_example();
    let zero = run(&p, vec![SatelliteEvent::pitch(0.0)], SPAN);
    assert!(zero.events.len() >= 2, "{:?}", zero.events);
    let trajectory = run(&p, vec![SatelliteEvent::pitch(PI)], SPAN);
    assert!(trajectory.events.is_empty(), "{:?}", trajectory.events);
}

#[test]
fn periapsis_and_apoapsis_are_the_radial_velocity_through_zero() {
    let p = damped_example();
    let trajectory = run(
        &p,
        vec![SatelliteEvent::periapsis(), SatelliteEvent::apoapsis()],
        SPAN,
    );
    let dense = trajectory.dense.as_ref().unwrap();
    let radial_velocity = |t: f64| {
        let s = dense.relative(t).unwrap();
        s.com.dot(&s.com_velocity)
    };
    let peri = roots(&trajectory, &radial_velocity, Direction::Rising, 0.5);
    let apo = roots(&trajectory, &radial_velocity, Direction::Falling, 0.5);
    assert_eq!((peri.len(), apo.len()), (1, 1), "{peri:?} {apo:?}");
    let by_name = |name: &str| -> Vec<f64> {
        trajectory
            .events
            .iter()
            .filter(|e| e.name == name)
            .map(|e| e.t)
            .collect()
    };
    // R.V rounds to ~1e-16 * |R| |V| ~ 5e-6 m^2/s and rises at ~V^2 = 6e7 m^2/s^2. The
    // start is a periapsis too: R.V is zero there exactly (R along x, V along y) and rises,
    // so the periapsis occurs at t = 0 (scipy's rule), which no sign change shows.
    let start = trajectory.events.first().unwrap();
    assert_eq!((start.name.as_str(), start.t), ("periapsis", 0.0));
    for (name, expected) in [("periapsis", peri), ("apoapsis", apo)] {
        let got = by_name(name);
        let got = if name == "periapsis" {
            &got[1..]
        } else {
            &got[..]
        };
        assert_eq!(got.len(), 1, "{name}");
        assert!(
            (got[0] - expected[0]).abs() <= 1e-12 + T_ULPS,
            "{name}: {got:?} {expected:?}"
        );
    }
    // Half an orbit apart (Kepler: T/2 for any eccentricity).
    let period = 2.0 * PI * (7.0e6f64.powi(3) / p.gm).sqrt();
    let gap = (by_name("apoapsis")[0] - by_name("periapsis")[0]).abs();
    assert!(
        (gap - period / 2.0).abs() < 0.01 * period,
        "{gap} vs {}",
        period / 2.0
    );
}

#[test]
fn a_terminal_count_stops_at_that_occurrence_and_directions_select_crossings() {
    let p = damped_example();
    // A millimetre above the start's extension, which the spring crosses rising first.
    let (_, eq_extension) = start(&p);
    let eq_extension = eq_extension + 1e-3;
    let all = run(
        &p,
        vec![SatelliteEvent::extension(eq_extension)],
        (0.0, 1000.0),
    );
    let times: Vec<f64> = all.events.iter().map(|e| e.t).collect();
    assert!(times.len() > 20);
    // The same steps up to the fifth occurrence: the same times, bit for bit.
    let five = run(
        &p,
        vec![SatelliteEvent::extension(eq_extension).terminal_after(5)],
        (0.0, 1000.0),
    );
    assert_eq!(
        five.events.iter().map(|e| e.t).collect::<Vec<_>>(),
        times[..5]
    );
    assert_eq!(
        five.status,
        Status::Event {
            index: 0,
            t: times[4]
        }
    );
    assert_eq!(five.t_final, times[4]);
    assert_eq!(five.dense.as_ref().unwrap().span(), Some((0.0, times[4])));
    let one = run(
        &p,
        vec![SatelliteEvent::extension(eq_extension).terminal(true)],
        (0.0, 1000.0),
    );
    assert_eq!(one.events.len(), 1);
    assert_eq!(one.t_final, times[0]);
    // Directions split the crossings: alternately rising and falling.
    let rising = run(
        &p,
        vec![SatelliteEvent::extension(eq_extension).direction(Direction::Rising)],
        (0.0, 1000.0),
    );
    let falling = run(
        &p,
        vec![SatelliteEvent::extension(eq_extension).direction(Direction::Falling)],
        (0.0, 1000.0),
    );
    let every_other =
        |first: usize| -> Vec<f64> { times.iter().copied().skip(first).step_by(2).collect() };
    let rising_t: Vec<f64> = rising.events.iter().map(|e| e.t).collect();
    let falling_t: Vec<f64> = falling.events.iter().map(|e| e.t).collect();
    assert_eq!(rising_t, every_other(0));
    assert_eq!(falling_t, every_other(1));
    // With several events, each hit names its place in the list.
    let both = run(
        &p,
        vec![
            SatelliteEvent::extension(eq_extension).direction(Direction::Rising),
            SatelliteEvent::extension(eq_extension).direction(Direction::Falling),
        ],
        (0.0, 1000.0),
    );
    for e in &both.events {
        let expected = if rising_t.contains(&e.t) { 0 } else { 1 };
        assert_eq!(e.index, expected);
    }
    assert_eq!(both.events.len(), times.len());
}

#[test]
fn closures_on_the_state_and_the_attitude_agree_with_the_builtins() {
    let p = damped_example();
    let value = p.l + 0.004;
    let builtin = run(&p, vec![SatelliteEvent::separation(value)], (0.0, 1000.0));
    let on_state = run(
        &p,
        vec![SatelliteEvent::on_state(
            "separation from [r1, r2]",
            move |_, y| {
                let d = [y[0] - y[3], y[1] - y[4], y[2] - y[5]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - value
            },
        )],
        (0.0, 1000.0),
    );
    let on_attitude = run(
        &p,
        vec![SatelliteEvent::on_attitude("separation", move |_, a| {
            a.separation - value
        })],
        (0.0, 1000.0),
    );
    let on_relative = run(
        &p,
        vec![SatelliteEvent::on_relative("separation", move |_, s| {
            s.separation_vector.norm() - value
        })],
        (0.0, 1000.0),
    );
    assert!(builtin.events.len() > 20);
    for other in [&on_state, &on_attitude, &on_relative] {
        assert_eq!(other.events.len(), builtin.events.len());
    }
    for (i, b) in builtin.events.iter().enumerate() {
        // From the relative state or the attitude: the same |d| to an ulp or two.
        for other in [&on_attitude, &on_relative] {
            assert!((other.events[i].t - b.t).abs() <= 1e-11 + T_ULPS, "{i}");
        }
        // From absolute positions at 7000 km, rounded to ~1e-9 m, over the separation's
        // rate at the crossing (~1e-3 m/s, down to ~1e-5 m/s where |d| grazes the value
        // and two crossings ~1 s apart lie inside one step), with a tenfold margin.
        let rate = builtin
            .dense
            .as_ref()
            .unwrap()
            .attitude(b.t)
            .unwrap()
            .separation_rate
            .abs();
        let bound = 1e-8 / rate;
        assert!(
            (on_state.events[i].t - b.t).abs() <= bound,
            "{i}: {} vs {} (bound {bound:e} s)",
            on_state.events[i].t,
            b.t
        );
    }
    assert_eq!(on_state.events[0].name, "separation from [r1, r2]");
}

#[test]
fn a_state_closure_sees_the_output_frame() {
    let p = damped_example();
    let (s, _) = start(&p);
    let omega = radial(&p, R1).unwrap().omega();
    let rotating = Frame::Rotating { omega };
    let options = |frame, events, t_eval| {
        SimulationOptions::default()
            .with_method(Method::Dop853)
            .with_rtol(1e-11)
            .with_output_frame(frame)
            .with_events(events)
            .with_t_eval(t_eval)
    };
    // The y of r1 in the rotating frame at t = 1000 s, then an event at that value: it
    // occurs at 1000 s when the closure is given the rotating frame's state.
    let plain = simulate(
        &p,
        &Initial::Relative(s),
        (0.0, 2000.0),
        &options(rotating, vec![], Some(vec![1000.0])),
    )
    .unwrap();
    let y1 = plain.y[0][1];
    let event = || vec![SatelliteEvent::on_state("y1", move |_, y| y[1] - y1)];
    let near = |run: &Trajectory| run.events.iter().any(|e| (e.t - 1000.0).abs() < 1e-6);
    let in_rotating = simulate(
        &p,
        &Initial::Relative(s),
        (0.0, 2000.0),
        &options(rotating, event(), None),
    )
    .unwrap();
    assert!(near(&in_rotating), "{:?}", in_rotating.events);
    let in_inertial = simulate(
        &p,
        &Initial::Relative(s),
        (0.0, 2000.0),
        &options(Frame::Inertial, event(), None),
    )
    .unwrap();
    assert!(!near(&in_inertial), "{:?}", in_inertial.events);
}

#[test]
fn invalid_builtin_values_and_fixed_directions_are_errors_naming_the_event() {
    let p = damped_example();
    let (s, _) = start(&p);
    for (event, needle) in [
        (
            SatelliteEvent::separation(-1.0),
            "separation must be positive",
        ),
        (SatelliteEvent::extension(f64::NAN), "must be finite"),
        (SatelliteEvent::roll(2.0), "[-pi/2, pi/2]"),
        (
            SatelliteEvent::periapsis().direction(Direction::Falling),
            "by definition",
        ),
        (
            SatelliteEvent::impact().direction(Direction::Any),
            "by definition",
        ),
    ] {
        let options =
            SimulationOptions::default().with_events(vec![SatelliteEvent::impact(), event]);
        match simulate(&p, &Initial::Relative(s), (0.0, 10.0), &options) {
            Err(Error::InvalidSetting {
                name: "events",
                rule,
            }) => {
                assert!(rule.contains("event 1") && rule.contains(needle), "{rule}");
            }
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(BuiltinEvent::Slack.as_str(), "slack");
    assert_eq!(SatelliteEvent::pitch(0.1).name(), "pitch");
    assert_eq!(SatelliteEvent::apoapsis().named("apo").name(), "apo");
}

#[test]
fn the_dense_trajectory_is_the_t_eval_output_bit_for_bit() {
    let p = damped_example();
    let (s, _) = start(&p);
    for (formulation, frame, span) in [
        (Formulation::Relative, Frame::Inertial, (0.0, 600.0)),
        (
            Formulation::Inertial,
            Frame::Rotating { omega: 1e-3 },
            (0.0, 600.0),
        ),
        (Formulation::Relative, Frame::Inertial, (600.0, 0.0)),
        (
            Formulation::Deviation(radial(&p, R1).unwrap().reference()),
            Frame::Inertial,
            (0.0, -600.0),
        ),
    ] {
        let times: Vec<f64> = (0..=97)
            .map(|i| span.0 + (span.1 - span.0) * f64::from(i) / 97.0)
            .collect();
        let options = SimulationOptions::default()
            .with_formulation(formulation)
            .with_method(Method::Dop853)
            .with_rtol(1e-11)
            .with_output_frame(frame)
            .with_t_eval(times.clone())
            .with_dense(true);
        let run = simulate(&p, &Initial::Relative(s), span, &options).unwrap();
        let dense = run.dense.as_ref().unwrap();
        assert_eq!(dense.span(), Some(span));
        let attitudes = run.attitudes(&p);
        for (i, &t) in times.iter().enumerate() {
            assert_eq!(dense.state(t).unwrap(), run.y[i], "{formulation:?} {t}");
            assert_eq!(dense.relative(t).unwrap(), run.relative[i]);
            assert_eq!(dense.extension(t).unwrap(), run.extension[i]);
            assert_eq!(dense.attitude(t).unwrap(), attitudes[i]);
        }
        // Outside the span covered: nothing.
        let beyond = span.1 + (span.1 - span.0) * 1e-9;
        let before = span.0 - (span.1 - span.0) * 1e-9;
        assert_eq!(dense.state(beyond), None);
        assert_eq!(dense.state(before), None);
        assert_eq!(dense.attitude(f64::NAN), None);
        // And the step output of the same run is the dense output at the steps.
        let steps = simulate(
            &p,
            &Initial::Relative(s),
            span,
            &options.clone().with_t_eval(None),
        )
        .unwrap();
        for (t, y) in steps.t.iter().zip(&steps.y) {
            assert_eq!(&steps.dense.as_ref().unwrap().state(*t).unwrap(), y);
        }
    }
}

#[test]
fn the_dense_trajectory_is_accurate_between_outputs() {
    // Against a run at a much tighter tolerance: DOP853's interpolant is of order 7, its
    // error near the tolerance's. Positions to 1e-9 of the orbit's radius, the extension to
    // 1e-9 of the separation (1e3 times rtol = 1e-12: the global error bound of tests/
    // test_simulate.py's derivation, over about as many steps).
    let p = damped_example();
    let (s, _) = start(&p);
    let loose = SimulationOptions::default()
        .with_method(Method::Dop853)
        .with_rtol(1e-12)
        .with_dense(true);
    let run = simulate(&p, &Initial::Relative(s), (0.0, 1000.0), &loose).unwrap();
    let times: Vec<f64> = (0..200).map(|i| 0.37 + 4.99 * f64::from(i)).collect();
    let tight = simulate(
        &p,
        &Initial::Relative(s),
        (0.0, 1000.0),
        &loose
            .with_rtol(1e-14)
            .with_t_eval(times.clone())
            .with_dense(false),
    )
    .unwrap();
    let dense = run.dense.as_ref().unwrap();
    for (i, &t) in times.iter().enumerate() {
        let y = dense.state(t).unwrap();
        for (k, (a, b)) in y.iter().zip(&tight.y[i]).take(6).enumerate() {
            assert!((a - b).abs() < 1e-9 * 7.0e6, "{t} {k}");
        }
        let e = dense.extension(t).unwrap();
        assert!(
            (e - tight.extension[i]).abs() < 1e-9 * 2.0,
            "{t}: {e} vs {}",
            tight.extension[i]
        );
    }
}

#[test]
fn progress_counts_the_simulated_time_and_can_stop_the_run() {
    let p = damped_example();
    let (s, _) = start(&p);
    let options = SimulationOptions::default();
    for span in [(100.0, 3100.0), (100.0, -2900.0)] {
        let mut calls: Vec<(f64, f64)> = Vec::new();
        let run = simulate_with(
            &p,
            &Initial::Relative(s),
            span,
            &options,
            &mut || false,
            &mut |done, total| {
                calls.push((done, total));
                true
            },
        )
        .unwrap();
        assert_eq!(run.status, Status::Finished);
        assert!(calls.len() > 3, "{}", calls.len());
        assert!(
            calls
                .windows(2)
                .all(|w| w[0].0 <= w[1].0 && w[1].1 == 3000.0)
        );
        assert_eq!(calls.last(), Some(&(3000.0, 3000.0)));
        // Without progress: the same run, bit for bit.
        assert_eq!(
            run,
            simulate(&p, &Initial::Relative(s), span, &options).unwrap()
        );
    }
    let mut last = 0.0;
    let run = simulate_with(
        &p,
        &Initial::Relative(s),
        (0.0, 3000.0),
        &options,
        &mut || false,
        &mut |done, _| {
            last = done;
            done < 500.0
        },
    )
    .unwrap();
    assert!(matches!(
        run.status,
        Status::Failed(Failure::Interrupted { .. })
    ));
    assert!(
        run.t_final >= 500.0 && run.t_final < 3000.0,
        "{}",
        run.t_final
    );
    assert_eq!(last, run.t_final);
}

#[test]
fn a_nanometre_oscillation_is_timed_from_the_formulation_s_own_extension() {
    // Started on the radial motion with the spring oscillating by ~85 nm (separation rate
    // 1e-8 m/s at ~0.118 rad/s): a tenth of the rounding of absolute positions at 7000 km
    // (~1e-9 m) would already blur it, but the relative and deviation formulations keep the
    // extension to hundreds of ulps of |d| (~1e-13 m), so both time each crossing of the
    // equilibrium's extension to ~1e-13 m over the crossing rate 1e-8 m/s ~ 1e-5 s, and agree
    // to that (asserted with a tenfold margin; measured 8e-6 s over 23 crossings, where the
    // inertial formulation, from rounded absolute positions, finds 10 at other times).
    let p = Params {
        mu: 0.0,
        ..damped_example()
    };
    let eq = radial(&p, R1).unwrap();
    let mut s = eq.relative_state();
    s.separation_velocity.x += 1e-8;
    let times = |formulation| {
        let options = SimulationOptions::default()
            .with_formulation(formulation)
            .with_method(Method::Dop853)
            .with_rtol(1e-12)
            // 40 nm above the equilibrium's extension: away from the start's exact value.
            .with_events(vec![SatelliteEvent::extension(eq.extension() + 4e-8)]);
        simulate(&p, &Initial::Relative(s), (0.0, 600.0), &options)
            .unwrap()
            .events
            .iter()
            .map(|e| e.t)
            .collect::<Vec<f64>>()
    };
    let relative = times(Formulation::Relative);
    let deviation = times(Formulation::Deviation(eq.reference()));
    // Two crossings per period of ~53 s.
    assert!(relative.len() >= 20, "{relative:?}");
    assert_eq!(relative.len(), deviation.len());
    for (a, b) in relative.iter().zip(&deviation) {
        assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    }
}
