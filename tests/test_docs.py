"""The documentation site's API reference (docs/api.rst) covers every public name."""

from __future__ import annotations

import pathlib
import re

import springsat as ss
from springsat import events, plot

API = pathlib.Path(__file__).parent.parent / "docs" / "api.rst"


def documented() -> set[str]:
    """The names that docs/api.rst documents by an auto* directive, and the members of the
    modules it documents whole (automodule with :members:, which follows their __all__)."""
    text = API.read_text()
    names = set(re.findall(r"^\.\. auto(?:class|function|exception|data):: ([\w.]+)$", text, re.M))
    for module in re.findall(r"^\.\. automodule:: ([\w.]+)$", text, re.M):
        names |= {
            f"{module}.{name}"
            for name in {"springsat.events": events.__all__, "springsat.plot": plot.__all__}[module]
        }
        names.add(module)
    return names


def test_every_public_name_is_in_the_api_reference() -> None:
    public = {f"springsat.{name}" for name in ss.__all__ if name != "__version__"}
    missing = public - documented()
    assert not missing, f"not in docs/api.rst: {sorted(missing)}"
