"""The validation run: the paper's 230 s flight replayed through both FMUs (or in-process), scored like the
paper's Table 3 (harness.validation.metrics), for the configurations of harness.validation.configurations.

Protocol (harness/data/README.md, DESIGN.md "The master and the main job"): the logged setpoints at 100 Hz,
zero-order held; the plant starts at (0, 0, 0.5) m, level and at rest, the controller as it boots; simulated
time equals log time; samples at t = 0.00 ... 230.00 s (N = 23001), the sample at t being the plant output at
t. Outputs (metrics.json, trajectories, figures, report.md) go to the directory the caller names.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult
from harness.cosim.setpoints import schedule_from_table
from harness.resources import data_file, fmu_cache_dir
from harness.validation.configurations import (
    CONFIGURATIONS,
    DEFAULT_CONFIGURATIONS,
    INITIAL_POSE,
    Configuration,
    plant_differences,
)
from harness.validation.logs import load_flight_log
from harness.validation.metrics import ConfigurationMetrics, ValidationMetrics, rmse_against_log

DEFAULT_LOG = data_file("flight230_validation.csv")
DEFAULT_OUT = Path("results") / "validation"  # under the working directory
DURATION_MS = 230_000
SAMPLE_MS = 10


def fly_configuration(
    config: Configuration,
    log: Table,
    *,
    fmus: dict[str, Path] | None = None,
    path: str = "fmu",
    out_csv: Path | None = None,
    duration_ms: int = DURATION_MS,
    progress: bool | None = None,
    pwm_source: str = "m",
    on_progress=None,
) -> FlightResult:
    """One configuration's flight, through the FMUs (path='fmu') or the in-process models (path='direct')."""
    schedule = schedule_from_table(log, str(log.path.name))
    if path == "direct":
        from harness.cosim.inprocess import make_models, run_direct

        plant, ctrl = make_models(config.preset, config.release, {**INITIAL_POSE, **config.plant_overrides})
        return run_direct(
            plant, ctrl, schedule, duration_ms, record_interval_ms=SAMPLE_MS, out=out_csv, progress=progress,
            label=config.name, pwm_source=pwm_source, on_progress=on_progress,
        )  # fmt: skip
    from harness.cosim.fmi import Master

    if fmus is None:
        from harness.build import ensure_built

        fmus = ensure_built(fmu_cache_dir())
    master = Master(
        fmus["CrazyfliePlant"],
        fmus["CrazyflieController"],
        plant_params=config.plant_params(),
        controller_params={"release": config.release},
    )
    return master.run(
        schedule, duration_ms, record_interval_ms=SAMPLE_MS, out=out_csv, progress=progress,
        label=config.name, on_progress=on_progress,
    )  # fmt: skip


def _summary(
    config: Configuration, result: FlightResult, log: Table, duration_ms: int
) -> ConfigurationMetrics:
    complete = result.ok and abs(result.t_end_s * 1000.0 - duration_ms) < 0.5
    return ConfigurationMetrics(
        rmse=rmse_against_log(result, log) if complete else None,
        release=config.release,
        plant=plant_differences(config),
        wall_s=round(result.wall_s, 2),
        status=result.status,
        description=config.description,
        message="" if complete else (result.message or f"stopped at t = {result.t_end_s:.3f} s"),
    )


# Progress of worker processes, one slot per configuration (set by the pool initializer).
_SHARED = None


def _init_worker(shared) -> None:
    global _SHARED
    _SHARED = shared


def _worker(
    name: str, slot: int, log_path: str, fmus, path: str, out_csv: str, duration_ms: int, pwm_source: str
):
    def report(t_ms: int) -> None:
        _SHARED[slot] = t_ms

    log = load_flight_log(log_path)
    config = CONFIGURATIONS[name]
    result = fly_configuration(
        config, log, fmus=fmus, path=path, out_csv=Path(out_csv), duration_ms=duration_ms, progress=False,
        pwm_source=pwm_source, on_progress=report,
    )  # fmt: skip
    _SHARED[slot] = duration_ms
    return name, _summary(config, result, log, duration_ms)


