"""controller_brescianini.c of both releases in kernel form: `controllerBrescianini` as a function of arrays.

The firmware keeps the gains as file-static floats and the outer loop's results (`control_omega[3]`,
`control_thrust`, `control_torque`) as function-static variables that nothing resets, not even
controllerBrescianiniInit; here they are the state array (`make_state`, indices `S_*`) and the gains array
(`default_gains`, indices `G_*`). Seven gains are firmware parameters (group `ctrlAtt`, `PARAMETERS`); the
others are commented out of the file's parameter table and appear in `CONSTANTS` (changeable in the twin,
fixed on the aircraft). The mass in thrustSi is the compile-time CF_MASS of the release (`G_CF_MASS`).
The kernel runs as plain Python and compiles with numba unchanged (docs/FIRMWARE.md §19).

Every tick: the body rates from the gyro; at 100 Hz (`stabilizerStep % 10 == 0`) the outer loop: desired
accelerations (position and velocity errors through tau/zeta, clamped to +-coll_max), the collective thrust
(with the fairness reduction when it exceeds coll_max), the reduced and the full attitude errors, their mix,
the desired body rates with the rotation heuristic and the rate limits. Then the rate loop (torques =
inertia * rate error / tau), or zeros when z is modeDisable. Besides CF_MASS, the releases differ only in
the yaw branch of the rotation heuristic: 2023.11 limits it to omega_rp_max, 2026.08 to omega_yaw_max.
"""

from __future__ import annotations

import numpy as np

from .controller_arrays import (
    CONTROL_MODE_FORCE_TORQUE,
    CTRL_MODE,
    CTRL_THRUST_SI,
    CTRL_TORQUE_X,
    CTRL_TORQUE_Y,
    CTRL_TORQUE_Z,
    MODE_DISABLE,
    MODE_Z,
    SE_GYRO_X,
    SE_GYRO_Y,
    SE_GYRO_Z,
    SP_AX,
    SP_AY,
    SP_AZ,
    SP_RATE_YAW,
    SP_VX,
    SP_VY,
    SP_VZ,
    SP_X,
    SP_Y,
    SP_YAW,
    SP_Z,
    ST_QW,
    ST_QX,
    ST_QY,
    ST_QZ,
    ST_VX,
    ST_VY,
    ST_VZ,
    ST_X,
    ST_Y,
    ST_Z,
)
from .float_kernels import M_PI_F, constrain, fmax_double, radians
from .libm import acosf, cosf, sinf
from .math3d_kernels import qinv, qneg, qnormalize, qqmul, sqrtf, vcross, vdot, vnormalize

f32 = np.float32
ZERO = f32(0.0)
ONE = f32(1.0)
TWO = f32(2.0)
FOUR = f32(4.0)
MINUS_ONE = f32(-1.0)
GRAVITY_MAGNITUDE = f32(9.81)
ARCMINUTE = M_PI_F / f32(10800.0)  # physicalConstants.h; the test is `fabsf(alpha) > 1 * ARCMINUTE`
SMALL_A = f32(1e-6)  # `fabsf(a) < 1e-6f` in the thrust reduction
UPDATE_DIVIDER = 10  # RATE_DO_EXECUTE(RATE_100_HZ) in the 1 kHz loop

# CRAZYFLIE_INERTIA (kg m^2), row-major, float literals
INERTIA = (
    (f32(16.6e-6), f32(0.83e-6), f32(0.72e-6)),
    (f32(0.83e-6), f32(16.6e-6), f32(1.8e-6)),
    (f32(0.72e-6), f32(1.8e-6), f32(29.3e-6)),
)

# release variants (the argument `release` of controller_brescianini)
V2023_11 = 0
V2026_08 = 1
VARIANTS = {"2023.11": V2023_11, "2026.08": V2026_08}
CF_MASS = {"2023.11": f32(0.027), "2026.08": f32(0.029)}  # physicalConstants.h / platform_defaults_cf2.h

# -- gains: the file-static floats ---------------------------------------------------------------------------
G_TAU_XY, G_ZETA_XY, G_TAU_Z, G_ZETA_Z = 0, 1, 2, 3
G_TAU_RP, G_MIXING_FACTOR = 4, 5
G_TAU_RP_RATE, G_TAU_YAW_RATE = 6, 7
G_COLL_MIN, G_COLL_MAX, G_THRUST_REDUCTION_FAIRNESS = 8, 9, 10
G_OMEGA_RP_MAX, G_OMEGA_YAW_MAX, G_HEURISTIC_RP, G_HEURISTIC_YAW = 11, 12, 13, 14
G_CF_MASS = 15
GAIN_FIELDS = 16

