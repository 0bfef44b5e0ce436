//! Many simulations at once: one span and one set of options, per-run parameters, starts and
//! formulations, run on every core (with the default `parallel` feature) into preallocated
//! run-major arrays, with one interrupt for all, a counter of runs done, and optionally each
//! run's extremes reduced while it integrates.
//!
//! Every run is exactly [`simulate`](crate::simulate()) of its inputs: the results are the same
//! bits whatever the number of threads.
//!
//! ```
//! use springsat::ensemble::{Control, EnsembleOptions, Run, simulate_many};
//! use springsat::{Initial, Params, SimulationOptions, radial};
//!
//! let p = Params { k: 0.07, mu: 0.01, ..Params::default() };
//! let eq = radial(&p, 7_000_002.0)?;
//! let runs: Vec<Run> = (0..4)
//!     .map(|i| {
//!         let mut start = eq.relative_state();
//!         start.separation_velocity.z += 1e-4 * f64::from(i);
//!         Run { params: p, initial: Initial::Relative(start), formulation: None }
//!     })
//!     .collect();
//! let options = SimulationOptions::default().with_t_eval(vec![0.0, 500.0, 1000.0]);
//! let ensemble = EnsembleOptions::default().with_threads(2).with_extremes(true);
//! let result = simulate_many(&runs, (0.0, 1000.0), &options, &ensemble, &Control::new())?;
//! let roll = result.extremes.as_ref().unwrap()[3].roll;
//! println!("run 3: roll from {:.2e} to {:.2e} rad, ends at {} s", roll.min, roll.max, result.t_final[3]);
//! assert_eq!(result.lengths, vec![3; 4]);
//! # Ok::<(), springsat::Error>(())
//! ```

mod extremes;
mod lanes;

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use extremes::ExtremesObserver;
pub use extremes::{Extreme, Extremes};

use crate::error::{Error, Result};
use crate::model::RelativeState;
use crate::ode::driver::progress_hook;
use crate::ode::{NoProgress, Progress, Stats, Status};
use crate::params::Params;
use crate::simd::SimdPath;
use crate::simulate::{
    Formulation, Initial, RunObserver, SimulationOptions, TrajectoryEvent, check_method,
    check_output_size, check_shared_settings, simulate_observed,
};
use crate::state::FlatState;

/// One run of an ensemble: its parameters, its start, and optionally its own formulation
/// (for example a deviation from its own stationary motion), which replaces
/// [`SimulationOptions::formulation`] for this run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// The physical parameters.
    pub params: Params,
    /// The initial state, at the span's start.
    pub initial: Initial,
    /// The equations integrated; `None` takes the options' formulation.
    pub formulation: Option<Formulation>,
}

/// How an ensemble runs: [`EnsembleOptions::default`] (every core, no extremes), changed by
/// setting its public fields or by the chained `with_*` setters
/// (`EnsembleOptions::default().with_threads(2).with_extremes(true)`; a struct literal
/// cannot build it outside this crate, so that later fields are no breaking change).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct EnsembleOptions {
    /// Threads of the pool that runs the ensemble; `None` takes rayon's global pool (every
    /// core). Zero is an error. Without the `parallel` feature the runs go one after
    /// another on the calling thread, whatever this says.
    pub threads: Option<usize>,
    /// Whether to compute each run's [`Extremes`] (which makes every step build its
    /// interpolant: for Dop853, three more evaluations of the system per step, counted in
    /// the run's [`Stats`]).
    pub extremes: bool,
    /// How many runs are integrated together, in the lanes of the processor's vector
    /// instructions: 1 (the default) integrates each run alone; 4 or 8 integrate that many
    /// runs in lock-step, each with its own steps, which makes each run cheaper (measured in
    /// BENCHMARKS.md) and changes no result: every run is the same bits as alone, whatever
    /// the lanes, the threads and the instruction set. Lanes integrate the runs by RKN12 or
    /// DOP853 ([`crate::Method::Rkn12`], [`crate::Method::Dop853`], or
    /// [`crate::Method::Auto`], which resolves to one of them) in the relative formulation,
    /// without dense output; the other runs go alone.
    pub lanes: usize,
    /// The instruction set of the lanes; `None` takes [`SimdPath::detect`]'s (AVX2 where the
    /// processor has it, else the baseline, or the one the environment variable
    /// `SPRINGSAT_SIMD` forces).
    pub simd: Option<SimdPath>,
    /// The most output points the whole ensemble may hold: runs times output times
    /// ([`DEFAULT_MAX_TOTAL_OUTPUT_POINTS`] by default; each point takes
    /// [`ENSEMBLE_POINT_BYTES`] bytes). Checked before anything is allocated, as
    /// [`SimulationOptions::max_output_points`] is for each run: an ensemble above it is
    /// refused with an error naming `t_eval`; raise this to allow it.
    pub max_total_output_points: usize,
}

