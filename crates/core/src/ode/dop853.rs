//! Dormand–Prince 8(5,3): the explicit Runge–Kutta method of order 8 of Dormand and Prince
//! (1981) in the form of Hairer, Nørsett and Wanner's DOP853 (Solving ODEs I, II.10): twelve
//! stages, an error estimate that blends a fifth- and a third-order one, and a seventh-order
//! continuous extension that costs three more stages per step when it is used.

use super::OdeSystem;
use super::driver::lanes::{LaneStepper, LaneSystem, take_lane_interpolant};
use super::driver::{
    ErrorWeights, Step, StepStart, Stepper, all_finite, compensated_sum, driven_method, weighted,
};
use super::events::StepView;
use super::settings::{AdaptiveOptions, PiController};
use super::solution::{InterpolantKind, StepInterpolant};
use super::stiffness::{self, Stiffness};
use crate::error::Result;
use crate::simd::{Kernel, SimdPath};

/// The published coefficients, as sparse rows: `(j, a)` means `a` times stage `j` (stage 0 is
/// `f(t, y)`, stage 12 is `f(t + h, y_new)`, stages 13 to 15 serve the dense output only).
#[allow(clippy::excessive_precision, clippy::unreadable_literal)]
pub(crate) mod tableau {
    pub const C: [f64; 16] = [
        0.0,
        0.05260015195876773,
        0.0789002279381516,
        0.1183503419072274,
        0.2816496580927726,
        0.3333333333333333,
        0.25,
        0.3076923076923077,
        0.6512820512820513,
        0.6,
        0.8571428571428571,
        1.0,
        1.0,
        0.1,
        0.2,
        0.7777777777777778,
    ];
    // stage 2
    pub const A2: [(usize, f64); 1] = [(0, 0.05260015195876773)];
    // stage 3
    pub const A3: [(usize, f64); 2] = [(0, 0.0197250569845379), (1, 0.0591751709536137)];
    // stage 4
    pub const A4: [(usize, f64); 2] = [(0, 0.02958758547680685), (2, 0.08876275643042054)];
    // stage 5
    pub const A5: [(usize, f64); 3] = [
        (0, 0.2413651341592667),
        (2, -0.8845494793282861),
        (3, 0.924834003261792),
    ];
    // stage 6
    pub const A6: [(usize, f64); 3] = [
        (0, 0.037037037037037035),
        (3, 0.17082860872947386),
        (4, 0.12546768756682242),
    ];
    // stage 7
    pub const A7: [(usize, f64); 4] = [
        (0, 0.037109375),
        (3, 0.17025221101954405),
        (4, 0.06021653898045596),
        (5, -0.017578125),
    ];
    // stage 8
    pub const A8: [(usize, f64); 5] = [
        (0, 0.03709200011850479),
        (3, 0.17038392571223998),
        (4, 0.10726203044637328),
        (5, -0.015319437748624402),
        (6, 0.008273789163814023),
    ];
    // stage 9
    pub const A9: [(usize, f64); 6] = [
        (0, 0.6241109587160757),
        (3, -3.3608926294469414),
        (4, -0.868219346841726),
        (5, 27.59209969944671),
        (6, 20.154067550477894),
        (7, -43.48988418106996),
    ];
    // stage 10
    pub const A10: [(usize, f64); 7] = [
        (0, 0.47766253643826434),
        (3, -2.4881146199716677),
        (4, -0.590290826836843),
        (5, 21.230051448181193),
        (6, 15.279233632882423),
        (7, -33.28821096898486),
        (8, -0.020331201708508627),
    ];
    // stage 11
    pub const A11: [(usize, f64); 8] = [
        (0, -0.9371424300859873),
        (3, 5.186372428844064),
        (4, 1.0914373489967295),
        (5, -8.149787010746927),
        (6, -18.52006565999696),
        (7, 22.739487099350505),
        (8, 2.4936055526796523),
        (9, -3.0467644718982196),
    ];
    // stage 12
    pub const A12: [(usize, f64); 9] = [
        (0, 2.273310147516538),
        (3, -10.53449546673725),
        (4, -2.0008720582248625),
        (5, -17.9589318631188),
        (6, 27.94888452941996),
        (7, -2.8589982771350235),
        (8, -8.87285693353063),
        (9, 12.360567175794303),
        (10, 0.6433927460157636),
    ];
    // stage 14
    pub const A14: [(usize, f64); 8] = [
        (0, 0.056167502283047954),
        (6, 0.25350021021662483),
        (7, -0.2462390374708025),
        (8, -0.12419142326381637),
        (9, 0.15329179827876568),
        (10, 0.00820105229563469),
        (11, 0.007567897660545699),
        (12, -0.008298),
    ];
    // stage 15
    pub const A15: [(usize, f64); 8] = [
        (0, 0.03183464816350214),
        (5, 0.028300909672366776),
        (6, 0.053541988307438566),
        (7, -0.05492374857139099),
        (10, -0.00010834732869724932),
        (11, 0.0003825710908356584),
        (12, -0.00034046500868740456),
        (13, 0.1413124436746325),
    ];
    // stage 16
    pub const A16: [(usize, f64); 8] = [
        (0, -0.42889630158379194),
        (5, -4.697621415361164),
        (6, 7.683421196062599),
        (7, 4.06898981839711),
        (8, 0.3567271874552811),
        (12, -0.0013990241651590145),
        (13, 2.9475147891527724),
        (14, -9.15095847217987),
    ];
    pub const B: [(usize, f64); 8] = [
        (0, 0.054293734116568765),
        (5, 4.450312892752409),
        (6, 1.8915178993145003),
        (7, -5.801203960010585),
        (8, 0.3111643669578199),
        (9, -0.1521609496625161),
        (10, 0.20136540080403034),
        (11, 0.04471061572777259),
    ];
    pub const E5: [(usize, f64); 8] = [
        (0, 0.01312004499419488),
        (5, -1.2251564463762044),
        (6, -0.4957589496572502),
        (7, 1.6643771824549864),
        (8, -0.35032884874997366),
        (9, 0.3341791187130175),
        (10, 0.08192320648511571),
        (11, -0.022355307863886294),
    ];
    pub const BHH: [f64; 3] = [0.2440944881889764, 0.7338466882816118, 0.022058823529411766];
    pub const D4: [(usize, f64); 12] = [
        (0, -8.428938276109013),
        (5, 0.5667149535193777),
        (6, -3.0689499459498917),
        (7, 2.38466765651207),
        (8, 2.117034582445028),
        (9, -0.871391583777973),
        (10, 2.2404374302607883),
        (11, 0.6315787787694688),
        (12, -0.08899033645133331),
        (13, 18.148505520854727),
        (14, -9.194632392478356),
        (15, -4.436036387594894),
    ];
    pub const D5: [(usize, f64); 12] = [
        (0, 10.427508642579134),
        (5, 242.28349177525817),
        (6, 165.20045171727028),
        (7, -374.5467547226902),
        (8, -22.113666853125306),
        (9, 7.733432668472264),
        (10, -30.674084731089398),
        (11, -9.332130526430229),
        (12, 15.697238121770845),
        (13, -31.139403219565178),
        (14, -9.35292435884448),
        (15, 35.81684148639408),
    ];
    pub const D6: [(usize, f64); 12] = [
        (0, 19.985053242002433),
        (5, -387.0373087493518),
        (6, -189.17813819516758),
        (7, 527.8081592054236),
        (8, -11.57390253995963),
        (9, 6.8812326946963),
        (10, -1.0006050966910838),
        (11, 0.7777137798053443),
        (12, -2.778205752353508),
        (13, -60.19669523126412),
        (14, 84.32040550667716),
        (15, 11.99229113618279),
    ];
    pub const D7: [(usize, f64); 12] = [
        (0, -25.69393346270375),
        (5, -154.18974869023643),
        (6, -231.5293791760455),
        (7, 357.6391179106141),
        (8, 93.40532418362432),
        (9, -37.45832313645163),
        (10, 104.0996495089623),
        (11, 29.8402934266605),
        (12, -43.53345659001114),
        (13, 96.32455395918828),
        (14, -39.17726167561544),
        (15, -149.72683625798564),
    ];
}

