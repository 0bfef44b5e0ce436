"""The Python boundary: which numbers are accepted, the error contract, the reprs.

- A physical quantity or setting given as a scalar (a Params field, r1, r, omega, rtol, dt,
  first_step, max_step, t_span's ends) is a real number: a float or an int, numpy's of any
  width and byte order, a 0-d array of those. A complex number or a bool is a TypeError
  naming the argument (numpy's complex scalars included, which ``float()`` would truncate
  with a ComplexWarning), and so is every other non-real; no warning is ever emitted.
- An int beyond the range of doubles, a sequence of other than two times for t_span, an order
  or step count no machine int holds: a SpringsatError naming the argument.
- Reprs use Python's words: ``repr`` of each float (the shortest form that reads back to the
  same double), quoted strings as Python quotes them, None.
"""

from __future__ import annotations

import fractions
import math
import warnings
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import springsat as ss
from problems import R1

import reference as ref

P = ss.Params(k=0.07)
EQ = ss.radial(P, R1)
START = EQ.relative_state()
Y = EQ.relative_state().to_state(P)


@pytest.fixture(autouse=True)
def warnings_are_errors() -> Iterator[None]:
    # A ComplexWarning (or any other) on the way is a failure here.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def simulate(**kw: object) -> ss.Solution:
    args: dict[str, object] = {"t_span": (0.0, 10.0), "events": ()}
    args.update(kw)
    t_span = args.pop("t_span")
    return ss.simulate(P, START, t_span, **args)  # type: ignore[arg-type]


def chunk(**kw: object) -> dict[str, object]:
    args: dict[str, object] = {"t_span": (0.0, 10.0), "events": (), "t_eval": [0.0, 10.0]}
    args.update(kw)
    t_span = args.pop("t_span")
    return ss._springsat._simulate_chunk([P], [START], t_span, **args)  # type: ignore[arg-type]


#: Every scalar real argument: (its name, a call that passes value for it, a valid value).
REAL_ARGUMENTS: list[tuple[str, Callable[[object], object], float]] = [
    *[
        (field, lambda v, f=field: ss.Params(**{f: v}), value)  # type: ignore[misc]
        for field, value in ss.Params(k=0.07, mu=0.01).as_dict().items()
    ],
    ("k", lambda v: P.replace(k=v), 0.5),
    ("r1", lambda v: ss.radial(P, v), R1),
    ("r1", lambda v: ss.radial_roots(P, v), R1),
    ("r1", lambda v: ss.radial_threshold(P, v), R1),
    ("r", lambda v: ss.along_track(P, v), R1),
    ("omega", lambda v: ss.orbit_normal(P, v), EQ.omega),
    ("omega", lambda v: ss.jacobi_integral(P, Y, v), 1e-3),
    ("omega", lambda v: ss.to_rotating(Y, v, 10.0), 1e-3),
    ("omega", lambda v: ss.to_inertial(Y, v, 10.0), 1e-3),
    ("rtol", lambda v: simulate(rtol=v), 1e-8),
    ("dt", lambda v: simulate(method="rk4", dt=v), 2.0),
    ("omega", lambda v: simulate(frame="rotating", omega=v), 1e-3),
    ("first_step", lambda v: simulate(first_step=v), 0.5),
    ("max_step", lambda v: simulate(max_step=v), 3.0),
    ("t_span", lambda v: simulate(t_span=(0.0, v)), 10.0),
    ("t_span", lambda v: simulate(t_span=[v, 10.0]), 0.0),
    # The ensemble's chunk runner reads simulate's numbers the same way.
    ("rtol", lambda v: chunk(rtol=v), 1e-8),
    ("t_span", lambda v: chunk(t_span=(0.0, v)), 10.0),
    ("max_step", lambda v: chunk(max_step=v), 3.0),
]
IDS = [f"{i}-{name}" for i, (name, _, _) in enumerate(REAL_ARGUMENTS)]

