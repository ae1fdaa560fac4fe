"""CSV files of named float columns, checked on reading: setpoint files and flight logs share this reader.

Every problem is a FlightLogError (a ValueError) whose message names the file, the column and the row, never
a traceback. The columns a setpoint file needs are the setpoint schedule's (harness.cosim.setpoints); a flight
log's are harness.validation.logs'.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class FlightLogError(ValueError):
    """A flight log or setpoint file that cannot be used; the message says why."""


@dataclass
class Table:
    """Named float columns of one CSV file, all the same length."""

    path: Path
    columns: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def __len__(self) -> int:
        return len(self.columns["t_s"])


def read_table(path: str | Path, required: tuple[str, ...], allow_nan: tuple[str, ...] = ()) -> Table:
    """Read a CSV with a header row into float columns and check it.

    Checks: the file exists and parses, the required columns are present, every value in them is a number
    (an empty or non-numeric field is reported with its row, except in the ``allow_nan`` columns), and t_s is
    strictly increasing.
    """
    path = Path(path)
    try:
        with path.open(newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise FlightLogError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise FlightLogError(f"{path}: not a readable CSV file ({exc})") from None
    if not rows:
        raise FlightLogError(f"{path}: the file is empty")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        raise FlightLogError(
            f"{path}: missing column(s) {', '.join(missing)}; the header has {', '.join(header)}"
        )
    body = rows[1:]
    if not body:
        raise FlightLogError(f"{path}: no data rows after the header")
    try:  # fast path: a clean numeric table converts in one call; anything else is diagnosed below
        matrix = np.array(body, dtype=float)
    except ValueError:
        matrix = None
    if matrix is not None and matrix.shape == (len(body), len(header)):
        columns = {name: matrix[:, i].copy() for i, name in enumerate(header)}
        _check_finite(path, columns, required, allow_nan)
        return _check_time(path, columns)
    columns = {}
    for index, name in enumerate(header):
        values = np.empty(len(body))
        for row_no, row in enumerate(body):
            field = row[index].strip() if index < len(row) else ""
            try:
                values[row_no] = float(field) if field else np.nan
            except ValueError:
                if name in required:
                    raise FlightLogError(
                        f"{path}: row {row_no + 2}, column {name}: '{field}' is not a number"
                    ) from None
                values[row_no] = np.nan
        columns[name] = values
    _check_finite(path, columns, required, allow_nan)
    return _check_time(path, columns)


def _check_finite(path: Path, columns: dict[str, np.ndarray], required, allow_nan) -> None:
    for name in required:
        if name in allow_nan:
            continue
        bad = np.flatnonzero(~np.isfinite(columns[name]))
        if bad.size:
            raise FlightLogError(
                f"{path}: column {name} has {bad.size} empty, NaN or infinite value(s), "
                f"first in row {bad[0] + 2} (line {bad[0] + 2} of the file)"
            )


def _check_time(path: Path, columns: dict[str, np.ndarray]) -> Table:
    t = columns["t_s"]
    steps = np.diff(t)
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 3
        raise FlightLogError(
            f"{path}: time column t_s is not strictly increasing at row {row} "
            f"(t_s = {t[row - 3]:g} then {t[row - 2]:g})"
        )
    if t[0] < 0:
        raise FlightLogError(f"{path}: t_s starts at {t[0]:g} s; times must be >= 0")
    return Table(path, columns)
