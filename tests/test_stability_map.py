"""springsat.stability_map: each cell against ss.stability of the same parameters, existence
against radial_threshold, broadcasting, the NaN marker, errors, pickling, xarray, friction, a
simulation's decay against decay_rate and pitch_decay_rate, the figure (its default quantity,
unsorted, constant and empty axes), Ctrl-C."""

from __future__ import annotations

import _thread
import copy
import math
import pickle
import threading
from typing import Any

import numpy as np
import pytest

import springsat as ss
from problems import R1

FLOATS = ("omega", "separation", "extension", "growth_rate", "decay_rate")
MODES = ("pitch", "roll", "stretch")
MODE_FLOATS = tuple(f"{m}_{q}" for m in MODES for q in ("frequency", "decay_rate"))
MODE_FIELDS = (*MODE_FLOATS, *(f"{m}_rate_status" for m in MODES))
FAMILY_CALLS: dict[str, Any] = {
    "radial": lambda p, at: ss.radial(p, r1=at),
    "along_track": lambda p, at: ss.along_track(p, r=at),
    "orbit_normal": lambda p, at: ss.orbit_normal(p, omega=at),
}
STATUS_OF_ERROR = {
    ss.NoEquilibriumError: "no_member",
    ss.NotConvergedError: "not_converged",
    ss.InvalidParameterError: "invalid_parameter",
}


def assert_cells_equal_serial_calls(m: ss.StabilityMap) -> None:
    """Every cell against the serial calls of its family and ss.stability, bit for bit."""
    call = FAMILY_CALLS[m.family]
    for index in np.ndindex(m.shape):
        p = m.cell_params(index)
        at = float(m.at[index])
        try:
            eq = call(p, at)
            st = ss.stability(p, eq)
        except ss.SpringsatError as error:
            assert not m.exists[index], index
            assert m.message[index] == str(error)
            assert m.status[index] == STATUS_OF_ERROR[type(error)]
            for mode in MODES:
                assert getattr(m, f"{mode}_rate_status")[index] == "absent"
            continue
        assert m.exists[index], (index, m.message[index])
        assert m.status[index] == "exists" and m.message[index] == ""
        assert m.omega[index] == eq.omega
        assert m.separation[index] == eq.separation
        assert m.extension[index] == eq.extension
        assert m.growth_rate[index] == st.growth_rate
        assert m.decay_rate[index] == st.decay_rate
        assert m.n_neutral[index] == st.n_neutral
        assert m.stable[index] == st.stable
        for name in MODE_FIELDS:
            ours, theirs = getattr(m, name)[index], getattr(st, name)
            assert ours == theirs or (ours != ours and theirs != theirs), (index, name)


def test_each_radial_cell_equals_stability_of_its_parameters() -> None:
    m = ss.stability_map(
        ss.Params(),
        "radial",
        k=np.logspace(-6, 2, 9)[:, None, None],
        mu=np.array([0.0, 1e-3, 1.0])[:, None],
        at=[6.6e6, R1, 4.2e7],
        m2=3.0,
    )
    assert m.shape == (9, 3, 3)
    assert {"exists", "no_member"} <= set(m.status.ravel())
    assert_cells_equal_serial_calls(m)


def test_each_along_track_and_orbit_normal_cell_equals_stability() -> None:
    along = ss.stability_map(
        ss.Params(mu=1e-2), "along_track", l=[0.5, 2.0, 2e7], at=[[6.0e6], [7.0e6], [4.2e7]]
    )
    assert along.shape == (3, 3)
    assert not along.exists.all() and along.exists.any()
    assert_cells_equal_serial_calls(along)
    normal = ss.stability_map(
        ss.Params(), "orbit_normal", m2=[10.0, 4.0], k=[[0.0], [1e-3]], at=[[1e-4], [1.078e-3]]
    )
    assert normal.shape == (2, 2)
    assert not normal.exists[0].any() and normal.exists[1].all()
    assert_cells_equal_serial_calls(normal)


