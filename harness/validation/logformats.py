"""Flight-log readers: the project's CSV, cfclient's log-to-file blocks and a cflib-logged CSV, as one Table.

Formats (docs/OWN_FLIGHTS.md says how to record each):

- ``project``: one CSV with the columns of data/README.md (t_s in s, x_sp_m ... yaw_deg, pitch_deg
  right-handed, m1_pwm ... m4_pwm) and optionally the columns of ``OPTIONAL_COLUMNS``.
- ``cfclient``: the Crazyflie client's "write to file" writes one CSV per log block (a file
  ``<block>-<start>.csv`` in ``logdata/<connect time>/``). Its header is ``Timestamp`` and then the block's
  variables as ``group.name``; each row is one received packet. Timestamp is the firmware's tick count in ms
  when the block was sampled; the radio carries 24 bits of it, so it wraps after 2**24 ms (4.66 h).
- ``cflib``: one CSV written by a cflib script: a time column (``timestamp``/``Timestamp``/``time_ms`` in
  ms, or ``t_s``/``time_s`` in s) and ``group.name`` columns. Rows may be sparse, one per received packet
  with the other blocks' fields empty; an optional ``block`` column names each row's log block, otherwise
  rows are grouped by which fields they fill. Columns x_sp_m, y_sp_m, z_sp_m, yaw_sp_deg, if present, are
  the setpoint the script sent and take precedence over the logged targets.

Firmware variables (firmware stabilizer.c, controller_pid.c, pm.c, motors; docs/FIRMWARE.md §2 for the signs):
stateEstimate.x/y/z (m), stateEstimate.roll/pitch/yaw or stabilizer.roll/pitch/yaw (deg; pitch in the
legacy sign, positive nose up, negated here to the project's right-handed pitch_deg), ctrltarget.x/y/z (m,
the position setpoint), controller.yaw (deg, the PID controller's yaw-angle setpoint), motor.m1..m4 (PWM
counts), pm.vbat (V), gyro.x/y/z (deg/s, body frame, right-handed: no sign change), stateEstimate.vx/vy/vz
(m/s, world). The compressed groups stateEstimateZ / ctrltargetZ are in mm and mm/s. ctrltarget.yaw is
the yaw-RATE setpoint (deg/s, setpoint.attitudeRate.yaw), so it becomes yaw_rate_sp_dps, never yaw_sp_deg.

Merging blocks: each block has its own timer, so blocks sampled at the same nominal period arrive a few ms
apart and some packets are dropped. The reader builds one time grid at the period of the block that
carries the most required signals (its median sample spacing, whole ms), anchored at that block's mean
phase (a circular mean, in whole ms). With ``align="nearest"`` (default) every value is a logged sample:
each block's phase offset to the grid is removed and each grid point takes the block's sample within half a
period, so the only change is a time shift of at most half a period (reported in ``FlightLog.timing``).
``align="linear"`` interpolates continuous signals (pose, rates, velocities; angles unwrapped) at the grid
times instead. Step-like signals (setpoints, PWM, vbat) are always held: a dropped sample takes the
previous one, for gaps up to ``max_fill`` samples. A grid point where a required signal still has no sample
is dropped from the table (no pose is invented); optional signals become NaN there. Blocks that overlap
less than ``MIN_OVERLAP`` of their joint span, run at another rate, or lose more than ``MAX_DROP_FRACTION``
of their packets raise a ``LogAlignmentWarning``; every decision is also listed in ``FlightLog.notes``.
Time: t_s = 0 at the first kept grid point; its firmware time is ``FlightLog.t0_ms``.

Errors are ``FlightLogError`` messages naming the file, the row (the header is row 1) and the column.
"""

from __future__ import annotations

import csv
import io
import json
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness.cosim.csvtable import FlightLogError, Table
from harness.cosim.setpoints import SETPOINT_COLUMNS
from harness.resources import data_file
from harness.validation.logs import POSE_COLUMNS

FLIGHT_COLUMNS: tuple[str, ...] = (*SETPOINT_COLUMNS, *POSE_COLUMNS)
"""What validation needs: time, the position setpoint and the logged pose."""

OPTIONAL_COLUMNS: tuple[str, ...] = (
    "yaw_sp_deg",
    "yaw_rate_sp_dps",
    "m1_pwm",
    "m2_pwm",
    "m3_pwm",
    "m4_pwm",
    "vbat_v",
    "gyro_x_dps",
    "gyro_y_dps",
    "gyro_z_dps",
    "vx_mps",
    "vy_mps",
    "vz_mps",
)

