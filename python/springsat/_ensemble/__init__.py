"""Ensembles: many runs of :func:`springsat.simulate` on every core, or on a Dask cluster.

:func:`simulate_many` runs N trajectories that share one time span and one set of
``simulate`` options, with one or N :class:`~springsat.Params` and N initial states, and
returns an :class:`Ensemble`. The runs go to the native chunk runner
``springsat._springsat._simulate_chunk`` (Rust threads, the GIL released), in one call, in
chunks of ``chunk_size`` (``store=``), or one chunk per Dask task (``client=``). Each run's
results are bit-identical to those of ``simulate`` for the same run, whatever the number of
threads, chunks or machines.
"""

from springsat._ensemble.results import EXTREME_QUANTITIES, Ensemble, EnsembleEvent
from springsat._ensemble.run import simulate_many

__all__ = ["EXTREME_QUANTITIES", "Ensemble", "EnsembleEvent", "simulate_many"]
