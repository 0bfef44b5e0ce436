"""``python -m springsat``: the main job on the paper's example.

python -m springsat                 paper's table, the three stationary motions with
                                    their stability, the radial threshold, a
                                    simulation from a perturbed radial equilibrium
                                    plotted to springsat-motion.png, and a map of the
                                    radial family's stability over k and r1 plotted to
                                    springsat-stability-map.png beside it
python -m springsat --plot FILE     the same, the simulation's plot written to FILE (PNG),
                                    the map's beside it
python -m springsat --no-plot       the same without the plots
python -m springsat table [--json]  the paper's table only (text or JSON)
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

import springsat as ss

#: A1's distance from the planet's centre in the paper's example, m.
R1 = 7_000_002.0
#: Stiffnesses of the paper's table, kg/s^2.
TABLE_K = (
    0.0001, 0.0002, 0.0003, 0.0004, 0.0005, 0.0006, 0.0008, 0.001, 0.0012, 0.0014,
    0.002, 0.0025, 0.003, 0.004, 0.005, 0.007, 0.01, 0.02, 0.025, 0.07,
)  # fmt: skip
#: The rows the paper prints (k: (r2, r1 - r2), m, rounded to the millimetre): docs/PHYSICS.md.
PAPER_ROWS = {0.0001: (6999999.578, 2.422), 0.001: (6999999.965, 2.035), 0.07: (7000000.0, 2.0)}


def table_rows(p: ss.Params) -> list[dict[str, Any]]:
    """The radial equilibrium at r1 = R1 for each stiffness of TABLE_K (p.k ignored)."""
    rows = []
    for k in TABLE_K:
        eq = ss.radial(p.replace(k=k), r1=R1)
        paper = PAPER_ROWS.get(k)
        rows.append(
            {
                "k": k,
                "r2": eq.r2,
                "separation": eq.separation,
                "extension": eq.extension,
                "omega": eq.omega,
                "paper_r2": paper[0] if paper else None,
                "paper_separation": paper[1] if paper else None,
            }
        )
    return rows


def print_table(rows: list[dict[str, Any]]) -> None:
    print(
        f"Radial stationary motion S3 at r1 = {R1:.0f} m, the paper's table"
        " (GM = 3.986005e14 m^3/s^2, m1 = m2 = 10 kg, l = 2 m)"
    )
    print(
        f"{'k (kg/s^2)':>11} {'r2 (m)':>13} {'r1 - r2 (m)':>12} {'extension (m)':>15}"
        f" {'paper r2':>12} {'paper r1-r2':>11}"
    )
    for row in rows:
        paper_r2 = f"{row['paper_r2']:12.3f}" if row["paper_r2"] is not None else f"{'':12}"
        paper_sep = (
            f"{row['paper_separation']:11.3f}" if row["paper_separation"] is not None else ""
        )
        print(
            f"{row['k']:11.4f} {row['r2']:13.3f} {row['separation']:12.3f}"
            f" {row['extension']:15.6e} {paper_r2} {paper_sep}"
        )


def describe(name: str, eq: ss.Equilibrium, st: ss.Stability) -> None:
    period = 2 * math.pi / eq.omega / 60.0
    print(f"  {name}")
    print(
        f"    omega = {eq.omega:.9e} rad/s (period {period:.2f} min), r1 = {eq.r1:.3f} m,"
        f" r2 = {eq.r2:.3f} m"
    )
    print(f"    separation = {eq.separation:.12f} m, extension = {eq.extension:.6e} m")
    print(
        f"    stability: {st.verdict} (largest growth rate {st.growth_rate:.3e} 1/s,"
        f" tolerance {st.tolerance:.1e})"
    )


def stationary_motions(p: ss.Params) -> ss.Equilibrium:
    """Prints S1, S2 and S3 on p with their stability; returns S3."""
    print(f"\nThe three stationary motions on the defaults: {p!r}")
    radial = ss.radial(p, r1=R1)
    along = ss.along_track(p, r=R1)
    normal = ss.orbit_normal(p, omega=radial.omega)
    describe("S1 along the orbit (along_track, r = 7000002 m)", along, ss.stability(p, along))
    describe(
        "S2 across the orbit plane (orbit_normal, omega of S3)", normal, ss.stability(p, normal)
    )
    describe("S3 along the radius (radial, r1 = 7000002 m)", radial, ss.stability(p, radial))
    return radial


def threshold(p: ss.Params) -> None:
    t = ss.radial_threshold(p, r1=R1)
    kind = "fold: two radial equilibria above it" if t.fold else "A2 reaches the planet's surface"
    print(
        f"\nRadial family's threshold at r1 = {R1:.0f} m: k* = {t.k:.6e} kg/s^2 ({kind});"
        f" there r1 - r2 = {t.separation:.6f} m, r2 = {t.r2:.3f} m"
    )
    print("  (for 0 < k < k* there is no radial stationary motion; the paper did not study it)")


def simulation(p: ss.Params, eq: ss.Equilibrium, plot: str | None) -> None:
    orbits = 3.0
    period = 2 * math.pi / eq.omega
    # Perturbation: A1 displaced 0.1 m along the track (about 2.8 degrees of tilt) and the
    # spring stretched 1 cm more, in the separation itself so that no digit is lost.
    start = eq.relative_state().perturbed(np.array([0, 0, 0, 0.01, 0.1, 0, 0, 0, 0, 0, 0, 0]))
    t_eval = np.linspace(0.0, orbits * period, 3001)
    sol = ss.simulate(p, start, (0.0, orbits * period), rtol=1e-10, t_eval=t_eval)
    print(
        f"\nSimulation from S3 perturbed (d + (1 cm, 10 cm, 0)), {orbits:g} orbits"
        f" ({orbits * period:.0f} s), dopri5 rtol 1e-10: {sol.message}"
    )
    print(
        f"  {len(sol.t)} output points, {sol.nfev} right-hand-side evaluations,"
        f" {sol.naccepted} steps accepted, {sol.nrejected} rejected"
    )
    print(
        f"  separation {sol.separation.min():.6f} .. {sol.separation.max():.6f} m,"
        f" extension {sol.extension.min():.3e} .. {sol.extension.max():.3e} m"
    )
    if plot is None:
        return
    try:
        from springsat import plot as ssplot

        fig = ssplot.motion(
            sol,
            title=(
                "Spring satellite released near the radial stationary motion S3\n"
                f"k = {p.k:g} kg/s², l = {p.l:g} m, m1 = m2 = {p.m1:g} kg, r1 = {R1:.0f} m;"
                " start: A1 10 cm along track, spring 1 cm longer"
            ),
            l=p.l,
            reference_separation=eq.separation,
            period=period,
        )
        fig.savefig(plot, dpi=110)
        print(f"  plot written to {plot}")
    except ImportError as error:
        print(f"  no plot: {error}")


#: The stability map's file name, written beside the simulation's plot.
MAP_PNG = "springsat-stability-map.png"
#: The map's friction, kg/s: enough to damp every mode of the separation but the roll.
MAP_MU = 1e-3


def stability_map(p: ss.Params, plot: str | None) -> None:
    """The radial family over k and r1 (12 x 6 cells) with friction, and its figure."""
    k = np.logspace(-5.5, -1.0, 12)
    r1 = np.linspace(6.6e6, 4.2e7, 6)
    m = ss.stability_map(p.replace(mu=MAP_MU), "radial", k=k[:, None], at=r1)
    rates = m.decay_rate[m.exists]
    print(
        f"\nStability map of S3 over k = {k[0]:.1e} .. {k[-1]:.1e} kg/s^2 and"
        f" r1 = {r1[0]:.2e} .. {r1[-1]:.2e} m ({m.exists.size} cells), mu = {MAP_MU:g} kg/s:"
    )
    statuses = ", ".join(
        f"{name} {count}" for name, count in zip(*np.unique(m.status, return_counts=True))
    )
    print(
        f"  cells by status: {statuses}; {int(m.stable.sum())} spectrally stable;"
        f" slowest decay rates {rates.min():.2e} .. {rates.max():.2e} 1/s"
    )
    if plot is None:
        return
    try:
        from springsat import plot as ssplot

        fig = ssplot.stability_map(
            m,
            "decay_rate",
            title=(
                f"Radial stationary motion S3 with friction mu = {MAP_MU:g} kg/s\n"
                f"slowest decay rate of its damped modes (l = {p.l:g} m, m1 = m2 = {p.m1:g} kg)"
            ),
        )
        path = pathlib.Path(plot).with_name(MAP_PNG)
        fig.savefig(path, dpi=110)
        print(f"  plot written to {path}")
    except ImportError as error:
        print(f"  no plot: {error}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m springsat", description="springsat's main job on the paper's example"
    )
    parser.add_argument("command", nargs="?", choices=("table",), help="print the table only")
    parser.add_argument("--json", action="store_true", help="with table: print JSON")
    parser.add_argument("--plot", default="springsat-motion.png", help="PNG file for the plot")
    parser.add_argument("--no-plot", action="store_true", help="skip the plot")
    args = parser.parse_args(argv)
    p = ss.Params()
    try:
        rows = table_rows(p)
        if args.command == "table":
            if args.json:
                json.dump({"r1": R1, "params": p.as_dict(), "rows": rows}, sys.stdout, indent=2)
                print()
            else:
                print_table(rows)
            return 0
        if args.json:
            parser.error("--json goes with the table command")
        print_table(rows)
        radial = stationary_motions(p)
        threshold(p)
        simulation(p, radial, None if args.no_plot else args.plot)
        stability_map(p, None if args.no_plot else args.plot)
    except ss.SpringsatError as error:
        print(f"springsat: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