def test_exists_exactly_above_the_radial_threshold() -> None:
    r1 = np.array([6.6e6, R1, 2.0e7, 4.2e7])
    k_star = np.array([ss.radial_threshold(ss.Params(), r1=r).k for r in r1])
    factors = np.array([0.5, 0.99, 0.999999, 1.0, 1.000001, 1.01, 3.0, 1e4])
    m = ss.stability_map(ss.Params(), "radial", k=factors[:, None] * k_star, at=r1)
    np.testing.assert_array_equal(m.exists, np.broadcast_to(factors[:, None] > 1.0, m.shape))
    assert set(m.status[~m.exists]) == {"no_member"}
    assert all("threshold" in text for text in m.message[~m.exists])


def test_broadcasting_rules() -> None:
    p = ss.Params(mu=1e-3)
    m = ss.stability_map(p, "radial", k=[[1e-3], [1e-2], [1e-1]], at=[6.6e6, R1, 1e7, 4e7])
    assert m.shape == (3, 4) and m.exists.shape == (3, 4)
    assert m.dims() == ["k", "at"]
    np.testing.assert_array_equal(m.at[2], [6.6e6, R1, 1e7, 4e7])
    np.testing.assert_array_equal(m.grid["k"][:, 1], [1e-3, 1e-2, 1e-1])
    # A third key adds a leading axis; a scalar at and no grid give one cell of shape ().
    m3 = ss.stability_map(p, "radial", k=[[1e-3], [1e-2]], mu=[[[0.0]], [[1.0]]], at=[R1, 1e7])
    assert m3.shape == (2, 2, 2)
    assert m3.dims() == ["mu", "k", "at"]
    assert m3.cell_params((1, 0, 1)) == p.replace(mu=1.0, k=1e-3) and m3.at[1, 0, 1] == 1e7
    one = ss.stability_map(p, "radial", at=R1)
    assert one.shape == () and bool(one.exists)
    assert one.decay_rate == ss.stability(p, ss.radial(p, r1=R1)).decay_rate
    # Integer arrays are numbers too; an empty axis gives an empty map.
    assert ss.stability_map(p, "radial", at=[7_000_000, 8_000_000]).exists.all()
    assert ss.stability_map(p, "radial", k=np.empty((0, 1)), at=[R1, 1e7]).shape == (0, 2)
    with pytest.raises(ss.InvalidSettingError, match=r"`k`: its shape \(2,\).*at \(3,\)"):
        ss.stability_map(p, "radial", k=[1e-3, 1e-2], at=[R1, 1e7, 2e7])
    with pytest.raises(ss.InvalidSettingError, match=r"`mu`.*\(4,\).*at \(3,\), k \(2, 1\)"):
        ss.stability_map(p, "radial", k=[[1e-3], [1e-2]], at=[R1, 1e7, 2e7], mu=[0, 1, 2, 3])


def test_nan_only_where_the_motion_does_not_exist() -> None:
    m = ss.stability_map(
        ss.Params(mu=1e-3),
        "radial",
        k=np.logspace(-6, 1, 15)[:, None],
        at=np.linspace(6.0e6, 4.2e7, 7),
    )
    assert m.exists.any() and not m.exists.all()
    for name in FLOATS:
        values = getattr(m, name)
        assert values.dtype == np.float64
        np.testing.assert_array_equal(np.isnan(values), ~m.exists, err_msg=name)
        assert np.isfinite(values[m.exists]).all(), name
    np.testing.assert_array_equal(m.n_neutral[~m.exists], -1)
    assert (m.n_neutral[m.exists] >= 0).all() and (m.n_neutral[m.exists] <= 8).all()
    assert not m.stable[~m.exists].any()
    # Per mode: NaN exactly where there is no number (no motion, undetermined, absent).
    for mode in MODES:
        status = getattr(m, f"{mode}_rate_status")
        rate = getattr(m, f"{mode}_decay_rate")
        assert set(status.ravel()) <= {"determined", "undetermined", "exactly_neutral", "absent"}
        np.testing.assert_array_equal(status[~m.exists], "absent")
        np.testing.assert_array_equal(
            np.isnan(rate), np.isin(status, ["undetermined", "absent"]), err_msg=mode
        )
        np.testing.assert_array_equal(
            np.isnan(getattr(m, f"{mode}_frequency")), ~m.exists, err_msg=mode
        )
    np.testing.assert_array_equal(m.roll_rate_status[m.exists], "exactly_neutral")