use tableau::*;

/// `$stage!(index, row)` for stages 1 to 10 with their rows, in order (stage 11, at `t + h`,
/// and stage 12, `f` at the new state, follow apart): the one list of the stages, for one run
/// and for lanes.
macro_rules! each_stage {
    ($stage:ident) => {
        $stage!(1, A2);
        $stage!(2, A3);
        $stage!(3, A4);
        $stage!(4, A5);
        $stage!(5, A6);
        $stage!(6, A7);
        $stage!(7, A8);
        $stage!(8, A9);
        $stage!(9, A10);
        $stage!(10, A11);
    };
}

/// The Dormand–Prince 8(5,3) integrator (DOP853): adaptive steps, per-component tolerances,
/// seventh-order dense output, events. The method of choice for tight tolerances.
///
/// Costs twelve evaluations of the right-hand side per step attempt, and three more per
/// accepted step when an interpolant is needed (events, output times, dense solution).
///
/// # Examples
/// The harmonic oscillator at tight tolerances, recorded at given times from the steps'
/// interpolants (the times do not change the steps), against the exact `cos t`.
/// ```
/// use springsat::ode::{Dop853, Integrator, OdeSystem, Output};
///
/// /// The harmonic oscillator x'' = -x, as y = [x, x'].
/// struct Oscillator;
/// impl OdeSystem<2> for Oscillator {
///     fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
///         *dydt = [y[1], -y[0]];
///     }
/// }
///
/// let times: Vec<f64> = (0..=10).map(|i| f64::from(i)).collect();
/// let solver = Dop853::with_tolerances(1e-12, 1e-14);
/// let output = Output::Times(times.clone());
/// let solution = solver.solve(&Oscillator, (0.0, 10.0), [1.0, 0.0], &output, &[])?;
/// assert_eq!(solution.t, times);
/// for (t, y) in solution.t.iter().zip(&solution.y) {
///     assert!((y[0] - t.cos()).abs() < 1e-10, "t = {t}");
/// }
/// # Ok::<(), springsat::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dop853<const N: usize> {
    /// Tolerances, step limits, dense output.
    pub options: AdaptiveOptions<N>,
}

