"""solve_ivp's conventions: scipy's method names, tolerances safe for scipy's habits, settings a
method does not use refused by name, an Equilibrium as the start.

The references are independent runs: dop853 at rtol 1e-13 (some four orders of magnitude
below dopri5's default errors here), scipy's frame rotation for the inertial state, and the
equilibrium's own separation (constant on a stationary motion).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import problems
import springsat as ss

P = ss.Params(k=0.07, mu=0.01)
R1 = problems.R1


def tumbling() -> tuple[ss.RelativeState, float]:
    """The tumbling start near the radial motion at R1 (problems.tumbling), and its period."""
    rel, _, period = problems.tumbling(P)
    return rel, period


def orbit(**options: object) -> ss.Solution:
    start, period = tumbling()
    t_eval = np.linspace(0.0, period, 201)
    sol = ss.simulate(P, start, (0.0, period), t_eval=t_eval, **options)  # type: ignore[arg-type]
    assert sol.status == 0, sol.message
    return sol


def dopri5_orbit(**options: object) -> ss.Solution:
    """orbit() with dopri5 named: the figures measured below are its own, where the default
    method ("auto") runs dop853 with P's friction."""
    return orbit(method="dopri5", **options)


def separation_error(sol: ss.Solution, reference: ss.Solution) -> float:
    d = sol.relative.T[:, 3:6] - reference.relative.T[:, 3:6]
    return float(np.linalg.norm(d, axis=1).max())


@pytest.fixture(scope="module")
def reference() -> ss.Solution:
    return orbit(method="dop853", rtol=1e-13)


@pytest.fixture(scope="module")
def default() -> ss.Solution:
    return dopri5_orbit()


# ---- method names ----


@pytest.mark.parametrize(
    ("spelling", "native"),
    [("RK45", "dopri5"), ("rk45", "dopri5"), ("Dopri5", "dopri5"), ("DOP853", "dop853")],
)
def test_scipys_method_names_are_the_native_methods(spelling: str, native: str) -> None:
    start, _ = tumbling()
    a = ss.simulate(P, start, (0.0, 600.0), method=spelling)  # type: ignore[arg-type]
    b = ss.simulate(P, start, (0.0, 600.0), method=native)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.y, b.y)
    assert (a.nfev, a.naccepted) == (b.nfev, b.naccepted)


def test_fixed_step_names_in_any_case() -> None:
    start, _ = tumbling()
    a = ss.simulate(P, start, (0.0, 60.0), method="RK4", dt=1.0)  # type: ignore[arg-type]
    b = ss.simulate(P, start, (0.0, 60.0), method="rk4", dt=1.0)
    np.testing.assert_array_equal(a.y, b.y)
    p0 = P.replace(mu=0.0)
    c = ss.simulate(p0, start, (0.0, 60.0), method="Stormer", dt=1.0)  # type: ignore[arg-type]
    assert c.success and c.naccepted == 60


def test_an_unknown_method_lists_the_accepted_names() -> None:
    start, _ = tumbling()
    with pytest.raises(ss.InvalidSettingError, match="method") as info:
        ss.simulate(P, start, (0.0, 60.0), method="RK23")  # type: ignore[arg-type]
    for name in ("RK23", "RK45", "dopri5", "DOP853", "RK4", "stormer"):
        assert name in str(info.value)


# ---- tolerances ----


def test_a_scalar_atol_keeps_the_separations_default_precision(
    default: ss.Solution, reference: ss.Solution
) -> None:
    default_error = separation_error(default, reference)
    # Dopri5 keeps the separation to about rtol (|d| + l) = 4e-9 m per step; the errors of
    # its ~4500 steps add up to at most 4500 times that (measured 4.0e-9 m).
    assert default_error < default.naccepted * 1e-9 * 4.2
    # scipy's habit: one number. It sets the centre of mass's blocks; the separation's error
    # stays at the default's level (measured 4.018e-9 m against 4.019e-9 m) ...
    scalar = separation_error(dopri5_orbit(atol=1e-6), reference)
    assert scalar < 1.5 * default_error, (scalar, default_error)
    # ... where the same number on every component, as solve_ivp reads it, loses the
    # separation's digits to an orbit-sized tolerance (measured 1.2e-4 m).
    everywhere = separation_error(dopri5_orbit(atol=np.full(12, 1e-6)), reference)
    assert everywhere > 100 * default_error, (everywhere, default_error)


