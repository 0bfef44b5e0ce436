//! Settings shared by the integrators, and their validation.

use crate::error::{Error, Result};

/// An error tolerance: one value for every component, or one per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance<const N: usize> {
    /// The same tolerance for every component.
    Scalar(f64),
    /// A tolerance for each component, in the system's units.
    PerComponent([f64; N]),
}

impl<const N: usize> Tolerance<N> {
    /// The tolerance of every component.
    pub fn components(&self) -> [f64; N] {
        match *self {
            Tolerance::Scalar(v) => [v; N],
            Tolerance::PerComponent(v) => v,
        }
    }
}

impl<const N: usize> From<f64> for Tolerance<N> {
    fn from(value: f64) -> Self {
        Tolerance::Scalar(value)
    }
}

impl<const N: usize> From<[f64; N]> for Tolerance<N> {
    fn from(value: [f64; N]) -> Self {
        Tolerance::PerComponent(value)
    }
}

/// Tolerances on differences of pairs of components, `y[i] - y[j]`, which the adaptive
/// methods control beside the components themselves ([`AdaptiveOptions::differences`]).
///
/// Two bodies integrated in absolute coordinates are the case: their separation is a tiny
/// part of either position (a 2 m satellite at 7000 km is 3e-7 of it), so its error is
/// invisible to a norm weighted by the positions' tolerances, `rtol |r|`. A step then meets
/// the tolerances only if the RMS norm of the differences' errors, each over
/// `atol + rtol max(|y_i - y_j|, |y_new_i - y_new_j|)`, is at most 1 too (the error the step
/// control sees is the larger of the two norms).
///
/// ```
/// use springsat::ode::DifferenceTolerance;
///
/// // The difference of components 0 and 1 to 1e-9 of itself, at least 1e-12.
/// let differences = DifferenceTolerance::<4>::new(&[((0, 1), 1e-9, 1e-12)])?;
/// assert_eq!(differences.pairs().count(), 1);
/// # Ok::<(), springsat::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DifferenceTolerance<const N: usize> {
    count: usize,
    pairs: [(usize, usize); N],
    rtol: [f64; N],
    atol: [f64; N],
}

impl<const N: usize> Default for DifferenceTolerance<N> {
    /// No difference controlled.
    fn default() -> Self {
        Self::NONE
    }
}

impl<const N: usize> DifferenceTolerance<N> {
    /// No difference controlled.
    pub const NONE: Self = Self {
        count: 0,
        pairs: [(0, 0); N],
        rtol: [0.0; N],
        atol: [0.0; N],
    };

    /// The differences `y[i] - y[j]` of the pairs `(i, j)`, each with its relative tolerance
    /// (dimensionless) and absolute tolerance (the components' units).
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming `differences` for more than `N` pairs, a component
    /// index not below `N`, a pair of one component, an `rtol` below machine epsilon or not
    /// finite, an `atol` negative or not finite.
    pub fn new(pairs: &[((usize, usize), f64, f64)]) -> Result<Self> {
        let refuse = |rule: String| {
            Err(Error::InvalidSetting {
                name: "differences",
                rule,
            })
        };
        if pairs.len() > N {
            return refuse(format!(
                "at most {N} pairs (the dimension); got {}",
                pairs.len()
            ));
        }
        let mut tolerance = Self::NONE;
        for (k, &((i, j), rtol, atol)) in pairs.iter().enumerate() {
            if i >= N || j >= N || i == j {
                return refuse(format!(
                    "pair {k} must name two different components below {N}; got ({i}, {j})"
                ));
            }
            if !(rtol.is_finite() && rtol >= f64::EPSILON) {
                return refuse(format!(
                    "the rtol of pair {k} must be finite and at least machine epsilon 2.2e-16; \
                     got {rtol:e}"
                ));
            }
            if !(atol.is_finite() && atol >= 0.0) {
                return refuse(format!(
                    "the atol of pair {k} must be finite and not negative; got {atol:e}"
                ));
            }
            tolerance.pairs[k] = (i, j);
            tolerance.rtol[k] = rtol;
            tolerance.atol[k] = atol;
        }
        tolerance.count = pairs.len();
        Ok(tolerance)
    }

