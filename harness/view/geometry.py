"""The vehicle as drawn: its attitude as quaternions and its four rotors in the body frame.

Conventions are the FMU interface's (docs/ARCHITECTURE.md, "Conventions"): world NWU (x north, y west, z
up), body x forward, y left, z up, ZYX Euler angles (yaw, then pitch, then roll), right-handed, so pitch > 0
is nose down. Rotor positions and spins come from the plant (crazyflie_plant.rotors: M1 front-right, M2
rear-right, M3 rear-left, M4 front-left, each at d/2 forward or back and d/2 left or right), the arm from the
plant parameter d (the adjacent-motor distance).
"""

from __future__ import annotations

import numpy as np

# Propeller radius: the Crazyflie 2.1's 45 mm propellers (drawn only, no model uses it).
PROP_RADIUS_M = 0.0225


def quaternions_xyzw(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Body-to-world unit quaternions (x, y, z, w) of ZYX Euler angles (rad): qz(yaw) qy(pitch) qx(roll)."""
    cr, sr = np.cos(np.asarray(roll) / 2.0), np.sin(np.asarray(roll) / 2.0)
    cp, sp = np.cos(np.asarray(pitch) / 2.0), np.sin(np.asarray(pitch) / 2.0)
    cy, sy = np.cos(np.asarray(yaw) / 2.0), np.sin(np.asarray(yaw) / 2.0)
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=-1,
    )


def rotate(q_xyzw: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A body-frame vector v in the world frame, for one quaternion or one per row."""
    q = np.asarray(q_xyzw, dtype=float)
    u, w = q[..., :3], q[..., 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def rotor_hubs_m() -> np.ndarray:
    """The four hubs (M1..M4) in the body frame, shape (4, 3)."""
    from crazyflie_plant.params import PlantParams
    from crazyflie_plant.rotors import ROTORS

    half = PlantParams().d / 2.0
    return np.array([[r.x * half, r.y * half, 0.0] for r in ROTORS])


def rotor_spins() -> tuple[int, ...]:
    """+1 counter-clockwise seen from above, -1 clockwise (M1..M4)."""
    from crazyflie_plant.rotors import ROTORS

    return tuple(r.spin for r in ROTORS)


def rotor_circle(centre: np.ndarray, radius: float = PROP_RADIUS_M, n: int = 24) -> np.ndarray:
    """A closed circle of n segments around a hub, in the body's x-y plane, shape (n + 1, 3)."""
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return np.c_[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), np.full(n + 1, centre[2])]
