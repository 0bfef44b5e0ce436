"""Events, dense output, progress and the last state of springsat.simulate.

Callable events and ``sol.sol`` are checked against scipy's ``solve_ivp`` (DOP853) on eq. 4
written in numpy (tests/reference.py), at rtol = 1e-12 with atol = 1e-12 times each
component's scale; as in tests/test_simulate.py, the two codes' states then agree to
``1e3 * tol * scale`` (the global error of ~1e3 steps of independent local errors near
``tol * scale``). An event time then agrees to that state bound over the event function's
rate at the crossing. Built-in events are checked against the dense trajectory sampled
finely: the occurrences are its sign changes, the times its roots.
"""

from __future__ import annotations

import math
import pickle
import sys
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import springsat as ss
from springsat import events

import reference as ref

TOL = 1e-12
BOUND = 1e3 * TOL
P = ss.Params(k=0.07, mu=0.01, m2=4.0)
R = 7.0e6
PERIOD = 2 * math.pi * math.sqrt(R**3 / P.gm)


def tilted_state() -> np.ndarray:
    """A state near a circular orbit, its plane tilted (z crosses zero every half orbit at
    ~100 m/s), the spring oscillating."""
    y0 = ref.circular_state(P, R, sep=2.5)
    y0[8] += 100.0
    y0[11] += 100.0
    y0[6] += 1e-3
    return y0


def scales(y0: np.ndarray) -> np.ndarray:
    pos = np.linalg.norm(y0[:6].reshape(2, 3), axis=1).max()
    vel = np.linalg.norm(y0[6:].reshape(2, 3), axis=1).max()
    return np.array([pos] * 6 + [vel] * 6)


def z1(t: float, y: np.ndarray) -> float:
    """The z of r1 minus 1 km, m (crossed once per orbit rising)."""
    return float(y[2] - 1000.0)


def radius1(t: float, y: np.ndarray) -> float:
    """|r1| minus 7001 km, m (crossed twice per orbit by the tilted state's |r1|)."""
    return float(np.linalg.norm(y[0:3]) - (R + 1000.0))


def test_callable_events_agree_with_solve_ivp() -> None:
    y0 = tilted_state()
    s = scales(y0)
    span = (0.0, 1.6 * PERIOD)
    z1.direction = 1  # type: ignore[attr-defined]
    radius1.terminal = 2  # type: ignore[attr-defined]
    mine = ss.simulate(
        P,
        y0,
        span,
        method="dop853",
        rtol=TOL,
        atol=TOL * s,
        formulation="inertial",
        events=[z1, "impact", radius1],
    )
    theirs = solve_ivp(
        lambda t, y: ref.inertial_rhs(P, y),
        span,
        y0,
        method="DOP853",
        rtol=TOL,
        atol=TOL * s,
        events=[z1, radius1],
    )
    assert theirs.status == mine.status == 1
    assert len(mine.t_events) == 3 and len(mine.t_events[1]) == 0
    for mine_t, mine_y, their_t, their_y in (
        (mine.t_events[0], mine.y_events[0], theirs.t_events[0], theirs.y_events[0]),
        (mine.t_events[2], mine.y_events[2], theirs.t_events[1], theirs.y_events[1]),
    ):
        assert len(mine_t) == len(their_t) > 0
        assert np.all(np.abs(mine_y - their_y) < BOUND * s)
    # Times: the state bound over the rate of the event function there.
    rate_z = np.abs(mine.y_events[0][:, 8])
    assert np.all(np.abs(mine.t_events[0] - theirs.t_events[0]) < BOUND * s[0] / rate_z)
    rate_r = np.abs(
        np.einsum("ij,ij->i", mine.y_events[2][:, 0:3], mine.y_events[2][:, 6:9])
        / np.linalg.norm(mine.y_events[2][:, 0:3], axis=1)
    )
    assert np.all(np.abs(mine.t_events[2] - theirs.t_events[1]) < BOUND * s[0] / rate_r)
    # The second occurrence of radius1 ended both runs there.
    assert mine.t_final == mine.t_events[2][-1]
    assert mine.events[-1].name == "radius1"


