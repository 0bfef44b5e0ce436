"""Independent numpy formulas of docs/PHYSICS.md, written from the page, for cross-checks."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

import springsat as ss

Array = NDArray[np.float64]


def split(y: Array) -> tuple[Array, Array, Array, Array]:
    """r1, r2, v1, v2 of states [r1, r2, v1, v2] of shape (..., 12)."""
    y = np.asarray(y, dtype=float)
    return y[..., 0:3], y[..., 3:6], y[..., 6:9], y[..., 9:12]


def energy(p: ss.Params, y: Array) -> Array:
    """Section 3: kinetic + gravity + spring energy, J."""
    r1, r2, v1, v2 = split(y)
    rho = np.linalg.norm(r1 - r2, axis=-1)
    return np.asarray(
        0.5 * p.m1 * np.sum(v1 * v1, axis=-1)
        + 0.5 * p.m2 * np.sum(v2 * v2, axis=-1)
        - p.gm * p.m1 / np.linalg.norm(r1, axis=-1)
        - p.gm * p.m2 / np.linalg.norm(r2, axis=-1)
        + 0.5 * p.k * (rho - p.l) ** 2
    )


def angular_momentum(p: ss.Params, y: Array) -> Array:
    """Section 3: m1 r1 x v1 + m2 r2 x v2, kg m^2/s."""
    r1, r2, v1, v2 = split(y)
    return np.asarray(p.m1 * np.cross(r1, v1) + p.m2 * np.cross(r2, v2))


def inertial_rhs(p: ss.Params, y: Array) -> Array:
    """Eq. (4): d/dt [r1, r2, v1, v2] in the inertial frame."""
    r1, r2, v1, v2 = split(y)
    d = r1 - r2
    rho = np.linalg.norm(d)
    e = d / rho
    spring = p.k * (1.0 - p.l / rho) * d
    friction = p.mu * e * np.dot(e, v1 - v2)
    a1 = -p.gm * r1 / np.linalg.norm(r1) ** 3 - (spring + friction) / p.m1
    a2 = -p.gm * r2 / np.linalg.norm(r2) ** 3 + (spring + friction) / p.m2
    return np.concatenate([v1, v2, a1, a2])


def rotating_rhs(p: ss.Params, omega: float, y: Array) -> Array:
    """Eq. (20) with F/m_i (misprint corrected): d/dt [r1, r2, v1, v2] in axes turning at omega."""
    r1, r2, v1, v2 = split(y)
    d = r1 - r2
    rho = np.linalg.norm(d)
    force = p.k * (1.0 - p.l / rho) + p.mu * np.dot(v1 - v2, d) / rho**2
    out = []
    for i, (r, v, m) in enumerate(((r1, v1, p.m1), (r2, v2, p.m2)), start=1):
        a = -p.gm * r / np.linalg.norm(r) ** 3 + (-1) ** i * (force / m) * d
        a = a + np.array(
            [2 * omega * v[1] + omega**2 * r[0], -2 * omega * v[0] + omega**2 * r[1], 0]
        )
        out.append(a)
    return np.concatenate([v1, v2, out[0], out[1]])


def rotation(omega: float, t: float) -> Array:
    """Eq. (15): the matrix taking rotating-frame coordinates to inertial ones at time t."""
    c, s = np.cos(omega * t), np.sin(omega * t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotating_to_inertial(y: Array, omega: float, t: float) -> Array:
    """Eqs. (15)-(16): positions rotate; velocities gain omega x r."""
    q = rotation(omega, t)
    w = np.array([0.0, 0.0, omega])
    r1, r2, v1, v2 = split(y)
    return np.concatenate([q @ r1, q @ r2, q @ (v1 + np.cross(w, r1)), q @ (v2 + np.cross(w, r2))])


def circular_state(p: ss.Params, r: float = 7.0e6, sep: float = 2.5, vz: float = 0.0) -> Array:
    """An inertial state near a circular orbit of radius r with the points sep apart radially."""
    w = np.sqrt(p.gm / r**3)
    r1 = np.array([r + sep / 2, 0.0, 0.0])
    r2 = np.array([r - sep / 2, 0.0, 0.0])
    v1 = np.array([0.0, w * r1[0], vz])
    v2 = np.array([0.0, w * r2[0], -vz])
    return np.concatenate([r1, r2, v1, v2])
