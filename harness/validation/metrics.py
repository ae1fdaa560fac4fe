"""Validation metrics, typed: the RMSE per channel, one entry per configuration, and the run's summary.

Scoring (the paper's protocol, harness/data/README.md): RMSE per channel over the samples both the flight and
the log have at the same millisecond, positions in cm and angles in deg, with the log's pitch taken
right-handed (pitch_deg). Yaw errors are wrapped to +-180 deg before squaring. PWM RMSE compares the
controller's m1..m4 at t (the PWM in force over [t, t+1 ms)) with the logged motor.m1..m4.

metrics.json is `ValidationMetrics.to_json()`: plain JSON of the same fields.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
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

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "rmse": None if self.rmse is None else self.rmse.as_dict(),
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

    @property
    def failed(self) -> list[str]:
        return [name for name, entry in self.configurations.items() if entry.rmse is None]

    def to_json(self) -> dict[str, Any]:
        return {
            "configurations": {n: e.to_json() for n, e in self.configurations.items()},
            "table3": TABLE3.pose(),
            "table3_script": TABLE3_SCRIPT.pose(),
            "protocol": {
                "log": self.log,
                "samples": self.samples,
                "initial_pose_m": self.initial_pose_m,
                "path": self.path,
                "pwm_source": self.pwm_source,
            },
            "wall_s_total": self.wall_s_total,
        }


def rmse_against_log(result: FlightResult, log: Table) -> Rmse:
    """RMSE per channel over the samples both have at the same millisecond (the paper's protocol)."""
    sim_ms = np.rint(result["t_s"] * 1000.0).astype(np.int64)
    log_ms = np.rint(log["t_s"] * 1000.0).astype(np.int64)
    common, i_sim, i_log = np.intersect1d(sim_ms, log_ms, assume_unique=True, return_indices=True)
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
        out[f"m{k}_pwm"] = rms(result[f"m{k}"][i_sim] - log[f"m{k}_pwm"][i_log])
    return Rmse(**out)


def wrap_deg(err: np.ndarray) -> np.ndarray:
    """Wrap angle differences to [-180, 180) deg: a flight crossing +-180 deg is scored the short way."""
    return (np.asarray(err) + 180.0) % 360.0 - 180.0
