"""The FMI floor's plant: CrazyfliePlant.fmu's interface with no model behind it.

Its signals are the real plant's (crazyflie_plant/io.py, shipped in this FMU as floor_plant_io), with the
real adapter's types, causalities and variabilities, so the master drives it exactly as it drives the real
one. `do_step` does nothing and the outputs stay at their start values (at rest at 0.5 m): what a run costs
with this FMU is the cost of the FMI plumbing alone (benchmarks/README.md).
"""

import floor_plant_fmi_glue as glue
from floor_plant_io import SIGNALS

_STARTS = {"z": 0.5, "qw": 1.0, "vbat": 4.2}
# The initial-pose parameters, which the validation configurations set (harness.validation.INITIAL_POSE).
_PARAMETERS = {"x0": "m", "y0": "m", "z0": "m", "yaw0": "rad"}


class FloorPlant(glue.AttributeAccess, glue.Slave):
    """A plant-shaped FMU that does no work."""

    DESCRIPTION = "FMI floor: the plant's interface, no model (benchmarks only)"
    UNITS: dict[str, str] = glue.units_of(SIGNALS, _PARAMETERS)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._plans: dict = {}
        self.preset = "best"
        self.add("preset", "parameter", "String", variability="fixed")
        for name in _PARAMETERS:
            setattr(self, name, 0.0)
            self.add(name, "parameter", "Real", variability="fixed")
        for name, _causality, kind, _unit, _doc in SIGNALS:
            setattr(self, name, _STARTS.get(name, 0 if kind == "Integer" else 0.0))
        self.add_signals(SIGNALS, {"input Integer": "discrete"}, outputs="")

    def do_step(self, current_time: float, step_size: float) -> bool:
        return True
