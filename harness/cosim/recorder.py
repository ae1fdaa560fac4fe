"""Recording of chosen variables at a chosen interval, to memory and to a pandas-readable CSV.

The CSV has one header row of plain column names (so `pandas.read_csv(path)["z"]` works); the units and the
run's facts (status, stop message, settings) go to a sidecar `<name>.json`. Rows are written as they are
recorded, so a run that stops early keeps everything up to that point on disk.

Rows stream to a temporary file next to the target, renamed when the run ends: a run that finishes
replaces the target; one that stops early (FMU refusal, divergence, interrupt) never replaces an existing
file: its rows then go to `<stem>.partial<suffix>` (and `<stem>.partial.json`), and the result's
`meta["output"]` says where they went.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.cosim.interface import PWM_SIGNALS, SETPOINT_SIGNALS, STATE_SIGNALS
from harness.files import tmp_name, write_atomically

# What a flight records unless told otherwise: the setpoint held, the plant outputs the controller reads and
# the PWM; the optional columns are added when a model offers them.
DEFAULT_RECORD = (*SETPOINT_SIGNALS, *STATE_SIGNALS, *PWM_SIGNALS)
OPTIONAL_RECORD = ("omega1", "omega2", "omega3", "omega4", "cmd_thrust")


@dataclass
class FlightResult:
    """A flight's samples as named columns, and how the run ended."""

    columns: list[str]
    units: dict[str, str]
    data: np.ndarray  # shape (samples, len(columns))
    status: str  # "ok", "fmu-error", "diverged" or "interrupted"
    message: str = ""
    t_end_s: float = 0.0
    wall_s: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no recorded column '{name}' (recorded: {', '.join(self.columns)})") from None


def sidecar_path(csv_path: Path) -> Path:
    return csv_path.with_suffix(".json")


def check_output_path(path: Path) -> None:
    """Refuse an output path whose sidecar would be the file itself, or that is a directory."""
    if path.suffix.lower() == ".json":
        raise ValueError(f"output {path}: the CSV must not end in .json (its sidecar is <name>.json)")
    if path.is_dir():
        raise ValueError(f"output {path} is a directory; give a CSV file name")


class Recorder:
    """Collects rows; with a path, streams them to CSV as well."""

    def __init__(self, columns: list[str], units: dict[str, str], path: str | Path | None = None) -> None:
        self.columns = list(columns)
        self.units = dict(units)
        self.rows: list[tuple[float, ...]] = []
        self.path = Path(path) if path is not None else None
        self._fh = None
        self._writer = None
        if self.path is not None:
            check_output_path(self.path)
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._tmp = tmp_name(self.path)
            self._fh = self._tmp.open("w", newline="")
            self._writer = csv.writer(self._fh)
            self._writer.writerow(self.columns)

    def append(self, row: tuple[float, ...]) -> None:
        self.rows.append(row)
        if self._writer is not None:
            self._writer.writerow(row)

    def finish(
        self, status: str, message: str, t_end_s: float, wall_s: float, meta: dict[str, Any]
    ) -> FlightResult:
        """Close the CSV, write the sidecar and return the result (also after a stop)."""
        data = np.array(self.rows, dtype=float).reshape(len(self.rows), len(self.columns))
        result = FlightResult(self.columns, self.units, data, status, message, t_end_s, wall_s, meta)
        if self._fh is not None:
            self._fh.close()
            self._fh = None
            target = self.path
            if status != "ok" and target.exists():
                target = target.with_name(f"{target.stem}.partial{target.suffix}")
            os.replace(self._tmp, target)
            meta = {**meta, "output": str(target)}
            result.meta = meta
            sidecar = {
                "columns": {c: self.units.get(c, "") for c in self.columns},
                "status": status,
                "message": message,
                "t_end_s": t_end_s,
                "wall_s": round(wall_s, 3),
                **meta,
            }
            write_atomically(sidecar_path(target), json.dumps(sidecar, indent=2) + "\n")
        return result


def read_result(path: str | Path) -> FlightResult:
    """Read a CSV written by the recorder (and its sidecar, if present) back into a FlightResult."""
    path = Path(path)
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        columns = next(reader)
        rows = [tuple(float(v) for v in row) for row in reader]
    data = np.array(rows, dtype=float).reshape(len(rows), len(columns))
    side = sidecar_path(path)
    meta = json.loads(side.read_text()) if side.exists() else {}
    units = meta.pop("columns", {})
    return FlightResult(
        columns, units, data, meta.pop("status", "ok"), meta.pop("message", ""), meta.pop("t_end_s", 0.0),
        meta.pop("wall_s", 0.0), meta,
    )  # fmt: skip
