"""The gate's checks of the FMI 3.0 editions (dist/fmi3/, `cfsim build --fmi 3`), where they apply.

The 2.0 groups (calling sequence, misuse, libcosim, SSP, C host) drive FMI 2.0 calls and do not run on 3.0
FMUs. What the gate checks of the 3.0 editions, beside the 2.0 FMUs it was given:

- fmpy's validator, and what the units mean (harness.compliance.units, which reads Float64 variables);
- the same interface as the 2.0 edition: every 2.0 variable exists with the same name, value reference and
  causality, typed Real -> Float64 (same unit), Integer -> Int32, Boolean, String; plus FMI 3.0's
  independent variable `time`;
- the project's master flies the 3.0 pair bit for bit as the 2.0 pair (the built-in scenario, 5 s).
"""

from __future__ import annotations

from pathlib import Path

from fmpy import read_model_description

from harness.compliance.result import CheckResult
from harness.compliance.static import check_validator
from harness.compliance.units import check_unit_meaning

FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
FLIGHT_S = 5.0


def interface_differences(fmu2: Path, fmu3: Path) -> list[str]:
    """How the 3.0 edition's variables differ from the 2.0 edition's (empty: the same contract)."""
    md2 = read_model_description(str(fmu2), validate=False)
    md3 = read_model_description(str(fmu3), validate=False)
    v3 = {v.name: v for v in md3.modelVariables}
    problems = []
    if md3.fmiVersion != "3.0":
        problems.append(f"{fmu3.name} is FMI {md3.fmiVersion}, not 3.0")
    for v in md2.modelVariables:
        w = v3.pop(v.name, None)
        if w is None:
            problems.append(f"'{v.name}' is missing")
            continue
        if w.type != FMI3_TYPE.get(v.type):
            problems.append(f"'{v.name}' is {w.type}, the 2.0 {v.type} maps to {FMI3_TYPE.get(v.type)}")
        if (w.valueReference, w.causality) != (v.valueReference, v.causality):
            problems.append(
                f"'{v.name}': value reference {w.valueReference}, {w.causality} (2.0: {v.valueReference}, "
                f"{v.causality})"
            )
        if v.type == "Real" and w.unit != v.unit:
            problems.append(f"'{v.name}' is in '{w.unit}', the 2.0 edition in '{v.unit}'")
    extra = [name for name, w in v3.items() if not (name == "time" and w.causality == "independent")]
    if extra:
        problems.append(f"variables the 2.0 edition does not have: {', '.join(sorted(extra))}")
    return problems


def _flight(plant: Path, controller: Path):
    from harness.run import run_flight

    return run_flight(plant, controller, duration_s=FLIGHT_S, progress=False)


def fmi3_checks(plant: Path, controller: Path, fmi3_dir: Path) -> list[CheckResult]:
    plant3, ctrl3 = fmi3_dir / plant.name, fmi3_dir / controller.name
    if not (plant3.is_file() and ctrl3.is_file()):
        why = f"no FMI 3.0 editions in {fmi3_dir} (cfsim build --fmi 3 writes them there)"
        return [CheckResult("FMI 3.0 editions", True, [why], applicable=False)]
    results = []
    for fmu2, fmu3 in ((plant, plant3), (controller, ctrl3)):
        for check in (check_validator, check_unit_meaning):
            r = check(fmu3)
            results.append(CheckResult(f"FMI 3.0 {r.name}", r.passed, r.details))
        problems = interface_differences(fmu2, fmu3)
        name = f"FMI 3.0 {fmu3.name}: the 2.0 edition's variables, typed Float64/Int32/Boolean/String"
        results.append(CheckResult(name, not problems, problems))
    a, b = _flight(plant, controller), _flight(plant3, ctrl3)
    same = a.ok and b.ok and a.columns == b.columns and a.data.tobytes() == b.data.tobytes()
    details = [f"2.0: {a.status} {a.message}".strip(), f"3.0: {b.status} {b.message}".strip()]
    if a.ok and b.ok:
        details.append(f"z({FLIGHT_S:g} s) = {float(a['z'][-1])!r} m (2.0) and {float(b['z'][-1])!r} m (3.0)")
    name = (
        f"the master flies the FMI 3.0 pair bit for bit as the 2.0 pair ({FLIGHT_S:g} s, built-in scenario)"
    )
    results.append(CheckResult(name, same, details))
    return results
