"""Stability's eigenvectors, mode names and per-mode rates through the bindings: the layout
and pickling, each named eigenvector started in a simulation of the nonlinear model (a second
method: the integrator, not the linearisation) moving as Re(c e^(lambda t) v), and the three
kinds of rate (determined, undetermined, exactly neutral)."""

from __future__ import annotations

import copy
import math
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import springsat as ss
from problems import R1

NAMES = {"orbit", "pitch", "roll", "stretch"}
MODES = ("pitch", "roll", "stretch")
STATUSES = {"determined", "undetermined", "exactly_neutral", "absent"}


def families(p: ss.Params) -> dict[str, ss.Equilibrium]:
    radial = ss.radial(p, r1=R1)
    return {
        "radial": radial,
        "along_track": ss.along_track(p, r=R1),
        "orbit_normal": ss.orbit_normal(p, omega=radial.omega),
    }


@pytest.mark.parametrize("mu", [0.0, 1e-2])
def test_names_vectors_and_rates_are_aligned_with_the_eigenvalues(mu: float) -> None:
    p = ss.Params(k=1e-3, mu=mu)
    for family, eq in families(p).items():
        st = ss.stability(p, eq)
        assert st.eigenvalues.shape == (12,) and st.eigenvectors.shape == (12, 12)
        assert st.eigenvectors.dtype == np.complex128
        assert st.eigenvalue_tolerances.shape == st.mode_shares.shape == (12,)
        assert len(st.mode_names) == 12 and set(st.mode_names) <= NAMES
        counts = {name: st.mode_names.count(name) for name in NAMES}
        if family == "orbit_normal":
            assert counts == {"orbit": 6, "pitch": 0, "roll": 4, "stretch": 2}
        else:
            assert counts == {"orbit": 6, "pitch": 2, "roll": 2, "stretch": 2}
        assert ((st.mode_shares > 0.5) & (st.mode_shares <= 1.0)).all(), st.mode_shares
        # The orbit's four are exact (bound 0); the eight modes are st.modes.
        exact = st.eigenvalue_tolerances == 0.0
        assert exact.sum() == 4
        np.testing.assert_array_equal(
            np.sort_complex(st.eigenvalues[exact]),
            np.sort_complex(np.array([0, 0, 1j * eq.omega, -1j * eq.omega])),
        )
        np.testing.assert_array_equal(
            np.sort_complex(st.eigenvalues[~exact]), np.sort_complex(st.modes)
        )
        # Each column's position part has unit norm.
        norms = np.linalg.norm(st.eigenvectors[:6], axis=0)
        jordan = np.nonzero(st.eigenvalues == 0)[0][1]
        np.testing.assert_allclose(np.delete(norms, jordan), 1.0, rtol=1e-14)
        for mode in MODES:
            status = getattr(st, f"{mode}_rate_status")
            rate = getattr(st, f"{mode}_decay_rate")
            assert status in STATUSES
            assert math.isnan(rate) == (status in ("undetermined", "absent")), (mode, status)
            if status == "exactly_neutral":
                assert rate == 0.0
        assert (st.pitch_rate_status == "absent") == (family == "orbit_normal")
        if family != "orbit_normal":
            # A damper along the line exerts no force on the out-of-plane libration.
            assert st.roll_rate_status == "exactly_neutral" and st.roll_decay_rate == 0.0
        expected = 2.0 if family == "radial" else 1.0
        if family != "orbit_normal":
            assert st.roll_frequency == pytest.approx(expected * eq.omega, rel=1e-5)


def test_pickles_and_copies_bit_for_bit() -> None:
    p = ss.Params(k=1e-3, mu=1e-2)
    for eq in families(p).values():
        st = ss.stability(p, eq)
        for clone in (pickle.loads(pickle.dumps(st)), copy.deepcopy(st), copy.copy(st)):
            for name in ("eigenvalues", "eigenvectors", "eigenvalue_tolerances", "mode_shares"):
                np.testing.assert_array_equal(getattr(clone, name), getattr(st, name))
            assert clone.mode_names == st.mode_names
            for mode in MODES:
                for field in ("frequency", "decay_rate", "rate_status"):
                    a, b = getattr(clone, f"{mode}_{field}"), getattr(st, f"{mode}_{field}")
                    assert a == b or (a != a and b != b), (mode, field)
            assert repr(clone) == repr(st)
    state = ss.stability(p, ss.radial(p, r1=R1)).__reduce__()[1][0]
    bad = dict(state, mode_names=["orbit"] * 11 + ["yaw"])
    with pytest.raises(ss.SpringsatError, match=r"mode_names.*'yaw'"):
        ss.Stability._from_state(bad)
    with pytest.raises(TypeError, match="eigenvectors"):
        ss.Stability._from_state(dict(state, eigenvectors=np.zeros((12, 11), complex)))


