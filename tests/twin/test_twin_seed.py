"""The seed-simulink profile: the paper's Simulink controller, NOT the firmware. No firmware vectors exist for
it; these tests pin the quirks it reproduces (docs/SEED_MODEL.md §2, §4, §7), with expected values computed
here
from the documented formulas."""

from __future__ import annotations

import math

import pytest
import twin_vectors  # noqa: F401  (puts fmu_src on the path for a plain checkout)
from crazyflie_twin import Stabilizer
from crazyflie_twin import pid as P
from crazyflie_twin.attitude_pid_controller import saturate_int16_floor
from crazyflie_twin.pid import new_pid, pid_init, pid_update
from crazyflie_twin.power_distribution_quadrotor import power_distribution_seed
from crazyflie_twin.stabilizer_types import Control

A = math.exp(-2.0 * math.pi * 116.0 / 1000.0)  # the 116 Hz block's pole, Ts = 1 ms


def at_rest(twin: Stabilizer) -> None:
    for name in ("x", "y", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r"):
        setattr(twin, name, 0.0)
    twin.z = 0.5
    twin.vbat = 3.7


@pytest.mark.parametrize(
    ("value", "expected"),
    [(2.7, 2), (-0.5, -1), (-2.0, -2), (40000.0, 32767), (-40000.0, -32768), (-32768.4, -32768)],
)
def test_int16_cast_floors_and_saturates_to_the_full_range(value: float, expected: int) -> None:
    assert saturate_int16_floor(value) == expected


def test_gyro_block_has_dc_gain_0_349() -> None:
    twin = Stabilizer("seed-simulink")
    at_rest(twin)
    twin.p = math.radians(100.0)
    for _ in range(200):
        twin.tick()
    dc_gain = (1.0 - A) / (1.0 + A)
    assert dc_gain == pytest.approx(0.349, abs=5e-4)
    assert twin.gyro_x == pytest.approx(100.0 * dc_gain, rel=1e-12)


def test_gyro_block_delays_one_sample_and_passes_nyquist_at_gain_one() -> None:
    twin = Stabilizer("seed-simulink")
    at_rest(twin)
    twin.q = math.radians(10.0)
    twin.tick()
    assert twin.gyro_y == 0.0  # y[0] = (1 - a) x[0] = 0
    twin.tick()
    assert twin.gyro_y == pytest.approx((1.0 - A) * 10.0, rel=1e-12)
    twin = Stabilizer("seed-simulink")
    at_rest(twin)
    out = []
    for k in range(400):
        twin.r = math.radians(10.0 if k % 2 == 0 else -10.0)
        twin.tick()
        out.append(twin.gyro_z)
    assert max(abs(v) for v in out[-50:]) == pytest.approx(10.0, rel=1e-9)  # |H(-1)| = (1-a)/(1-a)


def test_loops_run_at_zero_offset_phases() -> None:
    """Position and attitude run at tick 1 (t = 0); the firmware's first position tick is step 10."""
    seed, firmware = Stabilizer("seed-simulink"), Stabilizer("2026.08")
    for twin in (seed, firmware):
        at_rest(twin)
        twin.tick()
    assert seed.cmd_thrust == 36000.0 and firmware.cmd_thrust == 0.0
    # attitude hits at ticks 1, 3, 5 (t = 0, 2, 4 ms): the rate setpoint changes then and holds in between
    seed = Stabilizer("seed-simulink")
    at_rest(seed)
    seed.roll = math.radians(2.0)
    seen = []
    for _ in range(6):
        seed.tick()
        seen.append(seed.rate_sp_roll)
    assert seen[0] != 0.0 and seen[1] == seen[0] and seen[2] != seen[1] and seen[3] == seen[2]


def test_integrator_limit_acts_after_the_integrator_and_the_state_winds_up() -> None:
    pid = new_pid(float, True, False)
    pid_init(pid, 0.0, 0.0, 2.0, 0.0, 0.0, 0.01, 100.0, 20.0, False)
    pid[P.I_LIMIT] = 5.0
    for _ in range(20):
        out = pid_update(pid, 100.0, 0.0, False, True)
    assert pid[P.INTEG] == pytest.approx(20.0) and out == 10.0  # state 20, output uses sat(20) = 5
    for _ in range(10):
        out = pid_update(pid, -100.0, 0.0, False, True)
    assert pid[P.INTEG] == pytest.approx(10.0) and out == 10.0  # still saturated after 10 reversed steps


def test_mixer_halves_with_floor_and_sums_in_double() -> None:
    control = Control(0.0)
    control.roll, control.pitch, control.yaw, control.thrust = -3, 5, 7, 30000.25
    u = [0.0] * 4
    power_distribution_seed(control, u)
    r, p, y = -2, 2, 7  # floor(-1.5) = -2, floor(2.5) = 2
    assert u == [30000.25 - r + p + y, 30000.25 - r - p - y, 30000.25 + r - p + y, 30000.25 + r + p - y]


def test_battery_law_is_the_60_gram_quadratic_in_double_saturated() -> None:
    twin = Stabilizer("seed-simulink")
    at_rest(twin)
    twin.vbat = 3.76
    twin.tick()  # thrust 36000, no error: all four mixer outputs are 36000
    g = 60.0 * 36000 / 65536.0
    expected = 65535.0 * (-0.0006239 * g * g + 0.088 * g) / 3.76
    assert twin.pwm1 == pytest.approx(expected, rel=1e-12)
    assert twin.m1 == round(expected) and isinstance(twin.pwm1, float)
    twin.vbat = 0.5  # the quadratic would give far above 65535: saturated
    twin.tick()
    assert twin.pwm1 == 65535.0


def test_mixer_output_is_held_between_attitude_hits_while_the_voltage_is_followed() -> None:
    twin = Stabilizer("seed-simulink")
    at_rest(twin)
    twin.tick()
    u_first = (twin.u1, twin.u2)
    twin.vbat = 3.5
    twin.z = 0.4  # a new error, but tick 2 is no attitude hit
    twin.tick()
    assert (twin.u1, twin.u2) == u_first
    g = 60.0 * u_first[0] / 65536.0
    assert twin.pwm1 == pytest.approx(65535.0 * (-0.0006239 * g * g + 0.088 * g) / 3.5, rel=1e-12)


def test_no_zero_thrust_reset() -> None:
    """With the null setpoint the firmware zeroes and resets everything each tick; the seed keeps its loops
    running (and its integrators) at zero thrust."""
    seed, firmware = Stabilizer("seed-simulink"), Stabilizer("2026.08")
    for twin in (seed, firmware):
        at_rest(twin)
        twin.sp_active = False
        twin.p = math.radians(30.0)
        for _ in range(20):
            twin.tick()
    assert firmware.cmd_roll == 0 and firmware.m1 == 0
    assert seed.cmd_thrust == 0.0 and seed.cmd_roll != 0
    assert seed._controller.pid("pid_roll_rate")[P.INTEG] != 0.0


def test_yaw_rate_ki_is_the_papers_16_67() -> None:
    twin = Stabilizer("seed-simulink")
    assert twin._controller.pid("pid_yaw_rate")[P.KI] == 16.67
    assert Stabilizer("2026.08")._controller.pid("pid_yaw_rate")[P.KI] == pytest.approx(16.7, rel=1e-7)
