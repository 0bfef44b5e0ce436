//! What the step control sees: the relative motion inside the satellite in the absolute
//! formulations (a friction's decay), a stiff link's ringing at the stability limit, the
//! time the state is at, and Hairer's test for stiffness. Short spans of the accuracy sweep
//! (`benches/examples/accuracy_sweep.rs`, BENCHMARKS.md), each against a much tighter run of
//! the relative formulation.

use springsat::model::RelativeState;
use springsat::nalgebra::Vector3;
use springsat::simulate::SEPARATION_FLOOR;
use springsat::state::State;
use springsat::{
    Formulation, Frame, Initial, Method, Params, SimulationOptions, Trajectory, radial, simulate,
};

/// Largest distance between `block` of `run` and of `reference` at the same times.
fn worst(
    run: &Trajectory,
    reference: &Trajectory,
    block: impl Fn(&RelativeState) -> Vector3<f64>,
) -> f64 {
    assert_eq!(run.t, reference.t);
    run.relative
        .iter()
        .zip(&reference.relative)
        .map(|(a, b)| (block(a) - block(b)).norm())
        .fold(0.0, f64::max)
}

/// The overdamped case random draws found (tests/test_hostile.py): k = 1e-4, mu = 0.375
/// (mu/m_red = 0.075/s), the points 0.5 m apart along the radius at 7000 km, turning with the
/// orbit. DOP853 in the inertial formulation at rtol 1e-11 took 40 s steps (h mu/m_red = 3),
/// whose error norm, weighted by |r| and |v|, did not see the relative motion: its separation
/// velocity erred by 7.8e-4 m/s, more than the velocity itself (6e-4 m/s). The separation
/// `r1 - r2` and its velocity `v1 - v2` now have their own tolerances.
#[test]
fn the_absolute_formulations_see_the_overdamped_friction_mode() {
    let p = Params {
        k: 1e-4,
        mu: 0.375,
        ..Params::default()
    };
    let r = 7.0e6;
    let w = (p.gm / (r * r * r)).sqrt();
    let state = State {
        r1: Vector3::new(r + 0.5, 0.0, 0.0),
        r2: Vector3::new(r, 0.0, 0.0),
        v1: Vector3::new(0.0, w * (r + 0.5), 0.0),
        v2: Vector3::new(0.0, w * r, 0.0),
    };
    let initial = Initial::State {
        frame: Frame::Inertial,
        state,
    };
    let times: Vec<f64> = (0..=6).map(|i| 50.0 * f64::from(i)).collect();
    let base = SimulationOptions::default().with_t_eval(times);
    let reference = simulate(
        &p,
        &initial,
        (0.0, 300.0),
        &base.clone().with_method(Method::Dop853).with_rtol(1e-14),
    )
    .unwrap();
    let rtol = 1e-11;
    // The separation's velocity is held to at least its floor per step, 4 eps |r| times the
    // fastest internal rate (here the friction's, 0.075/s): 4.6e-10 m/s. Errors that add up
    // over the steps are at most the steps times it.
    let m_red = p.reduced_mass();
    let floor = SEPARATION_FLOOR * f64::EPSILON * (r + 0.5) * (p.mu / m_red);
    for formulation in [Formulation::Inertial, Formulation::Rotating] {
        for method in [Method::Dop853, Method::Dopri5] {
            let mut options = base
                .clone()
                .with_method(method)
                .with_rtol(rtol)
                .with_formulation(formulation);
            options.rotating_omega = Some(w);
            let run = simulate(&p, &initial, (0.0, 300.0), &options).unwrap();
            assert!(run.success());
            let error = worst(&run, &reference, |s| s.separation_velocity);
            let steps = run.stats.accepted_steps as f64;
            println!(
                "{} {}: {} steps, separation velocity off by {error:.2e} m/s",
                formulation.as_str(),
                method.as_str(),
                run.stats.accepted_steps
            );
            // Measured: 1.8e-10 m/s (DOP853, 16 steps), 1.5e-10 (Dopri5, 35), rotating 7.3e-10
            // and 2e-10.
            assert!(
                error < steps * floor,
                "{} {}: {error:e} m/s",
                formulation.as_str(),
                method.as_str()
            );
        }
    }
}

