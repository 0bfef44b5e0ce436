//! What an integration returns: the states, why it stopped, what it cost, and optionally a
//! continuous solution.

use std::fmt;

/// The cost of an integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct Stats {
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: usize,
    /// Steps accepted.
    pub accepted_steps: usize,
    /// Steps rejected by the error control and retried with a shorter step.
    pub rejected_steps: usize,
}

/// Why an integration stopped before the end of its span.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Failure {
    /// The step the error control asked for fell below what time at `t` can resolve.
    StepSizeTooSmall {
        /// Time reached (time units).
        t: f64,
        /// The step that was too short (time units).
        h: f64,
    },
    /// The step limit was reached.
    MaxSteps {
        /// Time reached.
        t: f64,
        /// Steps taken.
        steps: usize,
    },
    /// The right-hand side or the state stopped being finite, however short the step.
    NonFinite {
        /// Time reached.
        t: f64,
    },
    /// The system left its domain (for example the separation collapsed to zero).
    InvalidState {
        /// Time of the last state inside the domain.
        t: f64,
        /// The system's own account of what went wrong.
        reason: String,
    },
    /// The caller asked the integration to stop.
    Interrupted {
        /// Time reached.
        t: f64,
    },
    /// The output could not grow: the memory for more points could not be allocated. The
    /// solution holds the points recorded before.
    OutOfMemory {
        /// Time reached.
        t: f64,
        /// Points recorded.
        points: usize,
    },
    /// A fixed step beyond the method's stability limit for the motion's fastest rate: the
    /// numerical solution grew without bound (reported in place of what the blow-up led
    /// to, a non-finite state or a collapse of the separation).
    UnstableStep {
        /// Time of the last state computed.
        t: f64,
        /// The method.
        method: &'static str,
        /// The step, s.
        dt: f64,
        /// The motion's fastest rate `w`, rad/s.
        rate: f64,
        /// A step that the method's stability allows for that rate, s: its stability
        /// limit of `w dt` over `w`.
        stable_dt: f64,
    },
}

impl Failure {
    /// The time of the last state computed.
    pub fn t(&self) -> f64 {
        match *self {
            Failure::StepSizeTooSmall { t, .. }
            | Failure::MaxSteps { t, .. }
            | Failure::NonFinite { t }
            | Failure::InvalidState { t, .. }
            | Failure::Interrupted { t }
            | Failure::OutOfMemory { t, .. }
            | Failure::UnstableStep { t, .. } => t,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::StepSizeTooSmall { t, h } => {
                write!(f, "step size {h:e} too small at t = {t:e}")
            }
            Failure::MaxSteps { t, steps } => {
                write!(f, "step limit of {steps} reached at t = {t:e}")
            }
            Failure::NonFinite { t } => {
                write!(
                    f,
                    "the state or its derivative is not finite after t = {t:e}"
                )
            }
            Failure::InvalidState { t, reason } => {
                write!(
                    f,
                    "the state left the model's domain after t = {t:e}: {reason}"
                )
            }
            Failure::Interrupted { t } => write!(f, "interrupted at t = {t:e}"),
            Failure::OutOfMemory { t, points } => write!(
                f,
                "out of memory at t = {t:e}: the output could not grow beyond {points} points; \
                 ask for fewer output times (t_eval) or a shorter span"
            ),
            Failure::UnstableStep {
                t,
                method,
                dt,
                rate,
                stable_dt,
            } => write!(
                f,
                "the fixed step dt = {dt:e} s of {method} is unstable for the motion's fastest \
                 rate w = {rate:e} rad/s (w dt = {:.3e}, beyond the method's stability limit), \
                 and the solution blew up after t = {t:e}: use dt below {stable_dt:e} s, or an \
                 adaptive method",
                rate * dt
            ),
        }
    }
}

/// How an integration ended.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Status {
    /// The end of the span was reached.
    Finished,
    /// A terminal event stopped the integration.
    Event {
        /// Index of the event in the list given to the integrator.
        index: usize,
        /// The event's time.
        t: f64,
    },
    /// The integration failed; the solution holds what was computed before.
    Failed(Failure),
}

impl Status {
    /// True unless the integration failed (a terminal event is a success).
    pub fn is_success(&self) -> bool {
        !matches!(self, Status::Failed(_))
    }