    /// The pairs `(i, j)` with their `rtol` and `atol`, in the order given.
    pub fn pairs(&self) -> impl Iterator<Item = ((usize, usize), f64, f64)> + '_ {
        (0..self.count).map(|k| (self.pairs[k], self.rtol[k], self.atol[k]))
    }

    /// Whether no difference is controlled.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The number of pairs.
    pub(crate) fn len(&self) -> usize {
        self.count
    }

    /// Pair `k`'s components.
    #[inline(always)]
    pub(crate) fn pair(&self, k: usize) -> (usize, usize) {
        self.pairs[k]
    }

    /// The scale of pair `k`'s error over a step from `y` to `y_new`:
    /// `atol + rtol max(|y_i - y_j|, |y_new_i - y_new_j|)`.
    #[inline(always)]
    pub(crate) fn scale(&self, k: usize, y: &[f64; N], y_new: &[f64; N]) -> f64 {
        let (i, j) = self.pairs[k];
        self.atol[k] + self.rtol[k] * (y[i] - y[j]).abs().max((y_new[i] - y_new[j]).abs())
    }
}

/// Which states a solution records.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Output {
    /// The start and every accepted step (the end of the span, or the terminal event, last).
    #[default]
    Steps,
    /// Only these times, reached by the dense output of each step, so that the grid never
    /// changes the steps taken. They must lie in the span and be strictly monotonic in the
    /// direction of integration.
    Times(Vec<f64>),
}

/// The proportional-integral step-size controller of the adaptive methods.
///
/// After a step with error norm `err` (1 is the tolerance) following one with `err_old`, the
/// next step is `h * safety * err^(-alpha) * err_old^beta`, the factor clamped to
/// `[min_factor, max_factor]`; after a rejection it never grows. Built by
/// [`PiController::for_order`], then changed by setting its public fields (a struct literal
/// cannot build it outside this crate, so that later fields are no breaking change).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PiController {
    /// Exponent of the current error.
    pub alpha: f64,
    /// Exponent of the previous error (0 gives the classic controller).
    pub beta: f64,
    /// Safety factor below 1.
    pub safety: f64,
    /// Least factor by which one step may shrink the next.
    pub min_factor: f64,
    /// Greatest factor by which one step may grow the next.
    pub max_factor: f64,
}

impl PiController {
    /// Gains for a method whose error estimate is of order `order` (5 for Dopri5's pair: the
    /// estimate behaves as `h^5`): `beta = 0.04`, `alpha = 1/order - 0.75 beta`, as Hairer,
    /// Nørsett and Wanner recommend for the Dormand–Prince pair.
    pub fn for_order(order: u32) -> Self {
        let beta = 0.04;
        Self {
            alpha: 1.0 / f64::from(order) - 0.75 * beta,
            beta,
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 10.0,
        }
    }

    /// The factor for the next step after an accepted one.
    pub(crate) fn accepted_factor(&self, err: f64, err_old: f64, after_rejection: bool) -> f64 {
        let factor = if err == 0.0 {
            self.max_factor
        } else {
            let integral = if self.beta == 0.0 {
                1.0
            } else {
                err_old.powf(self.beta)
            };
            self.safety * integral / root(err, self.alpha)
        };
        let upper = if after_rejection {
            1.0
        } else {
            self.max_factor
        };
        factor.clamp(self.min_factor, upper)
    }

    /// The factor for the retry after a rejected step (`err > 1` or not finite).
    pub(crate) fn rejected_factor(&self, err: f64) -> f64 {
        if !err.is_finite() {
            return self.min_factor;
        }
        (self.safety / root(err, self.alpha)).clamp(self.min_factor, 1.0)
    }

    fn validate(&self) -> Result<()> {
        let ok = self.alpha.is_finite()
            && self.alpha > 0.0
            && self.beta.is_finite()
            && self.beta >= 0.0
            && self.safety > 0.0
            && self.safety <= 1.0
            && self.min_factor > 0.0
            && self.min_factor < 1.0
            && self.max_factor.is_finite()
            && self.max_factor > 1.0;
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidSetting {
                name: "controller",
                rule: format!(
                    "needs alpha > 0, beta >= 0, 0 < safety <= 1, 0 < min_factor < 1 < max_factor, all finite; got {self:?}"
                ),
            })
        }
    }
}

/// `x^alpha`, by three square roots when `alpha = 1/8` (DOP853's exponent): `powf` is a
/// few percent of a whole step's cost.
#[inline]
fn root(x: f64, alpha: f64) -> f64 {
    if alpha == 0.125 {
        x.sqrt().sqrt().sqrt()
    } else {
        x.powf(alpha)
    }
}