/// The default of [`EnsembleOptions::max_total_output_points`]: ten million points, about
/// 2 GB of results ([`ENSEMBLE_POINT_BYTES`] each), the same number as
/// [`crate::DEFAULT_MAX_OUTPUT_POINTS`] for one run.
pub const DEFAULT_MAX_TOTAL_OUTPUT_POINTS: usize = 10_000_000;

/// The bytes one output point of one run takes in an [`Ensemble`]: the state in the output
/// frame, the relative state and the extension (`96 + 96 + 8`).
pub const ENSEMBLE_POINT_BYTES: usize = std::mem::size_of::<FlatState>()
    + std::mem::size_of::<RelativeState>()
    + std::mem::size_of::<f64>();

impl Default for EnsembleOptions {
    fn default() -> Self {
        Self {
            threads: None,
            extremes: false,
            lanes: 1,
            simd: None,
            max_total_output_points: DEFAULT_MAX_TOTAL_OUTPUT_POINTS,
        }
    }
}

impl EnsembleOptions {
    /// These options with the thread count, [`EnsembleOptions::threads`] (a value or `None`).
    #[must_use]
    pub fn with_threads(mut self, threads: impl Into<Option<usize>>) -> Self {
        self.threads = threads.into();
        self
    }

    /// These options with `lanes` runs integrated together, [`EnsembleOptions::lanes`].
    #[must_use]
    pub fn with_lanes(mut self, lanes: usize) -> Self {
        self.lanes = lanes;
        self
    }

    /// These options with the lanes' instruction set, [`EnsembleOptions::simd`].
    #[must_use]
    pub fn with_simd(mut self, simd: impl Into<Option<SimdPath>>) -> Self {
        self.simd = simd.into();
        self
    }

    /// These options with the limit of the ensemble's output points,
    /// [`EnsembleOptions::max_total_output_points`].
    #[must_use]
    pub fn with_max_total_output_points(mut self, points: usize) -> Self {
        self.max_total_output_points = points;
        self
    }

    /// These options with or without the extremes, [`EnsembleOptions::extremes`].
    #[must_use]
    pub fn with_extremes(mut self, extremes: bool) -> Self {
        self.extremes = extremes;
        self
    }
}

/// The shared control of a running ensemble, for other threads: an interrupt seen by every
/// run (each asks about every 64 steps, as [`crate::simulate_with_interrupt`] does), and a
/// counter of runs done.
#[derive(Debug, Default)]
pub struct Control {
    interrupted: AtomicBool,
    done: AtomicUsize,
}

impl Control {
    /// A control not interrupted, with no run done.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every run to stop: each ends with [`crate::ode::Failure::Interrupted`] and what
    /// it computed so far.
    pub fn interrupt(&self) {
        self.interrupted.store(true, Ordering::Relaxed);
    }

    /// Whether [`Control::interrupt`] was called.
    pub fn is_interrupted(&self) -> bool {
        self.interrupted.load(Ordering::Relaxed)
    }

