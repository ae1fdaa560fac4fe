"""The commander's full setpoint_t (src/modules/interface/stabilizer_types.h), as the commanders build it.

`FullSetpoint` has every field the commanders write (timestamp, attitude, attitude rate, quaternion, thrust,
position, velocity, acceleration, jerk, velocity_body, mode) in the release's number type. It is a drop-in
for the controller's `Setpoint` (stabilizer_types.py): the controller reads the same attributes. `mode` is a
`Mode` named tuple (x, y, z, roll, pitch, yaw, quat), so that comparing modes is the firmware's byte-wise
compare; change one field with `sp.mode = sp.mode._replace(z=MODE_ABS)`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .stabilizer_types import MODE_ABS, MODE_DISABLE, MODE_VELOCITY, Attitude, Vector3

__all__ = ["FullSetpoint", "Mode", "MODE_DISABLE", "MODE_ABS", "MODE_VELOCITY", "Quaternion", "MODE_NULL"]


class Mode(NamedTuple):
    """setpoint_mode_t: one stab_mode_t per axis."""

    x: int = MODE_DISABLE
    y: int = MODE_DISABLE
    z: int = MODE_DISABLE
    roll: int = MODE_DISABLE
    pitch: int = MODE_DISABLE
    yaw: int = MODE_DISABLE
    quat: int = MODE_DISABLE


MODE_NULL = Mode()


class Quaternion:
    __slots__ = ("x", "y", "z", "w")

    def __init__(self, zero) -> None:
        self.x = self.y = self.z = self.w = zero


class FullSetpoint:
    """setpoint_t. Units: attitude deg, attitude_rate deg/s, thrust PWM counts (0..65535), position m,
    velocity m/s, acceleration m/s^2, jerk m/s^3; timestamp in ms (the FreeRTOS tick)."""

    __slots__ = (
        "timestamp",
        "attitude",
        "attitude_rate",
        "attitude_quaternion",
        "thrust",
        "position",
        "velocity",
        "acceleration",
        "jerk",
        "velocity_body",
        "mode",
    )

    def __init__(self, num: type = np.float32) -> None:
        zero = num(0.0)
        self.timestamp = 0
        self.attitude = Attitude(zero)
        self.attitude_rate = Attitude(zero)
        self.attitude_quaternion = Quaternion(zero)
        self.thrust = zero
        self.position = Vector3(zero)
        self.velocity = Vector3(zero)
        self.acceleration = Vector3(zero)
        self.jerk = Vector3(zero)
        self.velocity_body = False
        self.mode = MODE_NULL

    def copy(self) -> FullSetpoint:
        out = FullSetpoint.__new__(FullSetpoint)
        out.timestamp = self.timestamp
        out.thrust = self.thrust
        out.velocity_body = self.velocity_body
        out.mode = self.mode
        for name in ("attitude", "attitude_rate"):
            src = getattr(self, name)
            dst = Attitude(src.roll)
            dst.pitch, dst.yaw = src.pitch, src.yaw
            setattr(out, name, dst)
        q = Quaternion(self.attitude_quaternion.x)
        q.y, q.z, q.w = self.attitude_quaternion.y, self.attitude_quaternion.z, self.attitude_quaternion.w
        out.attitude_quaternion = q
        for name in ("position", "velocity", "acceleration", "jerk"):
            src = getattr(self, name)
            dst = Vector3(src.x)
            dst.y, dst.z = src.y, src.z
            setattr(out, name, dst)
        return out

    def __repr__(self) -> str:
        p, v, a = self.position, self.velocity, self.attitude
        return (
            f"FullSetpoint(t={self.timestamp} ms, mode={tuple(self.mode)}, pos=({p.x}, {p.y}, {p.z}), "
            f"vel=({v.x}, {v.y}, {v.z}), att=({a.roll}, {a.pitch}, {a.yaw}), thrust={self.thrust})"
        )
