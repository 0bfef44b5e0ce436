//! The stationary motions, the radial family's roots and threshold, linear stability.

use nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyDeprecationWarning;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use springsat::State;
use springsat::equilibria::{
    Equilibrium, EquilibriumKind, EquilibriumParts, RadialRoot, RootClass,
};
use springsat::model::Reference;
use springsat::stability::{ModeClass, ModeName, ModeRate, RateStatus, Verdict};

use crate::arrays;
use crate::errors::{CoreError, invalid_setting};
use crate::numbers::{Real, float_repr, str_repr};
use crate::params::PyParams;
use crate::pickling::{self, StateDict};
use crate::relative::PyRelativeState;

/// The values of a float64 array already checked to have `N` elements.
fn numbers<const N: usize>(array: &Bound<'_, numpy::PyArrayDyn<f64>>) -> PyResult<[f64; N]> {
    let mut out = [0.0; N];
    for (slot, value) in out.iter_mut().zip(array.try_readonly()?.as_array().iter()) {
        *slot = *value;
    }
    Ok(out)
}

fn vector3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// A stationary motion: an equilibrium of the rotating-frame equations (20) for the frame
/// turning at omega, positions at t = 0 (when the rotating and inertial frames coincide).
///
/// Attributes: family ("along_track" = S1, "orbit_normal" = S2, "radial" = S3; ``kind`` is
/// its deprecated name); omega, the
/// orbital rate, rad/s; state, (12,) [r1, r2, v1, v2] in the rotating frame (m, zero
/// velocities); com and separation_vector, (3,) rotating-frame centre of mass and
/// d = r1 - r2 (m, d at full precision); separation |d| and extension |d| - l (m, full
/// precision); r1, r2, the points' distances from the planet's centre (m).
/// ``relative_state()`` gives the inertial RelativeState at t = 0 to start simulate from
/// (or pass the Equilibrium itself as y0); ``inertial_state()`` the inertial (12,) state
/// with its velocities, for an absolute start.
#[pyclass(frozen, module = "springsat._springsat", name = "Equilibrium")]
#[derive(Clone)]
pub struct PyEquilibrium {
    /// The core equilibrium.
    pub inner: Equilibrium,
}