    /// The runs finished (whatever their status) by the ensembles this control was given.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
}

/// Each run's driver hook: `Break` once [`Control::interrupt`] was called, whatever the
/// progress.
impl Progress for Control {
    fn report(&self, _done: f64, _total: f64) -> ControlFlow<()> {
        if self.is_interrupted() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// The results of an ensemble, run-major: run `i`'s output points are at
/// `i * t.len() .. i * t.len() + lengths[i]` of `y`, `relative` and `extension`; the rest of
/// its block (after an early stop) is NaN, the no-value marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Ensemble {
    /// The output times shared by every run, s (empty without `t_eval`: no trajectory kept).
    pub t: Vec<f64>,
    /// Output points each run reached.
    pub lengths: Vec<usize>,
    /// States `[r1, r2, v1, v2]` (m, m/s) in the output frame, `runs * t.len()`.
    pub y: Vec<FlatState>,
    /// Centre of mass and separation (inertial frame) at the formulation's precision,
    /// `runs * t.len()`.
    pub relative: Vec<RelativeState>,
    /// The spring's extension `|d| - l` (m) at the formulation's precision, `runs * t.len()`.
    pub extension: Vec<f64>,
    /// The time each run's last state was reached, s (see [`crate::Trajectory::t_final`]);
    /// NaN for a run whose input was refused.
    pub t_final: Vec<f64>,
    /// Each run's last state, `[r1, r2, v1, v2]` (m, m/s) in the output frame; NaN for a run
    /// whose input was refused.
    pub y_final: Vec<FlatState>,
    /// Each run's last centre of mass and separation (inertial frame); NaN for a run whose
    /// input was refused.
    pub relative_final: Vec<RelativeState>,
    /// How each run ended, or why its own input (parameters, start, formulation) was refused.
    pub status: Vec<std::result::Result<Status, Error>>,
    /// What each run cost (zero for a run whose input was refused).
    pub stats: Vec<Stats>,
    /// Where each run became stiff, if it did ([`crate::Trajectory::stiff_at`]).
    pub stiff_at: Vec<Option<f64>>,
    /// The events of each run, in time order.
    pub events: Vec<Vec<TrajectoryEvent>>,
    /// Each run's extremes, when asked for (NaN for a run whose input was refused).
    pub extremes: Option<Vec<Extremes>>,
}

impl Ensemble {
    /// The number of runs.
    pub fn runs(&self) -> usize {
        self.status.len()
    }

