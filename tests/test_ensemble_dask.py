"""simulate_many on a real dask.distributed LocalCluster: 2 worker processes on 127.0.0.1.

The cluster is started and closed by this module. Its results must be those of the
in-process run bit for bit (each run is simulate's, wherever it ran), also when one of the
workers is killed mid-run (Dask runs its chunks again elsewhere); a chunk that fails is
named in the error; Ctrl-C cancels the submitted tasks.
"""

from __future__ import annotations

import asyncio
import os
import signal
import threading
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import problems
import springsat as ss
from interrupts import CtrlC

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")

P = problems.MONTE_CARLO
EQ = ss.radial(P, problems.R1)
PERIOD = problems.period(EQ)
OPTIONS: dict[str, Any] = {"method": "dop853", "rtol": 1e-9}
#: Long-ish runs, about 20 ms each: 100 orbits at rtol 1e-12, only the finals kept.
LONG_SPAN = (0.0, 100 * PERIOD)
LONG: dict[str, Any] = {"method": "dop853", "rtol": 1e-12}
#: Every array of an Ensemble that is compared between two runs of the same ensemble.
KEYS = (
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
)

pytestmark = pytest.mark.timeout(180)


def starts(n: int, seed: int = 2) -> list[ss.RelativeState]:
    """The Monte Carlo's starts (problems.kicked), by default from this file's seed."""
    return problems.kicked(n, seed)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    # A task whose worker dies is run again once; a second loss of the same task fails it.
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        cluster = distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
        )
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def assert_same(a: ss.Ensemble, b: ss.Ensemble) -> None:
    for key in KEYS:
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert a.message == b.message
    assert [[(e.name, e.t) for e in run] for run in a.events] == [
        [(e.name, e.t) for e in run] for run in b.events
    ]
    for name in a.first_event_t:
        np.testing.assert_array_equal(a.first_event_t[name], b.first_event_t[name])
    if a.extremes is not None or b.extremes is not None:
        assert a.extremes is not None and b.extremes is not None and b.extremes_t is not None
        for name, values in a.extremes.items():
            np.testing.assert_array_equal(values, b.extremes[name])
            np.testing.assert_array_equal(a.extremes_t[name], b.extremes_t[name])  # type: ignore[index]


def test_the_cluster_gives_the_in_process_results(client: Any) -> None:
    n = 20
    params = [P.replace(k=0.001 * (1 + 0.05 * i)) for i in range(n)]
    y0 = starts(n)
    span = (0.0, 0.5 * PERIOD)
    grid = np.linspace(0.0, span[1], 5)
    common: dict[str, Any] = {"t_eval": grid, "extremes": True, **OPTIONS}
    local = ss.simulate_many(params, y0, span, **common)
    calls: list[tuple[int, int]] = []
    remote = ss.simulate_many(
        params,
        y0,
        span,
        client=client,
        chunk_size=3,
        progress=lambda done, total: calls.append((done, total)),
        **common,
    )
    assert_same(remote, local)
    assert remote.params == params
    # One report per chunk (7 of them), in runs, up to the total.
    assert calls[-1] == (n, n) and len(calls) == 7
    # The default chunk size: several chunks per worker, the same results; and lanes on the
    # workers, the same results again.
    assert_same(ss.simulate_many(params, y0, span, client=client, **common), local)
    assert_same(ss.simulate_many(params, y0, span, client=client, lanes=4, **common), local)
    # Each run's own reference motion (formulation="deviation") travels with its chunk.
    refs = [ss.radial(P, problems.R1 + 50_000.0 * i) for i in range(5)]
    dev = {"formulation": "deviation", "reference": refs, **common}
    ref_starts = [eq.relative_state() for eq in refs]
    assert_same(
        ss.simulate_many(P, ref_starts, span, client=client, chunk_size=2, **dev),
        ss.simulate_many(P, ref_starts, span, **dev),
    )


