"""The project's loader as each FMU's binary: the FMUs run in C hosts started with an empty environment, and
every way the loader can fail is said through the FMI logger before fmi2Instantiate returns NULL.

The hosts are the gate's (harness/compliance/fixture_sources/c_host/): they print each logger message as
"log [instance] status N: ...". The expected sentences come from the cases themselves (the folder that was
searched, the version that was found, the module that does not exist), not from the loader's code.
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from harness.compliance.host import LoopHost, compile_host, master_z, run_empty_env, single_command
from harness.fmu_loader import CONFIG_NAME, compiler, shared_libpython
from harness.pythonfmu_export import FIXED_SHA256, WRAPPER_NAME

pytestmark = pytest.mark.skipif(shared_libpython() is None, reason="this Python has no shared libpython")


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    return compile_host(tmp_path_factory.mktemp("host"))


def _unzipped(fmu: Path, dest: Path):
    md = read_model_description(str(fmu), validate=False)
    return Path(extract(str(fmu), unzipdir=str(dest))), md


def _run(host: Path, folder: Path, md, steps: int = 10, env: dict[str, str] | None = None):
    return run_empty_env(single_command(host, str(folder), md, steps), env)


def _logged(run) -> list[str]:
    return [ln for ln in run.stdout.splitlines() if ln.startswith("log [")]


def test_the_fmu_binary_is_the_loader_and_needs_only_libc(built_fmus, tmp_path):
    for name, fmu in built_fmus.items():
        with zipfile.ZipFile(fmu) as z:
            loader = z.read(f"binaries/linux64/{name}.so")
            wrapper = z.read(f"binaries/linux64/{WRAPPER_NAME}")
            config = z.read(f"resources/{CONFIG_NAME}").decode()
        # pythonfmu's wrapper with the exit fix, renamed; the loader is something else
        assert hashlib.sha256(wrapper).hexdigest() == FIXED_SHA256
        assert loader[:4] == b"\x7fELF" and loader != wrapper
        assert f"libpython={shared_libpython()}" in config.splitlines()
        assert f"python_version={sys.version_info[0]}.{sys.version_info[1]}" in config.splitlines()
        if shutil.which("readelf"):
            (tmp_path / "loader.so").write_bytes(loader)
            cmd = ["readelf", "-d", str(tmp_path / "loader.so")]
            dyn = subprocess.run(cmd, capture_output=True, text=True).stdout.splitlines()
            needed = sorted(ln.split("[")[1].rstrip("]") for ln in dyn if "(NEEDED)" in ln)
            assert set(needed) <= {"libc.so.6", "libdl.so.2", "libpthread.so.0"}, needed


@pytest.mark.parametrize("name", ["CrazyfliePlant", "CrazyflieController"])
def test_each_fmu_runs_1000_steps_in_a_c_host_with_an_empty_environment(name, built_fmus, host, tmp_path):
    folder, md = _unzipped(built_fmus[name], tmp_path / name)
    run = _run(host, folder, md, steps=1000)
    assert (run.returncode, run.stdout.splitlines()[-1:]) == (0, ["ok"]), run.stdout + run.stderr


def test_the_closed_loop_in_c_under_env_i_equals_the_master_bit_for_bit(built_fmus, tmp_path):
    from harness.cosim.ssp import write_system_ssp

    plant, ctrl = built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"]
    ssp = write_system_ssp(plant, ctrl, tmp_path / "CrazyflieSystem.ssp")
    (tmp_path / "work").mkdir()
    run = LoopHost.from_ssp(ssp, tmp_path / "work").run(steps=10_000)
    assert run.returncode == 0, run.stdout
    # The start-value setpoint is a hover at 0.5 m; after 10 s the loop is within 2 cm of it
    assert abs(run.z - 0.5) < 0.02
    assert run.z == master_z(plant, ctrl, 10.0)


def test_no_libpython_says_where_it_looked(built_fmus, host, tmp_path):
    folder, md = _unzipped(built_fmus["CrazyfliePlant"], tmp_path / "fmu")
    empty = tmp_path / "no python here"
    empty.mkdir()
    run = _run(host, folder, md, env={"CFSIM_LIBPYTHON": str(empty)})
    assert run.returncode != 0
    (line,) = _logged(run)
    assert "no libpython found" in line and f"{empty}/libpython3.*.so.1.0" in line, line
    assert "fmi2Instantiate returned NULL" in run.stdout


def test_a_python_without_numpy_is_named(built_fmus, host, tmp_path):
    folder, md = _unzipped(built_fmus["CrazyflieController"], tmp_path / "fmu")
    # The recorded interpreter with the recorded path minus the folder that holds numpy.
    import numpy

    numpy_home = str(Path(numpy.__file__).resolve().parents[1])
    config = folder / "resources" / CONFIG_NAME
    lines = config.read_text().splitlines()
    assert f"path={numpy_home}" in lines
    config.write_text("\n".join(ln for ln in lines if ln != f"path={numpy_home}") + "\n")
    run = _run(host, folder, md)
    assert run.returncode != 0
    (line,) = _logged(run)
    assert "cannot import numpy" in line and "No module named 'numpy'" in line, line
    assert str(shared_libpython()) in line and sys.version.split()[0] in line, line


def test_a_model_import_error_gives_the_tracebacks_last_line(built_fmus, host, tmp_path):
    folder, md = _unzipped(built_fmus["CrazyflieController"], tmp_path / "fmu")
    init = folder / "resources" / "crazyflie_twin" / "__init__.py"
    init.write_text(init.read_text() + "\nimport cfsim_no_such_module\n")
    run = _run(host, folder, md)
    assert run.returncode != 0
    (line,) = _logged(run)
    assert line.endswith("ModuleNotFoundError: No module named 'cfsim_no_such_module'"), line
    assert "CrazyflieController" in line


def test_a_python_older_than_the_models_need_is_a_version_mismatch(built_fmus, host, tmp_path):
    # A library that answers Py_GetVersion as CPython 3.9 does ("3.9.18 (main, ...) [GCC ...]"): the loader
    # must refuse it from its version before it initialises anything.
    stub_c = tmp_path / "stub.c"
    version = "3.9.18 (main, Jan  1 2024) [GCC 12.2.0]"
    stub_c.write_text(f'const char *Py_GetVersion(void) {{ return "{version}"; }}\n')
    stub = tmp_path / "libpython3.9.so.1.0"
    subprocess.run([compiler(), "-shared", "-fPIC", str(stub_c), "-o", str(stub)], check=True)
    folder, md = _unzipped(built_fmus["CrazyfliePlant"], tmp_path / "fmu")
    run = _run(host, folder, md, env={"CFSIM_LIBPYTHON": str(stub)})
    assert run.returncode != 0
    (line,) = _logged(run)
    assert "version mismatch" in line and "3.10 or newer" in line and f"{stub} is Python 3.9" in line, line


def test_the_fmi3_pair_flies_in_c_under_env_i_bit_for_bit_as_the_master(built_fmus3, tmp_path):
    from harness.cosim.ssp import default_connections

    plant, ctrl = built_fmus3["CrazyfliePlant"], built_fmus3["CrazyflieController"]
    with zipfile.ZipFile(plant) as z:
        names = z.namelist()
    assert {"binaries/x86_64-linux/CrazyfliePlant.so", "binaries/x86_64-linux/pythonfmu3-export.so"} <= set(
        names
    )
    run = LoopHost(plant, ctrl, default_connections(), tmp_path).run(steps=10_000)
    assert run.returncode == 0, run.stdout
    assert abs(run.z - 0.5) < 0.02
    assert run.z == master_z(plant, ctrl, 10.0)


def test_the_fmi3_loader_says_why_through_log_message(built_fmus3, tmp_path):
    from harness.cosim.ssp import default_connections

    plant, ctrl = built_fmus3["CrazyfliePlant"], built_fmus3["CrazyflieController"]
    empty = tmp_path / "empty"
    empty.mkdir()
    (tmp_path / "w").mkdir()
    run = LoopHost(plant, ctrl, default_connections(), tmp_path / "w").run(
        steps=10, extra_env={"CFSIM_LIBPYTHON": str(empty)}
    )
    assert run.returncode != 0
    line = _logged(run)[0]
    assert line.startswith("log [plant] status 3: fmi3InstantiateCoSimulation: no libpython found"), line
    assert f"{empty}/libpython3.*.so.1.0" in line


def test_the_fmi3_loader_gives_the_models_import_error(built_fmus3, tmp_path):
    from harness.cosim.ssp import default_connections

    plant, ctrl = built_fmus3["CrazyfliePlant"], built_fmus3["CrazyflieController"]
    host = LoopHost(plant, ctrl, default_connections(), tmp_path)
    init = tmp_path / "controller" / "resources" / "crazyflie_twin_fmi3" / "__init__.py"
    init.write_text(init.read_text() + "\nimport cfsim_no_such_module\n")
    run = host.run(steps=10)
    assert run.returncode != 0
    lines = [ln for ln in _logged(run) if ln.startswith("log [controller]")]
    assert lines and lines[-1].startswith(
        "log [controller] status 3: fmi3InstantiateCoSimulation: importing the model"
    )
    assert lines[-1].endswith("ModuleNotFoundError: No module named 'cfsim_no_such_module'"), lines
