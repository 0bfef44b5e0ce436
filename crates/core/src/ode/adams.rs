//! Adams–Bashforth–Moulton methods with a fixed step, in predict–evaluate–correct–evaluate
//! (PECE) form: two evaluations of the system per step at any order, where a Runge–Kutta
//! method of order 8 takes twelve.

use super::adaptive::{INTERRUPT_INTERVAL, compensated_sum};
use super::dop853::eighth_order_step;
use super::events::{Event, Recorder};
use super::settings::{Output, check_max_steps, validate_start};
use super::solution::{
    Failure, InterpolantKind, POLYNOMIAL_WIDTH, Solution, Stats, Status, StepInterpolant,
};
use super::{Integrator, OdeSystem};
use crate::error::{Error, Result};

/// The highest order offered. Higher orders need more start steps, have larger coefficients
/// (more rounding) and smaller stability intervals.
pub const MAX_ORDER: usize = 12;

/// Substeps of the DOP853 steps that compute the first `order - 1` steps: their error,
/// `(h w / 4)^9`, stays below the method's own, about `1e-2 (h w)^13`, for `h w` above 0.14,
/// and far below the accuracy asked of it for smaller steps.
const START_SUBSTEPS: usize = 4;

/// The Adams–Bashforth–Moulton method of order `order` with the fixed step `dt`, PECE.
///
/// Each step predicts with the Adams–Bashforth formula on the last `order - 1` derivatives,
/// evaluates the system there, corrects with the Adams–Moulton formula of order `order`
/// (the predicted derivative and the same `order - 1` ones), and evaluates the system at the
/// corrected state for the next step: two evaluations per step, the local error of the
/// Adams–Moulton formula, `C (h w)^(order + 1)` with `C` about 0.01 at order 12. The first
/// `order - 1` steps come from DOP853's eighth-order formula with four substeps each.
///
/// The grid is uniform: the span is divided into `n = ceil(span / dt)` equal steps of at
/// most `dt`, step `i` ending at `t0 + i (t_end - t0) / n` and the last exactly at the end.
/// Between grid points (output times, events, the dense solution) the state is the
/// corrector's interpolation polynomial integrated over the step, of the method's order.
///
/// For smooth motions where the right-hand side is cheap (such as the satellite's) it does
/// the least arithmetic per unit of accuracy of the methods here. It has no error control,
/// and its interval of stability on the imaginary axis shrinks with the order: measured on
/// `x'' = -x` over 200 rad, an oscillation of rate `w` needs `h w` below about 0.3 at order
/// 8, 0.15 at order 10, 0.1 at order 11 and 0.05 at order 12 (beyond, the error grows
/// without bound), so orders 8 to 10 are the ones for oscillations (relative error per
/// period at `h w = 0.15`: 1.3e-7 at order 8, 2.7e-9 at order 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adams {
    /// The longest step (time units, positive; the sign follows the span).
    pub dt: f64,
    /// The order, 2 to [`MAX_ORDER`].
    pub order: usize,
    /// The most steps before the integration stops with a failure.
    pub max_steps: usize,
    /// Whether the solution carries a [`super::DenseSolution`].
    pub dense: bool,
}

impl Adams {
    /// The method of order `order` with step `dt`, at most ten million steps, no dense
    /// solution.
    pub fn new(dt: f64, order: usize) -> Self {
        Self {
            dt,
            order,
            max_steps: 10_000_000,
            dense: false,
        }
    }

    fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::InvalidSetting {
                name: "dt",
                rule: format!("must be positive and finite; got {:e}", self.dt),
            });
        }
        if !(2..=MAX_ORDER).contains(&self.order) {
            return Err(Error::InvalidSetting {
                name: "order",
                rule: format!(
                    "the Adams method's order must be 2 to {MAX_ORDER}; got {}",
                    self.order
                ),
            });
        }
        check_max_steps(self.max_steps)
    }
}

/// An exact fraction, for the methods' coefficients: computed in floating point they would
/// lose digits to the cancellation in their sums, and `sum(beta) = 1` would hold only to
/// about 1e-13, a systematic error of that much of every step's increment.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fraction {
    numerator: i128,
    denominator: i128,
}

