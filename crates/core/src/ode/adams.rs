//! Adams–Bashforth–Moulton methods with a fixed step, in predict–evaluate–correct–evaluate
//! (PECE) form: two evaluations of the system per step at any order, where a Runge–Kutta
//! method of order 8 takes twelve.

use std::sync::OnceLock;

use super::adaptive::{INTERRUPT_INTERVAL, all_finite, compensated_sum};
use super::dop853::eighth_order_step;
use super::events::{Event, NoObserver, Recorder, StepObserver};
use super::settings::{Output, check_max_steps, validate_start};
use super::solution::{
    Failure, InterpolantKind, POLYNOMIAL_WIDTH, Solution, Stats, Status, StepInterpolant,
};
use super::{Integrator, OdeSystem};
use crate::error::{Error, Result};

/// The highest order offered. Higher orders need more start steps, have larger coefficients
/// (more rounding) and smaller stability intervals.
pub const MAX_ORDER: usize = 12;

/// Substeps of the DOP853 steps that compute the first `order - 1` steps: their error, of
/// order `(h w / 4)^9` (2e-12 at `h w = 0.2`) times DOP853's small error constant, is made
/// once per start step, far below what the method's own steps accumulate at the steps its
/// stability allows (Störmer at order 10 and `h w = 0.2`: 6e-7 of the amplitude over 30
/// periods of `x'' = -x`).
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
}

/// The settings every fixed-step multistep method shares: a positive finite `dt`, an order
/// from 2 to [`MAX_ORDER`], a positive step limit. `method` names the method in messages.
pub(crate) fn validate_multistep(
    method: &str,
    dt: f64,
    order: usize,
    max_steps: usize,
) -> Result<()> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidSetting {
            name: "dt",
            rule: format!("must be positive and finite; got {dt:e}"),
        });
    }
    if !(2..=MAX_ORDER).contains(&order) {
        return Err(Error::InvalidSetting {
            name: "order",
            rule: format!("{method}'s order must be 2 to {MAX_ORDER}; got {order}"),
        });
    }
    check_max_steps(max_steps)
}

/// A uniform grid over a span: `steps = ceil(span / dt)` equal steps of at most `dt`, step
/// `i` ending at `t0 + i (t_end - t0) / steps` (computed from `t0`, so rounding does not
/// accumulate) and the last exactly at `t_end`. A span a hair over a whole number of steps
/// (by rounding) gets no sliver of an extra step.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    t0: f64,
    t_end: f64,
    steps: f64,
}

impl Grid {
    pub(super) fn new((t0, t_end): (f64, f64), dt: f64) -> Self {
        let whole = ((t_end - t0).abs() / dt * (1.0 - 4.0 * f64::EPSILON)).ceil();
        Self {
            t0,
            t_end,
            steps: if whole >= 1.0 { whole } else { 1.0 },
        }
    }

    /// The number of steps.
    pub(super) fn steps(&self) -> usize {
        self.steps as usize
    }

    /// The end of step `i` (`time(0)` is the start).
    pub(super) fn time(&self, i: usize) -> f64 {
        if i as f64 >= self.steps {
            self.t_end
        } else {
            self.t0 + (self.t_end - self.t0) * (i as f64 / self.steps)
        }
    }

    /// Why the integration stops before step `index` (from `t`), if it does: the grid's end,
    /// an interrupt (asked every [`INTERRUPT_INTERVAL`] steps) or the step limit.
    pub(super) fn stop_before(
        &self,
        index: usize,
        t: f64,
        max_steps: usize,
        interrupt: &mut dyn FnMut() -> bool,
    ) -> Option<Status> {
        if index as f64 >= self.steps {
            return Some(Status::Finished);
        }
        if index.is_multiple_of(INTERRUPT_INTERVAL) && interrupt() {
            return Some(Status::Failed(Failure::Interrupted { t }));
        }
        if index >= max_steps {
            return Some(Status::Failed(Failure::MaxSteps { t, steps: index }));
        }
        None
    }
}

