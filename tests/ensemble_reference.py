"""A pure-Python reference of the native chunk runner ``springsat._springsat._simulate_chunk``.

It is a loop of :func:`springsat.simulate`, one call per run, that returns the contract's
dict (``springsat._chunk.Chunk``): NaN-padded (N, 12, n) trajectories, per-run lengths,
finals, statuses, statistics, events and the first time of each event. It is the test-side
model of what the native runner promises: an independent loop that the native results are
compared with.

What it does not do: the extremes over every step's interpolant (a dense sample of
``t_eval`` is a different quantity, so ``"extremes"`` is None), threads (``workers`` is
ignored) and an interrupt shared across runs (Ctrl-C still stops the current ``simulate``).
The final state reached (``t_final``, ``y_final``, ``relative_final``) is the last point of
a second run without ``t_eval`` (every step is then output, the last one being the end),
which takes the same steps as the run with ``t_eval``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import springsat as ss

Array = NDArray[np.float64]

#: Errors that belong to one run (its parameters or its start) rather than to the settings.
RUN_ERRORS = (ss.InvalidParameterError, ss.InvalidStateError)

_LAYOUT: list[str] = []


def columns_layout() -> bool:
    """Whether this build's Solution.y is (12, n) (scipy's layout) rather than (n, 12)."""
    if not _LAYOUT:
        p = ss.Params(k=0.07)
        eq = ss.radial(p, 7.0e6)
        sol = ss.simulate(p, eq.relative_state(), (0.0, 1.0), t_eval=[0.0, 0.5, 1.0])
        _LAYOUT.append("columns" if sol.y.shape == (12, 3) else "rows")
    return _LAYOUT[0] == "columns"


def as_columns(values: Array) -> Array:
    """A Solution's (12, n) or (n, 12) array as (12, n)."""
    values = np.asarray(values, dtype=np.float64)
    return values if columns_layout() else values.T


def simulate_chunk(
    params: Sequence[ss.Params],
    y0: Array | Sequence[ss.RelativeState],
    t_span: tuple[float, float],
    *,
    t_eval: Any = None,
    extremes: bool = False,
    workers: int | None = None,
    progress: Callable[[int, int], object] | None = None,
    reference: Any = None,
    **options: Any,
) -> dict[str, Any]:
    """The contract's dict for the runs of ``params`` (1 or N) from ``y0`` (N states)."""
    del extremes, workers  # not modelled here (see the module's docstring)
    starts: list[Any] = list(y0)
    runs = len(starts)
    params = list(params)
    if len(params) not in (1, runs):
        raise ss.InvalidSettingError(f"`params`: {len(params)} given for {runs} runs")
    if isinstance(reference, (list, tuple)):
        references = list(reference)
    else:
        references = [reference] * runs
    times = np.zeros(0) if t_eval is None else np.asarray(t_eval, dtype=np.float64)
    n = len(times)
    names = list(options.get("events") or ()) if "events" in options else ["impact"]
    if isinstance(options.get("events"), str):
        names = [options["events"]]

    def padded(*shape: int) -> Array:
        return np.full(shape, np.nan)

    out: dict[str, Any] = {
        "t": times.copy(),
        "y": padded(runs, 12, n) if t_eval is not None else None,
        "relative": padded(runs, 12, n) if t_eval is not None else None,
        "length": np.zeros(runs, dtype=np.int64),
        "t_final": padded(runs),
        "y_final": padded(runs, 12),
        "relative_final": padded(runs, 12),
        "status": np.zeros(runs, dtype=np.int64),
        "message": [],
        "stiff_at": padded(runs),
        "nfev": np.zeros(runs, dtype=np.int64),
        "naccepted": np.zeros(runs, dtype=np.int64),
        "nrejected": np.zeros(runs, dtype=np.int64),
        "events": [],
        "first_event_t": {name: padded(runs) for name in names},
        "extremes": None,
    }
    for key in ("separation", "extension", "pitch", "roll"):
        out[key] = padded(runs, n) if t_eval is not None else None
    last_report = time.monotonic()
    for i, start in enumerate(starts):
        p = params[i] if len(params) > 1 else params[0]
        extra = dict(options)
        if references[i] is not None:
            extra["reference"] = references[i]
        try:
            every_step = ss.simulate(p, start, t_span, **extra)
            sol = ss.simulate(p, start, t_span, t_eval=t_eval, **extra) if n else every_step
        except RUN_ERRORS as error:
            out["status"][i] = -1
            out["message"].append(str(error))
            out["events"].append([])
            continue
        k = len(sol.t) if t_eval is not None else 0
        out["length"][i] = k
        if t_eval is not None:
            out["y"][i, :, :k] = as_columns(sol.y)
            out["relative"][i, :, :k] = as_columns(sol.relative)
            for key in ("separation", "extension", "pitch", "roll"):
                out[key][i, :k] = getattr(sol, key)
        out["t_final"][i] = every_step.t[-1]
        out["y_final"][i] = as_columns(every_step.y)[:, -1]
        out["relative_final"][i] = as_columns(every_step.relative)[:, -1]
        out["status"][i] = sol.status
        out["message"].append(sol.message)
        if sol.stiff_at is not None:
            out["stiff_at"][i] = sol.stiff_at
        out["nfev"][i] = sol.nfev
        out["naccepted"][i] = sol.naccepted
        out["nrejected"][i] = sol.nrejected
        out["events"].append(
            [(e.name, e.t, np.array(e.y), np.array(e.relative)) for e in sol.events]
        )
        for e in sol.events:
            first = out["first_event_t"].setdefault(e.name, padded(runs))
            if np.isnan(first[i]):
                first[i] = e.t
        if progress is not None and time.monotonic() - last_report >= 0.1:
            last_report = time.monotonic()
            progress(i + 1, runs)
    if progress is not None:
        progress(runs, runs)
    return out
