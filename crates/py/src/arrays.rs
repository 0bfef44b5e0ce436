//! Numbers and arrays across the boundary: extraction with clear errors, conversion back.
//!
//! Inputs are anything `numpy.asarray` turns into an array of real numbers (float or integer
//! dtypes, any byte order and any strides); other dtypes (complex, bool, ...) raise
//! `TypeError`, other shapes a `SpringsatError` of the one error mapping, each naming the
//! argument. Trajectories use scipy's layout: a state is a column of a `(12, n)` array.

use numpy::ndarray::{Array1, Array2};
use numpy::{
    IntoPyArray, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyFloat;

use springsat::state::{DIM, FlatState};

use crate::errors::{CoreError, invalid_setting};

/// `obj` as a float64 ndarray, converting real dtypes and refusing the others.
pub fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    let numpy = py.import("numpy")?;
    let array = numpy.getattr("asarray")?.call1((obj,)).map_err(|e| {
        PyTypeError::new_err(format!(
            "`{name}` must be an array of real numbers; numpy could not convert it: {e}"
        ))
    })?;
    let untyped = array
        .cast_into::<PyUntypedArray>()
        .map_err(|_| PyTypeError::new_err(format!("`{name}` must be an array of real numbers")))?;
    let dtype = untyped.dtype();
    let float64 = numpy::dtype::<f64>(py);
    let converted = if dtype.is_equiv_to(&float64) {
        untyped.into_any()
    } else {
        match dtype.kind() {
            b'f' | b'i' | b'u' => untyped.call_method1("astype", (float64,))?,
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "`{name}` must be an array of real numbers (float64, or a float or integer \
                     dtype converted to it); got dtype {}",
                    dtype.str()?
                )));
            }
        }
    };
    converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("`{name}` could not be read as float64")))
}

/// `obj` as float64: its shape and its values in logical (C) order, whatever its strides.
pub fn values(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let array = float_array(obj, name)?;
    let readonly = array
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`{name}` cannot be read: {e}")))?;
    let view = readonly.as_array();
    let mut out = reserved(view.len(), "a copy of an array argument")?;
    out.extend(view.iter().copied());
    Ok((view.shape().to_vec(), out))
}

/// An empty vector with room for `len` values, reserved fallibly: an allocation that fails
/// is a `MemoryError` naming `what`, not an abort of the process.
pub fn reserved<T>(len: usize, what: &'static str) -> PyResult<Vec<T>> {
    let mut out = Vec::new();
    out.try_reserve_exact(len).map_err(|_| {
        CoreError(springsat::Error::OutOfMemory {
            what,
            bytes: len.saturating_mul(std::mem::size_of::<T>()),
        })
    })?;
    Ok(out)
}

/// States read from a `(12,)` or `(12, n)` array (scipy's layout: one column per state).
pub struct States {
    /// One entry per state (per column of the array), in the flat layout of the array.
    pub rows: Vec<FlatState>,
    /// Whether the input was a single `(12,)` state (results drop the second axis).
    pub single: bool,
}

/// What a `(12,)` or `(12, n)` array holds, for the messages of [`states`].
#[derive(Clone, Copy)]
pub enum Layout {
    /// States [r1, r2, v1, v2].
    Absolute,
    /// Relative states [R, d, V, d'].
    Relative,
}

impl Layout {
    fn text(self) -> &'static str {
        match self {
            Layout::Absolute => "[r1, r2, v1, v2]",
            Layout::Relative => "[R, d, V, d']",
        }
    }
}

/// A wrong shape of a state argument, as the state error of the one error mapping.
pub fn state_shape_error(name: &str, expected: &str, shape: &[usize], hint: &str) -> PyErr {
    CoreError(springsat::Error::InvalidState {
        name: name.to_string(),
        rule: format!(
            "must have shape {expected}; got shape {}{hint}",
            shape_text(shape)
        ),
    })
    .into()
}

/// Reads `obj` as one state of shape `(12,)` or `n` states of shape `(12, n)` (scipy's
/// layout; a `(12, 12)` array is 12 states), in the layout `layout`.
pub fn states(obj: &Bound<'_, PyAny>, name: &str, layout: Layout) -> PyResult<States> {
    let array = float_array(obj, name)?;
    let shape = array.shape().to_vec();
    let single = match shape.as_slice() {
        [DIM] => true,
        [DIM, _] => false,
        _ => {
            let hint = match shape.as_slice() {
                [_, DIM] => " (states as rows: pass the transpose, y.T)",
                _ => "",
            };
            return Err(state_shape_error(
                name,
                &format!("(12,) or (12, n) in the layout {}", layout.text()),
                &shape,
                hint,
            ));
        }
    };
    let readonly = array
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`{name}` cannot be read: {e}")))?;
    let view = readonly.as_array();
    let read = |values: &mut dyn Iterator<Item = f64>| {
        let mut row = [0.0; DIM];
        for (slot, value) in row.iter_mut().zip(values) {
            *slot = value;
        }
        row
    };
    let rows = if single {
        vec![read(&mut view.iter().copied())]
    } else {
        view.columns()
            .into_iter()
            .map(|c| read(&mut c.iter().copied()))
            .collect()
    };
    Ok(States { rows, single })
}

