"""The flights the benchmark times, through the product's own entry point (harness.validation.runs).

Every case is `harness.validation.fly_configuration` for the `firmware-2023.11` configuration on the
validation log's setpoints (harness/data/flight230_validation.csv, 100 Hz, zero-order held) at 1 ms steps:
with the
real FMUs (path "fmu"), with the floor FMUs in their place (same master, same flight), or in-process (path
"direct"). The wall time covers what a user waits for in one flight: building the setpoint schedule, loading
and initialising the models, the loop and the recording at 10 ms.
"""

from __future__ import annotations

import time
from pathlib import Path

CONFIGURATION = "firmware-2023.11"


def fly(path: str, duration_s: float, fmus: dict[str, Path] | None = None) -> tuple[float, float, int]:
    """One flight; path is "fmu" (with fmus {"plant": ..., "controller": ...}) or "direct".

    Returns (wall s, CPU s of this process, ticks). The CPU time is the steadier figure on a busy machine.
    """
    from harness.validation.configurations import CONFIGURATIONS
    from harness.validation.logs import load_flight_log
    from harness.validation.runs import DEFAULT_LOG, fly_configuration

    log = load_flight_log(DEFAULT_LOG)
    duration_ms = round(duration_s * 1000.0)
    named = (
        None if fmus is None else {"CrazyfliePlant": fmus["plant"], "CrazyflieController": fmus["controller"]}
    )
    c0 = time.process_time()
    t0 = time.perf_counter()
    result = fly_configuration(
        CONFIGURATIONS[CONFIGURATION], log, fmus=named, path=path, duration_ms=duration_ms, progress=False
    )
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    if not result.ok:
        raise RuntimeError(f"{path} flight ended with {result.status}: {result.message}")
    return wall, cpu, duration_ms
