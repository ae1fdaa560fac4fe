"""The adapters' batched get/set (fmi_glue.Slave: one attrgetter or __dict__.update per FMI call) read and
write what the variables' own getters and setters do, one value at a time (FMI 2.0: a getReal of n
references returns the n values a getReal of each would).

Lists of signals of one object take the batched path; single references and lists mixing signals with
parameters take the per-variable path, so comparing the two pins the batched one.
"""

from __future__ import annotations

import math

import pytest
from fmpy import extract, instantiate_fmu, read_model_description

GETTERS = {"Real": "getReal", "Integer": "getInteger", "Boolean": "getBoolean"}
SETTERS = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean"}
INPUTS = {
    "plant": {"m1": 41000, "m2": 39000, "m3": 42000, "m4": 40000},
    "controller": {"z": 0.45, "vz": -0.02, "roll": 0.01, "pitch": -0.0, "p": 0.3, "vbat": 3.9, "z_sp": 0.5},
}


@pytest.fixture(params=["plant", "controller"])
def flown(request, plant_fmu, controller_fmu):
    """An initialised instance after 50 steps of 1 ms with inputs set in one batched call per type."""
    fmu = plant_fmu if request.param == "plant" else controller_fmu
    md = read_model_description(str(fmu))
    inst = instantiate_fmu(extract(str(fmu)), md, fmi_type="CoSimulation")
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    by_name = {v.name: v for v in md.modelVariables}
    inputs = INPUTS[request.param]
    for kind in ("Real", "Integer"):
        names = [n for n in inputs if by_name[n].type == kind]
        if names:
            refs = [by_name[n].valueReference for n in names]
            getattr(inst, SETTERS[kind])(refs, [inputs[n] for n in names])
    for k in range(50):
        inst.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
    yield inst, md, inputs
    inst.terminate()
    inst.freeInstance()


def _same(a, b) -> bool:
    if isinstance(a, float):
        return math.copysign(1.0, a) == math.copysign(1.0, b) and (a == b or (a != a and b != b))
    return a == b


def test_batched_reads_equal_single_reads(flown) -> None:
    inst, md, _ = flown
    for kind, getter in GETTERS.items():
        variables = [v for v in md.modelVariables if v.type == kind]
        get = getattr(inst, getter)
        single = [get([v.valueReference])[0] for v in variables]
        signals = [v for v in variables if v.causality in ("input", "output")]
        for subset in (variables, signals, signals[::-1], [v for v in variables if v.causality == "output"]):
            batched = get([v.valueReference for v in subset])
            expected = [single[variables.index(v)] for v in subset]
            assert len(batched) == len(expected)
            assert all(_same(a, b) for a, b in zip(batched, expected, strict=True)), (kind, subset[0].name)


def test_batched_writes_reach_each_input(flown) -> None:
    inst, md, inputs = flown
    by_name = {v.name: v for v in md.modelVariables}
    for name, value in inputs.items():
        var = by_name[name]
        got = getattr(inst, GETTERS[var.type])([var.valueReference])[0]
        assert _same(got, value), name