    /// The first time (s) at which each run met the event named `name`, `None` where it did
    /// not.
    pub fn first_event_times(&self, name: &str) -> Vec<Option<f64>> {
        self.events
            .iter()
            .map(|events| events.iter().find(|e| e.name == name).map(|e| e.t))
            .collect()
    }
}

/// Simulates every run of `runs` over `t_span` (s) with `options` (a run's own formulation
/// replacing the options'), as [`crate::simulate()`] would one by one, on `ensemble.threads`
/// threads, stopping every run when `control` is interrupted.
///
/// Without `t_eval` no trajectory is kept, only each run's last state, statistics, events
/// and extremes.
///
/// # Examples
/// A run whose own input breaks a rule gets the error as its status; the others run.
/// ```
/// use springsat::ensemble::{Control, EnsembleOptions, Run, simulate_many};
/// use springsat::{Error, Initial, Params, SimulationOptions, radial};
///
/// let p = Params::default();
/// let start = Initial::Relative(radial(&p, 7_000_002.0)?.relative_state());
/// let bad = Params { m1: -1.0, ..p };
/// let runs = [
///     Run { params: p, initial: start, formulation: None },
///     Run { params: bad, initial: start, formulation: None },
/// ];
/// let options = SimulationOptions::default();
/// let ensemble = EnsembleOptions::default();
/// let ens = simulate_many(&runs, (0.0, 600.0), &options, &ensemble, &Control::new())?;
/// assert!(ens.status[0].as_ref().is_ok_and(|s| s.is_success()));
/// assert!(matches!(ens.status[1], Err(Error::InvalidParameter { name: "m1", .. })));
/// assert!(ens.t_final[1].is_nan()); // the refused run's slots keep the no-value marker
/// # Ok::<(), Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidSetting`], before any run starts: the errors of [`check_settings`] (a
/// setting shared by every run that breaks a rule, `ensemble.threads` of `Some(0)`, an
/// output above [`SimulationOptions::max_output_points`] per run or above
/// [`EnsembleOptions::max_total_output_points`] in all) and of [`check_run_method`] (a run
/// the method cannot integrate, such as RKN12 with friction). [`Error::OutOfMemory`] when
/// the output arrays cannot be allocated.
pub fn simulate_many(
    runs: &[Run],
    t_span: (f64, f64),
    options: &SimulationOptions,
    ensemble: &EnsembleOptions,
    control: &Control,
) -> Result<Ensemble> {
    simulate_many_with_progress(runs, t_span, options, ensemble, control, &NoProgress)
}

/// [`simulate_many`], telling `progress` (the driver's hook type, [`Progress`], here at the
/// ensemble's level) `(runs done, runs in all)` before the first run and after each run, from
/// the threads of the pool; [`ControlFlow::Break`] interrupts `control`, which stops every
/// run (each run's driver polls `control` every [`crate::ode::INTERRUPT_INTERVAL`] step
/// attempts) with [`crate::ode::Failure::Interrupted`].
///
/// # Errors
/// Those of [`simulate_many`].
pub fn simulate_many_with_progress(
    runs: &[Run],
    t_span: (f64, f64),
    options: &SimulationOptions,
    ensemble: &EnsembleOptions,
    control: &Control,
    progress: &dyn Progress,
) -> Result<Ensemble> {
    let path = check_settings(runs.len(), t_span, options, ensemble)?;
    for (index, run) in runs.iter().enumerate() {
        check_run_method(index, &run.params, run.formulation, options)?;
    }
    let t = options.t_eval.clone().unwrap_or_default();
    let n = t.len();
    // Without output times, none: the runs keep their last state only.
    let run_options = SimulationOptions {
        t_eval: Some(t.clone()),
        ..options.clone()
    };
    let count = runs.len();
    let points = count * n; // at most max_total_output_points (check_settings)
    let mut result = Ensemble {
        y: filled(points, [f64::NAN; 12], count, n)?,
        relative: filled(points, nan_relative(), count, n)?,
        extension: filled(points, f64::NAN, count, n)?,
        t,
        lengths: filled(count, 0, count, n)?,
        t_final: filled(count, f64::NAN, count, n)?,
        y_final: filled(count, [f64::NAN; 12], count, n)?,
        relative_final: filled(count, nan_relative(), count, n)?,
        status: filled(count, Ok(Status::Finished), count, n)?,
        stats: filled(count, Stats::default(), count, n)?,
        stiff_at: filled(count, None, count, n)?,
        events: filled(count, Vec::new(), count, n)?,
        extremes: if ensemble.extremes {
            Some(filled(count, NAN_EXTREMES, count, n)?)
        } else {
            None
        },
    };
    let mut slots: Vec<Slot<'_>> = Vec::new();
    slots
        .try_reserve_exact(count)
        .map_err(|_| too_large(count, n))?;
    let Ensemble {
        y,
        relative,
        extension,
        lengths,
        t_final,
        y_final,
        relative_final,
        status,
        stats,
        stiff_at,
        events,
        extremes,
        ..
    } = &mut result;
    let mut y = y.chunks_mut(n.max(1));
    let mut relative = relative.chunks_mut(n.max(1));
    let mut extension = extension.chunks_mut(n.max(1));
    let mut extremes = extremes.as_mut().map(|e| e.iter_mut());
    let mut stiff_at = stiff_at.iter_mut();
    for (((((((length, t_final), y_final), relative_final), status), stats), events), run) in
        lengths
            .iter_mut()
            .zip(t_final.iter_mut())
            .zip(y_final.iter_mut())
            .zip(relative_final.iter_mut())
            .zip(status.iter_mut())
            .zip(stats.iter_mut())
            .zip(events.iter_mut())
            .zip(runs)
    {
        let stiff_at = stiff_at.next().expect("one per run");
        slots.push(Slot {
            run,
            y: y.next().unwrap_or_default(),
            relative: relative.next().unwrap_or_default(),
            extension: extension.next().unwrap_or_default(),
            length,
            t_final,
            y_final,
            relative_final,
            status,
            stats,
            stiff_at,
            events,
            extremes: extremes.as_mut().and_then(Iterator::next),
        });
    }
    let total = count as f64;
    let finished = AtomicUsize::new(0);
    let report = |done: usize| {
        if progress.report(done as f64, total).is_break() {
            control.interrupt();
        }
    };
    report(0);
    let finished_one = || report(finished.fetch_add(1, Ordering::Relaxed) + 1);
    if ensemble.lanes == 1 {
        let work = |slot: Slot<'_>| {
            one_run(slot, t_span, &run_options, control);
            finished_one();
        };
        run_all(slots, ensemble.threads, work)?;
    } else {
        let lanes = ensemble.lanes;
        let group = |slots: Vec<Slot<'_>>| match lanes {
            4 => lanes::run_group::<4>(slots, t_span, &run_options, control, path, &finished_one),
            _ => lanes::run_group::<8>(slots, t_span, &run_options, control, path, &finished_one),
        };
        run_groups(slots, ensemble.threads, lanes, group)?;
    }
    Ok(result)
}

