"""The layering contract ([tool.importlinter] in pyproject.toml) holds, and breaks for the right reason.

The packages are copied into a temporary folder, one import that the contract forbids is written into the
copy, and lint-imports runs there with the project's own contract: it must name the broken contract and the
offending import. The unchanged copy must pass, so a failure is the injected import's doing.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib

REPO = Path(__file__).resolve().parents[1]
PACKAGES = {
    "harness": REPO / "harness",
    **{p: REPO / "fmu_src" / p for p in ("crazyflie_plant", "crazyflie_twin")},
}


def _contract_file(dest: Path) -> Path:
    config = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]
    lines = ["[importlinter]", "root_packages =\n    " + "\n    ".join(config["root_packages"])]
    lines.append(f"include_external_packages = {config['include_external_packages']}")
    for i, contract in enumerate(config["contracts"]):
        lines.append(f"\n[importlinter:contract:{i}]")
        for key, value in contract.items():
            if isinstance(value, list):
                lines.append(f"{key} =\n    " + "\n    ".join(value))
            else:
                lines.append(f"{key} = {value}")
    path = dest / ".importlinter"
    path.write_text("\n".join(lines) + "\n")
    return path


def _lint(tmp_path: Path, module: str | None = None, line: str = "") -> subprocess.CompletedProcess:
    for name, src in PACKAGES.items():
        shutil.copytree(src, tmp_path / name, ignore=shutil.ignore_patterns("__pycache__"))
    if module is not None:
        path = tmp_path / (module.replace(".", "/") + ".py")
        path.write_text(path.read_text() + f"\n{line}  # injected by the test\n")
    config = _contract_file(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    exe = Path(sys.executable).with_name("lint-imports")
    return subprocess.run(
        [str(exe), "--config", str(config), "--no-cache"], cwd=tmp_path, env=env, capture_output=True,
        text=True,
    )  # fmt: skip


def test_the_unchanged_packages_keep_every_contract(tmp_path):
    proc = _lint(tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "0 broken" in proc.stdout


@pytest.mark.parametrize(
    ("module", "line", "contract", "evidence"),
    [
        ("crazyflie_plant.model", "import fmpy", "The model packages import no FMI code",
         "crazyflie_plant.model -> fmpy"),
        ("crazyflie_twin.pid", "import harness.cosim.loop", "The model packages import no FMI code",
         "crazyflie_twin.pid -> harness.cosim.loop"),
        ("harness.cosim.loop", "import harness.validation.metrics", "harness.cosim imports nothing from",
         "harness.cosim.loop -> harness.validation.metrics"),
        ("harness.cosim.recorder", "import harness.run", "The harness is layered",
         "harness.cosim.recorder -> harness.run"),
    ],
)  # fmt: skip
def test_a_forbidden_import_breaks_its_contract(tmp_path, module, line, contract, evidence):
    proc = _lint(tmp_path, module, line)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    broken = [ln for ln in proc.stdout.splitlines() if ln.endswith("BROKEN")]
    # a cosim -> validation import breaks the layers as well: the named contract must be among the broken
    assert any(b.startswith(contract) for b in broken), proc.stdout
    assert evidence in proc.stdout, proc.stdout