def test_builtin_events_compose_with_callables_in_the_order_given() -> None:
    eq = ss.radial(P, 7_000_002.0)
    start = eq.relative_state().perturbed(np.r_[np.zeros(9), 1e-3, 1e-3, 0.0])
    calls: list[float] = []

    def above(t: float, y: np.ndarray) -> float:
        calls.append(t)
        return float(np.linalg.norm(y[0:3] - y[3:6]) - (eq.separation + 1e-3))

    sol = ss.simulate(
        P,
        start,
        (0.0, 600.0),
        method="dop853",
        rtol=1e-11,
        events=[events.slack(), above, "impact", events.separation(eq.separation + 1e-3)],
        dense_output=True,
    )
    assert sol.success and len(sol.t_events) == 4
    assert len(sol.t_events[0]) > 2 and len(sol.t_events[2]) == 0
    # The callable (from absolute positions, rounded to ~1e-9 m at ~1e-3 m/s) and the
    # built-in (from the separation itself) find the same crossings.
    assert len(sol.t_events[1]) == len(sol.t_events[3]) > 2
    assert np.all(np.abs(sol.t_events[1] - sol.t_events[3]) < 1e-5)
    assert {e.name for e in sol.events} == {"slack", "above", "separation"}
    assert calls and all(np.diff(calls) != 0)


def _roots(f: Any, t0: float, t1: float, dt: float, direction: int) -> np.ndarray:
    """Sign changes of f sampled every dt in `direction`, bisected to the last bit."""
    grid = np.linspace(t0, t1, int(abs(t1 - t0) / dt) + 1)
    values = np.asarray(f(grid))
    found = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:]):
        rising, falling = fa < 0 <= fb, fa > 0 >= fb
        if not (rising or falling) or (direction > 0 and not rising):
            continue
        if direction < 0 and not falling:
            continue
        lo, hi = a, b
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if (f(mid) > 0) == (fa > 0):
                lo = mid
            else:
                hi = mid
        found.append(hi)
    return np.array(found)


@pytest.mark.parametrize(
    ("event", "quantity", "value", "direction"),
    [
        (events.separation(2.0 + 3e-3, direction=1), "separation", 2.0 + 3e-3, 1),
        (events.extension(2e-3), "extension", 2e-3, 0),
        (events.pitch(0.02, direction=-1), "pitch", 0.02, -1),
        (events.roll(0.01), "roll", 0.01, 0),
    ],
)
def test_builtin_events_are_the_roots_of_the_densely_sampled_quantity(
    event: events.Event, quantity: str, value: float, direction: int
) -> None:
    p = P.replace(mu=0.0)
    eq = ss.radial(p, 7_000_002.0)
    start = eq.relative_state().perturbed(np.r_[np.zeros(9), 1e-2, 1e-3, 1e-3])
    span = (0.0, 3000.0)
    sol = ss.simulate(
        p, start, span, method="dop853", rtol=1e-11, events=[event], dense_output=True
    )

    def f(t: Any) -> Any:
        return getattr(sol.sol, quantity)(t) - value

    expected = _roots(f, *span, 0.25, direction)
    located = sol.t_events[0]
    assert len(expected) >= 1
    assert len(located) == len(expected)
    # Same interpolant: the two formulas of the quantity differ by rounding (16 eps of its
    # scale: the separation ~2 m, the angles ~pi) over its rate, plus the time's ulps.
    scale = 2.0 if quantity in ("separation", "extension") else math.pi
    h = 1e-3
    rate = np.abs((f(expected + h) - f(expected - h)) / (2 * h))
    bound = 16 * np.finfo(float).eps * (scale / rate + span[1])
    assert np.all(np.abs(located - expected) <= bound)


def test_periapsis_and_apoapsis_alternate_half_an_orbit_apart() -> None:
    y0 = ref.circular_state(P, R)
    y0[6:] *= 1.001
    sol = ss.simulate(
        P, y0, (0.0, 2.2 * PERIOD), events=[events.periapsis(), events.apoapsis()], rtol=1e-11
    )
    peri, apo = sol.t_events
    # Started at periapsis (R.V = 0 there exactly, rising: a periapsis at t0, scipy's rule),
    # apoapsis at T/2 and 3T/2, periapsis at T and 2T, T Kepler's period of the centre of
    # mass's orbit (the spring's tidal coupling changes it by ~(d/r)^2 ~ 1e-13).
    assert peri[0] == 0.0
    peri = peri[1:]
    com = (P.m1 * y0[0:3] + P.m2 * y0[3:6]) / P.total_mass
    v = (P.m1 * y0[6:9] + P.m2 * y0[9:12]) / P.total_mass
    a = 1.0 / (2.0 / np.linalg.norm(com) - v @ v / P.gm)
    period = 2 * math.pi * math.sqrt(a**3 / P.gm)
    np.testing.assert_allclose(peri, [period, 2 * period], rtol=1e-6)
    np.testing.assert_allclose(apo, [period / 2, 1.5 * period], rtol=1e-6)


