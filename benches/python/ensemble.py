"""Ensemble benchmark: a Monte Carlo of 1000 runs and a Dask cluster.

The Monte Carlo: variant A of compare.py (k = 0.001, mu = 0, GM = 3.986005e14, m1 = m2 = 10,
l = 2), its radial equilibrium r1 = 7000002 m, v2 kicked by N(0, 1 mm/s) per axis (seeded),
10 orbits; each tool reports the final state of every run. Two accuracy levels: a
separation error of 1e-6 m and of 1e-8 m on the nominal run (compare.py's kick
(1, 1, 0.5) mm/s, scored against reference.json's real128 solution). For each level the
loosest tolerance of each tool that meets it on the nominal run is chosen from a sweep
(rtol for springsat's dop853, tol for heyoka's Taylor integrator), as compare.py does.

Timed (medians of interleaved repeats, per trajectory = total / 1000):

* ``springsat.simulate_many(params, starts, (0, T), method=m, rtol=...)`` with
  ``workers=1`` and ``workers=2`` (finals only, t_eval=None), for ``m`` in ``METHODS``
  (dop853, and "auto", which is RKN12 here since mu = 0), each at its own loosest rtol;
  and "auto" with ``lanes=4`` and ``lanes=8`` (runs integrated together in SIMD lanes, on
  the instruction set ``SPRINGSAT_SIMD`` or the processor picks) on 1 and 2 workers, where
  the build has ``lanes`` (otherwise those rows are skipped and the reason is recorded);
  every lanes row is checked against the run without lanes (bit for bit, and the largest
  difference); dop853 gets lanes rows too (lanes take DOP853 and RKN12 runs);
* the Python loop ``[springsat.simulate(params, s, (0, T), t_eval=[T], ...) for s in
  starts]`` (dop853);
* heyoka (if installed; absolute coordinates, its integrator built once per tolerance, the
  JIT compilation not timed): its scalar ``taylor_adaptive`` loop, its SIMD
  ``taylor_adaptive_batch`` loop (batch of ``recommended_simd_size()``), and
  ``ensemble_propagate_until`` (threads, max_workers=2) over the scalar integrator.

The Dask part: 10 000 runs (10 output points and extremes) on a LocalCluster of 2 worker
processes with 1 thread each against ``simulate_many(workers=2)`` in process, and the
per-task overhead of the cluster measured with trivial chunks (one run of one step): the
latency of one task alone and the time per task of many in flight.

Prints a markdown table and writes ensemble_results.json beside this file. ``--quick``:
100 runs and 1000 on the cluster, a smoke run; results in quick/ (not committed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import springsat as ss
from springsat import _springsat

try:
    import heyoka as hy
except ImportError:  # the script says so and skips heyoka
    hy = None

HERE = Path(__file__).resolve().parent
GM, M1, M2, L, K, R1 = 3.986005e14, 10.0, 10.0, 2.0, 0.001, 7_000_002.0
NOMINAL_DV2 = (0.001, 0.001, 0.0005)
ORBITS = 10
KICK = 1e-3  # m/s, standard deviation of each component of v2's kick
SEED = 12
TARGETS = (1e-6, 1e-8)  # separation error on the nominal run, m
#: springsat's methods in the Monte Carlo: "auto" picks RKN12 without friction (mu = 0 here).
METHODS = ("dop853", "auto")
#: SIMD lane counts tried with simulate_many(lanes=...), each on 1 and 2 workers, for the
#: methods of LANES_METHODS: lanes integrate RKN12 and DOP853 runs of the relative
#: formulation; runs of other methods go alone, as without lanes.
LANES = (4, 8)
LANES_METHODS = ("dop853", "auto")
SPRINGSAT_SWEEP = [1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11, 3e-12, 1e-12]
#: RKN12 (``auto``) meets 1e-6 m at looser tolerances than DOP853: its sweep starts looser.
SWEEPS = {"dop853": SPRINGSAT_SWEEP, "auto": [1e-5, 3e-6, 1e-6, 3e-7, *SPRINGSAT_SWEEP]}
# heyoka integrates absolute coordinates: the rounding of the starting positions leaves a
# floor of about 5e-9 m in the separation (compare.py), reached near tol 1e-17.
HEYOKA_SWEEP = [10.0**-e for e in range(6, 19)]
PARAMS = ss.Params(gm=GM, m1=M1, m2=M2, l=L, k=K, mu=0.0)
EQ = ss.radial(PARAMS, R1)
T_END = ORBITS * 2.0 * math.pi / EQ.omega


def relative_start(dv: np.ndarray) -> ss.RelativeState:
    """The equilibrium with dv added to v2: V moves by (m2/M) dv, d' by -dv."""
    delta = np.zeros(12)
    delta[6:9] = (M2 / (M1 + M2)) * dv
    delta[9:12] = -dv
    return EQ.relative_state().perturbed(delta)


