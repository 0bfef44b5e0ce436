"""The native chunk runner ``_simulate_chunk`` against ``simulate`` run by run.

Each run of a chunk is the core's ``simulate`` of its inputs, so every number must be the same
bits as ``springsat.simulate`` of that run. ``Solution.y`` is compared in a layout-independent
way (its (n, 12) or (12, n) layout is told apart by ``len(sol.t)``, never 12 here).
"""

from __future__ import annotations

import pickle
import threading
import typing
from typing import Any

import numpy as np
import pytest

import ensemble_reference
import springsat as ss
from interrupts import CtrlC
from springsat import _ensemble
from springsat import _springsat as native
from springsat._chunk import LAYOUTS, PerRunList, Shared, key_types

import reference as ref

P = ss.Params(k=0.07, mu=0.01, m2=4.0)
R = 7.0e6
T_EVAL = np.linspace(0.0, 600.0, 9)


def starts(count: int) -> np.ndarray:
    """Inertial states near a circular orbit, each kicked a little differently."""
    rows = []
    for i in range(count):
        y = ref.circular_state(P, R, sep=2.5, vz=0.001 * i)
        y[9:12] += [1e-3 * i, -2e-3, 5e-4]
        rows.append(y)
    return np.array(rows)


def by_component(a: np.ndarray, n: int) -> np.ndarray:
    """A trajectory array of Solution in the (12, n) layout, whichever layout it has."""
    a = np.asarray(a)
    assert n != 12
    if a.shape == (n, 12):
        return a.T
    assert a.shape == (12, n), a.shape
    return a


def assert_bits(actual: np.ndarray, expect: np.ndarray) -> None:
    actual, expect = np.asarray(actual, dtype=np.float64), np.asarray(expect, dtype=np.float64)
    assert actual.shape == expect.shape
    assert np.array_equal(actual.view(np.int64), expect.view(np.int64))


def assert_run_is(chunk: dict, i: int, sol: ss.Solution) -> None:
    n = len(sol.t)
    length = int(chunk["length"][i])
    assert length == n
    assert_bits(chunk["t"][:n], sol.t)
    assert_bits(chunk["y"][i][:, :n], by_component(sol.y, n))
    assert_bits(chunk["relative"][i][:, :n], by_component(sol.relative, n))
    for key in ("separation", "extension", "pitch", "roll"):
        assert_bits(chunk[key][i][:n], getattr(sol, key))
        assert np.all(np.isnan(chunk[key][i][n:]))
    assert np.all(np.isnan(chunk["y"][i][:, n:]))
    assert chunk["status"][i] == sol.status
    assert chunk["message"][i] == sol.message
    assert_bits(chunk["stiff_at"][i], np.nan if sol.stiff_at is None else sol.stiff_at)
    assert chunk["nfev"][i] == sol.nfev
    assert chunk["naccepted"][i] == sol.naccepted
    assert chunk["nrejected"][i] == sol.nrejected
    assert [(e[0], e[1]) for e in chunk["events"][i]] == [(e.name, e.t) for e in sol.events]
    if n:
        # The last output point is the end here, so the last state reached is it.
        assert chunk["t_final"][i] == sol.t[-1]
        assert_bits(chunk["y_final"][i], by_component(sol.y, n)[:, -1])


@pytest.mark.parametrize("workers", [1, 2])
def test_each_run_is_simulate_bit_for_bit(workers: int) -> None:
    y0 = starts(4)
    params = [P.replace(k=0.03 + 0.02 * i) for i in range(4)]
    chunk = native._simulate_chunk(
        params, y0, (0.0, 600.0), t_eval=T_EVAL, method="dop853", rtol=1e-10, workers=workers
    )
    assert chunk["y"].shape == (4, 12, len(T_EVAL))
    assert chunk["separation"].shape == (4, len(T_EVAL))
    assert chunk["length"].dtype == np.int64 and chunk["status"].dtype == np.int64
    for i in range(4):
        sol = ss.simulate(
            params[i], y0[i], (0.0, 600.0), t_eval=T_EVAL, method="dop853", rtol=1e-10
        )
        assert sol.status == 0
        assert_run_is(chunk, i, sol)