#[pymethods]
impl PyEquilibrium {
    /// The family of stationary motions this one belongs to: "along_track" (S1),
    /// "orbit_normal" (S2) or "radial" (S3), the name of the function that finds it.
    #[getter]
    fn family(&self) -> &'static str {
        self.inner.kind().as_str()
    }

    /// Deprecated name of ``family`` (a DeprecationWarning): the same string.
    #[getter]
    fn kind(&self, py: Python<'_>) -> PyResult<&'static str> {
        PyErr::warn(
            py,
            &py.get_type::<PyDeprecationWarning>(),
            c"Equilibrium.kind is deprecated: use Equilibrium.family (the same string)",
            1,
        )?;
        Ok(self.family())
    }

    /// Orbital rate about Oz, rad/s.
    #[getter]
    fn omega(&self) -> f64 {
        self.inner.omega()
    }

    /// [r1, r2, v1, v2] in the rotating frame turning at omega (m, m/s; velocities zero),
    /// shape (12,): not an inertial start (see inertial_state() and relative_state()).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.inner.state().to_flat().to_vec())
    }

    /// Centre of mass in the rotating frame, m, shape (3,).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.inner.com().as_slice().to_vec())
    }

    /// Separation d = r1 - r2 in the rotating frame, m, shape (3,), at full precision.
    #[getter]
    fn separation_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.inner.separation_vector().as_slice().to_vec())
    }

    /// Separation |r1 - r2|, m.
    #[getter]
    fn separation(&self) -> f64 {
        self.inner.separation()
    }

    /// Spring extension |r1 - r2| - l, m (full relative precision; < 0 when compressed).
    #[getter]
    fn extension(&self) -> f64 {
        self.inner.extension()
    }

    /// Distance of A1 from the planet's centre, m.
    #[getter]
    fn r1(&self) -> f64 {
        self.inner.r1()
    }

    /// Distance of A2 from the planet's centre, m.
    #[getter]
    fn r2(&self) -> f64 {
        self.inner.r2()
    }

    /// The stationary motion as an inertial RelativeState at t = 0 (R, d, V = w x R,
    /// d' = w x d), keeping the separation's digits: a starting point for simulate.
    fn relative_state(&self) -> PyRelativeState {
        PyRelativeState {
            inner: self.inner.relative_state(),
        }
    }

    /// The stationary motion as an inertial state at t = 0, when the frames coincide:
    /// [r1, r2, v1, v2] with the positions of `state` (m) and the velocities v_i = w x r_i
    /// (m/s), w = omega z, shape (12,): the state to pass as y0 for an absolute start (the
    /// absolute positions round the separation to about 1e-16 |r|; relative_state() keeps
    /// its digits).
    fn inertial_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.inner.inertial_state().to_flat().to_vec())
    }

    fn __repr__(&self) -> String {
        format!(
            "Equilibrium(family={}, omega={}, r1={}, r2={}, separation={}, extension={})",
            str_repr(self.family()),
            float_repr(self.inner.omega()),
            float_repr(self.inner.r1()),
            float_repr(self.inner.r2()),
            float_repr(self.inner.separation()),
            float_repr(self.inner.extension())
        )
    }

    /// The equilibrium whose attributes are the entries of `state` (a dict keyed by the
    /// attribute names, as ``__reduce__`` makes it), taken as they are: for pickling. The
    /// family may be keyed "kind", as the pickles of springsat 0.1 have it.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = StateDict::new(state, "Equilibrium", &Self::KEYS, &["family", "kind"])?;
        let key = match (s.optional("family")?, s.optional("kind")?) {
            (Some(_), None) => "family",
            (None, Some(_)) => "kind",
            _ => {
                return Err(invalid_setting(
                    "state",
                    "the state of an Equilibrium needs its family, as the key 'family' (or \
                     'kind', its former name), once"
                        .to_string(),
                ));
            }
        };
        let kind = crate::names::parse(
            "state",
            s.name(key, EquilibriumKind::ALL.map(EquilibriumKind::as_str))?,
        )?;
        let flat = numbers::<12>(&s.array("state", &[Some(12)])?)?;
        let parts = EquilibriumParts {
            kind,
            omega: s.float("omega")?,
            state: State::from_flat(&flat),
            com: vector3(numbers(&s.array("com", &[Some(3)])?)?),
            separation_vector: vector3(numbers(&s.array("separation_vector", &[Some(3)])?)?),
            separation: s.float("separation")?,
            extension: s.float("extension")?,
            r1: s.float("r1")?,
            r2: s.float("r2")?,
        };
        Ok(Self {
            inner: Equilibrium::from_parts(&parts).map_err(CoreError)?,
        })
    }

    /// Pickling and copying: ``(Equilibrium._from_state, (attributes,))``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("family", self.family())?;
        state.set_item("omega", self.inner.omega())?;
        state.set_item("state", self.state(py))?;
        state.set_item("com", self.com(py))?;
        state.set_item("separation_vector", self.separation_vector(py))?;
        state.set_item("separation", self.inner.separation())?;
        state.set_item("extension", self.inner.extension())?;
        state.set_item("r1", self.inner.r1())?;
        state.set_item("r2", self.inner.r2())?;
        pickling::reduce::<Self>(state)
    }
}

impl PyEquilibrium {
    /// The keys of the state dict (the attribute names) but the family's, which
    /// `_from_state` reads as "family" or "kind".
    const KEYS: [&'static str; 8] = [
        "omega",
        "state",
        "com",
        "separation_vector",
        "separation",
        "extension",
        "r1",
        "r2",
    ];
}

