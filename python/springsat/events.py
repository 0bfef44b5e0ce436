"""Built-in events for ``springsat.simulate(..., events=[...])``, computed in Rust.

Each function returns an :class:`Event`: a condition on the satellite's state whose zeros
the integration locates on each step's interpolant, from the formulation's own state at its
full precision (the separation and the extension to an ulp of ``|d|`` in the relative and
deviation models), without a Python call per step. They compose with scipy-style callables
``g(t, y)`` in one list; ``Solution.t_events[i]`` and ``Solution.y_events[i]`` hold the
occurrences of ``events[i]``.

``terminal`` is scipy's: ``True`` stops the run at the first occurrence, an int ``n`` at
the n-th, ``False`` (or 0) never. ``direction`` is scipy's too: > 0 counts only the zeros
where the quantity rises through its value, < 0 only where it falls, 0 both.

**Where the zeros are found.** Every zero of an event's function on a step's interpolant is
found, not only a sign change between the step's two ends: on each step searched, the
function is evaluated at ``M + 1`` equally spaced times of the step (``M`` = 4 for "rk4", 5
for "dopri5", 8 for "dop853", 12 for "stormer" and "rkn12"); each sign change between
neighbouring samples is located to 4 ulps of the time, and each sample nearer zero than both
its neighbours starts a search (Brent's minimisation) for an extremum beyond zero between
them, which adds its two zeros. The guarantee: every zero is found, however close to
another, as long as the function has at most one extremum (a turn) in any two consecutive
sampling intervals (``2 h / M``, ``h`` the step) and none within ``h / 2**20`` of the step's
ends. Zeros more than ``h / M`` apart are found from the samples' signs alone. So a pair of
zeros is missed only where the function turns twice within ``2 h / M``; a short dip through
zero between two samples, such as a slack of a few seconds inside a step of a minute, is an
isolated extremum and is found. The cost of a searched step: the interpolant (three more
evaluations of the model for "dop853", 34 for "rkn12", none for the others), ``M - 1`` more
evaluations of the function, and about 10 to 20 per extremum and per zero; BENCHMARKS.md has
the figures.

A callable is searched on every step (``M`` calls per step or more). A built-in event is
searched only where a zero may be: from the two ends of a step, bounds of the motion over
it (the spring's energy, the angular momenta, the orbit's Keplerian range) prove on most
steps that the quantity keeps its sign, or crosses once where the crossing does not count,
and those steps build no interpolant for it: the default "impact" builds none on an orbit
that stays clear of the planet. The bounds are those of the exact motion through the step's
ends, so a dip of the interpolant shallower than the integration's own error may be passed
over; BENCHMARKS.md has the share of steps each built-in searches.

At the start, a non-terminal event whose function is exactly zero at ``t0`` occurs at ``t0``
when the function leaves zero in a counted direction (scipy's rule); a terminal event never
ends a run at its start (a zero at ``t0`` is no occurrence of it: a periapsis event started
on a circular orbit does not stop the run at once). A terminal event stops the run at its
first occurrence inside a step; the occurrences of other events after it did not happen.

Example::

    import springsat as ss
    from springsat import events

    sol = ss.simulate(p, y0, (0.0, 6000.0), events=[
        "impact",
        events.slack(),                          # the spring stops pulling
        events.separation(2.01, direction=1),    # |d| rising through 2.01 m
        events.periapsis(terminal=True),         # stop at the first periapsis
    ])
    sol.t_events[1]                              # times of the slack, s
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Literal

from springsat._springsat import InvalidSettingError

__all__ = [
    "Event",
    "apoapsis",
    "extension",
    "impact",
    "periapsis",
    "pitch",
    "roll",
    "separation",
    "slack",
]

Kind = Literal[
    "impact", "slack", "separation", "extension", "pitch", "roll", "periapsis", "apoapsis"
]


@dataclass(frozen=True)
class Event:
    """A built-in event of simulate: its kind, its value, and scipy's terminal and direction.

    Attributes
    ----------
    kind : str
        "impact", "slack", "separation", "extension", "pitch", "roll", "periapsis" or
        "apoapsis".
    value : float or None
        The value crossed: m for separation and extension, rad for pitch and roll; None
        for the others.
    terminal : bool or int
        True stops the run at the first occurrence, an int n >= 1 at the n-th; False or 0
        never.
    direction : float
        > 0 counts the quantity rising through the value, < 0 falling, 0 both.
    """

    kind: Kind
    value: float | None = None
    terminal: bool | int = False
    direction: float = 0.0

    def __post_init__(self) -> None:
        terminal = self.terminal
        if not isinstance(terminal, (bool, numbers.Integral)):
            raise TypeError(
                f"{self.kind}: `terminal` must be a bool or an int >= 0; "
                f"got {type(terminal).__name__}"
            )
        if not isinstance(terminal, bool) and int(terminal) < 0:
            raise InvalidSettingError(f"{self.kind}: `terminal` is {terminal}, must be >= 0")
        direction = self.direction
        if isinstance(direction, bool) or not isinstance(direction, numbers.Real):
            raise TypeError(
                f"{self.kind}: `direction` must be a real number (> 0 rising, < 0 falling, "
                f"0 both); got {type(direction).__name__}"
            )
        if math.isnan(float(direction)):
            raise InvalidSettingError(f"{self.kind}: `direction` is nan")

    def __str__(self) -> str:
        """The event's name in results (``SimulationEvent.name``, ``Ensemble.event_names``)."""
        return self.kind

    def _springsat_event(self) -> tuple[str, float | None, bool | int, float]:
        """(kind, value, terminal, direction), as the native simulate reads an event."""
        return (self.kind, self.value, self.terminal, self.direction)


