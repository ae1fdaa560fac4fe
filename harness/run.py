"""`run_flight`: the one obvious entry point (docs/CONTRIBUTING.md): two FMUs, a setpoint source, options ->
result.

Defaults make a first run work from a fresh install: the project's FMUs (built into the cache directory of
harness.resources when missing or stale), the built-in scenario, 1 ms communication steps, 100 Hz recording.
"""

from __future__ import annotations

import tempfile
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from harness.cosim.fmi import Master
from harness.cosim.mapping import load_mapping
from harness.cosim.recorder import FlightResult
from harness.cosim.setpoints import SetpointSchedule, default_scenario, load_setpoints
from harness.resources import fmu_cache_dir


def _whole_ms(seconds: float, what: str) -> int:
    ms = round(seconds * 1000.0)
    if ms < 1 or abs(ms - seconds * 1000.0) > 1e-6:
        raise ValueError(f"{what} must be a positive whole number of milliseconds, got {seconds!r} s")
    return ms


def run_flight(
    plant: str | Path | None = None,
    controller: str | Path | None = None,
    setpoints: SetpointSchedule | str | Path | None = None,
    *,
    duration_s: float | None = None,
    plant_params: dict[str, Any] | None = None,
    controller_params: dict[str, Any] | None = None,
    mapping: str | Path | dict[str, dict[str, str]] | None = None,
    record: list[str] | None = None,
    record_interval_s: float = 0.01,
    plant_step_s: float = 0.001,
    controller_step_s: float = 0.001,
    out: str | Path | None = None,
    progress: bool | None = None,
) -> FlightResult:
    """Fly `setpoints` (a schedule, a CSV/log path, or None for the built-in scenario) with two FMUs.

    `mapping` may be an SSP file: its FMUs are flown unless `plant`/`controller` are given, from a private
    temporary folder that is removed when the run ends."""
    with ExitStack() as stack:
        ssp_plant = ssp_ctrl = None
        if isinstance(mapping, (str, Path)):
            tmp = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="cfsim-ssp-")))
            mapping, ssp_plant, ssp_ctrl = load_mapping(mapping, tmp)
        plant = plant or ssp_plant
        controller = controller or ssp_ctrl
        if plant is None or controller is None:
            from harness.build import ensure_built

            built = ensure_built(fmu_cache_dir())
            plant = plant or built["CrazyfliePlant"]
            controller = controller or built["CrazyflieController"]
        if setpoints is None:
            schedule, end_ms = default_scenario()
        elif isinstance(setpoints, SetpointSchedule):
            schedule, end_ms = setpoints, setpoints.end_ms
        else:
            schedule, end_ms = load_setpoints(setpoints)
        duration_ms = end_ms if duration_s is None else round(duration_s * 1000.0)
        if duration_ms < 0:
            raise ValueError(f"duration must be >= 0 s, got {duration_s!r}")
        master = Master(
            plant,
            controller,
            mapping=mapping,
            plant_params=plant_params,
            controller_params=controller_params,
            plant_step_ms=_whole_ms(plant_step_s, "the plant step"),
            controller_step_ms=_whole_ms(controller_step_s, "the controller step"),
        )
        return master.run(
            schedule,
            duration_ms,
            record=record,
            record_interval_ms=_whole_ms(record_interval_s, "the record interval"),
            out=out,
            progress=progress,
        )
