"""The validation run: the paper's 230 s flight replayed through both FMUs, scored like the paper's Table 3.

Protocol (data/README.md, DESIGN.md "The master and the main job"): the logged setpoints at 100 Hz,
zero-order held; the plant starts at (0, 0, 0.5) m, level and at rest, the controller as it boots; simulated
time equals log time; samples at t = 0.00 ... 230.00 s (N = 23001), the sample at t being the plant output at
t; RMSE per channel, positions in cm and angles in deg, with the log's pitch taken right-handed (pitch_deg).
Yaw errors are wrapped to +-180 deg before squaring. PWM RMSE compares the controller's m1..m4 at t (the PWM
in force over [t, t+1 ms)) with the logged motor.m1..m4.

Configurations (each a controller release and a plant preset; DESIGN.md "Plant presets"):
- paper: seed-simulink + paper-simulink, the model state that printed Table 3 (SEED_SIMULINK.md §7);
- firmware-2023.11: the release that most likely flew (data/README.md) + paper-text (the paper's text);
- firmware-2026.08: the current release + paper-text;
- best: 2023.11 + best (the plant's identified motor lag and its best battery model; every value that differs
  from the paper's is sourced in crazyflie_plant/params.py, none is tuned on this flight).
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.flightlog import Table, load_flight_log
from harness.recorder import FlightResult
from harness.setpoints import schedule_from_table

REPO = Path(__file__).resolve().parents[1]
DEFAULT_LOG = REPO / "data" / "flight230_validation.csv"
DEFAULT_OUT = REPO / "results" / "validation"
DURATION_MS = 230_000
SAMPLE_MS = 10
INITIAL_POSE = {"x0": 0.0, "y0": 0.0, "z0": 0.5}

# Table 3 of the paper (cm / deg) as printed, and as the repository's analysis script printed it.
TABLE3 = {"x_cm": 2.32, "y_cm": 2.17, "z_cm": 1.73, "roll_deg": 1.82, "pitch_deg": 1.83, "yaw_deg": 3.55}
TABLE3_SCRIPT = {
    "x_cm": 2.32001,
    "y_cm": 2.17187,
    "z_cm": 1.72940,
    "roll_deg": 1.8244,
    "pitch_deg": 1.8288,
    "yaw_deg": 3.5491,
}
RMSE_KEYS = (
    "x_cm",
    "y_cm",
    "z_cm",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "m1_pwm",
    "m2_pwm",
    "m3_pwm",
    "m4_pwm",
)


@dataclass(frozen=True)
class Configuration:
    name: str
    release: str
    preset: str
    description: str
    plant_overrides: dict[str, Any] = field(default_factory=dict)

    def plant_params(self) -> dict[str, Any]:
        return {"preset": self.preset, **INITIAL_POSE, **self.plant_overrides}


CONFIGURATIONS: dict[str, Configuration] = {
    c.name: c
    for c in (
        Configuration(
            "paper",
            "seed-simulink",
            "paper-simulink",
            "the paper's Simulink model as it printed Table 3: double-exponential battery, V/3.7, "
            "no motor dynamics",
        ),
        Configuration(
            "firmware-2023.11",
            "2023.11",
            "paper-text",
            "the release that most likely flew, paper's text plant",
        ),
        Configuration(
            "firmware-2026.08", "2026.08", "paper-text", "the current firmware release, paper's text plant"
        ),
        # best: the identified 51 ms rotor lag and the rotor inertia it implies (crazyflie_plant.params,
        # rotor_inertia_from_lag). Without that inertia's reaction torque the lagged plant flips under the
        # 2023.11 controller at the 130 s x+y+z step (docs/investigations/best_motor_lag.md); that finding
        # stays runnable as "best-no-rotor-inertia".
        Configuration(
            "best",
            "2023.11",
            "best",
            "2023.11 firmware with the project's best plant: identified 51 ms rotor lag, the rotor inertia "
            "it implies, rotor stopped at PWM 0",
        ),
        Configuration(
            "best-no-rotor-inertia",
            "2023.11",
            "best",
            "the best plant without the rotor inertia's reaction torque (diverges at 130 s)",
            {"j_rotor": 0.0},
        ),
    )
}
# Run by `cfsim validate` without --config; the others are selected by name.
DEFAULT_CONFIGURATIONS = ("paper", "firmware-2023.11", "firmware-2026.08", "best")


def rmse_against_log(result: FlightResult, log: Table) -> dict[str, float]:
    """RMSE per channel over the samples both have at the same millisecond (the paper's protocol)."""
    sim_ms = np.rint(result["t_s"] * 1000.0).astype(np.int64)
    log_ms = np.rint(log["t_s"] * 1000.0).astype(np.int64)
    common, i_sim, i_log = np.intersect1d(sim_ms, log_ms, assume_unique=True, return_indices=True)
    if common.size == 0:
        raise ValueError("the simulation and the log share no sample times")

    def rms(err: np.ndarray) -> float:
        return float(np.sqrt(np.mean(err * err)))

    out = {}
    for axis in ("x", "y", "z"):
        out[f"{axis}_cm"] = 100.0 * rms(result[axis][i_sim] - log[f"{axis}_m"][i_log])
    for axis in ("roll", "pitch"):
        out[f"{axis}_deg"] = rms(np.degrees(result[axis][i_sim]) - log[f"{axis}_deg"][i_log])
    out["yaw_deg"] = rms(wrap_deg(np.degrees(result["yaw"][i_sim]) - log["yaw_deg"][i_log]))
    for k in range(1, 5):
        out[f"m{k}_pwm"] = rms(result[f"m{k}"][i_sim] - log[f"m{k}_pwm"][i_log])
    return out


def wrap_deg(err: np.ndarray) -> np.ndarray:
    """Wrap angle differences to [-180, 180) deg: a flight crossing +-180 deg is scored the short way."""
    return (np.asarray(err) + 180.0) % 360.0 - 180.0


def plant_differences(config: Configuration) -> dict[str, Any]:
    """A configuration's plant parameters that differ from the FMU's defaults (preset 'best', at origin)."""
    out: dict[str, Any] = {"preset": config.preset}
    try:
        from crazyflie_plant.params import FIELD_NAMES, params_for_preset
    except ImportError:
        return {**out, **INITIAL_POSE, **config.plant_overrides}
    default = params_for_preset("best")
    chosen = params_for_preset(config.preset, **INITIAL_POSE, **config.plant_overrides)
    for name in FIELD_NAMES:
        if getattr(chosen, name) != getattr(default, name):
            out[name] = getattr(chosen, name)
    return out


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
        from harness.direct import make_models, run_direct

        plant, ctrl = make_models(config.preset, config.release, {**INITIAL_POSE, **config.plant_overrides})
        return run_direct(
            plant, ctrl, schedule, duration_ms, record_interval_ms=SAMPLE_MS, out=out_csv, progress=progress,
            label=config.name, pwm_source=pwm_source, on_progress=on_progress,
        )  # fmt: skip
    from harness.master import Master

    if fmus is None:
        from harness.fmu_build import ensure_built

        fmus = ensure_built()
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


def _summary(config: Configuration, result: FlightResult, log: Table, duration_ms: int) -> dict[str, Any]:
    complete = result.ok and abs(result.t_end_s * 1000.0 - duration_ms) < 0.5
    entry: dict[str, Any] = {
        "rmse": rmse_against_log(result, log) if complete else None,
        "controller": {"release": config.release},
        "plant": plant_differences(config),
        "wall_s": round(result.wall_s, 2),
        "status": result.status,
        "description": config.description,
    }
    if not complete:
        entry["message"] = result.message or f"stopped at t = {result.t_end_s:.3f} s"
    return entry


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
) -> dict[str, Any]:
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
        from harness.fmu_build import ensure_built

        fmus = ensure_built()
    wall0 = time.perf_counter()
    csvs = {n: out_dir / f"trajectory_{n}.csv" for n in names}
    jobs = max(1, min(jobs or _cpu_count(), len(names)))
    configs: dict[str, Any] = {}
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
    metrics = {
        "configurations": {n: configs[n] for n in names},
        "table3": TABLE3,
        "table3_script": TABLE3_SCRIPT,
        "protocol": {
            "log": log.path.name,
            "samples": f"t = 0.00 ... {duration_ms / 1000:.2f} s every {SAMPLE_MS} ms",
            "initial_pose_m": [INITIAL_POSE["x0"], INITIAL_POSE["y0"], INITIAL_POSE["z0"]],
            "path": path,
            "pwm_source": pwm_source,
        },
        "wall_s_total": round(time.perf_counter() - wall0, 2),
    }
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if figures:
        from harness.report import write_report

        write_report(metrics, {n: csvs[n] for n in names}, log, out_dir)
    return metrics


