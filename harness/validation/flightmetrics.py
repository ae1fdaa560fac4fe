"""Trajectory metrics of one flight: step response, envelope, motor saturation, energy, RMSE against a log.

The one home of these definitions; a sweep row (harness.sweep) and the validation report use them.

- Steps are found in the recorded setpoints (x_sp, y_sp, z_sp, yaw_sp): a change of one channel while the
  setpoint is active before and after it. Take-off (inactive -> active) is not a step. A step's window runs
  from its change to the next setpoint change of any channel, or to the end of the flight.
- Rise time: 10 % to 90 % of the step, first crossings. Overshoot: the largest excursion past the target, in
  % of the step size. Time to peak: from the change to that excursion. Settling: the time after which the
  response stays within 2 % of the step size around the target; NaN when it has not settled by the window's
  end (a step that never settles is not "fast").
- Tilt: the angle between the body z axis and the vertical, cos(tilt) = cos(roll)·cos(pitch) for ZYX Euler.
- Motor saturation time: time with the setpoint active and any PWM at 0 (idle thrust is 0 on the CF2) or at
  65535, where powerDistributionCap caps the motors (docs/FIRMWARE.md §8).
- Energy: ∫ V·I dt when the plant offers a battery current; the project's plant has none, so the rotors'
  shaft power k_q·Σ|ω_k|³ is integrated instead (aerodynamic work only: motor and ESC losses are not in the
  model, so this is a lower bound of what the battery gives).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.cosim.recorder import FlightResult

PWM_MAX = 65535  # powerDistributionCap's ceiling, the uint16 range of motor.m1..m4
PWM_IDLE = 0  # idleThrust on the CF2
SETTLING_BAND = 0.02
STEP_CHANNELS = {"x": "x_sp", "y": "y_sp", "z": "z_sp", "yaw": "yaw_sp"}
CURRENT_COLUMN = "ibat"  # a battery current output (A), if a plant offers one

# The columns a metrics row always has, so that every row of a sweep has the same schema.
STEP_FIELDS = ("rise_s", "overshoot_pct", "peak_s", "settling_s")
METRIC_NAMES: tuple[str, ...] = (
    "n_steps",
    "steps_unsettled",
    *[f"{ch}_{f}" for ch in STEP_CHANNELS for f in STEP_FIELDS],
    "rise_s",
    "overshoot_pct",
    "settling_s",
    "max_tilt_deg",
    "max_speed_m_s",
    "saturation_s",
    "energy_j",
)


@dataclass(frozen=True)
class StepResponse:
    channel: str
    t0_s: float
    start: float
    target: float
    rise_s: float
    overshoot_pct: float
    peak_s: float
    settling_s: float


def find_steps(result: FlightResult) -> list[tuple[str, int, int, float, float]]:
    """Steps as (channel, first sample index, end index exclusive, value before, value after)."""
    active = result["sp_active"] > 0.5
    sp = {ch: result[col] for ch, col in STEP_CHANNELS.items()}
    n = len(active)
    changed = np.zeros(n, dtype=bool)
    for values in sp.values():
        changed[1:] |= values[1:] != values[:-1]
    changed[1:] |= active[1:] != active[:-1]
    change_at = np.flatnonzero(changed)
    steps = []
    for k, i in enumerate(change_at):
        if not (active[i - 1] and active[i]):
            continue
        end = int(change_at[k + 1]) if k + 1 < len(change_at) else n
        for ch, values in sp.items():
            if values[i] != values[i - 1]:
                steps.append((ch, int(i), end, float(values[i - 1]), float(values[i])))
    return steps


def _first_crossing(t: np.ndarray, progress: np.ndarray, level: float) -> float:
    hit = np.flatnonzero(progress >= level)
    return float(t[hit[0]]) if hit.size else math.nan


def step_response(t: np.ndarray, y: np.ndarray, start: float, target: float, channel: str) -> StepResponse:
    """Metrics of one step from the samples of its window (t from the change on)."""
    size = target - start
    progress = (y - start) / size  # 0 before the step, 1 at the target, whatever the step's sign
    t0 = float(t[0])
    rise = _first_crossing(t, progress, 0.9) - _first_crossing(t, progress, 0.1)
    peak_i = int(np.argmax(progress))
    overshoot = max(0.0, float(progress[peak_i]) - 1.0) * 100.0
    outside = np.flatnonzero(np.abs(progress - 1.0) > SETTLING_BAND)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(t) - 1:
        settling = math.nan
    else:
        settling = float(t[outside[-1] + 1]) - t0
    return StepResponse(channel, t0, start, target, rise, overshoot, float(t[peak_i]) - t0, settling)


def _wrap(angle):
    """To [-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(angle)))


