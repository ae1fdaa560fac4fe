"""Quaternion and attitude helpers of the rigid-body model (outside the per-substep hot path).

Conventions (docs/ARCHITECTURE.md): world NWU, body x forward / y left / z up, quaternion (w, x, y, z) body
to world,
ZYX Euler angles, right-handed, so pitch > 0 is nose down. Euler extraction as the paper's model does it
(docs/SEED_MODEL.md §3): roll = atan2(R32, R33), pitch = -asin(R31), yaw = atan2(R21, R11).
"""

from __future__ import annotations

import math

Quat = tuple[float, float, float, float]


def quat_from_yaw(yaw: float) -> Quat:
    return (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))


def quat_mul(a: Quat, b: Quat) -> Quat:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_exp_rate(p: float, q: float, r: float, dt: float) -> Quat:
    """[cos(|ω|dt/2), sin(|ω|dt/2) ω/|ω|], the paper's eq. (2) increment; identity when ω = 0."""
    rate = math.sqrt(p * p + q * q + r * r)
    if rate == 0.0:
        return (1.0, 0.0, 0.0, 0.0)
    half = 0.5 * rate * dt
    s = math.sin(half) / rate
    return (math.cos(half), s * p, s * q, s * r)


def quat_to_euler(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in rad, ZYX, of a unit quaternion."""
    r31 = 2.0 * (qx * qz - qw * qy)
    r32 = 2.0 * (qy * qz + qw * qx)
    r33 = 1.0 - 2.0 * (qx * qx + qy * qy)
    r21 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qy * qy + qz * qz)
    # min(1.0, max(-1.0, r31)) written as comparisons (a NaN gives -1.0 as with Python's max), so that the
    # batched engine compiles this very function (harness/batch/compiled.py)
    r31 = r31 if r31 > -1.0 else -1.0
    r31 = r31 if r31 < 1.0 else 1.0
    return math.atan2(r32, r33), -math.asin(r31), math.atan2(r21, r11)


def normalised(qw: float, qx: float, qy: float, qz: float) -> Quat:
    n = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    return (qw * n, qx * n, qy * n, qz * n)
