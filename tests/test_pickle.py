"""Every public class of springsat pickles (every protocol), copies and deep-copies exactly.

The classes are found by introspection: every class in ``springsat.__all__`` that lives in
the native module ``springsat._springsat`` and is not an exception. Each needs a factory in
FACTORIES below; a class added later without one fails the test, so it is covered too. The
round trip must give an object of the same class whose every attribute (every data
descriptor of the class) is equal, arrays bit for bit (dtype, shape and bytes).
"""

from __future__ import annotations

import copy
import inspect
import math
import pickle
import subprocess
import sys
from collections.abc import Callable

import numpy as np
import pytest

import springsat as ss
from problems import R1

import reference as ref

P = ss.Params(k=0.07, mu=0.01, m2=3.0)


def falling_state() -> np.ndarray:
    """A start that falls to the surface within 6000 s."""
    y0 = ref.circular_state(P, 7.0e6, sep=2.5)
    y0[6:12] *= 0.5
    return y0


def falling_solution() -> ss.Solution:
    """A run that ends at the impact event: events, t_events and y_events are not empty."""
    sol = ss.simulate(P, falling_state(), (0.0, 6000.0), rtol=1e-8)
    assert sol.status == 1 and len(sol.events) == 1
    return sol


def solutions() -> list[object]:
    eq = ss.radial(P, R1)
    t_eval = np.linspace(0.0, 100.0, 5)
    return [
        falling_solution(),
        ss.simulate(P, eq.relative_state(), (0.0, 100.0), t_eval=t_eval, events=()),
        # A failed run: status -1, what it computed kept.
        ss.simulate(P, eq.relative_state(), (0.0, 1e5), max_steps=3),
        # With its dense trajectory.
        ss.simulate(P, eq.relative_state(), (0.0, 100.0), dense_output=True),
    ]


def dense_trajectories() -> list[object]:
    eq = ss.radial(P, R1)
    runs = [
        ss.simulate(P, eq.relative_state(), (0.0, 100.0), dense_output=True),
        # Backward, in the deviation formulation, output in a rotating frame, Rk4's Hermite.
        ss.simulate(
            P,
            eq.relative_state(),
            (0.0, -100.0),
            formulation="deviation",
            reference=eq,
            frame="rotating",
            omega=eq.omega,
            dense_output=True,
        ),
        ss.simulate(P, eq.relative_state(), (0.0, 50.0), method="rk4", dt=1.0, dense_output=True),
        # Cut by a terminal event.
        ss.simulate(P, falling_state(), (0.0, 6000.0), rtol=1e-8, dense_output=True),
    ]
    return [run.sol for run in runs]


def radial_roots() -> list[object]:
    roots: list[object] = list(ss.radial_roots(ss.Params(), R1))
    # omega is None on a root where w^2 <= 0 (none on the paper's example): one built so.
    state = {name: getattr(roots[0], name) for name in attributes(roots[0])}
    roots.append(ss.RadialRoot._from_state({**state, "omega": None}))
    return roots


#: One factory per public class, each returning instances to round-trip.
FACTORIES: dict[str, Callable[[], list[object]]] = {
    "Params": lambda: [ss.Params(), P, ss.Params(k=1 / 3, planet_radius=0.0)],
    "Equilibrium": lambda: [
        ss.radial(P, R1),
        ss.along_track(P, R1),
        ss.orbit_normal(P, ss.radial(P, R1).omega),
    ],
    "RelativeState": lambda: [
        ss.radial(P, R1).relative_state().perturbed([0, 0, 0, 1e-12, 0.1, 0, 0, 0, 0, 0, 0, 1e-9]),
        ss.RelativeState(np.array([-0.0, math.nan, math.inf, 5e-324] + [1.0] * 8)),
    ],
    "Solution": solutions,
    "Stability": lambda: [
        ss.stability(ss.Params(), ss.radial(ss.Params(), R1)),
        ss.stability(P, ss.along_track(P, R1)),
    ],
    "RadialRoot": radial_roots,
    "RadialThreshold": lambda: [ss.radial_threshold(ss.Params(), R1)],
    "SimulationEvent": lambda: list(falling_solution().events),
    "DenseTrajectory": dense_trajectories,
}


