"""The project's FMI loader in each FMU: FMUs that run in any FMI tool on Linux with no setup.

pythonfmu's wrapper does not link libpython, so a host that is not Python cannot load it without
LD_PRELOAD, PYTHONHOME and PYTHONPATH (docs/FMI_USAGE.md). The build therefore ships the wrapper renamed
to binaries/linux64/pythonfmu-export.so and puts the project's own small C library
(harness/fmu_loader_src/fmi2_loader.c, compiled here with the system compiler) in its place as
binaries/linux64/<modelIdentifier>.so. The loader finds libpython, starts the interpreter with the home and
sys.path recorded here in resources/cfsim_python.txt, and hands every FMI call to the wrapper.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

import fmpy

from harness.pythonfmu_export import WRAPPER_NAME, fixed_library

SOURCES = Path(__file__).resolve().parent / "fmu_loader_src"
LOADER_SRC = SOURCES / "fmi2_loader.c"
LOADER3_SRC = SOURCES / "fmi3_loader.c"
PYTHON_START_SRC = SOURCES / "python_start.c"
# FMI version -> (binaries folder, the name the wrapper is shipped under, the loader's own source)
EDITIONS = {
    2: ("binaries/linux64", WRAPPER_NAME, LOADER_SRC),
    3: ("binaries/x86_64-linux", "pythonfmu3-export.so", LOADER3_SRC),
}
CONFIG_NAME = "cfsim_python.txt"
OVERRIDE_VAR = "CFSIM_LIBPYTHON"
# The oldest CPython the models run on (pyproject.toml's requires-python).
PYTHON_MIN = (3, 10)


class LoaderBuildError(RuntimeError):
    """The loader cannot be compiled or installed into an FMU."""


def compiler() -> str:
    """The system C compiler (cc, else gcc); a LoaderBuildError says what to install if there is none."""
    found = shutil.which("cc") or shutil.which("gcc")
    if found is None:
        raise LoaderBuildError(
            "no C compiler found (cc or gcc on PATH): the FMUs' loader is compiled at build time; install "
            "one (Debian/Ubuntu: apt-get install gcc)"
        )
    return found


def compile_loader(dest: Path, fmi: int = 2) -> Path:
    """Compile the loader into the shared library dest (it links libc only; Python is opened at run time)."""
    headers = Path(fmpy.__file__).parent / "c-code"  # the FMI 2.0 and 3.0 headers fmpy ships
    cmd = [compiler(), "-shared", "-fPIC", "-O2", "-std=c99", "-D_GNU_SOURCE", "-Wall", "-Wextra", "-Werror"]
    cmd += ["-fvisibility=hidden", "-I", str(headers), "-I", str(SOURCES)]
    cmd += [str(EDITIONS[fmi][2]), str(PYTHON_START_SRC), "-o", str(dest)]
    cmd += ["-ldl", "-lpthread", "-Wl,--no-undefined"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise LoaderBuildError(f"compiling the FMU loader failed ({' '.join(cmd)}):\n{proc.stderr.strip()}")
    return dest


def shared_libpython() -> Path | None:
    """The running interpreter's shared libpython, or None if it was built without one."""
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    libdir = sysconfig.get_config_var("LIBDIR")
    if not name or not libdir or not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    path = Path(libdir) / name
    return path if path.is_file() else None


def recorded_paths() -> list[str]:
    """sys.path for the FMUs: the standard library of this interpreter and the folder that holds numpy.

    Only these: the build's own entries (the working directory, an editable install's finders, the clone)
    are not the FMU's business, and the FMU puts its resources/ first itself.
    """
    import numpy

    base = {str(Path(p).resolve()) for p in (sys.base_prefix, sys.base_exec_prefix)}
    stdlib = [p for p in sys.path if p and any(str(Path(p).resolve()).startswith(b + os.sep) for b in base)]
    stdlib = [p for p in stdlib if "site-packages" not in Path(p).parts]
    numpy_home = str(Path(numpy.__file__).resolve().parents[1])
    return [*dict.fromkeys([*stdlib, numpy_home])]


def config_text() -> str:
    """resources/cfsim_python.txt: the Python the FMU was built with, as the loader reads it."""
    lib = shared_libpython()
    lines = [
        "# The Python that cfsim build used; the FMU's loader starts it (docs/FMI_USAGE.md).",
        "format=1",
        f"python_version={sys.version_info[0]}.{sys.version_info[1]}",
        f"python_min={PYTHON_MIN[0]}.{PYTHON_MIN[1]}",
        f"libpython={lib if lib else ''}",
        f"home={sys.base_prefix}",
        *(f"path={p}" for p in recorded_paths()),
    ]
    return "\n".join(lines) + "\n"


def install_loader(fmu_path: Path, model_identifier: str, fmi: int = 2) -> None:
    """Give the FMU the loader: the wrapper moves to binaries/<platform>/pythonfmu-export.so (FMI 2.0: with
    the exit fix) or pythonfmu3-export.so (FMI 3.0), the compiled loader takes its name, and
    resources/cfsim_python.txt records this interpreter. In place."""
    fmu_path = Path(fmu_path)
    folder, wrapper_name, _ = EDITIONS[fmi]
    binary = f"{folder}/{model_identifier}.so"
    wrapper = f"{folder}/{wrapper_name}"
    with zipfile.ZipFile(fmu_path) as src:
        items = src.infolist()
        contents = {i.filename: src.read(i.filename) for i in items}
    # An FMU that has the loader already keeps its wrapper; otherwise the wrapper is the FMU's binary.
    original = wrapper if wrapper in contents else binary
    if original not in contents:
        raise LoaderBuildError(f"{fmu_path}: no {binary} (pythonfmu's wrapper) in the FMU")
    # FMI 2.0: the wrapper must be pythonfmu 0.7.0's with the exit fix, refused otherwise
    # (harness.pythonfmu_export). pythonfmu3's is shipped as it is: under the loader no wrapper ends Python.
    wrapped = fixed_library(contents[original]) if fmi == 2 else contents[original]
    with tempfile.TemporaryDirectory(prefix="cfsim_loader_") as tmp:
        loader = compile_loader(Path(tmp) / f"{model_identifier}.so", fmi).read_bytes()
    fd, tmp_fmu = tempfile.mkstemp(prefix=f".{fmu_path.name}.", dir=fmu_path.parent)
    try:
        with os.fdopen(fd, "wb") as out, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in items:
                if item.filename in (wrapper, f"resources/{CONFIG_NAME}"):
                    continue
                data = loader if item.filename == binary else contents[item.filename]
                dst.writestr(item.filename, data, compress_type=zipfile.ZIP_DEFLATED)
                if item.filename == binary:
                    dst.writestr(wrapper, wrapped, compress_type=zipfile.ZIP_DEFLATED)
            dst.writestr(f"resources/{CONFIG_NAME}", config_text(), compress_type=zipfile.ZIP_DEFLATED)
        os.chmod(tmp_fmu, fmu_path.stat().st_mode & 0o7777)
        os.replace(tmp_fmu, fmu_path)
    except BaseException:
        Path(tmp_fmu).unlink(missing_ok=True)
        raise
