"""What the FMUs' units mean: each unit's BaseUnit against its name, each signal's unit against its quantity.

`check_units` (harness.compliance.static) only sees that every Real names a defined unit. These checks read
what the units say (FMI 2.0 section 2.2.2 and FMI 3.0 section 2.4.3: a unit's value in SI is
factor * value + offset, in the base units kg, m, s, A, K, mol, cd and rad raised to the BaseUnit's
exponents):

- a unit's BaseUnit must have the dimension and factor that its name spells (a "rad/s" whose BaseUnit says
  rad^1 s^1 is wrong, whatever the variables hold);
- a signal of the interface contract (crazyflie_plant.io / crazyflie_twin.io, via harness.cosim.interface)
  must be declared in a unit of its quantity with the contract's factor: the master moves values without
  converting units, so omega1 declared in rpm while the contract (and the plant) hold rad/s is a defect.

Unit names are parsed as FMI tools write them: symbols joined by "." (times) and "/" (divided by everything
that follows, as in "N.m.s2/rad2"), each with an optional integer exponent ("m2", "s-1").
"""

from __future__ import annotations

import math
import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from harness.compliance.result import CheckResult
from harness.cosim.interface import signal_unit

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
Dimension = tuple[tuple[str, int], ...]  # sorted (base unit, exponent), zero exponents left out