driven_method!(adaptive Dop853, Stages);

/// The sixteen stages of the step being attempted and, once accepted, interpolated (stage 0
/// is `f` at the current state, stage 12 `f` at the new one), and what the method carries
/// between steps.
pub(crate) struct Stages<const N: usize> {
    k: [[f64; N]; 16],
    carry: [f64; N],
    carry_new: [f64; N],
    weights: ErrorWeights<N>,
    interpolant: StepInterpolant<N, 8>,
    /// Whether the lanes computed the next interpolant's coefficients.
    prepared: bool,
    stiffness: Stiffness,
}

/// Where DOP853's stability region meets the negative real axis, `|h lambda|` (Hairer's limit is
/// a little inside it).
#[cfg(test)]
pub(crate) const REAL_RADIUS: f64 = 6.39365;
/// Where DOP853's stability region meets the imaginary axis, `|h lambda|`: beyond it an
/// undamped oscillation grows.
pub(crate) const IMAGINARY_RADIUS: f64 = 5.96036;
/// The stiffness test's limit of `|h lambda|` ([`stiffness::limit`]): 0.9 of
/// [`IMAGINARY_RADIUS`], below Hairer's 6.1 (`dop853.f`) on the real axis.
const STIFFNESS_LIMIT: f64 = stiffness::limit(6.1, IMAGINARY_RADIUS);

impl<const N: usize> Stages<N> {
    fn new() -> Self {
        Self {
            k: [[0.0; N]; 16],
            carry: [0.0; N],
            carry_new: [0.0; N],
            weights: ErrorWeights::new([0.0; N], [1.0; N]),
            interpolant: StepInterpolant::zero(InterpolantKind::Dop853),
            prepared: false,
            stiffness: Stiffness::new(STIFFNESS_LIMIT),
        }
    }

    /// Hairer's stiffness test's estimate of `|h lambda|` for the step `h` just attempted,
    /// from `y_new - Y12` and `f(y_new) - f(Y12)`, the new state and the twelfth stage, both
    /// at `t + h` (`dop853.f`: `K5 - Y1`, `K4 - K3`; [`stiffness::h_lambda`]). `y_new - Y12`
    /// is summed from the stages, `h (sum b_j k_j - sum a_12j k_j)`, rather than subtracted,
    /// so that it keeps its digits beside a large state.
    fn h_lambda<S: OdeSystem<N> + ?Sized>(&self, system: &S, step: &Step, y_new: &[f64; N]) -> f64 {
        let h = step.h;
        let (high, stage) = (self.weighted(&B), self.weighted(&A12));
        let dy: [f64; N] = std::array::from_fn(|i| h * (high[i] - stage[i]));
        let df: [f64; N] = std::array::from_fn(|i| self.k[12][i] - self.k[11][i]);
        let scales: [f64; N] = std::array::from_fn(|i| self.weights.scale(i, y_new, y_new));
        stiffness::h_lambda(h, (y_new, &self.k[12]), (&dy, &df), &scales, |y, dydt| {
            system.rhs(step.t_new, y, dydt);
        })
    }

    /// `sum(a_j k_j)` over the terms of one row, every component. Terms outermost, so that
    /// the inner loop runs over contiguous components (and vectorises).
    #[inline(always)]
    fn weighted<const T: usize>(&self, row: &[(usize, f64); T]) -> [f64; N] {
        let mut sum = [0.0; N];
        for &(j, a) in row {
            let stage = &self.k[j];
            for i in 0..N {
                sum[i] += a * stage[i];
            }
        }
        sum
    }

