"""The FMI plumbing of the project's pythonfmu adapters, written once.

An adapter (CrazyfliePlant.py, CrazyflieController.py, the benchmark floor FMUs) subclasses ``Slave`` and
supplies tables and a few hooks: ``configure`` (exitInitializationMode), ``step`` (doStep), ``save`` and
``restore`` (the model part of the FMU state). This module holds what every adapter needs the same way:

- the failure latch: an error is logged and every later doStep refused (what fmi2Error means to a master);
- the fixed-parameter latch after initialisation;
- the start-value rule (a value equal to the declared start selects nothing), and the String parameter
  ``overrides`` that is exempt from it (``parse_overrides``);
- the doStep guards (before initialisation, h < 0, non-finite t or h, latched failure, exceptions);
- the FMU state: a versioned JSON format with exact float bits, never pickle (see ``encode_state``);
- registering variables from a model package's io.py ``SIGNALS`` table, and the lean per-tick accessors for
  them (``get_real`` ... ``set_boolean``: one C-level attribute move per FMI call, see ``Slave._get``).

The build ships this file inside each FMU under a module name of that FMU's own (harness/build.py): two
FMUs in one Python process share ``sys.modules``, so a module both shipped under one name would be loaded
once, from whichever FMU came first (PythonFMU #228, docs/FMI_NOTES.md).
"""

from __future__ import annotations

import json
import math
import struct
import sys
from collections.abc import Callable, Iterable
from operator import attrgetter
from pathlib import Path
from typing import Any

import numpy as np

# The edition is the runtime shipped beside this file: an FMI 3.0 FMU carries pythonfmu3 in resources/, an FMI
# 2.0 FMU pythonfmu (the builders copy theirs next to the script; harness/build.py). The tables keep the FMI
# 2.0 type names (Real, Integer); in FMI 3.0 they are Float64 and Int32.
FMI3 = (Path(__file__).resolve().parent / "pythonfmu3").is_dir()
if FMI3:
    from pythonfmu3 import Boolean, DefaultExperiment, Fmi3Slave, String
    from pythonfmu3 import Float64 as Real
    from pythonfmu3 import Fmi3Causality as Fmi2Causality
    from pythonfmu3 import Fmi3Initial as Fmi2Initial
    from pythonfmu3 import Fmi3Status as Fmi2Status
    from pythonfmu3 import Fmi3Variability as Fmi2Variability
    from pythonfmu3 import Int32 as Integer

    _Base: type = Fmi3Slave
else:
    from pythonfmu import (
        Boolean,
        Fmi2Causality,
        Fmi2Initial,
        Fmi2Slave,
        Fmi2Variability,
        Integer,
        Real,
        String,
    )
    from pythonfmu.default_experiment import DefaultExperiment
    from pythonfmu.enums import Fmi2Status

    _Base = Fmi2Slave

KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CASTS = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
_ALL = object()  # a set plan's marker for "through each variable's own setter" (see Slave._set_plan)
STATE_VERSION = 2  # 2: numpy float arrays (the twin's kernel-form state)
OVERRIDES = "overrides"
OVERRIDES_DOC = (
    "name=value;... applied after the preset or release, also when a value equals its declared start "
    "(the single parameters equal to their start select nothing, for tools that write every start back)"
)


def same_as_start(value: Any, start: Any) -> bool:
    """True if value is the declared start, also after its 16-digit round trip through the XML."""
    if isinstance(start, float) and not isinstance(value, (bool, str)):
        return float(value) == start or f"{float(value):.16g}" == f"{start:.16g}"
    return value == start


def units_of(signals: Iterable[tuple], *more: dict[str, str]) -> dict[str, str]:
    """name -> unit of every Real signal of an io.py table, plus the given parameter units."""
    units = {row[0]: row[3] for row in signals if row[2] == "Real"}
    for extra in more:
        units.update(extra)
    return units


