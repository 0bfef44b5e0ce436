//! `springsat.simulate`: options from keywords, the integration without the GIL, the
//! trajectory into numpy arrays.

use std::time::{Duration, Instant};

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use springsat::State;
use springsat::state::DIM;
use springsat::{
    AbsoluteTolerance, Formulation, Frame, Initial, Method, SimulationOptions, Trajectory,
    simulate_with,
};

use crate::arrays::{self, Layout};
use crate::dense::PyDenseTrajectory;
use crate::equilibria::PyEquilibrium;
use crate::errors::{CoreError, invalid_setting};
use crate::names;
use crate::numbers::{self, Real, float_repr, str_repr};
use crate::params::PyParams;
use crate::pickling::{self, StateDict};
use crate::relative::PyRelativeState;

/// How often the integration, running without the GIL, asks Python about pending signals.
pub(crate) const SIGNAL_POLL: Duration = Duration::from_millis(20);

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

/// The native name of `method` ([`Method::NAMES`]), spelt as springsat ("dopri5") or as
/// scipy ("RK45" for "dopri5"; "DOP853" and "RK4" are springsat's names in upper case), in
/// any case.
fn method_name(method: &str) -> PyResult<&'static str> {
    let lower = method.to_lowercase();
    let native = if lower == "rk45" { "dopri5" } else { &lower };
    Method::NAMES
        .into_iter()
        .find(|name| *name == native)
        .ok_or_else(|| {
            invalid_setting(
                "method",
                format!(
                    "{}, must be \"RK45\" (= \"dopri5\"), \"DOP853\" (= \"dop853\"), \"rkn12\", \
                     \"auto\", \"RK4\" (= \"rk4\") or \"stormer\", in any case",
                    numbers::quoted(method)
                ),
            )
        })
}

/// The method of the keywords `method`, `dt` and `order`: each keyword only with the
/// methods that take it; Störmer's default order and its range are the core's
/// ([`Method::stormer`]).
fn method_of(method: &str, dt: Option<f64>, order: Option<usize>) -> PyResult<Method> {
    let stormer = Method::Stormer { dt: 0.0, order: 0 }.as_str();
    if order.is_some() && !method.eq_ignore_ascii_case(stormer) {
        return Err(invalid_setting(
            "order",
            format!(
                "is the order of method \"{stormer}\"; method {} has a fixed order",
                numbers::quoted(method)
            ),
        ));
    }
    let name = method_name(method)?;
    match (name, dt) {
        ("rk4", Some(dt)) => Ok(Method::Rk4 { dt }),
        ("stormer", Some(dt)) => Ok(Method::stormer(dt, order).map_err(CoreError)?),
        ("rk4" | "stormer", None) => Err(invalid_setting(
            "dt",
            format!("method \"{name}\" takes a fixed step: give dt, s"),
        )),
        (_, Some(dt)) => Err(invalid_setting(
            "dt",
            format!(
                "{} s given, but dt is the fixed step of methods \"rk4\" and \"stormer\"; \
                 method \"{name}\" chooses its steps (use max_step to bound them)",
                float_repr(dt)
            ),
        )),
        ("dop853", None) => Ok(Method::Dop853),
        ("rkn12", None) => Ok(Method::Rkn12),
        ("auto", None) => Ok(Method::Auto),
        _ => Ok(Method::Dopri5),
    }
}

/// The formulation named `name` ([`Formulation::NAMES`]), with the stationary motion
/// `reference` for "deviation" (and only then).
pub(crate) fn formulation_of(
    name: &str,
    reference: Option<&Bound<'_, PyAny>>,
) -> PyResult<Formulation> {
    let formulation = match name {
        "relative" => Formulation::Relative,
        "inertial" => Formulation::Inertial,
        "rotating" => Formulation::Rotating,
        "deviation" => {
            let Some(reference) = reference else {
                return Err(invalid_setting(
                    "reference",
                    "formulation=\"deviation\" integrates the deviation from a stationary \
                     motion: pass it as reference= (an Equilibrium, e.g. springsat.radial(params, \
                     r1))"
                        .to_string(),
                ));
            };
            let eq = reference.cast::<PyEquilibrium>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "`reference` must be an Equilibrium (from radial, along_track or \
                     orbit_normal); got {}",
                    numbers::type_name(reference)
                ))
            })?;
            return Ok(Formulation::Deviation(eq.get().inner.reference()));
        }
        other => return Err(names::unknown("formulation", other, &Formulation::NAMES)),
    };
    if reference.is_some() {
        return Err(invalid_setting(
            "reference",
            format!(
                "is used only with formulation=\"deviation\"; got formulation={}",
                numbers::quoted(name)
            ),
        ));
    }
    Ok(formulation)
}

