"""The console port (port 0) and the server's own notes, rate-limited.

The firmware's console sends printed text on port 0, channel 0, in packets of up to 30 bytes (console.c);
cflib decodes each packet as UTF-8, so the text is kept ASCII. Everything the server says about a vehicle goes
to the client's console and to the Python logger `harness.serve` (the CLI prints that on stderr). Drops of bad
packets are counted per reason and reported at most once per second of simulated time per reason, with the
count since the last report, so a flood cannot flood the console. Reasons that differ only in their numbers
(a length, a port, a type) share one report.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable

from . import crtp

LOG = logging.getLogger("harness.serve")
REPORT_EVERY_MS = 1000
_DIGITS = re.compile(r"\d+")


class Console:
    def __init__(self, name: str, send: Callable[[int, int, bytes], None]) -> None:
        self.name = name
        self._send = send
        self._last_report: dict[str, int] = {}
        self._pending: dict[str, int] = {}
        self.dropped: dict[str, int] = {}  # every drop, by reason, since the start
        self.lines: list[str] = []  # everything said, for tests and the recorder

    def say(self, text: str) -> None:
        """One line to the client's console and the log."""
        line = text.encode("ascii", "replace") + b"\n"
        self.lines.append(text)
        LOG.info("%s: %s", self.name, text)
        for i in range(0, len(line), crtp.MAX_DATA):
            self._send(crtp.CONSOLE, 0, line[i : i + crtp.MAX_DATA])

    def drop(self, reason: str, now_ms: int) -> None:
        """Count a dropped packet; say so now if this reason was not reported in the last second."""
        self.dropped[reason] = self.dropped.get(reason, 0) + 1
        key = "drop:" + _DIGITS.sub("#", reason)
        self._pending[key] = self._pending.get(key, 0) + 1
        last = self._last_report.get(key)
        if last is None or now_ms - last >= REPORT_EVERY_MS:
            count = self._pending.pop(key)
            self._last_report[key] = now_ms
            self.say(f"dropped {count} packet{'s' if count > 1 else ''}, the last: {reason}")

    def note_once(self, key: str, text: str, now_ms: int) -> None:
        """A note that repeats at most once a second (an accepted, not modelled command)."""
        last = self._last_report.get(key)
        if last is None or now_ms - last >= REPORT_EVERY_MS:
            self._last_report[key] = now_ms
            self.say(text)
