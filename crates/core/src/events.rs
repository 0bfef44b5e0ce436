//! Events of a simulation: conditions on the satellite's state or attitude that the
//! integration watches on every step, located on the step's interpolant.
//!
//! A [`SatelliteEvent`] is a function of the satellite's state whose zeros are the event's
//! occurrences: a built-in one ([`BuiltinEvent`]: impact, slack, a separation, an extension,
//! a pitch or a roll reached, periapsis and apoapsis of the centre of mass), computed from the
//! formulation's own state at its full precision, or the caller's own function of the state
//! in the output frame, of the relative state or of the attitude. Each counts the zeros
//! crossed in its [`Direction`] and may stop the integration at its `n`-th occurrence
//! (scipy's integer `terminal`).
//!
//! Every zero on a step's interpolant is found, not only a sign change between the step's
//! ends: the step is sampled and each extremum near zero searched, with the guarantee, the
//! cost, the rule at the start (a zero at `t0` is an occurrence of a non-terminal event, as
//! in scipy, never the end of a run) and the terminal rule (the first zero inside a step) of
//! [`Event`]. The caller's functions are searched on every step. A built-in event has a
//! screen: from what is known at a step's two ends, bounds of the motion over the step (the
//! spring's oscillator energy, the angular momenta, the centre of mass's Keplerian range)
//! prove on most steps that its quantity keeps its sign, or crosses once where the crossing
//! does not count, and such a step is not searched and builds no interpolant for it (for
//! Dop853 three evaluations of the system, for Rkn12 34): the default impact event builds none
//! on an orbit clear of the planet. The bounds are those of the exact motion through the
//! step's ends: a dip of the interpolant through zero shallower than the integration's own
//! error may be passed over. The bounds are those of the satellite's own forces: with forces
//! added ([`crate::SimulationOptions::forces`]) built-in events are searched on every step.
//!
//! ```
//! use springsat::events::SatelliteEvent;
//! use springsat::ode::Direction;
//! use springsat::{Initial, Params, SimulationOptions, radial, simulate};
//!
//! let p = Params { k: 0.07, ..Params::default() };
//! let eq = radial(&p, 7_000_002.0)?;
//! let mut start = eq.relative_state();
//! start.separation_velocity.x += 1e-3; // the spring oscillates about its equilibrium
//! let options = SimulationOptions::default().with_events(vec![
//!     SatelliteEvent::impact(),
//!     // Stop at the third time the extension falls back through its equilibrium value.
//!     SatelliteEvent::extension(eq.extension() + 1e-3)
//!         .direction(Direction::Falling)
//!         .terminal_after(3),
//! ]);
//! let run = simulate(&p, &Initial::Relative(start), (0.0, 1000.0), &options)?;
//! assert_eq!(run.events.len(), 3);
//! assert_eq!(run.status.code(), 1);
//! # Ok::<(), springsat::Error>(())
//! ```

mod screen;

use std::fmt;
use std::sync::Arc;

use screen::{BuiltinScreen, Watched};

use crate::error::{Error, Result};
use crate::frames::inertial_to_rotating;
use crate::model::{Attitude, Model, RelativeState, attitude, orbital_angles};
use crate::ode::{Direction, Event};
use crate::physics::Link;
use crate::simulate::Frame;
use crate::state::FlatState;

/// The events the model computes itself, from the formulation's own state (no call of the
/// caller's code per step). Values are in SI units: m for lengths, rad for angles.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum BuiltinEvent {
    /// Either point reaches the planet's surface: `min(|r1|, |r2|) - R` falls through zero
    /// (watched as `min(|r1|^2, |r2|^2) - R^2`, which crosses zero at the same time; the
    /// relative and inertial models spare two square roots per step with it). Terminal and
    /// falling by default.
    Impact,
    /// The spring's tension `k (|d| - l) + mu d|d|/dt` (N) falls through zero (falling by
    /// default): the spring stops pulling. Without friction that is the extension falling
    /// through zero. The model's spring also pushes when compressed, so the motion goes on.
    Slack,
    /// The separation `|d|` crosses this value, m (positive): computed as the extension
    /// minus `value - l`, at the extension's precision.
    Separation(f64),
    /// The extension `|d| - l` crosses this value, m, at the formulation's precision of the
    /// extension (an ulp of `|d|` for the relative and deviation formulations).
    Extension(f64),
    /// The pitch (the in-plane angle of `d` from the local vertical, see [`Attitude`])
    /// crosses this angle, rad: watched as `sin(pitch - angle)` and counted only where
    /// `cos(pitch - angle) > 0`, so a pitch through `angle + pi` or through the wrap at
    /// `+-pi` is no occurrence. Rising is the pitch increasing.
    Pitch(f64),
    /// The roll (the out-of-plane angle of `d`, in `[-pi/2, pi/2]`) crosses this angle, rad.
    Roll(f64),
    /// Periapsis of the centre of mass: the radial velocity `R . V` rises through zero.
    Periapsis,
    /// Apoapsis of the centre of mass: the radial velocity `R . V` falls through zero.
    Apoapsis,
}