/// The frame named `frame` ([`Frame::NAMES`]), turning at `omega` (rad/s) if "rotating".
fn frame_of(frame: &str, omega: Option<f64>) -> PyResult<Frame> {
    match (frame, omega) {
        ("inertial", _) => Ok(Frame::Inertial),
        ("rotating", Some(omega)) => Ok(Frame::Rotating { omega }),
        ("rotating", None) => Err(invalid_setting(
            "omega",
            "frame \"rotating\" needs the frame's rate omega, rad/s".to_string(),
        )),
        (other, _) => Err(names::unknown("frame", other, &Frame::NAMES)),
    }
}

/// The absolute tolerances of `atol`: a number (the rule of [`AbsoluteTolerance::Scalar`]),
/// a (12,) array (every component), or a dict from the names of `formulation`'s blocks to
/// numbers (those blocks; the others keep their defaults).
fn tolerance_of(obj: &Bound<'_, PyAny>, formulation: &Formulation) -> PyResult<AbsoluteTolerance> {
    if let Ok(dict) = obj.cast::<PyDict>() {
        let names = formulation.state_blocks();
        let mut blocks = [None; 4];
        for (key, value) in dict.iter() {
            let key: String = key.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "the keys of `atol` must be block names (str), one of {names:?}; got {}",
                    key.get_type()
                        .name()
                        .map_or_else(|_| "?".to_string(), |n| n.to_string())
                ))
            })?;
            let Some(i) = names.iter().position(|n| *n == key) else {
                return Err(invalid_setting(
                    "atol",
                    format!(
                        "unknown block {key:?}; the blocks of this formulation's state are {names:?}"
                    ),
                ));
            };
            let (shape, values) = arrays::values(&value, &format!("atol[{key:?}]"))?;
            match (shape.as_slice(), values.as_slice()) {
                ([], [v]) => blocks[i] = Some(*v),
                _ => {
                    return Err(invalid_setting(
                        "atol",
                        format!(
                            "atol[{key:?}] must be a number (one tolerance for the block's \
                             three components); got shape {}",
                            arrays::shape_text(&shape)
                        ),
                    ));
                }
            }
        }
        return Ok(AbsoluteTolerance::Blocks(blocks));
    }
    let (shape, values) = arrays::values(obj, "atol")?;
    match (shape.as_slice(), values.as_slice()) {
        ([], [value]) => Ok(AbsoluteTolerance::Scalar(*value)),
        ([DIM], _) => {
            let mut components = [0.0; DIM];
            components.copy_from_slice(&values);
            Ok(AbsoluteTolerance::Components(components))
        }
        _ => Err(invalid_setting(
            "atol",
            format!(
                "must be a number, an array of shape (12,) (one per component of the \
                 formulation's state) or a dict of block names to numbers; got shape {}",
                arrays::shape_text(&shape)
            ),
        )),
    }
}

fn max_steps_of(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let rule = format!(
        "must be a positive integer that fits in {} bits",
        usize::BITS
    );
    let n = numbers::integer(obj, "max_steps", &rule)?;
    usize::try_from(n).map_err(|_| invalid_setting("max_steps", format!("{n}, {rule}")))
}

fn max_output_points_of(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let rule = format!(
        "must be a non-negative integer that fits in {} bits",
        usize::BITS
    );
    let n = numbers::integer(obj, "max_output_points", &rule)?;
    usize::try_from(n).map_err(|_| invalid_setting("max_output_points", format!("{n}, {rule}")))
}

/// Störmer's order: an int, not negative (its range is checked by [`Method::stormer`]).
fn order_of(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let rule = format!(
        "must be a non-negative int that fits in {} bits",
        usize::BITS
    );
    let n = numbers::integer(obj, "order", &rule)?;
    usize::try_from(n).map_err(|_| invalid_setting("order", format!("{n}, {rule}")))
}

