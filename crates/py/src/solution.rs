//! `springsat.Solution` and `springsat.SimulationEvent`: a run's trajectory as numpy arrays,
//! built from the core's [`Trajectory`], rebuilt from a dict, pickled.

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use springsat::Trajectory;
use springsat::state::DIM;

use crate::arrays;
use crate::dense::PyDenseTrajectory;
use crate::errors::invalid_setting;
use crate::numbers::{float_repr, str_repr};
use crate::pickling::{self, StateDict};

/// An event that fired during a simulation.
#[pyclass(frozen, module = "springsat._springsat", name = "SimulationEvent")]
pub struct PyEvent {
    /// Name of the event (for example "impact").
    #[pyo3(get)]
    name: String,
    /// Time at which it fired, s.
    #[pyo3(get)]
    t: f64,
    /// State [r1, r2, v1, v2] at that time in the output frame (m, m/s), shape (12,).
    #[pyo3(get)]
    y: Py<PyArray1<f64>>,
    /// Relative state [R, d, V, d'] at that time, inertial (m, m/s), shape (12,).
    #[pyo3(get)]
    relative: Py<PyArray1<f64>>,
}

#[pymethods]
impl PyEvent {
    fn __repr__(&self) -> String {
        format!(
            "SimulationEvent(name={}, t={})",
            str_repr(&self.name),
            float_repr(self.t)
        )
    }

    /// The event whose attributes are the entries of `state`, a dict with the keys "name"
    /// (str), "t" (s), "y" and "relative" ((12,) arrays, m and m/s), taken as they are: for
    /// pickling and for results assembled in Python.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = StateDict::new(
            state,
            "SimulationEvent",
            &["name", "t", "y", "relative"],
            &[],
        )?;
        let vector = |key: &str| -> PyResult<Py<PyArray1<f64>>> {
            Ok(s.array(key, &[Some(DIM)])?
                .cast_into::<PyArray1<f64>>()?
                .unbind())
        };
        Ok(Self {
            name: s.extract("name", "a str")?,
            t: s.float("t")?,
            y: vector("y")?,
            relative: vector("relative")?,
        })
    }

    /// Pickling and copying: ``(SimulationEvent._from_state, (attributes,))``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("name", &self.name)?;
        state.set_item("t", self.t)?;
        state.set_item("y", self.y.bind(py))?;
        state.set_item("relative", self.relative.bind(py))?;
        pickling::reduce::<Self>(state)
    }
}

/// The result of simulate, shaped like scipy's solve_ivp result.
///
/// Attributes: t (n,) s; y (12, n) states [r1, r2, v1, v2] in the output frame, m and m/s,
/// one state per column as in scipy (``y[:, i]`` is the state at ``t[i]``, ``y[0]`` the x of
/// r1 over time); relative (12, n) relative states [R, d, V, d'] in the inertial frame (y and
/// relative are views of (n, 12) C-ordered buffers, each state's numbers contiguous);
/// separation |d| (m),
/// extension |d| - l (m), pitch and roll of d in the orbital frame (rad), each (n,), from the
/// relative state at full precision; status (0: reached the end, 1: a terminal event, -1:
/// failed), message, success (status >= 0); stiff (bool) and stiff_at (s, or None): whether
/// and from when Hairer's test found the steps limited by the method's stability rather than
/// its accuracy (dopri5, dop853; the run goes on to its end, the status unchanged, and the
/// message says so); nfev (right-hand-side evaluations), naccepted
/// and nrejected (steps); events (the events that fired, in time order), t_events and
/// y_events (per requested event, as scipy's: arrays of times (k,) and of states (k, 12), one
/// state per row, in the output frame); t_final (s), y_final (12,) in the output frame and
/// relative_final (12,) inertial: the last state reached (the end of the span, a terminal
/// event, or where a failure stopped the run), whether or not an output time fell there (a
/// run stopped by the step limit restarts from it); sol: with ``dense_output=True`` the
/// DenseTrajectory, the run at any time of its span (``sol(t)``), else None.
///
/// ``to_xarray()`` and ``to_pandas()`` convert it, components named and units in attributes
/// (the extra `springsat[xarray]`).
///
/// ``Solution._from_state(state)`` builds one from a dict keyed by these attribute names
/// (``success`` and ``sol`` may be left out: ``status >= 0`` and None); pickling and copying
/// go through it.
#[pyclass(frozen, module = "springsat._springsat", name = "Solution")]
pub struct PySolution {
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    #[pyo3(get)]
    y: Py<PyArray2<f64>>,
    #[pyo3(get)]
    relative: Py<PyArray2<f64>>,
    #[pyo3(get)]
    separation: Py<PyArray1<f64>>,
    #[pyo3(get)]
    extension: Py<PyArray1<f64>>,
    #[pyo3(get)]
    pitch: Py<PyArray1<f64>>,
    #[pyo3(get)]
    roll: Py<PyArray1<f64>>,
    #[pyo3(get)]
    status: i32,
    #[pyo3(get)]
    message: String,
    #[pyo3(get)]
    success: bool,
    #[pyo3(get)]
    stiff: bool,
    #[pyo3(get)]
    stiff_at: Option<f64>,
    #[pyo3(get)]
    nfev: usize,
    #[pyo3(get)]
    naccepted: usize,
    #[pyo3(get)]
    nrejected: usize,
    #[pyo3(get)]
    events: Py<PyList>,
    #[pyo3(get)]
    t_events: Py<PyList>,
    #[pyo3(get)]
    y_events: Py<PyList>,
    #[pyo3(get)]
    t_final: f64,
    #[pyo3(get)]
    y_final: Py<PyArray1<f64>>,
    #[pyo3(get)]
    relative_final: Py<PyArray1<f64>>,
    #[pyo3(get)]
    sol: Option<Py<PyDenseTrajectory>>,
}