# firmware parameter name -> gains index (PARAM_GROUP ctrlAtt, the same seven in both releases)
PARAMETERS = {
    "ctrlAtt.tau_xy": G_TAU_XY,
    "ctrlAtt.zeta_xy": G_ZETA_XY,
    "ctrlAtt.tau_z": G_TAU_Z,
    "ctrlAtt.zeta_z": G_ZETA_Z,
    "ctrlAtt.tau_rp": G_TAU_RP,
    "ctrlAtt.mixing_factor": G_MIXING_FACTOR,
    "ctrlAtt.coll_fairness": G_THRUST_REDUCTION_FAIRNESS,
}
# the file's other statics (no parameter on the aircraft; the C names) and the release's CF_MASS
CONSTANTS = {
    "tau_rp_rate": G_TAU_RP_RATE,
    "tau_yaw_rate": G_TAU_YAW_RATE,
    "coll_min": G_COLL_MIN,
    "coll_max": G_COLL_MAX,
    "omega_rp_max": G_OMEGA_RP_MAX,
    "omega_yaw_max": G_OMEGA_YAW_MAX,
    "heuristic_rp": G_HEURISTIC_RP,
    "heuristic_yaw": G_HEURISTIC_YAW,
    "CF_MASS": G_CF_MASS,
}

# the statics' initialisers (double literals converted to float)
DEFAULTS = {
    G_TAU_XY: 0.3,
    G_ZETA_XY: 0.85,
    G_TAU_Z: 0.3,
    G_ZETA_Z: 0.85,
    G_TAU_RP: 0.25,
    G_MIXING_FACTOR: 1.0,
    G_TAU_RP_RATE: 0.015,
    G_TAU_YAW_RATE: 0.0075,
    G_COLL_MIN: 1.0,
    G_COLL_MAX: 18.0,
    G_THRUST_REDUCTION_FAIRNESS: 0.25,
    G_OMEGA_RP_MAX: 30.0,
    G_OMEGA_YAW_MAX: 10.0,
    G_HEURISTIC_RP: 12.0,
    G_HEURISTIC_YAW: 5.0,
}

# -- state: the function statics -----------------------------------------------------------------------------
S_CONTROL_OMEGA_X, S_CONTROL_OMEGA_Y, S_CONTROL_OMEGA_Z = 0, 1, 2
S_CONTROL_THRUST = 3
S_CONTROL_TORQUE_X, S_CONTROL_TORQUE_Y, S_CONTROL_TORQUE_Z = 4, 5, 6
STATE_FIELDS = 7


def variant(release: str) -> int:
    """The kernel's `release` argument for a firmware release name."""
    if release not in VARIANTS:
        raise ValueError(f"no Brescianini controller for release {release!r}; known: {', '.join(VARIANTS)}")
    return VARIANTS[release]


def default_gains(release: str) -> np.ndarray:
    """The file-static defaults and the release's CF_MASS as a float32 gains array."""
    variant(release)
    g = np.zeros(GAIN_FIELDS, dtype=np.float32)
    for i, value in DEFAULTS.items():
        g[i] = f32(value)
    g[G_CF_MASS] = CF_MASS[release]
    return g


def make_state() -> np.ndarray:
    """The function statics at boot: zero (static storage)."""
    return np.zeros(STATE_FIELDS, dtype=np.float32)


def sign_of(x):  # noqa: ANN001, ANN201 - a kernel
    """`(x < 0 ? -1 : 1)` converted to float."""
    if x < ZERO:
        return MINUS_ONE
    return ONE


def thrust_reduction(ax, ay, az, g):  # noqa: ANN001, ANN201 - a kernel
    """The desired acceleration scaled so the collective thrust is coll_max: solve
    coll_max^2 = (r x)^2 + (r y)^2 + (r f z + (1 - f) z + g)^2 for r in [0, 1] (powf(v, 2) is v * v)."""
    x = ax
    y = ay
    z = az - GRAVITY_MAGNITUDE
    grav = GRAVITY_MAGNITUDE
    f = constrain(g[G_THRUST_REDUCTION_FAIRNESS], ZERO, ONE)
    coll_max = g[G_COLL_MAX]
    zf = z * f
    a = x * x + y * y + zf * zf
    if a < ZERO:
        a = ZERO
    b = TWO * z * f * ((ONE - f) * z + grav)
    h = (ONE - f) * z + grav
    c = coll_max * coll_max - h * h
    if c < ZERO:
        c = ZERO
    if abs(a) < SMALL_A:
        r = ZERO
    else:
        sqrtterm = b * b + FOUR * a * c
        r = (-b + sqrtf(sqrtterm)) / (TWO * a)
        r = constrain(r, ZERO, ONE)
    return r * x, r * y, (r * f + (ONE - f)) * z + grav


