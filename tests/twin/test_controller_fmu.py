"""CrazyflieController.fmu's `controller` parameter and the Mellinger/Brescianini gains: declared with the
release's numbering, selecting the controller before and during the run exactly as Stabilizer does in
process (bit for bit), and refusing INDI and Lee through the FMI logger."""

from __future__ import annotations

from pathlib import Path

import pytest
import twin_vectors as tv
from crazyflie_twin import Stabilizer
from fmpy import extract, instantiate_fmu, read_model_description

REAL_INPUTS = ("x_sp", "y_sp", "z_sp", "yaw_sp", *tv.INPUT_FIELDS)
OUTPUTS = ("m1", "m2", "m3", "m4")


@pytest.fixture(scope="module")
def unzip_dir(controller_fmu: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(controller_fmu), str(tmp_path_factory.mktemp("controller_fmu")))


@pytest.fixture(scope="module")
def inputs() -> list[dict]:
    rows, _, _ = tv.load_scenario("2026.08", "hover_xstep")
    # a setpoint off the vertical and on every axis, so that both controllers have work to do
    return [dict(r, x_sp=r["x_sp"] + 0.2, y_sp=r["y_sp"] + 0.1, yaw_sp=0.3) for r in rows[:600]]


class Fmu:
    def __init__(self, controller_fmu: Path, unzip_dir: str, ints: dict, reals: dict, release: str) -> None:
        md = read_model_description(str(controller_fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages: list[str] = []

        def logger(_env, _instance, _status, _category, message) -> None:  # noqa: ANN001
            self.messages.append(message.decode(errors="replace"))

        self.fmu = instantiate_fmu(unzip_dir, md, fmi_type="CoSimulation", debug_logging=True, logger=logger)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.setString([self.vr["release"]], [release])
        for name, value in ints.items():
            self.fmu.setInteger([self.vr[name]], [value])
        for name, value in reals.items():
            self.fmu.setReal([self.vr[name]], [value])
        self.fmu.exitInitializationMode()
        self.in_vr = [self.vr[n] for n in REAL_INPUTS]
        self.out_vr = [self.vr[n] for n in OUTPUTS]

    def step(self, k: int, rec: dict) -> list[int]:
        self.fmu.setBoolean([self.vr["sp_active"]], [rec["sp_active"]])
        self.fmu.setReal(self.in_vr, [rec[n] for n in REAL_INPUTS])
        self.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        return list(self.fmu.getInteger(self.out_vr))

    def get(self, name: str) -> int:
        return self.fmu.getInteger([self.vr[name]])[0]

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def in_process(twin: Stabilizer, inputs: list[dict], switches: dict[int, int] | None = None) -> list[list]:
    out = []
    for k, rec in enumerate(inputs):
        if switches and k in switches:
            twin.set_param("stabilizer.controller", switches[k])
        tv.apply_inputs(twin, rec)
        twin.do_step(k * 0.001, 0.001)
        out.append([getattr(twin, n) for n in OUTPUTS])
    return out


def test_the_controller_parameter_and_the_gains_are_declared(controller_fmu: Path) -> None:
    by_name = {v.name: v for v in read_model_description(str(controller_fmu)).modelVariables}
    ctl = by_name["controller"]
    assert (ctl.causality, ctl.variability, ctl.type, ctl.start) == ("parameter", "tunable", "Integer", "1")
    for words in ("2 Mellinger", "4 Brescianini", "3 INDI", "5 Lee", "refused"):
        assert words in ctl.description
    for name in (
        "ctrlMel.kp_xy",
        "ctrlMel.i_range_m_z",
        "ctrlMel.mass",
        "ctrlAtt.tau_xy",
        "ctrlAtt.coll_fairness",
    ):
        v = by_name[name]
        assert (v.causality, v.variability, v.type) == ("parameter", "tunable", "Real"), name


@pytest.mark.parametrize("release", ["2023.11", "2026.08"])
@pytest.mark.parametrize("controller", [2, 4])
def test_selected_before_initialisation_it_flies_as_the_in_process_twin(
    controller_fmu: Path, unzip_dir: str, inputs: list[dict], release: str, controller: int
) -> None:
    gains = {"ctrlMel.kd_xy": 0.3} if controller == 2 else {"ctrlAtt.tau_xy": 0.4}
    fmu = Fmu(controller_fmu, unzip_dir, {"controller": controller}, gains, release)
    got = [fmu.step(k, rec) for k, rec in enumerate(inputs)]
    assert fmu.get("controller") == controller
    fmu.close()
    want = in_process(Stabilizer(release, params=gains, controller=controller), inputs)
    assert got == want
    assert got != in_process(Stabilizer(release), inputs)  # not the PID's motors


def test_switched_at_run_time_it_flies_as_the_in_process_twin(
    controller_fmu: Path, unzip_dir: str, inputs: list[dict]
) -> None:
    fmu = Fmu(controller_fmu, unzip_dir, {}, {}, "2026.08")
    switches = {150: 2, 300: 4, 450: 0}
    got = []
    for k, rec in enumerate(inputs):
        if k in switches:
            fmu.fmu.setInteger([fmu.vr["controller"]], [switches[k]])
        got.append(fmu.step(k, rec))
    assert fmu.get("controller") == 1  # 0 (auto) runs the PID and reads back 1
    fmu.close()
    assert got == in_process(Stabilizer("2026.08"), inputs, switches)


def test_indi_and_lee_are_refused_through_the_logger(controller_fmu: Path, unzip_dir: str) -> None:
    fmu = Fmu(controller_fmu, unzip_dir, {"controller": 3}, {}, "2026.08")
    assert any("INDI" in m and "Mellinger" in m for m in fmu.messages)  # names what the twin runs
    with pytest.raises(Exception):  # noqa: B017, PT011 - fmpy's FMICallException: the instance failed
        fmu.step(0, {**dict.fromkeys(REAL_INPUTS, 0.0), "sp_active": True, "vbat": 3.7})
    fmu.close()
    fmu = Fmu(controller_fmu, unzip_dir, {}, {}, "2026.08")
    fmu.fmu.setInteger([fmu.vr["controller"]], [5])  # after initialisation: refused, the PID keeps flying
    assert any("Lee" in m for m in fmu.messages)
    fmu.step(0, {**dict.fromkeys(REAL_INPUTS, 0.0), "sp_active": True, "vbat": 3.7})
    assert fmu.get("controller") == 1
    fmu.close()


def test_overrides_can_name_the_controller(controller_fmu: Path, unzip_dir: str, inputs: list[dict]) -> None:
    md = read_model_description(str(controller_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = instantiate_fmu(unzip_dir, md, fmi_type="CoSimulation")
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setString([vr["overrides"]], ["release=2023.11;controller=4;ctrlAtt.tau_z=0.5"])
    fmu.exitInitializationMode()
    assert fmu.getInteger([vr["controller"]]) == [4]
    fmu.terminate()
    fmu.freeInstance()