    /// `y + h sum(a_j k_j)` over the terms of one row.
    #[inline(always)]
    fn combine<const T: usize>(
        &self,
        y: &[f64; N],
        h: f64,
        row: &[(usize, f64); T],
        out: &mut [f64; N],
    ) {
        let sum = self.weighted(row);
        for i in 0..N {
            out[i] = y[i] + h * sum[i];
        }
    }

    /// The eighth-order step from `(t, y)` (with `f(t, y)` in stage 0) of length `h`: the new
    /// state into `y_new` (summed with compensation), `f` there into stage 12. Returns the
    /// eighth-order increment over `h` (`sum b_j k_j`), which the error estimate uses.
    #[inline(always)]
    fn advance<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        y: &[f64; N],
        y_new: &mut [f64; N],
    ) -> [f64; N] {
        let mut state = [0.0; N];
        macro_rules! stage {
            ($index:expr, $row:expr) => {
                self.combine(y, h, &$row, &mut state);
                system.rhs(t + C[$index] * h, &state, &mut self.k[$index]);
            };
        }
        each_stage!(stage);
        self.combine(y, h, &A12, &mut state);
        system.rhs(t + h, &state, &mut self.k[11]);
        let high = self.weighted(&B);
        for i in 0..N {
            (y_new[i], self.carry_new[i]) = compensated_sum(y[i], h * high[i], self.carry[i]);
        }
        system.rhs(t + h, y_new, &mut self.k[12]);
        high
    }
}

impl<const N: usize> Stepper<N> for Stages<N> {
    const INTERPOLATION: InterpolantKind = InterpolantKind::Dop853;
    const ERROR_ORDER: u32 = 8;

    fn default_controller() -> PiController {
        // Hairer's DOP853 defaults: no integral part, growth by at most 6, shrinking by at
        // most 3 per step.
        PiController {
            alpha: 1.0 / 8.0,
            beta: 0.0,
            safety: 0.9,
            min_factor: 1.0 / 3.0,
            max_factor: 6.0,
        }
    }

    fn start<S: OdeSystem<N> + ?Sized>(
        &mut self,
        _system: &S,
        start: StepStart<'_, N>,
    ) -> Result<()> {
        self.k[0] = *start.f0;
        if let Some(weights) = start.weights {
            self.weights = *weights;
        }
        Ok(())
    }

    #[inline(never)]
    fn attempt<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &mut [f64; N],
    ) -> Option<f64> {
        let h = step.h;
        let high = self.advance(system, step.t, h, y, y_new);
        // Hairer's blend of a fifth-order estimate e5 and a third-order one e3:
        // err = |h| |e5|^2 / sqrt(N (|e5|^2 + 0.01 |e3|^2)), norms weighted by the tolerances.
        let estimate5 = self.weighted(&E5);
        let estimate3 = |i: usize| {
            high[i] - BHH[0] * self.k[0][i] - BHH[1] * self.k[8][i] - BHH[2] * self.k[11][i]
        };
        let (mut fifth, mut third) = (0.0, 0.0);
        for (i, &estimate) in estimate5.iter().enumerate() {
            let scale = self.weights.scale(i, y, y_new);
            let e5 = weighted(estimate, scale);
            let e3 = weighted(estimate3(i), scale);
            fifth += e5 * e5;
            third += e3 * e3;
        }
        let components = blended_error(h, fifth, third, N);
        let differences = &self.weights.differences;
        if differences.is_empty() {
            return Some(components);
        }
        // The same blend over the differences' estimates (the estimates are linear in the
        // stages, so a difference's estimate is the difference of the components').
        let (mut fifth, mut third) = (0.0, 0.0);
        for k in 0..differences.len() {
            let (i, j) = differences.pair(k);
            let scale = differences.scale(k, y, y_new);
            let e5 = weighted(estimate5[i] - estimate5[j], scale);
            let e3 = weighted(estimate3(i) - estimate3(j), scale);
            fifth += e5 * e5;
            third += e3 * e3;
        }
        Some(components.max(blended_error(h, fifth, third, differences.len())))
    }

    fn is_finite(&self, y_new: &[f64; N]) -> bool {
        all_finite(y_new) && all_finite(&self.k[12])
    }

    fn interpolant<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &[f64; N],
    ) -> StepView<'_, N> {
        let (t, h) = (step.t, step.h);
        if self.prepared {
            // Its coefficients were computed by the lanes (`LaneStepper::prepare_interpolants`).
            self.prepared = false;
        } else {
            let mut state = [0.0; N];
            self.combine(y, h, &A14, &mut state);
            system.rhs(t + C[13] * h, &state, &mut self.k[13]);
            self.combine(y, h, &A15, &mut state);
            system.rhs(t + C[14] * h, &state, &mut self.k[14]);
            self.combine(y, h, &A16, &mut state);
            system.rhs(t + C[15] * h, &state, &mut self.k[15]);
            let (d4, d5, d6, d7) = (
                self.weighted(&D4),
                self.weighted(&D5),
                self.weighted(&D6),
                self.weighted(&D7),
            );
            let (f, f_new) = (&self.k[0], &self.k[12]);
            let c = &mut self.interpolant.coefficients;
            for i in 0..N {
                let difference = y_new[i] - y[i];
                let start_slope = h * f[i] - difference;
                c[0][i] = y[i];
                c[1][i] = difference;
                c[2][i] = start_slope;
                c[3][i] = difference - h * f_new[i] - start_slope;
                c[4][i] = h * d4[i];
                c[5][i] = h * d5[i];
                c[6][i] = h * d6[i];
                c[7][i] = h * d7[i];
            }
        }
        self.interpolant.t = t;
        self.interpolant.h = h;
        StepView::of(&self.interpolant)
    }

    #[inline(always)]
    fn accept<S: OdeSystem<N> + ?Sized>(&mut self, system: &S, step: Step, y_new: &[f64; N]) {
        if self.stiffness.due(step.index) {
            let h_lambda = self.h_lambda(system, &step, y_new);
            self.stiffness.count(step.t, h_lambda);
        }
        self.k[0] = self.k[12];
        self.carry = self.carry_new;
    }

    fn stiff_at(&self) -> Option<f64> {
        self.stiffness.detected()
    }
}

