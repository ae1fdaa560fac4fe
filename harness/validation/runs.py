"""The validation run: a flight log replayed through both FMUs (or in-process), scored like Table 3
of the paper (harness.validation.metrics), for the configurations of harness.validation.configurations.

Protocol (harness/data/README.md, docs/ARCHITECTURE.md "The master and the main job"): the logged setpoints
at 100 Hz,
zero-order held; the start as the start protocol says (harness.validation.start: `paper` for the paper's
flight, `log` for any other unless --start says otherwise); simulated time equals log time; samples every
10 ms from t = 0 to the log's last sample (the paper's flight: to 230.00 s, N = 23001), the sample at t being
the plant output at t. Any log read_flight_log accepts works (the project's CSV, cfclient's block files, a
cflib CSV); PWM, vbat, rates and velocities are scored or used when the log has them. Outputs (metrics.json,
trajectories, figures, report.md, report.html, with rrd=True flight.rrd) go to the directory the caller
names; several logs get one sub-directory each and a summary report across them.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
from pathlib import Path

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult
from harness.cosim.setpoints import schedule_from_table
from harness.files import Stage, staged_dir, write_atomically
from harness.resources import data_file, fmu_cache_dir
from harness.validation.configurations import (
    CONFIGURATIONS,
    DEFAULT_CONFIGURATIONS,
    Configuration,
    plant_differences,
)
from harness.validation.logformats import read_flight_log, split_flights
from harness.validation.metrics import (
    LATE_FROM_S,
    ConfigurationMetrics,
    ValidationMetrics,
    extra_rmse,
    rmse_against_log,
)
from harness.validation.start import Start, make_start

DEFAULT_LOG = data_file("flight230_validation.csv")
DEFAULT_OUT = Path("results") / "validation"  # under the working directory
DURATION_MS = 230_000  # the paper's flight: Table 3 scores t = 0 ... 230 s
SAMPLE_MS = 10


def is_paper_flight(path: Path | str) -> bool:
    """Whether a log file is the paper's flight (same bytes as the shipped one, wherever it lies)."""
    path = Path(path)
    if not path.is_file():
        return False
    if path.stat().st_size != DEFAULT_LOG.stat().st_size:
        return False
    return hashlib.sha256(path.read_bytes()).digest() == hashlib.sha256(DEFAULT_LOG.read_bytes()).digest()


def default_start(log_paths: list[str] | list[Path]) -> str:
    """The start protocol when none is given: `paper` for the paper's flight, `log` for any other (one rule
    for cfsim validate and cfsim identify)."""
    return "paper" if len(log_paths) == 1 and is_paper_flight(log_paths[0]) else "log"


def log_duration_ms(log: Table, paper: bool) -> int:
    """The simulated span: the log's own (its last sample), the paper's 230 s for the paper's flight."""
    return DURATION_MS if paper else int(round(float(log["t_s"][-1]) * 1000.0))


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
    start: Start | None = None,
) -> FlightResult:
    """One configuration's flight, through the FMUs (path='fmu') or the in-process models (path='direct'),
    from the start protocol's initial state (default: the paper's)."""
    start = start or make_start("paper", log)
    schedule = start.schedule(schedule_from_table(log, str(log.path.name)))
    plant_params = config.plant_params(start.plant)
    if path == "direct":
        from harness.cosim.inprocess import make_models, run_direct

        overrides = {k: v for k, v in plant_params.items() if k != "preset"}
        plant, ctrl = make_models(config.preset, config.release, overrides)
        if config.controller is not None:
            ctrl.set_param("stabilizer.controller", config.controller)
        return run_direct(
            plant, ctrl, schedule, duration_ms, record_interval_ms=SAMPLE_MS, out=out_csv, progress=progress,
            label=config.name, pwm_source=pwm_source, on_progress=on_progress, start_ms=start.start_ms,
        )  # fmt: skip
    from harness.cosim.fmi import Master

    if fmus is None:
        from harness.build import ensure_built

        fmus = ensure_built(fmu_cache_dir())
    master = Master(
        fmus["CrazyfliePlant"],
        fmus["CrazyflieController"],
        plant_params=plant_params,
        controller_params=config.controller_params(),
    )
    return master.run(
        schedule, duration_ms, record_interval_ms=SAMPLE_MS, out=out_csv, progress=progress,
        label=config.name, on_progress=on_progress, start_ms=start.start_ms,
    )  # fmt: skip


