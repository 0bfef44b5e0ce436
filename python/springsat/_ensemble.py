"""Ensembles: many runs of :func:`springsat.simulate` on every core, or on a Dask cluster.

:func:`simulate_many` runs N trajectories that share one time span and one set of
``simulate`` options, with one or N :class:`~springsat.Params` and N initial states, and
returns an :class:`Ensemble`. The runs go to the native chunk runner
``springsat._springsat._simulate_chunk`` (Rust threads, the GIL released), in one call, in
chunks of ``chunk_size`` (``store=``), or one chunk per Dask task (``client=``). Each run's
results are bit-identical to those of ``simulate`` for the same run, whatever the number of
threads, chunks or machines.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
import math
import os
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from springsat import _springsat
from springsat._springsat import (
    Equilibrium,
    InvalidSettingError,
    Params,
    RelativeState,
    Solution,
    SpringsatError,
    simulate,
)

if TYPE_CHECKING:
    import xarray

__all__ = ["Ensemble", "EnsembleEvent", "simulate_many"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Chunk = dict[str, Any]
#: Initial states: an (N, 12) array of states, or N RelativeStates.
Starts = Union[FloatArray, list[RelativeState]]
ProgressCallback = Callable[[int, int], object]

#: The quantities whose extremes ``extremes=True`` computes, in the columns' order.
EXTREME_QUANTITIES = ("separation", "extension", "pitch", "roll")
#: Per-time quantities of a run, (N, n) each, and their units.
_SERIES_UNITS = {"separation": "m", "extension": "m", "pitch": "rad", "roll": "rad"}
#: The fields of Params, in the order of Params.as_dict().
_PARAM_UNITS = {
    "gm": "m^3/s^2",
    "m1": "kg",
    "m2": "kg",
    "k": "N/m",
    "l": "m",
    "mu": "N s/m",
    "planet_radius": "m",
}
_COMPONENTS = ("x1", "y1", "z1", "x2", "y2", "z2", "vx1", "vy1", "vz1", "vx2", "vy2", "vz2")
_RELATIVE_COMPONENTS = ("X", "Y", "Z", "dx", "dy", "dz", "VX", "VY", "VZ", "dvx", "dvy", "dvz")
#: Options of simulate that simulate_many takes itself (not passed through by name).
_OWN = ("t_eval",)
#: Chunks per Dask worker when chunk_size is not given: several, so that a slow or lost
#: worker delays a small part of the work and the others balance the load.
_CHUNKS_PER_DASK_WORKER = 4
#: Chunks of a store= run when chunk_size is not given (each a point to resume from).
_STORE_CHUNKS = 100
#: The layout version of a store written by simulate_many.
_STORE_FORMAT = 1


def _simulate_options() -> frozenset[str]:
    """The keyword options of simulate that simulate_many passes through to every run."""
    signature = inspect.signature(simulate)
    names = {
        name
        for name, parameter in signature.parameters.items()
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY
    }
    return frozenset(names - set(_OWN))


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
        With ``extremes=True``: "separation", "extension" (m), "pitch", "roll" (rad) ->
        (N, 2) columns [min, max] over every step of each run (taken over each step's
        interpolant, not only at output points). None otherwise.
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
        for key in ("y", "relative", *_SERIES_UNITS):
            setattr(self, key, chunk[key])
        self.length = np.asarray(chunk["length"], dtype=np.int64)
        self.t_final = chunk["t_final"]
        self.y_final = chunk["y_final"]
        self.relative_final = chunk["relative_final"]
        self.status = np.asarray(chunk["status"], dtype=np.int64)
        self.success = self.status >= 0
        self.message = list(chunk["message"])
        self.stiff_at = _stiff_at(chunk)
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
        state["_initial"] = _rows(self._initial)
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
        for key in _SERIES_UNITS:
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
        table = _params_table(self.params)
        return {
            name: table[:, j].copy()
            for j, name in enumerate(_PARAM_UNITS)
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
        xr = _import_optional("xarray", "xarray", "Ensemble.to_xarray()")
        run = np.arange(len(self))
        coords: dict[str, Any] = {
            "run": ("run", run),
            "time": ("time", self.t, {"units": "s", "long_name": "output time"}),
            "component": ("component", list(_COMPONENTS)),
            "relative_component": ("relative_component", list(_RELATIVE_COMPONENTS)),
        }
        varying = self.varying_params()
        for name, values in varying.items():
            coords[name] = ("run", values, {"units": _PARAM_UNITS[name]})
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
            for key, unit in _SERIES_UNITS.items():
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
                unit = _SERIES_UNITS[name]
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
                attrs[f"params_{name}_units"] = _PARAM_UNITS[name]
        for name, value in self.options.items():
            if isinstance(value, (str, int, float, bool)):
                attrs[f"option_{name}"] = value
        dataset: xarray.Dataset = xr.Dataset(data, coords=coords, attrs=attrs)
        return dataset


# ---------------------------------------------------------------------------------------
# Inputs


def _import_optional(module: str, extra: str, feature: str) -> Any:
    try:
        return __import__(module)
    except ImportError as error:
        raise ImportError(f"{feature} needs {module}: pip install 'springsat[{extra}]'") from error


def _params_list(params: Params | Sequence[Params]) -> list[Params]:
    if isinstance(params, Params):
        return [params]
    if isinstance(params, (str, bytes)) or not isinstance(params, Sequence):
        raise TypeError(
            f"`params` must be a Params or a sequence of Params; got {type(params).__name__}"
        )
    out = list(params)
    for i, p in enumerate(out):
        if not isinstance(p, Params):
            raise TypeError(f"`params[{i}]` must be a Params; got {type(p).__name__}")
    if not out:
        raise InvalidSettingError("`params` is empty: give a Params or a sequence of N >= 1")
    return out


def _float_rows(values: Any, name: str) -> FloatArray:
    try:
        array = np.asarray(values)
    except (TypeError, ValueError) as error:
        raise TypeError(f"`{name}` must be an array of real numbers: {error}") from error
    if array.dtype.kind not in "fiu":
        raise TypeError(
            f"`{name}` must be an array of real numbers (float64, or a float or integer "
            f"dtype converted to it); got dtype {array.dtype}"
        )
    return np.ascontiguousarray(array, dtype=np.float64)


def _initial_states(y0: Any) -> tuple[Starts, bool]:
    """y0 as (an (N, 12) array or a list of N RelativeStates, whether one state was given).

    An Equilibrium starts exactly on it, as in simulate: its relative state.
    """
    if isinstance(y0, Equilibrium):
        return [y0.relative_state()], True
    if isinstance(y0, RelativeState):
        return [y0], True
    if isinstance(y0, Sequence) and len(y0) > 0 and isinstance(y0[0], Equilibrium):
        y0 = [eq.relative_state() if isinstance(eq, Equilibrium) else eq for eq in y0]
    if isinstance(y0, Sequence) and len(y0) > 0 and isinstance(y0[0], RelativeState):
        starts = list(y0)
        if set(map(type, starts)) != {RelativeState}:
            for i, state in enumerate(starts):
                if not isinstance(state, RelativeState):
                    raise TypeError(
                        f"`y0[{i}]` must be a RelativeState like y0[0]; got {type(state).__name__}"
                    )
        return starts, False
    array = _float_rows(y0, "y0")
    if array.shape == (12,):
        return array.reshape(1, 12), True
    if array.ndim == 2 and array.shape[1] == 12 and array.shape[0] >= 1:
        return array, False
    raise InvalidSettingError(
        f"`y0` must be one state of shape (12,) [r1, r2, v1, v2], a RelativeState or an "
        f"Equilibrium, an (N, 12) array of N >= 1 states or a sequence of N RelativeStates or "
        f"Equilibria; got shape {array.shape}"
    )


def _rows(starts: Starts) -> FloatArray:
    """Initial states as an (N, 12) array (RelativeStates as their [R, d, V, d'])."""
    if isinstance(starts, list):
        return np.array([s.array for s in starts], dtype=np.float64).reshape(-1, 12)
    return starts


def _positive_int(value: Any, name: str, rule: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"`{name}` must be an int; got {type(value).__name__}")
    if value < 1:
        raise InvalidSettingError(f"`{name}` is {value}, must be >= 1 ({rule})")
    return int(value)


def _references(reference: Any, runs: int) -> tuple[Equilibrium | None, list[Equilibrium] | None]:
    """reference= as (one shared, None) or (None, one per run)."""
    if reference is None or isinstance(reference, Equilibrium):
        return reference, None
    if isinstance(reference, Sequence) and not isinstance(reference, (str, bytes)):
        out = list(reference)
        if len(out) != runs:
            raise InvalidSettingError(
                f"`reference`: {len(out)} equilibria given for {runs} runs (give one, or one "
                f"per run)"
            )
        for i, eq in enumerate(out):
            if not isinstance(eq, Equilibrium):
                raise TypeError(f"`reference[{i}]` must be an Equilibrium; got {type(eq).__name__}")
        return None, out
    raise TypeError(
        f"`reference` must be an Equilibrium or a sequence of N; got {type(reference).__name__}"
    )


def _event_names(events: Any) -> list[str]:
    """The events' names, which key an ensemble's event results: they must differ."""
    if events is None:
        return ["impact"]
    if isinstance(events, str):
        return [events]
    names = [str(name) for name in events]
    for j, name in enumerate(names):
        if name in names[:j]:
            raise InvalidSettingError(
                f"`events`: events {names.index(name)} and {j} are both named {name!r}; an "
                "ensemble reports its events by name, so give one event of each kind per "
                "simulate_many call (simulate reports them by position)"
            )
    return names


def _progress_reporter(progress: Any, total: int) -> tuple[ProgressCallback | None, Any]:
    """(a callable progress(done, total), the tqdm bar to close or None)."""
    if progress is None or progress is False:
        return None, None
    if progress is True:
        try:
            tqdm = importlib.import_module("tqdm.auto").tqdm
        except ImportError as error:
            raise ImportError(
                "simulate_many(progress=True) draws a tqdm bar: pip install "
                "'springsat[progress]', or pass a callable progress(done, total)"
            ) from error
        bar = tqdm(total=total, unit="run", desc="simulate_many")

        def update(done: int, _total: int) -> None:
            bar.update(done - bar.n)

        return update, bar
    if callable(progress):
        return progress, None
    raise TypeError(
        f"`progress` must be True, False or a callable progress(done, total); got "
        f"{type(progress).__name__}"
    )


def _params_table(params: list[Params]) -> FloatArray:
    names = list(_PARAM_UNITS)
    return np.array([[p.as_dict()[name] for name in names] for p in params]).reshape(-1, 7)


# ---------------------------------------------------------------------------------------
# Chunks


class _Plan(NamedTuple):
    """Everything a chunk needs, in picklable form."""

    params: list[Params]  # 1 or N
    initial: Starts
    t_span: tuple[float, float]
    reference: Equilibrium | None
    references: list[Equilibrium] | None
    keywords: dict[str, Any]  # t_eval, extremes and the simulate options


def _chunk_parts(plan: _Plan, start: int, stop: int) -> tuple[list[Params], Any]:
    """The params and the reference(s) of the runs start..stop-1."""
    params = plan.params if len(plan.params) == 1 else plan.params[start:stop]
    reference: Any = plan.reference if plan.references is None else plan.references[start:stop]
    return params, reference


def _run_chunk(
    params: list[Params],
    starts: Starts,
    t_span: tuple[float, float],
    reference: Any,
    keywords: dict[str, Any],
    workers: int | None,
    progress: ProgressCallback | None = None,
) -> Chunk:
    """One chunk through the native runner."""
    chunk: Chunk = _springsat._simulate_chunk(
        params,
        starts,
        t_span,
        workers=workers,
        progress=progress,
        reference=reference,
        **keywords,
    )
    return chunk


def _dask_task(
    params: list[Params],
    initial: FloatArray,
    relative: bool,
    t_span: tuple[float, float],
    reference: Any,
    keywords: dict[str, Any],
    workers: int | None,
) -> Chunk:
    """A Dask task: one chunk on a worker, with `workers` threads (default: its share).

    The initial states travel as an (n, 12) array, RelativeStates as their arrays
    [R, d, V, d'] (`relative`), which keeps every digit.
    """
    if workers is None:
        workers = _threads_per_task()
    starts: Starts = [RelativeState(row) for row in initial] if relative else initial
    return _run_chunk(params, starts, t_span, reference, keywords, workers)


def _threads_per_task() -> int:
    """The cores of this Dask worker's machine divided among its task threads."""
    try:
        from distributed import get_worker

        nthreads = int(get_worker().state.nthreads)
    except (ImportError, ValueError, AttributeError):
        nthreads = 1
    return max(1, (os.cpu_count() or 1) // max(1, nthreads))


def _merge(chunks: list[Chunk], event_names: list[str]) -> Chunk:
    """The chunks' dicts, in run order, as one dict of the same layout."""
    if len(chunks) == 1:
        return chunks[0]
    first = chunks[0]
    out: Chunk = {"t": first["t"]}
    for key in (
        "y",
        "relative",
        *_SERIES_UNITS,
        "length",
        "t_final",
        "y_final",
        "relative_final",
        "status",
        "nfev",
        "naccepted",
        "nrejected",
    ):
        out[key] = None if first[key] is None else np.concatenate([c[key] for c in chunks])
    out["message"] = [m for c in chunks for m in c["message"]]
    out["stiff_at"] = np.concatenate([_stiff_at(c) for c in chunks])
    out["events"] = [run for c in chunks for run in c["events"]]
    names = list(dict.fromkeys([*event_names, *(n for c in chunks for n in c["first_event_t"])]))
    out["first_event_t"] = {
        name: np.concatenate(
            [c["first_event_t"].get(name, np.full(len(c["status"]), np.nan)) for c in chunks]
        )
        for name in names
    }
    if first["extremes"] is None:
        out["extremes"] = None
    else:
        out["extremes"] = {
            name: np.concatenate([c["extremes"][name] for c in chunks])
            for name in first["extremes"]
        }
    return out


def _stiff_at(chunk: Chunk) -> FloatArray:
    """The chunk's (N,) times from which each run was stiff, NaN where it was not (and for
    every run of a chunk stored without them)."""
    if "stiff_at" in chunk:
        return np.asarray(chunk["stiff_at"], dtype=np.float64)
    return np.full(len(chunk["status"]), np.nan)


def _bounds(runs: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(a, min(a + chunk_size, runs)) for a in range(0, runs, chunk_size)]


def _describe(index: int, bounds: tuple[int, int]) -> str:
    return f"chunk {index} (runs {bounds[0]} to {bounds[1] - 1})"


def _chunk_failure(index: int, bounds: tuple[int, int], error: BaseException) -> Exception:
    """The error of a failed chunk, naming it: the same class for springsat's own errors."""
    where = _describe(index, bounds)
    if isinstance(error, SpringsatError):
        return type(error)(f"simulate_many: {where}: {error}")
    return RuntimeError(f"simulate_many: {where} failed: {type(error).__name__}: {error}")


# ---------------------------------------------------------------------------------------
# The store


#: Keywords that change the speed of a chunk, never its results (left out of a store's
#: fingerprint, so that a store is resumed whatever they are).
_SPEED_ONLY = frozenset({"lanes"})


def _fingerprint(plan: _Plan, runs: int, chunk_size: int) -> str:
    """A digest of every argument that determines the results and the chunks."""
    digest = hashlib.sha256()

    def add(tag: str, value: Any) -> None:
        digest.update(tag.encode())
        if isinstance(value, np.ndarray):
            digest.update(str(value.dtype).encode() + str(value.shape).encode())
            digest.update(np.ascontiguousarray(value).tobytes())
        elif isinstance(value, Equilibrium):
            digest.update(f"{value.kind}:{value.omega!r}".encode())
            add("state", np.asarray(value.state))
        elif isinstance(value, (list, tuple)):
            digest.update(f"[{len(value)}".encode())
            for item in value:
                add(",", item)
        else:
            digest.update(repr(value).encode())

    add("format", _STORE_FORMAT)
    add("runs", runs)
    add("chunk_size", chunk_size)
    add("params", _params_table(plan.params))
    add("initial", _rows(plan.initial))
    add("relative", isinstance(plan.initial, list))
    add("t_span", [float(plan.t_span[0]), float(plan.t_span[1])])
    add("reference", plan.reference)
    add("references", plan.references)
    for key in sorted(plan.keywords):
        if key in _SPEED_ONLY:
            continue
        value = plan.keywords[key]
        if key == "atol" and isinstance(value, dict):
            # Per-block tolerances by name: the same blocks and values, in any order.
            value = [(str(name), float(v)) for name, v in sorted(value.items())]
        elif key in ("t_eval", "atol") and value is not None:
            value = np.asarray(value, dtype=np.float64)
        add(f"option {key}", value)
    return digest.hexdigest()


class _Store:
    """A zarr store of an ensemble's chunks: one group per chunk, ``chunk<index>``.

    The root's attributes ``springsat_ensemble`` hold the fingerprint of the arguments,
    the number of runs and the chunk size; a chunk's group gets the attribute
    ``springsat_complete`` only once all its arrays are written, so that a chunk
    interrupted while being written is computed again on resume.
    """

    def __init__(self, path: str | os.PathLike[str], fingerprint: str, runs: int, size: int):
        self.xr = _import_optional("xarray", "xarray", "simulate_many(store=...)")
        self.zarr = _import_optional("zarr", "xarray", "simulate_many(store=...)")
        self.path = os.fspath(path)
        header = {
            "format": _STORE_FORMAT,
            "arguments": fingerprint,
            "runs": runs,
            "chunk_size": size,
        }
        if os.path.exists(self.path):
            try:
                root = self.zarr.open_group(self.path, mode="r+")
                found = dict(root.attrs).get("springsat_ensemble")
            except Exception as error:
                raise InvalidSettingError(
                    f"`store` {self.path!r} exists and is not a zarr store of simulate_many: "
                    f"{error}"
                ) from error
            if not isinstance(found, dict) or "arguments" not in found:
                raise InvalidSettingError(
                    f"`store` {self.path!r} exists and was not written by simulate_many; "
                    "choose a new path"
                )
            if found != header:
                raise InvalidSettingError(
                    f"`store` {self.path!r} holds an ensemble of different arguments (runs "
                    f"{found.get('runs')}, chunk_size {found.get('chunk_size')}, fingerprint "
                    f"{str(found.get('arguments'))[:12]}...; these are runs {runs}, chunk_size "
                    f"{size}, {fingerprint[:12]}...): resume it with the arguments it was "
                    "written with, or choose a new path"
                )
        else:
            root = self.zarr.open_group(self.path, mode="w")
            root.attrs["springsat_ensemble"] = header

    @staticmethod
    def _group(index: int) -> str:
        return f"chunk{index:07d}"

    def written(self) -> set[int]:
        root = self.zarr.open_group(self.path, mode="r")
        done = set()
        for name, group in root.groups():
            if name.startswith("chunk") and dict(group.attrs).get("springsat_complete"):
                done.add(int(name[5:]))
        return done

    def write(self, index: int, start: int, chunk: Chunk) -> None:
        dataset = _chunk_to_dataset(self.xr, chunk, start)
        dataset.to_zarr(self.path, group=self._group(index), mode="w", consolidated=False)
        group = self.zarr.open_group(self.path, path=self._group(index), mode="r+")
        group.attrs["springsat_complete"] = True

    def read(self, index: int) -> Chunk:
        dataset = self.xr.open_zarr(self.path, group=self._group(index), consolidated=False)
        return _dataset_to_chunk(dataset.load())


def _chunk_to_dataset(xr: Any, chunk: Chunk, start: int) -> Any:
    """A chunk's dict as an xarray Dataset that _dataset_to_chunk reads back bit for bit."""
    runs = len(chunk["status"])
    messages = list(dict.fromkeys(chunk["message"]))
    code = {m: i for i, m in enumerate(messages)}
    names = list(chunk["first_event_t"])
    event_names = list(dict.fromkeys([*names, *(e[0] for run in chunk["events"] for e in run)]))
    event_code = {n: i for i, n in enumerate(event_names)}
    flat = [(i, e) for i, run in enumerate(chunk["events"]) for e in run]
    data: dict[str, Any] = {
        "t": ("time", np.asarray(chunk["t"], dtype=np.float64)),
        "length": ("run", chunk["length"]),
        "t_final": ("run", chunk["t_final"]),
        "y_final": (("run", "component"), chunk["y_final"]),
        "relative_final": (("run", "component"), chunk["relative_final"]),
        "status": ("run", chunk["status"]),
        "nfev": ("run", chunk["nfev"]),
        "naccepted": ("run", chunk["naccepted"]),
        "nrejected": ("run", chunk["nrejected"]),
        "message_code": ("run", np.array([code[m] for m in chunk["message"]], dtype=np.int64)),
        "stiff_at": ("run", _stiff_at(chunk)),
        "first_event_t": (
            ("run", "first_event"),
            np.array([chunk["first_event_t"][n] for n in names]).T.reshape(runs, len(names)),
        ),
        "event_run": ("event", np.array([i for i, _ in flat], dtype=np.int64)),
        "event_code": ("event", np.array([event_code[e[0]] for _, e in flat], dtype=np.int64)),
        "event_t": ("event", np.array([e[1] for _, e in flat], dtype=np.float64)),
        "event_y": (("event", "component"), np.array([e[2] for _, e in flat]).reshape(-1, 12)),
        "event_relative": (
            ("event", "component"),
            np.array([e[3] for _, e in flat]).reshape(-1, 12),
        ),
    }
    for key in ("y", "relative"):
        if chunk[key] is not None:
            data[key] = (("run", "component", "time"), chunk[key])
    for key in _SERIES_UNITS:
        if chunk[key] is not None:
            data[key] = (("run", "time"), chunk[key])
    if chunk["extremes"] is not None:
        data["extremes"] = (
            ("run", "quantity", "column"),
            np.stack([chunk["extremes"][q] for q in EXTREME_QUANTITIES], axis=1),
        )
    attrs = {
        "first_run": start,
        "messages": messages,
        "first_event_names": names,
        "event_names": event_names,
        "has_trajectories": chunk["y"] is not None,
    }
    return xr.Dataset(data, coords={"run": start + np.arange(runs)}, attrs=attrs)


def _dataset_to_chunk(ds: Any) -> Chunk:
    runs = ds.sizes["run"]
    attrs = ds.attrs
    messages = list(attrs["messages"])
    event_names = list(attrs["event_names"])
    chunk: Chunk = {"t": ds["t"].values}
    for key in ("y", "relative", *_SERIES_UNITS):
        chunk[key] = ds[key].values if key in ds else None
    for key in (
        "length",
        "t_final",
        "y_final",
        "relative_final",
        "status",
        "nfev",
        "naccepted",
        "nrejected",
    ):
        chunk[key] = ds[key].values
    chunk["message"] = [messages[int(c)] for c in ds["message_code"].values]
    if "stiff_at" in ds:
        chunk["stiff_at"] = ds["stiff_at"].values
    first = ds["first_event_t"].values
    chunk["first_event_t"] = {
        name: first[:, j].copy() for j, name in enumerate(attrs["first_event_names"])
    }
    events: list[list[Any]] = [[] for _ in range(runs)]
    for run, code, t, y, rel in zip(
        ds["event_run"].values,
        ds["event_code"].values,
        ds["event_t"].values,
        ds["event_y"].values,
        ds["event_relative"].values,
    ):
        events[int(run)].append((event_names[int(code)], float(t), y.copy(), rel.copy()))
    chunk["events"] = events
    if "extremes" in ds:
        values = ds["extremes"].values
        chunk["extremes"] = {q: values[:, j, :].copy() for j, q in enumerate(EXTREME_QUANTITIES)}
    else:
        chunk["extremes"] = None
    return chunk


# ---------------------------------------------------------------------------------------
# Running the chunks


def _run_in_process(
    plan: _Plan,
    bounds: list[tuple[int, int]],
    todo: list[int],
    workers: int | None,
    report: Callable[[int], None] | None,
    done_before: int,
    on_chunk: Callable[[int, Chunk], None],
) -> None:
    finished = done_before
    for index in todo:
        start, stop = bounds[index]
        progress = None
        if report is not None:
            offset = finished

            def progress(done: int, _total: int, offset: int = offset) -> None:
                report(offset + done)

        params, reference = _chunk_parts(plan, start, stop)
        chunk = _run_chunk(
            params,
            plan.initial[start:stop],
            plan.t_span,
            reference,
            plan.keywords,
            workers,
            progress,
        )
        on_chunk(index, chunk)
        finished += stop - start
        if report is not None:
            report(finished)


def _run_on_dask(
    client: Any,
    plan: _Plan,
    bounds: list[tuple[int, int]],
    todo: list[int],
    workers: int | None,
    report: Callable[[int], None] | None,
    done_before: int,
    on_chunk: Callable[[int, Chunk], None],
) -> None:
    as_completed: Any = importlib.import_module("distributed").as_completed

    futures = {}
    rows = _rows(plan.initial)
    relative = isinstance(plan.initial, list)
    try:
        for index in todo:
            start, stop = bounds[index]
            params, reference = _chunk_parts(plan, start, stop)
            future = client.submit(
                _dask_task,
                params,
                rows[start:stop],
                relative,
                plan.t_span,
                reference,
                plan.keywords,
                workers,
                key=f"springsat-chunk-{index}-{os.urandom(4).hex()}",
                pure=False,
            )
            futures[future] = index
        finished = done_before
        for future in as_completed(list(futures)):
            index = futures[future]
            try:
                chunk = future.result()
            except Exception as error:
                raise _chunk_failure(index, bounds[index], error) from error
            on_chunk(index, chunk)
            finished += bounds[index][1] - bounds[index][0]
            if report is not None:
                report(finished)
    except BaseException:
        # Ctrl-C or a failed chunk: the chunks not yet computed are not started.
        client.cancel(list(futures))
        raise


def _is_client(client: Any) -> bool:
    try:
        from distributed import Client
    except ImportError:
        return False
    return isinstance(client, Client)


def _default_chunk_size(runs: int, client: Any, store: Any) -> int:
    if client is not None:
        workers = max(1, len(client.nthreads()))
        return max(1, math.ceil(runs / (_CHUNKS_PER_DASK_WORKER * workers)))
    if store is not None:
        return max(1, math.ceil(runs / _STORE_CHUNKS))
    return runs


def simulate_many(
    params: Params | Sequence[Params],
    y0: ArrayLike | RelativeState | Equilibrium | Sequence[RelativeState | Equilibrium],
    t_span: tuple[float, float],
    *,
    t_eval: ArrayLike | None = None,
    extremes: bool = False,
    workers: int | None = None,
    lanes: int = 1,
    progress: bool | ProgressCallback = False,
    client: Any = None,
    chunk_size: int | None = None,
    store: str | os.PathLike[str] | None = None,
    **simulate_options: Any,
) -> Ensemble:
    """Simulates N runs that share a time span and the options of :func:`simulate`.

    Parameters
    ----------
    params : Params or sequence of Params
        One set of parameters for every run, or one per run (N).
    y0 : array_like or RelativeState or Equilibrium or sequence of them
        The initial states: an (N, 12) array of states [r1, r2, v1, v2] (m, m/s) in
        ``frame``, a sequence of N RelativeStates (which keep the separation's digits, as
        in ``simulate``) or Equilibria (each run started exactly on its stationary motion),
        or one state ((12,), a RelativeState or an Equilibrium) for all N ``params``.
    t_span : tuple of float
        (t0, t1), s, the same for every run.
    t_eval : array_like, optional
        The shared output grid, s. Without it no trajectory is kept (``Ensemble.y`` is
        None): only the finals, statistics, events and extremes.
    extremes : bool, optional
        Whether to compute the min and max of separation, extension, pitch and roll over
        every step of each run, and when they occur (``Ensemble.extremes``).
    workers : int, optional
        Threads of the native pool (>= 1; default: every core). With ``client``, the
        threads of each task on its Dask worker (default: the worker machine's cores
        divided by the worker's threads).
    lanes : int, optional
        How many runs each thread integrates together in the lanes of the processor's
        vector instructions: 1 (default) integrates each run alone; 4 or 8 integrate that
        many in lock-step, each with its own steps, and give the same results bit for bit,
        whatever the lanes, workers and instruction set (AVX2 where the processor has it,
        else the baseline; the environment variable ``SPRINGSAT_SIMD`` = ``baseline``,
        ``avx2`` or ``avx512`` forces one). Lanes integrate the runs of the relative
        formulation by RKN12 or DOP853 (``method="rkn12"``, ``"dop853"`` or ``"auto"``);
        the other runs go alone. ``lanes=8`` suits RKN12 runs and ``lanes=4`` DOP853 runs
        (measured in BENCHMARKS.md, "Lanes").
    progress : bool or callable, optional
        True: a tqdm progress bar (the ``progress`` extra); a callable: called as
        ``progress(done, total)`` (runs) from the calling thread at most every ~0.1 s and
        after the last run.
    client : dask.distributed.Client, optional
        Runs the chunks as tasks on this Dask cluster (the ``dask`` extra). A task that
        fails raises naming its chunk; a task whose worker is lost is run again by Dask
        (up to its ``distributed.scheduler.allowed-failures``) and, if it still fails,
        raised naming its chunk. Ctrl-C cancels the tasks not yet finished (a task already
        running on a worker completes there: Dask cannot interrupt it).
    chunk_size : int, optional
        Runs per chunk (>= 1). Default: all runs in one chunk in process; with ``client``,
        four chunks per Dask worker; with ``store``, a hundredth of the runs.
    store : str or os.PathLike, optional
        A zarr directory (the ``xarray`` extra) to which each chunk is written as soon as it
        is done, one group ``chunk<index>`` per chunk. Called again with the same
        arguments and store, the chunks already written are read back instead of run; a
        store written with other arguments is refused.
    **simulate_options
        Every keyword option of :func:`simulate` (method, rtol, atol, dt, formulation, frame,
        omega, first_step, max_step, max_steps, max_output_points, events, order, reference),
        applied to every run; ``reference`` may also be a sequence of N equilibria, one per
        run.

    Returns
    -------
    Ensemble
        The N runs' results, in order; run ``i`` is bit-identical to
        ``simulate(params[i], y0[i], t_span, t_eval=t_eval, **simulate_options)``.

    Raises
    ------
    SpringsatError
        An :class:`InvalidSettingError` naming the argument: N differing between
        ``params``, ``y0`` and ``reference``, ``workers`` or ``chunk_size`` below 1,
        ``client`` not a Client, an unknown option, ``store`` holding other arguments; and
        the errors of ``simulate`` for settings shared by every run. A run whose own
        parameters or start are invalid does not raise: its ``status`` is -1 and its
        ``message`` says why.
    TypeError
        An argument of the wrong type.
    ImportError
        ``progress=True`` without tqdm, ``store`` without xarray and zarr (the extras
        ``progress`` and ``xarray``).
    RuntimeError
        With ``client``: a chunk that failed otherwise (its worker lost more often than Dask
        allows, an error on the worker), naming the chunk and its runs.
    KeyboardInterrupt
        On Ctrl-C, which stops every run (and cancels the Dask tasks not yet finished).
    """
    allowed = _simulate_options()
    unknown = sorted(set(simulate_options) - allowed)
    if unknown:
        raise InvalidSettingError(
            f"`{unknown[0]}` is not an option of simulate_many; its options are those of "
            f"simulate: {', '.join(sorted(allowed))}"
        )
    params_list = _params_list(params)
    initial, single = _initial_states(y0)
    runs = len(initial)
    if len(params_list) > 1 and not single and len(params_list) != runs:
        raise InvalidSettingError(
            f"`params` has {len(params_list)} entries and `y0` {runs} states: give the same "
            "number N of each, or one of either"
        )
    if single and len(params_list) > 1:
        runs = len(params_list)
        initial = initial * runs if isinstance(initial, list) else np.repeat(initial, runs, 0)
    workers = _positive_int(workers, "workers", "threads of the native pool")
    chunk_size = _positive_int(chunk_size, "chunk_size", "runs per chunk")
    if client is not None and not _is_client(client):
        raise InvalidSettingError(
            f"`client` must be a dask.distributed.Client (pip install 'springsat[dask]'); "
            f"got {type(client).__name__}"
        )
    if store is not None and not isinstance(store, (str, os.PathLike)):
        raise TypeError(f"`store` must be a path (str or os.PathLike); got {type(store).__name__}")
    options = dict(simulate_options)
    reference, references = _references(options.pop("reference", None), runs)
    event_names = _event_names(options.get("events"))
    if isinstance(lanes, bool) or not isinstance(lanes, int):
        raise TypeError(f"`lanes` must be an int (1, 4 or 8); got {type(lanes).__name__}")
    keywords = {"t_eval": t_eval, "extremes": bool(extremes), "lanes": lanes, **options}
    plan = _Plan(params_list, initial, t_span, reference, references, keywords)
    size = chunk_size or _default_chunk_size(runs, client, store)
    bounds = _bounds(runs, size)

    results: dict[int, Chunk] = {}
    written: _Store | None = None
    if store is not None:
        written = _Store(store, _fingerprint(plan, runs, size), runs, size)
        for index in sorted(written.written()):
            results[index] = written.read(index)

    def keep(index: int, chunk: Chunk) -> None:
        if written is not None:
            written.write(index, bounds[index][0], chunk)
        results[index] = chunk

    todo = [index for index in range(len(bounds)) if index not in results]
    done_before = sum(bounds[i][1] - bounds[i][0] for i in results)
    callback, bar = _progress_reporter(progress, runs)
    report: Callable[[int], None] | None = None
    if callback is not None:
        report_to = callback
        reported = [-1]

        def report(done: int) -> None:
            # The count of runs done, once per change (the runner's last report and the
            # end of its chunk coincide).
            if done != reported[0]:
                reported[0] = done
                report_to(done, runs)

    try:
        if client is None:
            _run_in_process(plan, bounds, todo, workers, report, done_before, keep)
        else:
            _run_on_dask(client, plan, bounds, todo, workers, report, done_before, keep)
    finally:
        if bar is not None:
            bar.close()
    merged = _merge([results[i] for i in range(len(bounds))], event_names)
    all_params = params_list * runs if len(params_list) == 1 else params_list
    defaults = {
        name: parameter.default
        for name, parameter in inspect.signature(simulate).parameters.items()
        if name in allowed
    }
    used = {**defaults, **options, "t_eval": t_eval, "extremes": bool(extremes)}
    per_run: list[Equilibrium | None] = (
        list(references) if references is not None else [reference] * runs
    )
    return Ensemble(
        merged,
        params=all_params,
        initial=initial,
        t_span=(float(t_span[0]), float(t_span[1])),
        options=used,
        references=list(per_run),
        event_names=event_names,
    )