/// Checks the settings that an ensemble of `runs` runs over `t_span` (s) shares, before
/// anything is computed or allocated: the threads, the lanes and their instruction set, the
/// span and the options as [`simulate_many`] reads them, each run's output against
/// [`SimulationOptions::max_output_points`] and the ensemble's, `runs` times the output
/// times, against [`EnsembleOptions::max_total_output_points`]. Returns the instruction set
/// the lanes run on.
///
/// # Errors
/// [`Error::InvalidSetting`] naming the setting that breaks its rule (`threads`, `lanes`,
/// `simd`, `t_eval` for an output above either limit, or the option of `options` at fault).
pub fn check_settings(
    runs: usize,
    t_span: (f64, f64),
    options: &SimulationOptions,
    ensemble: &EnsembleOptions,
) -> Result<SimdPath> {
    if ensemble.threads == Some(0) {
        return Err(Error::InvalidSetting {
            name: "threads",
            rule: "must be at least 1 (or None for every core)".into(),
        });
    }
    if !LANES.contains(&ensemble.lanes) {
        return Err(Error::InvalidSetting {
            name: "lanes",
            rule: format!(
                "must be 1 (each run alone), 4 or 8 (runs integrated together); got {}",
                ensemble.lanes
            ),
        });
    }
    let path = match ensemble.simd {
        Some(path) if !path.is_available() => {
            return Err(Error::InvalidSetting {
                name: "simd",
                rule: format!("{} is not available on this processor", path.as_str()),
            });
        }
        Some(path) => path,
        None if ensemble.lanes > 1 => SimdPath::detect()?,
        None => SimdPath::Baseline,
    };
    // The sizes first: the checks after them copy the output times.
    let n = options.t_eval.as_ref().map_or(0, Vec::len);
    if options.t_eval.is_some() {
        check_output_size(options)?;
    }
    let limit = ensemble.max_total_output_points;
    let points = runs.checked_mul(n);
    if points.is_none_or(|points| points > limit) {
        let bytes = runs as f64 * n as f64 * ENSEMBLE_POINT_BYTES as f64;
        return Err(Error::InvalidSetting {
            name: "t_eval",
            rule: format!(
                "{runs} runs of {n} output times each make {:.3e} output points ({bytes:.3e} \
                 bytes, {ENSEMBLE_POINT_BYTES} per point), above max_total_output_points = \
                 {limit}: ask for fewer runs or output times (a study's finals, events and \
                 extremes need no t_eval), or raise max_total_output_points",
                runs as f64 * n as f64
            ),
        });
    }
    check_shared_settings(t_span, options)?;
    Ok(path)
}

