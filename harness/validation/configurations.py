"""The validation configurations: each a controller release and a plant preset (docs/ARCHITECTURE.md "Plant
presets").

- paper: seed-simulink + paper-simulink, the model state that printed Table 3 (docs/SEED_MODEL.md §7);
- firmware-2023.11: the release that most likely flew (harness/data/README.md) + paper-text (the paper's
  text);
- firmware-2026.08: the current release + paper-text;
- literature: 2023.11 + literature (rotor and parasitic drag, Bitcraze's cubic thrust map and
  thrust-to-torque ratio, the identified motor lag with the rotor inertia it implies; nothing fitted to a
  flight);
- best: 2023.11 + best (literature plus the drag scale and motor lag `cfsim identify` fitted on the first
  half of this flight and the torque offsets of the log's hover PWM; crazyflie_plant/README.md, "Identified
  parameters", gives the cross-validated figures);
- paper-lag: 2023.11 + the previous best plant (paper plant + identified 51 ms lag and its rotor inertia);
- mellinger, brescianini (and -2026.08): the best plant flown by the firmware's other controllers
  (stabilizer.controller 2 and 4) with their default gains, never tuned to this flight.

The paper's initial pose is here too: the plant starts at (0, 0, 0.5) m, level and at rest (the `paper` start
protocol; the others are in harness.validation.start and replace it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

INITIAL_POSE = {"x0": 0.0, "y0": 0.0, "z0": 0.5}


@dataclass(frozen=True)
class Configuration:
    name: str
    release: str
    preset: str
    description: str
    plant_overrides: dict[str, Any] = field(default_factory=dict)
    controller: int | None = None  # stabilizer.controller (None: the release's default, the PID)

    def controller_params(self) -> dict[str, Any]:
        """The controller FMU's parameters of this configuration."""
        chosen = {} if self.controller is None else {"controller": self.controller}
        return {"release": self.release, **chosen}

    def plant_params(self, start: dict[str, Any] | None = None) -> dict[str, Any]:
        """The plant's parameters: preset, the start protocol's initial state (default: the paper's pose)
        and this configuration's overrides."""
        return {"preset": self.preset, **(INITIAL_POSE if start is None else start), **self.plant_overrides}


CONFIGURATIONS: dict[str, Configuration] = {
    c.name: c
    for c in (
        Configuration(
            "paper",
            "seed-simulink",
            "paper-simulink",
            "the paper's Simulink model as it printed Table 3: double-exponential battery, V/3.7, "
            "no motor dynamics",
        ),
        Configuration(
            "firmware-2023.11",
            "2023.11",
            "paper-text",
            "the release that most likely flew, paper's text plant",
        ),
        Configuration(
            "firmware-2026.08", "2026.08", "paper-text", "the current firmware release, paper's text plant"
        ),
        Configuration(
            "literature",
            "2023.11",
            "literature",
            "2023.11 firmware, literature plant: Förster rotor drag, body drag, Bitcraze cubic thrust map "
            "and thrust-to-torque ratio, 51 ms rotor lag with its rotor inertia; nothing fitted to a flight",
        ),
        Configuration(
            "best",
            "2023.11",
            "best",
            "2023.11 firmware, best plant: literature + rotor-drag scale (2.57) and rotor lag (71.2 ms) "
            "fitted by cfsim identify on the paper's 230 s flight (time-split cross-validated)",
        ),
        # paper-lag: the identified 51 ms rotor lag and the rotor inertia it implies on the paper's plant
        # (crazyflie_plant.params, rotor_inertia_from_lag). Without that inertia's reaction torque the
        # lagged plant flips under the 2023.11 controller at the 130 s x+y+z step
        # (docs/investigations/best_motor_lag.md); that finding stays runnable (paper-lag-no-rotor-inertia).
        Configuration(
            "paper-lag",
            "2023.11",
            "paper-lag",
            "the previous best: paper plant with the identified 51 ms rotor lag and its rotor inertia",
        ),
        Configuration(
            "paper-lag-no-rotor-inertia",
            "2023.11",
            "paper-lag",
            "paper-lag without the rotor inertia's reaction torque (diverges at 130 s)",
            {"j_rotor": 0.0},
        ),
        *(
            Configuration(
                f"{name}{suffix}",
                release,
                "best",
                f"{release} firmware's {title} controller (stabilizer.controller = {number}, default gains), "
                "best plant",
                controller=number,
            )
            for name, title, number in (("mellinger", "Mellinger", 2), ("brescianini", "Brescianini", 4))
            for release, suffix in (("2023.11", ""), ("2026.08", "-2026.08"))
        ),
    )
}
# Run by `cfsim validate` without --config; the others are selected by name.
DEFAULT_CONFIGURATIONS = ("paper", "firmware-2023.11", "firmware-2026.08", "literature", "best")


PARAMS_CONFIGURATION = "params"


def add_params_configuration(path: str, fitted: dict[str, Any]) -> str:
    """Register the configuration of a params.json (`cfsim validate --params`) and return its name."""
    values = dict(fitted["values"])
    prov = fitted.get("provenance") or {}
    shown = ", ".join(f"{k} = {_short(v)}" for k, v in values.items())
    if prov.get("tool") == "cfsim identify" and prov.get("logs"):
        logs = ", ".join(Path(str(p)).name for p in prov["logs"])
        origin = f"fitted by cfsim identify on {logs}"
    else:
        origin = f"values from {Path(path).name}"
    CONFIGURATIONS[PARAMS_CONFIGURATION] = Configuration(
        PARAMS_CONFIGURATION,
        fitted.get("release") or "2023.11",
        fitted["preset"],
        f"{fitted['preset']} plant with {shown} ({origin})",
        values,
    )
    return PARAMS_CONFIGURATION


def _short(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def plant_differences(config: Configuration, start: dict[str, Any] | None = None) -> dict[str, Any]:
    """A configuration's plant parameters that differ from the FMU's defaults (preset 'best', at origin)."""
    params = config.plant_params(start)
    out: dict[str, Any] = {"preset": params.pop("preset")}
    try:
        from crazyflie_plant.params import FIELD_NAMES, params_for_preset
    except ImportError:
        return {**out, **params}
    default = params_for_preset("best")
    chosen = params_for_preset(config.preset, **params)
    for name in FIELD_NAMES:
        if getattr(chosen, name) != getattr(default, name):
            out[name] = getattr(chosen, name)
    return out
