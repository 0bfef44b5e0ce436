"""The satellite problems the Python tests share: the paper's radius, the benchmark's Monte
Carlo satellite and its kicked starts, and the tumbling start near the radial motion.

Each is built here once, so that the tests that run "the same problem" (the ensembles, the
lanes, the stores, Dask, the default method, RKN12, the conventions) run the same numbers.
A test file keeps its own seed: the seeds choose the kicks, and some tests count what they
cause.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

import springsat as ss

#: A1's distance from the planet's centre in the paper's example (its table's r1), m.
R1 = 7_000_002.0
#: The benchmark's Monte Carlo satellite (variant A of benches/python/compare.py): the
#: paper's example (m1 = m2 = 10 kg, l = 2 m) with k = 0.001 kg/s^2 and no friction.
MONTE_CARLO = ss.Params(k=0.001, m1=10.0, m2=10.0, l=2.0)


def period(motion: ss.Equilibrium) -> float:
    """The orbital period of a stationary motion, s."""
    return 2 * math.pi / motion.omega


def kicked(
    n: int,
    seed: int,
    scale: float = 1e-3,
    p: ss.Params = MONTE_CARLO,
    motion: ss.Equilibrium | None = None,
) -> list[ss.RelativeState]:
    """The Monte Carlo's starts: the radial motion at R1 (or `motion`) with A2's velocity
    kicked by N(0, `scale`) m/s per axis, drawn from `seed`: the centre of mass's velocity
    moves by m2/(m1 + m2) of the kick and the separation's by minus the kick."""
    motion = ss.radial(p, R1) if motion is None else motion
    rng = np.random.default_rng(seed)
    share = p.m2 / (p.m1 + p.m2)
    out = []
    for _ in range(n):
        dv = rng.normal(0.0, scale, 3)
        delta = np.zeros(12)
        delta[6:9] = share * dv
        delta[9:12] = -dv
        out.append(motion.relative_state().perturbed(delta))
    return out


def kicked_states(
    n: int, seed: int, scale: float = 1e-3, p: ss.Params = MONTE_CARLO
) -> NDArray[np.float64]:
    """The same kicks as :func:`kicked`, as (n, 12) inertial states [r1, r2, v1, v2]: the
    radial motion's inertial state with N(0, `scale`) m/s added to v2."""
    base = np.asarray(ss.radial(p, R1).inertial_state(), dtype=np.float64)
    rng = np.random.default_rng(seed)
    rows = np.repeat(base[None, :], n, axis=0)
    for row in rows:
        row[9:12] += rng.normal(0.0, scale, 3)
    return rows


class Tumbling(NamedTuple):
    """A start near a stationary motion, the motion, and its orbital period (s)."""

    start: ss.RelativeState
    motion: ss.Equilibrium
    period: float


def tumbling(p: ss.Params, r1: float = R1) -> Tumbling:
    """The radial motion at `r1` with its spring 1 cm longer and A1 10 cm along the track:
    the separation librates and stretches, a motion every method and formulation must follow."""
    motion = ss.radial(p, r1=r1)
    delta = np.array([0, 0, 0, 0.01, 0.1, 0, 0, 0, 0, 0, 0, 0.0])
    return Tumbling(motion.relative_state().perturbed(delta), motion, period(motion))
