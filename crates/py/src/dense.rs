//! `Solution.sol`: the continuous trajectory of a run made with `dense_output=True`, an
//! `OdeSolution`-like callable.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use springsat::dense::DenseTrajectory;
use springsat::model::Attitude;
use springsat::ode::DenseSolution;
use springsat::{Formulation, Frame};

use crate::arrays;
use crate::equilibria::{reference_from_state, reference_state};
use crate::errors::{CoreError, invalid_setting};
use crate::params::PyParams;

/// The trajectory of a run at any time of the span it covered, from every step's interpolant
/// (simulate's ``dense_output=True``; like scipy's OdeSolution).
///
/// ``sol(t)`` is the state [r1, r2, v1, v2] (m, m/s) in the run's output frame: shape (12,)
/// for a scalar t (s), (12, m) for an array of m times. ``sol.relative(t)`` is the relative
/// state [R, d, V, d'] (inertial, m and m/s) in the same shapes; ``sol.separation(t)``,
/// ``sol.extension(t)`` (m), ``sol.pitch(t)`` and ``sol.roll(t)`` (rad) a float or an (m,)
/// array, from the formulation's own state at its precision. The values at the times of a
/// ``t_eval`` output of the same run are that output's, bit for bit. A time outside
/// [t_min, t_max] (the run's start and its last state, forward or backward) is an
/// InvalidSettingError naming ``t``; more times than the memory holds the results of, a
/// MemoryError (never an abort).
#[pyclass(frozen, module = "springsat._springsat", name = "DenseTrajectory")]
pub struct PyDenseTrajectory {
    pub(crate) inner: DenseTrajectory,
}

impl PyDenseTrajectory {
    fn times(&self, t: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, bool)> {
        let (shape, values) = arrays::values(t, "t")?;
        if shape.len() > 1 {
            return Err(invalid_setting(
                "t",
                format!(
                    "must be a time (s) or a 1-D array of times; got shape {}",
                    arrays::shape_text(&shape)
                ),
            ));
        }
        let (t0, t1) = self.span();
        let (lo, hi) = (t0.min(t1), t0.max(t1));
        if let Some(bad) = values.iter().find(|&&v| !(v >= lo && v <= hi)) {
            return Err(invalid_setting(
                "t",
                format!("{bad} s is outside the span covered by the run, [{lo}, {hi}] s"),
            ));
        }
        Ok((values, shape.is_empty()))
    }

    fn span(&self) -> (f64, f64) {
        self.inner.span().unwrap_or((f64::NAN, f64::NAN))
    }

    fn attitudes(&self, t: &Bound<'_, PyAny>, pick: fn(&Attitude) -> f64) -> PyResult<Py<PyAny>> {
        let py = t.py();
        let (times, single) = self.times(t)?;
        let mut values = arrays::reserved(times.len(), "the values at the times `t`")?;
        values.extend(
            times
                .iter()
                .map(|&t| self.inner.attitude(t).map_or(f64::NAN, |a| pick(&a))),
        );
        Ok(arrays::scalars_out(py, values, single).unbind())
    }

    fn states(
        &self,
        t: &Bound<'_, PyAny>,
        state: impl Fn(f64) -> Option<[f64; 12]>,
    ) -> PyResult<Py<PyAny>> {
        let py = t.py();
        let (times, single) = self.times(t)?;
        let mut rows = arrays::reserved(times.len(), "the states at the times `t`")?;
        rows.extend(times.iter().map(|&t| state(t).unwrap_or([f64::NAN; 12])));
        if single {
            return Ok(arrays::vector(py, rows[0].to_vec()).into_any().unbind());
        }
        // (12, m): one state per column, as scipy's sol(t).
        let matrix = arrays::matrix(py, rows)?;
        Ok(matrix.getattr("T")?.unbind())
    }
}

#[pymethods]
impl PyDenseTrajectory {
    /// The state at `t`.
    ///
    /// Parameters
    /// ----------
    /// t : float or array_like of shape (m,)
    ///     Times within [t_min, t_max], s.
    ///
    /// Returns
    /// -------
    /// ndarray of shape (12,) or (12, m)
    ///     [r1, r2, v1, v2] (m, m/s) in the run's output frame, one state per column.
    ///
    /// Raises
    /// ------
    /// InvalidSettingError
    ///     A time outside the span covered, naming ``t``.
    fn __call__(&self, t: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.states(t, |t| self.inner.state(t))
    }

    /// The relative state at `t`.
    ///
    /// Parameters
    /// ----------
    /// t : float or array_like of shape (m,)
    ///     Times within [t_min, t_max], s.
    ///
    /// Returns
    /// -------
    /// ndarray of shape (12,) or (12, m)
    ///     [R, d, V, d'] (m, m/s), inertial frame, at the formulation's precision.
    fn relative(&self, t: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.states(t, |t| self.inner.relative(t).map(|r| r.to_flat()))
    }

    /// The separation |d| at `t`, m.
    ///
    /// Parameters
    /// ----------
    /// t : float or array_like of shape (m,)
    ///     Times within [t_min, t_max], s.
    ///
    /// Returns
    /// -------
    /// float or ndarray of shape (m,)
    ///     The separation, m.
    fn separation(&self, t: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.attitudes(t, |a| a.separation)
    }

    /// The spring's extension |d| - l at `t`, m, at the formulation's precision.
    ///
    /// Parameters
    /// ----------
    /// t : float or array_like of shape (m,)
    ///     Times within [t_min, t_max], s.
    ///
    /// Returns
    /// -------
    /// float or ndarray of shape (m,)
    ///     The extension, m.
    fn extension(&self, t: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.attitudes(t, |a| a.extension)
    }

