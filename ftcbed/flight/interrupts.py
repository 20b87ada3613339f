"""A signal after the flight: the first SIGINT or SIGTERM that arrives once the flight loop
has ended (the record being finished, the output folder being written) is held until the
outputs are complete and then delivered; a second one is delivered at once and abandons
the write (docs/cli.md). During the flight a signal is delivered at once (the loop stops,
what flew is kept, marked partial). Off the main thread nothing is changed: Python
installs signal handlers only there."""
from __future__ import annotations

import os
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """SIGTERM (or another signal) delivered as an interrupt; signum names it. Defined here,
    with nothing heavy imported, so the CLI installs its handlers before any other import."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class AfterFlightSignals:
    """Context manager around a flight and its outputs; `arm()` marks the loop's end."""

    def __init__(self) -> None:
        self.armed = False
        self.seen: int | None = None       # a signal already delivered (the flight stopped)
        self.pending: int | None = None    # the signal held until the outputs are complete
        self._old: dict = {}

    def __enter__(self) -> AfterFlightSignals:
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                self._old[s] = signal.getsignal(s)
                signal.signal(s, self._handler)
        return self

    def arm(self) -> None:
        """The flight loop has ended: hold the next signal (unless one stopped the flight)."""
        self.armed = True

    def _handler(self, signum, frame) -> None:
        if self.armed and self.pending is None and self.seen is None:
            self.pending = signum
            return
        self.seen = signum
        self._deliver(signum, frame)

    def _deliver(self, signum, frame) -> None:
        old = self._old.get(signum, signal.SIG_DFL)
        if callable(old):
            old(signum, frame)
        elif old == signal.SIG_IGN:
            return
        elif signum == signal.SIGINT:
            raise KeyboardInterrupt
        else:                              # SIGTERM's default: end the process
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)

    def __exit__(self, exc_type, exc, tb) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)
        if exc_type is None and self.pending is not None:
            self._deliver(self.pending, None)
