//! The invariants of the motion on one state or a batch of states.

use pyo3::prelude::*;
use springsat::State;
use springsat::model;

use crate::arrays::{self, Layout, States};
use crate::errors::invalid_setting;
use crate::numbers::{Real, float_repr};
use crate::params::PyParams;

fn each<T>(states: &States, f: impl Fn(&State) -> T) -> Vec<T> {
    states
        .rows
        .iter()
        .map(|r| f(&State::from_flat(r)))
        .collect()
}

/// Total energy of inertial states, J:
/// E = m1|v1|^2/2 + m2|v2|^2/2 - GM m1/|r1| - GM m2/|r2| + k (|r1 - r2| - l)^2/2.
///
/// y: inertial states [r1, r2, v1, v2] (m, m/s), shape (12,) or (12, n)
/// (one state per column, scipy's layout).
/// Returns a float for one state, an (n,) float64 array for n states. Conserved for
/// mu = 0; falls at dissipation_rate otherwise. Non-finite inputs give non-finite results.
#[pyfunction]
#[pyo3(signature = (params, y))]
pub fn energy<'py>(
    py: Python<'py>,
    params: PyRef<'_, PyParams>,
    y: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params.inner;
    let states = arrays::states(y, "y", Layout::Absolute)?;
    let values = each(&states, |s| model::energy(&p, s));
    Ok(arrays::scalars_out(py, values, states.single))
}

/// Angular momentum about the planet's centre of inertial states, kg m^2/s:
/// L = m1 r1 x v1 + m2 r2 x v2 (conserved for every mu).
///
/// y: inertial states [r1, r2, v1, v2] (m, m/s), shape (12,) or (12, n)
/// (one state per column, scipy's layout).
/// Returns a (3,) array for one state, a (3, n) array for n states (a view).
#[pyfunction]
#[pyo3(signature = (params, y))]
pub fn angular_momentum<'py>(
    py: Python<'py>,
    params: PyRef<'_, PyParams>,
    y: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params.inner;
    let states = arrays::states(y, "y", Layout::Absolute)?;
    let values = each(&states, |s| {
        let l = model::angular_momentum(&p, s);
        [l.x, l.y, l.z]
    });
    arrays::vectors_out(py, values, states.single)
}

/// Jacobi integral C = E - omega L_z of inertial states for the frame turning at omega, J
/// (conserved for mu = 0).
///
/// y: inertial states [r1, r2, v1, v2] (m, m/s), shape (12,) or (12, n)
/// (one state per column, scipy's layout); omega: the
/// frame's rate about Oz, rad/s (finite). Returns a float or an (n,) array.
#[pyfunction]
#[pyo3(signature = (params, y, omega))]
pub fn jacobi_integral<'py>(
    py: Python<'py>,
    params: PyRef<'_, PyParams>,
    y: &Bound<'py, PyAny>,
    omega: Real,
) -> PyResult<Bound<'py, PyAny>> {
    let omega = omega.setting("omega")?;
    if !omega.is_finite() {
        return Err(invalid_setting(
            "omega",
            format!("{} rad/s, must be a finite number", float_repr(omega)),
        ));
    }
    let p = params.inner;
    let states = arrays::states(y, "y", Layout::Absolute)?;
    let values = each(&states, |s| model::jacobi_integral(&p, s, omega));
    Ok(arrays::scalars_out(py, values, states.single))
}

/// Power dissipated by the friction, mu (e . (v1 - v2))^2 with e the unit vector along
/// r1 - r2, W (J/s): the rate at which the energy falls. Zero at zero separation.
///
/// y: states [r1, r2, v1, v2] (m, m/s) in any frame, shape (12,) or (12, n)
/// (one state per column, scipy's layout).
/// Returns a float or an (n,) array.
#[pyfunction]
#[pyo3(signature = (params, y))]
pub fn dissipation_rate<'py>(
    py: Python<'py>,
    params: PyRef<'_, PyParams>,
    y: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params.inner;
    let states = arrays::states(y, "y", Layout::Absolute)?;
    let values = each(&states, |s| model::dissipation_rate(&p, s));
    Ok(arrays::scalars_out(py, values, states.single))
}