    /// The pitch of d in the orbital frame at `t`, rad, in (-pi, pi].
    ///
    /// Parameters
    /// ----------
    /// t : float or array_like of shape (m,)
    ///     Times within [t_min, t_max], s.
    ///
    /// Returns
    /// -------
    /// float or ndarray of shape (m,)
    ///     The pitch, rad.
    fn pitch(&self, t: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.attitudes(t, |a| a.pitch)
    }

    /// The roll of d in the orbital frame at `t`, rad, in [-pi/2, pi/2].
    ///
    /// Parameters
    /// ----------
    /// t : float or array_like of shape (m,)
    ///     Times within [t_min, t_max], s.
    ///
    /// Returns
    /// -------
    /// float or ndarray of shape (m,)
    ///     The roll, rad.
    fn roll(&self, t: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        self.attitudes(t, |a| a.roll)
    }

    /// The run's start time, s (scipy's OdeSolution.t_min is the smaller end; here the
    /// start, in the order of integration).
    #[getter]
    fn t_min(&self) -> f64 {
        let (a, b) = self.span();
        a.min(b)
    }

    /// The larger end of the span covered, s.
    #[getter]
    fn t_max(&self) -> f64 {
        let (a, b) = self.span();
        a.max(b)
    }

    /// Equal when built from the same run (the same steps, model and frame), bit for bit.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Self>()
            .is_ok_and(|other| other.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        let (a, b) = self.span();
        format!("DenseTrajectory(span=({a:?}, {b:?}))")
    }

    /// The dense trajectory of a state dict (as ``__reduce__`` gives it): for pickling.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyDict>) -> PyResult<Self> {
        let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            state.get_item(key)?.ok_or_else(|| {
                invalid_setting(
                    "state",
                    format!("the state of a DenseTrajectory lacks the key {key:?}"),
                )
            })
        };
        let params = get("params")?.cast::<PyParams>()?.get().inner;
        let name: String = get("formulation")?.extract()?;
        // A deviation's reference is stored as its numbers (the Reference the run used).
        let formulation = match name.as_str() {
            "deviation" => Formulation::Deviation(reference_from_state(&get("reference")?)?),
            _ => crate::options::formulation_of(&name, None)?,
        };
        let rotating_omega: f64 = get("rotating_omega")?.extract()?;
        let frame = match get("frame_omega")?.extract::<Option<f64>>()? {
            None => Frame::Inertial,
            Some(omega) => Frame::Rotating { omega },
        };
        let interpolant: String = get("interpolant")?.extract()?;
        let starts: Vec<f64> = get("starts")?.extract()?;
        let lengths: Vec<f64> = get("lengths")?.extract()?;
        let coefficients = get("coefficients")?;
        let coefficients = coefficients.cast::<PyArray2<f64>>()?.readonly();
        let shape = coefficients.shape().to_vec();
        if shape.len() != 2 || shape[1] != 12 {
            return Err(invalid_setting(
                "state",
                "the coefficients of a DenseTrajectory's state must be of shape (k, 12)"
                    .to_string(),
            ));
        }
        let flat: Vec<f64> = coefficients.as_array().iter().copied().collect();
        let rows: Vec<[f64; 12]> = flat
            .chunks_exact(12)
            .map(|c| {
                let mut row = [0.0; 12];
                row.copy_from_slice(c);
                row
            })
            .collect();
        let cut: Option<f64> = get("cut")?.extract()?;
        let solution = DenseSolution::from_parts(&interpolant, starts, lengths, rows, cut)
            .map_err(|rule| {
                invalid_setting("state", format!("a DenseTrajectory's steps: {rule}"))
            })?;
        Ok(Self {
            inner: DenseTrajectory::from_parts(
                params,
                formulation,
                rotating_omega,
                frame,
                solution,
            )
            .map_err(CoreError)?,
        })
    }

    /// Pickling and copying: ``(DenseTrajectory._from_state, (state,))``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        let inner = &self.inner;
        state.set_item(
            "params",
            Bound::new(
                py,
                PyParams {
                    inner: *inner.params(),
                },
            )?,
        )?;
        let formulation = inner.formulation();
        let reference = match formulation {
            Formulation::Deviation(reference) => Some(reference),
            _ => None,
        };
        state.set_item("formulation", formulation.as_str())?;
        match reference {
            Some(reference) => state.set_item("reference", reference_state(py, &reference)?)?,
            None => state.set_item("reference", py.None())?,
        }
        state.set_item("rotating_omega", inner.rotating_omega())?;
        match inner.frame() {
            Frame::Inertial => state.set_item("frame_omega", py.None())?,
            Frame::Rotating { omega } => state.set_item("frame_omega", omega)?,
        }
        let solution = inner.solution();
        let (starts, lengths, coefficients) = solution.steps();
        state.set_item("interpolant", solution.interpolant())?;
        state.set_item("starts", PyArray1::from_slice(py, starts))?;
        state.set_item("lengths", PyArray1::from_slice(py, lengths))?;
        state.set_item("coefficients", arrays::matrix(py, coefficients.to_vec())?)?;
        state.set_item("cut", solution.cut())?;
        let constructor = py.get_type::<Self>().getattr("_from_state")?;
        PyTuple::new(py, [constructor, PyTuple::new(py, [state])?.into_any()])
    }
}