def outer_loop(release, s, g, sp, st, omega):  # noqa: ANN001, ANN201, PLR0915 - a kernel
    """The 100 Hz part: desired body rates and collective thrust into the state (control_omega,
    control_thrust)."""
    q = (st[ST_QX], st[ST_QY], st[ST_QZ], st[ST_QW])
    attitude_i = qinv(q)
    qx, qy, qz, qw = q
    r02 = TWO * qx * qz + TWO * qw * qy
    r12 = TWO * qy * qz - TWO * qw * qx
    r22 = qw * qw - qx * qx - qy * qy + qz * qz

    pex = sp[SP_X] - st[ST_X]
    pey = sp[SP_Y] - st[ST_Y]
    pez = sp[SP_Z] - st[ST_Z]
    vex = sp[SP_VX] - st[ST_VX]
    vey = sp[SP_VY] - st[ST_VY]
    vez = sp[SP_VZ] - st[ST_VZ]

    # linear control: `acc = 0; acc += ...` keeps the file's additions from +0.0f
    tau_xy, zeta_xy, tau_z, zeta_z = g[G_TAU_XY], g[G_ZETA_XY], g[G_TAU_Z], g[G_ZETA_Z]
    coll_max = g[G_COLL_MAX]
    ax = ZERO
    ax = ax + ONE / tau_xy / tau_xy * pex
    ax = ax + TWO * zeta_xy / tau_xy * vex
    ax = ax + sp[SP_AX]
    ax = constrain(ax, -coll_max, coll_max)
    ay = ZERO
    ay = ay + ONE / tau_xy / tau_xy * pey
    ay = ay + TWO * zeta_xy / tau_xy * vey
    ay = ay + sp[SP_AY]
    ay = constrain(ay, -coll_max, coll_max)
    az = GRAVITY_MAGNITUDE
    az = az + ONE / tau_z / tau_z * pez
    az = az + TWO * zeta_z / tau_z * vez
    az = az + sp[SP_AZ]
    az = constrain(az, -coll_max, coll_max)

    # thrust control
    coll_cmd = az / r22
    if abs(coll_cmd) > coll_max:
        ax, ay, az = thrust_reduction(ax, ay, az, g)
    coll_cmd = constrain(az / r22, g[G_COLL_MIN], coll_max)

    zi_des = vnormalize((ax, ay, az))
    zi_cur = vnormalize((r02, r12, r22))
    zi = (ZERO, ZERO, ONE)

    # reduced attitude control: the rotation from the current to the desired thrust direction
    alpha = f32(acosf(constrain(vdot(zi_cur, zi_des), MINUS_ONE, ONE)))
    if abs(alpha) > ARCMINUTE:
        axis = vnormalize(vcross(zi_cur, zi_des))
    else:
        axis = (ONE, ONE, ZERO)
    half = alpha / TWO
    sh = f32(sinf(half))
    ch = f32(cosf(half))
    err_reduced = (sh * axis[0], sh * axis[1], sh * axis[2], ch)
    # "choose the shorter rotation": the axis flips are dead stores in the file (axis is recomputed below)
    if ch < ZERO:
        err_reduced = qneg(err_reduced)
    err_reduced = qnormalize(err_reduced)

    # full attitude control: roll/pitch from the inertial z axis to the desired one, then the yaw setpoint
    alpha = f32(acosf(constrain(vdot(zi, zi_des), MINUS_ONE, ONE)))
    if abs(alpha) > ARCMINUTE:
        axis = vnormalize(vcross(zi, zi_des))
    else:
        axis = (ONE, ONE, ZERO)
    half = alpha / TWO
    sh = f32(sinf(half))
    ch = f32(cosf(half))
    req_pitch_roll = (sh * axis[0], sh * axis[1], sh * axis[2], ch)
    yaw_half = radians(sp[SP_YAW]) / TWO
    req_yaw = (ZERO, ZERO, f32(sinf(yaw_half)), f32(cosf(yaw_half)))
    desired_full = qqmul(req_pitch_roll, req_yaw)
    err_full = qqmul(attitude_i, desired_full)
    if err_full[3] < ZERO:
        err_full = qneg(err_full)
    err_full = qnormalize(err_full)
    # (the file also updates and normalises attDesiredFull here; nothing reads it)

    # mixing full and reduced control
    mixing = g[G_MIXING_FACTOR]
    if mixing <= ZERO:
        att_error = err_reduced
    elif mixing >= ONE:
        att_error = err_full
    else:
        between = qnormalize(qqmul(qinv(err_reduced), err_full))
        alpha = TWO * f32(acosf(constrain(between[3], MINUS_ONE, ONE)))
        turn = alpha * mixing / TWO
        partial = (ZERO, ZERO, f32(sinf(turn)) * sign_of(between[2]), f32(cosf(turn)))
        att_error = qnormalize(qqmul(err_reduced, partial))

    # desired body rates
    k = TWO / g[G_TAU_RP]
    w0 = k * att_error[0]
    w1 = k * att_error[1]
    w2 = k * att_error[2] + radians(sp[SP_RATE_YAW])
    # rotation heuristic: keep turning the current way when the command opposes a fast rotation
    rp_max = g[G_OMEGA_RP_MAX]
    yaw_max = g[G_OMEGA_YAW_MAX]
    if w0 * omega[0] < ZERO and abs(omega[0]) > g[G_HEURISTIC_RP]:
        w0 = rp_max * sign_of(omega[0])
    if w1 * omega[1] < ZERO and abs(omega[1]) > g[G_HEURISTIC_RP]:
        w1 = rp_max * sign_of(omega[1])
    if w2 * omega[2] < ZERO and abs(omega[2]) > g[G_HEURISTIC_YAW]:
        # 2023.11 used the roll/pitch limit here; 2026.08 uses the yaw limit
        w2 = (rp_max if release == V2023_11 else yaw_max) * sign_of(omega[2])
    # rate limits: `scaling = fmax(scaling, fabsf(w) / max)` in double, exact for the floats it compares
    scaling = ONE
    scaling = fmax_double(scaling, abs(w0) / rp_max)
    scaling = fmax_double(scaling, abs(w1) / rp_max)
    scaling = fmax_double(scaling, abs(w2) / yaw_max)
    s[S_CONTROL_OMEGA_X] = w0 / scaling
    s[S_CONTROL_OMEGA_Y] = w1 / scaling
    s[S_CONTROL_OMEGA_Z] = w2 / scaling
    s[S_CONTROL_THRUST] = coll_cmd