class Slave(_Base):
    """Base of the project's adapters. Subclasses set ``DESCRIPTION`` and implement the hooks."""

    DESCRIPTION = ""
    MODEL_PACKAGE = ""  # whose classes a restored FMU state may contain (state format below)
    SELECTORS: tuple[str, ...] = ()  # String parameters (attributes of the same name) that choose defaults

    def __init_subclass__(cls, **kwargs: Any) -> None:
        # FMI 3.0 requires exactly one independent variable. It is registered after the adapter's own
        # variables, so that theirs keep the value references of the 2.0 edition.
        super().__init_subclass__(**kwargs)
        init = cls.__dict__.get("__init__")
        if FMI3 and init is not None:

            def __init__(self, *args: Any, _init=init, _cls=cls, **kw: Any) -> None:
                _init(self, *args, **kw)
                if type(self) is _cls:
                    self.register_variable(
                        Real(
                            "time",
                            causality=Fmi2Causality.independent,
                            variability=Fmi2Variability.continuous,
                            description="simulation time",
                            getter=lambda: self._time,
                        )
                    )

            cls.__init__ = __init__

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._time = 0.0  # the communication point reached (FMI 3.0's independent variable "time")
        self.author = "crazyflie-fmi-twin contributors"
        self.license = "GPL-3.0-or-later"
        self.description = self.DESCRIPTION
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=0.001)
        self._explicit: dict[str, Any] = {}
        self._overrides = ""
        self._param_kinds: dict[str, str] = {}
        self._failed = False
        self._failure = ""
        self._initialised = False
        # signal name -> the attribute of this adapter that holds it ("" for the adapter itself): where the
        # lean accessors read (every signal) and write (inputs) it; plans are cached per value-reference list
        self._read_from: dict[str, str] = {}
        self._write_to: dict[str, str] = {}
        self._get_plans: dict[tuple, Any] = {}
        self._set_plans: dict[tuple, Any] = {}

    # ------------------------------------------------------------------ variables
    def add(self, name: str, causality: str, kind: str, description: str = "", **options: Any) -> None:
        """Register one variable; options are pythonfmu's (getter, setter, variability, initial)."""
        for key, enum in (("variability", Fmi2Variability), ("initial", Fmi2Initial)):
            if isinstance(options.get(key), str):
                options[key] = enum[options[key]]
        self.register_variable(
            KINDS[kind](name, causality=Fmi2Causality[causality], description=description or None, **options)
        )

    def add_signals(
        self, signals: Iterable[tuple], variability: dict[str, str], outputs: str, inputs: str = ""
    ) -> None:
        """Register the rows of an io.py SIGNALS table as same-named attributes: outputs of the object in
        attribute `outputs` of this adapter, inputs of the one in attribute `inputs` ("": the adapter itself).

        variability maps "causality type" to FMI's. Inputs are converted to their FMI type when set (float,
        int, bool); outputs are read as pythonfmu reads any variable, converted to their FMI type. Outputs
        are exact at the start (initial="exact")."""
        for name, causality, kind, _unit, doc in signals:
            holder = outputs if causality == "output" else inputs
            read = attrgetter(f"{holder}.{name}" if holder else name)
            options: dict[str, Any] = {"getter": lambda read=read: read(self)}
            chosen = variability.get(f"{causality} {kind}")
            if chosen:
                options["variability"] = chosen
            if causality == "output":
                options["initial"] = "exact"
            else:
                options["setter"] = lambda v, holder=holder, name=name, cast=_CASTS[kind]: setattr(
                    getattr(self, holder) if holder else self, name, cast(v)
                )
                self._write_to[name] = holder
            self._read_from[name] = holder
            self.add(name, causality, kind, doc, **options)

    # ------------------------------------------------------------------ lean accessors
    # pythonfmu's get_*/set_* look every variable up, check its type and call its getter or setter (a lambda
    # here, and one more frame inside it) per value: about 0.15 us a value, on 13 + 13 + 4 + 4 values every
    # tick (benchmarks/README.md, "Where the time goes"). These resolve a value-reference list once, with the
    # same type checks and conversions, and then move all its values with one C-level call when they are
    # signals of one object: attrgetter to read, the object's __dict__.update to write.

    def _typed_variables(self, key: tuple) -> list:
        """The variables of (type, value references), each checked to be of that type (pythonfmu's error)."""
        kind, vrs = key
        variables = [self.vars[vr] for vr in vrs]
        for vr, var in zip(vrs, variables, strict=True):
            if not isinstance(var, kind):
                raise TypeError(f"Variable with valueReference={vr} is not of type {kind.__name__}!")
        return variables

    def _get_plan(self, key: tuple) -> Callable[[Any], tuple]:
        variables = self._typed_variables(key)
        holders = {self._read_from.get(var.name) for var in variables}
        if len(variables) > 1 and len(holders) == 1 and None not in holders:
            # (one name would make attrgetter return the value, not a tuple: single reads take the else)
            (holder,) = holders
            plan = attrgetter(*(f"{holder}.{var.name}" if holder else var.name for var in variables))
        else:
            getters = tuple(var.getter for var in variables)
            plan = lambda _slave: tuple(get() for get in getters)  # noqa: E731 - cached, not a def per call
        self._get_plans[key] = plan
        return plan

    def _set_plan(self, key: tuple) -> tuple[Any, Any]:
        variables = self._typed_variables(key)
        holders = {self._write_to.get(var.name) for var in variables}
        plan: tuple[Any, Any] = (_ALL, tuple(var.setter for var in variables))
        if len(holders) == 1 and None not in holders:
            (holder,) = holders
            target = getattr(self, holder) if holder else self
            names = tuple(var.name for var in variables)
            # __dict__.update is setattr only where the class defines nothing of that name (no property)
            if not any(hasattr(type(target), name) for name in names):
                plan = (holder, names)
        self._set_plans[key] = plan
        return plan

    def _get(self, vrs: list[int], kind: type, cast: type) -> list:
        key = (kind, tuple(vrs))
        plan = self._get_plans.get(key) or self._get_plan(key)
        return list(map(cast, plan(self)))

    def _set(self, vrs: list[int], values: list, kind: type, cast: type) -> None:
        key = (kind, tuple(vrs))
        holder, names = self._set_plans.get(key) or self._set_plan(key)
        if holder is _ALL:
            for setter, value in zip(names, values, strict=False):  # as pythonfmu (n values for n refs)
                setter(value)
        else:
            target = getattr(self, holder) if holder else self
            target.__dict__.update(zip(names, map(cast, values), strict=False))

    def get_real(self, vrs: list[int]) -> list[float]:
        return self._get(vrs, Real, float)

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self._get(vrs, Integer, int)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._get(vrs, Boolean, bool)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        self._set(vrs, values, Real, float)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._set(vrs, values, Integer, int)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._set(vrs, values, Boolean, bool)

    # pythonfmu3's names of the same calls (FMI 3.0 getFloat64, getInt32, ...)
    get_float64, get_int32 = get_real, get_integer
    set_float64, set_int32 = set_real, set_integer

    def add_parameters(self, kinds: dict[str, str], docs: dict[str, str], variability: str) -> None:
        """Register parameters (name -> FMI type), read through _effective and written through _set_param,
        and after them the String parameter ``overrides`` that can set any of them and the SELECTORS."""
        self._param_kinds.update(kinds)
        for name, kind in kinds.items():
            self.add(
                name,
                "parameter",
                kind,
                docs[name],
                variability=variability,
                getter=lambda name=name, cast=_CASTS[kind]: cast(self._effective(name)),
                setter=lambda v, name=name: self._set_param(name, v),
            )
        self.add(
            OVERRIDES,
            "parameter",
            "String",
            OVERRIDES_DOC,
            variability="fixed",
            getter=lambda: self._overrides,
            setter=lambda v: self.refused_after_init(OVERRIDES) or setattr(self, "_overrides", str(v)),
        )

    def explicit_values(self) -> dict[str, Any]:
        """The values to apply after the preset/release: the single ones, then those of ``overrides``.

        A selector named in ``overrides`` is applied here, to its attribute; ValueError names a bad item."""
        kinds = {**self._param_kinds, **{name: "String" for name in self.SELECTORS}}
        values = parse_overrides(self._overrides, kinds)
        for name in self.SELECTORS:
            if name in values:
                setattr(self, name, values.pop(name))
        return {**self._explicit, **values}

    def explicit_preview(self) -> dict[str, Any]:
        """explicit_values without its side effects, and empty of ``overrides`` while that is malformed."""
        try:
            values = parse_overrides(self._overrides, self._param_kinds)
        except ValueError:
            values = {}
        return {**self._explicit, **values}

    def _effective(self, name: str) -> Any:
        """The value parameter `name` has (or will have after initialisation)."""
        raise NotImplementedError

    def _set_param(self, name: str, value: Any) -> None:
        """Take a value of parameter `name` from the master."""
        raise NotImplementedError

    # ------------------------------------------------------------------ failures and parameters
    def _fail(self, message: str) -> None:
        self._failed = True
        self._failure = message
        self.log(f"{type(self).__name__}: {message}", Fmi2Status.error)

    def refused_after_init(self, name: str) -> bool:
        """True (and the instance latched failed) when a fixed parameter is set after initialisation."""
        # FMI 2.0 forbids setting a fixed parameter after initialisation. A pythonfmu setter cannot return
        # fmi2Error: raising gives fmi2Fatal but corrupts a Python host's interpreter (measured: segfaults
        # at the next garbage collection). So the value is ignored, the error logged, and the instance
        # refuses every further doStep, which is what fmi2Error means for the master.
        if not self._initialised:
            return False
        self._fail(f"'{name}' is a fixed parameter and cannot be set after initialisation")
        return True

    def remember(self, name: str, value: Any, start: Any) -> None:
        """Keep an explicit value for configure(), or drop it when it equals the declared start."""
        # Some importers write every parameter's declared start value back at initialisation; taken as
        # overrides, those would silently undo the chosen preset or release. So before initialisation a
        # value equal to the declared start selects nothing: the preset or release decides.
        if not self._initialised and same_as_start(value, start):
            self._explicit.pop(name, None)
        else:
            self._explicit[name] = value

    def configure(self) -> None:
        """Build the model from the parameters; raise ValueError or TypeError naming a bad one."""

    def exit_initialization_mode(self) -> None:
        try:
            self.configure()
            self._failed = False
        except (ValueError, TypeError) as err:
            # pythonfmu cannot fail exitInitializationMode without raising (see refused_after_init): the
            # error is logged here and every doStep is refused.
            self._fail(f"invalid parameters: {err}")
        self._initialised = True

    # ------------------------------------------------------------------ stepping
    def step(self, t: float, h: float) -> None:
        """Advance the model over [t, t + h); raise to refuse the step."""

    def do_step(self, current_time: float, step_size: float) -> bool:
        name = type(self).__name__
        if not self._initialised:
            self.log(f"{name}: doStep before exitInitializationMode", Fmi2Status.error)
            return False
        if step_size < 0.0:
            self.log(f"{name}: negative step size h={step_size!r}", Fmi2Status.error)
            return False
        if self._failed:
            self.log(f"{name}: refusing to step: {self._failure}", Fmi2Status.error)
            return False
        try:
            if not (math.isfinite(current_time) and math.isfinite(step_size)):
                raise ValueError(f"non-finite communication point t={current_time!r}, h={step_size!r}")
            self.step(current_time, step_size)
            self._time = current_time + step_size
        except Exception as err:  # noqa: BLE001 - an escaping exception would kill the instance (fmi2Fatal)
            self.log(f"{name}: step at t={current_time!r} refused: {err}", Fmi2Status.error)
            return False
        return True

    # ------------------------------------------------------------------ FMU state
    def save(self) -> dict[str, Any]:
        """The model part of the FMU state: a snapshot that later steps do not change."""
        return {}

    def restore(self, state: dict[str, Any]) -> None:
        """Set the model back to what save() returned."""

    def _get_fmu_state(self) -> dict[str, Any]:
        return {
            "explicit": dict(self._explicit),
            "overrides": self._overrides,
            "failed": self._failed,
            "failure": self._failure,
            "initialised": self._initialised,
            "model": self.save(),
        }

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        # A blob that _fmu_state_from_bytes refused arrives here as {"refused": reason}: the instance keeps
        # its state, logs the reason and refuses every further doStep (see _fmu_state_from_bytes).
        if "refused" in state:
            self._fail(f"FMU state not restored: {state['refused']}")
            return
        try:
            self.restore(state["model"])
        except Exception as err:  # noqa: BLE001 - a raise here would be fmi2Fatal (see refused_after_init)
            self._fail(f"FMU state not restored: {err}")
            return
        self._explicit = dict(state["explicit"])
        self._overrides = state.get("overrides", "")
        self._failed = state["failed"]
        self._failure = state["failure"]
        self._initialised = state["initialised"]

    @classmethod
    def _fmu_state_to_bytes(cls, state: dict[str, Any]) -> bytes:
        return encode_state(state, cls.__name__)

    @classmethod
    def _fmu_state_from_bytes(cls, state: bytes) -> dict[str, Any]:
        # pythonfmu 0.7.0 gives these callbacks two outcomes only: fmi2OK, or fmi2Fatal when they raise
        # (measured for _fmu_state_from_bytes and _set_fmu_state: "Fatal py exception encountered"), and a
        # raise inside a pythonfmu callback has corrupted a Python host's interpreter before (see
        # refused_after_init). So a blob that is not this FMU's state is never raised on: it becomes a
        # refusal marker; fmi2SetFMUstate then logs the reason as an error, keeps the instance's own state
        # and latches it failed, so the next doStep returns fmi2Error with that reason in the log.
        try:
            return decode_state(state, cls.__name__, _model_classes(cls))
        except Exception as err:  # noqa: BLE001 - see above: refuse, never raise
            return {"refused": str(err) or type(err).__name__}


