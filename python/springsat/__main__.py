"""The ``springsat`` command (= ``python -m springsat``): the main job and the study tools.

springsat                           the main job on the paper's example: the paper's table,
                                    the three stationary motions with their stability, the
                                    radial threshold, a simulation from a perturbed radial
                                    equilibrium plotted to springsat-motion.png, and a map
                                    of the radial family's stability over k and r1 plotted
                                    to springsat-stability-map.png beside it
springsat --plot FILE | --no-plot   the same, the simulation's plot to FILE, or no plots
springsat --version                 the version
springsat table [--json]            the paper's table only (text or JSON)
springsat equilibria [params]       the three stationary motions and their stability
springsat simulate [params] [start] [span] [method] [--output FILE] [--plot FILE]
springsat map [params] [grid] [--output FILE] [--plot FILE]

``springsat COMMAND --help`` lists each command's options, with examples.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import springsat as ss
from springsat import PARAMETERS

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
        f" ({orbits * period:.0f} s), method auto, rtol 1e-10: {sol.message}"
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
                f"k = {p.k:g} kg/s^2, l = {p.l:g} m, m1 = m2 = {p.m1:g} kg, r1 = {R1:.0f} m;"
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
    """The radial family over k and r1 (12 x 6 cells) with friction, and its figure: the
    pitch libration's damping time where the motion is stable, its growth where not."""
    k = np.logspace(-5.5, -1.0, 12)
    r1 = np.linspace(6.6e6, 4.2e7, 6)
    m = ss.stability_map(p.replace(mu=MAP_MU), "radial", k=k[:, None], at=r1)
    print(
        f"\nStability map of S3 over k = {k[0]:.1e} .. {k[-1]:.1e} kg/s^2 and"
        f" r1 = {r1[0]:.2e} .. {r1[-1]:.2e} m ({m.exists.size} cells), mu = {MAP_MU:g} kg/s:"
    )
    statuses = ", ".join(
        f"{name} {count}" for name, count in zip(*np.unique(m.status, return_counts=True))
    )
    print(f"  cells by status: {statuses}; {int(m.stable.sum())} spectrally stable")
    damped = m.exists & (m.pitch_rate_status == "determined") & (m.pitch_decay_rate > 0)
    if damped.any():
        orbits = m.omega[damped] / (2 * math.pi * m.pitch_decay_rate[damped])
        print(
            f"  pitch libration damped in {int(damped.sum())} cells, damping time"
            f" {orbits.min():.3g} .. {orbits.max():.3g} orbits (e-folding of its amplitude)"
        )
    undetermined = int(np.sum(m.exists & (m.pitch_rate_status == "undetermined")))
    if undetermined:
        print(f"  pitch damping below its rounding-error bound (undetermined) in {undetermined}")
    rolls = m.roll_rate_status[m.exists]
    print(
        f"  roll exactly neutral in {int(np.sum(rolls == 'exactly_neutral'))} of {rolls.size}"
        " cells (friction along the line exerts no torque on it)"
    )
    if plot is None:
        return
    try:
        from springsat import plot as ssplot

        fig = ssplot.stability_map(
            m,
            title=(
                f"Radial stationary motion S3 with friction mu = {MAP_MU:g} kg/s\n"
                f"pitch libration's damping time (l = {p.l:g} m, m1 = m2 = {p.m1:g} kg)"
            ),
        )
        path = pathlib.Path(plot).with_name(MAP_PNG)
        fig.savefig(path, dpi=110)
        print(f"  plot written to {path}")
    except ImportError as error:
        print(f"  no plot: {error}")


def main_job(p: ss.Params, plot: str | None) -> None:
    """The paper's table, the stationary motions, the threshold, a simulation and a map."""
    print_table(table_rows(p))
    radial = stationary_motions(p)
    threshold(p)
    simulation(p, radial, plot)
    stability_map(p, plot)


# ---- the study commands ----

