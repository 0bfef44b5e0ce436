"""Work-precision comparison of springsat, scipy and heyoka on the benchmark problem.

For each variant (A: k = 0.001, mu = 0; B: k = 0.001, mu = 0.01; C: k = 0.07, mu = 0) and a
sweep of tolerances (or steps, for rk4), every method integrates 10 orbital periods from the
same initial doubles (see reference.py) and is scored at the end against the real128
reference (reference.json): separation error |d - d_ref| (the main metric), position error
|r1 - r1_ref| and, for mu = 0, relative energy error |E - E_ref| / |E_ref| (the energy of
each final state evaluated exactly from its doubles).

Timings are medians (time.perf_counter) of repeated runs, taken in interleaved rounds: every
configuration of a variant is run a few times per round, round after round, so that a change
of the machine's load is spread over all methods instead of biasing one.

What is timed:

* springsat: ``springsat.simulate(params, relative_state, (0, T), method=..., rtol=tol,
  t_eval=[T])`` from Python, call overhead included; the default relative formulation, and
  springsat is given the relative initial state (equilibrium + perturbation), so the digits
  of its separation are not lost at the input.
* scipy: ``solve_ivp(rhs, (0, T), y0, method=..., rtol=tol, atol=tol, t_eval=[T])`` with a
  vectorised numpy right-hand side of eq. (4) on the 12-vector [r1, r2, v1, v2].
* heyoka (double): the integrator is built once per tolerance (its JIT compilation, reported
  apart, is not timed); a run resets the state and time and calls propagate_until(T).
  Scalar (taylor_adaptive, compact_mode=False) and batch (taylor_adaptive_batch, 4 copies of
  the same start in one SIMD batch; the time reported is per trajectory, total / 4).

Writes results.json, results.md (the work-precision tables and the speed targets) and
work_precision.png beside this file. ``--quick`` is a smoke run of about ten seconds, which
writes them to quick/ beside this file instead (not committed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any

import heyoka as hy
import numpy as np
import scipy
from scipy.integrate import solve_ivp

import springsat as ss

from reference import (
    VARIANTS,
    Problem,
    absolute_real128,
    energy_decimal,
    load,
    problem,
    system_for,
)

HERE = Path(__file__).resolve().parent
BATCH = 4
M_RED = 5.0  # reduced mass m1 m2 / (m1 + m2) of the benchmark, kg

# Tolerance sweeps (rtol for springsat and scipy, tol for heyoka) and rk4 step counts.
FULL = {
    "springsat dopri5": [10.0**-e for e in range(5, 16)],
    "springsat dop853": [10.0**-e for e in range(5, 16)] + [3e-16],
    "springsat rkn12": [10.0**-e for e in range(4, 16)],
    "scipy RK45": [1e-5, 1e-6, 1e-7, 1e-8],
    "scipy DOP853": [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12],
    "heyoka scalar": [10.0**-e for e in range(5, 19)],
    "heyoka batch": [10.0**-e for e in range(5, 19)],
    "springsat dop853 inertial": [10.0**-e for e in range(6, 16)],
}
QUICK = {
    "springsat dopri5": [1e-6, 1e-9, 1e-12],
    "springsat dop853": [1e-6, 1e-10, 1e-14],
    "springsat rkn12": [1e-6, 1e-10, 1e-14],
    "scipy RK45": [1e-5],
    "scipy DOP853": [1e-6],
    "heyoka scalar": [1e-6, 1e-10, 1e-15],
    "heyoka batch": [1e-6, 1e-15],
    "springsat dop853 inertial": [1e-10],
}
# rk4: number of fixed steps over the 10 orbits, per variant (the spring's period is
# about 440 s for k = 0.001 and 53 s for k = 0.07; the orbit's 5830 s).
RK4_STEPS_FULL = {
    "A": [500, 1000, 2000, 4000, 8000, 16000],
    "B": [500, 1000, 2000, 4000, 8000, 16000],
    "C": [4000, 8000, 16000, 32000, 64000],
}
RK4_STEPS_QUICK = {"A": [2000], "B": [2000], "C": [16000]}
# stormer: w dt, the step times the spring's rate sqrt(k / m_red), at order STORMER_ORDER
# (stable up to w dt = 0.2-0.24); not for B, whose friction it cannot integrate.
STORMER_ORDER = 10
STORMER_STEPS_FULL = [0.24, 0.22, 0.2, 0.18, 0.16, 0.14, 0.12, 0.1, 0.09, 0.08, 0.07]
STORMER_STEPS_QUICK = [0.2, 0.1]

METHOD_ORDER = [
    "springsat dopri5",
    "springsat dop853",
    "springsat rkn12",
    "springsat rk4",
    "springsat stormer",
    "springsat dop853 inertial",
    "scipy RK45",
    "scipy DOP853",
    "heyoka scalar",
    "heyoka batch",
]


@dataclass
class Config:
    """One method at one setting on one variant, with its runner and its measurements."""

    method: str
    setting: float  # tolerance, the number of steps for rk4, or w dt for stormer
    run: Callable[[], np.ndarray]  # returns the final state (12,): relative or absolute
    relative: bool  # whether run() returns [R, d, V, d'] rather than [r1, r2, v1, v2]
    info: dict[str, Any] = field(default_factory=dict)
    samples: list[float] = field(default_factory=list)
    per_round: int = 1
    per_trajectory: int = 1  # the run integrates this many trajectories at once


# ---------------------------------------------------------------------------------------
# The methods


def springsat_config(
    prob: Problem, method: str, setting: float, formulation: str = "relative"
) -> Config:
    relative = formulation == "relative"
    y0: Any = ss.RelativeState(prob.relative0) if relative else prob.absolute0.copy()
    span = (0.0, prob.t_end)
    t_eval = np.array([prob.t_end])
    if method == "rk4":
        steps = int(setting)
        kwargs: dict[str, Any] = {"method": "rk4", "dt": prob.t_end / steps}
        kwargs["max_steps"] = steps + 10
    elif method == "stormer":
        dt = setting / math.sqrt(prob.k / M_RED)
        kwargs = {"method": "stormer", "dt": dt, "order": STORMER_ORDER}
        kwargs["max_steps"] = int(prob.t_end / dt) + 10
    else:
        kwargs = {"method": method, "rtol": setting, "max_steps": 10_000_000}
    kwargs["formulation"] = formulation
    info: dict[str, Any] = {}

    def run() -> np.ndarray:
        sol = ss.simulate(prob.params, y0, span, t_eval=t_eval, **kwargs)
        if not sol.success:
            raise RuntimeError(f"springsat {method} {setting:g}: {sol.message}")
        info["nfev"] = sol.nfev
        info["steps"] = sol.naccepted + sol.nrejected
        info["rejected"] = sol.nrejected
        return np.array(sol.relative[:, -1] if relative else sol.y[:, -1])

    label = f"springsat {method}" + ("" if relative else f" {formulation}")
    return Config(label, setting, run, relative, info)


def numpy_rhs(prob: Problem) -> Callable[[float, np.ndarray], np.ndarray]:
    """Eq. (4) as a scipy user writes it: vectorised numpy on the 12-vector."""
    p = prob.params
    gm, m1, m2, k, l, mu = p.gm, p.m1, p.m2, p.k, p.l, p.mu

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        r1, r2, v1, v2 = y[0:3], y[3:6], y[6:9], y[9:12]
        d = r1 - r2
        rho = np.sqrt(d @ d)
        f = -k * (1.0 - l / rho) - mu * (d @ (v1 - v2)) / rho**2
        a1 = -gm * r1 / np.linalg.norm(r1) ** 3 + (f / m1) * d
        a2 = -gm * r2 / np.linalg.norm(r2) ** 3 - (f / m2) * d
        return np.concatenate((v1, v2, a1, a2))

    return rhs


def scipy_config(prob: Problem, method: str, tol: float) -> Config:
    rhs = numpy_rhs(prob)
    y0 = prob.absolute0.copy()
    t_eval = np.array([prob.t_end])
    info: dict[str, Any] = {}

    def run() -> np.ndarray:
        sol = solve_ivp(
            rhs, (0.0, prob.t_end), y0, method=method, rtol=tol, atol=tol, t_eval=t_eval
        )
        if not sol.success:
            raise RuntimeError(f"scipy {method} {tol:g}: {sol.message}")
        info["nfev"] = int(sol.nfev)
        return np.array(sol.y[:, -1])

    return Config(f"scipy {method}", tol, run, False, info)


def heyoka_config(prob: Problem, batch: bool, tol: float) -> Config:
    sys_ = system_for(prob, float)
    info: dict[str, Any] = {}
    t0 = time.perf_counter()
    if batch:
        y0 = np.repeat(prob.absolute0[:, None], BATCH, axis=1)
        ta = hy.taylor_adaptive_batch(sys_, y0, tol=tol, compact_mode=False)
    else:
        y0 = prob.absolute0.copy()
        ta = hy.taylor_adaptive(sys_, y0, tol=tol, compact_mode=False)
    info["compile_s"] = time.perf_counter() - t0
    info["order"] = int(ta.order)

    def run() -> np.ndarray:
        ta.state[:] = y0
        if batch:
            ta.set_time(0.0)
            ta.propagate_until(prob.t_end)
            outcomes = [res[0] for res in ta.propagate_res]
            if any(o != hy.taylor_outcome.time_limit for o in outcomes):
                raise RuntimeError(f"heyoka batch {tol:g}: {outcomes}")
            return np.array(ta.state[:, 0])
        ta.time = 0.0
        outcome, _, _, nsteps, _, _ = ta.propagate_until(prob.t_end)
        if outcome != hy.taylor_outcome.time_limit:
            raise RuntimeError(f"heyoka {tol:g}: {outcome}")
        info["steps"] = int(nsteps)
        return np.array(ta.state)

    config = Config("heyoka batch" if batch else "heyoka scalar", tol, run, False, info)
    config.per_trajectory = BATCH if batch else 1
    return config


def configs_for(prob: Problem, quick: bool) -> list[Config]:
    sweep = QUICK if quick else FULL
    rk4 = (RK4_STEPS_QUICK if quick else RK4_STEPS_FULL)[prob.name]
    out = [springsat_config(prob, "dopri5", t) for t in sweep["springsat dopri5"]]
    out += [springsat_config(prob, "dop853", t) for t in sweep["springsat dop853"]]
    out += [springsat_config(prob, "rk4", n) for n in rk4]
    if prob.mu == 0.0:
        # RKN12 (like Störmer's method) needs accelerations that do not depend on velocities.
        out += [springsat_config(prob, "rkn12", t) for t in sweep["springsat rkn12"]]
        stormer = STORMER_STEPS_QUICK if quick else STORMER_STEPS_FULL
        out += [springsat_config(prob, "stormer", w_dt) for w_dt in stormer]
    out += [
        springsat_config(prob, "dop853", t, "inertial") for t in sweep["springsat dop853 inertial"]
    ]
    out += [scipy_config(prob, "RK45", t) for t in sweep["scipy RK45"]]
    out += [scipy_config(prob, "DOP853", t) for t in sweep["scipy DOP853"]]
    out += [heyoka_config(prob, False, t) for t in sweep["heyoka scalar"]]
    out += [heyoka_config(prob, True, t) for t in sweep["heyoka batch"]]
    return out


# ---------------------------------------------------------------------------------------
# Errors against the reference


def real128_array(strings: list[str]) -> np.ndarray:
    return np.array([hy.real128(s) for s in strings], dtype=hy.real128)


def norm128(x: np.ndarray) -> float:
    return float(np.sqrt(np.dot(x, x)))


def errors(prob: Problem, ref: dict[str, Any], final: np.ndarray, relative: bool) -> dict:
    """Separation, position and (mu = 0) relative energy errors of a final state."""
    if relative:
        absolute = absolute_real128(final)  # exact expansion of R, d, V, d'
        d = np.asarray(final[3:6], dtype=np.float64).astype(hy.real128)
    else:
        absolute = np.asarray(final, dtype=np.float64).astype(hy.real128)
        d = absolute[0:3] - absolute[3:6]  # exact (Sterbenz) for these doubles
    out = {
        "separation_error": norm128(d - real128_array(ref["separation"])),
        "position_error": norm128(absolute[0:3] - real128_array(ref["r1"])),
    }
    if "energy" in ref:
        e_ref = Decimal(ref["energy"])
        out["energy_error"] = float(abs((energy_decimal(prob.params, absolute) - e_ref) / e_ref))
    return out


# ---------------------------------------------------------------------------------------
# Timing


def load_average() -> float:
    return os.getloadavg()[0]


def measure(configs: list[Config], rounds: int, round_budget: float, max_total: float) -> None:
    """Median timings in interleaved rounds (a warm-up run calibrates each config).

    A configuration whose run fails (springsat reports, for example, that the absolute
    formulation at a loose tolerance let the separation pass through zero) is reported and
    dropped from ``configs``: a failed run has no error to plot.
    """
    for c in list(configs):
        t0 = time.perf_counter()
        try:
            c.run()
        except RuntimeError as failure:
            print(f"dropped: {failure}")
            configs.remove(c)
            continue
        first = time.perf_counter() - t0
        # Repeats per round such that one round of this config costs about round_budget,
        # and all rounds together at most max_total (but at least one run per round).
        c.per_round = max(1, min(200, int(round_budget / max(first, 1e-7))))
        if first * rounds > max_total:
            c.per_round = 0  # long runs: a sample in the first rounds only
            c.info["rounds"] = max(1, int(max_total / first))
    for r in range(rounds):
        for c in configs:
            n = c.per_round or (1 if r < c.info["rounds"] else 0)
            for _ in range(n):
                t0 = time.perf_counter()
                c.run()
                c.samples.append(time.perf_counter() - t0)


def call_overhead(repeats: int) -> dict[str, Any]:
    """Wall time of tiny springsat calls (one step): median over batches of 100 calls."""
    prob = problem("A")
    p = prob.params
    rel = ss.RelativeState(prob.relative0)
    one = np.array([1.0])
    calls: dict[str, Callable[[], object]] = {
        "simulate rk4, one step (dt = 1 s), every step output": lambda: ss.simulate(
            p, rel, (0.0, 1.0), method="rk4", dt=1.0
        ),
        "simulate rk4, one step, t_eval=[1]": lambda: ss.simulate(
            p, rel, (0.0, 1.0), method="rk4", dt=1.0, t_eval=one
        ),
        "simulate dopri5, one step (first_step = span = 1 s)": lambda: ss.simulate(
            p, rel, (0.0, 1.0), method="dopri5", first_step=1.0, rtol=1e-3
        ),
        "simulate rk4, one step, absolute y0 array": lambda: ss.simulate(
            p, prob.absolute0, (0.0, 1.0), method="rk4", dt=1.0
        ),
        "energy(params, y) (a trivial call, for scale)": lambda: ss.energy(p, prob.absolute0),
    }
    out: dict[str, Any] = {}
    batch = 100
    rounds = 5
    per_call: dict[str, list[float]] = {name: [] for name in calls}
    for f in calls.values():
        for _ in range(batch):
            f()
    # Interleaved rounds over the kinds of call, so that a transient hits all of them.
    for _ in range(rounds):
        for name, f in calls.items():
            for _ in range(max(1, repeats // (batch * rounds))):
                t0 = time.perf_counter()
                for _ in range(batch):
                    f()
                per_call[name].append((time.perf_counter() - t0) / batch)
    for name, samples in per_call.items():
        out[name] = {"median_us": statistics.median(samples) * 1e6, "calls": batch * len(samples)}
    sol = ss.simulate(p, rel, (0.0, 1.0), method="rk4", dt=1.0)
    out["steps_of_the_tiny_call"] = sol.naccepted
    return out


def scaling(quick: bool) -> dict[str, Any]:
    """How springsat's cost grows with the span, the tolerance and the stiffness (variant A).

    Steps and RHS evaluations are exact counts; times are medians. Against the span: dop853
    at rtol 1e-10 over 1 to 40 orbits. Against the stiffness: dop853 at rtol 1e-10 and
    heyoka at tol 1e-15 (both from the radial equilibrium for that k, + the perturbation),
    10 orbits. The tolerance dependence is read off the main sweep (``order_fits``).
    """
    out: dict[str, Any] = {"span": [], "stiffness": []}
    spans = [1, 10] if quick else [1, 2, 5, 10, 20, 40]
    for orbits in spans:
        prob = problem("A", orbits=orbits)
        c = springsat_config(prob, "dop853", 1e-10)
        c.run()
        t = median_of(c.run, 0.05 if quick else 0.3)
        out["span"].append({"orbits": orbits, "time_s": t, **c.info})
    ks = [1e-3, 7e-2] if quick else [2e-4, 1e-3, 1e-2, 7e-2, 1.0, 10.0]
    for k in ks:
        prob = problem("A", k=k)
        row: dict[str, Any] = {"k": k}
        for label, c in (
            ("dop853", springsat_config(prob, "dop853", 1e-10)),
            ("dopri5", springsat_config(prob, "dopri5", 1e-10)),
            ("heyoka", heyoka_config(prob, False, 1e-15)),
        ):
            c.run()
            row[label] = {"time_s": median_of(c.run, 0.05 if quick else 0.3), **c.info}
        out["stiffness"].append(row)
    return out


def median_of(f: Callable[[], object], budget: float) -> float:
    samples: list[float] = []
    start = time.perf_counter()
    while len(samples) < 3 or (time.perf_counter() - start < budget and len(samples) < 200):
        t0 = time.perf_counter()
        f()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def order_fits(results: dict[str, Any]) -> dict[str, Any]:
    """Slope of log(RHS evaluations) against log(rtol) for springsat, per variant.

    A method of order p needs about rtol^(-1/p) steps: the slope is -1/p.
    """
    out: dict[str, Any] = {}
    for name, variant in results["variants"].items():
        for method in ("springsat dopri5", "springsat dop853"):
            rows = [r for r in variant["rows"] if r["method"] == method and r["setting"] >= 1e-14]
            x = np.log10([r["setting"] for r in rows])
            y = np.log10([r["nfev"] for r in rows])
            slope = float(np.polyfit(x, y, 1)[0]) if len(rows) > 1 else float("nan")
            out[f"{name} {method}"] = {"slope": slope, "order_estimate": -1.0 / slope}
    return out


# ---------------------------------------------------------------------------------------
# Work-precision curves and the targets


def front(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The Pareto front of (error, time): by increasing time, each more accurate than the last."""
    out: list[tuple[float, float]] = []
    for err, t in sorted(points, key=lambda q: (q[1], q[0])):
        if err > 0 and (not out or err < out[-1][0]):
            out.append((err, t))
    return out


