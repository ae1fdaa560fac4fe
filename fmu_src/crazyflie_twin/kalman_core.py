"""The firmware's extended Kalman filter core (kalman_core.c, mm_position.c, mm_pose.c, kalman_supervisor.c).

Written from docs/FIRMWARE.md §18 (what the firmware-made vectors pin) in the kernel form of
docs/ARCHITECTURE.md: functions over numpy float32 arrays that plain Python runs inside the FMU and that
harness.batch.compiled.compile_kernel compiles with numba unchanged.

State (`kalmanCoreData_t`), made by make_core():
- x: float32 (CORE_FIELDS,): S (X, Y, Z world m; PX, PY, PZ body m/s; D0, D1, D2 attitude error rad) at I_S,
  the quaternion q [w, x, y, z] at I_Q, the rotation matrix R (body -> world, row-major) at I_R and the
  initial quaternion at I_QI;
- P: float32 (9, 9), the covariance;
- meta: int64 (META_FIELDS,): isUpdated, lastPredictionMs, lastProcessNoiseUpdateMs (uint32 in C).
Parameters (`kalmanCoreParams_t` and the supervisor's limits): a float32 array from make_params(release),
indices K_*. The two release switches (K_FW_*) are data there, so one code path runs both releases.

Arithmetic: every float expression is evaluated as the C source groups it (left to right, separate IEEE
float32 multiply and add); matrix products go through mat_mult, which sums each element from +0.0f in
ascending k as arm_mat_mult_f32 does. numpy's matmul is not bit-compatible. Trigonometry and square roots
are CMSIS's (cmsis.py); the externalized Euler angles use glibc's atan2f/asinf (libm.py).
"""

from __future__ import annotations

import numpy as np

from .cmsis import arm_cos_f32, arm_sin_f32, arm_sqrt_f32
from .libm import asinf, atan2f

f32 = np.float32

DIM = 9
# state indices (kalmanCoreStateIdx_t)
X, Y, Z, PX, PY, PZ, D0, D1, D2 = range(9)

# x: the float fields of kalmanCoreData_t
I_S = 0
I_Q = 9
I_R = 13
I_QI = 22
CORE_FIELDS = 26
# meta: the integer fields
M_IS_UPDATED = 0
M_LAST_PREDICTION_MS = 1
M_LAST_PROCESS_NOISE_MS = 2
META_FIELDS = 3

# params: kalmanCoreParams_t, then kalman_supervisor.c's limits, then the release switches
K_STD_INIT_POS_XY = 0
K_STD_INIT_POS_Z = 1
K_STD_INIT_VEL = 2
K_STD_INIT_ATT_RP = 3
K_STD_INIT_ATT_YAW = 4
K_PN_ACC_XY = 5
K_PN_ACC_Z = 6
K_PN_VEL = 7
K_PN_POS = 8
K_PN_ATT = 9
K_MN_BARO = 10
K_MN_GYRO_RP = 11
K_MN_GYRO_YAW = 12
K_INITIAL_X = 13
K_INITIAL_Y = 14
K_INITIAL_Z = 15
K_INITIAL_YAW = 16
K_ATT_REVERSION = 17
K_DRAG_X = 18
K_DRAG_Y = 19
K_DRAG_Z = 20
K_COP_X = 21
K_COP_Y = 22
K_COP_Z = 23
K_MAX_POS = 24
K_MAX_VEL = 25
K_FW_DRAG = 26  # 1: predict has 2026.08's drag and centre-of-pressure terms
K_FW_POSE_MEAS_FIRST = 27  # 1: mm_pose residual q_meas * q_ekf^-1 (2026.08); 0: q_ekf^-1 * q_meas
PARAM_FIELDS = 28

