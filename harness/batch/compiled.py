"""The models' scalar kernels compiled with numba, and the loops that run them over the lanes.

The kernels are the scalar models' own functions (crazyflie_plant.kernels): plain Python over floats, which
the FMUs run as they are. Here each one is compiled in nopython mode with the other kernels it calls bound
to their compiled versions under the same global names, so a lane runs the scalar model's arithmetic,
operation for operation. No fastmath: numba then emits IEEE operations in source order and LLVM contracts
no multiply-add into an FMA (tests/batch/test_batch_compiled.py checks the machine code), and math.sqrt,
sin, cos and atan2 are the C library's, as Python's math module calls them.
"""

from __future__ import annotations

import types
from collections.abc import Callable

import numba
import numpy as np
from crazyflie_plant import ground, kernels, rotors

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
    }
    return {**leaves, "rk4_substep": compile_kernel(kernels.rk4_substep, leaves)}


PLANT = _plant_kernels()
_rk4_substep = PLANT["rk4_substep"]


@numba.njit(**_OPTIONS)
def rk4_lanes(body, motors, y, on_ground, s, dt, lag, has_ground):  # noqa: ANN001, ANN201 - compiled
    """kernels.rk4_substep on every lane, over len(s) substeps, in place.

    body (N, 14), motors (N, 14): the kernel's tuples per lane (kernels.py's layout); y (17, N): the state,
    one row per component; on_ground (N,) bool; s (substeps, 3, N): V/V_nominal at each substep's start,
    middle and end."""
    for i in range(y.shape[1]):
        b = body[i]
        m = motors[i]
        bt = (b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8], b[9], b[10], b[11], b[12], b[13])
        mt = (m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], m[12], m[13])
        v = y[:, i]
        yt = (
            v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8],
            v[9], v[10], v[11], v[12], v[13], v[14], v[15], v[16],
        )  # fmt: skip
        g = on_ground[i]
        for k in range(s.shape[0]):
            yt, g = _rk4_substep(bt, mt, yt, s[k, 0, i], s[k, 1, i], s[k, 2, i], dt, lag, g, has_ground)
        for j in range(17):
            y[j, i] = yt[j]
        on_ground[i] = g


def warm_up() -> None:
    """Compile the lane loops now (a few seconds, once per process) rather than inside the first tick."""
    n = 1
    rk4_lanes(
        np.ones((n, 14)), np.zeros((n, 14)), np.zeros((17, n)), np.zeros(n, dtype=bool),
        np.ones((1, 3, n)), 0.001, False, True,
    )  # fmt: skip
