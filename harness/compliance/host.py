"""The FMUs in a host that is not Python: a minimal C importer (fixture_sources/c_host/fmi2_host.c).

FMI tools written in C or C++ load a pythonfmu FMU only when libpython is preloaded (docs/FMI_NOTES.md,
PythonFMU issue 202): the wrapper leaves Python's symbols undefined. The embedded interpreter then needs
its standard library (PYTHONHOME, when the prefix cannot be derived from the host executable, as with
pyenv builds) and the packages the model imports (PYTHONPATH reaching numpy). This check compiles the host
with gcc, runs 1000 steps of each FMU with that environment, and records what happens without it.
"""

from __future__ import annotations

import os
import shutil
import site
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

import fmpy
from fmpy import extract, read_model_description

from harness.compliance.result import CheckResult
from harness.resources import fixture_source

HOST_SRC = fixture_source("c_host") / "fmi2_host.c"
STEPS = 1000
HOST_TIMEOUT_S = 120.0


def libpython() -> Path | None:
    """The shared libpython of the running interpreter, or None if it was built without one."""
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    libdir = sysconfig.get_config_var("LIBDIR")
    if not name or not libdir or not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    path = Path(libdir) / name
    return path if path.is_file() else None


def host_environment() -> dict[str, str]:
    """What a non-Python FMI host needs in its environment to run our FMUs with this Python."""
    lib = libpython()
    if lib is None:
        raise ValueError("this Python has no shared libpython (built without --enable-shared)")
    return {
        "LD_PRELOAD": str(lib),
        "PYTHONHOME": sys.base_prefix,
        "PYTHONPATH": os.pathsep.join(site.getsitepackages()),
    }


def _compile(dest: Path) -> Path:
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        raise ValueError("no C compiler (gcc or cc) on PATH: the C host cannot be compiled")
    exe = dest / "fmi2_host"
    headers = Path(fmpy.__file__).parent / "c-code"
    cmd = [gcc, "-O2", "-std=c99", "-D_GNU_SOURCE", "-Wall", "-Werror", "-I", str(headers), str(HOST_SRC)]
    proc = subprocess.run([*cmd, "-o", str(exe), "-ldl"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise ValueError(f"compiling the C host failed:\n{proc.stderr}")
    return exe


def _run(exe: Path, fmu_dir: str, md, extra_env: dict[str, str]) -> subprocess.CompletedProcess:
    pwm = [str(v.valueReference) for v in md.modelVariables if v.name == "m1" and v.causality == "output"]
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), **extra_env}
    cmd = [str(exe), fmu_dir, md.coSimulation.modelIdentifier, md.guid, str(STEPS), *pwm]
    try:
        return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=HOST_TIMEOUT_S)
    except subprocess.TimeoutExpired as exc:  # a hung host is a finding, not a traceback of the gate
        out = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        return subprocess.CompletedProcess(cmd, -1, out + f"\ntimed out after {HOST_TIMEOUT_S:.0f} s", "")


def host_checks(fmus: list[Path]) -> list[CheckResult]:
    results = []
    with tempfile.TemporaryDirectory(prefix="cfsim_host_") as tmp:
        try:
            exe = _compile(Path(tmp))
            env = host_environment()
        except ValueError as exc:
            return [CheckResult("C host (dlopen) runs the FMUs", False, [str(exc)])]
        for fmu in fmus:
            md = read_model_description(str(fmu), validate=False)
            fmu_dir = extract(str(fmu), unzipdir=str(Path(tmp) / fmu.stem))
            bare = _run(exe, fmu_dir, md, {})
            ran = _run(exe, fmu_dir, md, env)
            out = ran.stdout.strip().splitlines()
            ok = ran.returncode == 0 and f"stepped {STEPS} x 1 ms" in out
            pwm = [ln for ln in out if ln.startswith("integer vr")]
            if pwm:
                # The start-value setpoint commands a take-off: the motors must be running after 1 s.
                ok &= int(pwm[0].rsplit("=", 1)[1]) > 0
            details = [
                "environment: " + ", ".join(f"{k}={v}" for k, v in env.items()),
                f"with it: exit {ran.returncode}; " + "; ".join(out[-3:]),
                f"without it: exit {bare.returncode}; " + "; ".join(bare.stdout.strip().splitlines()[-1:]),
            ]
            name = f"{fmu.name}: {STEPS} steps in a C host (dlopen) with LD_PRELOAD, PYTHONHOME, PYTHONPATH"
            results.append(CheckResult(name, ok, details))
    return results