    /// The code scipy's `solve_ivp` would give: 0 finished, 1 terminal event, -1 failed.
    pub fn code(&self) -> i32 {
        match self {
            Status::Finished => 0,
            Status::Event { .. } => 1,
            Status::Failed(_) => -1,
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Finished => write!(f, "reached the end of the integration span"),
            Status::Event { index, t } => {
                write!(f, "terminal event {index} occurred at t = {t:e}")
            }
            Status::Failed(failure) => write!(f, "failed: {failure}"),
        }
    }
}

/// An event that occurred.
#[derive(Debug, Clone, PartialEq)]
pub struct EventHit<const N: usize> {
    /// Index of the event in the list given to the integrator.
    pub index: usize,
    /// The event's name.
    pub name: String,
    /// Time of the zero crossing (time units).
    pub t: f64,
    /// State at that time, from the dense output.
    pub y: [f64; N],
}

/// The result of an integration. Whatever the status, it holds every state computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<const N: usize> {
    /// Output times, in the order of integration.
    pub t: Vec<f64>,
    /// States at those times.
    pub y: Vec<[f64; N]>,
    /// How the integration ended.
    pub status: Status,
    /// What it cost.
    pub stats: Stats,
    /// Events that occurred, in time order.
    pub events: Vec<EventHit<N>>,
    /// The continuous solution over the span integrated, when asked for.
    pub dense: Option<DenseSolution<N>>,
    /// The time of the last state reached (time units): the end of the last accepted step,
    /// a terminal event's time, or the start if no step was accepted, whatever the output.
    pub t_final: f64,
    /// The last state reached, at [`Solution::t_final`]: an integration that stopped
    /// (the step limit, a failure, an interrupt) can be restarted from it.
    pub y_final: [f64; N],
    /// The time (the start of a step) from which the method found its steps limited by its
    /// stability rather than by its accuracy, if it did: the problem became stiff there, by
    /// Hairer's test (Dopri5 and Dop853; the other methods never say so). The integration
    /// went on to its end, and the status does not change; the steps after that time are
    /// short, and an error estimate at its stability limit can miss a fast mode that rings
    /// there.
    pub stiff_at: Option<f64>,
}

impl<const N: usize> Solution<N> {
    /// Whether the method found the problem stiff ([`Solution::stiff_at`]).
    pub fn stiff(&self) -> bool {
        self.stiff_at.is_some()
    }

    /// What the status says ([`Status`]'s `Display`), and, if the problem became stiff, a
    /// sentence naming the time it became so ([`message`]).
    pub fn message(&self) -> String {
        message(&self.status, self.stiff_at)
    }
}

/// The message of a run that ended with `status` and became stiff at `stiff_at` (s), if it
/// did: the status ([`Status`]'s `Display`), then a sentence naming that time
/// ([`Solution::message`]).
pub fn message(status: &Status, stiff_at: Option<f64>) -> String {
    match stiff_at {
        None => status.to_string(),
        Some(t) => format!("{status}; {}", stiffness_sentence(t)),
    }
}

/// The sentence of a run that became stiff at time `t`.
fn stiffness_sentence(t: f64) -> String {
    format!(
        "the problem became stiff at t = {t:e} (Hairer's test): from there the method's \
         stability, not its accuracy, held the steps short, and a fast mode at that limit, \
         which the error estimate sees poorly, may ring; a max_step below the limit or a \
         tighter atol of the fast components keeps it in check"
    )
}

/// The interpolation formula of a step: the state at `theta = (t - t_start) / h` in the step
/// from its coefficient vectors `c` ([`InterpolantKind::width`] of them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum InterpolantKind {
    /// Cubic Hermite from the states and derivatives at both ends (third order):
    /// `c = [y0, y1 - y0, h f0, h f1]`.
    Hermite,
    /// Dormand–Prince's continuous extension of Dopri5 (fourth order).
    Dopri5,
    /// The continuous extension of DOP853 (seventh order).
    Dop853,
    /// A polynomial in `theta` of degree 13 at most, by its fourteen monomial coefficient
    /// vectors `c[m]` of `theta^m` (the multistep methods' integrated interpolation
    /// polynomials).
    Polynomial,
}

