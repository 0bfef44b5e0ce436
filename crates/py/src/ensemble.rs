//! `springsat._springsat._simulate_chunk`: one chunk of an ensemble, run by the core's
//! `simulate_many` without the GIL, returned as a dict of numpy arrays, lists, strings and
//! floats (everything in it pickles, so a Dask task can return it).

use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use springsat::ensemble::{
    Control, Ensemble, EnsembleOptions, Extreme, Run, check_run_method, check_settings,
    simulate_many,
};
use springsat::model::attitude;
use springsat::state::DIM;
use springsat::{Formulation, Frame, Initial, Method, Params, SimulationOptions, State};

use crate::arrays;
use crate::errors::{CoreError, invalid_setting};
use crate::numbers::Real;
use crate::options::{Name, formulation_of, options_of, span_of};
use crate::params::PyParams;
use crate::progress::SIGNAL_POLL;
use crate::relative::PyRelativeState;

/// The least interval between two calls of `progress`.
const PROGRESS_INTERVAL: Duration = Duration::from_millis(100);

/// The keywords of simulate that every run of an ensemble shares, as pyo3 extracted them.
struct SharedKeywords<'a, 'py> {
    t_eval: Option<&'a Bound<'py, PyAny>>,
    reference: Option<&'a Bound<'py, PyAny>>,
    method: Name,
    rtol: Option<Real>,
    atol: Option<&'a Bound<'py, PyAny>>,
    dt: Option<Real>,
    formulation: Name,
    frame: Name,
    omega: Option<Real>,
    first_step: Option<Real>,
    max_step: Option<Real>,
    max_steps: Option<&'a Bound<'py, PyAny>>,
    max_output_points: Option<&'a Bound<'py, PyAny>>,
    events: Option<&'a Bound<'py, PyAny>>,
    order: Option<&'a Bound<'py, PyAny>>,
}

/// The settings of an ensemble: the shared options, the watched events' names, the
/// references of the runs when each has its own, and the ensemble's own options.
struct Settings<'a, 'py> {
    options: SimulationOptions,
    event_names: Vec<String>,
    references: Option<Vec<Bound<'py, PyAny>>>,
    formulation: &'a str,
    ensemble: EnsembleOptions,
}

