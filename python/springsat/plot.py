"""Plots of springsat results (needs matplotlib: ``pip install springsat[plot]``).

Every function takes a result of springsat (a :class:`springsat.Solution`, an
:class:`springsat.Ensemble`) and returns the matplotlib Figure it drew, so that a notebook
shows it and a script can ``fig.savefig("motion.png")``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from springsat._ensemble import Ensemble
    from springsat._springsat import Solution

__all__ = ["ensemble", "motion", "tilt_from_vertical", "time_axis"]


def _pyplot() -> Any:
    try:
        # Without a display matplotlib picks its file-only backend (Agg) by itself.
        import matplotlib.pyplot as plt
    except ImportError as error:  # pragma: no cover - exercised without the extra
        raise ImportError(
            "springsat.plot needs matplotlib: pip install 'springsat[plot]'"
        ) from error
    return plt


def tilt_from_vertical(
    pitch: NDArray[np.float64], roll: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Angle between the line A1A2 and the local vertical, degrees, in [0, 180].

    pitch, roll: the in-plane and out-of-plane angles of the separation r1 - r2 in the orbital
    frame of the centre of mass, rad (Solution.pitch, Solution.roll). 0 means A1 straight
    above A2, 90 means A1A2 horizontal, 180 means A1 straight below A2.
    """
    cosine = np.cos(np.asarray(pitch, dtype=float)) * np.cos(np.asarray(roll, dtype=float))
    return np.asarray(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))


_SECONDS = {"days": 86400.0, "h": 3600.0, "min": 60.0, "s": 1.0}


def time_axis(t: NDArray[np.float64]) -> tuple[NDArray[np.float64], str]:
    """Times in s rescaled to a readable unit: (values, unit label)."""
    span = float(np.max(np.abs(t))) if len(t) else 0.0
    for unit, seconds in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if span >= 3 * seconds:
            return np.asarray(t) / seconds, unit
    return np.asarray(t), "s"


def motion(
    solution: Solution,
    title: str | None = None,
    l: float | None = None,
    reference_separation: float | None = None,
    period: float | None = None,
) -> Any:
    """Separation |r1 - r2| (m), spring extension |r1 - r2| - l (mm or m) and the angle between
    the line A1A2 and the local vertical (degrees) against time, in three stacked panels.

    solution: a Solution of springsat.simulate; title: the figure's title; l: the spring's
    natural length, m (needed to mark the stretched/compressed boundary and the reference
    extension); reference_separation: a separation to mark, m (for example the equilibrium's);
    period: the orbital period, s, marked on the time axis. Returns the matplotlib Figure.
    """
    plt = _pyplot()
    t, unit = time_axis(solution.t)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9.0, 8.5), constrained_layout=True)
    sep_ax, ext_ax, tilt_ax = axes

    sep_ax.plot(t, solution.separation, color="tab:blue", label="separation")
    if reference_separation is not None:
        sep_ax.axhline(
            reference_separation,
            color="0.4",
            linestyle="--",
            linewidth=1.0,
            label=f"equilibrium {reference_separation:.4f} m",
        )
    sep_ax.set_ylabel("separation |A1A2| (m)")
    sep_ax.ticklabel_format(axis="y", useOffset=False)
    sep_ax.legend(
        loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize="small", frameon=False
    )

    ext = np.asarray(solution.extension)
    scale, prefix = _length_unit(ext)
    ext_ax.plot(t, ext / scale, color="tab:orange", label="extension")
    if reference_separation is not None and l is not None:
        ext_ax.axhline(
            (reference_separation - l) / scale,
            color="0.4",
            linestyle="--",
            linewidth=1.0,
            label="equilibrium",
        )
    ext_ax.set_ylabel(f"spring extension ({prefix}m)\n> 0: stretched")
    ext_ax.legend(
        loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize="small", frameon=False
    )

    pitch = np.degrees(np.asarray(solution.pitch))
    tilt_ax.plot(
        t, tilt_from_vertical(solution.pitch, solution.roll), color="tab:green", label="angle"
    )
    tilt_ax.plot(
        t,
        pitch,
        color="tab:purple",
        linestyle=":",
        linewidth=1.2,
        label="in-plane part (pitch), + = A1 ahead",
    )
    tilt_ax.axhline(0.0, color="0.4", linewidth=0.8)
    tilt_ax.set_ylabel("angle of A1A2 from\nlocal vertical (deg)")
    tilt_ax.legend(
        loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize="small", frameon=False
    )
    xlabel = f"time ({unit})"
    if period is not None:
        scaled_period = period / _SECONDS[unit]
        xlabel += f"; one orbit = {scaled_period:.3g} {unit}"
        for k in range(1, int(abs(float(solution.t[-1])) / period) + 1 if len(t) else 0):
            for ax in axes:
                ax.axvline(k * scaled_period, color="0.85", linewidth=0.8, zorder=0)
    tilt_ax.set_xlabel(xlabel)

    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


