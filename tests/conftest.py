"""Shared fixtures: the FMUs are built once per test session (only if missing or stale)."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def built_fmus() -> dict[str, Path]:
    """Paths of dist/CrazyfliePlant.fmu and dist/CrazyflieController.fmu, rebuilt when stale."""
    from harness.build import ensure_built

    return ensure_built()


@pytest.fixture(scope="session")
def built_fmus3() -> dict[str, Path]:
    """The FMI 3.0 editions, dist/fmi3/CrazyfliePlant.fmu and CrazyflieController.fmu, rebuilt when stale."""
    from harness.build import DIST
    from harness.build_fmi3 import ensure_built3

    return ensure_built3(DIST / "fmi3")


@pytest.fixture(scope="session")
def plant_fmu(built_fmus: dict[str, Path]) -> Path:
    return built_fmus["CrazyfliePlant"]


@pytest.fixture(scope="session")
def controller_fmu(built_fmus: dict[str, Path]) -> Path:
    return built_fmus["CrazyflieController"]