impl<'a, 'py> SharedKeywords<'a, 'py> {
    /// The settings these keywords give, with `extremes`, `lanes` and the ensemble's limit of
    /// output points.
    fn settings(
        &'a self,
        extremes: bool,
        lanes: Option<&Bound<'_, PyAny>>,
        max_total_output_points: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Settings<'a, 'py>> {
        // A sequence of references gives each run its own; one reference is every run's.
        let references = self.reference.map(references_of).transpose()?.flatten();
        let first_reference = references.as_ref().and_then(|r| r.first());
        let (options, event_names) = options_of(
            &self.method,
            self.rtol.clone(),
            self.atol,
            self.dt.clone(),
            self.t_eval,
            &self.formulation,
            &self.frame,
            self.omega.clone(),
            self.first_step.clone(),
            self.max_step.clone(),
            self.max_steps,
            self.max_output_points,
            self.events,
            first_reference.or(self.reference),
            self.order,
        )?;
        let mut ensemble = EnsembleOptions::default()
            .with_extremes(extremes)
            .with_lanes(lanes.map(lanes_of).transpose()?.unwrap_or(1));
        if let Some(limit) = max_total_output_points {
            ensemble = ensemble.with_max_total_output_points(total_limit_of(limit)?);
        }
        Ok(Settings {
            options,
            event_names,
            references,
            formulation: self.formulation.get("formulation")?,
            ensemble,
        })
    }
}

impl Settings<'_, '_> {
    /// Each of the `count` runs' formulation when each has its own reference (`None`: the
    /// options' for every run).
    fn formulations(&self, count: usize) -> PyResult<Option<Vec<Formulation>>> {
        let Some(list) = &self.references else {
            return Ok(None);
        };
        if list.len() != count {
            return Err(invalid_setting(
                "reference",
                format!(
                    "{} references for {count} runs: give one Equilibrium, or one per run",
                    list.len()
                ),
            ));
        }
        let mut formulations = arrays::reserved(count, "the runs' formulations")?;
        for reference in list {
            formulations.push(formulation_of(self.formulation, Some(reference))?);
        }
        Ok(Some(formulations))
    }
}

/// `max_total_output_points`: a non-negative int.
fn total_limit_of(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let rule = format!(
        "must be a non-negative integer that fits in {} bits",
        usize::BITS
    );
    let n = crate::numbers::integer(obj, "max_total_output_points", &rule)?;
    usize::try_from(n)
        .map_err(|_| invalid_setting("max_total_output_points", format!("{n}, {rule}")))
}

/// Checks the settings of an ensemble of `runs` runs before any of it runs (the check of
/// springsat.simulate_many, before its chunks are run or sent to a cluster): everything the
/// chunk runner would refuse for the whole ensemble, with the chunk runner's messages.
///
/// params: a sequence of 1 or `runs` Params. runs: the number of runs N. t_span: (t0, t1), s.
/// reference: one Equilibrium or a sequence of N. max_total_output_points: the most output
/// points of the ensemble, N times len(t_eval) (None: the default, ten million). Every other
/// keyword is the chunk runner's.
///
/// Returns (settings, t): a text that describes every setting which changes the runs'
/// results, each default filled in (two calls give the same text exactly when their runs
/// give the same results: for a store's fingerprint), and the output grid (n,) as the chunk
/// runner returns it.
///
/// Raises SpringsatError naming the setting: those of the chunk runner, an output above
/// max_output_points per run or max_total_output_points in all, and a method that cannot
/// integrate one of the runs (RKN12 or Störmer's method with friction), naming the first.
#[pyfunction]
#[pyo3(
    name = "_check_ensemble",
    signature = (
        params, runs, t_span, *, t_eval = None, extremes = false, lanes = None,
        max_total_output_points = None, reference = None, method = Name::from("auto"),
        rtol = None, atol = None, dt = None, formulation = Name::from("relative"),
        frame = Name::from("inertial"), omega = None, first_step = None, max_step = None,
        max_steps = None, max_output_points = None, events = None, order = None
    ),
    text_signature = "(params, runs, t_span, *, t_eval=None, extremes=False, lanes=None, \
        max_total_output_points=None, reference=None, method='auto', rtol=None, atol=None, \
        dt=None, formulation='relative', frame='inertial', omega=None, first_step=None, \
        max_step=None, max_steps=None, max_output_points=None, events=None, order=None)"
)]
#[allow(clippy::too_many_arguments)] // simulate's keywords and the ensemble's own
pub fn check_ensemble<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    runs: usize,
    t_span: &Bound<'py, PyAny>,
    t_eval: Option<&Bound<'py, PyAny>>,
    extremes: bool,
    lanes: Option<&Bound<'py, PyAny>>,
    max_total_output_points: Option<&Bound<'py, PyAny>>,
    reference: Option<&Bound<'py, PyAny>>,
    method: Name,
    rtol: Option<Real>,
    atol: Option<&Bound<'py, PyAny>>,
    dt: Option<Real>,
    formulation: Name,
    frame: Name,
    omega: Option<Real>,
    first_step: Option<Real>,
    max_step: Option<Real>,
    max_steps: Option<&Bound<'py, PyAny>>,
    max_output_points: Option<&Bound<'py, PyAny>>,
    events: Option<&Bound<'py, PyAny>>,
    order: Option<&Bound<'py, PyAny>>,
) -> PyResult<(String, Bound<'py, PyArray1<f64>>)> {
    let t_span = span_of(t_span)?;
    let keywords = SharedKeywords {
        t_eval,
        reference,
        method,
        rtol,
        atol,
        dt,
        formulation,
        frame,
        omega,
        first_step,
        max_step,
        max_steps,
        max_output_points,
        events,
        order,
    };
    let settings = keywords.settings(extremes, lanes, max_total_output_points)?;
    let formulations = settings.formulations(runs)?;
    let all_params = params_of(params, runs)?;
    let options = &settings.options;
    check_settings(runs, t_span, options, &settings.ensemble).map_err(CoreError)?;
    // One parameter set and one formulation for every run: its check is every run's.
    let distinct = if all_params.len() > 1 || formulations.is_some() {
        runs
    } else {
        runs.min(1)
    };
    for index in 0..distinct {
        let formulation = formulations.as_ref().map(|f| f[index]);
        check_run_method(
            index,
            &all_params[index.min(all_params.len() - 1)],
            formulation,
            options,
        )
        .map_err(CoreError)?;
    }
    let t = options.t_eval.clone().unwrap_or_default();
    // The output grid is the caller's to hash (it may be long), and the output limit
    // changes no result that it lets through.
    let mut canonical = options
        .clone()
        .with_t_eval(None)
        .with_max_output_points(springsat::DEFAULT_MAX_OUTPUT_POINTS);
    if !matches!(
        canonical.method,
        Method::Rk4 { .. } | Method::Stormer { .. }
    ) {
        canonical.rtol = Some(canonical.rtol.unwrap_or(springsat::DEFAULT_RTOL));
    }
    let text = format!(
        "springsat {} {canonical:?} extremes={extremes}",
        springsat::VERSION
    );
    Ok((text, t.into_pyarray(py)))
}

