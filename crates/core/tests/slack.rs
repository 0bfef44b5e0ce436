//! The slack of a damped device and grazing crossings, as a new user met them: two zeros of an
//! event function inside one step are found, on every method of `simulate`, and checked
//! against a brute-force sampling of the run's own dense output (the same interpolants, so
//! the counts must agree and the times to the root-finder's precision).
//!
//! The device: 100 kg and 5 kg joined by a 100 m spring of `k = 1e-3 N/m` with friction
//! `mu = 0.05 kg/s`, at 400 km above the Earth (its spring period 433 s, its radial motion
//! stretched 1.87 m), near its radial motion.

use springsat::ensemble::{Control, EnsembleOptions, Run, simulate_many};
use springsat::events::SatelliteEvent;
use springsat::model::RelativeState;
use springsat::ode::Direction;
use springsat::{Initial, Method, Params, SimulationOptions, Trajectory, radial, simulate};

fn device(mu: f64) -> Params {
    Params {
        m1: 100.0,
        m2: 5.0,
        l: 100.0,
        k: 1e-3,
        mu,
        ..Params::default()
    }
}

/// The start on the device's radial motion at 400 km with the separation's velocity changed
/// by `dv` (m/s, inertial axes: x radial, y along the track, z normal at the start).
fn start(p: &Params, dv: [f64; 3]) -> RelativeState {
    let eq = radial(p, p.planet_radius + 400e3).unwrap();
    let mut s = eq.relative_state();
    s.separation_velocity.x += dv[0];
    s.separation_velocity.y += dv[1];
    s.separation_velocity.z += dv[2];
    s
}

/// The tension `k x + mu |d|'` (N) of a relative state.
fn tension(p: &Params, s: &RelativeState) -> f64 {
    let (d, u) = (&s.separation_vector, &s.separation_velocity);
    let rho = d.norm();
    p.k * (rho - p.l) + p.mu * d.dot(u) / rho
}

