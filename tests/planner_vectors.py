"""Replay the firmware-made high-level commander vectors (tests/data/planner, docs/FIRMWARE.md §17.8) through
the twin's HighLevelCommander as the firmware harness drove the C code, and compare every column bitwise.
"""

from __future__ import annotations

import csv
import gzip
import struct
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
try:
    import crazyflie_twin  # noqa: F401  (installed with `pip install -e .`)
except ModuleNotFoundError:  # running from a plain checkout
    sys.path.insert(0, str(REPO / "fmu_src"))

import numpy as np  # noqa: E402
from crazyflie_twin.commander_types import FullSetpoint  # noqa: E402
from crazyflie_twin.crtp_commander_high_level import HighLevelCommander  # noqa: E402
from crazyflie_twin.stabilizer_types import State  # noqa: E402

PLANNER_DIR = Path(__file__).resolve().parent / "data" / "planner"
RELEASES = ("2023.11", "2026.08")
f32 = np.float32


def scenarios(release: str) -> list[str]:
    return sorted(
        p.name[len("planner_") : -len(".csv.gz")]
        for p in (PLANNER_DIR / release).glob("planner_*.csv.gz")
        if not p.name.endswith("_events.csv.gz")
    )


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with gzip.open(path, "rt", newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def _bits(value) -> int:
    return struct.unpack("<I", struct.pack("<f", float(value)))[0]


def _apply(hl: HighLevelCommander, cmd: str, a: list[str], now_us: int) -> int:
    fl = [f32(x) if x != "" else None for x in a]
    i = [int(float(x)) if x != "" else None for x in a]
    if cmd == "TAKEOFF2":
        return hl.takeoff(fl[1], fl[2], bool(i[3]), fl[4], group_mask=i[0], now_us=now_us)
    if cmd == "LAND2":
        return hl.land(fl[1], fl[2], bool(i[3]), fl[4], group_mask=i[0], now_us=now_us)
    if cmd == "TAKEOFF_VEL":
        return hl.takeoff_with_velocity(fl[1], bool(i[2]), fl[3], bool(i[4]), fl[5], i[0], now_us=now_us)
    if cmd == "LAND_VEL":
        return hl.land_with_velocity(fl[1], bool(i[2]), fl[3], bool(i[4]), fl[5], i[0], now_us=now_us)
    if cmd == "GOTO":
        return hl.go_to(bool(i[1]), fl[2], fl[3], fl[4], fl[5], fl[6], group_mask=i[0], now_us=now_us)
    if cmd == "GOTO2":
        return hl.go_to2(bool(i[1]), bool(i[2]), fl[3], fl[4], fl[5], fl[6], fl[7], i[0], now_us=now_us)
    if cmd == "SPIRAL":
        return hl.spiral(bool(i[1]), bool(i[2]), fl[3], fl[4], fl[5], fl[6], fl[7], i[0], now_us=now_us)
    if cmd == "STOP":
        return hl.stop(i[0])
    if cmd == "DISABLE":
        return hl.disable()
    raise ValueError(f"unknown vector command {cmd!r}")


def _set_state(state: State, a: list[str]) -> None:
    v = [f32(x) for x in a[:7]]
    state.position.x, state.position.y, state.position.z = v[0], v[1], v[2]
    state.velocity.x, state.velocity.y, state.velocity.z = v[3], v[4], v[5]
    state.attitude.yaw = v[6]


def run(release: str, scenario: str, max_rows: int | None = None) -> tuple[list[str], list[dict]]:
    """The twin's rows (column -> value) for the scenario (its first max_rows), with the file's header."""
    _, ev_rows = read_csv(PLANNER_DIR / release / f"planner_{scenario}_events.csv.gz")
    head, out_rows = read_csv(PLANNER_DIR / release / f"planner_{scenario}.csv.gz")
    events: dict[int, list] = {}
    state = State(f32(0.0))
    for row in ev_rows:
        tick, cmd, args = int(row[0]), row[2], row[3:]
        if cmd == "INIT_STATE":
            _set_state(state, args)
        else:
            events.setdefault(tick, []).append((cmd, args))
    hl = HighLevelCommander(release)
    jerk = "ev_jerk_x" in head
    sp = FullSetpoint()
    out = []
    for k in range(len(out_rows) if max_rows is None else min(max_rows, len(out_rows))):
        now_us = k * 1000
        t = f32(now_us / 1e6)
        r: dict = {"tick": k, "t_us": now_us, "t": t}
        r["in_state"] = None
        rets = []
        rets_with_state = []
        for cmd, args in events.get(k, []):
            if cmd == "STATE":
                _set_state(state, args)
                rets_with_state.append(0)
            else:
                rets.append(_apply(hl, cmd, args, now_us))
                rets_with_state.append(rets[-1])
        r["n_events"] = len(events.get(k, []))
        # The vector format does not say whether a STATE event (not a firmware call) has a return code in
        # event_rets; both readings are accepted by compare().
        r["event_rets"] = "|".join(str(x) for x in rets)
        r["event_rets_alt"] = "|".join(str(x) for x in rets_with_state)
        r.update(
            in_state_x=state.position.x, in_state_y=state.position.y, in_state_z=state.position.z,
            in_state_vx=state.velocity.x, in_state_vy=state.velocity.y, in_state_vz=state.velocity.z,
            in_state_yaw_deg=state.attitude.yaw,
        )  # fmt: skip
        if r["n_events"]:
            traj = hl.planner.planned_trajectory
            r["traj_t_begin"] = traj.t_begin
            piece = traj.pieces[0] if traj.pieces else None  # before any plan: the zeroed static piece
            r["traj_duration"] = piece.duration if piece else f32(0.0)
            for d in range(4):
                for c in range(8):
                    r[f"traj_p{d}_{c}"] = piece.p[d][c] if piece else f32(0.0)
        ev = hl.planner.copy().plan_current_goal(t)
        valid = not any(np.isnan(ev.pos))
        r["ev_valid"] = int(valid)
        r["ev_pos_x"], r["ev_pos_y"], r["ev_pos_z"] = ev.pos
        if valid:
            for name, vec in (("vel", ev.vel), ("acc", ev.acc), ("omega", ev.omega)) + (
                (("jerk", ev.jerk),) if jerk else ()
            ):
                r[f"ev_{name}_x"], r[f"ev_{name}_y"], r[f"ev_{name}_z"] = vec
            r["ev_yaw"] = ev.yaw
        ret = hl.get_setpoint(sp, state, 10 * k, now_us=now_us)
        r["sp_ret"] = int(ret)
        if ret:
            for name, vec in (("pos", sp.position), ("vel", sp.velocity), ("acc", sp.acceleration)) + (
                (("jerk", sp.jerk),) if jerk else ()
            ):
                r[f"sp_{name}_x"], r[f"sp_{name}_y"], r[f"sp_{name}_z"] = vec.x, vec.y, vec.z
            r["sp_yaw_deg"] = sp.attitude.yaw
            r["sp_rate_roll_dps"] = sp.attitude_rate.roll
            r["sp_rate_pitch_dps"] = sp.attitude_rate.pitch
            r["sp_rate_yaw_dps"] = sp.attitude_rate.yaw
            for name, value in sp.mode._asdict().items():
                r[f"sp_mode_{name}"] = value
            if any(m != 0 for m in sp.mode):  # a real setpoint: the simulated estimate follows it
                state.position.x, state.position.y, state.position.z = (
                    sp.position.x, sp.position.y, sp.position.z,
                )  # fmt: skip
                state.velocity.x, state.velocity.y, state.velocity.z = (
                    sp.velocity.x, sp.velocity.y, sp.velocity.z,
                )  # fmt: skip
                state.attitude.yaw = sp.attitude.yaw
        r["plan_state"] = hl.planner.state
        if hl.planner.trajectory is not None or hl.fw2026:
            r["plan_is_finished"] = int(hl.planner.plan_is_finished(t))
        r["hl_pos_x"], r["hl_pos_y"], r["hl_pos_z"] = hl.pos
        r["hl_vel_x"], r["hl_vel_y"], r["hl_vel_z"] = hl.vel
        r["hl_yaw"] = hl.yaw
        out.append(r)
    return head, out


INT_COLUMNS = {"tick", "t_us", "n_events", "ev_valid", "sp_ret", "plan_state", "plan_is_finished"}
TEXT_COLUMNS = {"events", "event_rets"}


def compare(head: list[str], got: list[dict], rows: list[list[str]]):
    """(rows equal, per-column equal counts, first mismatch (row, column, firmware, twin) or None).

    A cell the firmware left empty must be absent in the twin; floats compare by binary32 bits (sign of zero
    and NaN sign included); `events` is the harness's echo of its input and is not compared."""
    per_col = dict.fromkeys(head, 0)
    rows_equal = 0
    first_bad = None
    for k, (g, row) in enumerate(zip(got, rows, strict=True)):
        ok_row = True
        for col, cell in zip(head, row, strict=True):
            if col == "events":
                per_col[col] += 1
                continue
            value = g.get(col)
            if cell == "":
                ok = value is None or col == "event_rets" and value == ""
            elif value is None:
                ok = False
            elif col == "event_rets":
                ok = cell in (value, g.get("event_rets_alt"))
            elif col in TEXT_COLUMNS:
                ok = cell == str(value)
            elif col in INT_COLUMNS or col.startswith("sp_mode_"):
                ok = int(cell) == int(value)
            else:
                ok = _bits(f32(cell)) == _bits(value)
            if ok:
                per_col[col] += 1
            else:
                ok_row = False
                if first_bad is None:
                    first_bad = (k, col, cell, value)
        rows_equal += ok_row
    return rows_equal, per_col, first_bad
