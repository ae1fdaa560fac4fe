"""Unit tests of the twin's modules against hand-computed cases from docs/FIRMWARE.md (§6, §7, §8, §9, §16).

Expected values are written out from the spec's formulas in explicit float32 (np.float32) or copied from its
tables (bit patterns, reference PWM values); none is read back from the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import twin_vectors  # noqa: F401  (puts fmu_src on the path for a plain checkout)
from crazyflie_twin import libm
from crazyflie_twin import motors as M
from crazyflie_twin import pid as P
from crazyflie_twin.attitude_pid_controller import saturate_signed_int16
from crazyflie_twin.controller_pid import cap_angle
from crazyflie_twin.filter import LPF_A1, LPF_A2, LPF_B0, LPF_B1, LPF_B2, lpf2p_apply, lpf2p_init, new_lpf2p
from crazyflie_twin.motors import CubicCompensation, QuadraticCompensation
from crazyflie_twin.pid import new_pid, pid_init, pid_update
from crazyflie_twin.power_distribution_quadrotor import LegacyMixer, power_distribution_cap
from crazyflie_twin.stabilizer_types import Control

F = np.float32
bits = libm.bits


def make_pid(kp, ki, kd, kff, dt, d_on_measurement=True, limit_on_state=True) -> np.ndarray:
    pid = new_pid(F, d_on_measurement, limit_on_state)
    pid_init(pid, 0.0, kp, ki, kd, kff, F(dt), 500.0, 30.0, False)
    return pid


# ------------------------------------------------------------------ libm
def test_libm_is_the_glibc_the_vectors_were_made_with() -> None:
    assert libm.fingerprint_mismatches() == []


# ------------------------------------------------------------------ filter.c
def test_gyro_lpf2p_coefficients_have_the_spec_bits() -> None:
    lpf = new_lpf2p(F, 1000.0, 80.0)
    got = [bits(lpf[LPF_B0]), bits(lpf[LPF_B1]), bits(lpf[LPF_B2]), bits(lpf[LPF_A1]), bits(lpf[LPF_A2])]
    assert got == [0x3D3CF4B4, 0x3DBCF4B4, 0x3D3CF4B4, 0xBFA7551D, 0x3EFBCECF]


def test_position_d_filter_coefficients_have_the_spec_bits() -> None:
    lpf = new_lpf2p(F, 100.0, 20.0)
    assert (bits(lpf[LPF_B0]), bits(lpf[LPF_A1]), bits(lpf[LPF_A2])) == (0x3E5387A4, 0xBEBD32AD, 0x3E4883EB)


def test_lpf2p_init_ignores_a_non_positive_cutoff() -> None:
    lpf = new_lpf2p(F, 1000.0, 80.0)
    before = (lpf[LPF_B0], lpf[LPF_A1], lpf[LPF_A2])
    lpf2p_init(lpf, 0, 1000.0, 0.0)
    assert (lpf[LPF_B0], lpf[LPF_A1], lpf[LPF_A2]) == before


def test_lpf2p_first_samples_follow_direct_form_two_from_zero_state() -> None:
    lpf = new_lpf2p(F, 1000.0, 80.0)
    b0, b1, b2 = libm.from_bits(0x3D3CF4B4), libm.from_bits(0x3DBCF4B4), libm.from_bits(0x3D3CF4B4)
    a1, a2 = libm.from_bits(0xBFA7551D), libm.from_bits(0x3EFBCECF)
    d1 = d2 = F(0)
    for x in (F(10.0), F(-3.25), F(7.5)):
        w0 = (x - (d1 * a1)) - (d2 * a2)
        expected = ((w0 * b0) + (d1 * b1)) + (d2 * b2)
        d2, d1 = d1, w0
        assert bits(lpf2p_apply(lpf, 0, x)) == bits(expected)


def test_lpf2p_dc_gain_is_one() -> None:
    lpf = new_lpf2p(F, 1000.0, 80.0)
    y = F(0)
    for _ in range(500):
        y = lpf2p_apply(lpf, 0, F(100.0))
    assert abs(float(y) - 100.0) < 1e-3


# ------------------------------------------------------------------ pid.c
def test_pid_adds_p_d_i_ff_in_that_order() -> None:
    # Values chosen so that another order of the float32 additions gives another result.
    d, m, prev, integ0 = (
        F(-70.41559600830078),
        F(63.92534255981445),
        F(36.65738296508789),
        F(17.22581672668457),
    )
    kp, ki, kd, kff, dt = F(250), F(500), F(2.5), F(0.5), F(0.002)
    pid = make_pid(250, 500, 2.5, 0.5, 0.002)
    pid[P.I_LIMIT] = F(33.3)
    pid[P.PREV], pid[P.INTEG] = prev, integ0
    out = pid_update(pid, d, m, False, True)
    e = d - m
    p_term, d_term = kp * e, kd * ((-(m - prev)) / dt)
    i_term, ff_term = ki * (integ0 + (e * dt)), kff * d
    expected = (((F(0) + p_term) + d_term) + i_term) + ff_term
    assert bits(out) == bits(expected)
    assert bits(out) != bits((((F(0) + p_term) + i_term) + d_term) + ff_term)


def test_pid_clamps_the_integral_state_not_the_term() -> None:
    pid = make_pid(0, 2, 0, 0, 0.01)
    pid[P.I_LIMIT] = F(5.0)
    for _ in range(20):
        out = pid_update(pid, F(100.0), F(0.0), False, True)  # e*dt = 1 per update: reaches the limit after 5
    assert pid[P.INTEG] == F(5.0) and out == F(10.0)
    out = pid_update(pid, F(-100.0), F(0.0), False, True)  # the clamped state unwinds at once: 5 - 1 = 4
    assert pid[P.INTEG] == F(4.0) and out == F(8.0)


def test_pid_output_limit_is_symmetric() -> None:
    pid = make_pid(10, 0, 0, 0, 0.01)
    pid[P.OUTPUT_LIMIT] = F(1.1)
    assert pid_update(pid, F(1.0), F(0.0), False, True) == F(1.1)
    assert pid_update(pid, F(-1.0), F(0.0), False, True) == -F(1.1)


def test_yaw_error_wraps_once() -> None:
    pid = make_pid(1, 0, 0, 0, 0.002)
    assert pid_update(pid, F(170.0), F(-170.0), True, True) == F(-20.0)  # 340 -> -20
    assert pid_update(pid, F(-170.0), F(170.0), True, True) == F(20.0)
    assert pid_update(pid, F(179.0), F(-541.0), True, True) == F(360.0)  # 720 - 360 once, not twice


def test_d_on_measurement_has_no_kick_on_a_setpoint_step_or_a_yaw_crossing() -> None:
    pid = make_pid(0, 0, 1, 0, 0.002)
    pid[P.PREV] = F(179.0)
    pid_update(pid, F(0.0), F(179.0), True, True)
    assert pid_update(pid, F(90.0), F(179.0), True, True) == F(0.0)  # setpoint step: no D
    # measurement crosses +-180 by 2 deg: delta -(-179 - 179) = 358 wraps to -2, D = -2/0.002
    assert pid_update(pid, F(90.0), F(-179.0), True, True) == F(-2.0) / F(0.002)


def test_d_on_error_kicks_on_a_setpoint_step_in_2023_11() -> None:
    pid = make_pid(0, 0, 1, 0, 0.002, d_on_measurement=False)
    pid_update(pid, F(0.0), F(0.0), False, True)
    assert pid_update(pid, F(1.0), F(0.0), False, True) == F(1.0) / F(0.002)


# ------------------------------------------------------ attitude_pid_controller.c, controller_pid.c
@pytest.mark.parametrize(
    ("value", "expected"),
    [(40000.0, 32767), (-40000.0, -32767), (-32767.5, -32767), (32767.9, 32767), (12.9, 12), (-12.9, -12),
     (float("nan"), 0)],
)  # fmt: skip
def test_int16_saturation_truncates_and_never_gives_minus_32768(value: float, expected: int) -> None:
    assert saturate_signed_int16(F(value)) == expected


@pytest.mark.parametrize(
    ("angle", "expected"), [(540.0, 180.0), (-540.0, -180.0), (190.0, -170.0), (180.0, 180.0)]
)
def test_cap_angle_wraps_by_whole_turns(angle: float, expected: float) -> None:
    assert cap_angle(F(angle), F(180.0), F(360.0)) == (F(expected), True)


# ------------------------------------------------------------------ power_distribution_quadrotor.c
def test_mixer_signs_and_truncation() -> None:
    control = Control(F(0))
    control.roll, control.pitch, control.yaw, control.thrust = 1001, -3, 5, F(30000.7)
    u = [0, 0, 0, 0]
    LegacyMixer().power_distribution_legacy(control, u)
    t, r, p, y = F(30000.7), F(500), F(-1), F(5)  # 1001/2 -> 500, -3/2 -> -1 (toward zero)
    assert u == [
        int(((t - r) + p) + y),  # M1 front-right: T - r + p + y
        int(((t - r) - p) - y),  # M2 rear-right
        int(((t + r) - p) + y),  # M3 rear-left
        int(((t + r) + p) - y),  # M4 front-left
    ]
    assert u == [29504, 29496, 30506, 30494]


def test_mixer_sums_round_in_float32() -> None:
    # At 131 070 the float32 spacing is 2^-7: the partial sums round, which double sums would not.
    control = Control(F(0))
    control.roll, control.pitch, control.yaw, control.thrust = -32767, 32767, 32767, F(65535.0)
    u = [0, 0, 0, 0]
    LegacyMixer().power_distribution_legacy(control, u)
    t, r, p, y = F(65535), F(-16383), F(16383), F(32767)
    assert u[0] == int(((t - r) + p) + y) == 131068


def test_cap_removes_the_excess_from_every_motor() -> None:
    pwm = [0, 0, 0, 0]
    assert power_distribution_cap([70000, 60000, 50000, -10], pwm) is True
    assert pwm == [65535, 55535, 45535, 0]


def test_cap_leaves_commands_in_range_and_lifts_negatives_to_idle() -> None:
    pwm = [0, 0, 0, 0]
    assert power_distribution_cap([65535, 100, 0, -5], pwm) is False
    assert pwm == [65535, 100, 0, 0]


# ------------------------------------------------------------------ motors.c
@pytest.mark.parametrize(
    ("cmd", "at_42", "at_37"), [(7000, 12075, 13707), (36000, 35861, 40708), (65535, 48057, 54551)]
)
def test_cubic_battery_law_matches_the_reference_table(cmd: int, at_42: int, at_37: int) -> None:
    comp = CubicCompensation("2.1+")
    assert int(comp.motors_compensate_battery_voltage(cmd, F(4.2))) == at_42
    assert int(comp.motors_compensate_battery_voltage(cmd, F(3.7))) == at_37


def test_cubic_battery_law_switches_the_motor_off_below_thrust_min_and_2_volts() -> None:
    comp = CubicCompensation("2.1+")
    assert comp.motors_compensate_battery_voltage(6999, F(4.2)) == 0
    assert comp.motors_compensate_battery_voltage(-500, F(4.2)) == 0
    assert comp.motors_compensate_battery_voltage(36000, F(1.9)) == 0


def test_cubic_folded_constants_have_the_spec_bits() -> None:
    k = CubicCompensation("2.1+").k
    got = {
        "c0": bits(k[M.K_C0]), "THRUST_MIN": bits(k[M.K_THRUST_MIN]), "0.12f": bits(k[M.K_THRUST_MAX]),
        "K_3c3": bits(k[M.K_3C3]), "p": bits(k[M.K_P]), "r": bits(k[M.K_R]), "K_ppp": bits(k[M.K_PPP]),
        "K_c2c1": bits(k[M.K_C2C1]), "K_6c3c3": bits(k[M.K_6C3C3]), "K_rp3": bits(k[M.K_RP3]),
    }  # fmt: skip
    assert got == {
        "c0": 0xBCCAE0C4, "THRUST_MIN": 0x3C5200D2, "0.12f": 0x3DF5C28F, "K_3c3": 0x3CA68BDF,
        "p": 0x3FA8AF85, "r": 0x404D5E78, "K_ppp": 0x40127B65, "K_c2c1": 0xBAE51961,
        "K_6c3c3": 0x39907797, "K_rp3": 0x404C3058,
    }  # fmt: skip


def test_cubic_law_inverts_the_thrust_curve() -> None:
    """u(cmd) solves c0 + c1 u + c2 u^2 + c3 u^3 = cmd/65535 * 0.12 (platform_defaults_cf2.h, 2.1+), and the
    returned PWM is 65535 * u / v."""
    c0, c1, c2, c3 = -0.02476537915958403, 0.06523793527519485, -0.026792504967750107, 0.006776789303971145
    comp = CubicCompensation("2.1+")
    for cmd in (7000, 20000, 40000, 65535):
        u = float(comp.motors_compensate_battery_voltage(cmd, F(4.0)) / F(65535.0)) * 4.0
        assert c0 + c1 * u + c2 * u**2 + c3 * u**3 == pytest.approx(cmd / 65535 * 0.12, rel=2e-5)


def test_quadratic_battery_law_matches_the_reference_table() -> None:
    comp = QuadraticCompensation()
    assert int(comp.motors_compensate_battery_voltage(36000, F(4.2))) == 34681
    assert int(comp.motors_compensate_battery_voltage(36000, F(3.7))) == 39367


def test_quadratic_battery_law_passes_the_command_below_2_volts() -> None:
    assert QuadraticCompensation().motors_compensate_battery_voltage(36000, F(1.5)) == F(36000)


def test_quadratic_law_is_the_60_gram_polynomial() -> None:
    comp = QuadraticCompensation()
    g = 50000 / 65536 * 60
    expected = 65535 * (-0.0006239 * g * g + 0.088 * g) / 3.9
    assert float(comp.motors_compensate_battery_voltage(50000, F(3.9))) == pytest.approx(expected, rel=1e-6)


def test_other_propeller_sets_use_their_own_coefficients() -> None:
    legacy = CubicCompensation("legacy")
    c0, c1, c2, c3 = -0.014830744918356092, 0.04724465241828281, -0.01847364358025878, 0.005960923942142
    u = float(legacy.motors_compensate_battery_voltage(40000, F(4.0)) / F(65535.0)) * 4.0
    assert c0 + c1 * u + c2 * u**2 + c3 * u**3 == pytest.approx(40000 / 65535 * 0.12, rel=2e-5)
    upgrade = CubicCompensation("thrust-upgrade")
    c0, c1, c2, c3 = 0.006728127583707208, 0.01011557616217668, 0.010263198062061085, 0.0028358638322392503
    u = float(upgrade.motors_compensate_battery_voltage(40000, F(4.0)) / F(65535.0)) * 4.0
    # float32 Cardano loses more digits with this set's coefficients (r - p^2 < 0)
    assert c0 + c1 * u + c2 * u**2 + c3 * u**3 == pytest.approx(40000 / 65535 * 0.18, rel=2e-4)
    assert math.isfinite(u)


def test_cap_angle_refuses_an_angle_it_could_never_wrap() -> None:
    assert cap_angle(F(1e12), F(180.0), F(360.0)) == (F(0.0), False)  # the caller reports it


@pytest.mark.parametrize(("release", "resets"), [("2023.11", True), ("2026.08", False)])
def test_roll_and_pitch_in_rate_mode_reset_their_attitude_pid_only_in_2023_11(release, resets) -> None:
    # docs/FIRMWARE.md §14: in rate mode 2023.11 resets that axis's attitude PID every attitude tick; 2026.08
    # only overrides the rate setpoint, so its attitude PID keeps integrating the attitude error.
    from crazyflie_twin.controller_pid import ControllerPid
    from crazyflie_twin.params import parameter_defaults
    from crazyflie_twin.profiles import get_profile
    from crazyflie_twin.stabilizer_types import MODE_ABS, MODE_VELOCITY, SensorData, Setpoint, State

    zero = F(0.0)
    ctl = ControllerPid(get_profile(release))
    ctl.controller_pid_init(parameter_defaults(release))
    setpoint, state, sensors, control = Setpoint(zero), State(zero), SensorData(zero), Control(zero)
    setpoint.mode = (MODE_ABS, MODE_ABS, MODE_ABS, MODE_VELOCITY, MODE_VELOCITY, MODE_ABS, 0)
    setpoint.thrust = F(30000.0)
    state.attitude.roll, state.attitude.pitch = F(5.0), F(-3.0)  # an attitude error on both axes
    for step in range(1, 21):
        ctl.controller_pid(control, setpoint, sensors, state, step)
    roll_pid, pitch_pid = ctl.pid("pid_roll"), ctl.pid("pid_pitch")
    if resets:
        assert (roll_pid[P.INTEG], roll_pid[P.ERROR], pitch_pid[P.INTEG], pitch_pid[P.ERROR]) == (zero,) * 4
    else:
        assert roll_pid[P.INTEG] != zero and pitch_pid[P.INTEG] != zero