/// A real root of the radial quartic (14).
///
/// Attributes: r2, position of A2 on the axis (m); separation r1 - r2 and extension
/// r1 - r2 - l (m, polished in that variable); kind ("physical", "below_surface" or
/// "spurious"); reason, why, in words; omega from eq. (13), rad/s, or None when w^2 <= 0.
#[pyclass(frozen, module = "springsat._springsat", name = "RadialRoot")]
pub struct PyRadialRoot {
    #[pyo3(get)]
    r2: f64,
    #[pyo3(get)]
    separation: f64,
    #[pyo3(get)]
    extension: f64,
    #[pyo3(get)]
    kind: &'static str,
    #[pyo3(get)]
    reason: String,
    #[pyo3(get)]
    omega: Option<f64>,
}

#[pymethods]
impl PyRadialRoot {
    fn __repr__(&self) -> String {
        format!(
            "RadialRoot(r2={}, separation={}, extension={}, kind={}, omega={})",
            float_repr(self.r2),
            float_repr(self.separation),
            float_repr(self.extension),
            str_repr(self.kind),
            self.omega.map_or_else(|| "None".to_string(), float_repr)
        )
    }

    /// The root whose attributes are the entries of `state` (a dict keyed by the attribute
    /// names, as ``__reduce__`` makes it): for pickling.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = StateDict::new(
            state,
            "RadialRoot",
            &["r2", "separation", "extension", "kind", "reason", "omega"],
            &[],
        )?;
        let omega = s.get("omega")?;
        Ok(Self {
            r2: s.float("r2")?,
            separation: s.float("separation")?,
            extension: s.float("extension")?,
            kind: s.name("kind", RootClass::ALL.map(RootClass::as_str))?,
            reason: s.extract("reason", "a str")?,
            omega: if omega.is_none() {
                None
            } else {
                Some(s.float("omega")?)
            },
        })
    }

    /// Pickling and copying: ``(RadialRoot._from_state, (attributes,))``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("r2", self.r2)?;
        state.set_item("separation", self.separation)?;
        state.set_item("extension", self.extension)?;
        state.set_item("kind", self.kind)?;
        state.set_item("reason", &self.reason)?;
        state.set_item("omega", self.omega)?;
        pickling::reduce::<Self>(state)
    }
}

impl From<RadialRoot> for PyRadialRoot {
    fn from(root: RadialRoot) -> Self {
        Self {
            r2: root.r2,
            separation: root.separation,
            extension: root.extension,
            kind: root.class.as_str(),
            reason: root.reason,
            omega: root.omega,
        }
    }
}

/// The least stiffness for which a radial equilibrium exists at the given r1.
///
/// Attributes: k, the threshold stiffness, kg/s^2; separation r1 - r2 and extension
/// r1 - r2 - l there (m); r2 (m); fold: True when two physical roots meet there (above it
/// there are two radial equilibria), False when the threshold is where A2 reaches the
/// planet's surface.
#[pyclass(frozen, module = "springsat._springsat", name = "RadialThreshold")]
pub struct PyRadialThreshold {
    #[pyo3(get)]
    k: f64,
    #[pyo3(get)]
    separation: f64,
    #[pyo3(get)]
    extension: f64,
    #[pyo3(get)]
    r2: f64,
    #[pyo3(get)]
    fold: bool,
}

#[pymethods]
impl PyRadialThreshold {
    fn __repr__(&self) -> String {
        format!(
            "RadialThreshold(k={}, separation={}, extension={}, r2={}, fold={})",
            float_repr(self.k),
            float_repr(self.separation),
            float_repr(self.extension),
            float_repr(self.r2),
            if self.fold { "True" } else { "False" }
        )
    }

    /// The threshold whose attributes are the entries of `state` (a dict keyed by the
    /// attribute names, as ``__reduce__`` makes it): for pickling.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = StateDict::new(
            state,
            "RadialThreshold",
            &["k", "separation", "extension", "r2", "fold"],
            &[],
        )?;
        Ok(Self {
            k: s.float("k")?,
            separation: s.float("separation")?,
            extension: s.float("extension")?,
            r2: s.float("r2")?,
            fold: s.boolean("fold")?,
        })
    }

    /// Pickling and copying: ``(RadialThreshold._from_state, (attributes,))``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("k", self.k)?;
        state.set_item("separation", self.separation)?;
        state.set_item("extension", self.extension)?;
        state.set_item("r2", self.r2)?;
        state.set_item("fold", self.fold)?;
        pickling::reduce::<Self>(state)
    }
}

