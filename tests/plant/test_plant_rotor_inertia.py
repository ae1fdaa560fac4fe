"""Rotor inertia: accelerating a rotor yaws the body by the reaction J·ω̇, signed like its drag torque.

Expected values come from the paper's eq. (13) (ω from PWM), the first-order lag ω̇ = (ω_ss − ω)/τ and
Euler's equation at rest (ω̇_body = I⁻¹·τ), evaluated here with numpy, not from the plant's code.
"""

import math

import numpy as np
import pytest
from crazyflie_plant import Plant, params_for_preset
from crazyflie_plant.params import rotor_inertia_from_lag

TAU = 0.05
J = 1.2e-7
PWM = 40000


def _yaw_accel_after_spin_up(j_rotor: float, motor: int) -> float:
    p = params_for_preset(
        "paper-lag", g=0.0, ground=False, battery="constant", v_constant=3.7, tau_motor=TAU, j_rotor=j_rotor
    )
    plant = Plant(p)
    pwm = [0, 0, 0, 0]
    pwm[motor - 1] = PWM
    plant.set_pwm(*pwm)
    h = 1e-6
    plant.do_step(0.0, h)
    return plant.r / h


def _expected_yaw_accel(sign: float) -> float:
    p = params_for_preset("paper-lag")
    inertia = np.array(p.inertia())
    omega_ss = 2.0 * math.pi / 60.0 * (p.rpm_per_pwm * PWM + p.rpm_offset)  # V = V_nominal
    torque_z = sign * J * omega_ss / TAU  # rotor starts at rest: ω̇(0) = ω_ss / τ, no drag yet
    return float(np.linalg.solve(inertia, [0.0, 0.0, torque_z])[2])


@pytest.mark.parametrize(("motor", "sign"), [(2, +1.0), (4, +1.0), (1, -1.0), (3, -1.0)])
def test_spinning_up_a_rotor_yaws_the_body_by_its_reaction(motor, sign):
    expected = _expected_yaw_accel(sign)
    assert _yaw_accel_after_spin_up(J, motor) == pytest.approx(expected, rel=1e-3)
    # without rotor inertia only the drag torque acts, and it is still ~0 a microsecond after the start
    assert abs(_yaw_accel_after_spin_up(0.0, motor)) < 1e-3 * abs(expected)


def test_best_rotor_inertia_is_the_one_its_lag_implies():
    p = params_for_preset("paper-lag")
    omega_hover = math.sqrt(p.mass * p.g / (4.0 * p.k_t))  # k_t·ω² = m·g/4
    assert p.j_rotor == pytest.approx(2.0 * p.k_q * omega_hover * p.tau_motor, rel=1e-12)
    assert rotor_inertia_from_lag(p) == pytest.approx(1.2188e-7, rel=1e-4)


def test_rotor_inertia_with_the_seed_attitude_update_is_refused():
    with pytest.raises(ValueError, match="j_rotor"):
        params_for_preset("paper-simulink", tau_motor=0.05, j_rotor=1e-7)
