"""The chunks of an ensemble run: in process through the native chunk runner, or as Dask
tasks, each chunk handed on as soon as it is done.
"""

from __future__ import annotations

import contextlib
import importlib
import math
import os
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from springsat import _springsat
from springsat._chunk import Chunk
from springsat._ensemble.inputs import ProgressCallback, Starts, start_rows
from springsat._springsat import (
    Equilibrium,
    InvalidSettingError,
    Params,
    RelativeState,
    SpringsatError,
)

FloatArray = NDArray[np.float64]


#: Chunks per Dask worker when chunk_size is not given: several, so that a slow or lost
#: worker delays a small part of the work and the others balance the load.
CHUNKS_PER_DASK_WORKER = 4


#: Chunks of a store= run when chunk_size is not given (each a point to resume from)...
STORE_CHUNKS = 100


#: ... of at least this many runs: enough to keep the threads and their lanes busy, and the
#: store's files per run few (the measured costs of a chunk: BENCHMARKS.md, "Stores").
STORE_CHUNK_RUNS = 32


class Plan(NamedTuple):
    """Everything a chunk needs, in picklable form."""

    params: list[Params]  # 1 or N
    initial: Starts
    t_span: tuple[float, float]
    reference: Equilibrium | None
    references: list[Equilibrium] | None
    keywords: dict[str, Any]  # t_eval, extremes and the simulate options


def chunk_parts(plan: Plan, start: int, stop: int) -> tuple[list[Params], Any]:
    """The params and the reference(s) of the runs start..stop-1."""
    params = plan.params if len(plan.params) == 1 else plan.params[start:stop]
    reference: Any = plan.reference if plan.references is None else plan.references[start:stop]
    return params, reference


def run_chunk(
    params: list[Params],
    starts: Starts,
    t_span: tuple[float, float],
    reference: Any,
    keywords: dict[str, Any],
    workers: int | None,
    progress: ProgressCallback | None = None,
) -> Chunk:
    """One chunk through the native runner."""
    chunk: Chunk = _springsat._simulate_chunk(
        params,
        starts,
        t_span,
        workers=workers,
        progress=progress,
        reference=reference,
        **keywords,
    )
    return chunk


def dask_task(
    params: list[Params],
    initial: FloatArray,
    relative: bool,
    t_span: tuple[float, float],
    reference: Any,
    keywords: dict[str, Any],
    workers: int | None,
) -> Chunk:
    """A Dask task: one chunk on a worker, with `workers` threads (default: its share).

    The initial states travel as an (n, 12) array, RelativeStates as their arrays
    [R, d, V, d'] (`relative`), which keeps every digit.
    """
    if workers is None:
        workers = threads_per_task()
    starts: Starts = [RelativeState(row) for row in initial] if relative else initial
    return run_chunk(params, starts, t_span, reference, keywords, workers)


def threads_per_task() -> int:
    """The cores of this Dask worker's machine divided among its task threads."""
    try:
        from distributed import get_worker

        nthreads = int(get_worker().state.nthreads)
    except (ImportError, ValueError, AttributeError):
        nthreads = 1
    return max(1, (os.cpu_count() or 1) // max(1, nthreads))


def chunk_bounds(runs: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(a, min(a + chunk_size, runs)) for a in range(0, runs, chunk_size)]


def describe_chunk(index: int, bounds: tuple[int, int]) -> str:
    return f"chunk {index} (runs {bounds[0]} to {bounds[1] - 1})"


def chunk_failure(index: int, bounds: tuple[int, int], error: BaseException) -> Exception:
    """The error of a failed chunk, naming it: the same class for springsat's own errors."""
    where = describe_chunk(index, bounds)
    if isinstance(error, SpringsatError):
        return type(error)(f"simulate_many: {where}: {error}")
    return RuntimeError(f"simulate_many: {where} failed: {type(error).__name__}: {error}")


def default_chunk_size(runs: int, client: Any) -> int:
    """Runs per chunk without a store: one chunk in process, several per Dask worker."""
    if client is not None:
        try:
            workers = max(1, len(client.nthreads()))
        except Exception as error:  # a client that lost its scheduler
            raise InvalidSettingError(
                f"`client` cannot reach its cluster ({type(error).__name__}: {error}): give "
                "a running dask.distributed.Client, or chunk_size"
            ) from error
        return max(1, math.ceil(runs / (CHUNKS_PER_DASK_WORKER * workers)))
    return runs


def run_in_process(
    plan: Plan,
    bounds: list[tuple[int, int]],
    todo: list[int],
    workers: int | None,
    report: Callable[[int], None] | None,
    done_before: int,
    on_chunk: Callable[[int, Chunk], None],
) -> None:
    finished = done_before
    for index in todo:
        start, stop = bounds[index]
        progress = None
        if report is not None:
            offset = finished

            def progress(done: int, _total: int, offset: int = offset) -> None:
                report(offset + done)

        params, reference = chunk_parts(plan, start, stop)
        chunk = run_chunk(
            params,
            plan.initial[start:stop],
            plan.t_span,
            reference,
            plan.keywords,
            workers,
            progress,
        )
        on_chunk(index, chunk)
        finished += stop - start
        if report is not None:
            report(finished)


def run_on_dask(
    client: Any,
    plan: Plan,
    bounds: list[tuple[int, int]],
    todo: list[int],
    workers: int | None,
    report: Callable[[int], None] | None,
    done_before: int,
    on_chunk: Callable[[int, Chunk], None],
) -> None:
    as_completed: Any = importlib.import_module("distributed").as_completed

    futures = {}
    rows = start_rows(plan.initial)
    relative = isinstance(plan.initial, list)
    try:
        for index in todo:
            start, stop = bounds[index]
            params, reference = chunk_parts(plan, start, stop)
            future = client.submit(
                dask_task,
                params,
                rows[start:stop],
                relative,
                plan.t_span,
                reference,
                plan.keywords,
                workers,
                key=f"springsat-chunk-{index}-{os.urandom(4).hex()}",
                pure=False,
            )
            futures[future] = index
        finished = done_before
        for future in as_completed(list(futures)):
            index = futures[future]
            try:
                chunk = future.result()
            except Exception as error:
                raise chunk_failure(index, bounds[index], error) from error
            on_chunk(index, chunk)
            finished += bounds[index][1] - bounds[index][0]
            if report is not None:
                report(finished)
    except BaseException:
        # Ctrl-C or a failed chunk: the chunks not yet computed are not started. A client
        # that cannot cancel (closed meanwhile) must not hide the error being raised.
        with contextlib.suppress(Exception):
            client.cancel(list(futures))
        raise