TICK_WRAP_MS = 1 << 24  # the log packet carries the tick count's low 24 bits
MIN_OVERLAP = 0.9
MAX_DROP_FRACTION = 0.01
RATE_TOLERANCE = 0.1  # a block whose period differs from the grid's by more than this fraction "differs"

_STEP, _CONT, _ANGLE = "step", "continuous", "angle"
_MM = 1e-3


def _axes(
    column: str, kind: str, *groups: tuple[str, float]
) -> tuple[str, str, tuple[tuple[str, float], ...]]:
    return column, kind, groups


# Project column, how it is aligned, and its sources in order of precedence (name, scale to project units).
SIGNALS: tuple[tuple[str, str, tuple[tuple[str, float], ...]], ...] = (
    *(
        _axes(f"{a}_sp_m", _STEP, (f"{a}_sp_m", 1.0), (f"ctrltarget.{a}", 1.0), (f"ctrltargetZ.{a}", _MM))
        for a in "xyz"
    ),
    _axes("yaw_sp_deg", _STEP, ("yaw_sp_deg", 1.0), ("controller.yaw", 1.0)),
    _axes("yaw_rate_sp_dps", _STEP, ("ctrltarget.yaw", 1.0)),
    *(_axes(f"{a}_m", _CONT, (f"stateEstimate.{a}", 1.0), (f"stateEstimateZ.{a}", _MM)) for a in "xyz"),
    _axes("roll_deg", _ANGLE, ("stateEstimate.roll", 1.0), ("stabilizer.roll", 1.0)),
    # legacy CF2 pitch: positive nose up; the project's pitch_deg is right-handed, positive nose down
    _axes("pitch_deg", _ANGLE, ("stateEstimate.pitch", -1.0), ("stabilizer.pitch", -1.0)),
    _axes("yaw_deg", _ANGLE, ("stateEstimate.yaw", 1.0), ("stabilizer.yaw", 1.0)),
    *(_axes(f"m{k}_pwm", _STEP, (f"motor.m{k}", 1.0)) for k in range(1, 5)),
    _axes("vbat_v", _STEP, ("pm.vbat", 1.0)),
    *(_axes(f"gyro_{a}_dps", _CONT, (f"gyro.{a}", 1.0)) for a in "xyz"),
    *(_axes(f"v{a}_mps", _CONT, (f"stateEstimate.v{a}", 1.0), (f"stateEstimateZ.v{a}", _MM)) for a in "xyz"),
)
_KNOWN_SOURCES = {name for _, _, sources in SIGNALS for name, _ in sources}
_PROJECT_COLUMNS = ("t_s", *FLIGHT_COLUMNS, *OPTIONAL_COLUMNS)
_FIRMWARE_SOURCES = _KNOWN_SOURCES - set(_PROJECT_COLUMNS)
_TIME_COLUMNS = {
    "timestamp": 1.0,
    "timestamp_ms": 1.0,
    "time_ms": 1.0,
    "t_ms": 1.0,
    "t_s": 1e3,
    "time_s": 1e3,
}


class LogAlignmentWarning(UserWarning):
    """Blocks of a log that overlap badly, run at different rates or lost many packets."""


