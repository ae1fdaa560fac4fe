"""The compiled controller lane loops (harness.batch.controllers): N lanes, each with its own gains, inputs
and memory, give bit for bit what N separate plain-Python runs of the twin's kernels give."""

from __future__ import annotations

import numpy as np
import pytest
from controller_vectors import read_inputs
from crazyflie_twin import controller_arrays as ca
from crazyflie_twin import controller_brescianini as cb
from crazyflie_twin import (
    controller_full_state,
    float_kernels,
    math3d_kernels,
    power_distribution_force_torque,
)
from crazyflie_twin import controller_mellinger as cm

from harness.batch import controllers as bc

TICKS = 400
LANES = 6


def _lane_gains(module, release: str) -> np.ndarray:
    """One gains row per lane: the defaults, then each lane with some gains scaled differently."""
    g = np.tile(module.default_gains(release), (LANES, 1))
    if module is cm:
        tuned = [cm.G_KP_XY, cm.G_KR_XY, cm.G_KW_Z, cm.G_MASS_THRUST, cm.G_KI_M_XY]
    else:
        tuned = [cb.G_TAU_XY, cb.G_TAU_RP, cb.G_ZETA_Z, cb.G_MIXING_FACTOR]
    for lane in range(1, LANES):
        for j, i in enumerate(tuned):
            g[lane, i] = g[lane, i] * np.float32(1.0 + 0.1 * lane * (-1) ** j) + np.float32(0.01 * lane)
    if module is cb:
        g[3, cb.G_MIXING_FACTOR] = 0.5  # the partial-mixing branch in one lane
    return g


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
@pytest.mark.parametrize("controller", bc.CONTROLLERS)
def test_lanes_equal_separate_plain_python_runs(controller: str, release: str) -> None:
    module = cm if controller == "mellinger" else cb
    kernel = cm.controller_mellinger if module is cm else cb.controller_brescianini
    variant = module.variant(release)
    inputs = read_inputs(release, "C02_goto_tracking")
    gains = _lane_gains(module, release)
    rows = [np.arange(TICKS) + 300 * lane for lane in range(LANES)]  # each lane flies its own stretch

    # the batch: all lanes per tick
    loop = bc.lane_loops()[controller]
    s = np.tile(module.make_state(), (LANES, 1))
    control = np.tile(ca.make_control(), (LANES, 1))
    batch_s = np.zeros((TICKS, LANES, s.shape[1]), dtype=np.float32)
    batch_c = np.zeros((TICKS, LANES, control.shape[1]), dtype=np.float32)
    for k in range(TICKS):
        idx = [r[k] for r in rows]
        sp, modes = inputs.setpoint[idx], inputs.modes[idx]
        st, se = inputs.state[idx], inputs.sensors[idx]
        loop(variant, s, gains, control, sp, modes, st, se, k)
        batch_s[k], batch_c[k] = s, control

    # each lane alone, plain Python
    for lane in range(LANES):
        s1, c1, g1 = module.make_state(), ca.make_control(), gains[lane].copy()
        with np.errstate(all="ignore"):
            for k in range(TICKS):
                r = rows[lane][k]
                kernel(variant, s1, g1, c1, inputs.setpoint[r], inputs.modes[r], inputs.state[r],
                       inputs.sensors[r], k)  # fmt: skip
                assert s1.tobytes() == batch_s[k, lane].tobytes(), (lane, k)
                assert c1.tobytes() == batch_c[k, lane].tobytes(), (lane, k)
    # the lanes really differ (different gains and inputs)
    assert len({batch_c[-1, lane].tobytes() for lane in range(LANES)}) == LANES


def test_plain_python_lane_loop_is_the_same_code() -> None:
    """The lane loop is itself a kernel: uncompiled it runs the plain-Python controller per lane."""
    inputs = read_inputs("2026.08", "C01_hover_disturbed")
    n = 3
    s = np.tile(cm.make_state(), (n, 1))
    g = np.tile(cm.default_gains("2026.08"), (n, 1))
    control = np.tile(ca.make_control(), (n, 1))
    s2, control2 = s.copy(), control.copy()
    with np.errstate(all="ignore"):
        for k in range(20):
            args = (inputs.setpoint[k : k + n], inputs.modes[k : k + n], inputs.state[k : k + n])
            bc.mellinger_lanes(cm.V2026_08, s, g, control, *args, inputs.sensors[k : k + n], k)
            bc.lane_loops()["mellinger"](cm.V2026_08, s2, g, control2, *args, inputs.sensors[k : k + n], k)
    assert s.tobytes() == s2.tobytes() and control.tobytes() == control2.tobytes()


def test_no_fma_in_the_compiled_controllers() -> None:
    """No multiply-add contracted into an FMA anywhere in the lane loops and the kernels they inline."""
    loops = bc.lane_loops()
    inputs = read_inputs("2026.08", "C01_hover_disturbed")
    for name, module in (("mellinger", cm), ("brescianini", cb)):
        s, g, c = module.make_state()[None], module.default_gains("2026.08")[None], ca.make_control()[None]
        loops[name](
            1, s, g, c, inputs.setpoint[:1], inputs.modes[:1], inputs.state[:1], inputs.sensors[:1], 0
        )
        asm = "\n".join(loops[name].inspect_asm().values())
        assert "vfmadd" not in asm and "vfmsub" not in asm and "vfnmadd" not in asm, name
        assert "cvttss2si" in asm or name == "brescianini"  # the int16 conversion is compiled code


def test_the_compiled_kernels_are_the_twins_own_code() -> None:
    """Written once: every compiled kernel runs the code object of the twin module's function, not a copy."""
    modules = (cm, cb, float_kernels, math3d_kernels, controller_full_state, power_distribution_force_torque)
    for name, dispatcher in bc.compile_controller_kernels().items():
        owners = [
            m
            for m in modules
            if hasattr(m, name) and getattr(m, name).__code__ is dispatcher.py_func.__code__
        ]
        assert owners, name
    assert bc.lane_loops()["mellinger"].py_func.__code__ is bc.mellinger_lanes.__code__