def test_the_cluster_writes_a_store_the_process_resumes(client: Any, tmp_path: Any) -> None:
    y0 = starts(6)
    span = (0.0, 0.25 * PERIOD)
    common: dict[str, Any] = {"t_eval": np.linspace(0.0, span[1], 4), **OPTIONS}
    path = tmp_path / "cluster.zarr"
    # Without chunk_size: the store's chunking (a hundredth of the runs but at least 32,
    # here one chunk), not the cluster's (4 chunks per worker, 1 run each), so that a
    # process or another cluster resumes it.
    remote = ss.simulate_many(P, y0, span, client=client, store=path, **common)
    assert [p.parent.name for p in (path / "chunks").glob("*/zarr.json")] == ["0000000"]
    # Every chunk came back from the cluster and was written: the process reads them all.
    again = ss.simulate_many(P, y0, span, store=path, workers=1, **common)
    assert_same(again, remote)
    assert_same(remote, ss.simulate_many(P, y0, span, **common))


class KillOnFirstChunk(distributed.WorkerPlugin):  # type: ignore[misc]
    """Kills the process of the worker at `address` (SIGKILL) as it starts executing its
    first chunk of an ensemble: a worker lost while the runs go on, at a moment chosen by
    the event, not by a clock."""

    def __init__(self, address: str) -> None:
        self.address = address
        self.worker: Any = None

    def setup(self, worker: Any) -> None:
        self.worker = worker

    def transition(self, key: Any, start: str, finish: str, **kwargs: Any) -> None:
        if (
            finish == "executing"
            and self.worker.address == self.address
            and str(key).startswith("springsat-chunk-")
        ):
            os.kill(os.getpid(), signal.SIGKILL)


def test_a_worker_killed_mid_run_loses_no_run(client: Any) -> None:
    # 6 chunks of about 0.15 s each over the 2 workers; one worker kills itself as it
    # starts computing a chunk. Its nanny starts a new worker (another address: it is not
    # killed), and Dask runs the chunks it held again: the results must be complete and
    # those of the in-process run.
    n = 48
    y0 = starts(n, seed=4)
    local = ss.simulate_many(P, y0, LONG_SPAN, workers=1, **LONG)
    pids = client.run(os.getpid)
    address, victim = sorted(pids.items())[0]
    client.register_plugin(KillOnFirstChunk(address), name="springsat-kill")
    try:
        remote = ss.simulate_many(P, y0, LONG_SPAN, client=client, chunk_size=8, **LONG)
    finally:
        client.unregister_worker_plugin("springsat-kill")
    assert_same(remote, local)
    client.wait_for_workers(2)
    assert victim not in client.run(os.getpid).values(), "the worker was not killed"


class FailOnMarker(distributed.WorkerPlugin):  # type: ignore[misc]
    """Makes the chunk runner raise for a chunk holding a run of m1 = 10.125 kg, and end its
    worker's process for one holding a run of m1 = 10.25 kg."""

    def setup(self, worker: Any) -> None:
        from springsat import _springsat

        real = _springsat._simulate_chunk

        def failing(params: Any, *args: Any, **kwargs: Any) -> Any:
            if any(p.m1 == 10.125 for p in params):
                raise RuntimeError("injected failure")
            if any(p.m1 == 10.25 for p in params):
                os._exit(1)
            return real(params, *args, **kwargs)

        failing.real = real  # type: ignore[attr-defined]
        _springsat._simulate_chunk = failing

    def teardown(self, worker: Any) -> None:
        from springsat import _springsat

        _springsat._simulate_chunk = _springsat._simulate_chunk.real


def test_a_failing_chunk_is_named(client: Any) -> None:
    n = 12
    params = [P] * n
    params[7] = P.replace(m1=10.125)
    client.register_plugin(FailOnMarker(), name="springsat-fail")
    try:
        with pytest.raises(RuntimeError, match=r"chunk 2 \(runs 6 to 8\).*injected failure"):
            ss.simulate_many(params, starts(n), (0.0, 10.0), client=client, chunk_size=3)
    finally:
        client.unregister_worker_plugin("springsat-fail")
    # A chunk that takes its worker down each time it runs (here twice: on both workers)
    # is reported, naming it, instead of being retried forever or dropped.
    params = [P] * 4
    params[3] = P.replace(m1=10.25)
    client.register_plugin(FailOnMarker(), name="springsat-fail")
    try:
        with pytest.raises(RuntimeError, match=r"chunk 1 \(runs 2 to 3\).*KilledWorker"):
            ss.simulate_many(params, starts(4), (0.0, 10.0), client=client, chunk_size=2)
    finally:
        client.unregister_worker_plugin("springsat-fail")
    client.wait_for_workers(2)
    # A failing chunk is raised even when the cleanup that cancels the others fails too.
    params = [P] * 6
    params[1] = P.replace(m1=10.125)
    client.register_plugin(FailOnMarker(), name="springsat-fail")
    real_cancel = client.cancel
    left: list[Any] = []

    def cancel(futures: list[Any], *args: Any, **kwargs: Any) -> None:
        left.extend(futures)
        raise RuntimeError("the cleanup failed")

    client.cancel = cancel
    try:
        with pytest.raises(RuntimeError, match=r"chunk 0 \(runs 0 to 1\).*injected failure"):
            ss.simulate_many(params, starts(6), (0.0, 10.0), client=client, chunk_size=2)
    finally:
        client.cancel = real_cancel
        real_cancel(left)  # what the failed cleanup left, for the tests after this one
        client.unregister_worker_plugin("springsat-fail")
    assert left, "the cleanup was not called"