#: Each family's coordinate: its option's meaning and unit.
FAMILY_AT = {
    "radial": "r1, the distance of A1 from the planet's centre, m (default 7000002)",
    "along_track": "r, the radius of both points' circular orbit, m (default 7000002)",
    "orbit_normal": "omega, the orbital rate, rad/s (default: the radial motion's at r1 = "
    "7000002 m)",
}
#: The names of a relative state's components, for --perturb.
RELATIVE_NAMES = [
    f"{block}_{axis}"
    for block in ("com", "separation_vector", "com_velocity", "separation_velocity")
    for axis in "xyz"
]
STATE_NAMES = [f"{block}_{axis}" for block in ("r1", "r2", "v1", "v2") for axis in "xyz"]
#: The formats of --output, by file extension.
OUTPUT_FORMATS = (".csv", ".json", ".npz", ".nc")


def params_units() -> dict[str, str]:
    """The unit of each Params field (the table's), as the output files record them."""
    return {name: entry.unit for name, entry in PARAMETERS.items()}


def params_of(args: argparse.Namespace) -> ss.Params:
    """The Params of the parameter options given (the defaults for the others)."""
    given = {name: getattr(args, name) for name in PARAMETERS if getattr(args, name) is not None}
    return ss.Params(**given)


def equilibrium_of(p: ss.Params, family: str, at: float | None) -> ss.Equilibrium:
    """The family's stationary motion at its coordinate ``at`` (its default if None)."""
    if family == "radial":
        return ss.radial(p, r1=R1 if at is None else at)
    if family == "along_track":
        return ss.along_track(p, r=R1 if at is None else at)
    return ss.orbit_normal(p, omega=ss.radial(p, r1=R1).omega if at is None else at)


def equilibrium_record(p: ss.Params, eq: ss.Equilibrium) -> dict[str, Any]:
    st = ss.stability(p, eq)
    return {
        "family": eq.family,
        "omega": eq.omega,
        "r1": eq.r1,
        "r2": eq.r2,
        "separation": eq.separation,
        "extension": eq.extension,
        "verdict": st.verdict,
        "stable": st.stable,
        "growth_rate": st.growth_rate,
        "decay_rate": st.decay_rate,
        "n_neutral": st.n_neutral,
        "inertial_state": eq.inertial_state().tolist(),
    }


def command_equilibria(args: argparse.Namespace) -> int:
    p = params_of(args)
    ats = {"radial": args.r1, "along_track": args.r, "orbit_normal": args.omega}
    records: dict[str, Any] = {}
    for family in ("along_track", "orbit_normal", "radial"):
        try:
            records[family] = equilibrium_record(p, equilibrium_of(p, family, ats[family]))
        except ss.NoEquilibriumError as error:
            records[family] = {"family": family, "error": str(error)}
    if args.json:
        json.dump({"params": p.as_dict(), "equilibria": records}, sys.stdout, indent=2)
        print()
        return 0
    print(f"Stationary motions for {p!r}")
    names = {"along_track": "S1 along the orbit", "orbit_normal": "S2 across the orbit plane"}
    names["radial"] = "S3 along the radius"
    for family, record in records.items():
        print(f"  {names[family]} ({family})")
        if "error" in record:
            print(f"    none: {record['error']}")
            continue
        print(
            f"    omega = {record['omega']:.9e} rad/s, r1 = {record['r1']:.3f} m,"
            f" r2 = {record['r2']:.3f} m"
        )
        print(
            f"    separation = {record['separation']:.12f} m,"
            f" extension = {record['extension']:.6e} m"
        )
        print(
            f"    stability: {record['verdict']} (growth rate {record['growth_rate']:.3e} 1/s,"
            f" decay rate {record['decay_rate']:.3e} 1/s, {record['n_neutral']} neutral modes)"
        )
    return 0


def perturbation_of(parser: argparse.ArgumentParser, items: Sequence[str]) -> NDArray[np.float64]:
    """The (12,) perturbation of a relative state from ``NAME=VALUE`` items."""
    delta = np.zeros(12)
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in RELATIVE_NAMES:
            parser.error(
                f"argument --perturb: {item!r} must be NAME=VALUE with NAME one of"
                f" {', '.join(RELATIVE_NAMES)}"
            )
        try:
            delta[RELATIVE_NAMES.index(name)] += float(value)
        except ValueError:
            parser.error(f"argument --perturb: {value!r} in {item!r} is not a number")
    return delta