def test_terminal_counts_stop_at_that_occurrence() -> None:
    eq = ss.radial(P, 7_000_002.0)
    start = eq.relative_state().perturbed(np.r_[np.zeros(9), 1e-2, 0.0, 0.0])
    value = eq.extension + 1e-3
    every = ss.simulate(P, start, (0.0, 600.0), events=[events.extension(value)])
    third = ss.simulate(P, start, (0.0, 600.0), events=[events.extension(value, terminal=3)])
    assert len(every.t_events[0]) > 5
    assert third.status == 1
    np.testing.assert_array_equal(third.t_events[0], every.t_events[0][:3])
    assert third.t_final == every.t_events[0][2]
    np.testing.assert_array_equal(third.y_final, third.y_events[0][-1])


def test_an_exception_in_a_callable_propagates_and_stops_the_run() -> None:
    calls: list[float] = []

    def fails(t: float, y: np.ndarray) -> float:
        calls.append(t)
        if t > 100.0:
            raise RuntimeError("the event broke at t > 100")
        return 1.0

    with pytest.raises(RuntimeError, match="broke"):
        ss.simulate(P, ref.circular_state(P, R), (0.0, 10 * PERIOD), events=[fails])
    # Not called again after it raised.
    assert calls[-1] > 100.0 and sum(t > 100.0 for t in calls) == 1


@pytest.mark.parametrize(
    ("returned", "error"),
    [
        (float("nan"), ss.InvalidSettingError),
        (float("inf"), ss.InvalidSettingError),
        ("1.0", TypeError),
        (1j, TypeError),
        (None, TypeError),
        (np.array([1.0, 2.0]), TypeError),
    ],
)
def test_a_callable_returning_no_finite_real_is_an_error_naming_it(
    returned: object, error: type[Exception]
) -> None:
    calls = []

    def bad_event(t: float, y: np.ndarray) -> object:
        calls.append(t)
        return returned

    with pytest.raises(error, match="bad_event"):
        ss.simulate(P, ref.circular_state(P, R), (0.0, 100.0), events=[bad_event])
    assert len(calls) == 1  # at the first evaluation


@pytest.mark.parametrize(
    ("attribute", "value", "error"),
    [
        ("direction", "up", TypeError),
        ("direction", float("nan"), ss.InvalidSettingError),
        ("terminal", -1, ss.InvalidSettingError),
        ("terminal", 1.5, TypeError),
        ("terminal", "yes", TypeError),
    ],
)
def test_invalid_scipy_attributes_are_errors_naming_the_event(
    attribute: str, value: object, error: type[Exception]
) -> None:
    def g(t: float, y: np.ndarray) -> float:
        return 1.0

    setattr(g, attribute, value)
    with pytest.raises(error, match=r"event 0 \(g\)"):
        ss.simulate(P, ref.circular_state(P, R), (0.0, 10.0), events=[g])


def test_invalid_builtin_events_are_errors() -> None:
    y0 = ref.circular_state(P, R)
    for bad, error in [
        (events.separation(-1.0), ss.InvalidSettingError),
        (events.roll(2.0), ss.InvalidSettingError),
        ("separation", ss.InvalidSettingError),
        ("nope", ss.InvalidSettingError),
        (3, TypeError),
    ]:
        with pytest.raises(error, match="event"):
            ss.simulate(P, y0, (0.0, 10.0), events=[bad])
    with pytest.raises(TypeError, match="terminal"):
        events.slack(terminal=0.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="value"):
        events.separation("2")  # type: ignore[arg-type]


