"""The in-process backend of the loop: the Plant and Stabilizer objects that the FMUs wrap, with no FMI.

The tick schedule is harness.cosim.loop's, the same one the FMI master runs. Time is an integer count of
milliseconds and every value crosses as the same Python float or int that the FMU adapters pass, so this path
and the FMI path give bit-identical results. It is the fast path for tests and the benchmark (1 ms steps
only).

`pwm_source="pwm"` feeds the plant the seed-simulink profile's unquantised pwm1..pwm4 instead of the integer
m1..m4 (docs/SEED_MODEL.md §7.5: the seed model never quantises PWM); the FMU interface carries integers only.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from harness.cosim.interface import PWM_SIGNALS, STATE_SIGNALS, signal_unit
from harness.cosim.loop import fly
from harness.cosim.recorder import DEFAULT_RECORD, OPTIONAL_RECORD, FlightResult, Recorder
from harness.cosim.setpoints import SETPOINT_FIELD, HeldSetpoint, Setpoint, SetpointSchedule

UNQUANTISED_PWM = ("pwm1", "pwm2", "pwm3", "pwm4")


def make_models(
    preset: str = "best", release: str = "2026.08", plant_overrides: dict[str, Any] | None = None
) -> tuple[Any, Any]:
    """A Plant and a Stabilizer as the FMUs build them from their `preset` / `release` parameters."""
    from crazyflie_plant.model import Plant
    from crazyflie_plant.params import params_for_preset
    from crazyflie_twin.stabilizer import Stabilizer

    return Plant(params_for_preset(preset, **(plant_overrides or {}))), Stabilizer(release=release)


class InProcessBackend:
    """The loop's calls (harness.cosim.loop.Backend) on a Plant and a Stabilizer, 1 ms steps."""

    stop_errors = (Exception,)  # a model error stops the run like an fmi2Error does on the FMI path

    def __init__(self, plant: Any, controller: Any, record: list[str], pwm_source: str) -> None:
        self.plant, self.controller = plant, controller
        self.held = HeldSetpoint()
        self.getters: list[Callable[[], float]] = []
        for name in record:
            role, _, bare = name.rpartition(".")
            if name in SETPOINT_FIELD:
                self.getters.append(self.held.getter(name))
            elif role != "controller" and bare not in PWM_SIGNALS and hasattr(plant, bare):
                self.getters.append(lambda b=bare: float(getattr(plant, b)))
            elif role != "plant" and hasattr(controller, bare):
                self.getters.append(lambda b=bare: float(getattr(controller, b)))
            else:
                raise ValueError(f"cannot record '{name}': neither model has it")
        pwm_names = PWM_SIGNALS if pwm_source == "m" else UNQUANTISED_PWM
        set_pwm, plant_step, ctrl_step = plant.set_pwm, plant.do_step, controller.do_step

        def step_plant(t_ms: int) -> None:
            set_pwm(*[getattr(controller, n) for n in pwm_names])
            plant_step(t_ms / 1000.0, 0.001)

        def step_controller(t_ms: int) -> None:
            ctrl_step(t_ms / 1000.0, 0.001)

        def read_plant(t_ms: int) -> tuple[float, float, float, float, float]:
            for name in STATE_SIGNALS:
                setattr(controller, name, getattr(plant, name))
            return plant.roll, plant.pitch, plant.vx, plant.vy, plant.vz

        self.step_plant, self.step_controller, self.read_plant = step_plant, step_controller, read_plant

    def apply_setpoint(self, sp: Setpoint, t_ms: int) -> None:
        self.held.value = sp
        for name, field in SETPOINT_FIELD.items():
            setattr(self.controller, name, getattr(sp, field))

    def sample(self, t_ms: int) -> tuple[float, ...]:
        return tuple(g() for g in self.getters)

    @staticmethod
    def stop_message(exc: BaseException, t_ms: int) -> tuple[str, str]:
        return "model-error", f"model raised at t = {t_ms / 1000:.3f} s: {type(exc).__name__}: {exc}"


def run_direct(
    plant: Any,
    controller: Any,
    setpoints: SetpointSchedule,
    duration_ms: int,
    *,
    record: list[str] | None = None,
    out: str | Path | None = None,
    pwm_source: str = "m",
    **loop_options: Any,
) -> FlightResult:
    """Fly in-process models (plant: crazyflie_plant.model.Plant, controller: crazyflie_twin Stabilizer).

    loop_options go to harness.cosim.loop.fly as they are (record_interval_ms, progress, label, on_progress),
    the same options as Master.run's.
    """
    if pwm_source not in ("m", "pwm"):
        raise ValueError(f"pwm_source must be 'm' or 'pwm', got {pwm_source!r}")
    if record is None:
        record = [
            *DEFAULT_RECORD,
            *[n for n in OPTIONAL_RECORD if hasattr(plant, n) or hasattr(controller, n)],
        ]
    backend = InProcessBackend(plant, controller, record, pwm_source)
    units = {"t_s": "s", **{n: _unit(n) for n in record}}
    recorder = Recorder(["t_s", *record], units, out)
    wall0 = time.perf_counter()
    status, message, t_ms = fly(backend, setpoints, duration_ms, recorder, **loop_options)
    meta = {"path": "direct", "pwm_source": pwm_source, "setpoints": setpoints.source}
    return recorder.finish(status, message, t_ms / 1000.0, time.perf_counter() - wall0, meta)


def _unit(column: str) -> str:
    """A recorded column's unit from the FMUs' io tables, as the FMI path reads it from the FMUs."""
    name = column.rpartition(".")[2]
    unit = signal_unit(name)
    if unit is not None:
        return unit
    return "1" if name in SETPOINT_FIELD else "counts"
