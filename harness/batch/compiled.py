"""The models' scalar kernels compiled with numba, and the loops that run them over the lanes.

The kernels are the scalar models' own functions (crazyflie_plant.kernels; the twin's pid.py and filter.py):
plain Python over floats and the twin's state arrays, which the FMUs run as they are. Here each one is
compiled in nopython mode with the other kernels it calls bound to their compiled versions under the same
global names, so a lane runs the scalar model's arithmetic, operation for operation. No fastmath: numba then
emits IEEE operations in source order and LLVM contracts no multiply-add into an FMA
(tests/batch/test_batch_compiled.py checks the machine code), and math.sqrt, sin, cos and atan2 are the C
library's, as Python's math module calls them.
"""

from __future__ import annotations

import types
from collections.abc import Callable

import numba
import numpy as np
from crazyflie_plant import battery, effects, ground, kernels, rigid_body, rotors, thrust
from crazyflie_twin import attitude_pid_controller as twin_attitude
from crazyflie_twin import controller_pid as twin_controller
from crazyflie_twin import filter as twin_filter
from crazyflie_twin import motors as twin_motors
from crazyflie_twin import pid as twin_pid
from crazyflie_twin import position_controller_pid as twin_position
from crazyflie_twin import power_distribution_quadrotor as twin_mixer

_OPTIONS = {"nogil": True, "cache": False, "fastmath": False, "error_model": "numpy"}


def compile_kernel(func: Callable, callees: dict[str, Callable]) -> Callable:
    """func compiled by numba with the globals named in callees replaced by those (compiled) functions."""
    globals_ = dict(func.__globals__)
    globals_.update(callees)
    clone = types.FunctionType(func.__code__, globals_, func.__name__, func.__defaults__, func.__closure__)
    return numba.njit(**_OPTIONS)(clone)


def _plant_kernels() -> dict[str, Callable]:
    leaves = {
        "_wrench": compile_kernel(rotors.body_wrench, {}),
        "_lag_stages": compile_kernel(rotors.lag_stages, {}),
        "_against_spin": compile_kernel(rotors.yaw_sums, {}),
        "touchdown": compile_kernel(ground.touchdown, {}),
        "rates": compile_kernel(kernels.rates, {}),
        "quat_to_euler": compile_kernel(rigid_body.quat_to_euler, {}),
    }
    stage = {
        "effects_derivative": compile_kernel(kernels.effects_derivative, leaves),
        "advance": compile_kernel(kernels.advance, {}),
        "combine": compile_kernel(kernels.combine, {}),
        "held": compile_kernel(kernels.held, {}),
    }
    seed = {
        "quat_mul": compile_kernel(rigid_body.quat_mul, {}),
        "quat_exp_rate": compile_kernel(rigid_body.quat_exp_rate, {}),
        "normalised": compile_kernel(rigid_body.normalised, {}),
    }
    seed["seed_stage"] = compile_kernel(kernels.seed_stage, {**leaves, **seed})
    return {
        **leaves,
        **stage,
        **seed,
        "seed_substep": compile_kernel(kernels.seed_substep, {**leaves, **seed}),
        "rk4_substep": compile_kernel(kernels.rk4_substep, leaves),
        "effects_substep": compile_kernel(kernels.effects_substep, {**leaves, **stage}),
    }


def _twin_kernels() -> dict[str, Callable]:
    """The PID controller's kernels, each compiled after its callees (listed leaves first)."""
    order = (
        twin_filter.lpf2p_apply, twin_filter.lpf2p_clear, twin_pid.constrain, twin_pid.wrap180,
        twin_pid.pid_reset, twin_pid.pid_update, twin_attitude.saturate_signed_int16,
        twin_attitude.saturate_int16_floor, twin_attitude.attitude_controller_correct_attitude_pid,
        twin_attitude.attitude_controller_correct_rate_pid, twin_attitude.attitude_controller_reset_all_pid,
        twin_position.yaw_sin_cos, twin_position.velocity_controller, twin_position.position_controller,
        twin_position.position_controller_reset_all_pid, twin_position.position_controller_reset_all_filters,
        twin_controller.cap_angle, twin_controller.controller_pid_reinitialize,
        twin_controller.controller_pid_reset_2023, twin_controller.controller_pid,
        twin_mixer.trunc_int32, twin_mixer.to_int32_4, twin_mixer.power_distribution_legacy,
        twin_mixer.power_distribution_cap_4, twin_motors.cubic_motor_voltage, twin_motors.cubic_compensate,
        twin_motors.quadratic_motor_voltage, twin_motors.quadratic_compensate,
    )  # fmt: skip
    done: dict[str, Callable] = {}
    for func in order:
        callees = {name: done[name] for name in func.__code__.co_names if name in done}
        done[func.__name__] = compile_kernel(func, callees)
    return done


