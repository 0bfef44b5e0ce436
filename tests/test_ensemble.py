"""springsat.simulate_many and Ensemble against a Python loop of springsat.simulate.

Each run of an ensemble is promised bit-identical to ``simulate`` of the same run, so the
comparisons are exact (``assert_array_equal``), not within a tolerance. The extremes are
checked against a dense sample of the same runs (a second method: the extremes over every
step's interpolant must lie within the sample's spread of it, bounded by the curvature).

ensemble_reference.py, a pure-Python loop of ``simulate`` producing the chunk runner's dict,
is the second method the native runner's whole dict is compared with.
"""

from __future__ import annotations

import pickle
import sys
import threading
from typing import Any

import numpy as np
import pytest

import ensemble_reference
import problems
import springsat as ss
from interrupts import CtrlC
from springsat import _ensemble
from springsat import _springsat as native
from springsat._ensemble import chunks as ensemble_chunks
from springsat._ensemble import inputs as ensemble_inputs

P = problems.MONTE_CARLO
EQ = ss.radial(P, problems.R1)
PERIOD = problems.period(EQ)
SPAN = (0.0, 0.25 * PERIOD)
GRID = np.linspace(0.0, SPAN[1], 9)
OPTIONS: dict[str, Any] = {"method": "dop853", "rtol": 1e-9}


def kicked(n: int, seed: int = 1, scale: float = 1e-3) -> list[ss.RelativeState]:
    """The Monte Carlo's starts (problems.kicked), by default from this file's seed."""
    return problems.kicked(n, seed, scale)


def falling(p: ss.Params = P) -> np.ndarray:
    """An absolute state at half the circular speed: it reaches the surface within an orbit."""
    y = np.asarray(EQ.relative_state().to_state(p), dtype=float).copy()
    y[6:12] *= 0.5
    return y


def columns(values: np.ndarray) -> np.ndarray:
    return ensemble_reference.as_columns(values)


def assert_run_equals(ens: ss.Ensemble, i: int, sol: ss.Solution, final: ss.Solution) -> None:
    """Run i of `ens` bit for bit against `sol` (on the grid) and `final` (every step)."""
    k = len(sol.t)
    assert ens.length[i] == k
    np.testing.assert_array_equal(ens.t[:k], sol.t)
    assert ens.y is not None and ens.relative is not None
    np.testing.assert_array_equal(ens.y[i, :, :k], columns(sol.y))
    np.testing.assert_array_equal(ens.relative[i, :, :k], columns(sol.relative))
    assert np.all(np.isnan(ens.y[i, :, k:]))
    for key in ("separation", "extension", "pitch", "roll"):
        np.testing.assert_array_equal(getattr(ens, key)[i, :k], getattr(sol, key))
        assert np.all(np.isnan(getattr(ens, key)[i, k:]))
    assert_stats_equal(ens, i, sol, final)


def assert_stats_equal(ens: ss.Ensemble, i: int, sol: ss.Solution, final: ss.Solution) -> None:
    assert ens.status[i] == sol.status
    assert ens.success[i] == sol.success
    assert ens.message[i] == sol.message
    assert (ens.nfev[i], ens.naccepted[i], ens.nrejected[i]) == (
        sol.nfev,
        sol.naccepted,
        sol.nrejected,
    )
    assert ens.t_final[i] == final.t[-1]
    np.testing.assert_array_equal(ens.y_final[i], columns(final.y)[:, -1])
    np.testing.assert_array_equal(ens.relative_final[i], columns(final.relative)[:, -1])
    assert [e.name for e in ens.events[i]] == [e.name for e in sol.events]
    for mine, theirs in zip(ens.events[i], sol.events):
        assert mine.t == theirs.t
        np.testing.assert_array_equal(mine.y, theirs.y)
        np.testing.assert_array_equal(mine.relative, theirs.relative)


def loop(
    params: list[ss.Params], starts: list[Any], t_eval: Any = GRID, **options: Any
) -> list[tuple[ss.Solution, ss.Solution]]:
    """The Python loop: each run on the grid and with every step (its last state reached)."""
    out = []
    for p, y0 in zip(params, starts):
        final = ss.simulate(p, y0, SPAN, **options)
        sol = ss.simulate(p, y0, SPAN, t_eval=t_eval, **options) if t_eval is not None else final
        out.append((sol, final))
    return out


