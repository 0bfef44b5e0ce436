//! Dormand, El-Mikkawy and Prince's embedded Runge–Kutta–Nyström pair of orders 12 and 10
//! (IMA J. Numer. Anal. 7, 1987, 423-430) for second-order systems `q'' = a(t, q)` whose
//! acceleration does not depend on the velocity: seventeen evaluations per step, adaptive, with
//! a polynomial dense output of degree 11.

use super::OdeSystem;
use super::driver::lanes::{LaneStepper, LaneSystem, take_lane_interpolant};
use super::driver::{
    ErrorWeights, Step, StepStart, Stepper, all_finite, compensated_sum, driven_method,
};
use super::events::StepView;
use super::settings::check_second_order;
use super::settings::{AdaptiveOptions, PiController};
use super::solution::{InterpolantKind, POLYNOMIAL_WIDTH, StepInterpolant};
use crate::error::{Error, Result};
use crate::simd::{Kernel, SimdPath};

/// The published coefficients, each the nearest double to the published fraction. Stage 0 is
/// `a(t, q)`; stage `i` is evaluated at `t + C[i] h` and the position
/// `q + C[i] h v + h^2 sum_j A[i][j] k_j`.
#[allow(clippy::excessive_precision, clippy::unreadable_literal)]
pub(crate) mod tableau {
    /// The number of stages.
    pub const STAGES: usize = 17;
    pub const C: [f64; 17] = [
        0.0,
        0.02,
        0.04,
        0.1,
        0.13333333333333333,
        0.16,
        0.05,
        0.2,
        0.25,
        0.3333333333333333,
        0.5,
        0.5555555555555556,
        0.75,
        0.8571428571428571,
        0.9452162222720143,
        1.0,
        1.0,
    ];
    /// Row `i`: the weights of stages `0..i` in stage `i`'s position (times h^2); the steps use
    /// its rows without the zeros (`ROWi`), the tests check both.
    #[cfg(test)]
    pub const A: [[f64; 17]; 17] = [
        [
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ],
        [
            0.0002, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ],
        [
            0.0002666666666666667,
            0.0005333333333333334,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.002916666666666667,
            -0.004166666666666667,
            0.00625,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.0016460905349794238,
            0.0,
            0.0054869684499314125,
            0.0017558299039780521,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.0019456,
            0.0,
            0.007151746031746032,
            0.0029127111111111113,
            0.0007899428571428571,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.00056640625,
            0.0,
            0.0008809730489417989,
            -0.0004369212962962963,
            0.00033900669642857143,
            -9.946469907407407e-05,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.0030833333333333333,
            0.0,
            0.0,
            0.0017777777777777779,
            0.0027,
            0.0015782828282828283,
            0.01086060606060606,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.00365183937480113,
            0.0,
            0.003965171714072343,
            0.0031972582629306284,
            0.008221467306855435,
            -0.0013130926959572379,
            0.009771586968064868,
            0.003755769069232834,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.003707241068718501,
            0.0,
            0.005082045854555286,
            0.001174708002175412,
            -0.021147629915126993,
            0.06010463698107881,
            0.02010573476850619,
            -0.02835075012293358,
            0.014879568918581932,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.03512537656073344,
            0.0,
            -0.008615749195138479,
            -0.005791448051007917,
            1.945554823782616,
            -3.4351238674565137,
            -0.10930701107475221,
            2.3496383118995166,
            -0.7560094086870229,
            0.10952897222156927,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.020527792537482496,
            0.0,
            -0.00728644676448018,
            -0.0021153556079618403,
            0.9275807968723522,
            -1.6522824844257367,
            -0.02107956300568657,
            1.2065364326207872,
            -0.4137144770010661,
            0.09079873982809654,
            0.005355552600533985,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            -0.14324078875545515,
            0.0,
            0.012528703773091817,
            0.006826019163969827,
            -4.799555395574387,
            5.6986250439519415,
            0.7553430369523645,
            -0.12755487858281084,
            -1.9605926051117384,
            0.9185609056635262,
            -0.23880085505284432,
            0.15911081357234216,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            0.8045019205520489,
            0.0,
            -0.016658527067011247,
            -0.021415834042629735,
            16.827235928962466,
            -11.172835357176098,
            -3.377159297226324,
            -15.243326655360846,
            17.179835738215417,
            -5.437719239823995,
            1.3878671618364655,
            -0.5925827732652812,
            0.029603873171297354,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            -0.913296766697358,
            0.0,
            0.0024112725757805178,
            0.01765812269386174,
            -14.851649779720384,
            2.1589708670045757,
            3.99791558311788,
            28.434151800232232,
            -25.2593643549416,
            7.733878542362238,
            -1.8913028948478674,
            1.0014845070224718,
            0.004641199599109052,
            0.011218755022148957,
            0.0,
            0.0,
            0.0,
        ],
        [
            -0.27519629720559396,
            0.0,
            0.03661188877915492,
            0.009789519688231562,
            -12.293062345886211,
            14.207226453937903,
            1.5866476906789537,
            2.4577735327595946,
            -8.935193694403273,
            4.373672731613407,
            -1.8347181765449492,
            1.1592085289061491,
            -0.017290253165383924,
            0.019325977904460768,
            0.005204442937554993,
            0.0,
            0.0,
        ],
        [
            1.3076391847404059,
            0.0,
            0.017364109189745843,
            -0.018544456454265796,
            14.811522032867726,
            9.38317630848247,
            -5.2284261999445425,
            -48.95128052584765,
            38.297096034337926,
            -10.58738133697598,
            2.4332304376226275,
            -1.0453406042575444,
            0.0717732095086726,
            0.0021622109708082783,
            0.007009595759602514,
            0.0,
            0.0,
        ],
    ];
    /// The rows of `A` as `(stage, weight)` pairs without the zeros: `ROWi` makes stage `i`.
    pub const ROW1: [(usize, f64); 1] = [(0, 0.0002)];
    pub const ROW2: [(usize, f64); 2] = [(0, 0.0002666666666666667), (1, 0.0005333333333333334)];
    pub const ROW3: [(usize, f64); 3] = [
        (0, 0.002916666666666667),
        (1, -0.004166666666666667),
        (2, 0.00625),
    ];
    pub const ROW4: [(usize, f64); 3] = [
        (0, 0.0016460905349794238),
        (2, 0.0054869684499314125),
        (3, 0.0017558299039780521),
    ];
    pub const ROW5: [(usize, f64); 4] = [
        (0, 0.0019456),
        (2, 0.007151746031746032),
        (3, 0.0029127111111111113),
        (4, 0.0007899428571428571),
    ];
    pub const ROW6: [(usize, f64); 5] = [
        (0, 0.00056640625),
        (2, 0.0008809730489417989),
        (3, -0.0004369212962962963),
        (4, 0.00033900669642857143),
        (5, -9.946469907407407e-05),
    ];
    pub const ROW7: [(usize, f64); 5] = [
        (0, 0.0030833333333333333),
        (3, 0.0017777777777777779),
        (4, 0.0027),
        (5, 0.0015782828282828283),
        (6, 0.01086060606060606),
    ];
    pub const ROW8: [(usize, f64); 7] = [
        (0, 0.00365183937480113),
        (2, 0.003965171714072343),
        (3, 0.0031972582629306284),
        (4, 0.008221467306855435),
        (5, -0.0013130926959572379),
        (6, 0.009771586968064868),
        (7, 0.003755769069232834),
    ];
    pub const ROW9: [(usize, f64); 8] = [
        (0, 0.003707241068718501),
        (2, 0.005082045854555286),
        (3, 0.001174708002175412),
        (4, -0.021147629915126993),
        (5, 0.06010463698107881),
        (6, 0.02010573476850619),
        (7, -0.02835075012293358),
        (8, 0.014879568918581932),
    ];
    pub const ROW10: [(usize, f64); 9] = [
        (0, 0.03512537656073344),
        (2, -0.008615749195138479),
        (3, -0.005791448051007917),
        (4, 1.945554823782616),
        (5, -3.4351238674565137),
        (6, -0.10930701107475221),
        (7, 2.3496383118995166),
        (8, -0.7560094086870229),
        (9, 0.10952897222156927),
    ];
    pub const ROW11: [(usize, f64); 10] = [
        (0, 0.020527792537482496),
        (2, -0.00728644676448018),
        (3, -0.0021153556079618403),
        (4, 0.9275807968723522),
        (5, -1.6522824844257367),
        (6, -0.02107956300568657),
        (7, 1.2065364326207872),
        (8, -0.4137144770010661),
        (9, 0.09079873982809654),
        (10, 0.005355552600533985),
    ];
    pub const ROW12: [(usize, f64); 11] = [
        (0, -0.14324078875545515),
        (2, 0.012528703773091817),
        (3, 0.006826019163969827),
        (4, -4.799555395574387),
        (5, 5.6986250439519415),
        (6, 0.7553430369523645),
        (7, -0.12755487858281084),
        (8, -1.9605926051117384),
        (9, 0.9185609056635262),
        (10, -0.23880085505284432),
        (11, 0.15911081357234216),
    ];
    pub const ROW13: [(usize, f64); 12] = [
        (0, 0.8045019205520489),
        (2, -0.016658527067011247),
        (3, -0.021415834042629735),
        (4, 16.827235928962466),
        (5, -11.172835357176098),
        (6, -3.377159297226324),
        (7, -15.243326655360846),
        (8, 17.179835738215417),
        (9, -5.437719239823995),
        (10, 1.3878671618364655),
        (11, -0.5925827732652812),
        (12, 0.029603873171297354),
    ];
    pub const ROW14: [(usize, f64); 13] = [
        (0, -0.913296766697358),
        (2, 0.0024112725757805178),
        (3, 0.01765812269386174),
        (4, -14.851649779720384),
        (5, 2.1589708670045757),
        (6, 3.99791558311788),
        (7, 28.434151800232232),
        (8, -25.2593643549416),
        (9, 7.733878542362238),
        (10, -1.8913028948478674),
        (11, 1.0014845070224718),
        (12, 0.004641199599109052),
        (13, 0.011218755022148957),
    ];
    pub const ROW15: [(usize, f64); 14] = [
        (0, -0.27519629720559396),
        (2, 0.03661188877915492),
        (3, 0.009789519688231562),
        (4, -12.293062345886211),
        (5, 14.207226453937903),
        (6, 1.5866476906789537),
        (7, 2.4577735327595946),
        (8, -8.935193694403273),
        (9, 4.373672731613407),
        (10, -1.8347181765449492),
        (11, 1.1592085289061491),
        (12, -0.017290253165383924),
        (13, 0.019325977904460768),
        (14, 0.005204442937554993),
    ];
    pub const ROW16: [(usize, f64); 14] = [
        (0, 1.3076391847404059),
        (2, 0.017364109189745843),
        (3, -0.018544456454265796),
        (4, 14.811522032867726),
        (5, 9.38317630848247),
        (6, -5.2284261999445425),
        (7, -48.95128052584765),
        (8, 38.297096034337926),
        (9, -10.58738133697598),
        (10, 2.4332304376226275),
        (11, -1.0453406042575444),
        (12, 0.0717732095086726),
        (13, 0.0021622109708082783),
        (14, 0.007009595759602514),
    ];
    /// Weights of the stages in the positions, order 12.
    pub const B: [f64; 17] = [
        0.012127868517185414,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.08629746251568875,
        0.2525469581187147,
        -0.1974186799326823,
        0.2031869190789726,
        -0.020775808077714918,
        0.10967804874502014,
        0.038065132526466504,
        0.01163406880432423,
        0.0046580297040248785,
        0.0,
        0.0,
    ];
    /// Weights of the stages in the velocities, order 12.
    pub const BP: [f64; 17] = [
        0.012127868517185414,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.09083943422704079,
        0.3156836976483934,
        -0.2632249065769097,
        0.3047803786184589,
        -0.041551616155429835,
        0.2467756096762953,
        0.15226053010586602,
        0.08143848163026961,
        0.08502571193890811,
        -0.009155189630077963,
        0.025,
    ];
    /// Weights of the stages in the positions: order 12 minus the embedded order-10 solution.
    pub const BT: [f64; 17] = [
        -0.004880833389821577,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.014038126584857338,
        -0.11947921920803832,
        0.20440246507662121,
        -0.1322681492223791,
        0.11053069299761689,
        -0.07975385787102851,
        0.011224330486437457,
        -0.004671596801593694,
        0.0008580413473282841,
        0.0,
        0.0,
    ];
    /// Weights of the stages in the velocities: order 12 minus the embedded order-10 solution.
    pub const BPT: [f64; 17] = [
        -0.004880833389821577,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.014776975352481408,
        -0.1493490240100479,
        0.2725366201021616,
        -0.19840222383356862,
        0.22106138599523378,
        -0.17944618020981415,
        0.04489732194574983,
        -0.03270117761115586,
        0.015662325288859434,
        -0.029155189630077964,
        0.025,
    ];
    /// The inverse of the interpolant's conditions: row `m - 3` gives the coefficient of
    /// `theta^m` from the residuals of position, first and second derivative at
    /// `theta` = 1/3, 2/3 and 1, in that order.
    pub const INTERPOLANT: [[f64; 9]; 9] = [
        [
            2916.0, 121.5, 40.5, -2004.75, 243.0, -20.25, 172.0, -17.5, 0.5,
        ],
        [
            -38272.5, -2369.25, -546.75, 29387.8125, -3553.875, 303.75, -2647.5, 270.25, -7.75,
        ],
        [
            220340.25,
            17040.375,
            3128.625,
            -181931.0625,
            21915.5625,
            -1928.8125,
            17319.75,
            -1774.875,
            51.125,
        ],
        [
            -713964.375,
            -63134.4375,
            -9927.5625,
            620789.0625,
            -74327.625,
            6763.5,
            -62825.625,
            6468.1875,
            -187.3125,
        ],
        [
            1413485.4375,
            136095.1875,
            19151.4375,
            -1278164.8125,
            151677.5625,
            -14321.8125,
            138150.5625,
            -14301.5625,
            416.8125,
        ],
        [
            -1746866.25,
            -177967.125,
            -23054.625,
            1629998.4375,
            -191089.125,
            18771.75,
            -188628.75,
            19652.625,
            -577.125,
        ],
        [
            1316300.625,
            139421.25,
            16949.25,
            -1260942.1875,
            145572.1875,
            -14898.9375,
            156279.375,
            -16402.5,
            486.0,
        ],
        [
            -553584.375,
            -60279.1875,
            -6971.0625,
            542512.6875,
            -61509.375,
            6561.0,
            -71897.625,
            7608.9375,
            -227.8125,
        ],
        [
            99645.1875,
            11071.6875,
            1230.1875,
            -99645.1875,
            11071.6875,
            -1230.1875,
            14078.8125,
            -1503.5625,
            45.5625,
        ],
    ];
}

