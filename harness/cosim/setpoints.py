"""Setpoint schedules: a time series of absolute position setpoints, zero-order held by the master.

A schedule is a list of change points at whole milliseconds; between them the last value holds
(docs/ARCHITECTURE.md,
"The master": the log's 100 Hz setpoints are zero-order held). `active` False is the commander's null setpoint
(motors off, docs/ARCHITECTURE.md controller table); before the first row there is no setpoint: `sp_active`
is False.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path

from harness.cosim.csvtable import FlightLogError, Table, read_table
from harness.cosim.interface import SETPOINT_SIGNALS

# A setpoint CSV needs these; yaw_sp_deg and an `active` 0/1 column are optional.
SETPOINT_COLUMNS = ("t_s", "x_sp_m", "y_sp_m", "z_sp_m")


@dataclass(frozen=True)
class Setpoint:
    active: bool
    x: float  # m
    y: float  # m
    z: float  # m
    yaw: float  # rad


@dataclass(frozen=True)
class SetpointSchedule:
    """Change points (t in ms, setpoint), strictly increasing in time."""

    times_ms: tuple[int, ...]
    values: tuple[Setpoint, ...]
    source: str = "built-in"

    def __post_init__(self) -> None:
        if len(self.times_ms) != len(self.values):
            raise ValueError("setpoint schedule: times and values differ in length")
        if any(b <= a for a, b in zip(self.times_ms, self.times_ms[1:], strict=False)):
            raise ValueError(
                f"setpoint schedule {self.source}: times are not strictly increasing at 1 ms resolution"
            )

    @property
    def end_ms(self) -> int:
        return self.times_ms[-1] if self.times_ms else 0

    def at(self, t_ms: int) -> Setpoint:
        """The held setpoint at t (the inactive null setpoint before the first change point)."""
        # the loop asks at every tick: a binary search keeps that cheap for logs of thousands of changes
        i = bisect_right(self.times_ms, t_ms)
        return self.values[i - 1] if i else NULL_SETPOINT


NULL_SETPOINT = Setpoint(False, 0.0, 0.0, 0.0, 0.0)

# The controller's setpoint inputs (names from its io table) and the Setpoint field each one carries.
SETPOINT_FIELD: dict[str, str] = dict(zip(SETPOINT_SIGNALS, (f.name for f in fields(Setpoint)), strict=True))


class HeldSetpoint:
    """The setpoint a backend last applied, for the recorded setpoint columns."""

    def __init__(self) -> None:
        self.value = NULL_SETPOINT

    def getter(self, column: str) -> Callable[[], float]:
        name = SETPOINT_FIELD[column]
        return lambda: float(getattr(self.value, name))


def _to_ms(t_s: float) -> int:
    # Rounding to whole milliseconds makes 0.01-s log times exact tick times (docs/ARCHITECTURE.md, "Time").
    return round(t_s * 1000.0)


def schedule_from_table(table: Table, source: str | None = None) -> SetpointSchedule:
    """Build a schedule from the setpoint columns of a flight log or a user CSV (only changes are kept)."""
    t = table["t_s"]
    yaw = table["yaw_sp_deg"] if "yaw_sp_deg" in table else None
    active = table["active"] if "active" in table else None
    times: list[int] = []
    values: list[Setpoint] = []
    last: Setpoint | None = None
    last_ms = -1
    for i in range(len(table)):
        t_ms = _to_ms(float(t[i]))
        if t_ms <= last_ms:
            raise FlightLogError(
                f"{table.path}: rows {i + 1} and {i + 2} fall in the same millisecond (t_s = {t[i]:g})"
            )
        last_ms = t_ms
        on = True if active is None else bool(active[i] == 1.0)
        if active is not None and active[i] not in (0.0, 1.0):
            raise FlightLogError(f"{table.path}: row {i + 2}, column active: {active[i]:g} is not 0 or 1")
        if on:
            coords = [float(table[c][i]) for c in SETPOINT_COLUMNS[1:]]
            yaw_deg = 0.0 if yaw is None else float(yaw[i])
            if not all(math.isfinite(v) for v in [*coords, yaw_deg]):
                raise FlightLogError(
                    f"{table.path}: row {i + 2}: an active setpoint row has an empty or NaN value"
                )
            value = Setpoint(True, *coords, math.radians(yaw_deg))
        else:
            value = NULL_SETPOINT
        if value != last:
            times.append(t_ms)
            values.append(value)
            last = value
    return SetpointSchedule(tuple(times), tuple(values), source or str(table.path))


def load_setpoints(path: str | Path) -> tuple[SetpointSchedule, int]:
    """Read a setpoint CSV or flight log; return the schedule and the time of its last row in ms."""
    table = read_table(path, SETPOINT_COLUMNS, allow_nan=SETPOINT_COLUMNS[1:] if _has_active(path) else ())
    return schedule_from_table(table), _to_ms(float(table["t_s"][-1]))


def _has_active(path: str | Path) -> bool:
    try:
        with Path(path).open() as fh:
            return "active" in [h.strip() for h in fh.readline().split(",")]
    except (OSError, UnicodeDecodeError):
        return False  # read_table reports the problem with the file


def default_scenario() -> tuple[SetpointSchedule, int]:
    """The built-in flight: on the floor with the motors off, take off, steps in x, y, z and yaw, land.

    Steps are 1 m in x and y (as in the paper's flight), 0.5 m in z and 90 deg in yaw, each held long enough
    to settle; the landing setpoint sits at the floor before the motors are cut.
    """
    plan = [
        (0.0, NULL_SETPOINT),
        (1.0, Setpoint(True, 0.0, 0.0, 0.5, 0.0)),
        (10.0, Setpoint(True, 1.0, 0.0, 0.5, 0.0)),
        (15.0, Setpoint(True, 1.0, 1.0, 0.5, 0.0)),
        (20.0, Setpoint(True, 1.0, 1.0, 1.0, 0.0)),
        (25.0, Setpoint(True, 1.0, 1.0, 1.0, math.pi / 2)),
        (30.0, Setpoint(True, 0.0, 0.0, 0.5, 0.0)),
        (35.0, Setpoint(True, 0.0, 0.0, 0.0, 0.0)),
        (39.0, NULL_SETPOINT),
    ]
    times = tuple(_to_ms(t) for t, _ in plan)
    return SetpointSchedule(times, tuple(v for _, v in plan), "built-in default scenario"), _to_ms(41.0)