def _summary(
    config: Configuration, result: FlightResult, log: Table, duration_ms: int, start: Start
) -> ConfigurationMetrics:
    import numpy as np

    from harness.validation import segments

    complete = result.ok and abs(result.t_end_s * 1000.0 - duration_ms) < 0.5
    entry = ConfigurationMetrics(
        rmse=rmse_against_log(result, log) if complete else None,
        release=config.release,
        plant=plant_differences(config, start.plant),
        wall_s=round(result.wall_s, 2),
        status=result.status,
        description=config.description,
        message="" if complete else (result.message or f"stopped at t = {result.t_end_s:.3f} s"),
        trajectory=Path(result.meta["output"]).name if result.meta.get("output") else "",
    )
    if not complete:
        return entry
    entry.extra = extra_rmse(result, log)
    if duration_ms > LATE_FROM_S * 1000:
        entry.rmse_late = rmse_against_log(result, log, t_from_s=LATE_FROM_S)
    for label, t0, t1 in segments.segments(log):
        if t0 * 1000.0 <= duration_ms:
            rmse = rmse_against_log(result, log, t_from_s=t0, t_to_s=t1 - 1e-6)
            entry.segments.append({"label": label, "t0_s": t0, "t1_s": t1, "rmse": rmse.as_dict()})
    t = result["t_s"]
    sim = {"x": result["x"], "y": result["y"], "z": result["z"], "yaw": np.degrees(result["yaw"])}
    entry.steps = segments.step_table(log, t, sim)
    sim_log = _on_log_grid(result, log)
    hover = segments.hover_mask(log) & sim_log["valid"]
    if hover.any():
        entry.hover_pwm = [float(np.mean(sim_log[f"m{k}"][hover])) for k in range(1, 5)]
    return entry


def _on_log_grid(result: FlightResult, log: Table) -> dict:
    """The simulation's m1..m4 at the log's sample times (NaN where the simulation has no sample)."""
    import numpy as np

    sim_ms = np.rint(result["t_s"] * 1000.0).astype(np.int64)
    log_ms = np.rint(log["t_s"] * 1000.0).astype(np.int64)
    _, i_sim, i_log = np.intersect1d(sim_ms, log_ms, assume_unique=True, return_indices=True)
    valid = np.zeros(len(log_ms), dtype=bool)
    valid[i_log] = True
    out: dict = {"valid": valid}
    for k in range(1, 5):
        column = np.full(len(log_ms), np.nan)
        column[i_log] = result[f"m{k}"][i_sim]
        out[f"m{k}"] = column
    return out


# Progress of worker processes, one slot per configuration (set by the pool initializer).
_SHARED = None


def _init_worker(shared) -> None:
    global _SHARED
    _SHARED = shared


def _worker(
    config: Configuration, slot: int, log_paths: list[str], fmus, path: str, out_csv: str, duration_ms: int,
    pwm_source: str, protocol: str,
):  # fmt: skip
    # The Configuration itself travels, not its name: a worker process knows only the built-in ones.
    def report(t_ms: int) -> None:
        _SHARED[slot] = t_ms

    log = read_flight_log(log_paths)
    start = make_start(protocol, log)
    result = fly_configuration(
        config, log, fmus=fmus, path=path, out_csv=Path(out_csv), duration_ms=duration_ms, progress=False,
        pwm_source=pwm_source, on_progress=report, start=start,
    )  # fmt: skip
    _SHARED[slot] = duration_ms
    return config.name, _summary(config, result, log, duration_ms, start)


def _not_run(config: Configuration, start: Start, why: str) -> ConfigurationMetrics:
    return ConfigurationMetrics(
        rmse=None, release=config.release, plant=plant_differences(config, start.plant), wall_s=0.0,
        status="interrupted", description=config.description, message=why,
    )  # fmt: skip


def _flight_info(log, duration_ms: int, paper: bool, protocol: str) -> dict:
    t = log["t_s"]
    sources = [str(p.name) for p in getattr(log, "sources", ()) or (log.path,)]
    info = {
        "name": log.path.name if len(sources) == 1 else log.path.parent.name,
        "files": sources,
        "format": getattr(log, "format", "project"),
        "source": (
            "the paper's flight (lukejrichardson/CrazyflieSimulation, see harness/data/README.md)"
            if paper
            else "a user's flight log"
        ),
        "log_duration_s": float(t[-1] - t[0]),
        "simulated_s": duration_ms / 1000.0,
        "samples": len(t),
        "signals": [c for c in log.columns if c != "t_s"],
        "start_protocol": protocol,
    }
    notes = list(getattr(log, "notes", []))
    if notes:
        info["reader_notes"] = notes
    return info


