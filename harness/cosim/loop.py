"""The tick schedule of the closed loop, written once; the FMI master and the in-process path are backends.

Loop order, from docs/ARCHITECTURE.md ("The master and the main job") and docs/FIRMWARE.md §1: the loop ticks
at 1 ms,
the stabilizer period, with time an integer count of milliseconds. At each tick t:

1. the setpoint held at t (zero-order hold, SetpointSchedule.at) is applied to the controller when it
   changes, and always at t = 0 (without a setpoint there the controller must get the null setpoint, not its
   own start values, which fly to 0.5 m);
2. the controller reads the plant's outputs at t and steps over [t, t+h_c); a state beyond any Crazyflie's
   (or NaN) ends the run as diverged;
3. a sample is recorded when t is a multiple of the record interval: plant outputs at t (before the plant
   steps from t) and the controller outputs computed from them, i.e. the PWM in force over [t, t+1 ms),
   which is what the firmware's motor.m1..m4 log shows at t;
4. the controller's PWM drives the plant, which steps over [t, t+h_p).

Each model steps only at multiples of its own communication step (default 1 ms). The run ends with a sample
at t = T: the controller steps once more at T (so its PWM at T is known) and the plant is not stepped past T.
A run may start before t = 0 (start_ms < 0, a pre-roll such as the trimmed start protocol of validation):
the ticks from start_ms on are the same, and samples are recorded from t = 0 only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

from harness.cosim.interrupt import FLAG as STOP_FLAG
from harness.cosim.interrupt import IN_LOOP
from harness.cosim.progress import Progress
from harness.cosim.recorder import Recorder
from harness.cosim.setpoints import Setpoint, SetpointSchedule

# Divergence limits: no Crazyflie flies upside down under the stock PID (tilt is clamped to 20 deg,
# docs/FIRMWARE.md §4), and none is faster than 20 m/s (the stock PID limits speed to 1.1 m/s).
MAX_TILT_RAD = math.pi / 2
MAX_SPEED = 20.0  # m/s


class Backend(Protocol):
    """The two models as one loop sees them; each call moves values or time, nothing else."""

    # Exceptions that stop a run cleanly (an FMU's error status, a model that raised).
    stop_errors: tuple[type[BaseException], ...]

    def apply_setpoint(self, setpoint: Setpoint, t_ms: int) -> None: ...

    def read_plant(self, t_ms: int) -> tuple[float, float, float, float, float]:
        """Move the plant's outputs at t to the controller; return (roll, pitch, vx, vy, vz) for the check."""
        ...

    def step_controller(self, t_ms: int) -> None: ...

    def sample(self, t_ms: int) -> tuple[float, ...]:
        """The recorded columns (after t_s) at t."""
        ...

    def step_plant(self, t_ms: int) -> None:
        """Move the controller's PWM to the plant and step it over [t, t+h_p)."""
        ...

    def stop_message(self, exc: BaseException, t_ms: int) -> tuple[str, str]:
        """(status, message) for one of stop_errors."""
        ...


def fly(
    backend: Backend,
    setpoints: SetpointSchedule,
    duration_ms: int,
    recorder: Recorder,
    *,
    record_interval_ms: int = 10,
    controller_step_ms: int = 1,
    plant_step_ms: int = 1,
    progress: bool | None = None,
    label: str = "",
    on_progress: Callable[[int], None] | None = None,
    start_ms: int = 0,
) -> tuple[str, str, int]:
    """Run the tick schedule from start_ms (<= 0) to duration_ms; return (status, message, last tick)."""
    if start_ms > 0:
        raise ValueError(f"a run starts at t <= 0, not at {start_ms} ms")
    held_at = setpoints.at
    apply, read, sample = backend.apply_setpoint, backend.read_plant, backend.sample
    step_c, step_p, append = backend.step_controller, backend.step_plant, recorder.append
    c_step, p_step, interval = controller_step_ms, plant_step_ms, record_interval_ms
    tilt_max, speed2_max = MAX_TILT_RAD, MAX_SPEED * MAX_SPEED
    meter = Progress(duration_ms, label, progress)
    held: Setpoint | None = None
    stop = STOP_FLAG
    t_ms = start_ms
    was_in_loop, IN_LOOP[0] = IN_LOOP[0], True
    try:
        for t_ms in range(start_ms, duration_ms + 1):
            if stop[0]:  # a SIGINT/SIGTERM under harness.cosim.interrupt.stop_requests, seen between ticks
                return "interrupted", f"interrupted at t = {t_ms / 1000:.3f} s", t_ms
            sp = held_at(t_ms)
            if sp is not held:
                apply(sp, t_ms)
                held = sp
            ctrl_tick = t_ms % c_step == 0
            record_tick = t_ms % interval == 0 and t_ms >= 0
            if ctrl_tick or record_tick:
                roll, pitch, vx, vy, vz = read(t_ms)
                # NaN fails every comparison, so a NaN state is caught here as well
                if not (
                    -tilt_max <= roll <= tilt_max
                    and -tilt_max < pitch < tilt_max
                    and vx * vx + vy * vy + vz * vz <= speed2_max
                ):
                    if record_tick:
                        append((t_ms / 1000.0, *sample(t_ms)))
                    cause = divergence(roll, pitch, vx, vy, vz)
                    return "diverged", f"vehicle diverged at t = {t_ms / 1000:.3f} s: {cause}", t_ms
            if ctrl_tick:
                step_c(t_ms)
            if record_tick:
                append((t_ms / 1000.0, *sample(t_ms)))
            if t_ms == duration_ms:
                break
            if t_ms % p_step == 0:
                step_p(t_ms)
            if t_ms % 1000 == 0 and t_ms >= 0:
                meter.update(t_ms)
                if on_progress is not None:
                    on_progress(t_ms)
    except backend.stop_errors as exc:
        status, message = backend.stop_message(exc, t_ms)
        return status, message, t_ms
    except KeyboardInterrupt:
        return "interrupted", f"interrupted by the user at t = {t_ms / 1000:.3f} s", t_ms
    finally:
        IN_LOOP[0] = was_in_loop
        meter.done()
    return "ok", "", t_ms


def divergence(roll: float, pitch: float, vx: float, vy: float, vz: float) -> str:
    """Why the vehicle state is beyond any Crazyflie's (called once the fast check in the loop failed)."""
    if math.isnan(roll) or math.isnan(pitch):
        return "attitude is NaN"
    if not (abs(roll) <= MAX_TILT_RAD and abs(pitch) < MAX_TILT_RAD):
        return (
            f"attitude past 90 deg (roll {math.degrees(roll):.1f} deg, pitch {math.degrees(pitch):.1f} deg)"
        )
    speed2 = vx * vx + vy * vy + vz * vz
    if math.isnan(speed2):
        return "velocity is NaN"
    return f"speed {math.sqrt(speed2):.1f} m/s exceeds {MAX_SPEED:g} m/s"
