"""springsat.simulate against scipy's solve_ivp (DOP853) on eq. 4 and eq. 20 written in numpy.

Tolerances: both integrators are run at rtol = 1e-12 with atol = 1e-12 times each component's
scale. A tolerance-controlled integrator keeps the local error of each step near tol * |y|;
over one orbit (~1200 steps of DOP853, ~5000 of DOPRI5 at this tolerance) the global error of
a Kepler-like orbit grows about linearly, and the two codes' errors are independent, so the
bound used is 1e3 * tol * scale (a factor the step count bounds, not fitted to the result).

The scales are the orbit's radius for positions and its speed for velocities. (The spring
also turns a position error dx into a velocity error w_s dx, w_s = sqrt(k / m_red) = 0.16/s
here; with the measured position errors, ~1e-12 of the radius, that stays below the velocity
bound, which it would not if the position errors used up their own bound.)
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import springsat as ss
from interrupts import CtrlC

import reference as ref

if not hasattr(ss, "simulate"):  # pragma: no cover - until the core's simulate lands
    pytest.skip("springsat.simulate is not bound yet", allow_module_level=True)

TOL = 1e-12
#: The most accurate method this build offers, for the tightest comparisons.
METHOD_HIGH = "dop853"
BOUND = 1e3 * TOL
P = ss.Params(k=0.07, mu=0.01, m2=4.0)
R = 7.0e6
W = math.sqrt(P.gm / R**3)
PERIOD = 2 * math.pi / W


def assert_close(actual: np.ndarray, expect: np.ndarray, bound: np.ndarray) -> None:
    """|actual - expect| < bound elementwise: states (12,) or (12, n), one bound per component."""
    bound = np.asarray(bound)
    if actual.ndim == 2:
        bound = bound[:, None]
    ratio = np.abs(np.asarray(actual) - np.asarray(expect)) / np.broadcast_to(bound, actual.shape)
    worst = np.unravel_index(ratio.argmax(), ratio.shape)
    assert np.all(ratio < 1.0), f"worst error / bound = {ratio.max():.3g} at {worst}"


def method_or_skip(method: str) -> str:
    """The method name, or a skip when this build's core lacks it (dop853 is planned)."""
    y0 = ref.circular_state(P, R)
    try:
        ss.simulate(P, y0, (0.0, 1.0), method=method)
    except ss.InvalidSettingError as error:
        pytest.skip(str(error))
    return method


def scales(y0: np.ndarray) -> np.ndarray:
    """Per-component scales of states [r1, r2, v1, v2]: the orbit's radius and speed."""
    pos = np.linalg.norm(y0[:6].reshape(2, 3), axis=1).max()
    vel = np.linalg.norm(y0[6:].reshape(2, 3), axis=1).max()
    return np.array([pos] * 6 + [vel] * 6)


def error_scales(y0: np.ndarray) -> np.ndarray:
    """Scales of the global errors: those of the state."""
    return scales(y0)


def inertial_states() -> list[np.ndarray]:
    base = ref.circular_state(P, R, sep=2.5)
    tilted = ref.circular_state(P, R, sep=3.0, vz=0.01)
    tilted[3:6] += [0.0, 0.5, 0.3]
    eccentric = ref.circular_state(P, R * 1.1, sep=1.5)
    eccentric[6:12] *= 1.05
    return [base, tilted, eccentric]


def scipy_inertial(y0: np.ndarray, t_eval: np.ndarray, p: ss.Params = P) -> np.ndarray:
    atol = TOL * scales(y0)
    sol = solve_ivp(
        lambda t, y: ref.inertial_rhs(p, y),
        (t_eval[0], t_eval[-1]),
        y0,
        method="DOP853",
        rtol=TOL,
        atol=atol,
        t_eval=t_eval,
    )
    assert sol.success
    return np.asarray(sol.y)