/// Runs one chunk of an ensemble (the engine of springsat.simulate_many).
///
/// params: a sequence of 1 or N Params (one for every run, or one per run). y0: the N initial
/// states, an array of shape (N, 12) [r1, r2, v1, v2] (m, m/s) in `frame`, or a sequence of N
/// RelativeState. t_span: (t0, t1), s, shared. t_eval: output times shared by every run, s
/// (None: no trajectory is kept, only each run's last state, statistics, events and
/// extremes). extremes: whether to return each run's least and greatest separation,
/// extension, tension, pitch and roll over every step's interpolant, with their times. workers:
/// threads of the pool (None: every core). progress: a callable progress(done, total) (runs)
/// called from this thread at most every 0.1 s and once at the end. reference: with
/// formulation="deviation", one Equilibrium for every run or a sequence of N.
/// max_total_output_points: the most output points of the chunk, N times len(t_eval) (None:
/// the default, ten million). Every other keyword is simulate's, shared by every run.
///
/// Returns the chunk contract: a dict whose keys, types, shapes and layouts the Python class
/// `springsat._chunk.Chunk` declares, each once (tests/test_simulate_chunk.py checks this
/// function's dict against it): the runs' trajectories on the grid, last states, statuses,
/// messages, counts, events, first event times and extremes.
///
/// lanes: 1 (each run alone; also None), 4 or 8 (runs integrated together in the processor's vector
/// lanes; the same results bit for bit, faster: see simulate_many).
///
/// A run whose own parameters or start break a rule gets status -1 and the message; the
/// others run. Shared settings that break a rule, an output above max_output_points per run
/// or max_total_output_points in all, a method that cannot integrate one of the runs, N that
/// differs between params, y0 and reference, and workers < 1 raise SpringsatError naming
/// the argument, before anything is allocated; results that do not fit in memory raise
/// MemoryError. The GIL is released; Ctrl-C stops every run and raises KeyboardInterrupt, as
/// does an exception raised by progress (which is then raised).
#[pyfunction]
#[pyo3(
    name = "_simulate_chunk",
    signature = (
        params, y0, t_span, *, t_eval = None, extremes = false, workers = None, lanes = None,
        progress = None, max_total_output_points = None, reference = None,
        method = Name::from("auto"), rtol = None, atol = None, dt = None,
        formulation = Name::from("relative"), frame = Name::from("inertial"), omega = None,
        first_step = None, max_step = None, max_steps = None, max_output_points = None,
        events = None, order = None
    ),
    text_signature = "(params, y0, t_span, *, t_eval=None, extremes=False, workers=None, \
        lanes=None, progress=None, max_total_output_points=None, reference=None, method='auto', \
        rtol=None, atol=None, dt=None, formulation='relative', frame='inertial', omega=None, \
        first_step=None, max_step=None, max_steps=None, max_output_points=None, events=None, \
        order=None)"
)]
#[allow(clippy::too_many_arguments)] // simulate's keywords and the chunk's own
pub fn simulate_chunk(
    py: Python<'_>,
    params: &Bound<'_, PyAny>,
    y0: &Bound<'_, PyAny>,
    t_span: &Bound<'_, PyAny>,
    t_eval: Option<&Bound<'_, PyAny>>,
    extremes: bool,
    workers: Option<&Bound<'_, PyAny>>,
    lanes: Option<&Bound<'_, PyAny>>,
    progress: Option<Bound<'_, PyAny>>,
    max_total_output_points: Option<&Bound<'_, PyAny>>,
    reference: Option<&Bound<'_, PyAny>>,
    method: Name,
    rtol: Option<Real>,
    atol: Option<&Bound<'_, PyAny>>,
    dt: Option<Real>,
    formulation: Name,
    frame: Name,
    omega: Option<Real>,
    first_step: Option<Real>,
    max_step: Option<Real>,
    max_steps: Option<&Bound<'_, PyAny>>,
    max_output_points: Option<&Bound<'_, PyAny>>,
    events: Option<&Bound<'_, PyAny>>,
    order: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyDict>> {
    // Real numbers and ints as simulate reads them (complex and bool refused, names given).
    let t_span = span_of(t_span)?;
    let keywords = SharedKeywords {
        t_eval,
        reference,
        method,
        rtol,
        atol,
        dt,
        formulation,
        frame,
        omega,
        first_step,
        max_step,
        max_steps,
        max_output_points,
        events,
        order,
    };
    let settings = keywords.settings(extremes, lanes, max_total_output_points)?;
    let initials = initials_of(y0, settings.options.output_frame)?;
    let count = initials.len();
    let formulations = settings.formulations(count)?;
    let Settings {
        options,
        event_names,
        ensemble,
        ..
    } = settings;
    let all_params = params_of(params, count)?;
    let threads = crate::numbers::workers(workers)?;
    let mut runs: Vec<Run> = arrays::reserved(count, "the chunk's runs")?;
    runs.extend(initials.into_iter().enumerate().map(|(i, initial)| Run {
        params: all_params[i.min(all_params.len() - 1)],
        initial,
        formulation: formulations.as_ref().map(|f| f[i]),
    }));
    if let Some(callback) = &progress
        && !callback.is_callable()
    {
        return Err(PyTypeError::new_err(format!(
            "`progress` must be a callable progress(done, total) or None; got {}",
            callback.get_type().name()?
        )));
    }
    let ensemble_options = ensemble.with_threads(threads);
    let progress = progress.map(Bound::unbind);

    let control = Control::new();
    let (result, interruption) = py.detach(|| {
        std::thread::scope(|scope| {
            // The worker says when it is done, so a short chunk returns at once instead of
            // after a whole polling interval.
            let (done, finished) = std::sync::mpsc::channel::<()>();
            let (runs, options, ensemble_options, control) =
                (&runs, &options, &ensemble_options, &control);
            let worker = scope.spawn(move || {
                let result = simulate_many(runs, t_span, options, ensemble_options, control);
                // The receiver outlives the worker: the loop below waits for this message.
                let _ = done.send(());
                result
            });
            let mut interruption: Option<PyErr> = None;
            let mut last_progress = Instant::now();
            while let Err(RecvTimeoutError::Timeout) = finished.recv_timeout(SIGNAL_POLL) {
                if interruption.is_some() {
                    continue;
                }
                let mut report = || -> PyResult<()> {
                    Python::attach(|py| {
                        py.check_signals()?;
                        if let Some(callback) = &progress
                            && last_progress.elapsed() >= PROGRESS_INTERVAL
                        {
                            last_progress = Instant::now();
                            callback.bind(py).call1((control.done(), count))?;
                        }
                        Ok(())
                    })
                };
                if let Err(error) = report() {
                    // Stop every run, and wait for them before raising.
                    control.interrupt();
                    interruption = Some(error);
                }
            }
            let result = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (result, interruption)
        })
    });
    if let Some(error) = interruption {
        return Err(error);
    }
    let ensemble = result.map_err(CoreError)?;
    if let Some(callback) = &progress {
        callback.bind(py).call1((control.done(), count))?;
    }
    chunk_dict(py, &runs, ensemble, &event_names, options.t_eval.is_some())
}

/// `params` as a list of 1 or `count` parameter sets.
fn params_of(obj: &Bound<'_, PyAny>, count: usize) -> PyResult<Vec<Params>> {
    let type_error = || {
        PyTypeError::new_err(format!(
            "`params` must be a sequence of Params (1, or one per run); got {}",
            obj.get_type()
                .name()
                .map_or_else(|_| "?".to_string(), |n| n.to_string())
        ))
    };
    if obj.is_instance_of::<PyString>() {
        return Err(type_error());
    }
    let params: Vec<Params> = obj
        .try_iter()
        .map_err(|_| type_error())?
        .map(|item| {
            let item = item?;
            item.cast::<PyParams>()
                .map(|p| p.get().inner)
                .map_err(|_| type_error())
        })
        .collect::<PyResult<_>>()?;
    if params.len() != 1 && params.len() != count {
        return Err(invalid_setting(
            "params",
            format!(
                "{} parameter sets for {count} initial states: give 1, or one per run",
                params.len()
            ),
        ));
    }
    Ok(params)
}

/// `reference` as a list when it is a sequence (of Equilibrium, one per run), `None` for
/// one object (every run's).
fn references_of<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Option<Vec<Bound<'py, PyAny>>>> {
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let list: Vec<Bound<'py, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        if list.is_empty() {
            return Err(invalid_setting(
                "reference",
                "is an empty sequence: give one Equilibrium, or one per run".to_string(),
            ));
        }
        Ok(Some(list))
    } else {
        Ok(None)
    }
}

