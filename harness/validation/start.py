"""Start protocols of a validation flight: where the plant starts and what the controller has flown before.

- ``paper``: the paper's run: the plant at (0, 0, 0.5) m, level and at rest, the controller as it boots at
  t = 0 (a cold start: the vehicle sags to about 0.42 m in the first second). Table 3 is reproduced with it.
- ``log``: the plant at the log's first pose (x, y, z, yaw; level) with the log's first velocity, the
  controller booting at t = 0. The velocity is the log's vx/vy/vz_mps if it has them, else the forward
  difference of its first two samples. A log whose first height is below ``FLOOR_Z_M`` starts on the floor,
  at rest.
- ``trimmed``: hover equilibrium at the log's first pose. The run starts ``PREROLL_MS`` before t = 0 with the
  plant at rest at the first pose and the setpoint held at that pose; by t = 0 the rotors turn at hover
  speed, the attitude is trimmed and the controller's integrators have settled, and the logged setpoints take
  over. The pre-roll goes through the FMUs like the rest of the flight (the experiment starts at a negative
  time); the battery law is held at its t = 0 value while t < 0 (plant parameter battery_hold_before_zero),
  so the flight from t = 0 sees the battery the paper's protocol sees. A log that starts on the floor has
  no hover to trim: ``trimmed`` refuses it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.cosim.csvtable import Table
from harness.cosim.setpoints import Setpoint, SetpointSchedule
from harness.validation.configurations import INITIAL_POSE

PROTOCOLS = ("paper", "log", "trimmed")
# The stock PID's z integrator settles slowly: on the paper's opening hover a pre-roll leaves z 7.3 mm off
# the first pose after 10 s, 0.46 mm after 20 s and 0.02 mm after 30 s (firmware-2023.11, in-process).
PREROLL_MS = 30_000
FLOOR_Z_M = 0.05  # below this first height a log is taken to start on the floor


@dataclass(frozen=True)
class Start:
    """A start protocol applied to one log: plant parameters, the pre-roll and how it was derived."""

    protocol: str
    plant: dict[str, float | bool] = field(default_factory=dict)
    start_ms: int = 0  # <= 0: the pre-roll starts here
    preroll_setpoint: Setpoint | None = None
    velocity_source: str = ""
    on_floor: bool = False

    def schedule(self, logged: SetpointSchedule) -> SetpointSchedule:
        """The schedule to fly: the log's, behind the pre-roll's held setpoint when there is one."""
        if self.preroll_setpoint is None:
            return logged
        return SetpointSchedule(
            (self.start_ms, *logged.times_ms), (self.preroll_setpoint, *logged.values), logged.source
        )

    def describe(self) -> str:
        """One sentence for the report."""
        if self.protocol == "paper":
            return (
                "start protocol `paper`: plant at (0, 0, 0.5) m, level and at rest, controller booting at "
                "t = 0 (the paper's cold start)"
            )
        pose = ", ".join(f"{self.plant[k]:.3f}" for k in ("x0", "y0", "z0"))
        yaw = math.degrees(float(self.plant["yaw0"]))
        if self.protocol == "log":
            where = "on the floor, at rest" if self.on_floor else f"velocity from {self.velocity_source}"
            return (
                f"start protocol `log`: plant at the log's first pose ({pose}) m, yaw {yaw:.1f}°, level, "
                f"{where}; controller booting at t = 0"
            )
        return (
            f"start protocol `trimmed`: a {-self.start_ms / 1000:g} s pre-roll hovering at the log's first "
            f"pose ({pose}) m, yaw {yaw:.1f}°, battery held at its t = 0 voltage; at t = 0 the rotors are at "
            "hover speed and the controller's integrators settled"
        )

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"protocol": self.protocol, "plant": dict(self.plant)}
        if self.start_ms:
            out["preroll_s"] = -self.start_ms / 1000.0
        if self.velocity_source:
            out["velocity_source"] = self.velocity_source
        if self.on_floor:
            out["on_floor"] = True
        return out


def first_pose(log: Table) -> tuple[float, float, float, float]:
    """(x, y, z in m, yaw in rad) of the log's first sample."""
    return (
        float(log["x_m"][0]),
        float(log["y_m"][0]),
        float(log["z_m"][0]),
        math.radians(float(log["yaw_deg"][0])),
    )


def first_velocity(log: Table) -> tuple[tuple[float, float, float], str]:
    """The log's first velocity (m/s, world) and where it came from."""
    if all(f"v{a}_mps" in log for a in "xyz"):
        v = tuple(float(log[f"v{a}_mps"][0]) for a in "xyz")
        if all(math.isfinite(c) for c in v):
            return v, "the log's vx/vy/vz"
    t = log["t_s"]
    if len(t) < 2:
        raise ValueError(f"{log.path}: one sample: no velocity can be estimated for --start log")
    dt = float(t[1] - t[0])
    v = tuple(float(log[f"{a}_m"][1] - log[f"{a}_m"][0]) / dt for a in "xyz")
    return v, f"a finite difference of the first two samples ({dt * 1000:.0f} ms apart)"


def make_start(protocol: str, log: Table) -> Start:
    """The start of `protocol` for this log (ValueError naming the problem)."""
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown start protocol {protocol!r}; choose from {', '.join(PROTOCOLS)}")
    if protocol == "paper":
        return Start("paper", dict(INITIAL_POSE))
    x, y, z, yaw = first_pose(log)
    if not np.all(np.isfinite([x, y, z, yaw])):
        raise ValueError(f"{log.path}: the first logged pose is not finite")
    on_floor = z < FLOOR_Z_M
    if protocol == "log":
        if on_floor:
            return Start("log", {"x0": x, "y0": y, "z0": 0.0, "yaw0": yaw}, on_floor=True)
        (vx, vy, vz), source = first_velocity(log)
        plant = {"x0": x, "y0": y, "z0": z, "yaw0": yaw, "vx0": vx, "vy0": vy, "vz0": vz}
        return Start("log", plant, velocity_source=source)
    if on_floor:
        raise ValueError(
            f"{log.path}: the log starts on the floor (z = {z:.3f} m), with no hover to trim; use --start log"
        )
    plant = {"x0": x, "y0": y, "z0": z, "yaw0": yaw, "battery_hold_before_zero": True}
    return Start("trimmed", plant, start_ms=-PREROLL_MS, preroll_setpoint=Setpoint(True, x, y, z, yaw))
