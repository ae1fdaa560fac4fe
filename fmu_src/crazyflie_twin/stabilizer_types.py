"""The four structs that cross the stabilizer's blocks (src/modules/interface/stabilizer_types.h).

Only the fields on the PID path are kept: setpoint_t (modes, position, attitude, rates, velocity, thrust),
state_t (attitude in deg with the legacy pitch sign, position, velocity), sensorData_t (filtered gyro, deg/s)
and control_t (int16 roll/pitch/yaw, float thrust). Units and conventions: docs/FIRMWARE.md §2.
"""

from __future__ import annotations

# stab_mode_t
MODE_DISABLE = 0
MODE_ABS = 1
MODE_VELOCITY = 2

# setpoint.mode as a tuple (x, y, z, roll, pitch, yaw, quat): the byte-wise compare of 2026.08 is a tuple
# compare.
MODES_NULL = (MODE_DISABLE,) * 7
MODES_POSITION = (MODE_ABS, MODE_ABS, MODE_ABS, MODE_DISABLE, MODE_DISABLE, MODE_ABS, MODE_DISABLE)


class Attitude:
    """attitude_t: roll, pitch, yaw (deg or deg/s depending on use)."""

    __slots__ = ("roll", "pitch", "yaw")

    def __init__(self, zero) -> None:
        self.roll = zero
        self.pitch = zero
        self.yaw = zero


class Vector3:
    __slots__ = ("x", "y", "z")

    def __init__(self, zero) -> None:
        self.x = zero
        self.y = zero
        self.z = zero


class Setpoint:
    """setpoint_t. `mode` is the 7-field mode struct as a tuple (see MODES_POSITION)."""

    __slots__ = ("mode", "position", "attitude", "attitude_rate", "velocity", "thrust", "velocity_body")

    def __init__(self, zero) -> None:
        self.mode = MODES_NULL
        self.position = Vector3(zero)
        self.attitude = Attitude(zero)
        self.attitude_rate = Attitude(zero)
        self.velocity = Vector3(zero)
        self.thrust = zero
        self.velocity_body = False


class State:
    """state_t: attitude (deg, legacy pitch sign), position (m) and velocity (m/s) in the world frame."""

    __slots__ = ("attitude", "position", "velocity")

    def __init__(self, zero) -> None:
        self.attitude = Attitude(zero)
        self.position = Vector3(zero)
        self.velocity = Vector3(zero)


class SensorData:
    """sensorData_t: the filtered gyro in deg/s (only what the PID path reads)."""

    __slots__ = ("gyro",)

    def __init__(self, zero) -> None:
        self.gyro = Vector3(zero)


class Control:
    """control_t in controlModeLegacy: int16 roll, pitch, yaw ("PWM difference" counts) and float thrust."""

    __slots__ = ("roll", "pitch", "yaw", "thrust")

    def __init__(self, zero) -> None:
        self.roll = 0
        self.pitch = 0
        self.yaw = 0
        self.thrust = zero