def time_at(points: list[tuple[float, float]], target: float) -> dict[str, Any]:
    """Time to reach `target` error, log-log interpolation on the front of (error, time).

    ``kind``: "interpolated"; "bounded" when even the cheapest point is more accurate than
    the target (its time is then an upper bound); "unreachable" when no point reaches it.
    """
    f = front(points)
    if not f or f[-1][0] > target:
        best = f[-1] if f else (None, None)
        return {"time": None, "kind": "unreachable", "best_error": best[0], "best_time": best[1]}
    if f[0][0] <= target:
        return {"time": f[0][1], "kind": "bounded", "best_error": f[-1][0]}
    for (e0, t0), (e1, t1) in zip(f, f[1:]):
        if e1 <= target <= e0:
            w = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            t = math.exp(math.log(t0) + w * (math.log(t1) - math.log(t0)))
            return {"time": t, "kind": "interpolated", "best_error": f[-1][0]}
    raise AssertionError("unreachable")


def curves(results: dict[str, Any]) -> dict[str, list[tuple[float, float]]]:
    pts: dict[str, list[tuple[float, float]]] = {}
    for row in results["rows"]:
        pts.setdefault(row["method"], []).append((row["separation_error"], row["time_s"]))
    # The best a springsat user gets from the default (relative) formulation, any method.
    pts["springsat best"] = (
        pts.get("springsat dopri5", [])
        + pts.get("springsat dop853", [])
        + pts.get("springsat rkn12", [])
        + pts.get("springsat rk4", [])
        + pts.get("springsat stormer", [])
    )
    # What a user who asks for an accuracy gets: the error-controlled methods only.
    pts["springsat error-controlled"] = (
        pts.get("springsat dopri5", [])
        + pts.get("springsat dop853", [])
        + pts.get("springsat rkn12", [])
    )
    return pts