def _value(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: the value must be a real number; got {type(value).__name__}")
    return float(value)


def impact(terminal: bool | int = True) -> Event:
    """Either point reaches the planet's surface (the radius falling through R).

    Parameters
    ----------
    terminal : bool or int
        Stops the run at this occurrence (default: the first).

    Returns
    -------
    Event
        The event; its direction is falling by definition.
    """
    return Event("impact", None, terminal, -1.0)


def slack(terminal: bool | int = False, direction: float = -1.0) -> Event:
    """The spring's tension ``k (|d| - l) + mu d|d|/dt`` (N) crosses zero.

    Without friction that is the extension crossing zero. The model's spring also pushes
    when compressed, so the motion goes on through it.

    Parameters
    ----------
    terminal : bool or int
        Stops the run at this occurrence (default: never).
    direction : float
        Default -1: the tension falling through zero (the spring going slack).

    Returns
    -------
    Event
    """
    return Event("slack", None, terminal, direction)


def separation(value: float, terminal: bool | int = False, direction: float = 0.0) -> Event:
    """The separation ``|d|`` crosses `value` (m, positive), at the extension's precision.

    Parameters
    ----------
    value : float
        The separation, m.
    terminal : bool or int
        Stops the run at this occurrence (default: never).
    direction : float
        > 0 rising, < 0 falling, 0 both (default).

    Returns
    -------
    Event
    """
    return Event("separation", _value("separation", value), terminal, direction)


def extension(value: float, terminal: bool | int = False, direction: float = 0.0) -> Event:
    """The spring's extension ``|d| - l`` crosses `value` (m), at the model's precision.

    Parameters
    ----------
    value : float
        The extension, m (negative: compressed).
    terminal : bool or int
        Stops the run at this occurrence (default: never).
    direction : float
        > 0 rising, < 0 falling, 0 both (default).

    Returns
    -------
    Event
    """
    return Event("extension", _value("extension", value), terminal, direction)


def pitch(angle: float, terminal: bool | int = False, direction: float = 0.0) -> Event:
    """The pitch (in-plane angle of d from the local vertical) crosses `angle` (rad).

    Watched as ``sin(pitch - angle)`` and counted only where ``cos(pitch - angle) > 0``: a
    pitch through ``angle + pi`` or through the wrap at +-pi is no occurrence.

    Parameters
    ----------
    angle : float
        The pitch, rad.
    terminal : bool or int
        Stops the run at this occurrence (default: never).
    direction : float
        > 0 the pitch increasing through `angle`, < 0 decreasing, 0 both (default).

    Returns
    -------
    Event
    """
    return Event("pitch", _value("pitch", angle), terminal, direction)


def roll(angle: float, terminal: bool | int = False, direction: float = 0.0) -> Event:
    """The roll (out-of-plane angle of d, in [-pi/2, pi/2]) crosses `angle` (rad).

    Parameters
    ----------
    angle : float
        The roll, rad, in [-pi/2, pi/2].
    terminal : bool or int
        Stops the run at this occurrence (default: never).
    direction : float
        > 0 rising, < 0 falling, 0 both (default).

    Returns
    -------
    Event
    """
    return Event("roll", _value("roll", angle), terminal, direction)


def periapsis(terminal: bool | int = False) -> Event:
    """Periapsis of the centre of mass: its radial velocity ``R . V`` rising through zero.

    Parameters
    ----------
    terminal : bool or int
        Stops the run at this occurrence (default: never).

    Returns
    -------
    Event
    """
    return Event("periapsis", None, terminal, 1.0)


def apoapsis(terminal: bool | int = False) -> Event:
    """Apoapsis of the centre of mass: its radial velocity ``R . V`` falling through zero.

    Parameters
    ----------
    terminal : bool or int
        Stops the run at this occurrence (default: never).

    Returns
    -------
    Event
    """
    return Event("apoapsis", None, terminal, -1.0)
