"""run_batch: many flights at once, each lane bit-identical to harness.cosim.inprocess.run_direct of the
same flight.

The loop is run_direct's, over arrays (harness/cosim/loop.py): at tick t the held setpoint is
applied, the controller reads the plant's outputs at t, a lane whose state is beyond any Crazyflie's stops as
"diverged" (tilt past 90 deg or speed over 20 m/s, NaN included; master._divergence), the controller ticks, a
sample is taken every record interval, a lane whose duration is reached stops as "ok", and the PWM drives the
plant over [t, t + 1 ms). Stopped lanes leave the arrays; the batch goes on with the rest.

Lanes are grouped by what must be shared: the controller release and propellers, the plant's structural
settings (harness.batch.plant.PlantKind: with the plant effects of the literature and best presets, their
structure too) and the PWM source. Each group is one engine; results come back in the order of the configs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from crazyflie_plant.params import params_for_preset
from crazyflie_twin.profiles import DEFAULT_PROPELLERS

from harness.batch.effects import make_batch_plant
from harness.batch.metrics import LogTarget, Metrics, Trace
from harness.batch.plant import PlantKind
from harness.batch.twin import DIAGNOSTICS, BatchStabilizer
from harness.cosim.interface import STATE_SIGNALS
from harness.cosim.loop import MAX_SPEED, MAX_TILT_RAD
from harness.cosim.recorder import DEFAULT_RECORD
from harness.cosim.setpoints import NULL_SETPOINT, Setpoint, SetpointSchedule

# run_direct's default columns with both in-process models: the contract, the rotor speeds, the thrust
PROGRESS_TICKS = 100  # how often run_batch's progress callback is called (one Python call per 100 ticks)
RECORD_COLUMNS = ("t_s", *DEFAULT_RECORD, "omega1", "omega2", "omega3", "omega4", "cmd_thrust")


@dataclass
class LaneConfig:
    """One flight. plant: overrides of the preset's PlantParams; controller: firmware parameters by name."""

    setpoints: SetpointSchedule | tuple
    duration_ms: int
    preset: str = "paper-text"
    release: str = "2026.08"
    plant: dict[str, Any] = field(default_factory=dict)
    controller: dict[str, float] = field(default_factory=dict)
    record: bool = False
    pwm_source: str = "m"
    label: str = ""
    propellers: str = DEFAULT_PROPELLERS  # the 2026.08 battery compensation's coefficients (crazyflie_twin)


@dataclass
class LaneResult:
    status: str  # "ok", "diverged" or "model-error"
    t_stop_s: float
    cause: str
    metrics: dict[str, Any]
    columns: tuple[str, ...] | None = None
    data: np.ndarray | None = None  # (samples, columns) when the lane was recorded
    label: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        if self.data is None or self.columns is None:
            raise KeyError(f"lane {self.label!r} was not recorded (set record=True)")
        return self.data[:, self.columns.index(name)]


def schedule_of(setpoints: SetpointSchedule | tuple) -> SetpointSchedule:
    """A SetpointSchedule, or (times_ms, active, x, y, z, yaw) arrays of change points, as a schedule."""
    if isinstance(setpoints, SetpointSchedule):
        return setpoints
    try:
        times, active, x, y, z, yaw = setpoints
    except (TypeError, ValueError):
        raise ValueError(
            "setpoints must be a SetpointSchedule or (times_ms, active, x, y, z, yaw) arrays"
        ) from None
    values = tuple(
        Setpoint(bool(a), float(px), float(py), float(pz), float(w))
        for a, px, py, pz, w in zip(active, x, y, z, yaw, strict=True)
    )
    return SetpointSchedule(tuple(int(t) for t in times), values, "arrays")


def _divergence_cause(roll: float, pitch: float, speed2: float) -> str:
    if math.isnan(roll) or math.isnan(pitch):
        return "attitude is NaN"
    if not (abs(roll) <= MAX_TILT_RAD and abs(pitch) < MAX_TILT_RAD):
        return (
            f"attitude past 90 deg (roll {math.degrees(roll):.1f} deg, pitch {math.degrees(pitch):.1f} deg)"
        )
    if math.isnan(speed2):
        return "velocity is NaN"
    return f"speed {math.sqrt(speed2):.1f} m/s exceeds {MAX_SPEED:g} m/s"


