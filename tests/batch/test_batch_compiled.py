"""The compiled lanes run the scalar kernels' IEEE operations as written: no multiply-add is contracted into
an FMA (one rounding instead of two would change the lanes' bits against the FMUs' plain Python), and the
detector is shown to see one where fastmath allows it."""

from __future__ import annotations

from pathlib import Path

import numba
import pytest

from harness.batch import compiled

_FMA = ("vfmadd", "vfmsub", "vfnmadd", "vfnmsub")


def _fma_count(dispatcher) -> int:
    asm = "\n".join(dispatcher.inspect_asm().values())
    return sum(asm.count(op) for op in _FMA)


def test_no_fma_in_the_compiled_plant() -> None:
    compiled.warm_up()
    counts = {"rk4_lanes": _fma_count(compiled.rk4_lanes)}
    counts.update({name: _fma_count(f) for name, f in compiled.PLANT.items()})
    counts.update({name: _fma_count(f) for name, f in compiled.LAWS.items()})
    for loop in ("seed_lanes", "eq13_lanes", "cubic_lanes", "ocv_ir_lanes", "shaft_power_lanes"):
        counts[loop] = _fma_count(getattr(compiled, loop))
    assert not any(counts.values()), counts


def test_no_fma_in_the_compiled_twin() -> None:
    compiled.warm_up()
    loops = ("lpf2p_lanes", "controller_lanes", "motors_lanes")
    counts = {name: _fma_count(getattr(compiled, name)) for name in loops}
    counts.update({name: _fma_count(f) for name, f in compiled.TWIN.items()})
    assert not any(counts.values()), counts


def test_the_lanes_run_the_scalar_models_own_code() -> None:
    # written once: each compiled kernel is the model package's function object's code, not a copy
    from crazyflie_plant import ground, kernels, rigid_body, rotors

    sources = {
        "rk4_substep": kernels.rk4_substep, "effects_substep": kernels.effects_substep,
        "effects_derivative": kernels.effects_derivative, "rates": kernels.rates,
        "touchdown": ground.touchdown, "quat_to_euler": rigid_body.quat_to_euler,
        "_wrench": rotors.body_wrench, "_lag_stages": rotors.lag_stages,
        "seed_substep": kernels.seed_substep, "seed_stage": kernels.seed_stage,
        "quat_mul": rigid_body.quat_mul, "quat_exp_rate": rigid_body.quat_exp_rate,
        "normalised": rigid_body.normalised,
    }  # fmt: skip
    for name, func in sources.items():
        assert compiled.PLANT[name].py_func.__code__ is func.__code__, name
    from crazyflie_plant import battery, effects, thrust

    laws = {
        "eq13_speed": thrust.eq13_speed, "cubic_speed": thrust.cubic_speed,
        "ocv_ir_voltage": battery.ocv_ir_voltage, "shaft_power": effects.shaft_power,
    }  # fmt: skip
    for name, func in laws.items():
        assert compiled.LAWS[name].py_func.__code__ is func.__code__, name
    from crazyflie_twin import (
        attitude_pid_controller,
        controller_pid,
        filter,
        motors,
        pid,
        position_controller_pid,
        power_distribution_quadrotor,
    )  # fmt: skip

    modules = (
        pid, filter, attitude_pid_controller, position_controller_pid, controller_pid,
        power_distribution_quadrotor, motors,
    )  # fmt: skip
    twin = {name: getattr(m, name) for m in modules for name in compiled.TWIN if hasattr(m, name)}
    assert sorted(twin) == sorted(compiled.TWIN)  # every compiled twin kernel found in a twin module
    for name, func in twin.items():
        assert compiled.TWIN[name].py_func.__code__ is func.__code__, name


def test_the_detector_sees_a_contracted_multiply_add() -> None:
    cpuinfo = Path("/proc/cpuinfo")
    if not cpuinfo.exists() or " fma " not in cpuinfo.read_text():
        pytest.skip("no FMA instructions on this CPU (or no /proc/cpuinfo to tell)")

    @numba.njit(fastmath=True)
    def muladd(a, b, c):  # noqa: ANN001, ANN202
        return a * b + c

    muladd(1.0, 2.0, 3.0)
    assert _fma_count(muladd) > 0