def rotating_deviation(
    sol: ss.Solution, eq: ss.Equilibrium
) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    """The run's centre of mass and separation in the frame turning at eq.omega, minus the
    equilibrium's: (3, n) each, m."""
    c, s = np.cos(eq.omega * sol.t), np.sin(eq.omega * sol.t)

    def turned(v: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
        return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])

    return (
        turned(sol.relative[0:3]) - eq.com[:, None],
        turned(sol.relative[3:6]) - eq.separation_vector[:, None],
    )


def started_on(
    p: ss.Params, eq: ss.Equilibrium, name: str, size: float, orbits: float
) -> tuple[float, float]:
    """Starts a run on Re(c v) for the first eigenvector named `name` (Im lambda >= 0),
    scaled so that the separation moves by `size` times |d|; returns the largest deviation
    of the run's separation from Re(c e^(lambda t) v) over `orbits`, relative to that
    prediction's largest entry, and the largest distance of its centre of mass from the
    prediction (m)."""
    st = ss.stability(p, eq)
    j = next(i for i, n in enumerate(st.mode_names) if n == name and st.eigenvalues[i].imag >= 0)
    lam, v = st.eigenvalues[j], st.eigenvectors[:, j]
    w = eq.omega
    c = size * eq.separation / np.linalg.norm(v[3:6])
    x = (c * v).real

    def turned(a: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
        return np.array([-w * a[1], w * a[0], 0.0])

    # Rotating-frame rates to inertial ones at t = 0: V = R' + w z^ x R (the same for d).
    delta = np.concatenate([x[0:3], x[3:6], x[6:9] + turned(x[0:3]), x[9:12] + turned(x[3:6])])
    t = np.linspace(0.0, orbits * 2 * math.pi / w, 401)
    sol = ss.simulate(p, eq.relative_state().perturbed(delta), (0.0, t[-1]), t_eval=t, rtol=1e-12)
    assert sol.success, sol.message
    com, separation = rotating_deviation(sol, eq)
    predicted = (c * np.exp(lam * sol.t)[None, :] * v[:, None]).real
    relative = np.abs(separation - predicted[3:6]).max() / np.abs(predicted[3:6]).max()
    return float(relative), float(np.abs(com - predicted[0:3]).max())


CASES: list[tuple[str, Callable[[ss.Params], ss.Equilibrium], ss.Params, str, float]] = [
    # kappa = 20, mu / (m_red w) = 2: the pitch and the stretch damped, the roll neutral.
    ("radial", lambda p: ss.radial(p, r1=R1), ss.Params(k=1.162e-4, mu=1.078e-2), "pitch", 2.0),
    ("radial", lambda p: ss.radial(p, r1=R1), ss.Params(k=1.162e-4, mu=1.078e-2), "stretch", 2.0),
    ("radial", lambda p: ss.radial(p, r1=R1), ss.Params(k=1e-3, mu=1e-2), "roll", 2.0),
    # Unstable motions over a fifth of an orbit (the pitch grows as e^(1.7 w t)).
    ("along_track", lambda p: ss.along_track(p, r=R1), ss.Params(k=1e-3, mu=1e-2), "pitch", 0.2),
    ("along_track", lambda p: ss.along_track(p, r=R1), ss.Params(k=1e-3, mu=1e-2), "roll", 0.2),
    (
        "orbit_normal",
        lambda p: ss.orbit_normal(p, omega=ss.radial(p, r1=R1).omega),
        ss.Params(k=1e-3, mu=1e-2),
        "roll",
        0.2,
    ),
    (
        "orbit_normal",
        lambda p: ss.orbit_normal(p, omega=ss.radial(p, r1=R1).omega),
        ss.Params(k=1e-3, mu=1e-2, m2=3.0),
        "stretch",
        0.5,
    ),
]


@pytest.mark.parametrize(("family", "make", "p", "name", "orbits"), CASES)
def test_a_named_eigenvector_moves_as_its_eigenvalue_says(
    family: str,
    make: Callable[[ss.Params], ss.Equilibrium],
    p: ss.Params,
    name: str,
    orbits: float,
) -> None:
    # The nonlinear run differs from the linear prediction by terms of relative size
    # `size` (the spring's and the tidal force's second order), so its relative error is
    # a + b size: b from the nonlinearity (measured 0.4 to 2.4), a from an error of the
    # eigenvector or the eigenvalue, which does not shrink with the start's size. Two sizes
    # separate them: a = 2 e(size / 2) - e(size) (measured below 9e-7; the extrapolation
    # leaves the cubic terms, size^2 ~ 1e-6, times coefficients of order one; the
    # integration at rtol 1e-12 adds less).
    eq = make(p)
    large, com_large = started_on(p, eq, name, 1e-3, orbits)
    small, com_small = started_on(p, eq, name, 5e-4, orbits)
    assert large <= 3.0 * 1e-3, (family, name, large)
    linear_part = 2.0 * small - large
    print(
        f"{family} {name}: relative error {large:.3e} at 1e-3, {small:.3e} at 5e-4,"
        f" linear part {linear_part:.2e}, centre of mass {com_large:.1e} m"
    )
    assert abs(linear_part) <= 1e-5, (family, name, large, small)
    if name != "orbit":
        # The centre of mass stays on its orbit as predicted: a separation mode is no tilt
        # of the orbit's plane (which moves the centre of mass by |R| times the angle,
        # ~1e4 m here, and along the track shares the roll's frequency). The run's centre
        # of mass carries the rounding of |R| and the integration's error (~1e-6 m).
        assert com_large <= 1e-3 and com_small <= 1e-3, (com_large, com_small)


def test_the_three_kinds_of_rate() -> None:
    # Determined: the pitch under friction; undetermined: a rigid link's pitch, damped at
    # about 6 c / kappa^2 w (c = mu / (m_red w), kappa = k / (m_red w^2)), far below its
    # bound; exactly neutral: the roll under friction along the line, every stable mode
    # without friction.
    soft = ss.Params(k=1e-3, mu=1e-2)
    st = ss.stability(soft, ss.radial(soft, r1=R1))
    assert st.pitch_rate_status == "determined" and st.pitch_decay_rate > 0
    assert st.roll_rate_status == "exactly_neutral" and st.roll_decay_rate == 0.0
    stiff = ss.Params(k=1e6, mu=1e-2)
    eq = ss.radial(stiff, r1=R1)
    st = ss.stability(stiff, eq)
    m_red = stiff.m1 * stiff.m2 / (stiff.m1 + stiff.m2)
    kappa = stiff.k / (m_red * eq.omega**2)
    c = stiff.mu / (m_red * eq.omega)
    assert 6 * c / kappa**2 * eq.omega < 1e-3 * st.tolerance
    assert st.pitch_rate_status == "undetermined" and math.isnan(st.pitch_decay_rate)
    assert st.pitch_frequency == pytest.approx(math.sqrt(3) * eq.omega, rel=1e-6)
    assert st.stretch_rate_status == "determined"
    assert st.stretch_decay_rate == pytest.approx(stiff.mu / (2 * m_red), rel=1e-6)
    free = ss.Params(k=1e-3)
    st = ss.stability(free, ss.radial(free, r1=R1))
    assert {st.pitch_rate_status, st.roll_rate_status, st.stretch_rate_status} == {
        "exactly_neutral"
    }
    normal = ss.orbit_normal(free, omega=ss.radial(free, r1=R1).omega)
    st = ss.stability(free, normal)
    assert st.pitch_rate_status == "absent" and math.isnan(st.pitch_frequency)
    assert st.roll_rate_status == "determined" and st.roll_decay_rate < 0  # it grows
