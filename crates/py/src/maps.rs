//! `springsat._springsat._stability_cells`: many cells of a stability map computed by
//! [`springsat::maps::stability_cells`] without the GIL, the outcomes as a dict of arrays.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use springsat::EquilibriumKind;
use springsat::maps::{Cell, CellStatus, MapOptions, stability_cells};

use crate::arrays;
use crate::equilibria::{ABSENT, rate_fields};
use crate::errors::{CoreError, invalid_setting};
use crate::params::PyParams;
use crate::progress::SIGNAL_POLL;

/// The family named as in `Equilibrium.family`.
fn family_of(name: &str) -> PyResult<EquilibriumKind> {
    crate::names::parse("family", name)
}

/// The cells of `params` (a sequence of Params) and `at` (an array), each of length 1 or N.
fn cells_of(params: &Bound<'_, PyAny>, at: &Bound<'_, PyAny>) -> PyResult<Vec<Cell>> {
    let list = params
        .try_iter()
        .map_err(|_| PyTypeError::new_err("`params` must be a sequence of Params"))?;
    let mut all: Vec<springsat::Params> = Vec::new();
    for (i, item) in list.enumerate() {
        let item = item?;
        let p = item.extract::<PyRef<'_, PyParams>>().map_err(|_| {
            PyTypeError::new_err(format!(
                "`params[{i}]` must be a Params, got {}",
                item.get_type()
                    .name()
                    .map_or_else(|_| "?".to_string(), |n| n.to_string())
            ))
        })?;
        all.push(p.inner);
    }
    let (shape, values) = arrays::values(at, "at")?;
    if shape.len() > 1 {
        return Err(invalid_setting(
            "at",
            format!("must be a scalar or a 1-d array; got shape {shape:?}"),
        ));
    }
    let n = all.len().max(values.len());
    for (name, len) in [("params", all.len()), ("at", values.len())] {
        if len != 1 && len != n {
            return Err(invalid_setting(
                if name == "params" { "params" } else { "at" },
                format!(
                    "has {len} entries; params and at must have 1 or the same number ({n}) of entries"
                ),
            ));
        }
    }
    if n == 0 || all.is_empty() || values.is_empty() {
        return Ok(Vec::new());
    }
    Ok((0..n)
        .map(|i| Cell {
            params: all[if all.len() == 1 { 0 } else { i }],
            at: values[if values.len() == 1 { 0 } else { i }],
        })
        .collect())
}