#[pymethods]
impl PySolution {
    /// The solution as an xarray.Dataset: dimensions time (s), component (the names r1_x ..
    /// v2_z of y) and relative_component (com_x .. separation_velocity_z), the derived
    /// quantities as variables, units in attributes. Needs the extra `springsat[xarray]`
    /// (ImportError naming it otherwise).
    fn to_xarray(slf: &Bound<'_, Self>) -> PyResult<Py<PyAny>> {
        convert(slf, "to_xarray")
    }

    /// The solution as a pandas.DataFrame indexed by t (s): the components of y and
    /// relative and the derived quantities as columns, units in df.attrs["units"]. Needs the
    /// extra `springsat[xarray]` (ImportError naming it otherwise).
    fn to_pandas(slf: &Bound<'_, Self>) -> PyResult<Py<PyAny>> {
        convert(slf, "to_pandas")
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Solution(status={}, message={}, points={}, nfev={}, events={})",
            self.status,
            str_repr(&self.message),
            self.t.bind(py).len().unwrap_or(0),
            self.nfev,
            self.events.bind(py).len()
        )
    }

    /// The solution whose attributes are the entries of `state`, a dict keyed by the
    /// attribute names (``success`` optional): t (n,); y and relative (12, n); separation,
    /// extension, pitch, roll (n,); status (-1, 0 or 1), message; stiff_at (a float or None,
    /// optional: None; stiff follows from it); nfev, naccepted, nrejected
    /// (ints >= 0); events (a list of SimulationEvent, or of (name, t, y, relative) tuples);
    /// t_events and y_events (lists of as many (k,) and (k, 12) arrays); t_final, y_final
    /// and relative_final ((12,) arrays); sol (a DenseTrajectory or None, optional). Float64
    /// arrays are
    /// kept as they are (views stay views), other real dtypes converted. Used by pickling and
    /// by springsat.Ensemble.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = StateDict::new(
            state,
            "Solution",
            &SOLUTION_KEYS,
            &["success", "sol", "stiff", "stiff_at"],
        )?;
        let t = s.array("t", &[None])?;
        let n = t.len()?;
        let series = |key: &str| -> PyResult<Py<PyArray1<f64>>> {
            Ok(s.array(key, &[Some(n)])?
                .cast_into::<PyArray1<f64>>()?
                .unbind())
        };
        let states = |key: &str| -> PyResult<Py<PyArray2<f64>>> {
            Ok(s.array(key, &[Some(DIM), Some(n)])?
                .cast_into::<PyArray2<f64>>()?
                .unbind())
        };
        let final_state = |key: &str| -> PyResult<Py<PyArray1<f64>>> {
            Ok(s.array(key, &[Some(DIM)])?
                .cast_into::<PyArray1<f64>>()?
                .unbind())
        };
        let status: i32 = s.extract("status", "an int")?;
        if !(-1..=1).contains(&status) {
            return Err(invalid_setting(
                "state",
                format!("key 'status' of Solution is {status}, must be -1, 0 or 1"),
            ));
        }
        if let Some(success) = s.optional("success")?
            && success.extract::<bool>().ok() != Some(status >= 0)
        {
            return Err(invalid_setting(
                "state",
                "key 'success' of Solution must be status >= 0".to_string(),
            ));
        }
        let stiff_at: Option<f64> = match s.optional("stiff_at")? {
            Some(value) if !value.is_none() => Some(s.float("stiff_at")?),
            _ => None,
        };
        if let Some(stiff) = s.optional("stiff")?
            && stiff.extract::<bool>().ok() != Some(stiff_at.is_some())
        {
            return Err(invalid_setting(
                "state",
                "key 'stiff' of Solution must be whether 'stiff_at' is given".to_string(),
            ));
        }
        let count = |key: &str| -> PyResult<usize> { s.extract(key, "an int >= 0") };
        let py = state.py();
        let events = PyList::empty(py);
        for event in s.list("events")?.iter() {
            if event.is_instance_of::<PyEvent>() {
                events.append(event)?;
                continue;
            }
            // (name, t, y, relative), as the ensemble's chunk runner reports an event.
            let fields = event
                .cast::<PyTuple>()
                .ok()
                .filter(|f| f.len() == 4)
                .ok_or_else(|| {
                    pyo3::exceptions::PyTypeError::new_err(format!(
                        "`state['events']` of Solution._from_state must hold SimulationEvent \
                         objects or (name, t, y, relative) tuples; got {}",
                        crate::numbers::type_name(&event)
                    ))
                })?;
            let entries = PyDict::new(py);
            for (key, value) in ["name", "t", "y", "relative"].iter().zip(fields.iter()) {
                entries.set_item(key, value)?;
            }
            events.append(Bound::new(py, PyEvent::_from_state(entries.as_any())?)?)?;
        }
        let t_events = s.list("t_events")?;
        let y_events = s.list("y_events")?;
        if t_events.len() != y_events.len() {
            return Err(invalid_setting(
                "state",
                format!(
                    "keys 't_events' and 'y_events' of Solution must be lists of the same \
                     length; got {} and {}",
                    t_events.len(),
                    y_events.len()
                ),
            ));
        }
        let t_checked = PyList::empty(py);
        let y_checked = PyList::empty(py);
        for (times, ys) in t_events.iter().zip(y_events.iter()) {
            let times = pickling::checked_array("Solution", "t_events", &times, &[None])?;
            let k = times.len()?;
            let ys = pickling::checked_array("Solution", "y_events", &ys, &[Some(k), Some(DIM)])?;
            t_checked.append(times)?;
            y_checked.append(ys)?;
        }
        let sol = match s.optional("sol")? {
            Some(sol) if !sol.is_none() => Some(
                sol.cast_into::<PyDenseTrajectory>()
                    .map_err(|_| {
                        PyTypeError::new_err(
                            "`state['sol']` of Solution._from_state must be a DenseTrajectory \
                             or None",
                        )
                    })?
                    .unbind(),
            ),
            _ => None,
        };
        Ok(Self {
            sol,
            y: states("y")?,
            relative: states("relative")?,
            separation: series("separation")?,
            extension: series("extension")?,
            pitch: series("pitch")?,
            roll: series("roll")?,
            t: t.cast_into::<PyArray1<f64>>()?.unbind(),
            status,
            message: s.extract("message", "a str")?,
            success: status >= 0,
            stiff: stiff_at.is_some(),
            stiff_at,
            nfev: count("nfev")?,
            naccepted: count("naccepted")?,
            nrejected: count("nrejected")?,
            events: events.unbind(),
            t_events: t_checked.unbind(),
            y_events: y_checked.unbind(),
            t_final: s.float("t_final")?,
            y_final: final_state("y_final")?,
            relative_final: final_state("relative_final")?,
        })
    }

    /// Pickling and copying: ``(Solution._from_state, (attributes,))``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("t", self.t.bind(py))?;
        state.set_item("y", self.y.bind(py))?;
        state.set_item("relative", self.relative.bind(py))?;
        state.set_item("separation", self.separation.bind(py))?;
        state.set_item("extension", self.extension.bind(py))?;
        state.set_item("pitch", self.pitch.bind(py))?;
        state.set_item("roll", self.roll.bind(py))?;
        state.set_item("status", self.status)?;
        state.set_item("message", &self.message)?;
        state.set_item("success", self.success)?;
        state.set_item("stiff", self.stiff)?;
        state.set_item("stiff_at", self.stiff_at)?;
        state.set_item("nfev", self.nfev)?;
        state.set_item("naccepted", self.naccepted)?;
        state.set_item("nrejected", self.nrejected)?;
        state.set_item("events", self.events.bind(py))?;
        state.set_item("t_events", self.t_events.bind(py))?;
        state.set_item("y_events", self.y_events.bind(py))?;
        state.set_item("t_final", self.t_final)?;
        state.set_item("y_final", self.y_final.bind(py))?;
        state.set_item("relative_final", self.relative_final.bind(py))?;
        state.set_item("sol", &self.sol)?;
        pickling::reduce::<Self>(state)
    }
}