#: The methods of the per-method table (time to a separation error, against heyoka's and
#: scipy's): the error-controlled ones first, then the fixed-step ones (a step to tune), then
#: the others.
BY_METHOD = [
    "springsat error-controlled",
    "springsat rkn12",
    "springsat dop853",
    "springsat dopri5",
    "springsat stormer",
    "springsat rk4",
    "springsat dop853 inertial",
    "heyoka scalar",
    "heyoka batch",
    "scipy DOP853",
    "scipy RK45",
]
#: The fixed-step methods: their step (rk4's count, Störmer's w dt) is tuned by trial.
FIXED_STEP = ("springsat stormer", "springsat rk4")
BY_METHOD_ERRORS = (1e-6, 1e-8, 1e-11)


def by_method(variant: dict[str, Any]) -> dict[str, Any]:
    """Each method's time to each separation error of BY_METHOD_ERRORS, with its ratio to
    heyoka scalar's time and its speed-up over scipy DOP853 (scipy's time over its own).

    None where the method never reaches the error. Where heyoka or scipy never reaches it,
    the ratio is taken against their most accurate run and flagged ``*_bound``: heyoka's
    ratio is then an upper bound, scipy's speed-up a lower bound.
    """
    pts = curves(variant)
    out: dict[str, Any] = {}
    for e in BY_METHOD_ERRORS:
        peers = {
            "heyoka": time_at(pts.get("heyoka scalar", []), e),
            "scipy": time_at(pts.get("scipy DOP853", []), e),
        }
        row: dict[str, Any] = {}
        for method in BY_METHOD:
            if not pts.get(method):
                continue
            x = time_at(pts[method], e)
            entry: dict[str, Any] = {**x}
            for peer, y in peers.items():
                t_peer, bound = y["time"], False
                if t_peer is None and y.get("best_time"):
                    t_peer, bound = y["best_time"], True
                ratio = None
                if x["time"] is not None and t_peer is not None:
                    ratio = x["time"] / t_peer if peer == "heyoka" else t_peer / x["time"]
                key = "ratio_to_heyoka" if peer == "heyoka" else "speedup_over_scipy"
                entry[key] = ratio
                entry[key + "_bound"] = bound
            row[method] = entry
        out[f"{e:g}"] = row
    return out