def public_classes() -> list[str]:
    names = []
    for name in ss.__all__:
        obj = getattr(ss, name)
        if (
            isinstance(obj, type)
            and obj.__module__ == "springsat._springsat"
            and not issubclass(obj, BaseException)
        ):
            names.append(name)
    return names


#: Deprecated names of attributes, left out of the comparisons (their new names are in).
DEPRECATED = {ss.Equilibrium: ("kind",)}


def attributes(obj: object) -> list[str]:
    """The public data attributes of obj's class (properties and native getters), but the
    deprecated names."""
    cls = type(obj)
    return [
        name
        for name in dir(cls)
        if not name.startswith("_")
        and name not in DEPRECATED.get(cls, ())
        and inspect.isdatadescriptor(inspect.getattr_static(cls, name))
    ]


def assert_same(actual: object, expected: object, where: str) -> None:
    """Equal values, floats and arrays bit for bit; springsat objects attribute by attribute."""
    assert type(actual) is type(expected), where
    if isinstance(expected, np.ndarray):
        assert isinstance(actual, np.ndarray)
        assert actual.dtype == expected.dtype, where
        assert actual.shape == expected.shape, where
        assert actual.tobytes() == expected.tobytes(), where
    elif isinstance(expected, float):
        assert np.float64(actual).tobytes() == np.float64(expected).tobytes(), where
    elif isinstance(expected, (list, tuple)):
        assert isinstance(actual, (list, tuple))
        assert len(actual) == len(expected), where
        for i, (a, e) in enumerate(zip(actual, expected)):
            assert_same(a, e, f"{where}[{i}]")
    elif type(expected).__module__ == "springsat._springsat":
        names = attributes(expected)
        assert names, f"{where}: no attributes found"
        for name in names:
            assert_same(getattr(actual, name), getattr(expected, name), f"{where}.{name}")
        assert repr(actual) == repr(expected), where
    else:
        assert actual == expected, where


def test_the_registry_is_exactly_the_public_classes() -> None:
    names = public_classes()
    assert "Solution" in names and "Params" in names  # introspection finds them
    missing = sorted(set(names) - set(FACTORIES))
    assert not missing, f"public classes without a factory in FACTORIES: {missing}"
    stale = sorted(set(FACTORIES) - set(names))
    assert not stale, f"factories of classes that are not public: {stale}"


@pytest.mark.parametrize("name", public_classes())
def test_pickle_copy_and_deepcopy_round_trip_exactly(name: str) -> None:
    assert name in FACTORIES, f"no factory for {name}: add one to FACTORIES"
    instances = FACTORIES[name]()
    assert instances
    for i, obj in enumerate(instances):
        assert type(obj).__name__ == name
        for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
            back = pickle.loads(pickle.dumps(obj, protocol=protocol))
            assert back is not obj
            assert_same(back, obj, f"{name}[{i}] protocol {protocol}")
        assert_same(copy.copy(obj), obj, f"copy.copy({name}[{i}])")
        deep = copy.deepcopy(obj)
        assert_same(deep, obj, f"copy.deepcopy({name}[{i}])")


def test_a_fresh_interpreter_unpickles_every_class() -> None:
    # What a multiprocessing or Dask worker does: unpickle without importing springsat first
    # (pickle finds the classes in springsat._springsat), then send them back.
    objects = [obj for name in public_classes() for obj in FACTORIES[name]()]
    child = subprocess.run(
        [
            sys.executable,
            "-c",
            "import pickle, sys; objects = pickle.loads(sys.stdin.buffer.read()); "
            "names = [type(o).__name__ for o in objects]; "
            "sys.stdout.buffer.write(pickle.dumps(names + objects))",
        ],
        input=pickle.dumps(objects),
        capture_output=True,
        timeout=120,
        check=False,
    )
    assert child.returncode == 0, child.stderr.decode()
    returned = pickle.loads(child.stdout)
    names, back = returned[: len(objects)], returned[len(objects) :]
    assert names == [type(o).__name__ for o in objects]
    assert_same(back, objects, "from the child")