def absolute(rel: ss.RelativeState) -> np.ndarray:
    """[r1, r2, v1, v2]: the nearest doubles of the exact expansion of [R, d, V, d'].

    With m1 = m2 the fractions m_i / M are 1/2, so each r_i = R +- d/2 is one correctly
    rounded addition: the nearest double of the exact value, as reference.py rounds it.
    """
    q = np.asarray(rel.array, dtype=np.float64)
    half = M2 / (M1 + M2)
    return np.concatenate(
        [
            q[0:3] + half * q[3:6],
            q[0:3] - half * q[3:6],
            q[6:9] + half * q[9:12],
            q[6:9] - half * q[9:12],
        ]
    )


def reference_separation() -> np.ndarray:
    data = json.loads((HERE / "reference.json").read_text())
    return np.array([float(x) for x in data["variants"]["A"]["separation"]])


def median_time(f: Callable[[], object], repeats: int) -> tuple[float, list[float]]:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples), samples


# ---------------------------------------------------------------------------------------
# Tolerances at equal separation error


def springsat_error(rtol: float, method: str = "dop853") -> float:
    sol = ss.simulate(
        PARAMS,
        relative_start(np.array(NOMINAL_DV2)),
        (0.0, T_END),
        method=method,
        rtol=rtol,
        t_eval=[T_END],
        max_steps=10_000_000,
    )
    d = final_relative(sol)[3:6]
    return float(np.linalg.norm(d - reference_separation()))


def heyoka_system() -> Any:
    sys.path.insert(0, str(HERE))
    from reference import problem, system_for

    return system_for(problem("A"), float)


def heyoka_error(tol: float) -> float:
    ta = hy.taylor_adaptive(
        heyoka_system(),
        absolute(relative_start(np.array(NOMINAL_DV2))),
        tol=tol,
        compact_mode=False,
    )
    ta.propagate_until(T_END)
    y = np.array(ta.state)
    return float(np.linalg.norm((y[0:3] - y[3:6]) - reference_separation()))


def loosest(sweep: list[float], error: Callable[[float], float], target: float) -> dict:
    tried = []
    for tol in sweep:  # loosest first
        e = error(tol)
        tried.append({"tol": tol, "separation_error": e})
        if e <= target:
            return {"tol": tol, "separation_error": e, "tried": tried}
    raise RuntimeError(f"no tolerance of {sweep} meets {target:g} m: {tried}")


# ---------------------------------------------------------------------------------------
# The Monte Carlo


def lanes_support(method: str, lanes: int) -> str | None:
    """None if this build's simulate_many takes ``lanes=lanes`` with ``method``, else why not."""
    try:
        ss.simulate_many(
            PARAMS, [EQ.relative_state()], (0.0, 1.0), method=method, rtol=1e-6, lanes=lanes
        )
    except TypeError as e:  # a build without the keyword
        return f"simulate_many has no lanes= here ({e})"
    except ValueError as e:  # the keyword, but not for this method or width
        return str(e)
    return None


def many_name(method: str, workers: int, lanes: int | None = None) -> str:
    """The row of simulate_many with ``method`` on ``workers`` (dop853's rows keep the names
    of the runs before "auto" and lanes)."""
    label = "springsat simulate_many" if method == "dop853" else f"springsat {method} simulate_many"
    if lanes is not None:
        label += f"(lanes={lanes})"
    return f"{label}, {workers} worker" + ("s" if workers > 1 else "")


BASELINE = "springsat simulate_many, 2 workers"