impl Fraction {
    const ZERO: Fraction = Fraction {
        numerator: 0,
        denominator: 1,
    };

    fn new(numerator: i128, denominator: i128) -> Self {
        let divisor = gcd(numerator, denominator);
        let sign = if denominator < 0 { -1 } else { 1 };
        Self {
            numerator: sign * numerator / divisor,
            denominator: sign * denominator / divisor,
        }
    }

    fn add(self, other: Fraction) -> Fraction {
        Fraction::new(
            self.numerator * other.denominator + other.numerator * self.denominator,
            self.denominator * other.denominator,
        )
    }

    fn mul(self, other: Fraction) -> Fraction {
        Fraction::new(
            self.numerator * other.numerator,
            self.denominator * other.denominator,
        )
    }

    fn to_f64(self) -> f64 {
        // Both parts are below 2^53 for every order offered (tested), so each converts
        // exactly and the quotient is correctly rounded.
        self.numerator as f64 / self.denominator as f64
    }
}

fn gcd(a: i128, b: i128) -> i128 {
    let (mut a, mut b) = (a.abs(), b.abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a.max(1)
}

/// For interpolation nodes `nodes` (in steps, relative to the step's start) the monomial
/// coefficients of `integral_0^theta L_j(s) ds` for each node's Lagrange basis polynomial
/// `L_j`: row `j`, entry `m` multiplies `theta^m` (entry 0 is zero).
fn integrated_basis(nodes: &[i128]) -> [[Fraction; POLYNOMIAL_WIDTH]; MAX_ORDER] {
    let mut rows = [[Fraction::ZERO; POLYNOMIAL_WIDTH]; MAX_ORDER];
    for (j, row) in rows.iter_mut().enumerate().take(nodes.len()) {
        // prod_{m != j} (s - s_m) / (s_j - s_m), expanded in powers of s.
        let mut poly = [0i128; POLYNOMIAL_WIDTH];
        poly[0] = 1;
        let mut degree = 0;
        let mut denominator: i128 = 1;
        for (m, &node) in nodes.iter().enumerate() {
            if m == j {
                continue;
            }
            for power in (0..=degree).rev() {
                poly[power + 1] += poly[power];
                poly[power] *= -node;
            }
            degree += 1;
            denominator *= nodes[j] - node;
        }
        for power in 0..=degree {
            row[power + 1] = Fraction::new(poly[power], denominator * (power as i128 + 1));
        }
    }
    rows
}

/// `sum_m row[m]` (the integral over a whole step, theta = 1).
fn whole_step(row: &[Fraction; POLYNOMIAL_WIDTH]) -> Fraction {
    row.iter().fold(Fraction::ZERO, |sum, &term| sum.add(term))
}

/// The method's coefficients for one order.
struct Coefficients {
    /// Adams–Bashforth weights of `f_n, f_{n-1}, ...` (`order - 1` of them).
    predictor: [f64; MAX_ORDER],
    /// Adams–Moulton weights of `f_{n+1}, f_n, f_{n-1}, ...` (`order` of them).
    corrector: [f64; MAX_ORDER],
    /// The corrector's integrated basis: row `j` (node `1 - j`), power `m` of theta.
    interpolant: [[f64; POLYNOMIAL_WIDTH]; MAX_ORDER],
}

impl Coefficients {
    fn new(order: usize) -> Self {
        let history = order - 1;
        let nodes: [i128; MAX_ORDER] = std::array::from_fn(|j| 1 - j as i128);
        // The predictor's nodes 0, -1, ..., the corrector's 1, 0, -1, ...
        let predictor_basis = integrated_basis(&nodes[1..order]);
        let corrector_basis = integrated_basis(&nodes[..order]);
        let mut c = Self {
            predictor: [0.0; MAX_ORDER],
            corrector: [0.0; MAX_ORDER],
            interpolant: [[0.0; POLYNOMIAL_WIDTH]; MAX_ORDER],
        };
        for j in 0..history {
            c.predictor[j] = whole_step(&predictor_basis[j]).to_f64();
        }
        for j in 0..order {
            c.corrector[j] = whole_step(&corrector_basis[j]).to_f64();
            for m in 0..POLYNOMIAL_WIDTH {
                c.interpolant[j][m] = corrector_basis[j][m].to_f64();
            }
        }
        c
    }
}

/// The last derivatives, newest first, in a ring.
struct History<const N: usize> {
    slots: [[f64; N]; MAX_ORDER],
    newest: usize,
}

impl<const N: usize> History<N> {
    /// The derivative `age` steps before the newest.
    #[inline(always)]
    fn get(&self, age: usize) -> &[f64; N] {
        &self.slots[(self.newest + MAX_ORDER - age) % MAX_ORDER]
    }

    #[inline(always)]
    fn push(&mut self, f: [f64; N]) {
        self.newest = (self.newest + 1) % MAX_ORDER;
        self.slots[self.newest] = f;
    }
}

/// The interpolant of a step of length `h` from `y`: `y + h sum_j f_j B_j(theta)`, where
/// `B_j` are integrated basis polynomials (rows of `basis`) and `f_j` the derivatives at their
/// nodes.
fn polynomial_step<const N: usize>(
    t: f64,
    h: f64,
    y: &[f64; N],
    basis: &[[f64; POLYNOMIAL_WIDTH]],
    derivatives: &[&[f64; N]],
) -> StepInterpolant<N, POLYNOMIAL_WIDTH> {
    let mut c = [[0.0; N]; POLYNOMIAL_WIDTH];
    c[0] = *y;
    for (row, f) in basis.iter().zip(derivatives) {
        for (m, &b) in row.iter().enumerate().skip(1) {
            let weight = h * b;
            for i in 0..N {
                c[m][i] += weight * f[i];
            }
        }
    }
    StepInterpolant {
        kind: InterpolantKind::Polynomial,
        t,
        h,
        coefficients: c,
    }
}

impl<const N: usize> Integrator<N> for Adams {
    fn solve_with_interrupt<S: OdeSystem<N> + ?Sized>(
        &self,
        system: &S,
        t_span: (f64, f64),
        y0: [f64; N],
        output: &Output,
        events: &[Event<N>],
        interrupt: &mut dyn FnMut() -> bool,
    ) -> Result<Solution<N>> {
        validate_start(system, t_span, &y0, output)?;
        self.validate()?;
        let (t0, t_end) = t_span;
        let span = t_end - t0;
        let whole = (span.abs() / self.dt * (1.0 - 4.0 * f64::EPSILON)).ceil();
        let steps = if whole >= 1.0 { whole } else { 1.0 };
        let grid = |i: usize| {
            if i as f64 >= steps {
                t_end
            } else {
                t0 + span * (i as f64 / steps)
            }
        };
        let order = self.order;
        let history_length = order - 1;
        let coefficients = Coefficients::new(order);

        let mut recorder = Recorder::new(
            output,
            events,
            t_span,
            &y0,
            self.dense.then_some(InterpolantKind::Polynomial),
        );
        let mut stats = Stats::default();
        let mut f0 = [0.0; N];
        system.rhs(t0, &y0, &mut f0);
        stats.rhs_evaluations += 1;

        // The start: the first `order - 1` steps by DOP853, kept whole so that their
        // interpolants can use `order` derivatives, as the method's own steps do.
        let start_steps = history_length.min(steps as usize);
        let mut start_y = [[0.0; N]; MAX_ORDER];
        let mut start_f = [[0.0; N]; MAX_ORDER];
        let mut start_t = [0.0; MAX_ORDER];
        start_y[0] = y0;
        start_f[0] = f0;
        start_t[0] = t0;
        let mut carry = [0.0; N];
        let mut failure: Option<Status> = None;
        let mut computed = 0;
        'start: for i in 0..start_steps {
            let t_new = grid(i + 1);
            let (mut t, mut y, mut f) = (start_t[i], start_y[i], start_f[i]);
            let y_before = y;
            for sub in 0..START_SUBSTEPS {
                let t_sub = if sub + 1 == START_SUBSTEPS {
                    t_new
                } else {
                    start_t[i] + (t_new - start_t[i]) * ((sub + 1) as f64 / START_SUBSTEPS as f64)
                };
                let (y_next, carry_next, f_next) =
                    eighth_order_step(system, t, &y, &f, t_sub - t, &carry);
                stats.rhs_evaluations += 12;
                if y_next.iter().chain(&f_next).any(|v| !v.is_finite()) {
                    failure = Some(Status::Failed(Failure::NonFinite { t }));
                    break 'start;
                }
                (t, y, f, carry) = (t_sub, y_next, f_next, carry_next);
            }
            if let Err(reason) = system.check_step(start_t[i], &y_before, t_new, &y) {
                failure = Some(Status::Failed(Failure::InvalidState {
                    t: start_t[i],
                    reason,
                }));
                break;
            }
            start_t[i + 1] = t_new;
            start_y[i + 1] = y;
            start_f[i + 1] = f;
            computed = i + 1;
        }
        // Record the start steps, each interpolated through all the start's derivatives.
        let start_nodes = computed + 1;
        for i in 0..computed {
            if i >= self.max_steps {
                return Ok(recorder.finish(
                    Status::Failed(Failure::MaxSteps {
                        t: start_t[i],
                        steps: i,
                    }),
                    stats,
                ));
            }
            stats.accepted_steps += 1;
            let (t, t_new) = (start_t[i], start_t[i + 1]);
            if recorder.needs_interpolant_for(t_new, &start_y[i + 1]) {
                let nodes: [i128; MAX_ORDER] = std::array::from_fn(|j| j as i128 - i as i128);
                let fractions = integrated_basis(&nodes[..start_nodes]);
                let mut basis = [[0.0; POLYNOMIAL_WIDTH]; MAX_ORDER];
                for (row, exact) in basis.iter_mut().zip(&fractions) {
                    for (b, x) in row.iter_mut().zip(exact) {
                        *b = x.to_f64();
                    }
                }
                let derivatives: [&[f64; N]; MAX_ORDER] = std::array::from_fn(|j| &start_f[j]);
                let step = polynomial_step(
                    t,
                    t_new - t,
                    &start_y[i],
                    &basis[..start_nodes],
                    &derivatives[..start_nodes],
                );
                if let Some((index, t_event)) = recorder.step(&step, t_new, &start_y[i + 1]) {
                    return Ok(recorder.finish(Status::Event { index, t: t_event }, stats));
                }
            } else {
                recorder.push_step(t_new, &start_y[i + 1]);
            }
        }
        if let Some(status) = failure {
            return Ok(recorder.finish(status, stats));
        }

        let mut history = History {
            slots: [[0.0; N]; MAX_ORDER],
            newest: MAX_ORDER - 1,
        };
        for f in &start_f[..start_nodes] {
            history.push(*f);
        }
        let mut step_index = computed;
        let mut t = start_t[computed];
        let mut y = start_y[computed];
        let (mut predicted, mut f_predicted) = ([0.0; N], [0.0; N]);
        let (mut y_new, mut carry_new, mut f_new) = ([0.0; N], [0.0; N], [0.0; N]);
        let status = loop {
            if step_index as f64 >= steps {
                break Status::Finished;
            }
            if step_index.is_multiple_of(INTERRUPT_INTERVAL) && interrupt() {
                break Status::Failed(Failure::Interrupted { t });
            }
            if step_index >= self.max_steps {
                break Status::Failed(Failure::MaxSteps {
                    t,
                    steps: step_index,
                });
            }
            let t_new = grid(step_index + 1);
            let h = t_new - t;
            // Predict.
            let mut sum = [0.0; N];
            for age in 0..history_length {
                let weight = coefficients.predictor[age];
                let f = history.get(age);
                for i in 0..N {
                    sum[i] += weight * f[i];
                }
            }
            for i in 0..N {
                predicted[i] = y[i] + h * sum[i];
            }
            system.rhs(t_new, &predicted, &mut f_predicted);
            // Correct.
            let mut sum = [0.0; N];
            for i in 0..N {
                sum[i] = coefficients.corrector[0] * f_predicted[i];
            }
            for age in 0..history_length {
                let weight = coefficients.corrector[age + 1];
                let f = history.get(age);
                for i in 0..N {
                    sum[i] += weight * f[i];
                }
            }
            for i in 0..N {
                (y_new[i], carry_new[i]) = compensated_sum(y[i], h * sum[i], carry[i]);
            }
            system.rhs(t_new, &y_new, &mut f_new);
            stats.rhs_evaluations += 2;
            if y_new.iter().chain(&f_new).any(|v| !v.is_finite()) {
                break Status::Failed(Failure::NonFinite { t });
            }
            if let Err(reason) = system.check_step(t, &y, t_new, &y_new) {
                break Status::Failed(Failure::InvalidState { t, reason });
            }
            step_index += 1;
            stats.accepted_steps += 1;
            if recorder.needs_interpolant_for(t_new, &y_new) {
                let mut derivatives: [&[f64; N]; MAX_ORDER] = [&f_predicted; MAX_ORDER];
                for (age, slot) in derivatives[1..order].iter_mut().enumerate() {
                    *slot = history.get(age);
                }
                let step = polynomial_step(
                    t,
                    h,
                    &y,
                    &coefficients.interpolant[..order],
                    &derivatives[..order],
                );
                if let Some((index, t_event)) = recorder.step(&step, t_new, &y_new) {
                    break Status::Event { index, t: t_event };
                }
            } else {
                recorder.push_step(t_new, &y_new);
            }
            history.push(f_new);
            t = t_new;
            y = y_new;
            carry = carry_new;
        };
        Ok(recorder.finish(status, stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coefficients_are_the_published_ones() {
        // Adams–Bashforth of order 4 (three derivatives here: order - 1 = 3 is AB3):
        // 23/12, -16/12, 5/12; Adams–Moulton of order 4: 9/24, 19/24, -5/24, 1/24.
        let c = Coefficients::new(4);
        let ab3 = [23.0 / 12.0, -16.0 / 12.0, 5.0 / 12.0];
        let am4 = [9.0 / 24.0, 19.0 / 24.0, -5.0 / 24.0, 1.0 / 24.0];
        for (a, b) in c.predictor.iter().zip(ab3) {
            assert!((a - b).abs() <= f64::EPSILON, "{a} vs {b}");
        }
        for (a, b) in c.corrector.iter().zip(am4) {
            assert!((a - b).abs() <= f64::EPSILON, "{a} vs {b}");
        }
        // Order 2: AB1 (Euler) and the trapezoidal rule.
        let c = Coefficients::new(2);
        assert_eq!(c.predictor[0], 1.0);
        assert_eq!(&c.corrector[..2], &[0.5, 0.5]);
    }

    #[test]
    fn every_order_is_consistent_and_exact_for_polynomials() {
        // sum(beta) = 1 to rounding, and the weights integrate s^m exactly for m below
        // their number of nodes: the order conditions, checked in exact arithmetic.
        for order in 2..=MAX_ORDER {
            let history = order - 1;
            for (nodes, count) in [
                (
                    (0..history as i128).map(|j| -j).collect::<Vec<_>>(),
                    history,
                ),
                ((0..order as i128).map(|j| 1 - j).collect::<Vec<_>>(), order),
            ] {
                let basis = integrated_basis(&nodes);
                for m in 0..count {
                    // sum_j w_j s_j^m = integral_0^1 s^m ds = 1/(m+1)
                    let mut sum = Fraction::ZERO;
                    for (j, &node) in nodes.iter().enumerate() {
                        let power = Fraction::new(node.pow(m as u32), 1);
                        sum = sum.add(whole_step(&basis[j]).mul(power));
                    }
                    assert_eq!(sum, Fraction::new(1, m as i128 + 1), "order {order}, m {m}");
                }
                for row in basis.iter().take(count) {
                    for x in row {
                        assert!(x.numerator.abs() < 1 << 53 && x.denominator < 1 << 53);
                    }
                }
            }
            let c = Coefficients::new(order);
            let sum: f64 = c.corrector[..order].iter().sum();
            assert!(
                (sum - 1.0).abs() <= 4.0 * f64::EPSILON,
                "order {order}: {sum}"
            );
        }
    }
}