def output_format(parser: argparse.ArgumentParser, path: str | None, option: str) -> str | None:
    if path is None:
        return None
    suffix = pathlib.Path(path).suffix.lower()
    if suffix not in OUTPUT_FORMATS:
        parser.error(
            f"argument {option}: {path!r} must end in one of {', '.join(OUTPUT_FORMATS)}"
            " (CSV, JSON, numpy .npz, netCDF .nc with the extra springsat[xarray])"
        )
    return suffix


def solution_columns(sol: ss.Solution) -> dict[str, NDArray[np.float64]]:
    """The solution's time, components and derived quantities, one array of n per name."""
    columns = {"t": np.asarray(sol.t)}
    columns.update(zip(STATE_NAMES, np.asarray(sol.y)))
    columns.update(zip(RELATIVE_NAMES, np.asarray(sol.relative)))
    for name in ("separation", "extension", "pitch", "roll"):
        columns[name] = np.asarray(getattr(sol, name))
    return columns


def write_solution(
    path: str, suffix: str, sol: ss.Solution, p: ss.Params, run: dict[str, Any]
) -> None:
    """Writes the solution to ``path`` in the format of its suffix."""
    columns = solution_columns(sol)
    n = len(sol.t)
    if suffix == ".csv":
        header = ",".join(columns)
        table = np.column_stack(list(columns.values())) if n else np.empty((0, len(columns)))
        np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.17g")
    elif suffix == ".json":
        record = {"params": p.as_dict(), "params_units": params_units(), "run": run}
        record["data"] = {name: values.tolist() for name, values in columns.items()}
        with open(path, "w", encoding="utf-8") as file:
            json.dump(record, file, indent=1)
    elif suffix == ".npz":
        np.savez(
            path,
            t=np.asarray(sol.t),
            y=np.asarray(sol.y),
            relative=np.asarray(sol.relative),
            separation=sol.separation,
            extension=sol.extension,
            pitch=sol.pitch,
            roll=sol.roll,
            params=json.dumps(p.as_dict()),
            params_units=json.dumps(params_units()),
            run=json.dumps(run),
        )
    else:
        ds = sol.to_xarray()
        for name, value in p.as_dict().items():
            ds.attrs[f"params_{name}"] = value
            ds.attrs[f"params_{name}_units"] = PARAMETERS[name].unit
        ds.attrs["run"] = json.dumps(run)
        ds.to_netcdf(path)


