//! The smallest and largest separation, extension, tension, pitch and roll of a run, over
//! every step's interpolant, reduced while the run integrates.

use nalgebra::Vector3;

use crate::model::{Relative, RelativeState, attitude};
use crate::ode::OdeSystem;
use crate::ode::events::locate_zero;
use crate::params::Params;
use crate::simulate::{RunObserver, SatelliteStep};

/// The least and greatest value of one quantity over a run, and when they occur.
///
/// Ties keep the earliest time (in the order of integration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extreme {
    /// The least value (the quantity's unit).
    pub min: f64,
    /// Its time, s.
    pub t_min: f64,
    /// The greatest value (the quantity's unit).
    pub max: f64,
    /// Its time, s.
    pub t_max: f64,
}

impl Extreme {
    fn at(value: f64, t: f64) -> Self {
        Self {
            min: value,
            t_min: t,
            max: value,
            t_max: t,
        }
    }

    fn include(&mut self, value: f64, t: f64) {
        if value < self.min {
            self.min = value;
            self.t_min = t;
        }
        if value > self.max {
            self.max = value;
            self.t_max = t;
        }
    }
}

/// The extremes of a run's attitude ([`crate::model::Attitude`]'s definitions) and of its
/// spring's tension, over the whole motion integrated: every step's ends and, inside each
/// step, its interpolant at the zeros of each quantity's rate. The values are those of the interpolant: they agree with
/// the states there to the integrator's dense-output accuracy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// Separation `|d|`, m.
    pub separation: Extreme,
    /// Spring extension `|d| - l`, m, at the formulation's precision (as
    /// [`crate::Trajectory::extension`]).
    pub extension: Extreme,
    /// The spring's tension `k (|d| - l) + mu d|d|/dt`, N (the quantity whose falling
    /// through zero is [`crate::BuiltinEvent::Slack`]): positive when the spring pulls. A run
    /// whose least tension is below zero went slack, at a slack event, unless it started
    /// slack and never pulled again.
    pub tension: Extreme,
    /// Pitch, rad, in `(-pi, pi]`. A motion that tumbles through `+-pi` jumps there without
    /// a zero of its rate: its extremes are then the largest and least values at the points
    /// each step samples (its ends and quarters), within a quarter step's turn of `+-pi`.
    pub pitch: Extreme,
    /// Roll, rad, in `[-pi/2, pi/2]`.
    pub roll: Extreme,
}

/// Interior points of each step at which the rates are sampled, as fractions of the step:
/// a rate's sign change between two of them (or the ends) brackets an extremum. Four
/// intervals per step resolve every extremum of motions whose fastest rate turns by less
/// than about a radian per step, which the integrators' accuracy already asks for.
const INTERIOR: [f64; 3] = [0.25, 0.5, 0.75];

/// The quantities whose extremes are sought where their rates vanish: the separation (and
/// the extension with it), the pitch, the roll and the tension.
const RATES: usize = 4;

/// The values and rates of a state.
#[derive(Debug, Clone, Copy)]
struct Sample {
    t: f64,
    separation: f64,
    extension: f64,
    tension: f64,
    pitch: f64,
    roll: f64,
    /// `d|d|/dt` (the extension's rate too), the pitch's, the roll's and the tension's
    /// rates.
    rates: [f64; RATES],
}

impl Sample {
    fn new(params: &Params, t: f64, relative: &RelativeState, extension: f64) -> Self {
        let a = attitude(params, relative);
        let rate = a.separation_rate;
        // The tension's rate k |d|' + mu |d|'', with |d|'' = (|d'|^2 - |d|'^2)/|d| + d.d''/|d|
        // from the relative model's d'' (needed only with friction).
        let tension_rate = if params.mu == 0.0 {
            params.k * rate
        } else {
            let mut f = [0.0; 12];
            Relative::new(*params).rhs(t, &relative.to_flat(), &mut f);
            let (d, u) = (&relative.separation_vector, &relative.separation_velocity);
            let d_accel = Vector3::new(f[9], f[10], f[11]);
            let rho = a.separation;
            let acceleration = (u.norm_squared() - rate * rate) / rho + d.dot(&d_accel) / rho;
            params.k * rate + params.mu * acceleration
        };
        Self {
            t,
            separation: a.separation,
            extension,
            tension: params.k * extension + params.mu * rate,
            pitch: a.pitch,
            roll: a.roll,
            rates: [rate, a.pitch_rate, a.roll_rate, tension_rate],
        }
    }
}

/// The [`RunObserver`] that reduces a run to its [`Extremes`].
pub(crate) struct ExtremesObserver {
    params: Params,
    /// The extremes so far (`None` before the start).
    extremes: Option<Extremes>,
    /// The last step's end (the start before any step).
    previous: Option<Sample>,
}

impl ExtremesObserver {
    pub(crate) fn new(params: Params) -> Self {
        Self {
            params,
            extremes: None,
            previous: None,
        }
    }

    /// The extremes over the steps seen, `None` if the run never started.
    pub(crate) fn extremes(&self) -> Option<Extremes> {
        self.extremes
    }

    fn include(&mut self, s: &Sample, which: [bool; RATES]) {
        let e = self.extremes.get_or_insert(Extremes {
            separation: Extreme::at(s.separation, s.t),
            extension: Extreme::at(s.extension, s.t),
            tension: Extreme::at(s.tension, s.t),
            pitch: Extreme::at(s.pitch, s.t),
            roll: Extreme::at(s.roll, s.t),
        });
        if which[0] {
            e.separation.include(s.separation, s.t);
            e.extension.include(s.extension, s.t);
        }
        if which[1] {
            e.pitch.include(s.pitch, s.t);
        }
        if which[2] {
            e.roll.include(s.roll, s.t);
        }
        if which[3] {
            e.tension.include(s.tension, s.t);
        }
    }
}

impl RunObserver for ExtremesObserver {
    fn needs_interpolant(&self) -> bool {
        true
    }

    fn start(&mut self, t: f64, relative: &RelativeState, extension: f64) {
        let s = Sample::new(&self.params, t, relative, extension);
        self.include(&s, [true; RATES]);
        self.previous = Some(s);
    }

    fn step(&mut self, step: &SatelliteStep<'_>) {
        let params = self.params;
        let sample = |t: f64| {
            step.at(t)
                .map(|(relative, extension)| Sample::new(&params, t, &relative, extension))
        };
        let Some(end) = sample(step.t_new) else {
            return;
        };
        let Some(start) = self.previous.replace(end) else {
            return;
        };
        self.include(&end, [true; RATES]);
        let (t_old, h) = (start.t, step.t_new - start.t);
        let mut points = [start; INTERIOR.len() + 2];
        for (point, theta) in points[1..].iter_mut().zip(INTERIOR) {
            // Without an interpolant only the ends count.
            let Some(inside) = sample(t_old + theta * h) else {
                return;
            };
            *point = inside;
        }
        points[INTERIOR.len() + 1] = end;
        for inside in &points[1..=INTERIOR.len()] {
            self.include(inside, [true; RATES]);
        }
        for pair in points.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            for q in 0..RATES {
                let (ra, rb) = (a.rates[q], b.rates[q]);
                if ra * rb >= 0.0 {
                    continue;
                }
                let rate = |t: f64| sample(t).map_or(0.0, |s| s.rates[q]);
                let t = locate_zero(rate, a.t, ra, b.t, rb);
                if let Some(s) = sample(t) {
                    let mut which = [false; RATES];
                    which[q] = true;
                    self.include(&s, which);
                }
            }
        }
    }
}