/// The runs' starts: an `(N, 12)` array of states in `frame`, or a sequence of N
/// RelativeState.
fn initials_of(y0: &Bound<'_, PyAny>, frame: Frame) -> PyResult<Vec<Initial>> {
    let is_sequence = y0.is_instance_of::<PyList>() || y0.is_instance_of::<PyTuple>();
    if is_sequence && y0.len()? > 0 && y0.get_item(0)?.cast::<PyRelativeState>().is_ok() {
        return y0
            .try_iter()?
            .map(|item| {
                let item = item?;
                item.cast::<PyRelativeState>()
                    .map(|s| Initial::Relative(s.get().inner))
                    .map_err(|_| {
                        PyTypeError::new_err(
                            "`y0` must be an (N, 12) array or a sequence of RelativeState; \
                             the sequence mixes RelativeState with other objects",
                        )
                    })
            })
            .collect();
    }
    let array = arrays::float_array(y0, "y0")?;
    let shape = array.shape().to_vec();
    if !matches!(shape.as_slice(), [_, DIM]) {
        return Err(CoreError(springsat::Error::InvalidState {
            name: "y0".into(),
            rule: format!(
                "must have shape (N, 12), one state [r1, r2, v1, v2] per run, or be a \
                 sequence of N RelativeState; got shape {}",
                arrays::shape_text(&shape)
            ),
        })
        .into());
    }
    let readonly = array
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`y0` cannot be read: {e}")))?;
    Ok(readonly
        .as_array()
        .rows()
        .into_iter()
        .map(|row| {
            let mut flat = [0.0; DIM];
            for (slot, value) in flat.iter_mut().zip(row.iter()) {
                *slot = *value;
            }
            Initial::State {
                frame,
                state: State::from_flat(&flat),
            }
        })
        .collect())
}

