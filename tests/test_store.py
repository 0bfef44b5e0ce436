"""simulate_many(store=...): nothing lost, nothing read back wrong, one writer at a time.

The study of store_child.py (7 runs in 4 chunks, trajectories, extremes, an impact that
stops run 4) is run in child processes that are killed with SIGKILL at chosen points
(counted: the K-th file written, the K-th chunk started, or while a chunk computes), or
that hold the store while another process tries it; and in this process on stores damaged
file by file. Every resumed study must give every run once, bit for bit the study without
a store (each run is simulate's: the comparison is exact), and every damaged chunk must be
found, named and computed again, never read back wrong.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import springsat as ss
import store_child
from springsat import _store
from springsat._ensemble import chunks as ensemble_chunks

HERE = pathlib.Path(__file__).resolve().parent
#: Every array of an Ensemble compared between two runs of the same study.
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


@pytest.fixture(scope="module")
def reference() -> ss.Ensemble:
    """The study without a store."""
    ens = store_child.study(None)
    assert ens.status[4] == 1 and ens.length[4] < 6, "run 4 must stop at its impact"
    return ens


def assert_same(a: ss.Ensemble, b: ss.Ensemble) -> None:
    for key in KEYS:
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert a.message == b.message
    assert [[(e.name, e.t) for e in run] for run in a.events] == [
        [(e.name, e.t) for e in run] for run in b.events
    ]
    for run_a, run_b in zip(a.events, b.events):
        for ea, eb in zip(run_a, run_b):
            np.testing.assert_array_equal(ea.y, eb.y)
            np.testing.assert_array_equal(ea.relative, eb.relative)
    assert a.first_event_t.keys() == b.first_event_t.keys()
    for name in a.first_event_t:
        np.testing.assert_array_equal(a.first_event_t[name], b.first_event_t[name])
    assert a.extremes is not None and b.extremes is not None
    assert a.extremes_t is not None and b.extremes_t is not None
    for name in a.extremes:
        np.testing.assert_array_equal(a.extremes[name], b.extremes[name])
        np.testing.assert_array_equal(a.extremes_t[name], b.extremes_t[name])


class Counted:
    """Counts the runs of each chunk computed in this process."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.sizes: list[int] = []
        real = ensemble_chunks.run_chunk

        def run(*args: Any, **kwargs: Any) -> Any:
            self.sizes.append(len(args[1]))
            return real(*args, **kwargs)

        monkeypatch.setattr(ensemble_chunks, "run_chunk", run)


