"""The structure of a flight read from its setpoints: its steps, its segments and its hovers.

- a step is a change of one setpoint channel (x, y, z, yaw) of at least MIN_STEP; changes less than MERGE_S
  apart are one step (a logged setpoint often ramps over one 10 ms sample); its metrics are
  harness.validation.flightmetrics.step_response's, over the samples up to the next setpoint change;
- a segment runs from one setpoint change to the next; the first, before any change, is the opening hover;
- hover samples are those at least ``HOVER_AFTER_S`` after the last setpoint change (the response has
  settled) — the mean motor PWM there is what the report compares between log and simulation;
- a figure window shows a channel's first step from ``BEFORE_S`` before it to ``AFTER_S`` after the next
  change of that channel (the return), clipped to the flight.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from harness.cosim.csvtable import Table
from harness.validation.flightmetrics import STEP_CHANNELS, step_response
from harness.validation.metrics import wrap_deg

HOVER_AFTER_S = 5.0
BEFORE_S, AFTER_S, MAX_WINDOW_S = 3.0, 10.0, 40.0
_UNIT = {"x": "m", "y": "m", "z": "m", "yaw": "deg"}


MERGE_S = 0.05  # setpoint changes this close together are one step (logged setpoints ramp over a sample)
MIN_STEP = {"x": 0.05, "y": 0.05, "z": 0.05, "yaw": 5.0}  # m, deg: smaller changes are trims, not steps
_SP_COLUMN = {"x": "x_sp_m", "y": "y_sp_m", "z": "z_sp_m", "yaw": "yaw_sp_deg"}


def _setpoint(log: Table, ch: str) -> np.ndarray:
    column = _SP_COLUMN[ch]
    return log[column] if column in log else np.zeros(len(log["t_s"]))


def change_groups(log: Table) -> list[tuple[int, int]]:
    """(first, last) sample index of each group of setpoint changes (changes within MERGE_S are one group)."""
    t = log["t_s"]
    changed = np.zeros(len(t), dtype=bool)
    for ch in _SP_COLUMN:
        values = _setpoint(log, ch)
        changed[1:] |= values[1:] != values[:-1]
    groups: list[tuple[int, int]] = []
    for i in np.flatnonzero(changed):
        if groups and t[i] - t[groups[-1][1]] <= MERGE_S + 1e-9:
            groups[-1] = (groups[-1][0], int(i))
        else:
            groups.append((int(i), int(i)))
    return groups


def steps(log: Table) -> list[tuple[str, float, float, float]]:
    """(channel, t of the change in s, value before, value after; yaw in deg) of every step of the log."""
    t = log["t_s"]
    out = []
    for first, last in change_groups(log):
        for ch in _SP_COLUMN:
            values = _setpoint(log, ch)
            before, after = float(values[first - 1]), float(values[last])
            if abs(after - before) >= MIN_STEP[ch]:
                out.append((ch, float(t[first]), before, after))
    return out


def step_table(log: Table, t: np.ndarray, signals: dict[str, np.ndarray]) -> list[dict[str, float | str]]:
    """Step metrics (flightmetrics.StepResponse fields) of the log's steps, for the given signals (x, y,
    z in m, yaw in deg, sampled at t): the log's own or a simulation's, each up to the next setpoint
    change."""
    marks = [float(log["t_s"][first]) for first, _ in change_groups(log)]
    out = []
    for ch, t0, before, after in steps(log):
        later = [m for m in marks if m > t0 + MERGE_S]
        t1 = later[0] if later else float(t[-1])
        sel = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
        y = signals[ch][sel]
        if ch == "yaw":  # the controller turns the short way round: so do the step and the response
            after = before + wrap_deg(after - before)
            y = before + wrap_deg(y - before)
        if sel.sum() < 2:
            continue
        out.append(asdict(step_response(t[sel], y, before, float(after), ch)))
    return out


def change_times(log: Table) -> list[float]:
    """Times (s) at which a group of setpoint changes starts."""
    return [float(log["t_s"][first]) for first, _ in change_groups(log)]


def segments(log: Table) -> list[tuple[str, float, float]]:
    """(label, t0, t1) of each segment between setpoint changes."""
    t = log["t_s"]
    by_time: dict[float, list[str]] = {}
    for ch, t0, before, after in steps(log):
        by_time.setdefault(t0, []).append(f"{ch} {after - before:+.2f} {_UNIT[ch]}")
    out = []
    edges = [float(t[0]), *change_times(log), float(t[-1])]
    for k in range(len(edges) - 1):
        t0, t1 = edges[k], edges[k + 1]
        if t1 <= t0:
            continue
        label = "opening hover" if k == 0 else "after " + ", ".join(by_time.get(t0, ["a setpoint trim"]))
        out.append((f"{label} ({t0:g}-{t1:g} s)", t0, t1))
    return out


def hover_mask(log: Table) -> np.ndarray:
    """Samples at least HOVER_AFTER_S after the last setpoint change (and after the start)."""
    t = log["t_s"]
    last = np.full(len(t), float(t[0]))
    for t_change in change_times(log):
        last[t >= t_change] = t_change
    return (t - last) >= HOVER_AFTER_S


def windows(log: Table) -> dict[str, tuple[float, float]]:
    """A figure window per channel with a step: around its first step."""
    t_end = float(log["t_s"][-1])
    found = steps(log)
    out: dict[str, tuple[float, float]] = {}
    for ch in STEP_CHANNELS:
        times = [t0 for c, t0, _, _ in found if c == ch]
        if not times:
            continue
        first = times[0]
        until = times[1] + AFTER_S if len(times) > 1 else first + AFTER_S
        out[ch] = (max(0.0, first - BEFORE_S), min(t_end, until, first - BEFORE_S + MAX_WINDOW_S))
    return out
