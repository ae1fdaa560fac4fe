"""System structure of the closed loop as an SSP 1.0 archive (dist/CrazyflieSystem.ssp).

The archive holds `SystemStructure.ssd` and both FMUs under `resources/`. The SSD lists, for each
component, only the connectors that take part in a connection. That is deliberate: masters such as
`fmpy.ssp.simulate_ssp` overwrite every declared input connector on every step (with 0.0 before the
first connection transfer), so declaring the controller's setpoint inputs without connecting them would
replace their start values (sp_active = true, setpoint (0, 0, 0.5) m) and the system would never take off.

Facts from the SSP 1.0 standard (Modelica Association, 2019): namespaces `ssd`/`ssc`, the
`application/x-fmu-sharedlibrary` component type, connector kinds and the `Connection` attributes.
The default connections are docs/ARCHITECTURE.md's "same-named output and input are connected" rule, over the
loop signals that harness.cosim.interface derives from the FMUs' io tables.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from xml.etree import ElementTree as ET

from fmpy import read_model_description

from harness.cosim.interface import PWM_SIGNALS, STATE_SIGNALS
from harness.files import tmp_name

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
# OMSimulator takes a system's type (here its fixed-step master) only from its own annotation on ssd:System
# and fails to load a system without one; other tools ignore annotations of types they do not know.
# Element and attribute names as OMSimulator writes them in its exported SSDs.
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
OMS_ANNOTATION_TYPE = "org.openmodelica"
STEP_SIZE_S = 0.001  # the loop's 1 ms tick (docs/ARCHITECTURE.md)
FMU_TYPE = "application/x-fmu-sharedlibrary"

PLANT = "plant"
CONTROLLER = "controller"


@dataclass(frozen=True)
class Connection:
    """One SSP connection: start element's output connector feeds end element's input connector."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


def default_connections(mapping: dict[str, str] | None = None) -> list[Connection]:
    """The closed loop's connections; `mapping` renames plant variables (our name -> plant's name)."""
    ren = mapping or {}
    conns = [Connection(PLANT, ren.get(n, n), CONTROLLER, n) for n in STATE_SIGNALS]
    conns += [Connection(CONTROLLER, n, PLANT, ren.get(n, n)) for n in PWM_SIGNALS]
    return conns


def _variables(fmu: Path) -> dict[str, tuple[str, str]]:
    md = read_model_description(str(fmu), validate=False)
    return {v.name: (v.type, v.causality) for v in md.modelVariables}


def _check_connections(fmus: dict[str, Path], connections: list[Connection]) -> dict[str, dict]:
    """Resolve every connector against its FMU; raise ValueError naming the first bad one."""
    tables = {name: _variables(path) for name, path in fmus.items()}
    for c in connections:
        for elem, conn, want in (
            (c.start_element, c.start_connector, "output"),
            (c.end_element, c.end_connector, "input"),
        ):
            if elem not in tables:
                raise ValueError(f"connection refers to unknown component {elem!r}")
            if conn not in tables[elem]:
                raise ValueError(f"{elem} FMU {fmus[elem].name} has no variable {conn!r}")
            vtype, causality = tables[elem][conn]
            if causality != want:
                raise ValueError(f"{elem}.{conn} has causality {causality!r}, the connection needs {want!r}")
        start_type = tables[c.start_element][c.start_connector][0]
        end_type = tables[c.end_element][c.end_connector][0]
        if start_type != end_type:
            raise ValueError(
                f"{c.start_element}.{c.start_connector} ({start_type}) cannot feed "
                f"{c.end_element}.{c.end_connector} ({end_type})"
            )
    return tables


