"""The issue-11 plant effects against physics: drag terminal velocities, the cubic map's hover PWM, hover
shaft power, OCV − I·R, torque balance, the transport delay, and agreement with the paper's code path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_support import K_T

# plant_support puts fmu_src on sys.path in a plain checkout, so it comes first
# isort: split
from crazyflie_plant import Plant, params_for_preset
from crazyflie_plant.effects import EffectsPlant, hover_shaft_power
from crazyflie_plant.params import PRESETS

MASS, G = 0.032, 9.81
RPM_TO_RAD_S = 2.0 * math.pi / 60.0


def _omega_eq13(pwm: float) -> float:
    return (0.2685 * pwm + 4070.3) * RPM_TO_RAD_S  # eq. (13) at 3.7 V


def _free(preset: str = "paper-text", **kw) -> Plant:
    base = {"g": 0.0, "ground": False, "z0": 1.0, "battery": "constant", "v_constant": 3.7, "tau_motor": 0.0}
    return Plant(params_for_preset(preset, **{**base, **kw}))


def _fly(plant: Plant, pwm: int, seconds: float, h: float = 1e-3) -> None:
    plant.set_pwm(pwm, pwm, pwm, pwm)
    for k in range(round(seconds / h)):
        plant.do_step(k * h, h)


def test_the_paper_presets_keep_the_paper_code_path():
    for name in ("paper-simulink", "paper-text", "paper-lag"):
        assert type(Plant(PRESETS[name])) is Plant
    for name in ("literature", "best"):
        assert type(Plant(PRESETS[name])) is EffectsPlant


def test_rotor_drag_along_body_z_gives_the_terminal_velocity_of_force_balance():
    # g = 0, level: thrust 4·k_t·ω² against drag K_z·(4ω)·v, so v_t = k_t·ω / K_z
    k_z, pwm = 10.311e-7, 30000
    plant = _free(k_aero_z=k_z)
    _fly(plant, pwm, 60.0, h=4e-3)  # time constant m/(K_z·4ω) ≈ 5.6 s: 60 s is > 10 of them
    omega = _omega_eq13(pwm)
    assert plant.vz == pytest.approx(K_T * omega / k_z, rel=1e-3)


def test_parasitic_drag_gives_the_terminal_velocity_of_force_balance():
    cda, pwm = 1.4e-3, 20000
    plant = _free(cda=cda)
    _fly(plant, pwm, 60.0, h=4e-3)
    thrust = 4.0 * K_T * _omega_eq13(pwm) ** 2
    assert plant.vz == pytest.approx(math.sqrt(2.0 * thrust / (1.225 * cda)), rel=1e-3)


def test_rotor_drag_in_the_plane_is_k_xy_times_rotor_speed_sum_times_velocity():
    deriv = Plant(params_for_preset("paper-text", k_aero_xy=9.1785e-7, drag_scale=2.0))._deriv
    w, vx, vy = 1600.0, 1.5, -0.5
    state = (0.0, 0.0, 1.0, vx, vy, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, w, w, w, w)
    ax, ay, az = deriv(w, w, w, w, *state)[3:6]
    drag = 2.0 * 9.1785e-7 * 4.0 * w / MASS
    assert (ax, ay) == pytest.approx((-drag * vx, -drag * vy), rel=1e-12)
    assert az == pytest.approx(4.0 * K_T * w * w / MASS - G, rel=1e-12)


def _cubic_hover_pwm(v: float) -> float:
    # platform_defaults_cf2.h legacy propellers: thrust per motor = c0 + c1 u + c2 u² + c3 u³, u = PWM/65535·V
    c0, c1, c2, c3 = -0.014830744918356092, 0.04724465241828281, -0.01847364358025878, 0.005960923942142
    roots = np.roots([c3, c2, c1, c0 - MASS * G / 4.0])
    u = min(r.real for r in roots if abs(r.imag) < 1e-12 and 0.0 < r.real < 4.2)
    return u / v * 65535.0


def test_the_cubic_map_hovers_at_its_hover_pwm_at_3_7_volts():
    pwm = _cubic_hover_pwm(3.7)
    assert pwm == pytest.approx(43611, abs=2)  # u = 2.4622 V
    plant = Plant(params_for_preset(
        "paper-text", thrust_map="cubic-legacy", battery="constant", v_constant=3.7, ground=False, z0=1.0
    ))  # fmt: skip
    _fly(plant, round(pwm), 1.0)
    assert abs(plant.vz) < 2e-3  # 1 s at ±1 PWM count of hover: |a| < 0.002·g
    _fly(plant, round(pwm) + 2000, 0.5)
    assert plant.vz > 0.1  # and more PWM climbs


def test_hover_shaft_power_with_a_thrust_to_torque_ratio_is_4_r_t_omega():
    p = PRESETS["literature"]
    r = 0.007350862856566459
    thrust = MASS * G / 4.0
    omega_h = math.sqrt(thrust / K_T)
    assert hover_shaft_power(p) == pytest.approx(4.0 * r * thrust * omega_h, rel=1e-12)
    assert hover_shaft_power(p) == pytest.approx(3.81, abs=0.01)  # below the 8.7 W the bench drew
    assert hover_shaft_power(PRESETS["paper-text"]) == pytest.approx(13.0, abs=0.05)  # the paper's k_q: 13 W


def test_ocv_ir_battery_obeys_v_equals_ocv_minus_i_r_at_the_rotors_load():
    r_int, p_hover = 0.16, 8.7
    p = params_for_preset("literature", battery="ocv-ir", r_internal=r_int, p_elec_hover=p_hover, z0=0.5)
    plant = Plant(p)
    _fly(plant, 48000, 0.3)
    t = 0.3
    ocv = (((((-2.555e-12 * t + 2.028e-9) * t - 6.315e-7) * t + 9.654e-5) * t - 0.008303) * t + 3.706) + (
        r_int * p_hover / 3.7
    )
    kappa = 0.007350862856566459 * K_T
    shaft = kappa * sum(w**3 for w in (plant.omega1, plant.omega2, plant.omega3, plant.omega4))
    eta = hover_shaft_power(p) / p_hover
    current = (ocv - plant.vbat) / r_int
    assert current > 1.0  # a real load: amperes
    assert plant.vbat * current == pytest.approx(shaft / eta, rel=1e-9)  # electrical power = shaft power / η


def test_a_torque_offset_that_cancels_the_imbalance_keeps_the_yaw_rate_zero():
    pwm, scale = 40000, 1.3
    kappa = 0.007350862856566459 * K_T
    omega = _omega_eq13(pwm)
    # τz = −Q1 + Q2 − Q3 + Q4 with Q1 scaled: the imbalance is −(scale − 1)·κ·ω²
    offset = (scale - 1.0) * kappa * omega**2
    common = {"thrust_to_torque": 0.007350862856566459, "torque_scale_1": scale}
    balanced = _free(torque_offset_z=offset, **common)
    _fly(balanced, pwm, 2.0)
    unbalanced = _free(**common)
    _fly(unbalanced, pwm, 2.0)
    assert abs(unbalanced.r) > 0.5  # the imbalance alone spins the body up
    assert abs(balanced.r) < 1e-9


def test_the_transport_delay_holds_the_command_back_and_state_restores_with_it():
    plant = _free(tau_motor=0.02, motor_delay=0.01)
    plant.set_pwm(40000, 40000, 40000, 40000)
    speeds = []
    saved = None
    for k in range(30):
        if k == 15:
            saved = plant.get_state()
        plant.do_step(k * 1e-3, 1e-3)
        plant.set_pwm(40000, 40000, 40000, 40000)
        speeds.append(plant.omega1)
    assert speeds[9] == speeds[0]  # 10 ms: the motors still see the old command (PWM 0 with stops = 4070 rpm)
    assert speeds[11] > speeds[10] > speeds[9]
    tail = speeds[15:]
    plant.set_state(saved)
    again = []
    for k in range(15, 30):
        plant.do_step(k * 1e-3, 1e-3)
        plant.set_pwm(40000, 40000, 40000, 40000)
        again.append(plant.omega1)
    assert again == tail


@pytest.mark.parametrize("tau", [0.0, 0.051])
def test_the_generic_path_agrees_with_the_paper_path_when_its_effects_vanish(tau):
    # an effect "on" at 1e-30 N·m routes the plant through effects.py; the physics is the paper's
    base = {"z0": 0.5, "tau_motor": tau, "motor_stops_at_zero": True}
    paper = Plant(params_for_preset("paper-text", **base))
    generic = Plant(params_for_preset("paper-text", torque_offset_x=1e-30, **base))
    assert type(generic) is EffectsPlant
    for plant in (paper, generic):
        plant.set_pwm(52000, 50000, 53000, 51000)
        for k in range(500):
            plant.do_step(k * 1e-3, 1e-3)
    for name in ("x", "y", "z", "roll", "pitch", "yaw", "omega1", "vbat"):
        assert getattr(generic, name) == pytest.approx(getattr(paper, name), rel=1e-9, abs=1e-12), name
