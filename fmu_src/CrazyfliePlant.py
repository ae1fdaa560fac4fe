"""pythonfmu adapter of the Crazyflie 2.1 plant (FMI 2.0 co-simulation): tables of crazyflie_plant, forwarded.

Interface: crazyflie_plant/io.py (signals) and params.py (parameters); plumbing: fmi_glue.py, which the build
ships inside this FMU as crazyflie_plant_fmi_glue (a name of this FMU's own, PythonFMU #228).
"""

from __future__ import annotations

from typing import Any

import crazyflie_plant_fmi_glue as glue
from crazyflie_plant import PRESETS, Plant, params_for_preset
from crazyflie_plant.io import SIGNALS
from crazyflie_plant.params import DEFAULT_PRESET, FIELD_NAMES, FIELD_TYPES, PARAM_DOCS, PARAM_UNITS

_KIND = {float: "Real", bool: "Boolean", str: "String"}


class CrazyfliePlant(glue.Slave):
    """Vehicle half of the Crazyflie twin: inputs m1..m4 (PWM), outputs pose, rates, vbat, rotor speeds."""

    DESCRIPTION = "Crazyflie 2.1 plant: 6-DOF rigid body, rotors, battery, floor"
    MODEL_PACKAGE = "crazyflie_plant"
    SELECTORS = ("preset",)
    UNITS: dict[str, str] = glue.units_of(SIGNALS, PARAM_UNITS)
    # the PWM inputs are the firmware's uint16 motor ratios (io.py: counts 0..65535); FMI 3.0 declares them
    RANGES: dict[str, tuple[int, int]] = {name: (0, 65535) for name in ("m1", "m2", "m3", "m4")}

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        # "best", or "fitted" in an FMU built with `cfsim build --params` (the declared starts are then the
        # fitted values, and a start value written back selects the fitted preset, not the plain best)
        self.preset = DEFAULT_PRESET
        self.m1 = self.m2 = self.m3 = self.m4 = 0  # the PWM inputs, attributes of the adapter until do_step
        self._plant = Plant(params_for_preset(DEFAULT_PRESET))
        self.add(
            "preset",
            "parameter",
            "String",
            "plant preset: " + ", ".join(PRESETS) + " (docs/ARCHITECTURE.md, Plant presets)",
            variability="fixed",
            getter=lambda: self.preset,
            setter=self._set_preset,
        )
        self.add_signals(SIGNALS, {"input Integer": "discrete"}, outputs="_plant")
        self.add_parameters({name: _KIND[FIELD_TYPES[name]] for name in FIELD_NAMES}, PARAM_DOCS, "fixed")

    def _effective(self, name: str) -> Any:
        """After initialisation the model's value; before, set explicitly, else the selected preset's."""
        if self._initialised and not self._failed:
            return getattr(self._plant.params, name)
        explicit = self.explicit_preview()
        if name in explicit:
            return explicit[name]
        return getattr(PRESETS.get(self.preset, PRESETS[DEFAULT_PRESET]), name)

    def _set_param(self, name: str, value: Any) -> None:
        if not self.refused_after_init(name):
            self.remember(name, value, getattr(PRESETS[DEFAULT_PRESET], name))

    def _set_preset(self, value: str) -> None:
        if not self.refused_after_init("preset"):
            self.preset = str(value)

    def configure(self) -> None:
        overrides = {
            name: (float(v) if FIELD_TYPES[name] is float else v)
            for name, v in self.explicit_values().items()
        }
        self._plant = Plant(params_for_preset(self.preset, **overrides))

    def step(self, t: float, h: float) -> None:
        self._plant.set_pwm(self.m1, self.m2, self.m3, self.m4)
        self._plant.do_step(t, h)

    def save(self) -> dict[str, Any]:
        return {
            "preset": self.preset,
            "pwm": [self.m1, self.m2, self.m3, self.m4],
            "params": self._plant.params,
            "plant": self._plant.get_state(),
        }

    def restore(self, state: dict[str, Any]) -> None:
        plant = self._plant if self._plant.params == state["params"] else Plant(state["params"])
        plant.set_state(state["plant"])
        self._plant, self.preset = plant, state["preset"]
        self.m1, self.m2, self.m3, self.m4 = state["pwm"]
