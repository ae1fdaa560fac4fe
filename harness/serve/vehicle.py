"""One served Crazyflie: the twin (crazyflie_twin Stabilizer) and the plant in closed loop, one 1 ms tick at a
time.

The models and the tick are harness.cosim's in-process backend (make_models, InProcessBackend), so a tick here
is a tick of `cfsim run --path direct`: the controller reads the plant's outputs at t and steps, the sample
at t is recorded, then the plant steps over [t, t+1 ms) (harness/cosim/loop.py). What differs is where the
setpoint comes from: the stabilizer runs its commander path (Stabilizer.use_commander: the firmware's
commander with its priorities, the high-level commander and the supervisor with its watchdog), fed by the
packets a client sends. The supervisor's tumble check reads the accelerometer, which the twin gets from the
plant (acc_body).

A vehicle whose state no model can fly on (NaN, or faster than the loop's 20 m/s limit) stops ticking and
says why; the others are not affected. Unlike `cfsim run`, a tilt past 90 deg does not stop it: a client can
flip a Crazyflie, and then the supervisor's tumble check stops the motors.
"""

from __future__ import annotations

import math
from typing import Any

from crazyflie_twin.commander import PRIORITY_CRTP

from harness.cosim.inprocess import InProcessBackend, make_models
from harness.cosim.loop import MAX_SPEED, divergence
from harness.cosim.recorder import DEFAULT_RECORD, OPTIONAL_RECORD, Recorder
from harness.cosim.setpoints import NULL_SETPOINT, Setpoint

from .tables import G

RECORD_INTERVAL_MS = 10  # cfsim run's default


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
        if self.controller.commander is None:
            raise ValueError(f"release {release!r} is not a firmware release: serve 2023.11 or 2026.08")
        self.controller.use_commander = True
        for name, value in (controller_params or {}).items():
            self.controller.set_param(name, value)
        self.release, self.preset, self.start = release, preset, start
        record = [*DEFAULT_RECORD, *[n for n in OPTIONAL_RECORD if hasattr(self.plant, n)]]
        self.record_columns = record
        self.backend = InProcessBackend(self.plant, self.controller, record, "m")
        self.recorder = recorder
        self.t_ms = 0  # the next tick's time
        self._started = False
        self.stopped = ""  # why the vehicle stopped ticking (divergence, model error), or ""
        self._v_prev = (self.plant.vx, self.plant.vy, self.plant.vz)

    # -- commands ------------------------------------------------------------------------------------------

    def fly_to(self, x: float, y: float, z: float, yaw_deg: float) -> None:
        """A position setpoint at CRTP priority now, as a generic-commander position packet sets it."""
        commander = self.controller.commander
        commander.set_setpoint(commander.position(x, y, z, yaw_deg), PRIORITY_CRTP, self.t_ms)

    def _flown_setpoint(self) -> Setpoint:
        """The recorded setpoint columns: the position and yaw fields of the setpoint the controller flew
        (yaw in rad; sp_active 0 for the null setpoint, every mode off)."""
        sp = self.controller._setpoint
        active = any(m != 0 for m in sp.mode)
        p = sp.position
        return Setpoint(active, float(p.x), float(p.y), float(p.z), math.radians(float(sp.attitude.yaw)))

    @property
    def target(self):
        """The setpoint the controller flew at the last tick (setpoint_t, firmware units)."""
        return self.controller._setpoint

    # -- time ----------------------------------------------------------------------------------------------

    def tick(self) -> None:
        t = self.t_ms
        self.t_ms = t + 1
        if self.stopped:
            return
        backend = self.backend
        try:
            if not self._started:  # the position-mode inputs are not read on the commander path
                backend.apply_setpoint(NULL_SETPOINT, t)
                self._started = True
            roll, pitch, vx, vy, vz = backend.read_plant(t)
            # a served vehicle may be told to flip (the supervisor then stops it): only a state no model can
            # fly on (NaN, or faster than any Crazyflie) stops it here
            if not (vx * vx + vy * vy + vz * vz <= MAX_SPEED * MAX_SPEED and roll == roll and pitch == pitch):
                cause = divergence(roll, pitch, vx, vy, vz)
                self.stopped = f"vehicle diverged at t = {t / 1000:.3f} s: {cause}"
                return
            backend.step_controller(t)
            if self.recorder is not None and t % RECORD_INTERVAL_MS == 0:
                backend.held.value = self._flown_setpoint()
                self.recorder.append((t / 1000.0, *backend.sample(t)))
            self._v_prev = (vx, vy, vz)
            backend.step_plant(t)
            c = self.controller
            c.acc_x, c.acc_y, c.acc_z = self.acc_body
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

    def supervisor_bits(self) -> int:
        """The supervisor's info bitfield (supervisor.info; crtp_supervisor.md's bits)."""
        return int(self.controller.supervisor.info_bitfield)