def test_per_block_tolerances_by_name(default: ss.Solution, reference: ss.Solution) -> None:
    # The separation's blocks at 1e-13 (m, m/s), 20000 and 22 times below their defaults
    # (rtol |d| = 2e-9 m, and rtol times the separation's turning speed 2.2e-3 m/s): more
    # steps and a separation error smaller by more than two (measured 5929 steps against
    # 4531, 1.4e-9 m against 4.0e-9 m; crates/core/tests/tolerances.rs the same).
    tight = dopri5_orbit(atol={"separation_vector": 1e-13, "separation_velocity": 1e-13})
    assert tight.naccepted > default.naccepted * 6 // 5
    assert separation_error(tight, reference) < separation_error(default, reference) / 2
    # The centre of mass's blocks named alone are the scalar's rule, to the bit.
    com = dopri5_orbit(atol={"com": 1e-6, "com_velocity": 1e-6})
    np.testing.assert_array_equal(com.relative, dopri5_orbit(atol=1e-6).relative)
    # An empty dict keeps every default.
    np.testing.assert_array_equal(dopri5_orbit(atol={}).relative, default.relative)


def test_the_absolute_formulations_take_their_own_block_names() -> None:
    start, _ = tumbling()
    run = lambda atol: ss.simulate(P, start, (0.0, 600.0), formulation="inertial", atol=atol)  # noqa: E731
    # In the absolute formulations every block is at the orbit's scale: a scalar is every block.
    scalar = run(1e-4)
    np.testing.assert_array_equal(scalar.y, run(np.full(12, 1e-4)).y)
    np.testing.assert_array_equal(scalar.y, run(dict.fromkeys(("r1", "r2", "v1", "v2"), 1e-4)).y)
    with pytest.raises(ss.InvalidSettingError, match="atol") as info:
        run({"com": 1e-4})
    assert "'com'" in str(info.value) or '"com"' in str(info.value)
    assert "r1" in str(info.value) and "v2" in str(info.value)


@pytest.mark.parametrize(
    ("atol", "exc", "pattern"),
    [
        ({"separation": 1e-9}, ss.InvalidSettingError, "separation_vector"),
        ({"r1": 1e-9}, ss.InvalidSettingError, "unknown block"),
        ({1: 1e-9}, TypeError, "block names"),
        ({"com": [1e-9, 1e-9, 1e-9]}, ss.InvalidSettingError, 'atol\\["com"\\]'),
        ({"com": "tight"}, TypeError, "atol"),
        ({"com": -1.0}, ss.InvalidSettingError, "atol"),
        (math.nan, ss.InvalidSettingError, "atol"),
        (np.ones(6), ss.InvalidSettingError, "shape"),
    ],
)
def test_bad_tolerances_are_refused_by_name(
    atol: object, exc: type[Exception], pattern: str
) -> None:
    start, _ = tumbling()
    with pytest.raises(exc, match=pattern):
        ss.simulate(P, start, (0.0, 60.0), atol=atol)  # type: ignore[arg-type]


@pytest.mark.parametrize("method", ["rk4", "stormer"])
@pytest.mark.parametrize(
    "setting", [{"rtol": 1e-9}, {"atol": 1e-6}, {"first_step": 1.0}, {"max_step": 1.0}]
)
def test_settings_a_fixed_step_method_does_not_use_are_errors(
    method: str, setting: dict[str, float]
) -> None:
    start, _ = tumbling()
    p0 = P.replace(mu=0.0)
    (name,) = setting
    with pytest.raises(ss.InvalidSettingError, match=name) as info:
        ss.simulate(p0, start, (0.0, 60.0), method=method, dt=1.0, **setting)  # type: ignore[arg-type]
    assert "adaptive methods only" in str(info.value)
    # Not given, nothing is refused.
    assert ss.simulate(p0, start, (0.0, 60.0), method=method, dt=1.0).success  # type: ignore[arg-type]


