"""The batched engine of a sweep: many flights as lanes of one harness.batch.run_batch call, one row each.

Every lane is bit-identical to the FMI path's flight (harness.batch), and a row is computed from the
lane's samples with the very functions the FMI engine uses (harness.validation.flightmetrics, whose
definitions sample the flight at the record interval, 10 ms), so the two engines give the same rows bit for
bit. The samples come from run_batch's trace (harness.batch.metrics.TRACE_COLUMNS: about 140 bytes per lane
and sample, in one array per batch), laid out as the FMI recorder lays out its columns; the batch's own
on-the-fly metrics (every 1 ms tick, quaternion tilt) are other definitions and are not used for the row.

What differs from the FMI engine, by construction: `wall_s` is the batch's wall time shared out over its
lanes; a model error inside a lane (the twin's yaw wrap) is `fmu-error` with the in-process model's message,
where the FMUs word theirs through the FMI log.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from harness.sweep.flight import STATUS, FlightContext, _k_q, failed_row
from harness.validation.flightmetrics import flight_metrics, rmse_metrics

RECORD_INTERVAL_MS = 10  # the sweep's sample interval: run_flight's default, which the FMI engine uses
# lanes per batch: from about a thousand lanes on, the per-tick dispatch is paid off
DEFAULT_BATCH_SIZE = 1024
# per batch, so per worker process: 686 lanes of the 230 s flight (3.1 MB of samples each); a longer flight
# gets fewer lanes per batch. The rows need the samples (step metrics are defined on the trajectory).
TRACE_BUDGET_BYTES = 2 * 2**30
LANE_STATUS = {"ok": STATUS["ok"], "diverged": STATUS["diverged"], "model-error": STATUS["fmu-error"]}


def lane_config(ctx: FlightContext, task: dict[str, Any]):
    """The LaneConfig of one sweep task: FMU parameter names are the models' own names (preset and
    release are the LaneConfig's fields; a preset not named is the plant FMU's default, as the FMI engine
    flies it)."""
    from crazyflie_twin.profiles import DEFAULT_PROPELLERS, DEFAULT_RELEASE

    from harness.batch import LaneConfig

    plant = {k: v for k, v in task["plant_params"].items() if k != "preset"}
    given = task["controller_params"]
    ctrl = {k: v for k, v in given.items() if k not in ("release", "propellers")}
    return LaneConfig(
        ctx.schedule, round(ctx.duration_s * 1000.0), task["plant_params"].get("preset", "best"),
        given.get("release", DEFAULT_RELEASE), plant, ctrl, record=ctx.keep_trajectories,
        label=task["flight_id"], propellers=given.get("propellers", DEFAULT_PROPELLERS),
    )  # fmt: skip


def check_batchable(models: dict[str, str]) -> None:
    """Refuse, before anything flies, a sweep the batched engine cannot fly exactly as the FMUs would: FMUs
    other than the project's own (the lanes are the project's models)."""
    from harness.sweep.fmu_params import PROJECT_CONTROLLER, PROJECT_PLANT

    if models != {"plant": PROJECT_PLANT, "controller": PROJECT_CONTROLLER}:
        raise ValueError(
            f"engine 'batched' flies the project's own models; these FMUs are {models['plant']} and "
            f"{models['controller']}: use --engine fmi"
        )


def lanes_per_batch(duration_s: float, batch_size: int) -> int:
    """batch_size, or fewer lanes when their samples would exceed TRACE_BUDGET_BYTES."""
    from harness.batch.metrics import TRACE_COLUMNS

    samples = round(duration_s * 1000.0) // RECORD_INTERVAL_MS + 1
    per_lane = samples * len(TRACE_COLUMNS) * 8
    return max(1, min(batch_size, TRACE_BUDGET_BYTES // per_lane))


def batches(tasks: list[dict[str, Any]], size: int, workers: int) -> list[dict[str, Any]]:
    """The tasks as batch tasks ({"batch": [task, ...]}) of one release, propeller set and preset each (the
    lanes an engine group shares), at most `size` lanes, and split so that every worker gets a batch."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for task in tasks:
        ctrl = task["controller_params"]
        key = (ctrl.get("release"), ctrl.get("propellers"), task["plant_params"].get("preset"))
        groups.setdefault(key, []).append(task)
    out = []
    for group in groups.values():
        chunk = max(1, min(size, math.ceil(len(group) / workers)))
        out += [{"batch": group[i : i + chunk]} for i in range(0, len(group), chunk)]
    return out