PLANT = _plant_kernels()
LAWS = {
    "eq13_speed": compile_kernel(thrust.eq13_speed, {}),
    "cubic_speed": compile_kernel(thrust.cubic_speed, {}),
    "ocv_ir_voltage": compile_kernel(battery.ocv_ir_voltage, {}),
    "shaft_power": compile_kernel(effects.shaft_power, {}),
}
_eq13_speed = LAWS["eq13_speed"]
_cubic_speed = LAWS["cubic_speed"]
_ocv_ir_voltage = LAWS["ocv_ir_voltage"]
_shaft_power = LAWS["shaft_power"]
TWIN = _twin_kernels()
_lpf2p_apply = TWIN["lpf2p_apply"]
_controller_pid = TWIN["controller_pid"]
_legacy_mix = TWIN["power_distribution_legacy"]
_to_int32_4 = TWIN["to_int32_4"]
_cap_4 = TWIN["power_distribution_cap_4"]
_cubic_motor_voltage = TWIN["cubic_motor_voltage"]
_cubic_compensate = TWIN["cubic_compensate"]
_quadratic_motor_voltage = TWIN["quadratic_motor_voltage"]
_quadratic_compensate = TWIN["quadratic_compensate"]
_rk4_substep = PLANT["rk4_substep"]
_seed_substep = PLANT["seed_substep"]
_effects_substep = PLANT["effects_substep"]
_quat_to_euler = PLANT["quat_to_euler"]


# The lane loops' data movement: a lane's constants and state in as the kernels' flat tuples, the state,
# floor contact and Euler angles (rigid_body.quat_to_euler) back out.
@numba.njit(**_OPTIONS)
def _tuple14(a):  # noqa: ANN001, ANN202 - compiled
    return (a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12], a[13])


@numba.njit(**_OPTIONS)
def _tuple17(a):  # noqa: ANN001, ANN202 - compiled
    return (
        a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8],
        a[9], a[10], a[11], a[12], a[13], a[14], a[15], a[16],
    )  # fmt: skip


@numba.njit(**_OPTIONS)
def _state_of(y, i):  # noqa: ANN001, ANN202 - compiled
    return _tuple17(y[:, i])


@numba.njit(**_OPTIONS)
def _store_lane(y, on_ground, euler, i, yt, g):  # noqa: ANN001, ANN202, PLR0913 - compiled
    for j in range(17):
        y[j, i] = yt[j]
    on_ground[i] = g
    euler[0, i], euler[1, i], euler[2, i] = _quat_to_euler(yt[6], yt[7], yt[8], yt[9])


def _substep_lanes(substep: Callable) -> Callable:
    """A compiled loop of one substep kernel over the lanes (the kernel is a compile-time constant)."""

    @numba.njit(**_OPTIONS)
    def lanes(body, motors, y, on_ground, s, dt, lag, has_ground, euler):  # noqa: ANN001, ANN202
        for i in range(y.shape[1]):
            bt, mt, yt = _tuple14(body[i]), _tuple14(motors[i]), _state_of(y, i)
            g = on_ground[i]
            for k in range(s.shape[0]):
                yt, g = substep(bt, mt, yt, s[k, 0, i], s[k, 1, i], s[k, 2, i], dt, lag, g, has_ground)
            _store_lane(y, on_ground, euler, i, yt, g)

    return lanes


# kernels.rk4_substep (quaternion RK4) and kernels.seed_substep (the paper's seed-per-ms attitude update) on
# every lane, over len(s) substeps, in place; euler (3, N) gets the lanes' roll, pitch and yaw after them
# (rigid_body.quat_to_euler). body (N, 14), motors (N, 14): the kernels' tuples per lane (kernels.py's
# layout); y (17, N): the state, one row per component; on_ground (N,) bool; s (substeps, 3, N):
# V/V_nominal at each substep's start, middle and end.
rk4_lanes = _substep_lanes(_rk4_substep)
seed_lanes = _substep_lanes(_seed_substep)


