"""The FMUs in hosts that are not Python: minimal C importers started with an empty environment.

FMI tools written in C or C++ load an FMU's binary with dlopen and know nothing of Python. The project's
FMUs carry their own loader (harness.fmu_loader), so they must run in such a host started as `env -i`: no
LD_PRELOAD, PYTHONHOME or PYTHONPATH. Two hosts (fixture_sources/c_host/), compiled with the system C
compiler:

- fmi2_host.c runs one FMU for 1000 steps of 1 ms;
- fmi2_loop.c flies CrazyflieSystem.ssp's closed loop (both FMUs, the SSP's connections, 1 ms ticks in the
  order of the project's master), and prints the plant's z at the end.

An FMU that fails with an empty environment is tried again with the recipe that pythonfmu FMUs without the
loader need (LD_PRELOAD of libpython, PYTHONHOME, PYTHONPATH; PythonFMU issue 202), so the report says
which it is. `python -m harness.compliance.host --runs 20` is the repeated closed-loop check of `.ci/run`.
"""

from __future__ import annotations

import argparse
import os
import shutil
import site
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import fmpy
from fmpy import extract, read_model_description

from harness.compliance.result import CheckResult
from harness.fmu_loader import shared_libpython
from harness.resources import fixture_source

HOST_SRC = fixture_source("c_host") / "fmi2_host.c"
LOOP_SRC = fixture_source("c_host") / "fmi2_loop.c"
LOOP3_SRC = fixture_source("c_host") / "fmi3_loop.c"
STEPS = 1000
LOOP_STEPS = 10_000  # 10 s of 1 ms ticks
HOST_TIMEOUT_S = 120.0
# The closed loop's setpoint is its start values: hover at 0.5 m (docs/FMI_USAGE.md, "The system file").
HOVER_Z_M = 0.5
# At 10 s the loop is still settling from its take-off overshoot (0.5137 m, sinking at 3.7 mm/s in the
# project's master), so the hover band is the gate's SSP band; the stronger check is equality with the master.
HOVER_TOL_M = 0.02


# the running interpreter's shared libpython (None without one): the loader's own look-up, not a copy
libpython = shared_libpython


def host_environment() -> dict[str, str]:
    """What a non-Python FMI host needs in its environment to run a pythonfmu FMU without the loader."""
    lib = libpython()
    if lib is None:
        raise ValueError("this Python has no shared libpython (built without --enable-shared)")
    return {
        "LD_PRELOAD": str(lib),
        "PYTHONHOME": sys.base_prefix,
        "PYTHONPATH": os.pathsep.join(site.getsitepackages()),
    }