/// The name of a mode's rate status in Python: the core's [`RateStatus`] names, and
/// `absent` for a mode the motion does not have (the orbit-normal family's pitch) or, in a
/// map, a cell without a motion; indexed by the codes of the maps' arrays.
pub(crate) const RATE_STATUS_NAMES: [&str; 4] = [
    RateStatus::ALL[0].as_str(),
    RateStatus::ALL[1].as_str(),
    RateStatus::ALL[2].as_str(),
    "absent",
];

/// The code of `absent` in [`RATE_STATUS_NAMES`].
pub(crate) const ABSENT: u8 = 3;

/// A mode's frequency (rad/s), decay rate (1/s) and rate status code as Python gets them:
/// NaN (the no-value marker) for the rate when it is undetermined and for both when the mode
/// is absent.
pub(crate) fn rate_fields(rate: Option<ModeRate>) -> (f64, f64, u8) {
    match rate {
        None => (f64::NAN, f64::NAN, ABSENT),
        Some(r) => (
            r.frequency,
            r.decay_rate.unwrap_or(f64::NAN),
            r.status.code(),
        ),
    }
}

/// Linear stability of a stationary motion (eigenvalues of the Jacobian of eq. 20).
///
/// Attributes: eigenvalues, all 12, complex128 array, 1/s (the motion goes as exp(lambda t)):
/// the 8 modes and the orbit's 4 exact ones (0, 0, +-i omega), by real part then imaginary
/// part; eigenvalue_tolerances, (12,), each one's rounding-error bound, 1/s (0 for the
/// orbit's four); eigenvectors, (12, 12) complex128, column j for ``eigenvalues[j]``, in the
/// rotating frame's [dR, dd, dR', dd'] (centre of mass and separation r1 - r2, m, and their
/// rotating-frame rates, m/s), position part of unit norm (the second zero's column is the
/// Jordan block's generalised vector g, J g = the first zero's column); mode_names, one per
/// eigenvalue, "orbit" (centre of mass), "pitch" (in-plane libration), "roll" (out-of-plane
/// libration) or "stretch" (the spring), from the eigenvector; mode_shares, (12,), the share
/// of that name in the eigenvector's mass-weighted squared norm, M dR^2 + m_red dd^2 (near
/// 1/2 the name is ambiguous). pitch_frequency (rad/s), pitch_decay_rate (1/s, negative when
/// the pitch grows) and pitch_rate_status, of the pitch's eigenvalue of largest real part; the
/// same for roll and stretch. A rate status is "determined", "undetermined" (its real part is
/// within its bound: the rate is NaN), "exactly_neutral" (zero by the model's symmetry, 0.0:
/// the roll under friction along the line, every stable mode without friction) or "absent"
/// (the orbit-normal family has no pitch: NaN). modes, the 8 eigenvalues left without the
/// orbit's neutral ones, largest real part first; mode_classes, "growing", "neutral" or
/// "damped" for each; growth_rate, the largest real part of a mode, 1/s; decay_rate, the
/// slowest decay rate among the damped modes (the least -Re lambda), 1/s, positive, 0.0 when
/// no mode is damped (often the centre of mass's epicycle at the level of rounding: the
/// libration's is pitch_decay_rate); n_neutral, the number of modes neither growing nor
/// damped (of the 8; 8 for a stable motion without friction); tolerance on real parts, 1/s;
/// stable (no growing mode); verdict, "unstable" or "spectrally_stable". docs/PHYSICS.md
/// (section 7) says how the names are given and where they are ambiguous.
#[pyclass(frozen, module = "springsat._springsat", name = "Stability")]
pub struct PyStability {
    #[pyo3(get)]
    eigenvalues: Py<PyArray1<Complex64>>,
    #[pyo3(get)]
    eigenvalue_tolerances: Py<PyArray1<f64>>,
    #[pyo3(get)]
    eigenvectors: Py<PyArray2<Complex64>>,
    #[pyo3(get)]
    mode_names: Vec<&'static str>,
    #[pyo3(get)]
    mode_shares: Py<PyArray1<f64>>,
    #[pyo3(get)]
    pitch_frequency: f64,
    #[pyo3(get)]
    pitch_decay_rate: f64,
    #[pyo3(get)]
    pitch_rate_status: &'static str,
    #[pyo3(get)]
    roll_frequency: f64,
    #[pyo3(get)]
    roll_decay_rate: f64,
    #[pyo3(get)]
    roll_rate_status: &'static str,
    #[pyo3(get)]
    stretch_frequency: f64,
    #[pyo3(get)]
    stretch_decay_rate: f64,
    #[pyo3(get)]
    stretch_rate_status: &'static str,
    #[pyo3(get)]
    modes: Py<PyArray1<Complex64>>,
    #[pyo3(get)]
    mode_classes: Vec<&'static str>,
    #[pyo3(get)]
    growth_rate: f64,
    #[pyo3(get)]
    decay_rate: f64,
    #[pyo3(get)]
    n_neutral: usize,
    #[pyo3(get)]
    tolerance: f64,
    #[pyo3(get)]
    stable: bool,
    #[pyo3(get)]
    verdict: &'static str,
}