/// The hostile trial (k = 1e6, mu = 2.5, m1 = m2 = 10 kg: 447 rad/s, friction 0.5 1/s; the
/// radial stationary motion at r1 = 7000002 m with d + 10 cm along y) over 60 s instead of 4
/// orbits: by 40 s the physical oscillation (a 2.5 mm stretch) has decayed by e^-10 to
/// 1e-7 m, at 60 s to 8e-10 m, below the separation's tolerance rtol (|d| + l) = 4e-9 m.
fn hostile() -> (Params, RelativeState) {
    let p = Params {
        k: 1e6,
        mu: 2.5,
        ..Params::default()
    };
    let eq = radial(&p, 7_000_002.0).unwrap();
    let mut s = eq.relative_state();
    s.separation_vector.y += 0.1;
    (p, s)
}

/// Dopri5 at rtol 1e-9 kept a ringing at 447 rad/s of 1.4e-6 m (350 times the separation's
/// tolerance) long after the physical oscillation had decayed, its steps at its stability
/// limit (h w = 1.28) where its error estimate sees a thousandth of that mode's error; DOP853
/// 15 times its tolerance. The separation's velocity held to its turning speed with the orbit
/// (rtol |d| n, `DefaultTolerances::state_scales` of the relative formulation) lets the error
/// estimate see the ringing before it grows.
#[test]
fn a_stiff_link_does_not_ring_above_its_tolerance() {
    let (p, s) = hostile();
    let span = 60.0;
    let times: Vec<f64> = (0..=40).map(|i| 40.0 + 0.5 * f64::from(i)).collect();
    let base = SimulationOptions::default().with_t_eval(times);
    let initial = Initial::Relative(s);
    let reference = simulate(
        &p,
        &initial,
        (0.0, span),
        &base.clone().with_method(Method::Dop853).with_rtol(1e-13),
    )
    .unwrap();
    let rtol = 1e-9;
    let tolerance = rtol * (s.separation_vector.norm() + p.l);
    for method in [Method::Dopri5, Method::Dop853, Method::Auto] {
        let run = simulate(
            &p,
            &initial,
            (0.0, span),
            &base.clone().with_method(method).with_rtol(rtol),
        )
        .unwrap();
        assert!(run.success(), "{}", run.message());
        let error = worst(&run, &reference, |s| s.separation_vector);
        println!(
            "{}: {} steps, separation off by {error:.2e} m ({:.1e} of its tolerance), stiff at {:?}",
            method.as_str(),
            run.stats.accepted_steps,
            error / tolerance,
            run.stiff_at
        );
        // Measured: 3.6e-3 and 4.5e-4 of the tolerance over 40 to 60 s (Dopri5, DOP853).
        assert!(error < tolerance, "{}: {error:e} m", method.as_str());
    }
}

