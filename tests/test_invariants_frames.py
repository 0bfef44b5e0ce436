"""Invariants and frame conversions against the formulas of docs/PHYSICS.md.

springsat takes and returns trajectories in scipy's layout, (12, n); the reference formulas
(tests/reference.py) work on rows, (n, 12): the tests pass ``ys.T`` and compare with the
reference's rows transposed, so that the layout is checked too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import springsat as ss

import reference as ref

RNG = np.random.default_rng(20201)


def random_states(n: int) -> np.ndarray:
    """n states near a circular orbit, one per row: shape (n, 12)."""
    p = ss.Params()
    base = ref.circular_state(p)
    noise = np.concatenate([RNG.normal(0, 1e3, (n, 6)), RNG.normal(0, 10.0, (n, 6))], axis=1)
    return base + noise


P = ss.Params(k=0.07, mu=0.01, m2=3.0)


def test_energy_single_and_batch() -> None:
    ys = random_states(5)
    e = ss.energy(P, ys.T)
    assert isinstance(e, np.ndarray)
    assert e.shape == (5,)
    assert e.dtype == np.float64
    # Each term is ~1e8 J or below: agreement to a few ulps of the largest term.
    np.testing.assert_allclose(e, ref.energy(P, ys), rtol=0, atol=1e-15 * 6e8 * 8)
    single = ss.energy(P, ys[0])
    assert isinstance(single, float)
    assert single == e[0]


def test_angular_momentum_shapes_and_values() -> None:
    ys = random_states(4)
    lm = ss.angular_momentum(P, ys.T)
    assert lm.shape == (3, 4)
    np.testing.assert_allclose(lm, ref.angular_momentum(P, ys).T, rtol=1e-14)
    assert ss.angular_momentum(P, ys[1]).shape == (3,)


def test_jacobi_integral() -> None:
    ys = random_states(3)
    w = 1.1e-3
    c = ss.jacobi_integral(P, ys.T, w)
    expect = ref.energy(P, ys) - w * ref.angular_momentum(P, ys)[:, 2]
    np.testing.assert_allclose(c, expect, rtol=1e-14)


def test_dissipation_rate() -> None:
    ys = random_states(3)
    r1, r2, v1, v2 = ref.split(ys)
    d = r1 - r2
    e = d / np.linalg.norm(d, axis=1)[:, None]
    expect = P.mu * np.sum(e * (v1 - v2), axis=1) ** 2
    np.testing.assert_allclose(ss.dissipation_rate(P, ys.T), expect, rtol=1e-12)
    assert ss.dissipation_rate(ss.Params(), ys[0]) == 0.0


def test_empty_batch() -> None:
    out = ss.energy(P, np.zeros((12, 0)))
    assert isinstance(out, np.ndarray)
    assert out.shape == (0,)


def test_accepts_lists_ints_strided_and_byteswapped() -> None:
    ys = random_states(4).T
    expect = ss.energy(P, ys)
    assert ss.energy(P, ys.tolist()) == pytest.approx(expect, rel=0)
    big = np.zeros((12, 8))
    big[:, ::2] = ys
    np.testing.assert_array_equal(ss.energy(P, big[:, ::2]), expect)
    np.testing.assert_array_equal(ss.energy(P, ys.astype(">f8")), expect)
    np.testing.assert_array_equal(ss.energy(P, np.asfortranarray(ys)), expect)
    np.testing.assert_array_equal(ss.energy(P, np.ascontiguousarray(ys)), expect)
    as_int = np.round(ys).astype(np.int64)
    np.testing.assert_array_equal(ss.energy(P, as_int), ss.energy(P, as_int.astype(float)))


@pytest.mark.parametrize(
    "shape", [(11,), (13,), (11, 2), (12, 2, 1), (), (0,), (0, 12), (3, 12), (2, 11)]
)
def test_wrong_shapes_are_state_errors(shape: tuple[int, ...]) -> None:
    expected = r"`y`: must have shape \(12,\) or \(12, n\) in the layout \[r1, r2, v1, v2\]"
    for f in (ss.energy, ss.angular_momentum, ss.dissipation_rate, ss.to_relative):
        with pytest.raises(ss.InvalidStateError, match=expected) as info:
            f(P, np.zeros(shape))
        assert f"got shape {shape}" in str(info.value)
    with pytest.raises(ss.InvalidStateError, match=expected):
        ss.jacobi_integral(P, np.zeros(shape), 1e-3)
    with pytest.raises(ss.InvalidStateError, match=expected):
        ss.to_rotating(np.zeros(shape), 1e-3)
    with pytest.raises(ss.InvalidStateError, match=r"\[R, d, V, d'\]"):
        ss.from_relative(P, np.zeros(shape))


def test_states_as_rows_get_a_hint() -> None:
    with pytest.raises(ss.InvalidStateError, match=r"got shape \(3, 12\) \(states as rows: .*y\.T"):
        ss.energy(P, np.zeros((3, 12)))


def test_layout_is_scipys_and_outputs_are_views() -> None:
    # A (12, 12) array is 12 states, one per column: the reference's rows of its transpose.
    ys = random_states(12)
    np.testing.assert_allclose(ss.energy(P, ys.T), ref.energy(P, ys), rtol=0, atol=1e-15 * 6e8 * 8)
    for i in range(12):
        assert ss.energy(P, ys.T[:, i]) == ss.energy(P, ys.T)[i]
    # Every (12, n) or (3, n) result is the transposed view of an (n, 12) / (n, 3) C buffer:
    # a view (not a copy), each state's numbers contiguous.
    w = 1.07e-3
    outputs = [
        ss.to_rotating(ys.T, w, 0.0),
        ss.to_inertial(ys.T, w),
        ss.to_relative(P, ys.T),
        ss.from_relative(P, ys.T),
        ss.angular_momentum(P, ys.T),
    ]
    for out in outputs:
        assert out.shape[1] == 12
        assert out.base is not None and out.base.flags.c_contiguous
        assert out.base.shape == out.shape[::-1]
        assert out.T.flags.c_contiguous and out.flags.f_contiguous
    # Single states stay (12,) and (3,).
    assert ss.to_rotating(ys[0], w).shape == (12,)
    assert ss.angular_momentum(P, ys[0]).shape == (3,)


@pytest.mark.parametrize(
    "bad",
    [np.zeros(12, dtype=complex), np.array(["a"] * 12), np.zeros(12, dtype=bool), "abc", None],
)
def test_wrong_dtypes_are_type_errors(bad: object) -> None:
    with pytest.raises(TypeError, match="`y`"):
        ss.energy(P, bad)  # type: ignore[arg-type]


def test_params_must_be_params() -> None:
    with pytest.raises(TypeError):
        ss.energy({"k": 1.0}, np.zeros(12))  # type: ignore[arg-type]


def test_rotating_round_trip_and_formula() -> None:
    ys = random_states(6)
    w = 1.07e-3
    ts = np.linspace(0.0, 5000.0, 6)
    rot = ss.to_rotating(ys.T, w, ts)
    assert rot.shape == (12, 6)
    for i in range(6):
        np.testing.assert_allclose(
            ref.rotating_to_inertial(rot[:, i], w, ts[i]), ys[i], rtol=1e-14, atol=1e-7
        )
    np.testing.assert_allclose(ss.to_inertial(rot, w, ts), ys.T, rtol=1e-14, atol=1e-8)
    # Scalar time, single state; at t = 0 the positions coincide.
    one = ss.to_rotating(ys[0], w)
    assert one.shape == (12,)
    np.testing.assert_array_equal(one[:6], ys[0, :6])


def test_rotating_frame_errors() -> None:
    ys = random_states(3).T
    with pytest.raises(ss.InvalidSettingError, match="omega"):
        ss.to_rotating(ys, math.nan)
    with pytest.raises(ss.InvalidSettingError, match="t"):
        ss.to_rotating(ys, 1e-3, np.array([0.0, math.inf, 1.0]))
    with pytest.raises(
        ss.InvalidSettingError, match="`t`: must be a number or an array of shape \\(3,\\)"
    ):
        ss.to_rotating(ys, 1e-3, np.zeros(4))
    with pytest.raises(ss.InvalidSettingError, match="`t`: must be a number; got shape \\(2,\\)"):
        ss.to_rotating(ys[:, 0], 1e-3, np.zeros(2))
    with pytest.raises(ss.InvalidSettingError, match="omega"):
        ss.jacobi_integral(P, ys, math.inf)


def test_relative_round_trip() -> None:
    ys = random_states(3)
    rel = ss.to_relative(P, ys.T)
    assert rel.shape == (12, 3)
    r1, r2, v1, v2 = ref.split(ys)
    m = P.m1 + P.m2
    np.testing.assert_allclose(rel[0:3], ((P.m1 * r1 + P.m2 * r2) / m).T, rtol=1e-15)
    # The same IEEE subtraction on both sides: exactly equal.
    np.testing.assert_array_equal(rel[3:6], (r1 - r2).T)
    np.testing.assert_allclose(rel[6:9], ((P.m1 * v1 + P.m2 * v2) / m).T, rtol=1e-15)
    np.testing.assert_array_equal(rel[9:12], (v1 - v2).T)
    np.testing.assert_allclose(ss.from_relative(P, rel), ys.T, rtol=1e-15, atol=1e-8)
