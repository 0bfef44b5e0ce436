"""Hostile inputs on every public function: a correct result or SpringsatError/TypeError.

A crash (a Rust panic reaching Python as PanicException, a segfault) fails the test; so does
any other exception type. Scalars include complex and bool numbers (numpy's and Python's),
which must be refused with a TypeError, never truncated or read as 0/1.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import springsat as ss

ALLOWED = (ss.SpringsatError, TypeError, ValueError)

floats_any = st.floats(allow_nan=True, allow_infinity=True, width=64)
#: Numbers that are not real: complex and bool, Python's and numpy's (numpy's complex
#: scalars convert to float with only a warning, bools to 0 and 1).
not_real = st.one_of(
    st.complex_numbers(),
    st.booleans(),
    st.complex_numbers(allow_nan=True).map(np.complex128),
    st.complex_numbers(max_magnitude=1e30).map(np.complex64),
    st.booleans().map(np.bool_),
)
hostile_float = st.one_of(
    floats_any,
    st.sampled_from([0.0, -0.0, 1e-308, 5e-324, 1e308, -1e308, 1e-300, 1e300]),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.integers(min_value=2**1024 - 2**970, max_value=2**1100),
    not_real,
)

shapes = st.one_of(
    st.just((12,)),
    st.tuples(st.just(12), st.integers(0, 4)),
    st.tuples(st.integers(0, 4), st.just(12)),
    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=13),
)
dtypes = st.sampled_from(
    [np.float64, np.float32, np.int64, np.int8, np.uint16, np.complex128, np.bool_, ">f8"]
)


@st.composite
def arrays(draw: st.DrawFn) -> np.ndarray:
    shape = draw(shapes)
    dtype = np.dtype(draw(dtypes))
    if dtype.kind == "f":
        elements = st.floats(allow_nan=True, allow_infinity=True, width=dtype.itemsize * 8)
        return draw(hnp.arrays(dtype, shape, elements=elements))
    return draw(hnp.arrays(dtype, shape))


objects = st.one_of(
    arrays(),
    hostile_float,
    st.none(),
    st.text(max_size=3),
    st.lists(hostile_float, max_size=13),
)

params = st.builds(
    lambda **kw: kw,
    gm=hostile_float,
    m1=hostile_float,
    m2=hostile_float,
    k=hostile_float,
    l=hostile_float,
    mu=hostile_float,
    planet_radius=hostile_float,
)

# Example counts come from the active profile (conftest.py: 150 by default, deep: 3000);
# deadline off, since the first calls import numpy paths and may be slow.
SETTINGS = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])


def call(f, *args, **kwargs):  # type: ignore[no-untyped-def]
    try:
        return f(*args, **kwargs)
    except ALLOWED:
        return None


FIELDS = ("gm", "m1", "m2", "k", "l", "mu", "planet_radius")


@SETTINGS
@given(st.sampled_from(FIELDS), not_real)
def test_complex_and_bool_are_refused_naming_the_argument(field: str, value: object) -> None:
    p = ss.Params()
    eq = ss.radial(p, 7000002.0)
    y = eq.relative_state().to_state(p)
    calls = [
        (field, lambda: ss.Params(**{field: value})),  # type: ignore[arg-type]
        (field, lambda: p.replace(**{field: value})),  # type: ignore[arg-type]
        ("r1", lambda: ss.radial(p, value)),  # type: ignore[arg-type]
        ("r", lambda: ss.along_track(p, value)),  # type: ignore[arg-type]
        ("omega", lambda: ss.orbit_normal(p, value)),  # type: ignore[arg-type]
        ("omega", lambda: ss.to_rotating(y, value)),  # type: ignore[arg-type]
        ("rtol", lambda: ss.simulate(p, y, (0.0, 1.0), rtol=value)),  # type: ignore[arg-type]
        ("t_span", lambda: ss.simulate(p, y, (0.0, value))),  # type: ignore[arg-type]
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name, f in calls:
            with pytest.raises(TypeError, match=f"`{name}` must be a real number"):
                f()


@SETTINGS
@given(params)
def test_params_hostile(kw: dict[str, float]) -> None:
    p = call(ss.Params, **kw)
    if p is not None:
        assert all(np.isfinite(v) for v in p.as_dict().values())
        assert p.gm > 0 and p.m1 > 0 and p.m2 > 0
        assert p.k >= 0 and p.l >= 0 and p.mu >= 0 and p.planet_radius >= 0
        assert eval(repr(p), {"Params": ss.Params}) == p


@SETTINGS
@given(objects)
def test_invariants_hostile(y: object) -> None:
    p = ss.Params(mu=0.1)
    for f in (ss.energy, ss.angular_momentum, ss.dissipation_rate, ss.to_relative):
        out = call(f, p, y)
        if out is not None:
            assert isinstance(out, (float, np.ndarray))
    out = call(ss.from_relative, p, y)
    call(ss.jacobi_integral, p, y, 1e-3)


@SETTINGS
@given(objects, hostile_float, objects)
def test_frames_hostile(y: object, omega: float, t: object) -> None:
    for f in (ss.to_rotating, ss.to_inertial):
        out = call(f, y, omega, t)
        if out is not None:
            assert isinstance(out, np.ndarray)
            assert out.shape[0] == 12
        call(f, y, omega)


y0_good = np.array([7.0e6 + 1.25, 0, 0, 7.0e6 - 1.25, 0, 0, 0, 7546.0, 0, 0, 7546.0, 0])

spans = st.one_of(
    st.tuples(hostile_float, hostile_float),
    st.tuples(st.just(0.0), st.floats(-100.0, 100.0)),
    st.none(),
    st.text(max_size=2),
    st.lists(st.floats(0, 10), max_size=3),
)
options = st.fixed_dictionaries(
    {},
    optional={
        "method": st.sampled_from(["dopri5", "dop853", "rk4", "euler", ""]),
        "rtol": hostile_float,
        "atol": st.one_of(hostile_float, objects),
        "dt": st.one_of(hostile_float, st.none()),
        "t_eval": st.one_of(objects, st.just([0.0, 1.0, 2.0]), st.just([2.0, 1.0])),
        "formulation": st.sampled_from(["relative", "inertial", "rotating", "x"]),
        "frame": st.sampled_from(["inertial", "rotating", "y"]),
        "omega": st.one_of(st.none(), hostile_float),
        "first_step": st.one_of(st.none(), hostile_float),
        "max_step": st.one_of(st.none(), hostile_float),
        "max_steps": st.one_of(st.none(), st.integers(-5, 2000)),
        "events": st.one_of(st.none(), st.just(()), st.just(("impact",)), st.just(("nope",))),
    },
)


@SETTINGS
@given(st.one_of(objects, st.just(y0_good)), spans, options)
def test_simulate_hostile(y0: object, t_span: object, kw: dict[str, object]) -> None:
    p = ss.Params(k=0.07, mu=0.01)
    kw.setdefault("max_steps", 2000)
    sol = call(ss.simulate, p, y0, t_span, **kw)
    if sol is not None:
        n = len(sol.t)
        assert sol.y.shape == (12, n)
        assert sol.relative.shape == (12, n)
        assert sol.separation.shape == (n,)
        assert sol.status in (-1, 0, 1)
        assert sol.success == (sol.status >= 0)
        assert isinstance(sol.message, str) and sol.message


@SETTINGS
@given(objects)
def test_relative_state_hostile(a: object) -> None:
    rs = call(ss.RelativeState, a)
    if rs is not None:
        assert np.asarray(rs).shape == (12,)
        call(rs.perturbed, a)
        call(rs.to_state, ss.Params())


@SETTINGS
@given(params, hostile_float)
def test_equilibria_hostile(kw: dict[str, float], x: float) -> None:
    p = call(ss.Params, **kw)
    if p is None:
        return
    for f in (ss.radial, ss.along_track, ss.orbit_normal):
        eq = call(f, p, x)
        if eq is not None:
            assert eq.state.shape == (12,)
            assert np.all(np.isfinite(eq.state))
            st = call(ss.stability, p, eq)
            if st is not None:
                assert st.eigenvalues.shape == (12,)
    roots = call(ss.radial_roots, p, x)
    if roots is not None:
        assert all(r.kind in ("physical", "below_surface", "spurious") for r in roots)
    t = call(ss.radial_threshold, p, x)
    if t is not None:
        assert t.k >= 0  # may underflow to 0 for masses near the smallest double


@SETTINGS
@given(st.floats(1e3, 1e9), st.floats(1e-9, 1e3), st.floats(1e-6, 1e4))
def test_radial_sweep_never_crashes(r1: float, k: float, l: float) -> None:
    p = ss.Params(k=k, l=l, planet_radius=0.0)
    eq = call(ss.radial, p, r1)
    if eq is not None:
        assert eq.separation > l
        assert eq.r2 < r1
        assert call(ss.stability, p, eq) is not None


# Derandomized: the same 40 examples on every run. Random draws found the window of
# test_inertial_step_control_sees_the_overdamped_friction_mode below (a defect of the
# absolute formulations' error control, fixed: they hold the separation to its own
# tolerance); HYPOTHESIS_PROFILE=deep does not change the examples, so explore with a copy of
# this test without `derandomize`.
@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    st.floats(0.5, 50.0),
    st.floats(-0.05, 0.05),
    st.floats(1e-4, 1.0),
    st.floats(0.0, 1.0),
    st.sampled_from(["dopri5", "dop853"]),
)
def test_formulations_agree_on_random_states(
    sep: float, dv: float, k: float, mu: float, method: str
) -> None:
    # The same motion integrated in the three formulations: equal to a bound that follows the
    # tolerance (1e-11 of the orbit per step, ~1e3 steps), and the energy never rises. The
    # absolute formulations hold the separation only to ~tol * r, which a stiff spring turns
    # into velocity errors w_s * tol * r (w_s = sqrt(k / m_red), up to 0.45/s here): the
    # velocity bound carries that term.
    p = ss.Params(k=k, mu=mu)
    r = 7.0e6
    w = np.sqrt(p.gm / r**3)
    y0 = np.array([r + sep, 0, 0, r, 0, 0, 0, w * (r + sep), dv, 0, w * r, -dv])
    span = (0.0, 300.0)
    t_eval = np.linspace(*span, 7)
    runs = [
        ss.simulate(p, y0, span, method=method, rtol=1e-11, t_eval=t_eval, formulation=m, omega=w)
        if m == "rotating"
        else ss.simulate(p, y0, span, method=method, rtol=1e-11, t_eval=t_eval, formulation=m)
        for m in ("relative", "inertial", "rotating")
    ]
    for sol in runs:
        assert sol.success, sol.message
        assert sol.y.shape == (12, 7)
    w_s = np.sqrt(k / p.reduced_mass)
    bound = 1e3 * 1e-11 * np.array([r] * 6 + [max(w, w_s) * r] * 6)[:, None]
    for sol in runs[1:]:
        assert np.all(np.abs(sol.y - runs[0].y) < bound)
    e = ss.energy(p, runs[0].y)
    assert np.all(np.diff(e) <= 1e3 * 1e-11 * abs(e[0]))


def test_inertial_step_control_sees_the_overdamped_friction_mode() -> None:
    # The falsifying example random draws found (mu/m_red = 0.075/s, overdamped): DOP853 in
    # the inertial formulation took 40 s steps (h mu/m_red = 3) whose error norm, weighted by
    # |r| and |v|, did not see the relative motion, and its velocity erred by 3.8e-4 m/s at
    # rtol 1e-11. The step control now holds v1 - v2 to its own tolerance, at least its floor
    # of 4 eps |r| times the fastest internal rate (here the friction's): each accepted step
    # errs by at most that in the separation's velocity, N steps by at most N times it; the
    # velocities themselves by N times rtol |v|. Against a relative run at rtol 1e-14.
    p = ss.Params(k=1e-4, mu=0.375)
    r = 7.0e6
    w = np.sqrt(p.gm / r**3)
    y0 = np.array([r + 0.5, 0, 0, r, 0, 0, 0, w * (r + 0.5), 0, 0, w * r, 0])
    t_eval = np.linspace(0.0, 300.0, 7)
    span = (0.0, 300.0)
    reference = ss.simulate(
        p, y0, span, method="dop853", rtol=1e-14, t_eval=t_eval, formulation="relative"
    )
    inertial = ss.simulate(
        p, y0, span, method="dop853", rtol=1e-11, t_eval=t_eval, formulation="inertial"
    )
    assert inertial.success, inertial.message
    floor = 4 * np.finfo(float).eps * (r + 0.5) * (p.mu / p.reduced_mass)
    separation_velocity = inertial.relative[9:] - reference.relative[9:]
    # Measured: 1.8e-10 m/s against a bound of 16 * 4.6e-10 m/s.
    assert np.abs(separation_velocity).max() < inertial.naccepted * floor
    speed = np.linalg.norm(reference.y[6:9], axis=0).max()
    # Measured: 8.8e-11 m/s against 16 * 7.5e-8 m/s.
    assert np.abs(inertial.y[6:] - reference.y[6:]).max() < inertial.naccepted * 1e-11 * speed