/// The times where `q` crosses zero in `direction` along the dense output of `run`: its sign
/// changes on a grid of `dt`, each bisected to adjacent doubles.
fn sampled_zeros(
    run: &Trajectory,
    q: &dyn Fn(f64) -> f64,
    direction: Direction,
    dt: f64,
) -> Vec<f64> {
    let (t0, t1) = run.dense.as_ref().unwrap().span().unwrap();
    let n = ((t1 - t0) / dt).ceil() as usize;
    let time = |i: usize| {
        if i == n {
            t1
        } else {
            t0 + (t1 - t0) * i as f64 / n as f64
        }
    };
    let mut zeros = Vec::new();
    let mut before = q(t0);
    for i in 1..=n {
        let after = q(time(i));
        let rising = before < 0.0 && after >= 0.0;
        let falling = before > 0.0 && after <= 0.0;
        let counted = match direction {
            Direction::Any => rising || falling,
            Direction::Rising => rising,
            Direction::Falling => falling,
        };
        if counted {
            let (mut lo, mut hi) = (time(i - 1), time(i));
            loop {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if (q(mid) > 0.0) == (before > 0.0) {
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

/// The index of the step of `run`'s dense output that holds `t`.
fn step_of(run: &Trajectory, t: f64) -> usize {
    let (starts, lengths, _) = run.dense.as_ref().unwrap().solution().steps();
    starts
        .iter()
        .zip(lengths)
        .position(|(&s, &h)| t >= s && t <= s + h)
        .unwrap()
}

/// The new user's case: the tension negative from 35 s to 64 s, inside one Dop853 step (from
/// 28 s to 80 s) at the default tolerances, which the ends of the step do not show. Found by
/// searching random separation velocities for such a dip in the first steps.
#[test]
fn a_slack_dip_inside_one_step_is_reported() {
    let p = device(0.05);
    let s = start(&p, [-0.0295, -0.0485, 0.0061]);
    let options = SimulationOptions::default()
        .with_events(vec![
            SatelliteEvent::impact(),
            SatelliteEvent::slack().direction(Direction::Any),
        ])
        .with_dense(true);
    let run = simulate(&p, &Initial::Relative(s), (0.0, 600.0), &options).unwrap();
    assert_eq!(run.status.code(), 0, "{}", run.status);
    let dense = run.dense.as_ref().unwrap();
    let q = |t: f64| tension(&p, &dense.relative(t).unwrap());
    let expected = sampled_zeros(&run, &q, Direction::Any, 0.25);
    let found: Vec<f64> = run.events.iter().map(|e| e.t).collect();
    assert!(expected.len() >= 2, "{expected:?}");
    assert_eq!(found.len(), expected.len(), "{found:?} vs {expected:?}");
    for (t, e) in found.iter().zip(&expected) {
        // The same function on the same interpolant, crossing at ~1e-4 N/s.
        assert!((t - e).abs() < 1e-9, "{t} vs {e}");
    }
    // The dip: its fall and its rise inside one step, whose ends are both taut.
    let (fall, rise) = (found[0], found[1]);
    assert!(
        fall > 30.0 && rise < 70.0 && rise - fall > 20.0,
        "{fall} {rise}"
    );
    let step = step_of(&run, fall);
    assert_eq!(step, step_of(&run, rise), "the dip spans two steps");
    let (starts, lengths, _) = dense.solution().steps();
    let (a, b) = (starts[step], starts[step] + lengths[step]);
    assert!(q(a) > 0.0 && q(b) > 0.0, "{a} {b}");
    // The default slack event (falling): its first occurrence is the dip's fall.
    let slack = simulate(
        &p,
        &Initial::Relative(s),
        (0.0, 600.0),
        &SimulationOptions::default().with_events(vec![SatelliteEvent::slack()]),
    )
    .unwrap();
    assert_eq!(slack.events[0].t, fall);
}

/// Grazing crossings, on every method of `simulate`: the extension just above its lowest
/// turn, the pitch just below its highest (the libration's), the tension (a callable) just
/// above its lowest. Each level is crossed a quarter of a second before and after its turn, inside
/// one step of every method (steps of 5 s to 90 s); the events must be the zeros that the
/// brute-force sampling of the dense output shows.
#[test]
fn grazing_crossings_are_found_on_every_method() {
    let methods = [
        (Method::Rk4 { dt: 5.0 }, 0.05),
        (Method::Dopri5, 0.05),
        (Method::Dop853, 0.05),
        (Method::Auto, 0.05),
        (Method::Stormer { dt: 5.0, order: 10 }, 0.0),
        (Method::Rkn12, 0.0),
    ];
    // Two and a half librations.
    let span = (0.0, 8000.0);
    for (method, mu) in methods {
        let p = device(mu);
        let s = start(&p, [0.02, 0.1, 0.0]);
        let initial = Initial::Relative(s);
        let options = SimulationOptions::default()
            .with_method(method)
            .with_dense(true)
            .with_events(vec![]);
        // The method's own run, for its extremes (the events change no step).
        let plain = simulate(&p, &initial, span, &options).unwrap();
        let dense = plain.dense.as_ref().unwrap();
        let (starts, lengths, _) = dense.solution().steps();
        // The level just beyond the lowest turn of `f` (a local minimum on a grid of 0.1 s)
        // that lies at least 0.6 s inside a step, such that `f` crosses it a quarter of a
        // second before and after the turn (from the second difference there).
        let graze = |name: &str, f: &dyn Fn(f64) -> f64| {
            let inside = |t: f64| {
                starts
                    .iter()
                    .zip(lengths)
                    .any(|(&a, &h)| t - 0.6 >= a && t + 0.6 <= a + h)
            };
            let (turn, value) = (10..79_990)
                .map(|i| f64::from(i) * 0.1)
                .filter(|&t| f(t) < f(t - 0.1) && f(t) < f(t + 0.1) && inside(t))
                .map(|t| (t, f(t)))
                .fold((f64::NAN, f64::INFINITY), |best, c| {
                    if c.1 < best.1 { c } else { best }
                });
            assert!(turn.is_finite(), "{method:?} {name}: no turn inside a step");
            let curvature = f(turn - 1.0) - 2.0 * value + f(turn + 1.0);
            value + 0.5 * curvature * 0.25 * 0.25
        };
        let extension = |t: f64| dense.extension(t).unwrap();
        let pitch = |t: f64| dense.attitude(t).unwrap().pitch;
        let stretch = |t: f64| tension(&p, &dense.relative(t).unwrap());
        let x_level = graze("extension", &extension);
        let pitch_level = -graze("pitch", &|t| -pitch(t));
        let t_level = graze("tension", &stretch);
        let events = vec![
            SatelliteEvent::extension(x_level),
            SatelliteEvent::pitch(pitch_level),
            SatelliteEvent::on_relative("tension", move |_, s| tension(&p, s) - t_level),
        ];
        let run = simulate(&p, &initial, span, &options.clone().with_events(events)).unwrap();
        assert_eq!(run.stats, plain.stats, "{method:?}");
        let dense = run.dense.as_ref().unwrap();
        type Quantity<'a> = Box<dyn Fn(f64) -> f64 + 'a>;
        let quantities: [(&str, Quantity<'_>); 3] = [
            (
                "extension",
                Box::new(|t| dense.extension(t).unwrap() - x_level),
            ),
            (
                "pitch",
                Box::new(|t| (dense.attitude(t).unwrap().pitch - pitch_level).sin()),
            ),
            (
                "tension",
                Box::new(|t| tension(&p, &dense.relative(t).unwrap()) - t_level),
            ),
        ];
        for (index, (name, q)) in quantities.iter().enumerate() {
            // A fiftieth of a second: each graze (half a second) sampled 25 times.
            let expected = sampled_zeros(&run, q.as_ref(), Direction::Any, 0.02);
            let found: Vec<f64> = run
                .events
                .iter()
                .filter(|e| e.index == index)
                .map(|e| e.t)
                .collect();
            assert_eq!(
                found.len(),
                expected.len(),
                "{method:?} {name}: {found:?} vs {expected:?}"
            );
            for (t, e) in found.iter().zip(&expected) {
                assert!((t - e).abs() < 1e-7, "{method:?} {name}: {t} vs {e}");
            }
            // The graze: two zeros about half a second apart, inside one step.
            let inside = found
                .windows(2)
                .any(|w| w[1] - w[0] < 2.0 && step_of(&run, w[0]) == step_of(&run, w[1]));
            assert!(
                inside,
                "{method:?} {name}: no graze inside a step: {found:?}"
            );
        }
    }
}

/// A tiny linear congruential generator: uniform in [0, 1).
fn uniform(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// The starts of the device's Monte Carlo: its radial motion with random separation
/// velocities, uniform in +-0.1 m/s radially (the spring's oscillation, slack where it
/// exceeds the stretch of 1.87 m: about 0.03 m/s), +-0.17 m/s along the track (pitch
/// librations up to about 50 degrees) and +-0.02 m/s normal to the orbit.
fn monte_carlo_starts(p: &Params, runs: usize, seed: u64) -> Vec<RelativeState> {
    let mut seed = seed;
    (0..runs)
        .map(|_| {
            let mut draw = |half: f64| half * (2.0 * uniform(&mut seed) - 1.0);
            let dv = [draw(0.1), draw(0.17), draw(0.02)];
            start(p, dv)
        })
        .collect()
}

/// The Monte Carlo of the new user's device over five orbits: every falling zero of the
/// tension that a 0.25 s sampling of a run's dense output shows is a slack event of the run
/// (the same interpolants: a zero the sampling shows lies in its sampling interval, and the
/// event there is that zero), and every slack event is a falling zero of the tension (events
/// of dips shorter than the sampling, which it cannot show, included). Its size is
/// `SPRINGSAT_SLACK_RUNS` runs (default 300).
#[test]
fn every_falling_zero_of_the_tension_in_a_monte_carlo_is_a_slack_event() {
    let runs: usize = std::env::var("SPRINGSAT_SLACK_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let p = device(0.05);
    let n = (p.gm / (p.planet_radius + 400e3).powi(3)).sqrt();
    let span = (0.0, 5.0 * 2.0 * std::f64::consts::PI / n);
    let starts = monte_carlo_starts(&p, runs, 2026);
    let options = SimulationOptions::default()
        .with_events(vec![SatelliteEvent::impact(), SatelliteEvent::slack()])
        .with_dense(true);
    // Per run: the falls the sampling shows, the slack events, and the falls that the ends of
    // the steps show (the detection before this search).
    let check = |s: &RelativeState| -> [usize; 3] {
        let run = simulate(&p, &Initial::Relative(*s), span, &options).unwrap();
        assert_eq!(run.status.code(), 0, "{}", run.status);
        let dense = run.dense.as_ref().unwrap();
        let q = |t: f64| tension(&p, &dense.relative(t).unwrap());
        let slack: Vec<f64> = run
            .events
            .iter()
            .filter(|e| e.name == "slack")
            .map(|e| e.t)
            .collect();
        let dt = 0.25;
        let grid = ((span.1 - span.0) / dt).ceil() as usize;
        let mut sampled = 0;
        let mut before = q(0.0);
        for i in 1..=grid {
            let (a, b) = (dt * (i - 1) as f64, (dt * i as f64).min(span.1));
            let after = q(b);
            if before > 0.0 && after <= 0.0 {
                sampled += 1;
                assert!(
                    slack.iter().any(|&t| t > a && t <= b),
                    "a fall of the tension in ({a}, {b}] s without a slack event: {slack:?}"
                );
            }
            before = after;
        }
        for &t in &slack {
            // The located zero is on the far side: the tension there is not positive, just
            // before it positive.
            let earlier = t - 1e-9 * t.max(1.0);
            assert!(
                q(t) <= 0.0 && q(earlier) > 0.0,
                "slack at {t}: {} {}",
                q(earlier),
                q(t)
            );
        }
        let (starts, lengths, _) = dense.solution().steps();
        let ends_show = starts
            .iter()
            .zip(lengths)
            .filter(|&(&a, &h)| q(a) > 0.0 && q((a + h).min(span.1)) <= 0.0)
            .count();
        [sampled, slack.len(), ends_show]
    };
    let results: Vec<[usize; 3]> = std::thread::scope(|scope| {
        let half = starts.len() / 2;
        let (first, second) = starts.split_at(half);
        let one = scope.spawn(|| first.iter().map(check).collect::<Vec<_>>());
        let two = scope.spawn(|| second.iter().map(check).collect::<Vec<_>>());
        let mut all = one.join().unwrap();
        all.extend(two.join().unwrap());
        all
    });
    let runs_with = |k: usize| results.iter().filter(|r| r[k] > 0).count();
    let events = |k: usize| results.iter().map(|r| r[k]).sum::<usize>();
    println!(
        "{runs} runs: slack in {} by a 0.25 s sampling, in {} by the events, in {} by the steps' \
         ends alone; falls: {} sampled, {} slack events, {} shown by the steps' ends",
        runs_with(0),
        runs_with(1),
        runs_with(2),
        events(0),
        events(1),
        events(2)
    );
    // The dips are there to be found: some runs go slack, some dips lie inside steps.
    assert!(runs_with(0) > runs / 20, "{} of {runs}", runs_with(0));
    assert!(events(2) < events(0), "no dip inside a step");
    assert_eq!(runs_with(1), runs_with(0));
}

/// The ensemble's extremes and the slack events agree: with friction, a run whose least
/// tension is below zero has a slack event, and one whose least tension is above zero has
/// none; without friction the same holds for the extension, whose falling through zero is
/// then the slack. Runs that start slack are left out (a fall needs a taut start).
#[test]
fn the_least_tension_of_the_extremes_says_whether_a_run_went_slack() {
    for mu in [0.05, 0.0] {
        let p = device(mu);
        let runs: Vec<Run> = monte_carlo_starts(&p, 100, 7)
            .into_iter()
            .filter(|s| tension(&p, s) > 0.0)
            .map(|s| Run {
                params: p,
                initial: Initial::Relative(s),
                formulation: None,
            })
            .collect();
        let options = SimulationOptions::default()
            .with_events(vec![SatelliteEvent::impact(), SatelliteEvent::slack()])
            .with_t_eval(vec![]);
        let ensemble = simulate_many(
            &runs,
            (0.0, 12_000.0),
            &options,
            &EnsembleOptions::default()
                .with_threads(2)
                .with_extremes(true),
            &Control::new(),
        )
        .unwrap();
        let extremes = ensemble.extremes.as_ref().unwrap();
        let (mut slack, mut taut) = (0, 0);
        for (i, e) in extremes.iter().enumerate() {
            let went_slack = ensemble.events[i].iter().any(|e| e.name == "slack");
            let least = if mu == 0.0 {
                e.extension.min
            } else {
                e.tension.min
            };
            assert_eq!(least < 0.0, went_slack, "run {i}: least {least}");
            if mu == 0.0 {
                // Without friction the tension is k times the extension.
                assert!((e.tension.min - p.k * e.extension.min).abs() <= 1e-15 * p.k * p.l);
            }
            if went_slack {
                slack += 1;
            } else {
                taut += 1;
            }
        }
        assert!(slack > 5 && taut > 5, "mu {mu}: {slack} slack, {taut} taut");
    }
}
