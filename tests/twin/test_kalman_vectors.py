"""The twin's Kalman filter against the firmware-made vectors (tests/data/kalman), plain Python and compiled.

Every row of every scenario of both releases, every column, bit for bit, twice: call by call as the firmware
harness called kalman_core, and tick by tick through the driver estimator_kalman.kalman_tick (its own
prediction schedule, measurement order and finalize). The compiled kernels are the same functions compiled
with harness.batch.compiled.compile_kernel (once per module: compilation takes tens of seconds).

The behaviours these scenarios never reach (NaN and > 100 covariances, tiny variances, the supervisor's
bounds and the reset, pose updates) have tests of their own below, with the expected values from the
firmware's documented rules (docs/FIRMWARE.md §18).
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import kalman_vectors as kv  # noqa: E402
from crazyflie_twin import cmsis, estimator_kalman, kalman_core  # noqa: E402

f32 = np.float32
# NaN and infinity are inputs here on purpose; numpy's warnings about IEEE arithmetic on them are noise
pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")
CASES = [(r, s) for r in kv.RELEASES for s in kv.scenarios(r)]


@pytest.fixture(scope="module")
def compiled():
    return kv.compiled_kernels()


@pytest.fixture(scope="module")
def plain():
    return kv.plain_kernels()


@pytest.fixture(params=["plain", "compiled"])
def kernels(request, plain):
    return plain if request.param == "plain" else request.getfixturevalue("compiled")


def test_every_scenario_of_both_releases_is_present():
    for release in kv.RELEASES:
        assert kv.scenarios(release) == ["E01_hover", "E02_step_x", "E03_climb", "E04_yaw_turn"]


@pytest.mark.parametrize(("release", "scenario"), CASES)
def test_call_by_call(kernels, release, scenario):
    header, table = kv.read_table(kv.KALMAN_DIR / release / f"ekf_{scenario}.csv.gz")
    compared = kv.replay_calls(kernels, release, scenario)
    assert compared == int((table != kv.EMPTY).sum())  # every filled cell of every row


@pytest.mark.parametrize(("release", "scenario"), CASES)
def test_tick_by_tick(kernels, release, scenario):
    _, inputs = kv.read_table(kv.KALMAN_DIR / release / f"ekf_{scenario}_inputs.csv.gz")
    compared = kv.replay_ticks(kernels, release, scenario)
    assert compared == len(inputs) * (len(kv.EXT_COLUMNS) + len(kv.STATE_COLUMNS))


# ---- CMSIS ---------------------------------------------------------------------------------------------


def _firmware_constants() -> dict[str, list[tuple[int, int]]]:
    out: dict[str, list[tuple[int, int]]] = {}
    with open(kv.KALMAN_DIR / "cmsis_tables_and_constants.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            out.setdefault(row["name"], []).append((int(row["index"] or 0), int(row["hex"], 16)))
    return out


def _bits(v) -> int:
    return int(np.asarray(v, dtype=np.float32).view(np.uint32))


def test_sine_table_and_constants_are_the_compiled_ones():
    c = _firmware_constants()
    assert [b for _, b in sorted(c["sinTable_f32"])] == [_bits(v) for v in cmsis.SIN_TABLE]
    assert _bits(kalman_core.GRAVITY) == c["GRAVITY_MAGNITUDE"][0][1]
    assert _bits(estimator_kalman.ACC_FACTOR) == c["GRAVITY_MAGNITUDE"][0][1]
    assert _bits(estimator_kalman.GYRO_FACTOR) == c["DEG_TO_RAD"][0][1]
    assert _bits(kalman_core.RAD_TO_DEG) == c["RAD_TO_DEG"][0][1]


def test_cmsis_sine_and_cosine_of_one_half(kernels):
    c = _firmware_constants()
    assert _bits(f32(kernels.arm_sin_f32(f32(0.5)))) == c["arm_sin_f32(0.5)"][0][1]
    assert _bits(f32(kernels.arm_cos_f32(f32(0.5)))) == c["arm_cos_f32(0.5)"][0][1]


def test_cmsis_sine_and_cosine_are_the_interpolated_table_everywhere(kernels):
    # linear interpolation over 512 intervals of a turn: error <= h²/8 = (2 pi/512)²/8 = 1.9e-5, for negative
    # arguments (the floor branch) and several turns too
    xs = np.linspace(-20.0, 20.0, 4001).astype(np.float32)
    for x in xs:
        assert abs(float(kernels.arm_sin_f32(x)) - math.sin(float(x))) < 2.0e-5
        assert abs(float(kernels.arm_cos_f32(x)) - math.cos(float(x))) < 2.0e-5


def test_cmsis_whole_turn_wraps_to_the_first_entry(kernels):
    # x/(2 pi) rounds to exactly 1.0: the index rotates down to 0 and fract to 0, giving sinTable[0] = 0
    x = f32(1.0) / cmsis.INV_TWO_PI
    assert x * cmsis.INV_TWO_PI == f32(1.0)
    assert _bits(f32(kernels.arm_sin_f32(x))) == 0


def test_cmsis_nan_and_infinity_give_nan(kernels):
    for x in (f32("nan"), f32("inf"), f32("-inf")):
        assert math.isnan(kernels.arm_sin_f32(x))
        assert math.isnan(kernels.arm_cos_f32(x))


def test_arm_sqrt_is_sqrtf_and_zero_below_zero_and_for_nan(kernels):
    rng = np.random.default_rng(7)
    xs = np.concatenate(
        (rng.random(500, dtype=np.float32) * f32(10), np.array([0.0, 1e-30, 3e38, np.inf], dtype=np.float32))
    )
    for x in xs:
        assert _bits(f32(kernels.arm_sqrt_f32(x))) == _bits(np.sqrt(x))  # IEEE sqrt is correctly rounded
    for x in (f32(-1e-30), f32(-4.0), f32("-inf"), f32("nan")):
        assert _bits(f32(kernels.arm_sqrt_f32(x))) == 0


@pytest.mark.parametrize(
    ("value", "as_int32", "as_uint16"),
    [
        # x86-64 C casts (cvttss2si): toward zero; NaN and out of range give INT32_MIN; uint16: its low bits
        (float("nan"), -(2**31), 0),
        (float("inf"), -(2**31), 0),
        (float("-inf"), -(2**31), 0),
        (32000.5, 32000, 32000),
        (-32000.5, -32000, 33536),
        (-0.0, 0, 0),
        (70000.5, 70000, 4464),
        (3e9, -(2**31), 0),
        (-1.5, -1, 65535),
    ],
)
def test_float_to_integer_casts(kernels, value, as_int32, as_uint16):
    assert kernels.to_int32(f32(value)) == as_int32
    assert kernels.to_uint16(f32(value)) == as_uint16


# ---- covariance rules ----------------------------------------------------------------------------------


def _core(release="2026.08"):
    params = kalman_core.make_params(release)
    x, P, meta = kalman_core.make_core()
    kalman_core.core_init(x, P, meta, params, 0)
    return x, P, meta, params


def test_symmetrise_bounds_nan_large_and_tiny_variances(kernels):
    P = np.zeros((9, 9), dtype=np.float32)
    P[0, 0] = np.nan  # NaN -> 100
    P[1, 1] = f32(250.0)  # > 100 -> 100
    P[2, 2] = f32(1e-9)  # diagonal < 1e-6 -> 1e-6
    P[3, 3] = f32(-5.0)  # negative diagonal -> 1e-6
    P[4, 5], P[5, 4] = f32(-7.0), f32(-7.0)  # no lower bound off the diagonal
    P[6, 7], P[7, 6] = f32(1.0), f32(3.0)  # 0.5*1 + 0.5*3
    P[0, 8], P[8, 0] = f32(150.0), f32(150.0)  # > 100 off the diagonal -> 100
    P[8, 8] = f32(0.25)
    # 0.5f*x + 0.5f*y, not (x + y)/2: they differ only for subnormals; half the smallest subnormal rounds to 0
    tiny = np.array([1], dtype=np.uint32).view(np.float32)[0]
    P[1, 2], P[2, 1] = tiny, tiny
    kernels.symmetrise(P)
    assert _bits(P[1, 2]) == 0 and _bits(P[2, 1]) == 0
    assert P[0, 0] == 100 and P[1, 1] == 100
    assert P[2, 2] == f32(1e-6) and P[3, 3] == f32(1e-6)
    assert P[4, 5] == P[5, 4] == -7
    assert P[6, 7] == P[7, 6] == 2
    assert P[0, 8] == P[8, 0] == 100
    assert P[8, 8] == f32(0.25)
    assert P[1, 0] == 0 and P[4, 4] == f32(1e-6)


def test_scalar_update_mirrors_the_upper_triangle(kernels):
    # K[i]*R*K[j] and K[j]*R*K[i] can differ in the last bit; the firmware computes the upper triangle
    # (j >= i) and copies it, so P stays exactly symmetric after an update
    x, P, meta, params = _core()
    rng = np.random.default_rng(3)
    a = rng.standard_normal((9, 9)).astype(np.float32) * f32(0.1)
    P[:, :] = kalman_core.mat_mult(a, a.T.copy()) + np.eye(9, dtype=np.float32)
    h = rng.standard_normal(9).astype(np.float32)
    kernels.scalar_update(x, P, meta, h, f32(0.3), f32(0.7))
    assert (P.view(np.uint32) == P.T.view(np.uint32)).all()
    assert np.isfinite(P).all()


def test_update_with_nan_measurement_bounds_the_covariance(kernels):
    # a NaN innovation makes the state NaN but not the covariance (its gain does not depend on the error)
    x, P, meta, params = _core()
    kernels.add_process_noise(P, meta, params, 1)
    kernels.update_with_position(x, P, meta, f32("nan"), f32(0.0), f32(0.0), f32(0.01))
    assert math.isnan(x[kalman_core.X])
    assert np.isfinite(P).all()


def test_matrix_product_sums_in_ascending_order_from_plus_zero(kernels):
    # (1e8 + 1) - 1e8 in float32 ascending gives 0, descending 1; and 0.0f + (-0.0) is +0.0
    a = np.array([[1e8, 1.0, -1e8]], dtype=np.float32)
    b = np.ones((3, 1), dtype=np.float32)
    assert kernels.mat_mult(a, b)[0, 0] == 0
    neg_zero = kernels.mat_mult(np.array([[-0.0]], dtype=np.float32), np.array([[1.0]], dtype=np.float32))
    assert _bits(neg_zero[0, 0]) == 0


# ---- supervisor and reset ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("index", "value", "inside"),
    [
        (kalman_core.X, 100.0, True),
        (kalman_core.X, 100.01, False),
        (kalman_core.Y, -100.01, False),
        (kalman_core.Z, 1e9, False),
        (kalman_core.PX, 10.0, True),
        (kalman_core.PY, 10.01, False),
        (kalman_core.PZ, -10.01, False),
        (kalman_core.X, float("nan"), True),  # NaN passes: both comparisons are false
        (kalman_core.PX, float("inf"), False),
        (kalman_core.D0, 1e9, True),  # attitude errors are not checked
    ],
)
def test_supervisor_bounds(kernels, index, value, inside):
    x, P, meta, params = _core()
    x[kalman_core.I_S + index] = f32(value)
    assert bool(kernels.is_state_within_bounds(x, params)) is inside


def test_supervisor_limits_are_parameters_and_zero_disables_them(kernels):
    x, P, meta, params = _core()
    x[kalman_core.I_S + kalman_core.X] = f32(150.0)
    x[kalman_core.I_S + kalman_core.PX] = f32(15.0)
    assert not kernels.is_state_within_bounds(x, params)
    params[estimator_kalman.parameter_index("2026.08", "kalman.maxPos")] = 0
    assert not kernels.is_state_within_bounds(x, params)
    params[estimator_kalman.parameter_index("2026.08", "kalman.maxVel")] = 0
    assert kernels.is_state_within_bounds(x, params)


def _tick(k, state, now_ms, flying=True, pos=None, imu=True, acc_x=0.0):
    x, P, meta, est, drv, params = state
    z = f32(0.0)
    has_pos = pos is not None
    px, py, pz = (f32(v) for v in (pos or (0.0, 0.0, 0.0)))
    return k.kalman_tick(
        x, P, meta, est, drv, params, now_ms, flying, imu, z, z, z, imu, f32(acc_x), z, f32(1.0),
        has_pos, px, py, pz, f32(0.01), False, z, z, z, z, z, z, f32(1.0), z, z,
    )  # fmt: skip


def test_out_of_bounds_resets_at_the_start_of_the_next_tick(kernels):
    state = estimator_kalman.make_kalman("2026.08", 0)
    x, P, meta, est, drv, params = state
    for now in range(1, 18):
        _tick(kernels, state, now)
    x[kalman_core.I_S + kalman_core.X] = f32(150.0)  # a diverged estimate
    ext = _tick(kernels, state, 18, acc_x=0.125)
    assert ext[0] == f32(150.0)  # this tick still externalizes it
    assert drv[estimator_kalman.D_RESET] == 1
    ext = _tick(kernels, state, 19, imu=False)
    # accLatest is not part of the estimator's reset: R = I after it, so world acc = (0.125, 0, 1 - 1)
    assert (ext[6], ext[7], ext[8]) == (f32(0.125), 0, 0)
    # re-initialised at 19: position 0, P from the initial deviations (process noise at 19 has dt = 0, so the
    # initial 10000 stays), both clocks at 19, the sub-samplers emptied
    assert drv[estimator_kalman.D_RESET] == 0
    assert x[kalman_core.I_S + kalman_core.X] == 0
    assert P[0, 0] == 10000
    assert meta[kalman_core.M_LAST_PREDICTION_MS] == 19
    assert meta[kalman_core.M_LAST_PROCESS_NOISE_MS] == 19
    assert drv[estimator_kalman.D_ACC_COUNT] == 0  # the samples queued before the reset are dropped
    # the prediction schedule keeps its phase: 21 is due (dt = 2 ms), not 29
    assert drv[estimator_kalman.D_NEXT_PREDICTION_MS] == 21
    _tick(kernels, state, 21)
    assert meta[kalman_core.M_LAST_PREDICTION_MS] == 21
    assert P[0, 0] == 100  # the first process noise with dt > 0 clamps the initial 10000


def test_reset_request_parameter(kernels):
    state = estimator_kalman.make_kalman("2023.11", 0)
    x, P, meta, est, drv, params = state
    for now in range(1, 40):
        _tick(kernels, state, now, pos=(0.5, 0.0, 0.0))
    assert x[kalman_core.I_S + kalman_core.X] > f32(0.1)
    estimator_kalman.request_reset(drv)
    _tick(kernels, state, 40)
    assert x[kalman_core.I_S + kalman_core.X] == 0
    assert meta[kalman_core.M_LAST_PREDICTION_MS] == 40


def test_kalman_parameter_names_per_release():
    assert estimator_kalman.parameter_index("2026.08", "kalman.dragB_x") == kalman_core.K_DRAG_X
    with pytest.raises(ValueError, match="not a Kalman parameter of firmware 2023.11"):
        estimator_kalman.parameter_index("2023.11", "kalman.dragB_x")
    with pytest.raises(ValueError, match="unknown firmware release"):
        kalman_core.make_params("2099.01")


def test_pose_residual_order_differs_between_releases(kernels):
    # the estimate is yawed by 0.6 rad, the measurement is that attitude with a further small roll about a
    # world axis; q_ekf^-1 * q_meas (2023.11) and q_meas * q_ekf^-1 (2026.08) give the same error vector in
    # two frames that differ by the yaw, so the D0/D1 directions of the two releases differ by 0.6 rad
    yaw, roll = 0.6, 0.05
    cy, sy, cr, sr = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(roll / 2), math.sin(roll / 2)
    q_meas = (f32(sr * cy), f32(-sr * sy), f32(cr * sy), f32(cr * cy))  # x, y, z, w
    angles = {}
    for release in kv.RELEASES:
        x, P, meta, params = _core(release)
        kernels.add_process_noise(P, meta, params, 1)
        x[kalman_core.I_Q : kalman_core.I_Q + 4] = [cy, 0.0, 0.0, sy]
        z = f32(0.0)
        kernels.update_with_pose(x, P, meta, params, z, z, z, *q_meas, f32(0.01), f32(4.5e-3))
        d0, d1 = x[kalman_core.I_S + kalman_core.D0], x[kalman_core.I_S + kalman_core.D1]
        assert math.hypot(d0, d1) > 0.01
        angles[release] = math.atan2(d1, d0)
    assert sorted(abs(a) for a in angles.values()) == pytest.approx([0.0, yaw], abs=0.02)


@pytest.mark.parametrize(("release", "drag_shows"), [("2023.11", False), ("2026.08", True)])
def test_drag_terms_only_in_2026_08(kernels, release, drag_shows):
    # level hover, body velocity 1 m/s along x, no rotation: dp/dt = -dragB_x * v (2026.08's drag model;
    # 2023.11 has none), so one 10 ms prediction takes 0.01 * 0.5 off PX
    x, P, meta, params = _core(release)
    params[kalman_core.K_DRAG_X] = f32(0.5)
    x[kalman_core.I_S + kalman_core.PX] = f32(1.0)
    z = f32(0.0)
    kernels.predict(x, P, meta, params, z, z, kalman_core.GRAVITY, z, z, z, 10, True)
    px = x[kalman_core.I_S + kalman_core.PX]
    assert px == (f32(1.0) - f32(0.01) * f32(0.5) if drag_shows else f32(1.0))


def _random_covariance(rng, scale_exponents=True):
    a = rng.standard_normal((9, 9))
    if scale_exponents:
        a = a * 10.0 ** rng.integers(-6, 3, (9, 9))
    return a.astype(np.float32)


@pytest.mark.parametrize("m", range(9))
def test_unit_row_update_is_the_general_update_bit_for_bit(kernels, m):
    # scalar_update_unit skips the products with zeros; the general scalar_update is arm_mat_mult_f32's loops
    # literally. Random P (badly scaled, with -0.0, zeros and negative entries), random errors and deviations,
    # and non-finite P (NaN, +-inf), where both must give the same bits too.
    rng = np.random.default_rng(100 + m)
    for trial in range(60):
        P = _random_covariance(rng)
        if trial % 5 == 1:
            P[rng.integers(9), :] = -0.0
        if trial % 5 == 2:
            P[:, m] = 0.0
        if trial % 7 == 3:
            P[rng.integers(9), rng.integers(9)] = [np.nan, np.inf, -np.inf][trial % 3]
        std = f32([0.01, 0.0, 1e-20, 3.0][trial % 4])
        error = f32(rng.standard_normal())
        x1, _, meta1 = kalman_core.make_core()
        x1[:9] = rng.standard_normal(9).astype(np.float32)
        x2, P2, meta2 = x1.copy(), P.copy(), meta1.copy()
        P1 = P.copy()
        kernels.scalar_update(x1, P1, meta1, kalman_core.unit_row(m), error, std)
        kernels.scalar_update_unit(x2, P2, meta2, m, error, std)
        assert (x1.view(np.uint32) == x2.view(np.uint32)).all(), trial
        assert (P1.view(np.uint32) == P2.view(np.uint32)).all(), trial
        assert meta1[kalman_core.M_IS_UPDATED] == meta2[kalman_core.M_IS_UPDATED] == 1
