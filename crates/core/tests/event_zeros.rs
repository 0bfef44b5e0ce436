//! Every zero of an event function on the steps' interpolants, for every method: event
//! functions with two zeros inside one step (a short excursion through zero between two
//! samples, at every phase within the steps), against a brute-force sampling of the dense
//! output fine enough to see each excursion; the rule at the start (a zero at `t0`); and a
//! terminal event stopping at the first zero inside a step.

mod common;

use common::Oscillator;
use springsat::ode::{
    Adams, AdaptiveOptions, Direction, Dop853, Dopri5, Event, Integrator, Output, Rk4, Rkn12,
    Solution, Status, Stormer,
};

/// The span: ten turns of the oscillator `x = cos t`.
const SPAN: (f64, f64) = (0.0, 62.0);

/// How far below its peak of 1 the level is: `x` exceeds it for `2 acos(1 - GRAZE) = 0.0028`
/// around each peak (every `2 pi`), less than the sampling intervals of every step below
/// (`h / M` of 0.0125 to 0.1): the excursion lies between two samples.
const GRAZE: f64 = 1e-6;

/// A method's run of the oscillator over [`SPAN`] with these events.
type Run = Box<dyn Fn(&[Event<2>]) -> Solution<2>>;

/// Every method, with dense output, at steps several times the excursion's length (and
/// errors in the amplitude below `GRAZE` over the span: Rk4's at `dt = 0.05` loses `dt^6/144`
/// of it per step, 1.4e-7 in all).
fn methods() -> Vec<(&'static str, Run)> {
    let mut adaptive = AdaptiveOptions::with_tolerances(1e-9, 1e-9);
    adaptive.dense = true;
    let run = |integrator: Run| integrator;
    let (mut a5, a8, a12) = (adaptive.clone(), adaptive.clone(), adaptive);
    // Dopri5's steps at 1e-9 (0.065) are too short to be adversarial.
    (a5.rtol, a5.atol) = (1e-8.into(), 1e-8.into());
    vec![
        (
            "rk4",
            run(Box::new(|events| {
                Rk4 {
                    dense: true,
                    ..Rk4::new(0.05)
                }
                .solve(&Oscillator, SPAN, [1.0, 0.0], &Output::Steps, events)
                .unwrap()
            })),
        ),
        (
            "dopri5",
            run(Box::new(move |events| {
                Dopri5::new(a5.clone())
                    .solve(&Oscillator, SPAN, [1.0, 0.0], &Output::Steps, events)
                    .unwrap()
            })),
        ),
        (
            "dop853",
            run(Box::new(move |events| {
                Dop853::new(a8.clone())
                    .solve(&Oscillator, SPAN, [1.0, 0.0], &Output::Steps, events)
                    .unwrap()
            })),
        ),
        (
            "rkn12",
            run(Box::new(move |events| {
                Rkn12::new(a12.clone())
                    .solve(&Oscillator, SPAN, [1.0, 0.0], &Output::Steps, events)
                    .unwrap()
            })),
        ),
        (
            "stormer",
            run(Box::new(|events| {
                Stormer {
                    dense: true,
                    ..Stormer::new(0.1, 8)
                }
                .solve(&Oscillator, SPAN, [1.0, 0.0], &Output::Steps, events)
                .unwrap()
            })),
        ),
        (
            "adams",
            run(Box::new(|events| {
                Adams {
                    dense: true,
                    ..Adams::new(0.1, 8)
                }
                .solve(&Oscillator, SPAN, [1.0, 0.0], &Output::Steps, events)
                .unwrap()
            })),
        ),
    ]
}