/// Checks that the method of `options` can integrate run `index` of parameters `params` in
/// its formulation (`formulation`, or that of `options` for `None`): RKN12 and Störmer's
/// method take no friction and not the rotating formulation. An ensemble takes one method
/// for all its runs, so one run it cannot integrate refuses the whole ensemble.
///
/// # Errors
/// [`Error::InvalidSetting`] naming `method` and the run.
pub fn check_run_method(
    index: usize,
    params: &Params,
    formulation: Option<Formulation>,
    options: &SimulationOptions,
) -> Result<()> {
    let formulation = formulation.unwrap_or(options.formulation);
    check_method(params, options.method, formulation, &options.forces).map_err(
        |error| match error {
            Error::InvalidSetting { name, rule } => Error::InvalidSetting {
                name,
                rule: format!(
                    "run {index} (the first it cannot integrate): {rule}, or \"auto\", which \
                 chooses for each run"
                ),
            },
            other => other,
        },
    )
}

/// One run and its share of the results, written in place.
struct Slot<'a> {
    run: &'a Run,
    y: &'a mut [FlatState],
    relative: &'a mut [RelativeState],
    extension: &'a mut [f64],
    length: &'a mut usize,
    t_final: &'a mut f64,
    y_final: &'a mut FlatState,
    relative_final: &'a mut RelativeState,
    status: &'a mut std::result::Result<Status, Error>,
    stats: &'a mut Stats,
    stiff_at: &'a mut Option<f64>,
    events: &'a mut Vec<TrajectoryEvent>,
    extremes: Option<&'a mut Extremes>,
}

const NAN_EXTREME: Extreme = Extreme {
    min: f64::NAN,
    t_min: f64::NAN,
    max: f64::NAN,
    t_max: f64::NAN,
};

const NAN_EXTREMES: Extremes = Extremes {
    separation: NAN_EXTREME,
    extension: NAN_EXTREME,
    tension: NAN_EXTREME,
    pitch: NAN_EXTREME,
    roll: NAN_EXTREME,
};

fn nan_relative() -> RelativeState {
    RelativeState::from_flat(&[f64::NAN; 12])
}

/// The error of an ensemble's results that cannot be allocated (`runs` runs of `n` output
/// times).
fn too_large(runs: usize, n: usize) -> Error {
    Error::OutOfMemory {
        what: "the ensemble's results (runs times output times)",
        bytes: runs
            .saturating_mul(n.max(1))
            .saturating_mul(ENSEMBLE_POINT_BYTES),
    }
}

/// A vector of `len` copies of `value`, or an error (for `runs` runs of `n` output times)
/// if it cannot be allocated.
fn filled<T: Clone>(len: usize, value: T, runs: usize, n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| too_large(runs, n))?;
    v.resize(len, value);
    Ok(v)
}

/// Simulates the slot's run and writes its results into the slot; a run refused keeps the
/// slot's no-value markers and gets its error as status.
fn one_run(slot: Slot<'_>, t_span: (f64, f64), options: &SimulationOptions, control: &Control) {
    let run = slot.run;
    let mut observer = slot
        .extremes
        .is_some()
        .then(|| ExtremesObserver::new(run.params));
    let result = simulate_observed(
        &run.params,
        &run.initial,
        t_span,
        options,
        run.formulation.unwrap_or(options.formulation),
        &mut progress_hook(control),
        observer.as_mut().map(|o| o as &mut dyn RunObserver),
    );
    slot.write(result, observer.and_then(|o| o.extremes()));
    control.done.fetch_add(1, Ordering::Relaxed);
}

