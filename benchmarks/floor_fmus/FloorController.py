"""The FMI floor's controller: CrazyflieController.fmu's interface with no model behind it.

Its signals are the real controller's (crazyflie_twin/io.py, shipped in this FMU as floor_controller_io),
with the real adapter's types, causalities and variabilities, so the master drives it exactly as it drives
the real one. `do_step` does nothing and the outputs stay at their start values: what a run costs with this
FMU is the cost of the FMI plumbing alone (benchmarks/README.md).
"""

import floor_controller_fmi_glue as glue
from floor_controller_io import SIGNALS

_STARTS = {"sp_active": True, "z_sp": 0.5, "vbat": 4.2}


class FloorController(glue.AttributeAccess, glue.Slave):
    """A controller-shaped FMU that does no work."""

    DESCRIPTION = "FMI floor: the controller's interface, no model (benchmarks only)"
    UNITS: dict[str, str] = glue.units_of(SIGNALS)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._plans: dict = {}
        self.release = "2023.11"
        self.add("release", "parameter", "String", variability="fixed")
        for name, _causality, kind, _unit, _doc in SIGNALS:
            setattr(self, name, _STARTS.get(name, 0 if kind == "Integer" else 0.0))
        self.add_signals(
            SIGNALS,
            {"input Boolean": "discrete", "output Integer": "discrete", "output Real": "discrete"},
            outputs="",
        )

    def do_step(self, current_time: float, step_size: float) -> bool:
        return True