@pytest.mark.parametrize("index", range(3))
@pytest.mark.parametrize("method", ["dopri5", "dop853"])
@pytest.mark.parametrize("formulation", ["inertial", "relative", "rotating"])
def test_inertial_frame_against_scipy(index: int, method: str, formulation: str) -> None:
    y0 = inertial_states()[index]
    t_eval = np.linspace(0.0, PERIOD, 25)
    expect = scipy_inertial(y0, t_eval)
    sol = ss.simulate(
        P,
        y0,
        (0.0, PERIOD),
        method=method_or_skip(method),
        rtol=TOL,
        atol=TOL * scales(y0),
        t_eval=t_eval,
        formulation=formulation,
        omega=W if formulation == "rotating" else None,
    )
    assert sol.success, sol.message
    assert sol.status == 0
    np.testing.assert_array_equal(sol.t, t_eval)
    assert sol.y.shape == (12, 25)
    assert sol.y.dtype == np.float64
    # The first column is y0 itself, or (relative formulation) y0 through R, d and back: a few ulps.
    assert_close(sol.y[:, 0], y0, 4 * np.spacing(scales(y0)))
    assert_close(sol.y, expect, BOUND * error_scales(y0))


@pytest.mark.parametrize("formulation", ["inertial", "relative", "rotating"])
def test_rotating_frame_against_scipy(formulation: str) -> None:
    w = W * 1.01
    y_inertial = inertial_states()[1]
    y0 = ss.to_rotating(y_inertial, w)
    t_eval = np.linspace(0.0, PERIOD, 13)
    sol_scipy = solve_ivp(
        lambda t, y: ref.rotating_rhs(P, w, y),
        (0.0, PERIOD),
        y0,
        method="DOP853",
        rtol=TOL,
        atol=TOL * scales(y0),
        t_eval=t_eval,
    )
    assert sol_scipy.success
    sol = ss.simulate(
        P,
        y0,
        (0.0, PERIOD),
        method=METHOD_HIGH,
        rtol=TOL,
        atol=TOL * scales(y0),
        t_eval=t_eval,
        formulation=formulation,
        frame="rotating",
        omega=w,
    )
    assert sol.success, sol.message
    # Error scales are the inertial ones: a formulation integrating inertial coordinates makes
    # velocity errors of tol * (orbital speed), and the frame's rotation moves position errors
    # into rotating-frame velocities by omega * dr; the rotating-frame speeds (1% of the
    # orbital speed here) are no measure of either.
    assert_close(sol.y, sol_scipy.y, BOUND * error_scales(y_inertial))
    # The same motion seen from the inertial frame.
    back = ss.to_inertial(sol.y, w, sol.t)
    direct = scipy_inertial(y_inertial, t_eval)
    assert_close(back, direct, BOUND * error_scales(y_inertial))


def test_rk4_converges_at_fourth_order() -> None:
    # A free spring (GM negligible): x(t) = x0 cos(w t) exactly. RK4's error on it is a phase
    # error T w^5 h^4 / 120 (order 4) plus an amplitude error T w^6 h^5 / 144 (order 5); at
    # w T = 4.5 pi, where cos = 0, only the phase error shows, so halving h divides the error
    # by 16 up to O(h^2) corrections (w h = 0.16 and 0.08 here).
    p = ss.Params(gm=1e-30, k=0.07, m2=4.0, planet_radius=0.0)
    w = math.sqrt(p.k / p.reduced_mass)
    t_end = 4.5 * math.pi / w
    y0 = np.array([1e7 + 2.5, 0, 0, 1e7, 0, 0, 0, 0, 0, 0, 0, 0])
    exact = 0.5 * math.cos(w * t_end)
    errors = []
    for steps in (90, 180):
        sol = ss.simulate(p, y0, (0.0, t_end), method="rk4", dt=t_end / steps, events=())
        assert sol.success
        assert sol.t[-1] == t_end
        assert len(sol.t) == steps + 1
        errors.append(abs(sol.extension[-1] - exact))
    ratio = errors[0] / errors[1]
    assert 15 < ratio < 17, errors


