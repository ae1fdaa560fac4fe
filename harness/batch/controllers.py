"""The Mellinger and Brescianini controllers (crazyflie_twin.controller_mellinger, controller_brescianini)
compiled with numba from their own kernels, and loops that run either over N lanes.

Each kernel is compiled with the kernels it calls bound to their compiled versions under the same global
names (harness.batch.compiled.compile_kernel), leaves first, so a compiled controller runs the scalar twin's
operations in the same order on the same float32 values. A lane loop takes one row per lane of every array
the kernel takes: state (N, K), gains (N, G) (so each lane can fly its own gains), control_t (N, 9),
setpoint (N, 20), modes (N, 7), state estimate (N, 13) and sensors (N, 6), and calls the compiled kernel on
each row in place, all lanes at the same stabilizer step.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from crazyflie_twin import (
    controller_brescianini,
    controller_full_state,
    controller_mellinger,
    float_kernels,
    math3d_kernels,
    power_distribution_force_torque,
)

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
    (controller_full_state, "state_quaternion"),
    (power_distribution_force_torque, "f32_to_int32"),
    (power_distribution_force_torque, "power_distribution_force_torque"),
)

CONTROLLERS = ("mellinger", "brescianini")


def compile_controller_kernels() -> dict[str, Callable]:
    """Every controller kernel compiled (lazily: numba compiles each at its first call, then keeps it for
    the process), by name."""
    return dict(_compiled_kernels())


@functools.cache
def _compiled_kernels() -> dict[str, Callable]:
    compiled: dict[str, Callable] = {}
    for module, name in _ORDER:
        compiled[name] = compile_kernel(getattr(module, name), dict(compiled))
    return compiled


# the kernels the lane loops call, by the global names compile_kernel rebinds to the compiled versions
_mellinger = controller_mellinger.controller_mellinger
_brescianini = controller_brescianini.controller_brescianini


def mellinger_lanes(release, s, g, control, sp, modes, st, sens, step):  # noqa: ANN001, ANN201 - a kernel
    """controller_mellinger on every lane (row) at stabilizer step `step`, in place."""
    for i in range(s.shape[0]):
        _mellinger(release, s[i], g[i], control[i], sp[i], modes[i], st[i], sens[i], step)


def brescianini_lanes(release, s, g, control, sp, modes, st, sens, step):  # noqa: ANN001, ANN201 - a kernel
    """controller_brescianini on every lane (row) at stabilizer step `step`, in place."""
    for i in range(s.shape[0]):
        _brescianini(release, s[i], g[i], control[i], sp[i], modes[i], st[i], sens[i], step)


_state_quaternion = controller_full_state.state_quaternion
_force_torque = power_distribution_force_torque.power_distribution_force_torque


def full_state_lanes(
    kind, release, mel_s, mel_g, bre_s, bre_g, control, sp, modes, st, sens, ft_k, ft_out, step
):  # noqa: ANN001, ANN201, E501, PLR0913 - a kernel
    """The stabilizer's full-state controller step on the lanes that fly one (kind[i]: 2 Mellinger, 4
    Brescianini, else none): the state quaternion from the state's angles, the controller, and for
    Brescianini the force/torque mixer into ft_out[i] (Stabilizer._run_full and _control_motors)."""
    for i in range(kind.shape[0]):
        k = kind[i]
        if k == 2:
            _state_quaternion(st[i])
            _mellinger(release, mel_s[i], mel_g[i], control[i], sp[i], modes[i], st[i], sens[i], step)
        elif k == 4:
            _state_quaternion(st[i])
            _brescianini(release, bre_s[i], bre_g[i], control[i], sp[i], modes[i], st[i], sens[i], step)
            _force_torque(ft_k[i], control[i], ft_out[i])


@functools.cache
def lane_loops() -> dict[str, Callable]:
    """The compiled lane loops by controller name ("mellinger", "brescianini"), made once per process
    (numba compiles each at its first call, a few seconds)."""
    kernels = compile_controller_kernels()
    return {
        "mellinger": compile_kernel(mellinger_lanes, {"_mellinger": kernels["controller_mellinger"]}),
        "brescianini": compile_kernel(brescianini_lanes, {"_brescianini": kernels["controller_brescianini"]}),
        "full_state": compile_kernel(
            full_state_lanes,
            {
                "_mellinger": kernels["controller_mellinger"],
                "_brescianini": kernels["controller_brescianini"],
                "_state_quaternion": kernels["state_quaternion"],
                "_force_torque": kernels["power_distribution_force_torque"],
            },
        ),
    }
