"""A plain fmpy closed loop of a plant FMU and a controller FMU, in the two stepping orders the gate compares.

- "gauss-seidel" is the project master's order (docs/ARCHITECTURE.md, "The master and the main job"): at each
  communication point t the controller reads the plant outputs at t and steps over [t, t+h); its PWM is then
  applied to the plant over the same [t, t+h).
- "jacobi" is what libcosim's fixed-step algorithm and `fmpy.ssp.simulate_ssp` do: both FMUs step from t
  with the inputs transferred at t, and the connections are passed on after the step. The plant therefore
  sees PWM computed from its state at t - h: one communication step of extra delay in the loop.

The loop exists so that the gate can tell a stepping-order difference from a defect: libcosim must agree
with the Jacobi loop to round-off, and the Jacobi loop differs from the Gauss-Seidel loop by the delay only.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from harness.cosim.interface import PWM_SIGNALS, STATE_SIGNALS

RECORDED = ("x", "y", "z", "roll", "pitch", "yaw", "vbat")


@dataclass
class Unit:
    """One instantiated FMU with name-based access."""

    path: Path
    instance: str
    slave: FMU2Slave = field(init=False)
    vars: dict = field(init=False)
    _dir: str = field(init=False)

    def __post_init__(self) -> None:
        md = read_model_description(str(self.path), validate=False)
        self.vars = {v.name: v for v in md.modelVariables}
        self._dir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="cfsim_check_"))
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._dir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=self.instance,
        )

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def get(self, names: list[str]) -> list:
        out = []
        for n in names:
            v = self.vars[n]
            if v.type == "Real":
                out.append(self.slave.getReal([v.valueReference])[0])
            elif v.type == "Integer":
                out.append(self.slave.getInteger([v.valueReference])[0])
            elif v.type == "Boolean":
                out.append(self.slave.getBoolean([v.valueReference])[0])
            else:
                out.append(self.slave.getString([v.valueReference])[0].decode())
        return out

    def set(self, names: list[str], values: list) -> None:
        for n, value in zip(names, values, strict=True):
            v = self.vars[n]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.slave.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.slave.setBoolean([v.valueReference], [bool(value)])
            else:
                self.slave.setString([v.valueReference], [str(value)])

    def start(self, start_values: dict | None = None, start_time: float = 0.0) -> None:
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=start_time)
        if start_values:
            self.set(list(start_values), list(start_values.values()))
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def close(self) -> None:
        try:
            self.slave.terminate()
            self.slave.freeInstance()
        finally:
            shutil.rmtree(self._dir, ignore_errors=True)


def run_loop(
    plant_fmu: Path | str,
    controller_fmu: Path | str,
    stop_time: float,
    order: str = "gauss-seidel",
    step: float = 1e-3,
    mapping: dict[str, str] | None = None,
    plant_start: dict | None = None,
    controller_start: dict | None = None,
    record_every: int = 10,
    schedule: list[tuple[float, dict]] | None = None,
    zero_start_connections: bool = False,
) -> dict[str, np.ndarray]:
    """Fly the closed loop; return time and the RECORDED plant outputs plus m1..m4, every record_every steps.

    `mapping` maps our variable names to the plant FMU's names. Row i holds the values at time t_i, i.e. the
    plant and controller outputs after the steps that end at t_i.
    `schedule` lists (time, {controller input: value}) pairs, set before the step that starts at that time.
    `zero_start_connections` reproduces fmpy.ssp.simulate_ssp, which sets every connected input to 0 for the
    first step instead of transferring the other FMU's initial outputs (Jacobi order only).
    """
    if order not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"unknown stepping order {order!r}")
    if zero_start_connections and order != "jacobi":
        raise ValueError("zero_start_connections models fmpy.ssp's Jacobi loop; use order='jacobi'")
    ren = mapping or {}
    plant = Unit(Path(plant_fmu), "plant")
    ctrl = Unit(Path(controller_fmu), "controller")
    p_out = [ren.get(n, n) for n in STATE_SIGNALS]
    p_in = [ren.get(n, n) for n in PWM_SIGNALS]
    rec = [ren.get(n, n) for n in RECORDED]
    n_steps = int(round(stop_time / step))
    changes = {int(round(t / step)): values for t, values in (schedule or [])}
    rows = []
    try:
        plant.start(plant_start)
        ctrl.start(controller_start)
        pwm = ctrl.get(list(PWM_SIGNALS))
        rows.append([0.0, *plant.get(rec), *pwm])
        for k in range(n_steps):
            t = k * step
            if k in changes:
                ctrl.set(list(changes[k]), list(changes[k].values()))
            if zero_start_connections and k == 0:
                ctrl.set(list(STATE_SIGNALS), [0.0] * len(p_out))
                pwm = [0] * len(p_in)
            else:
                ctrl.set(list(STATE_SIGNALS), plant.get(p_out))
            if order == "jacobi":
                plant.set(p_in, pwm)
            ctrl.slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            if order == "gauss-seidel":
                pwm = ctrl.get(list(PWM_SIGNALS))
                plant.set(p_in, pwm)
            plant.slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            if order == "jacobi":
                pwm = ctrl.get(list(PWM_SIGNALS))
            if (k + 1) % record_every == 0:
                rows.append([(k + 1) * step, *plant.get(rec), *pwm])
    finally:
        plant.close()
        ctrl.close()
    data = np.array(rows, dtype=float)
    names = ("time", *RECORDED, *PWM_SIGNALS)
    return {n: data[:, i] for i, n in enumerate(names)}