@pytest.mark.parametrize(("workers", "chunk_size"), [(1, None), (2, None), (2, 2)])
def test_equals_the_python_loop_bit_for_bit(workers: int, chunk_size: int | None) -> None:
    # Per-run params (k varies) and starts; 7 runs so that chunks of 2 leave a short last one.
    n = 7
    params = [P.replace(k=0.001 * (1 + 0.1 * i)) for i in range(n)]
    starts = kicked(n)
    ens = ss.simulate_many(
        params, starts, SPAN, t_eval=GRID, workers=workers, chunk_size=chunk_size, **OPTIONS
    )
    assert len(ens) == n
    assert ens.y is not None and ens.y.shape == (n, 12, len(GRID))
    assert ens.separation is not None and ens.separation.shape == (n, len(GRID))
    assert ens.y_final.shape == (n, 12) and ens.t_final.shape == (n,)
    np.testing.assert_array_equal(ens.t, GRID)
    for i, (sol, final) in enumerate(loop(params, starts, **OPTIONS)):
        assert_run_equals(ens, i, sol, final)
    assert ens.params == params
    assert all(ens.success)


def test_one_start_for_many_params_and_absolute_states() -> None:
    params = [P.replace(m2=m2) for m2 in (5.0, 10.0, 20.0)]
    rel = kicked(1)[0]
    ens = ss.simulate_many(params, rel, SPAN, t_eval=GRID, **OPTIONS)
    for i, (sol, final) in enumerate(loop(params, [rel] * 3, **OPTIONS)):
        assert_run_equals(ens, i, sol, final)
    # An (N, 12) array of absolute states with one Params, and one (12,) state with N params.
    y0 = np.array([np.asarray(r.to_state(P)) for r in kicked(3)])
    ens = ss.simulate_many(P, y0, SPAN, t_eval=GRID, **OPTIONS)
    for i, (sol, final) in enumerate(loop([P] * 3, list(y0), **OPTIONS)):
        assert_run_equals(ens, i, sol, final)
    ens = ss.simulate_many(params, y0[0], SPAN, t_eval=GRID, **OPTIONS)
    for i, (sol, final) in enumerate(loop(params, [y0[0]] * 3, **OPTIONS)):
        assert_run_equals(ens, i, sol, final)
    np.testing.assert_array_equal(ens.initial_state(2), y0[0])


def test_early_stops_are_nan_padded_with_their_status() -> None:
    # Runs 1 and 3 fall to the surface (impact, status 1); run 4 hits the step limit (-1)
    # at the same max_steps at which the others reach the end.
    starts: list[Any] = [np.asarray(columns(s.to_state(P))).ravel() for s in kicked(5)]
    starts[1] = falling()
    starts[3] = falling()
    span = (0.0, PERIOD)
    grid = np.linspace(0.0, PERIOD, 41)
    ens = ss.simulate_many(P, np.array(starts), span, t_eval=grid, **OPTIONS)
    for i, y0 in enumerate(starts):
        sol = ss.simulate(P, y0, span, t_eval=grid, **OPTIONS)
        final = ss.simulate(P, y0, span, **OPTIONS)
        k = len(sol.t)
        assert ens.length[i] == k
        assert ens.separation is not None and ens.y is not None
        np.testing.assert_array_equal(ens.separation[i, :k], sol.separation)
        assert np.all(np.isnan(ens.separation[i, k:])) and np.all(np.isnan(ens.y[i, :, k:]))
        assert_stats_equal(ens, i, sol, final)
    assert list(ens.status) == [0, 1, 0, 1, 0]
    assert ens.length[1] < len(grid) and ens.length[0] == len(grid)
    # The first impact time of each run, NaN where there was none, and the ragged t_events.
    impact = ens.first_event_t["impact"]
    assert np.isnan(impact[[0, 2, 4]]).all()
    for i in (1, 3):
        assert impact[i] == ens.events[i][0].t
        assert ens.t_final[i] == impact[i]
        assert ens.t_events[i][0].shape == (1,)
    assert ens.t_events[0][0].shape == (0,)
    assert ens.event_names == ["impact"]

    limited = ss.simulate_many(P, np.array(starts[:2]), span, max_steps=20, **OPTIONS)
    assert list(limited.status) == [-1, 1]
    assert "step" in limited.message[0].lower()
    assert not limited.success[0] and limited.success[1]


def test_a_bad_start_fails_its_run_only() -> None:
    starts = np.array([np.asarray(columns(s.to_state(P))).ravel() for s in kicked(3)])
    starts[1, 3:6] = starts[1, 0:3]  # both points at one place: no spring direction
    with pytest.raises(ss.SpringsatError):
        ss.simulate(P, starts[1], SPAN, **OPTIONS)
    ens = ss.simulate_many(P, starts, SPAN, t_eval=GRID, **OPTIONS)
    assert list(ens.status) == [-1 if i == 1 else 0 for i in range(3)]
    assert ens.message[1]
    assert ens.length[1] == 0
    for i in (0, 2):
        sol = ss.simulate(P, starts[i], SPAN, t_eval=GRID, **OPTIONS)
        np.testing.assert_array_equal(ens.separation[i], sol.separation)  # type: ignore[index]


