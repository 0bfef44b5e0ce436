//! Pickling and copying of the result classes.
//!
//! A class without a public constructor reduces to `Class._from_state(state)`, where `state`
//! is a dict whose keys are the class's attribute names and whose values are the attributes:
//! `pickle` (every protocol), `copy.copy` and `copy.deepcopy` rebuild an equal object from
//! it, bit for bit, in this process or another one (the classes live in
//! `springsat._springsat`, where pickle finds them). [`StateDict`] reads such a dict back,
//! refusing missing, unknown or ill-typed entries with an error naming the key.

use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use pyo3::{PyClass, PyTypeInfo};

use crate::arrays;
use crate::errors::invalid_setting;
use crate::numbers::{Real, str_repr, type_name};

/// `(Class._from_state, (state,))`: what `__reduce__` returns for the class `T`.
pub fn reduce<'py, T: PyClass + PyTypeInfo>(
    state: Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyTuple>> {
    let py = state.py();
    let constructor = T::type_object(py).getattr(intern!(py, "_from_state"))?;
    let args = PyTuple::new(py, [state])?;
    PyTuple::new(py, [constructor, args.into_any()])
}

/// A state dict given to `Class._from_state`, checked against the class's keys.
pub struct StateDict<'py> {
    dict: Bound<'py, PyDict>,
    class: &'static str,
}

impl<'py> StateDict<'py> {
    /// Reads `state` for `class`: a dict holding every key of `required`, any of `optional`,
    /// and nothing else.
    pub fn new(
        state: &Bound<'py, PyAny>,
        class: &'static str,
        required: &[&str],
        optional: &[&str],
    ) -> PyResult<Self> {
        let dict = state.cast::<PyDict>().map_err(|_| {
            PyTypeError::new_err(format!(
                "{class}._from_state takes a dict of {class}'s attributes; got {}",
                type_name(state)
            ))
        })?;
        for key in dict.keys() {
            let known = key
                .extract::<String>()
                .ok()
                .filter(|k| required.contains(&k.as_str()) || optional.contains(&k.as_str()));
            if known.is_none() {
                return Err(invalid_setting(
                    "state",
                    format!(
                        "unknown key {} for {class}; the keys are {}",
                        key.extract::<String>().map_or_else(
                            |_| format!("of type {}", type_name(&key)),
                            |k| crate::numbers::quoted(&k)
                        ),
                        required.join(", ")
                    ),
                ));
            }
        }
        if let Some(missing) = required
            .iter()
            .find(|k| !dict.contains(**k).unwrap_or(false))
        {
            return Err(invalid_setting(
                "state",
                format!("no key '{missing}' for {class}"),
            ));
        }
        Ok(Self {
            dict: dict.clone(),
            class,
        })
    }

    /// The value of `key`, or None when it is absent (an optional key).
    pub fn optional(&self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.dict.get_item(key)
    }

    /// The value of a key that [`StateDict::new`] checked is present.
    pub fn get(&self, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.optional(key)?
            .ok_or_else(|| invalid_setting("state", format!("no key '{key}' for {}", self.class)))
    }

    fn wrong_type(&self, key: &str, expected: &str, value: &Bound<'py, PyAny>) -> PyErr {
        PyTypeError::new_err(format!(
            "`state['{key}']` of {}._from_state must be {expected}; got {}",
            self.class,
            type_name(value)
        ))
    }

    /// `key`'s value extracted as `T` (described as `expected` in the error).
    pub fn extract<T>(&self, key: &str, expected: &str) -> PyResult<T>
    where
        T: for<'a> FromPyObject<'a, 'py>,
    {
        let value = self.get(key)?;
        value
            .extract::<T>()
            .map_err(|_| self.wrong_type(key, expected, &value))
    }

    /// `key`'s value as a real number.
    pub fn float(&self, key: &str) -> PyResult<f64> {
        let value = self.get(key)?;
        value
            .extract::<Real>()?
            .setting("state")
            .map_err(|_| self.wrong_type(key, "a real number", &value))
    }

    /// `key`'s value as a bool (a Python bool only).
    pub fn boolean(&self, key: &str) -> PyResult<bool> {
        let value = self.get(key)?;
        value
            .cast::<pyo3::types::PyBool>()
            .map(|b| b.is_true())
            .map_err(|_| self.wrong_type(key, "a bool", &value))
    }

    /// `key`'s value as one of `names` (a str).
    pub fn name<const N: usize>(
        &self,
        key: &str,
        names: [&'static str; N],
    ) -> PyResult<&'static str> {
        let value = self.get(key)?;
        let text: String = value
            .extract()
            .map_err(|_| self.wrong_type(key, "a str", &value))?;
        one_of(self.class, key, &text, names)
    }

    /// `key`'s value as a float64 array of the given shape (`None`: any length there),
    /// converted from another real dtype, not copied when it is float64 already.
    pub fn array(
        &self,
        key: &str,
        shape: &[Option<usize>],
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let value = self.get(key)?;
        checked_array(self.class, key, &value, shape)
    }

    /// `key`'s value as a list (a copy of it, so that the object does not share it).
    pub fn list(&self, key: &str) -> PyResult<Bound<'py, PyList>> {
        let value = self.get(key)?;
        let list = value
            .cast::<PyList>()
            .map_err(|_| self.wrong_type(key, "a list", &value))?;
        PyList::new(value.py(), list.iter())
    }

    /// The class these entries are for.
    pub fn class(&self) -> &'static str {
        self.class
    }
}

/// `text` as the one of `names` it equals, or an error naming `state[key]`.
pub fn one_of<const N: usize>(
    class: &str,
    key: &str,
    text: &str,
    names: [&'static str; N],
) -> PyResult<&'static str> {
    names.into_iter().find(|n| *n == text).ok_or_else(|| {
        invalid_setting(
            "state",
            format!(
                "key '{key}' of {class} is {}, must be one of {}",
                str_repr(text),
                names.join(", ")
            ),
        )
    })
}

/// `value` (an entry `key` of a state for `class`) as a float64 array of the given shape.
pub fn checked_array<'py>(
    class: &str,
    key: &str,
    value: &Bound<'py, PyAny>,
    shape: &[Option<usize>],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let array = arrays::float_array(value, "state")?;
    let actual = array.shape();
    let fits = actual.len() == shape.len()
        && actual
            .iter()
            .zip(shape)
            .all(|(n, want)| want.is_none_or(|w| w == *n));
    if !fits {
        let want: Vec<String> = shape
            .iter()
            .map(|w| w.map_or_else(|| "n".to_string(), |w| w.to_string()))
            .collect();
        let want = if want.len() == 1 {
            format!("({},)", want[0])
        } else {
            format!("({})", want.join(", "))
        };
        return Err(invalid_setting(
            "state",
            format!(
                "key '{key}' of {class} must have shape {want}; got shape {}",
                arrays::shape_text(actual)
            ),
        ));
    }
    Ok(array)
}
