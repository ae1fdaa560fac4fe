"""Build the pythonfmu adapters in fmu_src/ into FMI 2.0 co-simulation FMUs in dist/.

pythonfmu 0.7.0 writes a modelDescription that fmpy's validator rejects and that FMI masters misread
(docs/FMI_NOTES.md): no units, no output dependencies. This module is the one place that fixes the XML for
both FMUs, so the adapters stay a plain table of variables (docs/CONTRIBUTING.md, Reference-FMUs).
"""

from __future__ import annotations

import html
import importlib.util
import io
import shutil
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from harness.fmu_loader import LOADER_SRC, PYTHON_START_SRC, install_loader
from harness.pythonfmu_export import patch_fmu
from harness.resources import fmu_sources_dir, model_package_dir

REPO = Path(__file__).resolve().parents[1]
# From the installed package data (harness.resources), so a wheel builds the FMUs as a clone does.
FMU_SRC = fmu_sources_dir()
DIST = REPO / "dist"
GLUE = FMU_SRC / "fmi_glue.py"


@dataclass(frozen=True)
class FmuSource:
    """One FMU: its adapter script and the one model package it ships (unique per FMU, PythonFMU #228)."""

    name: str
    script: str
    package: str

    @property
    def glue(self) -> str:
        """The module name fmi_glue.py has inside this FMU (the adapter imports it by this name)."""
        return f"{self.package}_fmi_glue"

    @property
    def script_path(self) -> Path:
        return FMU_SRC / self.script

    @property
    def package_path(self) -> Path:
        return model_package_dir(self.package)

    def sources(self) -> list[Path]:
        files = [self.script_path, Path(__file__).resolve(), GLUE, LOADER_SRC, PYTHON_START_SRC]
        files += [p for p in self.package_path.rglob("*") if p.is_file() and "__pycache__" not in p.parts]
        return files


FMUS = (
    FmuSource("CrazyfliePlant", "CrazyfliePlant.py", "crazyflie_plant"),
    FmuSource("CrazyflieController", "CrazyflieController.py", "crazyflie_twin"),
)

# SI base-unit exponents (FMI 2.0 BaseUnit attributes) and factors, for the units the adapters declare.
_BASE_UNITS: dict[str, dict[str, str]] = {
    "1": {},
    "m": {"m": "1"},
    "m/s": {"m": "1", "s": "-1"},
    "m/s2": {"m": "1", "s": "-2"},
    "s": {"s": "1"},
    "kg": {"kg": "1"},
    "kg.m2": {"kg": "1", "m": "2"},
    "rad": {"rad": "1"},
    "rad/s": {"rad": "1", "s": "-1"},
    "deg": {"rad": "1", "factor": "0.017453292519943295"},
    "deg/s": {"rad": "1", "s": "-1", "factor": "0.017453292519943295"},
    "V": {"kg": "1", "m": "2", "s": "-3", "A": "-1"},
    "A": {"A": "1"},
    "Ohm": {"kg": "1", "m": "2", "s": "-3", "A": "-2"},
    "N": {"kg": "1", "m": "1", "s": "-2"},
    "N.s2/rad2": {"kg": "1", "m": "1", "rad": "-2"},
    "N.m.s2/rad2": {"kg": "1", "m": "2", "rad": "-2"},
    "rad/s/1": {"rad": "1", "s": "-1"},
    "rpm": {"rad": "1", "s": "-1", "factor": "0.10471975511965977"},
    "1/s": {"s": "-1"},
    "m2": {"m": "2"},
    "kg/m3": {"kg": "1", "m": "-3"},
    "kg/rad": {"kg": "1", "rad": "-1"},
    "N.m": {"kg": "1", "m": "2", "s": "-2"},
    "W": {"kg": "1", "m": "2", "s": "-3"},
}


FittedPlant = tuple[str, dict[str, Any]]  # (base preset, plant parameter -> value) of a params.json


class BuildError(RuntimeError):
    """The adapter's variable table cannot be turned into a valid FMU."""


def stage(script: Path, folder: Path, modules: dict[str, Path], packages: list[Path] = ()) -> list[Path]:
    """Copy an adapter, the modules it imports under FMU-specific names (name -> source file; fmi_glue.py
    among them) and its packages into folder, the layout the FMU ships in resources/. Returns the project
    files for pythonfmu; the staged script is folder/script.name.

    Each FMU gets its own name for the modules it shares with others: two FMUs in one Python process share
    sys.modules, and a module shipped by both under one name would be loaded once, from whichever FMU came
    first (PythonFMU #228)."""
    folder.mkdir(parents=True)
    shutil.copy2(script, folder / script.name)
    for name, source in modules.items():
        shutil.copy2(source, folder / f"{name}.py")
    for package in packages:
        shutil.copytree(package, folder / package.name, ignore=shutil.ignore_patterns("__pycache__"))
    return [*(folder / f"{name}.py" for name in modules), *(folder / p.name for p in packages)]