@pytest.mark.parametrize(
    ("kwargs", "exc", "pattern"),
    [
        ({"foo": [1.0]}, ss.InvalidParameterError, r"unknown grid key `foo`.*k, l, mu"),
        ({"k": [1e-3, 1e-2, -1.0]}, ss.InvalidParameterError, r"`k`.*negative.*index \(2,\)"),
        ({"m1": [[10.0, math.nan]]}, ss.InvalidParameterError, r"`m1`.*finite.*index \(0, 1\)"),
        ({"at": [R1, 0.0]}, ss.InvalidParameterError, r"`at` \(r1\) = 0\.0 at index \(1,\)"),
        ({"at": [[R1], [math.inf]]}, ss.InvalidParameterError, r"`at`.*index \(1, 0\)"),
        ({"family": "spiral"}, ss.InvalidSettingError, r"`family`.*spiral"),
        ({"workers": 0}, ss.InvalidSettingError, r"`workers`.*at least 1"),
        ({"k": ["a", "b"]}, TypeError, r"`k`.*real numbers"),
        ({"at": "far"}, TypeError, r"`at`.*real numbers"),
        ({"params": {"k": 1.0}}, TypeError, r"`params` must be a Params"),
    ],
)
def test_errors_name_the_key_and_the_index(
    kwargs: dict[str, Any], exc: type[Exception], pattern: str
) -> None:
    arguments: dict[str, Any] = {"params": ss.Params(), "family": "radial", "at": R1, **kwargs}
    params = arguments.pop("params")
    family = arguments.pop("family")
    with pytest.raises(exc, match=pattern):
        ss.stability_map(params, family, **arguments)


def test_native_cells_check_their_arguments() -> None:
    cells = ss._springsat._stability_cells
    with pytest.raises(ss.InvalidSettingError, match="`params`: has 2 entries"):
        cells([ss.Params(), ss.Params()], "radial", [R1, R1, R1])
    with pytest.raises(ss.InvalidSettingError, match="`at`"):
        cells([ss.Params()], "radial", [[R1]])
    with pytest.raises(TypeError, match=r"params\[1\]"):
        cells([ss.Params(), "p"], "radial", [R1])
    out = cells([ss.Params()], "radial", [R1, -1.0])
    assert out["status"].tolist() == [0, 3]  # exists; invalid parameter (the core's rule)
    assert "`r1`" in out["message"][1]


def test_workers_give_identical_maps() -> None:
    grid = {"k": np.logspace(-5, 0, 8)[:, None], "at": np.linspace(6.6e6, 4.2e7, 5)}
    one = ss.stability_map(ss.Params(mu=0.1), "radial", workers=1, **grid)
    two = ss.stability_map(ss.Params(mu=0.1), "radial", workers=2, **grid)
    every = ss.stability_map(ss.Params(mu=0.1), "radial", **grid)
    for other in (two, every):
        for name in (
            *FLOATS,
            *MODE_FIELDS,
            "n_neutral",
            "stable",
            "exists",
            "status_code",
            "message",
        ):
            np.testing.assert_array_equal(getattr(one, name), getattr(other, name), err_msg=name)


def test_pickles_and_copies() -> None:
    m = ss.stability_map(ss.Params(mu=1e-3), "radial", k=[[1e-5], [1e-3]], at=[R1, 2e7])
    for clone in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m), copy.copy(m)):
        assert clone.family == m.family and clone.params == m.params and clone.shape == m.shape
        for name in (*FLOATS, *MODE_FIELDS, "n_neutral", "stable", "exists", "status", "at"):
            np.testing.assert_array_equal(getattr(clone, name), getattr(m, name), err_msg=name)
        np.testing.assert_array_equal(clone.message, m.message)
    assert repr(m) == "StabilityMap(family='radial', shape=(2, 2), exists=3/4, stable=3)"