NOT_REAL = [
    np.complex128(1 + 2j),
    np.complex64(1.0),
    np.clongdouble(0.5),
    1 + 0j,
    np.array(1j),
    True,
    False,
    np.bool_(True),
    np.array(True),
    np.array([1.0]),
    "1.0",
]


def same(a: object, b: object) -> bool:
    """Equal results: floats and arrays bit for bit, springsat objects by repr and arrays."""
    if isinstance(a, float):
        return np.float64(a).tobytes() == np.float64(b).tobytes()
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.tobytes() == b.tobytes() and a.shape == b.shape
    if isinstance(a, list):
        return isinstance(b, list) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys()
        return all(same(a[k], b[k]) for k in a)
    if isinstance(a, ss.Solution):
        assert isinstance(b, ss.Solution)
        return same(a.t, b.t) and same(a.y, b.y) and a.status == b.status
    return repr(a) == repr(b)


@pytest.mark.parametrize(("name", "call", "good"), REAL_ARGUMENTS, ids=IDS)
@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_complex_bool_and_non_numbers_are_type_errors_naming_the_argument(
    name: str, call: Callable[[object], object], good: float, bad: object
) -> None:
    with pytest.raises(TypeError, match=f"`{name}` must be a real number") as info:
        call(bad)
    assert len(str(info.value)) < 150


@pytest.mark.parametrize(("name", "call", "good"), REAL_ARGUMENTS, ids=IDS)
def test_real_dtypes_of_any_width_and_byte_order_are_the_float(
    name: str, call: Callable[[object], object], good: float
) -> None:
    expected = call(good)
    forms: list[object] = [
        np.float64(good),
        np.longdouble(good),
        np.array(good),
        np.array(good, dtype=">f8"),
        np.array(good, dtype="<f8"),
        fractions.Fraction(good),
    ]
    if float(np.float32(good)) == good:
        forms += [np.float32(good), np.array(good, dtype=">f4")]
    if float(good).is_integer():
        forms += [int(good), np.int64(good), np.array(int(good), dtype=">i8"), np.uint64(good)]
    for form in forms:
        assert same(call(form), expected), (name, form)