@numba.njit(**_OPTIONS)
def eq13_lanes(pwm, v, slope, offset, gain, stops, out):  # noqa: ANN001, ANN201 - compiled
    """thrust.eq13_speed per motor and lane: pwm, out (4, N); v, slope, offset, gain, stops (N,)."""
    for i in range(v.shape[0]):
        for m in range(4):
            out[m, i] = _eq13_speed(pwm[m, i], v[i], slope[i], offset[i], gain[i], stops[i])


@numba.njit(**_OPTIONS)
def cubic_lanes(pwm, v, coeffs, inv_kt, inv_full, out):  # noqa: ANN001, ANN201 - compiled
    """thrust.cubic_speed per motor and lane; coeffs (c0, c1, c2, c3), shared."""
    c0, c1, c2, c3 = coeffs
    for i in range(v.shape[0]):
        for m in range(4):
            out[m, i] = _cubic_speed(pwm[m, i], v[i], c0, c1, c2, c3, inv_kt[i], inv_full)


@numba.njit(**_OPTIONS)
def ocv_ir_lanes(v_eq12, hover_drop, r, inv_eta, power, out):  # noqa: ANN001, ANN201 - compiled
    """battery.ocv_ir_voltage per lane; v_eq12 the time law's voltage (shared), the rest (N,)."""
    for i in range(out.shape[0]):
        out[i] = _ocv_ir_voltage(v_eq12, hover_drop[i], r[i], inv_eta[i], power[i])


@numba.njit(**_OPTIONS)
def shaft_power_lanes(gains, o1, o2, o3, o4, out):  # noqa: ANN001, ANN201 - compiled
    """effects.shaft_power per lane; gains (4, N)."""
    for i in range(out.shape[0]):
        g = (gains[0, i], gains[1, i], gains[2, i], gains[3, i])
        out[i] = _shaft_power(g, o1[i], o2[i], o3[i], o4[i])


@numba.njit(**_OPTIONS)
def effects_lanes(effects, body, structure, y, on_ground, speeds, dt, weight, has_ground, euler):  # noqa: ANN001, ANN201
    """kernels.effects_substep on every lane, over len(speeds) substeps, in place; euler (3, N) as rk4_lanes.

    effects (N, 17), body (N, 14): the kernels' constants per lane; structure (lag, drag, parasitic);
    y (17, N) the state, one row per component; on_ground (N,) bool; speeds (substeps, 3, 4, N): the
    steady-state speeds at each substep's start, middle and end; weight (N,) m·g."""
    for i in range(y.shape[1]):
        et, bt, yt = _tuple17(effects[i]), _tuple14(body[i]), _state_of(y, i)
        g = on_ground[i]
        for k in range(speeds.shape[0]):
            sp = speeds[k]
            sa = (sp[0, 0, i], sp[0, 1, i], sp[0, 2, i], sp[0, 3, i])
            sb = (sp[1, 0, i], sp[1, 1, i], sp[1, 2, i], sp[1, 3, i])
            sc = (sp[2, 0, i], sp[2, 1, i], sp[2, 2, i], sp[2, 3, i])
            yt, g = _effects_substep(et, bt, structure, yt, sa, sb, sc, dt, weight[i], g, has_ground)
        _store_lane(y, on_ground, euler, i, yt, g)


@numba.njit(**_OPTIONS)
def lpf2p_lanes(filters, offset, samples, out):  # noqa: ANN001, ANN201 - compiled
    """filter.lpf2p_apply on every lane; filters (N, K) holding the filter at offset, samples, out (N,)."""
    for i in range(filters.shape[0]):
        out[i] = _lpf2p_apply(filters[i], offset, samples[i])


@numba.njit(**_OPTIONS)
def controller_lanes(pids, c, pc, ci, pf, sp, spm, st, gyro, step):  # noqa: ANN001, ANN201 - compiled
    """controller_pid.controller_pid on every lane, in place: pids (N, 12, PID_FIELDS), c, pc, ci, sp, spm,
    st (N, fields) as controller_pid.py and stabilizer_types.py lay them out, pf the profile's switches (a
    tuple of ints), gyro (N, 3) sensorData.gyro in deg/s."""
    for i in range(pids.shape[0]):
        p = gyro[i, 0]
        q = gyro[i, 1]
        r = gyro[i, 2]
        _controller_pid(pids[i], c[i], pc[i], ci[i], pf, sp[i], spm[i], st[i], p, q, r, step)


