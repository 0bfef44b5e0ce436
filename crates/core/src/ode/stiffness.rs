//! Stiffness detection after Hairer's `dopri5.f` and `dop853.f`: whether the steps of an
//! explicit Runge–Kutta method are limited by its stability rather than by its accuracy.

/// Hairer's test for stiffness, as `dopri5.f` and `dop853.f` make it after accepted steps
/// (E. Hairer, the codes as shipped in scipy, `scipy/integrate/dop/dopri5.f` and
/// `scipy/integrate/dop/dop853.f`, "STIFFNESS DETECTION"; Hairer and Wanner, Solving ODEs II,
/// IV.2): two stages at the same time `t + h`, at the states `Y` and `y_new` (Dopri5's sixth
/// stage and the new state, DOP853's twelfth and the new state), differ by `dy = y_new - Y`
/// and `df = f(y_new) - f(Y)`, which is `J dy` for the Jacobian `J`, so that
/// `|h| ||df|| / ||dy||` estimates `|h lambda|` for the eigenvalue `lambda` that dominates the
/// difference. The test runs on every 1000th accepted step (Hairer's default `NSTIFF`; every
/// 100th here, [`TEST_INTERVAL`]), and on every accepted step once a test has found
/// `|h lambda|` beyond the limit: 15 such steps (6 steps below the limit in a row reset the
/// count) and the problem is stiff from the start of the 15th.
///
/// Two changes, each for a case Hairer's codes miss:
/// - The estimate. `||J dy|| / ||dy||` is `|lambda|` when `dy` lies along a real
///   eigenvector, but an oscillation has none: in its plane the ratio depends on the
///   direction of `dy` and on the units of the components, and on the satellite's stiff link
///   at rest (447 rad/s, where `dy` is the forced response, not the oscillation) it read 0.41
///   of `h w` with the error scales as weights and 0.4 to 2e5 times it in the model's units.
///   `J^2 dy` is `lambda^2 dy` for a real eigenvalue and `-(w^2) dy` in the plane of an
///   oscillation of rate `w` with light damping, whatever the direction and the units: the
///   test takes `|h| sqrt(||J^2 dy|| / ||dy||)`, with `J^2 dy = J df` from one more
///   evaluation of `f`, at `y_new` moved along `df` as far as `dy` reaches (norms weighted by
///   the step's error scales).
/// - The limit ([`limit`]): Hairer's limits are the stability regions' radii on the negative
///   real axis (3.25 for Dopri5, 6.1 for DOP853), where a friction's decay sits; a lightly
///   damped oscillation (a stiff spring) sits at their radius on the imaginary axis, h w =
///   1.0 for Dopri5 (a third of 3.25) and 5.96 for DOP853.
///
/// And unlike Hairer's codes, which stop there (`IDID = -4`) unless asked to go on, the
/// integration goes on to its end and the solution records the time; the test stops there
/// (only the first time is kept). It costs one evaluation of `f` per test: one per 100
/// accepted steps, and one per step in a run of stiff ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Stiffness {
    /// `|h lambda|` beyond which a step counts as stiff.
    limit: f64,
    /// Steps found stiff since the last reset (Hairer's `IASTI`).
    stiff_steps: u32,
    /// Steps found not stiff in a row (Hairer's `NONSTI`).
    non_stiff_steps: u32,
    /// The start of the step at which the problem was first found stiff.
    detected: Option<f64>,
}

/// The limit of `|h lambda|` for a method whose stability region meets the imaginary axis at
/// `imaginary`, where Hairer takes `hairer` on the negative real axis: the smaller of
/// Hairer's limit and 0.9 of the imaginary radius (the steps of a lightly damped oscillation
/// sit at the radius itself: h w = 1.00 on average for Dopri5 with a stiff link at rest,
/// where its radius is 0.997; an estimate exact for such a pair needs a margin below it).
pub(crate) const fn limit(hairer: f64, imaginary: f64) -> f64 {
    let oscillation = 0.9 * imaginary;
    if oscillation < hairer {
        oscillation
    } else {
        hairer
    }
}