def adapter_units(script: Path, class_name: str) -> dict[str, str]:
    """The UNITS table of a staged adapter's class (its folder is put on sys.path while it loads)."""
    spec = importlib.util.spec_from_file_location(f"_adapter_{class_name}", script)
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(script.parent))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(script.parent))
    cls = getattr(module, class_name, None)
    if cls is None:
        raise BuildError(f"{script.name}: no class named {class_name}")
    units = getattr(cls, "UNITS", None)
    if not isinstance(units, dict):
        raise BuildError(f"{script.name}: class {class_name} has no UNITS dict")
    return units


def fix_model_description(xml: bytes, units: dict[str, str], fmu_name: str) -> bytes:
    """Add units, UnitDefinitions and output dependencies; refuse variables FMI 2.0 forbids."""
    root = ET.fromstring(xml)
    model_variables = root.find("ModelVariables")
    used_units: list[str] = []
    for sv in model_variables.findall("ScalarVariable"):
        name = sv.get("name")
        typed = sv[0]
        if typed.tag == "Real":
            unit = units.get(name)
            if unit is None:
                raise BuildError(f"{fmu_name}: Real variable '{name}' has no unit in UNITS")
            typed.set("unit", unit)
            if unit not in used_units:
                used_units.append(unit)
        elif typed.tag in ("Integer", "Boolean"):
            variability = sv.get("variability", "continuous")
            if variability == "continuous":
                raise BuildError(
                    f"{fmu_name}: {typed.tag} variable '{name}' must declare a discrete, fixed or "
                    "tunable variability (FMI 2.0 forbids continuous)"
                )
    if used_units:
        # FMI 2.0 schema order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
        index = list(root).index(root.find("CoSimulation")) + 1
        root.insert(index, unit_definitions(used_units))
    outputs = root.find("ModelStructure/Outputs")
    if outputs is not None:
        for unknown in outputs.findall("Unknown"):
            unknown.set("dependencies", "")
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def unit_definitions(units: list[str]) -> ET.Element:
    """<UnitDefinitions> of the units in order, each with its SI BaseUnit where _BASE_UNITS has one."""
    unit_defs = ET.Element("UnitDefinitions")
    for unit in units:
        unit_el = ET.SubElement(unit_defs, "Unit", {"name": unit})
        base = _BASE_UNITS.get(unit)
        if base:
            ET.SubElement(unit_el, "BaseUnit", base)
    return unit_defs


def edit_model_description(path: Path, edit: Any) -> None:
    """Apply edit(xml_bytes) -> xml_bytes to the modelDescription.xml of the FMU at path, in place."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit(data)
            dst.writestr(item.filename, data)
    path.write_bytes(buffer.getvalue())


def rewrite_model_description(path: Path, units: dict[str, str], fmu_name: str) -> None:
    """Apply fix_model_description to the FMU at path, in place (also used for test and benchmark FMUs)."""
    edit_model_description(path, lambda xml: fix_model_description(xml, units, fmu_name))
    # pythonfmu 0.7.0's export library frees its Python state twice at exit (tools/pythonfmu_export)
    patch_fmu(path)


def _pythonfmu_has_binaries() -> bool:
    import pythonfmu

    return (Path(pythonfmu.__file__).parent / "resources" / "binaries").is_dir()


def _build_in_subprocess(
    source: FmuSource, dest: Path, fitted: FittedPlant | None = None, controller: int | None = None
) -> Path:
    code = (
        "import sys; from pathlib import Path; from harness.build import FMUS, build_fmu; "
        f"build_fmu(next(s for s in FMUS if s.name == {source.name!r}), Path({str(dest)!r}), {fitted!r}, "
        f"{controller!r})"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"building {source.name} in a fresh process failed: {proc.stderr.strip()[-500:]}")
    return dest / f"{source.name}.fmu"


def _write_documentation(source: FmuSource, folder: Path) -> None:
    """documentation/index.html (FMI 2.0 section 2.4): the model package's README, for users of any tool."""
    readme = source.package_path / "README.md"
    text = readme.read_text(encoding="utf-8") if readme.exists() else f"{source.name}: no README."
    folder.mkdir(parents=True)
    (folder / "index.html").write_text(
        '<!DOCTYPE html>\n<html><head><meta charset="utf-8">'
        f"<title>{html.escape(source.name)}</title></head><body>\n"
        f"<h1>{html.escape(source.name)}.fmu</h1>\n"
        "<p>Crazyflie 2.1 digital twin, FMI 2.0 co-simulation (crazyflie-fmi-twin, GPL-3.0-or-later). "
        "The model's documentation follows as written for the project (Markdown).</p>\n"
        f"<pre>{html.escape(text)}</pre>\n</body></html>\n",
        encoding="utf-8",
    )