def command_simulate(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    suffix = output_format(parser, args.output, "--output")
    delta = perturbation_of(parser, args.perturb)
    p = params_of(args)
    eq = equilibrium_of(p, args.family, args.at)
    period = 2 * math.pi / eq.omega
    span = args.seconds if args.seconds is not None else args.orbits * period
    if not math.isfinite(span):
        option = "--seconds" if args.seconds is not None else "--orbits"
        value = args.seconds if args.seconds is not None else args.orbits
        raise Refusal(f"invalid setting `{option}`: the span must be finite; got {value}")
    if args.points < 2:
        parser.error(f"argument --points: {args.points} must be at least 2")
    t_eval = np.linspace(0.0, span, args.points)
    options: dict[str, Any] = {
        "method": args.method,
        "t_eval": t_eval,
        "formulation": args.formulation,
    }
    for name in ("rtol", "atol", "dt", "order", "max_steps"):
        if getattr(args, name) is not None:
            options[name] = getattr(args, name)
    if args.formulation == "deviation":
        options["reference"] = eq
    start = eq.relative_state().perturbed(delta)
    sol = ss.simulate(p, start, (0.0, span), **options)
    run = {
        "family": args.family,
        "at": eq.omega if args.family == "orbit_normal" else eq.r1,
        "perturbation": dict(zip(RELATIVE_NAMES, delta.tolist())),
        "span": span,
        "method": args.method,
        "formulation": args.formulation,
        "status": sol.status,
        "message": sol.message,
        "success": sol.success,
        "nfev": sol.nfev,
        "naccepted": sol.naccepted,
        "nrejected": sol.nrejected,
    }
    print(
        f"Simulation from {args.family} (omega {eq.omega:.6e} rad/s, period {period:.1f} s)"
        f" over {span:.1f} s with {args.method}: {sol.message}"
    )
    print(
        f"  {len(sol.t)} output points, {sol.nfev} right-hand-side evaluations,"
        f" {sol.naccepted} steps accepted, {sol.nrejected} rejected"
    )
    if len(sol.t):
        print(
            f"  separation {sol.separation.min():.9f} .. {sol.separation.max():.9f} m,"
            f" extension {sol.extension.min():.3e} .. {sol.extension.max():.3e} m"
        )
    if args.output is not None and suffix is not None:
        write_solution(args.output, suffix, sol, p, run)
        print(f"  trajectory written to {args.output}")
    if args.plot is not None:
        from springsat import plot as ssplot

        fig = ssplot.motion(
            sol,
            title=f"springsat simulate: {args.family}, k = {p.k:g} kg/s^2, mu = {p.mu:g} kg/s",
            l=p.l,
            reference_separation=eq.separation,
            period=period,
        )
        fig.savefig(args.plot, dpi=110)
        print(f"  plot written to {args.plot}")
    if not sol.success:
        print(f"springsat: the integration failed: {sol.message}", file=sys.stderr)
        return 1
    return 0


def axis_of(values: Sequence[str], option: str, log: bool, parser: argparse.ArgumentParser) -> Any:
    """The grid of ``START STOP COUNT`` (linear, or logarithmic when ``log``)."""
    try:
        start, stop, count = float(values[0]), float(values[1]), int(values[2])
    except ValueError:
        parser.error(f"argument {option}: {' '.join(values)!r} must be START STOP COUNT")
    if count < 1:
        parser.error(f"argument {option}: COUNT {count} must be at least 1")
    if log:
        if not (start > 0 and stop > 0):
            parser.error(f"argument {option}: a logarithmic axis needs START, STOP > 0")
        return np.geomspace(start, stop, count)
    return np.linspace(start, stop, count)


def write_map(path: str, suffix: str, m: ss.StabilityMap) -> None:
    """Writes the stability map to ``path`` in the format of its suffix, one row per cell."""
    columns: dict[str, Any] = {m.coordinate: m.at.ravel()}
    columns.update({key: value.ravel() for key, value in m.grid.items()})
    for name in ("exists", "stable", "omega", "separation", "extension", "growth_rate"):
        columns[name] = np.asarray(getattr(m, name)).ravel()
    columns["decay_rate"] = m.decay_rate.ravel()
    columns["n_neutral"] = m.n_neutral.ravel()
    columns["status"] = m.status.ravel()
    for mode in ("pitch", "roll", "stretch"):
        for quantity in ("frequency", "decay_rate", "rate_status"):
            columns[f"{mode}_{quantity}"] = getattr(m, f"{mode}_{quantity}").ravel()
    if suffix == ".csv":
        names = list(columns)
        with open(path, "w", encoding="utf-8") as file:
            file.write(",".join(names) + "\n")
            for i in range(m.exists.size):
                cells = [columns[name][i] for name in names]
                file.write(
                    ",".join(
                        repr(float(c)) if isinstance(c, np.floating) else str(c) for c in cells
                    )
                    + "\n"
                )
    elif suffix == ".json":
        record = {
            "family": m.family,
            "params": m.params.as_dict(),
            "params_units": params_units(),
            "shape": list(m.shape),
            "cells": {name: np.asarray(v).tolist() for name, v in columns.items()},
        }
        with open(path, "w", encoding="utf-8") as file:
            json.dump(record, file, indent=1)
    elif suffix == ".npz":
        arrays = {k: np.asarray(v) for k, v in columns.items()}
        arrays["shape"] = np.asarray(m.shape)
        arrays["params"] = np.asarray(json.dumps(m.params.as_dict()))
        arrays["params_units"] = np.asarray(json.dumps(params_units()))
        np.savez(path, **arrays)  # type: ignore[arg-type]
    else:
        m.to_xarray().to_netcdf(path)


def command_map(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    suffix = output_format(parser, args.output, "--output")
    p = params_of(args)
    grid: dict[str, Any] = {}
    if args.vary is not None:
        key = args.vary[0]
        if key not in PARAMETERS:
            parser.error(
                f"argument --vary: {key!r} is not a parameter; one of {', '.join(PARAMETERS)}"
            )
        grid[key] = axis_of(args.vary[1:], "--vary", args.log, parser)[:, None]
    if args.at is not None:
        at = axis_of(args.at, "--at", False, parser)
    else:
        at = np.linspace(6.6e6, 4.2e7, 6) if args.family != "orbit_normal" else None
        if at is None:
            parser.error("argument --at: the orbit_normal family needs its rates omega, rad/s")
    m = ss.stability_map(p, args.family, at=at, **grid)
    statuses = ", ".join(
        f"{name} {count}" for name, count in zip(*np.unique(m.status, return_counts=True))
    )
    print(
        f"Stability map of {args.family} over {m.shape} cells: {statuses};"
        f" {int(m.stable.sum())} spectrally stable"
    )
    if args.output is not None and suffix is not None:
        write_map(args.output, suffix, m)
        print(f"  map written to {args.output}")
    if args.plot is not None:
        from springsat import plot as ssplot

        fig = ssplot.stability_map(m, args.quantity)
        fig.savefig(args.plot, dpi=110)
        print(f"  plot written to {args.plot}")
    return 0


EXAMPLES = """examples:
  springsat                                   the main job (table, motions, run, map, plots)
  springsat table --json                      the paper's table as JSON
  springsat equilibria --k 0.07 --mu 0.01     the three stationary motions and stability
  springsat simulate --k 0.07 --mu 0.01 --family radial --r1 7000002 \\
      --perturb separation_vector_y=0.1 --orbits 3 --method DOP853 --rtol 1e-11 \\
      --output run.csv --plot run.png
  springsat map --mu 1e-3 --vary k 1e-5 1e-1 20 --log --at 6.6e6 4.2e7 10 \\
      --output map.nc --plot map.png
"""


def add_param_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("parameters (default: springsat.Params())")
    for name, entry in PARAMETERS.items():
        flag = "--" + name.replace("_", "-")
        group.add_argument(
            flag,
            dest=name,
            type=float,
            metavar=entry.unit,
            help=f"{entry.doc}, {entry.rule} (default {entry.default:.10g})",
        )


def build_parser() -> argparse.ArgumentParser:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(
        prog="springsat",
        description="springsat: a satellite of two mass points joined by a damped spring."
        " Without a command: the main job on the paper's example.",
        epilog=EXAMPLES,
        formatter_class=formatter,
    )
    parser.add_argument("--version", action="version", version=f"springsat {ss.__version__}")
    parser.add_argument(
        "--plot",
        dest="main_plot",
        default="springsat-motion.png",
        metavar="FILE",
        help="main job: PNG file for the simulation's plot (the map's goes beside it)",
    )
    parser.add_argument("--no-plot", action="store_true", help="main job: skip the plots")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    table = commands.add_parser(
        "table", help="the paper's table", description="The paper's table of S3 at r1 = 7000002 m."
    )
    table.add_argument("--json", action="store_true", help="print JSON")

    equilibria = commands.add_parser(
        "equilibria",
        help="the three stationary motions with their stability",
        description="The stationary motions S1 (along_track), S2 (orbit_normal) and S3"
        " (radial) with their linear stability.",
        epilog="examples:\n  springsat equilibria --k 0.07 --mu 0.01 --r1 7000002 --json\n",
        formatter_class=formatter,
    )
    add_param_options(equilibria)
    equilibria.add_argument("--r1", type=float, metavar="m", help=FAMILY_AT["radial"])
    equilibria.add_argument("--r", type=float, metavar="m", help=FAMILY_AT["along_track"])
    equilibria.add_argument("--omega", type=float, metavar="rad/s", help=FAMILY_AT["orbit_normal"])
    equilibria.add_argument("--json", action="store_true", help="print JSON")

    simulate = commands.add_parser(
        "simulate",
        help="a simulation from a stationary motion plus a perturbation",
        description="Simulates the satellite from a stationary motion plus a perturbation of"
        " its relative state (centre of mass and separation, inertial frame, at t = 0).",
        epilog="examples:\n"
        "  springsat simulate --k 0.07 --perturb separation_velocity_z=1e-4 --orbits 2 \\\n"
        "      --method DOP853 --rtol 1e-11 --output run.npz\n"
        "  springsat simulate --family along_track --at 7e6 --seconds 600 --output run.json\n"
        "  springsat simulate --mu 0 --method stormer --dt 5 --output run.nc --plot run.png\n",
        formatter_class=formatter,
    )
    add_param_options(simulate)
    start = simulate.add_argument_group("start")
    start.add_argument(
        "--family",
        choices=("radial", "along_track", "orbit_normal"),
        default="radial",
        help="the stationary motion to start from (default radial)",
    )
    start.add_argument(
        "--at",
        "--r1",
        dest="at",
        type=float,
        metavar="VALUE",
        help="the family's coordinate: " + "; ".join(f"{k}: {v}" for k, v in FAMILY_AT.items()),
    )
    start.add_argument(
        "--perturb",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="add VALUE (m or m/s) to one component of the start's relative state, NAME one"
        " of com_x .. separation_velocity_z (repeatable)",
    )
    span = simulate.add_argument_group("span").add_mutually_exclusive_group()
    span.add_argument(
        "--orbits", type=float, default=3.0, help="span in orbital periods (default 3)"
    )
    span.add_argument("--seconds", type=float, metavar="s", help="span in seconds")
    simulate.add_argument(
        "--points", type=int, default=1001, help="output points, evenly spaced (default 1001)"
    )
    method = simulate.add_argument_group("method")
    method.add_argument(
        "--method",
        default="auto",
        help="auto (default: rkn12 without friction, dop853 with --mu > 0), RK45 (= dopri5), DOP853"
        " (= dop853), rkn12 (mu = 0), RK4 (= rk4) or stormer",
    )
    method.add_argument(
        "--formulation",
        choices=("relative", "inertial", "deviation"),
        default="relative",
        help="the equations integrated (default relative; deviation: from the start's motion)",
    )
    method.add_argument("--rtol", type=float, help="relative tolerance (default 1e-9)")
    method.add_argument(
        "--atol",
        type=float,
        help="absolute tolerance (m, m/s) of the blocks at the orbit's scale: the centre of"
        " mass's with --formulation relative or deviation (the separation's keep their defaults),"
        " every block with --formulation inertial",
    )
    method.add_argument("--dt", type=float, metavar="s", help="the step of rk4 and stormer")
    method.add_argument("--order", type=int, help="stormer's order (2 to 12, default 10)")
    method.add_argument("--max-steps", dest="max_steps", type=int, help="step limit")
    simulate.add_argument(
        "--output",
        metavar="FILE",
        help="write the trajectory: .csv, .json, .npz or .nc (netCDF, extra springsat[xarray])",
    )
    simulate.add_argument("--plot", metavar="FILE", help="plot the motion to FILE (PNG)")

    stability = commands.add_parser(
        "map",
        help="a stability map of a family over a parameter and its coordinate",
        description="The linear stability of one family over a grid: a parameter (--vary)"
        " against the family's coordinate (--at).",
        epilog="examples:\n"
        "  springsat map --mu 1e-3 --vary k 1e-5 1e-1 20 --log --at 6.6e6 4.2e7 10 \\\n"
        "      --output map.csv --plot map.png\n"
        "  springsat map --family orbit_normal --at 1e-3 1.2e-3 30 --output map.nc\n",
        formatter_class=formatter,
    )
    add_param_options(stability)
    stability.add_argument(
        "--family",
        choices=("radial", "along_track", "orbit_normal"),
        default="radial",
        help="the family (default radial)",
    )
    stability.add_argument(
        "--at",
        nargs=3,
        metavar=("START", "STOP", "COUNT"),
        help="the family's coordinate, evenly spaced (r1 or r, m; omega, rad/s; default for"
        " radial and along_track: 6.6e6 4.2e7 6)",
    )
    stability.add_argument(
        "--vary",
        nargs=4,
        metavar=("NAME", "START", "STOP", "COUNT"),
        help="a parameter's values along the first axis",
    )
    stability.add_argument("--log", action="store_true", help="space --vary logarithmically")
    stability.add_argument(
        "--quantity", default="auto", help="what the figure shows (default auto)"
    )
    stability.add_argument(
        "--output",
        metavar="FILE",
        help="write the map, one row per cell: .csv, .json, .npz or .nc (extra springsat[xarray])",
    )
    stability.add_argument("--plot", metavar="FILE", help="plot the map to FILE (PNG)")
    # Each command's own parser, for its errors (usage and option names).
    for command in (simulate, stability):
        command.set_defaults(command_parser=command)
    return parser


class Refusal(Exception):
    """A command line refused before anything is computed: its message, after "springsat: "."""


#: The quantities the map's figure shows (--quantity), as plot.stability_map takes them.
MAP_QUANTITIES = ("auto", "decay_rate", "growth_rate")


def check_writable(path: str, option: str) -> None:
    """Refuses a file that cannot be written, by creating it (and removing it again if it
    did not exist): the file system's own answer, whoever runs the command."""
    existed = os.path.lexists(path)
    if os.path.isdir(path):
        raise Refusal(f"cannot write {path} ({option}): it is a directory")
    try:
        with open(path, "ab"):
            pass
    except OSError as error:
        raise Refusal(f"cannot write {path} ({option}): {error.strerror}") from error
    if not existed:
        os.unlink(path)


def check_plot(path: str, option: str) -> None:
    """Refuses a figure that cannot be written: no matplotlib, a format it does not write,
    or a file that cannot be created."""
    try:
        from matplotlib.backend_bases import FigureCanvasBase
    except ImportError as error:
        raise Refusal(
            f"cannot write {path} ({option}): the figures need matplotlib: pip install "
            "'springsat[plot]'"
        ) from error
    suffix = pathlib.Path(path).suffix.lower().lstrip(".")
    formats = FigureCanvasBase.get_supported_filetypes()
    if suffix and suffix not in formats:
        raise Refusal(
            f"cannot write {path} ({option}): matplotlib writes no format {suffix!r}; end the "
            f"name in one of {', '.join('.' + f for f in sorted(formats))}"
        )
    check_writable(path, option)


def check_outputs(args: argparse.Namespace) -> None:
    """Refuses, before anything is computed, the outputs the command could not write."""
    if args.command is None:
        if not args.no_plot:
            check_plot(args.main_plot, "--plot")
            check_writable(str(pathlib.Path(args.main_plot).with_name(MAP_PNG)), "--plot")
        return
    if args.command not in ("simulate", "map"):
        return
    if args.command == "map" and args.quantity not in MAP_QUANTITIES:
        raise Refusal(
            f"invalid setting `--quantity`: {args.quantity!r} is not a quantity of the map's "
            f"figure; one of {', '.join(MAP_QUANTITIES)}"
        )
    if args.output is not None and pathlib.Path(args.output).suffix.lower() in OUTPUT_FORMATS:
        check_writable(args.output, "--output")
    if args.plot is not None:
        check_plot(args.plot, "--plot")


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line ``argv`` (default: the process's); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        check_outputs(args)
        if args.command is None:
            main_job(ss.Params(), None if args.no_plot else args.main_plot)
        elif args.command == "table":
            rows = table_rows(ss.Params())
            if args.json:
                json.dump(
                    {"r1": R1, "params": ss.Params().as_dict(), "rows": rows}, sys.stdout, indent=2
                )
                print()
            else:
                print_table(rows)
        elif args.command == "equilibria":
            return command_equilibria(args)
        elif args.command == "simulate":
            return command_simulate(args, args.command_parser)
        else:
            return command_map(args, args.command_parser)
    except (ss.SpringsatError, Refusal) as error:
        print(f"springsat: {error}", file=sys.stderr)
        return 1
    except ImportError as error:
        print(f"springsat: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
