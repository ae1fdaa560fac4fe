"""SIGINT/SIGTERM as a request to stop, checked by the loops, instead of an exception at a random line.

Python raises KeyboardInterrupt in whatever code runs when the signal arrives. In a flight that is nearly
always an FMU's own Python code (pythonfmu runs it inside fmi2DoStep), which turns the exception into
fmi2Fatal: the run then ends as an FMU failure, and the instance can no longer be freed. Under
`stop_requests()` a signal that arrives while the tick loop (harness.cosim.loop.fly) runs only sets a flag,
which the loop looks at between ticks: it stops with status "interrupted" and the rows so far. Elsewhere
(building, loading, waiting for a child process) the signal sets the flag and raises KeyboardInterrupt as
usual, so the command stops promptly; the commands report the flag, not whatever the exception broke on
its way out (an FMU call it hit returns fmi2Fatal, which is then not reported as an FMU failure). A second
signal always raises at once, for a user who does not want to wait.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

# One list, so the tick loop can keep a reference and test flag[0] without a function call per tick.
FLAG = [False]
IN_LOOP = [False]  # set by the tick loop while it runs: there a signal only sets FLAG
SIGNALS = (signal.SIGINT, signal.SIGTERM)
EXIT_STATUS = 130  # the shell's 128 + SIGINT, also used for SIGTERM so scripts see one "interrupted" code


class Interrupted(Exception):
    """Raised between units of work once a stop was requested."""


def requested() -> bool:
    return FLAG[0]


def raise_if_requested(where: str = "") -> None:
    if FLAG[0]:
        raise Interrupted(f"interrupted{f' {where}' if where else ''}")


def _handler(signum: int, frame: object) -> None:
    again = FLAG[0]
    FLAG[0] = True
    if again or not IN_LOOP[0]:
        raise KeyboardInterrupt


@contextmanager
def stop_requests() -> Iterator[None]:
    """Within the block, SIGINT/SIGTERM set FLAG (a second one raises KeyboardInterrupt)."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be installed from the main thread; callers there own them
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    FLAG[0] = False
    for s in SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
