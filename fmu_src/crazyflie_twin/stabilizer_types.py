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


# The kernels' form of setpoint_t and state_t (docs/ARCHITECTURE.md): the values in one array of the number
# type, the modes (and velocity_body) in one int array.
(
    SP_X, SP_Y, SP_Z, SP_ROLL, SP_PITCH, SP_YAW, SP_RATE_ROLL, SP_RATE_PITCH, SP_RATE_YAW,
    SP_VX, SP_VY, SP_VZ, SP_THRUST,
) = range(13)  # fmt: skip
SP_FIELDS = 13
SP_MODE = 0  # spm[SP_MODE + k]: mode k of (x, y, z, roll, pitch, yaw, quat)
SP_VELOCITY_BODY = 7
SPM_FIELDS = 8
ST_ROLL, ST_PITCH, ST_YAW, ST_X, ST_Y, ST_Z, ST_VX, ST_VY, ST_VZ = range(9)
ST_FIELDS = 9


def pack_setpoint(setpoint, sp, spm) -> None:  # noqa: ANN001 - a Setpoint or commander_types.FullSetpoint
    """setpoint's fields into the kernels' arrays sp (values) and spm (modes)."""
    pos, att, rate, vel = setpoint.position, setpoint.attitude, setpoint.attitude_rate, setpoint.velocity
    sp[SP_X], sp[SP_Y], sp[SP_Z] = pos.x, pos.y, pos.z
    sp[SP_ROLL], sp[SP_PITCH], sp[SP_YAW] = att.roll, att.pitch, att.yaw
    sp[SP_RATE_ROLL], sp[SP_RATE_PITCH], sp[SP_RATE_YAW] = rate.roll, rate.pitch, rate.yaw
    sp[SP_VX], sp[SP_VY], sp[SP_VZ] = vel.x, vel.y, vel.z
    sp[SP_THRUST] = setpoint.thrust
    spm[:7] = setpoint.mode
    spm[SP_VELOCITY_BODY] = 1 if setpoint.velocity_body else 0


def pack_state(state, st) -> None:  # noqa: ANN001 - a State
    att, pos, vel = state.attitude, state.position, state.velocity
    st[ST_ROLL], st[ST_PITCH], st[ST_YAW] = att.roll, att.pitch, att.yaw
    st[ST_X], st[ST_Y], st[ST_Z] = pos.x, pos.y, pos.z
    st[ST_VX], st[ST_VY], st[ST_VZ] = vel.x, vel.y, vel.z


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