/// `springsat._convert.<function>(solution)`: the conversions live in Python, beside the
/// optional packages they use.
fn convert(solution: &Bound<'_, PySolution>, function: &str) -> PyResult<Py<PyAny>> {
    let py = solution.py();
    Ok(py
        .import("springsat._convert")?
        .getattr(function)?
        .call1((solution,))?
        .unbind())
}

/// The keys of a Solution's state dict that must be present: every attribute but `success`.
const SOLUTION_KEYS: [&str; 18] = [
    "t",
    "y",
    "relative",
    "separation",
    "extension",
    "pitch",
    "roll",
    "status",
    "message",
    "nfev",
    "naccepted",
    "nrejected",
    "events",
    "t_events",
    "y_events",
    "t_final",
    "y_final",
    "relative_final",
];

/// `values` (`n` of them) in a vector reserved fallibly: an allocation failure is a
/// `MemoryError` naming the output, not an abort of the process.
fn try_collect<T>(n: usize, values: impl Iterator<Item = T>) -> PyResult<Vec<T>> {
    let mut out = Vec::new();
    out.try_reserve_exact(n).map_err(|_| {
        pyo3::exceptions::PyMemoryError::new_err(format!(
            "the solution's output of {n} points could not be allocated; ask for fewer \
             output times (t_eval) or a shorter span"
        ))
    })?;
    out.extend(values);
    Ok(out)
}

