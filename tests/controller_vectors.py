"""Read the firmware-made controller vectors (tests/data/controllers, docs/FIRMWARE.md §19) into the arrays
the kernel-form controllers take, and replay them through a controller as the firmware harness drove the C
code: one call per 1 kHz tick, stabilizerStep = tick, control_t persistent between ticks.
"""

from __future__ import annotations

import csv
import gzip
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

REPO = Path(__file__).resolve().parents[1]
try:
    import crazyflie_twin  # noqa: F401  (installed with `pip install -e .`)
except ModuleNotFoundError:  # running from a plain checkout
    sys.path.insert(0, str(REPO / "fmu_src"))

import numpy as np  # noqa: E402
from crazyflie_twin import controller_arrays as ca  # noqa: E402

CONTROLLER_DIR = Path(__file__).resolve().parent / "data" / "controllers"
RELEASES = ("2023.11", "2026.08")
SCENARIOS = ("C01_hover_disturbed", "C02_goto_tracking")

# inputs file column -> setpoint / state / sensor index
_SP_COLUMNS = {
    "sp_x": ca.SP_X, "sp_y": ca.SP_Y, "sp_z": ca.SP_Z,
    "sp_vx": ca.SP_VX, "sp_vy": ca.SP_VY, "sp_vz": ca.SP_VZ,
    "sp_ax": ca.SP_AX, "sp_ay": ca.SP_AY, "sp_az": ca.SP_AZ,
    "sp_yaw_deg": ca.SP_YAW, "sp_roll_deg": ca.SP_ROLL, "sp_pitch_deg": ca.SP_PITCH,
    "sp_rate_roll_dps": ca.SP_RATE_ROLL, "sp_rate_pitch_dps": ca.SP_RATE_PITCH,
    "sp_rate_yaw_dps": ca.SP_RATE_YAW,
    "sp_thrust": ca.SP_THRUST,
}  # fmt: skip
_MODE_COLUMNS = (
    "sp_mode_x",
    "sp_mode_y",
    "sp_mode_z",
    "sp_mode_roll",
    "sp_mode_pitch",
    "sp_mode_yaw",
    "sp_mode_quat",
)
_ST_COLUMNS = {
    "st_x": ca.ST_X, "st_y": ca.ST_Y, "st_z": ca.ST_Z,
    "st_vx": ca.ST_VX, "st_vy": ca.ST_VY, "st_vz": ca.ST_VZ,
    "st_qx": ca.ST_QX, "st_qy": ca.ST_QY, "st_qz": ca.ST_QZ, "st_qw": ca.ST_QW,
    "st_roll_deg": ca.ST_ROLL, "st_pitch_deg": ca.ST_PITCH, "st_yaw_deg": ca.ST_YAW,
}  # fmt: skip
_SE_COLUMNS = {
    "gyro_x_dps": ca.SE_GYRO_X, "gyro_y_dps": ca.SE_GYRO_Y, "gyro_z_dps": ca.SE_GYRO_Z,
    "acc_x_g": ca.SE_ACC_X, "acc_y_g": ca.SE_ACC_Y, "acc_z_g": ca.SE_ACC_Z,
}  # fmt: skip

# output columns that are C floats (the rest are ints: tick, controlMode, the int16 roll/pitch/yaw)
INT_COLUMNS = ("tick", "controlMode", "roll", "pitch", "yaw")
# output column -> control_t index
CONTROL_COLUMNS = {
    "controlMode": ca.CTRL_MODE,
    "thrust": ca.CTRL_THRUST,
    "roll": ca.CTRL_ROLL,
    "pitch": ca.CTRL_PITCH,
    "yaw": ca.CTRL_YAW,
    "thrustSi": ca.CTRL_THRUST_SI,
    "torqueX": ca.CTRL_TORQUE_X,
    "torqueY": ca.CTRL_TORQUE_Y,
    "torqueZ": ca.CTRL_TORQUE_Z,
}


class Inputs(NamedTuple):
    """One row per tick: setpoint (N, 20) float32, modes (N, 7) int32, state (N, 13), sensors (N, 6)."""

    setpoint: np.ndarray
    modes: np.ndarray
    state: np.ndarray
    sensors: np.ndarray


