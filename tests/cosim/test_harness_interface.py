"""The interface check before the first step, and mappings for FMUs whose names differ (docs/ARCHITECTURE.md
contract).

The stand-ins are the compliance fixtures (a C plant and a pythonfmu hover controller); the broken variants
are the C plant's model description edited one attribute at a time.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from harness_support import build_fixture_controller, build_fixture_plant, rewrite_model_description

from harness.cosim.fmi import Master
from harness.cosim.interface import InterfaceError, check_interface, read_fmu_info
from harness.cosim.mapping import load_mapping
from harness.cosim.setpoints import default_scenario


@pytest.fixture(scope="module")
def stand_ins(tmp_path_factory):
    dest = tmp_path_factory.mktemp("stand_ins")
    return {
        "plant": build_fixture_plant(dest),
        "renamed": build_fixture_plant(dest, renamed=True),
        "controller": build_fixture_controller(dest),
    }


def _broken(stand_ins, tmp_path, old: str, new: str):
    path = tmp_path / "BrokenPlant.fmu"
    shutil.copy(stand_ins["plant"], path)

    def edit(xml: bytes) -> bytes:
        text = xml.decode()
        assert old in text, f"fixture changed: {old!r} not in its modelDescription"
        return text.replace(old, new, 1).encode()

    rewrite_model_description(path, edit)
    return path


def test_contract_fmus_pass_and_map_to_their_own_names(stand_ins):
    names = check_interface(read_fmu_info(stand_ins["plant"], "plant"))
    assert names["vbat"] == "vbat" and names["m1"] == "m1"
    check_interface(read_fmu_info(stand_ins["controller"], "controller"))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('name="vbat"', 'name="battery"', "missing output 'vbat'"),
        ('unit="m/s"', 'unit="km/h"', "declares unit 'km/h', expected 'm/s'"),
    ],
)
def test_missing_variable_or_unit_mismatch_names_the_fmu_and_variable(stand_ins, tmp_path, old, new, message):
    path = _broken(stand_ins, tmp_path, old, new)
    with pytest.raises(InterfaceError) as err:
        Master(path, stand_ins["controller"])
    assert "plant FMU BrokenPlant.fmu" in str(err.value) and message in str(err.value)


def test_wrong_causality_and_wrong_type_are_refused(stand_ins, tmp_path):
    info = read_fmu_info(stand_ins["plant"], "plant")
    m1 = info.variables["m1"]
    x = info.variables["x"]
    info.variables["m1"] = type(m1)(**{**m1.__dict__, "causality": "parameter"})
    info.variables["x"] = type(x)(**{**x.__dict__, "type": "Integer"})
    with pytest.raises(InterfaceError) as err:
        check_interface(info)
    text = str(err.value)
    assert "'m1' has causality parameter, expected input" in text
    assert "'x' is Integer, expected Real" in text


def test_fmu_that_is_not_co_simulation_is_refused(stand_ins, tmp_path):
    path = tmp_path / "MeOnly.fmu"
    shutil.copy(stand_ins["plant"], path)

    def to_model_exchange(xml: bytes) -> bytes:
        text = xml.decode()
        start = text.index("<CoSimulation")
        end = text.index(">", text.index("</CoSimulation") if "</CoSimulation" in text else start) + 1
        return (text[:start] + '<ModelExchange modelIdentifier="CFixturePlant"/>' + text[end:]).encode()

    rewrite_model_description(path, to_model_exchange)
    with pytest.raises(InterfaceError, match="MeOnly.fmu: not a co-simulation FMU"):
        read_fmu_info(path, "plant")


def test_renamed_fmu_needs_a_mapping_and_then_flies_like_the_original(stand_ins, tmp_path):
    with pytest.raises(InterfaceError, match="missing input 'm1'"):
        Master(stand_ins["renamed"], stand_ins["controller"])
    table = tmp_path / "mapping.json"
    from harness.compliance.fixtures import renamed_mapping

    table.write_text(json.dumps({"plant": renamed_mapping(), "_comment": "ours -> theirs"}))
    mapping, _, _ = load_mapping(table)
    schedule, _ = default_scenario()
    ref = Master(stand_ins["plant"], stand_ins["controller"]).run(schedule, 3000, progress=False)
    mapped = Master(stand_ins["renamed"], stand_ins["controller"], mapping=mapping).run(
        schedule, 3000, progress=False
    )
    assert ref.ok and mapped.ok
    assert ref.columns == mapped.columns
    np.testing.assert_array_equal(ref.data, mapped.data)


def test_mapping_table_errors_are_clear(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not a readable JSON mapping table"):
        load_mapping(bad)
    bad.write_text(json.dumps({"plant": {"m1": 3}}))
    with pytest.raises(ValueError, match="plant mapping of m1 is not a variable name"):
        load_mapping(bad)
    with pytest.raises(ValueError, match="mapping file not found"):
        load_mapping(tmp_path / "absent.json")


def test_ssp_file_names_the_fmus_and_maps_the_renamed_plant(stand_ins, tmp_path):
    from harness.compliance.fixtures import renamed_mapping
    from harness.cosim.ssp import default_connections, write_system_ssp
    from harness.run import run_flight

    ssp = write_system_ssp(
        stand_ins["renamed"],
        stand_ins["controller"],
        tmp_path / "system.ssp",
        connections=default_connections(renamed_mapping()),
    )
    schedule, _ = default_scenario()
    mapped = run_flight(setpoints=schedule, mapping=ssp, duration_s=2.0, progress=False)
    ref = Master(stand_ins["plant"], stand_ins["controller"]).run(schedule, 2000, progress=False)
    assert mapped.ok and mapped.meta["plant_fmu"] == "CFixturePlantRenamed.fmu"
    np.testing.assert_array_equal(ref.data, mapped.data)


def test_cfsim_run_flies_a_setpoint_csv_with_given_fmus_and_overrides(stand_ins, tmp_path, capsys):
    from harness.cli import main

    sp = tmp_path / "hover.csv"
    sp.write_text("t_s,x_sp_m,y_sp_m,z_sp_m,yaw_sp_deg\n0.0,0,0,0.5,0\n")
    out = tmp_path / "out" / "hover.csv"
    args = ["run", str(sp), "--plant", str(stand_ins["plant"]), "--controller", str(stand_ins["controller"])]
    args += ["--controller-param", "k_z=27000", "--duration", "3", "--out", str(out), "--quiet"]
    assert main(args) == 0
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "ok" and side["controller_params"] == {"k_z": 27000.0}
    assert len(out.read_text().splitlines()) == 1 + 301  # header + t = 0.00 ... 3.00 s at 100 Hz
    assert main(args[:-3] + ["--param", "no_such=1", "--out", str(out)]) == 2
    assert "has no variable 'no_such'" in capsys.readouterr().err