use tableau::*;

/// `$stage!(index, row)` for stages 1 to 16 with their published rows, in order: the one list
/// of the stages, for one run and for lanes.
macro_rules! each_stage {
    ($stage:ident) => {
        $stage!(1, ROW1);
        $stage!(2, ROW2);
        $stage!(3, ROW3);
        $stage!(4, ROW4);
        $stage!(5, ROW5);
        $stage!(6, ROW6);
        $stage!(7, ROW7);
        $stage!(8, ROW8);
        $stage!(9, ROW9);
        $stage!(10, ROW10);
        $stage!(11, ROW11);
        $stage!(12, ROW12);
        $stage!(13, ROW13);
        $stage!(14, ROW14);
        $stage!(15, ROW15);
        $stage!(16, ROW16);
    };
}

/// Dormand, El-Mikkawy and Prince's Runge–Kutta–Nyström pair RKN12(10), adaptive, for systems
/// whose state is `[q, v]` (positions, then velocities, `N/2` each) with `q' = v` and
/// `v' = a(t, q)` independent of `v`: no friction, no Coriolis force (checked at the start;
/// such a system is refused with an error).
///
/// A step of length `h` evaluates the acceleration 17 times (16 stages and the new state's) and
/// advances the positions by `h v + h^2 sum_i b_i k_i` and the velocities by
/// `h sum_i b'_i k_i`, both of order 12; the error estimate is the difference from the
/// embedded solution of order 10 (of size `h^11`), weighted by the tolerances as for
/// [`super::Dop853`] (RMS norm of `error / (atol + rtol max(|y|, |y_new|))`). Positions and
/// velocities are summed with compensation.
///
/// Between the ends of a step, the state is the polynomial of degree 11 in `theta` that
/// matches the positions, velocities and accelerations at `theta = 0, 1/3, 2/3, 1`, where the
/// two inner states come from two more steps of the method itself from the step's start
/// (34 evaluations, spent only on the steps where an output time, an event or the dense
/// solution needs the interpolant). The velocities are its derivative.
///
/// Its stability interval on `x'' = -w^2 x` ends at `h w` between 8.2 and 8.5 (tested): where
/// the error control would allow longer steps on a barely excited fast mode, the error
/// estimate sees its growth and holds the steps at the interval's edge. Its work against
/// DOP853's on the satellite is in BENCHMARKS.md.
#[derive(Debug, Clone, PartialEq)]
pub struct Rkn12<const N: usize> {
    /// Tolerances, step limits, dense output.
    pub options: AdaptiveOptions<N>,
}

