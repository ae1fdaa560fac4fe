"""The floor at z = 0: a unilateral, perfectly inelastic contact with static friction.

Model (a project choice; the paper's model has no ground, docs/SEED_MODEL.md §3): while the vehicle rests on
the floor its state is frozen (no jitter, no drift) and only the rotors spin up; it lifts off at the first
substep whose total thrust exceeds m·g. A substep that ends below z = 0 ends at z = 0 at rest, levelled
with its yaw kept (the legs stop the fall and the vehicle settles flat). The vehicle therefore never goes
below the floor, by construction.
"""

from __future__ import annotations

import math


def touchdown(qw: float, qx: float, qy: float, qz: float) -> tuple[float, ...]:
    """(z, vx, vy, vz, p, q, r, qw, qx, qy, qz) of a vehicle that has just hit the floor: at rest, level, the
    yaw kept (rigid_body.quat_to_euler's yaw, then quat_from_yaw). A kernel (kernels.py): the batched engine
    compiles this very function."""
    yaw = math.atan2(2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qy * qy + qz * qz))
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)