def test_dense_output_is_the_t_eval_output_bit_for_bit_forward_and_backward() -> None:
    eq = ss.radial(P, 7_000_002.0)
    start = eq.relative_state().perturbed(np.r_[np.zeros(9), 1e-3, 1e-3, 1e-3])
    for span in [(0.0, 900.0), (900.0, 0.0)]:
        t_eval = np.linspace(*span, 301)
        sol = ss.simulate(
            P, start, span, method="dop853", rtol=1e-11, t_eval=t_eval, dense_output=True
        )
        assert sol.sol is not None
        np.testing.assert_array_equal(sol.sol(t_eval), sol.y)
        np.testing.assert_array_equal(sol.sol.relative(t_eval), sol.relative)
        for name in ("separation", "extension", "pitch", "roll"):
            np.testing.assert_array_equal(getattr(sol.sol, name)(t_eval), getattr(sol, name))
        assert sol.sol(t_eval[7]).shape == (12,)
        assert isinstance(sol.sol.pitch(t_eval[7]), float)
        assert (sol.sol.t_min, sol.sol.t_max) == (min(span), max(span))
        beyond = max(span) + 1e-6
        with pytest.raises(ss.InvalidSettingError, match="`t`"):
            sol.sol(beyond)
        with pytest.raises(ss.InvalidSettingError, match="`t`"):
            sol.sol.separation(np.array([0.5 * sum(span), min(span) - 1.0]))
        copy = pickle.loads(pickle.dumps(sol.sol))
        np.testing.assert_array_equal(copy(t_eval), sol.sol(t_eval))
    assert ss.simulate(P, start, (0.0, 10.0)).sol is None


def test_dense_output_agrees_with_solve_ivp_dense_output() -> None:
    y0 = tilted_state()
    s = scales(y0)
    span = (0.0, 0.5 * PERIOD)
    mine = ss.simulate(
        P,
        y0,
        span,
        method="dop853",
        rtol=TOL,
        atol=TOL * s,
        formulation="inertial",
        dense_output=True,
    )
    theirs = solve_ivp(
        lambda t, y: ref.inertial_rhs(P, y),
        span,
        y0,
        method="DOP853",
        rtol=TOL,
        atol=TOL * s,
        dense_output=True,
    )
    times = np.random.default_rng(7).uniform(*span, 200)
    assert mine.sol is not None
    assert np.all(np.abs(mine.sol(times) - theirs.sol(times)) < (BOUND * s)[:, None])


def test_progress_is_called_with_the_simulated_time_up_to_the_span() -> None:
    calls: list[tuple[float, float]] = []
    y0 = ref.circular_state(P, R)
    sol = ss.simulate(P, y0, (10.0, 10.0 + 20 * PERIOD), progress=lambda d, t: calls.append((d, t)))
    assert sol.status == 0
    span = 20 * PERIOD
    assert calls[-1] == (pytest.approx(span, rel=1e-15), pytest.approx(span, rel=1e-15))
    assert calls[-1][0] == abs(sol.t_final - 10.0)
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))
    assert all(total == calls[-1][1] for _, total in calls)


def test_an_exception_in_progress_stops_the_run_and_propagates() -> None:
    seen: list[float] = []

    def progress(done: float, total: float) -> None:
        seen.append(done)
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        ss.simulate(P, ref.circular_state(P, R), (0.0, 200 * PERIOD), progress=progress)
    assert len(seen) == 1 and seen[0] < 200 * PERIOD
    with pytest.raises(TypeError, match="progress"):
        ss.simulate(P, ref.circular_state(P, R), (0.0, 1.0), progress="yes")