/// Stability-map cells: for each cell `i`, the family's equilibrium at `at[i]` with
/// `params[i]` (radial: r1 in m; along_track: r in m; orbit_normal: omega in rad/s) and its
/// stability, exactly as `stability(params[i], radial(params[i], at[i]))` (or along_track,
/// orbit_normal) computes them; `params` and `at` have 1 or N entries. Runs on `workers`
/// threads (None: every core) without the GIL; Ctrl-C stops it and raises
/// KeyboardInterrupt.
///
/// Returns a dict of (N,) arrays: "exists" (bool), "status" (int64: 0 exists, 1 no member of
/// the family, 2 not converged, 3 invalid parameter, 4 failed), "message" (list of str: the
/// core's error message, "" where the motion exists), "omega" (rad/s), "separation" and
/// "extension" (m), "growth_rate" and "decay_rate" (1/s), all float64 and NaN where the
/// motion does not exist, "n_neutral" (int64, -1 there) and "stable" (bool, False there); for
/// each of pitch, roll and stretch ``"<mode>_frequency"`` (rad/s) and
/// ``"<mode>_decay_rate"`` (1/s), float64, NaN where the rate is undetermined or the mode
/// absent (as Stability's), and ``"<mode>_rate_status"`` (int64 codes into
/// `_RATE_STATUS_NAMES`: 0 determined, 1 undetermined, 2 exactly neutral, 3 absent, which a
/// cell without a motion is too).
/// Raises InvalidSettingError for an unknown family, workers < 1 or lengths that differ.
#[pyfunction]
#[pyo3(name = "_stability_cells", signature = (params, family, at, *, workers = None))]
pub fn stability_cells_py<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    family: &str,
    at: &Bound<'py, PyAny>,
    workers: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let family = family_of(family)?;
    let threads = crate::numbers::workers(workers)?;
    let cells = cells_of(params, at)?;
    let options = MapOptions::default().with_threads(threads);
    let interrupt = AtomicBool::new(false);

    let (result, interruption) = py.detach(|| {
        std::thread::scope(|scope| {
            let (sender, receiver) = mpsc::channel();
            let (cells, options, interrupt) = (&cells, &options, &interrupt);
            let worker = scope.spawn(move || {
                let out = stability_cells(family, cells, options, interrupt);
                // The receiver waits for this message; it cannot have gone.
                let _ = sender.send(());
                out
            });
            let mut interruption: Option<PyErr> = None;
            loop {
                match receiver.recv_timeout(SIGNAL_POLL) {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if interruption.is_none()
                            && let Err(error) = Python::attach(|py| py.check_signals())
                        {
                            interruption = Some(error);
                            interrupt.store(true, Ordering::Relaxed);
                        }
                    }
                }
            }
            let result = worker.join().unwrap_or_else(|_| {
                Err(springsat::Error::NotConverged {
                    what: "stability map",
                    iterations: 0,
                    reason: "a worker thread panicked".into(),
                })
            });
            (result, interruption)
        })
    });
    if let Some(error) = interruption {
        // Ctrl-C (or an exception raised by a signal handler): nothing half-built is returned.
        return Err(error);
    }
    let outcomes = result.map_err(CoreError)?;

    let n = outcomes.len();
    let mut exists = Vec::with_capacity(n);
    let mut status = Vec::with_capacity(n);
    let mut message = Vec::with_capacity(n);
    let nan = f64::NAN;
    let mut columns: [Vec<f64>; 5] = std::array::from_fn(|_| Vec::with_capacity(n));
    let mut n_neutral = Vec::with_capacity(n);
    let mut stable = Vec::with_capacity(n);
    // Per mode (pitch, roll, stretch): frequency, decay rate, status code.
    let mut rates: [(Vec<f64>, Vec<f64>, Vec<i64>); 3] = std::array::from_fn(|_| {
        (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        )
    });
    for outcome in outcomes {
        // Every cell was computed: the interrupt is only set together with `interruption`.
        let outcome = outcome.unwrap_or_else(|| {
            Err(springsat::Error::NotConverged {
                what: "stability map",
                iterations: 0,
                reason: "the cell was not computed (interrupted)".into(),
            })
        });
        status.push(i64::from(CellStatus::of(&outcome).code()));
        match outcome {
            Ok(v) => {
                exists.push(true);
                message.push(String::new());
                for (column, value) in columns.iter_mut().zip([
                    v.omega,
                    v.separation,
                    v.extension,
                    v.growth_rate,
                    v.decay_rate,
                ]) {
                    column.push(value);
                }
                n_neutral.push(i64::try_from(v.n_neutral).unwrap_or(i64::MAX));
                stable.push(v.stable);
                for (slot, rate) in rates.iter_mut().zip([v.pitch, v.roll, v.stretch]) {
                    let (frequency, decay_rate, code) = rate_fields(rate);
                    slot.0.push(frequency);
                    slot.1.push(decay_rate);
                    slot.2.push(i64::from(code));
                }
            }
            Err(error) => {
                exists.push(false);
                message.push(error.to_string());
                for column in &mut columns {
                    column.push(nan);
                }
                n_neutral.push(-1);
                stable.push(false);
                for slot in &mut rates {
                    slot.0.push(nan);
                    slot.1.push(nan);
                    slot.2.push(i64::from(ABSENT));
                }
            }
        }
    }
    let out = PyDict::new(py);
    out.set_item("exists", PyArray1::from_vec(py, exists))?;
    out.set_item("status", PyArray1::from_vec(py, status))?;
    out.set_item("message", PyList::new(py, message)?)?;
    let [omega, separation, extension, growth_rate, decay_rate] = columns;
    for (name, column) in [
        ("omega", omega),
        ("separation", separation),
        ("extension", extension),
        ("growth_rate", growth_rate),
        ("decay_rate", decay_rate),
    ] {
        out.set_item(name, arrays::vector(py, column))?;
    }
    out.set_item("n_neutral", PyArray1::from_vec(py, n_neutral))?;
    out.set_item("stable", PyArray1::from_vec(py, stable))?;
    for (name, (frequency, decay_rate, code)) in ["pitch", "roll", "stretch"].into_iter().zip(rates)
    {
        out.set_item(format!("{name}_frequency"), arrays::vector(py, frequency))?;
        out.set_item(format!("{name}_decay_rate"), arrays::vector(py, decay_rate))?;
        out.set_item(format!("{name}_rate_status"), PyArray1::from_vec(py, code))?;
    }
    Ok(out)
}