/// The Solution of a trajectory that `params` produced, with `event_count` events watched:
/// the core's buffers moved into numpy, the attitudes computed from the relative states.
pub(crate) fn solution(
    py: Python<'_>,
    params: &springsat::Params,
    mut trajectory: Trajectory,
    event_count: usize,
) -> PyResult<PySolution> {
    // Every per-point buffer is reserved fallibly (a MemoryError, not an abort), and the
    // relative states are flattened before the attitudes, so that the peak holds the
    // trajectory and one copy of the relative states at most.
    let n = trajectory.t.len();
    let relative: Vec<[f64; DIM]> =
        try_collect(n, trajectory.relative.iter().map(|r| r.to_flat()))?;
    let mut separation: Vec<f64> = try_collect(n, std::iter::empty())?;
    let mut extension: Vec<f64> = try_collect(n, std::iter::empty())?;
    let mut pitch: Vec<f64> = try_collect(n, std::iter::empty())?;
    let mut roll: Vec<f64> = try_collect(n, std::iter::empty())?;
    for (s, &e) in trajectory.relative.iter().zip(&trajectory.extension) {
        let a = springsat::model::attitude(params, s);
        separation.push(a.separation);
        extension.push(e);
        pitch.push(a.pitch);
        roll.push(a.roll);
    }
    let [separation, extension, pitch, roll] =
        [separation, extension, pitch, roll].map(|v| arrays::vector(py, v).unbind());

    let events = PyList::empty(py);
    let t_events = PyList::empty(py);
    let y_events = PyList::empty(py);
    for index in 0..event_count {
        let hits: Vec<_> = trajectory
            .events
            .iter()
            .filter(|e| e.index == index)
            .collect();
        t_events.append(arrays::vector(py, hits.iter().map(|e| e.t).collect()))?;
        y_events.append(arrays::matrix(py, hits.iter().map(|e| e.y).collect())?)?;
    }
    for event in &trajectory.events {
        let item = PyEvent {
            name: event.name.clone(),
            t: event.t,
            y: arrays::vector(py, event.y.to_vec()).unbind(),
            relative: arrays::vector(py, event.relative.to_flat().to_vec()).unbind(),
        };
        events.append(Bound::new(py, item)?)?;
    }

    let status = trajectory.status.code();
    let message = trajectory.message();
    let success = trajectory.status.is_success();
    let stiff_at = trajectory.stiff_at;
    let stats = trajectory.stats;
    let sol = trajectory
        .dense
        .take()
        .map(|inner| Py::new(py, PyDenseTrajectory { inner }))
        .transpose()?;
    Ok(PySolution {
        t: arrays::vector(py, trajectory.t).unbind(),
        y: arrays::columns(py, trajectory.y)?.unbind(),
        relative: arrays::columns(py, relative)?.unbind(),
        separation,
        extension,
        pitch,
        roll,
        status,
        message,
        success,
        stiff: stiff_at.is_some(),
        stiff_at,
        nfev: stats.rhs_evaluations,
        naccepted: stats.accepted_steps,
        nrejected: stats.rejected_steps,
        events: events.unbind(),
        t_events: t_events.unbind(),
        y_events: y_events.unbind(),
        t_final: trajectory.t_final,
        y_final: arrays::vector(py, trajectory.y_final.to_vec()).unbind(),
        relative_final: arrays::vector(py, trajectory.relative_final.to_flat().to_vec()).unbind(),
        sol,
    })
}
