"""The controller FMU's inputs and outputs: the one home of their names, types, units and descriptions.

Everything that names a controller signal derives from ``SIGNALS``: the FMU adapter, the master's interface
check, the SSP writer, the in-process backend and docs/INTERFACE.md. Firmware parameters live in params.py.

Columns: name, causality, FMI type, unit, description. Units are FMI unit names; Integer and Boolean signals
have no unit attribute in FMI 2.0, so their unit is ``None`` and the description says it. The pose and rate
inputs are SI and right-handed (pitch positive nose down); the diagnostic outputs are in firmware units.
"""

from __future__ import annotations

SIGNALS: tuple[tuple[str, str, str, str | None, str], ...] = (
    ("sp_active", "input", "Boolean", None,
     "true: absolute position setpoint; false: the commander's null setpoint (motors off)"),
    ("x_sp", "input", "Real", "m", "position setpoint x (north), absolute position mode"),
    ("y_sp", "input", "Real", "m", "position setpoint y (west)"),
    ("z_sp", "input", "Real", "m", "position setpoint z (up)"),
    ("yaw_sp", "input", "Real", "rad", "yaw setpoint, absolute"),
    ("x", "input", "Real", "m", "estimated position x, world NWU"),
    ("y", "input", "Real", "m", "estimated position y, world NWU"),
    ("z", "input", "Real", "m", "estimated position z, world NWU"),
    ("vx", "input", "Real", "m/s", "estimated velocity x, world frame"),
    ("vy", "input", "Real", "m/s", "estimated velocity y, world frame"),
    ("vz", "input", "Real", "m/s", "estimated velocity z, world frame"),
    ("roll", "input", "Real", "rad", "estimated roll, ZYX, right-handed"),
    ("pitch", "input", "Real", "rad", "estimated pitch, ZYX, right-handed (positive nose down)"),
    ("yaw", "input", "Real", "rad", "estimated yaw, ZYX, right-handed"),
    ("p", "input", "Real", "rad/s",
     "raw gyro body rate about x; the twin applies the firmware's gyro filter"),
    ("q", "input", "Real", "rad/s", "raw gyro body rate about y"),
    ("r", "input", "Real", "rad/s", "raw gyro body rate about z"),
    ("vbat", "input", "Real", "V", "battery voltage as the firmware measures it"),
    ("m1", "output", "Integer", None,
     "motor M1 (front-right) PWM as the motor.m1 log shows it, counts 0..65535"),
    ("m2", "output", "Integer", None, "motor M2 (rear-right) PWM, counts 0..65535"),
    ("m3", "output", "Integer", None, "motor M3 (rear-left) PWM, counts 0..65535"),
    ("m4", "output", "Integer", None, "motor M4 (front-left) PWM, counts 0..65535"),
    ("cmd_roll", "output", "Integer", None, "control.roll, int16 PWM-difference counts"),
    ("cmd_pitch", "output", "Integer", None,
     "control.pitch, int16 PWM-difference counts (legacy pitch sign)"),
    ("cmd_yaw", "output", "Integer", None,
     "control.yaw, int16 PWM-difference counts (already negated by the controller)"),
    ("cmd_thrust", "output", "Real", "1",
     "control.thrust, thrust command in PWM counts (not the lagging controller.cmd_thrust log)"),
    ("rate_sp_roll", "output", "Real", "deg/s", "firmware roll-rate setpoint (diagnostic, firmware units)"),
    ("rate_sp_pitch", "output", "Real", "deg/s",
     "firmware pitch-rate setpoint (diagnostic, firmware units, legacy sign: nose up > 0)"),
    ("rate_sp_yaw", "output", "Real", "deg/s", "firmware yaw-rate setpoint (diagnostic, firmware units)"),
    ("att_sp_roll", "output", "Real", "deg", "firmware roll setpoint (diagnostic, firmware units)"),
    ("att_sp_pitch", "output", "Real", "deg",
     "firmware pitch setpoint (diagnostic, firmware units, legacy sign: nose up > 0)"),
    ("att_sp_yaw", "output", "Real", "deg", "firmware yaw setpoint (diagnostic, firmware units)"),
)  # fmt: skip

INPUT_NAMES: tuple[str, ...] = tuple(row[0] for row in SIGNALS if row[1] == "input")
OUTPUT_NAMES: tuple[str, ...] = tuple(row[0] for row in SIGNALS if row[1] == "output")
SETPOINT_NAMES: tuple[str, ...] = ("sp_active", "x_sp", "y_sp", "z_sp", "yaw_sp")
