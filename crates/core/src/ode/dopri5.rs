//! Dormand–Prince 5(4): the explicit Runge–Kutta pair of Dormand and Prince (1980), seven
//! stages with the last reused as the next step's first (FSAL), local extrapolation (the
//! fifth-order solution is propagated), and its fourth-order continuous extension.

use super::OdeSystem;
use super::driver::{ErrorWeights, Step, StepStart, Stepper, compensated_sum, driven_method};
use super::events::StepView;
use super::settings::AdaptiveOptions;
use super::solution::{InterpolantKind, StepInterpolant};
use super::stiffness::{self, Stiffness};
use crate::error::Result;

/// The Butcher tableau of the pair (Dormand and Prince, J. Comp. Appl. Math. 6, 1980).
pub(crate) mod tableau {
    /// Nodes.
    pub const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
    /// Stage coefficients, row `i` for stage `i + 1` (the first stage has none).
    pub const A: [[f64; 6]; 6] = [
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ];
    /// Weights of the fifth-order solution (the last row of `A`: first same as last).
    pub const B: [f64; 7] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
        0.0,
    ];
    /// Fifth- minus fourth-order weights: the error estimate.
    pub const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    /// Weights of the continuous extension's last coefficient (Hairer, Nørsett, Wanner,
    /// Solving ODEs I, II.6, after Shampine).
    pub const D: [f64; 7] = [
        -12715105075.0 / 11282082432.0,
        0.0,
        87487479700.0 / 32700410799.0,
        -10690763975.0 / 1880347072.0,
        701980252875.0 / 199316789632.0,
        -1453857185.0 / 822651844.0,
        69997945.0 / 29380423.0,
    ];
}

use tableau::{A, B, C, D, E};

/// The Dormand–Prince 5(4) integrator: adaptive steps, per-component tolerances, a PI
/// step-size controller, fourth-order dense output, events.
///
/// Costs six evaluations of the right-hand side per step attempt.
///
/// # Examples
/// `y' = -y` from 1 at `t = 0` to 5, against the exact `exp(-5)`, with the dense solution
/// evaluated between steps.
/// ```
/// use springsat::ode::{AdaptiveOptions, Dopri5, Integrator, OdeSystem, Output};
///
/// struct Decay;
/// impl OdeSystem<1> for Decay {
///     fn rhs(&self, _t: f64, y: &[f64; 1], dydt: &mut [f64; 1]) {
///         dydt[0] = -y[0];
///     }
/// }
///
/// let options = AdaptiveOptions::with_tolerances(1e-10, 1e-12).with_dense(true);
/// let solution = Dopri5::new(options).solve(&Decay, (0.0, 5.0), [1.0], &Output::Steps, &[])?;
/// assert!((solution.y_final[0] - (-5.0f64).exp()).abs() < 1e-9);
/// let dense = solution.dense.as_ref().expect("asked for");
/// assert!((dense.evaluate(2.5).expect("in the span")[0] - (-2.5f64).exp()).abs() < 1e-9);
/// # Ok::<(), springsat::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dopri5<const N: usize> {
    /// Tolerances, step limits, dense output.
    pub options: AdaptiveOptions<N>,
}

driven_method!(adaptive Dopri5, Stages);

/// The stages of the step being attempted, and what the method carries between steps.
pub(crate) struct Stages<const N: usize> {
    /// Stages 2 to 7 (the seventh is `f` at the new state).
    k: [[f64; N]; 6],
    /// `f` at the current state (the first stage).
    f: [f64; N],
    carry: [f64; N],
    carry_new: [f64; N],
    weights: ErrorWeights<N>,
    interpolant: StepInterpolant<N, 5>,
    stiffness: Stiffness,
}

impl<const N: usize> Stages<N> {
    fn new() -> Self {
        Self {
            k: [[0.0; N]; 6],
            f: [0.0; N],
            carry: [0.0; N],
            carry_new: [0.0; N],
            weights: ErrorWeights::new([0.0; N], [1.0; N]),
            interpolant: StepInterpolant::zero(InterpolantKind::Dopri5),
            stiffness: Stiffness::new(STIFFNESS_LIMIT),
        }
    }

