"""Sweep metrics accumulated while the lanes fly, so that no trajectory has to be kept.

- RMSE against a flight log with harness.validation.metrics.rmse_against_log's definition: samples at the
  times both have (the record interval, 10 ms by default), positions in cm, roll/pitch/yaw in deg with the
  yaw error wrapped to [-180, 180), PWM in counts. Sums of squares are accumulated in time order, so the
  value equals the validation's to rounding (numpy's mean sums pairwise), not bit for bit.
- max tilt (deg, the angle between body z and world z) and max speed (m/s), over every 1 ms tick;
- motor saturation time (s): ticks in which some motor command is at 65535 (the cap or the seed's clamp).

With a trace (run_batch(trace=True)), every record-interval sample of TRACE_COLUMNS is also kept per lane, in
one preallocated float64 array rather than record's per-sample Python rows, so that a sweep can compute its
trajectory metrics (harness.validation.flightmetrics: step response, energy, the validation's RMSE) from the
same samples as the FMI path, bit for bit, at about 140 bytes per lane and sample.
"""

from __future__ import annotations

import math

import numpy as np

from harness.batch.lanes import Lanes

RMSE_CHANNELS = (
    ("x_cm", "x", "x_m"), ("y_cm", "y", "y_m"), ("z_cm", "z", "z_m"),
    ("roll_deg", "roll", "roll_deg"), ("pitch_deg", "pitch", "pitch_deg"), ("yaw_deg", "yaw", "yaw_deg"),
    *((f"m{k}_pwm", f"m{k}", f"m{k}_pwm") for k in range(1, 5)),
)  # fmt: skip


class LogTarget:
    """A flight log's channels by millisecond, for the RMSE (log: harness.validation.logs.Table)."""

    def __init__(self, log) -> None:
        ms = np.rint(np.asarray(log["t_s"]) * 1000.0).astype(np.int64)
        self.row_of = {int(t): i for i, t in enumerate(ms)}
        self.columns = {col: np.asarray(log[col], dtype=float) for _, _, col in RMSE_CHANNELS}


TRACE_COLUMNS = (
    "x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw",
    "m1", "m2", "m3", "m4", "omega1", "omega2", "omega3", "omega4",
)  # fmt: skip


class Trace:
    """TRACE_COLUMNS of every lane at every sample (k = t / interval), indexed by the lane's position in the
    configs. A plain object, not an array: Lanes.keep leaves it alone, so a lane that stops costs no copy."""

    def __init__(self, n: int, samples: int, interval_ms: int) -> None:
        self.interval = interval_ms
        self.data = np.zeros((n, samples, len(TRACE_COLUMNS)))  # pages are committed as lanes fill them
        self.count = np.zeros(n, dtype=np.int64)

    def write(self, t_ms: int, lanes: np.ndarray, plant, m: np.ndarray, sel) -> None:
        k = t_ms // self.interval
        cols = [getattr(plant, name)[sel] for name in TRACE_COLUMNS[:9]]
        cols += [m[sel, j] for j in range(4)]
        cols += [getattr(plant, f"omega{j}")[sel] for j in range(1, 5)]
        self.data[lanes, k, :] = np.stack(cols, axis=1)
        self.count[lanes] = k + 1

    def lane(self, lane: int) -> np.ndarray:
        """(samples, TRACE_COLUMNS) of one lane: a view, valid as long as the trace."""
        return self.data[lane, : self.count[lane]]


class Metrics(Lanes):
    def __init__(self, n: int, target: LogTarget | None, trace: Trace | None = None) -> None:
        self.target = target
        self.trace = trace
        self.lane_id = np.arange(n)
        self.sq = np.zeros((n, len(RMSE_CHANNELS)))
        self.count = np.zeros(n, dtype=np.int64)
        self.min_cos_tilt = np.ones(n)
        self.max_speed2 = np.zeros(n)
        self.saturated_ticks = np.zeros(n, dtype=np.int64)

    def per_tick(self, plant, speed2: np.ndarray, m: np.ndarray) -> None:
        cos_tilt = 1.0 - 2.0 * (plant.qx * plant.qx + plant.qy * plant.qy)
        np.minimum(self.min_cos_tilt, cos_tilt, out=self.min_cos_tilt)
        np.maximum(self.max_speed2, speed2, out=self.max_speed2)
        self.saturated_ticks += m.max(axis=1) >= 65535

    def sample(self, t_ms: int, plant, m: np.ndarray, lanes: np.ndarray | None = None) -> None:
        """A record-interval sample; lanes restricts it to some lanes (those that stop at this tick)."""
        sel = slice(None) if lanes is None else lanes
        if self.trace is not None:
            self.trace.write(t_ms, self.lane_id[sel], plant, m, sel)
        if self.target is None or t_ms not in self.target.row_of:
            return
        row = self.target.row_of[t_ms]
        cols = self.target.columns
        sim = {
            "x": plant.x[sel], "y": plant.y[sel], "z": plant.z[sel],
            "roll": np.degrees(plant.roll[sel]), "pitch": np.degrees(plant.pitch[sel]),
            "yaw": np.degrees(plant.yaw[sel]),
            "m1": m[sel, 0], "m2": m[sel, 1], "m3": m[sel, 2], "m4": m[sel, 3],
        }  # fmt: skip
        errs = []
        for _, name, col in RMSE_CHANNELS:
            e = sim[name] - cols[col][row]
            if name == "yaw":
                e = (e + 180.0) % 360.0 - 180.0
            errs.append(e * e)
        self.sq[sel] += np.stack(errs, axis=1)
        self.count[sel] += 1

    def lane(self, i: int) -> dict[str, float | dict[str, float] | None]:
        out: dict[str, float | dict[str, float] | None] = {
            "max_tilt_deg": math.degrees(math.acos(max(-1.0, min(1.0, float(self.min_cos_tilt[i]))))),
            "max_speed_m_s": math.sqrt(float(self.max_speed2[i])),
            "saturation_s": int(self.saturated_ticks[i]) / 1000.0,
        }
        if self.target is not None:
            n = int(self.count[i])
            rmse = {}
            for k, (key, _, _) in enumerate(RMSE_CHANNELS):
                r = math.sqrt(float(self.sq[i, k]) / n) if n else math.nan
                rmse[key] = 100.0 * r if key.endswith("_cm") else r
            out["rmse"] = rmse
            out["rmse_samples"] = n
        if self.trace is not None:
            out["trace"] = self.trace.lane(int(self.lane_id[i]))
        return out