def _length_unit(values: NDArray[np.float64]) -> tuple[float, str]:
    span = float(np.max(np.abs(values))) if len(values) else 0.0
    for scale, prefix in ((1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n")):
        if span >= scale:
            return scale, prefix
    return 1e-9, "n"


# ---------------------------------------------------------------------------------------
# Ensembles


def ensemble(
    ens: Ensemble,
    percentiles: tuple[float, ...] = (5.0, 25.0, 50.0, 75.0, 95.0),
    title: str | None = None,
    period: float | None = None,
) -> Any:
    """Percentile bands over the runs of an ensemble: separation (m) and pitch (degrees)
    against time, in two stacked panels.

    Parameters
    ----------
    ens : Ensemble
        A result of ``springsat.simulate_many`` with an output grid (``t_eval``). At each
        time the percentiles are taken over the runs that reached it: a run that stopped
        early is NaN there and left out.
    percentiles : tuple of float, optional
        An odd number of percentages in [0, 100], increasing: the middle one is drawn as a
        line, the pairs around it as nested bands (by default 5-95 and 25-75 around the
        median).
    title : str, optional
        The figure's title.
    period : float, optional
        The orbital period, s, quoted on the time axis.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InvalidSettingError
        ``ens`` has no trajectories (no ``t_eval``), or ``percentiles`` breaks its rule.
    """
    from springsat._springsat import InvalidSettingError

    if ens.separation is None or ens.pitch is None:
        raise InvalidSettingError(
            "`ens` has no trajectories (simulate_many without t_eval): give t_eval to plot "
            "them over time"
        )
    levels = [float(q) for q in percentiles]
    if (
        len(levels) % 2 == 0
        or any(not 0.0 <= q <= 100.0 for q in levels)
        or levels != sorted(levels)
    ):
        raise InvalidSettingError(
            f"`percentiles` {tuple(percentiles)}: an odd number of values in [0, 100], increasing"
        )
    plt = _pyplot()
    t, unit = time_axis(ens.t)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9.0, 6.5), constrained_layout=True)
    reached = np.sum(~np.isnan(ens.separation), axis=0)
    for ax, values, label in (
        (axes[0], np.asarray(ens.separation), "separation |A1A2| (m)"),
        (axes[1], np.degrees(np.asarray(ens.pitch)), "pitch (deg), + = A1 ahead"),
    ):
        bands = _percentiles(values, levels, reached)
        middle = len(levels) // 2
        for j in range(middle):
            alpha = 0.15 + 0.25 * j / max(1, middle - 1)
            ax.fill_between(
                t,
                bands[j],
                bands[-1 - j],
                color="tab:blue",
                alpha=alpha,
                linewidth=0.0,
                label=f"{levels[j]:g}-{levels[-1 - j]:g} %",
            )
        ax.plot(t, bands[middle], color="tab:blue", label=f"{levels[middle]:g} % (median)")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(
            loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, fontsize="small", frameon=False
        )
    axes[0].ticklabel_format(axis="y", useOffset=False)
    xlabel = f"time ({unit}); {len(ens)} runs"
    if period is not None:
        xlabel += f"; one orbit = {period / _SECONDS[unit]:.3g} {unit}"
    if np.any(reached < len(ens)):
        xlabel += f"; {int(np.sum(ens.length < len(ens.t)))} stopped early"
    axes[1].set_xlabel(xlabel)
    if title:
        fig.suptitle(title)
    return fig


def _percentiles(
    values: NDArray[np.float64], levels: list[float], reached: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Percentiles over the runs (axis 0) at each time, NaN where no run reached it."""
    out = np.full((len(levels), values.shape[1]), np.nan)
    some = reached > 0
    if np.any(some):
        out[:, some] = np.nanpercentile(values[:, some], levels, axis=0)
    return out
