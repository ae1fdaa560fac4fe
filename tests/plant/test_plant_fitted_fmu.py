"""A plant FMU built with `cfsim build --params`: its declared starts are the fitted values, and it applies
them by default, also when the importer writes every declared start value back (the start-value rule)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from fmpy import read_model_description

# isort: split
from crazyflie_plant import OUTPUT_NAMES, Plant, params_for_preset

FITTED = ("paper-lag", {"mass": 0.036, "k_aero_xy": 9.1785e-7, "drag_scale": 2.5, "torque_offset_z": 1e-4})


@pytest.fixture(scope="module")
def fitted_fmu(tmp_path_factory):
    from harness.build import FMUS, build_fmu

    source = next(s for s in FMUS if s.name == "CrazyfliePlant")
    return build_fmu(source, tmp_path_factory.mktemp("fitted"), FITTED)


def test_the_declared_start_values_are_the_fitted_ones(fitted_fmu):
    variables = {v.name: v for v in read_model_description(str(fitted_fmu)).modelVariables}
    assert variables["preset"].start == "fitted"
    for name, value in FITTED[1].items():
        assert float(variables[name].start) == value
    assert float(variables["tau_motor"].start) == params_for_preset("paper-lag").tau_motor


# Run in a fresh interpreter: a pythonfmu FMU imports its crazyflie_plant into the host process, and the
# one this test process has already imported (without fitted.py) would stand in for the FMU's own.
_WRITE_BACK = """
import json, sys
from fmpy import extract, instantiate_fmu, read_model_description
md = read_model_description(sys.argv[1])
fmu = instantiate_fmu(extract(sys.argv[1], sys.argv[2]), md, fmi_type="CoSimulation")
by_name = {v.name: v for v in md.modelVariables}
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
for v in md.modelVariables:  # an importer that writes every declared start value back
    if v.causality == "parameter" and v.name != "z0":
        setter = {"Real": fmu.setReal, "Boolean": fmu.setBoolean, "String": fmu.setString}[v.type]
        start = {"Real": float, "Boolean": lambda s: s in (True, "true"), "String": str}[v.type](v.start)
        setter([v.valueReference], [start])
fmu.setReal([by_name["z0"].valueReference], [0.5])
fmu.setInteger([by_name[m].valueReference for m in ("m1", "m2", "m3", "m4")], [52000, 50000, 53000, 51000])
fmu.exitInitializationMode()
for k in range(300):
    fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
print(json.dumps(fmu.getReal([by_name[n].valueReference for n in sys.argv[3].split(",")])))
"""


def test_a_master_writing_back_every_start_value_flies_the_fitted_plant(fitted_fmu, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-c", _WRITE_BACK, str(fitted_fmu), str(tmp_path / "x"), ",".join(OUTPUT_NAMES)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    plant = Plant(params_for_preset(FITTED[0], z0=0.5, **FITTED[1]))
    plant.set_pwm(52000, 50000, 53000, 51000)
    for k in range(300):
        plant.do_step(k * 1e-3, 1e-3)
    assert got == [getattr(plant, n) for n in OUTPUT_NAMES]
    # and the fitted values matter: the paper-lag plant without them is elsewhere
    plain = Plant(params_for_preset(FITTED[0], z0=0.5))
    plain.set_pwm(52000, 50000, 53000, 51000)
    for k in range(300):
        plain.do_step(k * 1e-3, 1e-3)
    assert plain.z != got[OUTPUT_NAMES.index("z")]