def test_without_t_eval_only_finals_statistics_and_events_are_kept() -> None:
    starts = kicked(3)
    ens = ss.simulate_many(P, starts, SPAN, **OPTIONS)
    assert ens.y is None and ens.relative is None and ens.separation is None
    assert ens.t.shape == (0,)
    assert list(ens.length) == [0, 0, 0]
    assert ens.extremes is None and ens.extremes_t is None
    for i, (sol, final) in enumerate(loop([P] * 3, starts, t_eval=None, **OPTIONS)):
        assert_stats_equal(ens, i, sol, final)


def test_deviation_formulation_takes_one_reference_per_run() -> None:
    radii = [7_000_002.0, 7_100_002.0, 7_200_002.0]
    refs = [ss.radial(P, r) for r in radii]
    starts = [eq.relative_state().perturbed(np.r_[np.zeros(9), 1e-4, 0.0, 0.0]) for eq in refs]
    ens = ss.simulate_many(
        P, starts, SPAN, t_eval=GRID, formulation="deviation", reference=refs, **OPTIONS
    )
    for i, eq in enumerate(refs):
        sol = ss.simulate(
            P, starts[i], SPAN, t_eval=GRID, formulation="deviation", reference=eq, **OPTIONS
        )
        final = ss.simulate(P, starts[i], SPAN, formulation="deviation", reference=eq, **OPTIONS)
        assert_run_equals(ens, i, sol, final)
    # One shared reference applies to every run.
    shared = ss.simulate_many(
        P, starts[:2], SPAN, t_eval=GRID, formulation="deviation", reference=refs[0], **OPTIONS
    )
    sol = ss.simulate(
        P, starts[1], SPAN, t_eval=GRID, formulation="deviation", reference=refs[0], **OPTIONS
    )
    np.testing.assert_array_equal(shared.separation[1], sol.separation)  # type: ignore[index]


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ({"params": [P, P]}, "params"),
        ({"chunk_size": 0}, "chunk_size"),
        ({"chunk_size": -3}, "chunk_size"),
        ({"workers": 0}, "workers"),
        ({"client": "tcp://127.0.0.1:8786"}, "client"),
        ({"client": object()}, "client"),
        ({"rtoll": 1e-9}, "rtoll"),
        ({"progress_bar": True}, "progress_bar"),
        ({"formulation": "deviation", "reference": [EQ, EQ]}, "reference"),
        ({"y0": np.zeros((3, 11))}, "y0"),
        ({"params": []}, "params"),
        ({"rtol": -1.0}, "rtol"),
        ({"method": "euler"}, "method"),
        ({"dense_output": True}, "dense_output"),
        ({"max_total_output_points": -1}, "max_total_output_points"),
        ({"t_eval": GRID, "max_total_output_points": 26}, "t_eval"),
    ],
)
def test_bad_input_is_a_springsat_error_naming_it(arguments: dict[str, Any], name: str) -> None:
    call: dict[str, Any] = {"params": P, "y0": kicked(3), "t_span": SPAN, **arguments}
    with pytest.raises(ss.SpringsatError, match=f"`{name}`"):
        ss.simulate_many(**call)


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ({"workers": 1.5}, "workers"),
        ({"chunk_size": "10"}, "chunk_size"),
        ({"params": [P, "k"]}, "params"),
        ({"params": {"k": 1.0}}, "params"),
        ({"progress": 3}, "progress"),
        ({"y0": np.array(["a"] * 12)}, "y0"),
        ({"store": 3.0}, "store"),
        ({"method": None}, "`method`"),
        ({"formulation": None}, "`formulation`"),
        ({"frame": 3}, "`frame`"),
        ({"events": 3.0}, "`events`"),
        ({"max_total_output_points": 1.5}, "max_total_output_points"),
    ],
)
def test_wrong_types_are_type_errors_naming_the_argument(
    arguments: dict[str, Any], name: str
) -> None:
    call: dict[str, Any] = {"params": P, "y0": kicked(2), "t_span": SPAN, **arguments}
    with pytest.raises(TypeError, match=name):
        ss.simulate_many(**call)


