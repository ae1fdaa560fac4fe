"""Build the FMI floor: two trivial pythonfmu FMUs with the real FMUs' interfaces (floor_fmus/).

They are built at benchmark time, into a directory the caller chooses, with the same pythonfmu builder and
the same modelDescription fixes (harness.build.rewrite_model_description) as the real FMUs, so the master
sees the same variables, types, causalities and units.

The build runs in a fresh interpreter: once a process has instantiated a pythonfmu FMU, `pythonfmu` may
resolve to the copy inside that FMU's (deleted) extraction folder, whose builder then writes FMUs without
binaries.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

FLOOR_SRC = Path(__file__).resolve().parent / "floor_fmus"
FLOOR_FMUS = {"plant": "FloorPlant", "controller": "FloorController"}


def build_floor(dest: Path) -> dict[str, Path]:
    """Build FloorPlant.fmu and FloorController.fmu into dest; return {"plant": path, "controller": path}."""
    dest = Path(dest)
    repo = Path(__file__).resolve().parents[1]
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks.floor", str(dest)], cwd=repo, capture_output=True, text=True
    )
    if proc.returncode != 0:
        raise RuntimeError(f"building the floor FMUs failed:\n{proc.stderr.strip()}")
    return {role: dest / f"{class_name}.fmu" for role, class_name in FLOOR_FMUS.items()}


def _build_here(dest: Path) -> dict[str, Path]:
    from pythonfmu import FmuBuilder

    from harness.build import FMU_SRC, GLUE, adapter_units, rewrite_model_description, stage

    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    paths = {}
    for role, class_name in FLOOR_FMUS.items():
        script = FLOOR_SRC / f"{class_name}.py"
        package = {"plant": "crazyflie_plant", "controller": "crazyflie_twin"}[role]
        modules = {f"floor_{role}_fmi_glue": GLUE, f"floor_{role}_io": FMU_SRC / package / "io.py"}
        with tempfile.TemporaryDirectory(prefix="cfsim_floor_") as tmp:
            staged = Path(tmp) / "stage"
            project_files = stage(script, staged, modules)
            units = adapter_units(staged / script.name, class_name)
            built = Path(
                FmuBuilder.build_FMU(
                    staged / script.name, dest=Path(tmp) / "fmu", project_files=project_files
                )
            )
            rewrite_model_description(built, units, class_name)
            target = dest / f"{class_name}.fmu"
            target.write_bytes(built.read_bytes())
        paths[role] = target
    return paths


if __name__ == "__main__":
    _build_here(Path(sys.argv[1]))