def test_relative_starts_and_one_reference_per_run() -> None:
    eqs = [ss.radial(P.replace(k=k), 7_000_002.0) for k in (0.05, 0.08)]
    params = [P.replace(k=k) for k in (0.05, 0.08)]
    states = [eq.relative_state() for eq in eqs]
    chunk = native._simulate_chunk(
        params, states, (0.0, 300.0), t_eval=T_EVAL / 2, formulation="deviation", reference=eqs
    )
    for i in range(2):
        sol = ss.simulate(
            params[i],
            states[i],
            (0.0, 300.0),
            t_eval=T_EVAL / 2,
            formulation="deviation",
            reference=eqs[i],
        )
        assert_run_is(chunk, i, sol)
    # One parameter set and one reference for every run.
    chunk = native._simulate_chunk(
        params[:1],
        states[:1] * 3,
        (0.0, 300.0),
        t_eval=T_EVAL / 2,
        formulation="deviation",
        reference=eqs[0],
    )
    sol = ss.simulate(
        params[0],
        states[0],
        (0.0, 300.0),
        t_eval=T_EVAL / 2,
        formulation="deviation",
        reference=eqs[0],
    )
    for i in range(3):
        assert_run_is(chunk, i, sol)


def test_an_early_stop_is_nan_padded_and_its_event_time_reported() -> None:
    y0 = starts(3)
    # Dropped at rest from 1 km above the surface: it hits the ground in about 15 s.
    y0[1] = ref.circular_state(P, 6_372_000.0, sep=2.5)
    y0[1][6:12] = 0.0
    t_eval = np.linspace(0.0, 100.0, 21)
    chunk = native._simulate_chunk([P], y0, (0.0, 100.0), t_eval=t_eval, workers=2)
    for i in range(3):
        sol = ss.simulate(P, y0[i], (0.0, 100.0), t_eval=t_eval)
        n = len(sol.t)
        assert int(chunk["length"][i]) == n
        assert_bits(chunk["y"][i][:, :n], by_component(sol.y, n))
    assert chunk["status"].tolist() == [0, 1, 0]
    length = int(chunk["length"][1])
    assert 1 < length < 21
    assert np.all(np.isnan(chunk["y"][1][:, length:]))
    assert np.all(np.isnan(chunk["pitch"][1][length:]))
    impact = chunk["first_event_t"]["impact"]
    assert np.isnan(impact[0]) and np.isnan(impact[2])
    name, t, y, relative = chunk["events"][1][0]
    assert name == "impact" and impact[1] == t == chunk["t_final"][1]
    assert_bits(y, chunk["y_final"][1])
    assert y.shape == relative.shape == (12,)
    assert chunk["events"][0] == [] and chunk["events"][2] == []


def test_without_t_eval_only_the_finals_are_kept() -> None:
    y0 = starts(2)
    chunk = native._simulate_chunk([P], y0, (0.0, 200.0), max_steps=7)
    for key in ("y", "relative", "separation", "extension", "pitch", "roll"):
        assert chunk[key] is None
    assert chunk["t"].shape == (0,) and chunk["length"].tolist() == [0, 0]
    for i in range(2):
        # The run stopped by the step limit exposes the state of its 7th step.
        sol = ss.simulate(P, y0[i], (0.0, 200.0))
        assert chunk["status"][i] == -1 and "step limit" in chunk["message"][i]
        assert chunk["t_final"][i] == sol.t[7]
        assert_bits(chunk["y_final"][i], by_component(sol.y, len(sol.t))[:, 7])
        assert_bits(chunk["relative_final"][i], by_component(sol.relative, len(sol.t))[:, 7])
    # Everything in it pickles.
    again = pickle.loads(pickle.dumps(chunk))
    assert again.keys() == chunk.keys()
    assert_bits(again["y_final"], chunk["y_final"])


def test_extremes_match_a_dense_sample() -> None:
    """The extremes against the same run sampled every 0.25 s (the same steps and
    interpolants): no sample beyond them by more than the interpolant's measured error (the
    sample against a run at rtol 1e-13), and they beyond the samples by at most that plus an
    eighth of the sample's largest second difference (what a grid can miss)."""
    y0 = starts(2)
    span = (0.0, 1200.0)
    chunk = native._simulate_chunk([P], y0, span, extremes=True, method="dop853", rtol=1e-10)
    dense = np.linspace(*span, 4801)
    for i in range(2):
        sol = ss.simulate(P, y0[i], span, t_eval=dense, method="dop853", rtol=1e-10)
        tight = ss.simulate(P, y0[i], span, t_eval=dense, method="dop853", rtol=1e-13)
        for name in ("separation", "extension", "pitch", "roll"):
            low, t_low, high, t_high = chunk["extremes"][name][i]
            q = getattr(sol, name)
            error = (
                np.abs(q - getattr(tight, name)).max() + 4 * np.finfo(float).eps * np.abs(q).max()
            )
            missed = np.abs(np.diff(q, 2)).max() / 8
            assert q.min() >= low - error and q.max() <= high + error, name
            assert low >= q.min() - missed - error and high <= q.max() + missed + error, name
            # A sample as extreme lies within a spacing of each time.
            near_low = q[np.abs(dense - t_low) <= 0.25]
            near_high = q[np.abs(dense - t_high) <= 0.25]
            assert near_low.min() <= q.min() + missed + 2 * error, name
            assert near_high.max() >= q.max() - missed - 2 * error, name
    assert chunk["extremes"]["roll"].shape == (2, 4)