/// Settings of the adaptive methods ([`super::Dopri5`], [`super::Dop853`]).
///
/// Built from [`AdaptiveOptions::default`] or [`AdaptiveOptions::with_tolerances`], then
/// changed by setting its public fields or by the chained `with_*` setters (a struct literal
/// cannot build it outside this crate, so that later fields are no breaking change):
///
/// ```
/// use springsat::ode::AdaptiveOptions;
///
/// let options = AdaptiveOptions::<2>::with_tolerances(1e-10, 1e-12).with_max_steps(500);
/// assert_eq!(options.max_steps, 500);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AdaptiveOptions<const N: usize> {
    /// Relative tolerance (dimensionless), at least machine epsilon.
    pub rtol: Tolerance<N>,
    /// Absolute tolerance, in each component's units; zero is allowed where `rtol` suffices.
    pub atol: Tolerance<N>,
    /// The first step's length (time units); `None` chooses it from the problem.
    pub first_step: Option<f64>,
    /// The longest step allowed (time units); `None` is no limit.
    pub max_step: Option<f64>,
    /// The most steps (accepted ones) before the integration stops with a failure.
    pub max_steps: usize,
    /// Whether the solution carries a [`super::DenseSolution`] over the whole span.
    pub dense: bool,
    /// The step-size controller; `None` takes the method's own gains.
    pub controller: Option<PiController>,
    /// Differences of components controlled beside the components ([`DifferenceTolerance`]);
    /// none by default.
    pub differences: DifferenceTolerance<N>,
}

impl<const N: usize> Default for AdaptiveOptions<N> {
    /// `rtol = 1e-6`, `atol = 1e-9`, automatic first step, no step limit, a million steps.
    fn default() -> Self {
        Self {
            rtol: Tolerance::Scalar(1e-6),
            atol: Tolerance::Scalar(1e-9),
            first_step: None,
            max_step: None,
            max_steps: 1_000_000,
            dense: false,
            controller: None,
            differences: DifferenceTolerance::NONE,
        }
    }
}

impl<const N: usize> AdaptiveOptions<N> {
    /// These options with the tolerances `rtol` and `atol`.
    pub fn with_tolerances(rtol: impl Into<Tolerance<N>>, atol: impl Into<Tolerance<N>>) -> Self {
        Self {
            rtol: rtol.into(),
            atol: atol.into(),
            ..Self::default()
        }
    }

    /// These options with the relative tolerance, [`AdaptiveOptions::rtol`].
    #[must_use]
    pub fn with_rtol(mut self, rtol: impl Into<Tolerance<N>>) -> Self {
        self.rtol = rtol.into();
        self
    }

    /// These options with the absolute tolerance, [`AdaptiveOptions::atol`].
    #[must_use]
    pub fn with_atol(mut self, atol: impl Into<Tolerance<N>>) -> Self {
        self.atol = atol.into();
        self
    }

    /// These options with the first step, [`AdaptiveOptions::first_step`] (a value or `None`).
    #[must_use]
    pub fn with_first_step(mut self, first_step: impl Into<Option<f64>>) -> Self {
        self.first_step = first_step.into();
        self
    }

    /// These options with the longest step, [`AdaptiveOptions::max_step`] (a value or `None`).
    #[must_use]
    pub fn with_max_step(mut self, max_step: impl Into<Option<f64>>) -> Self {
        self.max_step = max_step.into();
        self
    }

    /// These options with the step limit, [`AdaptiveOptions::max_steps`].
    #[must_use]
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// These options with dense output or none, [`AdaptiveOptions::dense`].
    #[must_use]
    pub fn with_dense(mut self, dense: bool) -> Self {
        self.dense = dense;
        self
    }

    /// These options with the step-size controller, [`AdaptiveOptions::controller`] (a value or
    /// `None`).
    #[must_use]
    pub fn with_controller(mut self, controller: impl Into<Option<PiController>>) -> Self {
        self.controller = controller.into();
        self
    }

    /// These options with the differences controlled, [`AdaptiveOptions::differences`].
    #[must_use]
    pub fn with_differences(mut self, differences: DifferenceTolerance<N>) -> Self {
        self.differences = differences;
        self
    }