def ratio_of(ours: dict[str, Any], theirs: dict[str, Any], goal: float, speedup: bool) -> dict:
    """springsat's time over the other's (or the other's over springsat's for a speed-up).

    When the other method never reaches the error but springsat does, the ratio is taken
    against the other's most accurate run, which is still less accurate: the other would
    need more than that time, so the time ratio is an upper bound (a speed-up, a lower
    bound), and ``met`` is None (not applicable).
    """
    out: dict[str, Any] = {"springsat_s": ours, "other_s": theirs, "goal": goal}
    a, b = ours["time"], theirs["time"]
    if a is not None and b is None and theirs.get("best_time"):
        b = theirs["best_time"]
        out["against"] = "the other's most accurate run (it never reaches this error)"
        met = None
    else:
        met = False
    if a is None or b is None:
        out["ratio"] = None
        out["met"] = False
        return out
    ratio = b / a if speedup else a / b
    out["ratio"] = ratio
    if met is None:
        out["met"] = None
    else:
        out["met"] = ratio >= goal if speedup else ratio <= goal
    return out


def targets(variant: dict[str, Any], overhead_us: float) -> dict[str, Any]:
    pts = curves(variant)
    out: dict[str, Any] = {}
    for e in (1e-6, 1e-8):
        ours = time_at(pts["springsat best"], e)
        out[f"vs_heyoka_{e:g}"] = ratio_of(
            ours, time_at(pts.get("heyoka scalar", []), e), 0.5, False
        )
    ours = time_at(pts["springsat best"], 1e-11)
    out["1e-11_vs_heyoka_1e-8"] = ratio_of(
        ours, time_at(pts.get("heyoka scalar", []), 1e-8), 2.0, False
    )
    out["vs_scipy_DOP853"] = {
        f"{e:g}": ratio_of(
            time_at(pts["springsat best"], e), time_at(pts.get("scipy DOP853", []), e), 1000.0, True
        )
        for e in (1e-6, 1e-8)
    }
    out["call_overhead_us"] = {"value": overhead_us, "target": 10.0, "met": overhead_us < 10.0}
    return out


