"""One served Crazyflie: the twin (crazyflie_twin Stabilizer) and the plant in closed loop, one 1 ms tick at a
time.

The models and the tick are harness.cosim's in-process backend (make_models, InProcessBackend), so a tick here
is a tick of `cfsim run --path direct`: the setpoint applied when it changes, the controller reads the plant's
outputs at t and steps, the sample at t is recorded, then the plant steps over [t, t+1 ms)
(harness/cosim/loop.py). What differs is only where the setpoint comes from: the packets a client sends.

A vehicle whose state leaves what any Crazyflie can do (the loop's divergence limits) stops ticking and says
why; the others are not affected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from harness.cosim.inprocess import InProcessBackend, make_models
from harness.cosim.loop import MAX_SPEED, MAX_TILT_RAD, divergence
from harness.cosim.recorder import DEFAULT_RECORD, OPTIONAL_RECORD, Recorder
from harness.cosim.setpoints import NULL_SETPOINT, Setpoint

from .tables import G

RECORD_INTERVAL_MS = 10  # cfsim run's default


@dataclass
class Target:
    """What the controller is asked to fly, in firmware units, for the ctrltarget log group."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0  # deg
    yaw_rate: float = 0.0  # deg/s
    thrust: float = 0.0


class Vehicle:
    """The closed loop of one vehicle. `tick()` advances it by one millisecond."""

    def __init__(
        self,
        *,
        release: str = "2026.08",
        preset: str = "best",
        start: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
        controller_params: dict[str, float] | None = None,
        plant_params: dict[str, Any] | None = None,
        recorder: Recorder | None = None,
    ) -> None:
        x0, y0, z0, yaw0 = start
        overrides = {"x0": x0, "y0": y0, "z0": z0, "yaw0": yaw0, **(plant_params or {})}
        self.plant, self.controller = make_models(preset, release, overrides)
        for name, value in (controller_params or {}).items():
            self.controller.set_param(name, value)
        self.release, self.preset, self.start = release, preset, start
        record = [*DEFAULT_RECORD, *[n for n in OPTIONAL_RECORD if hasattr(self.plant, n)]]
        self.record_columns = record
        self.backend = InProcessBackend(self.plant, self.controller, record, "m")
        self.recorder = recorder
        self.t_ms = 0  # the next tick's time
        self.setpoint: Setpoint = NULL_SETPOINT
        self._held: Setpoint | None = None
        self.target = Target()
        self.stopped = ""  # why the vehicle stopped ticking (divergence, model error), or ""
        self._v_prev = (self.plant.vx, self.plant.vy, self.plant.vz)
        self.low_voltage = 3.2  # pm.lowVoltage

    # -- commands ------------------------------------------------------------------------------------------

    def fly_to(self, x: float, y: float, z: float, yaw_deg: float) -> None:
        """An absolute position and yaw setpoint (the position mode the twin's stabilizer flies)."""
        self.setpoint = Setpoint(True, x, y, z, math.radians(yaw_deg))
        t = self.target
        t.x, t.y, t.z, t.yaw = x, y, z, yaw_deg
        t.vx = t.vy = t.vz = t.roll = t.pitch = t.yaw_rate = t.thrust = 0.0

    def motors_off(self) -> None:
        """The null setpoint: every mode off, motors off."""
        self.setpoint = NULL_SETPOINT
        self.target = Target()

    # -- time ----------------------------------------------------------------------------------------------

    def tick(self) -> None:
        t = self.t_ms
        self.t_ms = t + 1
        if self.stopped:
            return
        backend = self.backend
        try:
            if self.setpoint is not self._held:
                backend.apply_setpoint(self.setpoint, t)
                self._held = self.setpoint
            roll, pitch, vx, vy, vz = backend.read_plant(t)
            if not (
                -MAX_TILT_RAD <= roll <= MAX_TILT_RAD
                and -MAX_TILT_RAD < pitch < MAX_TILT_RAD
                and vx * vx + vy * vy + vz * vz <= MAX_SPEED * MAX_SPEED
            ):
                cause = divergence(roll, pitch, vx, vy, vz)
                self.stopped = f"vehicle diverged at t = {t / 1000:.3f} s: {cause}"
                return
            backend.step_controller(t)
            if self.recorder is not None and t % RECORD_INTERVAL_MS == 0:
                self.recorder.append((t / 1000.0, *backend.sample(t)))
            self._v_prev = (vx, vy, vz)
            backend.step_plant(t)
        except Exception as exc:  # a model error stops this vehicle only, as it stops a cfsim run
            self.stopped = f"model raised at t = {t / 1000:.3f} s: {type(exc).__name__}: {exc}"

    # -- derived measurements ------------------------------------------------------------------------------

    @property
    def acc_body(self) -> tuple[float, float, float]:
        """The accelerometer's reading in g, body frame: the specific force (dv/dt + g up) over the last
        tick, rotated into the body. The twin has no IMU model; this is the noise-free value."""
        p = self.plant
        ax = (p.vx - self._v_prev[0]) / 0.001
        ay = (p.vy - self._v_prev[1]) / 0.001
        az = (p.vz - self._v_prev[2]) / 0.001 + G
        # rotate world -> body with the conjugate of the body-to-world quaternion
        w, x, y, z = p.qw, -p.qx, -p.qy, -p.qz
        tx = 2.0 * (y * az - z * ay)
        ty = 2.0 * (z * ax - x * az)
        tz = 2.0 * (x * ay - y * ax)
        bx = ax + w * tx + (y * tz - z * ty)
        by = ay + w * ty + (z * tx - x * tz)
        bz = az + w * tz + (x * ty - y * tx)
        return bx / G, by / G, bz / G

    @property
    def pm_state(self) -> int:
        """pm.state: 0 on battery, 3 low power once the voltage is below pm.lowVoltage (no charger here)."""
        return 3 if self.plant.vbat < self.low_voltage else 0

    @property
    def flying(self) -> bool:
        return self.plant.z > 0.0 and any(getattr(self.controller, f"m{i}") > 0 for i in range(1, 5))

    def supervisor_bits(self) -> int:
        """The supervisor's info bitfield as far as the twin knows it (bit 3 can fly, bit 4 is flying)."""
        return (0 if self.stopped else 1 << 3) | (1 << 4 if self.flying else 0)
