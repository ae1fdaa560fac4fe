"""Static compliance checks of FMU archives: what can be read from the zip without running the FMU.

Rules from the FMI 2.0 standard (units, variability, ModelStructure), docs/ARCHITECTURE.md ("The FMU interface
contract", "Unique module names inside FMUs") and docs/FMI_NOTES.md (PythonFMU issue 228: two FMUs that ship a
module of the same name collide in one process).
"""

from __future__ import annotations

import hashlib
import math
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from fmpy.validation import validate_fmu

from harness.compliance.result import CheckResult
from harness.compliance.units import check_unit_meaning

PYTHONFMU_RUNTIME = "pythonfmu"
TICK_S = 1e-3  # the firmware's stabilizer period; docs/ARCHITECTURE.md "Time"


def _md_root(fmu: Path) -> ET.Element:
    with zipfile.ZipFile(fmu) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def check_validator(fmu: Path) -> CheckResult:
    """fmpy's validator (schema, model structure, variable names) must report nothing."""
    messages = validate_fmu(str(fmu))
    return CheckResult(f"{fmu.name}: fmpy.validation.validate_fmu clean", not messages, list(messages))


def check_units(fmu: Path) -> CheckResult:
    """Every Real has a unit defined in UnitDefinitions; Integer, Boolean, String state it in description."""
    root = _md_root(fmu)
    defined = {u.get("name") for u in root.iterfind("UnitDefinitions/Unit")}
    problems = []
    for sv in root.iterfind("ModelVariables/ScalarVariable"):
        name, typed = sv.get("name"), sv[0]
        if typed.tag == "Real":
            unit = typed.get("unit")
            if not unit:
                problems.append(f"Real '{name}' has no unit")
            elif unit not in defined:
                problems.append(f"Real '{name}' has unit '{unit}' that UnitDefinitions does not define")
        elif typed.tag in ("Integer", "Boolean", "String"):
            if typed.get("unit") is not None:
                problems.append(f"{typed.tag} '{name}' has a unit attribute (FMI 2.0 has none for this type)")
            if not (sv.get("description") or "").strip():
                problems.append(f"{typed.tag} '{name}' has no description stating its meaning and unit")
    return CheckResult(
        f"{fmu.name}: units declared (Real unit, others in description)", not problems, problems
    )


def check_dependencies(fmu: Path) -> CheckResult:
    """Every output is listed in ModelStructure/Outputs with dependencies="" (no direct feedthrough)."""
    root = _md_root(fmu)
    variables = list(root.iterfind("ModelVariables/ScalarVariable"))
    listed = {}
    for unknown in root.iterfind("ModelStructure/Outputs/Unknown"):
        listed[int(unknown.get("index"))] = unknown.get("dependencies")
    problems = []
    for i, sv in enumerate(variables, start=1):
        if sv.get("causality") != "output":
            continue
        deps = listed.get(i, "absent")
        if deps == "absent":
            problems.append(f"output '{sv.get('name')}' is not listed in ModelStructure/Outputs")
        elif deps is None:
            problems.append(
                f"output '{sv.get('name')}' has no dependencies attribute (means: depends on all)"
            )
        elif deps.strip():
            problems.append(f"output '{sv.get('name')}' has dependencies=\"{deps}\" (direct feedthrough)")
    return CheckResult(f'{fmu.name}: outputs declare dependencies=""', not problems, problems)


def check_variability(fmu: Path) -> CheckResult:
    """Integer and Boolean variables are never continuous (FMI 2.0; an absent attribute means continuous)."""
    root = _md_root(fmu)
    problems = []
    for sv in root.iterfind("ModelVariables/ScalarVariable"):
        typed = sv[0]
        if typed.tag in ("Integer", "Boolean"):
            variability = sv.get("variability")
            if variability in (None, "continuous"):
                shown = variability or "absent, i.e. continuous"
                problems.append(f"{typed.tag} '{sv.get('name')}' has variability {shown}")
    return CheckResult(f"{fmu.name}: Integer/Boolean never continuous", not problems, problems)


