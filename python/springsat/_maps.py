"""Maps of stationary motions: :func:`stability_map` and the :class:`StabilityMap` it returns."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np

from springsat._parameters import PARAMETERS
from springsat._springsat import (
    _CELL_STATUS_NAMES,
    _RATE_STATUS_NAMES,
    InvalidParameterError,
    InvalidSettingError,
    Params,
    SpringsatError,
    _stability_cells,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["StabilityMap", "stability_map"]

#: Each family's coordinate `at`: (name, units, meaning).
FAMILIES: dict[str, tuple[str, str, str]] = {
    "radial": ("r1", "m", "distance of A1 from the planet's centre"),
    "along_track": ("r", "m", "radius of the circular orbit of both points"),
    "orbit_normal": ("omega", "rad/s", "orbital rate"),
}
#: The cell statuses, indexed by the native code (the core's names).
STATUS_NAMES: tuple[str, ...] = tuple(_CELL_STATUS_NAMES)
#: A mode's rate status, indexed by the native code (the core's names and "absent").
RATE_STATUS_NAMES: tuple[str, ...] = tuple(_RATE_STATUS_NAMES)
#: The named modes of the separation that a map summarises (Stability.pitch_* and so on).
MODES: tuple[str, ...] = ("pitch", "roll", "stretch")
#: What each mode is.
MODE_MEANINGS: dict[str, str] = {
    "pitch": "in-plane libration",
    "roll": "out-of-plane libration",
    "stretch": "the spring",
}
#: The map's per-cell quantities: (units, meaning).
QUANTITIES: dict[str, tuple[str, str]] = {
    "omega": ("rad/s", "orbital rate of the stationary motion"),
    "separation": ("m", "separation |r1 - r2|"),
    "extension": ("m", "spring extension |r1 - r2| - l"),
    "growth_rate": ("1/s", "largest real part of a mode (Stability.growth_rate)"),
    "decay_rate": ("1/s", "slowest decay rate among the damped modes, 0 if none"),
    "n_neutral": ("1", "modes neither growing nor damped, of 8; -1 where none exists"),
    "stable": ("1", "spectrally stable (no growing mode); False where none exists"),
    "exists": ("1", "the stationary motion exists and its stability was computed"),
}
for _mode in MODES:
    QUANTITIES[f"{_mode}_frequency"] = (
        "rad/s",
        f"{_mode} ({MODE_MEANINGS[_mode]}): frequency of its least damped eigenvalue",
    )
    QUANTITIES[f"{_mode}_decay_rate"] = (
        "1/s",
        f"{_mode} ({MODE_MEANINGS[_mode]}): -Re of its least damped eigenvalue (negative:"
        " grows); 0 where exactly neutral, NaN where undetermined or absent",
    )


class StabilityMap:
    """One family's stationary motion and its linear stability over a grid of cells.

    Returned by :func:`stability_map`. Every per-cell array has the grid's broadcast
    :attr:`shape`; cell ``i`` holds exactly what ``stability(p_i, radial(p_i, at_i))`` (or
    ``along_track``, ``orbit_normal``) gives for that cell's parameters. A plain Python object
    of numpy arrays: it pickles and copies.

    Attributes
    ----------
    family : str
        "radial", "along_track" or "orbit_normal".
    params : Params
        The base parameters; the grid's keys replace some of their fields per cell.
    inputs : dict of str to ndarray
        ``at`` and the grid's keyword arrays as given (float64, their own shapes).
    shape : tuple of int
        The broadcast shape of ``at`` and the grid.
    exists : ndarray of bool
        The stationary motion exists and its stability was computed.
    status_code : ndarray of int8
        0 exists, 1 no member of the family, 2 not converged, 3 invalid parameter, 4 failed;
        :attr:`status` gives the names.
    message : ndarray of object (str)
        The core's error message where the motion does not exist, "" where it does.
    omega : ndarray of float64
        Orbital rate, rad/s.
    separation, extension : ndarray of float64
        Separation ``|r1 - r2|`` and spring extension ``|r1 - r2| - l``, m.
    growth_rate, decay_rate : ndarray of float64
        ``Stability.growth_rate`` and ``Stability.decay_rate``, 1/s.
    n_neutral : ndarray of int64
        ``Stability.n_neutral``; -1 where the motion does not exist.
    stable : ndarray of bool
        ``Stability.stable``; False where the motion does not exist.
    pitch_frequency, roll_frequency, stretch_frequency : ndarray of float64
        ``Stability.pitch_frequency`` and so on, rad/s: the in-plane libration's, the
        out-of-plane libration's and the spring's (NaN where the mode is absent: the
        orbit-normal family has no pitch).
    pitch_decay_rate, roll_decay_rate, stretch_decay_rate : ndarray of float64
        ``Stability.pitch_decay_rate`` and so on, 1/s: positive when damped, negative when the
        mode grows, 0.0 where it is exactly neutral, NaN where it is undetermined or absent.
    pitch_rate_status, roll_rate_status, stretch_rate_status : ndarray of str
        ``Stability.pitch_rate_status`` and so on: "determined", "undetermined" (the rate is
        below its rounding-error bound: no number), "exactly_neutral" (zero by the model's
        symmetry: the roll under friction along the line) or "absent" (no such mode, or no
        motion in the cell).

    The float arrays are NaN where ``exists`` is False (NaN is the no-value marker); the
    per-mode ones also where the mode's rate is undetermined or the mode absent.
    """

    family: str
    params: Params
    inputs: dict[str, NDArray[np.float64]]
    shape: tuple[int, ...]
    exists: NDArray[np.bool_]
    status_code: NDArray[np.int8]
    message: NDArray[np.object_]
    omega: NDArray[np.float64]
    separation: NDArray[np.float64]
    extension: NDArray[np.float64]
    growth_rate: NDArray[np.float64]
    decay_rate: NDArray[np.float64]
    n_neutral: NDArray[np.int64]
    stable: NDArray[np.bool_]
    pitch_frequency: NDArray[np.float64]
    pitch_decay_rate: NDArray[np.float64]
    pitch_rate_status: NDArray[np.str_]
    roll_frequency: NDArray[np.float64]
    roll_decay_rate: NDArray[np.float64]
    roll_rate_status: NDArray[np.str_]
    stretch_frequency: NDArray[np.float64]
    stretch_decay_rate: NDArray[np.float64]
    stretch_rate_status: NDArray[np.str_]

    def __init__(
        self,
        family: str,
        params: Params,
        inputs: Mapping[str, NDArray[np.float64]],
        shape: tuple[int, ...],
        cells: Mapping[str, Any],
    ) -> None:
        self.family = family
        self.params = params
        self.inputs = dict(inputs)
        self.shape = tuple(shape)
        self.exists = np.asarray(cells["exists"], dtype=bool).reshape(shape)
        self.status_code = np.asarray(cells["status"], dtype=np.int8).reshape(shape)
        message = np.empty(len(cells["message"]), dtype=object)
        message[:] = cells["message"]
        self.message = message.reshape(shape)
        for name in ("omega", "separation", "extension", "growth_rate", "decay_rate"):
            setattr(self, name, np.asarray(cells[name], dtype=np.float64).reshape(shape))
        self.n_neutral = np.asarray(cells["n_neutral"], dtype=np.int64).reshape(shape)
        self.stable = np.asarray(cells["stable"], dtype=bool).reshape(shape)
        names = np.asarray(RATE_STATUS_NAMES)
        for mode in MODES:
            for quantity in ("frequency", "decay_rate"):
                key = f"{mode}_{quantity}"
                setattr(self, key, np.asarray(cells[key], dtype=np.float64).reshape(shape))
            codes = np.asarray(cells[f"{mode}_rate_status"], dtype=np.int64).reshape(shape)
            setattr(self, f"{mode}_rate_status", names[codes])

    @property
    def coordinate(self) -> str:
        """The name of the family's coordinate ``at``: "r1", "r" or "omega"."""
        return FAMILIES[self.family][0]

    @property
    def at(self) -> NDArray[np.float64]:
        """``at`` broadcast to :attr:`shape` (a read-only view): r1 or r (m), or omega (rad/s)."""
        return np.broadcast_to(self.inputs["at"], self.shape)

    @property
    def grid(self) -> dict[str, NDArray[np.float64]]:
        """The grid's keys, each broadcast to :attr:`shape` (read-only views)."""
        return {
            key: np.broadcast_to(value, self.shape)
            for key, value in self.inputs.items()
            if key != "at"
        }

    @property
    def status(self) -> NDArray[np.str_]:
        """Each cell's status by name: "exists", "no_member", "not_converged",
        "invalid_parameter" or "failed"."""
        return np.asarray(STATUS_NAMES)[self.status_code]

    def cell_params(self, index: tuple[int, ...]) -> Params:
        """The parameters of the cell at ``index`` (the base with the grid's values there)."""
        return self.params.replace(**{key: float(v[index]) for key, v in self.grid.items()})

    def dims(self) -> list[str]:
        """A name per axis: the first of ``at`` and the grid's keys (in the order given) that
        varies along that axis only, else ``dim_<axis>``."""
        names = [f"dim_{axis}" for axis in range(len(self.shape))]
        taken: set[int] = set()
        for key, value in self.inputs.items():
            axes = _varying_axes(value, len(self.shape))
            if len(axes) == 1 and axes[0] not in taken:
                names[axes[0]] = key
                taken.add(axes[0])
        return names

    def to_xarray(self) -> Any:
        """The map as an ``xarray.Dataset`` (needs the optional extra ``springsat[xarray]``).

        Dims are named by :meth:`dims` (after ``at`` and the grid's keys); ``at`` and every
        grid key are coordinates with their values (1-d on the axis they vary along, scalar
        when constant, n-d otherwise); every per-cell array is a data variable, with
        ``status`` and ``message`` as strings; units and meanings are in each variable's
        ``attrs``; the family and the base parameters in the Dataset's ``attrs``.
        """
        try:
            import xarray as xr
        except ImportError as error:  # pragma: no cover - exercised without the extra
            raise ImportError(
                "StabilityMap.to_xarray needs xarray: pip install 'springsat[xarray]'"
            ) from error
        dims = self.dims()
        coords: dict[str, Any] = {}
        for key, value in self.inputs.items():
            axes = _varying_axes(value, len(self.shape))
            aligned = value.reshape((1,) * (len(self.shape) - value.ndim) + value.shape)
            squeezed = aligned.reshape([aligned.shape[a] for a in axes])
            if key == "at":
                name, units, meaning = FAMILIES[self.family]
                labels = {"units": units, "long_name": f"{name}: {meaning}"}
            else:
                labels = {"units": PARAMETERS[key].unit, "long_name": PARAMETERS[key].doc}
            coords[key] = (tuple(dims[a] for a in axes), squeezed, labels)
        data: dict[str, Any] = {}
        for name, (units, meaning) in QUANTITIES.items():
            data[name] = (dims, getattr(self, name), {"units": units, "long_name": meaning})
        data["status"] = (
            dims,
            self.status,
            {"long_name": "why the motion does or does not exist: " + ", ".join(STATUS_NAMES)},
        )
        data["message"] = (
            dims,
            self.message.astype(str),
            {"long_name": "the core's error message where the motion does not exist"},
        )
        for mode in MODES:
            data[f"{mode}_rate_status"] = (
                dims,
                getattr(self, f"{mode}_rate_status"),
                {
                    "long_name": f"what is known of the {mode}'s rate: "
                    + ", ".join(RATE_STATUS_NAMES)
                },
            )
        attrs: dict[str, Any] = {
            "family": self.family,
            "at": f"{self.coordinate} ({FAMILIES[self.family][1]}): {FAMILIES[self.family][2]}",
        }
        for field, number in self.params.as_dict().items():
            attrs[f"params_{field}"] = number
            attrs[f"params_{field}_units"] = PARAMETERS[field].unit
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def __repr__(self) -> str:
        return (
            f"StabilityMap(family={self.family!r}, shape={self.shape}, "
            f"exists={int(self.exists.sum())}/{self.exists.size}, "
            f"stable={int(self.stable.sum())})"
        )


