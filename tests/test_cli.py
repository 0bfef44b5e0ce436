"""The ``springsat`` command end to end: each subcommand run in a subprocess, its files read
back and checked against the library's own results computed here, its bad options refused
with a message that names them."""

from __future__ import annotations

import json
import math
import pathlib
import re
import subprocess
import sys
import sysconfig

import numpy as np
import pytest

import springsat as ss
from springsat import __main__ as cli

P = ss.Params(k=0.07, mu=0.01)
PARAM_ARGS = ("--k", "0.07", "--mu", "0.01")


def run(*args: str, cwd: pathlib.Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "springsat", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )


def test_the_console_script_is_python_m_springsat(tmp_path: pathlib.Path) -> None:
    script = pathlib.Path(sysconfig.get_path("scripts")) / "springsat"
    assert script.exists(), script
    out = subprocess.run(
        [str(script), "--version"], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"springsat {ss.__version__}"
    assert run("--version", cwd=tmp_path).stdout == out.stdout


def test_help_shows_every_command_with_examples(tmp_path: pathlib.Path) -> None:
    out = run("--help", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    for needle in ("table", "equilibria", "simulate", "map", "examples:", "--version"):
        assert needle in out.stdout
    for command, needle in [
        ("simulate", "--perturb"),
        ("simulate", "--seconds"),
        ("map", "--vary"),
        ("equilibria", "--omega"),
    ]:
        sub = run(command, "--help", cwd=tmp_path)
        assert sub.returncode == 0, sub.stderr
        assert needle in sub.stdout and "examples:" in sub.stdout
    assert not list(tmp_path.iterdir())


def test_the_parameter_options_are_the_tables(tmp_path: pathlib.Path) -> None:
    # Each field of Params is an option of every command that takes parameters, its unit as
    # the value's name and its meaning, rule and default as the help.
    for command in ("equilibria", "simulate", "map"):
        # The help as one line (argparse wraps it, also after the hyphen of "non-negative").
        text = re.sub(r"-\s+", "-", " ".join(run(command, "--help", cwd=tmp_path).stdout.split()))
        for name, entry in ss.PARAMETERS.items():
            flag = "--" + name.replace("_", "-")
            help_text = f"{entry.doc}, {entry.rule} (default {entry.default:.10g})"
            assert f"{flag} {entry.unit} {help_text}" in text, (command, name)


def test_equilibria_json_is_the_librarys(tmp_path: pathlib.Path) -> None:
    out = run("equilibria", *PARAM_ARGS, "--r1", "7000002", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    record = json.loads(out.stdout)
    assert record["params"] == P.as_dict()
    radial = ss.radial(P, r1=7_000_002.0)
    expected = {
        "radial": radial,
        "along_track": ss.along_track(P, r=7_000_002.0),
        "orbit_normal": ss.orbit_normal(P, omega=radial.omega),
    }
    for family, eq in expected.items():
        got = record["equilibria"][family]
        st = ss.stability(P, eq)
        assert got["family"] == eq.family
        assert (got["omega"], got["separation"], got["extension"]) == (
            eq.omega,
            eq.separation,
            eq.extension,
        )
        assert (got["verdict"], got["growth_rate"], got["n_neutral"]) == (
            st.verdict,
            st.growth_rate,
            st.n_neutral,
        )
        np.testing.assert_array_equal(got["inertial_state"], eq.inertial_state())
    text = run("equilibria", *PARAM_ARGS, cwd=tmp_path)
    assert text.returncode == 0 and "S3 along the radius" in text.stdout


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz", ".nc"])
def test_simulate_writes_the_librarys_trajectory(tmp_path: pathlib.Path, suffix: str) -> None:
    if suffix == ".nc":
        pytest.importorskip("xarray")
    path = tmp_path / f"run{suffix}"
    args = (
        *PARAM_ARGS,
        "--family",
        "radial",
        "--r1",
        "7000002",
        "--perturb",
        "separation_vector_y=0.1",
        "--perturb",
        "separation_velocity_z=1e-4",
        "--orbits",
        "0.5",
        "--points",
        "51",
        "--method",
        "DOP853",
        "--rtol",
        "1e-11",
        "--output",
        str(path),
    )
    out = run("simulate", *args, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert f"written to {path}" in out.stdout
    # The same run in this process.
    eq = ss.radial(P, r1=7_000_002.0)
    span = 0.5 * 2 * math.pi / eq.omega
    delta = np.zeros(12)
    delta[4], delta[11] = 0.1, 1e-4
    sol = ss.simulate(
        P,
        eq.relative_state().perturbed(delta),
        (0.0, span),
        method="DOP853",
        rtol=1e-11,
        t_eval=np.linspace(0.0, span, 51),
    )
    y, rel = sol.y, sol.relative
    if suffix == ".csv":
        table = np.genfromtxt(path, delimiter=",", names=True)
        assert table.dtype.names == ("t", *cli.STATE_NAMES, *cli.RELATIVE_NAMES, "separation",
                                     "extension", "pitch", "roll")  # fmt: skip
        got_t, got_y = table["t"], np.array([table[name] for name in cli.STATE_NAMES])
        got_rel = np.array([table[name] for name in cli.RELATIVE_NAMES])
        got_sep = table["separation"]
    elif suffix == ".json":
        record = json.loads(path.read_text())
        assert record["params"] == P.as_dict()
        assert record["params_units"] == {n: e.unit for n, e in ss.PARAMETERS.items()}
        assert record["run"]["status"] == 0 and record["run"]["method"] == "DOP853"
        data = record["data"]
        got_t, got_sep = np.array(data["t"]), np.array(data["separation"])
        got_y = np.array([data[name] for name in cli.STATE_NAMES])
        got_rel = np.array([data[name] for name in cli.RELATIVE_NAMES])
    elif suffix == ".npz":
        with np.load(path) as data:
            got_t, got_y, got_rel = data["t"], data["y"], data["relative"]
            got_sep = data["separation"]
            assert json.loads(str(data["params"])) == P.as_dict()
            units = json.loads(str(data["params_units"]))
            assert units == {n: e.unit for n, e in ss.PARAMETERS.items()}
    else:
        import xarray as xr

        with xr.open_dataset(path) as ds:
            got_t, got_y = ds["time"].values, ds["y"].values.T
            got_rel, got_sep = ds["relative"].values.T, ds["separation"].values
            assert ds.attrs["params_k"] == 0.07 and ds.attrs["params_k_units"] == "kg/s^2"
            assert ds["separation"].attrs["units"] == "m"
    # Every format keeps every digit (CSV and JSON print 17 significant digits).
    np.testing.assert_array_equal(got_t, sol.t)
    np.testing.assert_array_equal(got_y, y)
    np.testing.assert_array_equal(got_rel, rel)
    np.testing.assert_array_equal(got_sep, sol.separation)


def test_simulate_in_seconds_with_a_fixed_step_and_a_plot(tmp_path: pathlib.Path) -> None:
    pytest.importorskip("matplotlib")
    args = ("--k", "0.07", "--mu", "0", "--family", "along_track", "--at", "7e6")
    out = run(
        "simulate", *args, "--seconds", "300", "--points", "31", "--method", "stormer",
        "--dt", "2", "--output", "run.npz", "--plot", "run.png", cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    p = ss.Params(k=0.07)
    sol = ss.simulate(
        p,
        ss.along_track(p, r=7e6),
        (0.0, 300.0),
        method="stormer",
        dt=2.0,
        t_eval=np.linspace(0.0, 300.0, 31),
    )
    with np.load(tmp_path / "run.npz") as data:
        np.testing.assert_array_equal(data["y"], sol.y)


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz", ".nc"])
def test_map_writes_the_librarys_map(tmp_path: pathlib.Path, suffix: str) -> None:
    if suffix == ".nc":
        pytest.importorskip("xarray")
    path = tmp_path / f"map{suffix}"
    grid = ("--vary", "k", "1e-5", "1e-1", "6", "--log", "--at", "6.6e6", "4.2e7", "3")
    out = run("map", "--mu", "1e-3", *grid, "--output", str(path), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    m = ss.stability_map(
        ss.Params(mu=1e-3), "radial", k=np.geomspace(1e-5, 1e-1, 6)[:, None],
        at=np.linspace(6.6e6, 4.2e7, 3),
    )  # fmt: skip
    if suffix == ".nc":
        import xarray as xr

        with xr.open_dataset(path) as ds:
            np.testing.assert_array_equal(ds["decay_rate"].values, m.decay_rate)
            np.testing.assert_array_equal(ds["stable"].values, m.stable)
        return
    if suffix == ".csv":
        table = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
        cells = {name: table[name] for name in table.dtype.names}
    elif suffix == ".json":
        record = json.loads(path.read_text())
        assert record["shape"] == [6, 3] and record["family"] == "radial"
        cells = {name: np.array(v) for name, v in record["cells"].items()}
    else:
        with np.load(path) as data:
            cells = {name: data[name] for name in data.files}
            assert tuple(cells["shape"]) == (6, 3)
    np.testing.assert_array_equal(cells["r1"], m.at.ravel())
    np.testing.assert_array_equal(cells["k"], m.grid["k"].ravel())
    np.testing.assert_array_equal(cells["decay_rate"], m.decay_rate.ravel())
    np.testing.assert_array_equal(cells["growth_rate"], m.growth_rate.ravel())
    np.testing.assert_array_equal(cells["exists"].astype(str), m.exists.ravel().astype(str))


def test_map_plot(tmp_path: pathlib.Path) -> None:
    pytest.importorskip("matplotlib")
    grid = ("--vary", "k", "1e-5", "1e-1", "4", "--log", "--at", "6.6e6", "4.2e7", "3")
    out = run("map", "--mu", "1e-3", *grid, "--plot", "map.png", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "code", "needle"),
    [
        (("simulate", "--k", "abc"), 2, "--k"),
        (("simulate", "--output", "run.txt"), 2, "--output"),
        (("simulate", "--perturb", "spin=1"), 2, "--perturb"),
        (("simulate", "--perturb", "com_x=far"), 2, "--perturb"),
        (("simulate", "--points", "1"), 2, "--points"),
        (("simulate", "--orbits", "1", "--seconds", "5"), 2, "--seconds"),
        (("simulate", "--family", "spiral"), 2, "--family"),
        (("simulate", "--k", "-1"), 1, "`k`"),
        (("simulate", "--method", "RK23"), 1, "`method`"),
        (("simulate", "--method", "rk4", "--dt", "1", "--rtol", "1e-9"), 1, "`rtol`"),
        (("map", "--vary", "spin", "1", "2", "3"), 2, "--vary"),
        (("map", "--at", "1", "2", "zero"), 2, "--at"),
        (("map", "--family", "orbit_normal"), 2, "--at"),
        (("equilibria", "--r1", "-5"), 1, "r1"),
        (("--bogus",), 2, "--bogus"),
    ],
)
def test_bad_options_exit_non_zero_naming_the_option(
    tmp_path: pathlib.Path, args: tuple[str, ...], code: int, needle: str
) -> None:
    out = run(*args, cwd=tmp_path)
    assert out.returncode == code, (out.stdout, out.stderr)
    assert needle in out.stderr
    assert "Traceback" not in out.stderr
    assert not list(tmp_path.iterdir())


def test_simulate_in_the_deviation_formulation_is_the_librarys(tmp_path: pathlib.Path) -> None:
    args = ("--k", "0.07", "--perturb", "separation_velocity_z=1e-4", "--seconds", "600")
    out = run("simulate", *args, "--points", "7", "--formulation", "deviation", "--output", "d.npz",
              cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr
    p = ss.Params(k=0.07)
    eq = ss.radial(p, r1=7_000_002.0)
    delta = np.zeros(12)
    delta[11] = 1e-4
    t_eval = np.linspace(0.0, 600.0, 7)
    start = eq.relative_state().perturbed(delta)
    sol = ss.simulate(p, start, (0.0, 600.0), t_eval=t_eval, formulation="deviation", reference=eq)
    with np.load(tmp_path / "d.npz") as data:
        np.testing.assert_array_equal(data["relative"], sol.relative)


def test_netcdf_without_the_extra_names_it(tmp_path: pathlib.Path) -> None:
    code = (
        "import sys; sys.modules['xarray'] = None; from springsat.__main__ import main;"
        " sys.exit(main(['simulate', '--seconds', '10', '--output', 'run.nc']))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert out.returncode == 1, out.stderr
    assert "springsat[xarray]" in out.stderr and "Traceback" not in out.stderr
    assert not (tmp_path / "run.nc").exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("simulate", "--output", "missing/run.npz"), "cannot write missing/run.npz (--output)"),
        (("simulate", "--plot", "missing/run.png"), "cannot write missing/run.png (--plot)"),
        (("simulate", "--plot", "x.zzz"), "matplotlib writes no format 'zzz'"),
        (("map", "--output", "missing/map.csv"), "cannot write missing/map.csv (--output)"),
        (("map", "--plot", "x.zzz"), "matplotlib writes no format 'zzz'"),
        (("map", "--quantity", "omega"), "`--quantity`: 'omega' is not a quantity"),
        (("simulate", "--orbits", "inf"), "`--orbits`: the span must be finite; got inf"),
        (("simulate", "--seconds", "nan"), "`--seconds`: the span must be finite; got nan"),
        (("--plot", "missing/motion.png"), "cannot write missing/motion.png (--plot)"),
    ],
)
def test_what_cannot_be_written_is_refused_before_computing(
    tmp_path: pathlib.Path, args: tuple[str, ...], needle: str
) -> None:
    pytest.importorskip("matplotlib")
    out = run(*args, cwd=tmp_path)
    assert out.returncode == 1, (out.stdout, out.stderr)
    assert out.stderr.startswith("springsat: ") and needle in out.stderr, out.stderr
    assert "Traceback" not in out.stderr and "Warning" not in out.stderr, out.stderr
    # Refused before computing: nothing printed (each command prints its results once
    # computed), nothing written.
    assert out.stdout == "", out.stdout
    assert not list(tmp_path.iterdir())


def test_an_output_that_is_a_directory_is_refused_before_computing(tmp_path: pathlib.Path) -> None:
    (tmp_path / "run.npz").mkdir()
    out = run("simulate", "--output", "run.npz", cwd=tmp_path)
    assert out.returncode == 1 and out.stdout == "", (out.stdout, out.stderr)
    assert out.stderr == "springsat: cannot write run.npz (--output): it is a directory\n"
