//! Events (zeros of a function of the state, located on the dense output) and the recording
//! of a solution's output, shared by every integrator.

use std::fmt;

use super::settings::Output;
use super::solution::{
    DenseSolution, EventHit, Failure, InterpolantKind, Solution, Stats, Status, StepInterpolant,
    evaluate,
};

/// Which sign changes of an event function count, as the integration proceeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Direction {
    /// Both.
    #[default]
    Any,
    /// From negative to zero or positive.
    Rising,
    /// From positive to zero or negative.
    Falling,
}

/// The signature of an event function `g(t, y)`.
pub type EventFunction<const N: usize> = dyn Fn(f64, &[f64; N]) -> f64 + Send + Sync;

/// An event: the integration finds the zeros of `g(t, y)` (its sign changes in the counted
/// [`Direction`]) on every step's interpolant, and stops at one if the event is terminal.
///
/// # Where the zeros are found
/// On each accepted step that is searched (every step, unless the event's screen proves the
/// step free of zeros: the built-in events of [`crate::events`] have one), `g` is evaluated on
/// the step's interpolant at `M + 1` equally spaced times, the step's ends included, `M` set
/// by the interpolant's degree ([`sample_intervals`]: 4 for the cubic Hermite interpolant of
/// Rk4, 5 for Dopri5's quartic, 8 for Dop853's degree 7, 12 for the polynomials of Störmer,
/// Adams and Rkn12). Then
/// - each sample that is nearer zero than both its neighbours, all three on one side of zero,
///   starts a search for the extremum of `g` between the neighbours (Brent's minimisation, at
///   most [`EXTREMUM_EVALUATIONS`] evaluations); at the step's ends, whose other neighbour
///   lies in the adjacent step, the sample at `2^-20` of the step inwards says whether `g`
///   turns inside the step. An extremum beyond zero adds a sample there;
/// - each sign change between neighbouring samples in the counted direction is a zero,
///   located on the interpolant by [`crate::roots::bracketed_root`] (Illinois' regula falsi)
///   to 4 ulps of the time, at most 200 evaluations.
///
/// The guarantee: every zero of `g` on the interpolant is found, however close to another
/// one, when `g` has at most one extremum (a local maximum or minimum in time) in any two
/// consecutive sampling intervals (`2h/M`, `h` the step) and none within `h/2^20` of the
/// step's ends. Zeros farther apart than `h/M` are found from the samples' signs alone,
/// whatever the extrema. So two zeros closer than `h/M` are missed only when `g` turns twice
/// within `2h/M` (a wiggle on a shorter time scale than the step resolves) or turns within
/// `h/2^20` of a step's end. A dip through zero between two samples, however short, is
/// found: it is an isolated extremum.
///
/// The cost of a searched step: the interpolant (for Dop853, three more evaluations of the
/// system and their sums, about 70% of a step; for Rkn12, 34 evaluations; free for the
/// others), `M - 1` evaluations of `g`, one or two more at the ends, about 10 to 20 per
/// extremum and per zero found; BENCHMARKS.md ("The cost of events") has the measured
/// figures. A screen ([`crate::events`]' built-in events) spares a step it clears all of it.
///
/// # At the start
/// A non-terminal event whose function is exactly zero at `t0` occurs at `t0` (scipy's
/// rule) when `g` leaves zero in the counted direction (a rising event when `g` becomes
/// positive, a falling one when it becomes negative, either for [`Direction::Any`]; a `g`
/// that stays zero through the first step counts in every direction). A terminal event never
/// ends a run at its start: a zero at `t0` is no occurrence of it.
///
/// # Terminal events
/// A terminal event stops the integration at its first occurrence inside a step (in the
/// direction of integration) that reaches its count; the occurrences of other events after
/// it did not happen.
pub struct Event<const N: usize> {
    name: String,
    function: Box<EventFunction<N>>,
    direction: Direction,
    /// The occurrence (1 the first) that stops the integration; `None` never stops it.
    terminal: Option<usize>,
    /// A filter of the located zeros: a zero where it returns false is not an occurrence.
    accept: Option<Box<EventFunctionFilter<N>>>,
    /// A proof, from a step's two ends, that the function has no zero inside the step.
    screen: Option<Box<dyn Screen<N>>>,
}

/// The signature of an event's filter of its zeros, `accept(t, y)`.
pub type EventFunctionFilter<const N: usize> = dyn Fn(f64, &[f64; N]) -> bool + Send + Sync;

/// The most evaluations of an event function that one search for its extremum between two
/// samples makes.
pub const EXTREMUM_EVALUATIONS: usize = 60;

/// The numbers a [`Screen`] keeps of one end of a step.
pub(crate) const SUMMARY_WIDTH: usize = 28;

/// What a [`Screen`] keeps of one end of a step.
pub(crate) type Summary = [f64; SUMMARY_WIDTH];