def compile_host(dest: Path, source: Path = HOST_SRC) -> Path:
    """Compile one of the C hosts into dest (named after its source); ValueError if it cannot be."""
    gcc = shutil.which("cc") or shutil.which("gcc")
    if gcc is None:
        raise ValueError("no C compiler (cc or gcc) on PATH: the C host cannot be compiled")
    exe = dest / source.stem
    headers = Path(fmpy.__file__).parent / "c-code"
    cmd = [gcc, "-O2", "-std=c99", "-D_GNU_SOURCE", "-Wall", "-Werror", "-I", str(headers), str(source)]
    proc = subprocess.run([*cmd, "-o", str(exe), "-ldl"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise ValueError(f"compiling the C host {source.name} failed:\n{proc.stderr}")
    return exe


_compile = compile_host  # the name the exit-fix tests use


def run_empty_env(cmd: list[str], extra_env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """cmd under `env -i` (plus extra_env, if given); a hang is reported as exit -1, not raised."""
    full = ["env", "-i", *(f"{k}={v}" for k, v in (extra_env or {}).items()), *cmd]
    try:
        return subprocess.run(full, capture_output=True, text=True, timeout=HOST_TIMEOUT_S)
    except subprocess.TimeoutExpired as exc:  # a hung host is a finding, not a traceback of the gate
        out = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        return subprocess.CompletedProcess(full, -1, out + f"\ntimed out after {HOST_TIMEOUT_S:.0f} s", "")


def single_command(exe: Path, fmu_dir: str, md, steps: int = STEPS) -> list[str]:
    pwm = [str(v.valueReference) for v in md.modelVariables if v.name == "m1" and v.causality == "output"]
    return [str(exe), fmu_dir, md.coSimulation.modelIdentifier, md.guid, str(steps), *pwm]


def _single_ok(run: subprocess.CompletedProcess) -> bool:
    out = run.stdout.strip().splitlines()
    ok = run.returncode == 0 and f"stepped {STEPS} x 1 ms" in out
    pwm = [ln for ln in out if ln.startswith("integer vr")]
    if pwm:  # the start-value setpoint commands a take-off: the motors must be running after 1 s
        ok &= int(pwm[0].rsplit("=", 1)[1]) > 0
    return ok


@dataclass(frozen=True)
class LoopRun:
    """One closed-loop flight in fmi2_loop: its exit status, the plant's z at the end, its output."""

    returncode: int
    z: float | None
    stdout: str


class LoopHost:
    """fmi2_loop (or fmi3_loop for FMI 3.0 FMUs) compiled, and two FMUs extracted, for closed-loop runs."""

    def __init__(self, plant: Path, controller: Path, connections: list, workdir: Path) -> None:
        mds = {
            "plant": read_model_description(str(plant)),
            "controller": read_model_description(str(controller)),
        }
        version = mds["plant"].fmiVersion
        if mds["controller"].fmiVersion != version or version not in ("2.0", "3.0"):
            raise ValueError("the C loop host flies two FMI 2.0 or two FMI 3.0 FMUs")
        self.exe = compile_host(workdir, LOOP_SRC if version == "2.0" else LOOP3_SRC)
        dirs = {
            role: extract(str(fmu), unzipdir=str(workdir / role))
            for role, fmu in (("plant", plant), ("controller", controller))
        }
        vrs = {role: {v.name: v for v in md.modelVariables} for role, md in mds.items()}
        real, integer = [], []
        for c in connections:
            src = vrs[c.start_element][c.start_connector]
            dst = vrs[c.end_element][c.end_connector]
            pair = f"{src.valueReference}:{dst.valueReference}"
            kinds = (c.start_element, src.type, dst.type)
            if kinds in (("plant", "Real", "Real"), ("plant", "Float64", "Float64")):
                real.append(pair)
            elif kinds in (("controller", "Integer", "Integer"), ("controller", "Int32", "Int32")):
                integer.append(pair)
            else:
                raise ValueError(
                    f"connection {c.start_element}.{c.start_connector} -> {c.end_element}.{c.end_connector}: "
                    f"the C host moves plant Reals and controller Integers only ({src.type} -> {dst.type})"
                )
        z = vrs["plant"]["z"].valueReference
        self.args = [
            *(str(x) for x in (dirs["plant"], mds["plant"].coSimulation.modelIdentifier, mds["plant"].guid)),
            *(str(x) for x in (dirs["controller"], mds["controller"].coSimulation.modelIdentifier)),
            mds["controller"].guid,
            ",".join(real),
            ",".join(integer),
            str(z),
        ]

    @classmethod
    def from_ssp(cls, ssp: Path, workdir: Path) -> LoopHost:
        """The SSP's two FMUs and its connections."""
        from harness.cosim.ssp import read_system_ssp

        plant, ctrl, connections = read_system_ssp(ssp, extract_to=workdir / "ssp")
        return cls(plant, ctrl, connections, workdir)

    def run(self, steps: int = LOOP_STEPS, extra_env: dict[str, str] | None = None) -> LoopRun:
        proc = run_empty_env([str(self.exe), str(steps), *self.args], extra_env)
        z = None
        for line in proc.stdout.splitlines():
            if line.startswith("plant real vr"):
                z = float(line.split("=", 1)[1].split()[0])
        return LoopRun(proc.returncode, z, proc.stdout)


def master_z(plant: Path, controller: Path, seconds: float) -> float:
    """The plant's z after `seconds` of the project's master on the same FMUs (the reference), with the
    setpoint the SSP leaves to the controller's start values: active, (0, 0, 0.5) m, yaw 0, from t = 0."""
    from harness.cosim.setpoints import Setpoint, SetpointSchedule
    from harness.run import run_flight

    hover = SetpointSchedule((0,), (Setpoint(True, 0.0, 0.0, HOVER_Z_M, 0.0),))
    result = run_flight(plant, controller, hover, duration_s=seconds, progress=False)
    if not result.ok:
        raise ValueError(f"the project's master did not fly the FMUs: {result.message}")
    return float(result["z"][-1])


def host_checks(fmus: list[Path], ssp: Path | None = None) -> list[CheckResult]:
    results = []
    with tempfile.TemporaryDirectory(prefix="cfsim_host_") as tmp:
        try:
            exe = compile_host(Path(tmp))
        except ValueError as exc:
            return [CheckResult("C host (dlopen) runs the FMUs", False, [str(exc)])]
        for fmu in fmus:
            md = read_model_description(str(fmu), validate=False)
            fmu_dir = extract(str(fmu), unzipdir=str(Path(tmp) / fmu.stem))
            cmd = single_command(exe, fmu_dir, md)
            bare = run_empty_env(cmd)
            ok = _single_ok(bare)
            out = bare.stdout.strip().splitlines()
            details = [f"env -i: exit {bare.returncode}; " + "; ".join(out[-3:])]
            if not ok:
                try:
                    recipe = host_environment()
                    again = run_empty_env(cmd, recipe)
                    details.append(
                        "with LD_PRELOAD, PYTHONHOME, PYTHONPATH: exit "
                        f"{again.returncode}; " + "; ".join(again.stdout.strip().splitlines()[-2:])
                    )
                except ValueError as exc:
                    details.append(str(exc))
            name = f"{fmu.name}: {STEPS} steps in a C host (dlopen) started with an empty environment"
            results.append(CheckResult(name, ok, details))
        if ssp is not None:
            results.append(_loop_check(ssp, Path(tmp) / "loop"))
    return results


def _loop_check(ssp: Path, workdir: Path) -> CheckResult:
    name = f"{ssp.name}: the closed loop in a C host (dlopen) with an empty environment, 10 s"
    workdir.mkdir()
    try:
        host = LoopHost.from_ssp(ssp, workdir)
    except (ValueError, OSError, KeyError) as exc:
        return CheckResult(name, False, [f"cannot set the C loop host up: {exc}"])
    run = host.run()
    ok = run.returncode == 0 and run.z is not None and abs(run.z - HOVER_Z_M) <= HOVER_TOL_M
    details = [f"exit {run.returncode}; z(10 s) = {run.z!r} m (hover {HOVER_Z_M} m +- {HOVER_TOL_M} m)"]
    details += run.stdout.strip().splitlines()[-2:]
    return CheckResult(name, ok, details)


def _repeat(label: str, host: LoopHost, reference: float, runs: int) -> int:
    failures = 0
    for i in range(runs):
        run = host.run()
        ok = run.returncode == 0 and run.z == reference and abs(run.z - HOVER_Z_M) <= HOVER_TOL_M
        failures += not ok
        verdict = "" if ok else " FAILED"
        print(f"{label} run {i + 1}/{runs}: exit {run.returncode}, z(10 s) = {run.z!r} m{verdict}")
        if not ok:
            print(run.stdout[-2000:])
    print(
        f"{label}: {runs - failures} of {runs} closed-loop runs under env -i exited 0 with z(10 s) equal to "
        f"the project master's {reference!r} m"
    )
    return failures


def main(argv: list[str] | None = None) -> int:
    """`.ci/run`'s repeated check: the closed loop of each edition N times in the C host under env -i."""
    parser = argparse.ArgumentParser(prog="python -m harness.compliance.host", description=main.__doc__)
    parser.add_argument("--runs", type=int, default=20, help="closed-loop runs per edition (default 20)")
    parser.add_argument("--dist", type=Path, help="folder of the FMUs and their SSP (default: the cache)")
    args = parser.parse_args(argv)
    from harness.build import ensure_built
    from harness.build_fmi3 import ensure_built3
    from harness.cosim.ssp import default_connections, write_system_ssp
    from harness.resources import fmu_cache_dir

    dist = args.dist or fmu_cache_dir()
    built = ensure_built(dist)
    built3 = ensure_built3(dist / "fmi3")
    plant, ctrl = built["CrazyfliePlant"], built["CrazyflieController"]
    ssp = dist / "CrazyflieSystem.ssp"
    if not ssp.is_file() or ssp.stat().st_mtime < max(plant.stat().st_mtime, ctrl.stat().st_mtime):
        write_system_ssp(plant, ctrl, ssp)
    failures = 0
    with tempfile.TemporaryDirectory(prefix="cfsim_loop_") as tmp:
        (Path(tmp) / "2").mkdir()
        host = LoopHost.from_ssp(ssp, Path(tmp) / "2")
        failures += _repeat("FMI 2.0 (the SSP)", host, master_z(plant, ctrl, LOOP_STEPS / 1000), args.runs)
        plant3, ctrl3 = built3["CrazyfliePlant"], built3["CrazyflieController"]
        (Path(tmp) / "3").mkdir()
        host3 = LoopHost(plant3, ctrl3, default_connections(), Path(tmp) / "3")
        failures += _repeat("FMI 3.0", host3, master_z(plant3, ctrl3, LOOP_STEPS / 1000), args.runs)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
