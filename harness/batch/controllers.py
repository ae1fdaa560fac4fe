"""The Mellinger and Brescianini controllers (crazyflie_twin.controller_mellinger, controller_brescianini)
compiled with numba from their own kernels.

Each kernel is compiled with the kernels it calls bound to their compiled versions under the same global
names (harness.batch.compiled.compile_kernel), leaves first, so a compiled controller runs the scalar twin's
operations in the same order on the same float32 values.
"""

from __future__ import annotations

from collections.abc import Callable

from crazyflie_twin import controller_brescianini, controller_mellinger, float_kernels, math3d_kernels

from harness.batch.compiled import compile_kernel

# (module, kernel name) in dependency order: every kernel comes after the kernels it calls
_ORDER = (
    (float_kernels, "radians"),
    (float_kernels, "degrees"),
    (float_kernels, "clamp"),
    (float_kernels, "fmaxf"),
    (float_kernels, "fminf"),
    (float_kernels, "constrain"),
    (float_kernels, "fmax_double"),
    (float_kernels, "f32_to_int16"),
    (math3d_kernels, "sqrtf"),
    (math3d_kernels, "vdot"),
    (math3d_kernels, "vcross"),
    (math3d_kernels, "vnormalize"),
    (math3d_kernels, "quat2rotmat"),
    (math3d_kernels, "qqmul"),
    (math3d_kernels, "qinv"),
    (math3d_kernels, "qneg"),
    (math3d_kernels, "qnormalize"),
    (math3d_kernels, "rpy2quat"),
    (math3d_kernels, "quat2yaw"),
    (controller_mellinger, "mellinger_reset"),
    (controller_mellinger, "desired_axes"),
    (controller_mellinger, "attitude_error"),
    (controller_mellinger, "controller_mellinger"),
    (controller_brescianini, "sign_of"),
    (controller_brescianini, "thrust_reduction"),
    (controller_brescianini, "outer_loop"),
    (controller_brescianini, "controller_brescianini"),
)


def compile_controller_kernels() -> dict[str, Callable]:
    """Every controller kernel compiled (lazily: numba compiles each at its first call), by name."""
    compiled: dict[str, Callable] = {}
    for module, name in _ORDER:
        compiled[name] = compile_kernel(getattr(module, name), dict(compiled))
    return compiled
