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

/// An event: the integration notes when `g(t, y)` changes sign, and stops there if the
/// event is terminal.
///
/// The sign change is detected between accepted steps and its time located on the step's
/// dense output to about 1e-14 relative in time (the dense output's own accuracy, close to
/// the tolerance asked of the integrator, is what bounds the state at the event). A function
/// that starts at exactly zero does not fire until it has left zero and come back. Two sign
/// changes within one step (a function grazing zero between the step's ends) cancel and are
/// not seen, as in scipy; bound the step (`max_step`) below the time such a graze lasts when
/// it matters.
pub struct Event<const N: usize> {
    name: String,
    function: Box<EventFunction<N>>,
    direction: Direction,
    /// The occurrence (1 the first) that stops the integration; `None` never stops it.
    terminal: Option<usize>,
    /// A filter of the located zeros: a zero where it returns false is not an occurrence.
    accept: Option<Box<EventFunctionFilter<N>>>,
}

/// The signature of an event's filter of its zeros, `accept(t, y)`.
pub type EventFunctionFilter<const N: usize> = dyn Fn(f64, &[f64; N]) -> bool + Send + Sync;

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
}

impl<const N: usize> fmt::Debug for Event<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Event")
            .field("name", &self.name)
            .field("direction", &self.direction)
            .field("terminal", &self.terminal)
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
    /// How many times each event has occurred so far.
    occurrences: Vec<usize>,
    t: Vec<f64>,
    y: Vec<[f64; N]>,
    hits: Vec<EventHit<N>>,
    dense: Option<DenseSolution<N>>,
    /// Set when the output could not grow (an allocation failed): nothing more is recorded
    /// and the solution's status says so.
    out_of_memory: bool,
    /// The time and state of the last accepted step's end (the start before any step). Kept
    /// by the steps without an interpolant only for output times: with every step recorded,
    /// it is the last point.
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
        let mut recorder = Self {
            output,
            next_time: 0,
            forward: t_span.1 > t0,
            events,
            previous_values: events.iter().map(|e| e.value(t0, y0)).collect(),
            new_values: vec![0.0; events.len()],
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

    /// Evaluates the events at the end `(t_new, y_new)` of an accepted step and says whether
    /// the step must build its interpolant: for an event that changed sign, a dense solution,
    /// or an output time inside the step (one at its end takes the end state). Otherwise the
    /// integrator skips that work (for Dop853, three evaluations of the system). Call it once
    /// per accepted step, then [`Recorder::step`] or [`Recorder::push_step`].
    #[inline]
    pub(crate) fn needs_interpolant_for(&mut self, t_new: f64, y_new: &[f64; N]) -> bool {
        if !self.events.is_empty() {
            let mut crossing = false;
            for (index, event) in self.events.iter().enumerate() {
                let after = event.value(t_new, y_new);
                self.new_values[index] = after;
                crossing |= event.crosses(self.previous_values[index], after);
            }
            if crossing {
                return true;
            }
        }
        if self.always_interpolate {
            return true;
        }
        match self.output {
            Output::Steps => false,
            Output::Times(times) => times
                .get(self.next_time)
                .is_some_and(|&t| if self.forward { t < t_new } else { t > t_new }),
        }
    }

    /// Records an accepted step ending at `(t_new, y_new)` that needs no interpolant (see
    /// [`Recorder::needs_interpolant_for`]).
    #[inline]
    pub(crate) fn push_step(&mut self, t_new: f64, y_new: &[f64; N]) {
        if !self.events.is_empty() {
            self.previous_values.copy_from_slice(&self.new_values);
        }
        self.observer.step(t_new, y_new, None);
        match self.output {
            Output::Steps => self.push(t_new, *y_new),
            Output::Times(times) => {
                self.last_t = t_new;
                self.last_y = *y_new;
                while times.get(self.next_time) == Some(&t_new) {
                    self.push(t_new, *y_new);
                    self.next_time += 1;
                }
            }
        }
    }

    /// Records an accepted step ending at `(t_new, y_new)`, with its interpolant, after
    /// [`Recorder::needs_interpolant_for`]. Returns the index and time of a terminal event
    /// that ends the integration inside the step.
    pub(crate) fn step(
        &mut self,
        step: &StepView<'_, N>,
        t_new: f64,
        y_new: &[f64; N],
    ) -> Option<(usize, f64)> {
        let t_old = step.t;
        let first_new_hit = self.hits.len();
        let mut terminal: Option<(usize, f64)> = None;
        for (index, event) in self.events.iter().enumerate() {
            let before = self.previous_values[index];
            let after = self.new_values[index];
            self.previous_values[index] = after;
            if !event.crosses(before, after) {
                continue;
            }
            let t = locate_zero(
                |t| event.value(t, &step.evaluate(t)),
                t_old,
                before,
                t_new,
                after,
            );
            let state = if t == t_new { *y_new } else { step.evaluate(t) };
            if let Some(accept) = &event.accept
                && !accept(t, &state)
            {
                continue;
            }
            self.occurrences[index] += 1;
            let earlier = |other: f64| if self.forward { t < other } else { t > other };
            if event.terminal.is_some_and(|n| self.occurrences[index] >= n) {
                if terminal.is_none_or(|(_, other)| earlier(other)) {
                    terminal = Some((index, t));
                }
            } else {
                self.hits.push(EventHit {
                    index,
                    name: event.name.clone(),
                    t,
                    y: state,
                });
            }
        }
        let forward = self.forward;
        let end = terminal.map_or(t_new, |(_, t)| t);
        let new_hits = &mut self.hits[first_new_hit..];
        // A non-terminal event after the terminal one did not happen.
        let mut kept = new_hits.len();
        for i in (0..new_hits.len()).rev() {
            let after_end = if forward {
                new_hits[i].t > end
            } else {
                new_hits[i].t < end
            };
            if after_end {
                new_hits.swap(i, kept - 1);
                kept -= 1;
            }
        }
        self.hits.truncate(first_new_hit + kept);
        self.hits[first_new_hit..].sort_unstable_by(|a, b| {
            let in_time = if forward {
                a.t.total_cmp(&b.t)
            } else {
                b.t.total_cmp(&a.t)
            };
            in_time.then(a.index.cmp(&b.index))
        });
        let end_state = if end == t_new {
            *y_new
        } else {
            step.evaluate(end)
        };
        self.observer.step(end, &end_state, Some(step));
        self.last_t = end;
        self.last_y = end_state;
        if let Some((index, t)) = terminal {
            self.hits.push(EventHit {
                index,
                name: self.events[index].name.clone(),
                t,
                y: end_state,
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
        terminal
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
