"""What a high-order method gets from springsat's relative formulation: heyoka on it.

heyoka's Taylor integrator (double, compact_mode=False) on the centre-of-mass + separation
equations that springsat integrates by default (``Relative`` in crates/core/src/model/
relative.rs: the tidal difference of the two points' gravity in Encke's cancellation-free
form), written here as heyoka expressions. heyoka controls the error against the max-norm
of the whole state, so the separation and its rate are integrated in micrometres (scaled
by 1e6): then the error control sees the separation's digits as springsat's does.

Prints, per variant and tolerance, Taylor order, steps, median time and the errors against
reference.json. Run: ``python benches/python/heyoka_relative.py [VARIANTS]`` (default ABC,
about a minute).
"""

from __future__ import annotations

import statistics
import sys
import time
from typing import Any

import heyoka as hy
import numpy as np
from compare import errors

from reference import Problem, load, problem

SCALE = 1e6  # separation state in micrometres
TOLERANCES = (1e-6, 1e-8, 1e-10, 1e-11, 1e-12, 1e-14, 1e-16)


def relative_system(prob: Problem) -> list[tuple[Any, Any]]:
    """The relative equations [R, d, V, d'] with d and d' scaled by SCALE."""
    p = prob.params
    f1 = p.m1 / (p.m1 + p.m2)
    m_red = p.m1 * p.m2 / (p.m1 + p.m2)
    com = hy.make_vars("x", "y", "z")
    sep = hy.make_vars("dx", "dy", "dz")
    com_v = hy.make_vars("vx", "vy", "vz")
    sep_v = hy.make_vars("wx", "wy", "wz")
    d = [s / SCALE for s in sep]
    dv = [s / SCALE for s in sep_v]
    a = [com[i] - f1 * d[i] for i in range(3)]  # r2
    a2 = sum(x * x for x in a)
    # |r1|^2 = |a|^2 (1 + q); r1/|r1|^3 - a/|a|^3 without cancellation.
    q = (2.0 * sum(a[i] * d[i] for i in range(3)) + sum(x * x for x in d)) / a2
    one_q = 1.0 + q
    root = hy.sqrt(one_q)
    growth = q * (3.0 + q * (3.0 + q)) / (1.0 + one_q * root)
    inv_a3 = a2**-1.5
    tidal = [(d[i] - growth * a[i]) * inv_a3 / (one_q * root) for i in range(3)]
    rho2 = sum(x * x for x in d)
    coupling = p.k * (1.0 - p.l / hy.sqrt(rho2)) + p.mu * sum(d[i] * dv[i] for i in range(3)) / rho2
    out = [(com[i], com_v[i]) for i in range(3)]
    out += [(sep[i], sep_v[i]) for i in range(3)]
    out += [(com_v[i], -p.gm * (inv_a3 * a[i] + f1 * tidal[i])) for i in range(3)]
    out += [(sep_v[i], SCALE * (-p.gm * tidal[i] - (coupling / m_red) * d[i])) for i in range(3)]
    return out


def main() -> None:
    names = sys.argv[1] if len(sys.argv) > 1 else "ABC"
    ref = load()
    print(f"{'variant':7s} {'tol':>6s} {'order':>5s} {'steps':>6s} {'time':>10s} separation error")
    for name in names:
        prob = problem(name)
        system = relative_system(prob)
        y0 = prob.relative0.copy()
        y0[3:6] *= SCALE
        y0[9:12] *= SCALE
        for tol in TOLERANCES:
            ta = hy.taylor_adaptive(system, y0, tol=tol, compact_mode=False)

            def run(
                ta: hy.taylor_adaptive = ta, y0: np.ndarray = y0, t1: float = prob.t_end
            ) -> int:
                ta.state[:] = y0
                ta.time = 0.0
                return int(ta.propagate_until(t1)[3])

            steps = run()
            samples = []
            for _ in range(15):
                t0 = time.perf_counter()
                run()
                samples.append(time.perf_counter() - t0)
            final = np.array(ta.state)
            final[3:6] /= SCALE
            final[9:12] /= SCALE
            e = errors(prob, ref["variants"][name], final, True)
            print(
                f"{name:7s} {tol:6.0e} {ta.order:5d} {steps:6d} "
                f"{statistics.median(samples) * 1e6:8.0f}us {e['separation_error']:10.2e}",
                flush=True,
            )


if __name__ == "__main__":
    main()