def test_to_xarray() -> None:
    pytest.importorskip("xarray")
    k = np.logspace(-5, -1, 4)
    r1 = np.array([6.6e6, R1, 2e7])
    m = ss.stability_map(ss.Params(mu=1e-3), "radial", k=k[:, None], at=r1, l=2.5)
    ds = m.to_xarray()
    assert dict(ds.sizes) == {"k": 4, "at": 3}
    np.testing.assert_array_equal(ds["k"].values, k)
    np.testing.assert_array_equal(ds["at"].values, r1)
    assert ds["l"].values == 2.5 and ds["l"].dims == ()
    assert ds["at"].attrs["units"] == "m" and "r1" in ds["at"].attrs["long_name"]
    assert ds["k"].attrs["units"] == "kg/s^2"
    assert ds["k"].attrs["long_name"] == "stiffness k of the spring"
    assert ds["l"].attrs["units"] == "m" and ds.attrs["params_gm_units"] == "m^3/s^2"
    for name in FLOATS:
        np.testing.assert_array_equal(ds[name].values, getattr(m, name))
        assert ds[name].dims == ("k", "at")
        assert ds[name].attrs["units"]
    assert ds["decay_rate"].attrs["units"] == "1/s" and ds["omega"].attrs["units"] == "rad/s"
    for name in MODE_FIELDS:
        np.testing.assert_array_equal(ds[name].values, getattr(m, name))
    assert ds["pitch_frequency"].attrs["units"] == "rad/s"
    assert ds["pitch_decay_rate"].attrs["units"] == "1/s"
    np.testing.assert_array_equal(ds["status"].values, m.status)
    assert ds.attrs["family"] == "radial" and ds.attrs["params_mu"] == 1e-3
    # Selecting by value works like any labelled array.
    assert float(ds["omega"].sel(k=k[-1], at=R1)) == m.omega[-1, 1]
    # A key varying along both axes becomes a 2-d coordinate; an axis no key names, dim_<i>.
    both = ss.stability_map(ss.Params(), "radial", k=np.outer([1, 2], [1e-3, 1e-2, 1e-1]), at=R1)
    ds2 = both.to_xarray()
    assert ds2["k"].dims == ("dim_0", "dim_1") and ds2["at"].dims == ()


def test_with_friction_the_decay_rate_is_positive_where_stable() -> None:
    grid = {"k": np.logspace(-5, 0, 10)[:, None], "at": np.linspace(6.6e6, 4.2e7, 6)}
    damped = ss.stability_map(ss.Params(mu=1e-2), "radial", **grid)
    stable = damped.exists & damped.stable
    assert stable.sum() > 40
    assert (damped.decay_rate[stable] > 0).all()
    # Without friction the stable radial motion has 8 neutral modes and none damped.
    free = ss.stability_map(ss.Params(), "radial", **grid)
    assert free.stable[free.exists].all()
    np.testing.assert_array_equal(free.decay_rate[free.exists], 0.0)
    np.testing.assert_array_equal(free.n_neutral[free.exists], 8)