impl<const N: usize, const K: usize> StepInterpolant<N, K> {
    /// A zero interpolant of formula `kind`, to be filled in by a step.
    pub(crate) fn zero(kind: InterpolantKind) -> Self {
        Self {
            kind,
            t: 0.0,
            h: 0.0,
            coefficients: [[0.0; N]; K],
        }
    }
}

/// Coefficient vectors of an [`InterpolantKind::Polynomial`] step: degree 13 at most.
pub(crate) const POLYNOMIAL_WIDTH: usize = 14;

impl InterpolantKind {
    /// How many vectors of coefficients one step keeps.
    pub fn width(self) -> usize {
        match self {
            InterpolantKind::Hermite => 4,
            InterpolantKind::Dopri5 => 5,
            InterpolantKind::Dop853 => 8,
            InterpolantKind::Polynomial => POLYNOMIAL_WIDTH,
        }
    }
}

/// The interpolant of one step, from `t` to `t + h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepInterpolant<const N: usize, const K: usize> {
    pub(crate) kind: InterpolantKind,
    pub(crate) t: f64,
    pub(crate) h: f64,
    pub(crate) coefficients: [[f64; N]; K],
}

pub(crate) fn evaluate<const N: usize>(
    kind: InterpolantKind,
    theta: f64,
    c: &[[f64; N]],
) -> [f64; N] {
    let mut y = [0.0; N];
    let one_minus = 1.0 - theta;
    match kind {
        InterpolantKind::Hermite => {
            // c = [y0, y1 - y0, h f0, h f1]: the cubic through both ends with both slopes.
            // Written with y1 - y0 so that theta = 0 and 1 give the end states exactly.
            let h01 = theta * theta * (3.0 - 2.0 * theta);
            let h10 = theta * one_minus * one_minus;
            let h11 = -theta * theta * one_minus;
            for i in 0..N {
                y[i] = c[0][i] + h01 * c[1][i] + h10 * c[2][i] + h11 * c[3][i];
            }
        }
        InterpolantKind::Dopri5 => {
            for i in 0..N {
                y[i] = c[0][i]
                    + theta
                        * (c[1][i]
                            + one_minus * (c[2][i] + theta * (c[3][i] + one_minus * c[4][i])));
            }
        }
        InterpolantKind::Dop853 => {
            for i in 0..N {
                let tail = c[4][i] + theta * (c[5][i] + one_minus * (c[6][i] + theta * c[7][i]));
                y[i] = c[0][i]
                    + theta
                        * (c[1][i] + one_minus * (c[2][i] + theta * (c[3][i] + one_minus * tail)));
            }
        }
        InterpolantKind::Polynomial => {
            // c[0] + theta (c[1] + theta (c[2] + ...)), Horner's scheme from the top.
            for i in 0..N {
                let mut sum = 0.0;
                for row in c[1..].iter().rev() {
                    sum = theta * (sum + row[i]);
                }
                y[i] = c[0][i] + sum;
            }
        }
    }
    y
}

/// The solution as a function of time over the span integrated, built from every step's
/// interpolant (like scipy's `dense_output=True`).
#[derive(Debug, Clone, PartialEq)]
pub struct DenseSolution<const N: usize> {
    kind: InterpolantKind,
    /// Start time of each step, in the order of integration.
    starts: Vec<f64>,
    /// Signed length of each step.
    lengths: Vec<f64>,
    /// `kind.width()` coefficient vectors per step.
    coefficients: Vec<[f64; N]>,
    /// Where a terminal event cut the last step.
    cut: Option<f64>,
}

impl<const N: usize> DenseSolution<N> {
    pub(crate) fn new(kind: InterpolantKind) -> Self {
        Self {
            kind,
            starts: Vec::new(),
            lengths: Vec::new(),
            coefficients: Vec::new(),
            cut: None,
        }
    }

    pub(crate) fn push(&mut self, step: &crate::ode::events::StepView<'_, N>) {
        debug_assert_eq!(step.kind(), self.kind);
        self.starts.push(step.start());
        self.lengths.push(step.length());
        self.coefficients.extend_from_slice(step.coefficients());
    }

