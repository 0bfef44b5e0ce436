"""Lanes: the Monte Carlo of ensemble.py in lanes of 1, 4 and 8 on every instruction set.

``--mu 0.01`` makes it variant B's (friction: DOP853 under ``method="auto"``);
``--method`` picks the method.

Each instruction set runs in a child interpreter with SPRINGSAT_SIMD set (the variable is read
when the lanes start); each child times simulate_many on one worker, interleaving the lane
counts round by round, and checks that every lane count gives the final states of lanes=1 bit
for bit. Prints a markdown table of the best time per run and the ratio to lanes=1 on the
baseline, and writes it as JSON with --output.

    python benches/python/lanes.py [--runs 1000] [--rounds 5] [--mu 0.01] [--method auto]
        [--extremes] [--output lanes.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

CHILD = r"""
import json, sys, time
import numpy as np
import springsat as ss

runs, rounds, rtol = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
extremes, mu, method = sys.argv[4] == "1", float(sys.argv[5]), sys.argv[6]
p = ss.Params(k=0.001, mu=mu, m1=10.0, m2=10.0, l=2.0)
eq = ss.radial(p, r1=7_000_002.0)
rng = np.random.default_rng(0)
starts = []
for dv in rng.normal(0.0, 1e-3, (runs, 3)):
    delta = np.zeros(12)
    delta[6:9] = 0.5 * dv
    delta[9:12] = -dv
    starts.append(eq.relative_state().perturbed(delta))
span = (0.0, 10 * 2 * np.pi / eq.omega)
best = {1: float("inf"), 4: float("inf"), 8: float("inf")}
finals = {}
for _ in range(rounds):
    for lanes in best:
        t0 = time.perf_counter()
        ens = ss.simulate_many(p, starts, span, workers=1, lanes=lanes, method=method,
                               rtol=rtol, extremes=extremes)
        best[lanes] = min(best[lanes], time.perf_counter() - t0)
        finals[lanes] = np.asarray(ens.y_final).view(np.int64)
same = all(np.array_equal(finals[1], finals[lanes]) for lanes in finals)
print(json.dumps({"path": ss._springsat._simd_path(), "same_bits": bool(same),
                  "us_per_run": {str(k): v / runs * 1e6 for k, v in best.items()},
                  "nfev": float(ens.nfev.mean())}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--rtol", type=float, default=1e-9)
    parser.add_argument("--extremes", action="store_true")
    parser.add_argument("--mu", type=float, default=0.0, help="friction (B: 0.01)")
    parser.add_argument("--method", default="auto", help="auto (RKN12 at mu = 0), dop853, rkn12")
    parser.add_argument("--output", default=None)
    args = parser.parse_args()
    import springsat as ss

    rows = []
    started = time.time()
    load = os.getloadavg()
    for path in ss._springsat._simd_paths():
        env = {**os.environ, "SPRINGSAT_SIMD": path}
        argv = [
            str(args.runs),
            str(args.rounds),
            str(args.rtol),
            "1" if args.extremes else "0",
            str(args.mu),
            args.method,
        ]
        out = subprocess.run(
            [sys.executable, "-c", CHILD, *argv], env=env, capture_output=True, text=True
        )
        if out.returncode != 0:
            raise SystemExit(f"{path}: {out.stderr}")
        rows.append(json.loads(out.stdout))
    base = rows[0]["us_per_run"]["1"]
    print(
        f"{args.runs} runs of variant A's Monte Carlo with mu = {args.mu}, method "
        f"{args.method}, rtol {args.rtol}, extremes {args.extremes}, one worker, best of "
        f"{args.rounds}; load {load[0]:.2f} -> {os.getloadavg()[0]:.2f}, "
        f"{time.time() - started:.0f} s"
    )
    print("| instruction set | lanes=1 | lanes=4 | lanes=8 | same bits |")
    print("|---|---|---|---|---|")
    for row in rows:
        cells = [
            f"{row['us_per_run'][k]:.0f} us ({base / row['us_per_run'][k]:.2f}x)"
            for k in ("1", "4", "8")
        ]
        print(f"| {row['path']} | {' | '.join(cells)} | {row['same_bits']} |")
    if args.output:
        with open(args.output, "w") as f:
            json.dump({"arguments": vars(args), "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
