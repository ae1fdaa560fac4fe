"""Stabilizer.firmware_inputs rounds each input as docs/FIRMWARE.md §16.1 says: the firmware value in double
(degrees as x * RAD2DEG, the legacy pitch as -(pitch * RAD2DEG)), then one round to nearest binary32, ties
to even.

The reference is the conversion the twin used before (filling a float32 numpy array with the doubles, which
is numpy's double -> float cast, a C `(float)` cast): the two must agree bit for bit, sign of zero included,
over doubles from the whole exponent range, both zeros, subnormals of both formats, values too large for
binary32, and values on and one double ulp either side of binary32 rounding ties.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from crazyflie_twin import Stabilizer

RAD2DEG = 180.0 / math.pi  # docs/FIRMWARE.md §16.1: RAD2DEG_f64 = 180.0 / math.pi
INPUTS = (
    "p", "q", "r", "roll", "pitch", "yaw", "x", "y", "z", "vx", "vy", "vz", "vbat",
    "x_sp", "y_sp", "z_sp", "yaw_sp",
)  # fmt: skip
DEGREES = {"p", "q", "r", "roll", "pitch", "yaw", "yaw_sp"}


def section_16_1(values: dict[str, float]) -> tuple[float, ...]:
    """The doubles §16.1 hands to C, in firmware_inputs' order."""
    return tuple(
        -(values[n] * RAD2DEG) if n == "pitch" else values[n] * RAD2DEG if n in DEGREES else values[n]
        for n in INPUTS
    )


def old_rounding(raw: tuple[float, ...]) -> np.ndarray:
    buf = np.zeros(len(raw), dtype=np.float32)
    buf[:] = raw
    return buf


def doubles() -> list[float]:
    """Finite doubles that probe binary32 rounding (NaN-free; infinities come only from overflow)."""
    rng = np.random.default_rng(20261216)
    f32 = np.finfo(np.float32)
    out = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1.7976931348623157e308]
    out += [-1.7976931348623157e308, -2.2250738585072014e-308]
    out += [float(f32.max), -float(f32.max), float(f32.smallest_subnormal), float(f32.smallest_normal)]
    out += [float(f32.smallest_subnormal) / 2, float(f32.smallest_subnormal) * 0.75, 3.4028235677973366e38]
    # any bit pattern of a finite double: the whole exponent range, both signs
    bits = rng.integers(0, 2**64, size=20_000, dtype=np.uint64)
    any_double = bits.view(np.float64)
    out += [float(x) for x in any_double[np.isfinite(any_double)]]
    # the binary32 range where the flight's values live: normals, subnormals, around 1
    out += [float(x) for x in rng.uniform(-400.0, 400.0, 5_000)]
    out += [float(x) for x in np.ldexp(rng.uniform(-1.0, 1.0, 5_000), rng.integers(-160, 130, 5_000))]
    # ties: the double exactly between two neighbouring binary32 values (exact: 25 significant bits), and
    # the doubles one ulp below and above it
    lo = np.ldexp(rng.uniform(-1.0, 1.0, 5_000), rng.integers(-149, 128, 5_000)).astype(np.float32)
    hi = np.nextafter(lo, np.copysign(np.float32(np.inf), lo))
    for a, b in zip(lo.tolist(), hi.tolist(), strict=True):
        if math.isfinite(b):
            mid = (a + b) / 2.0
            out += [mid, math.nextafter(mid, -math.inf), math.nextafter(mid, math.inf)]
    return out


def is_tie(x: float) -> bool:
    """True if x lies exactly halfway between two neighbouring binary32 values."""
    with np.errstate(over="ignore"):
        near = np.float32(x)
        if not np.isfinite(near) or float(near) == x:
            return False
        other = np.nextafter(near, np.float32(math.copysign(math.inf, x - float(near))))
    return (float(near) + float(other)) / 2.0 == x


def test_the_sample_holds_ties_and_their_neighbours() -> None:
    sample = doubles()
    ties = [x for x in sample if is_tie(x)]
    assert len(ties) > 4000
    assert sum(np.float32(x).view(np.uint32) % 2 == 1 for x in ties) == 0  # ties went to the even one
    assert any(not is_tie(x) and is_tie(math.nextafter(x, math.inf)) for x in sample)


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
def test_float32_inputs_round_as_the_old_array_cast(release: str) -> None:
    twin = Stabilizer(release)
    sample = doubles()
    mismatches = []
    with np.errstate(over="ignore"):
        for k in range(len(sample)):
            # every input gets a different value of the sample, so each channel sees all of them
            values = {name: sample[(k + 11 * i) % len(sample)] for i, name in enumerate(INPUTS)}
            for name, value in values.items():
                setattr(twin, name, value)
            got = twin.firmware_inputs()
            expected = old_rounding(section_16_1(values))
            assert all(type(v) is np.float32 for v in got)
            got_bits = np.array(got, dtype=np.float32).view(np.uint32)
            if not np.array_equal(got_bits, expected.view(np.uint32)):
                mismatches.append(values)
    assert not mismatches, f"{len(mismatches)} input sets round differently, first: {mismatches[0]}"


def test_zero_pitch_reaches_the_firmware_as_negative_zero() -> None:
    """§16.1: pitch_deg = f32(-(pitch * RAD2DEG)); for pitch +0.0 that is -0.0, for -0.0 it is +0.0."""
    twin = Stabilizer("2023.11")
    twin.pitch, twin.x = 0.0, -0.0
    inputs = dict(zip(INPUTS, twin.firmware_inputs(), strict=True))
    assert math.copysign(1.0, inputs["pitch"]) == -1.0
    assert math.copysign(1.0, inputs["x"]) == -1.0
    twin.pitch, twin.x = -0.0, 0.0
    inputs = dict(zip(INPUTS, twin.firmware_inputs(), strict=True))
    assert math.copysign(1.0, inputs["pitch"]) == 1.0
    assert math.copysign(1.0, inputs["x"]) == 1.0


def test_seed_inputs_stay_double() -> None:
    """seed-simulink computes in double: its inputs are the §16.1 doubles themselves, sign of zero kept."""
    twin = Stabilizer("seed-simulink")
    sample = doubles()[:3000]
    for k in range(len(sample)):
        values = {name: sample[(k + 11 * i) % len(sample)] for i, name in enumerate(INPUTS)}
        for name, value in values.items():
            setattr(twin, name, value)
        got = twin.firmware_inputs()
        expected = section_16_1(values)
        assert all(type(v) is float for v in got)
        assert [math.copysign(1.0, v) for v in got] == [math.copysign(1.0, v) for v in expected]
        assert got == expected