# ---------------------------------------------------------------------------------------
# Output


def fmt_time(t: float | None) -> str:
    if t is None:
        return "-"
    if t < 1e-3:
        return f"{t * 1e6:.0f} us"
    if t < 1.0:
        return f"{t * 1e3:.3g} ms"
    return f"{t:.3g} s"


def setting_text(method: str, setting: float) -> str:
    if method.endswith("rk4"):
        return f"{int(setting)} steps"
    if method.endswith("stormer"):
        return f"w dt = {setting:g}"
    return f"{setting:.0e}"


def markdown(results: dict[str, Any]) -> str:
    lines: list[str] = []
    for name, variant in results["variants"].items():
        v = VARIANTS[name]
        lines.append(f"### Variant {name}: k = {v['k']:g}, mu = {v['mu']:g}")
        lines.append("")
        lines.append(
            "| method | tol / steps | time (median) | runs | separation error (m) "
            "| position error (m) | energy error (rel.) | RHS evals / steps |"
        )
        lines.append("|---|---|---|---|---|---|---|---|")
        for row in variant["rows"]:
            energy = row.get("energy_error")
            work = row.get("nfev", row.get("steps", ""))
            if "steps" in row and "nfev" in row:
                work = f"{row['nfev']} / {row['steps']}"
            elif "steps" in row:
                work = f"- / {row['steps']}"
            lines.append(
                f"| {row['method']} | {setting_text(row['method'], row['setting'])} "
                f"| {fmt_time(row['time_s'])} | {row['runs']} "
                f"| {row['separation_error']:.2e} | {row['position_error']:.2e} "
                f"| {'-' if energy is None else f'{energy:.1e}'} | {work} |"
            )
        lines.append("")
    lines.append("### Speed targets (ratios from this run)")
    lines.append("")
    lines.append("| variant | target | springsat | other | ratio | goal | met |")
    lines.append("|---|---|---|---|---|---|---|")
    for name, variant in results["variants"].items():
        t = variant["targets"]
        for e in ("1e-06", "1e-08"):
            lines.append(
                target_row(
                    name,
                    f"time to separation error {e} m vs heyoka scalar",
                    t[f"vs_heyoka_{e}"],
                    "<= 0.5x",
                )
            )
        lines.append(
            target_row(
                name,
                "separation error 1e-11 m: its time vs heyoka's time for 1e-8 m",
                t["1e-11_vs_heyoka_1e-8"],
                "<= 2x",
            )
        )
        for e, x in t["vs_scipy_DOP853"].items():
            lines.append(
                target_row(
                    name, f"speed-up over scipy DOP853 at separation error {e} m", x, ">= 1000x"
                )
            )
    o = results["call_overhead"]
    tiny = o["simulate rk4, one step (dt = 1 s), every step output"]["median_us"]
    by_method_lines = by_method_markdown(results)
    lines.append(
        f"| all | call overhead of a tiny simulate (one rk4 step) | {tiny:.2f} us | | "
        f"| < 10 us | {yes(tiny < 10.0)} |"
    )
    lines.append("")
    lines += by_method_lines
    lines.append("")
    if "scaling" in results:
        lines += scaling_markdown(results)
    lines.append("### Call overhead (median per call)")
    lines.append("")
    lines.append("| call | median | calls |")
    lines.append("|---|---|---|")
    for name, x in o.items():
        if isinstance(x, dict):
            lines.append(f"| {name} | {x['median_us']:.2f} us | {x['calls']} |")
    lines.append("")
    return "\n".join(lines)


