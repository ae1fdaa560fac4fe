"""The sweep's progress line on stderr: flights done of the total, failures, rate and ETA.

Shown in a terminal and in logs alike (harness.cosim.progress.ProgressLine); the ETA uses this session's
rate only, so a resumed sweep does not count the flights it skipped as instantaneous.
"""

from __future__ import annotations

import time
from typing import TextIO

from harness.cosim.progress import ProgressLine, clock, eta


class SweepProgress:
    def __init__(self, total: int, skipped: int, enabled: bool | None = None, stream: TextIO | None = None):
        self.out = ProgressLine(enabled, stream)
        self.total, self.skipped = total, skipped
        self.done = self.failed = 0
        self.flying = 0.0  # flights' worth flown by the batches still in flight (batched engine)

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        finished = self.skipped + self.done
        text = f"sweep: {finished}/{self.total} flights"
        if self.flying:
            text += f" (+{int(self.flying)} flown in running batches)"
        if self.skipped:
            text += f" ({self.skipped} from before)"
        if self.failed:
            text += f", {self.failed} not completed"
        text += f", {clock(elapsed)} elapsed"
        flown = self.done + self.flying
        if flown and elapsed > 0:
            # the share of this session's work done, so the ETA neither counts resumed flights nor jumps
            # when a batch's flown share turns into stored rows
            todo = self.total - self.skipped
            text += f", {60.0 * flown / elapsed:.1f} flights/min{eta(elapsed, flown / todo)}"
        return text

    def update(self, completed: bool) -> None:
        self.done += 1
        self.failed += 0 if completed else 1
        self._draw()

    def in_flight(self, flights: float) -> None:
        """How many flights' worth the running batches have flown (their flights are not stored yet)."""
        self.flying = flights
        self._draw()

    @property
    def start(self) -> float:
        return self.out.start

    def _draw(self) -> None:
        self.out.show(self.line())

    def close(self) -> None:
        self.out.close()