# Defaults: kalmanCoreDefaultParams (2023.11) / KALMAN_CORE_DEFAULT_PARAMS_INIT (2026.08), the same values;
# the C literals are doubles or floats stored in float fields. 2023.11 has no attitudeReversion field but the
# constant ROLLPITCH_ZERO_REVERSION 0.001f, which gives the same bits. Drag and centre of pressure are 0 on
# the CF2 platform.
_DEFAULTS = {
    K_STD_INIT_POS_XY: 100.0,
    K_STD_INIT_POS_Z: 1.0,
    K_STD_INIT_VEL: 0.01,
    K_STD_INIT_ATT_RP: 0.01,
    K_STD_INIT_ATT_YAW: 0.01,
    K_PN_ACC_XY: 0.5,
    K_PN_ACC_Z: 1.0,
    K_PN_VEL: 0.0,
    K_PN_POS: 0.0,
    K_PN_ATT: 0.0,
    K_MN_BARO: 2.0,
    K_MN_GYRO_RP: 0.1,
    K_MN_GYRO_YAW: 0.1,
    K_INITIAL_X: 0.0,
    K_INITIAL_Y: 0.0,
    K_INITIAL_Z: 0.0,
    K_INITIAL_YAW: 0.0,
    K_ATT_REVERSION: 0.001,
    K_MAX_POS: 100.0,
    K_MAX_VEL: 10.0,
}

# the per-release differences of the core (docs/FIRMWARE.md §18): (drag terms, pose residual order)
RELEASE_SWITCHES = {"2023.11": (0.0, 0.0), "2026.08": (1.0, 1.0)}

ZERO = f32(0.0)
ONE = f32(1.0)
TWO = f32(2.0)
HALF = f32(0.5)
THOUSAND = f32(1000.0)
GRAVITY = f32(9.81)  # GRAVITY_MAGNITUDE (physicalConstants.h), 0x411cf5c3
EPS = f32(1e-6)
MAX_COVARIANCE = f32(100.0)
MIN_COVARIANCE = f32(1e-6)
ATTITUDE_MOVE_MIN = f32(0.1e-3)  # finalize: move the attitude error into q if any |D| > 0.1e-3f ...
ATTITUDE_MOVE_MAX = f32(10.0)  # ... and all |D| < 10
RAD_TO_DEG = f32(180.0) / f32(3.14159265358979)  # cf_math.h 180.0f/PI, 0x42652ee0
UINT32_MASK = 0xFFFFFFFF

# the upper triangle (j >= i), whose values the symmetrisation loops write to both halves
_UPPER = np.triu(np.ones((DIM, DIM), dtype=np.bool_))


def make_params(release: str = "2026.08") -> np.ndarray:
    """The default parameters of a release as a float32 array (indices K_*)."""
    if release not in RELEASE_SWITCHES:
        raise ValueError(
            f"unknown firmware release {release!r} for the Kalman filter; known: 2023.11, 2026.08"
        )
    p = np.zeros(PARAM_FIELDS, dtype=np.float32)
    for index, value in _DEFAULTS.items():
        p[index] = f32(value)
    p[K_FW_DRAG], p[K_FW_POSE_MEAS_FIRST] = RELEASE_SWITCHES[release]
    return p