def test_solution_shape_and_derived_arrays() -> None:
    y0 = inertial_states()[1]
    sol = ss.simulate(P, y0, (0.0, 600.0), rtol=1e-10)
    n = len(sol.t)
    assert n >= 2
    assert sol.t[0] == 0.0
    assert sol.t[-1] == 600.0
    assert np.all(np.diff(sol.t) > 0)
    assert sol.y.shape == (12, n)
    for name in ("separation", "extension", "pitch", "roll"):
        arr = getattr(sol, name)
        assert arr.shape == (n,), name
        assert arr.dtype == np.float64
    rel = ss.to_relative(P, sol.y)
    np.testing.assert_allclose(sol.separation, np.linalg.norm(rel[3:6], axis=0), rtol=1e-8)
    np.testing.assert_allclose(sol.extension, sol.separation - P.l, atol=1e-14)
    assert sol.relative.shape == (12, n)
    # scipy's layout as scipy builds it: the transposed view of an (n, 12) C-ordered buffer
    # (each state's 12 numbers contiguous), not a copy.
    for states in (sol.y, sol.relative):
        assert states.base is not None and states.base.shape == (n, 12)
        assert states.base.flags.c_contiguous and states.T.flags.c_contiguous
    assert sol.nfev > 0
    assert sol.naccepted > 0
    assert sol.message
    assert sol.events == []


def test_rejected_steps_are_counted() -> None:
    # A first step of the whole span (600 s) fails the error test: the control rejects it and
    # retries shorter, and the counts say so; each attempt costs the method's evaluations.
    y0 = inertial_states()[1]
    for method, per_attempt in (("dopri5", 6), ("dop853", 12)):
        plain = ss.simulate(P, y0, (0.0, 600.0), rtol=1e-10, method=method, events=())
        forced = ss.simulate(
            P, y0, (0.0, 600.0), rtol=1e-10, method=method, events=(), first_step=600.0
        )
        assert plain.success and forced.success
        assert forced.nrejected >= 1, method
        for sol, start in ((forced, 1), (plain, 2)):
            # FSAL: one evaluation at the start (two with the first-step estimate's, when
            # the step is not given), `per_attempt` for every attempt, and one for each
            # stiffness test (every 100th accepted step while none is stiff).
            attempts = sol.naccepted + sol.nrejected
            expected = start + per_attempt * attempts + sol.naccepted // 100
            assert sol.nfev == expected, (method, sol.nfev, expected)


def test_energy_and_momentum() -> None:
    p = ss.Params(k=0.07)
    y0 = inertial_states()[1]
    sol = ss.simulate(p, y0, (0.0, PERIOD), rtol=1e-12, formulation="relative")
    e = ss.energy(p, sol.y)
    scale = abs(e[0])
    assert np.abs(e - e[0]).max() < 1e3 * 1e-12 * scale
    lz = ss.angular_momentum(p, sol.y)
    assert lz.shape == (3, len(sol.t))
    assert np.abs(lz - lz[:, [0]]).max() < 1e3 * 1e-12 * np.abs(lz[:, 0]).max()
    pd = ss.Params(k=0.07, mu=0.5)
    sol = ss.simulate(pd, y0, (0.0, 2000.0), rtol=1e-12)
    e = ss.energy(pd, sol.y)
    assert np.all(np.diff(e) < 1e-12 * scale * 10)


def test_backward_integration() -> None:
    # Without friction: backward in time the damping becomes a growth (e^10 over half an
    # orbit at mu = 0.01), which would amplify both codes' errors alike.
    p = P.replace(mu=0.0)
    y0 = inertial_states()[0]
    t_eval = np.linspace(0.0, -PERIOD / 2, 7)
    sol = ss.simulate(
        p,
        y0,
        (0.0, -PERIOD / 2),
        method=METHOD_HIGH,
        rtol=TOL,
        atol=TOL * scales(y0),
        t_eval=t_eval,
        formulation="inertial",
    )
    assert sol.success
    expect = scipy_inertial(y0, t_eval, p)
    assert_close(sol.y, expect, BOUND * error_scales(y0))


def falling_state() -> np.ndarray:
    y0 = ref.circular_state(P, R, sep=2.5)
    y0[6:12] *= 0.5
    return y0