driven_method!(adaptive Rkn12, Stages);

/// Refuses an odd dimension: the state must be `[q, v]`.
fn check_dimension<const N: usize>() -> Result<()> {
    if N.is_multiple_of(2) && N > 0 {
        Ok(())
    } else {
        Err(Error::InvalidSetting {
            name: "method",
            rule: format!(
                "RKN12 needs a state [q, v] of positions and velocities; got dimension {N}"
            ),
        })
    }
}

/// The stages of the step being attempted (full derivative vectors: stage `i`'s
/// accelerations are its second half), and the interpolant's coefficients.
pub(crate) struct Stages<const N: usize> {
    k: [[f64; N]; STAGES],
    /// `f` at the attempted step's new state.
    f_new: [f64; N],
    carry: [f64; N],
    carry_new: [f64; N],
    weights: ErrorWeights<N>,
    interpolant: StepInterpolant<N, POLYNOMIAL_WIDTH>,
    /// Whether the lanes computed the next interpolant's coefficients.
    prepared: bool,
}

impl<const N: usize> Stages<N> {
    fn new() -> Self {
        Self {
            k: [[0.0; N]; STAGES],
            f_new: [0.0; N],
            carry: [0.0; N],
            carry_new: [0.0; N],
            weights: ErrorWeights::new([0.0; N], [1.0; N]),
            interpolant: StepInterpolant::zero(InterpolantKind::Polynomial),
            prepared: false,
        }
    }

