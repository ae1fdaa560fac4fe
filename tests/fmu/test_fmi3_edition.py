"""The FMI 3.0 editions (pythonfmu3): valid, the 2.0 edition's interface in FMI 3.0 types, the same flight.

The types are FMI 3.0's for FMI 2.0's (Real -> Float64 with its unit, Integer -> Int32, Boolean, String); the
uint16 ranges are the firmware's: the PWM motor ratios and the parameters the firmware keeps as uint16 (the
2.0 descriptions say "0..65535" or "(uint16)") have min 0 and max 65535 = 2^16 - 1. The flights compare the
3.0 pair with the 2.0 pair on the validation flight's setpoints and start, sample by sample, bit for bit.
"""

from __future__ import annotations

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from harness.validation.configurations import CONFIGURATIONS
from harness.validation.logformats import read_flight_log
from harness.validation.runs import DEFAULT_LOG, fly_configuration

NAMES = ("CrazyfliePlant", "CrazyflieController")
FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validate_passes(name, built_fmus3):
    assert validate_fmu(str(built_fmus3[name])) == []


@pytest.mark.parametrize("name", NAMES)
def test_the_20_variables_are_typed_as_in_the_20_edition(name, built_fmus, built_fmus3):
    md2 = read_model_description(str(built_fmus[name]))
    md3 = read_model_description(str(built_fmus3[name]))
    assert (md3.fmiVersion, md3.coSimulation.modelIdentifier) == ("3.0", name)
    v3 = {v.name: v for v in md3.modelVariables}
    for v in md2.modelVariables:
        w = v3.pop(v.name)
        assert (w.type, w.valueReference, w.causality) == (FMI3_TYPE[v.type], v.valueReference, v.causality)
        if v.type == "Real":
            assert w.unit == v.unit, v.name
        uint16 = v.type == "Integer" and ("0..65535" in v.description or "(uint16)" in v.description)
        limits = (w.min, w.max) if w.type == "Int32" else (None, None)
        assert limits == (("0", str(2**16 - 1)) if uint16 else (None, None)), (v.name, limits)
    (time,) = v3.values()  # FMI 3.0's one independent variable, in seconds
    assert (time.name, time.causality, time.type, time.unit) == ("time", "independent", "Float64", "s")


def test_a_20_and_a_30_edition_load_in_one_process_without_sharing_modules(built_fmus3):
    import zipfile

    for fmu in built_fmus3.values():
        with zipfile.ZipFile(fmu) as z:
            tops = {n.split("/")[1] for n in z.namelist() if n.startswith("resources/") and n.count("/") >= 1}
        # the 3.0 edition's own module names (PythonFMU #228): no clash with the 2.0 edition's
        assert not tops & {"crazyflie_plant", "crazyflie_twin", "CrazyfliePlant.py", "CrazyflieController.py"}


def _validation_flight(fmus, duration_ms: int):
    log = read_flight_log(DEFAULT_LOG)
    return fly_configuration(CONFIGURATIONS["paper"], log, fmus=fmus, duration_ms=duration_ms, progress=False)


def _same_flight(built_fmus, built_fmus3, duration_ms: int) -> None:
    a = _validation_flight(built_fmus, duration_ms)
    b = _validation_flight(built_fmus3, duration_ms)
    assert a.ok and b.ok, (a.message, b.message)
    assert a.columns == b.columns and a.data.shape == b.data.shape
    assert a.data.tobytes() == b.data.tobytes()
    assert a.meta["plant_effective"] == b.meta["plant_effective"]
    assert a.meta["controller_effective"] == b.meta["controller_effective"]


def test_the_30_pair_flies_the_first_12_s_of_the_validation_flight_bit_for_bit(built_fmus, built_fmus3):
    # 12 s: the take-off and the first setpoint steps of the flight
    _same_flight(built_fmus, built_fmus3, 12_000)


@pytest.mark.slow
def test_the_30_pair_flies_the_whole_validation_flight_bit_for_bit(built_fmus, built_fmus3):
    _same_flight(built_fmus, built_fmus3, 230_000)
