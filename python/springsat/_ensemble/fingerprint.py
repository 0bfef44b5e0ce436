"""The store's fingerprint: a digest of every argument of :func:`springsat.simulate_many`
that determines its results.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
from numpy.typing import NDArray

from springsat import _store
from springsat._ensemble.chunks import Plan
from springsat._ensemble.inputs import params_table, start_rows
from springsat._springsat import Equilibrium

FloatArray = NDArray[np.float64]


def fingerprint(plan: Plan, runs: int, settings: str, t: FloatArray) -> str:
    """A digest of every argument that determines the results: the runs' parameters, starts
    and references, the span, the output grid, and `settings` (the native check's text of
    every other setting, each default filled in). One parameter set for every run and the
    same set given N times give the same digest, as do the spellings of one setting."""
    digest = hashlib.sha256()

    def add(tag: str, value: Any) -> None:
        digest.update(tag.encode())
        if isinstance(value, np.ndarray):
            digest.update(str(value.dtype).encode() + str(value.shape).encode())
            digest.update(np.ascontiguousarray(value).tobytes())
        elif isinstance(value, Equilibrium):
            digest.update(f"{value.family}:{value.omega!r}".encode())
            add("state", np.asarray(value.state))
        elif isinstance(value, (list, tuple)):
            digest.update(f"[{len(value)}".encode())
            for item in value:
                add(",", item)
        else:
            digest.update(repr(value).encode())

    table = params_table(plan.params)
    if np.all(table == table[:1]):
        table = table[:1]
    references: list[Any] = [plan.reference] if plan.references is None else plan.references
    if all(r is references[0] or r == references[0] for r in references):
        references = references[:1]
    add("format", _store.STORE_FORMAT)
    add("runs", runs)
    add("params", table)
    add("initial", start_rows(plan.initial))
    add("relative", isinstance(plan.initial, list))
    add("t_span", [float(plan.t_span[0]), float(plan.t_span[1])])
    add("references", references)
    add("settings", settings)
    add("t_eval", None if plan.keywords["t_eval"] is None else t)
    return digest.hexdigest()
