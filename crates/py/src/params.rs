//! `springsat.Params`: the physical parameters, immutable, validated on construction.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyTuple};

use springsat::params::{PARAMETERS, Parameter, parameter};

use crate::errors::CoreError;
use crate::numbers::Real;

/// How many physical parameters there are: the entries of the core's table.
const COUNT: usize = PARAMETERS.len();

/// Physical parameters of the planet and the satellite (SI units), immutable.
///
/// The constructor takes the fields as keyword arguments, each defaulting to the paper's
/// Earth example; the module's initialisation replaces this docstring by the list of the
/// fields from the core's table (`springsat::params::PARAMETERS`, Python's
/// `springsat.PARAMETERS`): [`class_doc`].
#[pyclass(frozen, eq, module = "springsat._springsat", name = "Params")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyParams {
    /// The core parameters, valid.
    pub inner: springsat::Params,
}

// Each getter's doc is its entry's sentence (`Parameter::sentence`); tests/test_params.py
// checks them, and the constructor's text signature, against the table.

/// The docstring of `Params`, every field from the core's table: its sentence (what it is,
/// unit, rule) and its default.
pub fn class_doc() -> String {
    let mut doc = String::from(
        "Physical parameters of the planet and the satellite (SI units), immutable.\n\n\
         Keyword arguments, with the paper's Earth example as defaults (the table\n\
         ``springsat.PARAMETERS`` states each one's unit, meaning, rule and default):\n\n",
    );
    for p in PARAMETERS {
        doc.push_str(&format!(
            "- {}: {} Default {:?}.\n",
            p.name,
            p.sentence(),
            p.default
        ));
    }
    doc.push_str(
        "\nEach field is a real number (a float or an int, numpy's too); a complex number or a \
         bool\nraises TypeError naming the field. Raises InvalidParameterError (a SpringsatError) \
         naming\nthe first field that is not finite or breaks its rule. ``p.replace(k=0.07)`` \
         returns\na modified copy. Pickles and copies.\n",
    );
    doc
}

/// The core's table as Python reads it: one `(name, unit, doc, rule, default)` per
/// parameter, in the table's order (`springsat._springsat._PARAMETERS`).
pub fn table() -> Vec<(&'static str, &'static str, &'static str, &'static str, f64)> {
    PARAMETERS
        .iter()
        .map(|p| (p.name, p.unit, p.doc, p.rule.as_str(), p.default))
        .collect()
}

impl PyParams {
    fn values(&self) -> [f64; COUNT] {
        std::array::from_fn(|i| PARAMETERS[i].value(&self.inner))
    }

    /// `base` with the keyword arguments `changes` (field names) set, validated; `call`
    /// names the call in the TypeError of an unknown keyword.
    fn changed(
        base: springsat::Params,
        changes: Option<&Bound<'_, PyDict>>,
        call: &str,
    ) -> PyResult<Self> {
        let mut inner = base;
        if let Some(changes) = changes {
            for (key, value) in changes.iter() {
                let key: String = key.extract()?;
                let Some(entry): Option<&Parameter> = parameter(&key) else {
                    let names: Vec<_> = PARAMETERS.iter().map(|p| p.name).collect();
                    return Err(PyTypeError::new_err(format!(
                        "{call} got an unexpected keyword argument '{key}'; the fields are {}",
                        names.join(", ")
                    )));
                };
                entry.set(&mut inner, value.extract::<Real>()?.parameter(entry.name)?);
            }
        }
        inner.validate().map_err(CoreError)?;
        Ok(Self { inner })
    }
}

#[pymethods]
impl PyParams {
    /// Every field a keyword argument, the others at their defaults (the core's table); the
    /// text signature states them for `inspect` and stubtest, and the tests check it against
    /// the table.
    #[new]
    #[pyo3(
        signature = (**fields),
        text_signature = "(*, gm=398600500000000.0, m1=10.0, m2=10.0, k=0.001, l=2.0, mu=0.0, planet_radius=6371000.0)"
    )]
    fn new(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::changed(springsat::Params::default(), fields, "Params()")
    }

    /// Gravitational parameter GM of the planet, m^3/s^2 (positive).
    #[getter]
    fn gm(&self) -> f64 {
        self.inner.gm
    }

    /// Mass of the point A1, kg (positive).
    #[getter]
    fn m1(&self) -> f64 {
        self.inner.m1
    }

    /// Mass of the point A2, kg (positive).
    #[getter]
    fn m2(&self) -> f64 {
        self.inner.m2
    }

    /// Stiffness k of the spring, kg/s^2 (non-negative).
    #[getter]
    fn k(&self) -> f64 {
        self.inner.k
    }

    /// Natural length l of the spring, m (non-negative).
    #[getter]
    fn l(&self) -> f64 {
        self.inner.l
    }

    /// Viscous friction coefficient mu along the line A1A2, kg/s (non-negative).
    #[getter]
    fn mu(&self) -> f64 {
        self.inner.mu
    }

    /// Radius of the planet, m (non-negative). A point that reaches it has hit the planet
    /// (the impact event).
    #[getter]
    fn planet_radius(&self) -> f64 {
        self.inner.planet_radius
    }

    /// Total mass m1 + m2, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass()
    }

    /// Reduced mass m1 m2 / (m1 + m2), kg.
    #[getter]
    fn reduced_mass(&self) -> f64 {
        self.inner.reduced_mass()
    }

    /// A copy with the given fields changed, validated like the constructor:
    /// ``p.replace(k=0.07, mu=0.01)``.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::changed(self.inner, changes, "Params.replace()")
    }

    /// The fields as a dict ``{"gm": ..., "m1": ..., ...}``, in SI units.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (p, value) in PARAMETERS.iter().zip(self.values()) {
            dict.set_item(p.name, value)?;
        }
        Ok(dict)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let mut parts = Vec::with_capacity(COUNT);
        for (p, value) in PARAMETERS.iter().zip(self.values()) {
            parts.push(format!("{}={}", p.name, PyFloat::new(py, value).repr()?));
        }
        Ok(format!("Params({})", parts.join(", ")))
    }

    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        PyTuple::new(py, self.values())?.hash()
    }

    /// Pickling and copying: the keyword arguments that rebuild these parameters.
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(py), self.as_dict(py)?))
    }
}