def _cpu_count() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _run_parallel(names, jobs, log, fmus, path, csvs, duration_ms, pwm_source, progress) -> dict[str, Any]:
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    from harness.progress import Progress

    ctx = mp.get_context("spawn")  # a fresh interpreter per worker: no FMU state inherited through fork
    shared = ctx.Array("d", len(names), lock=False)
    meter = Progress(duration_ms * len(names), f"{len(names)} configurations on {jobs} processes", progress)
    out: dict[str, Any] = {}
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
                if entry.get("message"):
                    print(f"\n{name}: {entry['message']}", file=sys.stderr)
            meter.update(int(sum(shared)))
    meter.done()
    return out


def format_table(metrics: dict[str, Any]) -> str:
    """The RMSE table as text: Table 3 first, then each configuration (cm, deg, PWM counts)."""
    head = f"{'configuration':<18}{'x cm':>8}{'y cm':>8}{'z cm':>8}{'roll°':>8}{'pitch°':>8}{'yaw°':>8}"
    head += f"{'m1':>8}{'m2':>8}{'m3':>8}{'m4':>8}{'wall s':>8}"
    lines = [head, "-" * len(head)]

    def fmt(row: dict[str, float] | None, keys=RMSE_KEYS) -> str:
        cells = []
        for k in keys:
            width = 8
            v = None if row is None else row.get(k)
            if v is None or (isinstance(v, float) and math.isnan(v)):
                cells.append(f"{'-':>{width}}")
            elif k.endswith("_pwm"):
                cells.append(f"{v:>{width}.0f}")
            else:
                cells.append(f"{v:>{width}.4f}")
        return "".join(cells)

    lines.append(f"{'Table 3 (paper)':<18}" + fmt(TABLE3_SCRIPT))
    for name, entry in metrics["configurations"].items():
        wall = f"{entry['wall_s']:>8.1f}"
        if entry["rmse"] is None:
            lines.append(f"{name:<18}  {entry['status']}: {entry.get('message', '')}")
        else:
            lines.append(f"{name:<18}" + fmt(entry["rmse"]) + wall)
    return "\n".join(lines)