impl Slot<'_> {
    /// Writes a run's result (and its extremes, if computed) into the slot; a run refused
    /// keeps the slot's no-value markers and gets its error as status.
    fn write(self, result: Result<crate::Trajectory>, extremes: Option<Extremes>) {
        match result {
            Ok(trajectory) => {
                let length = trajectory.t.len();
                self.y[..length].copy_from_slice(&trajectory.y);
                self.relative[..length].copy_from_slice(&trajectory.relative);
                self.extension[..length].copy_from_slice(&trajectory.extension);
                *self.length = length;
                *self.t_final = trajectory.t_final;
                *self.y_final = trajectory.y_final;
                *self.relative_final = trajectory.relative_final;
                *self.status = Ok(trajectory.status);
                *self.stats = trajectory.stats;
                *self.stiff_at = trajectory.stiff_at;
                *self.events = trajectory.events;
                if let (Some(slot), Some(extremes)) = (self.extremes, extremes) {
                    *slot = extremes;
                }
            }
            Err(error) => *self.status = Err(error),
        }
    }

    /// The slot of a run whose input was refused with `error`.
    fn refuse(self, error: Error) {
        *self.status = Err(error);
    }
}

/// The values [`EnsembleOptions::lanes`] takes.
const LANES: [usize; 3] = [1, 4, 8];

/// The runs a group of lanes takes at once: enough for the lanes to stay full while they
/// refill, few enough that every thread gets several groups.
fn group_size(runs: usize, threads: usize, lanes: usize) -> usize {
    runs.div_ceil(4 * threads.max(1))
        .clamp(4 * lanes, 64 * lanes)
}

/// `work` on groups of slots (see [`group_size`]), on a pool of `threads` threads
/// (rayon's global pool for `None`).
#[cfg(feature = "parallel")]
fn run_groups<'a, F>(
    slots: Vec<Slot<'a>>,
    threads: Option<usize>,
    lanes: usize,
    work: F,
) -> Result<()>
where
    F: Fn(Vec<Slot<'a>>) + Sync + Send,
{
    use rayon::prelude::*;
    let all = || {
        let size = group_size(slots.len(), rayon::current_num_threads(), lanes);
        slots.into_par_iter().chunks(size).for_each(&work);
    };
    match threads {
        None => all(),
        Some(threads) => pool(threads)?.install(all),
    }
    Ok(())
}

/// `work` on groups of slots, in run order, on the calling thread.
#[cfg(not(feature = "parallel"))]
fn run_groups<'a, F>(
    slots: Vec<Slot<'a>>,
    _threads: Option<usize>,
    lanes: usize,
    work: F,
) -> Result<()>
where
    F: Fn(Vec<Slot<'a>>),
{
    let size = group_size(slots.len(), 1, lanes);
    let mut slots = slots.into_iter().peekable();
    while slots.peek().is_some() {
        work(slots.by_ref().take(size).collect());
    }
    Ok(())
}

/// A pool of `threads` threads.
#[cfg(feature = "parallel")]
fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::InvalidSetting {
            name: "threads",
            rule: format!("a pool of {threads} threads could not be started: {e}"),
        })
}

/// `work` on every slot, on a pool of `threads` threads (rayon's global pool for `None`).
#[cfg(feature = "parallel")]
fn run_all<'a, F>(slots: Vec<Slot<'a>>, threads: Option<usize>, work: F) -> Result<()>
where
    F: Fn(Slot<'a>) + Sync + Send,
{
    use rayon::prelude::*;
    let all = || slots.into_par_iter().for_each(&work);
    match threads {
        None => all(),
        Some(threads) => pool(threads)?.install(all),
    }
    Ok(())
}

/// `work` on every slot, in run order, on the calling thread.
#[cfg(not(feature = "parallel"))]
fn run_all<'a, F>(slots: Vec<Slot<'a>>, _threads: Option<usize>, work: F) -> Result<()>
where
    F: Fn(Slot<'a>),
{
    slots.into_iter().for_each(work);
    Ok(())
}
