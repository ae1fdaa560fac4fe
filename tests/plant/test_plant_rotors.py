"""The rotor table and the one wrench function against r × F and drag reactions of the docs/ARCHITECTURE.md
layout."""

from __future__ import annotations

import numpy as np
import pytest
from plant_support import K_Q, K_T, MOTOR_DRAG_SIGN, MOTOR_XY, D, wrench_from_geometry

# plant_support puts fmu_src on sys.path in a plain checkout, so it comes first
# isort: split
from crazyflie_plant.rotors import ROTORS, body_wrench, yaw_sums


def test_rotor_table_is_the_design_layout():
    # docs/ARCHITECTURE.md: M1 front-right, M2 rear-right, M3 rear-left, M4 front-left; M1 and M3
    # counter-clockwise
    for i, rotor in enumerate(ROTORS, start=1):
        assert (rotor.x * D / 2, rotor.y * D / 2) == MOTOR_XY[i]
        assert -rotor.spin == MOTOR_DRAG_SIGN[i]  # the drag torque acts against the spin


@pytest.mark.parametrize("seed", range(5))
def test_both_operation_orders_give_the_geometric_wrench(seed):
    speeds = np.random.default_rng(seed).uniform(0.0, 2500.0, 4)
    thrust, torque = wrench_from_geometry(dict(enumerate(speeds, start=1)))
    squares = [w * w for w in speeds]
    lifts = [K_T * w * w for w in speeds]
    for got in (
        body_wrench(*squares, *squares, K_T, 0.5 * D * K_T, K_Q),
        body_wrench(*lifts, *squares, 1.0, 0.5 * D, K_Q),
    ):
        assert got == pytest.approx((thrust, *torque), rel=1e-12, abs=1e-18)


def test_yaw_sums_have_the_drag_torque_signs():
    groups = [tuple(float(10**k * (j + 1)) for k in range(4)) for j in range(4)]
    expected = tuple(sum(MOTOR_DRAG_SIGN[i] * v for i, v in enumerate(g, start=1)) for g in groups)
    assert yaw_sums(*(v for g in groups for v in g)) == expected