def _time_and_setpoints(ctx: FlightContext, samples: int) -> np.ndarray:
    """(samples, 6): t_s and the held setpoint (sp_active, x, y, z, yaw) at each sample, as recorded; the
    same for every lane of a sweep (one schedule)."""
    from harness.cosim.setpoints import NULL_SETPOINT

    t_ms = np.arange(samples, dtype=np.int64) * RECORD_INTERVAL_MS
    values = [NULL_SETPOINT, *ctx.schedule.values]
    table = np.array([(float(v.active), v.x, v.y, v.z, v.yaw) for v in values])
    held = np.searchsorted(np.array(ctx.schedule.times_ms, dtype=np.int64), t_ms, side="right")
    return np.column_stack([t_ms / 1000.0, table[held]])


def _flight_result(shared: np.ndarray, lane) -> Any:
    """The lane's samples as the FMI recorder holds them (same columns, same layout): t and setpoints from
    `shared`, the rest from the trace; columns no metric reads (body rates, battery, thrust) are NaN."""
    from harness.batch import RECORD_COLUMNS
    from harness.batch.metrics import TRACE_COLUMNS
    from harness.cosim.recorder import FlightResult

    if lane.data is not None:  # recorded: the full columns, as the trajectory file has them
        return FlightResult(list(lane.columns), {}, np.ascontiguousarray(lane.data), lane.status)
    trace = lane.metrics["trace"]
    columns = list(RECORD_COLUMNS)
    data = np.full((len(trace), len(columns)), np.nan)
    data[:, :6] = shared[: len(trace)]
    for j, name in enumerate(TRACE_COLUMNS):
        data[:, columns.index(name)] = trace[:, j]
    return FlightResult(columns, {}, data, lane.status)


def _trajectory(lane, flight_id: str, wall_s: float) -> tuple[str, str]:
    """The recorded lane as the FMI engine's CSV and JSON sidecar: written by the same Recorder, units from
    the FMUs' io tables."""
    import tempfile

    from harness.cosim.inprocess import _unit
    from harness.cosim.recorder import Recorder, sidecar_path

    units = {c: "s" if c == "t_s" else _unit(c) for c in lane.columns}
    meta = {"path": "batched", "flight_id": flight_id, "record_interval_ms": RECORD_INTERVAL_MS}
    with tempfile.TemporaryDirectory(prefix="cfsim-lane-") as tmp:
        path = Path(tmp) / f"{flight_id}.csv"
        recorder = Recorder(list(lane.columns), units, path)
        for row in lane.data:
            recorder.append(tuple(float(v) for v in row))
        recorder.finish(lane.status, lane.cause, lane.t_stop_s, wall_s, meta)
        return path.read_text(), sidecar_path(path).read_text()


def lane_row(
    ctx: FlightContext, task: dict[str, Any], lane, wall_s: float, shared: np.ndarray
) -> dict[str, Any]:
    """One LaneResult as the FMI engine's row (harness.sweep.flight.fly) and trajectory; shared: the batch's
    _time_and_setpoints."""
    row = failed_row(ctx, task["flight_id"], lane.cause)
    row["status"] = LANE_STATUS[lane.status]
    row["t_end_s"] = lane.t_stop_s
    row["wall_s"] = wall_s
    if lane.status == "diverged":
        row["diverged_at_s"] = lane.t_stop_s
    result = _flight_result(shared, lane)
    if len(result.data):
        row.update(flight_metrics(result, _k_q(task["plant_params"], ctx.plant_model)))
    if ctx.log is not None and row["status"] == "completed":
        row.update(rmse_metrics(result, ctx.log))
    trajectory = _trajectory(lane, task["flight_id"], wall_s) if lane.data is not None else None
    return {"row": row, "trajectory": trajectory}


def fly_batch(
    ctx: FlightContext, tasks: list[dict[str, Any]], progress: Callable[[float], None] | None = None
) -> list[dict[str, Any]]:
    """Fly the tasks as lanes of one run_batch call; one result ({row, trajectory}) per task, in order. A
    batch that cannot fly at all gives an error row per flight, as a flight that cannot start does.
    progress(fraction): the share of the batch's lane-time flown, as it flies."""
    from harness.batch import run_batch

    wall0 = time.perf_counter()
    try:
        configs = [lane_config(ctx, t) for t in tasks]
        report = None if progress is None else (lambda done, total: progress(done / total if total else 1.0))
        lanes = run_batch(
            configs, log=None, record_interval_ms=RECORD_INTERVAL_MS, trace=True, progress=report
        )
    except Exception as exc:
        message = f"{type(exc).__name__}: {exc}"
        return [{"row": failed_row(ctx, t["flight_id"], message), "trajectory": None} for t in tasks]
    wall = (time.perf_counter() - wall0) / len(tasks)
    shared = _time_and_setpoints(ctx, max(c.duration_ms for c in configs) // RECORD_INTERVAL_MS + 1)
    return [lane_row(ctx, t, lane, wall, shared) for t, lane in zip(tasks, lanes, strict=True)]
