"""CrazyflieController.fmu through fmpy: validator-clean, bit-exact against the firmware vectors at 1 ms
communication steps, exact FMU state restore, and refused bad input."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
import twin_vectors as tv
from fmpy import extract, instantiate_fmu, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

REAL_INPUTS = ("x_sp", "y_sp", "z_sp", "yaw_sp", *tv.INPUT_FIELDS)
INT_OUTPUTS = ("m1", "m2", "m3", "m4", "cmd_roll", "cmd_pitch", "cmd_yaw")
REAL_OUTPUTS = ("cmd_thrust", "rate_sp_roll", "rate_sp_pitch", "rate_sp_yaw", "att_sp_roll", "att_sp_pitch",
                "att_sp_yaw")  # fmt: skip


class Controller:
    """A thin fmpy driver with the value references resolved once."""

    def __init__(
        self, fmu_path: Path, unzip_dir: str, release: str | None = None, params: dict | None = None
    ):
        md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages: list[str] = []

        def logger(_env, _instance, _status, _category, message) -> None:
            self.messages.append(message.decode(errors="replace"))

        self.fmu = instantiate_fmu(unzip_dir, md, fmi_type="CoSimulation", debug_logging=True, logger=logger)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if release is not None:
            self.fmu.setString([self.vr["release"]], [release])
        for name, value in (params or {}).items():
            self.fmu.setReal([self.vr[name]], [value])
        self.fmu.exitInitializationMode()
        self.in_vr = [self.vr[n] for n in REAL_INPUTS]
        self.int_vr = [self.vr[n] for n in INT_OUTPUTS]
        self.real_vr = [self.vr[n] for n in REAL_OUTPUTS]

    def step(self, k: int, rec: dict) -> dict:
        self.fmu.setBoolean([self.vr["sp_active"]], [rec["sp_active"]])
        self.fmu.setReal(self.in_vr, [rec[n] for n in REAL_INPUTS])
        self.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        out = dict(zip(INT_OUTPUTS, self.fmu.getInteger(self.int_vr), strict=True))
        out.update(zip(REAL_OUTPUTS, self.fmu.getReal(self.real_vr), strict=True))
        return out

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="module")
def unzip_dir(controller_fmu: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(controller_fmu), str(tmp_path_factory.mktemp("controller_fmu")))


def test_fmu_passes_the_fmpy_validator(controller_fmu: Path) -> None:
    assert validate_fmu(str(controller_fmu)) == []


def test_fmu_declares_the_design_interface(controller_fmu: Path) -> None:
    md = read_model_description(str(controller_fmu))
    by_name = {v.name: v for v in md.modelVariables}
    for name in INT_OUTPUTS:
        assert (by_name[name].causality, by_name[name].type) == ("output", "Integer")
    assert by_name["cmd_thrust"].unit == "1"
    assert by_name["rate_sp_pitch"].unit == "deg/s" and "legacy" in by_name["rate_sp_pitch"].description
    assert by_name["att_sp_yaw"].unit == "deg"
    assert by_name["release"].start == "2026.08"
    assert by_name["sp_active"].start == "true" and by_name["z_sp"].start == "0.5"
    assert by_name["pid_rate.roll_kp"].causality == "parameter"
    assert by_name["posCtlPid.thrustBase"].type == "Integer"


@pytest.mark.parametrize("release", tv.RELEASES)
def test_fmu_matches_the_firmware_vector_tick_by_tick(
    controller_fmu: Path, unzip_dir: str, release: str
) -> None:
    inputs, head, rows = tv.load_scenario(release, "zero_start")
    ctl = Controller(controller_fmu, unzip_dir, release)
    try:
        got = [ctl.step(k, rec) for k, rec in enumerate(inputs)]
    finally:
        ctl.close()
    per_col, _, first_bad = tv.compare_run(got, ["t", *INT_OUTPUTS, *REAL_OUTPUTS], [
        [row[0], *(row[head.index(c)] for c in (*INT_OUTPUTS, *REAL_OUTPUTS))] for row in rows
    ])  # fmt: skip
    assert first_bad is None, f"first mismatch (row, column, firmware, FMU): {first_bad}"
    assert all(n == len(rows) for n in per_col.values())


def test_fmu_state_restore_continues_bit_for_bit(controller_fmu: Path, unzip_dir: str) -> None:
    inputs, _, _ = tv.load_scenario("2026.08", "closed_loop_10s")
    ctl = Controller(controller_fmu, unzip_dir)
    try:
        for k in range(1200):
            ctl.step(k, inputs[k])
        state = ctl.fmu.getFMUstate()
        blob = ctl.fmu.serializeFMUstate(state)
        first = [ctl.step(k, inputs[k]) for k in range(1200, 1700)]
        ctl.fmu.setFMUstate(state)
        second = [ctl.step(k, inputs[k]) for k in range(1200, 1700)]
        ctl.fmu.setFMUstate(ctl.fmu.deSerializeFMUstate(blob))
        third = [ctl.step(k, inputs[k]) for k in range(1200, 1700)]
        ctl.fmu.freeFMUstate(state)
    finally:
        ctl.close()

    def as_bits(rows):
        return [[struct.pack("<d", v) if isinstance(v, float) else v for v in r.values()] for r in rows]

    assert as_bits(second) == as_bits(first) and as_bits(third) == as_bits(first)


@pytest.mark.parametrize(
    ("release", "bad_input", "message"),
    [(None, {"q": float("nan")}, "input q is not finite"), ("2024.10", {}, "unknown release '2024.10'")],
    ids=["non-finite input", "unknown release"],
)
def test_fmu_refuses_the_step_and_logs_why(
    controller_fmu: Path, unzip_dir: str, release: str | None, bad_input: dict, message: str
) -> None:
    ctl = Controller(controller_fmu, unzip_dir, release)
    rec = {n: 0.0 for n in REAL_INPUTS} | {"sp_active": True, "z_sp": 0.5, "vbat": 3.7} | bad_input
    try:
        with pytest.raises(FMICallException, match="fmi2DoStep"):
            ctl.step(0, rec)
    finally:
        ctl.fmu.freeInstance()
    assert any(message in m for m in ctl.messages), ctl.messages


def test_fmu_parameter_reaches_the_controller(controller_fmu: Path, unzip_dir: str) -> None:
    ctl = Controller(controller_fmu, unzip_dir, params={"posCtlPid.zVelMax": 1.0, "velCtlPid.vzKp": 0.0})
    ctl.fmu.setInteger([ctl.vr["posCtlPid.thrustBase"]], [41000])  # tunable: takes effect at the next tick
    rec = {n: 0.0 for n in REAL_INPUTS} | {"sp_active": True, "z_sp": 0.5, "z": 0.0, "vbat": 3.7}
    try:
        for k in range(10):
            out = ctl.step(k, rec)
    finally:
        ctl.close()
    # First position tick (step 10), integrators from 0: vz setpoint = 2 * 0.5 + 0.5 * (0.5 * 0.01) m/s (below
    # the 1.1 limit); with vzKp = 0 the thrust is thrustBase + 1000 * 15 * (vz setpoint * 0.01).
    vz_sp = 2.0 * 0.5 + 0.5 * (0.5 * 0.01)
    assert out["cmd_thrust"] == pytest.approx(41000 + 1000 * 15 * vz_sp * 0.01, abs=0.01)