/// The keys of a pickled Stability: its attribute names.
const STABILITY_KEYS: [&str; 22] = [
    "eigenvalues",
    "eigenvalue_tolerances",
    "eigenvectors",
    "mode_names",
    "mode_shares",
    "pitch_frequency",
    "pitch_decay_rate",
    "pitch_rate_status",
    "roll_frequency",
    "roll_decay_rate",
    "roll_rate_status",
    "stretch_frequency",
    "stretch_decay_rate",
    "stretch_rate_status",
    "modes",
    "mode_classes",
    "growth_rate",
    "decay_rate",
    "n_neutral",
    "tolerance",
    "stable",
    "verdict",
];

#[pymethods]
impl PyStability {
    fn __repr__(&self) -> String {
        format!(
            "Stability(verdict={}, growth_rate={}, decay_rate={}, pitch_decay_rate={}, \
             tolerance={})",
            str_repr(self.verdict),
            float_repr(self.growth_rate),
            float_repr(self.decay_rate),
            float_repr(self.pitch_decay_rate),
            float_repr(self.tolerance)
        )
    }

    /// The stability whose attributes are the entries of `state` (a dict keyed by the
    /// attribute names, as ``__reduce__`` makes it): for pickling.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let py = state.py();
        let s = StateDict::new(state, "Stability", &STABILITY_KEYS, &[])?;
        let wrong = |key: &str, what: &str| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "`state['{key}']` of Stability._from_state must be {what}"
            ))
        };
        let complex = |key: &str| -> PyResult<Py<PyArray1<Complex64>>> {
            let value = s.get(key)?;
            let array = value
                .cast::<PyArray1<Complex64>>()
                .map_err(|_| wrong(key, "a 1-d complex128 array"))?;
            Ok(array.clone().unbind())
        };
        let eigenvectors = {
            let value = s.get("eigenvectors")?;
            let array = value
                .cast::<PyArray2<Complex64>>()
                .ok()
                .filter(|a| a.shape() == [12, 12])
                .ok_or_else(|| wrong("eigenvectors", "a (12, 12) complex128 array"))?;
            array.clone().unbind()
        };
        let reals = |key: &str| -> PyResult<Py<PyArray1<f64>>> {
            let array = s.array(key, &[Some(12)])?;
            let values: Vec<f64> = array.try_readonly()?.as_array().iter().copied().collect();
            Ok(arrays::vector(py, values).unbind())
        };
        let names =
            |key: &str, length: usize, all: &[&'static str]| -> PyResult<Vec<&'static str>> {
                let texts: Vec<String> = s.extract(key, "a list of str")?;
                if texts.len() != length {
                    return Err(wrong(key, &format!("a list of {length} str")));
                }
                texts
                    .iter()
                    .map(|t| {
                        all.iter().copied().find(|n| n == t).ok_or_else(|| {
                            crate::errors::invalid_setting(
                                "state",
                                format!(
                                    "key '{key}' of Stability holds {}, must be one of {}",
                                    str_repr(t),
                                    all.join(", ")
                                ),
                            )
                        })
                    })
                    .collect()
            };
        let classes: Vec<String> = s.extract("mode_classes", "a list of str")?;
        let mode_classes = classes
            .iter()
            .map(|c| {
                pickling::one_of(
                    "Stability",
                    "mode_classes",
                    c,
                    ModeClass::ALL.map(ModeClass::as_str),
                )
            })
            .collect::<PyResult<_>>()?;
        let status = |key: &str| s.name(key, RATE_STATUS_NAMES);
        Ok(Self {
            eigenvalues: complex("eigenvalues")?,
            eigenvalue_tolerances: reals("eigenvalue_tolerances")?,
            eigenvectors,
            mode_names: names("mode_names", 12, &ModeName::ALL.map(ModeName::as_str))?,
            mode_shares: reals("mode_shares")?,
            pitch_frequency: s.float("pitch_frequency")?,
            pitch_decay_rate: s.float("pitch_decay_rate")?,
            pitch_rate_status: status("pitch_rate_status")?,
            roll_frequency: s.float("roll_frequency")?,
            roll_decay_rate: s.float("roll_decay_rate")?,
            roll_rate_status: status("roll_rate_status")?,
            stretch_frequency: s.float("stretch_frequency")?,
            stretch_decay_rate: s.float("stretch_decay_rate")?,
            stretch_rate_status: status("stretch_rate_status")?,
            modes: complex("modes")?,
            mode_classes,
            growth_rate: s.float("growth_rate")?,
            decay_rate: s.float("decay_rate")?,
            n_neutral: s.extract("n_neutral", "an int >= 0")?,
            tolerance: s.float("tolerance")?,
            stable: s.boolean("stable")?,
            verdict: s.name("verdict", Verdict::ALL.map(Verdict::as_str))?,
        })
    }

    /// Pickling and copying: ``(Stability._from_state, (attributes,))``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("eigenvalues", self.eigenvalues.bind(py))?;
        state.set_item("eigenvalue_tolerances", self.eigenvalue_tolerances.bind(py))?;
        state.set_item("eigenvectors", self.eigenvectors.bind(py))?;
        state.set_item("mode_names", &self.mode_names)?;
        state.set_item("mode_shares", self.mode_shares.bind(py))?;
        state.set_item("pitch_frequency", self.pitch_frequency)?;
        state.set_item("pitch_decay_rate", self.pitch_decay_rate)?;
        state.set_item("pitch_rate_status", self.pitch_rate_status)?;
        state.set_item("roll_frequency", self.roll_frequency)?;
        state.set_item("roll_decay_rate", self.roll_decay_rate)?;
        state.set_item("roll_rate_status", self.roll_rate_status)?;
        state.set_item("stretch_frequency", self.stretch_frequency)?;
        state.set_item("stretch_decay_rate", self.stretch_decay_rate)?;
        state.set_item("stretch_rate_status", self.stretch_rate_status)?;
        state.set_item("modes", self.modes.bind(py))?;
        state.set_item("mode_classes", &self.mode_classes)?;
        state.set_item("growth_rate", self.growth_rate)?;
        state.set_item("decay_rate", self.decay_rate)?;
        state.set_item("n_neutral", self.n_neutral)?;
        state.set_item("tolerance", self.tolerance)?;
        state.set_item("stable", self.stable)?;
        state.set_item("verdict", self.verdict)?;
        pickling::reduce::<Self>(state)
    }
}

