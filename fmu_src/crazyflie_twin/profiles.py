"""Release profiles: the few behaviours that differ between the firmware releases and the paper's model.

One code path runs every profile; this module is the one place where they differ (docs/ARCHITECTURE.md
"Release
differences are data, not forks"). Facts: docs/FIRMWARE.md §12 and §14 (2023.11 vs 2026.08),
docs/SEED_MODEL.md
§2, §4, §7 (seed-simulink).

`seed-simulink` is NOT the firmware. It is the controller of the paper's Simulink model (lukejrichardson/
CrazyflieSimulation at commit c47055b) with its documented quirks, kept so that the paper's Table 3 can be
reproduced: double arithmetic, floor-rounding int16 casts, integrator limits applied after the integrator, no
firmware resets, zero-offset sample phases, the 116 Hz "gyro" block whose DC gain is 0.349 and the 60 g
battery law without the firmware's cap. Use 2023.11 or 2026.08 to simulate a Crazyflie.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Profile:
    name: str
    num: type  # number type of every controller variable: np.float32 (firmware) or float (Simulink double)
    glibc: bool  # True: glibc tanf/sinf/cosf/cbrtf through ctypes; False: math's double functions
    d_on_measurement: bool  # pid.c D term: -(m - prev)/dt (2024.10+, seed) or (e - prev)/dt (<= 2023.11)
    integral_limit_on_state: bool  # firmware clamps integ; the seed saturates the integrator's output
    resets: str  # what a zero-thrust tick resets: "2023.11", "2026.08" (controllerPidReinitialize) or "none"
    mode_change_reset: bool  # 2026.08 reinitialises when any setpoint mode changes (first tick included)
    phase_offset: int  # gates use (step - offset): 0 for the firmware (n % 2), 1 for the seed ((n - 1) % 2)
    cast_floor: bool  # int16 casts: floor and saturate to [-32768, 32767] (seed) or truncate to +-32767
    gyro_filter: str  # "lpf2p" (80 Hz Butterworth at 1 kHz) or "seed116" (the paper's 116 Hz block)
    position_d_filters: bool  # lpf2p 100/20 on the position/velocity D terms (firmware) or none (seed)
    battery_law: (
        str  # "cubic" (2025.09+), "quadratic" (<= 2025.02) or "seed" (quadratic in double, saturated)
    )
    vbat_lpf: bool  # 2026.08 low-passes the supply voltage, starting at 4.2 V
    seed_motor_path: bool  # seed: mixer in double at attitude hits, saturation [0, 65535], no cap
    vz_output_limit: float  # (65535 div 2) / 1000 in the firmware; 65535 / 2 / 1000 in the seed
    # roll/pitch in rate mode: 2023.11 resets that axis's attitude PID on every attitude tick
    # (docs/FIRMWARE.md §14); 2026.08 and the seed only override the rate setpoint
    velocity_mode_resets_attitude_pid: bool
    # defaults that differ from params.py's platform defaults, as (parameter name, value) pairs
    parameter_overrides: tuple[tuple[str, float], ...] = ()


PROFILES: dict[str, Profile] = {
    "2023.11": Profile(
        name="2023.11",
        num=np.float32,
        glibc=True,
        d_on_measurement=False,
        integral_limit_on_state=True,
        resets="2023.11",
        mode_change_reset=False,
        phase_offset=0,
        cast_floor=False,
        gyro_filter="lpf2p",
        position_d_filters=True,
        battery_law="quadratic",
        vbat_lpf=False,
        seed_motor_path=False,
        vz_output_limit=32767 / 1000,
        velocity_mode_resets_attitude_pid=True,
    ),
    "2026.08": Profile(
        name="2026.08",
        num=np.float32,
        glibc=True,
        d_on_measurement=True,
        integral_limit_on_state=True,
        resets="2026.08",
        mode_change_reset=True,
        phase_offset=0,
        cast_floor=False,
        gyro_filter="lpf2p",
        position_d_filters=True,
        battery_law="cubic",
        vbat_lpf=True,
        seed_motor_path=False,
        vz_output_limit=32767 / 1000,
        velocity_mode_resets_attitude_pid=False,
    ),
    "seed-simulink": Profile(
        name="seed-simulink",
        num=float,
        glibc=False,
        d_on_measurement=True,
        integral_limit_on_state=False,
        resets="none",
        mode_change_reset=False,
        phase_offset=1,
        cast_floor=True,
        gyro_filter="seed116",
        position_d_filters=False,
        battery_law="seed",
        vbat_lpf=False,
        seed_motor_path=True,
        vz_output_limit=65535 / 2 / 1000,
        velocity_mode_resets_attitude_pid=False,
        parameter_overrides=(("pid_rate.yaw_ki", 16.67),),  # the model's yaw-rate Ki (docs/SEED_MODEL.md §2)
    ),
}

DEFAULT_RELEASE = "2026.08"

# Thrust-curve coefficients of platform_defaults_cf2.h (docs/FIRMWARE.md §9): c0..c3, THRUST_MIN, THRUST_MAX.
PROPELLERS: dict[str, tuple[float, float, float, float, float, float]] = {
    "2.1+": (
        -0.02476537915958403,
        0.06523793527519485,
        -0.026792504967750107,
        0.006776789303971145,
        0.012817578393224994,
        0.12,
    ),
    "legacy": (
        -0.014830744918356092,
        0.04724465241828281,
        -0.01847364358025878,
        0.005960923942142,
        0.012817578393224994,
        0.12,
    ),
    "thrust-upgrade": (
        0.006728127583707208,
        0.01011557616217668,
        0.010263198062061085,
        0.0028358638322392503,
        0.01922636758983749,
        0.18,
    ),
}

DEFAULT_PROPELLERS = "2.1+"


def get_profile(release: str) -> Profile:
    if release not in PROFILES:
        raise ValueError(f"unknown release {release!r}; known releases: {', '.join(PROFILES)}")
    return PROFILES[release]


def check_propellers(propellers: str) -> None:
    if propellers not in PROPELLERS:
        raise ValueError(f"unknown propeller set {propellers!r}; known sets: {', '.join(PROPELLERS)}")