/// An exact fraction, for the methods' coefficients: computed in floating point they would
/// lose digits to the cancellation in their sums, and `sum(beta) = 1` would hold only to
/// about 1e-13, a systematic error of that much of every step's increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Fraction {
    numerator: i128,
    denominator: i128,
}

impl Fraction {
    pub(super) const ZERO: Fraction = Fraction {
        numerator: 0,
        denominator: 1,
    };

    pub(super) fn new(numerator: i128, denominator: i128) -> Self {
        let divisor = gcd(numerator, denominator);
        let sign = if denominator < 0 { -1 } else { 1 };
        Self {
            numerator: sign * numerator / divisor,
            denominator: sign * denominator / divisor,
        }
    }

    pub(super) fn add(self, other: Fraction) -> Fraction {
        Fraction::new(
            self.numerator * other.denominator + other.numerator * self.denominator,
            self.denominator * other.denominator,
        )
    }

    pub(super) fn mul(self, other: Fraction) -> Fraction {
        Fraction::new(
            self.numerator * other.numerator,
            self.denominator * other.denominator,
        )
    }

    pub(super) fn to_f64(self) -> f64 {
        // Both parts are below 2^53 for every table of every order offered (checked here in
        // the tests, which build them all), so each converts exactly and the quotient is
        // correctly rounded.
        debug_assert!(self.numerator.abs() < 1 << 53 && self.denominator < 1 << 53);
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
/// coefficients of each node's Lagrange basis polynomial `L_j(s)`: row `j`, entry `m`
/// multiplies `s^m`.
pub(super) fn basis_polynomials(nodes: &[i128]) -> [[Fraction; POLYNOMIAL_WIDTH]; MAX_ORDER] {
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
            row[power] = Fraction::new(poly[power], denominator);
        }
    }
    rows
}

/// For interpolation nodes `nodes` the monomial coefficients of `integral_0^theta L_j(s) ds`:
/// row `j`, entry `m` multiplies `theta^m` (entry 0 is zero).
fn integrated_basis(nodes: &[i128]) -> [[Fraction; POLYNOMIAL_WIDTH]; MAX_ORDER] {
    let mut rows = basis_polynomials(nodes);
    for row in rows.iter_mut().take(nodes.len()) {
        for power in (0..POLYNOMIAL_WIDTH - 1).rev() {
            row[power + 1] = row[power].mul(Fraction::new(1, power as i128 + 1));
        }
        row[0] = Fraction::ZERO;
    }
    rows
}

/// `sum_m row[m]` (the integral over a whole step, theta = 1).
fn whole_step(row: &[Fraction; POLYNOMIAL_WIDTH]) -> Fraction {
    row.iter().fold(Fraction::ZERO, |sum, &term| sum.add(term))
}

/// The method's coefficients for one order.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    /// Adams–Bashforth weights of `f_n, f_{n-1}, ...` (`order - 1` of them).
    predictor: [f64; MAX_ORDER],
    /// Adams–Moulton weights of `f_{n+1}, f_n, f_{n-1}, ...` (`order` of them).
    corrector: [f64; MAX_ORDER],
    /// The corrector's integrated basis: row `j` (node `1 - j`), power `m` of theta.
    interpolant: [[f64; POLYNOMIAL_WIDTH]; MAX_ORDER],
}

impl Coefficients {
    /// The coefficients of `order`, computed once per process (exact fractions cost more
    /// than a short integration).
    fn of(order: usize) -> &'static Coefficients {
        static TABLE: OnceLock<[Coefficients; MAX_ORDER + 1]> = OnceLock::new();
        &TABLE.get_or_init(|| std::array::from_fn(|order| Coefficients::new(order.max(2))))[order]
    }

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
        for (weight, row) in c.predictor.iter_mut().zip(&predictor_basis).take(history) {
            *weight = whole_step(row).to_f64();
        }
        for ((weight, interpolant), row) in c
            .corrector
            .iter_mut()
            .zip(c.interpolant.iter_mut())
            .zip(&corrector_basis)
            .take(order)
        {
            *weight = whole_step(row).to_f64();
            for (value, exact) in interpolant.iter_mut().zip(row) {
                *value = exact.to_f64();
            }
        }
        c
    }
}