/// Hairer's blend of the weighted squared norms `fifth` and `third` of the fifth- and
/// third-order estimates of a step `h`, each summed over `n` terms, into its error (1 is the
/// tolerance).
#[inline(always)]
fn blended_error(h: f64, fifth: f64, third: f64, n: usize) -> f64 {
    if fifth.is_infinite() || third.is_infinite() {
        // A zero tolerance with a nonzero error (or an overflow): reject the step.
        return f64::INFINITY;
    }
    let mut denominator = fifth + 0.01 * third;
    if denominator <= 0.0 {
        denominator = 1.0;
    }
    h.abs() * fifth / (n as f64 * denominator).sqrt()
}

/// The lanes' stages and sums, kept between attempts.
pub(crate) struct LaneScratch<const N: usize, const L: usize> {
    /// Stage `s`'s derivative, component `i` of lane `l` at `[s][i][l]`.
    k: [[[f64; L]; N]; 16],
    /// The attempt's start and new state.
    start: [[f64; L]; N],
    new: [[f64; L]; N],
    /// `sum b_j k_j` and the fifth-order estimate `sum e_j k_j`.
    high: [[f64; L]; N],
    estimate5: [[f64; L]; N],
    /// The summation carries before and after the attempt, the tolerances, and the
    /// weighted squared norms of the fifth- and third-order estimates.
    carry: [[f64; L]; N],
    carry_new: [[f64; L]; N],
    rtol: [[f64; L]; N],
    atol: [[f64; L]; N],
    fifth: [f64; L],
    third: [f64; L],
    /// The interpolants' coefficients, power `p` of component `i` of lane `l` at `[p][i][l]`.
    coefficients: [[[f64; L]; N]; 8],
}

/// `sum(a_j k_j)` over one row, every component of every lane, into `out` ([`Stages::weighted`]
/// lane by lane: the terms of each sum in the row's order).
#[inline(always)]
fn lane_weighted<const N: usize, const L: usize, const T: usize>(
    k: &[[[f64; L]; N]; 16],
    row: &[(usize, f64); T],
    out: &mut [[f64; L]; N],
) {
    for (i, out) in out.iter_mut().enumerate() {
        let mut sum = [0.0; L];
        for &(j, a) in row {
            for l in 0..L {
                sum[l] += a * k[j][i][l];
            }
        }
        *out = sum;
    }
}

/// `y + h sum(a_j k_j)` over one row, every lane ([`Stages::combine`] lane by lane).
#[inline(always)]
fn lane_combine<const N: usize, const L: usize, const T: usize>(
    k: &[[[f64; L]; N]; 16],
    y: &[[f64; L]; N],
    h: &[f64; L],
    row: &[(usize, f64); T],
) -> [[f64; L]; N] {
    let mut sum = [[0.0; L]; N];
    lane_weighted(k, row, &mut sum);
    std::array::from_fn(|i| std::array::from_fn(|l| y[i][l] + h[l] * sum[i][l]))
}

/// The stages 1 to 11 of every lane's attempt and `sum b_j k_j`, compiled per instruction
/// set ([`Stages::advance`] before its new state).
struct LaneAdvance<'k, LS, const N: usize, const L: usize> {
    scratch: &'k mut LaneScratch<N, L>,
    system: &'k LS,
    t: [f64; L],
    h: [f64; L],
}

