"""pythonfmu 0.7.0's export library with the exit fix (issue 13): what changes, and that hosts exit cleanly.

The unfixed library releases its Python state a second time from a library destructor that glibc runs
after the C++ static destructors. valgrind shows that deterministically as an invalid read in
finalizePythonInterpreter; the abort it causes depends on the heap layout (the controller aborted in 49 of
50 C-host runs of 1000 steps, the plant in none), so the deterministic check is valgrind's.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
import pythonfmu
from fmpy import extract, read_model_description

from harness.compliance.host import _compile, host_environment, libpython
from harness.pythonfmu_export import (
    FIXED_SHA256,
    SYMBOL,
    WRAPPER_NAME,
    ExportLibraryError,
    fixed_library,
    patch_fmu,
    symbol_offset,
)
from harness.resources import fixture_source

ORIGINAL = Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so"
SUPPRESSIONS = fixture_source("c_host") / "valgrind.supp"
# The .fini_array function the fix empties, as `nm -C` lists it in pythonfmu 0.7.0's library.
ON_LIBRARY_UNLOAD_AT = 0x16F30

needs_libpython = pytest.mark.skipif(libpython() is None, reason="this Python has no shared libpython")
needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")


def _original() -> bytes:
    return ORIGINAL.read_bytes()


def test_the_fix_changes_five_bytes_inside_the_library_destructor_only():
    original = _original()
    fixed = fixed_library(original)
    assert symbol_offset(original, SYMBOL) == ON_LIBRARY_UNLOAD_AT
    changed = [i for i, (a, b) in enumerate(zip(original, fixed, strict=True)) if a != b]
    assert changed == list(range(ON_LIBRARY_UNLOAD_AT + 4, ON_LIBRARY_UNLOAD_AT + 9))
    assert fixed_library(fixed) == fixed


@pytest.mark.skipif(shutil.which("objdump") is None, reason="objdump (binutils) is not installed")
def test_the_fixed_library_destructor_returns_instead_of_calling_finalize(tmp_path):
    def disassembly(data: bytes) -> str:
        lib = tmp_path / "lib.so"
        lib.write_bytes(data)
        start, stop = ON_LIBRARY_UNLOAD_AT, ON_LIBRARY_UNLOAD_AT + 9
        cmd = ["objdump", "-d", f"--start-address={start:#x}", f"--stop-address={stop:#x}", str(lib)]
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout

    assert "jmp" in disassembly(_original()) and "finalizePythonInterpreter" in disassembly(_original())
    fixed = disassembly(fixed_library(_original()))
    assert "ret" in fixed and "jmp" not in fixed and "finalizePythonInterpreter" not in fixed


def test_a_library_that_is_not_pythonfmu_070s_is_refused_with_its_hash():
    altered = bytearray(_original())
    altered[0x100] ^= 0xFF
    with pytest.raises(ExportLibraryError, match="SHA-256 [0-9a-f]{64} is not pythonfmu 0.7.0"):
        fixed_library(bytes(altered))
    with pytest.raises(ExportLibraryError, match="not pythonfmu 0.7.0"):
        fixed_library(b"\x7fELF not a library")


def _fake_fmu(path: Path, library: bytes) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
        z.writestr("binaries/linux64/Model.so", library)
        z.writestr("resources/model.py", "x = 1\n")
    return path


def test_patch_fmu_replaces_only_the_linux_library_and_is_idempotent(tmp_path):
    fmu = _fake_fmu(tmp_path / "Model.fmu", _original())
    patch_fmu(fmu)
    with zipfile.ZipFile(fmu) as z:
        assert z.namelist() == ["modelDescription.xml", "binaries/linux64/Model.so", "resources/model.py"]
        assert z.read("binaries/linux64/Model.so") == fixed_library(_original())
        assert z.read("resources/model.py") == b"x = 1\n"
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}
    once = fmu.read_bytes()
    patch_fmu(fmu)
    assert fmu.read_bytes() == once


def test_patch_fmu_refuses_a_foreign_library_and_leaves_the_fmu_as_it_was(tmp_path):
    fmu = _fake_fmu(tmp_path / "Model.fmu", b"some other library")
    before = fmu.read_bytes()
    with pytest.raises(ExportLibraryError, match="Model.fmu: export library with SHA-256"):
        patch_fmu(fmu)
    assert fmu.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["Model.fmu"]
    with zipfile.ZipFile(tmp_path / "NoBinary.fmu", "w") as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
    with pytest.raises(ExportLibraryError, match="NoBinary.fmu: no binaries/linux64"):
        patch_fmu(tmp_path / "NoBinary.fmu")


def _extracted(fmu: Path, library: bytes, dest: Path):
    """The FMU unzipped into dest with `library` (a wrapper) as its binary in place of the project's loader,
    to be run with the documented environment; returns (dir, model description)."""
    md = read_model_description(str(fmu), validate=False)
    folder = Path(extract(str(fmu), unzipdir=str(dest)))
    (folder / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so").write_bytes(library)
    return folder, md


def _host_run(exe: Path, folder: Path, md, steps: int, prefix: tuple[str, ...] = ()):
    cmd = [*prefix, str(exe), str(folder), md.coSimulation.modelIdentifier, md.guid, str(steps)]
    env = {"PATH": "/usr/bin:/bin", **host_environment()}
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)


@needs_libpython
@pytest.mark.parametrize("name", ["CrazyfliePlant", "CrazyflieController"])
def test_each_fmu_with_the_fix_runs_and_exits_cleanly_five_times_in_a_c_host(name, built_fmus, tmp_path):
    exe = _compile(tmp_path)
    folder, md = _extracted(built_fmus[name], fixed_library(_original()), tmp_path / name)
    for _ in range(5):
        run = _host_run(exe, folder, md, steps=1000)
        assert (run.returncode, run.stdout.splitlines()[-1:]) == (0, ["ok"]), run.stderr


def _valgrind_summary(built_fmus, tmp_path: Path, library: bytes) -> tuple[str, str]:
    exe = _compile(tmp_path)
    folder, md = _extracted(built_fmus["CrazyflieController"], library, tmp_path / "fmu")
    log = tmp_path / "valgrind.txt"
    options = ("--error-exitcode=99", f"--suppressions={SUPPRESSIONS}", f"--log-file={log}")
    run = _host_run(exe, folder, md, steps=10, prefix=("valgrind", *options))
    assert run.stdout.splitlines()[-1:] == ["ok"], run.stdout
    text = log.read_text()
    return next(ln for ln in text.splitlines() if "ERROR SUMMARY" in ln), text


@needs_libpython
@needs_valgrind
def test_valgrind_finds_no_error_in_a_c_host_run_of_the_fixed_controller(built_fmus, tmp_path):
    summary, text = _valgrind_summary(built_fmus, tmp_path, fixed_library(_original()))
    assert " 0 errors from 0 contexts" in summary, text


@pytest.mark.slow
@needs_libpython
@needs_valgrind
def test_valgrind_sees_the_unfixed_library_read_freed_memory_at_exit(built_fmus, tmp_path):
    # The check above can fail: with pythonfmu's own library the exit-time read is reported.
    summary, text = _valgrind_summary(built_fmus, tmp_path, _original())
    assert " 0 errors" not in summary
    assert "Invalid read of size 4" in text and "at 0x" in text and "finalizePythonInterpreter" in text


def test_the_built_fmus_carry_the_fixed_library(built_fmus):
    import hashlib

    for fmu in built_fmus.values():
        with zipfile.ZipFile(fmu) as z:
            # the wrapper sits beside the project's loader, which is the FMU's binary (harness.fmu_loader)
            libs = [n for n in z.namelist() if n.startswith("binaries/linux64/")]
            assert sorted(libs) == sorted([f"binaries/linux64/{n}" for n in (WRAPPER_NAME, f"{fmu.stem}.so")])
            assert hashlib.sha256(z.read(f"binaries/linux64/{WRAPPER_NAME}")).hexdigest() == FIXED_SHA256


@pytest.mark.slow
@needs_valgrind
def test_valgrind_finds_no_error_in_the_controller_as_shipped_under_env_i(built_fmus, tmp_path):
    # The FMU as built: the loader starts Python, so the wrapper's own teardown never runs at exit.
    from harness.compliance.host import run_empty_env, single_command

    exe = _compile(tmp_path)
    md = read_model_description(str(built_fmus["CrazyflieController"]), validate=False)
    folder = extract(str(built_fmus["CrazyflieController"]), unzipdir=str(tmp_path / "fmu"))
    log = tmp_path / "valgrind.txt"
    options = ["valgrind", "--error-exitcode=99", f"--suppressions={SUPPRESSIONS}", f"--log-file={log}"]
    run = run_empty_env([shutil.which("valgrind"), *options[1:], *single_command(exe, folder, md, 10)])
    assert (run.returncode, run.stdout.splitlines()[-1:]) == (0, ["ok"]), run.stdout
    assert " 0 errors from 0 contexts" in log.read_text(), log.read_text()