def system_structure_xml(
    plant_fmu: Path, controller_fmu: Path, connections: list[Connection], stop_time: float = 20.0
) -> bytes:
    """The SystemStructure.ssd text for the two FMUs stored as resources/<file name>."""
    fmus = {PLANT: Path(plant_fmu), CONTROLLER: Path(controller_fmu)}
    tables = _check_connections(fmus, connections)
    ET.register_namespace("ssd", SSD_NS)
    ET.register_namespace("ssc", SSC_NS)
    ET.register_namespace("oms", OMS_NS)
    root = ET.Element(f"{{{SSD_NS}}}SystemStructureDescription", version="1.0", name="CrazyflieSystem")
    system = ET.SubElement(root, f"{{{SSD_NS}}}System", name="CrazyflieSystem")
    elements = ET.SubElement(system, f"{{{SSD_NS}}}Elements")
    for name, path in fmus.items():
        comp = ET.SubElement(
            elements, f"{{{SSD_NS}}}Component", name=name, type=FMU_TYPE, source=f"resources/{path.name}"
        )
        connectors = ET.SubElement(comp, f"{{{SSD_NS}}}Connectors")
        used: list[str] = []
        for c in connections:
            for elem, conn in ((c.start_element, c.start_connector), (c.end_element, c.end_connector)):
                if elem == name and conn not in used:
                    used.append(conn)
        for conn in used:
            vtype, causality = tables[name][conn]
            node = ET.SubElement(connectors, f"{{{SSD_NS}}}Connector", name=conn, kind=causality)
            ET.SubElement(node, f"{{{SSC_NS}}}{vtype}")
    conns = ET.SubElement(system, f"{{{SSD_NS}}}Connections")
    for c in connections:
        ET.SubElement(
            conns,
            f"{{{SSD_NS}}}Connection",
            startElement=c.start_element,
            startConnector=c.start_connector,
            endElement=c.end_element,
            endConnector=c.end_connector,
        )
    annotations = ET.SubElement(system, f"{{{SSD_NS}}}Annotations")
    annotation = ET.SubElement(annotations, f"{{{SSC_NS}}}Annotation", type=OMS_ANNOTATION_TYPE)
    info = ET.SubElement(
        ET.SubElement(annotation, f"{{{OMS_NS}}}Annotations"), f"{{{OMS_NS}}}SimulationInformation"
    )
    ET.SubElement(
        info,
        f"{{{OMS_NS}}}FixedStepMaster",
        description="oms-ma",
        stepSize=repr(STEP_SIZE_S),
        absoluteTolerance="0.0001",
        relativeTolerance="0.0001",
    )
    ET.SubElement(root, f"{{{SSD_NS}}}DefaultExperiment", startTime="0.0", stopTime=repr(float(stop_time)))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def write_system_ssp(
    plant_fmu: Path | str,
    controller_fmu: Path | str,
    dest: Path | str,
    connections: list[Connection] | None = None,
    stop_time: float = 20.0,
) -> Path:
    """Write an SSP 1.0 archive with both FMUs and their connections; return its path.

    `dest` is either the .ssp file or a directory (then the file is dest/CrazyflieSystem.ssp).
    """
    plant_fmu, controller_fmu, dest = Path(plant_fmu), Path(controller_fmu), Path(dest)
    if dest.suffix != ".ssp":
        dest = dest / "CrazyflieSystem.ssp"
    for fmu in (plant_fmu, controller_fmu):
        if not fmu.is_file():
            raise ValueError(f"FMU not found: {fmu}")
    if plant_fmu.name == controller_fmu.name:
        raise ValueError(f"both FMUs are named {plant_fmu.name}; the SSP needs distinct resource names")
    ssd = system_structure_xml(plant_fmu, controller_fmu, connections or default_connections(), stop_time)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = tmp_name(dest)  # renamed when complete: a failed write keeps the old file
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        for fmu in (plant_fmu, controller_fmu):
            zf.write(fmu, f"resources/{fmu.name}")
    tmp.replace(dest)
    return dest


def _q(tag: str, ns: str = SSD_NS) -> str:
    return f"{{{ns}}}{tag}"


def _member_path(archive: Path, out: Path, source: str) -> Path:
    """Where member `source` goes under `out`; refuse a name that would land anywhere else."""
    parts = PurePosixPath(source).parts
    if not parts or source.startswith("/") or "\\" in source or ".." in parts or ":" in parts[0]:
        raise ValueError(f"{archive}: component source {source!r} points outside the archive's folder")
    target = out.joinpath(*parts).resolve()
    if not target.is_relative_to(out.resolve()):
        raise ValueError(f"{archive}: component source {source!r} points outside the archive's folder")
    return target


