"""Crazyflie 2.1 firmware twin: the stock PID stabilizer path, from raw gyro to motor PWM, in Python.

One module per firmware source file (pid.c -> pid.py, filter.c -> filter.py, ...), float32 arithmetic in the
firmware's order of evaluation for releases 2023.11 and 2026.08 (docs/FIRMWARE.md), plus the `seed-simulink`
profile of the paper's Simulink controller (docs/SEED_MODEL.md), which is not the firmware. Imports no FMI
code.
"""

from .commander import Commander
from .commander_types import FullSetpoint
from .params import PARAMETER_NAMES, PARAMETERS, parameter_defaults
from .profiles import PROFILES, PROPELLERS
from .stabilizer import INPUT_NAMES, Stabilizer

__all__ = [
    "Commander",
    "FullSetpoint",
    "INPUT_NAMES",
    "PARAMETERS",
    "PARAMETER_NAMES",
    "PROFILES",
    "PROPELLERS",
    "Stabilizer",
    "parameter_defaults",
]