def _varying_axes(value: NDArray[np.float64], ndim: int) -> list[int]:
    """The axes of the broadcast shape (of ``ndim`` axes) along which ``value`` varies."""
    offset = ndim - value.ndim
    return [offset + i for i, n in enumerate(value.shape) if n > 1]


def _real_array(value: object, key: str) -> NDArray[np.float64]:
    """``value`` as a float64 array; TypeError naming ``key`` for other dtypes."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:
        raise TypeError(f"grid key `{key}` must be an array of real numbers: {error}") from error
    if array.dtype.kind not in "fiu":
        raise TypeError(
            f"grid key `{key}` must be an array of real numbers (float or integer dtype);"
            f" got dtype {array.dtype}"
        )
    return np.asarray(array, dtype=np.float64)


def stability_map(
    params: Params,
    family: str,
    *,
    at: ArrayLike,
    workers: int | None = None,
    **grid: ArrayLike,
) -> StabilityMap:
    """One family's stationary motion and its linear stability over a grid of parameters.

    Parameters
    ----------
    params : Params
        The base parameters; each grid key replaces that field per cell.
    family : {"radial", "along_track", "orbit_normal"}
        The stationary motion: S3 (``radial``, ``at`` is r1, m), S1 (``along_track``, ``at``
        is the orbit radius r, m) or S2 (``orbit_normal``, ``at`` is the rate omega, rad/s).
    at : float or array_like
        The family's coordinate; it broadcasts with the grid like a grid key.
    workers : int, optional
        Threads computing the cells (default: every core). The GIL is released; Ctrl-C stops
        the computation and raises KeyboardInterrupt.
    **grid : array_like
        Fields of :class:`Params` (the names of :data:`springsat.PARAMETERS`), each an
        array of values, broadcast numpy-style together with
        ``at``: ``k=np.logspace(-5, -1, 30)[:, None], at=np.linspace(6.6e6, 4.2e7, 10)``
        is a 30 x 10 map.

    Returns
    -------
    StabilityMap
        Per-cell arrays of the broadcast shape. A cell without a stationary motion (no member
        of the family, a solver that did not converge) has ``exists`` False, its status and
        message, and NaN values; it never raises.

    Raises
    ------
    InvalidParameterError
        A grid key that is not a field of Params, a grid value that breaks its field's rule,
        or an ``at`` that is not positive and finite: the message names the key and the
        index of the cell.
    InvalidSettingError
        An unknown family, shapes that do not broadcast (naming the keys), workers < 1.
    TypeError
        ``params`` not a Params, or a grid value that is not an array of real numbers.

    Examples
    --------
    >>> import numpy as np, springsat as ss
    >>> m = ss.stability_map(ss.Params(mu=1e-3), "radial",
    ...                      k=np.logspace(-5, -2, 4)[:, None], at=[7.0e6, 2.0e7])
    >>> m.shape, m.exists[0].tolist()
    ((4, 2), [False, True])
    """
    if not isinstance(params, Params):
        raise TypeError(f"`params` must be a Params, got {type(params).__name__}")
    if family not in FAMILIES:
        raise InvalidSettingError(
            f"invalid setting `family`: must be one of {', '.join(map(repr, FAMILIES))};"
            f" got {family!r}"
        )
    for key in grid:
        if key not in PARAMETERS:
            raise InvalidParameterError(
                f"unknown grid key `{key}`: not a field of Params"
                f" (the fields are {', '.join(PARAMETERS)})"
            )
    inputs: dict[str, NDArray[np.float64]] = {"at": _real_array(at, "at")}
    for key, value in grid.items():
        inputs[key] = _real_array(value, key)
    shape: tuple[int, ...] = ()
    seen: list[str] = []
    for key, value in inputs.items():
        try:
            shape = np.broadcast_shapes(shape, value.shape)
        except ValueError:
            before = ", ".join(f"{k} {inputs[k].shape}" for k in seen)
            raise InvalidSettingError(
                f"invalid setting `{key}`: its shape {value.shape} does not broadcast with"
                f" the keys before it ({before})"
            ) from None
        seen.append(key)
    at_values = np.broadcast_to(inputs["at"], shape)
    bad = np.argwhere(~(np.isfinite(at_values) & (at_values > 0.0)))
    if len(bad):
        index = tuple(int(i) for i in bad[0])
        name = FAMILIES[family][0]
        raise InvalidParameterError(
            f"invalid parameter `at` ({name}) = {float(at_values[index])!r} at index {index}:"
            " must be a positive finite number"
        )
    # One Params per distinct cell of the grid's keys (without `at`), then broadcast.
    grid_shape = np.broadcast_shapes(*(inputs[key].shape for key in grid)) if grid else ()
    grid_values = {key: np.broadcast_to(inputs[key], grid_shape) for key in grid}
    cell_params = np.empty(grid_shape, dtype=object)
    for index in np.ndindex(grid_shape):
        changes = {key: float(value[index]) for key, value in grid_values.items()}
        try:
            cell_params[index] = params.replace(**changes) if changes else params
        except SpringsatError as error:
            key = next(k for k, v in changes.items() if not _valid(params, k, v))
            full = (0,) * (len(shape) - len(grid_shape)) + index
            raise type(error)(f"{error} (grid key `{key}` at index {full})") from None
    params_list = np.broadcast_to(cell_params, shape).ravel().tolist()
    name = cast('Literal["radial", "along_track", "orbit_normal"]', family)
    cells = _stability_cells(params_list, name, at_values.ravel(), workers=workers)
    return StabilityMap(family, params, inputs, shape, cells)


def _valid(params: Params, key: str, value: float) -> bool:
    try:
        params.replace(**{key: value})
    except SpringsatError:
        return False
    return True