    /// Cuts the last step at time `t` (a terminal event), keeping its interpolant.
    pub(crate) fn end_at(&mut self, t: f64) {
        self.cut = Some(t);
    }

    /// The span covered, `(start, end)` in the order of integration; `None` before any step.
    pub fn span(&self) -> Option<(f64, f64)> {
        let first = *self.starts.first()?;
        let last = self
            .cut
            .unwrap_or(self.starts.last()? + self.lengths.last()?);
        Some((first, last))
    }

    /// The name of the interpolation formula: "hermite" (cubic Hermite, Rk4 and Störmer),
    /// "dopri5", "dop853" or "polynomial" (the Adams methods').
    pub fn interpolant(&self) -> &'static str {
        match self.kind {
            InterpolantKind::Hermite => "hermite",
            InterpolantKind::Dopri5 => "dopri5",
            InterpolantKind::Dop853 => "dop853",
            InterpolantKind::Polynomial => "polynomial",
        }
    }

    /// Each step's start time and signed length (time units), in the order of integration,
    /// and its coefficient vectors (as many per step as the formulation needs, step after
    /// step): the parts [`DenseSolution::from_parts`] takes back.
    pub fn steps(&self) -> (&[f64], &[f64], &[[f64; N]]) {
        (&self.starts, &self.lengths, &self.coefficients)
    }

    /// Where a terminal event cut the last step, if one did.
    pub fn cut(&self) -> Option<f64> {
        self.cut
    }

    /// The dense solution of the parts [`DenseSolution::interpolant`],
    /// [`DenseSolution::steps`] and [`DenseSolution::cut`] return, checked: a known
    /// interpolant, as many lengths as starts, the right number of coefficient vectors, finite
    /// numbers, lengths of one sign and not zero. The error says which rule failed.
    pub fn from_parts(
        interpolant: &str,
        starts: Vec<f64>,
        lengths: Vec<f64>,
        coefficients: Vec<[f64; N]>,
        cut: Option<f64>,
    ) -> Result<Self, String> {
        let kind = match interpolant {
            "hermite" => InterpolantKind::Hermite,
            "dopri5" => InterpolantKind::Dopri5,
            "dop853" => InterpolantKind::Dop853,
            "polynomial" => InterpolantKind::Polynomial,
            other => {
                return Err(format!(
                    "unknown interpolant {other:?}, must be \"hermite\", \"dopri5\", \"dop853\" \
                     or \"polynomial\""
                ));
            }
        };
        if lengths.len() != starts.len() {
            return Err(format!(
                "{} step lengths for {} step starts",
                lengths.len(),
                starts.len()
            ));
        }
        let expected = starts.len() * kind.width();
        if coefficients.len() != expected {
            return Err(format!(
                "{} coefficient vectors, {} steps of the {interpolant} interpolant need {expected}",
                coefficients.len(),
                starts.len()
            ));
        }
        let finite = starts
            .iter()
            .chain(&lengths)
            .chain(cut.iter())
            .all(|v| v.is_finite())
            && coefficients.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err("every start, length, coefficient and the cut must be finite".into());
        }
        let forward = lengths.first().is_none_or(|&h| h > 0.0);
        if lengths.iter().any(|&h| h == 0.0 || (h > 0.0) != forward) {
            return Err("the step lengths must be nonzero and of one sign".into());
        }
        Ok(Self {
            kind,
            starts,
            lengths,
            coefficients,
            cut,
        })
    }

    /// The state at time `t` (time units), or `None` outside the span covered.
    pub fn evaluate(&self, t: f64) -> Option<[f64; N]> {
        let (first, last) = self.span()?;
        let forward = self.lengths[0] > 0.0;
        let inside = if forward {
            t >= first && t <= last
        } else {
            t <= first && t >= last
        };
        if !inside {
            return None;
        }
        // The last step that starts at or before t (in the order of integration).
        let index = if forward {
            self.starts.partition_point(|&s| s <= t)
        } else {
            self.starts.partition_point(|&s| s >= t)
        }
        .saturating_sub(1);
        let width = self.kind.width();
        let c = &self.coefficients[index * width..(index + 1) * width];
        Some(evaluate(
            self.kind,
            (t - self.starts[index]) / self.lengths[index],
            c,
        ))
    }
}