/// Wraps a core equilibrium (every one is finite: the family functions refuse any other).
fn wrap(result: springsat::error::Result<Equilibrium>) -> PyResult<PyEquilibrium> {
    Ok(PyEquilibrium {
        inner: result.map_err(CoreError)?,
    })
}

/// The radial stationary motion S3 (paper eqs. 11-14, 23): both points on one radius, A1
/// outside at (r1, 0, 0), the spring stretched.
///
/// params: Params (GM, masses, k, l); r1: distance of A1 from the planet's centre, m.
/// Returns the Equilibrium on the branch that tends to r2 = r1 - l as k grows (the paper's
/// row; the root with the least extension), its extension at full relative precision and
/// omega (rad/s) from eq. 13. Raises NoEquilibriumError when k is below the family's
/// threshold (see radial_threshold) or r1 - l is not above the surface, InvalidParameterError
/// for a bad r1.
#[pyfunction]
#[pyo3(signature = (params, r1))]
pub fn radial(params: PyRef<'_, PyParams>, r1: Real) -> PyResult<PyEquilibrium> {
    wrap(springsat::equilibria::radial(
        &params.inner,
        r1.parameter("r1")?,
    ))
}

/// Every real root of the radial quartic (14) for A1 at r1 (m), classified and sorted by
/// r2 (m): a list of RadialRoot. Raises NoEquilibriumError for k = 0 (the quartic
/// degenerates), InvalidParameterError for a bad r1.
#[pyfunction]
#[pyo3(signature = (params, r1))]
pub fn radial_roots(params: PyRef<'_, PyParams>, r1: Real) -> PyResult<Vec<PyRadialRoot>> {
    let r1 = r1.parameter("r1")?;
    let roots = springsat::equilibria::radial_roots(&params.inner, r1).map_err(CoreError)?;
    Ok(roots.into_iter().map(PyRadialRoot::from).collect())
}