impl<LS: LaneSystem<N, L>, const N: usize, const L: usize> Kernel for LaneAdvance<'_, LS, N, L> {
    type Output = ();

    // Component `i` and lane `l` index several arrays in step: the indices say it best.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn run(self) {
        let Self {
            scratch,
            system,
            t,
            h,
        } = self;
        macro_rules! stage {
            ($index:expr, $row:expr) => {
                let state = lane_combine(&scratch.k, &scratch.start, &h, &$row);
                let at: [f64; L] = std::array::from_fn(|l| t[l] + C[$index] * h[l]);
                system.rhs_lanes(&at, &state, &mut scratch.k[$index]);
            };
        }
        each_stage!(stage);
        let state = lane_combine(&scratch.k, &scratch.start, &h, &A12);
        let end: [f64; L] = std::array::from_fn(|l| t[l] + h[l]);
        system.rhs_lanes(&end, &state, &mut scratch.k[11]);
        lane_weighted(&scratch.k, &B, &mut scratch.high);
        for i in 0..N {
            for l in 0..L {
                (scratch.new[i][l], scratch.carry_new[i][l]) = compensated_sum(
                    scratch.start[i][l],
                    h[l] * scratch.high[i][l],
                    scratch.carry[i][l],
                );
            }
        }
    }
}

/// `f` at every lane's new state (stage 12) and the fifth-order estimate, compiled per
/// instruction set.
struct LaneEnd<'k, LS, const N: usize, const L: usize> {
    scratch: &'k mut LaneScratch<N, L>,
    system: &'k LS,
    t_new: [f64; L],
}

impl<LS: LaneSystem<N, L>, const N: usize, const L: usize> Kernel for LaneEnd<'_, LS, N, L> {
    type Output = ();

    // Component `i` and lane `l` index several arrays in step: the indices say it best.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn run(self) {
        let scratch = self.scratch;
        let new = scratch.new;
        self.system.rhs_lanes(&self.t_new, &new, &mut scratch.k[12]);
        lane_weighted(&scratch.k, &E5, &mut scratch.estimate5);
        // The weighted squared norms of the attempt, each summed over the components in
        // order, as the scalar attempt sums them.
        let (mut fifth, mut third) = ([0.0; L], [0.0; L]);
        let k = &scratch.k;
        for i in 0..N {
            for l in 0..L {
                let (y, y_new) = (scratch.start[i][l], scratch.new[i][l]);
                let scale = scratch.atol[i][l] + scratch.rtol[i][l] * y.abs().max(y_new.abs());
                let e5 = weighted(scratch.estimate5[i][l], scale);
                let e3 = weighted(
                    scratch.high[i][l]
                        - BHH[0] * k[0][i][l]
                        - BHH[1] * k[8][i][l]
                        - BHH[2] * k[11][i][l],
                    scale,
                );
                fifth[l] += e5 * e5;
                third[l] += e3 * e3;
            }
        }
        (scratch.fifth, scratch.third) = (fifth, third);
    }
}

/// The three interpolation stages of every lane and the coefficients of its interpolant
/// ([`Stepper::interpolant`] lane by lane), compiled per instruction set.
struct LaneInterpolants<'k, LS, const N: usize, const L: usize> {
    scratch: &'k mut LaneScratch<N, L>,
    system: &'k LS,
    t: [f64; L],
    h: [f64; L],
}

impl<LS: LaneSystem<N, L>, const N: usize, const L: usize> Kernel
    for LaneInterpolants<'_, LS, N, L>
{
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Self {
            scratch,
            system,
            t,
            h,
        } = self;
        for (index, row) in [(13, &A14), (14, &A15), (15, &A16)] {
            let state = lane_combine(&scratch.k, &scratch.start, &h, row);
            let at: [f64; L] = std::array::from_fn(|l| t[l] + C[index] * h[l]);
            system.rhs_lanes(&at, &state, &mut scratch.k[index]);
        }
        let mut d = [[[0.0; L]; N]; 4];
        lane_weighted(&scratch.k, &D4, &mut d[0]);
        lane_weighted(&scratch.k, &D5, &mut d[1]);
        lane_weighted(&scratch.k, &D6, &mut d[2]);
        lane_weighted(&scratch.k, &D7, &mut d[3]);
        let (y, y_new) = (&scratch.start, &scratch.new);
        let (f, f_new) = (&scratch.k[0], &scratch.k[12]);
        let c = &mut scratch.coefficients;
        for i in 0..N {
            for l in 0..L {
                let difference = y_new[i][l] - y[i][l];
                let start_slope = h[l] * f[i][l] - difference;
                c[0][i][l] = y[i][l];
                c[1][i][l] = difference;
                c[2][i][l] = start_slope;
                c[3][i][l] = difference - h[l] * f_new[i][l] - start_slope;
                for (power, d) in d.iter().enumerate() {
                    c[4 + power][i][l] = h[l] * d[i][l];
                }
            }
        }
    }
}