def parse_overrides(text: str, kinds: dict[str, str]) -> dict[str, Any]:
    """The name -> value pairs of an ``overrides`` string; ValueError naming the first bad item.

    Items are separated by ";", each is name=value; a Real is any Python float literal (repr round-trips
    exactly), an Integer a decimal integer, a Boolean true/false/1/0, a String the text as it is."""
    out: dict[str, Any] = {}
    for item in (part.strip() for part in text.split(";")):
        if not item:
            continue
        name, sep, raw = (x.strip() for x in item.partition("="))
        if not sep or not name:
            raise ValueError(f"overrides item {item!r} is not name=value")
        kind = kinds.get(name)
        if kind is None:
            raise ValueError(f"overrides: no parameter named {name!r}")
        if name in out:
            raise ValueError(f"overrides: {name!r} is given twice")
        try:
            if kind == "Real":
                out[name] = float(raw)
            elif kind == "Integer":
                out[name] = int(raw)
            elif kind == "Boolean":
                if raw.lower() not in ("true", "false", "1", "0"):
                    raise ValueError
                out[name] = raw.lower() in ("true", "1")
            else:
                out[name] = raw
        except ValueError:
            raise ValueError(f"overrides: {name}={raw!r} is not a valid {kind} value") from None
    return out


class AttributeAccess:
    """Lean accessors for FMUs whose variables are plain attributes (the benchmark floor FMUs).

    pythonfmu's own get_*/set_* look every variable up and call a lambda per value. These resolve a
    value-reference list once into attribute names (checking the types as pythonfmu does) and then move
    all values in one C-level call, which is the least Python an FMU's plumbing can run."""

    vars: dict
    _plans: dict

    def _names(self, vrs: list[int], kind: type) -> tuple[str, ...]:
        key = (kind, tuple(vrs))
        names = self._plans.get(key)
        if names is None:
            for vr in vrs:
                if not isinstance(self.vars[vr], kind):
                    raise TypeError(f"Variable with valueReference={vr} is not of type {kind.__name__}!")
            names = self._plans[key] = tuple(self.vars[vr].local_name for vr in vrs)
        return names

    def _get(self, vrs: list[int], kind: type) -> list:
        names = self._names(vrs, kind)
        if len(names) == 1:
            return [getattr(self, names[0])]
        return list(attrgetter(*names)(self))

    def _set(self, vrs: list[int], values: list, kind: type) -> None:
        self.__dict__.update(zip(self._names(vrs, kind), values, strict=True))

    def get_real(self, vrs: list[int]) -> list:
        return self._get(vrs, Real)

    def get_integer(self, vrs: list[int]) -> list:
        return self._get(vrs, Integer)

    def get_boolean(self, vrs: list[int]) -> list:
        return self._get(vrs, Boolean)

    def set_real(self, vrs: list[int], values: list) -> None:
        self._set(vrs, values, Real)

    def set_integer(self, vrs: list[int], values: list) -> None:
        self._set(vrs, values, Integer)

    def set_boolean(self, vrs: list[int], values: list) -> None:
        self._set(vrs, values, Boolean)