def test_solution_from_state_keeps_views_and_checks_its_input() -> None:
    sol = solutions()[1]
    state = {name: getattr(sol, name) for name in attributes(sol)}
    # The arrays are taken as they are: a slice of a larger block stays a view of it.
    block = np.zeros((2, 12, 9))
    block[1, :, :5] = sol.y
    state["y"] = block[1, :, :5]
    rebuilt = ss.Solution._from_state(state)
    assert np.shares_memory(rebuilt.y, block)
    np.testing.assert_array_equal(rebuilt.y, sol.y)
    del state["success"]  # optional: it is status >= 0
    assert ss.Solution._from_state(state).success
    with pytest.raises(ss.InvalidSettingError, match="no key 'nfev' for Solution"):
        ss.Solution._from_state({k: v for k, v in state.items() if k != "nfev"})
    with pytest.raises(ss.InvalidSettingError, match="unknown key 'ys' for Solution"):
        ss.Solution._from_state({**state, "ys": sol.y})
    with pytest.raises(
        ss.InvalidSettingError,
        match=r"key 'y' of Solution must have shape \(12, 5\); got shape \(5, 12\)",
    ):
        ss.Solution._from_state({**state, "y": sol.y.T})
    with pytest.raises(ss.InvalidSettingError, match="key 'status' of Solution is 2"):
        ss.Solution._from_state({**state, "status": 2})
    with pytest.raises(ss.InvalidSettingError, match="'success'"):
        ss.Solution._from_state({**state, "status": -1, "success": True})
    with pytest.raises(TypeError, match=r"`state\['events'\]`.*SimulationEvent"):
        ss.Solution._from_state({**state, "events": [("impact", 1.0)]})
    # Events as the ensemble's chunk runner reports them: (name, t, y, relative) tuples.
    falling = falling_solution()
    event = falling.events[0]
    falling_state = {name: getattr(falling, name) for name in attributes(falling)}
    as_tuples = [(e.name, e.t, e.y, e.relative) for e in falling.events]
    assert_same(ss.Solution._from_state({**falling_state, "events": as_tuples}), falling, "tuples")
    with pytest.raises(ss.InvalidSettingError, match=r"key 'y' of SimulationEvent"):
        ss.Solution._from_state(
            {**falling_state, "events": [(event.name, event.t, event.y[:3], event.relative)]}
        )
    with pytest.raises(TypeError, match=r"`state\['message'\]`.*must be a str"):
        ss.Solution._from_state({**state, "message": 3})
    with pytest.raises(TypeError, match="takes a dict"):
        ss.Solution._from_state([("t", sol.t)])  # type: ignore[arg-type]


def test_event_and_result_states_name_the_key() -> None:
    event = falling_solution().events[0]
    state = {"name": event.name, "t": event.t, "y": event.y, "relative": event.relative}
    assert_same(ss.SimulationEvent._from_state(state), event, "SimulationEvent")
    with pytest.raises(ss.InvalidSettingError, match=r"key 'y' of SimulationEvent.*\(12,\)"):
        ss.SimulationEvent._from_state({**state, "y": np.zeros(11)})
    with pytest.raises(TypeError, match=r"`state\['t'\]`.*real number"):
        ss.SimulationEvent._from_state({**state, "t": 1j})
    eq = ss.radial(P, R1)
    eq_state = {name: getattr(eq, name) for name in attributes(eq)}
    with pytest.raises(ss.InvalidSettingError, match="key 'family' of Equilibrium is 'sideways'"):
        ss.Equilibrium._from_state({**eq_state, "family": "sideways"})
    # A state of springsat 0.1 keys the family "kind"; one with both, or neither, is refused.
    old = {("kind" if name == "family" else name): value for name, value in eq_state.items()}
    assert_same(ss.Equilibrium._from_state(old), eq, "Equilibrium keyed 'kind'")
    for state in ({**eq_state, "kind": eq.family}, {k: v for k, v in old.items() if k != "kind"}):
        with pytest.raises(ss.InvalidSettingError, match="needs its family"):
            ss.Equilibrium._from_state(state)