def check_default_experiment(fmu: Path) -> CheckResult:
    """DefaultExperiment exists, starts at 0, stops later and finitely, and steps whole milliseconds."""
    root = _md_root(fmu)
    de = root.find("DefaultExperiment")
    if de is None:
        return CheckResult(f"{fmu.name}: DefaultExperiment sensible", False, ["no DefaultExperiment element"])
    problems = []
    values = {}
    for key in ("startTime", "stopTime", "stepSize", "tolerance"):
        raw = de.get(key)
        if raw is not None:
            try:
                values[key] = float(raw)
            except ValueError:
                problems.append(f"{key}={raw!r} is not a number")
    start, stop, step = values.get("startTime", 0.0), values.get("stopTime"), values.get("stepSize")
    if start != 0.0:
        problems.append(f"startTime={start} (the twin boots at t = 0)")
    if stop is None or not math.isfinite(stop) or stop <= start:
        problems.append(f"stopTime={stop} must be finite and after startTime")
    if step is None or not (0.0 < step <= 0.1):
        problems.append(f"stepSize={step} must be given, > 0 and <= 0.1 s")
    elif abs(step / TICK_S - round(step / TICK_S)) > 1e-9:
        problems.append(f"stepSize={step} is not a whole number of 1 ms stabilizer ticks")
    elif stop is not None and step > stop - start:
        problems.append(f"stepSize={step} is longer than the experiment")
    if "tolerance" in values and not values["tolerance"] > 0:
        problems.append(f"tolerance={values['tolerance']} must be positive")
    shown = ", ".join(f"{k}={v:g}" for k, v in values.items())
    return CheckResult(f"{fmu.name}: DefaultExperiment sensible ({shown})", not problems, problems)


def shipped_python(fmu: Path) -> dict[str, dict[str, str]]:
    """Top-level Python modules and packages under resources/: name -> {relative file: sha256}."""
    out: dict[str, dict[str, str]] = {}
    with zipfile.ZipFile(fmu) as zf:
        for name in zf.namelist():
            if not name.startswith("resources/") or name.endswith("/") or "__pycache__" in name:
                continue
            rel = name[len("resources/") :]
            parts = rel.split("/")
            if len(parts) == 1:
                if not rel.endswith(".py"):
                    continue
                top = rel[:-3]
            else:
                top = parts[0]
            digest = hashlib.sha256(zf.read(name)).hexdigest()
            out.setdefault(top, {})[rel] = digest
    # A folder without any .py file is data, not an importable package.
    return {k: v for k, v in out.items() if any(f.endswith(".py") for f in v)}


def check_module_names(fmus: list[Path]) -> CheckResult:
    """No module or package is shipped by two FMUs, except pythonfmu's runtime, which must be identical."""
    shipped = {fmu: shipped_python(fmu) for fmu in fmus}
    problems, details = [], []
    for fmu, mods in shipped.items():
        details.append(f"{fmu.name} ships: {', '.join(sorted(mods)) or '(no Python)'}")
    for i, a in enumerate(fmus):
        for b in fmus[i + 1 :]:
            for name in sorted(set(shipped[a]) & set(shipped[b])):
                if name == PYTHONFMU_RUNTIME:
                    if shipped[a][name] != shipped[b][name]:
                        diff = sorted(set(shipped[a][name].items()) ^ set(shipped[b][name].items()))
                        files = sorted({f for f, _ in diff})
                        problems.append(f"pythonfmu runtime differs between {a.name} and {b.name}: {files}")
                    else:
                        details.append(f"pythonfmu runtime byte-identical in {a.name} and {b.name}")
                else:
                    problems.append(
                        f"module '{name}' is shipped by both {a.name} and {b.name} (PythonFMU #228)"
                    )
    return CheckResult(
        "no Python module shipped twice (pythonfmu runtime identical)", not problems, problems + details
    )


def static_checks(fmus: list[Path]) -> list[CheckResult]:
    results = []
    for fmu in fmus:
        for check in (
            check_validator,
            check_units,
            check_unit_meaning,
            check_dependencies,
            check_variability,
            check_default_experiment,
        ):
            results.append(check(fmu))
    results.append(check_module_names(fmus))
    return results