# ---------------------------------------------------------------------- state format
# A serialised FMU state is UTF-8 JSON: {"format": "crazyflie-fmi-twin state", "fmu": <class name>,
# "version": 1, "state": <value>}. Values: null, booleans, integers and strings as themselves; lists as
# lists; a Python float as {"f": float.hex()} (a NaN as "nan:" and its 8 bytes in hex, which keeps its
# payload), a numpy float32 as {"f32": its 32 bits as an integer}, a numpy float64 as {"f64": hex}, a numpy
# array of float32, float64 or int64 as {"a32": [bits, ...] | "a64": [hex, ...] | "ai": [int, ...],
# "shape": [...]} (its items flattened in C order), a tuple
# as {"t": [...]}, a dict as {"d": [[key, value], ...]}, and an instance of one of the FMU's own model
# classes as {"o": "module:Class", "a": {attribute: value}}. Nothing else can be written or read: restoring
# creates only these values and instances of classes the FMU's model package already defines (no import,
# no call), so a crafted blob cannot run code. Floats restore bit for bit.
STATE_FORMAT = "crazyflie-fmi-twin state"


def _model_classes(slave: type) -> dict[str, type]:
    """The classes defined by the model package the adapter's module imported (its allow-list)."""
    package = getattr(slave, "MODEL_PACKAGE", "")
    found: dict[str, type] = {}
    if not package:
        return found
    for module_name, module in list(sys.modules.items()):
        if module is None or not (module_name == package or module_name.startswith(package + ".")):
            continue
        for value in vars(module).values():
            if isinstance(value, type) and value.__module__ == module_name:
                found[f"{module_name}:{value.__qualname__}"] = value
    return found


