"""pythonfmu adapter of the Crazyflie 2.1 firmware twin (FMI 2.0 co-simulation): tables of crazyflie_twin,
forwarded. Interface: crazyflie_twin/io.py (signals) and params.py (firmware parameters); behaviour:
docs/FIRMWARE.md; plumbing: fmi_glue.py, shipped inside this FMU as crazyflie_twin_fmi_glue (PythonFMU #228).
"""

from __future__ import annotations

import importlib
import math
from operator import attrgetter
from typing import Any

import crazyflie_twin_fmi_glue as glue
from crazyflie_twin import PARAMETERS, PROFILES, PROPELLERS, Stabilizer, parameter_defaults
from crazyflie_twin.controller_types import ControllerChoiceError, controller_table
from crazyflie_twin.io import INPUT_NAMES, SIGNALS
from crazyflie_twin.params import PARAM_UNITS
from crazyflie_twin.profiles import DEFAULT_PROPELLERS, DEFAULT_RELEASE, check_propellers, get_profile

_REAL_INPUTS = tuple(row[0] for row in SIGNALS if row[1] == "input" and row[2] == "Real")
_read_real_inputs = attrgetter(*_REAL_INPUTS)


def _default_controller(package: str) -> int:
    """stabilizer.controller's start: the PID, or the controller an FMU was built with (the module
    <package>_controller_default beside this script, written by the build for cfsim check
    --stabilizer-controller; the package is the FMU's model package, renamed in the FMI 3.0 edition)."""
    try:
        module = importlib.import_module(f"{package}_controller_default")
    except ImportError:
        return 1
    return int(module.CONTROLLER)


def _controller_doc() -> str:
    """The `controller` parameter's description: each release's numbering, and what the twin refuses."""
    parts = []
    for release in ("2023.11", "2026.08"):
        table = controller_table(release)
        names = ", ".join(f"{e.number} {'auto (PID)' if e.number == 0 else e.name}" for e in table)
        parts.append(f"{release}: {names}")
    releases = ("2023.11", "2026.08")
    refused = sorted({e.name for r in releases for e in controller_table(r) if not e.implemented})
    return (
        "stabilizer.controller, the firmware's controller selection by controller.h's number ("
        + "; ".join(parts)
        + f"). The twin runs PID, Mellinger and Brescianini; {' and '.join(refused)} have no firmware-made "
        "vectors and are refused with an error. Tunable: a change takes effect at the next tick "
        "(controllerInit), as on the aircraft; seed-simulink runs the PID only"
    )


