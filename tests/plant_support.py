"""Shared helpers of the plant tests: import path and the physics the tests recompute independently.

The expected values here are written from the paper's formulas and the docs/ARCHITECTURE.md conventions, not
taken
from crazyflie_plant.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
try:
    import crazyflie_plant  # noqa: F401  (installed with `pip install -e .`)
except ModuleNotFoundError:  # running from a plain checkout
    sys.path.insert(0, str(REPO / "fmu_src"))

# The paper's Table 1 (docs/SEED_MODEL.md §3), Iyy corrected.
MASS = 0.032
G = 9.81
D = 0.065
K_T = 2.87993e-8
K_Q = 7.23850e-10
INERTIA = 1e-6 * np.array(
    [[16.57171, 0.830806, 0.718277], [0.830806, 16.655602, 1.800197], [0.718277, 1.800197, 29.261652]]
)
RPM_PER_PWM, RPM_OFFSET, V_NOMINAL = 0.2685, 4070.3, 3.7

# docs/ARCHITECTURE.md: M1 front-right, M2 rear-right, M3 rear-left, M4 front-left (body x forward, y left),
# at
# (±d/2, ±d/2); M1 and M3 spin counter-clockwise seen from above, so their drag torque on the body is -z.
MOTOR_XY = {1: (D / 2, -D / 2), 2: (-D / 2, -D / 2), 3: (-D / 2, D / 2), 4: (D / 2, D / 2)}
MOTOR_DRAG_SIGN = {1: -1.0, 2: 1.0, 3: -1.0, 4: 1.0}


def speed_from_pwm(pwm: float, volts: float = V_NOMINAL) -> float:
    """eq. (13), rad/s."""
    return (RPM_PER_PWM * pwm + RPM_OFFSET) * 2.0 * math.pi / 60.0 * volts / V_NOMINAL


def battery_poly(t: float) -> float:
    """The paper's eq. (12)."""
    return -2.555e-12 * t**5 + 2.028e-9 * t**4 - 6.315e-7 * t**3 + 9.654e-5 * t**2 - 0.008303 * t + 3.706


def rotation(q: np.ndarray) -> np.ndarray:
    """Body-to-world rotation matrix of quaternion (w, x, y, z), normalised first."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def wrench_from_geometry(speeds: dict[int, float]) -> tuple[float, np.ndarray]:
    """Total thrust and body torque from motor positions and spin directions (r × F + drag reaction)."""
    thrust = 0.0
    torque = np.zeros(3)
    for i, w in speeds.items():
        f = K_T * w * w
        thrust += f
        x, y = MOTOR_XY[i]
        torque += np.cross([x, y, 0.0], [0.0, 0.0, f])
        torque[2] += MOTOR_DRAG_SIGN[i] * K_Q * w * w
    return thrust, torque