def resume(path: pathlib.Path, **extra: Any) -> ss.Ensemble:
    """The study on `path`, any warning an error (a resume after a kill warns of nothing)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return store_child.study(path, **extra)


def child(path: pathlib.Path, mode: str = "", **kw: Any) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, str(HERE / "store_child.py"), str(path), mode],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def partial_files(path: pathlib.Path) -> list[pathlib.Path]:
    return [p for p in path.rglob("*") if _store.PARTIAL.search(p.name)]


def records(path: pathlib.Path) -> list[int]:
    """The chunks the store has a record of."""
    return sorted(int(p.parent.name) for p in (path / "chunks").glob("*/zarr.json"))


@pytest.fixture(scope="module")
def writes(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """The files an uninterrupted study writes, in order (relative to its store)."""
    path = tmp_path_factory.mktemp("count") / "s.zarr"
    written: list[str] = []
    real = _store._atomic_write

    def write(target: str, data: Any) -> None:
        written.append(os.path.relpath(target, path))
        real(target, data)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_store, "_atomic_write", write)
        store_child.study(path)
    return written


def kill_points(writes: list[str]) -> Iterator[tuple[str, str]]:
    """(mode, what it interrupts): each kind of file at each kind of moment."""
    record = [i + 1 for i, name in enumerate(writes) if name.startswith("chunks/0")]
    first_chunk_file = 1 + next(i for i, name in enumerate(writes) if "/c." in name)
    yield "kill-partial:1", "the first file (the root's header), inside its write"
    yield "kill-write:2", "before the records' group"
    yield f"kill-partial:{first_chunk_file - 1}", "the first array's metadata, inside its write"
    yield f"kill-write:{first_chunk_file + 3}", "chunk 0 between two of its arrays"
    yield f"kill-partial:{record[0]}", "chunk 0's record, inside its write"
    yield f"kill-write:{record[1] + 1}", "chunk 2's first array, after chunk 1's record"
    yield f"kill-partial:{record[-1]}", "the last chunk's record, inside its write"
    yield "kill-chunk:3", "as chunk 2 starts computing"


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_a_study_killed_at_any_point_resumes_to_every_run_once_bit_for_bit(
    tmp_path: pathlib.Path,
    reference: ss.Ensemble,
    writes: list[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    assert writes[-1] == "chunks/0000003/zarr.json", writes[-3:]
    counted = Counted(monkeypatch)
    for k, (mode, what) in enumerate(kill_points(writes)):
        path = tmp_path / f"s{k}.zarr"
        killed = child(path, mode)
        out, err = killed.communicate(timeout=120)
        assert killed.returncode == -9, (mode, what, out, err[-2000:])
        if mode.startswith("kill-partial"):
            assert partial_files(path), f"{what}: the kill left no temporary file"
        done = records(path)
        counted.sizes.clear()
        ens = resume(path)
        # Every run once: those of the chunks done are read, the others computed, once.
        bounds = ensemble_chunks.chunk_bounds(store_child.RUNS, store_child.CHUNK)
        assert sorted(counted.sizes) == sorted(
            stop - start for i, (start, stop) in enumerate(bounds) if i not in done
        ), what
        assert_same(ens, reference)
        assert not partial_files(path), f"{what}: temporary files left after the resume"
        # Everything is done now: read back whole, nothing computed, nothing warned.
        counted.sizes.clear()
        assert_same(resume(path), reference)
        assert counted.sizes == [], what


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_a_kill_while_a_chunk_computes_loses_nothing(tmp_path: pathlib.Path) -> None:
    # The child prints "holding" from its progress callback when one run of a chunk of two
    # is done and the other is being integrated in the native runner's thread; it is killed
    # there, in the middle of the native computation.
    path = tmp_path / "s.zarr"
    holder = child(path, "hold-mid")
    assert holder.stdout is not None
    assert holder.stdout.readline().strip() == "holding"
    holder.kill()
    holder.communicate(timeout=60)
    assert holder.returncode == -9
    assert records(path) == [], "the kill came after a chunk was written"
    assert_same(resume(path, **store_child.LONG), store_child.study(None, **store_child.LONG))


@pytest.mark.timeout(120)
def test_a_second_process_is_refused_naming_the_store(
    tmp_path: pathlib.Path, reference: ss.Ensemble, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "s.zarr"
    holder = child(path, "hold")
    assert holder.stdin is not None and holder.stdout is not None
    try:
        assert holder.stdout.readline().strip() == "holding"
        # The first process holds the store while its chunk computes: this one is refused
        # at once, before it computes or writes anything.
        counted = Counted(monkeypatch)
        with pytest.raises(ss.InvalidSettingError, match="in use by another process") as info:
            store_child.study(path)
        assert repr(str(path)) in str(info.value)
        assert counted.sizes == []
        holder.stdin.write("go\n")
        holder.stdin.flush()
        out, err = holder.communicate(timeout=120)
    finally:
        if holder.poll() is None:
            holder.kill()
            holder.communicate()
    assert holder.returncode == 0 and out.strip().endswith("done"), err[-2000:]
    # The first process finished its study: this one reads it all back.
    assert_same(resume(path), reference)
    assert counted.sizes == []


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_two_processes_started_together_do_not_mix_their_chunks(
    tmp_path: pathlib.Path, reference: ss.Ensemble, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The reproducer: two processes on one store at once. Each either finishes
    # (alone, or after the other, reading its chunks back) or is refused, naming the store.
    path = tmp_path / "s.zarr"
    for _attempt in range(3):
        pair = [child(path), child(path)]
        outcomes = [p.communicate(timeout=120) for p in pair]
        for p, (out, err) in zip(pair, outcomes):
            assert p.returncode in (0, 3), err[-2000:]
            if p.returncode == 3:
                assert "in use by another process" in out and str(path) in out, out
            else:
                assert out.strip() == "done", out
        assert any(p.returncode == 0 for p in pair)
    counted = Counted(monkeypatch)
    assert_same(resume(path), reference)
    assert counted.sizes == []


# ---------------------------------------------------------------------------------------
# Damage


@pytest.fixture
def finished(tmp_path: pathlib.Path, reference: ss.Ensemble) -> pathlib.Path:
    """A store of the whole study."""
    path = tmp_path / "s.zarr"
    assert_same(store_child.study(path), reference)
    return path


def flip(file: pathlib.Path, offset: int, count: int = 8) -> None:
    data = bytearray(file.read_bytes())
    for i in range(offset, offset + count):
        data[i] ^= 0x5A
    file.write_bytes(bytes(data))


def truncate(file: pathlib.Path, keep: int | None = None) -> None:
    data = file.read_bytes()
    file.write_bytes(data[: len(data) // 2 if keep is None else keep])


DAMAGE = {
    "a chunk's file removed": (lambda p: (p / "y" / "c.1.0.0").unlink(), [1], "y"),
    "an array removed": (
        lambda p: __import__("shutil").rmtree(p / "separation"),
        [0, 1, 2, 3],
        "separation",
    ),
    "y_final's file removed": (
        lambda p: (p / "y_final" / "c.2.0").unlink(),
        [2],
        "y_final",
    ),
    "nfev's file removed": (lambda p: (p / "nfev" / "c.0").unlink(), [0], "nfev"),
    "8 bytes flipped": (
        lambda p: flip(p / "relative" / "c.2.0.0", 500),
        [2],
        "relative",
    ),
    "a file truncated": (
        lambda p: truncate(p / "extremes" / "c.3.0.0"),
        [3],
        "extremes",
    ),
    "a file grown": (
        lambda p: (p / "status" / "c.1").write_bytes((p / "status" / "c.1").read_bytes() + b"\0"),
        [1],
        "status",
    ),
    "an array's zarr.json truncated": (
        lambda p: truncate(p / "pitch" / "zarr.json"),
        [0, 1, 2, 3],
        "pitch",
    ),
    "a record's zarr.json truncated": (
        lambda p: truncate(p / "chunks" / "0000002" / "zarr.json"),
        [2],
        "record",
    ),
    "a record's event time changed": (
        lambda p: change_event_time(p / "chunks" / "0000002" / "zarr.json"),
        [2],
        "record",
    ),
}


def change_event_time(record: pathlib.Path) -> None:
    """Changes the time of run 4's impact (chunk 2's run 0) in its record, by one ulp."""
    document = json.loads(record.read_text())
    event = document["attributes"]["springsat_chunk"]["lists"]["events"][0]
    event[2] = float(np.nextafter(event[2], np.inf))
    record.write_text(json.dumps(document))


@pytest.mark.parametrize("case", list(DAMAGE))
def test_a_damaged_chunk_is_named_and_computed_again(
    case: str,
    finished: pathlib.Path,
    reference: ss.Ensemble,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    damage, chunks, needle = DAMAGE[case]
    damage(finished)
    counted = Counted(monkeypatch)
    with pytest.warns(RuntimeWarning) as caught:
        ens = store_child.study(finished)
    assert_same(ens, reference)
    bounds = ensemble_chunks.chunk_bounds(store_child.RUNS, store_child.CHUNK)
    assert counted.sizes == [bounds[i][1] - bounds[i][0] for i in chunks]
    named = sorted(int(str(w.message).split("chunk ")[1].split()[0]) for w in caught)
    assert named == chunks, [str(w.message) for w in caught]
    assert all(str(finished) in str(w.message) for w in caught)
    assert all(needle in str(w.message) for w in caught), [str(w.message) for w in caught]
    # Computed again and written: the store is whole again.
    counted.sizes.clear()
    assert_same(resume(finished), reference)
    assert counted.sizes == []


def test_a_damaged_root_or_a_stray_record_is_refused_by_name(
    finished: pathlib.Path, reference: ss.Ensemble
) -> None:
    for stray in ("9999999", "XYZ"):
        (finished / "chunks" / stray).mkdir()
        (finished / "chunks" / stray / "zarr.json").write_text("{}")
        with pytest.raises(ss.InvalidSettingError, match=f"chunks/{stray}, which is not"):
            store_child.study(finished)
        __import__("shutil").rmtree(finished / "chunks" / stray)
    # A stray group beside the arrays changes nothing that is read: the store stays right.
    (finished / "chunk9999999").mkdir()
    (finished / "chunk9999999" / "zarr.json").write_text(
        '{"zarr_format": 3, "node_type": "group", "attributes": {}}'
    )
    assert_same(resume(finished), reference)
    truncate(finished / "zarr.json")
    with pytest.raises(ss.InvalidSettingError, match=r"zarr.json is damaged") as info:
        store_child.study(finished)
    assert repr(str(finished)) in str(info.value)


def test_a_store_of_another_version_or_format_is_refused_naming_both(
    finished: pathlib.Path,
) -> None:
    root = finished / "zarr.json"
    document = json.loads(root.read_text())
    header = document["attributes"]["springsat_ensemble"]
    header["springsat"] = "0.0.1"
    root.write_text(json.dumps(document))
    with pytest.raises(
        ss.InvalidSettingError, match=rf"springsat 0\.0\.1, and this is springsat {ss.__version__}"
    ):
        store_child.study(finished)
    header["format"] = 1
    root.write_text(json.dumps(document))
    with pytest.raises(ss.InvalidSettingError, match=r"format 1 .* format 4"):
        store_child.study(finished)


def test_the_partial_file_of_a_killed_write_is_removed_and_zarr_reads_the_store_silently(
    finished: pathlib.Path, reference: ss.Ensemble
) -> None:
    zarr = pytest.importorskip("zarr")
    # What a write killed between its temporary file and the rename leaves at the root.
    leftover = finished / "zarr.0123456789abcdef0123456789abcdef.partial"
    leftover.write_bytes(b'{"zarr_format": 3')
    assert_same(resume(finished), reference)
    assert not leftover.exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        group = zarr.open_group(finished, mode="r")
        members = dict(group.members())
        np.testing.assert_array_equal(members["y"][:], reference.y)  # type: ignore[index]
        np.testing.assert_array_equal(members["status"][:], reference.status)  # type: ignore[index]
        assert tuple(group["separation"].metadata.dimension_names) == ("run", "time")


@pytest.mark.slow  # xarray's import and its dask-backed arrays: a few seconds
def test_xarray_opens_the_store_as_the_ensembles_dataset(
    finished: pathlib.Path, reference: ss.Ensemble
) -> None:
    xr = pytest.importorskip("xarray")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = xr.open_zarr(finished, consolidated=False)
    np.testing.assert_array_equal(ds["separation"].values, reference.separation)
    assert ds["y"].dims == ("run", "component", "time")
    assert reference.extremes is not None
    np.testing.assert_array_equal(
        ds["extremes"].values[:, 0, [0, 2]], reference.extremes["separation"]
    )


# ---------------------------------------------------------------------------------------
# The fingerprint and the chunking


def test_spelled_out_defaults_resume_the_same_store(
    finished: pathlib.Path, reference: ss.Ensemble, monkeypatch: pytest.MonkeyPatch
) -> None:
    counted = Counted(monkeypatch)
    same = [
        {"events": None},
        {"events": ["impact"]},
        {"events": "impact"},
        {"events": ss.events.impact()},
        {"method": "DOP853"},
        {"rtol": 1e-9, "atol": None, "max_output_points": 10**7, "frame": "inertial"},
        {"formulation": "relative", "max_steps": 1_000_000, "lanes": 4},
        {"max_total_output_points": 10**8, "chunk_size": None},
    ]
    for extra in same:
        assert_same(resume(finished, **extra), reference)
    assert counted.sizes == []
    # Settings that change the results are other arguments.
    for extra in ({"rtol": 1e-10}, {"events": []}, {"max_steps": 1000}, {"extremes": False}):
        with pytest.raises(ss.InvalidSettingError, match="different arguments"):
            store_child.study(finished, **extra)
    with pytest.raises(ss.InvalidSettingError, match=r"chunked by 2 runs, and chunk_size is 3"):
        store_child.study(finished, chunk_size=3)


def test_the_default_chunking_is_the_stores_wherever_it_runs(tmp_path: pathlib.Path) -> None:
    # A hundredth of the runs, at least 32: 250 runs in chunks of 32, 3300 in chunks of 33;
    # resumed without chunk_size, or with the store's.
    p = ss.Params()
    eq = ss.radial(p, 7_000_002.0)
    for runs, size, chunks in ((250, 32, 8), (3300, 33, 100)):
        path = tmp_path / f"s{runs}.zarr"
        ens = ss.simulate_many([p] * runs, eq, (0.0, 1.0), store=path)
        header = json.loads((path / "zarr.json").read_text())["attributes"]
        assert header["springsat_ensemble"]["chunk_size"] == size
        assert len(records(path)) == chunks
        for extra in ({}, {"chunk_size": size}):
            again = ss.simulate_many([p] * runs, eq, (0.0, 1.0), store=path, workers=1, **extra)
            np.testing.assert_array_equal(again.y_final, ens.y_final)


def test_progress_moves_while_a_store_is_read(
    finished: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(_store, "REPORT_INTERVAL", 0.0)
    counted = Counted(monkeypatch)
    calls: list[tuple[int, int]] = []
    store_child.study(finished, progress=lambda done, total: calls.append((done, total)))
    assert counted.sizes == []
    # A report per chunk read (runs 2, 4, 6, 7 of 7), as they are read.
    assert calls == [(2, 7), (4, 7), (6, 7), (7, 7)]


def test_a_path_that_is_not_a_store_is_refused(tmp_path: pathlib.Path) -> None:
    other = tmp_path / "notes"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ss.InvalidSettingError, match="is not a store of simulate_many"):
        store_child.study(other)
    file = tmp_path / "file.zarr"
    file.write_text("x")
    with pytest.raises(ss.InvalidSettingError, match="is a file"):
        store_child.study(file)
    assert (other / "notes.txt").read_text() == "mine" and file.read_text() == "x"
