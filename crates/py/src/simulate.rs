//! `springsat.simulate`: the keywords read ([`crate::options`]), the integration without the
//! GIL (Ctrl-C polled, the progress reported), the trajectory into a
//! [`crate::solution::PySolution`].

use std::time::Instant;

use pyo3::prelude::*;

use springsat::simulate_with;

use crate::errors::CoreError;
use crate::numbers::Real;
use crate::options::{Name, initial_of, options_of, span_of};
use crate::params::PyParams;
use crate::progress::SIGNAL_POLL;
use crate::solution::{PySolution, solution};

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
/// terminal, a bool or an int count, and direction), in any mix; every zero of each on the
/// steps' interpolants is found, even two inside one step (the guarantee and its cost:
/// springsat.events), and t_events, y_events list each event's occurrences, in the order
/// of the events given. A non-terminal event whose function is zero at t0 occurs at t0
/// (scipy's rule); a terminal one never ends the run at t0, and stops it at its first zero
/// inside a step. An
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
        params, y0, t_span, *, method = Name::from("auto"), rtol = None, atol = None,
        dt = None, t_eval = None, formulation = Name::from("relative"),
        frame = Name::from("inertial"), omega = None,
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
    method: Name,
    rtol: Option<Real>,
    atol: Option<&Bound<'_, PyAny>>,
    dt: Option<Real>,
    t_eval: Option<&Bound<'_, PyAny>>,
    formulation: Name,
    frame: Name,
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
        &method,
        rtol,
        atol,
        dt,
        t_eval,
        &formulation,
        &frame,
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
