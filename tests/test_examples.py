"""The scripts in examples/ run at their small size, write their figures, and what they print
or compute agrees with an independent check (the paper's numbers, the equations of
docs/PHYSICS.md written in numpy, scipy's integrator, the invariants)."""

from __future__ import annotations

import pathlib
import runpy
from typing import Any

import numpy as np
import pytest

import springsat as ss

from reference import energy, inertial_rhs, split

EXAMPLES = pathlib.Path(__file__).parent.parent / "examples"
TESTED = {
    "paper_table",
    "stability_map",
    "monte_carlo",
    "deviation_precision",
    "dask_run",
    "events_dense",
}


def run_example(name: str, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> Any:
    """Runs examples/NAME.py as a script at its small size in tmp_path; returns its globals
    after checking that it wrote its figure NAME.png."""
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SPRINGSAT_EXAMPLE_SIZE", "small")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__main__")
    figure = tmp_path / f"{name}.png"
    assert figure.stat().st_size > 10_000, f"{figure} is nearly empty"
    return namespace


def test_every_example_is_tested() -> None:
    assert {path.stem for path in EXAMPLES.glob("*.py")} == TESTED


def test_paper_table(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    ns = run_example("paper_table", tmp_path, monkeypatch)
    out = capsys.readouterr().out
    # The printed rows, rounded to the millimetre as the paper prints them, are the paper's.
    for k, (paper_r2, paper_separation) in ns["PAPER"].items():
        row = next(line.split() for line in out.splitlines() if line.split()[:1] == [f"{k:.4f}"])
        assert round(float(row[1]), 3) == paper_r2, row
        assert round(float(row[2]), 3) == paper_separation, row
    p, r1 = ns["p"], ns["R1"]
    # S3: eqs. (12) and (13) of docs/PHYSICS.md, written here from the page.
    s3 = ns["s3"]
    r2, w2 = s3.r2, s3.omega**2
    spring = p.k * (r1 - r2 - p.l)
    scale = p.gm / r1**2  # the gravity per unit mass, m/s^2
    assert abs(w2 * r1 - p.gm / r1**2 - spring / p.m1) <= 1e-13 * scale
    assert abs(w2 * r2 - p.gm / r2**2 + spring / p.m2) <= 1e-13 * scale
    w2_13 = p.gm * (p.m1 * r2**2 + p.m2 * r1**2) / (r1**2 * r2**2 * (p.m1 * r1 + p.m2 * r2))
    assert w2 == pytest.approx(w2_13, rel=1e-14)
    # S1: both points on the circle r, w^2 = GM/r^3, the spring unstressed.
    s1 = ns["s1"]
    assert s1.omega**2 == pytest.approx(p.gm / 7.0e6**3, rel=1e-14)
    assert s1.separation == pytest.approx(p.l, rel=1e-14)
    # S2 with equal masses: eq. (22) from k, l and w.
    s2 = ns["s2"]
    z1 = p.k * p.l / (p.m1 * s2.omega**2 + 2 * p.k)
    assert s2.separation == pytest.approx(2 * z1, rel=1e-12)
    # The verdicts the README states: the radial motion stable, the other two unstable.
    verdicts = {eq.family: ss.stability(p, eq).verdict for eq in (s1, s2, s3)}
    assert verdicts == {
        "along_track": "unstable",
        "orbit_normal": "unstable",
        "radial": "spectrally_stable",
    }
    # The threshold: no radial motion just below it, one just above.
    k_min = ns["threshold"].k
    with pytest.raises(ss.NoEquilibriumError):
        ss.radial(p.replace(k=0.999 * k_min), r1=r1)
    ss.radial(p.replace(k=1.001 * k_min), r1=r1)


def test_stability_map(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ns = run_example("stability_map", tmp_path, monkeypatch)
    m, k, r1 = ns["m"], ns["k"][:, 0], ns["r1"]
    # A cell has a radial motion exactly when its k is above the family's threshold at its
    # r1, which radial_threshold finds from the fold of the quartic's roots, not by solving.
    for j, r in enumerate(r1):
        threshold = ss.radial_threshold(ns["p"], r1=r).k
        np.testing.assert_array_equal(m.exists[:, j], k > threshold, err_msg=f"r1 = {r}")
    assert m.exists.any() and not m.exists.all()
    assert np.all(np.isnan(m.omega[~m.exists]))


def test_monte_carlo(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    integrate = pytest.importorskip("scipy.integrate")
    ns = run_example("monte_carlo", tmp_path, monkeypatch)
    p, ens, T = ns["p"], ns["ens"], ns["T"]
    assert ens.success.all()
    # Run 0 again with scipy's DOP853 on eq. (4) written in numpy, in the centre of mass R
    # and the separation d (scipy's absolute coordinates would round d to about 1e-9 m and
    # drift by more than 1e-7 m over the orbit). The maximum over a 0.25 s grid is below the
    # true one by at most A (pi 0.25 / P)^2 / 2 = 2e-8 m for the separation's oscillation
    # (period P = 2 pi / sqrt(k / m_red) = 444 s, amplitude A below 0.2 m).
    share1, share2 = p.m1 / p.total_mass, p.m2 / p.total_mass

    def relative_rhs(t: float, z: np.ndarray) -> np.ndarray:
        com, d, com_velocity, dv = z[0:3], z[3:6], z[6:9], z[9:12]
        y = np.concatenate(
            [
                com + share2 * d,
                com - share1 * d,
                com_velocity + share2 * dv,
                com_velocity - share1 * dv,
            ]
        )
        a1, a2 = inertial_rhs(p, y)[6:9], inertial_rhs(p, y)[9:12]
        return np.concatenate([com_velocity, dv, share1 * a1 + share2 * a2, a1 - a2])

    atol = np.repeat([1e-4, 1e-11, 1e-7, 1e-12], 3)
    ref = integrate.solve_ivp(
        relative_rhs, (0.0, T), ns["starts"][0].array, method="DOP853", rtol=1e-10, atol=atol,
        dense_output=True,
    )  # fmt: skip
    assert ref.success
    separation = np.linalg.norm(ref.sol(np.arange(0.0, T, 0.25))[3:6], axis=0)
    low, high = ens.extremes["separation"][0]
    assert low == pytest.approx(separation.min(), abs=1e-7)
    assert high == pytest.approx(separation.max(), abs=1e-7)
    # The last separation: both runs control it to rtol 1e-10 of 2 m per step.
    np.testing.assert_allclose(ens[0].relative_final[3:6], ref.y[3:6, -1], rtol=0, atol=2e-8)


def test_deviation_precision(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ns = run_example("deviation_precision", tmp_path, monkeypatch)
    for k, relative, deviation in zip(ns["ks"], ns["relative"], ns["deviation"]):
        # The reference is a stationary motion: its separation satisfies eq. (12).
        p = ss.Params(k=k)
        eq = ss.radial(p, r1=7_000_002.0)
        r1, w2 = 7_000_002.0, eq.omega**2
        spring = k * (eq.separation - p.l)
        assert abs(w2 * r1 - p.gm / r1**2 - spring / p.m1) <= 1e-13 * p.gm / r1**2
        # A few ulps in the deviation formulation (crates/core/tests/deviation.rs holds the
        # same bounds over 10 orbits: 4 ulps, 10 for the softest spring, which answers most
        # to the rounding of its forces), where the relative formulation drifts by tens to
        # thousands.
        assert deviation <= (10.0 if k < 1e-2 else 4.0), f"k = {k}"
        assert relative > 10.0 * max(deviation, 1.0), f"k = {k}"


@pytest.mark.timeout(180)
def test_dask_run(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("dask.distributed")
    ns = run_example("dask_run", tmp_path, monkeypatch)
    assert "equal bit for bit to the runs in process: True" in capsys.readouterr().out
    ens, p = ns["on_cluster"], ns["p"]
    assert ens.success.all()
    # No friction: each run keeps its energy (DOP853 at rtol 1e-9 over two orbits: the
    # energy's relative error is of the order of rtol).
    e0 = energy(p, np.array([s.to_state(p) for s in ns["starts"]]))
    np.testing.assert_allclose(energy(p, ens.y_final), e0, rtol=1e-8)


def test_events_dense(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ns = run_example("events_dense", tmp_path, monkeypatch)
    p, sol = ns["p"], ns["sol"]
    slack_states = np.asarray(sol.y_events[1])
    assert len(slack_states) > 10
    # At a slack event the spring's tension, eq. (19)'s F = k (1 - l/rho) + mu (d'.d)/rho^2
    # times rho (N), is zero; the absolute states round d to about 1e-9 m, so F rho is known
    # to k 1e-9 plus mu 1e-9 |d'| / rho.
    r1, r2, v1, v2 = split(slack_states)
    d, dv = r1 - r2, v1 - v2
    rho = np.linalg.norm(d, axis=-1)
    tension = p.k * (rho - p.l) + p.mu * np.sum(d * dv, axis=-1) / rho
    assert np.abs(tension).max() < 1e-9
    # At a periapsis the centre of mass's radial velocity R.V is zero.
    periapses = np.asarray(sol.y_events[2])
    assert len(periapses) == 2 and sol.t_final == sol.t_events[2][-1]
    r1, r2, v1, v2 = split(periapses)
    com = (p.m1 * r1 + p.m2 * r2) / p.total_mass
    velocity = (p.m1 * v1 + p.m2 * v2) / p.total_mass
    radial_speed = np.sum(com * velocity, axis=-1) / np.linalg.norm(com, axis=-1)
    assert np.abs(radial_speed).max() < 1e-6 * np.linalg.norm(velocity, axis=-1).max()
    # The callable's events: A1's z at 1 mm, rising.
    for y in sol.y_events[3]:
        assert y[2] == pytest.approx(1e-3, abs=1e-12)
    # The dense output at the events' times is the events' states.
    for t, y in zip(sol.t_events[1], sol.y_events[1]):
        np.testing.assert_allclose(sol.sol(t), y, rtol=1e-12, atol=1e-9)
