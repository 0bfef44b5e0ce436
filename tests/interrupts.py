"""Ctrl-C in the middle of a native call, judged by what the call reports, not by a clock.

`CtrlC` is a progress callback. At its first report it starts a thread that waits until the
callback has returned (an event, not a delay), sends SIGINT to this process, and only then
marks the signal as sent; the thread needs the GIL to send it, which the callback's caller
gives up when it goes back to native code, so the signal arrives while the native code runs.
Every report that comes after the signal is sent is kept. A call that answers Ctrl-C at its
next poll of the signals makes at most a report or two more (one already due when the poll
comes, and the final one); one that ignored it would keep reporting, so the callback raises
after `allowed` reports, which ends the run with that error instead of KeyboardInterrupt.
"""

from __future__ import annotations

import os
import signal
import threading


class CtrlC:
    """A progress(done, total) callback that sends Ctrl-C once and counts the reports after."""

    def __init__(self, allowed: int = 2) -> None:
        self.allowed = allowed
        #: Set once SIGINT has been sent (after os.kill returned).
        self.sent = threading.Event()
        self._returned = threading.Event()
        self._sender: threading.Thread | None = None
        #: The `done` of every report after the signal was sent.
        self.after: list[float] = []

    def _send(self) -> None:
        self._returned.wait()
        os.kill(os.getpid(), signal.SIGINT)
        self.sent.set()

    def __call__(self, done: float, total: float) -> None:
        if self._sender is None:
            self._sender = threading.Thread(target=self._send, daemon=True)
            self._sender.start()
        elif self.sent.is_set():
            self.after.append(done)
            if len(self.after) > self.allowed:
                raise AssertionError(
                    f"{len(self.after)} progress reports after Ctrl-C; the call did not stop"
                )
        self._returned.set()

    def cancel(self) -> None:
        """Waits for the sender: the signal it sends is raised by now or never was started."""
        self._returned.set()
        if self._sender is not None:
            self._sender.join()
