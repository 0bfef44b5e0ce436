"""method="rkn12": the Runge-Kutta-Nystrom pair 12(10) from Python.

Checked against independent integrations: scipy's DOP853 on the inertial equations (eq. 4,
a numpy right-hand side) and springsat's own dop853 at a tight tolerance; and refused where
the acceleration depends on the velocity (friction).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import problems
import springsat as ss

P = ss.Params(k=0.07, mu=0.0)
R1 = problems.R1


def start() -> tuple[ss.RelativeState, float]:
    """The tumbling start near the radial motion at R1 (problems.tumbling), and its period."""
    rel, _, period = problems.tumbling(P)
    return rel, period


def inertial_rhs(t: float, y: np.ndarray) -> np.ndarray:
    """Eq. (4) on [r1, r2, v1, v2] (mu = 0)."""
    r1, r2, v1, v2 = y[0:3], y[3:6], y[6:9], y[9:12]
    d = r1 - r2
    rho = np.sqrt(d @ d)
    f = -P.k * (1.0 - P.l / rho)
    a1 = -P.gm * r1 / np.linalg.norm(r1) ** 3 + (f / P.m1) * d
    a2 = -P.gm * r2 / np.linalg.norm(r2) ** 3 - (f / P.m2) * d
    return np.concatenate((v1, v2, a1, a2))


def test_agrees_with_scipy_dop853_on_the_inertial_equations() -> None:
    rel, period = start()
    span = (0.0, period)
    sol = ss.simulate(P, rel, span, method="rkn12", rtol=1e-11, t_eval=[period])
    assert sol.status == 0, sol.message
    y0 = ss.from_relative(P, rel.array)
    ref = solve_ivp(inertial_rhs, span, y0, method="DOP853", rtol=1e-12, atol=1e-6)
    assert ref.success
    # scipy's absolute positions at 7e6 m carry about 1e-9 m of rounding per step and its
    # tolerance allows 1e-6 m per step: over an orbit their error is some 1e-5 m.
    r1 = sol.y[0:3, -1]
    assert np.linalg.norm(r1 - ref.y[0:3, -1]) < 1e-3


def test_agrees_with_dop853_on_the_separation() -> None:
    rel, period = start()
    t_eval = np.linspace(0.0, period, 51)
    ours = ss.simulate(P, rel, (0.0, period), method="RKN12", rtol=1e-12, t_eval=t_eval)
    ref = ss.simulate(P, rel, (0.0, period), method="dop853", rtol=1e-13, t_eval=t_eval)
    assert ours.status == 0 and ref.status == 0
    d = ours.relative[3:6] - ref.relative[3:6]
    # The separation to about 1e-12 m (its 2 m at a 1e-12 tolerance): within 1e-10 m.
    assert float(np.abs(d).max()) < 1e-10
    # Fewer evaluations than DOP853 for the tighter error.
    assert ours.nfev < ref.nfev


def test_refuses_friction() -> None:
    rel, period = start()
    damped = ss.Params(k=0.07, mu=0.01)
    with pytest.raises(ss.InvalidSettingError, match=r"RKN12.*friction"):
        ss.simulate(damped, rel, (0.0, period), method="rkn12")


def test_refuses_a_fixed_step() -> None:
    rel, period = start()
    with pytest.raises(ss.InvalidSettingError, match="dt"):
        ss.simulate(P, rel, (0.0, period), method="rkn12", dt=1.0)


def test_auto_is_rkn12_without_friction_and_dop853_with_it() -> None:
    rel, period = start()

    def run(params: ss.Params, method: str) -> ss.Solution:
        return ss.simulate(params, rel, (0.0, period), method=method, t_eval=[period])

    for params, chosen in ((P, "rkn12"), (ss.Params(k=0.07, mu=0.01), "dop853")):
        auto, explicit = run(params, "auto"), run(params, chosen)
        assert auto.nfev == explicit.nfev
        np.testing.assert_array_equal(auto.relative, explicit.relative)