    /// Evaluates stages 1 to 16 of a step of length `h` from `(t, y)` (stage 0, `f(t, y)`, is
    /// in `k[0]`).
    #[inline(always)]
    fn stages<S: OdeSystem<N> + ?Sized>(&mut self, system: &S, t: f64, h: f64, y: &[f64; N]) {
        let mut state = *y;
        macro_rules! stage {
            ($index:expr, $row:expr) => {
                self.stage(system, t, h, y, $index, &$row, &mut state);
            };
        }
        each_stage!(stage);
    }

    /// Stage `index` from the published row `row` (its nonzero weights only, so that each
    /// stage's sum is unrolled with constant indices), into `k[index]`; `state` holds the
    /// velocities of `y` and receives the stage's positions.
    #[allow(clippy::too_many_arguments)] // one stage's inputs
    #[inline(always)]
    fn stage<S: OdeSystem<N> + ?Sized, const T: usize>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        y: &[f64; N],
        index: usize,
        row: &[(usize, f64); T],
        state: &mut [f64; N],
    ) {
        let half = N / 2;
        let mut sum = [0.0; N];
        for &(j, a) in row {
            for (total, &acceleration) in sum[..half].iter_mut().zip(&self.k[j][half..]) {
                *total += a * acceleration;
            }
        }
        let (ch, h2) = (C[index] * h, h * h);
        for i in 0..half {
            state[i] = y[i] + ch * y[half + i] + h2 * sum[i];
        }
        system.rhs(t + ch, state, &mut self.k[index]);
    }

    /// The four weighted sums of the accelerations of a step, in one pass over the stages:
    /// the positions' and velocities' increments and their error estimates.
    #[inline(always)]
    fn solutions(&self) -> [[f64; N]; 4] {
        let half = N / 2;
        let mut out = [[0.0; N]; 4];
        for (s, k) in self.k.iter().enumerate() {
            let weights = [B[s], BP[s], BT[s], BPT[s]];
            // Stages 1 to 5 have no weight at all, and the last two none for the positions.
            for (sum, w) in out.iter_mut().zip(weights) {
                if w != 0.0 {
                    for (total, &acceleration) in sum[..half].iter_mut().zip(&k[half..]) {
                        *total += w * acceleration;
                    }
                }
            }
        }
        out
    }

    /// The state a step of length `h` from `y` reaches (no compensation, no estimate): the
    /// interpolant's inner points. Uses `k[0] = f(t, y)`; overwrites the other stages.
    fn substep<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        y: &[f64; N],
    ) -> [f64; N] {
        let half = N / 2;
        self.stages(system, t, h, y);
        let [position, velocity, _, _] = self.solutions();
        let mut out = [0.0; N];
        for i in 0..half {
            out[i] = y[i] + h * y[half + i] + h * h * position[i];
            out[half + i] = y[half + i] + h * velocity[i];
        }
        out
    }
}

impl<const N: usize> Stepper<N> for Stages<N> {
    const INTERPOLATION: InterpolantKind = InterpolantKind::Polynomial;
    const ERROR_ORDER: u32 = 11;

