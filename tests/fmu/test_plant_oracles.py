"""Physics oracles for the plant model shipped in CrazyfliePlant.fmu (issue 13, item 7), replacing what only
SHA-256 fingerprints of earlier output guarded: the body-rate RK4 of the seed path and the battery's V/3.7.

Expected values are closed-form solutions, not earlier output of the code:
- torque-free axisymmetric body (ixx = iyy, no products of inertia, equal rotors so no torque): Euler's
  equations give r = r0 and (p, q) turning at lambda = (izz - ixx)/ixx * r0 (any mechanics text);
- level free flight with four equal rotors and no lag: vertical acceleration 4 k_t w^2/m - g with
  w = eq. (13)(PWM) * V/V_nominal (docs/ARCHITECTURE.md, rotors), so vz(t) is linear in t; with the
  first-order lag
  the rotor speed settles to the same w.
"""

from __future__ import annotations

import math

import pytest
from crazyflie_plant import Plant, params_for_preset

RPM_TO_RAD_S = 2.0 * math.pi / 60.0  # rpm -> rad/s, by definition


def _fly(plant: Plant, pwm: int, seconds: float, h: float = 0.001) -> None:
    plant.set_pwm(pwm, pwm, pwm, pwm)
    for k in range(round(seconds / h)):
        plant.do_step(k * h, h)


@pytest.mark.parametrize("preset", ["paper-simulink", "paper-text"])  # seed-per-ms and quaternion-rk4 paths
def test_torque_free_body_rates_follow_eulers_equations(preset):
    i_axial, i_polar = 1.66e-5, 2.93e-5
    p0, q0, r0 = 1.0, -0.5, 20.0
    params = params_for_preset(
        preset, ixx=i_axial, iyy=i_axial, izz=i_polar, ixy=0.0, ixz=0.0, iyz=0.0, z0=1000.0, p0=p0, q0=q0,
        r0=r0, battery="constant",
    )  # fmt: skip
    plant = Plant(params)
    t = 1.0
    _fly(plant, 0, t)
    lam = (i_polar - i_axial) / i_axial * r0  # about 15 rad/s: (lambda h)^4 is small, (lambda h)^2 is not
    p = p0 * math.cos(lam * t) - q0 * math.sin(lam * t)
    q = p0 * math.sin(lam * t) + q0 * math.cos(lam * t)
    # RK4's global error: about t lambda^5 h^4 / 120 |w| = 7.8e-9 rad/s here (measured 6.0e-9, and 16x less
    # at half the step); a first- or second-order combination of the stages errs by 1e-4 or more
    bound = 2.0 * t * lam**5 * 0.001**4 / 120.0 * math.hypot(p0, q0)
    assert (plant.p, plant.q, plant.r) == (pytest.approx(p, abs=bound), pytest.approx(q, abs=bound), r0)


def _omega(params, pwm: int, volts: float) -> float:
    return (params.rpm_per_pwm * pwm + params.rpm_offset) * RPM_TO_RAD_S * volts / params.v_nominal


@pytest.mark.parametrize("preset", ["paper-simulink", "paper-text"])
@pytest.mark.parametrize("volts", [3.0, 4.2])
def test_thrust_scales_with_the_battery_voltage_over_nominal(preset, volts):
    params = params_for_preset(preset, z0=1000.0, battery="constant", v_constant=volts)
    plant = Plant(params)
    pwm, t = 40000, 0.2
    _fly(plant, pwm, t)
    w = _omega(params, pwm, volts)
    az = 4.0 * params.k_t * w * w / params.mass - params.g
    assert plant.vz == pytest.approx(az * t, rel=1e-10, abs=1e-12)
    assert plant.omega1 == pytest.approx(w, rel=1e-12)


@pytest.mark.parametrize("volts", [3.0, 4.2])
def test_lagged_rotor_speed_settles_to_the_voltage_scaled_map(volts):
    params = params_for_preset("paper-lag", z0=1000.0, battery="constant", v_constant=volts)
    plant = Plant(params)
    _fly(plant, 40000, 1.5)  # 1.5 s = 29 lag time constants of 0.051 s: settled to e^-29
    w = _omega(params, 40000, volts)
    for name in ("omega1", "omega2", "omega3", "omega4"):
        assert getattr(plant, name) == pytest.approx(w, rel=1e-10), name
