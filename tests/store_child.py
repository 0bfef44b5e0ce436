"""A study written to a store, in a process of its own that the store tests kill or block.

``python store_child.py PATH [MODE]`` runs ``study(PATH)`` (the study of test_store.py) and
prints "done" when it returns. MODE says where it stops, counted, not timed:

* ``kill-write:K``: SIGKILL itself at the K-th file the store writes, before writing it;
* ``kill-partial:K``: at the K-th, after writing the temporary file and before renaming it
  (the temporary ``.partial`` file is left behind, as a kill inside a write leaves it);
* ``kill-chunk:K``: as the K-th chunk's computation starts;
* ``hold``: at the first progress report (the store's lock held), print "holding" and wait
  for a line on stdin;
* ``hold-mid``: the long study (``LONG``, one thread), holding as ``hold`` at the first
  report of an odd count of runs but the last: one run of a chunk of two done, the other
  being computed in the native runner's thread.

Any refusal is printed as "refused: <message>" (exit status 3).
"""

from __future__ import annotations

import os
import signal
import sys
from typing import Any

import numpy as np

import problems
import springsat as ss
from springsat import _store
from springsat._ensemble import chunks as ensemble_chunks

#: The Monte Carlo satellite with a little friction.
P = problems.MONTE_CARLO.replace(mu=1e-4)
EQ = ss.radial(P, problems.R1)
PERIOD = problems.period(EQ)
#: The long study of mode "hold-mid": runs of about 0.3 s each, one thread.
LONG: dict[str, Any] = {"orbits": 300, "rtol": 1e-12}
#: 7 runs in chunks of 2: 4 chunks, the last of one run.
RUNS = 7
CHUNK = 2


def starts() -> np.ndarray:
    """The Monte Carlo's kicked starts (problems.kicked_states), and one falling to the
    surface (run 4, at half its speed: an impact event and an early stop, NaN after it)."""
    rows = problems.kicked_states(RUNS, 5, p=P)
    rows[4][6:12] *= 0.5
    return rows


def study(path: Any, orbits: float = 0.5, **extra: Any) -> ss.Ensemble:
    """The study: trajectories on a grid, extremes, and the impact event, over `orbits`."""
    span = (0.0, orbits * PERIOD)
    options: dict[str, Any] = {
        "t_eval": np.linspace(*span, 6),
        "extremes": True,
        "method": "dop853",
        "rtol": 1e-9,
        "chunk_size": CHUNK,
        **extra,
    }
    if path is not None:
        options["store"] = path
    return ss.simulate_many(P, starts(), span, **options)


def _kill() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def main(path: str, mode: str) -> int:
    kind, _, count = mode.partition(":")
    calls = [0]
    progress = None
    if kind in ("kill-write", "kill-partial"):
        real_write = _store._atomic_write

        def write(target: str, data: Any) -> None:
            calls[0] += 1
            if calls[0] == int(count):
                if kind == "kill-partial":
                    real_replace = os.replace

                    def replace(*_: Any) -> None:
                        _kill()

                    os.replace = replace  # type: ignore[assignment]
                    try:
                        real_write(target, data)
                    finally:
                        os.replace = real_replace
                _kill()
            real_write(target, data)

        _store._atomic_write = write  # type: ignore[assignment]
    elif kind == "kill-chunk":
        real_chunk = ensemble_chunks.run_chunk

        def chunk(*args: Any, **kwargs: Any) -> Any:
            calls[0] += 1
            if calls[0] == int(count):
                _kill()
            return real_chunk(*args, **kwargs)

        ensemble_chunks.run_chunk = chunk  # type: ignore[assignment]
    elif kind in ("hold", "hold-mid"):
        held = [False]

        def progress(done: int, total: int) -> None:
            mid = done % 2 == 1 and done < total
            if not held[0] and (kind == "hold" or mid):
                held[0] = True
                print("holding", flush=True)
                sys.stdin.readline()

    extra: dict[str, Any] = {"workers": 1, **LONG} if kind == "hold-mid" else {}
    try:
        study(path, progress=progress or False, **extra)
    except ss.InvalidSettingError as error:
        print(f"refused: {error}", flush=True)
        return 3
    print("done", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else ""))