/// Stiff links at their stability limit: the stiff spring at rest on its stationary motion
/// (nothing to resolve inside the satellite, so the steps grow to the limit of its 447 rad/s
/// oscillation on the imaginary axis: Dopri5's h w = 1.0 at rtol 1e-9; DOP853's 5.96 is
/// reached with less friction and a looser tolerance, mu = 0.25 at rtol 1e-6, and with
/// mu = 2.5 at rtol 1e-9 its steps stay at h w = 2.7, limited by the accuracy of the forced
/// response, and rightly are not flagged), and Dopri5 on a friction 10 times the spring's
/// rate on a soft spring (k/m_red = 1e-2 1/s^2, mu/m_red = 10 1/s: an overdamped decay at
/// -10 1/s, whose limit is on the negative real axis, where the orbit alone would allow a
/// minute). Hairer's test says so, and the run goes on to its end. DOP853 on that friction
/// takes steps of at most 3 m_red/mu (`DOP853_FRICTION_STEP`), below its limit: not stiff.
#[test]
fn a_stiff_link_at_its_stability_limit_is_found_stiff() {
    let stiff_spring = hostile().0;
    let lightly_damped = Params {
        mu: 0.25,
        ..stiff_spring
    };
    let friction = Params {
        k: 5e-2,
        mu: 50.0,
        ..Params::default()
    };
    for (p, method, rtol, span, stretch, stiff) in [
        (stiff_spring, Method::Dopri5, 1e-9, 20.0, 0.0, true),
        (lightly_damped, Method::Dop853, 1e-6, 20.0, 0.0, true),
        (friction, Method::Dopri5, 1e-9, 3000.0, 1e-3, true),
        (friction, Method::Dop853, 1e-9, 3000.0, 1e-3, false),
        (friction, Method::Auto, 1e-9, 3000.0, 1e-3, false),
    ] {
        let eq = radial(&p, 7_000_002.0).unwrap();
        let mut s = eq.relative_state();
        s.separation_vector.x += stretch;
        let run = simulate(
            &p,
            &Initial::Relative(s),
            (0.0, span),
            &SimulationOptions::default()
                .with_method(method)
                .with_rtol(rtol)
                .with_t_eval(vec![span]),
        )
        .unwrap();
        let rate = (p.k / p.reduced_mass()).sqrt().max(p.mu / p.reduced_mass());
        println!(
            "k = {}, mu = {}, {}: {} steps, h |lambda| = {:.2} on average, stiff at {:?}",
            p.k,
            p.mu,
            method.as_str(),
            run.stats.accepted_steps,
            span / run.stats.accepted_steps as f64 * rate,
            run.stiff_at
        );
        assert_eq!(run.status, springsat::ode::Status::Finished);
        assert_eq!(run.t, [span]);
        if !stiff {
            assert_eq!(run.stiff_at, None);
            assert_eq!(run.message(), run.status.to_string());
            continue;
        }
        let t = run.stiff_at.expect("stiff");
        assert!(t > 0.0 && t < span, "{t}");
        assert!(run.stiff());
        let message = run.message();
        assert!(
            message.starts_with(
                "reached the end of the integration span; the problem became stiff at t = "
            ),
            "{message}"
        );
    }
}

/// DOP853's error estimate does not see the error of an overdamped friction mode resolved
/// beyond `h mu/m_red = 3`, below its stability limit of 6.4 (`DOP853_FRICTION_STEP`): the
/// sweep's stiffest friction (k/m_red = 1e-5 1/s^2, mu/m_red = 10 1/s) over 300 s at rtol
/// 1e-12, against a reference whose steps are held to h mu/m_red = 0.5.
#[test]
fn dop853_resolves_a_strong_friction() {
    let p = Params {
        k: 5e-5,
        mu: 50.0,
        ..Params::default()
    };
    // The radial stationary motion (this spring is just stiff enough for one), as the sweep.
    let eq = radial(&p, 7_000_002.0).unwrap();
    let mut s = eq.relative_state();
    let d = s.separation_vector;
    let along = d / d.norm();
    s.separation_vector += 0.01 * along + 0.1 * Vector3::z().cross(&along);
    s.separation_velocity.z += 1e-4;
    let span = 300.0;
    let times: Vec<f64> = (0..=40).map(|i| 7.5 * f64::from(i)).collect();
    let base = SimulationOptions::default().with_t_eval(times);
    let initial = Initial::Relative(s);
    let reference = simulate(
        &p,
        &initial,
        (0.0, span),
        &base
            .clone()
            .with_method(Method::Dop853)
            .with_rtol(1e-14)
            .with_max_step(0.05),
    )
    .unwrap();
    let rtol = 1e-12;
    let run = simulate(
        &p,
        &initial,
        (0.0, span),
        &base.with_method(Method::Dop853).with_rtol(rtol),
    )
    .unwrap();
    let error = worst(&run, &reference, |s| s.separation_velocity);
    // The separation velocity's tolerance: rtol times its turning speed (2.2e-3 m/s), at
    // least its floor 4 eps max(|d|, l) mu/m_red = 1.8e-14 m/s.
    let tolerance = rtol * 2.3e-3 + 4.0 * f64::EPSILON * 2.0 * 10.0;
    println!(
        "{} steps, separation velocity off by {error:.2e} m/s ({:.2} of its tolerance)",
        run.stats.accepted_steps,
        error / tolerance
    );
    // Measured: 3.6e-15 m/s in 1016 steps (3.1e-12 m/s in 640 steps at h mu/m_red = 4.7).
    assert!(error < tolerance, "{error:e} m/s");
}