    /// Checks every setting and returns the tolerances per component.
    pub(crate) fn validated(&self, span: f64) -> Result<([f64; N], [f64; N])> {
        let rtol = self.rtol.components();
        let atol = self.atol.components();
        for (i, &r) in rtol.iter().enumerate() {
            if !(r.is_finite() && r >= f64::EPSILON) {
                return Err(Error::InvalidSetting {
                    name: "rtol",
                    rule: format!(
                        "must be finite and at least machine epsilon 2.2e-16; component {i} is {r:e}"
                    ),
                });
            }
        }
        for (i, &a) in atol.iter().enumerate() {
            if !(a.is_finite() && a >= 0.0) {
                return Err(Error::InvalidSetting {
                    name: "atol",
                    rule: format!("must be finite and not negative; component {i} is {a:e}"),
                });
            }
        }
        if let Some(h) = self.first_step
            && !(h.is_finite() && h != 0.0 && h.abs() <= span.abs())
        {
            return Err(Error::InvalidSetting {
                name: "first_step",
                rule: format!(
                    "must be finite, not zero and no longer than the span {:e}; got {h:e}",
                    span.abs()
                ),
            });
        }
        if let Some(h) = self.max_step
            && (h.is_nan() || h <= 0.0)
        {
            return Err(Error::InvalidSetting {
                name: "max_step",
                rule: format!("must be positive; got {h:e}"),
            });
        }
        check_max_steps(self.max_steps)?;
        if let Some(c) = &self.controller {
            c.validate()?;
        }
        Ok((rtol, atol))
    }
}

pub(crate) fn check_max_steps(max_steps: usize) -> Result<()> {
    if max_steps == 0 {
        return Err(Error::InvalidSetting {
            name: "max_steps",
            rule: "must be at least 1".into(),
        });
    }
    Ok(())
}

/// Checks the span, the output grid and the initial state, finite and inside `system`'s
/// domain: what every integrator checks before its first step.
pub(crate) fn validate_start<const N: usize, S: super::OdeSystem<N> + ?Sized>(
    system: &S,
    t_span: (f64, f64),
    y0: &[f64; N],
    output: &Output,
) -> Result<()> {
    validate_problem(t_span, y0, output)?;
    system
        .check_state(t_span.0, y0)
        .map_err(|reason| Error::InvalidState {
            name: "y0".into(),
            rule: reason,
        })
}

/// Checks the span, the initial state and the output grid that every integrator takes.
pub(crate) fn validate_problem<const N: usize>(
    t_span: (f64, f64),
    y0: &[f64; N],
    output: &Output,
) -> Result<()> {
    let (t0, t1) = t_span;
    if !(t0.is_finite() && t1.is_finite()) {
        return Err(Error::InvalidSetting {
            name: "t_span",
            rule: format!("both ends must be finite; got ({t0:e}, {t1:e})"),
        });
    }
    if t0 == t1 {
        return Err(Error::InvalidSetting {
            name: "t_span",
            rule: format!("must not be empty; both ends are {t0:e}"),
        });
    }
    if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidState {
            name: "y0".into(),
            rule: format!(
                "every component must be finite; component {i} is {:?}",
                y0[i]
            ),
        });
    }
    if let Output::Times(times) = output {
        let forward = t1 > t0;
        let (lo, hi) = if forward { (t0, t1) } else { (t1, t0) };
        for (i, &t) in times.iter().enumerate() {
            if !(t >= lo && t <= hi) {
                return Err(Error::InvalidSetting {
                    name: "t_eval",
                    rule: format!("times must lie in the span [{lo:e}, {hi:e}]; time {i} is {t:e}"),
                });
            }
            if i > 0 {
                let previous = times[i - 1];
                let monotonic = if forward { t > previous } else { t < previous };
                if !monotonic {
                    return Err(Error::InvalidSetting {
                        name: "t_eval",
                        rule: format!(
                            "times must be strictly {} in the direction of integration; time {i} ({t:e}) follows {previous:e}",
                            if forward { "increasing" } else { "decreasing" }
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Refuses a system that is not `[q, v]' = [v, a(t, q)]` at `(t, y)` (where `f = f(t, y)`),
/// for `method`, a method of second-order systems (the error suggests `instead`): the
/// positions' derivatives must be the velocities, and the accelerations must not change when
/// the velocities do. Two changes in different directions, since one alone can be orthogonal
/// to what the force depends on (friction along a separation that is not stretching).
pub(crate) fn check_second_order<const N: usize, S: super::OdeSystem<N> + ?Sized>(
    system: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
    method: &str,
    instead: &str,
) -> Result<()> {
    let half = N / 2;
    if f[..half] != y[half..] {
        return Err(Error::InvalidSetting {
            name: "method",
            rule: format!(
                "{method} needs a state [q, v] whose positions' derivatives are the velocities"
            ),
        });
    }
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
            rule: format!(
                "{method} needs accelerations that do not depend on the velocities (no \
                 friction, no Coriolis force); use {instead}"
            ),
        });
    }
    Ok(())
}
