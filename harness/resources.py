"""Where the shipped files are at run time: package data found through importlib.resources, never the clone.

The flight logs (harness/data), the compliance gate's fixture sources (harness/compliance/fixture_sources)
and the FMU sources (the adapters, package `cfsim_fmu_src`, and the model packages) are installed with the
package, so `cfsim` works from a wheel and from any working directory. FMUs that validate and check build
on their own go to a per-user cache directory: $CFSIM_CACHE if set, else $XDG_CACHE_HOME/cfsim, else
~/.cache/cfsim.
"""

from __future__ import annotations

import os
from importlib.resources import files
from importlib.util import find_spec
from pathlib import Path


def _package_dir(package: str) -> Path:
    # The project is installed as plain files (a wheel or an editable install), never zipped, so the
    # resource root is a real directory.
    return Path(str(files(package)))


def data_file(name: str) -> Path:
    """A file the product ships in harness/data (flight logs; harness/data/README.md cites their source)."""
    return _package_dir("harness.data") / name


def fixture_source(name: str) -> Path:
    """A compliance-gate fixture source (C plant, C host, pythonfmu fixtures) shipped with the package."""
    return _package_dir("harness.compliance") / "fixture_sources" / name


def fmu_sources_dir() -> Path:
    """The folder holding the pythonfmu adapter scripts (fmu_src/*.py, installed as `cfsim_fmu_src`)."""
    # fmu_src has no __init__.py (it is no package in the clone), and importlib.resources cannot open a
    # namespace package that an editable install maps; the spec of one adapter module locates the folder
    # in both kinds of install without importing the adapter.
    spec = find_spec("cfsim_fmu_src.CrazyfliePlant")
    if spec is None or spec.origin is None:
        raise FileNotFoundError("the FMU adapter scripts (package cfsim_fmu_src) are not installed")
    return Path(spec.origin).parent


def model_package_dir(package: str) -> Path:
    """The folder of a model package shipped inside an FMU (crazyflie_plant, crazyflie_twin).

    Found without importing it: an FMU loaded into this process imports the copy it ships under the same name,
    and must not be handed one that the harness imported first.
    """
    # find_spec alone is not enough: once an FMU has run in this process, it answers with the copy that FMU
    # extracted to a temporary folder. The installed copy sits beside the adapters (an editable install maps
    # fmu_src/<package>) or beside their package in site-packages (a wheel).
    adapters = fmu_sources_dir()
    for candidate in (adapters / package, adapters.parent / package):
        if (candidate / "__init__.py").is_file():
            return candidate
    spec = find_spec(package)
    if spec is None or spec.origin is None:
        raise FileNotFoundError(f"the model package {package} is not installed")
    return Path(spec.origin).parent


def cache_dir() -> Path:
    """The per-user cache of FMUs built by `cfsim validate` / `cfsim check` when no directory is given."""
    explicit = os.environ.get("CFSIM_CACHE")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "cfsim"


def fmu_cache_dir() -> Path:
    return cache_dir() / "fmus"
