"""SSP writing/reading and the foreign masters, on the C fixture plant and the fixture hover controller.

Expected values come from the design: with no setpoint source the controller's start values command a hover
at (0, 0, 0.5) m; libcosim's fixed-step algorithm is a Jacobi loop, so it must equal the fmpy Jacobi loop to
round-off, and differ from the Gauss-Seidel order by the one-step-delay bound only.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from harness.compliance.fixtures import build_c_plant, build_py_fixture, renamed_mapping
from harness.compliance.loop import run_loop
from harness.compliance.masters import (
    delay_bound,
    max_difference,
    run_fmpy_ssp,
    run_libcosim,
    run_libcosim_ssp,
)
from harness.cosim.ssp import default_connections, plant_mapping, read_system_ssp, write_system_ssp

SCHEDULE = [(0.0, {"z_sp": 0.5}), (1.5, {"x_sp": 0.2, "yaw_sp": 0.3}), (2.5, {"z_sp": 0.7})]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("system")
    return {
        "plant": build_c_plant(d),
        "renamed": build_c_plant(d, renamed=True),
        "controller": build_py_fixture("CfFixtureController.py", d),
    }


def test_ssp_round_trip_keeps_both_fmus_and_all_connections(fmus, tmp_path):
    ssp = write_system_ssp(fmus["plant"], fmus["controller"], tmp_path)
    assert ssp.name == "CrazyflieSystem.ssp"
    plant, controller, conns = read_system_ssp(ssp, extract_to=tmp_path / "x")
    assert plant.read_bytes() == fmus["plant"].read_bytes()
    assert controller.read_bytes() == fmus["controller"].read_bytes()
    assert conns == default_connections()
    assert len(conns) == 17  # 13 plant outputs the controller reads + 4 PWM


def test_ssp_declares_only_connected_connectors_so_setpoint_start_values_survive(fmus, tmp_path):
    ssp = write_system_ssp(fmus["plant"], fmus["controller"], tmp_path / "s.ssp")
    ssd = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    assert 'name="x_sp"' not in ssd and 'name="sp_active"' not in ssd
    assert 'startConnector="m1"' in ssd


def test_ssp_writer_names_the_variable_a_connection_lacks(fmus, tmp_path):
    with pytest.raises(ValueError, match="CFixturePlantRenamed.fmu has no variable 'x'"):
        write_system_ssp(fmus["renamed"], fmus["controller"], tmp_path / "bad.ssp")


def test_ssp_reader_rejects_a_file_that_is_not_an_archive(tmp_path):
    bogus = tmp_path / "bogus.ssp"
    bogus.write_text("not a zip")
    with pytest.raises(ValueError, match="not an SSP archive"):
        read_system_ssp(bogus)


def test_renamed_plant_ssp_maps_our_names_to_the_plants(fmus, tmp_path):
    conns = default_connections(renamed_mapping())
    ssp = write_system_ssp(fmus["renamed"], fmus["controller"], tmp_path / "r.ssp", connections=conns)
    _, _, conns = read_system_ssp(ssp, extract_to=tmp_path / "r")
    mapping = plant_mapping(conns)
    assert mapping["m1"] == "pwm_1" and mapping["z"] == "pos_z" and mapping["vbat"] == "battery_voltage"


def test_libcosim_equals_the_fmpy_jacobi_loop_to_round_off(fmus):
    lc = run_libcosim(fmus["plant"], fmus["controller"], 3.0, schedule=SCHEDULE)
    jac = run_loop(fmus["plant"], fmus["controller"], 3.0, "jacobi", schedule=SCHEDULE)
    for ch in ("x", "z", "yaw", "m1"):
        assert max_difference(lc, jac, ch) <= 1e-6, ch


def test_jacobi_order_differs_from_gauss_seidel_but_within_the_delay_bound(fmus):
    jac = run_loop(fmus["plant"], fmus["controller"], 3.0, "jacobi", schedule=SCHEDULE)
    gs = run_loop(fmus["plant"], fmus["controller"], 3.0, "gauss-seidel", schedule=SCHEDULE)
    for ch in ("x", "z", "yaw"):
        diff = max_difference(jac, gs, ch)
        assert 0.0 < diff <= delay_bound(gs, 1e-3, ch), ch


def test_system_hovers_at_half_a_metre_in_fmpy_ssp_and_libcosim_ssp(fmus, tmp_path):
    ssp = write_system_ssp(fmus["plant"], fmus["controller"], tmp_path / "h.ssp")
    for runner in (run_fmpy_ssp, run_libcosim_ssp):
        run = runner(ssp, 4.0)
        assert run["time"][-1] == pytest.approx(4.0)
        assert run["z"][-1] == pytest.approx(0.5, abs=0.02), runner.__name__


def test_renamed_plant_flies_through_its_ssp_in_libcosim(fmus, tmp_path):
    conns = default_connections(renamed_mapping())
    ssp = write_system_ssp(fmus["renamed"], fmus["controller"], tmp_path / "r.ssp", connections=conns)
    run = run_libcosim_ssp(ssp, 4.0)
    assert run["z"][-1] == pytest.approx(0.5, abs=0.02)


def test_hover_check_refuses_a_hover_5_cm_off_and_accepts_one_within_2_cm():
    # 2 cm is the scale of the paper's position RMSE (Table 3); a hover 5 cm off is not a hover at 0.5 m
    import numpy as np

    from harness.compliance.system import _hover

    def run(x, y, z):
        return {"time": np.array([10.0]), "x": np.array([x]), "y": np.array([y]), "z": np.array([z])}

    assert _hover(run(0.0, 0.0, 0.51), "t").passed
    assert _hover(run(0.015, -0.015, 0.485), "t").passed
    for off in ((0.05, 0.0, 0.5), (0.0, -0.05, 0.5), (0.0, 0.0, 0.45), (0.0, 0.0, 0.55)):
        assert not _hover(run(*off), "t").passed, off


def test_ssp_check_fails_an_ssp_that_holds_other_fmus_and_leaves_it_as_it_is(fmus, tmp_path):
    from harness.compliance.system import ssp_checks

    ssp = write_system_ssp(fmus["plant"], fmus["controller"], tmp_path / "CrazyflieSystem.ssp")
    before = ssp.read_bytes()
    other = tmp_path / "Other.fmu"
    other.write_bytes(fmus["plant"].read_bytes() + b"\0")  # a different file under test
    (result,) = ssp_checks(other, fmus["controller"], ssp)
    assert not result.passed and "holds other FMUs than those under test" in result.details[0]
    assert ssp.read_bytes() == before