impl BuiltinEvent {
    /// The event's name, as in messages and in Python: "impact", "slack", "separation",
    /// "extension", "pitch", "roll", "periapsis" or "apoapsis".
    pub const fn as_str(self) -> &'static str {
        match self {
            BuiltinEvent::Impact => "impact",
            BuiltinEvent::Slack => "slack",
            BuiltinEvent::Separation(_) => "separation",
            BuiltinEvent::Extension(_) => "extension",
            BuiltinEvent::Pitch(_) => "pitch",
            BuiltinEvent::Roll(_) => "roll",
            BuiltinEvent::Periapsis => "periapsis",
            BuiltinEvent::Apoapsis => "apoapsis",
        }
    }

    /// The direction this event counts unless told otherwise: falling for the impact, the
    /// slack and the apoapsis, rising for the periapsis, both for the others.
    pub fn default_direction(self) -> Direction {
        match self {
            BuiltinEvent::Impact | BuiltinEvent::Slack | BuiltinEvent::Apoapsis => {
                Direction::Falling
            }
            BuiltinEvent::Periapsis => Direction::Rising,
            _ => Direction::Any,
        }
    }

    /// The direction fixed by the event's meaning, if any (the impact's, the periapsis' and
    /// the apoapsis').
    fn fixed_direction(self) -> Option<Direction> {
        match self {
            BuiltinEvent::Impact | BuiltinEvent::Periapsis | BuiltinEvent::Apoapsis => {
                Some(self.default_direction())
            }
            _ => None,
        }
    }
}

impl fmt::Display for BuiltinEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BuiltinEvent::Separation(v) | BuiltinEvent::Extension(v) => {
                write!(f, "{}({v} m)", self.as_str())
            }
            BuiltinEvent::Pitch(v) | BuiltinEvent::Roll(v) => {
                write!(f, "{}({v} rad)", self.as_str())
            }
            _ => f.write_str(self.as_str()),
        }
    }
}

/// A caller's function of the time (s) and the state `[r1, r2, v1, v2]` (m, m/s) in the
/// simulation's output frame.
pub type StateFunction = dyn Fn(f64, &FlatState) -> f64 + Send + Sync;
/// A caller's function of the time (s) and the centre of mass and separation (inertial
/// frame), at the formulation's precision.
pub type RelativeFunction = dyn Fn(f64, &RelativeState) -> f64 + Send + Sync;
/// A caller's function of the time (s) and the attitude (with the extension at the
/// formulation's precision).
pub type AttitudeFunction = dyn Fn(f64, &Attitude) -> f64 + Send + Sync;

#[derive(Clone)]
enum Condition {
    Builtin(BuiltinEvent),
    State(Arc<StateFunction>),
    Relative(Arc<RelativeFunction>),
    Attitude(Arc<AttitudeFunction>),
}