def test_rtol_none_is_the_documented_default() -> None:
    start, _ = tumbling()
    a = ss.simulate(P, start, (0.0, 600.0))
    b = ss.simulate(P, start, (0.0, 600.0), rtol=1e-9)
    c = ss.simulate(P, start, (0.0, 600.0), rtol=None)
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.y, c.y)


# ---- an Equilibrium as the start ----


@pytest.mark.parametrize("family", ["radial", "along_track", "orbit_normal"])
def test_the_inertial_state_is_the_rotating_state_seen_from_the_inertial_frame(
    family: str,
) -> None:
    p = ss.Params(k=0.07)
    eq = {
        "radial": lambda: ss.radial(p, r1=R1),
        "along_track": lambda: ss.along_track(p, r=R1),
        "orbit_normal": lambda: ss.orbit_normal(p, omega=ss.radial(p, r1=R1).omega),
    }[family]()
    y = eq.inertial_state()
    assert y.shape == (12,)
    # At t = 0 the frames coincide: the positions are the same, and a point at rest in the
    # rotating frame moves at w x r in the inertial one (the frame conversion's own rule).
    np.testing.assert_array_equal(y[:6], eq.state[:6])
    np.testing.assert_allclose(ss.to_inertial(eq.state, eq.omega, 0.0), y, rtol=1e-15, atol=0)
    w = np.array([0.0, 0.0, eq.omega])
    np.testing.assert_allclose(y[6:9], np.cross(w, y[0:3]), rtol=1e-15)
    np.testing.assert_allclose(y[9:12], np.cross(w, y[3:6]), rtol=1e-15)


def test_simulate_from_an_equilibrium_stays_on_it() -> None:
    p = ss.Params(k=0.07)
    eq = ss.radial(p, r1=R1)
    period = 2 * math.pi / eq.omega
    t_eval = np.linspace(0.0, period, 101)
    sol = ss.simulate(p, eq, (0.0, period), method="dop853", rtol=1e-13, t_eval=t_eval)
    assert sol.status == 0, sol.message
    # Exactly its relative state, to the bit.
    same = ss.simulate(
        p, eq.relative_state(), (0.0, period), method="dop853", rtol=1e-13, t_eval=t_eval
    )
    np.testing.assert_array_equal(sol.relative, same.relative)
    # On a stationary motion the separation is constant: dop853 at rtol 1e-13 keeps it to
    # about rtol (|d| + l) = 4e-13 m per step, local errors that do not add up coherently
    # on it: a random walk over its ~2600 steps (measured: 1.4e-14 m, 32 ulps of |d|).
    assert np.abs(sol.separation - eq.separation).max() < 4e-13 * math.sqrt(sol.naccepted)
    # From the inertial state the absolute positions have rounded d to about an ulp of the
    # orbit's 7e6 m (9e-10 m); the run follows the equilibrium to a few of those (measured
    # 2.9e-10 m), and the relative start's positions to well below a micrometre (measured
    # 5e-8 m, the rounded start's offset carried along the orbit).
    absolute = ss.simulate(
        p, eq.inertial_state(), (0.0, period), method="dop853", rtol=1e-13, t_eval=t_eval
    )
    assert absolute.status == 0, absolute.message
    assert np.abs(absolute.separation - eq.separation).max() < 8 * np.spacing(R1)
    np.testing.assert_allclose(absolute.y[:6], sol.y[:6], rtol=0, atol=1e-6)
    # The rotating-frame state with zero velocities is not an inertial start: it falls.
    fallen = ss.simulate(p, eq.state, (0.0, period))
    assert fallen.status == 1 and fallen.t_events[0].size == 1


# ---- conversions ----