/// A proof that an event function has no zero inside a step, from what is known at the
/// step's two ends (no interpolant): a step it clears is not searched, and builds no
/// interpolant for the event. It must never clear a step in which the function has a zero
/// (up to the integration's own error and rounding).
pub(crate) trait Screen<const N: usize>: Send + Sync {
    /// Writes into `summary` what the screen needs of the state `y` at time `t`, an end of
    /// a step.
    fn summarize(&self, t: f64, y: &[f64; N], summary: &mut Summary);

    /// Whether the function has certainly no other zero in the closed step between the ends
    /// `start` and `end` (their [`Screen::summarize`]) than the ends' values `g_start` and
    /// `g_end` (neither zero) show: none if they have one sign, exactly one if they have
    /// opposite signs (the function is monotone over the step). It may note in `end` what
    /// the next step can use (a proof that reaches beyond this step).
    fn clears(&self, start: &Summary, end: &mut Summary, g_start: f64, g_end: f64) -> bool;
}

/// The sampling intervals `M` per step of an interpolant ([`Event`]): one more than its
/// degree, so that a higher-order method, whose steps span more of the motion, samples each
/// step more often.
pub fn sample_intervals(kind: InterpolantKind) -> usize {
    match kind {
        InterpolantKind::Hermite => 4,
        InterpolantKind::Dopri5 => 5,
        InterpolantKind::Dop853 => 8,
        InterpolantKind::Polynomial => 12,
    }
}

/// The largest [`sample_intervals`].
const MAX_SAMPLE_INTERVALS: usize = 12;

/// The samples of one step, with the extrema's added: at most two per interval.
const MAX_SAMPLES: usize = 2 * MAX_SAMPLE_INTERVALS + 2;

/// How far inside a step (as a fraction of it) the ends' turning test looks.
const END_PROBE: f64 = 1.0 / 1_048_576.0;

impl<const N: usize> Event<N> {
    /// A non-terminal event named `name` (used in messages) with function `g(t, y)`, counting
    /// sign changes in either direction.
    pub fn new(
        name: impl Into<String>,
        g: impl Fn(f64, &[f64; N]) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Self {
            name: name.into(),
            function: Box::new(g),
            direction: Direction::Any,
            terminal: None,
            accept: None,
            screen: None,
        }
    }

    /// This event, stopping the integration when it occurs.
    pub fn terminal(mut self) -> Self {
        self.terminal = Some(1);
        self
    }

    /// This event, stopping the integration at its `count`-th occurrence (scipy's integer
    /// `terminal`); a count of 0 never stops it.
    pub fn terminal_after(mut self, count: usize) -> Self {
        self.terminal = (count > 0).then_some(count);
        self
    }

    /// This event, counting only the zeros where `accept(t, y)` holds (for example only
    /// one of the two zeros of `sin` per turn of an angle): a zero it refuses is not an
    /// occurrence.
    pub fn accepting(
        mut self,
        accept: impl Fn(f64, &[f64; N]) -> bool + Send + Sync + 'static,
    ) -> Self {
        self.accept = Some(Box::new(accept));
        self
    }

    /// This event, with a screen that clears the steps where its function has no zero.
    pub(crate) fn screened(mut self, screen: impl Screen<N> + 'static) -> Self {
        self.screen = Some(Box::new(screen));
        self
    }

    /// This event, counting only sign changes in `direction`.
    pub fn direction(mut self, direction: Direction) -> Self {
        self.direction = direction;
        self
    }

    /// The event's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether the event stops the integration.
    pub fn is_terminal(&self) -> bool {
        self.terminal.is_some()
    }

    /// The occurrence (1 the first) that stops the integration, if any.
    pub fn terminal_count(&self) -> Option<usize> {
        self.terminal
    }

    /// The directions of sign change that count.
    pub fn counted_direction(&self) -> Direction {
        self.direction
    }

    /// The event function's value at `(t, y)`.
    pub fn value(&self, t: f64, y: &[f64; N]) -> f64 {
        (self.function)(t, y)
    }

    fn crosses(&self, before: f64, after: f64) -> bool {
        let rising = before < 0.0 && after >= 0.0;
        let falling = before > 0.0 && after <= 0.0;
        match self.direction {
            Direction::Any => rising || falling,
            Direction::Rising => rising,
            Direction::Falling => falling,
        }
    }

    /// Whether a function that is zero at the start and next takes the value `next` (0 if it
    /// stays zero) leaves zero in a counted direction.
    fn leaves_zero_counted(&self, next: f64) -> bool {
        match self.direction {
            Direction::Any => true,
            Direction::Rising => next >= 0.0,
            Direction::Falling => next <= 0.0,
        }
    }
}

impl<const N: usize> fmt::Debug for Event<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Event")
            .field("name", &self.name)
            .field("direction", &self.direction)
            .field("terminal", &self.terminal)
            .field("screened", &self.screen.is_some())
            .finish_non_exhaustive()
    }
}

