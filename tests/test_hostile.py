"""Hostile inputs on every public function: a correct result or SpringsatError/TypeError.

A crash (a Rust panic reaching Python as PanicException, a segfault) fails the test; so does
any other exception type.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import springsat as ss

ALLOWED = (ss.SpringsatError, TypeError, ValueError)

floats_any = st.floats(allow_nan=True, allow_infinity=True, width=64)
hostile_float = st.one_of(
    floats_any,
    st.sampled_from([0.0, -0.0, 1e-308, 5e-324, 1e308, -1e308, 1e-300, 1e300]),
    st.integers(min_value=-(10**30), max_value=10**30),
)

shapes = st.one_of(
    st.just((12,)),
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

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def call(f, *args, **kwargs):  # type: ignore[no-untyped-def]
    try:
        return f(*args, **kwargs)
    except ALLOWED:
        return None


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
            assert out.shape[-1] == 12
        call(f, y, omega)