def run_validation(
    names: list[str] | None = None, *, out_dir: Path | str = DEFAULT_OUT, **options
) -> ValidationMetrics:
    """Fly the configurations on one flight, write metrics.json, trajectories, figures, report.md and
    report.html into out_dir; return the metrics. Options as _validate_into's. The output is written
    beside out_dir and replaces it as a whole when the run ends (harness.files.staged_dir): a failed run
    leaves the earlier output as it was, and an interrupted one goes to <out_dir>.interrupted when
    out_dir holds an earlier run's output."""
    with staged_dir(out_dir) as stage:
        metrics = _validate_into(stage.path, names, **options)
        _keep_earlier_if_interrupted(stage, [metrics])
    return metrics


def _keep_earlier_if_interrupted(stage: Stage, flights: list[ValidationMetrics]) -> None:
    if any(m.interrupted for m in flights) and stage.had_output:
        stage.final = stage.final.with_name(f"{stage.final.name}.interrupted")
        print(
            f"cfsim: interrupted; the earlier results in {stage.requested} "
            f"are kept, this run's partial results go to {stage.final}",
            file=sys.stderr,
        )


def _validate_into(
    out_dir: Path,
    names: list[str] | None = None,
    *,
    log_path: Path | str | list = DEFAULT_LOG,
    path: str = "fmu",
    jobs: int | None = None,
    progress: bool | None = None,
    duration_ms: int | None = None,
    pwm_source: str = "m",
    figures: bool = True,
    fmu_dir: Path | str | None = None,
    start: str | None = None,
    rrd: bool = False,
) -> ValidationMetrics:
    """One flight's validation, written into out_dir (a new, empty directory). log_path is one flight: a
    file, or a cfclient session's files or directory. duration_ms defaults to the log's own span; start to
    `paper` for the paper's flight and to `log` for any other; rrd: a rerun recording of the flights too
    (harness.validation.recording)."""
    names = list(names or DEFAULT_CONFIGURATIONS)
    unknown = [n for n in names if n not in CONFIGURATIONS]
    if unknown:
        raise ValueError(
            f"unknown configuration(s) {', '.join(unknown)}; choose from {', '.join(CONFIGURATIONS)}"
        )
    if path not in ("fmu", "direct"):
        raise ValueError(f"path must be 'fmu' or 'direct', got {path!r}")
    log_paths = [str(p) for p in (log_path if isinstance(log_path, (list, tuple)) else [log_path])]
    log = read_flight_log(log_paths)
    paper = len(log_paths) == 1 and is_paper_flight(log_paths[0])
    protocol = start or default_start(log_paths)
    start_state = make_start(protocol, log)
    if progress is not False:
        for note in log.notes:
            print(f"{log.path.name}: note: {note}", file=sys.stderr)
    span_ms = log_duration_ms(log, paper)
    if duration_ms is None:
        duration_ms = span_ms
    if duration_ms <= 0:
        raise ValueError(f"duration {duration_ms / 1000:g} s: the simulated span must be positive")
    if duration_ms > span_ms:
        raise ValueError(
            f"duration {duration_ms / 1000:g} s is longer than the log ({span_ms / 1000:g} s): the scores "
            "compare the simulation with the log sample by sample; give at most the log's span"
        )
    if span_ms <= 0:
        raise ValueError(f"{log.path}: the log spans {span_ms} ms: nothing to simulate")
    out_dir.mkdir(parents=True, exist_ok=True)
    fmus = None
    if path == "fmu":
        from harness.build import ensure_built

        fmus = ensure_built(fmu_dir or fmu_cache_dir())
    wall0 = time.perf_counter()
    csvs = {n: out_dir / f"trajectory_{n}.csv" for n in names}
    jobs = max(1, min(jobs or _cpu_count(), len(names)))
    configs: dict[str, ConfigurationMetrics] = {}
    interrupted = False
    if jobs == 1:
        for name in names:
            config = CONFIGURATIONS[name]
            if interrupted:
                configs[name] = _not_run(config, start_state, "not run: the run was interrupted")
                continue
            result = fly_configuration(
                config, log, fmus=fmus, path=path, out_csv=csvs[name], duration_ms=duration_ms,
                progress=progress, pwm_source=pwm_source, start=start_state,
            )  # fmt: skip
            configs[name] = _summary(config, result, log, duration_ms, start_state)
            interrupted = result.status == "interrupted"
            if result.message:
                print(f"{name}: {result.message}", file=sys.stderr)
    else:
        configs, interrupted = _run_parallel(
            names, jobs, log_paths, fmus, path, csvs, duration_ms, pwm_source, progress, start_state
        )
    import numpy as np

    from harness.validation import segments

    hover = segments.hover_mask(log)
    metrics = ValidationMetrics(
        configurations={n: configs[n] for n in names},
        log=log.path.name,
        samples=f"t = 0.00 ... {duration_ms / 1000:.2f} s every {SAMPLE_MS} ms",
        initial_pose_m=[float(start_state.plant[k]) for k in ("x0", "y0", "z0")],
        path=path,
        pwm_source=pwm_source,
        wall_s_total=round(time.perf_counter() - wall0, 2),
        start=start_state.to_json(),
        flight=_flight_info(log, duration_ms, paper, protocol),
        paper_flight=paper,
        log_steps=segments.step_table(
            log, log["t_s"], {"x": log["x_m"], "y": log["y_m"], "z": log["z_m"], "yaw": log["yaw_deg"]}
        ),
        log_hover_pwm=(
            [float(np.nanmean(log[f"m{k}_pwm"][hover])) for k in range(1, 5)]
            if "m1_pwm" in log and hover.any()
            else []
        ),
        start_description=start_state.describe(),
        interrupted=interrupted,
    )
    _write_json(out_dir / "metrics.json", metrics.to_json())
    written = {n: out_dir / configs[n].trajectory if configs[n].trajectory else csvs[n] for n in names}
    if figures:
        from harness.validation.report import write_report

        write_report(metrics, written, log, out_dir)
    if rrd:
        from harness.validation.recording import RECORDING, write_validation_recording

        write_validation_recording(written, log, out_dir / RECORDING, f"validation: {log.path.name}")
    return metrics


