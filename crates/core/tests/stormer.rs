//! Störmer's method: its order, exactness for polynomial accelerations, velocities, the
//! interpolant between grid points, events, backward runs, and the systems it refuses.

use springsat::ode::{
    Direction, Event, Integrator, MAX_MULTISTEP_ORDER as MAX_ORDER, OdeSystem, Output, Status,
    Stormer,
};

mod common;
use common::{Oscillator, assert_interpolant_as_accurate, assert_orders};

#[test]
fn the_global_error_falls_at_the_methods_order() {
    // Positions and velocities over 20 rad: halving h divides the error by 2^order. Steps
    // inside each order's stability interval, errors between 1e-3 and 1e-12.
    assert_orders(
        Stormer::new,
        &[
            (2, [0.1, 0.05, 0.025]),
            (4, [0.2, 0.1, 0.05]),
            (8, [0.2, 0.1, 0.05]),
            (10, [0.15, 0.1, 0.07]),
            (11, [0.12, 0.09, 0.07]),
        ],
    );
}

/// q'' = a polynomial in t of degree `degree`, q(0) = 0, q'(0) = 0.
struct Polynomial {
    degree: i32,
}

impl OdeSystem<2> for Polynomial {
    fn rhs(&self, t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        dydt[0] = y[1];
        dydt[1] = (0..=self.degree)
            .map(|m| f64::from((m + 1) * (m + 2)) * t.powi(m))
            .sum();
    }
}

#[test]
fn polynomial_accelerations_below_the_order_are_integrated_exactly() {
    // Exact solution q = sum t^(m+2), v = sum (m+2) t^(m+1): the start (DOP853) is exact for
    // accelerations of degree 6, the method for degree order - 1, at and between grid points.
    for order in 2..=MAX_ORDER {
        let degree = (order as i32 - 1).min(6);
        let system = Polynomial { degree };
        let exact = |t: f64| {
            (
                (0..=degree).map(|m| t.powi(m + 2)).sum::<f64>(),
                (0..=degree)
                    .map(|m| f64::from(m + 2) * t.powi(m + 1))
                    .sum::<f64>(),
            )
        };
        let s = Stormer {
            dense: true,
            ..Stormer::new(0.11, order)
        }
        .solve(&system, (0.0, 2.0), [0.0, 0.0], &Output::Steps, &[])
        .unwrap();
        let (q_scale, v_scale) = exact(2.0);
        let check = |t: f64, y: &[f64; 2], what: &str| {
            let (q, v) = exact(t);
            assert!(
                (y[0] - q).abs() <= 256.0 * f64::EPSILON * q_scale,
                "order {order} {what} t = {t}: q {} vs {q}",
                y[0]
            );
            assert!(
                (y[1] - v).abs() <= 256.0 * f64::EPSILON * v_scale,
                "order {order} {what} t = {t}: v {} vs {v}",
                y[1]
            );
        };
        for (&t, y) in s.t.iter().zip(&s.y) {
            check(t, y, "grid");
        }
        let dense = s.dense.unwrap();
        for i in 0..=200 {
            let t = f64::from(i) * 0.01;
            check(t, &dense.evaluate(t).unwrap(), "between");
        }
    }
}

#[test]
fn one_evaluation_per_step_on_a_uniform_grid() {
    let s = Stormer::new(0.3, 6)
        .solve(&Oscillator, (1.0, 11.0), [1.0, 0.0], &Output::Steps, &[])
        .unwrap();
    // ceil(10 / 0.3) = 34 steps of 10/34.
    assert_eq!(s.t.len(), 35);
    assert_eq!(*s.t.last().unwrap(), 11.0);
    assert_eq!(s.stats.accepted_steps, 34);
    // f(y0) and the form check (two), 5 start steps x 4 substeps x 12, then one per step.
    assert_eq!(s.stats.rhs_evaluations, 3 + 5 * 4 * 12 + 29);
}

#[test]
fn output_between_grid_points_is_as_accurate_as_at_them() {
    assert_interpolant_as_accurate(Stormer::new, &[(4, 0.2), (8, 0.2), (10, 0.1)]);
}

