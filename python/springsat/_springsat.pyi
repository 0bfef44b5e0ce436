"""Typing stubs of the native module springsat._springsat (import springsat instead)."""

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Literal, TypeVar, final, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import deprecated

from springsat._chunk import Chunk
from springsat.events import Event

#: The methods, as scipy spells them and by their native names (matched in any case).
_Method = Literal["RK45", "DOP853", "RK4", "dopri5", "dop853", "rkn12", "auto", "rk4", "stormer"]
#: Absolute tolerances: a number, a (12,) array, or block names to numbers.
_Atol = float | ArrayLike | Mapping[str, float]

__all__ = [
    "_CELL_STATUS_NAMES",
    "_PARAMETERS",
    "_RATE_STATUS_NAMES",
    "DenseTrajectory",
    "Equilibrium",
    "InvalidParameterError",
    "InvalidSettingError",
    "InvalidStateError",
    "NoEquilibriumError",
    "NotConvergedError",
    "Params",
    "RadialRoot",
    "RadialThreshold",
    "RelativeState",
    "SimulationEvent",
    "Solution",
    "SpringsatError",
    "Stability",
    "__version__",
    "_check_ensemble",
    "_simd_path",
    "_simd_paths",
    "_simulate_chunk",
    "_stability_cells",
    "along_track",
    "angular_momentum",
    "dissipation_rate",
    "energy",
    "from_relative",
    "jacobi_integral",
    "orbit_normal",
    "radial",
    "radial_roots",
    "radial_threshold",
    "simulate",
    "stability",
    "to_inertial",
    "to_relative",
    "to_rotating",
]

__version__: str
#: The names of a stability map's cell statuses, indexed by their codes.
_CELL_STATUS_NAMES: list[str]
_RATE_STATUS_NAMES: list[str]
#: The physical parameters' table: (name, unit, doc, rule, default) per field of Params.
_PARAMETERS: list[tuple[str, str, str, str, float]]

_FloatArray = NDArray[np.float64]
_T = TypeVar("_T")
# What __reduce__ returns: (Class._from_state, (state,)), state keyed by attribute names.
_Reduce = tuple[Callable[[dict[str, Any]], _T], tuple[dict[str, Any]]]

class SpringsatError(ValueError): ...
class InvalidParameterError(SpringsatError): ...
class InvalidStateError(SpringsatError): ...
class InvalidSettingError(SpringsatError): ...
class NoEquilibriumError(SpringsatError): ...
class NotConvergedError(SpringsatError): ...

@final
class Params:
    """Physical parameters of the planet and the satellite (SI units), immutable.

    One keyword-only field per entry of ``springsat.PARAMETERS`` (the core's table), in its
    order, with its default: tests/test_params.py checks this stub against the table.
    """

    def __new__(
        cls,
        *,
        gm: float = 3.986005e14,
        m1: float = 10.0,
        m2: float = 10.0,
        k: float = 0.001,
        l: float = 2.0,
        mu: float = 0.0,
        planet_radius: float = 6371000.0,
    ) -> Params: ...
    @property
    def gm(self) -> float:
        """Gravitational parameter GM of the planet, m^3/s^2 (positive)."""
    @property
    def m1(self) -> float:
        """Mass of the point A1, kg (positive)."""
    @property
    def m2(self) -> float:
        """Mass of the point A2, kg (positive)."""
    @property
    def k(self) -> float:
        """Stiffness k of the spring, kg/s^2 (non-negative)."""
    @property
    def l(self) -> float:
        """Natural length l of the spring, m (non-negative)."""
    @property
    def mu(self) -> float:
        """Viscous friction coefficient mu along the line A1A2, kg/s (non-negative)."""
    @property
    def planet_radius(self) -> float:
        """Radius of the planet, m (non-negative)."""
    @property
    def total_mass(self) -> float: ...
    @property
    def reduced_mass(self) -> float: ...
    def replace(self, **changes: float) -> Params: ...
    def as_dict(self) -> dict[str, float]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, float]]: ...