def test_decay_rate_matches_a_simulation() -> None:
    # kappa = k / (m_red w^2) = 20 and mu / (m_red w) = 2: the pitch (1.54 w) decays at
    # 3.54e-5 1/s, the stretch at 1.04e-3 1/s; the roll and the epicycle are neutral and a
    # tilt of the separation in the orbit plane does not excite them (the epicycle only at
    # size |d|/|R|). After 2 orbits the stretch is down by exp(-12) (relative 1e-5 in the
    # pitch), and the pitch's peaks fall as exp(-decay_rate t).
    p = ss.Params(k=1.1620995870047342e-04, mu=1.0780072295697902e-02)
    eq = ss.radial(p, r1=R1)
    st = ss.stability(p, eq)
    assert st.n_neutral == 4 and st.mode_classes.count("damped") == 4
    period = 2 * math.pi / eq.omega
    theta = 1e-3  # rad: nonlinear terms of relative size theta^2 = 1e-6
    delta = np.zeros(12)
    delta[4] = eq.separation * theta  # d turned by theta along the track
    t = np.linspace(0.0, 15 * period, 15 * 400 + 1)
    sol = ss.simulate(p, eq.relative_state().perturbed(delta), (0.0, t[-1]), rtol=1e-10, t_eval=t)
    assert sol.success
    x = sol.pitch
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    # Each maximum from the parabola through its three samples.
    a, b, c = x[i - 1], x[i], x[i + 1]
    offset = 0.5 * (a - c) / (a - 2 * b + c)
    peaks = b - 0.25 * (a - c) * offset
    times = t[i] + offset * (t[1] - t[0])
    late = times > 2 * period
    assert late.sum() >= 15
    slope, intercept = np.polyfit(times[late], np.log(peaks[late]), 1)
    residual = np.abs(np.log(peaks[late]) - (slope * times[late] + intercept)).max()
    # The fit's scatter (measured 1.2e-5 in log amplitude over a fall of 2.8) and the
    # stretch's residue (1e-5) bound the slope's error by about 2e-5 relative (measured
    # 1.9e-5); the integration error (rtol 1e-10) is below both.
    assert residual < 5e-5
    assert -slope == pytest.approx(st.decay_rate, rel=1e-4)
    # The decay measured is the pitch libration's: the same number by its name.
    assert st.pitch_decay_rate == st.decay_rate and st.pitch_rate_status == "determined"


def test_stability_map_figure() -> None:
    pytest.importorskip("matplotlib")
    from springsat import plot

    m = ss.stability_map(
        ss.Params(mu=1e-3), "radial", k=np.logspace(-5.5, -1, 6)[:, None], at=[6.6e6, 1e7, 2e7]
    )
    fig = plot.stability_map(m, title="map")
    axes = fig.axes[0]
    assert axes.get_yscale() == "log" and axes.get_xscale() == "linear"
    assert axes.get_xlabel() == "r1 (m)" and axes.get_ylabel() == "k (kg/s^2)"
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert "threshold k*(r1)" in labels and "no stationary motion" in labels
    # By default: the pitch libration's damping time where stable, the roll's neutrality
    # said in the legend.
    assert len(fig.axes) == 2  # the colour bar
    assert "pitch damping time" in fig.axes[1].get_ylabel()
    assert "orbits" in fig.axes[1].get_ylabel()
    assert any(label.startswith("roll: exactly neutral in every cell") for label in labels)
    # The colours are the damping times in orbits, omega / (2 pi pitch_decay_rate).
    from matplotlib.collections import QuadMesh

    meshes = [c for c in axes.collections if isinstance(c, QuadMesh)]
    drawn = np.ma.filled(meshes[-1].get_array(), np.nan).reshape(m.shape)
    expected = np.where(m.exists, m.omega / (2 * np.pi * m.pitch_decay_rate), np.nan)
    np.testing.assert_allclose(drawn, expected, rtol=1e-15)
    # A map with stable and unstable cells gets the boundary between them as a contour, and
    # the growth rate where unstable.
    from matplotlib.contour import ContourSet

    assert not any(isinstance(c, ContourSet) for c in axes.collections)
    mixed = copy.deepcopy(m)
    mixed.stable[:, 0] = False
    mixed.growth_rate[:, 0] = 1e-5
    fig = plot.stability_map(mixed)
    assert any(isinstance(c, ContourSet) for c in fig.axes[0].collections)
    assert any("growth rate" in a.get_ylabel() for a in fig.axes[1:])
    fig = plot.stability_map(mixed, "decay_rate")
    assert "slowest decay rate" in fig.axes[1].get_ylabel()
    # Along-track maps are unstable everywhere: growth rate, no threshold line.
    unstable = ss.stability_map(ss.Params(), "along_track", l=[1.0, 10.0], at=[[7e6], [1e7]])
    fig = plot.stability_map(unstable)
    assert len(fig.axes) == 2 and "growth rate" in fig.axes[1].get_ylabel()
    assert fig.axes[0].get_xlim()[0] > 0  # l > 0: no negative edge
    with pytest.raises(ss.SpringsatError, match="2-d"):
        plot.stability_map(ss.stability_map(ss.Params(), "radial", at=[R1, 1e7]))
    with pytest.raises(ss.SpringsatError, match=r"`quantity`.*pitch_decay_rate.*'omega'"):
        plot.stability_map(m, "omega")
    import matplotlib.pyplot as plt

    plt.close("all")