impl PartialEq for Condition {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Condition::Builtin(a), Condition::Builtin(b)) => a == b,
            (Condition::State(a), Condition::State(b)) => Arc::ptr_eq(a, b),
            (Condition::Relative(a), Condition::Relative(b)) => Arc::ptr_eq(a, b),
            (Condition::Attitude(a), Condition::Attitude(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

/// An event watched by a simulation: a function of the satellite's state, the directions of
/// its zeros that count, and the occurrence that stops the run (if any).
///
/// Built-in ones come from [`BuiltinEvent`] (`BuiltinEvent::Slack.into()`) or the
/// constructors below; the caller's own from [`SatelliteEvent::on_state`],
/// [`SatelliteEvent::on_relative`] and [`SatelliteEvent::on_attitude`]. Two events are equal
/// when their settings are and their functions are the same built-in or the same closure.
///
/// # Examples
/// The caller's own event on the attitude, and the times it occurred:
/// ```
/// use springsat::events::SatelliteEvent;
/// use springsat::{Initial, Params, SimulationOptions, radial, simulate};
///
/// let p = Params { k: 0.07, ..Params::default() };
/// let eq = radial(&p, 7_000_002.0)?;
/// let mut start = eq.relative_state();
/// start.separation_velocity.y += 1e-3; // the satellite starts to swing in pitch, m/s
/// // The pitch crossing zero: the swing passing the local vertical.
/// let vertical = SatelliteEvent::on_attitude("vertical", |_, a| a.pitch);
/// let options = SimulationOptions::default().with_events(vec![vertical]);
/// let run = simulate(&p, &Initial::Relative(start), (0.0, 8000.0), &options)?;
/// assert!(!run.events.is_empty());
/// for event in &run.events {
///     let pitch = springsat::model::attitude(&p, &event.relative).pitch;
///     assert!(pitch.abs() < 1e-9, "{pitch} rad at {} s", event.t);
/// }
/// # Ok::<(), springsat::Error>(())
/// ```
///
/// # Errors
/// An event's settings are checked when a simulation starts: a built-in value that breaks
/// its rule (a separation that is not positive and finite, an extension or a pitch that is
/// not finite, a roll outside `[-pi/2, pi/2]`) or a direction set against the one an event's
/// meaning fixes (the impact's, the periapsis', the apoapsis') is an
/// [`Error::InvalidSetting`] of [`crate::simulate()`] naming `events`, with the event's place
/// and name in the rule.
/// ```
/// use springsat::events::SatelliteEvent;
/// use springsat::{Error, Initial, Params, SimulationOptions, radial, simulate};
///
/// let p = Params::default();
/// let start = Initial::Relative(radial(&p, 7_000_002.0)?.relative_state());
/// let events = vec![SatelliteEvent::separation(-1.0)];
/// let options = SimulationOptions::default().with_events(events);
/// let refused = simulate(&p, &start, (0.0, 600.0), &options);
/// assert!(matches!(refused, Err(Error::InvalidSetting { name: "events", .. })));
/// # Ok::<(), Error>(())
/// ```
#[derive(Clone, PartialEq)]
pub struct SatelliteEvent {
    name: String,
    condition: Condition,
    direction: Direction,
    terminal: usize,
}

impl From<BuiltinEvent> for SatelliteEvent {
    /// The built-in event with its default direction ([`BuiltinEvent::default_direction`]),
    /// terminal at its first occurrence for the impact, not terminal otherwise.
    fn from(event: BuiltinEvent) -> Self {
        Self {
            name: event.as_str().to_string(),
            condition: Condition::Builtin(event),
            direction: event.default_direction(),
            terminal: usize::from(event == BuiltinEvent::Impact),
        }
    }
}

impl SatelliteEvent {
    /// [`BuiltinEvent::Impact`]: terminal.
    pub fn impact() -> Self {
        BuiltinEvent::Impact.into()
    }

    /// [`BuiltinEvent::Slack`].
    pub fn slack() -> Self {
        BuiltinEvent::Slack.into()
    }

    /// [`BuiltinEvent::Separation`]: `|d|` crosses `value`, m.
    pub fn separation(value: f64) -> Self {
        BuiltinEvent::Separation(value).into()
    }

    /// [`BuiltinEvent::Extension`]: `|d| - l` crosses `value`, m.
    pub fn extension(value: f64) -> Self {
        BuiltinEvent::Extension(value).into()
    }

    /// [`BuiltinEvent::Pitch`]: the pitch crosses `angle`, rad.
    pub fn pitch(angle: f64) -> Self {
        BuiltinEvent::Pitch(angle).into()
    }

    /// [`BuiltinEvent::Roll`]: the roll crosses `angle`, rad.
    pub fn roll(angle: f64) -> Self {
        BuiltinEvent::Roll(angle).into()
    }

    /// [`BuiltinEvent::Periapsis`].
    pub fn periapsis() -> Self {
        BuiltinEvent::Periapsis.into()
    }

    /// [`BuiltinEvent::Apoapsis`].
    pub fn apoapsis() -> Self {
        BuiltinEvent::Apoapsis.into()
    }

    /// An event named `name` whose occurrences are the zeros of `g(t, y)`, `y` the state
    /// `[r1, r2, v1, v2]` (m, m/s) in the simulation's output frame at time `t` (s).
    pub fn on_state(
        name: impl Into<String>,
        g: impl Fn(f64, &FlatState) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Self::custom(name, Condition::State(Arc::new(g)))
    }

    /// An event named `name` whose occurrences are the zeros of `g(t, s)`, `s` the centre of
    /// mass and separation (inertial frame) at the formulation's precision.
    pub fn on_relative(
        name: impl Into<String>,
        g: impl Fn(f64, &RelativeState) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Self::custom(name, Condition::Relative(Arc::new(g)))
    }

    /// An event named `name` whose occurrences are the zeros of `g(t, a)`, `a` the
    /// [`Attitude`] (its extension at the formulation's precision).
    pub fn on_attitude(
        name: impl Into<String>,
        g: impl Fn(f64, &Attitude) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Self::custom(name, Condition::Attitude(Arc::new(g)))
    }

    fn custom(name: impl Into<String>, condition: Condition) -> Self {
        Self {
            name: name.into(),
            condition,
            direction: Direction::Any,
            terminal: 0,
        }
    }

    /// This event, stopping the run at its first occurrence (`true`) or never (`false`).
    pub fn terminal(mut self, terminal: bool) -> Self {
        self.terminal = usize::from(terminal);
        self
    }

    /// This event, stopping the run at its `count`-th occurrence (scipy's integer
    /// `terminal`); 0 never stops it.
    pub fn terminal_after(mut self, count: usize) -> Self {
        self.terminal = count;
        self
    }

    /// This event, counting only the zeros crossed in `direction`.
    pub fn direction(mut self, direction: Direction) -> Self {
        self.direction = direction;
        self
    }

    /// This event under another name (in messages and in the trajectory's events).
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The event's name: the built-in's ([`BuiltinEvent::as_str`]) unless renamed.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The built-in event this is, if it is one.
    pub fn builtin(&self) -> Option<BuiltinEvent> {
        match self.condition {
            Condition::Builtin(event) => Some(event),
            _ => None,
        }
    }

    /// The directions of its zeros that count.
    pub fn counted_direction(&self) -> Direction {
        self.direction
    }

    /// The occurrence that stops the run (1 the first), 0 if none does.
    pub fn terminal_count(&self) -> usize {
        self.terminal
    }

    /// Refuses a built-in event's value that breaks its rule, and a direction its meaning
    /// fixes set otherwise; `index` is its place in the list, for the message.
    pub(crate) fn check(&self, index: usize) -> Result<()> {
        let Condition::Builtin(event) = self.condition else {
            return Ok(());
        };
        let rule = match event {
            BuiltinEvent::Separation(v) if !(v.is_finite() && v > 0.0) => {
                format!("the separation must be positive and finite, m; got {v}")
            }
            BuiltinEvent::Extension(v) | BuiltinEvent::Pitch(v) if !v.is_finite() => {
                format!("the value must be finite; got {v}")
            }
            BuiltinEvent::Roll(v) if v.is_nan() || v.abs() > std::f64::consts::FRAC_PI_2 => {
                format!("the roll angle must be in [-pi/2, pi/2] rad; got {v}")
            }
            _ => match event.fixed_direction() {
                Some(fixed) if fixed != self.direction => format!(
                    "its direction is {fixed:?} by definition; got {:?}",
                    self.direction
                ),
                _ => return Ok(()),
            },
        };
        Err(Error::InvalidSetting {
            name: "events",
            rule: format!("event {index} ({}): {rule}", self.name),
        })
    }

    /// The integrator's event on `model`'s state, with output in `frame`.
    pub(crate) fn ode_event<M: Model + Clone + Send + Sync + 'static>(
        &self,
        model: M,
        frame: Frame,
    ) -> Event<12> {
        let params = *model.params();
        let name = self.name.clone();
        let event = match &self.condition {
            Condition::Builtin(builtin) => {
                // The screens bound the motion under the model's own forces: with forces
                // added, every step is searched.
                let screenable = model.forces().is_empty();
                let velocity_independent = model
                    .satellite()
                    .capabilities()
                    .velocity_dependent
                    .is_none();
                let screen_model = model.clone();
                let screened = move |event: Event<12>, watched| {
                    if screenable {
                        event.screened(BuiltinScreen::new(screen_model.clone(), watched))
                    } else {
                        event
                    }
                };
                match *builtin {
                    BuiltinEvent::Impact => {
                        let surface = params.planet_radius * params.planet_radius;
                        // The squares cross zero where the radii do, in the same direction.
                        let event = Event::new(name, move |t, y: &FlatState| {
                            model.lowest_radius_squared(t, y) - surface
                        });
                        screened(event, Watched::Impact)
                    }
                    BuiltinEvent::Slack if velocity_independent => {
                        let event = Event::new(name, move |t, y: &FlatState| model.extension(t, y));
                        screened(event, Watched::Extension { offset: 0.0 })
                    }
                    BuiltinEvent::Slack => {
                        let event = Event::new(name, move |t, y: &FlatState| {
                            let s = model.relative_state(t, y);
                            let rho = s.separation_vector.norm();
                            let rate = s.separation_vector.dot(&s.separation_velocity) / rho;
                            model.satellite().link.tension(model.extension(t, y), rate)
                        });
                        screened(event, Watched::Tension)
                    }
                    BuiltinEvent::Separation(value) => {
                        let offset = value - params.l;
                        let event = Event::new(name, move |t, y: &FlatState| {
                            model.extension(t, y) - offset
                        });
                        screened(event, Watched::Extension { offset })
                    }
                    BuiltinEvent::Extension(value) => {
                        let event =
                            Event::new(name, move |t, y: &FlatState| model.extension(t, y) - value);
                        screened(event, Watched::Extension { offset: value })
                    }
                    BuiltinEvent::Pitch(angle) => {
                        // A zero of sin(pitch - angle) with cos(pitch - angle) > 0 is the
                        // pitch at `angle`; the other zero is `angle + pi`.
                        let pitch_minus = move |model: &M, t: f64, y: &FlatState| {
                            orbital_angles(&model.relative_state(t, y)).map(|(p, _)| p - angle)
                        };
                        let accepting = model.clone();
                        let event = Event::new(name, move |t, y: &FlatState| {
                            pitch_minus(&model, t, y).map_or(f64::NAN, f64::sin)
                        })
                        .accepting(move |t, y| {
                            pitch_minus(&accepting, t, y).is_some_and(|x| x.cos() > 0.0)
                        });
                        screened(event, Watched::Pitch { angle })
                    }
                    BuiltinEvent::Roll(angle) => {
                        let event = Event::new(name, move |t, y: &FlatState| {
                            orbital_angles(&model.relative_state(t, y))
                                .map_or(f64::NAN, |(_, r)| r - angle)
                        });
                        screened(event, Watched::Roll { angle })
                    }
                    BuiltinEvent::Periapsis | BuiltinEvent::Apoapsis => {
                        let event = Event::new(name, move |t, y: &FlatState| {
                            let s = model.relative_state(t, y);
                            s.com.dot(&s.com_velocity)
                        });
                        screened(event, Watched::RadialVelocity)
                    }
                }
            }
            Condition::State(g) => {
                let g = Arc::clone(g);
                Event::new(name, move |t, y: &FlatState| {
                    g(t, &output_state(&model, frame, t, y))
                })
            }
            Condition::Relative(g) => {
                let g = Arc::clone(g);
                Event::new(name, move |t, y: &FlatState| {
                    g(t, &model.relative_state(t, y))
                })
            }
            Condition::Attitude(g) => {
                let g = Arc::clone(g);
                Event::new(name, move |t, y: &FlatState| {
                    let a = Attitude {
                        extension: model.extension(t, y),
                        ..attitude(&params, &model.relative_state(t, y))
                    };
                    g(t, &a)
                })
            }
        };
        event
            .direction(self.direction)
            .terminal_after(self.terminal)
    }
}

impl fmt::Debug for SatelliteEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let condition = match &self.condition {
            Condition::Builtin(event) => format!("{event:?}"),
            Condition::State(_) => "a function of the state".to_string(),
            Condition::Relative(_) => "a function of the relative state".to_string(),
            Condition::Attitude(_) => "a function of the attitude".to_string(),
        };
        f.debug_struct("SatelliteEvent")
            .field("name", &self.name)
            .field("condition", &condition)
            .field("direction", &self.direction)
            .field("terminal", &self.terminal)
            .finish()
    }
}

/// The state `[r1, r2, v1, v2]` (m, m/s) in `frame` of `model`'s state `y` at time `t` (s).
pub(crate) fn output_state<M: Model>(model: &M, frame: Frame, t: f64, y: &FlatState) -> FlatState {
    let inertial = model.to_inertial(t, y);
    match frame {
        Frame::Inertial => inertial.to_flat(),
        Frame::Rotating { omega } => inertial_to_rotating(&inertial, omega, t).to_flat(),
    }
}