@pytest.mark.parametrize(
    ("call", "exc", "name"),
    [
        (lambda: ss.Params(k=10**400), ss.InvalidParameterError, "k"),
        (lambda: ss.Params(gm=-(10**400)), ss.InvalidParameterError, "gm"),
        (lambda: P.replace(mu=10**309), ss.InvalidParameterError, "mu"),
        (lambda: ss.radial(P, 10**400), ss.InvalidParameterError, "r1"),
        (lambda: ss.orbit_normal(P, 10**400), ss.InvalidParameterError, "omega"),
        (lambda: ss.to_rotating(Y, 10**400), ss.InvalidSettingError, "omega"),
        (lambda: simulate(rtol=10**400), ss.InvalidSettingError, "rtol"),
        (lambda: simulate(t_span=(0, 10**400)), ss.InvalidSettingError, "t_span"),
        (lambda: simulate(method="stormer", dt=1.0, order=2**70), ss.InvalidSettingError, "order"),
        (
            lambda: simulate(method="stormer", dt=1.0, order=2**7000),
            ss.InvalidSettingError,
            "order",
        ),
        (
            lambda: simulate(method="stormer", dt=1.0, order=-(2**70)),
            ss.InvalidSettingError,
            "order",
        ),
        (lambda: simulate(max_steps=10**400), ss.InvalidSettingError, "max_steps"),
        (lambda: simulate(t_span=(0.0, 1.0, 2.0)), ss.InvalidSettingError, "t_span"),
        (lambda: simulate(t_span=[0.0]), ss.InvalidSettingError, "t_span"),
        (lambda: simulate(t_span=()), ss.InvalidSettingError, "t_span"),
        (lambda: simulate(t_span=iter(range(10**9))), ss.InvalidSettingError, "t_span"),
        (lambda: simulate(t_span=np.zeros((2, 2))), TypeError, "t_span"),
        (lambda: simulate(t_span="ab"), TypeError, "t_span"),
        (lambda: simulate(t_span=b"ab"), TypeError, "t_span"),
        (lambda: simulate(t_span=5.0), TypeError, "t_span"),
        (lambda: simulate(t_span=None), TypeError, "t_span"),
        (lambda: simulate(method="stormer", dt=1.0, order=True), TypeError, "order"),
        (lambda: simulate(method="stormer", dt=1.0, order=8.0), TypeError, "order"),
        (lambda: simulate(max_steps=True), TypeError, "max_steps"),
        (lambda: simulate(atol=np.complex128(1e-9)), TypeError, "atol"),
        (lambda: simulate(atol=True), TypeError, "atol"),
        (lambda: simulate(atol=np.ones(12, dtype=bool)), TypeError, "atol"),
        (lambda: simulate(atol=np.ones(11)), ss.InvalidSettingError, "atol"),
        (lambda: simulate(t_eval=[0.0, 1j]), TypeError, "t_eval"),
        (lambda: simulate(t_eval=[True, False]), TypeError, "t_eval"),
        (lambda: simulate(t_eval=np.zeros((2, 2))), ss.InvalidSettingError, "t_eval"),
        (lambda: ss.to_rotating(Y, 1e-3, np.complex128(1.0)), TypeError, "t"),
        (lambda: ss.to_rotating(Y, 1e-3, True), TypeError, "t"),
        # A long string the user passed is quoted, cut to its first 24 characters.
        (lambda: simulate(method="x" * 10**5), ss.InvalidSettingError, "method"),
        (lambda: simulate(formulation="\n" * 10**5), ss.InvalidSettingError, "formulation"),
        (lambda: simulate(frame="é" * 10**5), ss.InvalidSettingError, "frame"),
        (lambda: simulate(events=("e" * 10**5,)), ss.InvalidSettingError, "events"),
        (lambda: simulate(order=2, method="r" * 10**5), ss.InvalidSettingError, "order"),
        (lambda: ss.energy(P, np.zeros(11)), ss.InvalidStateError, "y"),
        (lambda: ss.energy(P, Y.astype(complex)), TypeError, "y"),
        (lambda: ss.energy(P, Y.astype(bool)), TypeError, "y"),
        (lambda: ss.RelativeState(np.zeros(11)), ss.InvalidStateError, "array"),
        (lambda: START.perturbed(np.zeros((12, 1))), ss.InvalidStateError, "delta"),
    ],
)
def test_every_error_names_the_argument(
    call: Callable[[], object], exc: type[Exception], name: str
) -> None:
    with pytest.raises(exc, match=f"`{name}`") as info:
        call()
    if issubclass(exc, ValueError):
        assert isinstance(info.value, ss.SpringsatError)
    # The bindings' own messages are short: no 300-digit numbers, no echoed huge ints or
    # strings (at most 24 characters of the user's text, each at most 4 once escaped).
    assert len(str(info.value)) < 200, str(info.value)


def test_any_two_sequence_of_reals_is_a_time_span() -> None:
    expected = simulate(t_span=(0.0, 10.0))
    for span in ([0, 10], np.array([0.0, 10.0]), np.array([0, 10], dtype=">i4"), range(0, 20, 10)):
        assert same(simulate(t_span=span), expected), span
    assert same(simulate(t_span=(x for x in (0.0, 10.0))), expected)


def test_user_strings_in_messages_are_quoted_as_python_does() -> None:
    with pytest.raises(ss.InvalidSettingError) as info:
        simulate(method="euler")
    assert "invalid setting `method`: 'euler', must be" in str(info.value)
    with pytest.raises(ss.InvalidSettingError) as info:
        simulate(formulation="a'b" * 20)
    assert repr("a'b" * 8) + "..." in str(info.value)


