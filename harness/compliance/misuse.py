"""Misuse of an FMU through fmpy: every case must return an FMI error status and log a message, and must
never crash or hang the host.

Each case runs in its own child process (`python -m harness.compliance.misuse <fmu> <case>`), so a crash
(the child dies by a signal) or a hang (the child outlives its timeout) is observed, not suffered. After
the misuse the child still calls fmi2Terminate and fmi2FreeInstance, as a host would.

Statuses that count as refusal: fmi2Error and fmi2Fatal for every call; for fmi2DoStep also fmi2Discard,
the co-simulation status for "this step was not computed" (FMI 2.0, section 4.2.3), and the only
non-fatal refusal a pythonfmu do_step can give (docs/FMI_NOTES.md). A pythonfmu setter or
exitInitializationMode cannot return fmi2Error at all: only raising refuses the call (fmi2Fatal), and a
raise inside pythonfmu 0.7.0 corrupts a Python host's interpreter (measured here: segfaults at the next
garbage collection). So where such a call returns fmi2OK, the case passes only if the FMU logged the error
and refuses the next doStep, as it would after fmi2Error; the outcome names both calls.
The cases come from issue 2 of the
tracker: doStep before exitInitializationMode, an unknown value reference, a fixed parameter set after
initialisation, a negative step, NaN and infinite inputs, a negative mass, an inertia matrix that is not
positive definite, an unknown release (and preset) string.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.compliance.result import CheckResult
from harness.cosim import interrupt

STATUS = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")
CASE_TIMEOUT_S = 60.0
UNKNOWN_VR = 987654


@dataclass
class Outcome:
    """What one misuse case returned."""

    case: str
    call: str
    status: int | None
    messages: list[str]
    fate: str  # "returned", "crashed (signal N)", "hung", "python error"
    note: str = ""
    expect: str = ""  # regular expression one of the log messages must match: the reason, not any text

    def reason_given(self) -> bool:
        return any(re.search(self.expect, m, re.IGNORECASE) for m in self.messages)

    @property
    def status_name(self) -> str:
        return STATUS[self.status] if self.status is not None and 0 <= self.status < 6 else str(self.status)

    def refused(self) -> bool:
        if self.fate != "returned" or self.status is None:
            return False
        allowed = (2, 3, 4) if self.call.startswith("fmi2DoStep") else (3, 4)
        return self.status in allowed and bool(self.messages) and self.reason_given()


# ---------------------------------------------------------------- child side


class _Host:
    """One instance with a logger that keeps every message (a host's view of the FMU)."""

    def __init__(self, fmu: Path, unzip_dir: str) -> None:
        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self.md = read_model_description(str(fmu), validate=False)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []
        self.dir = extract(str(fmu), unzipdir=unzip_dir)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="misuse",
        )
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self._log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.callbacks = cb
        self.slave.instantiate(callbacks=cb, loggingOn=True)

    def _log(self, env, instance, status, category, message) -> None:
        self.messages.append(
            f"[{STATUS[status] if 0 <= status < 6 else status}] {message.decode(errors='replace')}"
        )

    def call(self, fn: Callable[[], object]) -> int:
        from fmpy.fmi1 import FMICallException

        try:
            fn()
        except FMICallException as exc:
            return int(exc.status)
        return 0

    def setup(self) -> int:
        return self.call(lambda: self.slave.setupExperiment(startTime=0.0))

    def init(self) -> int:
        status = self.call(self.slave.enterInitializationMode)
        return status or self.call(self.slave.exitInitializationMode)

    def set_value(self, name: str, value) -> int:
        v = self.vars[name]
        setter = {
            "Real": self.slave.setReal,
            "Integer": self.slave.setInteger,
            "String": self.slave.setString,
        }
        return self.call(lambda: setter[v.type]([v.valueReference], [value]))

    def step(self, t: float = 0.0, h: float = 1e-3) -> int:
        return self.call(lambda: self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h))


def _first_param(md, types=("Real",), variability=("fixed",)) -> str | None:
    for v in md.modelVariables:
        if v.causality == "parameter" and v.type in types and v.variability in variability:
            return v.name
    return None


