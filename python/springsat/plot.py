"""Plots of springsat results (needs matplotlib: ``pip install springsat[plot]``).

Every function takes a result of springsat (a :class:`springsat.Solution`, an
:class:`springsat.Ensemble`, a :class:`springsat.StabilityMap`) and returns the matplotlib
Figure it drew, so that a notebook shows it and a script can ``fig.savefig("motion.png")``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from springsat._springsat import Solution

__all__ = ["motion", "tilt_from_vertical", "time_axis"]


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


# ---------------------------------------------------------------------------------------------
# Stability maps
# ---------------------------------------------------------------------------------------------

__all__ += ["STABILITY_MAP_QUANTITIES", "stability_map"]

if TYPE_CHECKING:
    from springsat._maps import StabilityMap


#: What :func:`stability_map` can draw (its ``quantity``).
STABILITY_MAP_QUANTITIES: tuple[str, ...] = (
    "auto",
    "growth_rate",
    "decay_rate",
    "pitch_decay_rate",
    "roll_decay_rate",
    "stretch_decay_rate",
)

#: Colours and hatches of the cells that carry no number.
_NO_MOTION = "0.82"
_HATCH = "////"
_HATCH_FACE = "0.94"
_HATCH_EDGE = "0.45"


def _cell_edges(centres: NDArray[np.float64], log: bool) -> NDArray[np.float64]:
    """Edges between and around increasing cell centres (midpoints; geometric on a log
    axis). On a linear axis of positive values the first edge stays above zero (at least
    half the first centre)."""
    values = np.log10(centres) if log else np.asarray(centres, dtype=float)
    if len(values) == 1:
        half = 0.5 if log else max(abs(float(values[0])) * 0.05, 0.5)
        edges = np.array([values[0] - half, values[0] + half])
    else:
        middle = 0.5 * (values[1:] + values[:-1])
        edges = np.concatenate([[2 * values[0] - middle[0]], middle, [2 * values[-1] - middle[-1]]])
    if log:
        return np.asarray(10.0**edges)
    if values[0] > 0 and edges[0] <= 0:
        edges[0] = 0.5 * values[0]
    return np.asarray(edges)


def _is_log_axis(values: NDArray[np.float64]) -> bool:
    """A positive axis spanning more than a factor 30 is drawn logarithmic."""
    v = np.asarray(values, dtype=float)
    return bool(len(v) > 1 and np.all(v > 0) and v.max() / v.min() > 30.0)


def _map_axes(
    m: StabilityMap,
) -> tuple[list[NDArray[np.float64]], list[NDArray[np.intp]], list[str]]:
    """Each axis's values in increasing order, the order that sorts the map's cells along it,
    and its label: the coordinate that :meth:`StabilityMap.dims` names, a single value given
    along an axis of one cell, else the cell index. Refuses an empty map and an axis with
    repeated values."""
    import springsat as ss
    from springsat._maps import FAMILIES
    from springsat._parameters import PARAMETERS

    if 0 in m.shape:
        raise ss.InvalidSettingError(
            f"invalid setting `m`: the map has no cells (shape {m.shape}); plot.stability_map"
            " needs at least one cell along each axis"
        )
    values: list[NDArray[np.float64]] = []
    orders: list[NDArray[np.intp]] = []
    labels: list[str] = []
    for axis, name in enumerate(m.dims()):
        if name not in m.inputs and m.shape[axis] == 1:
            # A single row or column: named by a single value given along it, if any.
            name = next(
                (
                    key
                    for key, value in m.inputs.items()
                    if value.size == 1 and value.ndim >= len(m.shape) - axis
                ),
                name,
            )
        if name in m.inputs:
            raw = np.asarray(m.inputs[name], dtype=float).reshape(-1)
            if name == "at":
                coordinate, units, _ = FAMILIES[m.family]
                label, what = f"{coordinate} ({units})", f"`at` ({coordinate})"
            else:
                label, what = PARAMETERS[name].label, f"`{name}`"
        else:
            raw = np.arange(m.shape[axis], dtype=float)
            label, what = f"cell index along axis {axis}", f"axis {axis}"
        order = np.argsort(raw, kind="stable")
        ordered = raw[order]
        repeated = ordered[1:][np.diff(ordered) == 0.0]
        if repeated.size:
            value = float(repeated[0])
            count = int(np.sum(raw == value))
            raise ss.InvalidSettingError(
                f"invalid setting `m`: its axis {axis}, {what}, has repeated values"
                f" ({value!r} {count} times): each row or column of the heat map needs its own"
                " value; give each value once (a single value is drawn as one row or column)"
            )
        values.append(ordered)
        orders.append(order)
        labels.append(label)
    return values, orders, labels


def _mesh(ax: Any, x: Any, y: Any, mask: Any, **style: Any) -> Any:
    """Cells where ``mask`` holds, in one flat colour or hatch (``style`` for ``pcolor``)."""
    from matplotlib.colors import ListedColormap

    face = style.pop("facecolor", "white")
    data = np.where(mask, 1.0, np.nan)  # NaN cells are not drawn
    return ax.pcolor(x, y, data, cmap=ListedColormap([face]), **style)


def stability_map(
    m: StabilityMap,
    quantity: str = "auto",
    *,
    title: str | None = None,
    threshold: bool = True,
    neutral: bool = False,
    ax: Any = None,
) -> Any:
    """A heat map of a two-dimensional :class:`springsat.StabilityMap`.

    Parameters
    ----------
    m : StabilityMap
        A map whose two axes each have a coordinate varying along it alone (``at`` or a grid
        key, :meth:`StabilityMap.dims`); an axis without one is drawn by cell index. The axes
        are drawn in increasing order whatever the order of the grid (the cells move with
        their values).
    quantity : {"auto", "growth_rate", "decay_rate", "pitch_decay_rate", "roll_decay_rate", \
"stretch_decay_rate"}
        What the colour shows, on logarithmic scales:

        - ``"auto"`` (the default): what a designer asks of each cell. Where the motion is
          unstable, its growth rate (1/s); where it is stable, the pitch libration's damping
          time, the e-folding time of its amplitude ``1 / pitch_decay_rate``, in orbits of
          the motion (``omega / (2 pi pitch_decay_rate)``). Stable cells whose pitch rate is
          undetermined (below its rounding-error bound) are hatched, those where the pitch
          is exactly neutral (no friction) white; the legend states the roll's rate, which a
          damper along the line leaves exactly neutral in the radial and along-track
          families.
        - ``"growth_rate"``: the unstable cells' growth rates (the stable ones white).
        - ``"decay_rate"``: ``StabilityMap.decay_rate``, the slowest damping among all damped
          modes, the centre of mass's epicycle included (at the level of rounding in most
          cells: the boundary where it crosses its bound is not physics).
        - ``"pitch_decay_rate"``, ``"roll_decay_rate"``, ``"stretch_decay_rate"``: that
          mode's decay rate (1/s) where it is determined and damped; cells where it grows,
          is undetermined, exactly neutral or absent are drawn as such.

        Cells where the motion does not exist are light grey.
    title : str, optional
        The axes' title.
    threshold : bool
        For a radial map over ``k`` and ``at`` (r1) with no other key varying, draw the
        family's existence threshold k*(r1) from :func:`springsat.radial_threshold`.
    neutral : bool
        Mark the cells whose number of neutral modes (``n_neutral``) differs from the map's
        most common one, a small hollow marker per value (the colour stays visible).
    ax : matplotlib Axes, optional
        Where to draw; a new Figure otherwise.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on. The boundary between stable and unstable cells, when the map
        has both, is a solid black contour.

    Raises
    ------
    InvalidSettingError
        A map that is not 2-d, has no cells, or has an axis with repeated values (each row
        and column of the heat map needs its own value); an unknown ``quantity``.
    """
    plt = _pyplot()
    from matplotlib.colors import LogNorm
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    import springsat as ss

    if len(m.shape) != 2:
        raise ss.InvalidSettingError(
            f"invalid setting `m`: plot.stability_map draws a 2-d map; this one has shape {m.shape}"
        )
    if quantity not in STABILITY_MAP_QUANTITIES:
        raise ss.InvalidSettingError(
            "invalid setting `quantity`: must be one of "
            + ", ".join(map(repr, STABILITY_MAP_QUANTITIES))
            + f"; got {quantity!r}"
        )
    (y_values, x_values), (y_order, x_order), (y_label, x_label) = _map_axes(m)

    def cells(values: Any) -> Any:
        """A per-cell array in the drawn order: rows up the y axis, columns along x."""
        return np.asarray(values)[np.ix_(y_order, x_order)]

    y_log, x_log = _is_log_axis(y_values), _is_log_axis(x_values)
    if ax is None:
        fig, ax = plt.subplots(figsize=(8.0, 5.5), constrained_layout=True)
    else:
        fig = ax.figure
    ax.set_facecolor("white")
    x_edges, y_edges = _cell_edges(x_values, x_log), _cell_edges(y_values, y_log)
    exists, stable = cells(m.exists), cells(m.stable)
    handles: list[Any] = []
    if not exists.all():
        _mesh(ax, x_edges, y_edges, ~exists, facecolor=_NO_MOTION)
        handles.append(Patch(facecolor=_NO_MOTION, label="no stationary motion"))

    def colour(values: Any, where: Any, cmap: str, label: str) -> None:
        """``values`` where ``where`` holds and they are positive, on a log scale with its
        colour bar."""
        where = where & (np.nan_to_num(values) > 0)
        if not where.any():
            return
        shown = np.where(where, values, np.nan)  # NaN cells are not drawn
        mesh = ax.pcolormesh(
            x_edges,
            y_edges,
            shown,
            cmap=cmap,
            norm=LogNorm(vmin=float(np.nanmin(shown)), vmax=float(np.nanmax(shown))),
        )
        fig.colorbar(mesh, ax=ax, label=label)

    def blank(where: Any, label: str) -> None:
        if where.any():
            handles.append(Patch(facecolor="white", edgecolor="0.5", label=label))

    def hatched(where: Any, label: str, edge: str = _HATCH_EDGE) -> None:
        if where.any():
            _mesh(
                ax,
                x_edges,
                y_edges,
                where,
                facecolor=_HATCH_FACE,
                hatch=_HATCH,
                edgecolor=edge,
                linewidth=0.0,
            )
            handles.append(Patch(facecolor=_HATCH_FACE, edgecolor=edge, hatch=_HATCH, label=label))

    unstable = exists & ~stable
    if quantity in ("auto", "growth_rate"):
        colour(cells(m.growth_rate), unstable, "YlOrRd", "growth rate, unstable cells (1/s)")
    if quantity == "auto":
        status = cells(m.pitch_rate_status)
        rate = cells(m.pitch_decay_rate)
        damped = exists & stable & (status == "determined") & (np.nan_to_num(rate) > 0)
        orbits = cells(m.omega) / (2.0 * np.pi * np.where(damped, rate, 1.0))
        colour(orbits, damped, "viridis", "pitch damping time, stable cells (orbits)")
        hatched(exists & stable & (status == "undetermined"), "pitch damping below rounding")
        blank(exists & stable & (status == "exactly_neutral"), "pitch not damped (no friction)")
        blank(exists & stable & (status == "absent"), "stable, no pitch mode")
    elif quantity == "growth_rate":
        blank(exists & stable, "stable (no growing mode)")
    elif quantity == "decay_rate":
        rate = cells(m.decay_rate)
        damped = exists & (np.nan_to_num(rate) > 0)
        colour(rate, damped, "viridis", "slowest decay rate, any mode (1/s)")
        blank(exists & ~damped, "no damped mode")
    else:
        mode = quantity.removesuffix("_decay_rate")
        status = cells(getattr(m, f"{mode}_rate_status"))
        rate = cells(getattr(m, quantity))
        determined = exists & (status == "determined")
        damped = determined & (np.nan_to_num(rate) > 0)
        colour(rate, damped, "viridis", f"{mode} decay rate (1/s)")
        hatched(determined & ~damped, f"{mode} grows", edge="tab:red")
        hatched(exists & (status == "undetermined"), f"{mode} rate below rounding")
        blank(exists & (status == "exactly_neutral"), f"{mode} exactly neutral")
        blank(exists & (status == "absent"), f"no {mode} mode")
    if quantity != "roll_decay_rate" and exists.any():
        roll = cells(m.roll_rate_status)[exists]
        neutral_rolls = int(np.sum(roll == "exactly_neutral"))
        if neutral_rolls == roll.size:
            text = (
                "roll: exactly neutral in every cell\n"
                "(friction along the line exerts no torque on it)"
            )
        elif neutral_rolls:
            text = f"roll: exactly neutral in {neutral_rolls} of {roll.size} cells"
        else:
            text = ""
        if text:
            handles.append(Line2D([], [], linestyle="none", label=text))
    if stable[exists].any() and not stable[exists].all():
        ax.contour(
            x_values,
            y_values,
            np.where(exists, stable, np.nan).astype(float),
            levels=[0.5],
            colors="black",
            linewidths=1.5,
        )
    dims = m.dims()
    if (
        threshold
        and m.family == "radial"
        and dims[0] == "k"
        and dims[1] == "at"
        and all(v.size == 1 for key, v in m.inputs.items() if key not in ("k", "at"))
    ):
        base = m.params.replace(
            **{
                key: float(v.reshape(-1)[0])
                for key, v in m.inputs.items()
                if key not in ("k", "at")
            }
        )
        r1 = (
            np.geomspace(x_edges[0], x_edges[-1], 200)
            if x_log
            else np.linspace(x_edges[0], x_edges[-1], 200)
        )
        k_star = []
        for r in r1:
            try:
                k_star.append(ss.radial_threshold(base, r1=float(r)).k)
            except ss.SpringsatError:
                k_star.append(np.nan)
        (line,) = ax.plot(r1, k_star, color="tab:red", linewidth=2.0, label="threshold k*(r1)")
        handles.append(line)
    if neutral:
        counts = cells(m.n_neutral)
        present = counts[exists]
        if present.size and len(np.unique(present)) > 1:
            usual = np.bincount(present).argmax()
            markers = iter(("o", "s", "^", "v", "D", "x", "+", "*", "."))
            for value in np.unique(present):
                if value == usual:
                    continue
                rows, cols = np.nonzero(exists & (counts == value))
                (points,) = ax.plot(
                    x_values[cols],
                    y_values[rows],
                    linestyle="none",
                    marker=next(markers, "."),
                    markerfacecolor="none",
                    markeredgecolor="white",
                    markeredgewidth=0.8,
                    markersize=3.5,
                    label=f"n_neutral = {value} (elsewhere {usual})",
                )
                handles.append(points)
    if handles:
        # Below the axes, so that it hides no cell.
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.12),
            ncol=2,
            fontsize="small",
            frameon=False,
        )
    ax.set_xscale("log" if x_log else "linear")
    ax.set_yscale("log" if y_log else "linear")
    ax.set_xlim(x_edges[0], x_edges[-1])
    ax.set_ylim(y_edges[0], y_edges[-1])
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    if title:
        ax.set_title(title)
    return fig


# ---------------------------------------------------------------------------------------------
# Ensembles
# ---------------------------------------------------------------------------------------------

__all__ += ["ensemble"]

if TYPE_CHECKING:
    from springsat._ensemble import Ensemble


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
