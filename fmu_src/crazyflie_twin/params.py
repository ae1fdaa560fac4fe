"""The controller's tunable firmware parameters, named as the Crazyflie client shows them, and defaults.

Names follow the firmware's PARAM groups `pid_attitude`, `pid_rate` (attitude_pid_controller.c), `posCtlPid`
and `velCtlPid` (position_controller_pid.c). Default values are the CF2 platform defaults of docs/FIRMWARE.md
§4, §5 and §11, identical in 2023.11 and 2026.08; a profile's parameter_overrides (profiles.py) change a
release's defaults (the seed-simulink yaw-rate Ki). Values are given as the C literals (doubles); the twin
rounds them to the profile's number type, as the firmware stores a double macro in a float field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import controller_brescianini, controller_mellinger
from .platform_defaults import CF_MASS_2023, CF_MASS_2026
from .profiles import get_profile


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: float
    description: str
    is_uint16: bool = False


def _pid_group(
    group: str, axes: dict[str, tuple[float, float, float]], style: str, what: str
) -> list[ParamSpec]:
    out = []
    for axis, (kp, ki, kd) in axes.items():
        if style == "snake":
            names = (f"{axis}_kp", f"{axis}_ki", f"{axis}_kd", f"{axis}_kff")
        else:
            names = (
                f"{axis}Kp",
                f"{axis}Ki",
                f"{axis}Kd",
                f"{axis}K{'FF' if group == 'velCtlPid' else 'ff'}",
            )
        for n, value, role in zip(  # noqa: B905
            names, (kp, ki, kd, 0.0), ("proportional", "integral", "derivative", "feed-forward")
        ):
            out.append(ParamSpec(f"{group}.{n}", value, f"{role} gain of the {axis} {what} PID"))
    return out


_BASE: list[ParamSpec] = [
    *_pid_group(
        "pid_attitude",
        {"roll": (6.0, 3.0, 0.0), "pitch": (6.0, 3.0, 0.0), "yaw": (6.0, 1.0, 0.35)},
        "snake",
        "attitude (deg -> deg/s)",
    ),
    *_pid_group(
        "pid_rate",
        {"roll": (250.0, 500.0, 2.5), "pitch": (250.0, 500.0, 2.5), "yaw": (120.0, 16.7, 0.0)},
        "snake",
        "rate (deg/s -> PWM difference counts)",
    ),
    *_pid_group(
        "posCtlPid",
        {"x": (2.0, 0.0, 0.0), "y": (2.0, 0.0, 0.0), "z": (2.0, 0.5, 0.0)},
        "camel",
        "position (m -> m/s)",
    ),
    *_pid_group(
        "velCtlPid",
        {"vx": (25.0, 1.0, 0.0), "vy": (25.0, 1.0, 0.0), "vz": (25.0, 15.0, 0.0)},
        "camel",
        "velocity (m/s -> deg, or m/s -> thrust/1000)",
    ),
    ParamSpec("posCtlPid.thrustBase", 36000, "thrust at zero velocity-PID output, counts (uint16)", True),
    ParamSpec(
        "posCtlPid.thrustMin", 20000, "lowest thrust of the velocity controller, counts (uint16)", True
    ),
    ParamSpec("posCtlPid.rLimit", 20.0, "roll limit of the velocity controller, deg"),
    ParamSpec("posCtlPid.pLimit", 20.0, "pitch limit of the velocity controller, deg"),
    ParamSpec("posCtlPid.xVelMax", 1.0, "x velocity limit before the 1.1 overhead, m/s"),
    ParamSpec("posCtlPid.yVelMax", 1.0, "y velocity limit before the 1.1 overhead, m/s"),
    ParamSpec("posCtlPid.zVelMax", 1.0, "z velocity limit before the 1.1 overhead, m/s"),
]


def _controller_group(module, what: str) -> list[ParamSpec]:  # noqa: ANN001 - a controller module
    """A full-state controller's firmware parameters (ctrlMel, ctrlAtt) with the file's initialisers."""
    out = []
    for name, index in module.PARAMETERS.items():
        if name == "ctrlMel.mass":
            default = CF_MASS_2023  # the release's CF_MASS: 2026.08 overrides it in parameter_defaults
        else:
            default = module.DEFAULTS[index]
        out.append(ParamSpec(name, default, f"{what} {name.split('.')[1]}"))
    return out


# The Mellinger (ctrlMel) and Brescianini (ctrlAtt) gains: they act when stabilizer.controller selects them
_BASE += _controller_group(controller_mellinger, "Mellinger controller (controller_mellinger.c):")
_BASE += _controller_group(controller_brescianini, "Brescianini controller (controller_brescianini.c):")
# release-specific defaults of parameters that follow a build constant
_RELEASE_DEFAULTS = {"2026.08": {"ctrlMel.mass": CF_MASS_2026}}

PARAMETERS: dict[str, ParamSpec] = {p.name: p for p in _BASE}
PARAMETER_NAMES: tuple[str, ...] = tuple(PARAMETERS)


def _unit(spec: ParamSpec) -> str:
    field = spec.name.split(".")[1]
    if field in ("rLimit", "pLimit"):
        return "deg"
    if spec.name == "ctrlMel.mass":
        return "kg"
    if spec.name in ("ctrlAtt.tau_xy", "ctrlAtt.tau_z", "ctrlAtt.tau_rp"):  # time constants
        return "s"
    return "m/s" if field.endswith("VelMax") else "1"  # gains are in the firmware's mixed units


# FMI units of the Real parameters (the uint16 ones are Integers, which carry no unit in FMI 2.0)
PARAM_UNITS: dict[str, str] = {p.name: _unit(p) for p in _BASE if not p.is_uint16}


def parameter_defaults(release: str) -> dict[str, float]:
    """Every parameter name with its default for the release (or profile) name."""
    values = {p.name: p.default for p in _BASE}
    values.update(_RELEASE_DEFAULTS.get(release, {}))
    values.update(get_profile(release).parameter_overrides)
    return values


def check_parameters(params: dict[str, float]) -> None:
    """ValueError naming the first unknown or invalid parameter."""
    for name, value in params.items():
        spec = PARAMETERS.get(name)
        if spec is None:
            raise ValueError(f"unknown controller parameter {name!r}")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r} must be a number, got {value!r}") from None
        if not math.isfinite(v):
            raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
        if spec.is_uint16 and (v != int(v) or not 0 <= v <= 65535):
            raise ValueError(f"parameter {name!r} is a uint16: an integer in 0..65535, got {value!r}")