def energy(params: Params, y: ArrayLike) -> float | _FloatArray: ...
def angular_momentum(params: Params, y: ArrayLike) -> _FloatArray: ...
def jacobi_integral(params: Params, y: ArrayLike, omega: float) -> float | _FloatArray: ...
def dissipation_rate(params: Params, y: ArrayLike) -> float | _FloatArray: ...
def to_rotating(y: ArrayLike, omega: float, t: ArrayLike = 0.0) -> _FloatArray: ...
def to_inertial(y: ArrayLike, omega: float, t: ArrayLike = 0.0) -> _FloatArray: ...
def to_relative(params: Params, y: ArrayLike) -> _FloatArray: ...
def from_relative(params: Params, relative: ArrayLike) -> _FloatArray: ...
@final
class RelativeState:
    def __new__(cls, array: ArrayLike) -> RelativeState: ...
    @staticmethod
    def from_state(params: Params, y: ArrayLike) -> RelativeState: ...
    @property
    def array(self) -> _FloatArray: ...
    @property
    def com(self) -> _FloatArray: ...
    @property
    def separation_vector(self) -> _FloatArray: ...
    @property
    def com_velocity(self) -> _FloatArray: ...
    @property
    def separation_velocity(self) -> _FloatArray: ...
    def to_state(self, params: Params) -> _FloatArray: ...
    def perturbed(self, delta: ArrayLike) -> RelativeState: ...
    def __array__(self, dtype: object = None, copy: bool | None = None) -> _FloatArray: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __getnewargs__(self) -> tuple[_FloatArray]: ...

@final
class SimulationEvent:
    @property
    def name(self) -> str: ...
    @property
    def t(self) -> float: ...
    @property
    def y(self) -> _FloatArray: ...
    @property
    def relative(self) -> _FloatArray: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> SimulationEvent: ...
    def __reduce__(self) -> _Reduce[SimulationEvent]: ...

@final
class Solution:
    @property
    def t(self) -> _FloatArray: ...
    @property
    def y(self) -> _FloatArray: ...
    @property
    def relative(self) -> _FloatArray: ...
    @property
    def separation(self) -> _FloatArray: ...
    @property
    def extension(self) -> _FloatArray: ...
    @property
    def pitch(self) -> _FloatArray: ...
    @property
    def roll(self) -> _FloatArray: ...
    @property
    def status(self) -> int: ...
    @property
    def message(self) -> str: ...
    @property
    def success(self) -> bool: ...
    @property
    def stiff(self) -> bool: ...
    @property
    def stiff_at(self) -> float | None: ...
    @property
    def nfev(self) -> int: ...
    @property
    def naccepted(self) -> int: ...
    @property
    def nrejected(self) -> int: ...
    @property
    def events(self) -> list[SimulationEvent]: ...
    @property
    def t_events(self) -> list[_FloatArray]: ...
    @property
    def y_events(self) -> list[_FloatArray]: ...
    @property
    def t_final(self) -> float: ...
    @property
    def y_final(self) -> _FloatArray: ...
    @property
    def relative_final(self) -> _FloatArray: ...
    @property
    def sol(self) -> DenseTrajectory | None: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> Solution: ...
    def __reduce__(self) -> _Reduce[Solution]: ...
    def to_xarray(self) -> Any: ...
    def to_pandas(self) -> Any: ...

