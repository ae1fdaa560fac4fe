"""The build step's modelDescription fixes (docs/FMI_NOTES.md): units, dependencies, no continuous
Integers."""

from xml.etree import ElementTree as ET

import pytest

from harness.build import BuildError, fix_model_description

_XML = b"""<?xml version='1.0' encoding='UTF-8'?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" initial="exact">
      <Real start="0"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="1" causality="input" variability="discrete">
      <Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"""


def test_units_and_dependencies_are_written():
    root = ET.fromstring(fix_model_description(_XML, {"x": "m"}, "M"))
    assert root.find("ModelVariables/ScalarVariable[@name='x']/Real").get("unit") == "m"
    assert [u.get("name") for u in root.findall("UnitDefinitions/Unit")] == ["m"]
    assert root.find("UnitDefinitions/Unit/BaseUnit").get("m") == "1"
    assert root.find("ModelStructure/Outputs/Unknown").get("dependencies") == ""
    # FMI 2.0 schema order: UnitDefinitions directly after CoSimulation.
    assert [c.tag for c in root][:2] == ["CoSimulation", "UnitDefinitions"]


def test_real_without_unit_is_refused():
    with pytest.raises(BuildError, match="'x' has no unit"):
        fix_model_description(_XML, {}, "M")


def test_continuous_integer_is_refused():
    xml = _XML.replace(b' variability="discrete"', b"")
    with pytest.raises(BuildError, match="Integer variable 'n'"):
        fix_model_description(xml, {"x": "m"}, "M")


def test_build_after_an_fmu_ran_in_process_still_ships_the_wrapper_binaries(plant_fmu, tmp_path):
    # Loading a pythonfmu FMU puts its bundled pythonfmu copy (no binaries) first on sys.path.
    import zipfile

    from fmpy import simulate_fmu

    from harness.build import FMUS, build_fmu

    simulate_fmu(str(plant_fmu), stop_time=0.002, output_interval=0.001)
    built = build_fmu(FMUS[0], tmp_path)
    names = zipfile.ZipFile(built).namelist()
    assert "binaries/linux64/CrazyfliePlant.so" in names


def test_each_fmu_ships_its_package_readme_as_documentation(built_fmus):
    import html
    import zipfile

    from harness.build import FMUS

    for source in FMUS:
        page = zipfile.ZipFile(built_fmus[source.name]).read("documentation/index.html").decode()
        first_line = (source.package_path / "README.md").read_text().splitlines()[0]
        assert html.escape(first_line) in page, source.name


def test_each_fmu_ships_the_glue_under_a_name_of_its_own(built_fmus):
    # Two FMUs in one process share sys.modules (PythonFMU #228): a glue module both ship under one name
    # would be loaded once, from whichever FMU came first.
    import zipfile

    from harness.build import GLUE

    glue = GLUE.read_bytes()
    shipped = {}
    for name, fmu in built_fmus.items():
        files = zipfile.ZipFile(fmu).namelist()
        modules = [f for f in files if f.startswith("resources/") and f.endswith("_fmi_glue.py")]
        assert len(modules) == 1 and "resources/fmi_glue.py" not in files, (name, modules)
        assert zipfile.ZipFile(fmu).read(modules[0]) == glue
        shipped[name] = modules[0]
    assert len(set(shipped.values())) == len(shipped), shipped