def run_validation(
    names: list[str] | None = None,
    *,
    log_path: Path | str = DEFAULT_LOG,
    out_dir: Path | str = DEFAULT_OUT,
    path: str = "fmu",
    jobs: int | None = None,
    progress: bool | None = None,
    duration_ms: int = DURATION_MS,
    pwm_source: str = "m",
    figures: bool = True,
    fmu_dir: Path | str | None = None,
) -> ValidationMetrics:
    """Fly the configurations, write metrics.json, trajectories, figures and report.md; return the metrics."""
    names = list(names or DEFAULT_CONFIGURATIONS)
    unknown = [n for n in names if n not in CONFIGURATIONS]
    if unknown:
        raise ValueError(
            f"unknown configuration(s) {', '.join(unknown)}; choose from {', '.join(CONFIGURATIONS)}"
        )
    if path not in ("fmu", "direct"):
        raise ValueError(f"path must be 'fmu' or 'direct', got {path!r}")
    log = load_flight_log(log_path)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmus = None
    if path == "fmu":
        from harness.build import ensure_built

        fmus = ensure_built(fmu_dir or fmu_cache_dir())
    wall0 = time.perf_counter()
    csvs = {n: out_dir / f"trajectory_{n}.csv" for n in names}
    jobs = max(1, min(jobs or _cpu_count(), len(names)))
    configs: dict[str, ConfigurationMetrics] = {}
    if jobs == 1:
        for name in names:
            result = fly_configuration(
                CONFIGURATIONS[name], log, fmus=fmus, path=path, out_csv=csvs[name], duration_ms=duration_ms,
                progress=progress, pwm_source=pwm_source,
            )  # fmt: skip
            configs[name] = _summary(CONFIGURATIONS[name], result, log, duration_ms)
            if result.message:
                print(f"{name}: {result.message}", file=sys.stderr)
    else:
        configs = _run_parallel(names, jobs, log, fmus, path, csvs, duration_ms, pwm_source, progress)
    metrics = ValidationMetrics(
        configurations={n: configs[n] for n in names},
        log=log.path.name,
        samples=f"t = 0.00 ... {duration_ms / 1000:.2f} s every {SAMPLE_MS} ms",
        initial_pose_m=[INITIAL_POSE["x0"], INITIAL_POSE["y0"], INITIAL_POSE["z0"]],
        path=path,
        pwm_source=pwm_source,
        wall_s_total=round(time.perf_counter() - wall0, 2),
    )
    (out_dir / "metrics.json").write_text(json.dumps(metrics.to_json(), indent=2) + "\n")
    if figures:
        from harness.validation.report import write_report

        write_report(metrics, {n: csvs[n] for n in names}, log, out_dir)
    return metrics


def _cpu_count() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _run_parallel(
    names, jobs, log, fmus, path, csvs, duration_ms, pwm_source, progress
) -> dict[str, ConfigurationMetrics]:
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    from harness.cosim.progress import Progress

    ctx = mp.get_context("spawn")  # a fresh interpreter per worker: no FMU state inherited through fork
    shared = ctx.Array("d", len(names), lock=False)
    meter = Progress(duration_ms * len(names), f"{len(names)} configurations on {jobs} processes", progress)
    out: dict[str, ConfigurationMetrics] = {}
    with ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init_worker, initargs=(shared,)) as pool:
        pending = {
            pool.submit(_worker, n, i, str(log.path), fmus, path, str(csvs[n]), duration_ms, pwm_source)
            for i, n in enumerate(names)
        }
        while pending:
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for fut in done:
                name, entry = fut.result()
                out[name] = entry
                if entry.message:
                    print(f"\n{name}: {entry.message}", file=sys.stderr)
            meter.update(int(sum(shared)))
    meter.done()
    return out
