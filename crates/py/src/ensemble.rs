//! `springsat._springsat._simulate_chunk`: one chunk of an ensemble, run by the core's
//! `simulate_many` without the GIL, returned as a dict of numpy arrays, lists, strings and
//! floats (everything in it pickles, so a Dask task can return it).

use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use springsat::ensemble::{Control, Ensemble, EnsembleOptions, Extreme, Run, simulate_many};
use springsat::model::attitude;
use springsat::state::DIM;
use springsat::{Formulation, Frame, Initial, Params, State};

use crate::arrays;
use crate::errors::{CoreError, invalid_setting};
use crate::numbers::Real;
use crate::params::PyParams;
use crate::relative::PyRelativeState;
use crate::simulate::{SIGNAL_POLL, formulation_of, options_of, span_of};

/// The least interval between two calls of `progress`.
const PROGRESS_INTERVAL: Duration = Duration::from_millis(100);

/// Runs one chunk of an ensemble (the engine of springsat.simulate_many).
///
/// params: a sequence of 1 or N Params (one for every run, or one per run). y0: the N initial
/// states, an array of shape (N, 12) [r1, r2, v1, v2] (m, m/s) in `frame`, or a sequence of N
/// RelativeState. t_span: (t0, t1), s, shared. t_eval: output times shared by every run, s
/// (None: no trajectory is kept, only each run's last state, statistics, events and
/// extremes). extremes: whether to return each run's least and greatest separation,
/// extension, pitch and roll over every step's interpolant, with their times. workers:
/// threads of the pool (None: every core). progress: a callable progress(done, total) (runs)
/// called from this thread at most every 0.1 s and once at the end. reference: with
/// formulation="deviation", one Equilibrium for every run or a sequence of N. Every other keyword
/// is simulate's, shared by every run.
///
/// Returns a dict: "t" (n,); "y" and "relative" (N, 12, n), NaN after a run's last point,
/// None without t_eval; "separation", "extension", "pitch", "roll" (N, n) NaN-padded, None
/// without t_eval; "length" (N,) int64 points per run; "t_final" (N,), "y_final" (N, 12) in
/// the output frame, "relative_final" (N, 12): the last state each run reached (NaN for a
/// run whose input was refused); "status" (N,) int64 (0 end reached, 1 terminal event, -1
/// failed or refused); "message" (list of N str, a run's stiffness said in it); "stiff_at"
/// (N,) float64, where each run became stiff (s; NaN, the no-value marker, where it did
/// not); "nfev", "naccepted", "nrejected" (N,) int64; "events" (list of N lists of (name, t, y (12,), relative (12,))); "first_event_t"
/// (dict event name -> (N,), NaN where it did not occur); "extremes" (dict "separation",
/// "extension", "pitch", "roll" -> (N, 4) columns min, t_min, max, t_max; None unless
/// extremes=True).
///
/// lanes: 1 (each run alone; also None), 4 or 8 (runs integrated together in the processor's vector
/// lanes; the same results bit for bit, faster: see simulate_many).
///
/// A run whose own parameters or start break a rule gets status -1 and the message; the
/// others run. Shared settings that break a rule, N that differs between params, y0 and
/// reference, and workers < 1 raise SpringsatError naming the argument. The GIL is released;
/// Ctrl-C stops every run and raises KeyboardInterrupt, as does an exception raised by
/// progress (which is then raised).
#[pyfunction]
#[pyo3(
    name = "_simulate_chunk",
    signature = (
        params, y0, t_span, *, t_eval = None, extremes = false, workers = None, lanes = None,
        progress = None, reference = None, method = "auto", rtol = None,
        atol = None, dt = None, formulation = "relative", frame = "inertial", omega = None,
        first_step = None, max_step = None, max_steps = None, max_output_points = None,
        events = None, order = None
    ),
    text_signature = "(params, y0, t_span, *, t_eval=None, extremes=False, workers=None, \
        lanes=None, progress=None, reference=None, method='auto', rtol=None, atol=None, dt=None, \
        formulation='relative', frame='inertial', omega=None, first_step=None, max_step=None, \
        max_steps=None, max_output_points=None, events=None, order=None)"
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
    reference: Option<&Bound<'_, PyAny>>,
    method: &str,
    rtol: Option<Real>,
    atol: Option<&Bound<'_, PyAny>>,
    dt: Option<Real>,
    formulation: &str,
    frame: &str,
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
    // A sequence of references gives each run its own; one reference is every run's.
    let references = reference.map(references_of).transpose()?.flatten();
    let first_reference = references.as_ref().and_then(|r| r.first());
    let (options, event_names) = options_of(
        method,
        rtol,
        atol,
        dt,
        t_eval,
        formulation,
        frame,
        omega,
        first_step,
        max_step,
        max_steps,
        max_output_points,
        events,
        first_reference.or(reference),
        order,
    )?;
    let initials = initials_of(y0, options.output_frame)?;
    let count = initials.len();
    let all_params = params_of(params, count)?;
    let formulations: Vec<Option<Formulation>> = match &references {
        Some(list) if list.len() != count => {
            return Err(invalid_setting(
                "reference",
                format!(
                    "{} references for {count} runs: give one Equilibrium, or one per run",
                    list.len()
                ),
            ));
        }
        Some(list) => list
            .iter()
            .map(|r| formulation_of(formulation, Some(r)).map(Some))
            .collect::<PyResult<_>>()?,
        None => vec![None; count],
    };
    let threads = crate::numbers::workers(workers)?;
    let runs: Vec<Run> = initials
        .into_iter()
        .zip(formulations)
        .enumerate()
        .map(|(i, (initial, formulation))| Run {
            params: all_params[i.min(all_params.len() - 1)],
            initial,
            formulation,
        })
        .collect();
    if let Some(callback) = &progress
        && !callback.is_callable()
    {
        return Err(PyTypeError::new_err(format!(
            "`progress` must be a callable progress(done, total) or None; got {}",
            callback.get_type().name()?
        )));
    }
    let ensemble_options = EnsembleOptions::default()
        .with_threads(threads)
        .with_extremes(extremes)
        .with_lanes(lanes.map(lanes_of).transpose()?.unwrap_or(1));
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
    chunk_dict(py, &runs, &ensemble, &event_names, options.t_eval.is_some())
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