def test_progress_callable_counts_runs_up_to_the_total() -> None:
    calls: list[tuple[int, int]] = []
    ss.simulate_many(
        P,
        kicked(6),
        SPAN,
        chunk_size=2,
        progress=lambda done, total: calls.append((done, total)),
        **OPTIONS,
    )
    assert calls, "progress was never called"
    assert calls[-1] == (6, 6)
    assert all(total == 6 for _, total in calls)
    done = [d for d, _ in calls]
    assert all(a < b for a, b in zip(done, done[1:])) and 0 <= done[0]
    # One report at least at the end of each chunk of 2 runs.
    assert {2, 4, 6} <= set(done)


def test_progress_bar_with_tqdm_and_without(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("tqdm")
    ss.simulate_many(P, kicked(3), SPAN, progress=True, **OPTIONS)
    err = capsys.readouterr().err
    assert "simulate_many" in err and "3/3" in err
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    with pytest.raises(ImportError, match=r"springsat\[progress\]"):
        ss.simulate_many(P, kicked(3), SPAN, progress=True, **OPTIONS)


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals")
def test_ctrl_c_stops_every_run_promptly() -> None:
    # 100 runs of 1000 orbits (a tenth of a second or so each) on 2 threads: the progress
    # reports each run done. Ctrl-C after the first report stops every run at its next poll
    # of the signals (20 ms): a report or two more at most, not the other runs' reports.
    runs = 100
    ctrl_c = CtrlC()
    try:
        with pytest.raises(KeyboardInterrupt):
            ss.simulate_many(
                P, kicked(runs), (0.0, 1000 * PERIOD), workers=2, progress=ctrl_c, **OPTIONS
            )
    finally:
        ctrl_c.cancel()
    assert ctrl_c.sent.is_set()
    assert all(done < runs for done in ctrl_c.after), ctrl_c.after


def test_ensemble_pickles_and_keeps_every_value() -> None:
    ens = ss.simulate_many(
        [P, P.replace(k=0.002)], kicked(2), SPAN, t_eval=GRID, extremes=True, **OPTIONS
    )
    back = pickle.loads(pickle.dumps(ens))
    assert isinstance(back, ss.Ensemble)
    for key in ("t", "y", "relative", "separation", "pitch", "t_final", "y_final", "status"):
        np.testing.assert_array_equal(getattr(back, key), getattr(ens, key))
    assert back.message == ens.message and back.params == ens.params
    assert back.first_event_t.keys() == ens.first_event_t.keys()
    assert repr(back) == repr(ens)
    # The RelativeStates given keep every digit through the pickle.
    assert back.initial_state(1) == ens.initial_state(1) == kicked(2)[1]
    # With a reference motion per run (formulation="deviation"), which pickles too.
    refs = [ss.radial(P, r) for r in (7_000_002.0, 7_100_002.0)]
    starts = [eq.relative_state() for eq in refs]
    deviation = ss.simulate_many(
        P, starts, SPAN, t_eval=GRID, formulation="deviation", reference=refs, **OPTIONS
    )
    back = pickle.loads(pickle.dumps(deviation))
    np.testing.assert_array_equal(back.y, deviation.y)  # type: ignore[arg-type]
    assert [r.r1 for r in back.references] == [r.r1 for r in refs]  # type: ignore[union-attr]


def test_to_xarray_labels_runs_times_and_varying_params() -> None:
    pytest.importorskip("xarray")
    params = [P.replace(k=0.001 * (1 + i)) for i in range(3)]
    ens = ss.simulate_many(params, kicked(3), SPAN, t_eval=GRID, **OPTIONS)
    ds = ens.to_xarray()
    assert dict(ds.sizes) == {
        "run": 3,
        "time": len(GRID),
        "component": 12,
        "relative_component": 12,
    }
    np.testing.assert_array_equal(ds["time"].values, GRID)
    assert ds["time"].attrs["units"] == "s"
    np.testing.assert_array_equal(ds["k"].values, [p.k for p in params])
    assert ds["k"].dims == ("run",) and ds["k"].attrs["units"] == "kg/s^2"
    assert ds["k"].attrs["long_name"] == "stiffness k of the spring"
    assert "m1" not in ds.coords and ds.attrs["params_m1"] == 10.0
    assert ds.attrs["params_m1_units"] == "kg" and ds.attrs["params_mu_units"] == "kg/s"
    np.testing.assert_array_equal(ds["separation"].values, ens.separation)  # type: ignore[arg-type]
    assert ds["separation"].attrs["units"] == "m" and ds["pitch"].attrs["units"] == "rad"
    np.testing.assert_array_equal(ds["y"].values, ens.y)  # type: ignore[arg-type]
    assert ds["y"].dims == ("run", "component", "time")
    assert list(ds["message"].values) == ens.message
    np.testing.assert_array_equal(ds["first_impact_t"].values, ens.first_event_t["impact"])


def test_store_resumes_from_the_chunks_written(
    tmp_path: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("zarr")
    starts: list[Any] = [np.asarray(columns(s.to_state(P))).ravel() for s in kicked(7)]
    starts[4] = falling()  # an event and an early stop survive the store
    y0 = np.array(starts)
    span = (0.0, 0.5 * PERIOD)
    grid = np.linspace(0.0, span[1], 7)
    once = ss.simulate_many(P, y0, span, t_eval=grid, chunk_size=2, **OPTIONS)
    assert once.status[4] == 1

    path = tmp_path / "ensemble.zarr"
    real = ensemble_chunks.run_chunk
    calls: list[int] = []

    def crash_on_third(*args: Any, **kwargs: Any) -> Any:
        calls.append(len(args[1]))
        if len(calls) == 3:
            raise RuntimeError("the machine went down")
        return real(*args, **kwargs)

    monkeypatch.setattr(ensemble_chunks, "run_chunk", crash_on_third)
    with pytest.raises(RuntimeError, match="went down"):
        ss.simulate_many(P, y0, span, t_eval=grid, chunk_size=2, store=path, **OPTIONS)
    calls.clear()
    resumed = ss.simulate_many(P, y0, span, t_eval=grid, chunk_size=2, store=path, **OPTIONS)
    # Chunks 0 and 1 (4 runs) came from the store; chunks 2 and 3 (2 + 1 runs) were run.
    assert calls == [2, 1]
    for key in (
        "t",
        "y",
        "relative",
        "separation",
        "extension",
        "pitch",
        "roll",
        "length",
        "t_final",
        "y_final",
        "relative_final",
        "status",
        "stiff_at",
        "nfev",
        "naccepted",
        "nrejected",
    ):
        np.testing.assert_array_equal(getattr(resumed, key), getattr(once, key), err_msg=key)
    assert resumed.message == once.message
    np.testing.assert_array_equal(resumed.first_event_t["impact"], once.first_event_t["impact"])
    assert [[(e.name, e.t) for e in run] for run in resumed.events] == [
        [(e.name, e.t) for e in run] for run in once.events
    ]
    np.testing.assert_array_equal(resumed.events[4][0].y, once.events[4][0].y)
    # Everything is written now: a third call runs nothing.
    calls.clear()
    again = ss.simulate_many(P, y0, span, t_eval=grid, chunk_size=2, store=path, **OPTIONS)
    assert calls == []
    np.testing.assert_array_equal(again.y, once.y)  # type: ignore[arg-type]

    # A chunk whose arrays were written but not its record (a crash in between) is run
    # again.
    (path / "chunks" / "0000001" / "zarr.json").unlink()
    calls.clear()
    again = ss.simulate_many(P, y0, span, t_eval=grid, chunk_size=2, store=path, **OPTIONS)
    assert calls == [2]
    np.testing.assert_array_equal(again.y, once.y)  # type: ignore[arg-type]

    # Other arguments, the same store: refused, naming it.
    for changed in ({"rtol": 1e-10}, {"chunk_size": 3}):
        call = {**OPTIONS, "chunk_size": 2, **changed}
        with pytest.raises(ss.InvalidSettingError, match="`store`"):
            ss.simulate_many(P, y0, span, t_eval=grid, store=path, **call)
    with pytest.raises(ss.InvalidSettingError, match="`store`"):
        ss.simulate_many(P, y0[::-1], span, t_eval=grid, chunk_size=2, store=path, **OPTIONS)
    other = tmp_path / "not-a-store"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ss.InvalidSettingError, match="`store`"):
        ss.simulate_many(P, y0, span, chunk_size=2, store=other, **OPTIONS)


def test_store_without_grid_and_with_extremes(tmp_path: Any) -> None:
    pytest.importorskip("zarr")
    starts = kicked(5)
    once = ss.simulate_many(P, starts, SPAN, extremes=True, **OPTIONS)
    stored = ss.simulate_many(P, starts, SPAN, extremes=True, store=tmp_path / "s.zarr", **OPTIONS)
    assert stored.y is None
    np.testing.assert_array_equal(stored.y_final, once.y_final)
    np.testing.assert_array_equal(stored.nfev, once.nfev)
    assert stored.extremes is not None and once.extremes is not None
    assert stored.extremes_t is not None and once.extremes_t is not None
    for name in _ensemble.EXTREME_QUANTITIES:
        np.testing.assert_array_equal(stored.extremes[name], once.extremes[name])
        np.testing.assert_array_equal(stored.extremes_t[name], once.extremes_t[name])


SOLUTION_ARRAYS = (
    "t",
    "y",
    "relative",
    "separation",
    "extension",
    "pitch",
    "roll",
    "y_final",
    "relative_final",
)
SOLUTION_VALUES = (
    "status",
    "message",
    "success",
    "stiff",
    "stiff_at",
    "nfev",
    "naccepted",
    "nrejected",
    "t_final",
)


def assert_solutions_equal(run: ss.Solution, sol: ss.Solution) -> None:
    assert isinstance(run, ss.Solution)
    for key in SOLUTION_ARRAYS:
        np.testing.assert_array_equal(getattr(run, key), getattr(sol, key), err_msg=key)
        assert getattr(run, key).shape == getattr(sol, key).shape, key
    for key in SOLUTION_VALUES:
        assert getattr(run, key) == getattr(sol, key), key
    assert [(e.name, e.t) for e in run.events] == [(e.name, e.t) for e in sol.events]
    for mine, theirs in zip(run.events, sol.events):
        np.testing.assert_array_equal(mine.y, theirs.y)
    assert len(run.t_events) == len(sol.t_events)
    for mine, theirs in zip(run.t_events, sol.t_events):
        np.testing.assert_array_equal(mine, theirs)
    for mine, theirs in zip(run.y_events, sol.y_events):
        np.testing.assert_array_equal(mine, theirs)


def test_a_run_of_the_ensemble_is_its_solution() -> None:
    # Run 1 falls to the surface: its Solution stops at the impact, with the event.
    starts: list[Any] = [np.asarray(s.to_state(P)) for s in kicked(3)]
    starts[1] = falling()
    span = (0.0, PERIOD)
    grid = np.linspace(0.0, PERIOD, 21)
    ens = ss.simulate_many(P, np.array(starts), span, t_eval=grid, **OPTIONS)
    for i in (0, 1, 2, -1):
        sol = ss.simulate(P, starts[i], span, t_eval=grid, **OPTIONS)
        assert_solutions_equal(ens[i], sol)
    assert ens[1].status == 1 and len(ens[1].t) < len(grid)
    assert [run.status for run in ens] == [0, 1, 0]
    # Without an output grid a run's Solution has no points, and the rest of simulate's.
    bare = ss.simulate_many(P, np.array(starts), span, **OPTIONS)
    sol = ss.simulate(P, starts[1], span, **OPTIONS)
    run = bare[1]
    assert run.t.shape == (0,) and run.y.shape == (12, 0)
    assert (run.status, run.message, run.nfev, run.t_final) == (
        sol.status,
        sol.message,
        sol.nfev,
        sol.t_final,
    )
    np.testing.assert_array_equal(run.y_final, sol.y_final)
    with pytest.raises(IndexError):
        ens[3]
    with pytest.raises(IndexError):
        ens[-4]
    with pytest.raises(TypeError):
        ens[1.0]  # type: ignore[index]


@pytest.mark.parametrize("workers", [1, 2])
def test_the_native_chunk_runner_gives_the_reference_loop_dict(workers: int) -> None:
    # The native runner's whole dict, on its own pool, against the reference loop's: per-run
    # params (mu varies), an impact (run 2), a refused start (run 5: the points coincide).
    n = 9
    params = [P.replace(mu=0.001 * (i % 3)) for i in range(n)]
    y0 = np.array([np.asarray(s.to_state(P)) for s in kicked(n, seed=3)])
    y0[2] = falling()
    y0[5, 3:6] = y0[5, 0:3]
    span = (0.0, PERIOD)
    grid = np.linspace(0.0, PERIOD, 13)
    got = native._simulate_chunk(params, y0, span, t_eval=grid, workers=workers, **OPTIONS)
    expect = ensemble_reference.simulate_chunk(params, y0, span, t_eval=grid, **OPTIONS)
    assert set(got) == set(expect)
    for key, value in expect.items():
        if key == "events":
            assert [[(e[0], e[1]) for e in run] for run in got[key]] == [
                [(e[0], e[1]) for e in run] for run in value
            ]
            flat = [(mine, theirs) for a, b in zip(got[key], value) for mine, theirs in zip(a, b)]
            for mine, theirs in flat:
                np.testing.assert_array_equal(mine[2], theirs[2])
                np.testing.assert_array_equal(mine[3], theirs[3])
        elif key == "first_event_t":
            assert set(got[key]) == set(value)
            for name in value:
                np.testing.assert_array_equal(got[key][name], value[name])
        elif key == "message":
            assert got[key][:5] + got[key][6:] == value[:5] + value[6:]
            assert "coincide" in got[key][5] and "coincide" in value[5]
        elif value is None:
            assert got[key] is None, key
        else:
            np.testing.assert_array_equal(got[key], value, err_msg=key)
    assert list(got["status"][[2, 5]]) == [1, -1]


def test_extremes_bound_a_dense_sample_of_the_same_runs() -> None:
    # Over every step's interpolant the minimum is at least the dense sample's minimum minus
    # the sample's blind spot: between two samples dt apart a smooth f dips below both by at
    # most max|f''| (dt/2)^2 / 2 (f'' estimated from the sample's second differences); and
    # at most the sample's minimum plus the difference of two interpolants of the same steps
    # (the sample's and the extremes' own, if not the same), each within the local error
    # tolerance rtol of the state: rtol * l for lengths, rtol rad for angles (x10 margin).
    starts = kicked(4, seed=5, scale=3e-3)
    span = (0.0, 0.5 * PERIOD)
    ens = ss.simulate_many(P, starts, span, extremes=True, **OPTIONS)
    assert ens.extremes is not None and ens.extremes_t is not None
    assert set(ens.extremes) == {"separation", "extension", "tension", "pitch", "roll"}
    dense = np.linspace(*span, 20_001)
    dt = dense[1] - dense[0]
    # Units of each quantity's local error: lengths rtol * l, the tension k times that.
    scale = {"separation": P.l, "extension": P.l, "tension": P.k * P.l, "pitch": 1, "roll": 1}
    for i, start in enumerate(starts):
        sol = ss.simulate(P, start, span, t_eval=dense, **OPTIONS)
        d, u = sol.relative[3:6], sol.relative[9:12]
        rate = np.einsum("ij,ij->j", d, u) / np.linalg.norm(d, axis=0)
        for name in ("separation", "extension", "tension", "pitch", "roll"):
            # The tension k x + mu |d|' (N), from the relative states.
            f = P.k * sol.extension + P.mu * rate if name == "tension" else getattr(sol, name)
            curvature = np.abs(np.diff(f, 2)).max() / dt**2
            interpolant = 10 * OPTIONS["rtol"] * scale[name]
            slack = 0.5 * curvature * (dt / 2) ** 2 + interpolant
            low, high = ens.extremes[name][i]
            t_low, t_high = ens.extremes_t[name][i]
            assert f.min() - slack <= low <= f.min() + interpolant, (name, i)
            assert f.max() - interpolant <= high <= f.max() + slack, (name, i)
            assert span[0] <= t_low <= span[1] and span[0] <= t_high <= span[1]
            # The extreme happens where the sample says it does (within two samples).
            near = np.abs(dense - t_low) <= 2 * dt
            assert f[near].min() <= low + 2 * slack


def test_plot_ensemble_draws_the_percentiles_over_the_runs() -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from springsat import plot

    starts: list[Any] = [np.asarray(s.to_state(P)) for s in kicked(9)]
    starts[2] = falling()  # stops early: left out of the percentiles after its impact
    span = (0.0, PERIOD)
    grid = np.linspace(0.0, PERIOD, 31)
    ens = ss.simulate_many(P, np.array(starts), span, t_eval=grid, **OPTIONS)
    assert ens.length[2] < len(grid)
    fig = plot.ensemble(ens, percentiles=(10.0, 50.0, 90.0))
    sep_ax, pitch_ax = fig.axes
    assert ens.separation is not None and ens.pitch is not None
    (median,) = sep_ax.get_lines()
    expect = [np.median(column[~np.isnan(column)]) for column in ens.separation.T]
    np.testing.assert_allclose(median.get_ydata(), expect, rtol=1e-15)
    (pitch_median,) = pitch_ax.get_lines()
    np.testing.assert_allclose(
        pitch_median.get_ydata(), np.degrees(np.nanmedian(ens.pitch, axis=0)), rtol=1e-15
    )
    # One band (10-90 %) per panel, spanning the 10th and 90th percentiles of the runs.
    (band,) = sep_ax.collections
    low = np.nanpercentile(ens.separation, 10.0, axis=0)
    high = np.nanpercentile(ens.separation, 90.0, axis=0)
    vertices = band.get_paths()[0].vertices
    assert vertices[:, 1].min() == pytest.approx(low.min(), rel=1e-12)
    assert vertices[:, 1].max() == pytest.approx(high.max(), rel=1e-12)
    with pytest.raises(ss.InvalidSettingError, match="`percentiles`"):
        plot.ensemble(ens, percentiles=(10.0, 90.0))
    with pytest.raises(ss.InvalidSettingError, match="`ens`"):
        plot.ensemble(ss.simulate_many(P, kicked(2), SPAN, **OPTIONS))


def test_two_events_of_one_name_are_refused_naming_events() -> None:
    from springsat import events

    p = ss.Params()
    eq = ss.radial(p, 7000002.0)
    with pytest.raises(ss.InvalidSettingError, match=r"`events`.*both named 'separation'"):
        ss.simulate_many(
            p,
            [eq.relative_state()] * 2,
            (0.0, 10.0),
            events=[events.separation(2.1), events.separation(2.2)],
        )


def test_equilibria_as_starts_are_their_relative_states() -> None:
    params = [P, P.replace(k=0.07)]
    eqs = [ss.radial(p, 7_000_002.0) for p in params]
    span = (0.0, 0.05 * PERIOD)
    grid = np.linspace(*span, 5)
    ens = ss.simulate_many(params, eqs, span, t_eval=grid)
    same = ss.simulate_many(params, [eq.relative_state() for eq in eqs], span, t_eval=grid)
    assert np.array_equal(ens.y, same.y) and np.array_equal(ens.separation, same.separation)
    one = ss.simulate_many(params[:1] * 2, eqs[0], span, t_eval=grid)
    alone = ss.simulate(P, eqs[0], span, t_eval=grid)
    assert np.array_equal(one.y[1], alone.y)


def test_settings_of_simulate_are_read_as_simulate_reads_them() -> None:
    from springsat import events

    start = EQ.relative_state()
    # One Event, as simulate takes it, is a list of one.
    start = kicked(1, scale=1.0)[0]  # 1 m/s off the circular orbit: a periapsis in an orbit
    span = (0.0, PERIOD)
    ens = ss.simulate_many(P, [start] * 2, span, events=events.periapsis(), **OPTIONS)
    assert ens.event_names == ["periapsis"]
    sol = ss.simulate(P, start, span, events=events.periapsis(), **OPTIONS)
    assert len(sol.t_events[0]) >= 1
    assert ens.first_event_t["periapsis"].tolist() == [sol.t_events[0][0]] * 2
    # method=None is a TypeError naming method, in simulate too.
    for f in (ss.simulate, ss.simulate_many):
        with pytest.raises(TypeError, match="`method` must be a str"):
            f(P, start, SPAN, method=None)
    # dense_output: refused with what to do instead, not an unexpected keyword.
    with pytest.raises(ss.InvalidSettingError, match=r"`dense_output`.*extremes=True"):
        ss.simulate_many(P, [start], SPAN, dense_output=True)
    assert "dense_output" not in ensemble_inputs.passed_options()


def test_a_callable_event_is_refused_for_what_it_is() -> None:
    def g(t: float, y: np.ndarray) -> float:
        return float(y[0])

    # Twice the same callable: the rule it breaks is being a callable, not its name.
    for given in ([g, g], [g], g, ["impact", g]):
        with pytest.raises(TypeError, match=r"`events\[\d\]` is a callable; simulate_many"):
            ss.simulate_many(P, kicked(2), SPAN, events=given)


def test_rkn12_with_friction_is_refused_up_front_naming_the_first_run_with_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[int] = []
    monkeypatch.setattr(ensemble_chunks, "run_chunk", lambda *a, **k: calls.append(1))
    params = [P, P, P.replace(mu=0.01), P.replace(mu=0.02)]
    for method in ("rkn12", "RKN12", "stormer"):
        extra = {"dt": 10.0} if method == "stormer" else {}
        with pytest.raises(ss.InvalidSettingError, match=r"`method`.*run 2 .*friction") as info:
            ss.simulate_many(params, kicked(4), SPAN, method=method, chunk_size=1, **extra)
        assert "auto" in str(info.value)
    assert calls == []


def test_the_total_output_is_checked_before_any_run() -> None:
    # Each run's grid within max_output_points, all of them above the total: refused,
    # naming t_eval and the limit; raised, they run.
    grid = np.linspace(0.0, SPAN[1], 10)
    with pytest.raises(ss.InvalidSettingError, match=r"`t_eval`.*3 runs of 10 output times"):
        ss.simulate_many(P, kicked(3), SPAN, t_eval=grid, max_total_output_points=29)
    ens = ss.simulate_many(P, kicked(3), SPAN, t_eval=grid, max_total_output_points=30)
    assert ens.y is not None and ens.y.shape == (3, 12, 10)