/// Accepted steps between two tests while none is stiff: Hairer's default `NSTIFF` is 1000,
/// which never tests a run of a few hundred steps (DOP853 at its limit on a strong friction,
/// 640 steps, rang at a hundred times its tolerance unflagged); a test costs one evaluation,
/// a thousandth of DOP853's per 100 steps.
pub(crate) const TEST_INTERVAL: usize = 100;
/// Stiff steps (with at most 5 others in a row between them) that make a problem stiff.
const STIFF_STEPS: u32 = 15;
/// Steps that are not stiff, in a row, that reset the count of stiff ones.
const RESET_STEPS: u32 = 6;

impl Stiffness {
    /// The test of a method whose limit of `|h lambda|` is `limit` ([`limit`]).
    pub(crate) const fn new(limit: f64) -> Self {
        Self {
            limit,
            stiff_steps: 0,
            non_stiff_steps: 0,
            detected: None,
        }
    }

    /// Whether the accepted step of index `index` (the steps accepted before it) is tested:
    /// never again once the problem was found stiff (only the first time is recorded).
    #[inline(always)]
    pub(crate) fn due(&self, index: usize) -> bool {
        self.detected.is_none()
            && (self.stiff_steps > 0 || (index + 1).is_multiple_of(TEST_INTERVAL))
    }

    /// Counts the accepted step from `t` of estimate `h_lambda` (`|h lambda|`; NaN, for
    /// differences that vanish, counts as not stiff).
    pub(crate) fn count(&mut self, t: f64, h_lambda: f64) {
        if h_lambda > self.limit {
            self.non_stiff_steps = 0;
            self.stiff_steps += 1;
            if self.stiff_steps == STIFF_STEPS && self.detected.is_none() {
                self.detected = Some(t);
            }
        } else {
            self.non_stiff_steps += 1;
            if self.non_stiff_steps == RESET_STEPS {
                self.stiff_steps = 0;
            }
        }
    }

    /// The start of the step at which the problem was first found stiff, if it was.
    pub(crate) fn detected(&self) -> Option<f64> {
        self.detected
    }
}

