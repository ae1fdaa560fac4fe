"""Runs of the closed loop in masters that are not ours: libcosim (libcosimpy) and fmpy.ssp.

Both step the FMUs in parallel (Jacobi). Their results are compared with the fmpy loops of
harness.compliance.loop: libcosim must equal the fmpy Jacobi loop to round-off, and differ from the
Gauss-Seidel loop (the project master's order) by no more than the one-step-delay bound of `delay_bound`.

The bound. Let L be the loop transfer of the Gauss-Seidel loop and d = exp(-s h) the extra delay of the
Jacobi loop. Their closed-loop responses to the same setpoint r are T = L/(1+L) and T_J = L d/(1+L d), so

    T_J - T = (d - 1) * T * S_J,   S_J = 1/(1 + L d)  (the delayed loop's sensitivity).

(d - 1) T r is y(t - h) - y(t), whose size is at most h * max|dy/dt|. Hence |y_J - y| <= M * h * max|dy/dt|,
where M is the peak gain of S_J (strictly, the L1 norm of its impulse response). The textbook design rule
(modulus margin 0.5) gives M = 2; the stock firmware cascade exceeds that in the check flight's combined
x/y/z/yaw step at 15 s (measured effective gain about 3 on z, 2.1 on roll). The gate assumes a modulus margin
of at least 0.25, M = 4, and reports the measured effective gain diff / (h * max|dy/dt|) per channel so a
loop that is losing robustness shows up before it fails. max|dy/dt| comes from the Gauss-Seidel run (finite
differences of the recorded samples).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from harness.compliance.loop import RECORDED
from harness.cosim.interface import PWM_SIGNALS, STATE_SIGNALS

NS_PER_S = 1_000_000_000
SENSITIVITY_PEAK = 4.0  # modulus margin 0.25, see the module docstring


def _cosim():
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    return CosimExecution, CosimLocalSlave, CosimObserver, CosimManipulator, CosimVariableType


def _connect(execution, kind: str, src: int, src_vr: int, dst: int, dst_vr: int) -> None:
    if kind == "Real":
        rc = execution.connect_real_variables(src, src_vr, dst, dst_vr)
    elif kind == "Integer":
        # libcosimpy 0.0.6's connect_integer_variables looks up a misspelt attribute and raises
        # AttributeError; call the wrapped C function it meant to call.
        rc = execution._CosimExecution__connect_int_variables(
            execution._CosimExecution__ptr, src, src_vr, dst, dst_vr
        )
    elif kind == "Boolean":
        rc = execution.connect_boolean_variables(src, src_vr, dst, dst_vr)
    else:
        raise ValueError(f"cannot connect a {kind} variable")
    if rc != 0:
        raise RuntimeError(f"libcosim refused the connection {src}:{src_vr} -> {dst}:{dst_vr}")


def _variables(execution, index: int) -> dict[str, int]:
    return {v.name.decode(): v.reference for v in execution.slave_variables(index)}


def _observe(execution, observer, plant: int, ctrl: int, pvars: dict, cvars: dict, ren: dict) -> list:
    reals = observer.last_real_values(plant, [pvars[ren.get(n, n)] for n in RECORDED])
    ints = observer.last_integer_values(ctrl, [cvars[n] for n in PWM_SIGNALS])
    return [*reals, *ints]


def _run_execution(
    execution,
    plant: int,
    ctrl: int,
    stop_time: float,
    step: float,
    ren: dict,
    record_every: int,
    schedule: list | None,
) -> dict[str, np.ndarray]:
    CosimExecution, _, CosimObserver, CosimManipulator, _ = _cosim()
    pvars, cvars = _variables(execution, plant), _variables(execution, ctrl)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)
    n_steps = int(round(stop_time / step))
    changes = {int(round(t / step)): values for t, values in (schedule or [])}
    marks = sorted(set(range(0, n_steps, record_every)) | set(changes) | {n_steps})
    rows = []
    done = 0
    for mark in marks:
        if mark > done:
            if not execution.step(mark - done):
                raise RuntimeError(f"libcosim stopped at step {done}: {execution.status()}")
            done = mark
        if done > 0 and done % record_every == 0:
            rows.append([done * step, *_observe(execution, observer, plant, ctrl, pvars, cvars, ren)])
        if done in changes:
            for name, value in changes[done].items():
                if isinstance(value, bool):
                    manipulator.slave_boolean_values(ctrl, [cvars[name]], [value])
                else:
                    manipulator.slave_real_values(ctrl, [cvars[name]], [float(value)])
    # No row at t = 0: libcosim initialises the FMUs inside its first step, so there is nothing to observe.
    data = np.array(rows, dtype=float)
    names = ("time", *RECORDED, *PWM_SIGNALS)
    return {n: data[:, i] for i, n in enumerate(names)}


def run_libcosim(
    plant_fmu: Path | str,
    controller_fmu: Path | str,
    stop_time: float,
    step: float = 1e-3,
    mapping: dict[str, str] | None = None,
    record_every: int = 10,
    schedule: list[tuple[float, dict]] | None = None,
) -> dict[str, np.ndarray]:
    """Fly the loop in libcosim's fixed-step (Jacobi) algorithm, connections made through its API."""
    CosimExecution, CosimLocalSlave, *_ = _cosim()
    ren = mapping or {}
    execution = CosimExecution.from_step_size(step_size=int(round(step * NS_PER_S)))
    plant = execution.add_local_slave(
        CosimLocalSlave(fmu_path=str(Path(plant_fmu).resolve()), instance_name="plant")
    )
    ctrl = execution.add_local_slave(
        CosimLocalSlave(fmu_path=str(Path(controller_fmu).resolve()), instance_name="controller")
    )
    pvars, cvars = _variables(execution, plant), _variables(execution, ctrl)
    for n in STATE_SIGNALS:
        _connect(execution, "Real", plant, pvars[ren.get(n, n)], ctrl, cvars[n])
    for n in PWM_SIGNALS:
        _connect(execution, "Integer", ctrl, cvars[n], plant, pvars[ren.get(n, n)])
    return _run_execution(execution, plant, ctrl, stop_time, step, ren, record_every, schedule)


