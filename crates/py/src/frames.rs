//! Frame and layout conversions of states.

use pyo3::prelude::*;
use springsat::State;
use springsat::frames;
use springsat::model::RelativeState;

use crate::arrays::{self, Layout, PerRow, States};
use crate::errors::invalid_setting;
use crate::numbers::{Real, float_repr};
use crate::params::PyParams;

/// Checks the rate and times of a frame conversion and pairs the times with the states.
fn rate_and_times(omega: f64, t: &Bound<'_, PyAny>, states: &States) -> PyResult<PerRow> {
    if !omega.is_finite() {
        return Err(invalid_setting(
            "omega",
            format!("{} rad/s, must be a finite number", float_repr(omega)),
        ));
    }
    let times = arrays::per_row(t, "t", states)?;
    if let Some(bad) = times.values().iter().find(|v| !v.is_finite()) {
        return Err(invalid_setting(
            "t",
            format!("{} s, every time must be a finite number", float_repr(*bad)),
        ));
    }
    Ok(times)
}

fn convert<'py>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    omega: f64,
    t: &Bound<'py, PyAny>,
    map: fn(&State, f64, f64) -> State,
) -> PyResult<Bound<'py, PyAny>> {
    let states = arrays::states(y, "y", Layout::Absolute)?;
    let times = rate_and_times(omega, t, &states)?;
    let rows = states
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| map(&State::from_flat(r), omega, times.at(i)).to_flat())
        .collect();
    arrays::states_out(py, rows, states.single)
}

/// Inertial states expressed in the axes turning about Oz at the rate omega (paper eqs.
/// 15-16; the frames coincide at t = 0).
///
/// y: inertial states [r1, r2, v1, v2] (m, m/s), shape (12,) for one state or (12, n) for n
/// states, one per column (scipy's layout); omega: rate of the frame, rad/s; t: time, s, a
/// number or an (n,) array with one time per state.
/// Returns the rotating-frame states, same shape as y ((12, n): a view of an (n, 12) buffer).
#[pyfunction]
#[pyo3(signature = (y, omega, t = None), text_signature = "(y, omega, t=0.0)")]
pub fn to_rotating<'py>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    omega: Real,
    t: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let zero = pyo3::types::PyFloat::new(py, 0.0).into_any();
    convert(
        py,
        y,
        omega.setting("omega")?,
        t.unwrap_or(&zero),
        frames::inertial_to_rotating,
    )
}

/// States in the axes turning about Oz at the rate omega expressed in the inertial frame
/// (the inverse of to_rotating).
///
/// y: rotating-frame states [r1, r2, v1, v2] (m, m/s), shape (12,) or (12, n), one state per
/// column; omega: rate of the frame, rad/s; t: time, s, a number or an (n,) array with one
/// time per state.
/// Returns the inertial states, same shape as y.
#[pyfunction]
#[pyo3(signature = (y, omega, t = None), text_signature = "(y, omega, t=0.0)")]
pub fn to_inertial<'py>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    omega: Real,
    t: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let zero = pyo3::types::PyFloat::new(py, 0.0).into_any();
    convert(
        py,
        y,
        omega.setting("omega")?,
        t.unwrap_or(&zero),
        frames::rotating_to_inertial,
    )
}

/// States [r1, r2, v1, v2] (m, m/s) in relative form [R, d, V, d']: centre of mass
/// R = (m1 r1 + m2 r2)/(m1 + m2), separation d = r1 - r2 and their velocities.
///
/// y: shape (12,) or (12, n), one state per column, any frame (the result is in the same
/// frame).
/// Returns the same shape. The separation is as rounded from the absolute positions; build
/// a relative state directly when the separation is known better.
#[pyfunction]
#[pyo3(signature = (params, y))]
pub fn to_relative<'py>(
    py: Python<'py>,
    params: PyRef<'_, PyParams>,
    y: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params.inner;
    let states = arrays::states(y, "y", Layout::Absolute)?;
    let rows = states
        .rows
        .iter()
        .map(|r| RelativeState::from_state(&p, &State::from_flat(r)).to_flat())
        .collect();
    arrays::states_out(py, rows, states.single)
}

/// Relative states [R, d, V, d'] (centre of mass, separation r1 - r2, their velocities; m,
/// m/s) back to [r1, r2, v1, v2]: r1 = R + (m2/M) d, r2 = R - (m1/M) d.
///
/// relative: shape (12,) or (12, n), one relative state per column. Returns the same shape,
/// in the same frame.
#[pyfunction]
#[pyo3(signature = (params, relative))]
pub fn from_relative<'py>(
    py: Python<'py>,
    params: PyRef<'_, PyParams>,
    relative: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = params.inner;
    let states = arrays::states(relative, "relative", Layout::Relative)?;
    let rows = states
        .rows
        .iter()
        .map(|r| RelativeState::from_flat(r).to_state(&p).to_flat())
        .collect();
    arrays::states_out(py, rows, states.single)
}