/// The least stiffness k* (kg/s^2) for which a physical radial equilibrium (S3) exists with
/// A1 at r1 (m); params.k is ignored. Returns a RadialThreshold: the fold of the family where
/// two roots meet, or, when that lies below the surface, the stiffness that puts A2 on it.
/// Raises NoEquilibriumError when r1 - l is not above the surface or l = 0.
#[pyfunction]
#[pyo3(signature = (params, r1))]
pub fn radial_threshold(params: PyRef<'_, PyParams>, r1: Real) -> PyResult<PyRadialThreshold> {
    let r1 = r1.parameter("r1")?;
    let t = springsat::equilibria::radial_threshold(&params.inner, r1).map_err(CoreError)?;
    if !(t.k.is_finite() && t.separation.is_finite() && t.r2.is_finite()) {
        // A threshold that is not finite (r1 around 1e29 m gives one) is no answer: it is
        // NotConverged, never a NaN handed to Python as if it were a number.
        return Err(CoreError(springsat::Error::NotConverged {
            what: "radial_threshold",
            iterations: 0,
            reason: format!(
                "no finite threshold for r1 = {} m (got k = {}, separation = {} m)",
                float_repr(r1),
                float_repr(t.k),
                float_repr(t.separation)
            ),
        })
        .into());
    }
    Ok(PyRadialThreshold {
        k: t.k,
        separation: t.separation,
        extension: t.extension,
        r2: t.r2,
        fold: t.fold,
    })
}

/// The along-track stationary motion S1 (paper eqs. 5, 21): both points on the circular
/// orbit of radius r (m) in the plane z = 0, w^2 = GM/r^3 (rad/s), the spring unstressed
/// (|r1 - r2| = l), A2 at (r, 0, 0) and A1 ahead of it. Raises NoEquilibriumError when l = 0,
/// l >= 2r or r is not above the surface.
#[pyfunction]
#[pyo3(signature = (params, r))]
pub fn along_track(params: PyRef<'_, PyParams>, r: Real) -> PyResult<PyEquilibrium> {
    wrap(springsat::equilibria::along_track(
        &params.inner,
        r.parameter("r")?,
    ))
}

/// The orbit-normal stationary motion S2 (paper eqs. 6-10, 22) for the orbital rate omega
/// (rad/s): the separation across the orbit plane, the spring compressed; any masses (equal
/// masses in closed form, others by Newton's method). Raises NoEquilibriumError when k = 0,
/// l = 0, no orbit has this rate, or a point is not above the surface; NotConvergedError
/// when Newton's method fails.
#[pyfunction]
#[pyo3(signature = (params, omega))]
pub fn orbit_normal(params: PyRef<'_, PyParams>, omega: Real) -> PyResult<PyEquilibrium> {
    wrap(springsat::equilibria::orbit_normal(
        &params.inner,
        omega.parameter("omega")?,
    ))
}

