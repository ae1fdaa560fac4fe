"""The nearest known name to a misspelt one, for error messages that suggest it."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def nearest(name: str, choices: Iterable[str], cutoff: float = 0.6) -> str | None:
    """The known name closest to `name`, or None when none is close."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=cutoff)
    return close[0] if close else None


def did_you_mean(name: str, choices: Iterable[str], cutoff: float = 0.6) -> str:
    """ "; did you mean 'x'?" for the nearest known name, else ""."""
    close = nearest(name, choices, cutoff)
    return f"; did you mean '{close}'?" if close else ""
