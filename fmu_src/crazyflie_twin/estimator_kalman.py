"""The firmware's Kalman estimator task (estimator_kalman.c, axis3fSubSampler.c) driving kalman_core.

One call of kalman_tick is one iteration of `kalmanTask()` at the 1 kHz stabilizer rate, in the firmware's
order (docs/FIRMWARE.md §18): a pending reset (kalman.resetEstimation or the supervisor's) re-initialises
the sub-samplers and the core; every 10 ms the sub-samplers' averages drive a prediction; process noise every
tick; then the tick's measurements as they are dequeued (gyro, accelerometer, position, pose); finalize; the
bounds check, which requests a reset for the next tick; externalize.

Kernel form (docs/ARCHITECTURE.md): the estimator's statics live in
- est: float32 (EST_FIELDS,): for each sub-sampler (E_ACC, E_GYRO) its sum (3), subSample (3) and
  conversion factor, then accLatest (E_ACC_LATEST, g) and gyroLatest (E_GYRO_LATEST, deg/s);
- drv: int64 (DRV_FIELDS,): the sub-samplers' counts, nextPredictionMs and the resetEstimation flag;
beside the core's (x, P, meta) and the float32 params array (kalman_core.K_*). PARAMETERS maps the firmware's
`kalman.*` names to indices of that array, per release.
"""

from __future__ import annotations

import numpy as np

from . import kalman_core as core
from .kalman_core import (
    add_process_noise,
    core_init,
    externalize,
    finalize,
    is_state_within_bounds,
    predict,
    update_with_pose,
    update_with_position,
)

f32 = np.float32

# sub-sampler layout inside est
SUB_SUM = 0
SUB_SAMPLE = 3
SUB_FACTOR = 6
SUB_FIELDS = 7
E_ACC = 0
E_GYRO = SUB_FIELDS
E_ACC_LATEST = 2 * SUB_FIELDS
E_GYRO_LATEST = E_ACC_LATEST + 3
EST_FIELDS = E_GYRO_LATEST + 3

D_ACC_COUNT = 0
D_GYRO_COUNT = 1
D_NEXT_PREDICTION_MS = 2
D_RESET = 3
DRV_FIELDS = 4

PREDICTION_INTERVAL_MS = 10  # PREDICT_RATE RATE_100_HZ: 1000 / 100
ZERO = f32(0.0)
ACC_FACTOR = f32(9.81)  # GRAVITY_MAGNITUDE: g -> m/s²
GYRO_FACTOR = f32(3.14159265358979) / f32(180.0)  # DEG_TO_RAD = PI/180.0f, 0x3c8efa35

# The firmware's PARAM group `kalman` (estimator_kalman.c, kalman_supervisor.c): name -> params index.
_COMMON = {
    "kalman.pNAcc_xy": core.K_PN_ACC_XY,
    "kalman.pNAcc_z": core.K_PN_ACC_Z,
    "kalman.pNVel": core.K_PN_VEL,
    "kalman.pNPos": core.K_PN_POS,
    "kalman.pNAtt": core.K_PN_ATT,
    "kalman.mNBaro": core.K_MN_BARO,
    "kalman.mNGyro_rollpitch": core.K_MN_GYRO_RP,
    "kalman.mNGyro_yaw": core.K_MN_GYRO_YAW,
    "kalman.initialX": core.K_INITIAL_X,
    "kalman.initialY": core.K_INITIAL_Y,
    "kalman.initialZ": core.K_INITIAL_Z,
    "kalman.initialYaw": core.K_INITIAL_YAW,
    "kalman.maxPos": core.K_MAX_POS,
    "kalman.maxVel": core.K_MAX_VEL,
}
_DRAG = {
    "kalman.dragB_x": core.K_DRAG_X,
    "kalman.dragB_y": core.K_DRAG_Y,
    "kalman.dragB_z": core.K_DRAG_Z,
    "kalman.cop_x": core.K_COP_X,
    "kalman.cop_y": core.K_COP_Y,
    "kalman.cop_z": core.K_COP_Z,
}
# 2026.08 added the drag and centre-of-pressure parameters
PARAMETERS = {"2023.11": dict(_COMMON), "2026.08": {**_COMMON, **_DRAG}}