def test_stability_map_figure_marks_what_has_no_number() -> None:
    pytest.importorskip("matplotlib")
    from springsat import plot

    # Rigid links with light friction: the pitch's damping (about 6 c / kappa^2 w) is below
    # its rounding-error bound in every cell, hatched, never a colour.
    stiff = ss.stability_map(
        ss.Params(mu=1e-4), "radial", k=np.logspace(3, 9, 4)[:, None], at=[7e6, 2e7, 4e7]
    )
    assert (stiff.pitch_rate_status == "undetermined").all()
    fig = plot.stability_map(stiff)
    axes = fig.axes[0]
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert "pitch damping below rounding" in labels
    assert len(fig.axes) == 1  # no colour bar: nothing has a number to draw
    assert any(c.get_hatch() for c in axes.collections)
    # Without friction the pitch is exactly neutral: white, said so.
    free = ss.stability_map(ss.Params(), "radial", k=[[1e-3], [1e-2]], at=[7e6, 2e7])
    labels = [t.get_text() for t in plot.stability_map(free).axes[0].get_legend().get_texts()]
    assert "pitch not damped (no friction)" in labels
    # One mode's rate: the stretch is determined, the roll exactly neutral.
    fig = plot.stability_map(stiff, "stretch_decay_rate")
    assert fig.axes[1].get_ylabel() == "stretch decay rate (1/s)"
    labels = [
        t.get_text()
        for t in plot.stability_map(stiff, "roll_decay_rate").axes[0].get_legend().get_texts()
    ]
    assert "roll exactly neutral" in labels
    # Neutral-mode markers are small and hollow: the cell's colour shows through.
    m = ss.stability_map(
        ss.Params(mu=1e-3), "radial", k=np.logspace(-5.5, -1, 8)[:, None], at=[6.6e6, 2e7, 4e7]
    )
    assert len(np.unique(m.n_neutral[m.exists])) > 1
    fig = plot.stability_map(m, neutral=True)
    markers = [line for line in fig.axes[0].get_lines() if line.get_marker() not in ("None", "")]
    assert markers and all(line.get_markerfacecolor() == "none" for line in markers)
    assert all(line.get_markersize() <= 4 for line in markers)
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.mark.parametrize(
    "grid",
    [
        {"k": np.array([1e-2, 1e-5, 1e-3, 1e-1])[:, None], "at": [7e6, 1e7, 2e7, 4e7]},
        {"k": np.array([1e-5, 1e-3, 1e-2, 1e-1])[:, None], "at": [2e7, 7e6, 4e7, 1e7]},
        {"k": np.array([1e-2, 1e-5, 1e-3, 1e-1])[:, None], "at": [2e7, 7e6, 4e7, 1e7]},
    ],
)
def test_an_unsorted_grid_is_drawn_sorted(grid: dict[str, Any]) -> None:
    # Issue 21's reproducers: cells misplaced and a negative r1 axis before. The figure of an
    # unsorted grid is the figure of the sorted one: the same cells at the same places.
    pytest.importorskip("matplotlib")
    import warnings

    import matplotlib.pyplot as plt

    from springsat import plot

    p = ss.Params(mu=1e-3)
    sorted_grid = {key: np.sort(np.asarray(value), axis=0) for key, value in grid.items()}
    plt.close("all")  # the figures of other tests, which would warn that many are open
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = plot.stability_map(ss.stability_map(p, "radial", **grid))
        reference = plot.stability_map(ss.stability_map(p, "radial", **sorted_grid))
    ax, ref = fig.axes[0], reference.axes[0]
    assert ax.get_xlim() == ref.get_xlim() and ax.get_ylim() == ref.get_ylim()
    assert ax.get_xlim()[0] > 0 and ax.get_ylim()[0] > 0
    drawn = [c for c in ax.collections if c.get_array() is not None]
    expected = [c for c in ref.collections if c.get_array() is not None]
    assert len(drawn) == len(expected) > 0
    for a, b in zip(drawn, expected, strict=True):
        np.testing.assert_array_equal(
            np.ma.getmaskarray(a.get_array()), np.ma.getmaskarray(b.get_array())
        )
        np.testing.assert_array_equal(
            np.ma.filled(a.get_array(), 0), np.ma.filled(b.get_array(), 0)
        )
        np.testing.assert_array_equal(a.get_coordinates(), b.get_coordinates())
    line, ref_line = ax.get_lines()[0], ref.get_lines()[0]  # the threshold
    np.testing.assert_array_equal(line.get_xydata(), ref_line.get_xydata())
    plt.close(fig)
    plt.close(reference)