def test_progress_true_draws_a_tqdm_bar_or_names_the_extra(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    ss.simulate(P, ref.circular_state(P, R), (0.0, 100.0), progress=True)
    assert "simulate" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    with pytest.raises(ImportError, match=r"springsat\[progress\]"):
        ss.simulate(P, ref.circular_state(P, R), (0.0, 100.0), progress=True)


def test_the_last_state_is_exposed_also_without_an_output_point() -> None:
    y0 = ref.circular_state(P, R)
    s = scales(y0)
    tol: dict[str, Any] = {
        "method": "dop853",
        "rtol": TOL,
        "atol": TOL * s,
        "formulation": "inertial",
    }
    sol = ss.simulate(
        P, y0, (0.0, PERIOD), t_eval=[PERIOD], max_steps=200, dense_output=True, **tol
    )
    assert sol.status == -1 and len(sol.t) == 0
    assert 0.0 < sol.t_final < PERIOD
    assert sol.sol is not None
    # The interpolant at the end of its last step: the step's end state to an ulp or two.
    end = sol.sol(sol.t_final)
    assert np.all(np.abs(sol.y_final - end) <= 4 * np.finfo(float).eps * np.abs(end))
    # Restarting from it continues the same motion, to the global error bound.
    rest = ss.simulate(P, sol.y_final, (sol.t_final, PERIOD), t_eval=[PERIOD], **tol)
    full = ss.simulate(P, y0, (0.0, PERIOD), t_eval=[PERIOD], **tol)
    assert np.all(np.abs(rest.y[:, 0] - full.y[:, 0]) < BOUND * s)


def test_the_readme_study_runs(capsys: pytest.CaptureFixture[str]) -> None:
    import pathlib

    text = (pathlib.Path(__file__).parent.parent / "README.md").read_text()
    head = "### Events and dense output\n"
    block = text.index("```python\n", text.index(head)) + len("```python\n")
    code = text[block : text.index("```", block)]
    assert len(code.strip().splitlines()) <= 20
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "terminal event 2" in out and "slacks, the first at" in out


def test_the_chunk_runner_takes_builtin_events_and_refuses_callables() -> None:
    y0 = ref.circular_state(P, R)[None, :]
    out = ss._springsat._simulate_chunk(
        [P], y0, (0.0, 600.0), events=["impact", events.slack(), events.extension(0.0)]
    )
    single = ss.simulate(
        P, y0[0], (0.0, 600.0), events=["impact", events.slack(), events.extension(0.0)]
    )
    assert len(single.events) > 10
    assert [(e[0], e[1]) for e in out["events"][0]] == [(e.name, e.t) for e in single.events]

    def g(t: float, y: np.ndarray) -> float:
        return 1.0

    with pytest.raises(TypeError, match="callable"):
        ss._springsat._simulate_chunk([P], y0, (0.0, 10.0), events=[g])
    # A bad built-in is refused once, for every run.
    with pytest.raises(ss.InvalidSettingError, match="separation must be positive"):
        ss._springsat._simulate_chunk([P], y0, (0.0, 10.0), events=[events.separation(-1.0)])


def test_a_callable_sees_the_state_in_the_output_frame() -> None:
    eq = ss.radial(P, 7_000_002.0)
    seen: list[tuple[float, np.ndarray]] = []

    def record(t: float, y: np.ndarray) -> float:
        seen.append((t, y.copy()))
        return 1.0

    t_eval = np.linspace(0.0, 100.0, 11)
    sol = ss.simulate(
        P,
        eq.relative_state(),
        (0.0, 100.0),
        frame="rotating",
        omega=eq.omega,
        t_eval=t_eval,
        events=[record],
    )
    # The first call is at the start, with the state the output gives there (the rotating
    # frame's, in which the equilibrium stays put: velocities ~0, not ~7.5 km/s).
    assert seen[0][0] == 0.0
    np.testing.assert_array_equal(seen[0][1], sol.y[:, 0])
    assert np.abs(seen[-1][1][6:]).max() < 1e-3


def test_a_tampered_dense_state_is_an_error_naming_the_rule() -> None:
    sol = ss.simulate(P, ref.circular_state(P, R), (0.0, 100.0), dense_output=True)
    assert sol.sol is not None
    constructor, (state,) = sol.sol.__reduce__()
    assert constructor(state) == sol.sol
    for change, needle in [
        ({"interpolant": "spline"}, "unknown interpolant"),
        ({"lengths": state["lengths"][:-1]}, "step lengths for"),
        ({"coefficients": state["coefficients"][:-1]}, "coefficient vectors"),
        ({"lengths": np.r_[-state["lengths"][0], state["lengths"][1:]]}, "one sign"),
        ({"starts": state["starts"] * np.nan}, "finite"),
    ]:
        with pytest.raises(ss.InvalidSettingError, match=needle):
            constructor({**state, **change})
    with pytest.raises(ss.InvalidSettingError, match='lacks the key "cut"'):
        constructor({k: v for k, v in state.items() if k != "cut"})


def test_simulate_many_takes_builtin_event_objects() -> None:
    y0 = np.stack([ref.circular_state(P, R), ref.circular_state(P, R, sep=2.2)])
    watched = ["impact", events.slack()]
    ens = ss.simulate_many(P, y0, (0.0, 600.0), events=watched)
    assert ens.event_names == ["impact", "slack"]
    for i in range(2):
        single = ss.simulate(P, y0[i], (0.0, 600.0), events=watched)
        assert len(single.t_events[1]) > 5
        np.testing.assert_array_equal(ens[i].t_events[1], single.t_events[1])


def test_a_callable_zero_at_the_start_is_reported_at_t0_as_scipy_does() -> None:
    # z of r1 starts at 0 exactly and rises: scipy reports t0 for a rising or either-way
    # event, not for a falling one; so does springsat. A terminal event does not end the run
    # at t0 (scipy's would): it stops at the next rising zero, an orbit later.
    y0 = tilted_state()
    assert y0[2] == 0.0 and y0[8] > 0.0
    s = scales(y0)
    span = (0.0, 1.2 * PERIOD)
    for direction in (1, 0, -1):

        def z(t: float, y: np.ndarray) -> float:
            return float(y[2])

        z.direction = direction  # type: ignore[attr-defined]
        mine = ss.simulate(
            P, y0, span, method="dop853", rtol=TOL, atol=TOL * s, formulation="inertial", events=[z]
        )
        theirs = solve_ivp(
            lambda t, y: ref.inertial_rhs(P, y),
            span,
            y0,
            method="DOP853",
            rtol=TOL,
            atol=TOL * s,
            events=[z],
        )
        assert len(mine.t_events[0]) == len(theirs.t_events[0]) > 0, direction
        assert (mine.t_events[0][0] == 0.0) == (theirs.t_events[0][0] == 0.0) == (direction >= 0)
        # The zeros of z = A sin(n t): the state bound over its rate ~ 100 m/s.
        assert np.all(np.abs(mine.t_events[0] - theirs.t_events[0]) < BOUND * s[0] / 100.0)

    def rising(t: float, y: np.ndarray) -> float:
        return float(y[2])

    rising.direction = 1  # type: ignore[attr-defined]
    rising.terminal = True  # type: ignore[attr-defined]
    stopped = ss.simulate(P, y0, span, method="dop853", rtol=TOL, events=[rising])
    assert stopped.status == 1
    # An orbit later: the 100 m/s out of the plane change the period by ~1e-3 of it.
    assert stopped.t_final == pytest.approx(PERIOD, rel=3e-3)


def test_two_zeros_of_a_callable_inside_one_step_are_found() -> None:
    # The z of r1 just below its greatest value: crossed rising and falling within seconds
    # at the top of each orbit, inside one step of a minute or more; the events are the sign
    # changes of the same function on the run's dense output, sampled every 0.1 s.
    y0 = tilted_state()
    span = (0.0, 2.2 * PERIOD)
    first = ss.simulate(P, y0, span, method="dop853", rtol=1e-10, dense_output=True)
    assert first.sol is not None
    grid = np.linspace(*span, 200_001)
    z = first.sol(grid)[2]
    # A top of z (a local maximum) more than a second from every step's end.
    inner = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] > z[2:])) + 1
    tops = [i for i in inner if np.abs(first.t - grid[i]).min() > 1.0]
    assert tops, "no top inside a step"
    top = tops[0]
    # A level a quarter of a second of the turn below it: z'' = -n^2 z at the top.
    n2 = (2 * math.pi / PERIOD) ** 2
    level = z[top] - 0.5 * n2 * z[top] * 0.25**2

    def near_top(t: float, y: np.ndarray) -> float:
        return float(y[2] - level)

    sol = ss.simulate(
        P, y0, span, method="dop853", rtol=1e-10, events=[near_top], dense_output=True
    )
    assert sol.sol is not None
    np.testing.assert_array_equal(sol.t, first.t)
    found = sol.t_events[0]

    def f(t: Any) -> Any:
        return sol.sol(t)[2] - level  # type: ignore[union-attr]

    expected = _roots(f, *span, 0.1, 0)
    assert len(expected) >= 2
    assert len(found) == len(expected)
    # Same function, same interpolant: the root-finder's 4 ulps of the time and the
    # bisection's, at a rate of ~0.1 m/s against the state's rounding of ~1e-9 m.
    assert np.all(np.abs(found - expected) < 1e-7)
    # The pair around the top, half a second apart, inside one step: no step ends between.
    a, b = found[found < grid[top]][-1], found[found > grid[top]][0]
    assert b - a < 1.0
    assert not np.any((sol.t > a) & (sol.t < b)), (a, b)


def test_the_least_tension_of_the_extremes_says_whether_a_run_went_slack() -> None:
    # Kicks along the spring of several sizes: the larger ones make it go slack. A run whose
    # least tension over its steps is below zero has a slack event, the others none (every
    # run starts taut).
    eq = ss.radial(P, 7_000_002.0)
    starts = [eq.relative_state().perturbed(np.r_[np.zeros(9), v, 0.0, 0.0]) for v in
              np.linspace(-8e-3, 8e-3, 9)]  # fmt: skip
    ens = ss.simulate_many(P, starts, (0.0, 600.0), events=["slack"], extremes=True)
    assert ens.extremes is not None
    least = ens.extremes["tension"][:, 0]
    went_slack = np.array([len(ens[i].t_events[0]) > 0 for i in range(len(starts))])
    assert 0 < went_slack.sum() < len(starts)
    np.testing.assert_array_equal(least < 0, went_slack)