def by_method_markdown(results: dict[str, Any]) -> list[str]:
    """Two tables: each method's time to an error with its ratio to heyoka scalar, and with
    its speed-up over scipy DOP853 (rows: variant and error; fixed-step methods marked)."""
    present = [
        m
        for m in BY_METHOD
        if any(m in row for v in results["variants"].values() for row in v["by_method"].values())
    ]

    def head(m: str) -> str:
        return m + (" (tuned step)" if m in FIXED_STEP else "")

    out: list[str] = []
    for key, title, mark in (
        ("ratio_to_heyoka", "ratio to heyoka scalar's time", "<="),
        ("speedup_over_scipy", "speed-up over scipy DOP853 (scipy's time / this one)", ">="),
    ):
        out += [
            "",
            f"### Time to a separation error, by method ({title}, this run)",
            "",
            "| variant | error (m) | " + " | ".join(head(m) for m in present) + " |",
            "|---|---|" + "---|" * len(present),
        ]
        for name, variant in results["variants"].items():
            for e, row in variant["by_method"].items():
                cells = []
                for method in present:
                    x = row.get(method)
                    if x is None:
                        cells.append("-")
                    elif x["time"] is None:
                        best = x.get("best_error")
                        cells.append("never" + (f" (best {best:.1e} m)" if best else ""))
                    else:
                        r = x.get(key)
                        text = fmt_time(x["time"])
                        if r is not None:
                            bound = f"{mark} " if x.get(key + "_bound") else ""
                            text += f" ({bound}{r:.3g}x)"
                        cells.append(text)
                out.append(f"| {name} | {e} | " + " | ".join(cells) + " |")
        out += [
            "",
            f"(`{mark}`: the peer never reaches that error; the ratio is against its most "
            "accurate run.)",
        ]
    return out