def _attributes(obj: object) -> dict[str, Any]:
    slotted = any("__slots__" in cls.__dict__ for cls in type(obj).__mro__ if cls is not object)
    slots = [name for cls in type(obj).__mro__ for name in cls.__dict__.get("__slots__", ())]
    names = slots if slotted else list(vars(obj))
    return {name: getattr(obj, name) for name in names if hasattr(obj, name)}


def _hex(x: float) -> str:
    """float.hex, but a NaN keeps its payload bits (float.hex writes every NaN as "nan")."""
    return x.hex() if x == x else "nan:" + struct.pack(">d", x).hex()


def _unhex(text: str) -> float:
    if text.startswith("nan:"):
        return struct.unpack(">d", bytes.fromhex(text[4:]))[0]
    return float.fromhex(text)


def _to_json(value: Any) -> Any:
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, np.float32):
        return {"f32": int(np.array(value, dtype=np.float32).view(np.uint32))}
    if isinstance(value, np.float64):  # kept apart from float: numpy promotes the two differently
        return {"f64": _hex(float(value))}
    if isinstance(value, float):
        return {"f": _hex(value)}
    if isinstance(value, list):
        return [_to_json(v) for v in value]
    if isinstance(value, np.ndarray) and value.dtype in _ARRAY_KINDS:
        flat = np.ascontiguousarray(value).reshape(-1)
        shape = [int(n) for n in value.shape]
        if value.dtype == np.float32:
            return {"a32": [int(b) for b in flat.view(np.uint32)], "shape": shape}
        if value.dtype == np.float64:
            return {"a64": [_hex(float(v)) for v in flat], "shape": shape}
        return {"ai": [int(v) for v in flat], "shape": shape}
    if isinstance(value, tuple):
        return {"t": [_to_json(v) for v in value]}
    if isinstance(value, dict):
        return {"d": [[_to_json(k), _to_json(v)] for k, v in value.items()]}
    cls = type(value)
    if isinstance(value, (type, np.generic)) or callable(value):
        raise TypeError(f"cannot save a {cls.__name__} in an FMU state")
    attributes = {name: _to_json(v) for name, v in _attributes(value).items()}
    return {"o": f"{cls.__module__}:{cls.__qualname__}", "a": attributes}