def _write_json(path: Path, data: dict) -> None:
    """Written beside and renamed over: an interrupted write never leaves half a metrics.json."""
    write_atomically(path, json.dumps(data, indent=2) + "\n")


def run_validations(
    logs: list[str | Path], out_dir: Path | str = DEFAULT_OUT, **options
) -> list[ValidationMetrics]:
    """Several flights: one sub-directory per flight (its full report) and a summary report across them."""
    flights = split_flights(logs)
    if len(flights) == 1:
        return [run_validation(log_path=[str(p) for p in flights[0]], out_dir=out_dir, **options)]
    results = []
    used: set[str] = set()
    with staged_dir(out_dir) as stage:
        for files in flights:
            stem = (files[0].stem if len(files) == 1 and files[0].is_file() else files[0].name) or "flight"
            name, k = stem, 2
            while name in used:
                name, k = f"{stem}-{k}", k + 1
            used.add(name)
            m = _validate_into(stage.path / name, log_path=[str(p) for p in files], **options)
            m.subdir = name
            results.append(m)
            if m.interrupted:
                break
        from harness.validation.report import write_summary

        write_summary(results, stage.path)
        _keep_earlier_if_interrupted(stage, results)
    return results


def _cpu_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _run_parallel(
    names, jobs, log_paths, fmus, path, csvs, duration_ms, pwm_source, progress, start_state
) -> tuple[dict[str, ConfigurationMetrics], bool]:
    """The configurations on `jobs` worker processes. Ctrl-C reaches the workers too (one process group):
    each stops its flight and returns it as interrupted; those are collected, the rest marked not run."""
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    from harness.cosim.progress import Progress

    ctx = mp.get_context("spawn")  # a fresh interpreter per worker: no FMU state inherited through fork
    shared = ctx.Array("d", len(names), lock=False)
    meter = Progress(duration_ms, f"validate on {jobs} processes", progress, flights=len(names))
    out: dict[str, ConfigurationMetrics] = {}
    interrupted = False
    pool = ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init_worker, initargs=(shared,))
    futures = {
        pool.submit(
            _worker,
            CONFIGURATIONS[n],
            i,
            log_paths,
            fmus,
            path,
            str(csvs[n]),
            duration_ms,
            pwm_source,
            start_state.protocol,
        ): n
        for i, n in enumerate(names)
    }
    pending = set(futures)
    try:
        while pending:
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for fut in done:
                name, entry = fut.result()
                out[name] = entry
                if entry.message:
                    print(f"\n{name}: {entry.message}", file=sys.stderr)
            meter.update(int(sum(shared)), finished=len(out))
    except KeyboardInterrupt:
        interrupted = True
        for fut in pending:
            fut.cancel()
        done, _ = wait(pending, timeout=30.0)
        for fut in done:
            if not fut.cancelled() and fut.exception() is None:
                name, entry = fut.result()
                out[name] = entry
    finally:
        meter.done()
        pool.shutdown(wait=not interrupted, cancel_futures=True)
    for n in names:
        if n not in out:
            out[n] = _not_run(CONFIGURATIONS[n], start_state, "not run: the run was interrupted")
    return out, interrupted or any(e.status == "interrupted" for e in out.values())