def test_progress_counts_runs_to_the_end() -> None:
    calls: list[tuple[int, int]] = []
    y0 = starts(6)
    native._simulate_chunk(
        [P],
        y0,
        (0.0, 3000.0),
        rtol=1e-11,
        workers=2,
        progress=lambda done, total: calls.append((done, total)),
    )
    assert calls and calls[-1] == (6, 6)
    assert all(total == 6 for _, total in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_a_bad_start_fails_its_run_only() -> None:
    y0 = starts(3)
    y0[1][3:6] = y0[1][0:3]  # the two points coincide
    chunk = native._simulate_chunk([P], y0, (0.0, 100.0), t_eval=[0.0, 50.0, 100.0], extremes=True)
    assert chunk["status"].tolist() == [0, -1, 0]
    assert "r2" in chunk["message"][1] or "coincide" in chunk["message"][1]
    with pytest.raises(ss.InvalidStateError):
        ss.simulate(P, y0[1], (0.0, 100.0))
    assert chunk["length"].tolist() == [3, 0, 3]
    assert np.isnan(chunk["t_final"][1]) and np.all(np.isnan(chunk["y_final"][1]))
    assert np.all(np.isnan(chunk["extremes"]["pitch"][1]))
    assert not np.any(np.isnan(chunk["extremes"]["pitch"][[0, 2]]))


def test_inputs_that_break_a_rule_are_named() -> None:
    y0 = starts(3)
    with pytest.raises(ss.SpringsatError, match="params"):
        native._simulate_chunk([P, P], y0, (0.0, 10.0))
    eq = ss.radial(P, 7_000_002.0)
    with pytest.raises(ss.SpringsatError, match="reference"):
        native._simulate_chunk([P], y0, (0.0, 10.0), formulation="deviation", reference=[eq, eq])
    with pytest.raises(ss.SpringsatError, match="workers"):
        native._simulate_chunk([P], y0, (0.0, 10.0), workers=0)
    with pytest.raises(ss.SpringsatError, match="y0"):
        native._simulate_chunk([P], y0[:, :6], (0.0, 10.0))
    with pytest.raises(ss.SpringsatError, match="t_eval"):
        native._simulate_chunk([P], y0, (0.0, 10.0), t_eval=[0.0, 20.0])
    with pytest.raises(TypeError, match="progress"):
        native._simulate_chunk([P], y0, (0.0, 10.0), progress=3)
    with pytest.raises(TypeError, match="params"):
        native._simulate_chunk([P, "not params", P], y0, (0.0, 10.0))


def test_progress_is_called_while_running_and_its_exception_stops_the_runs() -> None:
    calls: list[tuple[int, int]] = []

    def record(done: int, total: int) -> None:
        calls.append((done, total))
        if len(calls) == 2:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        # Hours of CPU per run: both calls come while they run.
        native._simulate_chunk(
            [P], starts(2), (0.0, 1e9), t_eval=[0.0, 1e9], max_steps=10**12, progress=record
        )
    assert calls == [(0, 2), (0, 2)]


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals")
def test_ctrl_c_stops_every_run() -> None:
    # Ctrl-C while the runs go on (after the first progress report): the chunk stops at its
    # next poll of the signals (every 20 ms), before the reports (every 0.1 s) go on.
    ctrl_c = CtrlC()
    try:
        with pytest.raises(KeyboardInterrupt):
            # 170 000 orbits each: hours of CPU; only the end point is kept.
            native._simulate_chunk(
                [P], starts(4), (0.0, 1e9), t_eval=[0.0, 1e9], max_steps=10**12, workers=2,
                progress=ctrl_c,
            )  # fmt: skip
    finally:
        ctrl_c.cancel()
    assert ctrl_c.sent.is_set()
    # No run finished.
    assert all(done == 0 for done in ctrl_c.after)


# ---- the chunk contract (springsat._chunk.Chunk) ----


def conforms(value: Any, hint: Any, where: str) -> None:
    """Asserts that `value` has the type `hint` (the types a Chunk's annotations use)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Union:
        failures = []
        for option in args:
            try:
                conforms(value, option, where)
                return
            except AssertionError as error:
                failures.append(str(error))
        raise AssertionError(f"{where}: {type(value).__name__} is none of {args}: {failures}")
    if hint is type(None):
        assert value is None, f"{where}: {value!r} is not None"
    elif origin is np.ndarray:
        dtype = typing.get_args(args[1])[0]
        assert isinstance(value, np.ndarray), f"{where}: {type(value).__name__}, not an array"
        assert value.dtype == dtype, f"{where}: dtype {value.dtype}, not {dtype}"
    elif origin is list:
        assert isinstance(value, list), f"{where}: {type(value).__name__}, not a list"
        for i, item in enumerate(value):
            conforms(item, args[0], f"{where}[{i}]")
    elif origin is dict:
        assert isinstance(value, dict), f"{where}: {type(value).__name__}, not a dict"
        for key, item in value.items():
            conforms(key, args[0], f"{where} key")
            conforms(item, args[1], f"{where}[{key!r}]")
    elif origin is tuple:
        assert isinstance(value, tuple) and len(value) == len(args), f"{where}: {value!r}"
        for i, (item, option) in enumerate(zip(value, args)):
            conforms(item, option, f"{where}[{i}]")
    else:
        assert isinstance(value, hint), f"{where}: {type(value).__name__}, not {hint}"


def assert_is_a_chunk(chunk: Any, runs: int, n: int, events: list[str]) -> None:
    """`chunk` has exactly the keys of Chunk, each of its type, in its layout: one row (or
    item) per run, the dimensions named as the store names them of their sizes."""
    sizes = {"component": 12, "relative_component": 12, "time": n, "column": 4}
    keys = {"event": events, "quantity": list(_ensemble.EXTREME_QUANTITIES)}
    assert isinstance(chunk, dict)
    assert sorted(chunk) == sorted(LAYOUTS), "exactly the keys of Chunk"
    for key, hint in key_types().items():
        value, layout = chunk[key], LAYOUTS[key]
        conforms(value, hint, key)
        if isinstance(layout, Shared):
            assert value.shape == (n,), key
        elif isinstance(layout, PerRunList):
            assert len(value) == runs, key
        elif isinstance(value, dict):
            assert list(value) == keys[layout.dims[0]], key
            shape = (runs, *(sizes[d] for d in layout.dims[1:]))
            assert all(v.shape == shape for v in value.values()), key
        elif value is not None:
            assert value.shape == (runs, *(sizes[d] for d in layout.dims)), key
    for run in chunk["events"]:
        for _, _, y, relative in run:
            assert y.shape == relative.shape == (12,)


def test_the_native_chunk_is_the_contract() -> None:
    # Every key present and of its type: with trajectories, extremes and events (a run that
    # hits the planet, one refused for its start), and with neither trajectories nor extremes.
    y0 = starts(3)
    y0[1] = ref.circular_state(P, 6_372_000.0, sep=2.5)
    y0[1][6:12] = 0.0
    y0[2][3:6] = y0[2][0:3]  # both points at one place: refused, status -1
    t_eval = np.linspace(0.0, 100.0, 11)
    names = ["impact", "periapsis"]
    full = native._simulate_chunk(
        [P], y0, (0.0, 100.0), t_eval=t_eval, extremes=True, events=names, workers=1
    )
    assert full["status"].tolist() == [0, 1, -1] and full["events"][1]
    assert_is_a_chunk(full, 3, 11, names)
    bare = native._simulate_chunk([P], y0, (0.0, 100.0), workers=1)
    assert bare["y"] is None and bare["extremes"] is None
    assert_is_a_chunk(bare, 3, 0, ["impact"])
    # The pure-Python model of the runner keeps the same contract.
    model = ensemble_reference.simulate_chunk([P], y0, (0.0, 100.0), t_eval=t_eval, events=names)
    assert_is_a_chunk(model, 3, 11, names)
    # The checks fail on a chunk that breaks the contract.
    for broken in (
        {**full, "spare": 1},
        {k: v for k, v in full.items() if k != "nfev"},
        {**full, "nfev": full["nfev"].astype(np.float64)},
        {**full, "message": full["message"][:2]},
        {**full, "y": full["y"][:, :6]},
    ):
        with pytest.raises(AssertionError):
            assert_is_a_chunk(broken, 3, 11, names)