    fn default_controller() -> PiController {
        PiController::for_order(Self::ERROR_ORDER)
    }

    fn check(&self) -> Result<()> {
        check_dimension::<N>()
    }

    fn start<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        start: StepStart<'_, N>,
    ) -> Result<()> {
        check_second_order(system, start.t0, start.y0, start.f0, "RKN12", "dop853")?;
        self.k[0] = *start.f0;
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
        let (t, h) = (step.t, step.h);
        let half = N / 2;
        self.stages(system, t, h, y);
        let [position, velocity, position_error, velocity_error] = self.solutions();
        for i in 0..half {
            (y_new[i], self.carry_new[i]) =
                compensated_sum(y[i], h * y[half + i] + h * h * position[i], self.carry[i]);
            (y_new[half + i], self.carry_new[half + i]) =
                compensated_sum(y[half + i], h * velocity[i], self.carry[half + i]);
        }
        system.rhs(step.t_new, y_new, &mut self.f_new);
        let mut error = [0.0; N];
        for i in 0..half {
            error[i] = h * h * position_error[i];
            error[half + i] = h * velocity_error[i];
        }
        Some(self.weights.norm(&error, y, y_new))
    }

    fn is_finite(&self, y_new: &[f64; N]) -> bool {
        all_finite(y_new) && all_finite(&self.f_new)
    }

    fn interpolant<S: OdeSystem<N> + ?Sized>(
        &mut self,
        system: &S,
        step: Step,
        y: &[f64; N],
        y_new: &[f64; N],
    ) -> StepView<'_, N> {
        let (t, h) = (step.t, step.h);
        let half = N / 2;
        // The substeps overwrite stages 1 to 16; stage 0 stays f at the step's start.
        if self.prepared {
            // Its coefficients were computed by the lanes (`LaneStepper::prepare_interpolants`).
            self.prepared = false;
        } else {
            let (f, f_new) = (self.k[0], self.f_new);
            let third = self.substep(system, t, h / 3.0, y);
            let two_thirds = self.substep(system, t, 2.0 * h / 3.0, y);
            let (mut f_third, mut f_two_thirds) = ([0.0; N], [0.0; N]);
            system.rhs(t + h / 3.0, &third, &mut f_third);
            system.rhs(t + 2.0 * h / 3.0, &two_thirds, &mut f_two_thirds);
            let c = &mut self.interpolant.coefficients;
            *c = [[0.0; N]; POLYNOMIAL_WIDTH];
            for i in 0..half {
                let at = |state: &[f64; N], derivative: &[f64; N]| {
                    [state[i], state[half + i], derivative[half + i]]
                };
                let inner = [
                    at(&third, &f_third),
                    at(&two_thirds, &f_two_thirds),
                    at(y_new, &f_new),
                ];
                let (position, velocity) =
                    interpolant_columns(h, [y[i], y[half + i], f[half + i]], inner);
                for p in 0..POLYNOMIAL_WIDTH {
                    c[p][i] = position[p];
                    c[p][half + i] = velocity[p];
                }
            }
        }
        self.interpolant.t = t;
        self.interpolant.h = h;
        StepView::of(&self.interpolant)
    }

    #[inline(always)]
    fn accept<S: OdeSystem<N> + ?Sized>(&mut self, _system: &S, _step: Step, _y_new: &[f64; N]) {
        self.k[0] = self.f_new;
        self.carry = self.carry_new;
    }
}

/// The lanes' stages and sums, kept between attempts so that no attempt clears them whole.
pub(crate) struct LaneScratch<const N: usize, const L: usize> {
    /// Stage `s`'s derivative, component `i` of lane `l` at `[s][i][l]`.
    k: [[[f64; L]; N]; STAGES],
    /// The four weighted sums of `Stages::solutions` (their first halves).
    out: [[[f64; L]; N]; 4],
    /// The attempt's start and new state, and `f` at the new state.
    start: [[f64; L]; N],
    new: [[f64; L]; N],
    f_new: [[f64; L]; N],
    /// The interpolants' coefficients, power `p` of component `i` of lane `l` at `[p][i][l]`.
    coefficients: [[[f64; L]; N]; POLYNOMIAL_WIDTH],
}

/// The stages and the weighted sums of an attempt of every lane, compiled per instruction set
/// (the work of the lanes; the moves between the lanes' layout and each lane's own are made
/// outside, where no instruction set's gathers are tempting).
struct LaneStages<'k, LS, const N: usize, const L: usize> {
    scratch: &'k mut LaneScratch<N, L>,
    system: &'k LS,
    t: [f64; L],
    h: [f64; L],
}

impl<LS: LaneSystem<N, L>, const N: usize, const L: usize> Kernel for LaneStages<'_, LS, N, L> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Self {
            scratch,
            system,
            t,
            h,
        } = self;
        let half = N / 2;
        let LaneScratch { k, out, start, .. } = scratch;
        let mut state = *start;
        macro_rules! stage {
            ($index:expr, $row:expr) => {
                lane_stage(system, &t, &h, start, $index, &$row, &mut state, k);
            };
        }
        each_stage!(stage);
        // Stages::solutions, lane by lane: each sum still adds its terms in stage order.
        for i in 0..half {
            for (sum, weights) in out.iter_mut().zip([&B, &BP, &BT, &BPT]) {
                let mut total = [0.0; L];
                for (s, &w) in weights.iter().enumerate() {
                    if w != 0.0 {
                        for l in 0..L {
                            total[l] += w * k[s][half + i][l];
                        }
                    }
                }
                sum[i] = total;
            }
        }
    }
}