/// The time a state is at: with the step fixed by `max_step` (1 ms), every `t + h` rounded
/// the same way, and the time lagged the state by up to half an ulp of `t` per step, the
/// centre of mass then off by |V| times the lag (2.6e-6 m after 150 s in the trial, for
/// every rtol: 4e-6 to 2e-5 m over 4 orbits). Each step now advances the state by exactly
/// the difference of its two times.
#[test]
fn the_state_is_at_its_time_after_many_equal_steps() {
    let (p, s) = hostile();
    let span = 60.0;
    let times: Vec<f64> = (0..=6).map(|i| 10.0 * f64::from(i)).collect();
    let base = SimulationOptions::default().with_t_eval(times);
    let initial = Initial::Relative(s);
    let reference = simulate(
        &p,
        &initial,
        (0.0, span),
        &base.clone().with_method(Method::Dop853).with_rtol(1e-13),
    )
    .unwrap();
    let run = simulate(
        &p,
        &initial,
        (0.0, span),
        &base
            .with_method(Method::Dopri5)
            .with_rtol(1e-9)
            .with_max_step(1e-3),
    )
    .unwrap();
    let error = worst(&run, &reference, |s| s.com);
    println!("centre of mass off by {error:.2e} m");
    // Steps of 1 ms resolve the orbit (n h = 1e-6) far below its rounding: what is left is
    // an ulp or two of the orbit's radius (9.3e-10 m each). A lag of the time behind the
    // state of one ulp of t per step (7e-15 s) over the 60000 steps would put it at
    // 7.5e3 m/s * 4e-10 s = 3e-6 m.
    let ulp = 9.3e-10;
    assert!(error < 4.0 * ulp, "{error:e} m");
}

/// A motion that is not stiff is not found so: the links of the benchmark problem, soft
/// (k = 1e-3) and stiffer (k = 0.07, 110 times the orbital rate), over four orbits.
#[test]
fn a_motion_that_is_not_stiff_is_not_found_so() {
    for k in [1e-3, 0.07] {
        let p = Params {
            k,
            mu: 0.01,
            ..Params::default()
        };
        let eq = radial(&p, 7_000_002.0).unwrap();
        let mut s = eq.relative_state();
        s.separation_vector.x += 0.01;
        s.separation_vector.y += 0.1;
        let span = 4.0 * 2.0 * std::f64::consts::PI / eq.omega();
        for (method, rtol) in [(Method::Dopri5, 1e-10), (Method::Dop853, 1e-13)] {
            let run = simulate(
                &p,
                &Initial::Relative(s),
                (0.0, span),
                &SimulationOptions::default()
                    .with_method(method)
                    .with_rtol(rtol)
                    .with_t_eval(vec![span]),
            )
            .unwrap();
            println!(
                "k = {k}, {}: {} steps",
                method.as_str(),
                run.stats.accepted_steps
            );
            // Tested every 100 steps (ode/stiffness.rs), 20 times at least.
            assert!(run.stats.accepted_steps > 2000);
            assert_eq!(run.stiff_at, None, "k = {k}, {}", method.as_str());
            assert_eq!(run.message(), run.status.to_string());
        }
    }
}
