"""The stability map of 30 x 10 cells against a Python loop of ``stability(radial(...))``.

The radial family over k = 1e-5 .. 1e-1 kg/s^2 (30, log-spaced) and r1 = 6600 .. 42000 km
(10), mu = 1e-3 kg/s, default parameters otherwise. Timed, each in interleaved rounds (so that
a change of the machine's load is spread over all three): ``springsat.stability_map`` with 1
and 2 workers, and the Python loop that computes the same cells one by one
(``ss.stability(p, ss.radial(p, r1=r1))``, a NoEquilibriumError caught for the cells below
the threshold). Prints the median and the minimum of each, the speed-ups, and checks that the
three give the same numbers. Run: ``python benches/python/stability_map.py [--rounds N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

import springsat as ss

K = np.logspace(-5, -1, 30)
R1 = np.linspace(6.6e6, 4.2e7, 10)
BASE = ss.Params(mu=1e-3)


def python_loop() -> np.ndarray:
    """The cells' decay rates by the serial calls (NaN where no motion exists)."""
    out = np.full((len(K), len(R1)), np.nan)
    for i, k in enumerate(K):
        p = BASE.replace(k=float(k))
        for j, r1 in enumerate(R1):
            try:
                out[i, j] = ss.stability(p, ss.radial(p, r1=float(r1))).decay_rate
            except ss.NoEquilibriumError:
                pass
    return out


def mapped(workers: int) -> Callable[[], np.ndarray]:
    def run() -> np.ndarray:
        m = ss.stability_map(BASE, "radial", k=K[:, None], at=R1, workers=workers)
        return m.decay_rate

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15, help="interleaved rounds (15)")
    args = parser.parse_args()
    runs: dict[str, Callable[[], np.ndarray]] = {
        "python loop": python_loop,
        "stability_map, 1 worker": mapped(1),
        "stability_map, 2 workers": mapped(2),
    }
    reference = python_loop()
    for name, run in runs.items():
        np.testing.assert_array_equal(run(), reference, err_msg=name)
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    cells = reference.size
    loop = statistics.median(times["python loop"])
    one = statistics.median(times["stability_map, 1 worker"])
    print(
        f"{cells} cells ({int(np.isfinite(reference).sum())} with the motion), {args.rounds} rounds"
    )
    for name, values in times.items():
        median = statistics.median(values)
        print(
            f"  {name:26s} median {median * 1e3:7.2f} ms (min {min(values) * 1e3:7.2f} ms),"
            f" {median / cells * 1e6:6.1f} us per cell, {loop / median:4.2f}x the loop,"
            f" {one / median:4.2f}x 1 worker"
        )


if __name__ == "__main__":
    main()
