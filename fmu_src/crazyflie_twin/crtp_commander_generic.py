"""The generic-commander setpoint decoders (src/modules/src/crtp_commander_generic.c).

Each decoder starts from the zeroed setpoint (the firmware memsets it before decoding) and sets the modes and
fields of its packet type; docs/FIRMWARE.md §17.6. The packet types differ by release: 2023.11 has stop (0),
velocity world (1), z-distance (2), cppm (3), alt-hold (4), hover (5), full state (6), position (7); 2026.08
renames 1, 2 and 5 "legacy" and adds velocity world (8), z-distance (9) and hover (10), whose yaw rate is
*not* negated, and manual (11). The legacy types store `-yawrate`. Full-state and CPPM packets are not
modelled (ValueError).
"""

from __future__ import annotations

import struct

import numpy as np

from .commander_types import FullSetpoint, Mode
from .stabilizer_types import MODE_ABS, MODE_DISABLE, MODE_VELOCITY

f32 = np.float32

STOP_TYPE = 0
LEGACY_VELOCITY_WORLD_TYPE = 1
LEGACY_Z_DISTANCE_TYPE = 2
CPPM_EMU_TYPE = 3
ALT_HOLD_TYPE = 4
LEGACY_HOVER_TYPE = 5
FULL_STATE_TYPE = 6
POSITION_TYPE = 7
VELOCITY_WORLD_TYPE = 8  # 2026.08
Z_DISTANCE_TYPE = 9  # 2026.08
HOVER_TYPE = 10  # 2026.08
MANUAL_TYPE = 11  # 2026.08

_D, _A, _V = MODE_DISABLE, MODE_ABS, MODE_VELOCITY


def _yaw_rate(yawrate, legacy: bool):
    y = f32(yawrate)
    return -y if legacy else y


def stop() -> FullSetpoint:
    """stopType: the zeroed setpoint, every mode disabled (motors off)."""
    return FullSetpoint()


def velocity_world(vx, vy, vz, yawrate, legacy: bool = True) -> FullSetpoint:
    """Velocity in the world frame (m/s) and a yaw rate (deg/s): x, y, z and yaw in velocity mode."""
    sp = FullSetpoint()
    sp.mode = Mode(_V, _V, _V, _D, _D, _V, _D)
    sp.velocity.x, sp.velocity.y, sp.velocity.z = f32(vx), f32(vy), f32(vz)
    sp.attitude_rate.yaw = _yaw_rate(yawrate, legacy)
    return sp


def z_distance(roll, pitch, yawrate, z, legacy: bool = True) -> FullSetpoint:
    """Absolute height (m) with roll and pitch angles (deg) and a yaw rate (deg/s)."""
    sp = FullSetpoint()
    sp.mode = Mode(_D, _D, _A, _A, _A, _V, _D)
    sp.position.z = f32(z)
    sp.attitude_rate.yaw = _yaw_rate(yawrate, legacy)
    sp.attitude.roll, sp.attitude.pitch = f32(roll), f32(pitch)
    return sp


def alt_hold(roll, pitch, yawrate, vz) -> FullSetpoint:
    """altHoldType: vertical velocity (m/s), roll and pitch angles, yaw rate (always negated)."""
    sp = FullSetpoint()
    sp.mode = Mode(_D, _D, _V, _A, _A, _V, _D)
    sp.velocity.z = f32(vz)
    sp.attitude_rate.yaw = -f32(yawrate)
    sp.attitude.roll, sp.attitude.pitch = f32(roll), f32(pitch)
    return sp


def hover(vx, vy, yawrate, z, legacy: bool = True) -> FullSetpoint:
    """Body-frame xy velocity (m/s), absolute height (m) and a yaw rate (deg/s); velocity_body is set."""
    sp = FullSetpoint()
    sp.mode = Mode(_V, _V, _A, _D, _D, _V, _D)
    sp.position.z = f32(z)
    sp.attitude_rate.yaw = _yaw_rate(yawrate, legacy)
    sp.velocity.x, sp.velocity.y = f32(vx), f32(vy)
    sp.velocity_body = True
    return sp


def position(x, y, z, yaw) -> FullSetpoint:
    """Absolute position (m) and yaw (deg)."""
    sp = FullSetpoint()
    sp.mode = Mode(_A, _A, _A, _D, _D, _A, _D)
    sp.position.x, sp.position.y, sp.position.z = f32(x), f32(y), f32(z)
    sp.attitude.yaw = f32(yaw)
    return sp


def manual(roll, pitch, yawrate, thrust: int, rate: bool) -> FullSetpoint:
    """2026.08 manualType: roll/pitch angles (or rates if `rate`), yaw rate, raw uint16 thrust."""
    sp = FullSetpoint()
    rp = _V if rate else _A
    sp.mode = Mode(_D, _D, _D, rp, rp, _V, _D)
    if rate:
        sp.attitude_rate.roll, sp.attitude_rate.pitch = f32(roll), f32(pitch)
    else:
        sp.attitude.roll, sp.attitude.pitch = f32(roll), f32(pitch)
    sp.attitude_rate.yaw = f32(yawrate)
    sp.thrust = f32(int(thrust) & 0xFFFF)
    return sp


def decode(release: str, data: bytes) -> FullSetpoint:
    """crtpCommanderGenericDecodeSetpoint on a channel-0 payload (type byte, packed values). An unknown
    type gives the zeroed setpoint, as in the firmware. A wrong payload length raises ValueError (the
    firmware ASSERTs, which reboots it)."""
    if not data:
        raise ValueError("empty generic setpoint packet")
    kind, body = data[0], bytes(data[1:])
    fw2026 = release != "2023.11"
    n_types = 12 if fw2026 else 8

    def unpack(fmt: str, exact: bool = True) -> tuple:
        size = struct.calcsize(fmt)
        if (len(body) != size) if exact else (len(body) < size):
            raise ValueError(f"generic setpoint type {kind}: {len(body)} payload bytes, expected {size}")
        return struct.unpack_from(fmt, body)

    if kind >= n_types or kind == STOP_TYPE:
        return stop()
    if kind == LEGACY_VELOCITY_WORLD_TYPE:
        return velocity_world(*unpack("<ffff"), legacy=True)
    if kind == LEGACY_Z_DISTANCE_TYPE:
        return z_distance(*unpack("<ffff"), legacy=True)
    if kind == ALT_HOLD_TYPE:
        return alt_hold(*unpack("<ffff"))
    if kind == LEGACY_HOVER_TYPE:
        return hover(*unpack("<ffff"), legacy=True)
    if kind == POSITION_TYPE:
        return position(*unpack("<ffff", exact=False))  # the firmware checks no length here
    if kind == VELOCITY_WORLD_TYPE:
        return velocity_world(*unpack("<ffff"), legacy=False)
    if kind == Z_DISTANCE_TYPE:
        return z_distance(*unpack("<ffff"), legacy=False)
    if kind == HOVER_TYPE:
        return hover(*unpack("<ffff"), legacy=False)
    if kind == MANUAL_TYPE:
        roll, pitch, yawrate, thrust, rate = unpack("<fffHb")
        return manual(roll, pitch, yawrate, thrust, rate == 1)  # `values->rate == true`: only 1
    raise ValueError(f"generic setpoint type {kind} (full state / CPPM) is not modelled by the twin")