def monte_carlo(runs: int, repeats: int) -> dict[str, Any]:
    rng = np.random.default_rng(SEED)
    kicks = rng.normal(0.0, KICK, (runs, 3))
    starts = [relative_start(dv) for dv in kicks]
    absolute_starts = np.array([absolute(s) for s in starts])
    out: dict[str, Any] = {"runs": runs, "levels": [], "lanes_skipped": {}}
    span = (0.0, T_END)
    lanes_ok: dict[tuple[str, int], bool] = {}
    for method in LANES_METHODS:
        for lanes in LANES:
            why = lanes_support(method, lanes)
            lanes_ok[(method, lanes)] = why is None
            if why is not None:
                out["lanes_skipped"][f"{method}, lanes={lanes}"] = why
                print(f"skipped: {method} with lanes={lanes}: {why}", flush=True)
    for target in TARGETS:
        level: dict[str, Any] = {"target_m": target, "methods": {}, "rtol": {}, "lanes": {}}
        cases: dict[str, Callable[[], Any]] = {}
        # (lanes row, the row without lanes it must equal) for the checks below
        pairs: list[tuple[str, str]] = []
        loop_common: dict[str, Any] = {}
        for method in METHODS:
            pick = loosest(SWEEPS[method], lambda r, m=method: springsat_error(r, m), target)
            level["rtol"][method] = pick
            if method == "dop853":  # the key of the runs before "auto"
                level["springsat_rtol"] = pick
            common = {"method": method, "rtol": pick["tol"], "max_steps": 10_000_000}
            if method == "dop853":
                loop_common = common
            for workers in (1, 2):
                cases[many_name(method, workers)] = lambda w=workers, c=common: ss.simulate_many(
                    PARAMS, starts, span, workers=w, **c
                )
            for lanes in LANES:
                if not lanes_ok.get((method, lanes), False):
                    continue
                for workers in (1, 2):
                    name = many_name(method, workers, lanes)
                    cases[name] = lambda w=workers, c=common, n=lanes: ss.simulate_many(
                        PARAMS, starts, span, workers=w, lanes=n, **c
                    )
                    pairs.append((name, many_name(method, workers)))

        def loop(common: dict[str, Any] = loop_common) -> list[Any]:
            return [ss.simulate(PARAMS, s, span, t_eval=[T_END], **common) for s in starts]

        cases["springsat Python loop of simulate"] = loop
        finals: dict[str, np.ndarray] = {}
        if hy is not None:
            hpick = loosest(HEYOKA_SWEEP, heyoka_error, target)
            level["heyoka_tol"] = hpick
            cases.update(heyoka_cases(absolute_starts, hpick["tol"], finals))
        for name in cases:  # warm-up (and the heyoka JIT, outside the timings)
            cases[name]()
        samples: dict[str, list[float]] = {name: [] for name in cases}
        for _ in range(repeats):  # interleaved rounds
            for name, f in cases.items():
                t0 = time.perf_counter()
                f()
                samples[name].append(time.perf_counter() - t0)
        for name, s in samples.items():
            level["methods"][name] = {
                "total_s": statistics.median(s),
                "per_trajectory_us": statistics.median(s) / runs * 1e6,
                "samples_s": s,
            }
        # Checks: the ensemble's finals are the loop's, bit for bit; the lanes' finals are
        # those of the same method without lanes; heyoka's separations agree with
        # springsat's to about the target.
        ens = cases[BASELINE]()
        sols = loop()
        loop_d = np.array([final_relative(sol)[3:6] for sol in sols])
        level["simulate_many_equals_loop"] = bool(
            np.array_equal(ens.relative_final[:, 3:6], loop_d)
        )
        for name, plain in pairs:
            a = np.asarray(cases[name]().relative_final)
            b = np.asarray(cases[plain]().relative_final)
            level["lanes"][name] = {
                "equals": plain,
                "bit_identical": bool(np.array_equal(a, b)),
                "max_separation_difference_m": float(
                    np.linalg.norm(a[:, 3:6] - b[:, 3:6], axis=1).max()
                ),
            }
        for name, y in finals.items():
            level["methods"][name]["max_separation_gap_to_springsat_m"] = float(
                np.linalg.norm((y[:, 0:3] - y[:, 3:6]) - loop_d, axis=1).max()
            )
        out["levels"].append(level)
        print(f"level {target:g} m done", flush=True)
    return out


def final_relative(sol: Any) -> np.ndarray:
    relative = np.asarray(sol.relative)
    return relative[:, -1] if relative.shape[0] == 12 else relative[-1]