@numba.njit(**_OPTIONS)
def _compensate(cmd, v, cubic, k):  # noqa: ANN001, ANN202 - compiled
    c = np.float32(cmd)
    if cubic:
        u, on = _cubic_motor_voltage(k, c)
        return _cubic_compensate(k, u, on, v)
    return _quadratic_compensate(c, _quadratic_motor_voltage(c), v)


@numba.njit(**_OPTIONS)
def motors_lanes(roll, pitch, yaw, thrust, v, cubic, k, forced, forced_u, u, m, capped):  # noqa: ANN001, ANN201
    """controlMotors per lane: the legacy mixer (or, on the lanes of `forced`, the commands forced_u of
    another power distribution), the battery compensation (cubic with the constants k, or quadratic), the
    int32 conversion and the cap (power_distribution_quadrotor.py, motors.py kernels). roll, pitch, yaw (N,)
    int64, thrust and v (N,) float32, forced (N,) bool, forced_u (N, 4) int64; u, m (N, 4) int64 and capped
    (N,) bool out."""
    for i in range(roll.shape[0]):
        if forced[i]:
            u1, u2, u3, u4 = forced_u[i, 0], forced_u[i, 1], forced_u[i, 2], forced_u[i, 3]
        else:
            u1, u2, u3, u4 = _legacy_mix(roll[i], pitch[i], yaw[i], thrust[i])
        u[i, 0], u[i, 1], u[i, 2], u[i, 3] = u1, u2, u3, u4
        vi = v[i]
        b1, b2, b3, b4 = _to_int32_4(
            _compensate(u1, vi, cubic, k), _compensate(u2, vi, cubic, k),
            _compensate(u3, vi, cubic, k), _compensate(u4, vi, cubic, k),
        )  # fmt: skip
        m1, m2, m3, m4, cap = _cap_4(b1, b2, b3, b4)
        m[i, 0], m[i, 1], m[i, 2], m[i, 3] = m1, m2, m3, m4
        capped[i] = cap


def warm_up() -> None:
    """Compile the lane loops now (a few seconds, once per process) rather than inside the first tick."""
    n = 1
    one, four = np.ones(n), np.ones((4, n))
    eq13_lanes(four, one, one, one, one, np.zeros(n, dtype=bool), np.empty((4, n)))
    cubic_lanes(four, one, (0.0, 1.0, 0.0, 0.0), one, 1.0, np.empty((4, n)))
    ocv_ir_lanes(3.7, one, one, one, one, np.empty(n))
    shaft_power_lanes(four, one, one, one, one, np.empty(n))
    for lanes in (rk4_lanes, seed_lanes):
        for lag in (False, True):
            lanes(
                np.ones((n, 14)), np.zeros((n, 14)), np.zeros((17, n)), np.zeros(n, dtype=bool),
                np.ones((1, 3, n)), 0.001, lag, True, np.zeros((3, n)),
            )  # fmt: skip
    for dtype in (np.float32, np.float64):
        filters = np.zeros((n, twin_pid.PID_FIELDS), dtype=dtype)
        v = np.zeros(n, dtype=dtype)
        lpf2p_lanes(filters, 0, v, v)
    from crazyflie_twin.profiles import PROFILES

    for cubic in (False, True):
        zi = np.zeros(n, dtype=np.int64)
        f = np.ones(n, dtype=np.float32)
        k = tuple(twin_motors.cubic_constants("2.1+"))
        out_u, out_m = np.zeros((n, 4), np.int64), np.zeros((n, 4), np.int64)
        motors_lanes(zi, zi, zi, f, f, cubic, k, zi > 0, out_u, out_u, out_m, zi > 0)
    for profile in PROFILES.values():
        ctl = twin_controller.ControllerPid(profile)
        g = np.zeros((n, 3), dtype=ctl.c.dtype)
        pf = tuple(int(v) for v in ctl.pf)
        controller_lanes(
            ctl.pids[None], ctl.c[None], ctl.pc[None], ctl.ci[None], pf, ctl.sp[None], ctl.spm[None],
            ctl.st[None], g, 1,
        )  # fmt: skip
    for structure in ((False, False, False), (True, True, True)):
        effects_lanes(
            np.zeros((n, 17)), np.ones((n, 14)), structure, np.zeros((17, n)), np.zeros(n, dtype=bool),
            np.ones((1, 3, 4, n)), 0.001, np.ones(n), True, np.zeros((3, n)),
        )  # fmt: skip