@final
class DenseTrajectory:
    """The run at any time of its span (simulate's ``dense_output=True``), OdeSolution-like.

    ``sol(t)`` is the state [r1, r2, v1, v2] (m, m/s) in the run's output frame, (12,) for a
    scalar t (s) and (12, m) for m times; ``relative(t)`` the relative state [R, d, V, d']
    (inertial); ``separation``, ``extension`` (m), ``pitch``, ``roll`` (rad) a float or an
    (m,) array. Values at a ``t_eval`` time of the same run are that output's, bit for bit.
    A time outside ``[t_min, t_max]`` (s) raises InvalidSettingError naming ``t``; more
    times than the memory holds the results of, MemoryError.
    """

    def __call__(self, t: ArrayLike) -> _FloatArray: ...
    def relative(self, t: ArrayLike) -> _FloatArray: ...
    @overload
    def separation(self, t: float) -> float: ...
    @overload
    def separation(self, t: ArrayLike) -> float | _FloatArray: ...
    @overload
    def extension(self, t: float) -> float: ...
    @overload
    def extension(self, t: ArrayLike) -> float | _FloatArray: ...
    @overload
    def pitch(self, t: float) -> float: ...
    @overload
    def pitch(self, t: ArrayLike) -> float | _FloatArray: ...
    @overload
    def roll(self, t: float) -> float: ...
    @overload
    def roll(self, t: ArrayLike) -> float | _FloatArray: ...
    @property
    def t_min(self) -> float: ...
    @property
    def t_max(self) -> float: ...
    def __eq__(self, value: object, /) -> bool: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> DenseTrajectory: ...
    def __reduce__(self) -> _Reduce[DenseTrajectory]: ...

def simulate(
    params: Params,
    y0: ArrayLike | RelativeState | Equilibrium,
    t_span: Iterable[float],
    *,
    method: _Method | str = "auto",
    rtol: float | None = None,
    atol: _Atol | None = None,
    dt: float | None = None,
    t_eval: ArrayLike | None = None,
    formulation: Literal["relative", "inertial", "rotating", "deviation"] = "relative",
    frame: Literal["inertial", "rotating"] = "inertial",
    omega: float | None = None,
    first_step: float | None = None,
    max_step: float | None = None,
    max_steps: int | None = None,
    max_output_points: int | None = None,
    events: str
    | Event
    | Callable[[float, _FloatArray], float]
    | Sequence[str | Event | Callable[[float, _FloatArray], float]]
    | None = None,
    reference: Equilibrium | None = None,
    order: int | None = None,
    dense_output: bool = False,
    progress: bool | Callable[[float, float], object] | None = None,
) -> Solution: ...
def _simd_paths() -> list[str]:
    """The instruction sets this processor can run lanes on, narrowest first."""

def _simd_path() -> str:
    """The instruction set lanes run on (``SPRINGSAT_SIMD``'s, else AVX2 where present)."""

