"""harness.batch.vlibm gives, lane by lane, the bits of the scalar calls the models make.

The float32 functions are compared with crazyflie_twin.libm (glibc through ctypes, what the twin calls) on a
dense sample of bit patterns (every 2^13-th, all exponents and signs: 524 288 values) plus edge values, and on
the ranges the firmware feeds them (yaw in rad for sinf/cosf, the 2026.08 law's cube-root arguments). The
double functions are compared with Python's math module, which the plant calls. The fallback without a C
compiler (ctypes per lane) must agree too. Also: numpy's own sin differs, so the shim is not a no-op.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from crazyflie_twin import libm as twin_libm

from harness.batch.vlibm import VectorLibm, vlibm

EDGE32 = np.array(
    [0.0, -0.0, np.inf, -np.inf, np.nan, 1e-45, -1e-45, 1.1754942e-38, 3.4028235e38, -3.4028235e38,
     math.pi, -math.pi, math.pi / 2, 1e-7, 1e7, 1e20, -1e20, 0.5, 1.0, -1.0, 2.0, 27.0, -8.0],
    dtype=np.float32,
)  # fmt: skip


def _bits32(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float32).view(np.uint32)


def _dense32() -> np.ndarray:
    patterns = np.arange(0, 2**32, 2**13, dtype=np.uint64).astype(np.uint32) + np.uint32(77)
    return np.concatenate([patterns.view(np.float32), EDGE32])


def _scalar32(name: str, x: np.ndarray) -> np.ndarray:
    fn = getattr(twin_libm, name)
    return np.array([fn(v) for v in x.tolist()], dtype=np.float32)


@pytest.mark.parametrize("name", ["sinf", "cosf", "tanf", "cbrtf"])
def test_float32_functions_equal_the_twins_ctypes_calls(name: str) -> None:
    x = _dense32()
    got = getattr(vlibm(), name)(x)
    want = _scalar32(name, x)
    same = (_bits32(got) == _bits32(want)) | (np.isnan(got) & np.isnan(want))
    assert same.all(), f"{name}: {np.count_nonzero(~same)} of {x.size} differ, first at {x[~same][:3]}"


def test_firmware_ranges_dense() -> None:
    """sinf/cosf over yaw in [-pi, pi] as the position controller forms psi, cbrtf over the cubic's range."""
    lm = vlibm()
    yaw_deg = np.linspace(-180.0, 180.0, 200_001, dtype=np.float32)
    psi = (yaw_deg * np.float32(math.pi)) / np.float32(180.0)
    for name in ("sinf", "cosf"):
        assert np.array_equal(_bits32(getattr(lm, name)(psi)), _bits32(_scalar32(name, psi))), name
    q = np.linspace(-2.0, 2.0, 200_001, dtype=np.float32)
    assert np.array_equal(_bits32(lm.cbrtf(q)), _bits32(_scalar32("cbrtf", q)))


def test_glibc_fingerprint_through_the_shim() -> None:
    """docs/FIRMWARE.md §16.10's fingerprint values (glibc 2.36) come out of the vector calls too."""
    lm = vlibm()
    for name, arg, expected in twin_libm.FINGERPRINT:
        x = np.array([arg], dtype=np.uint32).view(np.float32)
        assert int(_bits32(getattr(lm, name)(x))[0]) == expected, name


def test_double_functions_equal_math() -> None:
    rng = np.random.default_rng(14)
    x = np.concatenate(
        [
            rng.uniform(-4.0, 4.0, 100_000),
            rng.uniform(-1e-3, 1e-3, 20_000),
            np.ldexp(rng.uniform(-1.0, 1.0, 20_000), rng.integers(-60, 30, 20_000)),
            [0.0, -0.0, 1e-300, math.pi, -math.pi / 2],
        ]
    )
    lm = vlibm()
    for name in ("sin", "cos", "exp"):
        arg = np.clip(x, -700.0, 700.0) if name == "exp" else x  # math.exp raises on overflow
        want = np.array([getattr(math, name)(v) for v in arg.tolist()])
        assert np.array_equal(getattr(lm, name)(arg).view(np.uint64), want.view(np.uint64)), name
    u = np.clip(x, -1.0, 1.0)
    want = np.array([math.asin(v) for v in u.tolist()])
    assert np.array_equal(lm.asin(u).view(np.uint64), want.view(np.uint64))
    y = rng.uniform(-2.0, 2.0, x.size)
    y[:5] = [0.0, -0.0, 0.0, -0.0, 1.0]
    x2 = x.copy()
    x2[:5] = [1.0, 1.0, -1.0, -1.0, 0.0]
    want = np.array([math.atan2(a, b) for a, b in zip(y.tolist(), x2.tolist(), strict=True)])
    assert np.array_equal(lm.atan2(y, x2).view(np.uint64), want.view(np.uint64))


def test_fallback_without_compiler_agrees() -> None:
    fallback = VectorLibm(use_shim=False)
    assert fallback.kind == "ctypes per lane"
    x = _dense32()[::16]
    for name in ("sinf", "cosf", "tanf", "cbrtf"):
        a, b = getattr(fallback, name)(x), getattr(vlibm(), name)(x)
        assert ((_bits32(a) == _bits32(b)) | (np.isnan(a) & np.isnan(b))).all(), name
    d = np.linspace(-3.0, 3.0, 5001)
    for name in ("sin", "cos", "asin", "exp"):
        arg = np.clip(d, -1, 1) if name == "asin" else d
        assert np.array_equal(getattr(fallback, name)(arg), getattr(vlibm(), name)(arg)), name
    assert np.array_equal(fallback.atan2(d, d[::-1]), vlibm().atan2(d, d[::-1]))


def test_the_shim_is_compiled_and_numpy_differs() -> None:
    """The suite runs where gcc exists; numpy's float32 sin is another implementation (why vlibm exists)."""
    assert vlibm().kind == "C shim"
    psi = np.linspace(-math.pi, math.pi, 100_001, dtype=np.float32)
    assert not np.array_equal(_bits32(np.sin(psi)), _bits32(vlibm().sinf(psi)))
