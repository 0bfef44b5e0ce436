//! Störmer's multistep method for second-order systems `q'' = a(t, q)`, fixed step, in summed
//! form: one evaluation of the system per step at any order.

use std::sync::OnceLock;

use super::adams::{
    Fraction, Grid, History, MAX_ORDER, Start, basis_polynomials, second_order_step,
    twice_integrated_basis, validate_multistep,
};
use super::adaptive::{all_finite, compensated_sum};
use super::events::{Event, NoObserver, Recorder, StepObserver};
use super::settings::{Output, validate_start};
use super::solution::{Failure, InterpolantKind, POLYNOMIAL_WIDTH, Solution, Stats, Status};
use super::{Integrator, OdeSystem};
use crate::error::{Error, Result};

/// Störmer's explicit method of order `order` with the fixed step `dt`, for systems whose
/// state is `[q, v]` (positions, then velocities, `N/2` each) with `q' = v` and `v' = a(t, q)`
/// independent of `v`: no friction, no Coriolis force.
///
/// Each step is `q_{n+1} - 2 q_n + q_{n-1} = h^2 sum_j b_j a_{n-j}` over the last `order`
/// accelerations, written in summed form (`s_n = (q_{n+1} - q_n)/h` is accumulated with
/// compensation, as is `q`) so that rounding does not grow as it does in the second
/// difference; the velocity at each grid point follows from the positions and accelerations
/// by a formula of the same order, `v_{n+1} = s_n + h sum_j c_j a_{n+1-j}`. One evaluation of
/// the system per step, whatever the order. The first `order - 1` steps come from DOP853's
/// eighth-order formula with four substeps each. The integrator checks at the start that the
/// system has this form (positions' derivatives are the velocities; accelerations unchanged
/// when the velocities change) and refuses it otherwise.
///
/// The grid is uniform, as for [`super::Adams`]. Between grid points the state is the
/// double integral of the interpolation polynomial of the accelerations, of the method's
/// order.
///
/// Like every explicit multistep method it is stable only for small enough steps, and the
/// more so the higher the order: measured on `x'' = -x` over 200 rad, an oscillation of rate
/// `w` needs `h w` below about 0.4 at order 8, 0.2 at order 10, 0.15 at order 11 and 0.1 at
/// order 12 (relative error per period at `h w = 0.15`: 5e-8 at order 8, 1e-9 at order 10).
/// Per evaluation it is then the most accurate method here for undamped oscillations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stormer {
    /// The longest step (time units, positive; the sign follows the span).
    pub dt: f64,
    /// The order, 2 to [`MAX_ORDER`].
    pub order: usize,
    /// The most steps before the integration stops with a failure.
    pub max_steps: usize,
    /// Whether the solution carries a [`super::DenseSolution`].
    pub dense: bool,
}

impl Stormer {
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

    fn validate<const N: usize>(&self) -> Result<()> {
        validate_multistep("Störmer's method", self.dt, self.order, self.max_steps)?;
        if !N.is_multiple_of(2) {
            return Err(Error::InvalidSetting {
                name: "method",
                rule: format!(
                    "Störmer's method needs a state [q, v] of positions and velocities; \
                     got an odd dimension {N}"
                ),
            });
        }
        Ok(())
    }
}

/// The method's coefficients for one order.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    /// `b_j`, the weights of `a_{n-j}` in the second difference (`order` of them).
    step: [f64; MAX_ORDER],
    /// `c_j`, the weights of `a_{n+1-j}` in the velocity at `t_{n+1}` (`order` of them).
    velocity: [f64; MAX_ORDER],
    /// Over a step from `t_n` (nodes `1, 0, -1, ...`): row `j`, power `m` of theta, of
    /// `integral_0^theta L_j` (for the velocities) ...
    single: [[f64; POLYNOMIAL_WIDTH]; MAX_ORDER],
    /// ... and of `integral_0^theta (theta - s) L_j(s) ds` (for the positions).
    double: [[f64; POLYNOMIAL_WIDTH]; MAX_ORDER],
}

