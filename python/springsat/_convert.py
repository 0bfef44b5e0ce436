"""A Solution as an xarray Dataset or a pandas DataFrame (the optional extra ``xarray``).

Both carry the same content: the time ``t`` (s), the state ``y`` [r1, r2, v1, v2] in the
output frame and the ``relative`` state [com, separation_vector, com_velocity,
separation_velocity] (inertial frame), one name per component, and the derived
``separation``, ``extension`` (m), ``pitch`` and ``roll`` (rad); units are given in attributes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from springsat._springsat import Solution

_AXES = ("x", "y", "z")


def _names(blocks: tuple[str, ...]) -> list[str]:
    return [f"{block}_{axis}" for block in blocks for axis in _AXES]


#: The names of the components of ``Solution.y``, in its order.
STATE_COMPONENTS = _names(("r1", "r2", "v1", "v2"))
#: The names of the components of ``Solution.relative``, in its order.
RELATIVE_COMPONENTS = _names(("com", "separation_vector", "com_velocity", "separation_velocity"))
#: The unit of each component of either state: positions first, then velocities.
COMPONENT_UNITS = ["m"] * 6 + ["m/s"] * 6
#: The derived quantities of a Solution, with their units and descriptions.
DERIVED = {
    "separation": ("m", "distance |d| between the two points"),
    "extension": ("m", "the spring's extension |d| - l"),
    "pitch": ("rad", "pitch of d in the orbital frame"),
    "roll": ("rad", "roll of d in the orbital frame"),
}


def _require(module: str) -> Any:
    try:
        return __import__(module)
    except ImportError as error:
        raise ImportError(
            f"Solution.to_{'xarray' if module == 'xarray' else 'pandas'}() needs {module}: "
            f'install the extra with `pip install "springsat[xarray]"` ({error})'
        ) from error


def _run_attrs(sol: Solution) -> dict[str, Any]:
    return {
        "status": sol.status,
        "message": sol.message,
        "success": int(sol.success),
        "nfev": sol.nfev,
        "naccepted": sol.naccepted,
        "nrejected": sol.nrejected,
    }


def to_xarray(sol: Solution) -> Any:
    """The solution as an ``xarray.Dataset``.

    Parameters
    ----------
    sol : Solution
        A result of ``springsat.simulate``.

    Returns
    -------
    xarray.Dataset
        Dimension ``time`` (coordinate: the output times, s), ``component`` (the 12 names
        ``r1_x`` .. ``v2_z`` of ``y``) and ``relative_component`` (``com_x`` ..
        ``separation_velocity_z`` of ``relative``), each with a ``unit`` coordinate ("m" or
        "m/s"); variables ``y`` (time, component), ``relative`` (time, relative_component),
        ``separation``, ``extension`` (m), ``pitch`` and ``roll`` (rad) over time, each with
        ``units`` and ``description`` attributes; the run's status, message and costs in the
        dataset's attributes.

    Raises
    ------
    ImportError
        If xarray is not installed (the extra ``springsat[xarray]``).
    """
    xr = _require("xarray")
    t = np.asarray(sol.t)
    data: dict[str, Any] = {
        "y": (
            ("time", "component"),
            np.asarray(sol.y).T,
            {"units": "m, m/s", "description": "positions and velocities of A1 and A2"},
        ),
        "relative": (
            ("time", "relative_component"),
            np.asarray(sol.relative).T,
            {
                "units": "m, m/s",
                "description": "centre of mass and separation d = r1 - r2, inertial frame",
            },
        ),
    }
    for name, (units, description) in DERIVED.items():
        data[name] = (
            ("time",),
            np.asarray(getattr(sol, name)),
            {"units": units, "description": description},
        )
    coords = {
        "time": ("time", t, {"units": "s"}),
        "component": ("component", STATE_COMPONENTS),
        "relative_component": ("relative_component", RELATIVE_COMPONENTS),
        "unit": ("component", COMPONENT_UNITS),
        "relative_unit": ("relative_component", COMPONENT_UNITS),
    }
    return xr.Dataset(data, coords=coords, attrs=_run_attrs(sol))


def to_pandas(sol: Solution) -> Any:
    """The solution as a ``pandas.DataFrame`` indexed by the output time.

    Parameters
    ----------
    sol : Solution
        A result of ``springsat.simulate``.

    Returns
    -------
    pandas.DataFrame
        Index ``t`` (s); columns ``r1_x`` .. ``v2_z`` (the state ``y``, m and m/s),
        ``com_x`` .. ``separation_velocity_z`` (the relative state, m and m/s),
        ``separation``, ``extension`` (m), ``pitch``, ``roll`` (rad). ``df.attrs["units"]``
        maps every column and the index to its unit; the run's status, message and costs are
        in ``df.attrs`` too.

    Raises
    ------
    ImportError
        If pandas is not installed (the extra ``springsat[xarray]``).
    """
    pd = _require("pandas")
    t = np.asarray(sol.t)
    columns: dict[str, NDArray[np.float64]] = {}
    units: dict[str, str] = {"t": "s"}
    for names, values in (
        (STATE_COMPONENTS, np.asarray(sol.y)),
        (RELATIVE_COMPONENTS, np.asarray(sol.relative)),
    ):
        for name, unit, row in zip(names, COMPONENT_UNITS, values):
            columns[name] = row
            units[name] = unit
    for name, (unit, _) in DERIVED.items():
        columns[name] = np.asarray(getattr(sol, name))
        units[name] = unit
    frame = pd.DataFrame(columns, index=pd.Index(t, name="t"))
    frame.attrs.update(_run_attrs(sol))
    frame.attrs["units"] = units
    return frame