class _Group:
    """One engine: lanes of one release and propeller set, plant kind and PWM source."""

    def __init__(
        self,
        configs: list[LaneConfig],
        params: list,
        target: LogTarget | None,
        interval: int,
        diagnostics: tuple[str, ...],
        trace: bool = False,
    ) -> None:
        self.configs = configs
        self.diagnostics = diagnostics
        self.columns = (*RECORD_COLUMNS, *diagnostics)
        first = configs[0]
        self.pwm_source = first.pwm_source
        self.plant = make_batch_plant(params)
        self.twin = BatchStabilizer(first.release, [c.controller for c in configs], first.propellers)
        self.duration = np.array([c.duration_ms for c in configs], dtype=np.int64)
        samples = int(self.duration.max()) // interval + 1
        self.metrics = Metrics(
            len(configs), target, Trace(len(configs), samples, interval) if trace else None
        )
        self.interval = interval
        self.results: dict[int, LaneResult] = {}
        self.rows: dict[int, list] = {pos: [] for pos, c in enumerate(configs) if c.record}
        self._tracks(configs)

    def _tracks(self, configs: list[LaneConfig]) -> None:
        """Lanes that share a schedule share its change events: {t_ms: [(lane positions, setpoint)]}."""
        by_schedule: dict[int, tuple[SetpointSchedule, list[int]]] = {}
        for pos, c in enumerate(configs):
            sched = c.setpoints if isinstance(c.setpoints, SetpointSchedule) else schedule_of(c.setpoints)
            by_schedule.setdefault(id(sched), (sched, []))[1].append(pos)
        self.events: dict[int, list] = {}
        for sched, lanes in by_schedule.values():
            idx = np.array(lanes)
            for t, v in zip(sched.times_ms, sched.values, strict=True):
                self.events.setdefault(t, []).append((idx, v))
        n = len(configs)
        self.full = {
            "sp_active": np.zeros(n, dtype=bool),
            **{k: np.zeros(n) for k in ("x_sp", "y_sp", "z_sp", "yaw_sp")},
        }
        self.alive = np.arange(n)  # positions (in configs) of the lanes still flying
        self.sp = {k: v.copy() for k, v in self.full.items()}

    def _apply_setpoints(self, t_ms: int) -> None:
        changes = self.events.get(t_ms)
        if changes is None:
            return
        full = self.full
        for idx, v in changes:
            for name, value in (("sp_active", v.active), ("x_sp", v.x), ("y_sp", v.y), ("z_sp", v.z)):
                full[name][idx] = value
            full["yaw_sp"][idx] = v.yaw
        self.sp = {k: a[self.alive] for k, a in full.items()}

    def _record(self, t_ms: int, lanes: np.ndarray | None = None) -> None:
        """A sample of the recorded lanes among `lanes` (positions in the current arrays; None = all)."""
        self.metrics.sample(t_ms, self.plant, self.twin.m, lanes)
        if not self.rows:
            return
        pos = np.arange(len(self.alive)) if lanes is None else lanes
        p, tw = self.plant, self.twin
        for k in pos:
            lane = int(self.alive[k])
            rows = self.rows.get(lane)
            if rows is None:
                continue
            row = [t_ms / 1000.0, float(self.sp["sp_active"][k])]
            row += [float(self.sp[n][k]) for n in ("x_sp", "y_sp", "z_sp", "yaw_sp")]
            row += [float(getattr(p, n)[k]) for n in STATE_SIGNALS]
            row += [float(v) for v in tw.m[k]]
            row += [float(getattr(p, f"omega{i}")[k]) for i in range(1, 5)]
            row.append(float(tw.control_thrust[k]))
            row += [float(DIAGNOSTICS[name](tw)[k]) for name in self.diagnostics]
            rows.append(row)

    def _stop(self, positions: np.ndarray, status: str, t_ms: int, causes: list[str]) -> None:
        self.stopped_ms += int(self.duration[positions].sum())
        for k, cause in zip(positions, causes, strict=True):
            lane = int(self.alive[k])
            rows = self.rows.get(lane)
            data = None if rows is None else np.array(rows, dtype=float).reshape(len(rows), len(self.columns))
            self.results[lane] = LaneResult(
                status, t_ms / 1000.0, cause, self.metrics.lane(int(k)),
                self.columns if rows is not None else None, data, self.configs[lane].label,
            )  # fmt: skip
        keep = np.ones(len(self.alive), dtype=bool)
        keep[positions] = False
        index = np.flatnonzero(keep)
        for part in (self.plant, self.twin, self.metrics):
            part.keep(index)
        self.duration = self.duration[index]
        self.alive = self.alive[index]
        self.sp = {k: a[index] for k, a in self.sp.items()}

    def run(self, report=None) -> None:  # noqa: ANN001 - report(done_ms) or None
        """Fly the lanes; report(done_ms), if given, every PROGRESS_TICKS ticks: the lane-milliseconds flown,
        a stopped lane counting its whole duration."""
        self.stopped_ms = 0
        plant, twin, metrics = self.plant, self.twin, self.metrics
        limit2 = MAX_SPEED * MAX_SPEED
        interval = self.interval
        seed_pwm = self.pwm_source == "pwm"
        for t_ms in range(int(self.duration.max()) + 1):
            if report is not None and t_ms % PROGRESS_TICKS == 0:
                report(self.stopped_ms + t_ms * len(self.alive))
            if not len(self.alive):
                break
            self._apply_setpoints(t_ms)
            record_tick = t_ms % interval == 0
            speed2 = plant.vx * plant.vx + plant.vy * plant.vy + plant.vz * plant.vz
            ok = np.abs(plant.roll) <= MAX_TILT_RAD
            ok &= np.abs(plant.pitch) < MAX_TILT_RAD
            ok &= speed2 <= limit2
            if not ok.all():
                bad = np.flatnonzero(~ok)
                if record_tick:
                    self._record(t_ms, bad)
                causes = [
                    f"vehicle diverged at t = {t_ms / 1000:.3f} s: "
                    + _divergence_cause(float(plant.roll[k]), float(plant.pitch[k]), float(speed2[k]))
                    for k in bad
                ]
                self._stop(bad, "diverged", t_ms, causes)
                if not len(self.alive):
                    break
                speed2 = np.delete(speed2, bad)
            inputs = {name: getattr(plant, name) for name in STATE_SIGNALS}
            inputs.update(self.sp)
            twin.tick(inputs)
            if twin.error.any():
                bad = np.flatnonzero(twin.error)
                twin.error[:] = False
                msg = f"model raised at t = {t_ms / 1000:.3f} s: ValueError: yaw angle too large to wrap"
                self._stop(bad, "model-error", t_ms, [msg] * len(bad))
                if not len(self.alive):
                    break
                speed2 = np.delete(speed2, bad)
            metrics.per_tick(plant, speed2, twin.m)
            if record_tick:
                self._record(t_ms)
            done = np.flatnonzero(self.duration == t_ms)
            if done.size:
                self._stop(done, "ok", t_ms, [""] * done.size)
                if not len(self.alive):
                    break
            pwm = twin.pwm if seed_pwm else twin.m
            plant.set_pwm(pwm[:, 0], pwm[:, 1], pwm[:, 2], pwm[:, 3])
            plant.do_step(t_ms / 1000.0, 0.001)


