"""Progress lines on stderr for long runs, in a terminal and in a log file alike.

In a terminal the line is redrawn in place (at most 4 times a second); anywhere else (a pipe, a log file,
CI) a whole line is written at most every NON_TTY_INTERVAL_S, so a long run is never silent there. `quiet`
options turn both off.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

TTY_INTERVAL_S = 0.25
NON_TTY_INTERVAL_S = 10.0


def clock(seconds: float) -> str:
    """m:ss, or h:mm:ss from an hour on."""
    seconds = int(round(max(seconds, 0.0)))
    h, rest = divmod(seconds, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


def eta(elapsed_s: float, fraction: float) -> str:
    """ ", ETA m:ss" from the share of the work done so far, or "" before there is a rate."""
    if not 0.0 < fraction < 1.0 or elapsed_s <= 0.0:
        return ""
    return f", ETA {clock(elapsed_s * (1.0 - fraction) / fraction)}"


class ProgressLine:
    """Writes a status line: redrawn in a terminal, one line every NON_TTY_INTERVAL_S elsewhere."""

    def __init__(self, enabled: bool | None = True, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = enabled is not False
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self._last = -1e9
        self._drawn = False
        self._pending = ""

    def show(self, text: str, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        interval = TTY_INTERVAL_S if self.tty else NON_TTY_INTERVAL_S
        self._pending = text
        if not force and now - self._last < interval:
            return
        self._last = now
        self._write(text)

    def _write(self, text: str) -> None:
        self.stream.write(f"\r{text} " if self.tty else f"{text}\n")
        self.stream.flush()
        self._drawn = True
        self._pending = ""

    def close(self) -> None:
        """End the line; off a terminal, the last state is written if it was not yet."""
        if not self.enabled:
            return
        if not self.tty and self._pending:
            self._write(self._pending)
        elif self.tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()


class Progress:
    """One flight, or several flights of the same length flown side by side (`flights`): percent of the
    simulated time, the simulated time, the real-time factor and an ETA."""

    def __init__(
        self,
        total_ms: int,
        label: str = "",
        enabled: bool | None = None,
        stream: TextIO | None = None,
        flights: int = 1,
    ):
        self.line = ProgressLine(enabled, stream)
        self.flights = max(flights, 1)
        self.total_ms = max(total_ms, 1)  # of one flight
        self.label = f"{label}: " if label else ""

    @property
    def enabled(self) -> bool:
        return self.line.enabled

    def update(self, t_ms: int, finished: int | None = None) -> None:
        """t_ms simulated so far: of the flight, or summed over the flights (then `finished` of them)."""
        if not self.line.enabled:
            return
        wall = time.perf_counter() - self.line.start
        fraction = t_ms / (self.total_ms * self.flights)
        if self.flights == 1:
            rtf = (t_ms / 1000.0) / wall if wall > 0 else 0.0
            text = (
                f"{self.label}{100.0 * fraction:5.1f} %  t = {t_ms / 1000.0:.2f} of "
                f"{self.total_ms / 1000:g} s  {rtf:.2f}x real time{eta(wall, fraction)}"
            )
        else:
            done = 0 if finished is None else finished
            text = (
                f"{self.label}{done}/{self.flights} flights done, {100.0 * fraction:5.1f} % of "
                f"{self.flights} × {self.total_ms / 1000:g} s simulated, {clock(wall)} elapsed"
                f"{eta(wall, fraction)}"
            )
        self.line.show(text)

    def done(self) -> None:
        self.line.close()