def run_libcosim_ssp(
    ssp_path: Path | str, stop_time: float, step: float = 1e-3, record_every: int = 10
) -> dict[str, np.ndarray]:
    """Fly an SSP file in libcosim's SSP loader (connections taken from the SSD)."""
    from harness.cosim.ssp import plant_mapping, read_system_ssp

    CosimExecution, *_ = _cosim()
    execution = CosimExecution.from_ssp_file(
        str(Path(ssp_path).resolve()), step_size=int(round(step * NS_PER_S))
    )
    plant = execution.slave_index_from_instance_name("plant")
    ctrl = execution.slave_index_from_instance_name("controller")
    if plant is None or ctrl is None:
        raise ValueError(f"{ssp_path}: libcosim found no components named plant and controller")
    _, _, connections = read_system_ssp(ssp_path)
    return _run_execution(
        execution, plant, ctrl, stop_time, step, plant_mapping(connections), record_every, None
    )


def run_fmpy_ssp(ssp_path: Path | str, stop_time: float, step: float = 1e-3, record_every: int = 10):
    """Fly an SSP file with fmpy.ssp.simulate_ssp.

    fmpy's rows are stamped with the time at the start of the step whose results they hold, so the row
    stamped t is shifted here to t + h. Returns the plant's z and the controller's m1 per sample.
    """
    from fmpy.ssp.simulation import simulate_ssp

    from harness.cosim.ssp import PLANT, plant_mapping, read_system_ssp

    _, _, connections = read_system_ssp(ssp_path)
    ren = plant_mapping(connections)
    res = simulate_ssp(str(ssp_path), stop_time=stop_time - step / 2, step_size=step)
    t = res["time"] + step
    out = {"time": t[record_every - 1 :: record_every]}
    for n in ("x", "y", "z", "vbat"):
        out[n] = res[f"{PLANT}.{ren.get(n, n)}"][record_every - 1 :: record_every]
    return out


def delay_bound(reference: dict[str, np.ndarray], step: float, channel: str, floor: float = 1e-9) -> float:
    """The one-step-delay bound M * h * max|dy/dt| for one recorded channel (see the module docstring)."""
    t, y = reference["time"], reference[channel]
    rate = np.abs(np.diff(y) / np.diff(t)).max() if len(t) > 1 else 0.0
    return SENSITIVITY_PEAK * step * float(rate) + floor


def effective_gain(
    run: dict[str, np.ndarray], reference: dict[str, np.ndarray], step: float, channel: str
) -> float:
    """max|y_run - y_ref| / (h * max|dy_ref/dt|): the loop's measured amplification of the one-step delay."""
    scale = (delay_bound(reference, step, channel, floor=0.0)) / SENSITIVITY_PEAK
    return max_difference(run, reference, channel) / scale if scale > 0 else 0.0


def max_difference(a: dict[str, np.ndarray], b: dict[str, np.ndarray], channel: str) -> float:
    """Largest difference of one channel at the sample times both runs share."""
    ta, tb = np.round(a["time"], 9), np.round(b["time"], 9)
    common, ia, ib = np.intersect1d(ta, tb, return_indices=True)
    if len(common) == 0:
        raise ValueError("the two runs share no sample times")
    d = np.abs(a[channel][ia] - b[channel][ib])
    return float(d.max()) if not np.isnan(d).any() else math.inf
