"""The chunk contract: what the native chunk runner returns for one chunk of an ensemble.

``springsat._springsat._simulate_chunk`` (crates/py/src/ensemble.rs) returns a :class:`Chunk`
for the N runs it was given; :class:`springsat.Ensemble` reads one, ``_store`` keeps them on
disk and puts them together, and tests/test_simulate_chunk.py checks that the native runner
returns exactly these keys with these types and shapes. Each key is declared once, below,
with its type and its layout (:class:`Shared`, :class:`PerRun` or :class:`PerRunList`),
which says how a store keeps it.

This module's annotations are evaluated at import (no ``from __future__ import
annotations``), so that the layouts can be read at run time on every supported Python.
"""

from dataclasses import dataclass
from typing import Annotated, Any, Optional, TypedDict, Union, cast, get_type_hints

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LAYOUTS",
    "Chunk",
    "PerRun",
    "PerRunList",
    "RawEvent",
    "Shared",
    "entries",
    "from_entries",
    "key_types",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
#: An event as the runner reports it: (name, t (s), y (12,) in the output frame, relative
#: state (12,) inertial).
RawEvent = tuple[str, float, FloatArray, FloatArray]


@dataclass(frozen=True)
class Shared:
    """One value for every run of the chunk (the output grid): kept once, not per chunk."""


@dataclass(frozen=True)
class PerRun:
    """An array of shape (N, *dims) holding one row per run, or a dict of such arrays (each
    of shape (N, *dims[1:]), stacked along the second axis in a store, ``dims[0]`` naming
    the dict's keys), or None where it was not computed. ``dims`` names the other axes, as
    the store and xarray name them."""

    dims: tuple[str, ...]


@dataclass(frozen=True)
class PerRunList:
    """A list of one item per run (kept as JSON in a store's chunk records)."""


class Chunk(TypedDict):
    """The results of one chunk of N runs on one output grid of n times.

    A run that stopped before the end of the grid has NaN after its last point (``length``
    counts the points it reached); a run refused for its own input has status -1, its
    message, and NaN in its last state. ``y`` and ``relative`` are views of (N, n, 12)
    buffers (each state's 12 numbers contiguous), as a Solution's are.
    """

    #: The output grid, s, (n,).
    t: Annotated[FloatArray, Shared()]
    #: States [r1, r2, v1, v2] in the output frame (m, m/s), (N, 12, n); None without t_eval.
    y: Annotated[Optional[FloatArray], PerRun(("component", "time"))]
    #: Relative states [R, d, V, d'], inertial (m, m/s), (N, 12, n); None without t_eval.
    relative: Annotated[Optional[FloatArray], PerRun(("relative_component", "time"))]
    #: Distance between the points |d|, m, (N, n); None without t_eval.
    separation: Annotated[Optional[FloatArray], PerRun(("time",))]
    #: The spring's extension |d| - l, m, (N, n); None without t_eval.
    extension: Annotated[Optional[FloatArray], PerRun(("time",))]
    #: In-plane angle of d in the orbital frame, rad, (N, n); None without t_eval.
    pitch: Annotated[Optional[FloatArray], PerRun(("time",))]
    #: Out-of-plane angle of d in the orbital frame, rad, (N, n); None without t_eval.
    roll: Annotated[Optional[FloatArray], PerRun(("time",))]
    #: Points of the grid each run reached, (N,).
    length: Annotated[IntArray, PerRun(())]
    #: Time of each run's last state, s, (N,).
    t_final: Annotated[FloatArray, PerRun(())]
    #: Each run's last state in the output frame, (N, 12).
    y_final: Annotated[FloatArray, PerRun(("component",))]
    #: Each run's last state as a relative state, inertial, (N, 12).
    relative_final: Annotated[FloatArray, PerRun(("relative_component",))]
    #: 0 reached the end, 1 stopped by a terminal event, -1 failed or refused, (N,).
    status: Annotated[IntArray, PerRun(())]
    #: Why each run stopped.
    message: Annotated[list[str], PerRunList()]
    #: Time from which each run was stiff (Hairer's test: its steps limited by the method's
    #: stability, not its accuracy), s, (N,); NaN, the no-value marker, where it was not.
    stiff_at: Annotated[FloatArray, PerRun(())]
    #: Right-hand-side evaluations of each run, (N,).
    nfev: Annotated[IntArray, PerRun(())]
    #: Accepted steps of each run, (N,).
    naccepted: Annotated[IntArray, PerRun(())]
    #: Rejected steps of each run, (N,).
    nrejected: Annotated[IntArray, PerRun(())]
    #: The events that fired in each run, in time order.
    events: Annotated[list[list[RawEvent]], PerRunList()]
    #: Event name -> (N,) time of its first occurrence in each run, s (NaN where none).
    first_event_t: Annotated[dict[str, FloatArray], PerRun(("event",))]
    #: Quantity (those of ``springsat._ensemble.EXTREME_QUANTITIES``, in its order) -> (N, 4)
    #: columns [min, t_min, max, t_max] over every step of each run; None without
    #: extremes=True.
    extremes: Annotated[Optional[dict[str, FloatArray]], PerRun(("quantity", "column"))]


Layout = Union[Shared, PerRun, PerRunList]

#: Each key of a Chunk, in the runner's order, with its layout.
LAYOUTS: dict[str, Layout] = {
    key: hint.__metadata__[0] for key, hint in get_type_hints(Chunk, include_extras=True).items()
}


def key_types() -> dict[str, Any]:
    """Each key of a Chunk with its type (the annotation without its layout)."""
    return {
        key: hint.__origin__ for key, hint in get_type_hints(Chunk, include_extras=True).items()
    }


def entries(chunk: Chunk) -> dict[str, Any]:
    """The chunk as a plain dict, for the code that walks its keys by their layouts."""
    return cast(dict[str, Any], chunk)


def from_entries(values: dict[str, Any]) -> Chunk:
    """A chunk from a plain dict holding its keys (put together by the store's code)."""
    return cast(Chunk, values)
