"""Fixtures of the sweep tests: a small grid spec (4 flights of 2 s) and its uninterrupted local run."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

SMALL_GRID = """
[flight]
setpoints = "step_y.csv"
duration_s = {duration}

[config]
release = "2023.11"
preset = "best"

[grid]
"pid_rate.roll_kp" = {kp}
"pid_rate.roll_kd" = [0.0, 2.5]
"""


def write_spec(
    folder: Path, text: str | None = None, duration: float = 2.0, kp: str = "[10.0, 250.0]"
) -> Path:
    """A spec in `folder` (default: the small grid) next to a copy of the example y-step setpoints."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(REPO / "examples" / "step_y.csv", folder / "step_y.csv")
    path = folder / "spec.toml"
    path.write_text(SMALL_GRID.format(duration=duration, kp=kp) if text is None else text)
    return path


def comparable(table):
    """The table without what legitimately differs between runs (wall time)."""
    return table.drop(columns=["wall_s"]).reset_index(drop=True)


@pytest.fixture(scope="session")
def small_spec(tmp_path_factory) -> Path:
    return write_spec(tmp_path_factory.mktemp("small_spec"))


@pytest.fixture(scope="session")
def local_run(small_spec, built_fmus, tmp_path_factory):
    """(output directory, table) of the small grid flown on two local processes, uninterrupted."""
    from harness.sweep import run_sweep

    out = tmp_path_factory.mktemp("local_run") / "out"
    table = run_sweep(small_spec, out=out, jobs=2, progress=False)
    return out, table
