"""The Mellinger and Brescianini kernels against the firmware-made controller vectors (tests/data/controllers,
docs/FIRMWARE.md §19): every row of both scenarios of both releases, every output and every listed
controllerMellinger_t member, bit for bit, by the plain-Python kernels and by the same kernels compiled with
numba. Plus the float helpers' edge cases (NaN, infinities, signed zeros) in both engines.
"""

from __future__ import annotations

import ctypes
import io

import numpy as np
import pytest
from controller_vectors import (
    CONTROL_COLUMNS,
    RELEASES,
    SCENARIOS,
    mismatches,
    read_inputs,
    read_outputs,
    replay,
)
from crazyflie_twin import controller_brescianini as cb
from crazyflie_twin import controller_mellinger as cm
from crazyflie_twin import float_kernels as fk
from crazyflie_twin.libm import _libm

from harness.batch.controllers import compile_controller_kernels

f32 = np.float32
CONTROLLERS = {"mellinger": cm, "brescianini": cb}


@pytest.fixture(scope="module")
def compiled() -> dict:
    return compile_controller_kernels()


@pytest.fixture(scope="module")
def inputs() -> dict:
    return {(r, s): read_inputs(r, s) for r in RELEASES for s in SCENARIOS}


def _kernel(module, engine: str, compiled: dict):
    name = "controller_mellinger" if module is cm else "controller_brescianini"
    return getattr(module, name) if engine == "python" else compiled[name]


@pytest.mark.parametrize("engine", ["python", "compiled"])
@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("release", RELEASES)
def test_every_row_bit_for_bit(release, scenario, controller, engine, compiled, inputs) -> None:
    module = CONTROLLERS[controller]
    expected = read_outputs(release, scenario, controller)
    members = cm.STATE_MEMBERS if module is cm else {}
    got = replay(
        _kernel(module, engine, compiled), module.variant(release), module.make_state(),
        module.default_gains(release), inputs[(release, scenario)], members,
    )  # fmt: skip
    # every column the firmware wrote is compared (read_outputs keeps them all)
    assert set(expected) - {"tick"} <= set(got)
    assert len(expected["tick"]) == inputs[(release, scenario)].setpoint.shape[0]
    assert mismatches(expected, got) == []


def test_the_releases_differ_in_the_vectors(inputs) -> None:
    """CF_MASS (0.027 vs 0.029 kg) changes both controllers' outputs: the default gains of one release do
    not reproduce the other's vectors, so each release's rows test that release's constants."""
    for module, controller in ((cm, "mellinger"), (cb, "brescianini")):
        expected = read_outputs("2026.08", "C01_hover_disturbed", controller)
        kernel = getattr(module, f"controller_{controller}")
        got = replay(kernel, module.variant("2026.08"), module.make_state(), module.default_gains("2023.11"),
                     inputs[("2026.08", "C01_hover_disturbed")], {})  # fmt: skip
        outputs = {name: expected[name] for name in CONTROL_COLUMNS if name in expected}
        assert any(m.startswith(("thrust:", "thrustSi:")) for m in mismatches(outputs, got))


def test_compiled_kernels_are_float32_throughout(compiled, inputs) -> None:
    """numba promotes float32 op Python float to float64: no kernel may hold a float64 anywhere."""
    for release in RELEASES:
        for module in (cm, cb):
            replay(_kernel(module, "compiled", compiled), module.variant(release), module.make_state(),
                   module.default_gains(release), inputs[(release, "C02_goto_tracking")], {})  # fmt: skip
    # the kernels the two controllers reach; the others (the stabilizer's state quaternion, the force/torque
    # mixer) are typed only when some other test has called them in this process
    reached, todo = set(), ["controller_mellinger", "controller_brescianini"]
    while todo:
        name = todo.pop()
        if name not in reached:
            reached.add(name)
            todo += [n for n in compiled[name].py_func.__code__.co_names if n in compiled]
    typed = 0
    for name in sorted(reached):
        fn = compiled[name]
        assert fn.signatures, name  # numba typed every kernel the two call
        for sig in fn.signatures:
            buf = io.StringIO()
            fn.inspect_types(file=buf, signature=sig)
            assert "float64" not in buf.getvalue(), name
            typed += 1
    assert typed >= len(reached) > 10