def test_settings_are_checked_before_any_task_is_sent(
    client: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    sent: list[Any] = []
    monkeypatch.setattr(client, "submit", lambda *a, **k: sent.append(a))

    def g(t: float, y: Any) -> float:
        return float(y[0])

    friction = [P, P.replace(mu=0.01)]
    for call, error, needle in [
        ({"rtol": -1.0}, ss.InvalidSettingError, "`rtol`"),
        ({"method": "euler"}, ss.InvalidSettingError, "`method`"),
        ({"events": [g]}, TypeError, r"`events\[0\]` is a callable"),
        ({"params": friction, "method": "rkn12"}, ss.InvalidSettingError, "run 1 "),
    ]:
        params = call.pop("params", P)
        with pytest.raises(error, match=needle) as info:
            ss.simulate_many(params, starts(2), (0.0, 10.0), client=client, chunk_size=1, **call)
        assert "chunk" not in str(info.value)
    assert sent == []


def test_a_closed_client_is_refused_naming_it(client: Any) -> None:
    closed = distributed.Client(client.cluster)
    closed.close()
    for chunk_size in (None, 4):
        with pytest.raises(ss.InvalidSettingError, match="`client` is closed"):
            ss.simulate_many(P, starts(8), (0.0, 10.0), client=closed, chunk_size=chunk_size)


class Emptied(distributed.diagnostics.plugin.SchedulerPlugin):  # type: ignore[misc]
    """Sets `emptied`, an event of the scheduler's loop, once the scheduler holds no task: at
    once if it holds none when the plugin starts, else as its last task is forgotten."""

    name = "springsat-emptied"

    async def start(self, scheduler: Any) -> None:
        self.scheduler = scheduler
        self.emptied = asyncio.Event()
        if not scheduler.tasks:
            self.emptied.set()

    def transition(self, key: Any, start: str, finish: str, *args: Any, **kwargs: Any) -> None:
        # The scheduler keeps a forgotten task in `tasks` while its plugins are told of it.
        if finish == "forgotten" and set(self.scheduler.tasks) <= {key}:
            self.emptied.set()


async def wait_until_empty(dask_scheduler: Any) -> int:
    """On the scheduler: waits for Emptied's event, then the number of tasks it holds."""
    await dask_scheduler.plugins[Emptied.name].emptied.wait()
    return len(dask_scheduler.tasks)


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals")
def test_ctrl_c_cancels_the_submitted_tasks(client: Any) -> None:
    # 30 chunks of about 0.1 s: 1.5 s of work on the 2 workers, a progress report per chunk
    # done; Ctrl-C after the first report: a report or two more at most, not 29.
    n = 60
    ctrl_c = CtrlC()
    try:
        with pytest.raises(KeyboardInterrupt):
            ss.simulate_many(
                P, starts(n, seed=6), LONG_SPAN, client=client, chunk_size=2, progress=ctrl_c,
                **LONG,
            )  # fmt: skip
    finally:
        ctrl_c.cancel()
    assert ctrl_c.sent.is_set()

    # The scheduler forgets the cancelled tasks; those already running finish on their
    # workers (Dask cannot interrupt a running task), the others never start. Waited for by
    # the scheduler's own event (its last task forgotten), not by a clock: a task it never
    # forgets is a hang, which the module's timeout reports.
    client.register_plugin(Emptied(), name=Emptied.name)
    try:
        assert client.run_on_scheduler(wait_until_empty) == 0
    finally:
        client.unregister_scheduler_plugin(Emptied.name)