impl<const N: usize> LaneStepper<N> for Stages<N> {
    /// Stages 1 to 11 and `f` at the new state.
    const EVALUATIONS_PER_ATTEMPT: usize = 12;
    /// Stages 13 to 15.
    const INTERPOLANT_EVALUATIONS: usize = 3;

    type Scratch<const L: usize> = LaneScratch<N, L>;

    fn fresh() -> Self {
        Self::new()
    }

    fn scratch<const L: usize>() -> Box<LaneScratch<N, L>> {
        Box::new(LaneScratch {
            k: [[[0.0; L]; N]; 16],
            start: [[0.0; L]; N],
            new: [[0.0; L]; N],
            high: [[0.0; L]; N],
            estimate5: [[0.0; L]; N],
            carry: [[0.0; L]; N],
            carry_new: [[0.0; L]; N],
            rtol: [[0.0; L]; N],
            atol: [[0.0; L]; N],
            fifth: [0.0; L],
            third: [0.0; L],
            coefficients: [[[0.0; L]; N]; 8],
        })
    }

    /// [`Stepper::attempt`] of every lane: the same sums in the same order, with lane `l` of
    /// every quantity at `[..][l]`.
    // Component `i` and lane `l` index several arrays in step: the indices say it best.
    #[allow(clippy::needless_range_loop)]
    fn attempt_lanes<const L: usize, LS: LaneSystem<N, L>>(
        path: SimdPath,
        scratch: &mut LaneScratch<N, L>,
        steppers: &mut [Self; L],
        system: &LS,
        steps: &[Step; L],
        y: &[[f64; N]; L],
        y_new: &mut [[f64; N]; L],
    ) -> [Option<f64>; L] {
        let h: [f64; L] = std::array::from_fn(|l| steps[l].h);
        let t: [f64; L] = std::array::from_fn(|l| steps[l].t);
        // The kernel's norms are the components' only: runs that control differences of
        // components (the absolute formulations) do not run in lanes.
        debug_assert!(steppers.iter().all(|s| s.weights.differences.is_empty()));
        for (l, (stepper, y)) in steppers.iter().zip(y).enumerate() {
            for i in 0..N {
                scratch.k[0][i][l] = stepper.k[0][i];
                scratch.start[i][l] = y[i];
                scratch.carry[i][l] = stepper.carry[i];
                scratch.rtol[i][l] = stepper.weights.rtol[i];
                scratch.atol[i][l] = stepper.weights.atol[i];
            }
        }
        path.run(LaneAdvance {
            scratch: &mut *scratch,
            system,
            t,
            h,
        });
        let t_new: [f64; L] = std::array::from_fn(|l| t[l] + h[l]);
        path.run(LaneEnd {
            scratch: &mut *scratch,
            system,
            t_new,
        });
        for (l, (stepper, y_new)) in steppers.iter_mut().zip(y_new.iter_mut()).enumerate() {
            for i in 0..N {
                y_new[i] = scratch.new[i][l];
                stepper.carry_new[i] = scratch.carry_new[i][l];
                stepper.k[12][i] = scratch.k[12][i][l];
            }
            // The stiffness test of an accepted step reads the stages 0 to 12.
            if stepper.stiffness.due(steps[l].index) {
                for (s, stage) in stepper.k[..12].iter_mut().enumerate() {
                    for i in 0..N {
                        stage[i] = scratch.k[s][i][l];
                    }
                }
            }
        }
        std::array::from_fn(|l| Some(blended_error(h[l], scratch.fifth[l], scratch.third[l], N)))
    }

    /// The interpolation stages and the coefficients of every lane at once (a lane not
    /// `wanted` computes and keeps nothing).
    fn prepare_interpolants<const L: usize, LS: LaneSystem<N, L>>(
        path: SimdPath,
        scratch: &mut LaneScratch<N, L>,
        steppers: &mut [Self; L],
        system: &LS,
        steps: &[Step; L],
        _y: &[[f64; N]; L],
        _y_new: &[[f64; N]; L],
        wanted: &[bool; L],
    ) {
        // `scratch` still holds the attempt: its start, new state and stages 0 to 12.
        let t: [f64; L] = std::array::from_fn(|l| steps[l].t);
        let h: [f64; L] = std::array::from_fn(|l| steps[l].h);
        path.run(LaneInterpolants {
            scratch: &mut *scratch,
            system,
            t,
            h,
        });
        for (l, stepper) in steppers.iter_mut().enumerate() {
            if wanted[l] {
                take_lane_interpolant(
                    &mut stepper.interpolant,
                    &scratch.coefficients,
                    l,
                    &steps[l],
                );
                stepper.prepared = true;
            }
        }
    }
}