def _simulate_chunk(
    params: Sequence[Params],
    y0: ArrayLike | Sequence[RelativeState],
    t_span: Iterable[float],
    *,
    t_eval: ArrayLike | None = None,
    extremes: bool = False,
    workers: int | None = None,
    lanes: int | None = None,
    progress: Callable[[int, int], object] | None = None,
    max_total_output_points: int | None = None,
    reference: Equilibrium | Sequence[Equilibrium] | None = None,
    method: _Method | str = "auto",
    rtol: float | None = None,
    atol: _Atol | None = None,
    dt: float | None = None,
    formulation: Literal["relative", "inertial", "rotating", "deviation"] = "relative",
    frame: Literal["inertial", "rotating"] = "inertial",
    omega: float | None = None,
    first_step: float | None = None,
    max_step: float | None = None,
    max_steps: int | None = None,
    max_output_points: int | None = None,
    events: Sequence[str] | None = None,
    order: int | None = None,
) -> Chunk:
    """Run one chunk of an ensemble: the engine of ``springsat.simulate_many``.

    Parameters
    ----------
    params : sequence of Params
        One parameter set for every run, or one per run (N).
    y0 : array_like of shape (N, 12), or sequence of N RelativeState
        The initial states [r1, r2, v1, v2] (m, m/s) in `frame`, or relative states.
    t_span : (float, float)
        The span shared by every run, s.
    t_eval : array_like of shape (n,), optional
        Output times shared by every run, s. None keeps no trajectory: only each run's
        last state, statistics, events and extremes.
    extremes : bool
        Whether to return each run's least and greatest separation (m), extension (m),
        tension (N), pitch and roll (rad) over every step's interpolant, with their times
        (s).
    workers : int, optional
        Threads of the pool (at least 1); None uses every core.
    lanes : int, optional
        1 (each run alone; None: 1), 4 or 8 (runs integrated together in vector lanes, with the same
        results bit for bit).
    progress : callable, optional
        Called as ``progress(done, total)`` (runs) from the calling thread, at most every
        0.1 s and once at the end.
    max_total_output_points : int, optional
        The most output points of the chunk, N times len(t_eval) (None: ten million).
    reference : Equilibrium or sequence of N Equilibrium, optional
        With ``formulation="deviation"``: the stationary motion of every run, or of each.
    method, rtol, atol, dt, formulation, frame, omega, first_step, max_step, max_steps
        As in ``simulate``, shared by every run.
    max_output_points, events, order
        As in ``simulate``, shared by every run (max_output_points bounds each run's
        t_eval).

    Returns
    -------
    Chunk
        The chunk contract, ``springsat._chunk.Chunk``, which declares each key with its
        type, shape and layout: the runs' trajectories on the grid (NaN after a run's last
        point, None without t_eval), last states, statuses, messages, counts, events, first
        event times and extremes.

    Raises
    ------
    SpringsatError
        Shared settings that break a rule, an output above max_output_points per run or
        max_total_output_points in all, a method that cannot integrate one of the runs, N
        that differs between params, y0 and reference, workers < 1 (a run whose own input
        breaks a rule gets status -1), before anything is allocated.
    MemoryError
        Results that do not fit in memory.
    TypeError
        params, y0 or reference of the wrong type.
    KeyboardInterrupt
        On Ctrl-C, after every run has stopped.
    """

def _check_ensemble(
    params: Sequence[Params],
    runs: int,
    t_span: Iterable[float],
    *,
    t_eval: ArrayLike | None = None,
    extremes: bool = False,
    lanes: int | None = None,
    max_total_output_points: int | None = None,
    reference: Equilibrium | Sequence[Equilibrium] | None = None,
    method: _Method | str = "auto",
    rtol: float | None = None,
    atol: _Atol | None = None,
    dt: float | None = None,
    formulation: Literal["relative", "inertial", "rotating", "deviation"] = "relative",
    frame: Literal["inertial", "rotating"] = "inertial",
    omega: float | None = None,
    first_step: float | None = None,
    max_step: float | None = None,
    max_steps: int | None = None,
    max_output_points: int | None = None,
    events: Sequence[str] | None = None,
    order: int | None = None,
) -> tuple[str, _FloatArray]:
    """Check the settings of an ensemble of ``runs`` runs before any of it runs.

    Everything the chunk runner would refuse for the whole ensemble, with its messages:
    the shared settings, each run's output against ``max_output_points`` and the
    ensemble's, ``runs`` times ``len(t_eval)``, against ``max_total_output_points`` (None:
    ten million), and a method that cannot integrate one of the runs (RKN12 or Störmer's
    method with friction, naming the first). The keywords are the chunk runner's.

    Returns
    -------
    (str, numpy.ndarray)
        A text describing every setting that changes the runs' results, each default
        filled in (equal for two calls exactly when their runs give the same results), and
        the output grid (n,) as the chunk runner returns it.

    Raises
    ------
    SpringsatError
        The setting that breaks its rule, named.
    TypeError
        An argument of the wrong type.
    """
