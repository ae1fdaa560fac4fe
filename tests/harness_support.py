"""Stand-in FMUs for the harness tests: the compliance fixtures (C plant, pythonfmu hover controller).

They have the interface of the project's FMUs but simpler models, so the master can be tested without the
real plant and twin. Built into a temporary directory with the project's own build fix-ups (units,
dependencies) applied through harness.build.fix_model_description, and pythonfmu's library replaced by
the one with the exit fix (harness.pythonfmu_export), since pytest loads them in its own process.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

# Imported here, at collection time, on purpose: once a pythonfmu FMU has run in this process, `pythonfmu`
# in sys.modules is the copy the FMU ships under resources/, which has no binaries/ and builds FMUs without
# their shared library.
from pythonfmu import FmuBuilder

from harness.build import edit_model_description
from harness.resources import fixture_source

REPO = Path(__file__).resolve().parents[1]
FIXTURE_CONTROLLER = fixture_source("py_fixtures") / "CfFixtureController.py"


def rewrite_model_description(fmu: Path, edit) -> None:
    """Apply edit(xml_bytes) -> xml_bytes to an FMU's modelDescription.xml in place."""
    edit_model_description(fmu, edit)


def build_pythonfmu(script: Path, dest: Path, units: dict[str, str]) -> Path:
    """Build a pythonfmu script into dest with units and output dependencies written."""
    from harness.build import fix_model_description
    from harness.pythonfmu_export import patch_fmu

    with tempfile.TemporaryDirectory(prefix="cfsim_test_") as tmp:
        built = Path(FmuBuilder.build_FMU(script, dest=tmp))
        rewrite_model_description(built, lambda xml: fix_model_description(xml, units, built.stem))
        patch_fmu(built)
        target = Path(dest) / built.name
        target.write_bytes(built.read_bytes())
    return target


def build_fixture_controller(dest: Path) -> Path:
    import importlib.util

    spec = importlib.util.spec_from_file_location("_cf_fixture_ctrl", FIXTURE_CONTROLLER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return build_pythonfmu(FIXTURE_CONTROLLER, dest, module.CfFixtureController.UNITS)


def build_fixture_plant(dest: Path, renamed: bool = False) -> Path:
    from harness.compliance.fixtures import build_c_plant

    return build_c_plant(dest, renamed=renamed)


PROBES = REPO / "tests" / "fixtures" / "harness"


def build_probe(name: str, dest: Path) -> Path:
    """Build tests/fixtures/harness/<name>.py (ProbePlant or ProbeController) into dest."""
    import importlib.util

    script = PROBES / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"_probe_{name}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return build_pythonfmu(script, dest, getattr(module, name).UNITS)