/// `f` at the new states of every lane, compiled per instruction set.
struct LaneDerivative<'k, LS, const N: usize, const L: usize> {
    scratch: &'k mut LaneScratch<N, L>,
    system: &'k LS,
    t_new: [f64; L],
}

impl<LS: LaneSystem<N, L>, const N: usize, const L: usize> Kernel for LaneDerivative<'_, LS, N, L> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let scratch = self.scratch;
        self.system
            .rhs_lanes(&self.t_new, &scratch.new, &mut scratch.f_new);
    }
}

impl<const N: usize> LaneStepper<N> for Stages<N> {
    const EVALUATIONS_PER_ATTEMPT: usize = STAGES;
    /// Two substeps of 16 stages, and `f` at each.
    const INTERPOLANT_EVALUATIONS: usize = 2 * STAGES;

    type Scratch<const L: usize> = LaneScratch<N, L>;

    fn fresh() -> Self {
        Self::new()
    }

    fn scratch<const L: usize>() -> Box<LaneScratch<N, L>> {
        Box::new(LaneScratch {
            k: [[[0.0; L]; N]; STAGES],
            out: [[[0.0; L]; N]; 4],
            start: [[0.0; L]; N],
            new: [[0.0; L]; N],
            f_new: [[0.0; L]; N],
            coefficients: [[[0.0; L]; N]; POLYNOMIAL_WIDTH],
        })
    }

    /// [`Stepper::attempt`] of every lane: the same sums in the same order, with lane `l` of
    /// every quantity at `[..][l]`.
    fn attempt_lanes<const L: usize, LS: LaneSystem<N, L>>(
        path: SimdPath,
        scratch: &mut LaneScratch<N, L>,
        steppers: &mut [Self; L],
        system: &LS,
        steps: &[Step; L],
        y: &[[f64; N]; L],
        y_new: &mut [[f64; N]; L],
    ) -> [Option<f64>; L] {
        let half = N / 2;
        let h: [f64; L] = std::array::from_fn(|l| steps[l].h);
        let t: [f64; L] = std::array::from_fn(|l| steps[l].t);
        for (l, (stepper, y)) in steppers.iter().zip(y).enumerate() {
            for (i, (&f, &value)) in stepper.k[0].iter().zip(y).enumerate() {
                scratch.k[0][i][l] = f;
                scratch.start[i][l] = value;
            }
        }
        path.run(LaneStages {
            scratch: &mut *scratch,
            system,
            t,
            h,
        });
        let [position, velocity, _, _] = &scratch.out;
        for (l, stepper) in steppers.iter_mut().enumerate() {
            let (h, y, y_new) = (h[l], &y[l], &mut y_new[l]);
            for i in 0..half {
                (y_new[i], stepper.carry_new[i]) = compensated_sum(
                    y[i],
                    h * y[half + i] + h * h * position[i][l],
                    stepper.carry[i],
                );
                (y_new[half + i], stepper.carry_new[half + i]) =
                    compensated_sum(y[half + i], h * velocity[i][l], stepper.carry[half + i]);
            }
            for (i, &value) in y_new.iter().enumerate() {
                scratch.new[i][l] = value;
            }
        }
        let t_new: [f64; L] = std::array::from_fn(|l| steps[l].t_new);
        path.run(LaneDerivative {
            scratch: &mut *scratch,
            system,
            t_new,
        });
        let [_, _, position_error, velocity_error] = &scratch.out;
        std::array::from_fn(|l| {
            let (h, stepper) = (h[l], &mut steppers[l]);
            let mut error = [0.0; N];
            for i in 0..half {
                error[i] = h * h * position_error[i][l];
                error[half + i] = h * velocity_error[i][l];
            }
            for i in 0..N {
                stepper.f_new[i] = scratch.f_new[i][l];
            }
            Some(stepper.weights.norm(&error, &y[l], &y_new[l]))
        })
    }