def heyoka_cases(
    starts: np.ndarray, tol: float, finals: dict[str, np.ndarray]
) -> dict[str, Callable[[], Any]]:
    system = heyoka_system()
    runs = len(starts)
    scalar = hy.taylor_adaptive(system, starts[0], tol=tol, compact_mode=False)
    width = int(hy.recommended_simd_size())
    batch = hy.taylor_adaptive_batch(
        system, np.repeat(starts[0][:, None], width, axis=1), tol=tol, compact_mode=False
    )

    def scalar_loop() -> None:
        out = np.empty((runs, 12))
        for i in range(runs):
            scalar.state[:] = starts[i]
            scalar.time = 0.0
            outcome = scalar.propagate_until(T_END)[0]
            if outcome != hy.taylor_outcome.time_limit:
                raise RuntimeError(f"heyoka run {i}: {outcome}")
            out[i] = scalar.state
        finals["heyoka scalar loop"] = out

    def batch_loop() -> None:
        out = np.empty((runs, 12))
        for a in range(0, runs, width):
            b = min(a + width, runs)
            block = np.repeat(starts[a : a + 1].T, width, axis=1)
            block[:, : b - a] = starts[a:b].T
            batch.state[:] = block
            batch.set_time(0.0)
            batch.propagate_until(T_END)
            out[a:b] = np.array(batch.state[:, : b - a]).T
        finals[f"heyoka SIMD batch loop (batch {width})"] = out

    def ensemble() -> None:
        def gen(ta: Any, i: int) -> Any:
            ta.state[:] = starts[i]
            ta.time = 0.0
            return ta

        results = hy.ensemble_propagate_until(
            scalar, T_END, runs, gen, algorithm="thread", max_workers=2
        )
        finals["heyoka ensemble_propagate_until (2 threads)"] = np.array(
            [np.array(r[0].state) for r in results]
        )

    return {
        "heyoka scalar loop": scalar_loop,
        f"heyoka SIMD batch loop (batch {width})": batch_loop,
        "heyoka ensemble_propagate_until (2 threads)": ensemble,
    }