def step_responses(result: FlightResult) -> list[StepResponse]:
    t = result["t_s"]
    out = []
    for ch, i, end, before, after in find_steps(result):
        y = result[ch]
        if ch == "yaw":  # the controller turns the short way round: so do the step and the response
            after = before + _wrap(after - before)
            y = before + _wrap(y - before)
        out.append(step_response(t[i:end], y[i:end], before, after, ch))
    return out


def _worst(values: list[float], unsettled_is_worst: bool = False) -> float:
    if not values:
        return math.nan
    if unsettled_is_worst and any(math.isnan(v) for v in values):
        return math.nan
    finite = [v for v in values if not math.isnan(v)]
    return max(finite) if finite else math.nan


def max_tilt_deg(result: FlightResult) -> float:
    c = np.cos(result["roll"]) * np.cos(result["pitch"])
    return float(np.degrees(np.max(np.arccos(np.clip(c, -1.0, 1.0))))) if c.size else math.nan


def max_speed(result: FlightResult) -> float:
    v2 = result["vx"] ** 2 + result["vy"] ** 2 + result["vz"] ** 2
    return float(np.sqrt(np.max(v2))) if v2.size else math.nan


def _sample_interval(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if t.size > 1 else 0.0


def saturation_s(result: FlightResult) -> float:
    """Time with the setpoint active and any motor at idle or at the cap, at the recording's resolution."""
    pwm = np.column_stack([result[f"m{k}"] for k in range(1, 5)])
    saturated = np.any((pwm <= PWM_IDLE) | (pwm >= PWM_MAX), axis=1) & (result["sp_active"] > 0.5)
    return float(np.count_nonzero(saturated)) * _sample_interval(result["t_s"])


def energy_j(result: FlightResult, k_q: float | None) -> float:
    """Energy drawn over the flight (see the module docstring for which definition applies)."""
    t = result["t_s"]
    if CURRENT_COLUMN in result.columns and "vbat" in result.columns:
        power = result["vbat"] * result[CURRENT_COLUMN]
    elif k_q is not None and all(f"omega{k}" in result.columns for k in range(1, 5)):
        power = k_q * sum(np.abs(result[f"omega{k}"]) ** 3 for k in range(1, 5))
    else:
        return math.nan
    return float(np.trapezoid(power, t)) if t.size > 1 else 0.0


def flight_metrics(result: FlightResult, k_q: float | None = None) -> dict[str, float]:
    """Every metric of METRIC_NAMES for one flight (NaN where it does not apply)."""
    steps = step_responses(result)
    row: dict[str, float] = {
        "n_steps": float(len(steps)),
        "steps_unsettled": float(sum(math.isnan(s.settling_s) for s in steps)),
    }
    for ch in STEP_CHANNELS:
        mine = [s for s in steps if s.channel == ch]
        for f in STEP_FIELDS:
            row[f"{ch}_{f}"] = _worst([getattr(s, f) for s in mine], unsettled_is_worst=f == "settling_s")
    row["rise_s"] = _worst([s.rise_s for s in steps])
    row["overshoot_pct"] = _worst([s.overshoot_pct for s in steps])
    row["settling_s"] = _worst([s.settling_s for s in steps], unsettled_is_worst=True)
    row["max_tilt_deg"] = max_tilt_deg(result)
    row["max_speed_m_s"] = max_speed(result)
    row["saturation_s"] = saturation_s(result)
    row["energy_j"] = energy_j(result, k_q)
    return row


def rmse_metrics(result: FlightResult, log) -> dict[str, float]:
    """RMSE against a flight log per channel, as `rmse_<channel>` (harness.validation's definition)."""
    from harness.validation.metrics import rmse_against_log

    return {f"rmse_{k}": v for k, v in rmse_against_log(result, log).as_dict().items()}
