"""springsat: a satellite of two mass points joined by a damped spring, orbiting a planet.

The model is that of Kovalev and Sudakov (2020): points A1 (mass m1) and A2 (mass m2) in the
gravity of a spherical planet (parameter GM, radius R), joined by a spring (stiffness k,
natural length l) with viscous friction (coefficient mu) along the line between them.
Units are SI throughout: metres, seconds, kilograms, radians.

States are float64 arrays of 12 numbers in the layout ``[r1, r2, v1, v2]`` (positions in m,
velocities in m/s), one state as shape ``(12,)``, several as ``(12, n)``, one state per column
as in scipy's ``solve_ivp`` (``sol.y[:, i]`` is the state at ``sol.t[i]``; a ``(12, 12)``
array is 12 states); per-state results (energy, separation, ...) have shape ``(n,)``. Every
error raised for a bad input (a value, a shape) is a :class:`SpringsatError`, itself a
:class:`ValueError`; a wrong type or dtype (complex, bool, text) raises :class:`TypeError`.
Every class pickles and copies (results come back from ``multiprocessing`` and Dask).

Example::

    import springsat as ss
    p = ss.Params(k=0.07)
    ss.energy(p, y)   # y of shape (12,) or (12, n)
"""

from springsat import events
from springsat._ensemble import Ensemble, simulate_many
from springsat._maps import StabilityMap, stability_map
from springsat._parameters import PARAMETERS, Parameter
from springsat._springsat import (
    DenseTrajectory,
    Equilibrium,
    InvalidParameterError,
    InvalidSettingError,
    InvalidStateError,
    NoEquilibriumError,
    NotConvergedError,
    Params,
    RadialRoot,
    RadialThreshold,
    RelativeState,
    SimulationEvent,
    Solution,
    SpringsatError,
    Stability,
    __version__,
    along_track,
    angular_momentum,
    dissipation_rate,
    energy,
    from_relative,
    jacobi_integral,
    orbit_normal,
    radial,
    radial_roots,
    radial_threshold,
    simulate,
    stability,
    to_inertial,
    to_relative,
    to_rotating,
)

__all__ = [
    "PARAMETERS",
    "DenseTrajectory",
    "Ensemble",
    "Equilibrium",
    "InvalidParameterError",
    "InvalidSettingError",
    "InvalidStateError",
    "NoEquilibriumError",
    "NotConvergedError",
    "Parameter",
    "Params",
    "RadialRoot",
    "RadialThreshold",
    "RelativeState",
    "SimulationEvent",
    "Solution",
    "SpringsatError",
    "Stability",
    "StabilityMap",
    "__version__",
    "along_track",
    "angular_momentum",
    "dissipation_rate",
    "energy",
    "events",
    "from_relative",
    "jacobi_integral",
    "orbit_normal",
    "radial",
    "radial_roots",
    "radial_threshold",
    "simulate",
    "simulate_many",
    "stability",
    "stability_map",
    "to_inertial",
    "to_relative",
    "to_rotating",
]
