"""The controller numbering of each release (controller.h's `ControllerType`, controller.c's names) and
which of those controllers the twin implements.

On the aircraft the parameter `stabilizer.controller` (uint8) picks the controller by this number; the
stabilizer calls `controllerInit(number)` when it changes. 0 (`ControllerTypeAutoSelect`) runs the default,
the PID (cf2_defconfig forces no controller), and the parameter then reads 1. A number >= the release's
`ControllerType_COUNT` is ignored by controllerInit: the controller stays and the parameter is set back.
The out-of-tree slot exists only with CONFIG_CONTROLLER_OOT, which the stock build does not set.
"""

from __future__ import annotations

import operator
from typing import NamedTuple


class ControllerEntry(NamedTuple):
    number: int
    enum: str  # the ControllerType enumerator
    name: str  # controllerGetName()
    implemented: bool  # the twin runs it


class ControllerChoiceError(ValueError):
    """A controller number or name the twin cannot run, with what it can run."""


AUTO_SELECT = 0
DEFAULT = 1  # DEFAULT_CONTROLLER = ControllerTypePID
IMPLEMENTED = ("PID", "Mellinger", "Brescianini")

_COMMON = (
    (0, "ControllerTypeAutoSelect", "None"),
    (1, "ControllerTypePID", "PID"),
    (2, "ControllerTypeMellinger", "Mellinger"),
    (3, "ControllerTypeINDI", "INDI"),
    (4, "ControllerTypeBrescianini", "Brescianini"),
)
_TABLES = {
    "2023.11": _COMMON,
    "2026.08": (*_COMMON, (5, "ControllerTypeLee", "Lee")),
}
RELEASES = tuple(_TABLES)


def controller_table(release: str) -> tuple[ControllerEntry, ...]:
    """The release's ControllerType values in order (AutoSelect counts as implemented: it runs the PID)."""
    if release not in _TABLES:
        raise ControllerChoiceError(
            f"no controller table for release {release!r}; known releases: {', '.join(RELEASES)}"
        )
    return tuple(
        ControllerEntry(number, enum, name, number == AUTO_SELECT or name in IMPLEMENTED)
        for number, enum, name in _TABLES[release]
    )


def available(release: str) -> str:
    """The choices the twin accepts, for messages: "0 (auto: PID), 1 PID, 2 Mellinger, 4 Brescianini"."""
    parts = []
    for e in controller_table(release):
        if e.number == AUTO_SELECT:
            parts.append("0 (auto: PID)")
        elif e.implemented:
            parts.append(f"{e.number} {e.name}")
    return ", ".join(parts)


def resolve(release: str, number: int) -> int:
    """The number of the controller the firmware runs for `stabilizer.controller = number` (0 -> 1, the PID).

    Raises ControllerChoiceError for a controller the twin does not implement (INDI, Lee) and for a number
    the release does not have (the firmware would ignore it and keep its controller)."""
    table = controller_table(release)
    if isinstance(number, bool) or not hasattr(number, "__index__"):
        raise ControllerChoiceError(f"stabilizer.controller must be an integer, not {number!r}")
    number = operator.index(number)  # numpy integers too
    if number < 0 or number >= len(table):
        raise ControllerChoiceError(
            f"stabilizer.controller = {number} is not a controller of firmware {release} (numbers 0 to "
            f"{len(table) - 1}; the firmware ignores others and keeps its controller); the twin runs "
            f"{available(release)}"
        )
    entry = table[number]
    if not entry.implemented:
        raise ControllerChoiceError(
            f"stabilizer.controller = {number} selects {entry.name} in firmware {release}, which the twin "
            f"does not implement (no firmware-made vectors for it); the twin runs {available(release)}"
        )
    return DEFAULT if number == AUTO_SELECT else number


def number_of(release: str, choice: str | int) -> int:
    """The resolved number for a number or a name ("mellinger", "Brescianini", "auto", "2"), checked as
    resolve() checks it."""
    if not isinstance(choice, str):
        return resolve(release, choice)
    text = str(choice).strip()
    if text.isdigit():
        return resolve(release, int(text))
    key = text.lower()
    if key in ("auto", "autoselect", "none"):
        return resolve(release, AUTO_SELECT)
    for e in controller_table(release):
        if e.name.lower() == key:
            return resolve(release, e.number)
    raise ControllerChoiceError(
        f"unknown controller {choice!r} for firmware {release}; the twin runs {available(release)}"
    )


def name_of(release: str, number: int) -> str:
    """controllerGetName() of the controller the firmware runs for this number ("PID" for 0)."""
    return controller_table(release)[resolve(release, number)].name
