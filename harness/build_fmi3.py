"""The FMI 3.0 editions of the two FMUs, built with pythonfmu3 from the same adapters and model packages.

The adapters (fmu_src/*.py) and fmi_glue.py are the FMI 2.0 ones: the glue picks pythonfmu3 when the FMU
ships it (fmi_glue.FMI3), and the types of the io.py tables map one to one (Real -> Float64, Integer ->
Int32, Boolean, String). What differs is staged here:

- every module shipped gets a name of the 3.0 edition's own (crazyflie_plant -> crazyflie_plant_fmi3, the
  adapter script CrazyfliePlant_fmi3.py), so that a 2.0 and a 3.0 edition can run in one Python process
  (PythonFMU #228: two FMUs shipping one module name share it); the model classes keep their names;
- pythonfmu3 finds the model class by the text `Fmi3Slave` in its base list, which the staged adapter gets;
- the modelDescription gets what pythonfmu3 leaves out, as for 2.0: units and UnitDefinitions, empty output
  dependencies, and min/max on the Int32 variables that hold uint16 values (the adapter's RANGES).

The binary is the project's FMI 3.0 loader (harness/fmu_loader_src/fmi3_loader.c, harness.fmu_loader), with
pythonfmu3's wrapper beside it as binaries/x86_64-linux/pythonfmu3-export.so.
"""

from __future__ import annotations

import re
import sys
import tempfile
from pathlib import Path
from xml.etree import ElementTree as ET

from harness.build import (
    GLUE,
    BuildError,
    FittedPlant,
    FmuSource,
    _write_documentation,
    _write_fitted,
    adapter_units,
    edit_model_description,
    stage,
    unit_definitions,
    write_controller_default,
)
from harness.fmu_loader import LOADER3_SRC, PYTHON_START_SRC, install_loader

EDITION = "fmi3"


def staged_package(source: FmuSource) -> str:
    return f"{source.package}_{EDITION}"


def adapter_text(text: str, source: FmuSource) -> str:
    """The adapter script with the 3.0 edition's module names and the base list pythonfmu3 looks for."""
    package, renamed = source.package, staged_package(source)
    replacements = [
        (f"import {source.glue} as glue", f"import {renamed}_fmi_glue as glue", 1),
        (f'MODEL_PACKAGE = "{package}"', f'MODEL_PACKAGE = "{renamed}"', 1),
        (f"class {source.name}(glue.Slave):", f"class {source.name}(glue.Slave, glue.Fmi3Slave):", 1),
    ]
    for old, new, count in replacements:
        if text.count(old) != count:
            raise BuildError(f"{source.script}: expected {count} x {old!r} to stage the FMI 3.0 edition")
        text = text.replace(old, new)
    imports = re.compile(rf"^from {package}(\.| )", re.MULTILINE)
    if not imports.search(text):
        raise BuildError(f"{source.script}: imports nothing from {package}")
    return imports.sub(lambda m: f"from {renamed}{m.group(1)}", text)


def _stage3(
    source: FmuSource, folder: Path, fitted: FittedPlant | None, controller: int | None = None
) -> tuple[Path, list[Path]]:
    renamed = staged_package(source)
    project = stage(source.script_path, folder, {f"{renamed}_fmi_glue": GLUE}, [])
    script = folder / f"{source.name}_{EDITION}.py"
    (folder / source.script).unlink()
    script.write_text(adapter_text(source.script_path.read_text(encoding="utf-8"), source), encoding="utf-8")
    import shutil

    shutil.copytree(source.package_path, folder / renamed, ignore=shutil.ignore_patterns("__pycache__"))
    if fitted is not None and source.package == "crazyflie_plant":
        _write_fitted(folder / renamed, fitted)
    extra = []
    if controller is not None and source.package == "crazyflie_twin":
        extra.append(write_controller_default(folder, renamed, controller))
    return script, [*project, folder / renamed, *extra]


