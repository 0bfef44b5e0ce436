""":func:`springsat.simulate_many`: the arguments checked, the chunks read from the store or run,
and the runs put together into an :class:`~springsat.Ensemble`.
"""

from __future__ import annotations

import contextlib
import inspect
import math
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from springsat import _springsat, _store
from springsat._chunk import Chunk
from springsat._ensemble.chunks import (
    STORE_CHUNK_RUNS,
    STORE_CHUNKS,
    Plan,
    chunk_bounds,
    default_chunk_size,
    run_in_process,
    run_on_dask,
)
from springsat._ensemble.fingerprint import fingerprint
from springsat._ensemble.inputs import (
    ProgressCallback,
    check_client,
    event_names_of,
    events_option,
    initial_states,
    params_of,
    passed_options,
    positive_int,
    progress_reporter,
    references_option,
)
from springsat._ensemble.results import Ensemble
from springsat._springsat import Equilibrium, InvalidSettingError, Params, RelativeState, simulate

__all__ = ["simulate_many"]


def simulate_many(
    params: Params | Sequence[Params],
    y0: ArrayLike | RelativeState | Equilibrium | Sequence[RelativeState | Equilibrium],
    t_span: tuple[float, float],
    *,
    t_eval: ArrayLike | None = None,
    extremes: bool = False,
    workers: int | None = None,
    lanes: int = 1,
    progress: bool | ProgressCallback = False,
    client: Any = None,
    chunk_size: int | None = None,
    store: str | os.PathLike[str] | None = None,
    max_total_output_points: int | None = None,
    **simulate_options: Any,
) -> Ensemble:
    """Simulates N runs that share a time span and the options of :func:`simulate`.

    Parameters
    ----------
    params : Params or sequence of Params
        One set of parameters for every run, or one per run (N).
    y0 : array_like or RelativeState or Equilibrium or sequence of them
        The initial states: an (N, 12) array of states [r1, r2, v1, v2] (m, m/s) in
        ``frame``, a sequence of N RelativeStates (which keep the separation's digits, as
        in ``simulate``) or Equilibria (each run started exactly on its stationary motion),
        or one state ((12,), a RelativeState or an Equilibrium) for all N ``params``.
    t_span : tuple of float
        (t0, t1), s, the same for every run.
    t_eval : array_like, optional
        The shared output grid, s. Without it no trajectory is kept (``Ensemble.y`` is
        None): only the finals, statistics, events and extremes.
    extremes : bool, optional
        Whether to compute the min and max of separation, extension, pitch and roll over
        every step of each run, and when they occur (``Ensemble.extremes``).
    workers : int, optional
        Threads of the native pool (>= 1; default: every core). With ``client``, the
        threads of each task on its Dask worker (default: the worker machine's cores
        divided by the worker's threads).
    lanes : int, optional
        How many runs each thread integrates together in the lanes of the processor's
        vector instructions: 1 (default) integrates each run alone; 4 or 8 integrate that
        many in lock-step, each with its own steps, and give the same results bit for bit,
        whatever the lanes, workers and instruction set (AVX2 where the processor has it,
        else the baseline; the environment variable ``SPRINGSAT_SIMD`` = ``baseline``,
        ``avx2`` or ``avx512`` forces one). Lanes integrate the runs of the relative
        formulation by RKN12 or DOP853 (``method="rkn12"``, ``"dop853"`` or ``"auto"``);
        the other runs go alone. ``lanes=8`` suits RKN12 runs and ``lanes=4`` DOP853 runs
        (measured in BENCHMARKS.md, "Lanes").
    progress : bool or callable, optional
        True: a tqdm progress bar (the ``progress`` extra); a callable: called as
        ``progress(done, total)`` (runs) from the calling thread at most every ~0.1 s and
        after the last run.
    client : dask.distributed.Client, optional
        Runs the chunks as tasks on this Dask cluster (the ``dask`` extra). A task that
        fails raises naming its chunk; a task whose worker is lost is run again by Dask
        (up to its ``distributed.scheduler.allowed-failures``) and, if it still fails,
        raised naming its chunk. Ctrl-C cancels the tasks not yet finished (a task already
        running on a worker completes there: Dask cannot interrupt it).
    chunk_size : int, optional
        Runs per chunk (>= 1). Default: all runs in one chunk in process; with ``client``,
        four chunks per Dask worker; with ``store``, a hundredth of the runs but at least
        32, wherever it runs (and, for a store that exists, the store's own).
    store : str or os.PathLike, optional
        A directory on a local file system, a zarr 3 group (written with numpy; zarr and
        xarray open it) to which each chunk is written as soon as it is done: one array per
        quantity, the runs along its first axis, and a record per chunk with the digest of
        each of its arrays. Called again with the same arguments and store (after Ctrl-C, a
        crash or a killed process), the chunks done are read back, each checked against its
        digests, instead of run: every run once, the same bits as a call without a store. A
        chunk whose files were damaged or removed is run again, with a RuntimeWarning
        naming it. Refused, naming the store: one written with other arguments (the
        settings compared with their defaults filled in, so that spelling a default out
        changes nothing), by another springsat version or in another format, a directory
        that is not a store, and a store in use by another process (a call holds the
        store's lock until it returns).
    max_total_output_points : int, optional
        The most output points of the ensemble, N times len(t_eval) (default ten million,
        about 2.2 GB of results): above it, the call is refused before anything is run or
        allocated, naming ``t_eval``; raise it to allow more. ``max_output_points`` bounds
        each run's, as in simulate.
    **simulate_options
        Every keyword option of :func:`simulate` (method, rtol, atol, dt, formulation, frame,
        omega, first_step, max_step, max_steps, max_output_points, events, order, reference),
        applied to every run; ``reference`` may also be a sequence of N equilibria, one per
        run. ``events`` takes what simulate takes but callables (one event or a list of
        built-in names and springsat.events objects); ``dense_output`` is refused (an
        ensemble keeps no interpolants: ``extremes=True`` reads every step's).

    Returns
    -------
    Ensemble
        The N runs' results, in order; run ``i`` is bit-identical to
        ``simulate(params[i], y0[i], t_span, t_eval=t_eval, **simulate_options)``.

    Raises
    ------
    SpringsatError
        An :class:`InvalidSettingError` naming the argument, before any run starts (and,
        with ``client``, before any task is sent): N differing between ``params``, ``y0``
        and ``reference``, ``workers`` or ``chunk_size`` below 1, ``client`` not a Client or
        closed, an unknown option, ``store`` refused (see ``store``); the errors of
        ``simulate`` for settings shared by every run; an output above
        ``max_output_points`` per run or ``max_total_output_points`` in all; and a method
        that cannot integrate one of the runs (``"rkn12"`` or ``"stormer"`` with friction),
        naming the first. A run whose own parameters or start are invalid does not raise:
        its ``status`` is -1 and its ``message`` says why.
    MemoryError
        Results that do not fit in memory (never an abort of the process).
    TypeError
        An argument of the wrong type (``events`` holding a callable, ``method=None``).
    ImportError
        ``progress=True`` without tqdm (the extra ``progress``).
    RuntimeError
        With ``client``: a chunk that failed otherwise (its worker lost more often than Dask
        allows, an error on the worker), naming the chunk and its runs.
    KeyboardInterrupt
        On Ctrl-C, which stops every run (and cancels the Dask tasks not yet finished).
    """
    if "dense_output" in simulate_options:
        raise InvalidSettingError(
            "`dense_output` is not an option of simulate_many: an ensemble keeps no "
            "interpolants. extremes=True gives each run's min and max over every step's "
            "interpolant; for the whole trajectory of run i, simulate(ens.params[i], "
            "ens.initial_state(i), ens.t_span, dense_output=True, ...) gives the same run"
        )
    allowed = passed_options()
    unknown = sorted(set(simulate_options) - allowed)
    if unknown:
        raise InvalidSettingError(
            f"`{unknown[0]}` is not an option of simulate_many; its options are those of "
            f"simulate: {', '.join(sorted(allowed))}"
        )
    params_list = params_of(params)
    initial, single = initial_states(y0)
    runs = len(initial)
    if len(params_list) > 1 and not single and len(params_list) != runs:
        raise InvalidSettingError(
            f"`params` has {len(params_list)} entries and `y0` {runs} states: give the same "
            "number N of each, or one of either"
        )
    if single and len(params_list) > 1:
        runs = len(params_list)
        initial = initial * runs if isinstance(initial, list) else np.repeat(initial, runs, 0)
    workers = positive_int(workers, "workers", "threads of the native pool")
    chunk_size = positive_int(chunk_size, "chunk_size", "runs per chunk")
    if client is not None:
        check_client(client)
    if store is not None and not isinstance(store, (str, os.PathLike)):
        raise TypeError(f"`store` must be a path (str or os.PathLike); got {type(store).__name__}")
    options = dict(simulate_options)
    if "events" in options:
        options["events"] = events_option(options["events"])
    reference, references = references_option(options.pop("reference", None), runs)
    event_names = event_names_of(options.get("events"))
    if isinstance(lanes, bool) or not isinstance(lanes, int):
        raise TypeError(f"`lanes` must be an int (1, 4 or 8); got {type(lanes).__name__}")
    keywords = {"t_eval": t_eval, "extremes": bool(extremes), "lanes": lanes, **options}
    if max_total_output_points is not None:
        keywords["max_total_output_points"] = max_total_output_points
    plan = Plan(params_list, initial, t_span, reference, references, keywords)
    # Every setting the runs share, checked here for all N runs before any chunk runs (or
    # is sent to a cluster): the errors a chunk would raise, and the output's size.
    settings, t = _springsat._check_ensemble(
        params_list,
        runs,
        t_span,
        reference=reference if references is None else references,
        **keywords,
    )
    callback, bar = progress_reporter(progress, runs)
    report: Callable[[int], None] | None = None
    if callback is not None:
        report_to = callback
        reported = [-1]

        def report(done: int) -> None:
            # The count of runs done, once per change (the runner's last report and the
            # end of its chunk coincide).
            if done != reported[0]:
                reported[0] = done
                report_to(done, runs)

    try:
        with contextlib.ExitStack() as stack:
            written: _store.Store | None = None
            if store is None:
                size = chunk_size or default_chunk_size(runs, client)
            else:
                # A store's chunks are its own, wherever it runs: a hundredth of the runs
                # (at least 32) unless chunk_size says otherwise, the store's when it exists.
                written = stack.enter_context(
                    _store.Store(
                        store,
                        fingerprint(plan, runs, settings, t),
                        runs,
                        chunk_size,
                        max(STORE_CHUNK_RUNS, math.ceil(runs / STORE_CHUNKS)),
                    )
                )
                size = written.chunk_size
            bounds = chunk_bounds(runs, size)
            assembly = _store.Assembly(runs, bounds)
            done: set[int] = set()
            if written is not None:
                done = written.read(assembly.put_flat, report)
            done_before = sum(bounds[i][1] - bounds[i][0] for i in done)

            def keep(index: int, chunk: Chunk) -> None:
                if written is not None:
                    written.write(index, chunk)
                assembly.put(index, chunk)

            todo = [index for index in range(len(bounds)) if index not in done]
            if client is None:
                run_in_process(plan, bounds, todo, workers, report, done_before, keep)
            else:
                run_on_dask(client, plan, bounds, todo, workers, report, done_before, keep)
            merged = assembly.chunk(t)
    finally:
        if bar is not None:
            bar.close()
    all_params = params_list * runs if len(params_list) == 1 else params_list
    defaults = {
        name: parameter.default
        for name, parameter in inspect.signature(simulate).parameters.items()
        if name in allowed
    }
    used = {**defaults, **options, "t_eval": t_eval, "extremes": bool(extremes)}
    per_run: list[Equilibrium | None] = (
        list(references) if references is not None else [reference] * runs
    )
    return Ensemble(
        merged,
        params=all_params,
        initial=initial,
        t_span=(float(t_span[0]), float(t_span[1])),
        options=used,
        references=list(per_run),
        event_names=event_names,
    )
