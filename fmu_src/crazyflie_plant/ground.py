"""The floor at z = 0: a unilateral, perfectly inelastic contact with static friction.

Model (a project choice; the paper's model has no ground, docs/SEED_MODEL.md §3): while the vehicle rests on
the floor its state is frozen (no jitter, no drift) and only the rotors spin up; it lifts off at the first
substep whose total thrust exceeds m·g. A substep that ends below z = 0 ends at z = 0 at rest, levelled
with its yaw kept (the legs stop the fall and the vehicle settles flat). The vehicle therefore never goes
below the floor, by construction.
"""

from __future__ import annotations

from .rigid_body import Quat, level_keep_yaw


def touchdown(
    qw: float, qx: float, qy: float, qz: float
) -> tuple[float, float, float, float, float, float, float, Quat]:
    """(z, vx, vy, vz, p, q, r, quaternion) of a vehicle that has just hit the floor."""
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, level_keep_yaw(qw, qx, qy, qz)