/// The time span: any sequence of two real numbers (a tuple, a list, an array), s.
pub(crate) fn span_of(obj: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    let rule = "must be a pair (t0, t1) of times, s";
    let not_a_pair =
        || PyTypeError::new_err(format!("`t_span` {rule}; got {}", numbers::type_name(obj)));
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(not_a_pair());
    }
    let items = obj.try_iter().map_err(|_| not_a_pair())?;
    let mut values = Vec::with_capacity(2);
    // At most one more than a pair: enough to refuse a longer sequence, bounded for any.
    for item in items.take(3) {
        values.push(item?.extract::<Real>()?);
    }
    match values.as_slice() {
        [t0, t1] => Ok((t0.setting("t_span")?, t1.setting("t_span")?)),
        _ => Err(invalid_setting(
            "t_span",
            format!(
                "{rule}; got {} values",
                if values.len() > 2 {
                    "3 or more".to_string()
                } else {
                    values.len().to_string()
                }
            ),
        )),
    }
}

fn times_of(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let (shape, values) = arrays::values(obj, "t_eval")?;
    if shape.len() != 1 {
        return Err(invalid_setting(
            "t_eval",
            format!(
                "must be a 1-D array of times, s; got shape {}",
                arrays::shape_text(&shape)
            ),
        ));
    }
    Ok(values)
}

pub(crate) fn initial_of(y0: &Bound<'_, PyAny>, frame: Frame) -> PyResult<Initial> {
    if let Ok(relative) = y0.cast::<PyRelativeState>() {
        return Ok(Initial::Relative(relative.get().inner));
    }
    if let Ok(eq) = y0.cast::<PyEquilibrium>() {
        // Exactly on it, the separation's digits kept, whatever the frame of the output.
        return Ok(Initial::Relative(eq.get().inner.relative_state()));
    }
    let flat = arrays::one_state(y0, "y0", Layout::Absolute)?;
    Ok(Initial::State {
        frame,
        state: State::from_flat(&flat),
    })
}

/// The [`SimulationOptions`] of simulate's keywords (every keyword but `params`, `y0` and
/// `t_span`), validated, and the names of the events asked for (in the order given). Shared
/// by simulate and the ensemble's chunk runner.
#[allow(clippy::too_many_arguments)] // simulate's keywords, one each
pub(crate) fn options_of(
    method: &str,
    rtol: Option<Real>,
    atol: Option<&Bound<'_, PyAny>>,
    dt: Option<Real>,
    t_eval: Option<&Bound<'_, PyAny>>,
    formulation: &str,
    frame: &str,
    omega: Option<Real>,
    first_step: Option<Real>,
    max_step: Option<Real>,
    max_steps: Option<&Bound<'_, PyAny>>,
    max_output_points: Option<&Bound<'_, PyAny>>,
    events: Option<&Bound<'_, PyAny>>,
    reference: Option<&Bound<'_, PyAny>>,
    order: Option<&Bound<'_, PyAny>>,
) -> PyResult<(SimulationOptions, Vec<String>)> {
    // Real numbers and ints as Python gives them (complex and bool refused, names given).
    let rtol = rtol.map(|v| v.setting("rtol")).transpose()?;
    let dt = dt.map(|v| v.setting("dt")).transpose()?;
    let omega = omega.map(|v| v.setting("omega")).transpose()?;
    let first_step = first_step.map(|v| v.setting("first_step")).transpose()?;
    let max_step = max_step.map(|v| v.setting("max_step")).transpose()?;
    let order = order.map(order_of).transpose()?;
    let formulation = formulation_of(formulation, reference)?;
    let output_frame = frame_of(frame, omega)?;
    let rotating = formulation == Formulation::Rotating;
    if omega.is_some() && !matches!(output_frame, Frame::Rotating { .. }) && !rotating {
        return Err(invalid_setting(
            "omega",
            "the rate of a rotating frame is used only with frame=\"rotating\" or \
             formulation=\"rotating\""
                .to_string(),
        ));
    }
    let watched = crate::events::events_of(events, false)?;
    let event_names = watched
        .events
        .iter()
        .map(|e| e.name().to_string())
        .collect();
    let mut options = SimulationOptions::default()
        .with_formulation(formulation)
        .with_method(method_of(method, dt, order)?)
        .with_rtol(rtol)
        .with_output_frame(output_frame)
        .with_rotating_omega(if rotating { omega } else { None })
        .with_first_step(first_step)
        .with_max_step(max_step)
        .with_t_eval(t_eval.map(times_of).transpose()?)
        .with_events(watched.events);
    if let Some(atol) = atol {
        options.atol = Some(tolerance_of(atol, &options.formulation)?);
    }
    if let Some(max_steps) = max_steps {
        options.max_steps = max_steps_of(max_steps)?;
    }
    if let Some(max_output_points) = max_output_points {
        options.max_output_points = max_output_points_of(max_output_points)?;
    }
    Ok((options, event_names))
}