def test_impact_event_against_scipy() -> None:
    y0 = falling_state()

    def impact(t: float, y: np.ndarray) -> float:
        return float(min(np.linalg.norm(y[0:3]), np.linalg.norm(y[3:6])) - P.planet_radius)

    impact.terminal = True  # type: ignore[attr-defined]
    expect = solve_ivp(
        lambda t, y: ref.inertial_rhs(P, y),
        (0.0, PERIOD),
        y0,
        method="DOP853",
        rtol=TOL,
        atol=TOL * scales(y0),
        events=impact,
    )
    assert expect.status == 1
    t_hit = expect.t_events[0][0]
    sol = ss.simulate(P, y0, (0.0, PERIOD), rtol=TOL, atol=TOL * scales(y0), events=("impact",))
    assert sol.status == 1
    assert sol.success
    assert len(sol.events) == 1
    ev = sol.events[0]
    assert ev.name == "impact"
    # The event time is located to the root finder's precision; its error follows the states'.
    assert abs(ev.t - t_hit) < 1e-6 * PERIOD
    assert sol.t[-1] == pytest.approx(ev.t, abs=1e-9)
    assert ev.y.shape == (12,)
    assert min(np.linalg.norm(ev.y[0:3]), np.linalg.norm(ev.y[3:6])) == pytest.approx(
        P.planet_radius, rel=1e-9
    )
    assert sol.t_events[0].shape == (1,)
    assert sol.y_events[0].shape == (1, 12)
    # Without the event the integration goes on below the surface until the end or a failure.
    free = ss.simulate(P, y0, (0.0, 100.0), events=())
    assert free.status == 0


def test_failures_keep_what_was_computed() -> None:
    y0 = inertial_states()[0]
    sol = ss.simulate(P, y0, (0.0, PERIOD), max_steps=10)
    assert sol.status == -1
    assert not sol.success
    assert "step" in sol.message.lower()
    assert len(sol.t) >= 2
    assert sol.y.shape == (12, len(sol.t))
    np.testing.assert_array_equal(sol.y[:, 0], y0)


def test_relative_initial_state_keeps_digits() -> None:
    # A separation of 2 m + 1e-12 m survives in a relative state, not in absolute positions.
    p = ss.Params(k=0.07)
    rel = ss.to_relative(p, ref.circular_state(p, R, sep=2.0))
    rel[3:6] = [2.0 + 1e-12, 0.0, 0.0]
    sol = ss.simulate(p, ss.RelativeState(rel), (0.0, 1e-3), method="rk4", dt=1e-3)
    assert sol.extension[0] == pytest.approx(1e-12, rel=1e-3)


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals")
def test_ctrl_c_interrupts_promptly() -> None:
    # 170 000 orbits: minutes of CPU; only the end point is kept. Ctrl-C comes while it runs
    # (after the first progress report): the run stops at its next poll of the signals
    # (every 20 ms), before the reports (at most every 0.1 s) go on.
    y0 = inertial_states()[0]
    ctrl_c = CtrlC()
    try:
        with pytest.raises(KeyboardInterrupt):
            ss.simulate(
                P, y0, (0.0, 1e9), rtol=1e-10, t_eval=[0.0, 1e9], max_steps=10**12,
                progress=ctrl_c,
            )  # fmt: skip
    finally:
        ctrl_c.cancel()
    assert ctrl_c.sent.is_set()


class OtherThreadDone(Exception):
    """Raised by a progress callback once the other thread has done its work."""


def test_releases_the_gil() -> None:
    # While simulate integrates, another thread takes the GIL 100 times (a 1 ms sleep each):
    # it is done by the first few progress reports (at most one every 0.1 s). Were the GIL
    # held, that thread could run only while a report runs Python, a turn per report at most.
    y0 = inertial_states()[0]
    turns = 100
    done = threading.Event()

    def work() -> None:
        for _ in range(turns):
            time.sleep(0.001)
        done.set()

    reports: list[float] = []

    def progress(t: float, _total: float) -> None:
        reports.append(t)
        if done.is_set():
            raise OtherThreadDone
        if len(reports) >= turns // 2:
            raise AssertionError(f"the other thread is not done after {len(reports)} reports")

    thread = threading.Thread(target=work)
    thread.start()
    try:
        with pytest.raises(OtherThreadDone):
            # 170 000 orbits: minutes of CPU, stopped by the progress callback.
            ss.simulate(
                P, y0, (0.0, 1e9), rtol=1e-10, t_eval=[0.0, 1e9], max_steps=10**12,
                progress=progress,
            )  # fmt: skip
    finally:
        thread.join()
    assert len(reports) < turns // 4, reports


