"""The results of :func:`springsat.simulate_many`: :class:`Ensemble` (N runs on one output grid,
from the chunk runner's :class:`~springsat._chunk.Chunk`) and :class:`EnsembleEvent`.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from springsat._chunk import Chunk
from springsat._ensemble.inputs import Starts, import_optional, params_table, start_rows
from springsat._parameters import PARAMETERS
from springsat._springsat import Equilibrium, Params, RelativeState, Solution

if TYPE_CHECKING:
    import xarray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


__all__ = ["Ensemble", "EnsembleEvent"]


#: The quantities whose extremes ``extremes=True`` computes, in the columns' order.
EXTREME_QUANTITIES = ("separation", "extension", "tension", "pitch", "roll")


#: Per-time quantities of a run, (N, n) each, and their units.
SERIES_UNITS = {"separation": "m", "extension": "m", "pitch": "rad", "roll": "rad"}
#: The units of the quantities of EXTREME_QUANTITIES.
EXTREME_UNITS = {**SERIES_UNITS, "tension": "N"}


COMPONENTS = ("x1", "y1", "z1", "x2", "y2", "z2", "vx1", "vy1", "vz1", "vx2", "vy2", "vz2")


RELATIVE_COMPONENTS = ("X", "Y", "Z", "dx", "dy", "dz", "VX", "VY", "VZ", "dvx", "dvy", "dvz")


class EnsembleEvent(NamedTuple):
    """An event that fired during one run of an ensemble (as ``SimulationEvent``).

    Attributes
    ----------
    name : str
        Name of the event (for example "impact").
    t : float
        Time at which it fired, s.
    y : numpy.ndarray
        State [r1, r2, v1, v2] at that time in the output frame (m, m/s), shape (12,).
    relative : numpy.ndarray
        Relative state [R, d, V, d'] at that time, inertial (m, m/s), shape (12,).
    """

    name: str
    t: float
    y: FloatArray
    relative: FloatArray


class Ensemble:
    """The results of :func:`simulate_many`: N runs on one shared output grid.

    Run ``i``'s values are row ``i`` of each array. A run that stopped before the end of
    the grid (a terminal event, a failure) has NaN after its last point: NaN is the one
    no-value marker here, and ``length[i]`` counts the points it reached.

    Attributes
    ----------
    t : numpy.ndarray
        The output grid, s, shape (n,); empty without ``t_eval``.
    y : numpy.ndarray or None
        States [r1, r2, v1, v2] in the output frame (m, m/s), shape (N, 12, n): each run
        in scipy's (12, n) layout. None without ``t_eval`` (no trajectory is kept).
    relative : numpy.ndarray or None
        Relative states [R, d, V, d'] in the inertial frame (m, m/s), shape (N, 12, n).
    separation, extension : numpy.ndarray or None
        Distance between the points |d| and the spring's extension |d| - l, m, (N, n).
    pitch, roll : numpy.ndarray or None
        In-plane and out-of-plane angles of d in the orbital frame, rad, (N, n).
    length : numpy.ndarray
        Points of the grid each run reached, (N,) int64.
    t_final : numpy.ndarray
        Time of the last state each run reached, s, (N,) (on the grid or not).
    y_final, relative_final : numpy.ndarray
        That last state, in the output frame and as a relative state, (N, 12).
    status : numpy.ndarray
        (N,) int64: 0 reached the end, 1 stopped by a terminal event, -1 failed (the step
        limit, a step too small, or the run's own parameters or start were invalid).
    success : numpy.ndarray
        (N,) bool, status >= 0.
    message : list of str
        Why each run stopped (and, for a run that became stiff, from when).
    stiff : numpy.ndarray
        (N,) bool: whether Hairer's test found a run's steps limited by the method's
        stability rather than its accuracy (see ``Solution.stiff``).
    stiff_at : numpy.ndarray
        (N,) time from which each run was stiff, s; NaN where it was not.
    nfev, naccepted, nrejected : numpy.ndarray
        Right-hand-side evaluations and accepted and rejected steps, (N,) int64.
    events : list of list of EnsembleEvent
        The events that fired in each run, in time order.
    event_names : list of str
        The events watched (``events=`` of simulate; ("impact",) by default).
    t_events : list of list of numpy.ndarray
        Per run, one array of times (s) per watched event, like ``Solution.t_events``.
    y_events : list of list of numpy.ndarray
        Per run, one (k, 12) array of states per watched event, like ``Solution.y_events``.
    first_event_t : dict of str to numpy.ndarray
        Event name -> (N,) time of its first occurrence in each run, s; NaN where it did
        not occur.
    extremes : dict of str to numpy.ndarray or None
        With ``extremes=True``: "separation", "extension" (m), "tension" (N), "pitch",
        "roll" (rad) -> (N, 2) columns [min, max] over every step of each run (taken over
        each step's interpolant, not only at output points). None otherwise. A run whose
        least tension is below zero went slack (a slack event), unless it started slack.
    extremes_t : dict of str to numpy.ndarray or None
        The times (s) at which those extremes occur, (N, 2) columns [t_min, t_max].
    params : list of Params
        The parameters of each run (N entries).
    t_span : tuple of float
        The time span (t0, t1) of every run, s.
    options : dict
        The simulate options every run used (``reference`` per run in ``references``).
    references : list of Equilibrium or None
        The reference motion of each run (``formulation="deviation"``), None otherwise.
    """

    t: FloatArray
    y: FloatArray | None
    relative: FloatArray | None
    separation: FloatArray | None
    extension: FloatArray | None
    pitch: FloatArray | None
    roll: FloatArray | None
    length: IntArray
    t_final: FloatArray
    y_final: FloatArray
    relative_final: FloatArray
    status: IntArray
    success: NDArray[np.bool_]
    message: list[str]
    stiff: NDArray[np.bool_]
    stiff_at: FloatArray
    nfev: IntArray
    naccepted: IntArray
    nrejected: IntArray
    event_names: list[str]
    first_event_t: dict[str, FloatArray]
    extremes: dict[str, FloatArray] | None
    extremes_t: dict[str, FloatArray] | None
    params: list[Params]
    t_span: tuple[float, float]
    options: dict[str, Any]
    references: list[Equilibrium | None]

    def __init__(
        self,
        chunk: Chunk,
        *,
        params: list[Params],
        initial: Starts,
        t_span: tuple[float, float],
        options: dict[str, Any],
        references: list[Equilibrium | None],
        event_names: list[str],
    ) -> None:
        self.t = np.asarray(chunk["t"], dtype=np.float64)
        self.y = chunk["y"]
        self.relative = chunk["relative"]
        self.separation = chunk["separation"]
        self.extension = chunk["extension"]
        self.pitch = chunk["pitch"]
        self.roll = chunk["roll"]
        self.length = np.asarray(chunk["length"], dtype=np.int64)
        self.t_final = chunk["t_final"]
        self.y_final = chunk["y_final"]
        self.relative_final = chunk["relative_final"]
        self.status = np.asarray(chunk["status"], dtype=np.int64)
        self.success = self.status >= 0
        self.message = list(chunk["message"])
        self.stiff_at = np.asarray(chunk["stiff_at"], dtype=np.float64)
        self.stiff = ~np.isnan(self.stiff_at)
        self.nfev = np.asarray(chunk["nfev"], dtype=np.int64)
        self.naccepted = np.asarray(chunk["naccepted"], dtype=np.int64)
        self.nrejected = np.asarray(chunk["nrejected"], dtype=np.int64)
        self._raw_events: list[list[tuple[Any, ...]]] = chunk["events"]
        self.event_names = list(event_names)
        self.first_event_t = dict(chunk["first_event_t"])
        for name in self.event_names:
            self.first_event_t.setdefault(name, np.full(len(self.status), np.nan))
        raw = chunk["extremes"]
        if raw is None:
            self.extremes = None
            self.extremes_t = None
        else:
            self.extremes = {name: np.asarray(raw[name])[:, [0, 2]] for name in raw}
            self.extremes_t = {name: np.asarray(raw[name])[:, [1, 3]] for name in raw}
        self.params = params
        self.t_span = t_span
        self.options = options
        self.references = references
        self._initial: Starts = initial
        self._initial_relative = isinstance(initial, list)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        # RelativeStates travel as their arrays [R, d, V, d'] (every digit kept).
        state["_initial"] = start_rows(self._initial)
        return state

    def __len__(self) -> int:
        return len(self.status)

    def __repr__(self) -> str:
        counts = {code: int(np.sum(self.status == code)) for code in (0, 1, -1)}
        return (
            f"Ensemble(runs={len(self)}, points={len(self.t)}, reached_end={counts[0]}, "
            f"stopped_by_event={counts[1]}, failed={counts[-1]})"
        )

    @functools.cached_property
    def events(self) -> list[list[EnsembleEvent]]:
        """The events that fired in each run, in time order."""
        return [
            [EnsembleEvent(str(e[0]), float(e[1]), np.asarray(e[2]), np.asarray(e[3])) for e in run]
            if run
            else []
            for run in self._raw_events
        ]

    @functools.cached_property
    def t_events(self) -> list[list[FloatArray]]:
        """Per run, one array of times (s) per watched event (``event_names``' order)."""
        return [
            [np.array([e.t for e in run if e.name == name]) for name in self.event_names]
            for run in self.events
        ]

    @functools.cached_property
    def y_events(self) -> list[list[FloatArray]]:
        """Per run, one (k, 12) array of states per watched event (``event_names``' order)."""
        return [
            [
                np.array([e.y for e in run if e.name == name]).reshape(-1, 12)
                for name in self.event_names
            ]
            for run in self.events
        ]

    def initial_state(self, i: int) -> FloatArray | RelativeState:
        """The initial state of run ``i``, as it was given (an array or a RelativeState)."""
        i = self._index(i)
        if isinstance(self._initial, list):
            return self._initial[i]
        row = self._initial[i]
        return RelativeState(row) if self._initial_relative else row.copy()

    def _index(self, i: int) -> int:
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)):
            raise TypeError(f"an Ensemble is indexed by a run number (int); got {type(i).__name__}")
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"run {i} out of range for an Ensemble of {n} runs")
        return int(i) % n

    def __getitem__(self, i: int) -> Solution:
        """Run ``i`` as a :class:`~springsat.Solution` (its points on the grid, if any)."""
        return Solution._from_state(self._state_of(self._index(i)))

    def _state_of(self, i: int) -> dict[str, Any]:
        """Run ``i``'s values under Solution's attribute names."""
        k = int(self.length[i])
        empty12 = np.zeros((12, 0))
        state: dict[str, Any] = {
            "t": self.t[:k].copy(),
            "y": empty12 if self.y is None else self.y[i, :, :k].copy(),
            "relative": empty12 if self.relative is None else self.relative[i, :, :k].copy(),
        }
        for key in SERIES_UNITS:
            series = getattr(self, key)
            state[key] = np.zeros(0) if series is None else series[i, :k].copy()
        state.update(
            status=int(self.status[i]),
            message=self.message[i],
            success=bool(self.success[i]),
            stiff_at=None if np.isnan(self.stiff_at[i]) else float(self.stiff_at[i]),
            nfev=int(self.nfev[i]),
            naccepted=int(self.naccepted[i]),
            nrejected=int(self.nrejected[i]),
            events=[tuple(e) for e in self.events[i]],
            t_events=self.t_events[i],
            y_events=self.y_events[i],
            t_final=float(self.t_final[i]),
            y_final=self.y_final[i].copy(),
            relative_final=self.relative_final[i].copy(),
        )
        return state

    def __iter__(self) -> Iterator[Solution]:
        return (self[i] for i in range(len(self)))

    def varying_params(self) -> dict[str, FloatArray]:
        """The Params fields that differ between runs: name -> (N,) values."""
        table = params_table(self.params)
        return {
            name: table[:, j].copy()
            for j, name in enumerate(PARAMETERS)
            if not np.all(table[:, j] == table[0, j])
        }

    def to_xarray(self) -> xarray.Dataset:
        """The ensemble as an xarray Dataset (needs the ``xarray`` extra).

        Dimensions ``run`` (N) and ``time`` (n, the grid ``t``, s), and ``component`` (the
        12 entries of a state). Every per-run array is a variable on ``run``; the Params
        fields that vary across runs are coordinates on ``run`` and the constant ones are
        attributes (``params_<name>``); units are in each variable's ``attrs["units"]``.
        Extremes, when computed, are ``<quantity>_min``, ``<quantity>_max`` and their times
        ``<quantity>_t_min``, ``<quantity>_t_max``; first event times are
        ``first_<event>_t``.

        Returns
        -------
        xarray.Dataset
        """
        xr = import_optional("xarray", "xarray", "Ensemble.to_xarray()")
        run = np.arange(len(self))
        coords: dict[str, Any] = {
            "run": ("run", run),
            "time": ("time", self.t, {"units": "s", "long_name": "output time"}),
            "component": ("component", list(COMPONENTS)),
            "relative_component": ("relative_component", list(RELATIVE_COMPONENTS)),
        }
        varying = self.varying_params()
        for name, values in varying.items():
            coords[name] = ("run", values, param_attrs(name))
        data: dict[str, Any] = {}
        if self.y is not None and self.relative is not None:
            data["y"] = (
                ("run", "component", "time"),
                self.y,
                {"units": "m (positions), m/s (velocities)", "frame": self.options["frame"]},
            )
            data["relative"] = (
                ("run", "relative_component", "time"),
                self.relative,
                {"units": "m (R, d), m/s (V, d')", "frame": "inertial"},
            )
            for key, unit in SERIES_UNITS.items():
                data[key] = (("run", "time"), getattr(self, key), {"units": unit})
        data["length"] = ("run", self.length, {"units": "1", "long_name": "points reached"})
        data["t_final"] = ("run", self.t_final, {"units": "s"})
        data["y_final"] = (("run", "component"), self.y_final, {"units": "m, m/s"})
        data["relative_final"] = (
            ("run", "relative_component"),
            self.relative_final,
            {"units": "m, m/s"},
        )
        data["status"] = ("run", self.status, {"units": "1", "meaning": "0 end, 1 event, -1 fail"})
        data["success"] = ("run", self.success)
        data["message"] = ("run", np.array(self.message, dtype=object))
        data["stiff_at"] = ("run", self.stiff_at, {"units": "s"})
        for key in ("nfev", "naccepted", "nrejected"):
            data[key] = ("run", getattr(self, key), {"units": "1"})
        for name, times in self.first_event_t.items():
            data[f"first_{name}_t"] = ("run", times, {"units": "s"})
        if self.extremes is not None and self.extremes_t is not None:
            for name, values in self.extremes.items():
                unit = EXTREME_UNITS[name]
                data[f"{name}_min"] = ("run", values[:, 0], {"units": unit})
                data[f"{name}_max"] = ("run", values[:, 1], {"units": unit})
                data[f"{name}_t_min"] = ("run", self.extremes_t[name][:, 0], {"units": "s"})
                data[f"{name}_t_max"] = ("run", self.extremes_t[name][:, 1], {"units": "s"})
        attrs: dict[str, Any] = {
            "t_span": list(self.t_span),
            "t_span_units": "s",
            "event_names": list(self.event_names),
        }
        for name, value in self.params[0].as_dict().items():
            if name not in varying:
                attrs[f"params_{name}"] = value
                attrs[f"params_{name}_units"] = PARAMETERS[name].unit
        for name, value in self.options.items():
            if isinstance(value, (str, int, float, bool)):
                attrs[f"option_{name}"] = value
        dataset: xarray.Dataset = xr.Dataset(data, coords=coords, attrs=attrs)
        return dataset


def param_attrs(name: str) -> dict[str, str]:
    """The xarray attributes of a Params field: its unit and what it is (the table's)."""
    entry = PARAMETERS[name]
    return {"units": entry.unit, "long_name": entry.doc}