/// Reads `obj` as exactly one state of shape `(12,)` in the layout `layout`.
pub fn one_state(obj: &Bound<'_, PyAny>, name: &str, layout: Layout) -> PyResult<FlatState> {
    let array = float_array(obj, name)?;
    if array.shape() != [DIM] {
        return Err(state_shape_error(
            name,
            &format!("(12,) in the layout {}", layout.text()),
            array.shape(),
            "",
        ));
    }
    let states = states(array.as_any(), name, layout)?;
    Ok(states.rows[0])
}

/// A scalar or one value per row: `obj` as a float or an array of shape `(n,)`.
pub enum PerRow {
    /// The same value for every row.
    Scalar(f64),
    /// One value per row.
    Each(Vec<f64>),
}

impl PerRow {
    /// The value for row `i`.
    pub fn at(&self, i: usize) -> f64 {
        match self {
            PerRow::Scalar(v) => *v,
            PerRow::Each(values) => values[i],
        }
    }

    /// Every value this holds.
    pub fn values(&self) -> &[f64] {
        match self {
            PerRow::Scalar(v) => std::slice::from_ref(v),
            PerRow::Each(values) => values,
        }
    }
}

/// Reads `obj` as a scalar or as an array of shape `(n,)`, one value per state of a batch.
pub fn per_row(obj: &Bound<'_, PyAny>, name: &'static str, states: &States) -> PyResult<PerRow> {
    let array = float_array(obj, name)?;
    let readonly = array
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`{name}` cannot be read: {e}")))?;
    let view = readonly.as_array();
    match view.shape() {
        [] => Ok(PerRow::Scalar(
            view.iter().copied().next().unwrap_or(f64::NAN),
        )),
        [n] if !states.single && *n == states.rows.len() => {
            Ok(PerRow::Each(view.iter().copied().collect()))
        }
        shape => Err(invalid_setting(
            name,
            format!(
                "must be a number{}; got shape {}",
                if states.single {
                    String::new()
                } else {
                    format!(
                        " or an array of shape ({},), one per state",
                        states.rows.len()
                    )
                },
                shape_text(shape)
            ),
        )),
    }
}

/// A shape as Python prints it.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// States back into Python: `(12,)` for a single input, `(12, n)` otherwise (a view of
/// the `(n, 12)` buffer: each state's 12 numbers are contiguous).
pub fn states_out(
    py: Python<'_>,
    rows: Vec<FlatState>,
    single: bool,
) -> PyResult<Bound<'_, PyAny>> {
    if single && rows.len() == 1 {
        return Ok(Array1::from_vec(rows[0].to_vec())
            .into_pyarray(py)
            .into_any());
    }
    Ok(columns(py, rows)?.into_any())
}

/// Rows of `M` numbers as a float64 array of shape `(n, M)`, moved into numpy without a copy.
pub fn matrix<const M: usize>(
    py: Python<'_>,
    rows: Vec<[f64; M]>,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let n = rows.len();
    let array = Array2::from_shape_vec((n, M), rows.into_flattened())
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(array.into_pyarray(py))
}

/// Rows of `M` numbers as a float64 array of shape `(M, n)`: the transposed view of the
/// `(n, M)` buffer [`matrix`] makes, no copy (scipy's layout, as `solve_ivp`'s `y`).
pub fn columns<const M: usize>(
    py: Python<'_>,
    rows: Vec<[f64; M]>,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let transposed = matrix(py, rows)?.getattr(intern!(py, "T"))?;
    Ok(transposed.cast_into::<PyArray2<f64>>()?)
}

/// Numbers as a float64 array of shape `(n,)`, moved into numpy without a copy.
pub fn vector(py: Python<'_>, values: Vec<f64>) -> Bound<'_, numpy::PyArray1<f64>> {
    values.into_pyarray(py)
}

/// One number per state: a Python float for a single input, an `(n,)` array otherwise.
pub fn scalars_out(py: Python<'_>, values: Vec<f64>, single: bool) -> Bound<'_, PyAny> {
    if single && values.len() == 1 {
        return PyFloat::new(py, values[0]).into_any();
    }
    vector(py, values).into_any()
}

/// One 3-vector per state: `(3,)` for a single input, `(3, n)` otherwise (a view, as
/// [`columns`]).
pub fn vectors_out(
    py: Python<'_>,
    rows: Vec<[f64; 3]>,
    single: bool,
) -> PyResult<Bound<'_, PyAny>> {
    if single && rows.len() == 1 {
        return Ok(vector(py, rows[0].to_vec()).into_any());
    }
    Ok(columns(py, rows)?.into_any())
}