/// Run-major rows of 12, `n` per run, as an `(N, 12, n)` array in scipy's layout for each
/// run: the transposed view of the `(N, n, 12)` buffer, moved into numpy without a copy.
fn runs_by_component<'py>(
    py: Python<'py>,
    values: Vec<[f64; DIM]>,
    count: usize,
    n: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let array = Array3::from_shape_vec((count, n, DIM), values.into_flattened())
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    array.into_pyarray(py).call_method1("transpose", (0, 2, 1))
}

/// `len` values of `f(i)` in a vector reserved fallibly (a MemoryError naming `what`, not
/// an abort).
fn computed<T>(len: usize, what: &'static str, f: impl Fn(usize) -> T) -> PyResult<Vec<T>> {
    let mut out = arrays::reserved(len, what)?;
    out.extend((0..len).map(f));
    Ok(out)
}

/// The chunk's dict of the ensemble's results, the keys of `springsat._chunk.Chunk` (see
/// simulate_chunk). Every array is allocated fallibly, and the core's buffers are moved into
/// numpy or freed as they are converted, so that a chunk's results take at most about one
/// and a half times their final size while they are converted.
fn chunk_dict(
    py: Python<'_>,
    runs: &[Run],
    ensemble: Ensemble,
    event_names: &[String],
    trajectories: bool,
) -> PyResult<Py<PyDict>> {
    let count = runs.len();
    let n = ensemble.t.len();
    let points = count * n;
    let dict = PyDict::new(py);
    let Ensemble {
        t,
        lengths,
        y,
        relative,
        extension,
        t_final,
        y_final,
        relative_final,
        status,
        stats,
        stiff_at,
        events,
        extremes,
        ..
    } = ensemble;
    dict.set_item("t", t.into_pyarray(py))?;
    if trajectories {
        dict.set_item("y", runs_by_component(py, y, count, n)?)?;
        // Separation, pitch and roll from the relative states, as simulate's Solution has
        // them; the extension as the formulation computed it.
        let mut flat = arrays::reserved(points, "the ensemble's relative states")?;
        flat.extend(relative.iter().map(|r| r.to_flat()));
        let mut derived = [
            arrays::reserved(points, "the ensemble's separations")?,
            arrays::reserved(points, "the ensemble's pitches")?,
            arrays::reserved(points, "the ensemble's rolls")?,
        ];
        for column in &mut derived {
            column.resize(points, f64::NAN);
        }
        for (i, run) in runs.iter().enumerate() {
            for j in 0..lengths[i] {
                let a = attitude(&run.params, &relative[i * n + j]);
                derived[0][i * n + j] = a.separation;
                derived[1][i * n + j] = a.pitch;
                derived[2][i * n + j] = a.roll;
            }
        }
        drop(relative);
        dict.set_item("relative", runs_by_component(py, flat, count, n)?)?;
        let series = |values: Vec<f64>| -> PyResult<Bound<'_, PyAny>> {
            Ok(Array2::from_shape_vec((count, n), values)
                .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?
                .into_pyarray(py)
                .into_any())
        };
        let [separation, pitch, roll] = derived;
        dict.set_item("separation", series(separation)?)?;
        dict.set_item("extension", series(extension)?)?;
        dict.set_item("pitch", series(pitch)?)?;
        dict.set_item("roll", series(roll)?)?;
    } else {
        for key in ["y", "relative", "separation", "extension", "pitch", "roll"] {
            dict.set_item(key, py.None())?;
        }
    }
    let ints = |f: &dyn Fn(usize) -> i64| -> PyResult<Bound<'_, numpy::PyArray1<i64>>> {
        Ok(computed(count, "the ensemble's per-run numbers", f)?.into_pyarray(py))
    };
    dict.set_item("length", ints(&|i| lengths[i] as i64)?)?;
    dict.set_item("t_final", t_final.into_pyarray(py))?;
    dict.set_item("y_final", arrays::matrix(py, y_final)?)?;
    let relative_final = computed(count, "the ensemble's last states", |i| {
        relative_final[i].to_flat()
    })?;
    dict.set_item("relative_final", arrays::matrix(py, relative_final)?)?;
    dict.set_item(
        "status",
        ints(&|i| status[i].as_ref().map_or(-1, |s| i64::from(s.code())))?,
    )?;
    let messages: Vec<String> = status
        .iter()
        .zip(&stiff_at)
        .map(|(s, &stiff_at)| match s {
            Ok(status) => springsat::ode::message(status, stiff_at),
            Err(error) => error.to_string(),
        })
        .collect();
    dict.set_item("message", messages)?;
    let stiff_at = computed(count, "the ensemble's stiffness times", |i| {
        stiff_at[i].unwrap_or(f64::NAN)
    })?;
    dict.set_item("stiff_at", stiff_at.into_pyarray(py))?;
    dict.set_item("nfev", ints(&|i| stats[i].rhs_evaluations as i64)?)?;
    dict.set_item("naccepted", ints(&|i| stats[i].accepted_steps as i64)?)?;
    dict.set_item("nrejected", ints(&|i| stats[i].rejected_steps as i64)?)?;
    let all_events = PyList::empty(py);
    for run_events in &events {
        let list = PyList::empty(py);
        for e in run_events {
            list.append((
                e.name.as_str(),
                e.t,
                e.y.to_vec().into_pyarray(py),
                e.relative.to_flat().to_vec().into_pyarray(py),
            ))?;
        }
        all_events.append(list)?;
    }
    dict.set_item("events", all_events)?;
    let first = PyDict::new(py);
    for name in event_names {
        let times = computed(count, "the ensemble's first event times", |i| {
            events[i]
                .iter()
                .find(|e| &e.name == name)
                .map_or(f64::NAN, |e| e.t)
        })?;
        first.set_item(name, times.into_pyarray(py))?;
    }
    dict.set_item("first_event_t", first)?;
    match &extremes {
        None => dict.set_item("extremes", py.None())?,
        Some(all) => {
            let extremes = PyDict::new(py);
            let columns = |pick: fn(&springsat::ensemble::Extremes) -> Extreme| {
                let rows = computed(count, "the ensemble's extremes", |i| {
                    let e = pick(&all[i]);
                    [e.min, e.t_min, e.max, e.t_max]
                })?;
                arrays::matrix(py, rows)
            };
            extremes.set_item("separation", columns(|e| e.separation)?)?;
            extremes.set_item("extension", columns(|e| e.extension)?)?;
            extremes.set_item("tension", columns(|e| e.tension)?)?;
            extremes.set_item("pitch", columns(|e| e.pitch)?)?;
            extremes.set_item("roll", columns(|e| e.roll)?)?;
            dict.set_item("extremes", extremes)?;
        }
    }
    Ok(dict.unbind())
}

