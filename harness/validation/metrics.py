"""Validation metrics, typed: the RMSE per channel, one entry per configuration, and the run's summary.

Scoring (the paper's protocol, harness/data/README.md): RMSE per channel over the samples both the flight and
the log have at the same millisecond, positions in cm and angles in deg, with the log's pitch taken
right-handed (pitch_deg). Yaw errors are wrapped to +-180 deg before squaring. PWM RMSE compares the
controller's m1..m4 at t (the PWM in force over [t, t+1 ms)) with the logged motor.m1..m4; a log without
PWM scores NaN there (null in metrics.json). Besides the whole flight, each configuration is scored from
10 s on (after the start transient of a cold start) and per segment of the setpoint schedule.

metrics.json is `ValidationMetrics.to_json()`: plain JSON of the same fields.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult


@dataclass(frozen=True)
class Rmse:
    """RMSE of one flight against the log, per channel (cm, deg, PWM counts)."""

    x_cm: float
    y_cm: float
    z_cm: float
    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    m1_pwm: float = float("nan")
    m2_pwm: float = float("nan")
    m3_pwm: float = float("nan")
    m4_pwm: float = float("nan")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def pose(self) -> dict[str, float]:
        """The six pose channels (Table 3's columns)."""
        return {k: getattr(self, k) for k in POSE_KEYS}


RMSE_KEYS: tuple[str, ...] = tuple(f.name for f in fields(Rmse))
POSE_KEYS: tuple[str, ...] = RMSE_KEYS[:6]

# Table 3 of the paper (cm / deg) as printed, and as the paper's repository's analysis script printed it.
TABLE3 = Rmse(x_cm=2.32, y_cm=2.17, z_cm=1.73, roll_deg=1.82, pitch_deg=1.83, yaw_deg=3.55)
TABLE3_SCRIPT = Rmse(
    x_cm=2.32001, y_cm=2.17187, z_cm=1.72940, roll_deg=1.8244, pitch_deg=1.8288, yaw_deg=3.5491
)


LATE_FROM_S = 10.0  # "from 10 s on": after the start transient


def _finite(value: Any) -> Any:
    """JSON has no NaN: a missing value is null."""
    if isinstance(value, float) and value != value:
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


@dataclass
class ConfigurationMetrics:
    """How one configuration flew: its RMSE (None when the flight did not finish) and what it was."""

    rmse: Rmse | None
    release: str
    plant: dict[str, Any]
    wall_s: float
    status: str
    description: str
    message: str = ""
    rmse_late: Rmse | None = None  # from LATE_FROM_S on
    segments: list[dict[str, Any]] = field(default_factory=list)  # label, t0_s, t1_s, rmse
    steps: list[dict[str, Any]] = field(default_factory=list)  # flightmetrics.StepResponse fields
    hover_pwm: list[float] = field(default_factory=list)  # mean m1..m4 in the hovers
    extra: dict[str, float] = field(default_factory=dict)  # extra_rmse: vbat, rates, velocity if logged
    # where the trajectory went: a run that did not finish writes <name>.partial.csv beside an earlier file
    trajectory: str = ""

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "rmse": None if self.rmse is None else _finite(self.rmse.as_dict()),
            f"rmse_from_{LATE_FROM_S:g}s": None
            if self.rmse_late is None
            else _finite(self.rmse_late.as_dict()),
            "segments": _finite(self.segments),
            "steps": _finite(self.steps),
            "hover_pwm_mean": _finite(self.hover_pwm),
            "rmse_logged_extras": _finite(self.extra),
            "controller": {"release": self.release},
            "plant": self.plant,
            "wall_s": self.wall_s,
            "status": self.status,
            "description": self.description,
        }
        if self.message:
            out["message"] = self.message
        return out


