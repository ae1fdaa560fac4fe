"""The IMU and motion-capture sensor kernels (crazyflie_plant.imu_mocap), plain Python and compiled.

Expected values come from the driver's scale factors (sensors_bmi088_bmp3xx.c: 2·2000/65536 °/s and
2·24/65536 g per LSB, ±2000 °/s and ±24 g), the int16 sample range, and statistics of the seeded noise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from crazyflie_plant import imu_mocap as im

f32 = np.float32
G = im.GRAVITY


@pytest.fixture(scope="module")
def compiled():
    from harness.batch.compiled import compile_kernel

    adc = compile_kernel(im.adc_count, {})
    return {
        "adc_count": adc,
        "gyro_sample": compile_kernel(im.gyro_sample, {"adc_count": adc}),
        "acc_sample": compile_kernel(im.acc_sample, {"adc_count": adc}),
        "bias_walk": compile_kernel(im.bias_walk, {}),
        "mocap_due": compile_kernel(im.mocap_due, {}),
        "mocap_sample": compile_kernel(im.mocap_sample, {}),
    }


@pytest.fixture(params=["plain", "compiled"])
def k(request):
    if request.param == "plain":
        return {n: getattr(im, n) for n in ("adc_count", "gyro_sample", "acc_sample", "bias_walk",
                                            "mocap_due", "mocap_sample")}  # fmt: skip
    return request.getfixturevalue("compiled")


def test_scale_factors_are_the_drivers():
    assert im.GYRO_DPS_PER_LSB == 4000.0 / 65536.0 == 125.0 / 2048.0
    assert im.ACC_G_PER_LSB == 48.0 / 65536.0 == 3.0 / 4096.0
    # the driver multiplies in float32; the factors are exact binary fractions, so double gives the same
    for c in (-32768, -1, 0, 1, 1365, 32767):
        assert c * im.GYRO_DPS_PER_LSB == float(f32(c) * f32(2.0 * 2000.0 / 65536.0))
        assert c * im.ACC_G_PER_LSB == float(f32(c) * f32(2.0 * 24.0 / 65536.0))


def test_at_rest_the_accelerometer_reads_one_g_quantised(k):
    cx, cy, cz, ax, ay, az = k["acc_sample"](0.0, 0.0, G, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert (cx, cy, cz) == (0, 0, 1365)  # 1 g / (3/4096 g) = 1365.33
    assert az == 1365 * 3 / 4096 == 0.999755859375


def test_gyro_range_and_resolution(k):
    one_lsb = math.radians(im.GYRO_DPS_PER_LSB)
    assert k["gyro_sample"](one_lsb, -one_lsb, 0.4 * one_lsb, 0, 0, 0, 0, 0, 0, 0.0)[:3] == (1, -1, 0)
    full = math.radians(2000.0)  # +2000 °/s is 32768 LSB: saturates at the int16 maximum
    assert k["gyro_sample"](full, -full, 10 * full, 0, 0, 0, 0, 0, 0, 0.0)[:3] == (32767, -32768, 32767)
    assert k["adc_count"](float("nan"), im.GYRO_DPS_PER_LSB) == 0
    assert k["adc_count"](-1.5 * im.GYRO_DPS_PER_LSB, im.GYRO_DPS_PER_LSB) == -2  # halves away from zero


def test_accelerometer_range(k):
    assert k["acc_sample"](30 * G, -30 * G, 0.0, 0, 0, 0, 0, 0, 0, 0.0)[:3] == (32767, -32768, 0)


def test_seeded_noise_is_reproducible_and_seed_dependent():
    a = im.make_normals(7, 100, 6)
    assert (a == im.make_normals(7, 100, 6)).all()
    assert not (a == im.make_normals(8, 100, 6)).all()
    with pytest.raises(ValueError, match="channels >= 1"):
        im.make_normals(1, 10, 0)


def test_white_noise_has_its_deviation_plus_quantisation(k):
    n = im.make_normals(11, 20000, 3)
    sigma = 0.5  # deg/s per sample
    out = np.array([k["gyro_sample"](0.0, 0.0, 0.0, 0.0, 0.0, 0.0, *row, sigma)[3:] for row in n])
    expected = math.sqrt(sigma**2 + im.GYRO_DPS_PER_LSB**2 / 12)  # uniform rounding error
    assert np.std(out, axis=0) == pytest.approx([expected] * 3, rel=0.03)
    assert np.abs(np.mean(out, axis=0)).max() < 4 * sigma / math.sqrt(len(n))
    sigma_g = 0.003
    acc = np.array([k["acc_sample"](0.0, 0.0, G, 0.0, 0.0, 0.0, *row, sigma_g)[3:] for row in n])
    expected_g = math.sqrt(sigma_g**2 + im.ACC_G_PER_LSB**2 / 12)
    assert np.std(acc, axis=0) == pytest.approx([expected_g] * 3, rel=0.03)


def test_bias_random_walk_variance_grows_linearly(k):
    steps, chains, s = 200, 400, 0.01
    n = im.make_normals(5, steps * chains, 3).reshape(chains, steps, 3)
    finals = []
    for c in range(chains):
        b = (0.0, 0.0, 0.0)
        for i in range(steps):
            b = k["bias_walk"](*b, *n[c, i], s)
        finals.append(b)
    assert np.var(np.array(finals), axis=0) == pytest.approx([steps * s * s] * 3, rel=0.2)


def test_bias_shifts_the_reading(k):
    out = k["gyro_sample"](0.0, 0.0, 0.0, 0.6103515625, 0.0, -0.6103515625, 0, 0, 0, 0.0)
    assert out[:3] == (10, 0, -10)


def test_mocap_rate_and_phase(k):
    due = [t for t in range(1, 40) if k["mocap_due"](t, 10, 5)]
    assert due == [5, 15, 25, 35]
    assert not any(k["mocap_due"](t, 0, 0) for t in range(20))


def test_mocap_noise_and_latency(k):
    delay = im.MocapDelay(3)
    seen = [delay.push(float(t), 0.0, 1.0) for t in range(6)]
    assert [p[0] for p in seen] == [0.0, 0.0, 0.0, 0.0, 1.0, 2.0]  # tick n reports tick n - 3
    assert im.MocapDelay(0).push(4.0, 5.0, 6.0) == (4.0, 5.0, 6.0)
    with pytest.raises(ValueError, match="latency must be >= 0"):
        im.MocapDelay(-1)
    n = im.make_normals(3, 5000, 3)
    pos = np.array([k["mocap_sample"](1.0, 2.0, 3.0, *row, 0.001) for row in n])
    assert np.std(pos, axis=0) == pytest.approx([0.001] * 3, rel=0.05)
    assert k["mocap_sample"](1.0, 2.0, 3.0, 0.5, 0.5, 0.5, 0.0) == (1.0, 2.0, 3.0)  # off: the truth


def test_compiled_equals_plain(compiled):
    rng = np.random.default_rng(2)
    for _ in range(300):
        args = tuple(float(v) for v in rng.standard_normal(9) * [5, 5, 5, 1, 1, 1, 1, 1, 1]) + (0.3,)
        assert compiled["gyro_sample"](*args) == im.gyro_sample(*args)
        acc_args = tuple(float(v) for v in rng.standard_normal(9) * [20, 20, 20, 0.01, 0.01, 0.01, 1, 1, 1])
        assert compiled["acc_sample"](*acc_args, 0.003) == im.acc_sample(*acc_args, 0.003)