_ARRAY_KINDS = (np.dtype(np.float32), np.dtype(np.float64), np.dtype(np.int64))
_INT64 = (-(2**63), 2**63)


def _array_from_json(value: dict) -> np.ndarray:
    shape = value["shape"]
    if not (isinstance(shape, list) and all(isinstance(n, int) and 0 <= n < 2**31 for n in shape)):
        raise ValueError("an array in the state has a bad shape")
    (kind,) = (k for k in value if k != "shape")
    items = value[kind]
    if not isinstance(items, list) or len(items) != int(np.prod(shape, dtype=np.int64)):
        raise ValueError("an array in the state does not hold as many items as its shape says")
    if kind == "a32":
        if not all(isinstance(b, int) and 0 <= b < 2**32 for b in items):
            raise ValueError("a float32 array in the state holds something other than 32-bit patterns")
        return np.array(items, dtype=np.uint32).view(np.float32).reshape(shape)
    if kind == "a64":
        if not all(isinstance(h, str) for h in items):
            raise ValueError("a float64 array in the state holds something other than hex floats")
        return np.array([_unhex(h) for h in items], dtype=np.float64).reshape(shape)
    if kind == "ai":
        if not all(
            isinstance(v, int) and not isinstance(v, bool) and _INT64[0] <= v < _INT64[1] for v in items
        ):
            raise ValueError("an int64 array in the state holds something other than 64-bit integers")
        return np.array(items, dtype=np.int64).reshape(shape)
    raise ValueError(f"unknown array encoding {kind!r}")