@dataclass
class ValidationMetrics:
    """Every configuration's metrics, the protocol that produced them and the run's wall time."""

    configurations: dict[str, ConfigurationMetrics]
    log: str
    samples: str
    initial_pose_m: list[float]
    path: str
    pwm_source: str
    wall_s_total: float
    start: dict[str, Any] = field(default_factory=dict)  # harness.validation.start.Start.to_json()
    flight: dict[str, Any] = field(default_factory=dict)  # name, source, duration_s, signals, format
    paper_flight: bool = True  # the paper's 230 s flight: Table 3 applies
    log_steps: list[dict[str, Any]] = field(default_factory=list)
    log_hover_pwm: list[float] = field(default_factory=list)
    start_description: str = ""
    interrupted: bool = False  # Ctrl-C: the configurations that finished are scored, the others are not
    subdir: str = ""  # where this flight's report is, in a run over several flights

    @property
    def failed(self) -> list[str]:
        return [name for name, entry in self.configurations.items() if entry.rmse is None]

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"configurations": {n: e.to_json() for n, e in self.configurations.items()}}
        if self.paper_flight:
            out["table3"] = TABLE3.pose()
            out["table3_script"] = TABLE3_SCRIPT.pose()
        out["flight"] = _finite(self.flight)
        out["log_steps"] = _finite(self.log_steps)
        out["log_hover_pwm_mean"] = _finite(self.log_hover_pwm)
        out["protocol"] = {
            "log": self.log,
            "samples": self.samples,
            "start": self.start,
            "start_description": self.start_description,
            "initial_pose_m": self.initial_pose_m,
            "path": self.path,
            "pwm_source": self.pwm_source,
        }
        out["wall_s_total"] = self.wall_s_total
        out["status"] = "interrupted" if self.interrupted else "complete"
        return out


def rmse_against_log(
    result: FlightResult, log: Table, t_from_s: float = -np.inf, t_to_s: float = np.inf
) -> Rmse:
    """RMSE per channel over the samples both have at the same millisecond (the paper's protocol), in
    t_from_s <= t <= t_to_s; a channel the log lacks (PWM) is NaN."""
    sim_ms = np.rint(result["t_s"] * 1000.0).astype(np.int64)
    log_ms = np.rint(log["t_s"] * 1000.0).astype(np.int64)
    common, i_sim, i_log = np.intersect1d(sim_ms, log_ms, assume_unique=True, return_indices=True)
    keep = (common >= t_from_s * 1000.0 - 0.5) & (common <= t_to_s * 1000.0 + 0.5)
    common, i_sim, i_log = common[keep], i_sim[keep], i_log[keep]
    if common.size == 0:
        raise ValueError("the simulation and the log share no sample times")

    def rms(err: np.ndarray) -> float:
        return float(np.sqrt(np.mean(err * err)))

    out: dict[str, float] = {}
    for axis in ("x", "y", "z"):
        out[f"{axis}_cm"] = 100.0 * rms(result[axis][i_sim] - log[f"{axis}_m"][i_log])
    for axis in ("roll", "pitch"):
        out[f"{axis}_deg"] = rms(np.degrees(result[axis][i_sim]) - log[f"{axis}_deg"][i_log])
    out["yaw_deg"] = rms(wrap_deg(np.degrees(result["yaw"][i_sim]) - log["yaw_deg"][i_log]))
    for k in range(1, 5):
        if f"m{k}_pwm" in log:
            out[f"m{k}_pwm"] = rms(result[f"m{k}"][i_sim] - log[f"m{k}_pwm"][i_log])
    return Rmse(**out)


# Logged signals scored when a log has them: log column -> (simulated column, scale of the simulated value).
EXTRA_SIGNALS: dict[str, tuple[str, float]] = {
    "vbat_v": ("vbat", 1.0),
    "gyro_x_dps": ("p", 180.0 / np.pi),
    "gyro_y_dps": ("q", 180.0 / np.pi),
    "gyro_z_dps": ("r", 180.0 / np.pi),
    "vx_mps": ("vx", 1.0),
    "vy_mps": ("vy", 1.0),
    "vz_mps": ("vz", 1.0),
}


def extra_rmse(result: FlightResult, log: Table, t_from_s: float = -np.inf) -> dict[str, float]:
    """RMSE of the optional logged signals the log has (battery V, body rates deg/s, velocity m/s), over
    the samples where both have a finite value, named by the log's column."""
    sim_ms = np.rint(result["t_s"] * 1000.0).astype(np.int64)
    log_ms = np.rint(log["t_s"] * 1000.0).astype(np.int64)
    common, i_sim, i_log = np.intersect1d(sim_ms, log_ms, assume_unique=True, return_indices=True)
    keep = common >= t_from_s * 1000.0 - 0.5
    i_sim, i_log = i_sim[keep], i_log[keep]
    out: dict[str, float] = {}
    for column, (sim_column, scale) in EXTRA_SIGNALS.items():
        if column in log and sim_column in result.columns:
            err = scale * result[sim_column][i_sim] - log[column][i_log]
            err = err[np.isfinite(err)]
            if err.size:
                out[column] = float(np.sqrt(np.mean(err * err)))
    return out


def wrap_deg(err: np.ndarray) -> np.ndarray:
    """Wrap angle differences to [-180, 180) deg: a flight crossing +-180 deg is scored the short way."""
    return (np.asarray(err) + 180.0) % 360.0 - 180.0