class CrazyflieController(glue.Slave):
    """Controller half of the Crazyflie twin: the stock PID stabilizer from raw gyro to motor PWM."""

    DESCRIPTION = (
        "Crazyflie 2.1 stabilizer (firmware 2023.11 or 2026.08, float32-exact) with the firmware's PID, "
        "Mellinger or Brescianini controller (parameter controller; INDI and Lee are not in the twin), or "
        "the paper's Simulink controller (seed-simulink, not the firmware)"
    )
    MODEL_PACKAGE = "crazyflie_twin"
    SELECTORS = ("release", "propellers")
    UNITS: dict[str, str] = glue.units_of(SIGNALS, PARAM_UNITS)
    # uint16 values (the firmware's motor ratios and its uint16 parameters); FMI 3.0 declares the range
    RANGES: dict[str, tuple[int, int]] = {
        **{name: (0, 65535) for name in ("m1", "m2", "m3", "m4")},
        **{name: (0, 65535) for name, spec in PARAMETERS.items() if spec.is_uint16},
    }

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.release = DEFAULT_RELEASE
        self.propellers = DEFAULT_PROPELLERS
        self._twin = Stabilizer()
        self._controller_choice = _default_controller(self.MODEL_PACKAGE)  # stabilizer.controller at boot
        release_doc = "firmware release profile: " + ", ".join(PROFILES)
        release_doc += " (seed-simulink is the paper's Simulink model, not the firmware); gains default to it"
        prop_doc = "propeller coefficients of the 2026.08 battery compensation: " + ", ".join(PROPELLERS)
        for name, doc in (("release", release_doc), ("propellers", prop_doc)):
            self.add(
                name,
                "parameter",
                "String",
                doc,
                variability="fixed",
                getter=lambda name=name: getattr(self, name),
                setter=lambda v, name=name: self.refused_after_init(name) or setattr(self, name, str(v)),
            )
        self.add(
            "controller",
            "parameter",
            "Integer",
            _controller_doc(),
            variability="tunable",
            getter=self._get_controller,
            setter=self._set_controller,
        )
        self.add_signals(
            SIGNALS,
            {"input Boolean": "discrete", "output Integer": "discrete", "output Real": "discrete"},
            outputs="_twin",
            inputs="_twin",
        )
        self.add_parameters(
            {name: "Integer" if spec.is_uint16 else "Real" for name, spec in PARAMETERS.items()},
            {name: f"firmware parameter {name}: {spec.description}" for name, spec in PARAMETERS.items()},
            "tunable",
        )
        self._param_kinds["controller"] = "Integer"  # `overrides` may name it too (configure takes it out)

    def _effective(self, name: str) -> float:
        if self._initialised and not self._failed:
            return self._twin.params[name]
        explicit = self.explicit_preview()
        if name in explicit:
            return explicit[name]
        try:
            return parameter_defaults(self.release)[name]
        except ValueError:
            return PARAMETERS[name].default

    def _set_param(self, name: str, value: Any) -> None:
        """Before initialisation: kept for configure(). After: applied at once (tunable)."""
        if self._initialised and not self._failed:
            try:
                self._twin.set_param(name, float(value))
            except ValueError as err:
                self.log(f"CrazyflieController: {err}", glue.Fmi2Status.error)
                return
        self.remember(name, float(value), PARAMETERS[name].default)

    def _get_controller(self) -> int:
        if self._initialised and not self._failed:
            return self._twin.controller
        return self._controller_choice

    def _set_controller(self, value: Any) -> None:
        """Before initialisation: kept for configure() (checked there). After: stabilizer.controller at run
        time; a controller the twin does not run is refused through the logger and the running one stays."""
        if self._initialised and not self._failed:
            try:
                self._twin.set_param("stabilizer.controller", int(value))
            except ControllerChoiceError as err:
                self.log(f"CrazyflieController: {err}", glue.Fmi2Status.error)
            return
        self._controller_choice = int(value)

    def configure(self) -> None:
        values = self.explicit_values()
        if "controller" in values:
            self._controller_choice = int(values.pop("controller"))
        explicit = {name: float(v) for name, v in values.items()}
        get_profile(self.release)
        check_propellers(self.propellers)
        twin = Stabilizer(self.release, self.propellers, explicit, controller=self._controller_choice)
        for name in INPUT_NAMES:
            setattr(twin, name, getattr(self._twin, name))
        self._twin = twin

    def step(self, t: float, h: float) -> None:
        twin = self._twin
        values = _read_real_inputs(twin)
        if not all(map(math.isfinite, values)):  # one C-level pass per tick; the loop only names the culprit
            for name, value in zip(_REAL_INPUTS, values, strict=True):
                if not math.isfinite(value):
                    raise ValueError(f"input {name} is not finite ({value!r})")
        twin.do_step(t, h)

    def save(self) -> dict[str, Any]:
        twin = self._twin
        return {"release": self.release, "propellers": self.propellers, "twin": twin.get_state()}

    def restore(self, state: dict[str, Any]) -> None:
        twin_state = state["twin"]
        twin = self._twin
        if (twin.release, twin.propellers) != (twin_state["release"], twin_state["propellers"]):
            twin = Stabilizer(twin_state["release"], twin_state["propellers"])
        twin.set_state(twin_state)
        self._twin, self.release, self.propellers = twin, state["release"], state["propellers"]
