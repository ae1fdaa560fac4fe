"""The legacy roll/pitch/yaw-rate/thrust setpoint (src/modules/src/crtp_commander_rpyt.c).

The decoder writes into the CRTP commander's one static setpoint (shared with the generic decoders, which zero
it first), so fields it does not write keep their previous value. Thrust stays locked (0) after the commander
has been idle at priority DISABLE until a packet with thrust 0 arrives; below 1000 counts it is 0, above
60000 it is capped. The flightmode parameters select angle or rate for roll and pitch (angle by default), yaw
rate (default) or angle, and the assisted modes. docs/FIRMWARE.md §17.6.
"""

from __future__ import annotations

import math

import numpy as np

from .commander_types import FullSetpoint
from .libm import cosf, sinf
from .stabilizer_types import MODE_ABS, MODE_DISABLE, MODE_VELOCITY

f32 = np.float32
MIN_THRUST = 1000
MAX_THRUST = 60000
RATE, ANGLE = 0, 1
CAREFREE, PLUSMODE, XMODE = 0, 1, 2


class RpytDecoder:
    """The module's statics: the flightmode parameters, thrustLocked and the assist-mode latch."""

    def __init__(self) -> None:
        self.stab_mode_roll = ANGLE
        self.stab_mode_pitch = ANGLE
        self.stab_mode_yaw = RATE
        self.yaw_mode = XMODE
        self.alt_hold = False
        self.pos_hold = False
        self.pos_set = False
        self.thrust_locked = True
        self.mode_set = False
        # set when alt-hold starts: the firmware resets the position PIDs (to 0) and filters at that moment;
        # the stabilizer does it before its next controller call
        self.position_reset_requested = False

    def decode(self, sp: FullSetpoint, roll, pitch, yaw, thrust: int, priority_disabled: bool) -> None:
        """crtpCommanderRpytDecodeSetpoint into `sp` (the persistent CRTP setpoint)."""
        roll, pitch, yaw = f32(roll), f32(pitch), f32(yaw)
        raw = int(thrust) & 0xFFFF
        zero = f32(0.0)
        if priority_disabled:
            self.thrust_locked = True
        if raw == 0:
            self.thrust_locked = False
        sp.thrust = zero if (self.thrust_locked or raw < MIN_THRUST) else f32(min(raw, MAX_THRUST))
        m = sp.mode
        if self.alt_hold:
            if not self.mode_set:
                self.mode_set = True
                self.position_reset_requested = True
            sp.thrust = zero
            m = m._replace(z=MODE_VELOCITY)
            sp.velocity.z = (f32(raw) - f32(32767.0)) / f32(32767.0)
        else:
            m = m._replace(z=MODE_DISABLE)
            self.mode_set = False
        if self.pos_hold:
            m = m._replace(x=MODE_VELOCITY, y=MODE_VELOCITY, roll=MODE_DISABLE, pitch=MODE_DISABLE)
            sp.velocity.x = pitch / f32(30.0)
            sp.velocity.y = roll / f32(30.0)
            sp.attitude.roll = sp.attitude.pitch = zero
        elif self.pos_set and raw != 0:
            m = m._replace(
                x=MODE_ABS, y=MODE_ABS, z=MODE_ABS, roll=MODE_DISABLE, pitch=MODE_DISABLE, yaw=MODE_ABS
            )
            sp.position.x, sp.position.y = -pitch, roll
            sp.position.z = f32(raw) / f32(1000.0)
            sp.attitude.roll = sp.attitude.pitch = zero
            sp.attitude.yaw = yaw
            sp.thrust = zero
        else:
            m = m._replace(x=MODE_DISABLE, y=MODE_DISABLE)
            if self.stab_mode_roll == RATE:
                m = m._replace(roll=MODE_VELOCITY)
                sp.attitude_rate.roll, sp.attitude.roll = roll, zero
            else:
                m = m._replace(roll=MODE_ABS)
                sp.attitude_rate.roll, sp.attitude.roll = zero, roll
            if self.stab_mode_pitch == RATE:
                m = m._replace(pitch=MODE_VELOCITY)
                sp.attitude_rate.pitch, sp.attitude.pitch = pitch, zero
            else:
                m = m._replace(pitch=MODE_ABS)
                sp.attitude_rate.pitch, sp.attitude.pitch = zero, pitch
            sp.velocity.x = sp.velocity.y = zero
        if not self.pos_set:
            if self.stab_mode_yaw == RATE:
                sp.attitude_rate.yaw = -yaw  # the legacy rate input is inverted
                if self.yaw_mode == CAREFREE:
                    raise ValueError(
                        "flightmode.yawMode carefree: the firmware ASSERTs (not implemented there)"
                    )
                if self.yaw_mode == PLUSMODE:
                    a = f32(45 * math.pi / 180)  # double expression converted to float for cosf/sinf
                    c, s = f32(cosf(a)), f32(sinf(a))
                    r0, p0 = sp.attitude.roll, sp.attitude.pitch
                    sp.attitude.roll = r0 * c - p0 * s
                    sp.attitude.pitch = p0 * c + r0 * s
                m = m._replace(yaw=MODE_VELOCITY)
            else:
                m = m._replace(yaw=MODE_ABS)
                sp.attitude_rate.yaw = zero
                sp.attitude.yaw = yaw
        sp.mode = m