def _read_structure(path: Path, extract_to: Path | None) -> tuple[dict[str, Path], list[Connection]]:
    """Components (name -> extracted FMU, or the member name when not extracting) and connections."""
    if not path.is_file():
        raise ValueError(f"SSP file not found: {path}")
    try:
        zf = zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        raise ValueError(f"{path} is not an SSP archive (not a zip file)") from exc
    with zf:
        if "SystemStructure.ssd" not in zf.namelist():
            raise ValueError(f"{path} has no SystemStructure.ssd")
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
        system = root.find(_q("System"))
        if system is None:
            raise ValueError(f"{path}: SystemStructure.ssd has no System element")
        components: dict[str, Path] = {}
        for comp in system.iter(_q("Component")):
            source = comp.get("source", "")
            if comp.get("type", FMU_TYPE) != FMU_TYPE or not source.endswith(".fmu"):
                raise ValueError(f"{path}: component {comp.get('name')!r} is not an FMU")
            target = _member_path(path, extract_to or Path("."), source)
            if source not in zf.namelist():
                raise ValueError(f"{path}: component source {source} is missing from the archive")
            if extract_to is None:
                components[comp.get("name")] = Path(source)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            with zf.open(source) as src, target.open("wb") as dst:
                shutil.copyfileobj(src, dst)
            components[comp.get("name")] = target
        connections = [
            Connection(
                c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector")
            )
            for c in system.iter(_q("Connection"))
        ]
    if len(components) != 2:
        raise ValueError(f"{path}: expected 2 FMU components, found {len(components)}")
    return components, connections


def _roles(path: Path, components: dict[str, Path], connections: list[Connection]) -> tuple[str, str]:
    """(plant component, controller component): by name, else the end of the PWM connections."""
    if PLANT in components and CONTROLLER in components:
        return PLANT, CONTROLLER
    ends = {c.end_element for c in connections if c.start_connector in PWM_SIGNALS}
    if len(ends) != 1:
        raise ValueError(f"{path}: cannot tell which component is the plant")
    plant_name = ends.pop()
    return plant_name, next(n for n in components if n != plant_name)


def read_system_ssp(
    path: Path | str, extract_to: Path | str | None = None
) -> tuple[Path, Path, list[Connection]]:
    """Read an SSP written by `write_system_ssp` (or any flat two-component SSP 1.0 system).

    Returns (plant_fmu, controller_fmu, connections), the connections with the components renamed to
    "plant" and "controller". With `extract_to`, the two FMUs are extracted there and the paths point at
    them, always inside `extract_to` (a member whose name leads elsewhere is refused); without it nothing
    is extracted and the paths are the members' names in the archive (see `extracted_system` for a
    private folder that is removed afterwards). The component named "plant" is the plant, "controller"
    the controller; with other names, the component whose inputs are the PWM connections' end is the plant.
    """
    path = Path(path)
    components, connections = _read_structure(path, Path(extract_to) if extract_to else None)
    plant_name, ctrl_name = _roles(path, components, connections)
    renamed = [
        Connection(
            PLANT if c.start_element == plant_name else CONTROLLER,
            c.start_connector,
            PLANT if c.end_element == plant_name else CONTROLLER,
            c.end_connector,
        )
        for c in connections
    ]
    return components[plant_name], components[ctrl_name], renamed


@contextmanager
def extracted_system(path: Path | str) -> Iterator[tuple[Path, Path, list[Connection]]]:
    """`read_system_ssp` into a private temporary folder that is removed when the block ends."""
    with tempfile.TemporaryDirectory(prefix="cfsim-ssp-") as tmp:
        yield read_system_ssp(path, extract_to=tmp)


def plant_mapping(connections: list[Connection]) -> dict[str, str]:
    """Our variable name -> the plant FMU's variable name, read off the connections."""
    mapping: dict[str, str] = {}
    for c in connections:
        if c.start_element == PLANT and c.end_element == CONTROLLER:
            mapping[c.end_connector] = c.start_connector
        elif c.start_element == CONTROLLER and c.end_element == PLANT:
            mapping[c.start_connector] = c.end_connector
    return mapping