def controller_brescianini(release, s, g, control, sp, modes, st, sens, step):  # noqa: ANN001, ANN201, PLR0913
    """controllerBrescianini(control, setpoint, sensors, state, stabilizerStep) of the release variant
    (V2023_11 or V2026_08). s: the function statics (updated in place), g: the gains, control: control_t
    (force/torque members and controlMode written every tick)."""
    omega = (radians(sens[SE_GYRO_X]), radians(sens[SE_GYRO_Y]), radians(sens[SE_GYRO_Z]))
    if step % UPDATE_DIVIDER == 0:
        outer_loop(release, s, g, sp, st, omega)
    if modes[MODE_Z] == MODE_DISABLE:
        control[CTRL_THRUST_SI] = ZERO
        control[CTRL_TORQUE_X] = ZERO
        control[CTRL_TORQUE_Y] = ZERO
        control[CTRL_TORQUE_Z] = ZERO
    else:
        e = (
            (s[S_CONTROL_OMEGA_X] - omega[0]) / g[G_TAU_RP_RATE],
            (s[S_CONTROL_OMEGA_Y] - omega[1]) / g[G_TAU_RP_RATE],
            (s[S_CONTROL_OMEGA_Z] - omega[2]) / g[G_TAU_YAW_RATE],
        )
        i0, i1, i2 = INERTIA
        tx = i0[0] * e[0] + i0[1] * e[1] + i0[2] * e[2]
        ty = i1[0] * e[0] + i1[1] * e[1] + i1[2] * e[2]
        tz = i2[0] * e[0] + i2[1] * e[1] + i2[2] * e[2]
        s[S_CONTROL_TORQUE_X] = tx
        s[S_CONTROL_TORQUE_Y] = ty
        s[S_CONTROL_TORQUE_Z] = tz
        control[CTRL_THRUST_SI] = s[S_CONTROL_THRUST] * g[G_CF_MASS]
        control[CTRL_TORQUE_X] = tx
        control[CTRL_TORQUE_Y] = ty
        control[CTRL_TORQUE_Z] = tz
    control[CTRL_MODE] = CONTROL_MODE_FORCE_TORQUE
