"""SSP reading that cannot be steered outside its folder, leaves nothing behind, and loads in OMSimulator.

The archive here is written by hand with the member names an attacker or a careless tool would use; the
expected outcome is the SSP 1.0 rule that a component's source is a path inside the archive.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

from harness.cosim.ssp import (
    OMS_NS,
    SSC_NS,
    SSD_NS,
    extracted_system,
    read_system_ssp,
    write_system_ssp,
)


def _ssp_with_sources(path: Path, plant_source: str, ctrl_source: str = "resources/c.fmu") -> Path:
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="{SSD_NS}" xmlns:ssc="{SSC_NS}" version="1.0" name="S">
  <ssd:System name="S"><ssd:Elements>
    <ssd:Component name="plant" type="application/x-fmu-sharedlibrary" source="{plant_source}"/>
    <ssd:Component name="controller" type="application/x-fmu-sharedlibrary" source="{ctrl_source}"/>
  </ssd:Elements></ssd:System>
</ssd:SystemStructureDescription>"""
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        zf.writestr(plant_source, b"plant bytes")
        zf.writestr(ctrl_source, b"controller bytes")
    return path


@pytest.mark.parametrize(
    "source", ["resources/../../decoy.fmu", "../decoy.fmu", "/tmp/decoy.fmu", "resources\\..\\decoy.fmu"]
)
def test_a_member_that_escapes_the_folder_is_refused(tmp_path, source):
    ssp = _ssp_with_sources(tmp_path / "evil.ssp", source)
    out = tmp_path / "deep" / "out"
    with pytest.raises(ValueError, match="points outside the archive's folder"):
        read_system_ssp(ssp, extract_to=out)
    assert not (tmp_path / "decoy.fmu").exists() and not (tmp_path / "deep" / "decoy.fmu").exists()


def test_extracted_paths_lie_inside_a_private_folder_that_is_removed(tmp_path):
    ssp = _ssp_with_sources(tmp_path / "ok.ssp", "resources/p.fmu")
    with extracted_system(ssp) as (plant, controller, _):
        folder = plant.parent.parent
        assert plant.read_bytes() == b"plant bytes" and controller.read_bytes() == b"controller bytes"
        assert controller.is_relative_to(folder) and folder != tmp_path
    assert not folder.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.ssp"]  # no ok.ssp.d/ next to the user's file


def test_reading_connections_extracts_nothing(tmp_path):
    ssp = _ssp_with_sources(tmp_path / "ok.ssp", "resources/p.fmu")
    plant, _, _ = read_system_ssp(ssp)
    assert plant == Path("resources/p.fmu")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.ssp"]


def test_written_ssp_carries_the_openmodelica_fixed_step_annotation(plant_fmu, controller_fmu, tmp_path):
    ssp = write_system_ssp(plant_fmu, controller_fmu, tmp_path / "s.ssp")
    root = ET.fromstring(zipfile.ZipFile(ssp).read("SystemStructure.ssd"))
    system = root.find(f"{{{SSD_NS}}}System")
    # OMSimulator reads the system's master from this path only (issue 13: without it, "internal error")
    master = system.find(
        f"{{{SSD_NS}}}Annotations/{{{SSC_NS}}}Annotation[@type='org.openmodelica']"
        f"/{{{OMS_NS}}}Annotations/{{{OMS_NS}}}SimulationInformation/{{{OMS_NS}}}FixedStepMaster"
    )
    assert master is not None and float(master.get("stepSize")) == 0.001
    # SSP 1.0 puts a system's Annotations after its Elements and Connections
    assert [child.tag.split("}")[1] for child in system] == ["Elements", "Connections", "Annotations"]


def test_written_ssp_stays_valid_for_fmpy(plant_fmu, controller_fmu, tmp_path):
    from fmpy.ssp.ssd import read_ssd

    ssp = write_system_ssp(plant_fmu, controller_fmu, tmp_path / "s.ssp")
    ssd = read_ssd(str(ssp), validate=True)
    assert sorted(c.name for c in ssd.system.elements) == ["controller", "plant"]
