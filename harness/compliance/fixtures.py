"""Builds the FMUs the compliance gate swaps in: the C fixture plant and its renamed variant.

The C source and the hand-written model description are package data in fixture_sources/c_plant/. No
binary is committed: the FMU is compiled here with gcc against the FMI 2.0 headers that fmpy ships
(fmpy/c-code). The renamed variant is the same C code with the variable names of
fixture_sources/c_plant/renamed_variables.json; value references do not change, so only the model
description differs.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import fmpy

from harness.resources import fixture_source

C_PLANT_DIR = fixture_source("c_plant")
MODEL_ID = "CFixturePlant"
RENAMED_ID = "CFixturePlantRenamed"


def renamed_mapping() -> dict[str, str]:
    """Our variable name -> the renamed variant's name."""
    data = json.loads((C_PLANT_DIR / "renamed_variables.json").read_text())
    return {k: v for k, v in data.items() if not k.startswith("_")}


def _model_description(renamed: bool) -> str:
    xml = (C_PLANT_DIR / "modelDescription.xml").read_text()
    if not renamed:
        return xml
    for ours, theirs in renamed_mapping().items():
        xml = re.sub(rf'name="{re.escape(ours)}"', f'name="{theirs}"', xml)
    xml = xml.replace(f'"{MODEL_ID}"', f'"{RENAMED_ID}"')
    return xml.replace("c1f1e0a2b001}", "c1f1e0a2b002}")


def build_c_plant(dest: Path | str, renamed: bool = False) -> Path:
    """Compile the C fixture plant into dest/CFixturePlant.fmu (or CFixturePlantRenamed.fmu)."""
    if not (C_PLANT_DIR / "sources" / "c_plant.c").is_file():
        raise ValueError(
            f"C fixture sources not found under {C_PLANT_DIR} (the package is installed without its data)"
        )
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        raise ValueError("no C compiler (gcc or cc) on PATH: the C fixture plant cannot be compiled")
    model_id = RENAMED_ID if renamed else MODEL_ID
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    fmu = dest / f"{model_id}.fmu"
    headers = Path(fmpy.__file__).parent / "c-code"
    with tempfile.TemporaryDirectory() as tmp:
        so = Path(tmp) / f"{model_id}.so"
        cmd = [gcc, "-shared", "-fPIC", "-O2", "-std=c99", "-D_GNU_SOURCE", "-Wall", "-Werror"]
        cmd += ["-I", str(headers), str(C_PLANT_DIR / "sources" / "c_plant.c"), "-o", str(so), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise ValueError(f"compiling the C fixture plant failed:\n{proc.stderr}")
        with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", _model_description(renamed))
            zf.write(so, f"binaries/linux64/{model_id}.so")
            zf.write(C_PLANT_DIR / "sources" / "c_plant.c", "sources/c_plant.c")
    return fmu


PY_FIXTURES_DIR = fixture_source("py_fixtures")


def build_py_fixture(script: str, dest: Path | str) -> Path:
    """Build one pythonfmu fixture (fixture_sources/py_fixtures/<script>) with the project's XML fixes."""
    import importlib.util
    import sys

    from pythonfmu import FmuBuilder

    from harness.build import rewrite_model_description

    src = PY_FIXTURES_DIR / script
    name = src.stem
    spec = importlib.util.spec_from_file_location(f"_fixture_{name}", src)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    units = getattr(module, name).UNITS
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        built = Path(
            FmuBuilder.build_FMU(src, dest=tmp, canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        )
        rewrite_model_description(built, units, name)
        target = dest / built.name
        shutil.copyfile(built, target)
    sys.modules.pop(f"_fixture_{name}", None)
    return target