def run_batch(
    configs: list[LaneConfig],
    *,
    log=None,
    record_interval_ms: int = 10,
    diagnostics: tuple[str, ...] = (),
    trace: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> list[LaneResult]:
    """Fly every config; one LaneResult per config, in order.

    log: a harness.validation.logs.Table to score the RMSE against; record_interval_ms: the sample interval of
    the recorded lanes and of the RMSE; diagnostics: twin internals (names of the scalar Stabilizer's
    attributes, harness.batch.twin.DIAGNOSTICS) recorded after RECORD_COLUMNS; trace: every lane's samples
    of harness.batch.metrics.TRACE_COLUMNS in metrics["trace"] (what a sweep row needs, without record's
    per-sample rows); progress: called as progress(done_ms, total_ms) every PROGRESS_TICKS ticks and at the
    end, with the lane-milliseconds flown so far (a lane that stops counts its whole duration) and their
    total, sum(duration_ms)."""
    if not configs:
        return []
    for i, c in enumerate(configs):
        if not isinstance(c.duration_ms, int) or c.duration_ms < 0:
            raise ValueError(f"config {i}: duration_ms must be a non-negative integer, got {c.duration_ms!r}")
        if c.pwm_source not in ("m", "pwm"):
            raise ValueError(f"config {i}: pwm_source must be 'm' or 'pwm', got {c.pwm_source!r}")
    if record_interval_ms < 1:
        raise ValueError(f"record_interval_ms must be >= 1, got {record_interval_ms!r}")
    unknown = [d for d in diagnostics if d not in DIAGNOSTICS]
    if unknown:
        raise ValueError(f"unknown diagnostics {unknown}; known: {', '.join(DIAGNOSTICS)}")
    target = LogTarget(log) if log is not None else None
    groups: dict[tuple, list[int]] = {}
    cache: dict[tuple, Any] = {}
    params = []
    for i, c in enumerate(configs):
        key = (c.preset, tuple(sorted(c.plant.items())))
        try:
            p = cache[key]
        except KeyError:
            p = cache[key] = params_for_preset(c.preset, **c.plant)
        except TypeError:  # an unhashable override value: validated (and rejected) below
            p = params_for_preset(c.preset, **c.plant)
        params.append(p)
        groups.setdefault((c.release, c.propellers, PlantKind.of(p), c.pwm_source), []).append(i)
    out: list[LaneResult | None] = [None] * len(configs)
    total_ms, before_ms = sum(c.duration_ms for c in configs), 0
    for ids in groups.values():
        group = _Group(
            [configs[i] for i in ids],
            [params[i] for i in ids],
            target,
            record_interval_ms,
            tuple(diagnostics),
            trace,
        )
        wall0 = time.perf_counter()
        if progress is None:
            group.run()
        else:
            group.run(lambda done_ms, before_ms=before_ms: progress(before_ms + done_ms, total_ms))
            before_ms += group.stopped_ms
            progress(before_ms, total_ms)
        wall = time.perf_counter() - wall0
        for pos, res in group.results.items():
            res.metrics["group_wall_s"] = wall
            out[ids[pos]] = res
    return out  # type: ignore[return-value]


__all__ = ["LaneConfig", "LaneResult", "run_batch", "schedule_of", "NULL_SETPOINT", "RECORD_COLUMNS"]