def test_binding_messages_print_floats_as_python_does() -> None:
    with pytest.raises(ss.InvalidSettingError) as info:
        simulate(dt=1e300)
    assert "1e+300 s given" in str(info.value)
    with pytest.raises(ss.InvalidSettingError) as info:
        ss.to_rotating(Y, math.nan)
    assert "nan rad/s" in str(info.value)
    with pytest.raises(ss.InvalidSettingError) as info:
        ss.to_rotating(Y, 1e-3, -math.inf)
    assert "-inf s" in str(info.value)


def test_reprs_use_pythons_words() -> None:
    def fields(obj: object, names: str) -> str:
        return ", ".join(f"{n}={getattr(obj, n)!r}" for n in names.split())

    for root in ss.radial_roots(ss.Params(), R1):
        assert repr(root) == f"RadialRoot({fields(root, 'r2 separation extension kind omega')})"
    state = {n: getattr(root, n) for n in ("r2", "separation", "extension", "kind", "reason")}
    no_rate = ss.RadialRoot._from_state({**state, "omega": None})
    assert repr(no_rate).endswith(", omega=None)")
    threshold = ss.radial_threshold(ss.Params(), R1)
    assert repr(threshold) == (
        f"RadialThreshold({fields(threshold, 'k separation extension r2 fold')})"
    )
    assert repr(EQ) == f"Equilibrium({fields(EQ, 'family omega r1 r2 separation extension')})"
    names = "verdict growth_rate decay_rate pitch_decay_rate tolerance"
    st = ss.stability(P, EQ)
    assert repr(st) == f"Stability({fields(st, names)})"
    # An undetermined rate (a rigid link's pitch) prints as Python prints NaN.
    stiff = P.replace(k=1e6, mu=1e-2)
    st = ss.stability(stiff, ss.radial(stiff, r1=R1))
    assert st.pitch_rate_status == "undetermined"
    assert repr(st) == f"Stability({fields(st, names)})" and "pitch_decay_rate=nan" in repr(st)
    y0 = ref.circular_state(P, 7.0e6, sep=2.5)
    y0[6:12] *= 0.5
    event = ss.simulate(P, y0, (0.0, 6000.0)).events[0]
    assert repr(event) == f"SimulationEvent({fields(event, 'name t')})"
    sol = simulate()
    assert repr(sol).startswith(f"Solution(status=0, message={sol.message!r}, points=")


@given(hnp.arrays(np.float64, 12, elements=st.floats(allow_nan=True, allow_infinity=True)))
def test_relative_state_repr_prints_each_float_as_python_does(values: np.ndarray) -> None:
    # An independent check of the bindings' float formatting: CPython's repr, over any double
    # (subnormals, +-0, huge, the 16/17-digit cases).
    text = repr(ss.RelativeState(values))
    assert text == "RelativeState([" + ", ".join(repr(float(v)) for v in values) + "])"
    if np.all(np.isfinite(values)):
        back = eval(text, {"RelativeState": ss.RelativeState})
        assert np.asarray(back).tobytes() == values.tobytes()


@pytest.mark.parametrize(
    ("workers", "error"),
    [(True, TypeError), (1.0, TypeError), (0, ss.InvalidSettingError), (2**70, ss.SpringsatError)],
)
def test_workers_is_read_like_max_steps(workers: object, error: type) -> None:
    p = ss.Params()
    eq = ss.radial(p, 7000002.0)
    start = eq.relative_state()
    calls: list[Callable[[], object]] = [
        lambda: ss.simulate_many(p, [start], (0.0, 1.0), workers=workers),
        lambda: ss._springsat._simulate_chunk([p], [start], (0.0, 1.0), workers=workers),
        lambda: ss.stability_map(p, "radial", at=[7000002.0], workers=workers),
        lambda: ss._springsat._stability_cells([p], "radial", [7000002.0], workers=workers),
    ]
    for call in calls:
        with pytest.raises(error, match="`workers`"):
            call()