/// One step of length `h` of DOP853's eighth-order solution, without error control (a
/// starting procedure for the multistep methods): the new state summed with compensation
/// (`carry` as in the adaptive step) and `f` there. Twelve evaluations of the system.
pub(crate) fn eighth_order_step<const N: usize, S: OdeSystem<N> + ?Sized>(
    system: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
    h: f64,
    carry: &[f64; N],
) -> ([f64; N], [f64; N], [f64; N]) {
    let mut stages = Stages::new();
    stages.k[0] = *f;
    stages.carry = *carry;
    let mut y_new = [0.0; N];
    stages.advance(system, t, h, y, &mut y_new);
    (y_new, stages.carry_new, stages.k[12])
}

#[cfg(test)]
mod tests {
    use super::tableau::*;

    /// Row `row` as a dense vector over the sixteen stages.
    fn dense<const T: usize>(row: &[(usize, f64); T]) -> [f64; 16] {
        let mut v = [0.0; 16];
        for &(j, a) in row {
            v[j] = a;
        }
        v
    }

    fn rows() -> Vec<(usize, [f64; 16])> {
        vec![
            (1, dense(&A2)),
            (2, dense(&A3)),
            (3, dense(&A4)),
            (4, dense(&A5)),
            (5, dense(&A6)),
            (6, dense(&A7)),
            (7, dense(&A8)),
            (8, dense(&A9)),
            (9, dense(&A10)),
            (10, dense(&A11)),
            (11, dense(&A12)),
            (12, dense(&B)),
            (13, dense(&A14)),
            (14, dense(&A15)),
            (15, dense(&A16)),
        ]
    }

    fn matrix() -> [[f64; 16]; 16] {
        let mut a = [[0.0; 16]; 16];
        for (i, row) in rows() {
            a[i] = row;
        }
        a
    }

    fn dot(x: &[f64; 16], y: &[f64; 16]) -> f64 {
        x.iter().zip(y).map(|(a, b)| a * b).sum()
    }

    fn powers(q: i32) -> [f64; 16] {
        std::array::from_fn(|i| C[i].powi(q))
    }

    #[test]
    fn rows_sum_to_the_nodes_and_use_only_earlier_stages() {
        for (i, row) in rows() {
            let sum: f64 = row.iter().sum();
            assert!((sum - C[i]).abs() < 1e-14, "stage {i}: {sum} vs {}", C[i]);
            assert!(
                row[i..].iter().all(|&a| a == 0.0),
                "stage {i} is not explicit"
            );
        }
    }

    #[test]
    fn the_eighth_order_weights_meet_the_quadrature_and_first_tree_conditions() {
        let b = dense(&B);
        let a = matrix();
        for q in 0..8 {
            let value = dot(&b, &powers(q));
            let exact = 1.0 / f64::from(q + 1);
            assert!(
                (value - exact).abs() < 1e-13,
                "sum b c^{q} = {value} vs {exact}"
            );
        }
        // sum_i b_i sum_j a_ij c_j^q = 1 / ((q + 1)(q + 2)), up to order 8.
        for q in 0..7 {
            let inner: [f64; 16] = std::array::from_fn(|i| dot(&a[i], &powers(q)));
            let value = dot(&b, &inner);
            let exact = 1.0 / f64::from((q + 1) * (q + 2));
            assert!((value - exact).abs() < 1e-13, "q = {q}: {value} vs {exact}");
        }
    }

    #[test]
    fn the_error_estimates_vanish_to_their_orders() {
        // The fifth-order estimate is b minus a fifth-order formula: zero on c^q, q < 5.
        let e5 = dense(&E5);
        for q in 0..5 {
            assert!(dot(&e5, &powers(q)).abs() < 1e-13, "q = {q}");
        }
        assert!(
            dot(&e5, &powers(7)).abs() > 1e-6,
            "the estimate must not vanish"
        );
        // The third-order formula behind the other estimate.
        let mut bhh = [0.0; 16];
        bhh[0] = BHH[0];
        bhh[8] = BHH[1];
        bhh[11] = BHH[2];
        for q in 0..3 {
            let value = dot(&bhh, &powers(q));
            assert!(
                (value - 1.0 / f64::from(q + 1)).abs() < 1e-13,
                "q = {q}: {value}"
            );
        }
    }
}