def test_a_constant_or_empty_axis_is_refused_clearly() -> None:
    # Issue 21's reproducers: `springsat map --at 7e6 7e6 3` drew an empty figure with
    # matplotlib warnings, an empty grid raised IndexError.
    pytest.importorskip("matplotlib")
    from springsat import plot

    p = ss.Params(mu=1e-3)
    constant = ss.stability_map(p, "radial", k=np.logspace(-4, -2, 3)[:, None], at=[7e6] * 3)
    with pytest.raises(ss.InvalidSettingError, match=r"axis 1, `at` \(r1\).*7000000\.0 3 times"):
        plot.stability_map(constant)
    repeated = ss.stability_map(p, "radial", k=np.array([1e-3, 1e-2, 1e-3])[:, None], at=[7e6, 1e7])
    with pytest.raises(ss.InvalidSettingError, match=r"axis 0, `k`.*0\.001 2 times"):
        plot.stability_map(repeated)
    for shape in ((0, 1), (2, 0)):
        empty = ss.stability_map(
            p, "radial", k=np.empty((shape[0], 1)), at=np.linspace(7e6, 1e7, shape[1])
        )
        with pytest.raises(ss.InvalidSettingError, match=r"no cells \(shape"):
            plot.stability_map(empty)
    # One value along an axis is one row or column.
    single = ss.stability_map(p, "radial", k=np.logspace(-4, -2, 3)[:, None], at=[7e6])
    fig = plot.stability_map(single)
    assert fig.axes[0].get_xlim()[0] < 7e6 < fig.axes[0].get_xlim()[1]
    assert fig.axes[0].get_xlabel() == "r1 (m)"
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.timeout(60)
def test_ctrl_c_stops_a_long_map() -> None:
    # 600 000 cells on one worker take some three minutes; Ctrl-C after 0.3 s ends the call
    # at its next poll of the signals (20 ms) plus the cells under way. The map has no
    # progress to count, so a call that finished its cells before raising is caught by the
    # timeout: the bound of a hang, not a measurement.
    at = np.linspace(6.6e6, 4.2e7, 600_000)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            ss.stability_map(ss.Params(), "radial", at=at, workers=1)
    finally:
        timer.cancel()


def test_the_gil_is_released() -> None:
    # While a map of 1000 cells runs on one worker in a thread, the main thread keeps
    # running Python: it could not if the native call held the GIL.
    at = np.linspace(6.6e6, 4.2e7, 1000)
    done = threading.Event()
    result: list[ss.StabilityMap] = []

    def work() -> None:
        result.append(ss.stability_map(ss.Params(), "radial", at=at, workers=1))
        done.set()

    thread = threading.Thread(target=work)
    spins = 0
    thread.start()
    while not done.is_set():
        spins += 1
    thread.join()
    assert result[0].exists.all()
    assert spins > 1000