/// The time in `[a, b]` where `g` changes sign, given `g(a)` and `g(b)` of opposite signs
/// (or `g(b) = 0`). Returns a point on `b`'s side of the zero, so that the event's state has
/// the sign it changed to: [`crate::roots::bracketed_root`] (Illinois' regula falsi) to a
/// bracket of 4 ulps of the time, at most 200 evaluations of `g`.
pub(crate) fn locate_zero(g: impl Fn(f64) -> f64, a: f64, ga: f64, b: f64, gb: f64) -> f64 {
    let search = crate::roots::Search {
        relative_width: 4.0 * f64::EPSILON,
        absolute_width: f64::MIN_POSITIVE,
        bisect: false,
        max_iterations: 200,
    };
    let bracket = crate::roots::Bracket {
        a,
        fa: ga,
        b,
        fb: gb,
    };
    crate::roots::bracketed_root(g, bracket, &search).bracket.b
}

/// The least value of `f` on `[a, b]` found from the point `x` inside, where `f(x) = fx` is
/// below `f(a)` and `f(b)` (so that a minimum lies between them): Brent's minimisation
/// (golden sections and parabolic steps), stopping at the first value at or below zero, at a
/// bracket of `1e-9 (b - a)`, or after [`EXTREMUM_EVALUATIONS`] evaluations. Returns the
/// point of the least value found and that value.
fn descend(f: impl Fn(f64) -> f64, (mut a, mut b): (f64, f64), x: f64, fx: f64) -> (f64, f64) {
    const GOLDEN: f64 = 0.381_966_011_250_105_1;
    let tolerance = 1e-9 * (b - a);
    let (mut x, mut w, mut v) = (x, x, x);
    let (mut fx, mut fw, mut fv) = (fx, fx, fx);
    // The last two moves.
    let (mut d, mut e) = (0.0_f64, 0.0_f64);
    for _ in 0..EXTREMUM_EVALUATIONS {
        if fx <= 0.0 {
            break;
        }
        let middle = 0.5 * (a + b);
        if (x - middle).abs() <= 2.0 * tolerance - 0.5 * (b - a) {
            break;
        }
        let mut parabolic = false;
        if e.abs() > tolerance {
            // The parabola through x, w and v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let before_last = e;
            e = d;
            if p.abs() < (0.5 * q * before_last).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < 2.0 * tolerance || b - u < 2.0 * tolerance {
                    d = tolerance.copysign(middle - x);
                }
                parabolic = true;
            }
        }
        if !parabolic {
            e = if x >= middle { a - x } else { b - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tolerance {
            x + d
        } else {
            x + tolerance.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

/// A located zero of one event inside the step being recorded.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    t: f64,
    index: usize,
}

/// Pushes onto `found` the zeros of `event` (its `index`) on the step `step` from
/// `(t_old, g_old)` to `(t_new, g_new)` (see [`Event`] for how they are found), and, when
/// `zero_at_start` (a non-terminal event zero at the run's start, on its first step), the
/// start itself if the function leaves zero in a counted direction.
#[allow(clippy::too_many_arguments)] // the step's ends and what to do with its zeros
fn zeros_in_step<const N: usize>(
    event: &Event<N>,
    index: usize,
    step: &StepView<'_, N>,
    (t_old, g_old): (f64, f64),
    (t_new, g_new): (f64, f64),
    zero_at_start: bool,
    found: &mut Vec<Candidate>,
) {
    let m = sample_intervals(step.kind()).min(MAX_SAMPLE_INTERVALS);
    let h = t_new - t_old;
    // Times as fractions of the step; 1 is the step's end exactly.
    let time = |theta: f64| {
        if theta == 1.0 {
            t_new
        } else {
            t_old + theta * h
        }
    };
    let g = |theta: f64| {
        let t = time(theta);
        event.value(t, &step.evaluate(t))
    };
    let mut thetas = [0.0; MAX_SAMPLES];
    let mut values = [0.0; MAX_SAMPLES];
    for j in 0..=m {
        thetas[j] = j as f64 / m as f64;
        values[j] = if j == 0 {
            g_old
        } else if j == m {
            g_new
        } else {
            g(thetas[j])
        };
    }
    let mut count = m + 1;
    // The extrema beyond zero, as extra samples: (theta, value) in the order found.
    let mut extra = [(0.0, 0.0); MAX_SAMPLE_INTERVALS + 1];
    let mut extras = 0;
    let same_side = |a: f64, b: f64| (a > 0.0 && b > 0.0) || (a < 0.0 && b < 0.0);
    for j in 0..=m {
        let here = values[j];
        if here == 0.0 {
            continue;
        }
        let sign = here.signum();
        // The function on this sample's side of zero: its minimum nearest zero.
        let toward = |theta: f64| sign * g(theta);
        let bracket = if j == 0 || j == m {
            let (neighbour, inward) = if j == 0 {
                (1, END_PROBE)
            } else {
                (m - 1, -END_PROBE)
            };
            if !(same_side(here, values[neighbour]) && here.abs() < values[neighbour].abs()) {
                continue;
            }
            let probe = thetas[j] + inward;
            let near = toward(probe);
            if near >= here.abs() {
                continue;
            }
            let interval = if j == 0 {
                (thetas[0], thetas[1])
            } else {
                (thetas[m - 1], thetas[m])
            };
            (interval, probe, near)
        } else {
            let (left, right) = (values[j - 1], values[j + 1]);
            if !(same_side(here, left)
                && same_side(here, right)
                && here.abs() < left.abs()
                && here.abs() <= right.abs())
            {
                continue;
            }
            ((thetas[j - 1], thetas[j + 1]), thetas[j], here.abs())
        };
        let (interval, inside, value) = bracket;
        let (theta, least) = descend(toward, interval, inside, value);
        if least <= 0.0 {
            extra[extras] = (theta, sign * least);
            extras += 1;
        }
    }
    for &(theta, value) in &extra[..extras] {
        // Into its place, keeping the samples in order of time.
        let at = thetas[..count].partition_point(|&s| s < theta);
        thetas.copy_within(at..count, at + 1);
        values.copy_within(at..count, at + 1);
        thetas[at] = theta;
        values[at] = value;
        count += 1;
    }
    if zero_at_start {
        let next = values[1..count]
            .iter()
            .copied()
            .find(|&v| v != 0.0)
            .unwrap_or(0.0);
        if event.leaves_zero_counted(next) {
            found.push(Candidate { t: t_old, index });
        }
    }
    let at_time = |t: f64| event.value(t, &step.evaluate(t));
    for pair in 0..count - 1 {
        let (before, after) = (values[pair], values[pair + 1]);
        if !event.crosses(before, after) {
            continue;
        }
        let (a, b) = (time(thetas[pair]), time(thetas[pair + 1]));
        let t = locate_zero(at_time, a, before, b, after);
        found.push(Candidate { t, index });
    }
}

/// One accepted step's interpolant: the state anywhere in the step, at the integrator's
/// dense-output accuracy, as a [`super::Stepper`] returns it and an observer sees it.
#[derive(Debug, Clone, Copy)]
pub struct StepView<'s, const N: usize> {
    kind: InterpolantKind,
    t: f64,
    h: f64,
    coefficients: &'s [[f64; N]],
}

impl<'s, const N: usize> StepView<'s, N> {
    /// The step from `t` of signed length `h` (time units) whose interpolant is the formula
    /// `kind` with these coefficient vectors (see [`InterpolantKind`] for each formula's).
    ///
    /// # Panics
    ///
    /// If there are not [`InterpolantKind::width`] coefficient vectors: a stepper's bug.
    pub fn new(kind: InterpolantKind, t: f64, h: f64, coefficients: &'s [[f64; N]]) -> Self {
        assert_eq!(
            coefficients.len(),
            kind.width(),
            "the {kind:?} interpolant has {} coefficient vectors",
            kind.width()
        );
        Self {
            kind,
            t,
            h,
            coefficients,
        }
    }

    pub(crate) fn of<const K: usize>(step: &'s StepInterpolant<N, K>) -> Self {
        debug_assert_eq!(K, step.kind.width());
        Self {
            kind: step.kind,
            t: step.t,
            h: step.h,
            coefficients: &step.coefficients,
        }
    }

    /// The step's start time.
    pub fn start(&self) -> f64 {
        self.t
    }

    /// The step's signed length (time units).
    pub fn length(&self) -> f64 {
        self.h
    }

    /// The interpolation formula.
    pub fn kind(&self) -> InterpolantKind {
        self.kind
    }

    /// The coefficient vectors.
    pub fn coefficients(&self) -> &'s [[f64; N]] {
        self.coefficients
    }

    /// The state at time `t` inside the step.
    pub fn evaluate(&self, t: f64) -> [f64; N] {
        evaluate(self.kind, (t - self.t) / self.h, self.coefficients)
    }
}

/// An observer of every accepted step of an integration (running reductions such as the
/// extremes of a quantity), called by the [`Recorder`] of every integrator.
pub(crate) trait StepObserver<const N: usize> {
    /// Whether [`StepObserver::step`] needs each step's interpolant: `true` makes every step
    /// build it (for Dop853, three more evaluations of the system per step).
    fn needs_interpolant(&self) -> bool;

    /// The accepted step that ends at `(t_new, y_new)` (a terminal event's time and state
    /// when one cut the step) and starts where the previous one ended (the first at the
    /// integration's start), with its interpolant when [`StepObserver::needs_interpolant`]
    /// asked for it (or the recorder built it anyway).
    fn step(&mut self, t_new: f64, y_new: &[f64; N], interpolant: Option<&StepView<'_, N>>);
}

/// The observer of an integration that nobody observes: it compiles to nothing.
pub(crate) struct NoObserver;

impl<const N: usize> StepObserver<N> for NoObserver {
    #[inline(always)]
    fn needs_interpolant(&self) -> bool {
        false
    }

    #[inline(always)]
    fn step(&mut self, _: f64, _: &[f64; N], _: Option<&StepView<'_, N>>) {}
}

/// Collects the output, the events and the dense solution of an integration, step by step,
/// and shows every accepted step to its observer `O`.
pub(crate) struct Recorder<'a, const N: usize, O: StepObserver<N> + ?Sized = NoObserver> {
    output: &'a Output,
    next_time: usize,
    forward: bool,
    events: &'a [Event<N>],
    /// Each event function's value at the last accepted state.
    previous_values: Vec<f64>,
    /// Each event function's value at the state of the step being recorded.
    new_values: Vec<f64>,
    /// Each screened event's summary of the last accepted state, and of the new one.
    previous_summaries: Vec<Summary>,
    new_summaries: Vec<Summary>,
    /// Whether each event's zeros are searched for in the step being recorded.
    searched: Vec<bool>,
    /// Whether each non-terminal event's function is zero at the start, until the first
    /// step is recorded.
    zero_at_start: Vec<bool>,
    /// Whether no step has been recorded yet.
    first_step: bool,
    /// The zeros located in the step being recorded (its capacity reserved at the start).
    candidates: Vec<Candidate>,
    /// How many times each event has occurred so far.
    occurrences: Vec<usize>,
    t: Vec<f64>,
    y: Vec<[f64; N]>,
    hits: Vec<EventHit<N>>,
    dense: Option<DenseSolution<N>>,
    /// Set when the output could not grow (an allocation failed): nothing more is recorded
    /// and the solution's status says so.
    out_of_memory: bool,
    /// The time and state of the last accepted step's end (the start before any step).
    last_t: f64,
    last_y: [f64; N],
    observer: &'a mut O,
    /// Whether every step builds its interpolant (a dense solution, or the observer's wish).
    always_interpolate: bool,
}

impl<'a, const N: usize, O: StepObserver<N> + ?Sized> Recorder<'a, N, O> {
    pub(crate) fn new(
        output: &'a Output,
        events: &'a [Event<N>],
        t_span: (f64, f64),
        y0: &[f64; N],
        dense: Option<InterpolantKind>,
        observer: &'a mut O,
    ) -> Self {
        let (t0, _) = t_span;
        let always_interpolate = dense.is_some() || observer.needs_interpolant();
        let previous_values: Vec<f64> = events.iter().map(|e| e.value(t0, y0)).collect();
        let zero_at_start = events
            .iter()
            .zip(&previous_values)
            .map(|(e, &g)| g == 0.0 && !e.is_terminal())
            .collect();
        let previous_summaries: Vec<Summary> = events
            .iter()
            .map(|e| {
                let mut summary = [0.0; SUMMARY_WIDTH];
                if let Some(screen) = &e.screen {
                    screen.summarize(t0, y0, &mut summary);
                }
                summary
            })
            .collect();
        // At most one zero per pair of neighbouring samples, and the start's.
        let per_event = MAX_SAMPLES;
        let mut recorder = Self {
            output,
            next_time: 0,
            forward: t_span.1 > t0,
            events,
            previous_values,
            new_values: vec![0.0; events.len()],
            new_summaries: previous_summaries.clone(),
            previous_summaries,
            searched: vec![false; events.len()],
            zero_at_start,
            first_step: true,
            candidates: Vec::with_capacity(events.len() * per_event),
            occurrences: vec![0; events.len()],
            t: Vec::new(),
            y: Vec::new(),
            hits: Vec::new(),
            dense: dense.map(DenseSolution::new),
            out_of_memory: false,
            last_t: t0,
            last_y: *y0,
            observer,
            always_interpolate,
        };
        if let Output::Times(times) = output {
            // The whole output at once, exactly: its size is known.
            recorder.out_of_memory = recorder.t.try_reserve_exact(times.len()).is_err()
                || recorder.y.try_reserve_exact(times.len()).is_err();
        }
        match output {
            Output::Steps => recorder.push(t0, *y0),
            Output::Times(times) => {
                while recorder.next_time < times.len() && times[recorder.next_time] == t0 {
                    recorder.push(t0, *y0);
                    recorder.next_time += 1;
                }
            }
        }
        recorder
    }

    /// Records one output point; the buffers grow by `try_reserve` (amortised doubling), so
    /// that an allocation failure stops the recording instead of aborting the process.
    fn push(&mut self, t: f64, y: [f64; N]) {
        if self.out_of_memory {
            return;
        }
        if self.t.len() == self.t.capacity() && self.t.try_reserve(1).is_err()
            || self.y.len() == self.y.capacity() && self.y.try_reserve(1).is_err()
        {
            self.out_of_memory = true;
            return;
        }
        self.t.push(t);
        self.y.push(y);
    }

    /// The points recorded, when the output could not grow (see [`Recorder::push`]).
    #[inline]
    pub(crate) fn out_of_memory(&self) -> Option<usize> {
        self.out_of_memory.then_some(self.t.len())
    }

    /// Evaluates the events at the end `(t_new, y_new)` of an accepted step, decides which
    /// of them the step must search for zeros (all but those whose screen clears the step:
    /// no zero between ends of one sign, or only the uncounted one between ends of opposite
    /// signs; see [`Event`]), and says
    /// whether the step must build its interpolant: for an event searched, a dense
    /// solution, or an output time inside the step (one at its end takes the end state).
    /// Otherwise the integrator skips that work (for Dop853, three evaluations of the
    /// system). Call it once per accepted step, then [`Recorder::step`] or
    /// [`Recorder::push_step`].
    #[inline]
    pub(crate) fn needs_interpolant_for(&mut self, t_new: f64, y_new: &[f64; N]) -> bool {
        let mut search = false;
        for (index, event) in self.events.iter().enumerate() {
            let before = self.previous_values[index];
            let after = event.value(t_new, y_new);
            self.new_values[index] = after;
            // Ends of one sign, or of opposite signs whose crossing does not count: a step
            // that the screen shows to have no other zero needs no search.
            let nonzero = before != 0.0 && after != 0.0 && !before.is_nan() && !after.is_nan();
            let one_sign = (before > 0.0) == (after > 0.0);
            let clearable = nonzero && (one_sign || !event.crosses(before, after));
            let cleared = match &event.screen {
                Some(screen) => {
                    let summary = &mut self.new_summaries[index];
                    screen.summarize(t_new, y_new, summary);
                    clearable
                        && screen.clears(&self.previous_summaries[index], summary, before, after)
                }
                None => false,
            };
            self.searched[index] = !cleared;
            search |= !cleared;
        }
        if search || self.always_interpolate {
            return true;
        }
        match self.output {
            Output::Steps => false,
            Output::Times(times) => times
                .get(self.next_time)
                .is_some_and(|&t| if self.forward { t < t_new } else { t > t_new }),
        }
    }

    /// The events' values and summaries at the step's end become the last accepted ones
    /// (the new summaries' buffer is written afresh by the next step).
    #[inline]
    fn advance_events(&mut self) {
        if self.events.is_empty() {
            return;
        }
        self.previous_values.copy_from_slice(&self.new_values);
        std::mem::swap(&mut self.previous_summaries, &mut self.new_summaries);
        if self.first_step {
            self.first_step = false;
            self.zero_at_start.fill(false);
        }
    }

    /// Records an accepted step ending at `(t_new, y_new)` that needs no interpolant (see
    /// [`Recorder::needs_interpolant_for`]).
    #[inline]
    pub(crate) fn push_step(&mut self, t_new: f64, y_new: &[f64; N]) {
        self.advance_events();
        self.observer.step(t_new, y_new, None);
        self.last_t = t_new;
        self.last_y = *y_new;
        match self.output {
            Output::Steps => self.push(t_new, *y_new),
            Output::Times(times) => {
                while times.get(self.next_time) == Some(&t_new) {
                    self.push(t_new, *y_new);
                    self.next_time += 1;
                }
            }
        }
    }

    /// Records an accepted step ending at `(t_new, y_new)`, with its interpolant, after
    /// [`Recorder::needs_interpolant_for`]: the zeros of each event searched, in time order,
    /// up to the first that ends the integration. Returns the index and time of a terminal
    /// event that ends the integration inside the step.
    pub(crate) fn step(
        &mut self,
        step: &StepView<'_, N>,
        t_new: f64,
        y_new: &[f64; N],
    ) -> Option<(usize, f64)> {
        let t_old = step.t;
        let y_old = self.last_y;
        self.candidates.clear();
        for (index, event) in self.events.iter().enumerate() {
            if !self.searched[index] {
                continue;
            }
            zeros_in_step(
                event,
                index,
                step,
                (t_old, self.previous_values[index]),
                (t_new, self.new_values[index]),
                self.zero_at_start[index],
                &mut self.candidates,
            );
        }
        self.advance_events();
        let forward = self.forward;
        self.candidates.sort_unstable_by(|a, b| {
            let in_time = if forward {
                a.t.total_cmp(&b.t)
            } else {
                b.t.total_cmp(&a.t)
            };
            in_time.then(a.index.cmp(&b.index))
        });
        let state_at = |t: f64| {
            if t == t_new {
                *y_new
            } else if t == t_old {
                y_old
            } else {
                step.evaluate(t)
            }
        };
        let mut terminal: Option<(usize, f64, [f64; N])> = None;
        for candidate in &self.candidates {
            let Candidate { t, index } = *candidate;
            if terminal.is_some_and(|(_, end, _)| t != end) {
                // After the terminal occurrence: it did not happen.
                break;
            }
            let event = &self.events[index];
            let state = state_at(t);
            if let Some(accept) = &event.accept
                && !accept(t, &state)
            {
                continue;
            }
            self.occurrences[index] += 1;
            let ends =
                terminal.is_none() && event.terminal.is_some_and(|n| self.occurrences[index] >= n);
            if ends {
                terminal = Some((index, t, state));
            } else {
                self.hits.push(EventHit {
                    index,
                    name: event.name.clone(),
                    t,
                    y: state,
                });
            }
        }
        let (end, end_state) = terminal.map_or((t_new, *y_new), |(_, t, y)| (t, y));
        self.observer.step(end, &end_state, Some(step));
        self.last_t = end;
        self.last_y = end_state;
        if let Some((index, t, y)) = terminal {
            self.hits.push(EventHit {
                index,
                name: self.events[index].name.clone(),
                t,
                y,
            });
        }
        match self.output {
            Output::Steps => self.push(end, end_state),
            Output::Times(times) => {
                while let Some(&t) = times.get(self.next_time) {
                    let reached = if forward { t <= end } else { t >= end };
                    if !reached {
                        break;
                    }
                    let y = if t == t_new { *y_new } else { step.evaluate(t) };
                    self.push(t, y);
                    self.next_time += 1;
                }
            }
        }
        if let Some(dense) = &mut self.dense {
            dense.push(step);
            if terminal.is_some() {
                dense.end_at(end);
            }
        }
        terminal.map(|(index, t, _)| (index, t))
    }

    /// The solution, with everything recorded.
    pub(crate) fn finish(self, status: Status, stats: Stats) -> Solution<N> {
        let status = match (self.out_of_memory(), status) {
            (Some(points), Status::Failed(Failure::OutOfMemory { t, .. })) => {
                Status::Failed(Failure::OutOfMemory { t, points })
            }
            (Some(points), _) => Status::Failed(Failure::OutOfMemory {
                t: self.t.last().copied().unwrap_or(self.last_t),
                points,
            }),
            (None, status) => status,
        };
        let (t_final, y_final) = match (self.output, self.t.last(), self.y.last()) {
            (Output::Steps, Some(&t), Some(&y)) => (t, y),
            _ => (self.last_t, self.last_y),
        };
        Solution {
            t: self.t,
            y: self.y,
            status,
            stats,
            events: self.hits,
            dense: self.dense,
            t_final,
            y_final,
            stiff_at: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::{Adams, AdaptiveOptions, Dop853, Dopri5, Integrator, OdeSystem, Rk4, Stormer};

    /// x'' = -x.
    struct Oscillator;

    impl OdeSystem<2> for Oscillator {
        fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
            *dydt = [y[1], -y[0]];
        }
    }

    /// Every step it is shown, with the interpolant at three interior points.
    struct Steps {
        wants: bool,
        ends: Vec<(f64, [f64; 2])>,
        starts: Vec<f64>,
        inside: Vec<[f64; 2]>,
    }

    impl StepObserver<2> for Steps {
        fn needs_interpolant(&self) -> bool {
            self.wants
        }

        fn step(&mut self, t_new: f64, y_new: &[f64; 2], interpolant: Option<&StepView<'_, 2>>) {
            self.ends.push((t_new, *y_new));
            assert_eq!(interpolant.is_some(), self.wants);
            if let Some(step) = interpolant {
                let t_old = step.start();
                self.starts.push(t_old);
                for theta in [0.25, 0.5, 0.75] {
                    self.inside
                        .push(step.evaluate(t_old + theta * (t_new - t_old)));
                }
            }
        }
    }

    /// The observer sees every accepted step once, in order, with the states the output
    /// records and (asked for) the interpolant the dense solution keeps, bit for bit; and
    /// observing changes nothing in the solution.
    #[test]
    fn the_observer_sees_every_accepted_step() {
        fn check<I: Integrator<2>>(
            name: &str,
            plain: I,
            dense: I,
            observed: impl Fn(&mut Steps) -> Solution<2>,
        ) {
            let span = (0.0, 7.0);
            let reference = plain
                .solve(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[])
                .unwrap();
            let dense = dense
                .solve(&Oscillator, span, [1.0, 0.0], &Output::Steps, &[])
                .unwrap();
            let dense = dense.dense.unwrap();
            for wants in [false, true] {
                let mut steps = Steps {
                    wants,
                    ends: Vec::new(),
                    starts: Vec::new(),
                    inside: Vec::new(),
                };
                let solution = observed(&mut steps);
                // Only the cost differs: Dop853's interpolant takes three more evaluations.
                let cost = |s: &Solution<2>| (s.stats.accepted_steps, s.stats.rejected_steps);
                assert_eq!(cost(&solution), cost(&reference), "{name}");
                if !wants {
                    assert_eq!(solution.stats, reference.stats, "{name}");
                }
                let solution = Solution {
                    stats: reference.stats,
                    ..solution
                };
                assert_eq!(solution, reference, "{name}");
                assert_eq!(steps.ends.len(), reference.stats.accepted_steps, "{name}");
                assert_eq!(steps.ends.len() + 1, reference.t.len(), "{name}");
                for (i, &(t_new, y_new)) in steps.ends.iter().enumerate() {
                    let t_old = reference.t[i];
                    assert_eq!(
                        (t_new, y_new),
                        (reference.t[i + 1], reference.y[i + 1]),
                        "{name} {i}"
                    );
                    if !wants {
                        continue;
                    }
                    assert_eq!(steps.starts[i], t_old, "{name} {i}");
                    for (k, theta) in [0.25, 0.5, 0.75].into_iter().enumerate() {
                        let t = t_old + theta * (t_new - t_old);
                        assert_eq!(
                            steps.inside[3 * i + k],
                            dense.evaluate(t).unwrap(),
                            "{name} {i}"
                        );
                    }
                }
            }
        }
        let adaptive = |dense| {
            Dopri5::new(AdaptiveOptions {
                dense,
                ..AdaptiveOptions::with_tolerances(1e-8, 1e-8)
            })
        };
        check("dopri5", adaptive(false), adaptive(true), |o| {
            adaptive(false)
                .solve_observed(
                    &Oscillator,
                    (0.0, 7.0),
                    [1.0, 0.0],
                    &Output::Steps,
                    &[],
                    &mut |_, _| std::ops::ControlFlow::Continue(()),
                    o,
                )
                .unwrap()
        });
        let adaptive8 = |dense| {
            Dop853::new(AdaptiveOptions {
                dense,
                ..AdaptiveOptions::with_tolerances(1e-8, 1e-8)
            })
        };
        check("dop853", adaptive8(false), adaptive8(true), |o| {
            adaptive8(false)
                .solve_observed(
                    &Oscillator,
                    (0.0, 7.0),
                    [1.0, 0.0],
                    &Output::Steps,
                    &[],
                    &mut |_, _| std::ops::ControlFlow::Continue(()),
                    o,
                )
                .unwrap()
        });
        let rk4 = |dense| Rk4 {
            dense,
            ..Rk4::new(0.3)
        };
        check("rk4", rk4(false), rk4(true), |o| {
            rk4(false)
                .solve_observed(
                    &Oscillator,
                    (0.0, 7.0),
                    [1.0, 0.0],
                    &Output::Steps,
                    &[],
                    &mut |_, _| std::ops::ControlFlow::Continue(()),
                    o,
                )
                .unwrap()
        });
        let stormer = |dense| Stormer {
            dense,
            ..Stormer::new(0.1, 8)
        };
        check("stormer", stormer(false), stormer(true), |o| {
            stormer(false)
                .solve_observed(
                    &Oscillator,
                    (0.0, 7.0),
                    [1.0, 0.0],
                    &Output::Steps,
                    &[],
                    &mut |_, _| std::ops::ControlFlow::Continue(()),
                    o,
                )
                .unwrap()
        });
        let adams = |dense| Adams {
            dense,
            ..Adams::new(0.1, 8)
        };
        check("adams", adams(false), adams(true), |o| {
            adams(false)
                .solve_observed(
                    &Oscillator,
                    (0.0, 7.0),
                    [1.0, 0.0],
                    &Output::Steps,
                    &[],
                    &mut |_, _| std::ops::ControlFlow::Continue(()),
                    o,
                )
                .unwrap()
        });
    }

    #[test]
    fn the_zero_is_bracketed_to_rounding() {
        let root = 2f64.sqrt();
        let g = |t: f64| t * t - 2.0;
        let t = locate_zero(g, 0.0, g(0.0), 3.0, g(3.0));
        assert!((t - root).abs() <= 4.0 * f64::EPSILON * root, "{t}");
        // Backward bracket, and the answer sits on the far side of the zero.
        let t = locate_zero(g, 3.0, g(3.0), 0.0, g(0.0));
        assert!(
            (t - root).abs() <= 4.0 * f64::EPSILON * root && g(t) <= 0.0,
            "{t}"
        );
    }

    #[test]
    fn a_flat_function_near_the_zero_still_converges() {
        // A triple zero: regula falsi alone would crawl; Illinois' halving keeps it moving.
        let g = |t: f64| (t - 1.0).powi(3);
        let t = locate_zero(g, 0.0, g(0.0), 5.0, g(5.0));
        assert!((t - 1.0).abs() < 1e-12, "{t}");
    }

    #[test]
    fn directions_select_sign_changes() {
        let e = Event::<1>::new("x", |_, y| y[0]).direction(Direction::Rising);
        assert!(e.crosses(-1.0, 1.0) && e.crosses(-1.0, 0.0));
        assert!(!e.crosses(1.0, -1.0) && !e.crosses(0.0, 1.0));
        let e = e.direction(Direction::Falling);
        assert!(e.crosses(1.0, -1.0) && !e.crosses(-1.0, 1.0));
        let e = e.direction(Direction::Any);
        assert!(e.crosses(1.0, -1.0) && e.crosses(-1.0, 1.0) && !e.crosses(1.0, 2.0));
    }
}