def fix_model_description3(
    xml: bytes, units: dict[str, str], ranges: dict[str, tuple[int, int]], fmu_name: str
) -> bytes:
    """Units, UnitDefinitions, output dependencies and Int32 ranges; refuse continuous Int32/Boolean."""
    root = ET.fromstring(xml)
    used: list[str] = []
    for var in root.find("ModelVariables"):
        name = var.get("name")
        if var.tag == "Float64":
            unit = "s" if var.get("causality") == "independent" else units.get(name)
            if unit is None:
                raise BuildError(f"{fmu_name}: Float64 variable '{name}' has no unit in UNITS")
            var.set("unit", unit)
            if unit not in used:
                used.append(unit)
        elif var.tag in ("Int32", "Boolean"):
            if var.get("variability") == "continuous":
                raise BuildError(f"{fmu_name}: {var.tag} variable '{name}' cannot be continuous (FMI 3.0)")
            if var.tag == "Int32" and name in ranges:
                low, high = ranges[name]
                var.set("min", str(low))
                var.set("max", str(high))
    for stale in root.findall("UnitDefinitions"):
        root.remove(stale)
    if used:
        # FMI 3.0 schema order: ModelExchange, CoSimulation, ScheduledExecution, UnitDefinitions, ...
        index = list(root).index(root.find("CoSimulation")) + 1
        root.insert(index, unit_definitions(used))
    for output in root.iterfind("ModelStructure/Output"):
        output.set("dependencies", "")
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _adapter_ranges(script: Path, class_name: str) -> dict[str, tuple[int, int]]:
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"_adapter3_{class_name}", script)
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(script.parent))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(script.parent))
    return dict(getattr(getattr(module, class_name), "RANGES", {}))


def build_fmu3(
    source: FmuSource, dest: Path, fitted: FittedPlant | None = None, controller: int | None = None
) -> Path:
    """Build the FMI 3.0 edition of one FMU into dest/<name>.fmu."""
    try:
        from pythonfmu3 import FmuBuilder
    except ImportError:
        raise BuildError("the FMI 3.0 editions need pythonfmu3 (pip install pythonfmu3==0.3.4)") from None
    import pythonfmu3

    if not (Path(pythonfmu3.__file__).parent / "resources" / "binaries").is_dir() or (
        fitted is not None and staged_package(source) in sys.modules
    ):
        # as harness.build.build_fmu: an FMU run in this process put its runtime copy (no binaries) first
        return _build3_in_subprocess(source, dest, fitted, controller)
    dest = Path(dest).resolve()
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="cfsim_build3_") as tmp:
        script, project_files = _stage3(source, Path(tmp) / "stage", fitted, controller)
        # The glue picks pythonfmu3 when a pythonfmu3 folder sits beside it, as in the built FMU; the units
        # and ranges are read from the staged adapter with one there too.
        (script.parent / "pythonfmu3").symlink_to(Path(pythonfmu3.__file__).parent, target_is_directory=True)
        try:
            units = adapter_units(script, source.name)
            ranges = _adapter_ranges(script, source.name)
        finally:
            (script.parent / "pythonfmu3").unlink()
        docs = Path(tmp) / "documentation"
        _write_documentation(source, docs)
        built = Path(
            FmuBuilder.build_FMU(
                script,
                dest=Path(tmp) / "fmu",
                project_files=project_files,
                documentation_folder=docs,
                canGetAndSetFMUState=True,
                canSerializeFMUState=True,
            )
        )
        edit_model_description(built, lambda xml: fix_model_description3(xml, units, ranges, source.name))
        # the project's FMI 3.0 loader as the binary, as in the 2.0 edition: no environment needed
        install_loader(built, source.name, fmi=3)
        target = dest / f"{source.name}.fmu"
        target.write_bytes(built.read_bytes())
    return target


def _build3_in_subprocess(
    source: FmuSource, dest: Path, fitted: FittedPlant | None, controller: int | None = None
) -> Path:
    import subprocess

    from harness.build import REPO

    code = (
        "from pathlib import Path; from harness.build import FMUS; "
        "from harness.build_fmi3 import build_fmu3; "
        f"build_fmu3(next(s for s in FMUS if s.name == {source.name!r}), Path({str(dest)!r}), {fitted!r}, "
        f"{controller!r})"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"building {source.name} (FMI 3.0) in a fresh process failed: {proc.stderr[-500:]}")
    return Path(dest) / f"{source.name}.fmu"


def build_all3(dest: Path | str, fitted: FittedPlant | None = None) -> list[Path]:
    """Both FMUs' FMI 3.0 editions into dest."""
    from harness.build import FMUS

    return [build_fmu3(source, Path(dest), fitted) for source in FMUS]


def ensure_built3(dest: Path | str, controller: int | None = None) -> dict[str, Path]:
    """The FMI 3.0 editions in dest, built when missing or older than their sources; name -> path.
    controller: the controller FMU's default stabilizer.controller (harness.build.ensure_built)."""
    from harness.build import FMUS

    dest = Path(dest)
    paths = {}
    for source in FMUS:
        fmu = dest / f"{source.name}.fmu"
        if not fmu.exists() or any(
            p.stat().st_mtime > fmu.stat().st_mtime
            for p in [*source.sources(), Path(__file__).resolve(), LOADER3_SRC, PYTHON_START_SRC]
        ):
            print(f"building {fmu} ...", file=sys.stderr)
            build_fmu3(source, dest, controller=controller)
        paths[source.name] = fmu
    return paths