/// The `lanes` argument: an int (not a bool) from 0 up; the core refuses the values other
/// than 1, 4 and 8, naming `lanes`.
fn lanes_of(lanes: &Bound<'_, PyAny>) -> PyResult<usize> {
    let refused = || {
        invalid_setting(
            "lanes",
            format!(
                "must be 1 (each run alone), 4 or 8 (runs integrated together); got {}",
                lanes
                    .repr()
                    .map_or_else(|_| "?".to_string(), |r| r.to_string())
            ),
        )
    };
    if lanes.is_instance_of::<pyo3::types::PyBool>() {
        return Err(refused());
    }
    let value: i64 = lanes.extract().map_err(|_| refused())?;
    usize::try_from(value).map_err(|_| refused())
}

/// The instruction sets this processor can run lanes on, narrowest first ("baseline",
/// "avx2", "avx512").
#[pyfunction]
#[pyo3(name = "_simd_paths")]
pub fn simd_paths() -> Vec<&'static str> {
    springsat::simd::SimdPath::available()
        .into_iter()
        .map(springsat::simd::SimdPath::as_str)
        .collect()
}

/// The instruction set lanes run on: the one SPRINGSAT_SIMD forces, else AVX2 where the
/// processor has it, else the baseline. Raises SpringsatError naming SPRINGSAT_SIMD when it
/// names no path, or one this processor lacks.
#[pyfunction]
#[pyo3(name = "_simd_path")]
pub fn simd_path() -> PyResult<&'static str> {
    Ok(springsat::simd::SimdPath::detect()
        .map_err(CoreError)?
        .as_str())
}