def parameter_index(release: str, name: str) -> int:
    """The params index of the firmware parameter `name` (e.g. "kalman.pNAcc_xy") in this release."""
    names = PARAMETERS.get(release)
    if names is None:
        raise ValueError(
            f"unknown firmware release {release!r} for the Kalman filter; known: 2023.11, 2026.08"
        )
    if name not in names:
        raise ValueError(
            f"{name!r} is not a Kalman parameter of firmware {release}; known: {', '.join(names)}"
        )
    return names[name]


def make_estimator() -> tuple[np.ndarray, np.ndarray]:
    """Zeroed (est, drv); estimator_init fills them. accLatest/gyroLatest start at 0 as the C statics do."""
    return np.zeros(EST_FIELDS, dtype=np.float32), np.zeros(DRV_FIELDS, dtype=np.int64)


def sub_sampler_init(est, drv, base, count_index, factor):  # noqa: ANN001, ANN201 - a kernel
    """axis3fSubSamplerInit: zero the sum, count and subSample; store the conversion factor."""
    for i in range(SUB_FACTOR):
        est[base + i] = ZERO
    est[base + SUB_FACTOR] = factor
    drv[count_index] = 0


def sub_sampler_accumulate(est, drv, base, count_index, sx, sy, sz):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """axis3fSubSamplerAccumulate: add the sample, count it."""
    est[base + SUB_SUM] = est[base + SUB_SUM] + sx
    est[base + SUB_SUM + 1] = est[base + SUB_SUM + 1] + sy
    est[base + SUB_SUM + 2] = est[base + SUB_SUM + 2] + sz
    drv[count_index] = drv[count_index] + 1


def sub_sampler_finalize(est, drv, base, count_index):  # noqa: ANN001, ANN201 - a kernel
    """axis3fSubSamplerFinalize: subSample = sum * factor / count if count > 0 (then reset the sum), else
    the previous subSample stays. Returns the subSample."""
    n = drv[count_index]
    if n > 0:
        count = f32(n)
        factor = est[base + SUB_FACTOR]
        for i in range(3):
            est[base + SUB_SAMPLE + i] = est[base + SUB_SUM + i] * factor / count
            est[base + SUB_SUM + i] = ZERO
        drv[count_index] = 0
    return est[base + SUB_SAMPLE], est[base + SUB_SAMPLE + 1], est[base + SUB_SAMPLE + 2]


def estimator_init(x, P, meta, est, drv, params, now_ms):  # noqa: ANN001, ANN201, PLR0913 - a kernel
    """estimatorKalmanInit: both sub-samplers (pending samples dropped) and kalmanCoreInit at now_ms.

    accLatest, gyroLatest and nextPredictionMs keep their values, as in the firmware."""
    sub_sampler_init(est, drv, E_ACC, D_ACC_COUNT, ACC_FACTOR)
    sub_sampler_init(est, drv, E_GYRO, D_GYRO_COUNT, GYRO_FACTOR)
    core_init(x, P, meta, params, now_ms)