def scaling_markdown(results: dict[str, Any]) -> list[str]:
    sc = results["scaling"]
    lines = ["### Scaling (variant A's problem, springsat from Python)", ""]
    lines.append("Span (dop853, rtol 1e-10):")
    lines.append("")
    lines.append("| orbits | time | steps | RHS evals | time per orbit |")
    lines.append("|---|---|---|---|---|")
    for r in sc["span"]:
        lines.append(
            f"| {r['orbits']} | {fmt_time(r['time_s'])} | {r['steps']} | {r['nfev']} "
            f"| {fmt_time(r['time_s'] / r['orbits'])} |"
        )
    lines.append("")
    lines.append(
        "Stiffness (10 orbits from the radial equilibrium of that k; springsat rtol 1e-10, "
        "heyoka tol 1e-15):"
    )
    lines.append("")
    lines.append(
        "| k (kg/s^2) | extension period 2 pi / (k/m_red + 3 w^2)^(1/2) (s) | dop853 time "
        "| dop853 steps | dopri5 time "
        "| dopri5 steps | heyoka time | heyoka steps |"
    )
    lines.append("|---|---|---|---|---|---|---|---|")
    for r in sc["stiffness"]:
        period = 2 * math.pi / math.sqrt(r["k"] / (M_RED) + 3 * 0.00107800746**2)
        lines.append(
            f"| {r['k']:g} | {period:.3g} | {fmt_time(r['dop853']['time_s'])} "
            f"| {r['dop853']['steps']} | {fmt_time(r['dopri5']['time_s'])} "
            f"| {r['dopri5']['steps']} | {fmt_time(r['heyoka']['time_s'])} "
            f"| {r['heyoka']['steps']} |"
        )
    lines.append("")
    lines.append(
        "Tolerance: slope of log(RHS evaluations) against log(rtol), over rtol 1e-5..1e-14:"
    )
    lines.append("")
    lines.append("| variant, method | slope | order estimate -1/slope |")
    lines.append("|---|---|---|")
    for key, r in results["order_fits"].items():
        lines.append(f"| {key} | {r['slope']:.3f} | {r['order_estimate']:.1f} |")
    lines.append("")
    return lines


def point_text(x: dict[str, Any]) -> str:
    if x["time"] is not None:
        return f"{fmt_time(x['time'])} ({x['kind']})"
    if x.get("best_error") is None:
        return "-"
    return f"never (best {x['best_error']:.1e} m in {fmt_time(x['best_time'])})"


def target_row(name: str, what: str, x: dict[str, Any], goal: str) -> str:
    met = x["met"]
    verdict = "n/a" if met is None else yes(met)
    ratio = ratio_text(x["ratio"])
    if "against" in x and x["ratio"] is not None:
        ratio += " vs its best run"
    return (
        f"| {name} | {what} | {point_text(x['springsat_s'])} | {point_text(x['other_s'])} "
        f"| {ratio} | {goal} | {verdict} |"
    )


def ratio_text(r: float | None) -> str:
    return "-" if r is None else f"{r:.3g}x"


def yes(met: bool) -> str:
    return "yes" if met else "**no**"


STYLE = {
    "springsat dopri5": ("tab:blue", "o", "-"),
    "springsat dop853": ("tab:cyan", "s", "-"),
    "springsat rkn12": ("tab:pink", "h", "-"),
    "springsat rk4": ("tab:purple", "^", "-"),
    "springsat stormer": ("tab:brown", "*", "-"),
    "springsat dop853 inertial": ("tab:gray", "s", "-."),
    "scipy RK45": ("tab:orange", "v", "--"),
    "scipy DOP853": ("tab:red", "D", "--"),
    "heyoka scalar": ("tab:green", "P", ":"),
    "heyoka batch": ("olive", "X", ":"),
}