def _real_input(md) -> str | None:
    names = [v.name for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    for preferred in ("z", "x", "p"):
        if preferred in names:
            return preferred
    return names[0] if names else None


Runner = Callable[[_Host], tuple[str, int]]


def _case_table(md) -> dict[str, tuple[str, Runner, str] | str]:
    """case -> (description, runner, what the refusal's message must match) if it applies to this FMU,
    else the reason it does not."""
    names = {v.name: v for v in md.modelVariables}
    cases: dict = {}

    def before_init(h: _Host):
        h.setup()
        h.call(h.slave.enterInitializationMode)
        return "fmi2DoStep", h.step()

    cases["doStep before exitInitializationMode"] = (
        "instantiate, setup, enterInit, then doStep",
        before_init,
        r"init",  # exitInitializationMode, initialisation, phase init: the state it is in
    )

    def unknown_get(h: _Host):
        h.setup(), h.init()
        return "fmi2GetReal", h.call(lambda: h.slave.getReal([UNKNOWN_VR]))

    def unknown_set(h: _Host):
        h.setup(), h.init()
        return "fmi2SetReal", h.call(lambda: h.slave.setReal([UNKNOWN_VR], [1.0]))

    cases[f"getReal of unknown value reference {UNKNOWN_VR}"] = ("after init", unknown_get, str(UNKNOWN_VR))
    cases[f"setReal of unknown value reference {UNKNOWN_VR}"] = ("after init", unknown_set, str(UNKNOWN_VR))

    fixed = _first_param(md, ("Real",)) or _first_param(md, ("Integer",)) or _first_param(md, ("String",))
    if fixed:
        v = names[fixed]

        def fixed_after(h: _Host):
            h.setup(), h.init()
            if v.type == "String":
                return "fmi2SetString", h.set_value(fixed, f"{v.start}-changed")
            new = float(v.start or 0.0) * 1.5 + 1.0
            return f"fmi2Set{v.type}", h.set_value(fixed, int(new) if v.type == "Integer" else new)

        cases[f"set fixed parameter '{fixed}' after initialisation"] = (
            "after exitInit",
            fixed_after,
            r"fixed parameter.*after initiali[sz]ation",
        )
    else:
        cases["set fixed parameter after initialisation"] = "no fixed parameter"

    def negative_step(h: _Host):
        h.setup(), h.init()
        return "fmi2DoStep", h.step(0.0, -1e-3)

    cases["doStep with step size -1 ms"] = ("after init", negative_step, r"step size")

    rin = _real_input(md)
    for label, bad in (("NaN", math.nan), ("+inf", math.inf), ("-inf", -math.inf)):
        if rin:

            def bad_input(h: _Host, bad=bad):
                h.setup(), h.init()
                status = h.set_value(rin, bad)
                if status >= 2:
                    return "fmi2SetReal", status
                return "fmi2DoStep", h.step()

            cases[f"{label} on Real input '{rin}'"] = ("set, then doStep", bad_input, r"not finite")
        else:
            param = _first_param(md)
            if param is None:
                cases[f"{label} input"] = "no Real input and no Real parameter"
                continue

            cases[f"{label} on Real parameter '{param}' (no Real inputs)"] = (
                "set before init",
                _set_before_init(param, bad),
                r"finite",
            )

    if "mass" in names:
        negative_mass = _set_before_init("mass", -abs(float(names["mass"].start or 0.032)))
        cases["negative mass"] = ("set before init", negative_mass, r"mass .*(> 0|positive)")
    else:
        cases["negative mass"] = "no parameter named 'mass'"

    inertia = {k: names[k] for k in ("ixx", "iyy", "izz", "ixy") if k in names}
    if "ixx" in inertia and "iyy" in inertia:
        ixx, iyy = float(inertia["ixx"].start), float(inertia["iyy"].start)
        if "ixy" in inertia:
            # ixx * iyy - ixy^2 < 0: the second leading minor is negative.
            not_pd = _set_before_init("ixy", 2.0 * max(ixx, iyy))
        else:
            not_pd = _set_before_init("ixx", -ixx)
        how = "ixy = 2 max(ixx, iyy)" if "ixy" in inertia else "ixx < 0"
        cases[f"inertia not positive definite ({how})"] = (
            "set before init",
            not_pd,
            r"inertia .*not positive definite",
        )
    else:
        cases["inertia not positive definite"] = "no inertia parameters ixx, iyy"

    for pname in ("release", "preset"):
        if pname in names and names[pname].type == "String":
            cases[f"unknown {pname} string 'no-such-{pname}'"] = (
                "set before init",
                _set_before_init(pname, "no-such-" + pname, "fmi2SetString"),
                rf"unknown .*{pname} 'no-such-{pname}'",
            )
    if not any(p in names for p in ("release", "preset")):
        cases["unknown release string"] = "no String parameter 'release' or 'preset'"
    return cases


def _set_before_init(name: str, value: Any, setter: str = "fmi2SetReal") -> Any:
    """A case runner: set one value before initialisation, then initialise; either call may refuse it."""

    def run(h: _Host) -> tuple[str, int]:
        h.setup()
        status = h.set_value(name, value)
        if status >= 2:
            return setter, status
        return "fmi2ExitInitializationMode", h.init()

    return run


def _child(fmu: str, case: str, unzip_dir: str) -> None:
    # unzip_dir belongs to the parent, which removes it after this process ended: the FMU's library stays
    # loaded until the very end of the process
    host = _Host(Path(fmu), unzip_dir)
    _, runner, _ = _case_table(host.md)[case]
    call, status = runner(host)
    if call != "fmi2DoStep" and status < 2:
        call = f"fmi2DoStep (after {call} returned {STATUS[status]})"
        status = host.step()
    note = ""
    if status == 4:
        # After fmi2Fatal no FMI function may be called on the instance (FMI 2.0 §2.1.3), and a pythonfmu
        # instance that raised can take the interpreter down at its next garbage collection: report and leave
        # without tearing anything down, as harness.cosim.fmi does.
        note = "no terminate/free after fmi2Fatal"
    else:
        # A host carries on after a refused call: terminate and free must still work.
        for fn in (host.slave.terminate, host.slave.freeInstance):
            try:
                fn()
            except Exception as exc:  # the status is reported, the host survives
                note = f"{fn.__name__} afterwards: {exc}"
    print(json.dumps({"call": call, "status": status, "messages": host.messages, "note": note}), flush=True)
    if status == 4:
        os._exit(0)


# ---------------------------------------------------------------- parent side


def _run_case(fmu: Path, case: str, expect: str, timeout: float) -> Outcome:
    with tempfile.TemporaryDirectory(prefix="cfsim_misuse_") as unzip_dir:
        cmd = [sys.executable, "-m", "harness.compliance.misuse", str(fmu), case, unzip_dir]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            proc = None
    if proc is None:
        return Outcome(case, "?", None, [], "hung", f"no answer within {timeout:.0f} s", expect)
    if proc.returncode < 0:
        return Outcome(
            case, "?", None, [], f"crashed (signal {-proc.returncode})", proc.stderr[-300:], expect
        )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return Outcome(case, "?", None, [], "python error", tail, expect)
    data = json.loads(lines[-1])
    return Outcome(case, data["call"], data["status"], data["messages"], "returned", data["note"], expect)


def misuse_outcomes(fmu: Path | str, timeout: float = CASE_TIMEOUT_S) -> tuple[list[Outcome], dict[str, str]]:
    """Run every applicable case in a child process; return outcomes and the cases that do not apply."""
    from fmpy import read_model_description

    fmu = Path(fmu).resolve()
    table = _case_table(read_model_description(str(fmu), validate=False))
    applicable = {c: v[2] for c, v in table.items() if not isinstance(v, str)}
    skipped = {c: v for c, v in table.items() if isinstance(v, str)}

    def run(case: str) -> Outcome:
        # after a stop request the queued cases are not started (the pool waits for them on its way out)
        interrupt.raise_if_requested("before a misuse case")
        return _run_case(fmu, case, applicable[case], timeout)

    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(run, applicable))
    return outcomes, skipped


def misuse_checks(fmu: Path | str) -> list[CheckResult]:
    outcomes, skipped = misuse_outcomes(fmu)
    name = Path(fmu).name
    results = []
    for o in outcomes:
        if o.fate == "returned":
            first = o.messages[0] if o.messages else "(no log message)"
            detail = f"{o.call} -> {o.status_name}; log: {first[:160]}"
        else:
            detail = f"{o.fate}: {o.note}"
        if o.note and o.fate == "returned":
            detail += f"; {o.note}"
        if o.fate == "returned" and o.messages and not o.reason_given():
            detail += f"; no log message gives the reason (expected /{o.expect}/)"
        results.append(CheckResult(f"{name}: misuse: {o.case}", o.refused(), [detail]))
    for case, why in skipped.items():
        results.append(
            CheckResult(f"{name}: misuse: {case}", True, [f"not applicable: {why}"], applicable=False)
        )
    return results


if __name__ == "__main__":
    _child(sys.argv[1], sys.argv[2], sys.argv[3])