    /// Hairer's stiffness test's estimate of `|h lambda|` for the step `h` just attempted,
    /// from `y_new - Y6` and `f(y_new) - f(Y6)`, the seventh and sixth stages, both at
    /// `t + h` (`dopri5.f`: `Y1 - YSTI`, `K2 - K6`; [`stiffness::h_lambda`]). `y_new - Y6` is
    /// summed from the stages, `h (sum b_j k_j - sum a_6j k_j)`, rather than subtracted, so
    /// that it keeps its digits beside a large state.
    fn h_lambda<S: OdeSystem<N> + ?Sized>(&self, system: &S, step: &Step, y_new: &[f64; N]) -> f64 {
        let (h, f, k) = (step.h, &self.f, &self.k);
        let (row, b) = (&A[4], &A[5]);
        let dy: [f64; N] = std::array::from_fn(|i| {
            h * ((b[0] - row[0]) * f[i]
                + (b[1] - row[1]) * k[0][i]
                + (b[2] - row[2]) * k[1][i]
                + (b[3] - row[3]) * k[2][i]
                + (b[4] - row[4]) * k[3][i]
                + b[5] * k[4][i])
        });
        let df: [f64; N] = std::array::from_fn(|i| k[5][i] - k[4][i]);
        let scales: [f64; N] = std::array::from_fn(|i| self.weights.scale(i, y_new, y_new));
        stiffness::h_lambda(h, (y_new, &k[5]), (&dy, &df), &scales, |y, dydt| {
            system.rhs(step.t_new, y, dydt);
        })
    }
}

/// Where Dopri5's stability region meets the negative real axis, `|h lambda|` (Hairer's limit is
/// a little inside it).
#[cfg(test)]
pub(crate) const REAL_RADIUS: f64 = 3.30657;
/// Where Dopri5's stability region meets the imaginary axis, `|h lambda|`: beyond it an
/// undamped oscillation grows.
pub(crate) const IMAGINARY_RADIUS: f64 = 0.99719;
/// The stiffness test's limit of `|h lambda|` ([`stiffness::limit`]): Hairer's 3.25
/// (`dopri5.f`) on the real axis, 0.9 of [`IMAGINARY_RADIUS`] on the imaginary one.
const STIFFNESS_LIMIT: f64 = stiffness::limit(3.25, IMAGINARY_RADIUS);

impl<const N: usize> Stepper<N> for Stages<N> {
    const INTERPOLATION: InterpolantKind = InterpolantKind::Dopri5;
    const ERROR_ORDER: u32 = 5;

    fn start<S: OdeSystem<N> + ?Sized>(
        &mut self,
        _system: &S,
        start: StepStart<'_, N>,
    ) -> Result<()> {
        self.f = *start.f0;
        if let Some(weights) = start.weights {
            self.weights = *weights;
        }
        Ok(())
    }

    #[inline(always)]
    fn attempt<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &mut [f64; N],
    ) -> Option<f64> {
        let (t, h, f) = (step.t, step.h, &self.f);
        let mut stage_state = [0.0; N];
        // Stages 2..6 (k[0]..k[4]); stage s uses row s - 1 of A over f and k[0..s-1]. Terms
        // outermost, so that the inner loops run over contiguous components.
        for s in 0..5 {
            let row = &A[s];
            let mut sum = [0.0; N];
            for i in 0..N {
                sum[i] = row[0] * f[i];
            }
            for j in 0..s {
                let (a, stage) = (row[j + 1], &self.k[j]);
                for i in 0..N {
                    sum[i] += a * stage[i];
                }
            }
            for i in 0..N {
                stage_state[i] = y[i] + h * sum[i];
            }
            system.rhs(t + C[s + 1] * h, &stage_state, &mut self.k[s]);
        }
        for i in 0..N {
            let k = &self.k;
            let increment = h
                * (B[0] * f[i] + B[2] * k[1][i] + B[3] * k[2][i] + B[4] * k[3][i] + B[5] * k[4][i]);
            (y_new[i], self.carry_new[i]) = compensated_sum(y[i], increment, self.carry[i]);
        }
        system.rhs(t + h, y_new, &mut self.k[5]);
        let mut error = [0.0; N];
        for i in 0..N {
            let k = &self.k;
            error[i] = h
                * (E[0] * f[i]
                    + E[2] * k[1][i]
                    + E[3] * k[2][i]
                    + E[4] * k[3][i]
                    + E[5] * k[4][i]
                    + E[6] * k[5][i]);
        }
        Some(self.weights.norm(&error, y, y_new))
    }

    fn is_finite(&self, y_new: &[f64; N]) -> bool {
        super::driver::all_finite(y_new) && super::driver::all_finite(&self.k[5])
    }

    fn interpolant<S: OdeSystem<N> + ?Sized>(
        &mut self,
        _system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &[f64; N],
    ) -> StepView<'_, N> {
        let (h, f) = (step.h, &self.f);
        let k = &self.k;
        let c = &mut self.interpolant.coefficients;
        for i in 0..N {
            let difference = y_new[i] - y[i];
            let start_slope = h * f[i] - difference;
            c[0][i] = y[i];
            c[1][i] = difference;
            c[2][i] = start_slope;
            c[3][i] = difference - h * k[5][i] - start_slope;
            c[4][i] = h
                * (D[0] * f[i]
                    + D[2] * k[1][i]
                    + D[3] * k[2][i]
                    + D[4] * k[3][i]
                    + D[5] * k[4][i]
                    + D[6] * k[5][i]);
        }
        self.interpolant.t = step.t;
        self.interpolant.h = h;
        StepView::of(&self.interpolant)
    }

    #[inline(always)]
    fn accept<S: OdeSystem<N> + ?Sized>(&mut self, system: &S, step: Step, y_new: &[f64; N]) {
        if self.stiffness.due(step.index) {
            let h_lambda = self.h_lambda(system, &step, y_new);
            self.stiffness.count(step.t, h_lambda);
        }
        self.f = self.k[5];
        self.carry = self.carry_new;
    }

    fn stiff_at(&self) -> Option<f64> {
        self.stiffness.detected()
    }
}

