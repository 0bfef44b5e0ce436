"""The cost of ``simulate_many(store=...)``: a study written to a store, and read back.

The study (issue "Where researchers work", item 5): a 100 kg + 5 kg device (m1 = 100 kg,
m2 = 5 kg, l = 2 m, k = 0.01 kg/s^2, friction mu = 1e-3 kg/s: ``method="auto"`` takes DOP853)
released from its radial stationary motion at r1 = 7000002 m with A2's velocity kicked by
N(0, 1 mm/s) per axis (seeded), 2000 runs over 5 orbits, a t_eval of 500 points,
``extremes=True``, every core. Timed, in interleaved rounds:

* ``memory``: ``simulate_many`` without a store;
* ``store``: the same with ``store=`` a new directory (every chunk written, with its
  digests);
* ``reread``: the same call on the finished store (every chunk read back and checked
  against its digests, nothing computed).

Each store round is checked bit for bit against the in-memory run, and the re-read's
progress reports are counted (they must move while it reads: more than one report before
the last). Prints the medians and ranges, the ratios ``store / memory`` (target <= 1.5) and
``memory / reread`` (target >= 5) of each round and their medians, and writes
``store_results.json`` into ``--output`` (default: beside this file). ``--quick``: 200 runs,
one round, a smoke run.

Two more parts, each on request:

* ``--chunk-sizes 2,16,32``: the in-memory call in one chunk, in chunks (``chunk_size=``,
  no store) and with a store, for each chunk size (two rounds): what a chunk costs in the
  computation and in the store;
* ``--layouts``: the study's arrays (random values of the same shapes, chunks of 20 runs)
  written and read as the store writes them (one file per chunk and array, with numpy) and
  through zarr (one uncompressed zarr 3 array per quantity, one zarr call per chunk and
  array, each array read whole), and the SHA-256 of every chunk.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

import springsat as ss
from springsat import _store

HERE = Path(__file__).resolve().parent
PARAMS = ss.Params(m1=100.0, m2=5.0, l=2.0, k=0.01, mu=1e-3)
R1 = 7_000_002.0
ORBITS = 5
POINTS = 500
KICK = 1e-3  # m/s, standard deviation of each component of A2's kick
SEED = 21
#: The quantities compared bit for bit between the rounds.
KEYS = ("y", "relative", "separation", "pitch", "status", "nfev", "y_final", "t_final")


def starts(runs: int) -> list[ss.RelativeState]:
    """The equilibrium with A2's velocity kicked: V moves by (m2/M) dv, d' by -dv."""
    eq = ss.radial(PARAMS, R1)
    rng = np.random.default_rng(SEED)
    out = []
    for _ in range(runs):
        dv = rng.normal(0.0, KICK, 3)
        delta = np.zeros(12)
        delta[6:9] = PARAMS.m2 / (PARAMS.m1 + PARAMS.m2) * dv
        delta[9:12] = -dv
        out.append(eq.relative_state().perturbed(delta))
    return out


def same(a: ss.Ensemble, b: ss.Ensemble) -> bool:
    if a.extremes is None or b.extremes is None:
        return False
    return all(
        np.array_equal(getattr(a, key), getattr(b, key), equal_nan=True) for key in KEYS
    ) and all(np.array_equal(a.extremes[q], b.extremes[q]) for q in a.extremes)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="200 runs, one round")
    parser.add_argument("--output", type=Path, default=HERE)
    parser.add_argument("--chunk-sizes", default="", help="e.g. 2,16,32: chunks' costs")
    parser.add_argument("--layouts", action="store_true", help="numpy files against zarr")
    args = parser.parse_args()
    if args.layouts:
        layouts(args.runs)
        return
    if args.chunk_sizes:
        sizes = [int(c) for c in args.chunk_sizes.split(",")]
        chunk_sizes(200 if args.quick else args.runs, sizes)
        return
    runs, rounds = (200, 1) if args.quick else (args.runs, args.rounds)
    y0 = starts(runs)
    period = 2.0 * math.pi / ss.radial(PARAMS, R1).omega
    span = (0.0, ORBITS * period)
    common: dict[str, Any] = {"t_eval": np.linspace(*span, POINTS), "extremes": True}
    scratch = Path(tempfile.mkdtemp(prefix="springsat-store-bench-"))
    samples: dict[str, list[float]] = {"memory": [], "store": [], "reread": []}
    # The CPU time of this process (every thread) per call: less sensitive to the
    # machine's load than the wall time, which is the target's measure.
    cpu: dict[str, list[float]] = {"memory": [], "store": [], "reread": []}
    reports: list[int] = []
    try:
        # A first call pays the imports and the pool's start, outside the rounds.
        ss.simulate_many(PARAMS, y0[:8], span, **common)
        for k in range(rounds):
            path = scratch / f"round{k}.zarr"
            c0, t0 = time.process_time(), time.perf_counter()
            memory = ss.simulate_many(PARAMS, y0, span, **common)
            c1, t1 = time.process_time(), time.perf_counter()
            stored = ss.simulate_many(PARAMS, y0, span, store=path, **common)
            c2, t2 = time.process_time(), time.perf_counter()
            calls: list[int] = []

            def count(done: int, _total: int, calls: list[int] = calls) -> None:
                calls.append(done)

            reread = ss.simulate_many(PARAMS, y0, span, store=path, progress=count, **common)
            c3, t3 = time.process_time(), time.perf_counter()
            cpu["memory"].append(c1 - c0)
            cpu["store"].append(c2 - c1)
            cpu["reread"].append(c3 - c2)
            if not (same(stored, memory) and same(reread, memory)):
                sys.exit(f"round {k}: the store's results differ from the in-memory run's")
            reports.append(len(calls))
            samples["memory"].append(t1 - t0)
            samples["store"].append(t2 - t1)
            samples["reread"].append(t3 - t2)
            size = sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
            files = sum(1 for f in path.rglob("*") if f.is_file())
            shutil.rmtree(path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    store_ratio = [s / m for s, m in zip(samples["store"], samples["memory"])]
    reread_ratio = [m / r for m, r in zip(samples["memory"], samples["reread"])]
    median = {key: statistics.median(values) for key, values in samples.items()}
    print(
        f"{runs} runs, {ORBITS} orbits, {POINTS} points, extremes, {os.cpu_count()} cores, "
        f"{rounds} rounds; store {size / 1e6:.0f} MB in {files} files; load "
        f"{os.getloadavg()[0]:.1f}"
    )
    print("| call | wall, median, s | wall, range, s | CPU, median, s |")
    print("|---|---|---|---|")
    for key, values in samples.items():
        print(
            f"| {key} | {median[key]:.2f} | {min(values):.2f} to {max(values):.2f} | "
            f"{statistics.median(cpu[key]):.2f} |"
        )
    print(
        f"store / memory: median {statistics.median(store_ratio):.2f} (rounds "
        f"{', '.join(f'{r:.2f}' for r in store_ratio)}); memory / reread: median "
        f"{statistics.median(reread_ratio):.1f} (rounds "
        f"{', '.join(f'{r:.1f}' for r in reread_ratio)}); progress reports while re-reading: "
        f"{reports} (one per {_store.REPORT_INTERVAL} s at most, and the last)"
    )
    cpu_store = statistics.median(s / m for s, m in zip(cpu["store"], cpu["memory"]))
    cpu_reread = statistics.median(m / r for m, r in zip(cpu["memory"], cpu["reread"]))
    print(f"CPU time: store / memory {cpu_store:.2f}, memory / reread {cpu_reread:.1f}")
    result = {
        "runs": runs,
        "orbits": ORBITS,
        "points": POINTS,
        "rounds": rounds,
        "samples": samples,
        "cpu": cpu,
        "store_over_memory": store_ratio,
        "memory_over_reread": reread_ratio,
        "reread_reports": reports,
        "store_bytes": size,
        "store_files": files,
        "springsat": ss.__version__,
        "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "load": os.getloadavg()[0],
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }
    args.output.mkdir(parents=True, exist_ok=True)
    name = "store_results_quick.json" if args.quick else "store_results.json"
    (args.output / name).write_text(json.dumps(result, indent=1) + "\n")


def chunk_sizes(runs: int, sizes: list[int]) -> None:
    """Each chunk size: in memory in one chunk, in chunks, and with a store (two rounds)."""
    y0 = starts(runs)
    span = (0.0, ORBITS * 2.0 * math.pi / ss.radial(PARAMS, R1).omega)
    common: dict[str, Any] = {"t_eval": np.linspace(*span, POINTS), "extremes": True}
    ss.simulate_many(PARAMS, y0[:8], span, **common)
    scratch = Path(tempfile.mkdtemp(prefix="springsat-store-bench-"))
    print(f"{runs} runs; load {os.getloadavg()[0]:.1f}")
    print("| chunk_size | in chunks / in one | store / in one | in one, s |")
    print("|---|---|---|---|")
    try:
        for k in range(2):
            for size in sizes:
                t0 = time.perf_counter()
                ss.simulate_many(PARAMS, y0, span, **common)
                t1 = time.perf_counter()
                ss.simulate_many(PARAMS, y0, span, chunk_size=size, **common)
                t2 = time.perf_counter()
                path = scratch / f"{k}-{size}.zarr"
                ss.simulate_many(PARAMS, y0, span, chunk_size=size, store=path, **common)
                t3 = time.perf_counter()
                shutil.rmtree(path)
                one = t1 - t0
                print(f"| {size} | {(t2 - t1) / one:.2f} | {(t3 - t2) / one:.2f} | {one:.2f} |")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def layouts(runs: int, chunk: int = 20, repeats: int = 3) -> None:
    """The study's arrays written and read with numpy as the store does, and through zarr."""
    import zarr

    shapes: dict[str, tuple[int, ...]] = {
        "y": (12, POINTS),
        "relative": (12, POINTS),
        **{name: (POINTS,) for name in ("separation", "extension", "pitch", "roll")},
        **{name: () for name in ("length", "t_final", "status", "nfev", "naccepted")},
        "nrejected": (),
        "y_final": (12,),
        "relative_final": (12,),
        "extremes": (4, 4),
        "first_event_t": (1,),
    }
    rng = np.random.default_rng(1)
    data = {name: rng.normal(size=(runs, *shape)) for name, shape in shapes.items()}
    chunks = range(runs // chunk)
    scratch = Path(tempfile.mkdtemp(prefix="springsat-store-bench-"))
    mb = sum(a.nbytes for a in data.values()) / 1e6
    print(
        f"{len(data)} arrays, {runs} runs in chunks of {chunk}: {len(data) * len(chunks)} "
        f"files, {mb:.0f} MB; load {os.getloadavg()[0]:.1f}"
    )
    try:
        for k in range(repeats):
            store = _store.Store(scratch / f"n{k}", "bench", runs, chunk, chunk)
            t0 = time.perf_counter()
            for i in chunks:
                for name, values in data.items():
                    store._write_array(name, i, values[i * chunk : (i + 1) * chunk])
            t1 = time.perf_counter()
            for i in chunks:
                for name, values in data.items():
                    buffer = np.empty((chunk, *shapes[name]))
                    with open(store._chunk_file(name, i, values.ndim), "rb") as file:
                        file.readinto(buffer.data.cast("B"))
            t2 = time.perf_counter()
            for i in chunks:
                for values in data.values():
                    _store.digest(values[i * chunk : (i + 1) * chunk])
            t3 = time.perf_counter()
            store.close()
            group = zarr.open_group(scratch / f"z{k}", mode="w")
            arrays = {
                name: group.create_array(
                    name,
                    shape=values.shape,
                    chunks=(chunk, *values.shape[1:]),
                    dtype="f8",
                    compressors=None,
                )
                for name, values in data.items()
            }
            t4 = time.perf_counter()
            for i in chunks:
                for name, values in data.items():
                    rows = slice(i * chunk, (i + 1) * chunk)
                    arrays[name][rows] = values[rows]
            t5 = time.perf_counter()
            for array in arrays.values():
                array[:]
            t6 = time.perf_counter()
            print(
                f"numpy files: write {t1 - t0:.2f} s, read {t2 - t1:.2f} s; zarr: write "
                f"{t5 - t4:.2f} s, read {t6 - t5:.2f} s; SHA-256 of every chunk {t3 - t2:.2f} s"
            )
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