/// Run-major rows of 12 as an `(N, 12, n)` array (each run in scipy's layout).
fn runs_by_component(values: &[[f64; DIM]], count: usize, n: usize) -> Array3<f64> {
    Array3::from_shape_fn((count, DIM, n), |(i, c, j)| values[i * n + j][c])
}

fn chunk_dict(
    py: Python<'_>,
    runs: &[Run],
    ensemble: &Ensemble,
    event_names: &[String],
    trajectories: bool,
) -> PyResult<Py<PyDict>> {
    let count = runs.len();
    let n = ensemble.t.len();
    let dict = PyDict::new(py);
    dict.set_item("t", ensemble.t.clone().into_pyarray(py))?;
    if trajectories {
        let relative: Vec<[f64; DIM]> = ensemble.relative.iter().map(|r| r.to_flat()).collect();
        dict.set_item(
            "y",
            runs_by_component(&ensemble.y, count, n).into_pyarray(py),
        )?;
        dict.set_item(
            "relative",
            runs_by_component(&relative, count, n).into_pyarray(py),
        )?;
        // Separation, pitch and roll from the relative states, as simulate's Solution has
        // them; the extension as the formulation computed it.
        let mut derived = [
            Array2::from_elem((count, n), f64::NAN),
            Array2::from_elem((count, n), f64::NAN),
            Array2::from_elem((count, n), f64::NAN),
        ];
        for (i, run) in runs.iter().enumerate() {
            for j in 0..ensemble.lengths[i] {
                let a = attitude(&run.params, &ensemble.relative[i * n + j]);
                derived[0][(i, j)] = a.separation;
                derived[1][(i, j)] = a.pitch;
                derived[2][(i, j)] = a.roll;
            }
        }
        let [separation, pitch, roll] = derived;
        dict.set_item("separation", separation.into_pyarray(py))?;
        let extension = Array2::from_shape_fn((count, n), |(i, j)| ensemble.extension[i * n + j]);
        dict.set_item("extension", extension.into_pyarray(py))?;
        dict.set_item("pitch", pitch.into_pyarray(py))?;
        dict.set_item("roll", roll.into_pyarray(py))?;
    } else {
        for key in ["y", "relative", "separation", "extension", "pitch", "roll"] {
            dict.set_item(key, py.None())?;
        }
    }
    let ints = |f: &dyn Fn(usize) -> i64| Array1::from_shape_fn(count, f).into_pyarray(py);
    dict.set_item("length", ints(&|i| ensemble.lengths[i] as i64))?;
    dict.set_item("t_final", ensemble.t_final.clone().into_pyarray(py))?;
    let rows = |values: Vec<[f64; DIM]>| {
        Array2::from_shape_fn((count, DIM), |(i, c)| values[i][c]).into_pyarray(py)
    };
    dict.set_item("y_final", rows(ensemble.y_final.clone()))?;
    dict.set_item(
        "relative_final",
        rows(
            ensemble
                .relative_final
                .iter()
                .map(|r| r.to_flat())
                .collect(),
        ),
    )?;
    dict.set_item(
        "status",
        ints(&|i| {
            ensemble.status[i]
                .as_ref()
                .map_or(-1, |s| i64::from(s.code()))
        }),
    )?;
    let messages: Vec<String> = ensemble
        .status
        .iter()
        .zip(&ensemble.stiff_at)
        .map(|(s, &stiff_at)| match s {
            Ok(status) => springsat::ode::message(status, stiff_at),
            Err(error) => error.to_string(),
        })
        .collect();
    dict.set_item("message", messages)?;
    let stiff_at: Vec<f64> = ensemble
        .stiff_at
        .iter()
        .map(|t| t.unwrap_or(f64::NAN))
        .collect();
    dict.set_item("stiff_at", stiff_at.into_pyarray(py))?;
    let stats = &ensemble.stats;
    dict.set_item("nfev", ints(&|i| stats[i].rhs_evaluations as i64))?;
    dict.set_item("naccepted", ints(&|i| stats[i].accepted_steps as i64))?;
    dict.set_item("nrejected", ints(&|i| stats[i].rejected_steps as i64))?;
    let all_events = PyList::empty(py);
    for events in &ensemble.events {
        let list = PyList::empty(py);
        for e in events {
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
        let times: Vec<f64> = ensemble
            .first_event_times(name)
            .into_iter()
            .map(|t| t.unwrap_or(f64::NAN))
            .collect();
        first.set_item(name, times.into_pyarray(py))?;
    }
    dict.set_item("first_event_t", first)?;
    match &ensemble.extremes {
        None => dict.set_item("extremes", py.None())?,
        Some(all) => {
            let extremes = PyDict::new(py);
            let columns = |pick: fn(&springsat::ensemble::Extremes) -> Extreme| {
                Array2::from_shape_fn((count, 4), |(i, c)| {
                    let e = pick(&all[i]);
                    [e.min, e.t_min, e.max, e.t_max][c]
                })
                .into_pyarray(py)
            };
            extremes.set_item("separation", columns(|e| e.separation))?;
            extremes.set_item("extension", columns(|e| e.extension))?;
            extremes.set_item("pitch", columns(|e| e.pitch))?;
            extremes.set_item("roll", columns(|e| e.roll))?;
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