def test_stormer_matches_dop853_without_friction_and_refuses_friction() -> None:
    # Stormer's method (one evaluation per step) against springsat's dop853 at rtol 1e-13
    # and against scipy's DOP853 on eq. (4) (an independent code and formulation), one orbit.
    p = ss.Params(k=0.07, mu=0.0)
    eq = ss.radial(p, 7_000_002.0)
    delta = np.zeros(12)
    delta[9:12] = [1e-3, -1e-3, 5e-4]
    start = eq.relative_state().perturbed(delta)
    period = 2 * math.pi / eq.omega
    rate = math.sqrt(p.k / (p.m1 * p.m2 / (p.m1 + p.m2)))
    t_eval = np.linspace(0.0, period, 11)
    t_eval[-1] = period
    dop = ss.simulate(p, start, (0.0, period), method="dop853", rtol=1e-13, t_eval=t_eval)
    sol = ss.simulate(
        p, start, (0.0, period), method="stormer", dt=0.1 / rate, order=10, t_eval=t_eval
    )
    assert sol.success and dop.success
    # Order 10 at w dt = 0.1: about 5e-11 of the 9 mm amplitude per spring period, over 110
    # periods: 5e-11 m at most (the Rust test measures 5e-12 m).
    gap = np.abs(sol.relative[3:6] - dop.relative[3:6]).max()
    assert gap < 1e-9, gap
    y0 = start.to_state(p)
    scipy = solve_ivp(
        lambda t, y: ref.inertial_rhs(p, y),
        (0.0, period),
        y0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-13 * scales(y0),
        t_eval=t_eval,
    )
    # scipy's absolute positions hold about 1e-13 of 7e6 m per step over ~1e4 steps.
    assert np.abs(sol.y[0:6] - scipy.y[0:6]).max() < 1e3 * 1e-13 * 7e6
    with pytest.raises(ss.InvalidSettingError, match="method"):
        ss.simulate(ss.Params(k=0.07, mu=0.01), start, (0.0, 10.0), method="stormer", dt=1.0)
    with pytest.raises(ss.InvalidSettingError, match="order"):
        ss.simulate(p, start, (0.0, 10.0), method="dop853", order=8)
    with pytest.raises(ss.InvalidSettingError, match="order"):
        ss.simulate(p, start, (0.0, 10.0), method="stormer", dt=1.0, order=13)
    with pytest.raises(ss.InvalidSettingError, match="dt"):
        ss.simulate(p, start, (0.0, 10.0), method="stormer")


def test_final_state_is_the_last_state_reached_whatever_the_grid() -> None:
    # Without t_eval every step is kept: the last point is the final state, bit for bit.
    y0 = inertial_states()[0]
    every = ss.simulate(P, y0, (0.0, 600.0), rtol=1e-10)
    assert every.t_final == every.t[-1] == 600.0
    np.testing.assert_array_equal(every.y_final, every.y[:, -1])
    np.testing.assert_array_equal(every.relative_final, every.relative[:, -1])
    # An output grid that stops early does not move the end: the same steps are taken (the
    # grid only samples their interpolants), so the final state is the same bits.
    early = ss.simulate(P, y0, (0.0, 600.0), rtol=1e-10, t_eval=[0.0, 100.0])
    assert early.t[-1] == 100.0 and early.t_final == 600.0
    np.testing.assert_array_equal(early.y_final, every.y_final)
    np.testing.assert_array_equal(early.relative_final, every.relative_final)
    # A run stopped by the step limit restarts from its final state.
    cut = ss.simulate(P, y0, (0.0, 600.0), rtol=1e-10, max_steps=5, t_eval=[0.0, 600.0])
    assert cut.status == -1 and 0.0 < cut.t_final < 600.0
    assert cut.y_final.shape == (12,) and cut.relative_final.shape == (12,)
