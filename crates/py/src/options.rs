//! simulate's keywords read into the core's [`SimulationOptions`], each checked and named in
//! its errors: the method, the formulation (with its reference), the frame, the tolerances,
//! the limits, the span and the start. Shared by `simulate`, the ensemble's chunk runner and
//! the dense trajectory's unpickling.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use springsat::State;
use springsat::state::DIM;
use springsat::{AbsoluteTolerance, Formulation, Frame, Initial, Method, SimulationOptions};

use crate::arrays::{self, Layout};
use crate::equilibria::PyEquilibrium;
use crate::errors::{CoreError, invalid_setting};
use crate::names;
use crate::numbers::{self, Real, float_repr};
use crate::relative::PyRelativeState;

/// A keyword argument that takes a name (`method`, `formulation`, `frame`) as pyo3 extracted
/// it: the str, or the type of what was given instead. Extraction never fails;
/// [`Name::get`] raises the TypeError naming the keyword, which pyo3 cannot put into the
/// message itself.
#[derive(Debug, Clone)]
pub struct Name(Result<String, String>);

impl From<&str> for Name {
    fn from(name: &str) -> Self {
        Self(Ok(name.to_string()))
    }
}

impl Name {
    /// The name given for `keyword`, or a TypeError naming it.
    pub fn get(&self, keyword: &str) -> PyResult<&str> {
        self.0.as_deref().map_err(|what| {
            PyTypeError::new_err(format!("`{keyword}` must be a str (a name); got {what}"))
        })
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Name {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Self(match obj.cast::<PyString>() {
            Ok(text) => Ok(text.to_cow()?.into_owned()),
            Err(_) => Err(numbers::type_name(&obj)),
        }))
    }
}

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
    method: &Name,
    rtol: Option<Real>,
    atol: Option<&Bound<'_, PyAny>>,
    dt: Option<Real>,
    t_eval: Option<&Bound<'_, PyAny>>,
    formulation: &Name,
    frame: &Name,
    omega: Option<Real>,
    first_step: Option<Real>,
    max_step: Option<Real>,
    max_steps: Option<&Bound<'_, PyAny>>,
    max_output_points: Option<&Bound<'_, PyAny>>,
    events: Option<&Bound<'_, PyAny>>,
    reference: Option<&Bound<'_, PyAny>>,
    order: Option<&Bound<'_, PyAny>>,
) -> PyResult<(SimulationOptions, Vec<String>)> {
    let (method, formulation, frame) = (
        method.get("method")?,
        formulation.get("formulation")?,
        frame.get("frame")?,
    );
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
