//! What the integration tests share: test problems with known solutions ([`problems`]), the
//! paper's example ([`paper`]), and the multistep methods' order and interpolant checks.
//! Each test crate uses a part of it.
#![allow(dead_code)]

pub mod hill;
pub mod paper;
pub mod problems;

pub use problems::{Oscillator, oscillator_error};

use springsat::ode::{Integrator, Output, Status};

/// Asserts that `method(dt, order)` converges at its order on the oscillator over 20 rad:
/// for each `(order, [dt; 3])`, the error ratio between successive steps gives the order to
/// within 0.4.
pub fn assert_orders<I: Integrator<2>>(
    method: impl Fn(f64, usize) -> I,
    cases: &[(usize, [f64; 3])],
) {
    for &(order, steps) in cases {
        let errors: Vec<f64> = steps
            .iter()
            .map(|&dt| {
                let s = method(dt, order)
                    .solve(&Oscillator, (0.0, 20.0), [1.0, 0.0], &Output::Steps, &[])
                    .unwrap();
                assert_eq!(s.status, Status::Finished);
                oscillator_error(&s.t, &s.y)
            })
            .collect();
        for pair in 0..2 {
            let measured =
                (errors[pair] / errors[pair + 1]).ln() / (steps[pair] / steps[pair + 1]).ln();
            println!("order {order}: errors {errors:?}, measured order {measured:.2}");
            assert!(
                (measured - order as f64).abs() < 0.4,
                "order {order}: {measured:.2}"
            );
        }
    }
}

/// Asserts that `method(dt, order)`'s output between grid points is as accurate as at them
/// (within 2x) on the oscillator, and that asking for output times changes no step.
pub fn assert_interpolant_as_accurate<I: Integrator<2>>(
    method: impl Fn(f64, usize) -> I,
    cases: &[(usize, f64)],
) {
    for &(order, dt) in cases {
        let steps = method(dt, order)
            .solve(&Oscillator, (0.0, 20.0), [1.0, 0.0], &Output::Steps, &[])
            .unwrap();
        let times: Vec<f64> = (0..=997).map(|i| f64::from(i) * 20.0 / 997.0).collect();
        let between = method(dt, order)
            .solve(
                &Oscillator,
                (0.0, 20.0),
                [1.0, 0.0],
                &Output::Times(times),
                &[],
            )
            .unwrap();
        let at = oscillator_error(&steps.t, &steps.y);
        let inside = oscillator_error(&between.t, &between.y);
        println!("order {order}: error at grid points {at:.2e}, between {inside:.2e}");
        assert!(
            inside <= 2.0 * at.max(1e-14),
            "order {order}: {inside:e} vs {at:e}"
        );
        assert_eq!(between.stats, steps.stats);
    }
}
