"""The arguments of :func:`springsat.simulate_many`, read and checked before anything runs:
the parameters, the starts, the references, the events, the progress, the Dask client.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Union

import numpy as np
from numpy.typing import NDArray

from springsat._parameters import PARAMETERS
from springsat._springsat import Equilibrium, InvalidSettingError, Params, RelativeState, simulate
from springsat.events import Event

#: Initial states: an (N, 12) array of states, or N RelativeStates.
Starts = Union[NDArray[np.float64], list[RelativeState]]
ProgressCallback = Callable[[int, int], object]
FloatArray = NDArray[np.float64]


#: Options of simulate that simulate_many takes itself (not passed through by name).
OWN = ("t_eval",)


#: Options of simulate that an ensemble does not take (simulate_many refuses them by name).
REFUSED = ("dense_output", "progress")


def passed_options() -> frozenset[str]:
    """The keyword options of simulate that simulate_many passes through to every run."""
    signature = inspect.signature(simulate)
    names = {
        name
        for name, parameter in signature.parameters.items()
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY
    }
    return frozenset(names - set(OWN) - set(REFUSED))


def import_optional(module: str, extra: str, feature: str) -> Any:
    try:
        return __import__(module)
    except ImportError as error:
        raise ImportError(f"{feature} needs {module}: pip install 'springsat[{extra}]'") from error


def params_of(params: Params | Sequence[Params]) -> list[Params]:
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


def float_rows(values: Any, name: str) -> FloatArray:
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


def initial_states(y0: Any) -> tuple[Starts, bool]:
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
    array = float_rows(y0, "y0")
    if array.shape == (12,):
        return array.reshape(1, 12), True
    if array.ndim == 2 and array.shape[1] == 12 and array.shape[0] >= 1:
        return array, False
    raise InvalidSettingError(
        f"`y0` must be one state of shape (12,) [r1, r2, v1, v2], a RelativeState or an "
        f"Equilibrium, an (N, 12) array of N >= 1 states or a sequence of N RelativeStates or "
        f"Equilibria; got shape {array.shape}"
    )


def start_rows(starts: Starts) -> FloatArray:
    """Initial states as an (N, 12) array (RelativeStates as their [R, d, V, d'])."""
    if isinstance(starts, list):
        return np.array([s.array for s in starts], dtype=np.float64).reshape(-1, 12)
    return starts


def positive_int(value: Any, name: str, rule: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"`{name}` must be an int; got {type(value).__name__}")
    if value < 1:
        raise InvalidSettingError(f"`{name}` is {value}, must be >= 1 ({rule})")
    return int(value)


def references_option(
    reference: Any, runs: int
) -> tuple[Equilibrium | None, list[Equilibrium] | None]:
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


def event_names_of(events: Any) -> list[str]:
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


def events_option(events: Any) -> Any:
    """``events=`` as a list, as simulate reads it (one name or Event is a list of one);
    callables refused, which simulate_many's runs cannot call (they run without the GIL)."""
    if events is None:
        return None
    if isinstance(events, (str, Event)) or callable(events):
        events = [events]
    elif isinstance(events, (bytes, dict)) or not isinstance(events, Iterable):
        raise TypeError(
            f"`events` must be a sequence of events (names, springsat.events objects) or "
            f"one of them; got {type(events).__name__}"
        )
    events = list(events)
    for i, event in enumerate(events):
        if callable(event) and not isinstance(event, Event):
            raise TypeError(
                f"`events[{i}]` is a callable; simulate_many's runs take built-in events "
                "only (names and springsat.events objects, computed in Rust without Python): "
                "use simulate for callables"
            )
    return events


def progress_reporter(progress: Any, total: int) -> tuple[ProgressCallback | None, Any]:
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


def params_table(params: list[Params]) -> FloatArray:
    """The runs' parameters as an (N, fields) array, the fields in PARAMETERS' order."""
    rows = [[p.as_dict()[name] for name in PARAMETERS] for p in params]
    return np.array(rows, dtype=np.float64).reshape(-1, len(PARAMETERS))


def is_client(client: Any) -> bool:
    try:
        from distributed import Client
    except ImportError:
        return False
    return isinstance(client, Client)


def check_client(client: Any) -> None:
    """Refuses what is not a Client, or a Client that is closed."""
    if not is_client(client):
        raise InvalidSettingError(
            f"`client` must be a dask.distributed.Client (pip install 'springsat[dask]'); "
            f"got {type(client).__name__}"
        )
    status = str(getattr(client, "status", "running"))
    if status in ("closing", "closed", "failed"):
        raise InvalidSettingError(
            f"`client` is {status}: give a running dask.distributed.Client (one not yet "
            "closed, e.g. Client(cluster) inside its `with` block)"
        )
