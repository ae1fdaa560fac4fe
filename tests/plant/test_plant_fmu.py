"""The built CrazyfliePlant.fmu: validator-clean, runs in fmpy, equals the plain Python model bit for bit."""

from __future__ import annotations

import shutil

import pytest
from fmpy import extract, instantiate_fmu, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from plant_support import REPO  # noqa: F401  (import path for crazyflie_plant)

# plant_support puts fmu_src on sys.path in a plain checkout, so it comes first
# isort: split
from crazyflie_plant import OUTPUT_NAMES, Plant, params_for_preset

SCHEDULE = [(0.0, (0, 0, 0, 0)), (0.05, (60000, 60000, 60000, 60000)), (0.3, (52000, 50000, 53000, 51000))]


def _pwm_at(t: float) -> tuple[int, int, int, int]:
    pwm = SCHEDULE[0][1]
    for start, value in SCHEDULE:
        if t >= start - 1e-12:
            pwm = value
    return pwm


@pytest.fixture(scope="module")
def plant_unzipped(plant_fmu):
    directory = extract(str(plant_fmu))
    yield directory
    shutil.rmtree(directory, ignore_errors=True)


class _Instance:
    """A raw fmpy instance with variables by name (reals, integers, strings, booleans)."""

    def __init__(self, fmu_path, unzipped) -> None:
        self.md = read_model_description(str(fmu_path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []

        def logger(_env, _instance, _status, _category, message) -> None:
            self.messages.append(message.decode(errors="replace"))

        self.fmu = instantiate_fmu(
            unzipped, self.md, fmi_type="CoSimulation", debug_logging=True, logger=logger
        )

    def set(self, **values) -> None:
        for name, value in values.items():
            v = self.vars[name]
            setter = {
                "Real": self.fmu.setReal,
                "Integer": self.fmu.setInteger,
                "Boolean": self.fmu.setBoolean,
                "String": self.fmu.setString,
            }[v.type]
            setter([v.valueReference], [value])

    def reals(self, names) -> list[float]:
        return self.fmu.getReal([self.vars[n].valueReference for n in names])

    def start(self, **params) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**params)
        self.fmu.exitInitializationMode()


def test_fmu_passes_the_fmpy_validator(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_every_real_has_a_unit_and_every_model_parameter_is_exposed(plant_fmu):
    md = read_model_description(str(plant_fmu))
    variables = {v.name: v for v in md.modelVariables}
    for name in OUTPUT_NAMES:
        assert variables[name].causality == "output"
    for name in ("m1", "m2", "m3", "m4"):
        assert variables[name].causality == "input" and variables[name].type == "Integer"
    params = params_for_preset("paper-lag")
    for name in params.__dataclass_fields__:
        assert variables[name].causality == "parameter"
    assert variables["preset"].start == "best"
    for v in md.modelVariables:
        if v.type == "Real":
            assert v.unit, f"{v.name} has no unit"


def test_simulate_fmu_runs_and_matches_the_python_model_bit_for_bit(plant_fmu):
    result = simulate_fmu(
        str(plant_fmu),
        stop_time=0.5,
        output_interval=1e-3,
        start_values={"z0": 0.5, "m1": 52000, "m2": 50000, "m3": 53000, "m4": 51000},
        output=list(OUTPUT_NAMES),
    )
    plant = Plant(params_for_preset("best", z0=0.5))
    plant.set_pwm(52000, 50000, 53000, 51000)
    for k in range(1, len(result)):
        t0, t1 = result["time"][k - 1], result["time"][k]
        plant.do_step(float(t0), float(t1 - t0))
        for name in OUTPUT_NAMES:
            assert result[name][k] == getattr(plant, name), f"{name} differs at t={t1}"
    assert abs(result["z"][-1] - 0.5) > 0.05  # it flew (open loop, so it tumbles away)


@pytest.mark.parametrize("preset", ["best", "paper-text", "paper-simulink"])
def test_fmu_steps_equal_the_python_model_with_preset_and_overrides(plant_fmu, plant_unzipped, preset):
    inst = _Instance(plant_fmu, plant_unzipped)
    overrides = {"z0": 0.5, "yaw0": 0.4, "mass": 0.033}
    inst.start(preset=preset, **overrides)
    plant = Plant(params_for_preset(preset, **overrides))
    assert inst.reals(OUTPUT_NAMES) == [getattr(plant, n) for n in OUTPUT_NAMES]
    for k in range(500):
        t = k * 1e-3
        pwm = _pwm_at(t)
        inst.set(**dict(zip(("m1", "m2", "m3", "m4"), pwm, strict=True)))
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=1e-3)
        plant.set_pwm(*pwm)
        plant.do_step(t, 1e-3)
    assert inst.reals(OUTPUT_NAMES) == [getattr(plant, n) for n in OUTPUT_NAMES]
    # the explicit mass wins over the preset, the rest comes from the preset
    assert inst.reals(["mass", "tau_motor"]) == [0.033, params_for_preset(preset).tau_motor]
    inst.fmu.terminate()
    inst.fmu.freeInstance()


def test_fmu_state_restore_continues_bit_for_bit(plant_fmu, plant_unzipped):
    inst = _Instance(plant_fmu, plant_unzipped)
    inst.start(z0=0.5)
    inst.set(m1=60000, m2=59000, m3=61000, m4=58000)
    for k in range(100):
        inst.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
    state = inst.fmu.getFMUState()
    serialized = inst.fmu.serializeFMUState(state)

    def run() -> list[float]:
        for k in range(100, 300):
            inst.set(m1=40000 + 50 * k)
            inst.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
        return inst.reals(OUTPUT_NAMES)

    first = run()
    inst.fmu.setFMUState(state)
    inst.set(m1=60000)
    assert run() == first
    inst.fmu.setFMUState(inst.fmu.deserializeFMUState(serialized))
    inst.set(m1=60000)
    assert run() == first
    inst.fmu.freeFMUState(state)
    inst.fmu.terminate()
    inst.fmu.freeInstance()


@pytest.mark.parametrize(
    ("params", "message"),
    [({"mass": -1.0}, "mass"), ({"preset": "paper"}, "unknown plant preset"), ({"ixy": 1e-4}, "definite")],
)
def test_invalid_parameters_refuse_the_step_with_a_message(plant_fmu, plant_unzipped, params, message):
    from fmpy.fmi1 import FMICallException

    inst = _Instance(plant_fmu, plant_unzipped)
    inst.start(**params)
    with pytest.raises(FMICallException):
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    assert any(message in m for m in inst.messages), inst.messages
    inst.fmu.freeInstance()


def test_out_of_range_pwm_refuses_the_step(plant_fmu, plant_unzipped):
    from fmpy.fmi1 import FMICallException

    inst = _Instance(plant_fmu, plant_unzipped)
    inst.start()
    inst.set(m2=70000)
    with pytest.raises(FMICallException):
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    assert any("m2" in m for m in inst.messages), inst.messages
    inst.set(m2=1000)  # a good input afterwards steps again: the instance is not dead
    inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    inst.fmu.freeInstance()


def test_boolean_and_string_parameters_reach_the_model(plant_fmu, plant_unzipped):
    inst = _Instance(plant_fmu, plant_unzipped)
    overrides = {"ground": False, "battery": "constant", "v_constant": 3.5, "motor_stops_at_zero": False}
    inst.start(**overrides)
    plant = Plant(params_for_preset("best", **overrides))
    for k in range(200):
        inst.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
        plant.do_step(k * 1e-3, 1e-3)
    outputs = inst.reals(OUTPUT_NAMES)
    assert outputs == [getattr(plant, n) for n in OUTPUT_NAMES]
    assert outputs[OUTPUT_NAMES.index("vbat")] == 3.5
    assert outputs[OUTPUT_NAMES.index("z")] < 0.0  # no floor: it falls below z = 0
    inst.fmu.freeInstance()