@dataclass
class FlightLog(Table):
    """A flight log in the project's column names, with what the reader found and did."""

    format: str = "project"
    sources: tuple[Path, ...] = ()
    t0_ms: float = 0.0  # firmware time (ms) of t_s = 0; 0 for the project format
    period_ms: float = 10.0
    origin: dict[str, str] = field(default_factory=dict)  # project column -> where it came from
    # block -> (its phase offset to the grid, the largest remaining jitter), ms; a block at another rate: NaN
    timing: dict[str, tuple[float, float]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def present(self) -> tuple[str, ...]:
        """The optional columns this log has."""
        return tuple(c for c in OPTIONAL_COLUMNS if c in self.columns)

    def describe(self) -> str:
        """A few lines for a report: format, files, duration, rate, signals, notes."""
        t = self.columns["t_s"]
        lines = [
            f"format: {self.format}; files: {', '.join(p.name for p in self.sources)}",
            f"duration: {t[-1] - t[0]:.2f} s, {len(t)} samples every {self.period_ms:g} ms"
            + (f" (t_s = 0 at firmware time {self.t0_ms:.0f} ms)" if self.format != "project" else ""),
            f"optional signals: {', '.join(self.present) or 'none'}",
        ]
        return "\n".join(lines + [f"note: {n}" for n in self.notes])


# ----------------------------------------------------------------------------------------------- CSV text


@dataclass
class _Csv:
    path: Path
    header: list[str]
    rows: list[list[str]]
    lines: list[int]  # file row of each data row (the header is row 1)
    decimal_comma: bool
    notes: list[str]

    def index(self, name: str) -> int:
        return self.header.index(name)

    def numbers(self, name: str, allow_empty: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Column ``name`` as floats and a mask of its empty fields; a bad field is an error with its row."""
        i = self.index(name)
        fields = [row[i] for row in self.rows]
        if self.decimal_comma:
            fields = [f.replace(",", ".") for f in fields]
        empty = np.array([f == "" for f in fields], dtype=bool)
        try:
            values = np.array([f if f else "nan" for f in fields], dtype=float)
        except ValueError:
            values = None
        bad = None
        if values is None:
            for row_no, f in enumerate(fields):
                try:
                    float(f if f else "nan")
                except ValueError:
                    bad = (row_no, f"'{self.rows[row_no][i]}' is not a number")
                    break
        elif not allow_empty and empty.any():
            bad = (int(np.flatnonzero(empty)[0]), "the field is empty")
        else:
            nonfinite = ~np.isfinite(values) & ~empty
            if nonfinite.any():
                row_no = int(np.flatnonzero(nonfinite)[0])
                bad = (row_no, f"'{self.rows[row_no][i]}' is not a finite number")
        if bad is not None:
            raise FlightLogError(f"{self.path}: row {self.lines[bad[0]]}, column {name}: {bad[1]}")
        return values, empty


def _text(path: Path, limit: int | None = None) -> str:
    try:
        with path.open("rb") as fh:
            raw = fh.read(-1 if limit is None else limit)
    except OSError as exc:
        raise FlightLogError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):  # Excel's "Unicode text"
        text = raw.decode("utf-16", errors="ignore" if limit else "strict")
    else:
        try:
            text = raw.decode("utf-8-sig")  # utf-8-sig: a BOM (Excel's "CSV UTF-8") is not part of the header
        except UnicodeDecodeError as exc:
            row = raw.count(b"\n", 0, exc.start) + 1
            if limit is not None and exc.start >= len(raw) - 4:  # a character cut by the limit
                return raw[: exc.start].decode("utf-8-sig")
            raise FlightLogError(
                f"{path}: row {row}: not UTF-8 text (byte 0x{raw[exc.start]:02x}); save the file as CSV UTF-8"
            ) from None
    return text


def _header_of(path: Path) -> list[str]:
    first = _text(path, limit=1 << 16).split("\n", 1)[0]
    delimiter = max((",", ";", "\t"), key=first.count)
    return [h.strip() for h in first.split(delimiter)]


def _is_project(header: Sequence[str]) -> bool:
    return "t_s" in header and not any(h in _FIRMWARE_SOURCES for h in header)


def _read_csv(path: Path) -> _Csv:
    text = _text(path)
    first = text.split("\n", 1)[0]
    if not first.strip():
        raise FlightLogError(f"{path}: row 1: the file is empty (no header)")
    delimiter = max((",", ";", "\t"), key=first.count)
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter)
    try:
        header = [h.strip() for h in next(reader)]
        rows: list[list[str]] = []
        lines: list[int] = []
        for row in reader:
            if not any(f.strip() for f in row):
                continue
            rows.append([f.strip() for f in row])
            lines.append(reader.line_num)
    except csv.Error as exc:
        raise FlightLogError(f"{path}: row {reader.line_num}: not a readable CSV row ({exc})") from None
    if not rows:
        raise FlightLogError(f"{path}: row 2: no data rows after the header")
    notes: list[str] = []
    width = len(header)
    for k, row in enumerate(rows):
        if len(row) > width and not any(row[width:]):
            del row[width:]  # a trailing delimiter
        if len(row) == width:
            continue
        if k == len(rows) - 1 and len(row) < width:
            notes.append(f"{path.name}: row {lines[k]} is cut short (logging stopped mid-line); dropped")
            del rows[k], lines[k]
            break
        missing = header[len(row)] if len(row) < width else "(beyond the header)"
        raise FlightLogError(
            f"{path}: row {lines[k]}, column {missing}: the row has {len(row)} fields, the header {width}"
        )
    return _Csv(path, header, rows, lines, delimiter != ",", notes)


# ----------------------------------------------------------------------------------------------- project


def _read_project(table: _Csv, require: Sequence[str]) -> FlightLog:
    missing = [c for c in require if c not in table.header]
    if missing:
        raise FlightLogError(
            f"{table.path}: row 1 (the header), column {missing[0]}: missing column(s) {', '.join(missing)}; "
            f"the header has {', '.join(table.header)}"
        )
    notes = list(table.notes)
    columns: dict[str, np.ndarray] = {}
    for name in table.header:
        if name in _PROJECT_COLUMNS:
            columns[name] = table.numbers(name)[0]
            continue
        try:
            columns[name] = table.numbers(name)[0]
        except FlightLogError:
            notes.append(f"column {name} is not numeric; ignored")
    t = columns["t_s"]
    _require_increasing(table.path, "t_s", t, table.lines, "s")
    steps = np.diff(t)
    if t[0] < 0:
        raise FlightLogError(
            f"{table.path}: row {table.lines[0]}, column t_s: {t[0]:g} s; times must be >= 0"
        )
    period = 1000.0 * float(np.median(steps)) if steps.size else 0.0
    origin = {c: f"{c} ({table.path.name})" for c in columns if c in _PROJECT_COLUMNS}
    return FlightLog(
        table.path,
        columns,
        format="project",
        sources=(table.path,),
        period_ms=period,
        origin=origin,
        notes=notes,
    )


# ----------------------------------------------------------------------------------------------- blocks


@dataclass(eq=False)  # blocks are compared and hashed by identity
class _Block:
    name: str
    path: Path
    t_ms: np.ndarray
    values: dict[str, np.ndarray]

    @property
    def period_ms(self) -> float:
        return float(np.median(np.diff(self.t_ms)))


def _time_column(table: _Csv) -> tuple[str, float]:
    for name in table.header:
        if name.lower() in _TIME_COLUMNS:
            return name, _TIME_COLUMNS[name.lower()]
    raise FlightLogError(
        f"{table.path}: row 1 (the header), column Timestamp: no time column (expected Timestamp, as "
        f"cfclient writes it, or one of {', '.join(_TIME_COLUMNS)}); the header has {', '.join(table.header)}"
    )


def _blocks_of(table: _Csv, notes: list[str]) -> tuple[list[_Block], bool]:
    """The log blocks in one file, and whether the file is cfclient's layout (dense, Timestamp first)."""
    time_name, to_ms = _time_column(table)
    known = [h for h in table.header if h in _KNOWN_SOURCES]
    if not known:
        raise FlightLogError(
            f"{table.path}: row 1 (the header): no column names a firmware variable this reader maps "
            f"(e.g. stateEstimate.x, ctrltarget.x, motor.m1); the header has {', '.join(table.header)}"
        )
    ignored = [h for h in table.header if h not in known and h != time_name and h.lower() != "block"]
    if ignored:
        notes.append(f"{table.path.name}: columns not used: {', '.join(ignored)}")
    block_col = next((h for h in table.header if h.lower() == "block"), None)
    t, _ = table.numbers(time_name)
    parsed = {name: table.numbers(name, allow_empty=True) for name in known}
    if block_col is not None:
        labels = [row[table.index(block_col)] for row in table.rows]
        groups = {label: np.array([x == label for x in labels]) for label in dict.fromkeys(labels)}
    else:  # rows grouped by which fields they fill
        filled = np.stack([~parsed[name][1] for name in known], axis=1)
        patterns, inverse = np.unique(filled, axis=0, return_inverse=True)
        groups = {
            "+".join(n for n, on in zip(known, p, strict=True) if on): inverse.ravel() == g
            for g, p in enumerate(patterns)
        }
    blocks = []
    owner: dict[str, str] = {}
    for label, rows in groups.items():
        idx = np.flatnonzero(rows)
        values = {}
        for name in known:
            v, empty = parsed[name]
            if empty[idx].all():
                continue
            if empty[idx].any():
                row = table.lines[int(idx[np.flatnonzero(empty[idx])[0]])]
                raise FlightLogError(
                    f"{table.path}: row {row}, column {name}: the field is empty, but other rows of "
                    f"block {label!r} fill it"
                )
            if name in owner:
                row = table.lines[int(idx[0])]
                raise FlightLogError(
                    f"{table.path}: row {row}, column {name}: filled in two groups of rows "
                    f"({owner[name]!r} and {label!r}); add a 'block' column naming each row's log block"
                )
            owner[name] = label
            values[name] = v[idx]
        if not values:
            continue
        t_ms = _checked_time(table, time_name, t[idx] * to_ms, [table.lines[i] for i in idx], notes)
        name = table.path.name if len(groups) == 1 else f"{table.path.name} [{label}]"
        blocks.append(_Block(name, table.path, t_ms, values))
    cfclient = table.header[0] == "Timestamp" and block_col is None and len(groups) == 1
    return blocks, cfclient


def _require_increasing(path: Path, column: str, t: np.ndarray, lines: Sequence[int], unit: str) -> None:
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        k = int(back[0]) + 1
        raise FlightLogError(
            f"{path}: row {lines[k]}, column {column}: time goes from {t[k - 1]:g} {unit} to {t[k]:g} {unit} "
            "(it must increase strictly)"
        )


def _checked_time(
    table: _Csv, column: str, t_ms: np.ndarray, lines: list[int], notes: list[str]
) -> np.ndarray:
    wraps = np.diff(t_ms) < -TICK_WRAP_MS / 2  # the 24-bit tick count rolled over, not time going back
    if wraps.any():
        t_ms = t_ms + TICK_WRAP_MS * np.concatenate(([0], np.cumsum(wraps)))
        notes.append(f"{table.path.name}: the 24-bit firmware tick count wrapped {int(wraps.sum())} time(s)")
    _require_increasing(table.path, column, t_ms, lines, "ms")
    if t_ms.size < 2:
        raise FlightLogError(
            f"{table.path}: row {lines[0]}, column {column}: a log block needs 2 rows or more"
        )
    return t_ms


# ----------------------------------------------------------------------------------------------- merging


def _wrap(d: np.ndarray, period: float) -> np.ndarray:
    return (d + period / 2) % period - period / 2


def _mean_offset(d: np.ndarray, period: float) -> float:
    """The mean of times modulo the period, taken on the circle: offsets of 4 and 6 ms at 10 ms give 5."""
    angle = 2.0 * np.pi * np.mod(d, period) / period
    return float(period * np.arctan2(np.sin(angle).mean(), np.cos(angle).mean()) / (2.0 * np.pi))


@dataclass
class _Source:
    column: str
    kind: str
    block: _Block
    name: str
    scale: float


def _choose_sources(blocks: list[_Block], notes: list[str]) -> list[_Source]:
    chosen = []
    for column, kind, candidates in SIGNALS:
        found = [(n, s, b) for n, s in candidates for b in blocks if n in b.values]
        if not found:
            continue
        name, scale, block = min(
            (f for f in found if f[0] == found[0][0]), key=lambda f: f[2].period_ms
        )  # the first name in precedence; if two blocks log it, the faster one
        chosen.append(_Source(column, kind, block, name, scale))
        others = sorted({f"{n} ({b.name})" for n, _, b in found} - {f"{name} ({block.name})"})
        if others:
            notes.append(f"{column} from {name} ({block.name}); also logged, not used: {', '.join(others)}")
    if any(s.name == "ctrltarget.yaw" for s in chosen) and not any(s.column == "yaw_sp_deg" for s in chosen):
        notes.append(
            "ctrltarget.yaw is the firmware's yaw-rate setpoint (deg/s), kept as yaw_rate_sp_dps; "
            "log controller.yaw for the yaw-angle setpoint (yaw_sp_deg)"
        )
    return chosen


def _merge(
    blocks: list[_Block], require: Sequence[str], align: str, max_fill: int, notes: list[str], warn: list[str]
) -> tuple[dict[str, np.ndarray], float, float, dict[str, str], dict[str, tuple[float, float]]]:
    files = ", ".join(sorted({b.path.name for b in blocks}))
    sources = _choose_sources(blocks, notes)
    by_column = {s.column: s for s in sources}
    missing = [c for c in require if c != "t_s" and c not in by_column]
    if missing:
        expected = {c: " or ".join(n for n, _ in cands) for c, _, cands in SIGNALS}
        raise FlightLogError(
            f"{files}: no column gives {', '.join(missing)} (expected "
            + "; ".join(f"{c}: {expected[c]}" for c in missing)
            + ")"
        )
    used = list(dict.fromkeys(s.block for s in sources))
    for b in blocks:
        if b not in used:
            notes.append(f"{b.name}: no signal taken from this block")
    required_blocks = list(dict.fromkeys(by_column[c].block for c in require if c in by_column))
    if not required_blocks:
        required_blocks = used
    base = max(
        required_blocks,
        key=lambda b: (sum(by_column[c].block is b for c in require if c in by_column), b.t_ms.size),
    )
    period = max(1.0, float(round(base.period_ms)))
    # whole ms, like the firmware's ticks and the simulation's samples
    phase = base.t_ms[0] + round(_mean_offset(base.t_ms - base.t_ms[0], period))
    start = max(b.t_ms[0] for b in required_blocks)
    end = min(b.t_ms[-1] for b in required_blocks)
    if end < start:
        spans = "; ".join(f"{b.name}: {b.t_ms[0]:.0f}-{b.t_ms[-1]:.0f} ms" for b in required_blocks)
        raise FlightLogError(f"{files}: the log blocks do not overlap in time ({spans})")
    k = np.arange(round((start - phase) / period), round((end - phase) / period) + 1)
    grid = phase + period * k
    _check_blocks(used, base, period, grid, require, by_column, notes, warn)
    columns: dict[str, np.ndarray] = {}
    for s in sources:
        columns[s.column] = s.scale * _resample(s, grid, phase, period, align, max_fill)
    keep = np.ones(grid.size, dtype=bool)
    for c in require:
        if c in columns:
            keep &= np.isfinite(columns[c])
    if not keep.any():
        raise FlightLogError(f"{files}: no time at which every required signal has a sample")
    first, last = np.flatnonzero(keep)[[0, -1]]
    inner = ~keep[first : last + 1]
    if first or last < grid.size - 1:
        notes.append(
            f"{first + grid.size - 1 - last} grid point(s) at the ends without every required signal; trimmed"
        )
    if inner.any():
        times = (np.flatnonzero(inner)[:3] * period) / 1000.0
        notes.append(
            f"{int(inner.sum())} sample(s) dropped where a required pose signal has no sample "
            f"(first at t_s = {', '.join(f'{x:.2f}' for x in times)})"
        )
    keep[:first] = False
    keep[last + 1 :] = False
    kept = k[keep]
    out = {"t_s": ((kept - kept[0]) * period) / 1000.0}
    for c, v in columns.items():
        out[c] = v[keep]
        gaps = int(np.isnan(out[c]).sum())
        if gaps:
            notes.append(f"{c}: {gaps} sample(s) without a logged value (NaN)")
    origin = {s.column: f"{s.name} ({s.block.name})" for s in sources}
    timing = {}
    for b in used:
        if abs(b.period_ms - period) > RATE_TOLERANCE * period:
            timing[b.name] = (np.nan, np.nan)
            continue
        shift = _phase_shift(b, phase, period)
        jitter = float(np.max(np.abs(_wrap(b.t_ms - phase - shift, period))))
        timing[b.name] = (shift, jitter)
        if align == "nearest":
            notes.append(
                f"{b.name}: samples placed on the grid {shift:+.1f} ms from their timestamps, "
                f"with up to {jitter:.1f} ms of jitter"
            )
    return out, float(phase + period * kept[0]), period, origin, timing


def _check_blocks(used, base, period, grid, require, by_column, notes, warn) -> None:
    required = {by_column[c].block for c in require if c in by_column}
    for b in used:
        p = b.period_ms
        if abs(p - period) > RATE_TOLERANCE * period:
            msg = f"{b.name} is logged every {p:g} ms, the time grid every {period:g} ms ({base.name})"
            (warn if b in required else notes).append(msg)
        if b is not base:
            joint = max(b.t_ms[-1], base.t_ms[-1]) - min(b.t_ms[0], base.t_ms[0])
            common = min(b.t_ms[-1], base.t_ms[-1]) - max(b.t_ms[0], base.t_ms[0])
            share = max(common, 0.0) / joint if joint > 0 else 1.0
            if share < MIN_OVERLAP:
                warn.append(
                    f"{b.name} and {base.name} share only {100 * share:.0f} % of their joint time span "
                    f"({b.t_ms[0]:.0f}-{b.t_ms[-1]:.0f} ms vs {base.t_ms[0]:.0f}-{base.t_ms[-1]:.0f} ms)"
                )
        expected = int(round((b.t_ms[-1] - b.t_ms[0]) / p)) + 1
        lost = max(expected - b.t_ms.size, 0)
        if lost:
            msg = f"{b.name}: {lost} of {expected} packets missing ({100 * lost / expected:.2f} %)"
            (warn if lost > MAX_DROP_FRACTION * expected else notes).append(msg)


def _phase_shift(b: _Block, phase: float, period: float) -> float:
    """The block's median offset to the grid if it runs at the grid's rate, else 0 (no per-sample match)."""
    if abs(b.period_ms - period) > RATE_TOLERANCE * period:
        return 0.0
    return float(round(_mean_offset(b.t_ms - phase, period)))  # whole ms: the ticks' resolution


def _resample(
    s: _Source, grid: np.ndarray, phase: float, period: float, align: str, max_fill: int
) -> np.ndarray:
    t, v = s.block.t_ms, s.block.values[s.name]
    p = s.block.period_ms
    if s.kind != _STEP and align == "linear":
        inside = (grid >= t[0]) & (grid <= t[-1])
        hi = np.clip(np.searchsorted(t, grid), 1, t.size - 1)
        ok = inside & (t[hi] - t[hi - 1] <= (max_fill + 1.5) * p)
        series = np.unwrap(v, period=360.0) if s.kind == _ANGLE else v
        out = np.interp(grid, t, series)
        if s.kind == _ANGLE:
            out = _wrap(out, 360.0)
        return np.where(ok, out, np.nan)
    # nearest: remove the block's phase offset to the grid when it runs at the grid's rate, so that each
    # sample lands on one grid point (samples of a block are evenly spaced up to jitter)
    a = t - _phase_shift(s.block, phase, period)
    j = np.clip(np.searchsorted(a, grid), 1, a.size - 1)
    nearest = np.where(np.abs(a[j - 1] - grid) <= np.abs(a[j] - grid), j - 1, j)
    own = np.abs(a[nearest] - grid) <= 0.5 * max(p, period)
    out = np.where(own, v[nearest], np.nan)
    if s.kind == _STEP:  # a setpoint or a PWM command holds until the next sample: fill short gaps with it
        prev = np.searchsorted(a, grid, side="right") - 1
        gap = (
            ~own & (prev >= 0) & (prev < a.size - 1) & (grid - a[np.maximum(prev, 0)] <= (max_fill + 0.5) * p)
        )
        out = np.where(gap, v[np.maximum(prev, 0)], out)
    return out


# ----------------------------------------------------------------------------------------------- public


def _expand(paths: Path | str | Iterable[Path | str]) -> list[Path]:
    items = [paths] if isinstance(paths, (str, Path)) else list(paths)
    out: list[Path] = []
    for item in map(Path, items):
        if item.is_dir():
            found = sorted(item.glob("*.csv"))
            if not found:
                raise FlightLogError(f"{item}: the directory holds no .csv file")
            out.extend(found)
        else:
            out.append(item)
    if not out:
        raise FlightLogError("no flight-log file given")
    return out


def split_flights(paths: Path | str | Iterable[Path | str]) -> list[list[Path]]:
    """Group log paths into flights: a directory is one flight (a cfclient session), a project-format CSV
    is one flight, and firmware-named files given one by one are one flight per directory they sit in."""
    flights: dict[Path, list[Path]] = {}
    items = [paths] if isinstance(paths, (str, Path)) else list(paths)
    for item in map(Path, items):
        if item.is_dir():
            flights[item] = [item]
        elif _is_project(_header_of(item)):
            flights[item] = [item]
        else:
            flights.setdefault(item.parent, []).append(item)
    return list(flights.values())


def read_flight_log(
    paths: Path | str | Iterable[Path | str],
    *,
    require: Sequence[str] = ("t_s", *FLIGHT_COLUMNS),
    align: str = "nearest",
    max_fill: int = 3,
) -> FlightLog:
    """Read one flight from a project CSV, cfclient's block files (or their directory) or a cflib CSV.

    ``require`` lists the project columns the caller needs (the default: setpoints and pose, for
    validation; ``harness.cosim.setpoints.SETPOINT_COLUMNS`` for a setpoint-only run). Blocks are merged as
    the
    module docstring says; warnings go through ``warnings.warn`` (``LogAlignmentWarning``) and ``notes``.
    """
    if align not in ("nearest", "linear"):
        raise ValueError(f"align must be 'nearest' or 'linear', not {align!r}")
    files = _expand(paths)
    tables = [_read_csv(p) for p in files]
    project = [t for t in tables if _is_project(t.header)]
    if project:
        if len(tables) > 1:
            raise FlightLogError(
                f"{project[0].path}: a project-format log is one file per flight; got {len(tables)} files"
            )
        return _with_yaw_setpoint(_read_project(project[0], require))
    notes: list[str] = [n for t in tables for n in t.notes]
    warn: list[str] = []
    blocks: list[_Block] = []
    layouts = []
    for t in tables:
        found, cfclient = _blocks_of(t, notes)
        blocks.extend(found)
        layouts.append(cfclient)
    columns, t0_ms, period, origin, timing = _merge(blocks, require, align, max_fill, notes, warn)
    for msg in warn:
        warnings.warn(msg, LogAlignmentWarning, stacklevel=2)
    notes.extend(f"warning: {m}" for m in warn)
    fmt = "cfclient" if all(layouts) else "cflib"
    log = FlightLog(
        files[0],
        columns,
        format=fmt,
        sources=tuple(files),
        t0_ms=t0_ms,
        period_ms=period,
        origin=origin,
        notes=notes,
        timing=timing,
    )
    return _with_yaw_setpoint(log)


YAW_SETPOINT_ASSUMED = (
    "no yaw setpoint logged (controller.yaw or yaw_sp_deg): the yaw setpoint is taken as 0 deg throughout"
)


def _with_yaw_setpoint(log: FlightLog) -> FlightLog:
    """A log with position setpoints but no yaw setpoint gets yaw_sp_deg = 0, said in its notes, so that
    every consumer (the replay, the scores, identify's noise floor) reads the same flight."""
    if "x_sp_m" in log.columns and "yaw_sp_deg" not in log.columns:
        log.columns["yaw_sp_deg"] = np.zeros_like(log.columns["x_sp_m"], dtype=float)
        log.origin["yaw_sp_deg"] = "assumed 0 (not logged)"
        log.notes.append(YAW_SETPOINT_ASSUMED)
    return log


# ----------------------------------------------------------------------------------------------- log config

LOG_CONFIG_DIR = data_file("cfclient_log") / "cfsim"
MAX_BLOCK_BYTES = 26  # firmware LOG_MAX_LEN: a 30-byte CRTP payload less block id and 24-bit timestamp
MAX_BLOCKS = 16  # firmware LOG_MAX_BLOCKS
TYPE_BYTES = {
    "uint8_t": 1,
    "int8_t": 1,
    "uint16_t": 2,
    "int16_t": 2,
    "uint32_t": 4,
    "int32_t": 4,
    "float": 4,
    "FP16": 2,
}


@dataclass(frozen=True)
class LogBlock:
    """One log block of the shipped cfclient configuration: name, period and (variable, fetch type)."""

    name: str
    period_ms: int
    variables: tuple[tuple[str, str], ...]

    @property
    def payload_bytes(self) -> int:
        return sum(TYPE_BYTES[fetch] for _, fetch in self.variables)


def log_blocks(directory: Path = LOG_CONFIG_DIR) -> tuple[LogBlock, ...]:
    """The cfclient log blocks in ``directory`` (one JSON per block, cfclient's format), checked.

    Limits (firmware log.c, cflib LogConfig): at most 26 bytes of data per block, at most 16 blocks, the
    period sent in units of 10 ms as one byte (10 ... 2540 ms, i.e. at most 100 Hz).
    """
    blocks = []
    for path in sorted(directory.glob("*.json")):
        try:
            node = json.loads(path.read_text(encoding="utf-8"))["logconfig"]["logblock"]
            variables = tuple((v["name"], v["fetch_as"]) for v in node["variables"] if v["type"] == "TOC")
            block = LogBlock(str(node["name"]), int(node["period"]), variables)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise FlightLogError(f"{path}: not a cfclient log configuration ({exc!r})") from None
        unknown = [f for _, f in variables if f not in TYPE_BYTES]
        if unknown:
            raise FlightLogError(f"{path}: unknown fetch_as type(s) {', '.join(unknown)}")
        if block.payload_bytes > MAX_BLOCK_BYTES:
            raise FlightLogError(
                f"{path}: {block.payload_bytes} bytes of data; a block holds {MAX_BLOCK_BYTES}"
            )
        if block.period_ms % 10 or not 10 <= block.period_ms <= 2540:
            raise FlightLogError(
                f"{path}: period {block.period_ms} ms; it must be a multiple of 10 in 10..2540"
            )
        blocks.append(block)
    if not blocks or len(blocks) > MAX_BLOCKS:
        raise FlightLogError(f"{directory}: {len(blocks)} log blocks; expected 1..{MAX_BLOCKS}")
    return tuple(blocks)