#[cfg(test)]
mod tests {
    use super::tableau::*;

    /// The weights of the fourth-order solution.
    fn b_hat() -> [f64; 7] {
        std::array::from_fn(|i| B[i] - E[i])
    }

    /// `A` as a full 7x7 lower-triangular matrix.
    fn full_a() -> [[f64; 7]; 7] {
        let mut a = [[0.0; 7]; 7];
        for s in 1..7 {
            a[s][..6].copy_from_slice(&A[s - 1]);
        }
        a
    }

    fn dot(x: &[f64; 7], y: &[f64; 7]) -> f64 {
        x.iter().zip(y).map(|(a, b)| a * b).sum()
    }

    /// The sums of the order conditions up to order 5 (the trees of Butcher's theory), each
    /// with its exact value.
    fn order_conditions(b: &[f64; 7], order: usize) -> Vec<(f64, f64)> {
        let a = full_a();
        let c = C;
        let pow = |k: i32| -> [f64; 7] { std::array::from_fn(|i| c[i].powi(k)) };
        let times =
            |x: &[f64; 7], y: &[f64; 7]| -> [f64; 7] { std::array::from_fn(|i| x[i] * y[i]) };
        let apply = |x: &[f64; 7]| -> [f64; 7] {
            std::array::from_fn(|i| (0..7).map(|j| a[i][j] * x[j]).sum())
        };
        let mut conditions = vec![(b.iter().sum(), 1.0)];
        if order >= 2 {
            conditions.push((dot(b, &c), 0.5));
        }
        if order >= 3 {
            conditions.push((dot(b, &pow(2)), 1.0 / 3.0));
            conditions.push((dot(b, &apply(&c)), 1.0 / 6.0));
        }
        if order >= 4 {
            conditions.push((dot(b, &pow(3)), 0.25));
            conditions.push((dot(b, &times(&c, &apply(&c))), 1.0 / 8.0));
            conditions.push((dot(b, &apply(&pow(2))), 1.0 / 12.0));
            conditions.push((dot(b, &apply(&apply(&c))), 1.0 / 24.0));
        }
        if order >= 5 {
            let ac = apply(&c);
            conditions.push((dot(b, &pow(4)), 0.2));
            conditions.push((dot(b, &times(&pow(2), &ac)), 0.1));
            conditions.push((dot(b, &times(&ac, &ac)), 1.0 / 20.0));
            conditions.push((dot(b, &times(&c, &apply(&pow(2)))), 1.0 / 15.0));
            conditions.push((dot(b, &times(&c, &apply(&ac))), 1.0 / 30.0));
            conditions.push((dot(b, &apply(&pow(3))), 1.0 / 20.0));
            conditions.push((dot(b, &apply(&times(&c, &ac))), 1.0 / 40.0));
            conditions.push((dot(b, &apply(&apply(&pow(2)))), 1.0 / 60.0));
            conditions.push((dot(b, &apply(&apply(&ac))), 1.0 / 120.0));
        }
        conditions
    }

    #[test]
    fn rows_sum_to_the_nodes() {
        for (s, row) in A.iter().enumerate() {
            let sum: f64 = row.iter().sum();
            assert!(
                (sum - C[s + 1]).abs() < 1e-14,
                "row {s}: {sum} vs {}",
                C[s + 1]
            );
        }
    }

    #[test]
    fn fifth_order_weights_meet_all_seventeen_conditions() {
        let conditions = order_conditions(&B, 5);
        assert_eq!(conditions.len(), 17);
        for (i, (value, exact)) in conditions.into_iter().enumerate() {
            assert!(
                (value - exact).abs() < 1e-14,
                "condition {i}: {value} vs {exact}"
            );
        }
    }

    #[test]
    fn embedded_weights_are_fourth_order_and_not_fifth() {
        for (i, (value, exact)) in order_conditions(&b_hat(), 4).into_iter().enumerate() {
            assert!(
                (value - exact).abs() < 1e-14,
                "condition {i}: {value} vs {exact}"
            );
        }
        let misses = order_conditions(&b_hat(), 5)
            .into_iter()
            .filter(|(value, exact)| (value - exact).abs() > 1e-6)
            .count();
        assert!(misses > 0, "the error estimate would vanish");
    }

    #[test]
    fn first_same_as_last() {
        assert_eq!(&B[..6], &A[5][..]);
        assert_eq!(C[6], 1.0);
    }
}