/// Integrates the satellite's motion from y0 over t_span.
///
/// params: Params. y0: the initial state, either an array of shape (12,) [r1, r2, v1, v2]
/// (m, m/s) in `frame`, a RelativeState (inertial centre of mass and separation, which
/// keeps the separation's digits), or an Equilibrium (starting exactly on it, as its
/// relative_state(); its `state` is the rotating-frame state with zero velocities, not an
/// inertial start: pass `eq.inertial_state()` for that). t_span: (t0, t1), s, any sequence
/// of two real numbers (a tuple, a list, an array); t1 < t0 integrates backward.
///
/// method: "auto" (default: rkn12 where it applies, dop853 otherwise, chosen for each run:
/// the least work on the benchmark problem, BENCHMARKS.md), "RK45" or "dopri5"
/// (Dormand-Prince 5(4), the default before "auto"), "DOP853" or "dop853" (8(5,3)), "rkn12"
/// (the Runge-Kutta-Nystrom pair 12(10) of Dormand, El-Mikkawy and Prince, adaptive: the
/// least work for a given separation error without friction, mu = 0, and not with
/// formulation="rotating"), "RK4" or "rk4" (fixed step dt, s), or "stormer"
/// (Stormer's multistep method
/// of order `order`, 2 to 12, default 10,
/// with a uniform step of at most dt, s: one evaluation per step, the least work for a
/// given separation error; only without friction, mu = 0, and not with formulation="rotating";
/// unstable when dt times the fastest rate w of the motion (the extension's
/// sqrt(k/m_red + 3 n^2) for the orbital rate n, or the roll's 2 n for very soft springs)
/// exceeds about 0.4 at order 8, 0.2 at order 10, 0.1 at order 12; a run that blows up fails
/// naming a step that would do); names in any case. rtol: relative tolerance of the adaptive
/// methods (None: 1e-9). atol: absolute tolerances of the adaptive methods in the units of
/// the formulation's state (m, m/s), by its blocks of three components: "com", "separation_vector",
/// "com_velocity", "separation_velocity" for formulation="relative" and "deviation" (there: the
/// deviations), "r1", "r2", "v1", "v2" for "inertial" and "rotating". None keeps each
/// block's default (rtol times the block's scale at the start: the orbit, its speed, the
/// satellite's size and its rate; for "deviation" a 64th of an ulp of the orbit and the
/// separation). A number applies to the blocks at the orbit's scale: "com" and
/// "com_velocity" in the relative and deviation formulations (the separation's blocks keep their
/// defaults, so a scipy-style atol=1e-6 does not cost the separation its digits), every
/// block in the inertial and rotating ones. A dict {block name: number} sets those blocks
/// (the others keep their defaults); a (12,) array sets every component. rtol and atol are
/// errors with "rk4" and "stormer" (no error control), as are first_step and max_step.
/// t_eval: times (s) at which to report the state (default: every step).
/// formulation: the equations integrated: "relative" (centre of mass + separation, default: keeps
/// the separation's digits), "inertial" (eq. 4), "rotating" (eq. 20 in axes turning at
/// omega), "deviation" (centre of mass and separation as deviations from the stationary
/// motion `reference`, for motions near it: keeps the separation to a few ulps and the
/// extension to about an ulp of |d|; rtol then applies to the deviations and the
/// default atol is a 64th of an ulp of the orbit and of the separation). reference: an
/// Equilibrium, only with formulation="deviation". frame: "inertial" or "rotating" (axes turning at omega about Oz, coinciding with
/// the inertial ones at t = 0): the frame of y0 and of the output y. omega: rate of the
/// rotating frame, rad/s. first_step, max_step: bounds on the adaptive step, s. max_steps:
/// most steps before giving up. max_output_points: the most output points the solution may
/// hold (default 10**7, about 2.1 GB): a t_eval longer than it, or max_steps + 1 with output
/// at every step, is refused before integrating, naming t_eval or max_steps; raise it to
/// allow a larger output. events: the events to watch, ("impact",) by default (a
/// point reaching the planet's surface ends the integration, status 1): a list of built-in
/// names ("impact", "slack", "periapsis", "apoapsis"), springsat.events objects
/// (events.separation(value), .extension(value), .pitch(angle), .roll(angle), ... computed
/// in Rust from the formulation's own state) and callables g(t, y) -> float as scipy's
/// solve_ivp takes them (y the (12,) state [r1, r2, v1, v2] in the output frame; attributes
/// terminal, a bool or an int count, and direction), in any mix; each is located on the
/// step's interpolant, and t_events, y_events list each event's occurrences, in the order
/// of the events given. An
/// exception raised by a callable stops the run and is raised from simulate; a callable
/// returning no finite real number, or with an invalid terminal or direction, is an error
/// naming it. dense_output: keep every step's interpolant, as Solution.sol (a
/// DenseTrajectory: the state and the derived quantities at any time of the run).
/// progress: True draws a tqdm bar (the "progress" extra), a callable is called as
/// progress(done, total) with the simulated seconds covered and the span's length (s),
/// from the calling thread, at most every 0.1 s and once at the end; an exception it raises
/// stops the run and is raised from simulate.
///
/// Returns a Solution. A failed integration (step limit, step too small, singular
/// separation) still returns what it computed, with status -1 and a message. Invalid inputs
/// raise SpringsatError (a ValueError) or TypeError naming the input: numbers are real (a
/// float or an int, numpy's too; a complex number or a bool is a TypeError). The GIL is released
/// during the integration; Ctrl-C raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(
    signature = (
        params, y0, t_span, *, method = "auto", rtol = None, atol = None,
        dt = None, t_eval = None, formulation = "relative", frame = "inertial", omega = None,
        first_step = None, max_step = None, max_steps = None, max_output_points = None,
        events = None, reference = None, order = None, dense_output = false, progress = None
    ),
    text_signature = "(params, y0, t_span, *, method='auto', rtol=None, atol=None, \
        dt=None, t_eval=None, formulation='relative', frame='inertial', omega=None, \
        first_step=None, max_step=None, max_steps=None, max_output_points=None, events=None, \
        reference=None, order=None, dense_output=False, progress=None)"
)]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    params: PyRef<'_, PyParams>,
    y0: &Bound<'_, PyAny>,
    t_span: &Bound<'_, PyAny>,
    method: &str,
    rtol: Option<Real>,
    atol: Option<&Bound<'_, PyAny>>,
    dt: Option<Real>,
    t_eval: Option<&Bound<'_, PyAny>>,
    formulation: &str,
    frame: &str,
    omega: Option<Real>,
    first_step: Option<Real>,
    max_step: Option<Real>,
    max_steps: Option<&Bound<'_, PyAny>>,
    max_output_points: Option<&Bound<'_, PyAny>>,
    events: Option<&Bound<'_, PyAny>>,
    reference: Option<&Bound<'_, PyAny>>,
    order: Option<&Bound<'_, PyAny>>,
    dense_output: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PySolution> {
    let p = params.inner;
    let t_span = span_of(t_span)?;
    let (mut options, _) = options_of(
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
        None,
        reference,
        order,
    )?;
    let watched = crate::events::events_of(events, true)?;
    let event_count = watched.events.len();
    let failure = watched.failure;
    options.events = watched.events;
    options.dense = dense_output;
    let initial = initial_of(y0, options.output_frame)?;
    let mut reporter = crate::progress::Reporter::new(py, progress, t_span)?;

    let (result, interruption) = py.detach(|| {
        let mut interruption: Option<PyErr> = None;
        let mut last_poll = Instant::now();
        let mut interrupt = || {
            // A callable event that raised: stop now, the exception is raised below.
            if failure.is_set() {
                return true;
            }
            if last_poll.elapsed() < SIGNAL_POLL {
                return false;
            }
            last_poll = Instant::now();
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(error) => {
                    interruption = Some(error);
                    true
                }
            }
        };
        let result = simulate_with(
            &p,
            &initial,
            t_span,
            &options,
            &mut interrupt,
            &mut |done, total| reporter.report(done, total),
        );
        (result, interruption)
    });
    // Ctrl-C (or an exception raised by a signal handler), a callable event's or the
    // progress' exception: nothing half-built is returned.
    let reported = reporter.finish(py);
    if let Some(error) = interruption {
        return Err(error);
    }
    if let Some(error) = failure.take() {
        return Err(error);
    }
    reported?;
    let trajectory = result.map_err(CoreError)?;
    solution(py, &p, trajectory, event_count)
}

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

fn solution(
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