def make_core() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zeroed (x, P, meta) arrays; call core_init before use."""
    return (
        np.zeros(CORE_FIELDS, dtype=np.float32),
        np.zeros((DIM, DIM), dtype=np.float32),
        np.zeros(META_FIELDS, dtype=np.int64),
    )


def mat_mult(a, b):  # noqa: ANN001, ANN201 - a kernel
    """arm_mat_mult_f32: each element summed from +0.0f over ascending k, a float32 multiply and add each.

    All products at once (one broadcast multiply), then added in ascending k; numpy's own sum reductions
    are not sequential (pairwise, unrolled), so they are not used."""
    products = a.reshape((a.shape[0], a.shape[1], 1)) * b.reshape((1, b.shape[0], b.shape[1]))
    acc = np.zeros((a.shape[0], b.shape[1]), dtype=np.float32)
    for k in range(a.shape[1]):
        acc = acc + products[:, k, :]
    return acc


def store_bounded(P, p):  # noqa: ANN001, ANN201 - a kernel
    """The firmware's symmetry-and-bounds loop, given p[i][j] (j >= i) as it computes it.

    P[i][j] = P[j][i] = 100 if p is NaN or > 100; 1e-6 if i == j and p < 1e-6; else p. There is no lower
    bound off the diagonal."""
    b = np.fmin(p, MAX_COVARIANCE)  # fmin gives the bound for NaN too
    for i in range(DIM):
        if b[i, i] < MIN_COVARIANCE:
            b[i, i] = MIN_COVARIANCE
    P[:, :] = np.where(_UPPER, b, b.T)


def symmetrise(P):  # noqa: ANN001, ANN201 - a kernel
    """0.5f*P[i][j] + 0.5f*P[j][i], bounded (after process noise and in finalize)."""
    store_bounded(P, HALF * P + HALF * P.T)


def core_init(x, P, meta, params, now_ms):  # noqa: ANN001, ANN201 - a kernel
    """kalmanCoreInit: position from the initial parameters, attitude from initialYaw, P diagonal."""
    x[:] = ZERO
    x[I_S + X] = params[K_INITIAL_X]
    x[I_S + Y] = params[K_INITIAL_Y]
    x[I_S + Z] = params[K_INITIAL_Z]
    half_yaw = params[K_INITIAL_YAW] / TWO
    x[I_QI + 0] = arm_cos_f32(half_yaw)
    x[I_QI + 3] = arm_sin_f32(half_yaw)
    for i in range(4):
        x[I_Q + i] = x[I_QI + i]
    x[I_R + 0] = ONE
    x[I_R + 4] = ONE
    x[I_R + 8] = ONE
    P[:, :] = ZERO
    # powf(s, 2) gives the same bits as s*s (docs/FIRMWARE.md §18)
    for i, k in ((X, K_STD_INIT_POS_XY), (Y, K_STD_INIT_POS_XY), (Z, K_STD_INIT_POS_Z)):
        P[i, i] = params[k] * params[k]
    for i in (PX, PY, PZ):
        P[i, i] = params[K_STD_INIT_VEL] * params[K_STD_INIT_VEL]
    P[D0, D0] = params[K_STD_INIT_ATT_RP] * params[K_STD_INIT_ATT_RP]
    P[D1, D1] = params[K_STD_INIT_ATT_RP] * params[K_STD_INIT_ATT_RP]
    P[D2, D2] = params[K_STD_INIT_ATT_YAW] * params[K_STD_INIT_ATT_YAW]
    meta[M_IS_UPDATED] = 0
    meta[M_LAST_PREDICTION_MS] = now_ms
    meta[M_LAST_PROCESS_NOISE_MS] = now_ms


def elapsed_s(now_ms, then_ms):  # noqa: ANN001, ANN201 - a kernel
    """(nowMs - thenMs) / 1000.0f with uint32 arithmetic: wraps, then converts to float."""
    return f32((now_ms - then_ms) & UINT32_MASK) / THOUSAND


def rotate_quaternion(x, v0, v1, v2, flying, reversion):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """q rotated by the rotation vector (v0, v1, v2) (rad), reverted towards the initial quaternion by
    `reversion` unless flying, normalised; as predict and finalize compute it."""
    angle = arm_sqrt_f32(v0 * v0 + v1 * v1 + v2 * v2) + EPS
    ca = arm_cos_f32(angle / TWO)
    sa = arm_sin_f32(angle / TWO)
    dq0 = ca
    dq1 = sa * v0 / angle
    dq2 = sa * v1 / angle
    dq3 = sa * v2 / angle
    q0, q1, q2, q3 = x[I_Q], x[I_Q + 1], x[I_Q + 2], x[I_Q + 3]
    t0 = dq0 * q0 - dq1 * q1 - dq2 * q2 - dq3 * q3
    t1 = dq1 * q0 + dq0 * q1 + dq3 * q2 - dq2 * q3
    t2 = dq2 * q0 - dq3 * q1 + dq0 * q2 + dq1 * q3
    t3 = dq3 * q0 + dq2 * q1 - dq1 * q2 + dq0 * q3
    if not flying:
        keep = ONE - reversion
        t0 = keep * t0 + reversion * x[I_QI]
        t1 = keep * t1 + reversion * x[I_QI + 1]
        t2 = keep * t2 + reversion * x[I_QI + 2]
        t3 = keep * t3 + reversion * x[I_QI + 3]
    norm = arm_sqrt_f32(t0 * t0 + t1 * t1 + t2 * t2 + t3 * t3) + EPS
    x[I_Q] = t0 / norm
    x[I_Q + 1] = t1 / norm
    x[I_Q + 2] = t2 / norm
    x[I_Q + 3] = t3 / norm


def attitude_block(A, d0, d1, d2):  # noqa: ANN001, ANN201 - a kernel
    """The second-order covariance rotation of the attitude-error block (predict and finalize alike)."""
    A[D0, D0] = ONE - d1 * d1 / TWO - d2 * d2 / TWO
    A[D0, D1] = d2 + d0 * d1 / TWO
    A[D0, D2] = -d1 + d0 * d2 / TWO
    A[D1, D0] = -d2 + d0 * d1 / TWO
    A[D1, D1] = ONE - d0 * d0 / TWO - d2 * d2 / TWO
    A[D1, D2] = d0 + d1 * d2 / TWO
    A[D2, D0] = d1 + d0 * d2 / TWO
    A[D2, D1] = -d0 + d1 * d2 / TWO
    A[D2, D2] = ONE - d0 * d0 / TWO - d1 * d1 / TWO


def predict(x, P, meta, params, ax, ay, az, gx, gy, gz, now_ms, flying):  # noqa: ANN001, ANN201, PLR0913, PLR0915
    """kalmanCorePredict: acc (m/s², body) and gyro (rad/s) averages over dt = (now - lastPrediction)/1000.

    Covariance first (A P A' with the old state), then the state; on the ground all three accelerometer
    axes and the attitude reversion, in flight only acc z (and 2026.08's drag terms, zero by default)."""
    dt = elapsed_s(now_ms, meta[M_LAST_PREDICTION_MS])
    drag = params[K_FW_DRAG] != ZERO
    r00, r01, r02 = x[I_R], x[I_R + 1], x[I_R + 2]
    r10, r11, r12 = x[I_R + 3], x[I_R + 4], x[I_R + 5]
    r20, r21, r22 = x[I_R + 6], x[I_R + 7], x[I_R + 8]
    spx, spy, spz = x[I_S + PX], x[I_S + PY], x[I_S + PZ]
    dt2 = dt * dt

    A = np.zeros((DIM, DIM), dtype=np.float32)
    A[X, X] = ONE
    A[Y, Y] = ONE
    A[Z, Z] = ONE
    A[X, PX] = r00 * dt
    A[Y, PX] = r10 * dt
    A[Z, PX] = r20 * dt
    A[X, PY] = r01 * dt
    A[Y, PY] = r11 * dt
    A[Z, PY] = r21 * dt
    A[X, PZ] = r02 * dt
    A[Y, PZ] = r12 * dt
    A[Z, PZ] = r22 * dt
    A[X, D0] = (spy * r02 - spz * r01) * dt
    A[Y, D0] = (spy * r12 - spz * r11) * dt
    A[Z, D0] = (spy * r22 - spz * r21) * dt
    A[X, D1] = (-spx * r02 + spz * r00) * dt
    A[Y, D1] = (-spx * r12 + spz * r10) * dt
    A[Z, D1] = (-spx * r22 + spz * r20) * dt
    A[X, D2] = (spx * r01 - spy * r00) * dt
    A[Y, D2] = (spx * r11 - spy * r10) * dt
    A[Z, D2] = (spx * r21 - spy * r20) * dt
    if drag and flying:
        A[PX, PX] = ONE - dt * params[K_DRAG_X]
        A[PY, PY] = ONE - dt * params[K_DRAG_Y]
        A[PZ, PZ] = ONE - dt * params[K_DRAG_Z]
    else:
        A[PX, PX] = ONE
        A[PY, PY] = ONE
        A[PZ, PZ] = ONE
    A[PY, PX] = -gz * dt
    A[PZ, PX] = gy * dt
    A[PX, PY] = gz * dt
    A[PZ, PY] = -gx * dt
    A[PX, PZ] = -gy * dt
    A[PY, PZ] = gx * dt
    A[PY, D0] = -GRAVITY * r22 * dt
    A[PZ, D0] = GRAVITY * r21 * dt
    A[PX, D1] = GRAVITY * r22 * dt
    A[PZ, D1] = -GRAVITY * r20 * dt
    A[PX, D2] = -GRAVITY * r21 * dt
    A[PY, D2] = GRAVITY * r20 * dt
    attitude_block(A, gx * dt / TWO, gy * dt / TWO, gz * dt / TWO)

    P[:, :] = mat_mult(mat_mult(A, P), A.T.copy())

    half_g_dt2 = GRAVITY * dt2 / TWO
    if flying:
        dx = spx * dt
        dy = spy * dt
        dz = spz * dt + az * dt2 / TWO
    else:
        dx = spx * dt + ax * dt2 / TWO
        dy = spy * dt + ay * dt2 / TWO
        dz = spz * dt + az * dt2 / TWO
    x[I_S + X] = x[I_S + X] + (r00 * dx + r01 * dy + r02 * dz)
    x[I_S + Y] = x[I_S + Y] + (r10 * dx + r11 * dy + r12 * dz)
    x[I_S + Z] = x[I_S + Z] + (r20 * dx + r21 * dy + r22 * dz - half_g_dt2)
    if flying:
        fpx = gz * spy - gy * spz - GRAVITY * r20
        fpy = -gz * spx + gx * spz - GRAVITY * r21
        fpz = az + gy * spx - gx * spy - GRAVITY * r22
        if drag:
            # velocity of the centre of pressure: v + omega x r_cop (body frame)
            vcx = spx + gy * params[K_COP_Z] - gz * params[K_COP_Y]
            vcy = spy + gz * params[K_COP_X] - gx * params[K_COP_Z]
            vcz = spz + gx * params[K_COP_Y] - gy * params[K_COP_X]
            fpx = fpx - params[K_DRAG_X] * vcx
            fpy = fpy - params[K_DRAG_Y] * vcy
            fpz = fpz - params[K_DRAG_Z] * vcz
    else:
        fpx = ax + gz * spy - gy * spz - GRAVITY * r20
        fpy = ay - gz * spx + gx * spz - GRAVITY * r21
        fpz = az + gy * spx - gx * spy - GRAVITY * r22
    x[I_S + PX] = spx + dt * fpx
    x[I_S + PY] = spy + dt * fpy
    x[I_S + PZ] = spz + dt * fpz

    rotate_quaternion(x, dt * gx, dt * gy, dt * gz, flying, params[K_ATT_REVERSION])
    meta[M_IS_UPDATED] = 1
    meta[M_LAST_PREDICTION_MS] = now_ms


def add_process_noise(P, meta, params, now_ms):  # noqa: ANN001, ANN201 - a kernel
    """kalmanCoreAddProcessNoise: only when dt > 0; leaves isUpdated alone."""
    dt = elapsed_s(now_ms, meta[M_LAST_PROCESS_NOISE_MS])
    if dt > ZERO:
        pos_xy = params[K_PN_ACC_XY] * dt * dt + params[K_PN_VEL] * dt + params[K_PN_POS]
        pos_z = params[K_PN_ACC_Z] * dt * dt + params[K_PN_VEL] * dt + params[K_PN_POS]
        vel_xy = params[K_PN_ACC_XY] * dt + params[K_PN_VEL]
        vel_z = params[K_PN_ACC_Z] * dt + params[K_PN_VEL]
        att_rp = params[K_MN_GYRO_RP] * dt + params[K_PN_ATT]
        att_y = params[K_MN_GYRO_YAW] * dt + params[K_PN_ATT]
        P[X, X] = P[X, X] + pos_xy * pos_xy
        P[Y, Y] = P[Y, Y] + pos_xy * pos_xy
        P[Z, Z] = P[Z, Z] + pos_z * pos_z
        P[PX, PX] = P[PX, PX] + vel_xy * vel_xy
        P[PY, PY] = P[PY, PY] + vel_xy * vel_xy
        P[PZ, PZ] = P[PZ, PZ] + vel_z * vel_z
        P[D0, D0] = P[D0, D0] + att_rp * att_rp
        P[D1, D1] = P[D1, D1] + att_rp * att_rp
        P[D2, D2] = P[D2, D2] + att_y * att_y
        symmetrise(P)
        meta[M_LAST_PROCESS_NOISE_MS] = now_ms


def scalar_update(x, P, meta, h, error, std_meas_noise):  # noqa: ANN001, ANN201 - a kernel
    """kalmanCoreScalarUpdate: gain, state update, Joseph form (KH-I) P (KH-I)' + K R K', symmetry, bounds.

    h: float32 (9,), the measurement row; error: measurement minus prediction."""
    pht = mat_mult(P, h.reshape((DIM, 1)))[:, 0]
    r = std_meas_noise * std_meas_noise
    hphr = r
    for i in range(DIM):
        hphr = hphr + h[i] * pht[i]
    K = pht / hphr
    x[I_S : I_S + DIM] = x[I_S : I_S + DIM] + K * error
    kh = mat_mult(K.reshape((DIM, 1)), h.reshape((1, DIM)))
    for i in range(DIM):
        kh[i, i] = kh[i, i] - ONE
    joseph = mat_mult(mat_mult(kh, P), kh.T.copy())
    kr = K * r
    noise = kr.reshape((DIM, 1)) * K.reshape((1, DIM))  # K[i]*R*K[j], not symmetric in the last bit
    store_bounded(P, HALF * joseph + HALF * joseph.T + noise)
    meta[M_IS_UPDATED] = 1


def scalar_update_unit(x, P, meta, m, error, std_meas_noise):  # noqa: ANN001, ANN201 - a kernel
    """scalar_update with h = e_m (every position and pose update), the same bits with fewer operations.

    With h a unit row and P, K and (KH-I)P finite, every product with a zero of h, KH or KH-I is a signed zero
    that leaves the firmware's running sums unchanged (a sum that starts at +0.0 is never -0.0, and x + ±0 = x
    for x != 0); what remains is PH' = P[:, m] + 0, HPH'+R = R + PH'[m], and in each element of (KH-I)P and
    its product with (KH-I)' two terms, whose sum in either order is a + b + 0. Anything non-finite takes the
    general path, where 0 * inf = NaN spreads as in the firmware. tests/twin/test_kalman_vectors.py compares
    both paths."""
    pht = P[:, m] + ZERO
    r = std_meas_noise * std_meas_noise
    hphr = r + pht[m]
    K = pht / hphr
    kcol = K + ZERO  # the column m of KH (0.0f + K[i]*1)
    kmm = kcol[m] - ONE  # (KH - I)[m][m]
    # (KH - I) P: rows i != m are -P[i, :] + KH[i][m] P[m, :]; row m is (KH - I)[m][m] P[m, :]
    t = (-P + kcol.reshape((DIM, 1)) * P[m : m + 1, :]) + ZERO
    t[m, :] = ZERO + kmm * P[m, :]
    # a non-finite entry of P or K leaves one in t (P[m][j] reaches every row, P[i][j] its own, K its row)
    if not np.isfinite(t).all():
        scalar_update(x, P, meta, unit_row(m), error, std_meas_noise)
        return
    x[I_S : I_S + DIM] = x[I_S : I_S + DIM] + K * error
    # ((KH - I) P) (KH - I)': columns j != m are -t[:, j] + t[:, m] KH[j][m]; column m: t[:, m] (KH - I)[m][m]
    joseph = (-t + t[:, m : m + 1] * kcol.reshape((1, DIM))) + ZERO
    joseph[:, m] = ZERO + t[:, m] * kmm
    kr = K * r
    noise = kr.reshape((DIM, 1)) * K.reshape((1, DIM))
    store_bounded(P, HALF * joseph + HALF * joseph.T + noise)
    meta[M_IS_UPDATED] = 1


def unit_row(i):  # noqa: ANN001, ANN201 - a kernel
    h = np.zeros(DIM, dtype=np.float32)
    h[i] = ONE
    return h


def update_with_position(x, P, meta, px, py, pz, std_dev):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """kalmanCoreUpdateWithPosition: scalar updates of x, y, z in turn, each on the state the last left."""
    measured = (px, py, pz)
    # a loop index, not three constants: numba would compile scalar_update_unit once per literal index
    for i in range(3):
        scalar_update_unit(x, P, meta, X + i, measured[i] - x[I_S + X + i], std_dev)


def qqmul(ax, ay, az, aw, bx, by, bz, bw):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """math3d.h qqmul(a, b) as (x, y, z, w)."""
    return (
        aw * bx + az * by - ay * bz + ax * bw,
        -az * bx + aw * by + ax * bz + ay * bw,
        ay * bx - ax * by + aw * bz + az * bw,
        -ax * bx - ay * by - az * bz + aw * bw,
    )


def update_with_pose(x, P, meta, params, px, py, pz, qx, qy, qz, qw, std_pos, std_quat):  # noqa: ANN001, ANN201, PLR0913
    """kalmanCoreUpdateWithPose: the position updates, then D0, D1, D2 from the quaternion residual.

    The residual is q_ekf^-1 * q_meas in 2023.11 and q_meas * q_ekf^-1 in 2026.08; err = 2/w * (x, y, z)."""
    update_with_position(x, P, meta, px, py, pz, std_pos)
    ex, ey, ez, ew = x[I_Q + 1], x[I_Q + 2], x[I_Q + 3], x[I_Q]
    if params[K_FW_POSE_MEAS_FIRST] != ZERO:
        rx, ry, rz, rw = qqmul(qx, qy, qz, qw, -ex, -ey, -ez, ew)
    else:
        rx, ry, rz, rw = qqmul(-ex, -ey, -ez, ew, qx, qy, qz, qw)
    s = TWO / rw
    err = (s * rx, s * ry, s * rz)
    for i in range(3):
        scalar_update_unit(x, P, meta, D0 + i, err[i], std_quat)


def finalize(x, P, meta):  # noqa: ANN001, ANN201 - a kernel
    """kalmanCoreFinalize: if updated, move the attitude error into q (and rotate P) when some |D| > 1e-4
    and all |D| < 10, rebuild R, zero D, symmetrise and bound P. Returns whether it ran."""
    if meta[M_IS_UPDATED] == 0:
        return False
    v0, v1, v2 = x[I_S + D0], x[I_S + D1], x[I_S + D2]
    a0, a1, a2 = abs(v0), abs(v1), abs(v2)
    if (a0 > ATTITUDE_MOVE_MIN or a1 > ATTITUDE_MOVE_MIN or a2 > ATTITUDE_MOVE_MIN) and (
        a0 < ATTITUDE_MOVE_MAX and a1 < ATTITUDE_MOVE_MAX and a2 < ATTITUDE_MOVE_MAX
    ):
        rotate_quaternion(x, v0, v1, v2, True, ZERO)
        A = np.zeros((DIM, DIM), dtype=np.float32)
        for i in range(D0):
            A[i, i] = ONE
        attitude_block(A, v0 / TWO, v1 / TWO, v2 / TWO)
        P[:, :] = mat_mult(mat_mult(A, P), A.T.copy())
    q0, q1, q2, q3 = x[I_Q], x[I_Q + 1], x[I_Q + 2], x[I_Q + 3]
    x[I_R + 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    x[I_R + 1] = TWO * q1 * q2 - TWO * q0 * q3
    x[I_R + 2] = TWO * q1 * q3 + TWO * q0 * q2
    x[I_R + 3] = TWO * q1 * q2 + TWO * q0 * q3
    x[I_R + 4] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    x[I_R + 5] = TWO * q2 * q3 - TWO * q0 * q1
    x[I_R + 6] = TWO * q1 * q3 - TWO * q0 * q2
    x[I_R + 7] = TWO * q2 * q3 + TWO * q0 * q1
    x[I_R + 8] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    x[I_S + D0] = ZERO
    x[I_S + D1] = ZERO
    x[I_S + D2] = ZERO
    symmetrise(P)
    meta[M_IS_UPDATED] = 0
    return True


def is_state_within_bounds(x, params):  # noqa: ANN001, ANN201 - a kernel
    """kalmanSupervisorIsStateWithinBounds: |X,Y,Z| <= kalman.maxPos and |PX,PY,PZ| <= kalman.maxVel
    (each check only if its limit is > 0). NaN passes: its comparisons are false."""
    max_pos = params[K_MAX_POS]
    max_vel = params[K_MAX_VEL]
    for i in range(3):
        if max_pos > ZERO:
            s = x[I_S + X + i]
            if s > max_pos or s < -max_pos:
                return False
        if max_vel > ZERO:
            v = x[I_S + PX + i]
            if v > max_vel or v < -max_vel:
                return False
    return True


def externalize(x, acc_x, acc_y, acc_z):  # noqa: ANN001, ANN201 - a kernel
    """kalmanCoreExternalizeState as a flat tuple: position (m), world velocity (m/s), world acceleration
    (g, z without gravity: R*accLatest - (0, 0, 1)), quaternion (w, x, y, z), roll, pitch, yaw (deg; pitch
    negated, the legacy CF2 convention)."""
    r00, r01, r02 = x[I_R], x[I_R + 1], x[I_R + 2]
    r10, r11, r12 = x[I_R + 3], x[I_R + 4], x[I_R + 5]
    r20, r21, r22 = x[I_R + 6], x[I_R + 7], x[I_R + 8]
    spx, spy, spz = x[I_S + PX], x[I_S + PY], x[I_S + PZ]
    q0, q1, q2, q3 = x[I_Q], x[I_Q + 1], x[I_Q + 2], x[I_Q + 3]
    yaw = f32(atan2f(TWO * (q1 * q2 + q0 * q3), q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3))
    pitch = f32(asinf(-TWO * (q1 * q3 - q0 * q2)))
    roll = f32(atan2f(TWO * (q2 * q3 + q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3))
    return (
        x[I_S + X],
        x[I_S + Y],
        x[I_S + Z],
        r00 * spx + r01 * spy + r02 * spz,
        r10 * spx + r11 * spy + r12 * spz,
        r20 * spx + r21 * spy + r22 * spz,
        r00 * acc_x + r01 * acc_y + r02 * acc_z,
        r10 * acc_x + r11 * acc_y + r12 * acc_z,
        r20 * acc_x + r21 * acc_y + r22 * acc_z - ONE,
        q0,
        q1,
        q2,
        q3,
        roll * RAD_TO_DEG,
        -pitch * RAD_TO_DEG,
        yaw * RAD_TO_DEG,
    )
