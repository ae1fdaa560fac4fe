"""The parameter and log tables of a served vehicle: firmware group.name, C type, and where the value lives.

Names, C types and flags are the firmware's (the PARAM_ADD / LOG_ADD lines of the release's sources:
attitude_pid_controller.c, position_controller_pid.c, stabilizer.c, controller_pid.c, motors.c,
pm_stm32f4.c, commander.c, estimator_kalman.c, crtp_commander_rpyt.c). Every tunable parameter of the twin
(crazyflie_twin.params) is served with its firmware type; a few parameters that scripts commonly set and the
twin does not model are accepted and stored, with a console note; the log table holds what the twin and the
plant compute. Release differences: motor.m1..m4 are uint32 in 2023.11 and uint16 from 2024.10 on.

Type codes are the ones the TOC carries (param.h, log.h): parameters 0x08 uint8, 0x09 uint16, 0x0A uint32,
0x00 int8, 0x01 int16, 0x02 int32, 0x06 float, with flags 0x10 extended (persistent), 0x20 core, 0x40 read
only; log variables 1 uint8, 2 uint16, 3 uint32, 4 int8, 5 int16, 6 int32, 7 float, 8 FP16.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

PARAM_TYPES = {"uint8": 0x08, "uint16": 0x09, "uint32": 0x0A, "int8": 0x00, "int16": 0x01, "int32": 0x02,
               "float": 0x06}  # fmt: skip
PARAM_EXTENDED, PARAM_CORE, PARAM_RONLY = 0x10, 0x20, 0x40
LOG_TYPES = {"uint8": 1, "uint16": 2, "uint32": 3, "int8": 4, "int16": 5, "int32": 6, "float": 7, "FP16": 8}
STRUCT = {"uint8": "<B", "uint16": "<H", "uint32": "<I", "int8": "<b", "int16": "<h", "int32": "<i",
          "float": "<f", "FP16": "<e"}  # fmt: skip
LOG_STRUCT = {code: STRUCT[name] for name, code in LOG_TYPES.items()}
PARAM_STRUCT = {code: STRUCT[name] for name, code in PARAM_TYPES.items()}

RAD2DEG = 180.0 / math.pi
G = 9.81  # the accelerometer's unit, g (the plant's gravity)


@dataclass(frozen=True)
class ParamEntry:
    group: str
    name: str
    ctype: str
    default: float
    persistent: bool = False
    core: bool = False
    readonly: bool = False
    twin: bool = False  # a tunable parameter of the twin: a write changes the flight
    note: str = ""  # for a stored, not modelled parameter: what the console says when it is written

    @property
    def full_name(self) -> str:
        return f"{self.group}.{self.name}"

    @property
    def type_byte(self) -> int:
        flags = (PARAM_EXTENDED if self.persistent else 0) | (PARAM_CORE if self.core else 0)
        flags |= PARAM_RONLY if self.readonly else 0
        return PARAM_TYPES[self.ctype] | flags


@dataclass(frozen=True)
class LogEntry:
    group: str
    name: str
    ctype: str
    get: Callable[[Any], float]  # value from a Vehicle

    @property
    def full_name(self) -> str:
        return f"{self.group}.{self.name}"

    @property
    def type_code(self) -> int:
        return LOG_TYPES[self.ctype]


# Parameters scripts set that the twin does not model: accepted and stored, the console says so.
_NO_ESTIMATOR = "the twin flies on the true state (no estimator): accepted, no effect"
_NOT_MODELLED: tuple[ParamEntry, ...] = (
    ParamEntry("stabilizer", "estimator", "uint8", 0, core=True, note=_NO_ESTIMATOR),
    ParamEntry("stabilizer", "controller", "uint8", 0, core=True,
               note="the twin flies the PID controller (0 auto and 1 PID are the same here)"),
    ParamEntry("kalman", "resetEstimation", "uint8", 0, core=True, note=_NO_ESTIMATOR),
    ParamEntry("commander", "enHighLevel", "uint8", 0, core=True,
               note="the high-level commander is always available here: accepted"),
    ParamEntry("flightmode", "althold", "uint8", 0, core=True, note="RPYT assist modes are not modelled"),
    ParamEntry("flightmode", "poshold", "uint8", 0, core=True, note="RPYT assist modes are not modelled"),
    ParamEntry("flightmode", "posSet", "uint8", 0, core=True, note="RPYT assist modes are not modelled"),
    ParamEntry("motorPowerSet", "enable", "uint8", 0, core=True, note="direct motor power is not modelled"),
    ParamEntry("pm", "lowVoltage", "float", 3.2, persistent=True, core=True,
               note="pm.state uses it; the twin has no low-battery behaviour"),
    ParamEntry("pm", "criticalLowVoltage", "float", 3.0, persistent=True, core=True,
               note="stored; the twin has no low-battery behaviour"),
    # deck drivers: PARAM_ADD_CORE(PARAM_UINT8 | PARAM_RONLY, bc<Deck>, &isInit), 0 when the deck is absent.
    # No deck is modelled; these are the decks whose flag the Crazyflie client reads when it connects (a
    # missing one raises inside its callbacks and stalls cflib's parameter reads)
    *(ParamEntry("deck", name, "uint8", 0, core=True, readonly=True)
      for name in ("bcAI", "bcColorLedBot", "bcColorLedTop", "bcFlow", "bcFlow2", "bcLedRing",
                   "bcLighthouse4", "bcLoco", "bcMultiranger", "bcUSD", "bcZRanger", "bcZRanger2")),
)  # fmt: skip


def param_table(release: str) -> tuple[ParamEntry, ...]:
    """Every served parameter: the twin's tunables (firmware groups, all PARAM_PERSISTENT in both
    releases), then the accepted ones, in TOC order."""
    from crazyflie_twin.params import PARAMETERS, parameter_defaults

    defaults = parameter_defaults(release)
    twin = tuple(
        ParamEntry(
            *spec.name.split("."),
            "uint16" if spec.is_uint16 else "float",
            defaults[spec.name],
            persistent=True,
            twin=True,
        )  # fmt: skip
        for spec in PARAMETERS.values()
    )
    return twin + _NOT_MODELLED


def _f(x: float) -> float:
    return float(x)


def log_table(release: str) -> tuple[LogEntry, ...]:
    """Every served log variable, in TOC order. Attitudes are the firmware's state: degrees with the legacy
    pitch sign (docs/FIRMWARE.md §2); the values are those the controller read at the last tick."""
    motor_type = "uint32" if release == "2023.11" else "uint16"

    def c(name: str) -> Callable[[Any], float]:
        return lambda v: getattr(v.controller, name)

    entries = [
        LogEntry("stateEstimate", "x", "float", c("x")),
        LogEntry("stateEstimate", "y", "float", c("y")),
        LogEntry("stateEstimate", "z", "float", c("z")),
        LogEntry("stateEstimate", "vx", "float", c("vx")),
        LogEntry("stateEstimate", "vy", "float", c("vy")),
        LogEntry("stateEstimate", "vz", "float", c("vz")),
        LogEntry("stateEstimate", "roll", "float", lambda v: v.controller.roll * RAD2DEG),
        LogEntry("stateEstimate", "pitch", "float", lambda v: -(v.controller.pitch * RAD2DEG)),
        LogEntry("stateEstimate", "yaw", "float", lambda v: v.controller.yaw * RAD2DEG),
        LogEntry("stateEstimate", "qx", "float", lambda v: v.plant.qx),
        LogEntry("stateEstimate", "qy", "float", lambda v: v.plant.qy),
        LogEntry("stateEstimate", "qz", "float", lambda v: v.plant.qz),
        LogEntry("stateEstimate", "qw", "float", lambda v: v.plant.qw),
        LogEntry("stabilizer", "roll", "float", lambda v: v.controller.roll * RAD2DEG),
        LogEntry("stabilizer", "pitch", "float", lambda v: -(v.controller.pitch * RAD2DEG)),
        LogEntry("stabilizer", "yaw", "float", lambda v: v.controller.yaw * RAD2DEG),
        LogEntry("stabilizer", "thrust", "float", lambda v: v.controller.cmd_thrust),
        LogEntry("ctrltarget", "x", "float", lambda v: v.target.position.x),
        LogEntry("ctrltarget", "y", "float", lambda v: v.target.position.y),
        LogEntry("ctrltarget", "z", "float", lambda v: v.target.position.z),
        LogEntry("ctrltarget", "vx", "float", lambda v: v.target.velocity.x),
        LogEntry("ctrltarget", "vy", "float", lambda v: v.target.velocity.y),
        LogEntry("ctrltarget", "vz", "float", lambda v: v.target.velocity.z),
        LogEntry("ctrltarget", "roll", "float", lambda v: v.target.attitude.roll),
        LogEntry("ctrltarget", "pitch", "float", lambda v: v.target.attitude.pitch),
        # the firmware logs the yaw-rate setpoint under ctrltarget.yaw (stabilizer.c)
        LogEntry("ctrltarget", "yaw", "float", lambda v: v.target.attitude_rate.yaw),
        LogEntry("ctrltarget", "thrust", "float", lambda v: v.target.thrust),
        LogEntry("controller", "cmd_thrust", "float", c("log_cmd_thrust")),
        LogEntry("controller", "actuatorThrust", "float", c("actuator_thrust")),
        LogEntry("controller", "roll", "float", c("att_sp_roll")),
        LogEntry("controller", "pitch", "float", c("att_sp_pitch")),
        LogEntry("controller", "yaw", "float", c("att_sp_yaw")),
        LogEntry("controller", "rollRate", "float", c("rate_sp_roll")),
        LogEntry("controller", "pitchRate", "float", c("rate_sp_pitch")),
        LogEntry("controller", "yawRate", "float", c("rate_sp_yaw")),
        LogEntry("controller", "ctr_yaw", "int16", c("cmd_yaw")),
        LogEntry("gyro", "x", "float", c("gyro_x")),
        LogEntry("gyro", "y", "float", c("gyro_y")),
        LogEntry("gyro", "z", "float", c("gyro_z")),
        LogEntry("acc", "x", "float", lambda v: v.acc_body[0]),
        LogEntry("acc", "y", "float", lambda v: v.acc_body[1]),
        LogEntry("acc", "z", "float", lambda v: v.acc_body[2]),
        LogEntry("motor", "m1", motor_type, c("m1")),
        LogEntry("motor", "m2", motor_type, c("m2")),
        LogEntry("motor", "m3", motor_type, c("m3")),
        LogEntry("motor", "m4", motor_type, c("m4")),
        LogEntry("pm", "vbat", "float", lambda v: v.plant.vbat),
        LogEntry("pm", "state", "int8", lambda v: v.pm_state),
        LogEntry("supervisor", "info", "uint16", lambda v: v.supervisor_bits()),
    ]
    return tuple(entries)


def toc_crc(entries: list[tuple[int, str, str]]) -> int:
    """The TOC's fingerprint, chained as paramLogicInit/logInit chain theirs: crc32 over (previous crc,
    type byte, name) for each group marker and each variable, so that any change of the table changes the CRC
    (clients cache TOCs by it)."""
    import zlib

    crc = 0
    group = None
    for type_byte, grp, name in entries:
        if grp != group:
            crc = zlib.crc32(struct.pack("<IB", crc, 0x81) + grp.encode())
            group = grp
        crc = zlib.crc32(struct.pack("<IB", crc, type_byte) + name.encode())
    return crc


def clamp_to_type(ctype: str, value: float) -> float | int:
    """A value as the C variable of that type holds it (integers wrap as a memcpy of their low bytes)."""
    if ctype in ("float", "FP16"):
        return float(value)
    if not math.isfinite(value):
        return 0
    size = struct.calcsize(STRUCT[ctype])
    raw = int(value) & ((1 << (8 * size)) - 1)
    if ctype.startswith("int") and raw >= 1 << (8 * size - 1):
        raw -= 1 << (8 * size)
    return raw
