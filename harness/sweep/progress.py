"""The sweep's progress line on stderr: flights done of the total, failures, rate and ETA.

Shown when stderr is a terminal (or when asked); the ETA uses this session's rate only, so a resumed sweep
does not count the flights it skipped as instantaneous.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


class SweepProgress:
    def __init__(self, total: int, skipped: int, enabled: bool | None = None, stream: TextIO | None = None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total, self.skipped = total, skipped
        self.done = self.failed = 0
        self.flying = 0.0  # flights' worth flown by the batches still in flight (batched engine)
        self.start = time.perf_counter()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        finished = self.skipped + self.done
        text = f"sweep: {finished}/{self.total} flights"
        if self.flying:
            text += f" (+{self.flying:.1f} flown in running batches)"
        if self.skipped:
            text += f" ({self.skipped} from before)"
        if self.failed:
            text += f", {self.failed} not completed"
        text += f", {_clock(elapsed)} elapsed"
        flown = self.done + self.flying
        if flown:
            rate = flown / elapsed
            left = self.total - finished - self.flying
            text += f", {60.0 * rate:.1f} flights/min, ETA {_clock(left / rate)}"
        return text

    def update(self, completed: bool) -> None:
        self.done += 1
        self.failed += 0 if completed else 1
        self._draw()

    def in_flight(self, flights: float) -> None:
        """How many flights' worth the running batches have flown (their flights are not stored yet)."""
        self.flying = flights
        self._draw()

    def _draw(self) -> None:
        if self.enabled:
            self.stream.write(f"\r{self.line()} ")
            self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
