"""Varied lanes for the batch tests, and the scalar reference run of one lane
(harness.cosim.inprocess.run_direct)."""

from __future__ import annotations

import math

import numpy as np

from harness.batch import RECORD_COLUMNS, LaneConfig
from harness.cosim.setpoints import NULL_SETPOINT, Setpoint, SetpointSchedule

RELEASES = ("2023.11", "2026.08", "seed-simulink")
# the twin's float internals, recorded beside the contract: the PWM's int casts would hide an ulp there
DIAGNOSTICS = (
    "att_sp_roll", "att_sp_pitch", "att_sp_yaw", "rate_sp_roll", "rate_sp_pitch", "rate_sp_yaw",
    "gyro_x", "gyro_y", "gyro_z", "actuator_thrust", "log_cmd_thrust", "u1", "u2", "u3", "u4",
)  # fmt: skip
PRESETS = ("paper-simulink", "paper-text", "paper-lag", "literature", "best")
# the presets with a motor lag, whose time constant and rotor inertia the lanes vary
LAGGED = ("paper-lag", "literature", "best")


def _schedule(rng: np.random.Generator, duration_ms: int, start_ms: int) -> SetpointSchedule:
    """Off until start_ms, then a hover and a few random steps (yaw near +-180 deg, to cross the wrap)."""
    times, values = [0], [NULL_SETPOINT]
    t = start_ms
    z = float(rng.uniform(0.3, 0.8))
    values_at = [Setpoint(True, 0.0, 0.0, z, 0.0)]
    for _ in range(3):
        values_at.append(
            Setpoint(
                True,
                float(rng.uniform(-0.5, 0.5)),
                float(rng.uniform(-0.5, 0.5)),
                float(rng.uniform(0.2, 1.0)),
                float(rng.choice([-1.0, 1.0]) * rng.uniform(2.9, math.pi)),
            )
        )
    step = max(1, (duration_ms - start_ms) // (len(values_at) + 1))
    for v in values_at:
        if t >= duration_ms:
            break
        if t == 0:
            times, values = [], []
        times.append(t)
        values.append(v)
        t += step
    if rng.random() < 0.3 and t < duration_ms:  # cut the motors mid-air: null setpoint, resets, a fall
        times.append(t)
        values.append(NULL_SETPOINT)
    return SetpointSchedule(tuple(times), tuple(values), "test lanes")


def varied_lanes(release: str, preset: str, n: int, duration_ms: int, seed: int) -> list[LaneConfig]:
    """n lanes with different masses, gains, start states and setpoints; lane 1 flips (diverges)."""
    rng = np.random.default_rng(seed)
    lanes = []
    for i in range(n):
        on_floor = i % 3 == 0
        plant = {
            "mass": 0.032 * float(rng.uniform(0.9, 1.1)),
            "ixx": 16.57171e-6 * float(rng.uniform(0.95, 1.05)),
            "z0": 0.0 if on_floor else float(rng.uniform(0.3, 0.7)),
            "yaw0": float(rng.uniform(-math.pi, math.pi)),
        }
        if preset in LAGGED:
            plant["tau_motor"] = 0.051 * float(rng.uniform(0.8, 1.2))
            if i % 4 == 1:
                plant["j_rotor"] = 0.0
        controller = {
            "pid_rate.roll_kp": 250.0 * float(rng.uniform(0.7, 1.3)),
            "pid_rate.pitch_kd": 2.5 * float(rng.uniform(0.5, 1.5)),
            "pid_attitude.yaw_kp": 6.0 * float(rng.uniform(0.7, 1.3)),
            "posCtlPid.zKp": 2.0 * float(rng.uniform(0.7, 1.3)),
            "velCtlPid.vxKp": 25.0 * float(rng.uniform(0.7, 1.3)),
            "posCtlPid.thrustBase": int(rng.integers(30000, 45000)),
        }
        if i == 1:  # a rate loop with the wrong sign: the vehicle flips and the lane must stop
            controller["pid_rate.roll_kp"] = -2500.0
        if i == 2:  # a thrust base that saturates the motors: the cap / clamp branch
            controller["posCtlPid.thrustBase"] = 65000
        start = 0 if not on_floor else int(rng.integers(20, 200))
        pwm_source = "pwm" if release == "seed-simulink" and i % 2 == 1 else "m"
        lanes.append(
            LaneConfig(
                _schedule(rng, duration_ms, start),
                duration_ms,
                preset,
                release,
                plant,
                controller,
                record=True,
                pwm_source=pwm_source,
                label=f"{release}/{preset}/{i}",
            )  # fmt: skip
        )
    return lanes


def scalar_run(config: LaneConfig):
    """The same lane through the scalar models and harness.cosim.inprocess.run_direct."""
    from crazyflie_plant.model import Plant
    from crazyflie_plant.params import params_for_preset
    from crazyflie_twin.stabilizer import Stabilizer

    from harness.cosim.inprocess import run_direct

    plant = Plant(params_for_preset(config.preset, **config.plant))
    ctrl = Stabilizer(release=config.release, propellers=config.propellers, params=config.controller)
    record = [*RECORD_COLUMNS[1:], *DIAGNOSTICS]
    return run_direct(
        plant, ctrl, config.setpoints, config.duration_ms, record=record, progress=False,
        pwm_source=config.pwm_source,
    )  # fmt: skip


def bit_differences(config: LaneConfig, batch, scalar) -> list[str]:
    """What differs between a batch lane and its scalar run (empty when every sample is bit-identical)."""
    out = []
    if list(scalar.columns) != list(batch.columns):
        return [f"columns differ: {scalar.columns} vs {batch.columns}"]
    scalar_status = "ok" if scalar.status == "ok" else scalar.status
    if batch.status != scalar_status:
        out.append(f"status {batch.status} vs scalar {scalar.status} ({scalar.message})")
    if batch.t_stop_s != scalar.t_end_s:
        out.append(f"stop time {batch.t_stop_s} vs scalar {scalar.t_end_s}")
    a, b = scalar.data, batch.data
    if a.shape != b.shape:
        out.append(f"{b.shape[0]} samples vs scalar {a.shape[0]}")
        n = min(a.shape[0], b.shape[0])
        a, b = a[:n], b[:n]
    diff = np.argwhere(a.view(np.uint64) != b.view(np.uint64))
    if diff.size:
        r, c = diff[0]
        cols = sorted({scalar.columns[j] for j in diff[:, 1]})
        out.append(
            f"first differing sample t = {a[r, 0]:.3f} s, {scalar.columns[c]}: {b[r, c]!r}"
            f" vs scalar {a[r, c]!r}; channels {cols}"
        )
    return [f"{config.label}: {m}" for m in out]
