"""One flight of a sweep, as a worker flies it: FMU bytes in, one metrics row out.

The FMUs travel as bytes inside the FlightContext (no shared file system assumed); each worker process
writes them once to a cache directory named by their SHA-256 and reuses them. A flight that fails is a row
with its status and message, never an exception that ends the sweep.
"""

from __future__ import annotations

import math
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.cosim.setpoints import SetpointSchedule
from harness.files import write_atomically
from harness.validation.flightmetrics import METRIC_NAMES, flight_metrics, rmse_metrics

STATUS = {"ok": "completed", "diverged": "diverged", "fmu-error": "fmu-error"}


@dataclass(frozen=True)
class FlightContext:
    """What every flight of a sweep shares; sent to each worker once."""

    fmus: dict[str, tuple[str, str, bytes]]  # role -> (file name, sha256, contents)
    schedule: SetpointSchedule
    duration_s: float
    log: Any = None  # a harness.cosim.csvtable.Table: RMSE columns when given
    keep_trajectories: bool = False
    plant_model: str = ""


_FMU_FILES: dict[str, Path] = {}
# One flight at a time per process: a worker with several threads gains nothing (the FMUs hold the GIL) and
# the pythonfmu instances are not meant to run concurrently in one interpreter.
_ONE_AT_A_TIME = threading.Lock()


def fmu_file(name: str, digest: str, data: bytes) -> Path:
    """The FMU on this machine's disk, written once per content (atomically, several processes may race)."""
    path = _FMU_FILES.get(digest)
    if path is not None and path.is_file():
        return path
    folder = Path(tempfile.gettempdir()) / "cfsim-sweep-fmus" / digest[:16]
    path = folder / name
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        write_atomically(path, data)
    _FMU_FILES[digest] = path
    return path


def rmse_names() -> list[str]:
    from harness.validation.metrics import RMSE_KEYS

    return [f"rmse_{k}" for k in RMSE_KEYS]


def _k_q(plant_params: dict[str, Any], plant_model: str) -> float | None:
    if plant_model != "CrazyfliePlant":
        return None
    from crazyflie_plant.params import params_for_preset

    rest = {k: v for k, v in plant_params.items() if k != "preset"}
    return params_for_preset(plant_params.get("preset", "best"), **rest).k_q


def empty_metrics(ctx: FlightContext) -> dict[str, float]:
    names = [*METRIC_NAMES, *(rmse_names() if ctx.log is not None else [])]
    return dict.fromkeys(names, math.nan)


def failed_row(ctx: FlightContext, flight_id: str, message: str) -> dict[str, Any]:
    """The row of a flight that produced no samples: status 'error', the message, every metric NaN."""
    row: dict[str, Any] = {"flight_id": flight_id, "status": "error", "message": message, "t_end_s": 0.0}
    row.update({"diverged_at_s": math.nan, "wall_s": math.nan, **empty_metrics(ctx)})
    return row


def fly(ctx: FlightContext, task: dict[str, Any]) -> dict[str, Any]:
    """Fly one task ({flight_id, plant_params, controller_params}); return its row (and trajectory)."""
    from harness.run import run_flight

    row = failed_row(ctx, task["flight_id"], "")
    with _ONE_AT_A_TIME, tempfile.TemporaryDirectory(prefix="cfsim-flight-") as tmp:
        csv = Path(tmp) / f"{task['flight_id']}.csv" if ctx.keep_trajectories else None
        try:
            plant, ctrl = (fmu_file(*ctx.fmus[role]) for role in ("plant", "controller"))
            result = run_flight(
                plant, ctrl, ctx.schedule, duration_s=ctx.duration_s, plant_params=task["plant_params"],
                controller_params=task["controller_params"], out=csv, progress=False,
            )  # fmt: skip
        except Exception as exc:  # a flight that cannot start (bad value, unloadable FMU) is a row as well
            row["message"] = f"{type(exc).__name__}: {exc}"
            return {"row": row, "trajectory": None}
        row["status"] = STATUS.get(result.status, result.status)
        row["message"] = result.message
        row["t_end_s"] = result.t_end_s
        row["wall_s"] = result.wall_s
        if result.status == "diverged":
            row["diverged_at_s"] = result.t_end_s
        if len(result.data):
            row.update(flight_metrics(result, _k_q(task["plant_params"], ctx.plant_model)))
        if ctx.log is not None and row["status"] == "completed":
            row.update(rmse_metrics(result, ctx.log))
        trajectory = None
        if csv is not None and csv.is_file():
            trajectory = (csv.read_text(), csv.with_suffix(".json").read_text())
    return {"row": row, "trajectory": trajectory}