/// The last derivatives, newest first, in a ring.
/// The last derivatives, newest first: a ring written twice (at `i` and `i + MAX_ORDER`), so
/// that the newest `MAX_ORDER` are always one contiguous slice and no index wraps.
pub(super) struct History<const N: usize> {
    slots: [[f64; N]; 2 * MAX_ORDER],
    newest: usize,
}

impl<const N: usize> History<N> {
    /// The history of `derivatives`, given oldest first.
    pub(super) fn of(derivatives: &[[f64; N]]) -> Self {
        let mut history = Self {
            slots: [[0.0; N]; 2 * MAX_ORDER],
            newest: 0,
        };
        for f in derivatives {
            history.push(f);
        }
        history
    }

    /// The newest `count` derivatives, newest first.
    #[inline(always)]
    pub(super) fn latest(&self, count: usize) -> &[[f64; N]] {
        &self.slots[self.newest..self.newest + count]
    }

    /// The derivative `age` steps before the newest.
    #[inline(always)]
    pub(super) fn get(&self, age: usize) -> &[f64; N] {
        &self.slots[self.newest + age]
    }

    #[inline(always)]
    pub(super) fn push(&mut self, f: &[f64; N]) {
        self.newest = if self.newest == 0 {
            MAX_ORDER - 1
        } else {
            self.newest - 1
        };
        self.slots[self.newest] = *f;
        self.slots[self.newest + MAX_ORDER] = *f;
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

/// The first steps of a multistep method, by DOP853's eighth-order formula with
/// [`START_SUBSTEPS`] substeps each: grid times, states and derivatives at the grid points.
pub(super) struct Start<const N: usize> {
    pub(super) t: [f64; MAX_ORDER + 1],
    pub(super) y: [[f64; N]; MAX_ORDER + 1],
    pub(super) f: [[f64; N]; MAX_ORDER + 1],
    /// The compensated sum's carry at the last state computed.
    pub(super) carry: [f64; N],
    /// The carry at each state (zero at the first).
    pub(super) carries: [[f64; N]; MAX_ORDER + 1],
    /// Steps computed (all asked for unless a failure stopped them).
    pub(super) computed: usize,
    /// Why the start stopped early.
    pub(super) failure: Option<Status>,
}

impl<const N: usize> Start<N> {
    /// The first `count` steps of `grid` (at most [`MAX_ORDER`] and the grid's steps) from
    /// `y0`, where `f0 = f(grid.time(0), y0)`.
    pub(super) fn compute<S: OdeSystem<N> + ?Sized>(
        system: &S,
        grid: &Grid,
        count: usize,
        y0: &[f64; N],
        f0: &[f64; N],
        stats: &mut Stats,
    ) -> Self {
        let mut start = Self {
            t: [0.0; MAX_ORDER + 1],
            y: [[0.0; N]; MAX_ORDER + 1],
            f: [[0.0; N]; MAX_ORDER + 1],
            carry: [0.0; N],
            carries: [[0.0; N]; MAX_ORDER + 1],
            computed: 0,
            failure: None,
        };
        start.t[0] = grid.time(0);
        start.y[0] = *y0;
        start.f[0] = *f0;
        let mut carry = [0.0; N];
        'steps: for i in 0..count.min(MAX_ORDER).min(grid.steps()) {
            let (t_old, t_new) = (start.t[i], grid.time(i + 1));
            let (mut t, mut y, mut f) = (t_old, start.y[i], start.f[i]);
            for sub in 1..=START_SUBSTEPS {
                let t_sub = if sub == START_SUBSTEPS {
                    t_new
                } else {
                    t_old + (t_new - t_old) * (sub as f64 / START_SUBSTEPS as f64)
                };
                let (y_next, carry_next, f_next) =
                    eighth_order_step(system, t, &y, &f, t_sub - t, &carry);
                stats.rhs_evaluations += 12;
                if !(all_finite(&y_next) && all_finite(&f_next)) {
                    start.failure = Some(Status::Failed(Failure::NonFinite { t: t_old }));
                    break 'steps;
                }
                (t, y, f, carry) = (t_sub, y_next, f_next, carry_next);
            }
            if let Err(reason) = system.check_step(t_old, &start.y[i], t_new, &y) {
                start.failure = Some(Status::Failed(Failure::InvalidState { t: t_old, reason }));
                break;
            }
            start.t[i + 1] = t_new;
            start.y[i + 1] = y;
            start.f[i + 1] = f;
            start.carry = carry;
            start.carries[i + 1] = carry;
            start.computed = i + 1;
        }
        start
    }

    /// Records the start's steps, each interpolated through all the start's derivatives:
    /// integrated once, or (`second_order`, for a state `[q, v]` with `q' = v`) the
    /// accelerations integrated once for `v` and twice for `q`, one order higher in `q`.
    /// Returns the status that ends the integration here (a terminal event, the step limit,
    /// the start's failure), if any.
    pub(super) fn record<O: StepObserver<N> + ?Sized>(
        &self,
        recorder: &mut Recorder<'_, N, O>,
        max_steps: usize,
        stats: &mut Stats,
        second_order: bool,
    ) -> Option<Status> {
        let nodes_used = self.computed + 1;
        for i in 0..self.computed {
            if i >= max_steps {
                return Some(Status::Failed(Failure::MaxSteps {
                    t: self.t[i],
                    steps: i,
                }));
            }
            stats.accepted_steps += 1;
            let (t, t_new) = (self.t[i], self.t[i + 1]);
            if recorder.needs_interpolant_for(t_new, &self.y[i + 1]) {
                let nodes: [i128; MAX_ORDER] = std::array::from_fn(|j| j as i128 - i as i128);
                let used = nodes_used.min(MAX_ORDER);
                let derivatives: [&[f64; N]; MAX_ORDER] = std::array::from_fn(|j| &self.f[j]);
                let step = if second_order {
                    let (single, double) = twice_integrated_basis(&nodes[..used]);
                    second_order_step(
                        t,
                        t_new - t,
                        &self.y[i],
                        &single[..used],
                        &double[..used],
                        &derivatives[..used],
                    )
                } else {
                    let fractions = integrated_basis(&nodes[..used]);
                    let mut basis = [[0.0; POLYNOMIAL_WIDTH]; MAX_ORDER];
                    for (row, exact) in basis.iter_mut().zip(&fractions) {
                        for (b, x) in row.iter_mut().zip(exact) {
                            *b = x.to_f64();
                        }
                    }
                    polynomial_step(
                        t,
                        t_new - t,
                        &self.y[i],
                        &basis[..used],
                        &derivatives[..used],
                    )
                };
                if let Some((index, t_event)) = recorder.step(&step, t_new, &self.y[i + 1]) {
                    return Some(Status::Event { index, t: t_event });
                }
            } else {
                recorder.push_step(t_new, &self.y[i + 1]);
            }
        }
        self.failure.clone()
    }
}

/// Monomial coefficients in theta, one row per interpolation node.
pub(super) type Basis = [[f64; POLYNOMIAL_WIDTH]; MAX_ORDER];

/// For interpolation nodes `nodes`, in floating point, the monomial coefficients in theta of
/// `integral_0^theta L_j` and of `integral_0^theta (theta - s) L_j(s) ds` for each node's
/// Lagrange basis polynomial `L_j`.
pub(super) fn twice_integrated_basis(nodes: &[i128]) -> (Basis, Basis) {
    let raw = basis_polynomials(nodes);
    let mut single = [[0.0; POLYNOMIAL_WIDTH]; MAX_ORDER];
    let mut double = [[0.0; POLYNOMIAL_WIDTH]; MAX_ORDER];
    for j in 0..nodes.len() {
        for (m, &a) in raw[j].iter().enumerate().take(POLYNOMIAL_WIDTH - 2) {
            let k = m as i128;
            single[j][m + 1] = a.mul(Fraction::new(1, k + 1)).to_f64();
            double[j][m + 2] = a.mul(Fraction::new(1, (k + 1) * (k + 2))).to_f64();
        }
    }
    (single, double)
}

/// The step of length `h` from `y = [q, v]` as a polynomial in theta, from the accelerations
/// (second halves of `derivatives`) at the nodes of [`twice_integrated_basis`]:
/// `v + h sum_j a_j single_j(theta)` and `q + theta h v + h^2 sum_j a_j double_j(theta)`.
pub(super) fn second_order_step<const N: usize>(
    t: f64,
    h: f64,
    y: &[f64; N],
    single: &[[f64; POLYNOMIAL_WIDTH]],
    double: &[[f64; POLYNOMIAL_WIDTH]],
    derivatives: &[&[f64; N]],
) -> StepInterpolant<N, POLYNOMIAL_WIDTH> {
    let half = N / 2;
    let mut c = [[0.0; N]; POLYNOMIAL_WIDTH];
    c[0] = *y;
    for i in 0..half {
        c[1][i] = h * y[half + i];
    }
    for ((once, twice), a) in single.iter().zip(double).zip(derivatives) {
        for m in 1..POLYNOMIAL_WIDTH {
            let (once, twice) = (h * once[m], h * h * twice[m]);
            for i in 0..half {
                c[m][half + i] += once * a[half + i];
                c[m][i] += twice * a[half + i];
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

impl Adams {
    /// [`Integrator::solve_with_interrupt`], showing every accepted step to `observer`.
    #[allow(clippy::too_many_arguments)] // the integration's inputs, and its observer
    pub(crate) fn solve_observed<const N: usize, S, O>(
        &self,
        system: &S,
        t_span: (f64, f64),
        y0: [f64; N],
        output: &Output,
        events: &[Event<N>],
        interrupt: &mut dyn FnMut() -> bool,
        observer: &mut O,
    ) -> Result<Solution<N>>
    where
        S: OdeSystem<N> + ?Sized,
        O: StepObserver<N> + ?Sized,
    {
        validate_start(system, t_span, &y0, output)?;
        validate_multistep("the Adams method", self.dt, self.order, self.max_steps)?;
        let t0 = t_span.0;
        let grid = Grid::new(t_span, self.dt);
        let order = self.order;
        let history_length = order - 1;
        let coefficients = Coefficients::of(order);

        let mut recorder = Recorder::new(
            output,
            events,
            t_span,
            &y0,
            self.dense.then_some(InterpolantKind::Polynomial),
            observer,
        );
        let mut stats = Stats::default();
        let mut f0 = [0.0; N];
        system.rhs(t0, &y0, &mut f0);
        stats.rhs_evaluations += 1;

        // The start: the first `order - 1` steps by DOP853, kept whole so that their
        // interpolants can use `order` derivatives, as the method's own steps do.
        let start = Start::compute(system, &grid, history_length, &y0, &f0, &mut stats);
        if let Some(status) = start.record(&mut recorder, self.max_steps, &mut stats, false) {
            return Ok(recorder.finish(status, stats));
        }
        let computed = start.computed;
        let start_nodes = computed + 1;
        let mut carry = start.carry;
        let (start_t, start_y, start_f) = (&start.t, &start.y, &start.f);

        let mut history = History::of(&start_f[..start_nodes]);
        let mut step_index = computed;
        let mut t = start_t[computed];
        let mut y = start_y[computed];
        let (mut predicted, mut f_predicted) = ([0.0; N], [0.0; N]);
        let (mut y_new, mut carry_new, mut f_new) = ([0.0; N], [0.0; N], [0.0; N]);
        let status = loop {
            if let Some(status) = grid.stop_before(step_index, t, self.max_steps, interrupt) {
                break status;
            }
            if let Some(points) = recorder.out_of_memory() {
                break Status::Failed(Failure::OutOfMemory { t, points });
            }
            let t_new = grid.time(step_index + 1);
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
            if !(all_finite(&y_new) && all_finite(&f_new)) {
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
            history.push(&f_new);
            t = t_new;
            y = y_new;
            carry = carry_new;
        };
        Ok(recorder.finish(status, stats))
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
        self.solve_observed(
            system,
            t_span,
            y0,
            output,
            events,
            interrupt,
            &mut NoObserver,
        )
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
