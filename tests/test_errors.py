"""Every error path of the bindings: the exception type and a message naming the input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import springsat as ss

import reference as ref

P = ss.Params(k=0.07)
Y0 = ref.circular_state(P, 7.0e6, sep=2.5)


def simulate(**kw: object) -> ss.Solution:
    args = {"params": P, "y0": Y0, "t_span": (0.0, 10.0)}
    args.update(kw)
    return ss.simulate(**args)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kw", "exc", "pattern"),
    [
        ({"method": "euler"}, ss.InvalidSettingError, "method"),
        ({"method": "rk4"}, ss.InvalidSettingError, "dt"),
        ({"method": "rk4", "dt": 0.0}, ss.SpringsatError, "dt"),
        ({"method": "rk4", "dt": math.nan}, ss.SpringsatError, "dt"),
        ({"dt": 1.0}, ss.InvalidSettingError, "dt"),
        ({"formulation": "cartesian"}, ss.InvalidSettingError, "formulation"),
        ({"frame": "body"}, ss.InvalidSettingError, "frame"),
        ({"frame": "rotating"}, ss.InvalidSettingError, "omega"),
        ({"frame": "rotating", "omega": math.inf}, ss.SpringsatError, "omega|frame"),
        ({"omega": 1e-3}, ss.InvalidSettingError, "omega"),
        ({"formulation": "rotating"}, ss.SpringsatError, "omega|rate"),
        ({"rtol": -1.0}, ss.SpringsatError, "rtol"),
        ({"rtol": math.nan}, ss.SpringsatError, "rtol"),
        ({"atol": -1.0}, ss.SpringsatError, "atol"),
        ({"atol": np.ones(11)}, ValueError, "atol"),
        ({"atol": "tight"}, TypeError, "atol"),
        ({"t_eval": np.ones((2, 2))}, ValueError, "t_eval"),
        ({"t_eval": [0.0, 20.0]}, ss.SpringsatError, "t_eval|span"),
        ({"t_eval": [5.0, 1.0]}, ss.SpringsatError, "t_eval|monoton"),
        ({"t_eval": ["a"]}, TypeError, "t_eval"),
        ({"t_span": (0.0, math.nan)}, ss.SpringsatError, "span"),
        ({"t_span": (0.0, 0.0)}, ss.SpringsatError, "span"),
        ({"t_span": (0.0,)}, ValueError, "t_span"),
        ({"t_span": "ab"}, TypeError, "t_span"),
        ({"max_steps": -1}, ss.InvalidSettingError, "max_steps"),
        ({"max_steps": 10**40}, ss.InvalidSettingError, "max_steps"),
        ({"max_steps": 2.5}, TypeError, "max_steps"),
        ({"first_step": 0.0}, ss.SpringsatError, "first_step"),
        ({"first_step": 1e3}, ss.SpringsatError, "first_step"),
        ({"max_step": 0.0}, ss.SpringsatError, "max_step"),
        ({"events": ("collision",)}, ss.InvalidSettingError, "events"),
        ({"events": (1,)}, TypeError, "events"),
        ({"events": 3}, TypeError, "events"),
        ({"y0": np.zeros(11)}, ss.InvalidStateError, r"`y0`: must have shape \(12,\) in"),
        ({"y0": np.zeros((12, 2))}, ss.InvalidStateError, r"`y0`: must have shape \(12,\) in"),
        ({"y0": np.zeros((2, 12))}, ss.InvalidStateError, "y0"),
        ({"y0": np.zeros(12, dtype=complex)}, TypeError, "y0"),
        ({"y0": np.full(12, math.nan)}, ss.InvalidStateError, None),
        ({"y0": np.zeros(12)}, ss.InvalidStateError, None),
        ({"params": "paper"}, TypeError, "params"),
    ],
)
def test_simulate_errors(kw: dict[str, object], exc: type[Exception], pattern: str | None) -> None:
    with pytest.raises(exc, match=pattern) as info:
        simulate(**kw)
    assert str(info.value)


def test_events_accepts_a_single_name() -> None:
    assert simulate(events="impact").success


def test_impossible_state_below_surface() -> None:
    y0 = ref.circular_state(P, 6.0e6, sep=2.5)
    with pytest.raises(ss.InvalidStateError):
        simulate(y0=y0)


def test_relative_state_errors() -> None:
    layout = r"must have shape \(12,\) in the layout \[R, d, V, d'\]; got shape"
    with pytest.raises(ss.InvalidStateError, match="`array`: " + layout):
        ss.RelativeState(np.zeros(11))
    with pytest.raises(ss.InvalidStateError, match="`array`: " + layout):
        ss.RelativeState(np.zeros((2, 12)))
    with pytest.raises(TypeError, match="array"):
        ss.RelativeState(np.zeros(12, dtype=complex))
    rs = ss.RelativeState(np.arange(12.0))
    with pytest.raises(ss.InvalidStateError, match="`delta`: " + layout):
        rs.perturbed(np.zeros(3))
    with pytest.raises(
        ss.InvalidStateError, match=r"`y`: must have shape \(12,\) in the layout \[r1"
    ):
        ss.RelativeState.from_state(P, np.zeros((1, 12)))


def test_relative_state_round_trip() -> None:
    rel = ss.to_relative(P, Y0)
    rs = ss.RelativeState(rel)
    np.testing.assert_array_equal(np.asarray(rs), rel)
    np.testing.assert_array_equal(rs.array, rel)
    np.testing.assert_array_equal(rs.com, rel[0:3])
    np.testing.assert_array_equal(rs.separation_vector, rel[3:6])
    np.testing.assert_array_equal(rs.com_velocity, rel[6:9])
    np.testing.assert_array_equal(rs.separation_velocity, rel[9:12])
    assert rs == ss.RelativeState.from_state(P, Y0)
    np.testing.assert_allclose(rs.to_state(P), Y0, rtol=1e-15, atol=4 * np.spacing(7e6))
    delta = np.zeros(12)
    delta[3] = 1e-12
    assert rs.perturbed(delta).separation_vector[0] == rel[3] + 1e-12
    assert repr(rs).startswith("RelativeState([")
    assert np.asarray(rs, dtype=np.float32).dtype == np.float32


def test_names_are_the_cores_and_an_unknown_one_lists_them() -> None:
    # One spelling in Rust and Python: the formulation, the frame, the family, the built-in
    # events; an unknown name is quoted as Python does and the message lists the names.
    cases = [
        (
            lambda: simulate(formulation="cartesian"),
            '`formulation`: \'cartesian\', must be "relative", "inertial", "rotating" or '
            '"deviation"',
        ),
        (lambda: simulate(frame="body"), '`frame`: \'body\', must be "inertial" or "rotating"'),
        (
            lambda: ss.stability_map(ss.Params(), "along-track", at=7e6),
            "along-track",
        ),
        (
            lambda: simulate(events=("nope",)),
            'the names are "impact", "slack", "periapsis" or "apoapsis"',
        ),
    ]
    for call, text in cases:
        with pytest.raises(ss.InvalidSettingError) as info:
            call()
        assert text in str(info.value), str(info.value)
    eq = ss.radial(P, 7_000_002.0)
    assert eq.family == "radial"
    assert ss.stability(P, eq).verdict in ("unstable", "spectrally_stable")


def test_the_formulation_keyword_has_one_name() -> None:
    # `formulation=` selects the equations; `model=` is no keyword of simulate (Python's
    # TypeError) nor an option of simulate_many (which names it).
    with pytest.raises(TypeError, match="model"):
        simulate(model="relative")
    with pytest.raises(ss.InvalidSettingError, match="`model` is not an option"):
        ss.simulate_many(P, Y0, (0.0, 10.0), model="relative")


def test_stormers_default_order_is_the_cores() -> None:
    # No order is order 10 (the core's DEFAULT_STORMER_ORDER), bit for bit; the range 2 to 12
    # is the core's rule, named `order`.
    p = ss.Params(k=0.07)
    y0 = ref.circular_state(p, 7.0e6, sep=2.5)
    run = {"params": p, "y0": y0, "t_span": (0.0, 60.0), "method": "stormer", "dt": 1.0}
    default = ss.simulate(**run)  # type: ignore[arg-type]
    ten = ss.simulate(**run, order=10)  # type: ignore[arg-type]
    np.testing.assert_array_equal(default.y, ten.y)
    assert default.nfev == ten.nfev
    eight = ss.simulate(**run, order=8)  # type: ignore[arg-type]
    assert not np.array_equal(default.y[:, -1], eight.y[:, -1])
    for order in (0, 1, 13):
        with pytest.raises(ss.InvalidSettingError, match=r"`order`.*2 to 12; got " + str(order)):
            ss.simulate(**run, order=order)  # type: ignore[arg-type]
    with pytest.raises(ss.InvalidSettingError, match=r"`order`: -3, must be a non-negative"):
        ss.simulate(**run, order=-3)  # type: ignore[arg-type]