def f32_cell(cell: str) -> np.float32:
    """A `%.9g` cell as the exact float32 (glibc writes NaN as `nan` / `-nan`, the sign kept)."""
    if cell in ("nan", "-nan"):
        bits = 0xFFC00000 if cell == "-nan" else 0x7FC00000
        return np.array([bits], dtype=np.uint32).view(np.float32)[0]
    return np.float32(cell)


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with gzip.open(path, "rt", newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def read_inputs(release: str, scenario: str) -> Inputs:
    header, rows = read_csv(CONTROLLER_DIR / release / f"ctrl_{scenario}_inputs.csv.gz")
    col = {name: i for i, name in enumerate(header)}
    n = len(rows)
    sp = np.zeros((n, ca.SETPOINT_FIELDS), dtype=np.float32)
    modes = np.zeros((n, ca.MODE_FIELDS), dtype=np.int32)
    st = np.zeros((n, ca.STATE_FIELDS), dtype=np.float32)
    se = np.zeros((n, ca.SENSOR_FIELDS), dtype=np.float32)
    for k, row in enumerate(rows):
        if int(row[col["tick"]]) != k:
            raise ValueError(f"{scenario}: row {k} is tick {row[col['tick']]}")
        for name, i in _SP_COLUMNS.items():
            sp[k, i] = f32_cell(row[col[name]])
        for i, name in enumerate(_MODE_COLUMNS):
            modes[k, i] = int(row[col[name]])
        for name, i in _ST_COLUMNS.items():
            st[k, i] = f32_cell(row[col[name]])
        for name, i in _SE_COLUMNS.items():
            se[k, i] = f32_cell(row[col[name]])
    return Inputs(sp, modes, st, se)


def read_outputs(release: str, scenario: str, controller: str) -> dict[str, np.ndarray]:
    """column -> values of the controller's output file (int64 for INT_COLUMNS, float32 otherwise)."""
    header, rows = read_csv(CONTROLLER_DIR / release / f"ctrl_{scenario}_{controller}.csv.gz")
    out = {}
    for j, name in enumerate(header):
        if name in INT_COLUMNS:
            out[name] = np.array([int(r[j]) for r in rows], dtype=np.int64)
        else:
            out[name] = np.array([f32_cell(r[j]) for r in rows], dtype=np.float32)
    return out


def replay(
    kernel: Callable,
    variant: int,
    state: np.ndarray,
    gains: np.ndarray,
    inputs: Inputs,
    members: dict[str, int],
) -> dict[str, np.ndarray]:
    """Call kernel(variant, state, gains, control, sp, modes, st, sens, tick) for every tick; return the
    control_t members and the state members named in `members` after each call (float32 arrays)."""
    n = inputs.setpoint.shape[0]
    control = ca.make_control()
    got = {name: np.zeros(n, dtype=np.float32) for name in (*CONTROL_COLUMNS, *members)}
    with np.errstate(all="ignore"):
        for k in range(n):
            kernel(variant, state, gains, control, inputs.setpoint[k], inputs.modes[k], inputs.state[k],
                   inputs.sensors[k], k)  # fmt: skip
            for name, i in CONTROL_COLUMNS.items():
                got[name][k] = control[i]
            for name, i in members.items():
                got[name][k] = state[i]
    return got


def mismatches(expected: dict[str, np.ndarray], got: dict[str, np.ndarray]) -> list[str]:
    """The columns of `expected` (other than tick) whose values differ from `got`, bit for bit (NaN == NaN
    only with the same bits), each with its first differing tick."""
    out = []
    for name, want in expected.items():
        if name == "tick":
            continue
        have = got[name]
        if name in INT_COLUMNS:  # int16 / enum values, held exactly in the float32 control array
            bad = np.flatnonzero(have.astype(np.float64) != want)
        else:
            bad = np.flatnonzero(have.view(np.uint32) != want.view(np.uint32))
        if bad.size:
            k = int(bad[0])
            out.append(f"{name}: {bad.size} ticks differ, first at tick {k}: {have[k]!r} != {want[k]!r}")
    return out