impl Coefficients {
    /// The coefficients of `order`, computed once per process (exact fractions cost some
    /// 80 us, more than a whole short integration).
    fn of(order: usize) -> &'static Coefficients {
        static TABLE: OnceLock<[Coefficients; MAX_ORDER + 1]> = OnceLock::new();
        &TABLE.get_or_init(|| std::array::from_fn(|order| Coefficients::new(order.max(2))))[order]
    }

    fn new(order: usize) -> Self {
        let backward: [i128; MAX_ORDER] = std::array::from_fn(|j| -(j as i128));
        let over_step: [i128; MAX_ORDER] = std::array::from_fn(|j| 1 - j as i128);
        let backward_basis = basis_polynomials(&backward[..order]);
        let (single, double) = twice_integrated_basis(&over_step[..order]);
        let mut c = Self {
            step: [0.0; MAX_ORDER],
            velocity: [0.0; MAX_ORDER],
            single,
            double,
        };
        for ((step_weight, velocity_weight), row) in c
            .step
            .iter_mut()
            .zip(c.velocity.iter_mut())
            .zip(&backward_basis)
            .take(order)
        {
            // y(t+h) - 2y(t) + y(t-h) = h^2 integral_0^1 (1-s) (a(t+sh) + a(t-sh)) ds, and
            // y(t-h) = y(t) - h y'(t) + h^2 integral_0^1 (1-s) a(t-sh) ds, with a(t + u h)
            // = sum_j L_j(u) a_j over nodes 0, -1, ...: integral_0^1 (1-s) s^m ds =
            // 1/((m+1)(m+2)).
            let (mut step, mut velocity) = (Fraction::ZERO, Fraction::ZERO);
            for (m, &a) in row.iter().enumerate() {
                let m = m as i128;
                let moment = Fraction::new(1, (m + 1) * (m + 2));
                let sign = if m % 2 == 0 { 1 } else { -1 };
                step = step.add(a.mul(moment).mul(Fraction::new(1 + sign, 1)));
                velocity = velocity.add(a.mul(moment).mul(Fraction::new(sign, 1)));
            }
            *step_weight = step.to_f64();
            *velocity_weight = velocity.to_f64();
        }
        c
    }
}

impl Stormer {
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
        self.validate::<N>()?;
        let half = N / 2;
        let t0 = t_span.0;
        let mut stats = Stats::default();
        let mut f0 = [0.0; N];
        system.rhs(t0, &y0, &mut f0);
        check_second_order(system, t0, &y0, &f0)?;
        stats.rhs_evaluations += 3;