def _from_json(value: Any, classes: dict[str, type]) -> Any:
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, list):
        return [_from_json(v, classes) for v in value]
    if not isinstance(value, dict) or len(value) not in (1, 2):
        raise ValueError(f"unexpected {type(value).__name__} in the state")
    if "f" in value and isinstance(value["f"], str):
        return _unhex(value["f"])
    if "f64" in value and isinstance(value["f64"], str):
        return np.float64(_unhex(value["f64"]))
    if "f32" in value and isinstance(value["f32"], int) and 0 <= value["f32"] < 2**32:
        return np.array(value["f32"], dtype=np.uint32).view(np.float32)[()]
    if len(value) == 2 and "shape" in value:
        return _array_from_json(value)
    if "t" in value and isinstance(value["t"], list):
        return tuple(_from_json(v, classes) for v in value["t"])
    if "d" in value and isinstance(value["d"], list):
        return {_from_json(k, classes): _from_json(v, classes) for k, v in value["d"]}
    if "o" in value and isinstance(value.get("a"), dict):
        cls = classes.get(value["o"])
        if cls is None:
            raise ValueError(f"class {value['o']!r} is not one of this FMU's model classes")
        obj = cls.__new__(cls)
        for name, item in value["a"].items():
            if not (isinstance(name, str) and name.isidentifier() and not name.startswith("__")):
                raise ValueError(f"bad attribute name {name!r}")
            object.__setattr__(obj, name, _from_json(item, classes))
        return obj
    raise ValueError(f"unknown value encoding {sorted(value)!r}")


def encode_state(state: Any, fmu: str) -> bytes:
    """The bytes of an FMU state (format above)."""
    document = {"format": STATE_FORMAT, "fmu": fmu, "version": STATE_VERSION, "state": _to_json(state)}
    return json.dumps(document, separators=(",", ":")).encode("utf-8")


def decode_state(blob: bytes, fmu: str, classes: dict[str, type]) -> Any:
    """The state encode_state wrote for this FMU; ValueError naming the problem for anything else."""
    try:
        document = json.loads(bytes(blob).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        raise ValueError(f"not a {STATE_FORMAT} (not UTF-8 JSON: {err})") from None
    if not isinstance(document, dict) or document.get("format") != STATE_FORMAT:
        raise ValueError(f"not a {STATE_FORMAT}")
    if document.get("fmu") != fmu:
        raise ValueError(f"the state is of FMU {document.get('fmu')!r}, not {fmu}")
    if document.get("version") != STATE_VERSION:
        version = document.get("version")
        raise ValueError(f"state format version {version!r} unknown (this FMU reads {STATE_VERSION})")
    return _from_json(document.get("state"), classes)
