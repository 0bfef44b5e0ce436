"""The physical parameters' table, :data:`springsat.PARAMETERS`, as the core states it.

The core's ``springsat::params::PARAMETERS`` is the one place that says each field of
:class:`~springsat.Params`: its name, SI unit, meaning, sign rule and default. The native
module hands it over as ``_springsat._PARAMETERS``; everything in Python that names a unit or
a meaning of a parameter (ensembles' and maps' attributes, plots' axis labels, the command
line's options and files) reads it here.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import NamedTuple

from springsat import _springsat

__all__ = ["PARAMETERS", "Parameter"]


class Parameter(NamedTuple):
    """One physical parameter: a field of :class:`~springsat.Params`.

    Attributes
    ----------
    name : str
        The field's name (``"k"``), the keyword of ``Params`` and ``Params.replace``.
    unit : str
        Its SI unit (``"kg/s^2"``).
    doc : str
        What it is, in a few words starting in lower case (``"stiffness k of the spring"``).
    rule : str
        Its sign rule beyond being finite: ``"positive"`` or ``"non-negative"``.
    default : float
        Its value in ``Params()``, the paper's Earth example.
    """

    name: str
    unit: str
    doc: str
    rule: str
    default: float

    @property
    def label(self) -> str:
        """The name with its unit, as an axis label: ``"k (kg/s^2)"``."""
        return f"{self.name} ({self.unit})"


#: Every field of Params, by name, in the order of the constructor and ``as_dict()``.
PARAMETERS: MappingProxyType[str, Parameter] = MappingProxyType(
    {row[0]: Parameter(*row) for row in _springsat._PARAMETERS}
)