# Symbol -> (SI base exponents, factor to SI). From the SI brochure (derived units) and the definitions of
# the degree (pi/180 rad) and the revolution per minute (2 pi rad / 60 s).
SYMBOLS: dict[str, tuple[dict[str, int], float]] = {
    **{b: ({b: 1}, 1.0) for b in BASE},
    "g": ({"kg": 1}, 1e-3),
    "mm": ({"m": 1}, 1e-3),
    "cm": ({"m": 1}, 1e-2),
    "ms": ({"s": 1}, 1e-3),
    "min": ({"s": 1}, 60.0),
    "h": ({"s": 1}, 3600.0),
    "Hz": ({"s": -1}, 1.0),
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
    "J": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "W": ({"kg": 1, "m": 2, "s": -3}, 1.0),
    "Pa": ({"kg": 1, "m": -1, "s": -2}, 1.0),
    "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0),
    "Ohm": ({"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0),
    "C": ({"A": 1, "s": 1}, 1.0),
    "deg": ({"rad": 1}, math.pi / 180.0),
    "rev": ({"rad": 1}, 2.0 * math.pi),
    "rpm": ({"rad": 1, "s": -1}, 2.0 * math.pi / 60.0),
}
_TOKEN = re.compile(r"([A-Za-z]+)(-?\d+)?|(1)")
_FACTOR_RTOL = 1e-12


class UnitNameError(ValueError):
    """A unit name this check cannot read."""


def _dimension(exponents: dict[str, int]) -> Dimension:
    return tuple(sorted((b, e) for b, e in exponents.items() if e))


def parse_unit(name: str) -> tuple[Dimension, float]:
    """(dimension, factor to SI) that a unit name spells, e.g. "rpm" -> ((rad, 1), (s, -1)), 2 pi / 60."""
    if not name or name.strip() != name:
        raise UnitNameError(f"unit name {name!r} is empty or padded")
    exponents: dict[str, int] = {}
    factor = 1.0
    numerator, *denominators = name.split("/")
    for sign, part in [(1, numerator), *((-1, d) for d in denominators)]:
        for token in part.split("."):
            m = _TOKEN.fullmatch(token)
            if m is None:
                raise UnitNameError(f"unit name {name!r}: cannot read {token!r}")
            if m.group(3):  # "1": dimensionless
                continue
            symbol, power = m.group(1), int(m.group(2) or 1)
            if symbol not in SYMBOLS:
                raise UnitNameError(f"unit name {name!r}: unknown symbol {symbol!r}")
            dims, scale = SYMBOLS[symbol]
            for b, e in dims.items():
                exponents[b] = exponents.get(b, 0) + sign * power * e
            factor *= scale ** (sign * power)
    return _dimension(exponents), factor


def show(dimension: Dimension, factor: float = 1.0) -> str:
    text = " ".join(f"{b}^{e}" for b, e in dimension) or "1"
    return text if factor == 1.0 else f"{factor:.6g} {text}"


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def declared_units(root: ET.Element) -> dict[str, tuple[Dimension, float, float] | None]:
    """Unit name -> (dimension, factor, offset) of its BaseUnit (None: the unit has no BaseUnit)."""
    out: dict[str, tuple[Dimension, float, float] | None] = {}
    for unit in root.iterfind("UnitDefinitions/Unit"):
        base = unit.find("BaseUnit")
        if base is None:
            out[unit.get("name")] = None
            continue
        exponents = {b: int(base.get(b, "0")) for b in BASE}
        out[unit.get("name")] = (
            _dimension(exponents),
            float(base.get("factor", "1")),
            float(base.get("offset", "0")),
        )
    return out


def real_variables(root: ET.Element) -> list[tuple[str, str | None]]:
    """(name, unit) of every floating-point variable, FMI 2.0 (ScalarVariable/Real) or 3.0 (Float64/32)."""
    out = []
    for sv in root.iterfind("ModelVariables/ScalarVariable"):
        typed = sv[0] if len(sv) else None
        if typed is not None and typed.tag == "Real":
            out.append((sv.get("name"), typed.get("unit")))
    variables = root.find("ModelVariables")
    for var in variables if variables is not None else []:
        if _local(var.tag) in ("Float64", "Float32"):
            out.append((var.get("name"), var.get("unit")))
    return out


def _close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=_FACTOR_RTOL, abs_tol=0.0)


def unit_problems(xml: bytes) -> list[str]:
    """Every unit whose BaseUnit disagrees with its name, and every contract signal in a unit of another
    quantity or scale; empty when all agree."""
    root = ET.fromstring(xml)
    units = declared_units(root)
    problems = []
    for name, base in units.items():
        try:
            dimension, factor = parse_unit(name)
        except UnitNameError as exc:
            problems.append(f"{exc}: its meaning cannot be checked")
            continue
        if base is None:
            if dimension or factor != 1.0:
                problems.append(f"unit '{name}' has no BaseUnit (it should say {show(dimension, factor)})")
            continue
        got, got_factor, offset = base
        if got != dimension or not _close(got_factor, factor) or offset != 0.0:
            said = show(got, got_factor) + (f" + {offset:g}" if offset else "")
            problems.append(f"unit '{name}': BaseUnit says {said}, the name means {show(dimension, factor)}")
    for var, unit in real_variables(root):
        expected = signal_unit(var)
        if expected is None or unit is None or unit not in units:
            continue  # not a contract signal, or a missing unit (check_units reports that)
        want_dim, want_factor = parse_unit(expected)
        base = units[unit]
        got, got_factor = (base[0], base[1]) if base is not None else ((), 1.0)
        if got != want_dim:
            problems.append(
                f"'{var}' is declared in '{unit}' ({show(got, got_factor)}): not a unit of its quantity, "
                f"the interface contract holds it in '{expected}' ({show(want_dim)})"
            )
        elif not _close(got_factor, want_factor):
            problems.append(
                f"'{var}' is declared in '{unit}' (factor {got_factor:.6g} to SI), the interface contract "
                f"holds it in '{expected}' (factor {want_factor:.6g}): its values would be read "
                f"{want_factor / got_factor:.6g} times off"
            )
    return problems


def check_unit_meaning(fmu: Path) -> CheckResult:
    """The gate's check: units mean what their names say, and signals are in units of their quantity."""
    with zipfile.ZipFile(fmu) as zf:
        problems = unit_problems(zf.read("modelDescription.xml"))
    return CheckResult(
        f"{fmu.name}: units mean what they say (BaseUnit vs name, signal vs quantity)", not problems, problems
    )
