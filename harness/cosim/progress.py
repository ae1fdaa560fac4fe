"""A one-line progress indicator on stderr: percent, simulated time and real-time factor.

Quiet when stderr is not a terminal (CI logs, pipes) or when the user asks for quiet.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    def __init__(
        self, total_ms: int, label: str = "", enabled: bool | None = None, stream: TextIO | None = None
    ):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total_ms = max(total_ms, 1)
        self.label = f"{label}: " if label else ""
        self.start = time.perf_counter()
        self._last_print = 0.0

    def update(self, t_ms: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last_print < 0.25:
            return
        self._last_print = now
        wall = now - self.start
        rtf = (t_ms / 1000.0) / wall if wall > 0 else 0.0
        self.stream.write(
            f"\r{self.label}{100.0 * t_ms / self.total_ms:5.1f} %  t = {t_ms / 1000.0:8.2f} s  "
            f"{rtf:6.2f}x real time "
        )
        self.stream.flush()

    def done(self) -> None:
        if self.enabled and self._last_print:
            self.stream.write("\n")
            self.stream.flush()
