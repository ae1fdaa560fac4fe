"""The FMU interface contract the master relies on, and the check of a model description against it.

The contract is derived, never written out here: names, causalities, types and units come from the FMUs'
own tables, crazyflie_plant.io.SIGNALS and crazyflie_twin.io.SIGNALS (plain data, no FMI code). The closed
loop needs the controller's inputs that are not setpoints (the plant outputs it reads every tick), the
setpoint inputs, and the PWM that the controller outputs and the plant takes in. The rest of each table
(quaternion, rotor speeds, diagnostic outputs) is recorded when an FMU offers it. A mapping renames contract
names to the names an FMU from another tool uses, and may connect an Integer to a Real (converted explicitly
by the master).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.util import module_from_spec, spec_from_file_location
from pathlib import Path
from types import ModuleType

from fmpy import read_model_description

from harness.resources import model_package_dir


def _io_table(package: str) -> ModuleType:
    """A model package's io.py, loaded by file under a private name (see resources.model_package_dir: the
    FMUs this process loads import their own crazyflie_plant / crazyflie_twin)."""
    spec = spec_from_file_location(f"harness.cosim._{package}_io", model_package_dir(package) / "io.py")
    module = module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


plant_io, twin_io = _io_table("crazyflie_plant"), _io_table("crazyflie_twin")


class InterfaceError(ValueError):
    """An FMU does not offer what the master needs; the message names the FMU and the variable."""


@dataclass(frozen=True)
class Expected:
    name: str
    causality: str
    type: str
    unit: str | None  # None for Integer/Boolean/String (FMI 2 has no unit attribute for them)
    description: str = ""


def _table(signals: tuple[tuple[str, str, str, str | None, str], ...]) -> dict[str, Expected]:
    return {row[0]: Expected(*row) for row in signals}


PLANT_SIGNALS: dict[str, Expected] = _table(plant_io.SIGNALS)
CONTROLLER_SIGNALS: dict[str, Expected] = _table(twin_io.SIGNALS)

SETPOINT_SIGNALS: tuple[str, ...] = twin_io.SETPOINT_NAMES
SETPOINT_REALS: tuple[str, ...] = tuple(n for n in SETPOINT_SIGNALS if CONTROLLER_SIGNALS[n].type == "Real")
# Plant outputs that the controller reads every tick, in the order the master transfers them.
STATE_SIGNALS: tuple[str, ...] = tuple(n for n in twin_io.INPUT_NAMES if n not in SETPOINT_SIGNALS)
# Controller outputs that drive the plant.
PWM_SIGNALS: tuple[str, ...] = tuple(n for n in twin_io.OUTPUT_NAMES if n in plant_io.INPUT_NAMES)

PLANT_REQUIRED: tuple[Expected, ...] = tuple(PLANT_SIGNALS[n] for n in (*PWM_SIGNALS, *STATE_SIGNALS))
CONTROLLER_REQUIRED: tuple[Expected, ...] = tuple(
    CONTROLLER_SIGNALS[n] for n in (*SETPOINT_SIGNALS, *STATE_SIGNALS, *PWM_SIGNALS)
)
REQUIRED = {"plant": PLANT_REQUIRED, "controller": CONTROLLER_REQUIRED}


def signal_unit(name: str) -> str | None:
    """The unit of a signal of either FMU, from the io tables (None: not a signal, or no FMI unit)."""
    exp = PLANT_SIGNALS.get(name) or CONTROLLER_SIGNALS.get(name)
    return exp.unit if exp is not None else None


# Integer and Real may be joined through a mapping; the master converts (see harness.cosim.fmi.real_to_int).
_CONVERTIBLE = {frozenset(("Integer", "Real"))}


@dataclass(frozen=True)
class Variable:
    """One scalar variable as the FMU declares it (plain data taken from fmpy's model description)."""

    name: str
    vr: int
    type: str
    causality: str
    variability: str
    unit: str | None
    start: str | None
    description: str | None


@dataclass
class FmuInfo:
    """What the master needs to know about one FMU."""

    role: str
    path: Path
    model_name: str
    guid: str
    model_identifier: str
    variables: dict[str, Variable]
    fmi_version: str = "2.0"

    def var(self, name: str) -> Variable:
        try:
            return self.variables[name]
        except KeyError:
            raise InterfaceError(f"{self.role} FMU {self.path.name}: has no variable '{name}'") from None


def read_fmu_info(path: str | Path, role: str) -> FmuInfo:
    """Read an FMU's model description; refuse anything that is not an FMI 2.0 co-simulation FMU."""
    path = Path(path)
    if not path.is_file():
        raise InterfaceError(f"{role} FMU {path}: file not found (run `cfsim build` to build dist/*.fmu)")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises plain Exception, zipfile BadZipFile, lxml errors
        raise InterfaceError(
            f"{role} FMU {path.name}: cannot read its modelDescription.xml ({exc})"
        ) from None
    if md.fmiVersion not in ("2.0", "3.0"):
        raise InterfaceError(
            f"{role} FMU {path.name}: FMI version {md.fmiVersion}, the master needs 2.0 or 3.0"
        )
    if md.coSimulation is None:
        raise InterfaceError(
            f"{role} FMU {path.name}: not a co-simulation FMU (model exchange only); "
            "the master needs co-simulation"
        )
    variables = {}
    for sv in md.modelVariables:
        unit = sv.unit
        if unit is None and sv.declaredType is not None:
            unit = getattr(sv.declaredType, "unit", None)
        # FMI 3.0's Float64 and Int32 are the contract's Real and Integer (the editions share io.py)
        kind = _FMI3_TYPES.get(sv.type, sv.type) if md.fmiVersion == "3.0" else sv.type
        variables[sv.name] = Variable(
            sv.name, sv.valueReference, kind, sv.causality, sv.variability, unit, sv.start, sv.description
        )
    return FmuInfo(
        role, path, md.modelName, md.guid, md.coSimulation.modelIdentifier, variables, md.fmiVersion
    )


_FMI3_TYPES = {"Float64": "Real", "Int32": "Integer"}


def check_interface(info: FmuInfo, rename: dict[str, str] | None = None) -> dict[str, str]:
    """Check one FMU against its role's contract; return the contract name -> FMU variable name table.

    ``rename`` maps contract names to the FMU's own names (from a mapping). Every problem found is reported at
    once, each line naming the FMU and the variable.
    """
    rename = rename or {}
    names: dict[str, str] = {}
    problems: list[str] = []
    for exp in REQUIRED[info.role]:
        actual = rename.get(exp.name, exp.name)
        label = f"'{actual}'" if actual == exp.name else f"'{actual}' (mapped from '{exp.name}')"
        var = info.variables.get(actual)
        if var is None:
            problems.append(f"missing {exp.causality} {label}")
            continue
        if var.causality != exp.causality:
            problems.append(f"{label} has causality {var.causality}, expected {exp.causality}")
            continue
        if var.type != exp.type:
            # A type change is accepted only where a mapping names the variable: it is then deliberate.
            if not (exp.name in rename and frozenset((var.type, exp.type)) in _CONVERTIBLE):
                problems.append(f"{label} is {var.type}, expected {exp.type}")
                continue
        if exp.unit is not None and var.type == "Real" and var.unit != exp.unit:
            declared = f"unit '{var.unit}'" if var.unit else "no unit"
            problems.append(f"{label} declares {declared}, expected '{exp.unit}'")
            continue
        names[exp.name] = actual
    if problems:
        raise InterfaceError(
            f"{info.role} FMU {info.path.name} does not meet the interface contract:\n  - "
            + "\n  - ".join(problems)
        )
    return names


def check_parameter(info: FmuInfo, name: str) -> Variable:
    """A parameter the user sets must exist and be a parameter (not an output or a local)."""
    var = info.var(name)
    if var.causality != "parameter":
        raise InterfaceError(
            f"{info.role} FMU {info.path.name}: '{name}' has causality {var.causality}, it is not a parameter"
        )
    return var