#[test]
fn events_are_located_on_the_interpolant() {
    let event = Event::new("x = 0 rising", |_, y: &[f64; 2]| y[0]).direction(Direction::Rising);
    let s = Stormer::new(0.05, 10)
        .solve(
            &Oscillator,
            (0.0, 20.0),
            [1.0, 0.0],
            &Output::Steps,
            &[event],
        )
        .unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!(s.events.len(), 3);
    for (hit, t) in s.events.iter().zip([1.5 * pi, 3.5 * pi, 5.5 * pi]) {
        assert!((hit.t - t).abs() < 1e-11, "{} vs {t}", hit.t);
    }
    let stop = Event::new("x = 0.5", |_, y: &[f64; 2]| y[0] - 0.5).terminal();
    let s = Stormer::new(0.1, 10)
        .solve(
            &Oscillator,
            (0.0, 20.0),
            [1.0, 0.0],
            &Output::Steps,
            &[stop],
        )
        .unwrap();
    let Status::Event { t, .. } = s.status else {
        panic!("{:?}", s.status)
    };
    assert!((t - std::f64::consts::FRAC_PI_3).abs() < 1e-9, "{t}");
}

#[test]
fn backward_runs_retrace_the_forward_ones() {
    let forward = Stormer::new(0.1, 10)
        .solve(&Oscillator, (0.0, 10.0), [1.0, 0.0], &Output::Steps, &[])
        .unwrap();
    let end = *forward.y.last().unwrap();
    let backward = Stormer::new(0.1, 10)
        .solve(&Oscillator, (10.0, 0.0), end, &Output::Steps, &[])
        .unwrap();
    let start = backward.y.last().unwrap();
    assert!(
        (start[0] - 1.0).abs() < 1e-10 && start[1].abs() < 1e-10,
        "{start:?}"
    );
}

/// x'' = -x - 0.1 x': damped, so the acceleration depends on the velocity.
struct Damped;

impl OdeSystem<2> for Damped {
    fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        *dydt = [y[1], -y[0] - 0.1 * y[1]];
    }
}

/// x' = -x: not a second-order system.
struct Decay;

impl OdeSystem<2> for Decay {
    fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        *dydt = [-y[0], -y[1]];
    }
}

#[test]
fn systems_not_of_the_form_are_refused() {
    for error in [
        Stormer::new(0.1, 8)
            .solve(&Damped, (0.0, 1.0), [1.0, 0.0], &Output::Steps, &[])
            .unwrap_err(),
        Stormer::new(0.1, 8)
            .solve(&Decay, (0.0, 1.0), [1.0, 1.0], &Output::Steps, &[])
            .unwrap_err(),
        Stormer::new(0.1, 1)
            .solve(&Oscillator, (0.0, 1.0), [1.0, 0.0], &Output::Steps, &[])
            .unwrap_err(),
    ] {
        let text = format!("{error}");
        assert!(text.contains("method") || text.contains("order"), "{text}");
    }
}

/// q'' = 6 q^2 from q = 1, q' = 2: q = 1/(1 - t)^2, infinite at t = 1.
struct Blowup;

impl OdeSystem<2> for Blowup {
    fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        *dydt = [y[1], 6.0 * y[0] * y[0]];
    }
}

#[test]
fn a_blow_up_fails_with_the_finite_states_before_it() {
    let s = Stormer::new(0.001, 8)
        .solve(&Blowup, (0.0, 2.0), [1.0, 2.0], &Output::Steps, &[])
        .unwrap();
    let Status::Failed(springsat::ode::Failure::NonFinite { t }) = s.status else {
        panic!("{:?}", s.status)
    };
    assert!(t > 0.9 && t < 1.1, "{t}");
    assert!(s.y.iter().flatten().all(|v| v.is_finite()));
    // Where the solution is still moderate it is the exact one, 1/(1 - t)^2.
    let (t_half, y_half) = s.t.iter().zip(&s.y).find(|(t, _)| **t >= 0.5).unwrap();
    let exact = 1.0 / (1.0 - t_half).powi(2);
    assert!(
        (y_half[0] - exact).abs() < 1e-9 * exact,
        "{} vs {exact}",
        y_half[0]
    );
}
