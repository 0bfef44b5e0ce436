"""python -m springsat: the main job, the table, plotting helpers."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import springsat as ss
from springsat import __main__ as main
from springsat import plot


def run(*args: str, cwd: pathlib.Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "springsat", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )


def test_main_job_writes_the_plot(tmp_path: pathlib.Path) -> None:
    out = run(cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    for needle in ("paper's table", "S1 along", "S2 across", "S3 along", "threshold", "plot"):
        assert needle in text
    assert "6999999.965" in text  # the paper's row for k = 0.001
    png = tmp_path / "springsat-motion.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 20_000
    # The stability map's figure beside it, and its summary.
    assert "Stability map of S3" in text
    figure = tmp_path / main.MAP_PNG
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert figure.stat().st_size > 20_000


def test_no_plot_writes_no_figure(tmp_path: pathlib.Path) -> None:
    out = run("--no-plot", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "Stability map of S3" in out.stdout
    assert not list(tmp_path.iterdir())


def test_table_json(tmp_path: pathlib.Path) -> None:
    out = run("table", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    table = json.loads(out.stdout)
    assert table["r1"] == main.R1
    ks = [row["k"] for row in table["rows"]]
    assert ks == list(main.TABLE_K)
    for row in table["rows"]:
        if row["paper_r2"] is not None:
            assert abs(row["r2"] - row["paper_r2"]) <= 0.5e-3 + 1e-9
            assert abs(row["separation"] - row["paper_separation"]) <= 0.5e-3 + 1e-12


def test_table_text_and_bad_arguments(tmp_path: pathlib.Path) -> None:
    out = run("table", cwd=tmp_path)
    assert out.returncode == 0
    assert "r1 - r2" in out.stdout
    assert not list(tmp_path.iterdir())  # the table writes no file
    assert run("--json", cwd=tmp_path).returncode == 2
    assert run("nonsense", cwd=tmp_path).returncode == 2


def test_tilt_from_vertical() -> None:
    pitch = np.array([0.0, np.pi / 2, np.pi, -np.pi / 4])
    roll = np.array([0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(plot.tilt_from_vertical(pitch, roll), [0, 90, 180, 45])
    np.testing.assert_allclose(plot.tilt_from_vertical(np.zeros(1), np.array([np.pi / 2])), [90])


def test_motion_figure() -> None:
    pytest.importorskip("matplotlib")
    p = ss.Params()
    eq = ss.radial(p, r1=main.R1)
    sol = ss.simulate(p, eq.relative_state(), (0.0, 100.0))
    fig = plot.motion(sol, title="t", l=p.l, reference_separation=eq.separation, period=100.0)
    assert len(fig.axes) == 3