def plot(results: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(results["variants"])
    fig, axes = plt.subplots(1, len(names), figsize=(6.0 * len(names), 6.4), sharey=True)
    axes = np.atleast_1d(axes)
    handles: dict[str, Any] = {}
    for ax, name in zip(axes, names):
        variant = results["variants"][name]
        by_method: dict[str, list[tuple[float, float, float]]] = {}
        for row in variant["rows"]:
            by_method.setdefault(row["method"], []).append(
                (row["setting"], row["separation_error"], row["time_s"])
            )
        for method in METHOD_ORDER:
            if method not in by_method:
                continue
            color, marker, ls = STYLE[method]
            # In the order of the sweep: tightening tolerance, or more rk4 steps.
            pts = sorted(by_method[method], reverse=not method.endswith("rk4"))
            (line,) = ax.loglog(
                [e for _, e, _ in pts],
                [t for _, _, t in pts],
                marker=marker,
                linestyle=ls,
                color=color,
                markersize=5,
                linewidth=1.4,
            )
            handles[method + (" (per trajectory of 4)" if method == "heyoka batch" else "")] = line
        for e in (1e-6, 1e-8, 1e-11):
            ax.axvline(e, color="0.6", linewidth=0.9, linestyle="--", zorder=0)
        v = VARIANTS[name]
        ax.set_title(f"Variant {name}: k = {v['k']:g} kg/s², μ = {v['mu']:g} kg/s")
        ax.set_xlabel("separation error |d - d_ref| after 10 orbits (m)")
        ax.set_xlim(1e1, 1e-13)  # decreasing error to the right
        ax.grid(True, which="major", alpha=0.3)
        ax.tick_params(labelleft=True)
    axes[0].set_ylabel("wall time per run, from Python (s, median)")
    fig.legend(
        list(handles.values()),
        list(handles.keys()),
        loc="lower center",
        ncol=4,
        fontsize=10,
        frameon=False,
    )
    fig.suptitle(
        "Work-precision on 10 orbits from the perturbed radial equilibrium: "
        "lower right is better (dashed: 1e-6, 1e-8, 1e-11 m)",
        fontsize=12,
    )
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def machine() -> dict[str, str]:
    def run(cmd: list[str]) -> str:
        try:
            return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        except (OSError, subprocess.CalledProcessError):
            return ""

    model = ""
    for line in run(["lscpu"]).splitlines():
        if line.startswith("Model name:"):
            model = line.split(":", 1)[1].strip()
    return {
        "cpu": model,
        "cpus": str(os.cpu_count()),
        "uname": run(["uname", "-srm"]).strip(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "heyoka": hy.__version__,
        "springsat": ss.__version__,
        "springsat_module": ss.__file__,
        "git_head": run(["git", "-C", str(HERE), "rev-parse", "HEAD"]).strip(),
        "platform": platform.platform(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run of a few seconds")
    parser.add_argument("--variants", default="ABC", help="which variants (default ABC)")
    parser.add_argument("--rounds", type=int, default=None, help="interleaved timing rounds")
    parser.add_argument(
        "--methods",
        default=None,
        help="only the methods whose names start with one of these (comma-separated, for "
        'example "springsat rkn12,springsat dop853,heyoka scalar"); the targets need '
        "heyoka scalar and scipy DOP853",
    )
    parser.add_argument(
        "--no-scaling", action="store_true", help="skip the scaling study of variant A"
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=None,
        help="directory of the outputs (default: beside this file; quick/ there with --quick)",
    )
    args = parser.parse_args()
    quick = args.quick
    if args.output is None:
        args.output = HERE / "quick" if quick else HERE
    rounds = args.rounds or (2 if quick else 5)
    round_budget = 0.01 if quick else 0.06
    max_total = 0.5 if quick else 8.0

    ref = load()
    started = time.perf_counter()
    results: dict[str, Any] = {
        "machine": machine(),
        "quick": quick,
        "rounds": rounds,
        "load_average_start": load_average(),
        "variants": {},
    }
    print(f"load average at start: {results['load_average_start']:.2f}", flush=True)
    overhead = call_overhead(2_000 if quick else 50_000)
    results["call_overhead"] = overhead
    tiny = overhead["simulate rk4, one step (dt = 1 s), every step output"]["median_us"]
    print(f"call overhead of a tiny simulate: {tiny:.2f} us", flush=True)
    for name in args.variants:
        prob = problem(name)
        configs = configs_for(prob, quick)
        if args.methods:
            prefixes = [m.strip() for m in args.methods.split(",")]
            configs = [c for c in configs if any(c.method.startswith(p) for p in prefixes)]
        measure(configs, rounds, round_budget, max_total)
        rows = []
        for c in configs:
            final = c.run()
            row = {
                "method": c.method,
                "setting": c.setting,
                "time_s": statistics.median(c.samples) / c.per_trajectory,
                "runs": len(c.samples),
                **errors(prob, ref["variants"][name], final, c.relative),
                **{k: v for k, v in c.info.items() if k != "rounds"},
            }
            rows.append(row)
            print(
                f"{name} {c.method:18s} {setting_text(c.method, c.setting):>12s} "
                f"{fmt_time(row['time_s']):>10s}  sep {row['separation_error']:.2e} m  "
                f"pos {row['position_error']:.2e} m",
                flush=True,
            )
        variant = {"t_end": prob.t_end, "omega": prob.omega, "rows": rows}
        variant["targets"] = targets(variant, tiny)
        variant["by_method"] = by_method(variant)
        results["variants"][name] = variant
    if "A" in args.variants and not args.no_scaling and not args.methods:
        results["scaling"] = scaling(quick)
        results["order_fits"] = order_fits(results)
    results["load_average_end"] = load_average()
    results["run_seconds"] = time.perf_counter() - started
    args.output.mkdir(parents=True, exist_ok=True)
    with open(args.output / "results.json", "w") as f:
        json.dump(results, f, indent=1)
        f.write("\n")
    table = markdown(results)
    header = (
        f"Machine: {results['machine']['cpu']}, {results['machine']['cpus']} CPUs, "
        f"{results['machine']['uname']}; load average {results['load_average_start']:.2f} "
        f"at start, {results['load_average_end']:.2f} at end; "
        f"{results['run_seconds']:.0f} s in all.\n\n"
    )
    (args.output / "results.md").write_text(header + table)
    plot(results, args.output / "work_precision.png")
    print()
    print(table)
    print(f"wrote results.json, results.md, work_precision.png in {args.output}")


if __name__ == "__main__":
    main()
