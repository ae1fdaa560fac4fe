"""The plant FMU's inputs and outputs: the one home of their names, types, units and descriptions.

Everything that names a plant signal derives from ``SIGNALS``: the FMU adapter, the master's interface
check, the SSP writer, the in-process backend and docs/INTERFACE.md. Parameters live in params.py, each
field with its unit, source and description.

Columns: name, causality, FMI type, unit, description. Units are FMI unit names; Integer signals have no unit
attribute in FMI 2.0, so their unit is ``None`` and the description says it. Frames: world NWU, body x
forward / y left / z up, ZYX Euler with pitch positive nose down (right-handed).
"""

from __future__ import annotations

SIGNALS: tuple[tuple[str, str, str, str | None, str], ...] = (
    ("m1", "input", "Integer", None, "motor M1 (front-right, CCW) PWM, counts 0..65535"),
    ("m2", "input", "Integer", None, "motor M2 (rear-right, CW) PWM, counts 0..65535"),
    ("m3", "input", "Integer", None, "motor M3 (rear-left, CCW) PWM, counts 0..65535"),
    ("m4", "input", "Integer", None, "motor M4 (front-left, CW) PWM, counts 0..65535"),
    ("x", "output", "Real", "m", "position north, world NWU"),
    ("y", "output", "Real", "m", "position west, world NWU"),
    ("z", "output", "Real", "m", "height, world NWU"),
    ("vx", "output", "Real", "m/s", "velocity north, world"),
    ("vy", "output", "Real", "m/s", "velocity west, world"),
    ("vz", "output", "Real", "m/s", "velocity up, world"),
    ("qw", "output", "Real", "1", "attitude quaternion w, body to world"),
    ("qx", "output", "Real", "1", "attitude quaternion x"),
    ("qy", "output", "Real", "1", "attitude quaternion y"),
    ("qz", "output", "Real", "1", "attitude quaternion z"),
    ("roll", "output", "Real", "rad", "roll, ZYX Euler"),
    ("pitch", "output", "Real", "rad", "pitch, ZYX Euler, positive nose down"),
    ("yaw", "output", "Real", "rad", "yaw, ZYX Euler"),
    ("p", "output", "Real", "rad/s", "body roll rate"),
    ("q", "output", "Real", "rad/s", "body pitch rate"),
    ("r", "output", "Real", "rad/s", "body yaw rate"),
    ("vbat", "output", "Real", "V", "battery voltage"),
    ("omega1", "output", "Real", "rad/s", "rotor speed M1 (front-right, CCW)"),
    ("omega2", "output", "Real", "rad/s", "rotor speed M2 (rear-right, CW)"),
    ("omega3", "output", "Real", "rad/s", "rotor speed M3 (rear-left, CCW)"),
    ("omega4", "output", "Real", "rad/s", "rotor speed M4 (front-left, CW)"),
)

INPUT_NAMES: tuple[str, ...] = tuple(row[0] for row in SIGNALS if row[1] == "input")
OUTPUT_NAMES: tuple[str, ...] = tuple(row[0] for row in SIGNALS if row[1] == "output")
