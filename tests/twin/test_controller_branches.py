"""What the firmware-made controller vectors do not reach: the clamps, the thrust <= 0 reset, the rate gates,
the non-position branches (2023.11's and 2026.08's), the yaw modes, Brescianini's thrust reduction, rate
limits, yaw heuristic and mixing. Expected values come from the firmware files' definitions (bounds, reset
values, documented formulas, evaluated independently in float64 where they are not exact), and every case
runs in both engines; a random drive over all mode combinations then checks the engines agree bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from crazyflie_twin import controller_arrays as ca
from crazyflie_twin import controller_brescianini as cb
from crazyflie_twin import controller_mellinger as cm

from harness.batch.controllers import compile_controller_kernels

f32 = np.float32
ENGINES = ("python", "compiled")
RELEASES = ("2023.11", "2026.08")
POSITION = dict(x=ca.MODE_ABS, y=ca.MODE_ABS, z=ca.MODE_ABS, yaw=ca.MODE_ABS)


@pytest.fixture(scope="module")
def compiled() -> dict:
    return compile_controller_kernels()


class Rig:
    """One controller of one release in one engine, with its arrays."""

    def __init__(self, module, release: str, engine: str, compiled: dict) -> None:
        name = "controller_mellinger" if module is cm else "controller_brescianini"
        self.kernel = getattr(module, name) if engine == "python" else compiled[name]
        self.variant = module.variant(release)
        self.s = module.make_state()
        self.g = module.default_gains(release)
        self.control = ca.make_control()
        self.sp = ca.make_setpoint()
        self.modes = ca.make_modes(**POSITION)
        self.st = ca.make_state()
        self.st[ca.ST_QW] = 1.0
        self.se = ca.make_sensors()
        self.se[ca.SE_ACC_Z] = 1.0
        self.step = 0

    def tilt_about_x(self, deg: float) -> None:
        half = math.radians(deg) / 2.0
        self.st[ca.ST_QX], self.st[ca.ST_QY], self.st[ca.ST_QZ], self.st[ca.ST_QW] = (
            math.sin(half), 0.0, 0.0, math.cos(half)
        )  # fmt: skip

    def run(self, ticks: int) -> None:
        with np.errstate(all="ignore"):
            for _ in range(ticks):
                self.kernel(self.variant, self.s, self.g, self.control, self.sp, self.modes, self.st, self.se,
                            self.step)  # fmt: skip
                self.step += 1


def rigs(module, compiled):
    for release in RELEASES:
        for engine in ENGINES:
            yield release, Rig(module, release, engine, compiled)


# -- Mellinger --------------------------------------------------------------------------------------------


def test_mellinger_position_integrators_stop_at_their_ranges(compiled) -> None:
    """i_error_{x,y} clamp to +-i_range_xy (2.0), i_error_z to +-i_range_z (0.4); one attitude tick adds
    r_error * dt with dt = 1/500 s."""
    for release, rig in rigs(cm, compiled):
        rig.sp[ca.SP_X], rig.sp[ca.SP_Y], rig.sp[ca.SP_Z] = 0.5, -0.25, 0.1
        rig.run(1)
        assert rig.s[cm.S_I_ERROR_X] == f32(0.5) * cm.DT, release
        assert rig.s[cm.S_I_ERROR_Y] == f32(-0.25) * cm.DT
        rig.sp[ca.SP_X], rig.sp[ca.SP_Y], rig.sp[ca.SP_Z] = 1000.0, -1000.0, 1000.0
        rig.run(20)
        assert rig.s[cm.S_I_ERROR_X] == f32(2.0), release
        assert rig.s[cm.S_I_ERROR_Y] == f32(-2.0)
        assert rig.s[cm.S_I_ERROR_Z] == f32(0.4)


def test_mellinger_attitude_integrators_stop_at_their_ranges(compiled) -> None:
    """i_error_m_{x,y} clamp to +-i_range_m_xy, i_error_m_z to +-i_range_m_z (set small here so a few ticks
    reach them); they integrate -eR * dt."""
    for release, rig in rigs(cm, compiled):
        rig.g[cm.G_I_RANGE_M_XY] = 0.01
        rig.g[cm.G_I_RANGE_M_Z] = 0.02
        rig.g[cm.G_KI_M_XY] = 1.0
        rig.tilt_about_x(30.0)  # eR.x > 0 -> i_error_m_x decreases
        rig.sp[ca.SP_YAW] = 20.0
        rig.run(2)
        assert -0.01 < rig.s[cm.S_I_ERROR_M_X] < 0.0, release
        assert 0.0 < abs(rig.s[cm.S_I_ERROR_M_Z]) < 0.02
        rig.run(80)
        assert rig.s[cm.S_I_ERROR_M_X] == -f32(0.01), release
        assert abs(rig.s[cm.S_I_ERROR_M_Z]) == f32(0.02)
        assert abs(rig.s[cm.S_I_ERROR_M_Y]) <= f32(0.01)  # the yaw error couples into pitch


def test_mellinger_moments_clamp_to_32000_and_truncate(compiled) -> None:
    """roll/pitch/yaw = int16(clamp(M, -32000, 32000)), yaw = -M.z: a 60 deg roll error and a 90 deg yaw
    error saturate them; the restoring roll moment of a body rolled about +x is negative."""
    for release, rig in rigs(cm, compiled):
        rig.sp[ca.SP_Z] = 0.0
        rig.tilt_about_x(60.0)
        rig.run(1)
        assert rig.control[ca.CTRL_ROLL] == -32000.0, release
        assert rig.s[cm.S_CMD_ROLL] == -32000.0
        assert abs(rig.control[ca.CTRL_PITCH]) < 32000.0
        level = Rig(cm, release, "python", compiled)
        level.sp[ca.SP_YAW] = 90.0
        level.run(1)
        assert level.control[ca.CTRL_YAW] == -32000.0
        # below the bound the command is the truncated moment: an integer, |value| < 32000
        level.sp[ca.SP_YAW] = 3.0
        level.run(2)
        yaw = float(level.control[ca.CTRL_YAW])
        assert yaw == int(yaw) and 0 < abs(yaw) < 32000


def test_mellinger_thrust_at_or_below_zero_zeroes_the_moments_and_resets_the_integrators(compiled) -> None:
    """thrust <= 0: roll = pitch = yaw = 0 (also the logged cmd_*) and all six integrators reset; the
    thrust itself is passed on (negative here) and the previous rates are kept."""
    for release, rig in rigs(cm, compiled):
        rig.sp[ca.SP_X], rig.sp[ca.SP_Z], rig.sp[ca.SP_YAW] = 0.3, 0.2, 10.0
        rig.tilt_about_x(5.0)
        rig.se[ca.SE_GYRO_X] = 20.0
        rig.run(10)
        integrators = [cm.S_I_ERROR_X, cm.S_I_ERROR_Z, cm.S_I_ERROR_M_X, cm.S_I_ERROR_M_Z]
        assert all(rig.s[i] != 0.0 for i in integrators), release
        rig.sp[ca.SP_Z] = -100.0  # the z PID asks for a negative force
        rig.run(2)
        assert rig.control[ca.CTRL_THRUST] < 0.0
        assert rig.s[cm.S_CMD_THRUST] == rig.control[ca.CTRL_THRUST]
        for i in (ca.CTRL_ROLL, ca.CTRL_PITCH, ca.CTRL_YAW):
            assert rig.control[i] == 0.0
        for i in (cm.S_CMD_ROLL, cm.S_CMD_PITCH, cm.S_CMD_YAW):
            assert rig.s[i] == 0.0
        for i in (cm.S_I_ERROR_X, cm.S_I_ERROR_Y, cm.S_I_ERROR_Z, cm.S_I_ERROR_M_X, cm.S_I_ERROR_M_Y,
                  cm.S_I_ERROR_M_Z):  # fmt: skip
            assert rig.s[i] == 0.0, (release, i)
        # radians(): (M_PI_F / 180.0f) * deg, untouched by the reset
        assert rig.s[cm.S_PREV_OMEGA_ROLL] == (f32(math.pi) / f32(180.0)) * f32(20.0)
        # z in modeDisable with a zero setpoint thrust: the same reset
        rig.sp[ca.SP_Z] = 0.2
        rig.run(10)
        rig.modes[ca.MODE_Z] = ca.MODE_DISABLE
        rig.sp[ca.SP_THRUST] = 0.0
        rig.run(2)
        assert rig.control[ca.CTRL_THRUST] == 0.0
        assert rig.s[cm.S_I_ERROR_X] == 0.0 and rig.control[ca.CTRL_ROLL] == 0.0


def test_mellinger_runs_at_500_hz(compiled) -> None:
    """On odd steps only controlMode is written; control_t and the memory keep their values."""
    for release, rig in rigs(cm, compiled):
        rig.sp[ca.SP_X] = 0.3
        rig.run(1)
        before_s, before_c = rig.s.copy(), rig.control.copy()
        rig.control[ca.CTRL_MODE] = 7.0
        rig.sp[ca.SP_X] = -0.3
        rig.run(1)  # step 1
        assert rig.control[ca.CTRL_MODE] == ca.CONTROL_MODE_LEGACY, release
        np.testing.assert_array_equal(rig.control, before_c)
        np.testing.assert_array_equal(rig.s, before_s)
        rig.run(1)  # step 2
        assert rig.s[cm.S_I_ERROR_X] != before_s[cm.S_I_ERROR_X]


def test_mellinger_non_position_modes_follow_each_releases_branches(compiled) -> None:
    """x/y disabled, z and yaw modeAbs: 2023.11 still turns to the setpoint yaw (its desired axes use it),
    2026.08's "unknown combination" branch hovers and keeps the state's yaw. Both: massThrust * m g."""
    for engine in ENGINES:
        out = {}
        for release in RELEASES:
            rig = Rig(cm, release, engine, compiled)
            rig.modes = ca.make_modes(z=ca.MODE_ABS, yaw=ca.MODE_ABS)
            rig.sp[ca.SP_YAW] = 90.0
            rig.run(1)
            out[release] = rig.control.copy()
            hover = f32(132000.0) * (cm.CF_MASS[release] * f32(9.81))
            assert rig.control[ca.CTRL_THRUST] == hover, (engine, release)
        assert out["2023.11"][ca.CTRL_YAW] == -32000.0
        assert out["2026.08"][ca.CTRL_YAW] == 0.0
        assert out["2026.08"][ca.CTRL_ROLL] == 0.0 and out["2026.08"][ca.CTRL_PITCH] == 0.0


def test_mellinger_manual_mode(compiled) -> None:
    """roll/pitch modeAbs, z modeDisable: the thrust is the setpoint's; a level setpoint on a level body asks
    for no moment, a +10 deg roll setpoint for a positive roll (2026.08: the commanded quaternion's axes;
    2023.11: the force direction from -sin(roll))."""
    for release, rig in rigs(cm, compiled):
        rig.modes = ca.make_modes(roll=ca.MODE_ABS, pitch=ca.MODE_ABS, yaw=ca.MODE_ABS)
        rig.sp[ca.SP_THRUST] = 30000.0
        rig.run(1)
        assert rig.control[ca.CTRL_THRUST] == 30000.0, release
        assert (rig.control[ca.CTRL_ROLL], rig.control[ca.CTRL_PITCH], rig.control[ca.CTRL_YAW]) == (0, 0, 0)
        rig.sp[ca.SP_ROLL] = 10.0
        rig.run(2)
        assert rig.control[ca.CTRL_ROLL] > 1000.0
        assert abs(rig.control[ca.CTRL_PITCH]) < 50.0
    # pitch: 2026.08's commanded quaternion (with the legacy pitch sign) tilts the same way as 2023.11's force
    # direction (-sinf(pitch), ...): the same sign of pitch command in both releases
    for engine in ENGINES:
        pitch = {}
        for release in RELEASES:
            rig = Rig(cm, release, engine, compiled)
            rig.modes = ca.make_modes(roll=ca.MODE_ABS, pitch=ca.MODE_ABS, yaw=ca.MODE_ABS)
            rig.sp[ca.SP_THRUST], rig.sp[ca.SP_PITCH] = 30000.0, 10.0
            rig.run(1)
            pitch[release] = float(rig.control[ca.CTRL_PITCH])
            assert abs(pitch[release]) > 1000.0 and abs(rig.control[ca.CTRL_ROLL]) < 50.0
        assert np.sign(pitch["2023.11"]) == np.sign(pitch["2026.08"]), pitch


def test_mellinger_yaw_modes(compiled) -> None:
    """modeVelocity: desired yaw = state yaw + rate * dt; a setpoint quaternion (yaw and quat modes:
    disabled / modeAbs) gives the same command as the same yaw in modeAbs (to a count: atan2f's rounding)."""
    for release in RELEASES:
        for engine in ENGINES:
            abs_yaw = Rig(cm, release, engine, compiled)
            abs_yaw.sp[ca.SP_YAW] = 5.0
            abs_yaw.run(1)
            quat = Rig(cm, release, engine, compiled)
            quat.modes[ca.MODE_YAW] = ca.MODE_DISABLE
            quat.modes[ca.MODE_QUAT] = ca.MODE_ABS
            half = math.radians(5.0) / 2.0
            quat.sp[ca.SP_QZ], quat.sp[ca.SP_QW] = math.sin(half), math.cos(half)
            quat.run(1)
            assert abs(quat.control[ca.CTRL_YAW] - abs_yaw.control[ca.CTRL_YAW]) <= 1.0
            assert abs(abs_yaw.control[ca.CTRL_YAW]) > 1000.0
            vel = Rig(cm, release, engine, compiled)
            vel.modes[ca.MODE_YAW] = ca.MODE_VELOCITY
            vel.st[ca.ST_YAW] = 4.0
            vel.sp[ca.SP_RATE_YAW] = 500.0  # 4 deg + 500 deg/s * 2 ms = 5 deg
            vel.se[ca.SE_GYRO_Z] = 500.0  # the body turns as commanded: no rate error
            vel.sp[ca.SP_YAW] = -170.0  # ignored in modeVelocity
            vel.run(1)
            assert abs(vel.control[ca.CTRL_YAW] - abs_yaw.control[ca.CTRL_YAW]) <= 1.0


# -- Brescianini -------------------------------------------------------------------------------------------


def test_brescianini_collective_thrust_bounds(compiled) -> None:
    """The collective command is constrained to [coll_min, coll_max] = [1, 18] m/s², thrustSi = that * CF_MASS
    of the release."""
    for release, rig in rigs(cb, compiled):
        rig.sp[ca.SP_Z] = -100.0
        rig.run(1)
        assert rig.control[ca.CTRL_THRUST_SI] == f32(1.0) * cb.CF_MASS[release], release
        assert rig.control[ca.CTRL_MODE] == ca.CONTROL_MODE_FORCE_TORQUE
        rig.sp[ca.SP_Z] = 100.0
        rig.run(10)
        assert rig.control[ca.CTRL_THRUST_SI] == f32(18.0) * cb.CF_MASS[release]


def _reduced_collective(ax: float, az: float, r22: float, f: float = 0.25, coll_max: float = 18.0) -> float:
    """The file's thrust reduction in float64: r in [0, 1] with
    coll_max^2 = (r x)^2 + (r f z + (1-f) z + g)^2, z = az - g; then the constrained collective
    ((r f + 1 - f) z + g) / R22."""
    g = 9.81
    z = az - g
    a = ax * ax + (z * f) ** 2
    b = 2 * z * f * ((1 - f) * z + g)
    c = max(coll_max**2 - ((1 - f) * z + g) ** 2, 0.0)
    r = min(max((-b + math.sqrt(b * b + 4 * a * c)) / (2 * a), 0.0), 1.0)
    return min(max(((r * f + (1 - f)) * z + g) / r22, 1.0), coll_max)


def test_brescianini_thrust_reduction(compiled) -> None:
    """Both clamped desired accelerations (x = z = 18) on a body tilted 15 deg exceed coll_max once divided
    by R22: the reduction scales x and part of z so the thrust magnitude is coll_max."""
    for release, rig in rigs(cb, compiled):
        rig.sp[ca.SP_X], rig.sp[ca.SP_Z] = 100.0, 100.0
        rig.tilt_about_x(15.0)
        rig.run(1)
        r22 = float(rig.st[ca.ST_QW]) ** 2 - float(rig.st[ca.ST_QX]) ** 2
        want = _reduced_collective(18.0, 18.0, r22)
        assert want < 17.9  # the reduction matters here (without it: 18)
        got = float(rig.control[ca.CTRL_THRUST_SI]) / float(cb.CF_MASS[release])
        assert got == pytest.approx(want, rel=2e-6), release


def test_brescianini_rate_limits(compiled) -> None:
    """A fast attitude time constant (ctrlAtt.tau_rp) asks for more than omega_rp_max = 30 rad/s: all rates
    are scaled so the largest is at its limit."""
    for release, rig in rigs(cb, compiled):
        rig.g[cb.PARAMETERS["ctrlAtt.tau_rp"]] = 0.001
        rig.tilt_about_x(10.0)
        rig.run(1)
        assert float(rig.s[cb.S_CONTROL_OMEGA_X]) == pytest.approx(-30.0, rel=1e-6), release


def test_brescianini_yaw_heuristic_differs_between_releases(compiled) -> None:
    """Yaw command against a yaw rate above heuristic_yaw = 5 rad/s: the command becomes the limit in the
    direction of the rotation, omega_rp_max = 30 in 2023.11 (then scaled by 30/omega_yaw_max = 3, which
    also divides the roll command by 3), omega_yaw_max = 10 in 2026.08."""
    for engine in ENGINES:
        omega = {}
        for release in RELEASES:
            rig = Rig(cb, release, engine, compiled)
            rig.sp[ca.SP_YAW] = -90.0
            rig.tilt_about_x(10.0)
            rig.se[ca.SE_GYRO_Z] = math.degrees(6.0)
            rig.run(1)
            omega[release] = rig.s[: cb.S_CONTROL_THRUST].astype(np.float64)
            assert rig.s[cb.S_CONTROL_OMEGA_Z] == f32(10.0), (engine, release)
        assert omega["2026.08"][0] < -0.1
        assert omega["2023.11"][0] == pytest.approx(omega["2026.08"][0] / 3.0, rel=1e-6)


def test_brescianini_mixing_factor(compiled) -> None:
    """ctrlAtt.mixing_factor: 0 = reduced attitude only (yaw not controlled), 1 = full, between: the yaw
    part of the error rotation scaled by it (a 30 deg yaw error -> 2/tau_rp * sin(mixing * 15 deg))."""
    for release in RELEASES:
        for engine in ENGINES:
            for mixing in (0.0, 0.5, 1.0):
                rig = Rig(cb, release, engine, compiled)
                rig.g[cb.PARAMETERS["ctrlAtt.mixing_factor"]] = mixing
                rig.sp[ca.SP_YAW] = 30.0
                rig.run(1)
                want = 2.0 / 0.25 * math.sin(math.radians(mixing * 15.0))
                assert float(rig.s[cb.S_CONTROL_OMEGA_Z]) == pytest.approx(want, rel=2e-6, abs=1e-7)


def test_brescianini_outer_loop_at_100_hz_rate_loop_every_tick(compiled) -> None:
    """The desired rates and thrust change only on steps divisible by 10; the torques follow the gyro every
    tick; z in modeDisable gives zero thrust and torques."""
    for release, rig in rigs(cb, compiled):
        rig.sp[ca.SP_X] = 0.5
        rig.run(1)
        held = rig.s[: cb.S_CONTROL_THRUST + 1].copy()
        torque = rig.control[ca.CTRL_TORQUE_X]
        rig.sp[ca.SP_X] = -0.5
        rig.se[ca.SE_GYRO_X] = 30.0
        rig.run(9)  # steps 1..9
        np.testing.assert_array_equal(rig.s[: cb.S_CONTROL_THRUST + 1], held)
        assert rig.control[ca.CTRL_TORQUE_X] != torque, release
        rig.run(1)  # step 10
        assert rig.s[cb.S_CONTROL_OMEGA_Y] != held[cb.S_CONTROL_OMEGA_Y]
        rig.modes[ca.MODE_Z] = ca.MODE_DISABLE
        rig.run(1)
        assert list(rig.control[ca.CTRL_THRUST_SI : ca.CTRL_TORQUE_Z + 1]) == [0.0, 0.0, 0.0, 0.0]


# -- the engines agree everywhere -------------------------------------------------------------------------

MODE_COMBOS = [
    POSITION,
    dict(z=ca.MODE_ABS, yaw=ca.MODE_ABS),
    dict(z=ca.MODE_ABS, yaw=ca.MODE_VELOCITY),
    dict(roll=ca.MODE_ABS, pitch=ca.MODE_ABS, yaw=ca.MODE_VELOCITY),
    dict(roll=ca.MODE_ABS, pitch=ca.MODE_ABS, quat=ca.MODE_ABS),
    dict(x=ca.MODE_ABS, y=ca.MODE_ABS, z=ca.MODE_ABS, quat=ca.MODE_ABS),
    {},
]


@pytest.mark.parametrize("module", [cm, cb], ids=["mellinger", "brescianini"])
@pytest.mark.parametrize("release", RELEASES)
def test_plain_python_and_compiled_agree_bit_for_bit_on_a_random_drive(module, release, compiled) -> None:
    """600 ticks of random setpoints, states (any attitude), sensors, mode combinations and gains (mixing
    factors between 0 and 1 included), with occasional NaN and huge values: the state and control_t of the
    two engines are the same bits after every tick."""
    rng = np.random.default_rng(23)
    a = Rig(module, release, "python", compiled)
    b = Rig(module, release, "compiled", compiled)
    scale = rng.uniform(0.5, 1.5, size=a.g.shape).astype(np.float32)
    if module is cb:
        scale[cb.G_MIXING_FACTOR] = 0.4
    a.g *= scale
    b.g[:] = a.g
    for tick in range(600):
        if tick % 25 == 0:
            modes = ca.make_modes(**MODE_COMBOS[(tick // 25) % len(MODE_COMBOS)])
            a.modes[:] = modes
        sp = rng.normal(0.0, 2.0, ca.SETPOINT_FIELDS).astype(np.float32)
        sp[ca.SP_YAW] *= 60.0
        sp[ca.SP_THRUST] = abs(sp[ca.SP_THRUST]) * 20000.0
        st = rng.normal(0.0, 1.0, ca.STATE_FIELDS).astype(np.float32)
        q = rng.normal(size=4)
        st[ca.ST_QX : ca.ST_QW + 1] = q / np.linalg.norm(q)
        se = rng.normal(0.0, 100.0, ca.SENSOR_FIELDS).astype(np.float32)
        if tick % 97 == 13:
            sp[rng.integers(ca.SETPOINT_FIELDS)] = np.nan
        if tick % 89 == 7:
            se[rng.integers(ca.SENSOR_FIELDS)] = 3e38
        a.sp[:], a.st[:], a.se[:] = sp, st, se
        for rig in (b,):
            rig.sp[:], rig.st[:], rig.se[:], rig.modes[:] = a.sp, a.st, a.se, a.modes
        a.run(1)
        b.run(1)
        assert a.s.tobytes() == b.s.tobytes(), tick
        assert a.control.tobytes() == b.control.tobytes(), tick