def _write_fitted(package: Path, fitted: FittedPlant) -> None:
    """crazyflie_plant/fitted.py of a `cfsim build --params` plant: its preset "fitted" and default."""
    base, values = fitted
    (package / "fitted.py").write_text(
        '"""Fitted plant parameters (cfsim build --params): the FMU\'s default preset "fitted"."""\n\n'
        f"FITTED_BASE = {base!r}\nFITTED_VALUES = {dict(values)!r}\n",
        encoding="utf-8",
    )


def write_controller_default(folder: Path, package: str, controller: int) -> Path:
    """<package>_controller_default.py beside the staged adapter, for a controller FMU whose `controller`
    parameter starts at another controller than the PID (cfsim check --stabilizer-controller). A top-level
    module with the FMU's own name, as the glue (PythonFMU #228): a module inside the model package would be
    hidden wherever the host process already has that package (an editable install, a loaded FMU)."""
    path = folder / f"{package}_controller_default.py"
    path.write_text(
        '"""The controller FMU\'s default stabilizer.controller (a build option)."""\n\n'
        f"CONTROLLER = {int(controller)!r}\n",
        encoding="utf-8",
    )
    return path


def build_fmu(
    source: FmuSource, dest: Path = DIST, fitted: FittedPlant | None = None, controller: int | None = None
) -> Path:
    """Build one FMU into dest and return its path. fitted: (preset, values) for the plant FMU's default
    preset "fitted" (cfsim build --params): its declared start values are then the fitted ones. controller:
    the controller FMU's default stabilizer.controller (its start value), the PID when None."""
    if not source.script_path.exists():
        raise BuildError(f"adapter script missing: {source.script_path.relative_to(REPO)}")
    dest = Path(dest).resolve()
    if not _pythonfmu_has_binaries() or (fitted is not None and "crazyflie_plant" in sys.modules):
        # A pythonfmu FMU loaded in this process put its bundled pythonfmu copy, which has no wrapper
        # binaries, first on sys.path; building with it would give FMUs without binaries. And pythonfmu
        # reads the variables by importing the staged adapter: a crazyflie_plant already imported here
        # would hide the staged one with its fitted.py.
        return _build_in_subprocess(source, dest, fitted, controller)
    from pythonfmu import FmuBuilder

    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="cfsim_build_") as tmp:
        staged = Path(tmp) / "stage"
        project_files = stage(source.script_path, staged, {source.glue: GLUE}, [source.package_path])
        if fitted is not None and source.package == "crazyflie_plant":
            _write_fitted(staged / source.package, fitted)
        if controller is not None and source.package == "crazyflie_twin":
            project_files.append(write_controller_default(staged, source.package, controller))
        units = adapter_units(staged / source.script, source.name)
        docs = Path(tmp) / "documentation"
        _write_documentation(source, docs)
        built = FmuBuilder.build_FMU(
            staged / source.script,
            dest=Path(tmp) / "fmu",
            project_files=project_files,
            documentation_folder=docs,
            canGetAndSetFMUstate=True,
            canSerializeFMUstate=True,
        )
        rewrite_model_description(Path(built), units, source.name)
        # The project's loader as the FMU's binary: no environment needed in hosts that are not Python.
        install_loader(Path(built), source.name)
        target = dest / f"{source.name}.fmu"
        target.write_bytes(Path(built).read_bytes())
    return target


def build_all(dest: Path | str = DIST, fitted: FittedPlant | None = None) -> list[Path]:
    """Build every FMU of the project into dest (default dist/), and the SSP system file of the two;
    fitted: (preset, values) of a params.json for the plant FMU's defaults."""
    from harness.cosim.ssp import write_system_ssp

    fmus = [build_fmu(source, Path(dest), fitted) for source in FMUS]
    return fmus + [write_system_ssp(fmus[0], fmus[1], Path(dest))]


def is_stale(source: FmuSource, fmu: Path) -> bool:
    if not fmu.exists():
        return True
    built = fmu.stat().st_mtime
    return any(p.stat().st_mtime > built for p in source.sources())


def ensure_built(dest: Path | str = DIST, controller: int | None = None) -> dict[str, Path]:
    """Build the FMUs that are missing or older than their sources; return name -> path. controller: the
    controller FMU's default stabilizer.controller (keep such FMUs in a folder of their own)."""
    dest = Path(dest)
    paths = {}
    for source in FMUS:
        fmu = dest / f"{source.name}.fmu"
        if is_stale(source, fmu):
            print(
                f"building {fmu.relative_to(REPO) if fmu.is_relative_to(REPO) else fmu} ...", file=sys.stderr
            )
            build_fmu(source, dest, controller=controller)
        paths[source.name] = fmu
    return paths