# -- the float helpers: edge cases, both engines -------------------------------------------------------------

NAN = f32("nan")
INF = f32("inf")


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_f32_to_int16_as_the_host_build_converts(engine, compiled) -> None:
    """C float -> int16_t on x86-64 (cvttss2si then the low 16 bits): truncation toward 0; NaN, +-inf and
    |x| >= 2^31 give 0; in-int32 values wrap modulo 2^16 (the Intel manual's 'integer indefinite')."""
    conv = fk.f32_to_int16 if engine == "python" else compiled["f32_to_int16"]
    cases = {
        NAN: 0, -NAN: 0, INF: 0, -INF: 0, f32(32000.5): 32000, f32(-32000.5): -32000, f32(-0.0): 0,
        f32(0.99999994): 0, f32(-1.5): -1, f32(40000.0): -25536, f32(-40000.7): 25536, f32(65535.9): -1,
        f32(2147483648.0): 0, f32(-2147483648.0): 0, f32(3e9): 0, f32(32767.9): 32767, f32(-32768.9): -32768,
    }  # fmt: skip
    for x, want in cases.items():
        assert conv(x) == want, x


def _glibc2(name: str):
    fn = getattr(_libm, name)
    fn.restype = ctypes.c_float
    fn.argtypes = [ctypes.c_float, ctypes.c_float]
    return fn


SPECIALS = [f32(v) for v in (0.0, -0.0, 1.0, -1.0, 0.25, 18.0, -18.0, 1e-45, float("inf"), float("-inf"))] + [
    NAN
]


def _bits(x) -> int:
    return int(np.array([x], dtype=np.float32).view(np.uint32)[0])


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_fminf_fmaxf_constrain_are_glibcs(engine, compiled) -> None:
    """The kernels give glibc's fminf/fmaxf bit for bit on every pair of special values (signed zeros, NaN,
    infinities), and constrain is fminf(max, fmaxf(min, value)) built from glibc's own functions."""
    glibc_min, glibc_max = _glibc2("fminf"), _glibc2("fmaxf")
    pick = (lambda n: getattr(fk, n)) if engine == "python" else (lambda n: compiled[n])
    kmin, kmax, kcon, kfmax = pick("fminf"), pick("fmaxf"), pick("constrain"), pick("fmax_double")
    for x in SPECIALS:
        for y in SPECIALS:
            assert _bits(kmin(x, y)) == _bits(glibc_min(x, y)), (x, y)
            assert _bits(kmax(x, y)) == _bits(glibc_max(x, y)), (x, y)
            assert _bits(kfmax(x, y)) == _bits(glibc_max(x, y)), (x, y)
            for v in SPECIALS:
                want = glibc_min(y, glibc_max(x, v))
                assert _bits(kcon(v, x, y)) == _bits(want), (v, x, y)
    assert _bits(kcon(f32(-0.0), f32(0.0), f32(1.0))) == 0x80000000  # the tie keeps the value's -0.0
    assert kcon(NAN, f32(-1.0), f32(1.0)) == -1.0  # a NaN value gives min


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_clamp_passes_nan_and_keeps_bounds(engine, compiled) -> None:
    """math3d.h clamp: `value < min` then `value > max`, so NaN passes through and the bounds come back
    as given (the int16 clamp of +-32000 and the integrator ranges)."""
    clamp = fk.clamp if engine == "python" else compiled["clamp"]
    assert np.isnan(clamp(NAN, f32(-1.0), f32(1.0)))
    assert clamp(INF, f32(-32000.0), f32(32000.0)) == 32000.0
    assert clamp(-INF, f32(-32000.0), f32(32000.0)) == -32000.0
    assert clamp(f32(32000.5), f32(-32000.0), f32(32000.0)) == 32000.0
    assert _bits(clamp(f32(-0.0), f32(0.0), f32(1.0))) == 0x80000000