/// The weighted norm `sqrt(sum (v_i / scale_i)^2)` (see [`weighted`] for a zero scale).
fn norm<const N: usize>(v: &[f64; N], scales: &[f64; N]) -> f64 {
    v.iter()
        .zip(scales)
        .map(|(&v, &s)| weighted(v, s).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The test's estimate of `|h lambda|` for a step `h` that ended at `y_new`, with
/// `f_new = f(y_new)`, from the stage differences `dy` and `df = J dy` and the error scales
/// `scales` at `y_new`: `|h| sqrt(||J df|| / ||dy||)`, `J df` from one more evaluation of
/// `f`, at `y_new + e df` with `||e df|| = ||dy||` (`rhs` evaluates `f` at a state). NaN for
/// a `dy` that vanishes, 0 for a `df` that does.
pub(crate) fn h_lambda<const N: usize>(
    h: f64,
    (y_new, f_new): (&[f64; N], &[f64; N]),
    (dy, df): (&[f64; N], &[f64; N]),
    scales: &[f64; N],
    mut rhs: impl FnMut(&[f64; N], &mut [f64; N]),
) -> f64 {
    let (size, slope) = (norm(dy, scales), norm(df, scales));
    if !(size > 0.0 && size.is_finite()) {
        return f64::NAN;
    }
    if slope == 0.0 {
        return 0.0;
    }
    let e = size / slope;
    let moved: [f64; N] = std::array::from_fn(|i| y_new[i] + e * df[i]);
    let mut f_moved = [0.0; N];
    rhs(&moved, &mut f_moved);
    let j_df: [f64; N] = std::array::from_fn(|i| (f_moved[i] - f_new[i]) / e);
    h.abs() * (norm(&j_df, scales) / size).sqrt()
}

use super::driver::weighted;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifteen_stiff_steps_in_a_row_make_a_problem_stiff_from_the_fifteenth() {
        let mut test = Stiffness::new(3.25);
        assert!(!test.due(0));
        assert!(test.due(TEST_INTERVAL - 1));
        for i in 0..14 {
            test.count(f64::from(i), 4.0);
            assert!(test.due(1), "tested on every step once one is stiff");
        }
        assert_eq!(test.detected(), None);
        test.count(14.0, 4.0);
        assert_eq!(test.detected(), Some(14.0));
        // Later stiff steps keep the first time, and no step is tested after it.
        for i in 15..40 {
            test.count(f64::from(i), 4.0);
        }
        assert_eq!(test.detected(), Some(14.0));
        assert!(!test.due(1) && !test.due(TEST_INTERVAL - 1));
    }

    #[test]
    fn six_steps_below_the_limit_in_a_row_reset_the_count() {
        let mut test = Stiffness::new(6.1);
        for round in 0..10 {
            for i in 0..10 {
                test.count(f64::from(round * 20 + i), 7.0);
            }
            // Five below the limit keep the count, the sixth resets it.
            for i in 10..16 {
                test.count(f64::from(round * 20 + i), 1.0);
            }
            assert!(!test.due(1), "round {round}");
        }
        assert_eq!(test.detected(), None);
        // A coincidence of the two states (NaN) is not stiff.
        test.count(0.0, f64::NAN);
        assert!(!test.due(1));
        // Up to five steps below the limit between stiff ones do not reset it.
        for i in 0..14 {
            test.count(f64::from(i), 7.0);
            if i % 2 == 0 {
                test.count(f64::from(i), 1.0);
            }
        }
        assert_eq!(test.detected(), None);
        test.count(99.0, 7.0);
        assert_eq!(test.detected(), Some(99.0));
    }

    #[test]
    fn the_estimate_is_the_oscillations_rate_whatever_the_direction_and_the_units() {
        // x' = v, v' = -w^2 x - c v, weighted as the satellite's separation is: a position's
        // scale 2000 times its velocity's (m against m/s at rtol 1e-9).
        let (w, c) = (447.0, 0.5);
        let scales = [4e-9, 2e-12];
        let f = |y: &[f64; 2], dydt: &mut [f64; 2]| *dydt = [y[1], -w * w * y[0] - c * y[1]];
        let y_new = [2.0, 1e-3];
        let mut f_new = [0.0; 2];
        f(&y_new, &mut f_new);
        // |lambda| = w exactly for this pair: -c/2 +- i sqrt(w^2 - c^2 / 4).
        for direction in [0.0, 0.3, 1.0, std::f64::consts::FRAC_PI_2, 2.0, 3.0] {
            let dy = [1e-12 * f64::cos(direction), 1e-9 * f64::sin(direction)];
            let mut df = [0.0; 2];
            f(&dy, &mut df); // linear: f(dy) = J dy
            let estimate = h_lambda(1.0, (&y_new, &f_new), (&dy, &df), &scales, f);
            // c / (2 w) = 6e-4 from the pair's own J^2 = -w^2 - c J, and the rounding of the
            // move (4.4e-16 of 2 m against a move of 1e-12 m).
            assert!(
                (estimate / w - 1.0).abs() < 2e-3,
                "direction {direction}: {estimate} vs {w}"
            );
        }
        // A real eigenvalue: 2 * 0.075, as Hairer's ratio would give.
        let decay = |y: &[f64; 2], dydt: &mut [f64; 2]| *dydt = [-0.075 * y[0], -1e-4 * y[1]];
        let dy = [1e-9, 0.0];
        let df = [-0.075e-9, 0.0];
        let mut f_new = [0.0; 2];
        decay(&y_new, &mut f_new);
        let estimate = h_lambda(-2.0, (&y_new, &f_new), (&dy, &df), &scales, decay);
        // The move of y_new = 2 by e df = 1e-9 is rounded to 1e-7 of itself (an ulp of 2 is
        // 4.4e-16), the estimate, a square root, to half that.
        assert!((estimate / 0.15 - 1.0).abs() < 1e-6, "{estimate}");
        let none = |_: &[f64; 2], _: &mut [f64; 2]| {};
        assert!(h_lambda(1.0, (&y_new, &f_new), (&[0.0; 2], &df), &scales, none).is_nan());
        assert_eq!(
            h_lambda(1.0, (&y_new, &f_new), (&dy, &[0.0; 2]), &scales, none),
            0.0
        );
    }
}

#[cfg(test)]
mod tests_of_the_radii {
    use crate::ode::{AdaptiveOptions, Dop853, Dopri5, Integrator, OdeSystem, Output};

    /// `y' = w (-y_1, y_0)`: `h lambda = +-i w` for a step of 1.
    struct Rotation(f64);
    impl OdeSystem<2> for Rotation {
        fn rhs(&self, _t: f64, y: &[f64; 2], d: &mut [f64; 2]) {
            *d = [-self.0 * y[1], self.0 * y[0]];
        }
    }

    /// `y' = -x y`: `h lambda = -x` for a step of 1.
    struct Decay(f64);
    impl OdeSystem<2> for Decay {
        fn rhs(&self, _t: f64, y: &[f64; 2], d: &mut [f64; 2]) {
            *d = [-self.0 * y[0], -self.0 * y[1]];
        }
    }

    /// `|R(h lambda)|`: the amplification of one step of 1 (tolerances that accept it).
    fn growth<I: Integrator<2>>(method: &I, system: &impl OdeSystem<2>) -> f64 {
        let s = method
            .solve(system, (0.0, 1.0), [1.0, 0.0], &Output::Steps, &[])
            .unwrap();
        assert_eq!(s.stats.accepted_steps, 1);
        s.y_final[0].hypot(s.y_final[1])
    }

    /// Where `growth` crosses 1 in `(lo, hi)`, by bisection.
    fn crossing(growth: impl Fn(f64) -> f64, (mut lo, mut hi): (f64, f64)) -> f64 {
        assert!(growth(lo) < 1.0 && growth(hi) > 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if growth(mid) > 1.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    }

    #[test]
    fn the_radii_are_those_of_the_methods_stability_regions() {
        let options = AdaptiveOptions::with_tolerances(1.0, 1e300).with_first_step(1.0);
        let dopri5 = Dopri5::new(options.clone());
        let dop853 = Dop853::new(options);
        for (name, measured, constant) in [
            (
                "dopri5 imaginary",
                crossing(|w| growth(&dopri5, &Rotation(w)), (0.5, 2.0)),
                crate::ode::dopri5::IMAGINARY_RADIUS,
            ),
            (
                "dopri5 real",
                crossing(|x| growth(&dopri5, &Decay(x)), (2.0, 4.0)),
                crate::ode::dopri5::REAL_RADIUS,
            ),
            (
                "dop853 imaginary",
                crossing(|w| growth(&dop853, &Rotation(w)), (5.0, 6.2)),
                crate::ode::dop853::IMAGINARY_RADIUS,
            ),
            (
                "dop853 real",
                crossing(|x| growth(&dop853, &Decay(x)), (5.0, 7.0)),
                crate::ode::dop853::REAL_RADIUS,
            ),
        ] {
            // The constants carry five digits.
            assert!(
                (measured - constant).abs() < 1e-5,
                "{name}: {measured} vs {constant}"
            );
        }
        // Below the imaginary radius the methods damp an undamped oscillation (the regions
        // contain the imaginary axis up to there), just beyond it they amplify it.
        assert!(growth(&dopri5, &Rotation(0.9)) < 1.0);
        assert!(growth(&dop853, &Rotation(5.5)) < 1.0);
    }
}