/// The zeros of `g` along the dense output in `direction`: its sign changes on a grid of
/// `dt`, each bisected to adjacent doubles (the brute-force count the events must match).
fn sampled_zeros(
    solution: &Solution<2>,
    g: &dyn Fn(f64, &[f64; 2]) -> f64,
    direction: Direction,
    dt: f64,
) -> Vec<f64> {
    let dense = solution.dense.as_ref().unwrap();
    let (t0, t1) = dense.span().unwrap();
    let value = |t: f64| g(t, &dense.evaluate(t).unwrap());
    let n = ((t1 - t0) / dt).ceil() as usize;
    let time = |i: usize| {
        if i == n {
            t1
        } else {
            t0 + (t1 - t0) * i as f64 / n as f64
        }
    };
    let mut zeros = Vec::new();
    let mut before = value(t0);
    for i in 1..=n {
        let (a, b) = (time(i - 1), time(i));
        let after = value(b);
        let rising = before < 0.0 && after >= 0.0;
        let falling = before > 0.0 && after <= 0.0;
        let counted = match direction {
            Direction::Any => rising || falling,
            Direction::Rising => rising,
            Direction::Falling => falling,
        };
        if counted {
            let (mut lo, mut hi) = (a, b);
            loop {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if (value(mid) > 0.0) == (before > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            zeros.push(hi);
        }
        before = after;
    }
    zeros
}

/// The excursions of `x = cos t` above `1 - GRAZE`, rising and falling, and those of the
/// velocity `-sin t` below `-(1 - GRAZE)`: each pair of zeros lies inside one step (their
/// gap, 0.0028, is below every method's step and its sampling intervals), at every phase of
/// the steps over ten turns.
#[test]
fn excursions_through_zero_inside_one_step_are_found_by_every_method() {
    type Function = fn(f64, &[f64; 2]) -> f64;
    let above: Function = |_, y| y[0] - (1.0 - GRAZE);
    let below: Function = |_, y| -(1.0 - GRAZE) - y[1];
    for (name, solve) in methods() {
        for (label, g) in [("x above", above), ("v below", below)] {
            for direction in [Direction::Any, Direction::Rising, Direction::Falling] {
                let events = [Event::new(label, g).direction(direction)];
                let solution = solve(&events);
                assert_eq!(solution.status, Status::Finished, "{name}");
                // A tenth of the excursion: each is sampled about ten times.
                let expected = sampled_zeros(&solution, &g, direction, 0.00028);
                let per_turn = if direction == Direction::Any { 2 } else { 1 };
                assert!(
                    expected.len() >= 9 * per_turn,
                    "{name} {label} {direction:?}: {expected:?}"
                );
                let found: Vec<f64> = solution.events.iter().map(|e| e.t).collect();
                assert_eq!(
                    found.len(),
                    expected.len(),
                    "{name} {label} {direction:?}: {found:?} vs {expected:?}"
                );
                // The same function on the same interpolant: the located zero and the
                // bisected one agree to the root-finder's 4 ulps of the time and the
                // bisection's last bit, at a function that crosses at a rate ~0.0014.
                for (t, e) in found.iter().zip(&expected) {
                    assert!(
                        (t - e).abs() <= 1e-12,
                        "{name} {label} {direction:?}: {t} vs {e}"
                    );
                }
                // The excursions lie inside steps, not across them: both zeros of all
                // but a few in one step (the gap of 0.0028 is below every step but some
                // adaptive first steps).
                if direction == Direction::Any {
                    let dense = solution.dense.as_ref().unwrap();
                    let (starts, lengths, _) = dense.steps();
                    let step_of = |t: f64| {
                        starts
                            .iter()
                            .zip(lengths)
                            .position(|(&s, &h)| (t - s) * (t - s - h) <= 0.0)
                    };
                    let inside = found
                        .windows(2)
                        .filter(|w| w[1] - w[0] < 0.003 && step_of(w[0]) == step_of(w[1]))
                        .count();
                    assert!(
                        inside >= 7,
                        "{name} {label}: {inside} excursions inside a step"
                    );
                }
            }
        }
    }
}

/// The located zeros are the excursion's exact ones, to the method's accuracy: `x` crosses
/// `1 - GRAZE` at `2 pi j -+ acos(1 - GRAZE)`.
#[test]
fn the_zeros_of_an_excursion_are_where_the_exact_solution_has_them() {
    let half = (1.0 - GRAZE).acos();
    for (name, solve) in methods() {
        let events = [Event::new("x above", |_, y: &[f64; 2]| {
            y[0] - (1.0 - GRAZE)
        })];
        let solution = solve(&events);
        let found: Vec<f64> = solution.events.iter().map(|e| e.t).collect();
        // From the start at the peak of t = 0: its falling zero, then two per turn.
        let exact: Vec<f64> = std::iter::once(half)
            .chain((1..10).flat_map(|j| {
                let peak = 2.0 * std::f64::consts::PI * f64::from(j);
                [peak - half, peak + half]
            }))
            .collect();
        assert_eq!(found.len(), exact.len(), "{name}: {found:?}");
        // The state's error over the run (the largest at the steps; the interpolants are as
        // accurate between them) over the crossing rate sin(half) = 0.0014, doubled.
        let error = common::oscillator_error(&solution.t, &solution.y);
        let bound = 2.0 * error / half.sin() + 1e-12;
        for (t, e) in found.iter().zip(&exact) {
            assert!(
                (t - e).abs() < bound,
                "{name}: {t} vs {e} (bound {bound:e})"
            );
        }
    }
}

/// A zero at `t0` exactly: the velocity `-sin t` starts at 0 and falls. A non-terminal event
/// counting falls (or both directions) occurs at `t0`, one counting rises does not; a
/// terminal event ignores it, and stops the run at its next falling zero, `2 pi`.
#[test]
fn a_zero_at_the_start_is_reported_by_non_terminal_events_only() {
    let v = |_: f64, y: &[f64; 2]| y[1];
    let span = (0.0, 13.0);
    let solve = |events: &[Event<2>]| {
        Dop853::with_tolerances(1e-10, 1e-10)
            .solve(&Oscillator, span, [1.0, 0.0], &Output::Steps, events)
            .unwrap()
    };
    let pi = std::f64::consts::PI;
    let falling = solve(&[Event::new("v", v).direction(Direction::Falling)]);
    let times: Vec<f64> = falling.events.iter().map(|e| e.t).collect();
    assert_eq!(times.len(), 3, "{times:?}");
    assert_eq!(times[0], 0.0);
    assert_eq!(falling.events[0].y, [1.0, 0.0]);
    assert!((times[1] - 2.0 * pi).abs() < 1e-8 && (times[2] - 4.0 * pi).abs() < 1e-8);
    let any = solve(&[Event::new("v", v)]);
    assert_eq!(any.events[0].t, 0.0);
    assert_eq!(any.events.len(), 5, "{:?}", any.events);
    let rising = solve(&[Event::new("v", v).direction(Direction::Rising)]);
    assert!(
        rising.events.iter().all(|e| e.t > 3.0),
        "{:?}",
        rising.events
    );
    assert_eq!(rising.events.len(), 2);
    let terminal = solve(&[Event::new("v", v).direction(Direction::Falling).terminal()]);
    assert_eq!(terminal.events.len(), 1);
    assert!(
        matches!(terminal.status, Status::Event { index: 0, t } if (t - 2.0 * pi).abs() < 1e-8),
        "{:?}",
        terminal.status
    );
    // A count beyond one: the zero at the start is no occurrence either.
    let second = solve(&[Event::new("v", v)
        .direction(Direction::Falling)
        .terminal_after(2)]);
    assert!(
        matches!(second.status, Status::Event { t, .. } if (t - 4.0 * pi).abs() < 1e-8),
        "{:?}",
        second.status
    );
    // Backward from 0, the velocity leaves zero upwards (sin t < 0 for t < 0): a rising
    // event occurs at the start.
    let backward = Dop853::with_tolerances(1e-10, 1e-10)
        .solve(
            &Oscillator,
            (0.0, -1.0),
            [1.0, 0.0],
            &Output::Steps,
            &[Event::new("v", v).direction(Direction::Rising)],
        )
        .unwrap();
    assert_eq!(backward.events.len(), 1);
    assert_eq!(backward.events[0].t, 0.0);
}

/// A terminal event whose function has two zeros inside one step stops at the first (in the
/// direction of integration), and another event's zero inside the same step after it did
/// not happen; backward, the first is the later time.
#[test]
fn a_terminal_event_stops_at_the_first_zero_inside_the_step() {
    let half = (1.0 - GRAZE).acos();
    let peak = 2.0 * std::f64::consts::PI;
    let above = |_: f64, y: &[f64; 2]| y[0] - (1.0 - GRAZE);
    // Zero at the peak, between the excursion's two zeros.
    let at_peak = |_: f64, y: &[f64; 2]| y[1];
    for (span, first) in [((1.0_f64, 9.0), peak - half), ((9.0, 1.0), peak + half)] {
        let x0 = [span.0.cos(), -span.0.sin()];
        let mut options = AdaptiveOptions::with_tolerances(1e-10, 1e-10);
        options.dense = true;
        let solution = Dop853::new(options)
            .solve(
                &Oscillator,
                span,
                x0,
                &Output::Steps,
                &[
                    Event::new("above", above).terminal(),
                    Event::new("peak", at_peak),
                ],
            )
            .unwrap();
        let dense = solution.dense.as_ref().unwrap();
        let (starts, lengths, _) = dense.steps();
        let last = starts.len() - 1;
        // Both zeros in the last step.
        let (a, b) = (starts[last], starts[last] + lengths[last]);
        let inside = |t: f64| (t - a) * (t - b) < 0.0;
        assert!(inside(peak - half) && inside(peak + half), "{a} {b}");
        match solution.status {
            Status::Event { index: 0, t } => {
                assert!((t - first).abs() < 1e-7, "{span:?}: {t} vs {first}");
                assert_eq!(solution.t_final, t);
                assert_eq!(dense.span(), Some((span.0, t)));
            }
            ref other => panic!("{other:?}"),
        }
        // The velocity's zero at the peak came after the terminal zero.
        assert!(
            solution.events.iter().all(|e| (e.t - peak).abs() > 1e-3),
            "{:?}",
            solution.events
        );
        assert_eq!(solution.events.last().unwrap().index, 0);
    }
}
