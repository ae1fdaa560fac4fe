"""What a non-editable install needs: the shipped code reads nothing from the clone, and the wheel carries
every file that the product reads at run time (the flight logs, the gate's fixture sources, the FMU sources).

The full check, a fresh venv with `pip install .` then `cfsim validate` and `cfsim check` from another
directory, takes minutes; the wheel's file list is what that check depends on and is tested here.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from harness import resources

REPO = Path(__file__).resolve().parents[1]
SHIPPED = [p for p in (REPO / "harness").rglob("*.py") if "fixture_sources" not in p.parts]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_shipped_code_does_not_reach_into_the_clone(path):
    text = path.read_text()
    assert not re.search(r"""["']tests["']|tests/fixtures""", text), "reads tests/ at run time"
    assert not re.search(r"""/ ["']data["']""", text), "reads the clone's data/ folder"


def test_resources_point_at_the_shipped_files():
    assert resources.data_file("flight230_validation.csv").is_file()
    assert (resources.fixture_source("c_plant") / "sources" / "c_plant.c").is_file()
    assert (resources.fixture_source("c_host") / "fmi2_host.c").is_file()
    adapters = resources.fmu_sources_dir()
    assert {"CrazyfliePlant.py", "CrazyflieController.py"} <= {p.name for p in adapters.glob("*.py")}
    assert (resources.model_package_dir("crazyflie_plant") / "io.py").is_file()


def test_the_wheel_carries_every_run_time_file(tmp_path):
    # Built from a copy of the files git knows, as a clean clone has them: a development tree's egg-info
    # would otherwise add files that pyproject.toml forgot. pip builds in an isolated environment.
    listed = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO, capture_output=True, text=True, check=True
    ).stdout.splitlines()
    src = tmp_path / "src"
    for name in listed:
        if (REPO / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, src / name)
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(src)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    with zipfile.ZipFile(next(tmp_path.glob("*.whl"))) as wheel:
        names = set(wheel.namelist())
    expected = [f"cfsim_fmu_src/{p.name}" for p in (REPO / "fmu_src").glob("*.py")]
    for folder in ("harness/data", "harness/compliance/fixture_sources"):
        for p in (REPO / folder).rglob("*"):
            if p.is_file() and "__pycache__" not in p.parts:
                expected.append(str(p.relative_to(REPO)))
    for model in ("crazyflie_plant", "crazyflie_twin"):
        expected += [f"{model}/{p.name}" for p in (REPO / "fmu_src" / model).glob("*.py")]
    expected += [f"benchmarks/floor_fmus/{p.name}" for p in (REPO / "benchmarks" / "floor_fmus").glob("*.py")]
    expected.append("harness/validation/replay.js")  # the report's replay reads it at run time
    missing = sorted(set(expected) - names)
    assert not missing, f"not in the wheel: {missing}"