/// Linear stability of the stationary motion eq (an Equilibrium) for params: the
/// eigenvalues of the Jacobian of eq. (20) there, 1/s, and a verdict.
#[pyfunction]
#[pyo3(signature = (params, eq))]
pub fn stability(
    py: Python<'_>,
    params: PyRef<'_, PyParams>,
    eq: PyRef<'_, PyEquilibrium>,
) -> PyResult<PyStability> {
    let s = springsat::stability::stability(&params.inner, &eq.inner).map_err(CoreError)?;
    let vectors = Array2::from_shape_fn((12, 12), |(i, j)| s.eigenvectors[(i, j)]);
    let [pitch, roll, stretch] = [s.pitch, s.roll, s.stretch].map(rate_fields);
    let status = |code: u8| RATE_STATUS_NAMES[usize::from(code)];
    Ok(PyStability {
        eigenvalues: PyArray1::from_vec(py, s.eigenvalues.clone()).unbind(),
        eigenvalue_tolerances: arrays::vector(py, s.eigenvalue_tolerances.clone()).unbind(),
        eigenvectors: vectors.into_pyarray(py).unbind(),
        mode_names: s.mode_names.iter().map(|n| n.as_str()).collect(),
        mode_shares: arrays::vector(py, s.mode_shares.clone()).unbind(),
        pitch_frequency: pitch.0,
        pitch_decay_rate: pitch.1,
        pitch_rate_status: status(pitch.2),
        roll_frequency: roll.0,
        roll_decay_rate: roll.1,
        roll_rate_status: status(roll.2),
        stretch_frequency: stretch.0,
        stretch_decay_rate: stretch.1,
        stretch_rate_status: status(stretch.2),
        modes: PyArray1::from_vec(py, s.modes.iter().map(|m| m.eigenvalue).collect()).unbind(),
        mode_classes: s.modes.iter().map(|m| m.class.as_str()).collect(),
        growth_rate: s.growth_rate,
        decay_rate: s.decay_rate,
        n_neutral: s.n_neutral,
        tolerance: s.tolerance,
        stable: s.stable,
        verdict: s.verdict.as_str(),
    })
}

/// The keys of a deviation's reference stored in a pickled state (a dict).
const REFERENCE_KEYS: [&str; 5] = [
    "omega",
    "com",
    "separation_vector",
    "extension",
    "stationary",
];

/// A deviation's reference as a dict of its numbers, for pickling
/// ([`reference_from_state`] reads it back).
pub(crate) fn reference_state<'py>(
    py: Python<'py>,
    reference: &Reference,
) -> PyResult<Bound<'py, PyDict>> {
    let state = PyDict::new(py);
    state.set_item("omega", reference.omega())?;
    state.set_item(
        "com",
        arrays::vector(py, reference.com().as_slice().to_vec()),
    )?;
    state.set_item(
        "separation_vector",
        arrays::vector(py, reference.separation_vector().as_slice().to_vec()),
    )?;
    state.set_item("extension", reference.extension())?;
    state.set_item("stationary", reference.is_stationary())?;
    Ok(state)
}

/// The reference of a dict made by [`reference_state`], validated by the core.
pub(crate) fn reference_from_state(state: &Bound<'_, PyAny>) -> PyResult<Reference> {
    let s = StateDict::new(state, "Reference", &REFERENCE_KEYS, &[])?;
    let omega = s.float("omega")?;
    let com = vector3(numbers(&s.array("com", &[Some(3)])?)?);
    let d = vector3(numbers(&s.array("separation_vector", &[Some(3)])?)?);
    let extension = s.float("extension")?;
    let reference = if s.boolean("stationary")? {
        Reference::stationary(omega, com, d, extension)
    } else {
        Reference::new(omega, com, d, extension)
    };
    Ok(reference.map_err(CoreError)?)
}