def kalman_tick(  # noqa: ANN201, PLR0913 - a kernel
    x,  # noqa: ANN001
    P,  # noqa: ANN001
    meta,  # noqa: ANN001
    est,  # noqa: ANN001
    drv,  # noqa: ANN001
    params,  # noqa: ANN001
    now_ms,  # noqa: ANN001
    flying,  # noqa: ANN001
    has_gyro,  # noqa: ANN001
    gyro_x,  # noqa: ANN001
    gyro_y,  # noqa: ANN001
    gyro_z,  # noqa: ANN001
    has_acc,  # noqa: ANN001
    acc_x,  # noqa: ANN001
    acc_y,  # noqa: ANN001
    acc_z,  # noqa: ANN001
    has_pos,  # noqa: ANN001
    pos_x,  # noqa: ANN001
    pos_y,  # noqa: ANN001
    pos_z,  # noqa: ANN001
    pos_std,  # noqa: ANN001
    has_pose,  # noqa: ANN001
    pose_x,  # noqa: ANN001
    pose_y,  # noqa: ANN001
    pose_z,  # noqa: ANN001
    pose_qx,  # noqa: ANN001
    pose_qy,  # noqa: ANN001
    pose_qz,  # noqa: ANN001
    pose_qw,  # noqa: ANN001
    pose_std_pos,  # noqa: ANN001
    pose_std_quat,  # noqa: ANN001
):
    """One kalmanTask() iteration at now_ms (uint32 ms); returns externalize()'s 16-tuple (state_t).

    gyro in deg/s and acc in g as the sensors task queues them; position (m) with its standard deviation;
    pose: position, quaternion (x, y, z, w) and the two standard deviations. flying: supervisorIsFlying()."""
    if drv[D_RESET] != 0:
        estimator_init(x, P, meta, est, drv, params, now_ms)
        drv[D_RESET] = 0
    if now_ms >= drv[D_NEXT_PREDICTION_MS]:
        ax, ay, az = sub_sampler_finalize(est, drv, E_ACC, D_ACC_COUNT)
        gx, gy, gz = sub_sampler_finalize(est, drv, E_GYRO, D_GYRO_COUNT)
        predict(x, P, meta, params, ax, ay, az, gx, gy, gz, now_ms, flying)
        drv[D_NEXT_PREDICTION_MS] = now_ms + PREDICTION_INTERVAL_MS
    add_process_noise(P, meta, params, now_ms)
    if has_gyro:
        sub_sampler_accumulate(est, drv, E_GYRO, D_GYRO_COUNT, gyro_x, gyro_y, gyro_z)
        est[E_GYRO_LATEST] = gyro_x
        est[E_GYRO_LATEST + 1] = gyro_y
        est[E_GYRO_LATEST + 2] = gyro_z
    if has_acc:
        sub_sampler_accumulate(est, drv, E_ACC, D_ACC_COUNT, acc_x, acc_y, acc_z)
        est[E_ACC_LATEST] = acc_x
        est[E_ACC_LATEST + 1] = acc_y
        est[E_ACC_LATEST + 2] = acc_z
    if has_pos:
        update_with_position(x, P, meta, pos_x, pos_y, pos_z, pos_std)
    if has_pose:
        update_with_pose(
            x, P, meta, params, pose_x, pose_y, pose_z, pose_qx, pose_qy, pose_qz, pose_qw, pose_std_pos,
            pose_std_quat,
        )  # fmt: skip
    finalize(x, P, meta)
    if not is_state_within_bounds(x, params):
        drv[D_RESET] = 1
    return externalize(x, est[E_ACC_LATEST], est[E_ACC_LATEST + 1], est[E_ACC_LATEST + 2])


def request_reset(drv) -> None:  # noqa: ANN001
    """kalman.resetEstimation = 1: the next tick re-initialises the estimator."""
    drv[D_RESET] = 1


def make_kalman(release: str = "2026.08", now_ms: int = 0) -> tuple[np.ndarray, ...]:
    """(x, P, meta, est, drv, params) as estimatorKalmanInit leaves them at now_ms, with the release's
    default parameters; the first prediction is due at now_ms."""
    params = core.make_params(release)
    x, P, meta = core.make_core()
    est, drv = make_estimator()
    estimator_init(x, P, meta, est, drv, params, now_ms)
    drv[D_NEXT_PREDICTION_MS] = now_ms
    return x, P, meta, est, drv, params
