"""Stationary motions and stability through the bindings, against the paper and eq. 12/13/20."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest

import springsat as ss
from problems import R1

from reference import rotating_rhs

DATA = pathlib.Path(__file__).parent / "data" / "paper_table.json"
#: docs/PHYSICS.md: the paper's rows, r2 and r1 - r2 rounded to the millimetre.
PAPER = [(0.0001, 6999999.578, 2.422), (0.0010, 6999999.965, 2.035), (0.0700, 7000000.000, 2.000)]


@pytest.mark.parametrize(("k", "r2", "sep"), PAPER)
def test_radial_matches_the_paper(k: float, r2: float, sep: float) -> None:
    eq = ss.radial(ss.Params(k=k), r1=R1)
    assert eq.family == "radial"
    # Rounded to the millimetre: within half a millimetre (plus the rounding of 7e6).
    assert abs(eq.r2 - r2) <= 0.5e-3 + 1e-9
    assert abs(eq.separation - sep) <= 0.5e-3 + 1e-12
    assert eq.r1 == pytest.approx(R1, rel=1e-15)
    assert eq.extension == pytest.approx(eq.separation - 2.0, rel=1e-9)


@pytest.mark.skipif(not DATA.exists(), reason="tests/data/paper_table.json not on this branch")
def test_radial_matches_the_shared_table() -> None:
    table = json.loads(DATA.read_text())
    base = table["params"]
    r1 = base["r1"]
    for row in table["rows"]:
        p = ss.Params(
            gm=base["gm"],
            m1=base["m1"],
            m2=base["m2"],
            l=base["l"],
            mu=base["mu"],
            planet_radius=base["planet_radius"],
            k=row["k"],
        )
        eq = ss.radial(p, r1=r1)
        # Same core, same inputs: the same numbers to rounding.
        assert eq.extension == pytest.approx(row["extension"], rel=1e-12)
        assert eq.separation == pytest.approx(row["separation"], rel=1e-14)
        assert eq.omega == pytest.approx(row["omega"], rel=1e-14)
        roots = ss.radial_roots(p, r1=r1)
        assert sorted(r.kind for r in roots) == sorted(r["class"] for r in row["roots"])


def residual(p: ss.Params, eq: ss.Equilibrium) -> float:
    """Largest acceleration of eq. 20 at the equilibrium over the gravity scale GM/r^2."""
    a = rotating_rhs(p, eq.omega, eq.state)[6:]
    return float(np.abs(a).max() / (p.gm / eq.r1**2))


@pytest.mark.parametrize("k", [0.0001, 0.001, 0.07])
def test_radial_is_an_equilibrium_of_eq_20(k: float) -> None:
    p = ss.Params(k=k)
    eq = ss.radial(p, r1=R1)
    np.testing.assert_array_equal(eq.state[6:], 0.0)
    # Absolute positions round d to ~1e-9 m; the spring turns that into k 1e-9 / m of
    # acceleration, against GM/r^2 = 8.1 m/s^2: far below 1e-12.
    assert residual(p, eq) < 1e-12
    # Eq. 12 in the extension variable, at full precision.
    w2 = eq.omega**2
    lhs = p.m1 * w2 * eq.r1 - p.gm * p.m1 / eq.r1**2
    assert lhs == pytest.approx(k * eq.extension, rel=1e-6)


def test_radial_roots_classified() -> None:
    p = ss.Params()
    roots = ss.radial_roots(p, r1=R1)
    kinds = [r.kind for r in roots]
    assert kinds.count("physical") >= 1
    assert "below_surface" in kinds  # "one more positive root lies below the Earth's surface"
    physical = [r for r in roots if r.kind == "physical"]
    eq = ss.radial(p, r1=R1)
    assert any(r.separation == pytest.approx(eq.separation, rel=1e-12) for r in physical)
    for r in roots:
        assert isinstance(r.reason, str) and r.reason
        assert r.extension == pytest.approx(r.separation - p.l, abs=1e-9 * max(1, r.separation))
        assert repr(r).startswith("RadialRoot(")


def test_threshold() -> None:
    p = ss.Params()
    t = ss.radial_threshold(p, r1=R1)
    assert 0 < t.k < 1e-4  # the paper's smallest k has an equilibrium; k -> 0 has none
    assert t.separation > p.l
    assert ss.radial_threshold(p.replace(k=5.0), r1=R1).k == t.k  # p.k is ignored
    ss.radial(p.replace(k=t.k * 1.01), r1=R1)
    with pytest.raises(ss.NoEquilibriumError):
        ss.radial(p.replace(k=t.k * 0.99), r1=R1)
    assert "RadialThreshold(k=" in repr(t)


def test_along_track_and_orbit_normal() -> None:
    p = ss.Params()
    s1 = ss.along_track(p, r=7.0e6)
    assert s1.family == "along_track"
    assert s1.omega == pytest.approx(math.sqrt(p.gm / 7.0e6**3), rel=1e-15)
    assert s1.separation == pytest.approx(p.l, rel=1e-15)
    assert abs(s1.extension) < 1e-15
    assert residual(p, s1) < 1e-12
    s2 = ss.orbit_normal(p, omega=s1.omega)
    assert s2.family == "orbit_normal"
    assert s2.extension < 0  # compressed
    z1 = p.k * p.l / (p.m1 * s1.omega**2 + 2 * p.k)  # eq. 22
    assert s2.separation == pytest.approx(2 * z1, rel=1e-12)
    assert residual(p, s2) < 1e-12
    # Unequal masses too.
    q = ss.Params(m2=3.0)
    assert residual(q, ss.orbit_normal(q, omega=s1.omega)) < 1e-12


def test_stability_shapes_and_verdicts() -> None:
    p = ss.Params()
    for eq in (ss.radial(p, r1=R1), ss.along_track(p, r=R1), ss.orbit_normal(p, omega=1.078e-3)):
        st = ss.stability(p, eq)
        assert st.eigenvalues.shape == (12,)
        assert st.eigenvalues.dtype == np.complex128
        assert st.modes.shape == (8,)
        assert len(st.mode_classes) == 8
        assert st.stable == (st.verdict == "spectrally_stable")
        assert st.growth_rate == pytest.approx(float(np.max(st.modes.real)), abs=st.tolerance)
    assert ss.stability(p, ss.radial(p, r1=R1)).stable
    assert not ss.stability(p, ss.along_track(p, r=R1)).stable


def test_radial_equilibrium_stays_put_in_simulation() -> None:
    # The relative state keeps d's digits: the extension stays at the equilibrium's to
    # ~rtol relative over an orbit.
    p = ss.Params(k=0.07)
    eq = ss.radial(p, r1=R1)
    period = 2 * math.pi / eq.omega
    sol = ss.simulate(p, eq.relative_state(), (0.0, period), rtol=1e-12)
    assert sol.success
    assert np.abs(sol.extension - eq.extension).max() < 1e-6 * eq.extension
    sol_rot = ss.simulate(
        p,
        eq.state,
        (0.0, period),
        rtol=1e-12,
        frame="rotating",
        omega=eq.omega,
        formulation="rotating",
    )
    assert np.abs(sol_rot.y[:6] - eq.state[:6, None]).max() < 1e-3


@pytest.mark.parametrize(
    ("call", "exc", "pattern"),
    [
        (lambda: ss.radial(ss.Params(), r1=math.nan), ss.SpringsatError, "r1"),
        (lambda: ss.radial(ss.Params(), r1=-1.0), ss.SpringsatError, "r1"),
        (lambda: ss.radial(ss.Params(k=0.0), r1=R1), ss.SpringsatError, None),
        (lambda: ss.radial_roots(ss.Params(), r1=math.inf), ss.SpringsatError, "r1"),
        (lambda: ss.radial_threshold(ss.Params(), r1=0.0), ss.SpringsatError, "r1"),
        (lambda: ss.along_track(ss.Params(), r=math.nan), ss.SpringsatError, "r"),
        (lambda: ss.along_track(ss.Params(l=1e8), r=7e6), ss.SpringsatError, None),
        (lambda: ss.orbit_normal(ss.Params(), omega=0.0), ss.SpringsatError, "omega"),
        (lambda: ss.orbit_normal(ss.Params(), omega=-math.inf), ss.SpringsatError, "omega"),
        (lambda: ss.radial(ss.Params(), r1="far"), TypeError, None),
        (lambda: ss.stability(ss.Params(), "eq"), TypeError, None),
    ],
)
def test_equilibria_errors(call, exc: type[Exception], pattern: str | None) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(exc, match=pattern):
        call()


def test_equilibrium_seen_from_its_rotating_frame() -> None:
    # Started from the relative state (inertial), reported in the frame turning at omega:
    # the points stay at the equilibrium's rotating-frame positions.
    p = ss.Params(k=0.07)
    eq = ss.radial(p, r1=R1)
    period = 2 * math.pi / eq.omega
    sol = ss.simulate(
        p,
        eq.relative_state(),
        (0.0, period),
        rtol=1e-12,
        frame="rotating",
        omega=eq.omega,
        t_eval=np.linspace(0.0, period, 11),
    )
    assert sol.success
    # rtol 1e-12 of the orbit's 7e6 m, over ~1e3 steps: 1e-2 m at most; the velocities
    # stay near zero by w times that.
    assert np.abs(sol.y[:6] - eq.state[:6, None]).max() < 1e-2
    assert np.abs(sol.y[6:]).max() < 1e-2 * eq.omega * 10
    assert np.abs(sol.pitch).max() < 1e-9
    assert repr(sol).startswith("Solution(status=0")
    assert repr(eq).startswith("Equilibrium(family='radial'")
    # `kind` is the family's deprecated name.
    with pytest.warns(DeprecationWarning, match="use Equilibrium.family"):
        assert eq.kind == eq.family