@final
class Equilibrium:
    @property
    def family(self) -> Literal["along_track", "orbit_normal", "radial"]: ...
    @property
    @deprecated("Equilibrium.kind is deprecated: use Equilibrium.family (the same string)")
    def kind(self) -> Literal["along_track", "orbit_normal", "radial"]: ...
    @property
    def omega(self) -> float: ...
    @property
    def state(self) -> _FloatArray: ...
    @property
    def com(self) -> _FloatArray: ...
    @property
    def separation_vector(self) -> _FloatArray: ...
    @property
    def separation(self) -> float: ...
    @property
    def extension(self) -> float: ...
    @property
    def r1(self) -> float: ...
    @property
    def r2(self) -> float: ...
    def relative_state(self) -> RelativeState: ...
    def inertial_state(self) -> _FloatArray: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> Equilibrium: ...
    def __reduce__(self) -> _Reduce[Equilibrium]: ...

@final
class RadialRoot:
    @property
    def r2(self) -> float: ...
    @property
    def separation(self) -> float: ...
    @property
    def extension(self) -> float: ...
    @property
    def kind(self) -> Literal["physical", "below_surface", "spurious"]: ...
    @property
    def reason(self) -> str: ...
    @property
    def omega(self) -> float | None: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> RadialRoot: ...
    def __reduce__(self) -> _Reduce[RadialRoot]: ...

@final
class RadialThreshold:
    @property
    def k(self) -> float: ...
    @property
    def separation(self) -> float: ...
    @property
    def extension(self) -> float: ...
    @property
    def r2(self) -> float: ...
    @property
    def fold(self) -> bool: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> RadialThreshold: ...
    def __reduce__(self) -> _Reduce[RadialThreshold]: ...

_RateStatus = Literal["determined", "undetermined", "exactly_neutral", "absent"]

@final
class Stability:
    @property
    def eigenvalues(self) -> NDArray[np.complex128]: ...
    @property
    def eigenvalue_tolerances(self) -> NDArray[np.float64]: ...
    @property
    def eigenvectors(self) -> NDArray[np.complex128]: ...
    @property
    def mode_names(self) -> list[Literal["orbit", "pitch", "roll", "stretch"]]: ...
    @property
    def mode_shares(self) -> NDArray[np.float64]: ...
    @property
    def pitch_frequency(self) -> float: ...
    @property
    def pitch_decay_rate(self) -> float: ...
    @property
    def pitch_rate_status(self) -> _RateStatus: ...
    @property
    def roll_frequency(self) -> float: ...
    @property
    def roll_decay_rate(self) -> float: ...
    @property
    def roll_rate_status(self) -> _RateStatus: ...
    @property
    def stretch_frequency(self) -> float: ...
    @property
    def stretch_decay_rate(self) -> float: ...
    @property
    def stretch_rate_status(self) -> _RateStatus: ...
    @property
    def modes(self) -> NDArray[np.complex128]: ...
    @property
    def mode_classes(self) -> list[Literal["growing", "neutral", "damped"]]: ...
    @property
    def growth_rate(self) -> float: ...
    @property
    def decay_rate(self) -> float: ...
    @property
    def n_neutral(self) -> int: ...
    @property
    def tolerance(self) -> float: ...
    @property
    def stable(self) -> bool: ...
    @property
    def verdict(self) -> Literal["unstable", "spectrally_stable"]: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> Stability: ...
    def __reduce__(self) -> _Reduce[Stability]: ...

def radial(params: Params, r1: float) -> Equilibrium: ...
def radial_roots(params: Params, r1: float) -> list[RadialRoot]: ...
def radial_threshold(params: Params, r1: float) -> RadialThreshold: ...
def along_track(params: Params, r: float) -> Equilibrium: ...
def orbit_normal(params: Params, omega: float) -> Equilibrium: ...
def stability(params: Params, eq: Equilibrium) -> Stability: ...
def _stability_cells(
    params: Sequence[Params],
    family: Literal["radial", "along_track", "orbit_normal"],
    at: ArrayLike,
    *,
    workers: int | None = None,
) -> dict[str, NDArray[np.float64] | NDArray[np.int64] | NDArray[np.bool_] | list[str]]: ...
