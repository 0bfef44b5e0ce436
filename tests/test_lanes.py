"""simulate_many(lanes=4 or 8): the runs integrated together in vector lanes.

Lanes promise the same results bit for bit as each run alone, on every instruction set the
processor has (SPRINGSAT_SIMD forces one): so the comparisons are exact, against
``lanes=1`` (which is bit-identical to a loop of ``simulate``, tests/test_ensemble.py) and
against ``simulate`` itself.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

import problems
import springsat as ss
from springsat import _springsat as native

P = problems.MONTE_CARLO
EQ = ss.radial(P, problems.R1)
PERIOD = problems.period(EQ)
SPAN = (0.0, 0.5 * PERIOD)
GRID = np.linspace(0.0, SPAN[1], 7)
OPTIONS: dict[str, Any] = {"method": "auto", "rtol": 1e-10}


def kicked(n: int, seed: int = 3, scale: float = 1e-3) -> list[ss.RelativeState]:
    """The Monte Carlo's starts (problems.kicked), by default from this file's seed."""
    return problems.kicked(n, seed, scale)


def mixed() -> tuple[list[ss.Params], list[ss.RelativeState]]:
    """Eleven runs: stiffness and masses varied, two with friction (they go alone), one
    refused (its separation is zero, the model's singularity)."""
    params = [P.replace(k=0.001 * (1 + 0.3 * i), m1=10.0 + i) for i in range(11)]
    params[2] = params[2].replace(mu=0.01)
    params[7] = params[7].replace(mu=0.001)
    starts = kicked(len(params))
    collapsed = np.asarray(starts[4]).copy()
    collapsed[3:6] = 0.0
    starts[4] = ss.RelativeState(collapsed)
    return params, starts


def same(a: Any, b: Any) -> bool:
    """Equal bit for bit (NaN where both are NaN)."""
    if a is None or b is None:
        return a is b
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f":
        return a.shape == b.shape and bool(np.array_equal(a.view(np.int64), b.view(np.int64)))
    return bool(np.array_equal(a, b))


def assert_same_ensembles(a: ss.Ensemble, b: ss.Ensemble) -> None:
    for name in (
        "t",
        "y",
        "relative",
        "separation",
        "extension",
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
        assert same(getattr(a, name), getattr(b, name)), name
    assert list(a.message) == list(b.message)
    assert [[(e.name, e.t) for e in run] for run in a.events] == [
        [(e.name, e.t) for e in run] for run in b.events
    ]
    if a.extremes is None:
        assert b.extremes is None
    else:
        assert b.extremes is not None
        for key in a.extremes:
            assert same(a.extremes[key], b.extremes[key]), key


@pytest.mark.parametrize("extremes", [False, True])
@pytest.mark.parametrize("lanes", [4, 8])
@pytest.mark.parametrize("workers", [1, 2])
def test_lanes_give_the_same_bits_as_each_run_alone(
    lanes: int, workers: int, extremes: bool
) -> None:
    params, starts = mixed()
    kwargs: dict[str, Any] = {"t_eval": GRID, "extremes": extremes, "events": ["slack"], **OPTIONS}
    alone = ss.simulate_many(params, starts, SPAN, workers=1, **kwargs)
    together = ss.simulate_many(params, starts, SPAN, workers=workers, lanes=lanes, **kwargs)
    assert_same_ensembles(alone, together)
    assert together.status[4] == -1 and "separation" in together.message[4]
    assert (together.status[[0, 1, 2, 3, 5]] == 0).all()


def test_a_run_in_lanes_is_its_simulation() -> None:
    params, starts = mixed()
    ens = ss.simulate_many(params, starts, SPAN, t_eval=GRID, lanes=8, **OPTIONS)
    for i in (0, 3, 10):
        sol = ss.simulate(params[i], starts[i], SPAN, t_eval=GRID, **OPTIONS)
        assert ens.y is not None
        assert same(ens.y[i], sol.y)
        assert same(ens.y_final[i], sol.y[:, -1])
        assert ens.nfev[i] == sol.nfev


@pytest.mark.parametrize("lanes", [0, 2, 3, 16, -1])
def test_other_lane_counts_are_refused_by_name(lanes: int) -> None:
    with pytest.raises(ss.InvalidSettingError, match="lanes"):
        ss.simulate_many(P, kicked(2), SPAN, lanes=lanes, **OPTIONS)


@pytest.mark.parametrize("lanes", [True, 4.0, "4", None])
def test_a_lane_count_that_is_not_an_int_is_a_type_error(lanes: Any) -> None:
    with pytest.raises(TypeError, match="lanes"):
        ss.simulate_many(P, kicked(2), SPAN, lanes=lanes, **OPTIONS)


def test_a_store_is_resumed_whatever_the_lanes(tmp_path: Any) -> None:
    pytest.importorskip("xarray")
    pytest.importorskip("zarr")
    starts = kicked(6)
    store = tmp_path / "runs.zarr"
    first = ss.simulate_many(P, starts, SPAN, t_eval=GRID, store=store, chunk_size=3, **OPTIONS)
    again = ss.simulate_many(
        P, starts, SPAN, t_eval=GRID, store=store, chunk_size=3, lanes=4, **OPTIONS
    )
    assert_same_ensembles(first, again)


#: Runs an ensemble in lanes in a fresh interpreter (SPRINGSAT_SIMD is read there) and
#: prints its final states' bits and the path that ran.
CHILD = """
import json, sys
import numpy as np
import springsat as ss
sys.path.insert(0, {tests!r})
from test_lanes import kicked, mixed, OPTIONS, SPAN
params, starts = mixed()
ens = ss.simulate_many(params, starts, SPAN, lanes=8, **OPTIONS)
print(json.dumps({{"path": ss._springsat._simd_path(),
                  "bits": np.asarray(ens.y_final).view(np.int64).tolist(),
                  "nfev": ens.nfev.tolist()}}))
"""


def run_child(path: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "SPRINGSAT_SIMD": path}
    code = CHILD.format(tests=os.path.dirname(__file__))
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize("path", ["baseline", "avx2", "avx512"])
def test_every_instruction_set_gives_the_same_bits(path: str) -> None:
    if path not in native._simd_paths():
        pytest.skip(f"this processor cannot run {path}")
    params, starts = mixed()
    alone = ss.simulate_many(params, starts, SPAN, **OPTIONS)
    child = run_child(path)
    assert child.returncode == 0, child.stderr
    out = json.loads(child.stdout)
    assert out["path"] == path
    assert out["bits"] == np.asarray(alone.y_final).view(np.int64).tolist()
    assert out["nfev"] == alone.nfev.tolist()


def test_an_unknown_or_missing_instruction_set_is_refused_by_name() -> None:
    child = run_child("sse9")
    assert child.returncode != 0
    assert "SPRINGSAT_SIMD" in child.stderr and "sse9" in child.stderr
    missing = [p for p in ("avx2", "avx512") if p not in native._simd_paths()]
    for path in missing:
        child = run_child(path)
        assert child.returncode != 0 and "SPRINGSAT_SIMD" in child.stderr


def test_the_paths_this_processor_has() -> None:
    paths = native._simd_paths()
    assert paths[0] == "baseline"
    assert set(paths) <= {"baseline", "avx2", "avx512"}
    if "SPRINGSAT_SIMD" not in os.environ:
        assert native._simd_path() == ("avx2" if "avx2" in paths else "baseline")
