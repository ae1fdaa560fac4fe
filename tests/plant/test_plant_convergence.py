"""Numerical accuracy of the plant: RK4 order and agreement with an independent scipy reference."""

from __future__ import annotations

import math

import numpy as np
from plant_support import (
    INERTIA,
    MASS,
    V_NOMINAL,
    G,
    battery_poly,
    rotation,
    speed_from_pwm,
    wrench_from_geometry,
)

# plant_support puts fmu_src on sys.path in a plain checkout, so it comes first
# isort: split
from crazyflie_plant import Plant, params_for_preset
from scipy.integrate import solve_ivp

TAU = 0.03  # s, motor lag used in this manoeuvre
J_ROTOR = 1.2e-7  # kg.m2, rotor inertia: its reaction torque on yaw is part of the manoeuvre
SPIN = np.array([1.0, -1.0, 1.0, -1.0])  # M1, M3 counter-clockwise seen from above (docs/ARCHITECTURE.md)
SEGMENT = 0.02  # s, PWM held per segment (one do_step)
Z0 = 1.0


def _schedule(seconds: float) -> list[tuple[int, int, int, int]]:
    """Open-loop PWM: near hover with zero-mean roll, pitch and yaw excitation and a climb/sink wave."""
    rows = []
    for k in range(round(seconds / SEGMENT)):
        t = k * SEGMENT
        base = 44200 + 1500 * math.sin(2 * math.pi * 0.3 * t)
        roll = 600 * math.sin(2 * math.pi * 1.1 * t)
        pitch = 500 * math.sin(2 * math.pi * 0.7 * t + 1.0)
        yaw = 900 * math.sin(2 * math.pi * 0.4 * t)
        rows.append(
            (
                round(base - roll - pitch - yaw),
                round(base - roll + pitch + yaw),
                round(base + roll + pitch - yaw),
                round(base + roll - pitch + yaw),
            )
        )
    return rows


def _plant_run(schedule, dt_max: float) -> np.ndarray:
    params = params_for_preset(
        "paper-lag", tau_motor=TAU, j_rotor=J_ROTOR, ground=False, z0=Z0, dt_max=dt_max
    )
    plant = Plant(params)
    for k, pwm in enumerate(schedule):
        plant.set_pwm(*pwm)
        plant.do_step(k * SEGMENT, SEGMENT)
    return np.array([plant.x, plant.y, plant.z, plant.roll, plant.pitch, plant.yaw])


def _reference_run(schedule) -> np.ndarray:
    """The same physics written independently (numpy matrices, paper formulas), solved by DOP853."""
    inv_inertia = np.linalg.inv(INERTIA)
    y = np.zeros(17)
    y[2] = Z0
    y[6] = 1.0
    y[13:17] = 0.0  # best preset: rotors stopped at PWM 0 before the manoeuvre starts

    def rhs(t, s, pwm):
        v, q, w, rotor = s[3:6], s[6:10], s[10:13], s[13:17]
        target = np.array([speed_from_pwm(p, battery_poly(t)) for p in pwm])
        thrust, torque = wrench_from_geometry({i + 1: rotor[i] for i in range(4)})
        acc = rotation(q) @ np.array([0.0, 0.0, thrust / MASS]) - np.array([0.0, 0.0, G])
        qw, qx, qy, qz = q
        p, qq, r = w
        dq = 0.5 * np.array(
            [
                -qx * p - qy * qq - qz * r,
                qw * p + qy * r - qz * qq,
                qw * qq - qx * r + qz * p,
                qw * r + qx * qq - qy * p,
            ]
        )
        rotor_acc = (target - rotor) / TAU
        # the body takes the reaction to spinning each rotor up about +z (CCW) or -z (CW)
        torque = torque - np.array([0.0, 0.0, J_ROTOR * (SPIN @ rotor_acc)])
        dw = inv_inertia @ (torque - np.cross(w, INERTIA @ w))
        return np.concatenate([v, acc, dq, dw, rotor_acc])

    for k, pwm in enumerate(schedule):
        sol = solve_ivp(
            rhs, (k * SEGMENT, (k + 1) * SEGMENT), y, method="DOP853", rtol=1e-10, atol=1e-12, args=(pwm,)
        )
        y = sol.y[:, -1]
    w, x, yq, z = y[6:10] / np.linalg.norm(y[6:10])
    roll = math.atan2(2 * (yq * z + w * x), 1 - 2 * (x * x + yq * yq))
    pitch = -math.asin(2 * (x * z - w * yq))
    yaw = math.atan2(2 * (x * yq + w * z), 1 - 2 * (yq * yq + z * z))
    return np.array([y[0], y[1], y[2], roll, pitch, yaw])


def test_ten_second_manoeuvre_agrees_with_solve_ivp_and_converges_at_fourth_order():
    assert V_NOMINAL == 3.7
    schedule = _schedule(10.0)
    reference = _reference_run(schedule)
    errors = {}
    for dt_max in (4e-3, 2e-3, 1e-3):
        result = _plant_run(schedule, dt_max)
        errors[dt_max] = np.abs(result[:3] - reference[:3]).max()
    # the manoeuvre goes somewhere (metres, tens of degrees), so the agreement means something
    assert np.abs(reference[:3] - [0.0, 0.0, Z0]).max() > 0.5
    assert errors[1e-3] < 3e-7  # measured 1.30e-7 m
    order_1 = math.log2(errors[4e-3] / errors[2e-3])
    order_2 = math.log2(errors[2e-3] / errors[1e-3])
    print(f"errors {errors}, observed orders {order_1:.2f} {order_2:.2f}, reference {reference}")
    assert 3.5 < order_1 < 4.5
    assert 3.5 < order_2 < 4.5
