//! Events (zeros of a function of the state, located on the dense output) and the recording
//! of a solution's output, shared by every integrator.

use std::fmt;

use super::settings::Output;
use super::solution::{
    DenseSolution, EventHit, Failure, InterpolantKind, Solution, Stats, Status, StepInterpolant,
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
/// that starts at exactly zero does not fire until it has left zero and come back.
pub struct Event<const N: usize> {
    name: String,
    function: Box<EventFunction<N>>,
    direction: Direction,
    terminal: bool,
}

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
            terminal: false,
        }
    }

    /// This event, stopping the integration when it occurs.
    pub fn terminal(mut self) -> Self {
        self.terminal = true;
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
/// the sign it changed to. Illinois' variant of regula falsi: superlinear and bracketing.
fn locate_zero(g: impl Fn(f64) -> f64, mut a: f64, mut ga: f64, mut b: f64, mut gb: f64) -> f64 {
    if gb == 0.0 {
        return b;
    }
    // Which end was kept last time: halving its value stops regula falsi from stalling.
    let mut kept = 0i8;
    for _ in 0..200 {
        let width = (b - a).abs();
        if width <= 4.0 * f64::EPSILON * a.abs().max(b.abs()) + f64::MIN_POSITIVE {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        let inside = if a < b {
            c > a && c < b
        } else {
            c < a && c > b
        };
        if !inside {
            c = 0.5 * (a + b);
        }
        let gc = g(c);
        if gc == 0.0 {
            return c;
        }
        if (gc > 0.0) == (gb > 0.0) {
            b = c;
            gb = gc;
            if kept == 1 {
                ga *= 0.5;
            }
            kept = 1;
        } else {
            a = c;
            ga = gc;
            if kept == -1 {
                gb *= 0.5;
            }
            kept = -1;
        }
    }
    b
}

/// Collects the output, the events and the dense solution of an integration, step by step.
pub(crate) struct Recorder<'a, const N: usize> {
    output: &'a Output,
    next_time: usize,
    forward: bool,
    events: &'a [Event<N>],
    /// Each event function's value at the last accepted state.
    previous_values: Vec<f64>,
    /// Each event function's value at the state of the step being recorded.
    new_values: Vec<f64>,
    t: Vec<f64>,
    y: Vec<[f64; N]>,
    hits: Vec<EventHit<N>>,
    dense: Option<DenseSolution<N>>,
    /// Set when the output could not grow (an allocation failed): nothing more is recorded
    /// and the solution's status says so.
    out_of_memory: bool,
    /// The start of the span.
    start: f64,
}

impl<'a, const N: usize> Recorder<'a, N> {
    pub(crate) fn new(
        output: &'a Output,
        events: &'a [Event<N>],
        t_span: (f64, f64),
        y0: &[f64; N],
        dense: Option<InterpolantKind>,
    ) -> Self {
        let (t0, _) = t_span;
        let mut recorder = Self {
            output,
            next_time: 0,
            forward: t_span.1 > t0,
            events,
            previous_values: events.iter().map(|e| e.value(t0, y0)).collect(),
            new_values: vec![0.0; events.len()],
            t: Vec::new(),
            y: Vec::new(),
            hits: Vec::new(),
            dense: dense.map(DenseSolution::new),
            out_of_memory: false,
            start: t0,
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
        if self.dense.is_some() {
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
    /// [`Recorder::needs_interpolant_for`]. Returns the index and time of a terminal event
    /// that ends the integration inside the step.
    pub(crate) fn step<const K: usize>(
        &mut self,
        step: &StepInterpolant<N, K>,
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
            let earlier = |other: f64| if self.forward { t < other } else { t > other };
            if event.terminal {
                if terminal.is_none_or(|(_, other)| earlier(other)) {
                    terminal = Some((index, t));
                }
            } else {
                let y = if t == t_new { *y_new } else { step.evaluate(t) };
                self.hits.push(EventHit {
                    index,
                    name: event.name.clone(),
                    t,
                    y,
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
                t: self.t.last().copied().unwrap_or(self.start),
                points,
            }),
            (None, status) => status,
        };
        Solution {
            t: self.t,
            y: self.y,
            status,
            stats,
            events: self.hits,
            dense: self.dense,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