        let grid = Grid::new(t_span, self.dt);
        let order = self.order;
        let coefficients = Coefficients::of(order);
        let mut recorder = Recorder::new(
            output,
            events,
            t_span,
            &y0,
            self.dense.then_some(InterpolantKind::Polynomial),
            observer,
        );
        let start = Start::compute(system, &grid, order - 1, &y0, &f0, &mut stats);
        if let Some(status) = start.record(&mut recorder, self.max_steps, &mut stats, true) {
            return Ok(recorder.finish(status, stats));
        }
        let computed = start.computed;
        let mut history = History::of(&start.f[..=computed]);
        let mut t = start.t[computed];
        let mut y = start.y[computed];
        // Positions and their carries; the summed first difference s and its carry.
        let mut carry = start.carry;
        let (mut s, mut s_carry) = ([0.0; N], [0.0; N]);
        if computed >= 1 {
            let h = t - start.t[computed - 1];
            let previous = &start.y[computed - 1];
            let previous_carry = &start.carries[computed - 1];
            for i in 0..half {
                // The difference of the compensated positions, their carries included: the
                // rounding of q alone (an ulp of the orbit) over one step would be a velocity
                // error that the summed form keeps for the whole integration.
                s[i] = ((y[i] - previous[i]) + (carry[i] - previous_carry[i])) / h;
            }
        }
        let mut step_index = computed;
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
            // Oldest first: only the newest term waits for the last evaluation, so the rest
            // of the sum overlaps it (the step's latency is the method's cost here).
            let mut sum = [0.0; N];
            for (&weight, a) in coefficients.step[..order]
                .iter()
                .zip(history.latest(order))
                .rev()
            {
                for i in half..N {
                    sum[i] += weight * a[i];
                }
            }
            for i in 0..half {
                (s[i], s_carry[i]) = compensated_sum(s[i], h * sum[half + i], s_carry[i]);
                (y_new[i], carry_new[i]) = compensated_sum(y[i], h * s[i], carry[i]);
            }
            // The velocities the system is evaluated with do not matter (checked at the start);
            // these are the previous ones, replaced below.
            y_new[half..].copy_from_slice(&y[half..]);
            system.rhs(t_new, &y_new, &mut f_new);
            stats.rhs_evaluations += 1;
            let mut velocity = [0.0; N];
            velocity[half..].copy_from_slice(&s[..half]);
            for (&weight, a) in coefficients.velocity[1..order]
                .iter()
                .zip(history.latest(order - 1))
                .rev()
            {
                for i in half..N {
                    velocity[i] += h * weight * a[i];
                }
            }
            let weight = h * coefficients.velocity[0];
            for i in half..N {
                velocity[i] += weight * f_new[i];
            }
            y_new[half..].copy_from_slice(&velocity[half..]);
            f_new[..half].copy_from_slice(&velocity[half..]);
            // The new velocities include the new accelerations: a NaN or an infinity in
            // either shows in y_new.
            if !all_finite(&y_new) {
                break Status::Failed(Failure::NonFinite { t });
            }
            if let Err(reason) = system.check_step(t, &y, t_new, &y_new) {
                break Status::Failed(Failure::InvalidState { t, reason });
            }
            step_index += 1;
            stats.accepted_steps += 1;
            if recorder.needs_interpolant_for(t_new, &y_new) {
                // Nodes 1, 0, -1, ...: the new acceleration, then the history.
                let derivatives: [&[f64; N]; MAX_ORDER] =
                    std::array::from_fn(|j| if j == 0 { &f_new } else { history.get(j - 1) });
                let step = second_order_step(
                    t,
                    h,
                    &y,
                    &coefficients.single[..order],
                    &coefficients.double[..order],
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

impl<const N: usize> Integrator<N> for Stormer {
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

/// Refuses a system that is not `[q, v]' = [v, a(t, q)]`: the positions' derivatives must be
/// the velocities, and the accelerations must not change when the velocities do.
fn check_second_order<const N: usize, S: OdeSystem<N> + ?Sized>(
    system: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
) -> Result<()> {
    let half = N / 2;
    if f[..half] != y[half..] {
        return Err(Error::InvalidSetting {
            name: "method",
            rule: "Störmer's method needs a state [q, v] whose positions' derivatives are the \
                   velocities"
                .into(),
        });
    }
    // Two changes of the velocities in different directions (one alone can be orthogonal
    // to what the force depends on, such as friction along a separation that is not
    // stretching): the accelerations must not move under either.
    let depends_on_velocity = [(2.0, [1.0, 2.0, 3.0]), (-3.0, [-2.0, 1.0, 0.5])]
        .iter()
        .any(|&(scale, shift)| {
            let mut moved = *y;
            for (i, v) in moved[half..].iter_mut().enumerate() {
                *v = scale * *v + shift[i % 3] * (1.0 + i as f64);
            }
            let mut f_moved = [0.0; N];
            system.rhs(t, &moved, &mut f_moved);
            f_moved[half..] != f[half..]
        });
    if depends_on_velocity {
        return Err(Error::InvalidSetting {
            name: "method",
            rule: "Störmer's method needs accelerations that do not depend on the velocities \
                   (no friction, no Coriolis force); use an adaptive method or Adams"
                .into(),
        });
    }
    Ok(())
}