def test_to_xarray_names_every_component_and_unit() -> None:
    pytest.importorskip("xarray")
    sol = orbit(rtol=1e-10)
    n = len(sol.t)
    ds = sol.to_xarray()
    assert dict(ds.sizes) == {"time": n, "component": 12, "relative_component": 12}
    np.testing.assert_array_equal(ds["time"].values, sol.t)
    assert ds["time"].attrs["units"] == "s"
    y, rel = sol.y.T, sol.relative.T
    np.testing.assert_array_equal(ds["y"].sel(component="v2_z").values, y[:, 11])
    np.testing.assert_array_equal(ds["y"].values, y)
    np.testing.assert_array_equal(
        ds["relative"].sel(relative_component="separation_vector_y").values, rel[:, 4]
    )
    assert list(ds["unit"].values) == ["m"] * 6 + ["m/s"] * 6
    for name, unit in [("separation", "m"), ("extension", "m"), ("pitch", "rad"), ("roll", "rad")]:
        np.testing.assert_array_equal(ds[name].values, getattr(sol, name))
        assert ds[name].attrs["units"] == unit
    # The separation is the norm of the separation vector, and the extension that less l.
    d = (
        ds["relative"]
        .sel(
            relative_component=["separation_vector_x", "separation_vector_y", "separation_vector_z"]
        )
        .values
    )
    np.testing.assert_allclose(ds["separation"].values, np.linalg.norm(d, axis=1), rtol=1e-15)
    # numpy's norm and the core's may each round |d| by half an ulp (4.4e-16 m at 2 m).
    np.testing.assert_allclose(
        ds["extension"].values, np.linalg.norm(d, axis=1) - P.l, rtol=0, atol=np.spacing(2.0)
    )
    assert (ds.attrs["status"], ds.attrs["nfev"]) == (sol.status, sol.nfev)


def test_to_pandas_is_indexed_by_time() -> None:
    pytest.importorskip("pandas")
    sol = orbit(rtol=1e-10)
    n = len(sol.t)
    df = sol.to_pandas()
    assert df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), sol.t)
    assert df.shape == (n, 28)
    np.testing.assert_array_equal(df["r1_x"].to_numpy(), sol.y.T[:, 0])
    np.testing.assert_array_equal(df["separation_velocity_z"].to_numpy(), sol.relative.T[:, 11])
    np.testing.assert_array_equal(df["roll"].to_numpy(), sol.roll)
    assert df.attrs["units"]["com_velocity_x"] == "m/s"
    assert df.attrs["units"]["pitch"] == "rad"
    assert df.attrs["units"]["t"] == "s"


@pytest.mark.parametrize(("method", "module"), [("to_xarray", "xarray"), ("to_pandas", "pandas")])
def test_a_missing_extra_is_named(
    method: str, module: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    sol = orbit(rtol=1e-6)
    monkeypatch.setitem(__import__("sys").modules, module, None)
    with pytest.raises(ImportError, match=r"springsat\[xarray\]") as info:
        getattr(sol, method)()
    assert module in str(info.value)


def test_the_chunk_runner_reads_tolerances_and_methods_as_simulate() -> None:
    from springsat import _springsat as native

    start, _ = tumbling()
    t_eval = np.linspace(0.0, 600.0, 7)
    for options in (
        {"atol": 1e-6},
        {"atol": {"separation_vector": 1e-13}, "method": "DOP853"},
        {"method": "RK4", "dt": 2.0},
    ):
        chunk = native._simulate_chunk([P], [start], (0.0, 600.0), t_eval=t_eval, **options)  # type: ignore[arg-type]
        sol = ss.simulate(P, start, (0.0, 600.0), t_eval=t_eval, **options)  # type: ignore[arg-type]
        np.testing.assert_array_equal(chunk["y"][0], sol.y)
    with pytest.raises(ss.InvalidSettingError, match="rtol"):
        native._simulate_chunk([P], [start], (0.0, 600.0), method="rk4", dt=1.0, rtol=1e-9)


def test_an_ensemble_stored_to_disk_takes_per_block_tolerances(tmp_path: object) -> None:
    pytest.importorskip("zarr")
    start, _ = tumbling()
    t_eval = np.linspace(0.0, 600.0, 7)
    atol = {"separation_vector": 1e-13, "com": 1e-6}
    store = str(tmp_path) + "/runs.zarr"
    ens = ss.simulate_many(P, [start, start], (0.0, 600.0), t_eval=t_eval, atol=atol, store=store)
    sol = ss.simulate(P, start, (0.0, 600.0), t_eval=t_eval, atol=atol)
    np.testing.assert_array_equal(ens[1].y, sol.y)
    # The same blocks in another order are the same run: the store is resumed, not refused.
    again = ss.simulate_many(
        P, [start, start], (0.0, 600.0), t_eval=t_eval, atol=dict(reversed(atol.items())),
        store=store,
    )  # fmt: skip
    np.testing.assert_array_equal(again[0].y, sol.y)