    /// The interpolant of each `wanted` lane's step: [`Stages::substep`] to a third and to
    /// two thirds of the step and `f` there, and the coefficients, for every lane at once
    /// (a lane not `wanted` computes and keeps nothing).
    fn prepare_interpolants<const L: usize, LS: LaneSystem<N, L>>(
        path: SimdPath,
        scratch: &mut LaneScratch<N, L>,
        steppers: &mut [Self; L],
        system: &LS,
        steps: &[Step; L],
        y: &[[f64; N]; L],
        y_new: &[[f64; N]; L],
        wanted: &[bool; L],
    ) {
        let half = N / 2;
        let t: [f64; L] = std::array::from_fn(|l| steps[l].t);
        let h: [f64; L] = std::array::from_fn(|l| steps[l].h);
        // `scratch.k[0]` and `scratch.start` are still the attempt's: f and y at its start.
        let mut inner = [[[0.0; L]; N]; 6];
        for (n, fraction) in [(0, h.map(|h| h / 3.0)), (1, h.map(|h| 2.0 * h / 3.0))] {
            path.run(LaneStages {
                scratch: &mut *scratch,
                system,
                t,
                h: fraction,
            });
            let [position, velocity, _, _] = &scratch.out;
            for (l, y) in y.iter().enumerate() {
                let h = fraction[l];
                for i in 0..half {
                    scratch.new[i][l] = y[i] + h * y[half + i] + h * h * position[i][l];
                    scratch.new[half + i][l] = y[half + i] + h * velocity[i][l];
                }
            }
            let t_inner: [f64; L] = std::array::from_fn(|l| t[l] + fraction[l]);
            path.run(LaneDerivative {
                scratch: &mut *scratch,
                system,
                t_new: t_inner,
            });
            inner[2 * n] = scratch.new;
            inner[2 * n + 1] = scratch.f_new;
        }
        for (l, (stepper, y_new)) in steppers.iter().zip(y_new).enumerate() {
            for i in 0..N {
                inner[4][i][l] = y_new[i];
                inner[5][i][l] = stepper.f_new[i];
            }
        }
        path.run(LaneCoefficients {
            scratch: &mut *scratch,
            inner: &inner,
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

/// The interpolants' coefficients of every lane ([`interpolant_columns`] lane by lane),
/// compiled per instruction set.
struct LaneCoefficients<'k, const N: usize, const L: usize> {
    scratch: &'k mut LaneScratch<N, L>,
    /// The states and `f` at a third, two thirds and the end of each lane's step.
    inner: &'k [[[f64; L]; N]; 6],
    h: [f64; L],
}

impl<const N: usize, const L: usize> Kernel for LaneCoefficients<'_, N, L> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Self { scratch, inner, h } = self;
        let half = N / 2;
        let (y, f) = (&scratch.start, &scratch.k[0]);
        for i in 0..half {
            for l in 0..L {
                let at = |n: usize| {
                    [
                        inner[2 * n][i][l],
                        inner[2 * n][half + i][l],
                        inner[2 * n + 1][half + i][l],
                    ]
                };
                let (position, velocity) = interpolant_columns(
                    h[l],
                    [y[i][l], y[half + i][l], f[half + i][l]],
                    [at(0), at(1), at(2)],
                );
                for p in 0..POLYNOMIAL_WIDTH {
                    scratch.coefficients[p][i][l] = position[p];
                    scratch.coefficients[p][half + i][l] = velocity[p];
                }
            }
        }
    }
}

/// [`Stages::stage`] of every lane.
#[allow(clippy::too_many_arguments)] // one stage's inputs
#[inline(always)]
fn lane_stage<const N: usize, const L: usize, const T: usize, LS: LaneSystem<N, L>>(
    system: &LS,
    t: &[f64; L],
    h: &[f64; L],
    y: &[[f64; L]; N],
    index: usize,
    row: &[(usize, f64); T],
    state: &mut [[f64; L]; N],
    k: &mut [[[f64; L]; N]; STAGES],
) {
    let half = N / 2;
    let ch: [f64; L] = std::array::from_fn(|l| C[index] * h[l]);
    let h2: [f64; L] = std::array::from_fn(|l| h[l] * h[l]);
    for i in 0..half {
        // Each component's sum adds its terms in the row's order, as the scalar stage does.
        let mut sum = [0.0; L];
        for &(j, a) in row {
            for l in 0..L {
                sum[l] += a * k[j][half + i][l];
            }
        }
        for l in 0..L {
            state[i][l] = y[i][l] + ch[l] * y[half + i][l] + h2[l] * sum[l];
        }
    }
    let t_stage: [f64; L] = std::array::from_fn(|l| t[l] + C[index] * h[l]);
    system.rhs_lanes(&t_stage, state, &mut k[index]);
}

/// One component's column of the interpolant's coefficients (powers of `theta` 0 to 11) for
/// the position and for the velocity, over a step of length `h` from `start = [q, v, a]`
/// (position, velocity, acceleration) through `inner`, the same at a third, two thirds and
/// the whole of the step: a Taylor part `q + theta h v + theta^2 h^2 a / 2` and the
/// published combinations of the residuals of `q`, `h v` and `h^2 a` after it.
#[inline(always)]
fn interpolant_columns(
    h: f64,
    start: [f64; 3],
    inner: [[f64; 3]; 3],
) -> ([f64; POLYNOMIAL_WIDTH], [f64; POLYNOMIAL_WIDTH]) {
    let (q0, v0, a0) = (start[0], h * start[1], h * h * start[2]);
    // The residuals of q, q' and q'' (derivatives in theta) at theta = 1/3, 2/3, 1 after the
    // Taylor part q0 + theta v0 + theta^2 a0 / 2.
    let mut residual = [0.0; 9];
    for (n, (theta, [q, v, a])) in [1.0 / 3.0, 2.0 / 3.0, 1.0]
        .into_iter()
        .zip(inner)
        .enumerate()
    {
        residual[3 * n] = q - q0 - theta * (v0 + 0.5 * theta * a0);
        residual[3 * n + 1] = h * v - v0 - theta * a0;
        residual[3 * n + 2] = h * h * a - a0;
    }
    let mut position = [0.0; POLYNOMIAL_WIDTH];
    let mut velocity = [0.0; POLYNOMIAL_WIDTH];
    position[0] = q0;
    position[1] = v0;
    position[2] = 0.5 * a0;
    velocity[0] = start[1];
    velocity[1] = h * start[2];
    for (m, row) in INTERPOLANT.iter().enumerate() {
        let power = m + 3;
        let coefficient = accurate_dot(row, &residual);
        position[power] = coefficient;
        // v = (1/h) dq/dtheta.
        velocity[power - 1] = power as f64 * coefficient / h;
    }
    (position, velocity)
}

/// `sum_k w_k r_k`, nearly correctly rounded (Ogita, Rump and Oishi's compensated dot
/// product with Dekker's exact products): the interpolant's weights reach 2e6 while the
/// coefficients they make are small, so a plain sum would lose six digits to rounding. The
/// weights are exact in binary (multiples of 1/16), so this is the only rounding left.
#[inline(always)]
fn accurate_dot(weights: &[f64; 9], residuals: &[f64; 9]) -> f64 {
    /// Dekker's split of `a` into two halves of 26 bits.
    fn split(a: f64) -> (f64, f64) {
        let c = 134_217_729.0 * a;
        let high = c - (c - a);
        (high, a - high)
    }
    let (mut sum, mut compensation) = (0.0_f64, 0.0_f64);
    for (&w, &r) in weights.iter().zip(residuals) {
        let product = w * r;
        let ((w_high, w_low), (r_high, r_low)) = (split(w), split(r));
        let product_error =
            ((w_high * r_high - product) + w_high * r_low + w_low * r_high) + w_low * r_low;
        let new_sum = sum + product;
        let virtual_sum = new_sum - sum;
        let sum_error = (sum - (new_sum - virtual_sum)) + (product - virtual_sum);
        sum = new_sum;
        // Near overflow the split is not finite: the plain sum is what is left.
        let error = product_error + sum_error;
        if error.is_finite() {
            compensation += error;
        }
    }
    sum + compensation
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quadrature order conditions of a Nyström pair, which the published coefficients
    /// meet exactly: `sum_j A[i][j] = C[i]^2 / 2` (every stage's position exact to second
    /// order), `sum_i B[i] C[i]^m = 1/((m+1)(m+2))` for `m` up to 10 and
    /// `sum_i BP[i] C[i]^m = 1/(m+1)` up to 11 (order 12), and the embedded solution's up to
    /// 8 and 9 (order 10); and the embedded solution fails them at the next power (so that the
    /// estimate is of order 11, not smaller).
    #[test]
    fn coefficients_meet_the_quadrature_conditions() {
        let tolerance: f64 = 2e-15;
        for (i, row) in A.iter().enumerate() {
            // Each sum rounds at up to 16 terms, some of them of size 10.
            let sum: f64 = row.iter().sum();
            let size: f64 = row.iter().map(|a| a.abs()).sum();
            let rounding = 16.0 * f64::EPSILON * size.max(1.0);
            assert!((sum - C[i] * C[i] / 2.0).abs() < rounding, "row {i}");
            assert!(row[i..].iter().all(|&a| a == 0.0), "row {i} is explicit");
        }
        let moment = |weights: &[f64; STAGES], m: i32| -> f64 {
            weights.iter().zip(&C).map(|(w, c)| w * c.powi(m)).sum()
        };
        let size: f64 = B.iter().chain(&BP).map(|w| w.abs()).sum();
        let tolerance = tolerance.max(16.0 * f64::EPSILON * size);
        let lower = |full: &[f64; STAGES], difference: &[f64; STAGES]| -> [f64; STAGES] {
            std::array::from_fn(|i| full[i] - difference[i])
        };
        let (b_low, bp_low) = (lower(&B, &BT), lower(&BP, &BPT));
        for m in 0..=10 {
            let exact = 1.0 / f64::from((m + 1) * (m + 2));
            assert!((moment(&B, m) - exact).abs() < tolerance, "B, power {m}");
            if m <= 8 {
                assert!(
                    (moment(&b_low, m) - exact).abs() < tolerance,
                    "embedded B, {m}"
                );
            }
        }
        assert!((moment(&b_low, 9) - 1.0 / 110.0).abs() > 1e-8);
        for m in 0..=11 {
            let exact = 1.0 / f64::from(m + 1);
            assert!((moment(&BP, m) - exact).abs() < tolerance, "BP, power {m}");
            if m <= 9 {
                assert!(
                    (moment(&bp_low, m) - exact).abs() < tolerance,
                    "embedded BP, {m}"
                );
            }
        }
        assert!((moment(&bp_low, 10) - 1.0 / 11.0).abs() > 1e-8);
    }

    /// The sparse rows the steps use are the published rows without their zeros.
    #[test]
    fn sparse_rows_are_the_rows_of_a() {
        let rows: [&[(usize, f64)]; 16] = [
            &ROW1, &ROW2, &ROW3, &ROW4, &ROW5, &ROW6, &ROW7, &ROW8, &ROW9, &ROW10, &ROW11, &ROW12,
            &ROW13, &ROW14, &ROW15, &ROW16,
        ];
        for (i, row) in rows.iter().enumerate() {
            let stage = i + 1;
            let mut dense = [0.0; STAGES];
            for &(j, a) in *row {
                assert!(j < stage && a != 0.0, "row {stage}");
                dense[j] = a;
            }
            assert_eq!(dense, A[stage], "row {stage}");
        }
    }

    /// The interpolant's matrix inverts its conditions: for every power from 3 to 11, the
    /// residuals of `theta^m` give back that monomial.
    #[test]
    fn interpolant_matrix_reproduces_monomials() {
        for power in 3..=11 {
            let p = power as i32;
            let mut residual = [0.0; 9];
            for (n, theta) in [1.0 / 3.0, 2.0 / 3.0, 1.0_f64].into_iter().enumerate() {
                residual[3 * n] = theta.powi(p);
                residual[3 * n + 1] = f64::from(p) * theta.powi(p - 1);
                residual[3 * n + 2] = f64::from(p * (p - 1)) * theta.powi(p - 2);
            }
            for (m, row) in INTERPOLANT.iter().enumerate() {
                let coefficient = accurate_dot(row, &residual);
                let expected = if m + 3 == power { 1.0 } else { 0.0 };
                assert!(
                    (coefficient - expected).abs() < 1e-8,
                    "power {power}, coefficient {}: {coefficient}",
                    m + 3
                );
            }
        }
    }
}