def per_run_overhead(runs: int) -> dict[str, Any]:
    """Wall time per run of simulate_many on runs of one rk4 step (about 1 us of work)."""
    starts = [EQ.relative_state()] * runs
    tiny: dict[str, Any] = {"method": "rk4", "dt": 1.0}
    out: dict[str, Any] = {"runs": runs}
    for workers in (1, 2):
        ss.simulate_many(PARAMS, starts, (0.0, 1.0), workers=workers, **tiny)
        total, _ = median_time(
            lambda w=workers: ss.simulate_many(PARAMS, starts, (0.0, 1.0), workers=w, **tiny), 5
        )
        out[f"simulate_many_{workers}_worker_us_per_run"] = total / runs * 1e6
    few = starts[: max(1, runs // 20)]
    total, _ = median_time(lambda: [ss.simulate(PARAMS, s, (0.0, 1.0), **tiny) for s in few], 3)
    out["python_loop_us_per_run"] = total / len(few) * 1e6
    return out


# ---------------------------------------------------------------------------------------
# Dask


def dask_part(runs: int, repeats: int) -> dict[str, Any]:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        return {"skipped": "dask.distributed is not installed (pip install 'springsat[dask]')"}
    rng = np.random.default_rng(SEED + 1)
    starts = [relative_start(dv) for dv in rng.normal(0.0, KICK, (runs, 3))]
    grid = np.linspace(0.0, T_END, 10)
    common = {"method": "dop853", "rtol": 1e-9, "t_eval": grid, "extremes": True}
    span = (0.0, T_END)
    out: dict[str, Any] = {"runs": runs, "points": len(grid), "extremes": True}
    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=40,
    )
    client = Client(cluster)
    try:
        client.run(lambda: __import__("springsat"))
        chunk = math.ceil(runs / 8)
        cases: dict[str, Callable[[], Any]] = {
            "threads: simulate_many(workers=2)": lambda: ss.simulate_many(
                PARAMS, starts, span, workers=2, **common
            ),
            f"Dask LocalCluster 2 x 1 thread, chunks of {chunk}": lambda: ss.simulate_many(
                PARAMS, starts, span, client=client, chunk_size=chunk, workers=1, **common
            ),
        }
        for f in cases.values():
            f()
        samples: dict[str, list[float]] = {name: [] for name in cases}
        for _ in range(repeats):
            for name, f in cases.items():
                t0 = time.perf_counter()
                f()
                samples[name].append(time.perf_counter() - t0)
        out["cases"] = {
            name: {"total_s": statistics.median(s), "samples_s": s} for name, s in samples.items()
        }
        names = list(cases)
        out["ratio_dask_to_threads"] = (
            out["cases"][names[1]]["total_s"] / out["cases"][names[0]]["total_s"]
        )
        same = ss.simulate_many(PARAMS, starts, span, client=client, chunk_size=chunk, **common)
        here = ss.simulate_many(PARAMS, starts, span, workers=2, **common)
        out["dask_equals_threads"] = bool(
            np.array_equal(same.y, here.y, equal_nan=True)
            and all(np.array_equal(same.extremes[q], here.extremes[q]) for q in here.extremes)
        )
        out["overhead"] = task_overhead(client)
    finally:
        client.close()
        cluster.close()
    return out


def task_overhead(client: Any) -> dict[str, Any]:
    """Per-task cost of the cluster: chunks of one run of one rk4 step (about 1 us of work)."""
    start = EQ.relative_state()
    tiny = {"method": "rk4", "dt": 1.0}

    def one_task() -> None:
        ss.simulate_many(PARAMS, [start], (0.0, 1.0), client=client, chunk_size=1, **tiny)

    one_task()
    latency, _ = median_time(one_task, 30)
    tasks = 400
    many = [start] * tasks

    def many_tasks() -> None:
        ss.simulate_many(PARAMS, many, (0.0, 1.0), client=client, chunk_size=1, **tiny)

    many_tasks()
    total, _ = median_time(many_tasks, 3)

    # Dask alone: the same round trips with a trivial task (abs of a number).
    def raw_one() -> None:
        client.submit(abs, -1.0, pure=False).result()

    def raw_many() -> None:
        client.gather([client.submit(abs, -float(i), pure=False) for i in range(tasks)])

    raw_one()
    raw_latency, _ = median_time(raw_one, 30)
    raw_many()
    raw_total, _ = median_time(raw_many, 3)
    # The chunk runner alone, in process, on the same one-run chunk.
    call, _ = median_time(
        lambda: _springsat._simulate_chunk([PARAMS], [start], (0.0, 1.0), workers=1, **tiny), 30
    )
    return {
        "latency_one_task_ms": latency * 1e3,
        "tasks_in_flight": tasks,
        "wall_per_task_in_flight_ms": total / tasks * 1e3,
        "tasks_per_second": tasks / total,
        "dask_alone_latency_ms": raw_latency * 1e3,
        "dask_alone_wall_per_task_in_flight_ms": raw_total / tasks * 1e3,
        "chunk_runner_call_one_run_in_process_ms": call * 1e3,
    }


# ---------------------------------------------------------------------------------------
# Report


def markdown(results: dict[str, Any]) -> str:
    lines = []
    mc = results["monte_carlo"]
    lines.append(
        f"### Monte Carlo, {mc['runs']} runs of variant A (v2 kicked by N(0, 1 mm/s) per "
        f"axis, {ORBITS} orbits)\n"
    )
    for level in mc["levels"]:
        picks = level.get("rtol", {"dop853": level["springsat_rtol"]})
        head = (
            f"Separation error {level['target_m']:g} m on the nominal run: springsat "
            + ", ".join(
                f"{m} rtol {p['tol']:g} ({p['separation_error']:.2e} m)" for m, p in picks.items()
            )
        )
        if "heyoka_tol" in level:
            h = level["heyoka_tol"]
            head += f", heyoka tol {h['tol']:g} ({h['separation_error']:.2e} m)"
        lines.append(
            head + f"; simulate_many == loop bit for bit: {level['simulate_many_equals_loop']}.\n"
        )
        lines.append("| method | total | per trajectory | vs simulate_many 2 workers (dop853) |")
        lines.append("|---|---|---|---|")
        best = level["methods"][BASELINE]["per_trajectory_us"]
        for name, m in level["methods"].items():
            gap = m.get("max_separation_gap_to_springsat_m")
            note = f" (max sep. gap to springsat {gap:.1e} m)" if gap is not None else ""
            lines.append(
                f"| {name}{note} | {m['total_s'] * 1e3:.1f} ms | "
                f"{m['per_trajectory_us']:.1f} us | {m['per_trajectory_us'] / best:.2f}x |"
            )
        lines.append("")
        for name, c in level.get("lanes", {}).items():
            lines.append(
                f"- {name} against {c['equals']}: bit for bit {c['bit_identical']}, largest "
                f"separation difference {c['max_separation_difference_m']:.1e} m"
            )
        if level.get("lanes"):
            lines.append("")
    for what, why in mc.get("lanes_skipped", {}).items():
        lines.append(f"- skipped: {what}: {why}")
    if mc.get("lanes_skipped"):
        lines.append("")
    o = results["per_run_overhead"]
    lines.append(
        f"Runs of one rk4 step (N = {o['runs']}, no output grid): simulate_many "
        f"{o['simulate_many_1_worker_us_per_run']:.2f} us per run with 1 worker, "
        f"{o['simulate_many_2_worker_us_per_run']:.2f} us with 2; the Python loop of "
        f"simulate {o['python_loop_us_per_run']:.2f} us per run.\n"
    )
    if results["heyoka"] is None:
        lines.append("heyoka is not installed here: its rows are skipped.\n")
    d = results["dask"]
    if "skipped" in d:
        lines.append(f"Dask: skipped, {d['skipped']}.")
    else:
        lines.append(
            f"### Dask LocalCluster against threads: {d['runs']} runs, {d['points']} output "
            "points and extremes\n"
        )
        lines.append("| how | total |")
        lines.append("|---|---|")
        for name, c in d["cases"].items():
            lines.append(f"| {name} | {c['total_s']:.3f} s |")
        o = d["overhead"]
        lines.append(
            f"\nDask / threads: {d['ratio_dask_to_threads']:.2f}x (target <= 1.5x); results "
            f"equal bit for bit: {d['dask_equals_threads']}. Per-task overhead: "
            f"{o['latency_one_task_ms']:.2f} ms for one task alone (submit to result), "
            f"{o['wall_per_task_in_flight_ms']:.2f} ms of wall time per task with "
            f"{o['tasks_in_flight']} in flight ({o['tasks_per_second']:.0f} tasks/s). Of "
            f"which Dask alone (a trivial task): {o['dask_alone_latency_ms']:.2f} ms alone, "
            f"{o['dask_alone_wall_per_task_in_flight_ms']:.2f} ms per task in flight; the "
            f"chunk runner's own call on a one-run chunk, in process: "
            f"{o['chunk_runner_call_one_run_in_process_ms']:.2f} ms."
        )
    return "\n".join(lines) + "\n"


def simd(name: str) -> Any:
    """The lanes' instruction set (or those available), where the build has lanes."""
    f = getattr(_springsat, name, None)
    return None if f is None else f()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run (100 runs)")
    parser.add_argument("--repeats", type=int, default=None, help="timing rounds")
    parser.add_argument("--output", type=Path, default=None, help="directory of the outputs")
    args = parser.parse_args()
    runs, dask_runs = (100, 1000) if args.quick else (1000, 10_000)
    repeats = args.repeats or (2 if args.quick else 5)
    output = args.output or (HERE / "quick" if args.quick else HERE)
    if hy is None:
        print("heyoka is not installed (pip install heyoka): its methods are skipped")
    started = time.perf_counter()
    results: dict[str, Any] = {
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "springsat": ss.__version__,
            "simd_path": simd("_simd_path"),
            "simd_paths": simd("_simd_paths"),
        },
        "heyoka": None if hy is None else hy.__version__,
        "load_average_start": os.getloadavg()[0],
    }
    results["monte_carlo"] = monte_carlo(runs, repeats)
    results["per_run_overhead"] = per_run_overhead(10_000 if args.quick else 100_000)
    results["dask"] = dask_part(dask_runs, max(2, repeats - 3))
    results["load_average_end"] = os.getloadavg()[0]
    results["run_seconds"] = time.perf_counter() - started
    output.mkdir(parents=True, exist_ok=True)
    name = "ensemble_results.json"
    (output / name).write_text(json.dumps(results, indent=1) + "\n")
    print()
    print(
        f"load average {results['load_average_start']:.2f} at start, "
        f"{results['load_average_end']:.2f} at end; {results['run_seconds']:.0f} s in all\n"
    )
    if results["machine"]["simd_path"] is not None:
        print(
            f"lanes on {results['machine']['simd_path']} "
            f"(available: {results['machine']['simd_paths']})\n"
        )
    print(markdown(results))
    print(f"wrote {output / name}")


if __name__ == "__main__":
    main()
