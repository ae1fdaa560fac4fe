"""The FMI backend of the loop: two FMI 2.0 or 3.0 co-simulation FMUs (plant, controller) through fmpy.

The tick schedule is harness.cosim.loop's; this module loads and checks the FMUs, moves the loop's values
between them and turns FMI error statuses into a clean stop.

Per tick only the loop's signals cross the FMI boundary (13 plant outputs, 4 PWM values), through fmpy's raw
ctypes functions with value-reference and value arrays allocated once (docs/FMI_NOTES.md, "Cost per call").
Extra
recorded variables are read only on record ticks.

Integer <-> Real connections (only through a mapping) convert explicitly: Integer -> Real is exact;
Real -> Integer rounds to the nearest integer, halves away from zero, and saturates to the int32 range.
"""

from __future__ import annotations

import ctypes
import itertools
import math
import shutil
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fmpy import extract
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from harness.cosim import interrupt
from harness.cosim.interface import (
    PWM_SIGNALS,
    SETPOINT_REALS,
    SETPOINT_SIGNALS,
    STATE_SIGNALS,
    FmuInfo,
    InterfaceError,
    Variable,
    check_interface,
    check_parameter,
    read_fmu_info,
    signal_unit,
)
from harness.cosim.loop import fly
from harness.cosim.recorder import DEFAULT_RECORD, OPTIONAL_RECORD, FlightResult, Recorder
from harness.cosim.setpoints import HeldSetpoint, Setpoint, SetpointSchedule

STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


def real_to_int(value: float) -> int:
    """Round to nearest, halves away from zero, saturated to int32 (the documented Real -> Integer rule)."""
    if not math.isfinite(value):
        raise ValueError(f"cannot convert {value} to an Integer")
    rounded = math.floor(abs(value) + 0.5)
    return int(max(INT32_MIN, min(INT32_MAX, math.copysign(rounded, value))))


class FmuStopError(RuntimeError):
    """An FMU returned fmi2Discard/Error/Fatal or raised; the run stops cleanly."""


def coerce_value(info: FmuInfo, var: Variable, value: Any) -> Any:
    """Turn a user-given parameter value (often a string from the CLI) into the variable's type."""
    where = f"{info.role} FMU {info.path.name}, parameter '{var.name}'"
    try:
        if var.type == "Real":
            out = float(value)
            if not math.isfinite(out):
                raise ValueError
            return out
        if var.type == "Integer":
            if isinstance(value, str):
                return int(value, 0)
            if isinstance(value, float) and not value.is_integer():
                raise ValueError
            return int(value)
        if var.type == "Boolean":
            if isinstance(value, str):
                lowered = value.strip().lower()
                if lowered not in ("true", "false", "1", "0"):
                    raise ValueError
                return lowered in ("true", "1")
            return bool(value)
        return str(value)
    except (TypeError, ValueError):
        raise InterfaceError(f"{where}: {value!r} is not a valid {var.type} value") from None


# fmpy's logger proxy (fmpy.logging.addLoggerProxy) keeps one Python logger for the whole process: the one
# registered last. With one logger per instance, the plant's messages went to the controller's tail and a
# plant refusal came back without its reason. So every instance registers the same logger, which files each
# message under the instance name it comes with; instance names are made unique per process.
_LOG_TAILS: dict[str, deque[str]] = {}
_instance_count = itertools.count(1)


def _route_log(env, instance_name, status, category, message) -> None:
    name = instance_name.decode("utf-8", "replace") if instance_name else ""
    text = message.decode("utf-8", "replace") if message else ""
    tail = _LOG_TAILS.get(name)
    if tail is not None:
        tail.append(f"[{STATUS_NAMES[status] if 0 <= status < 6 else status}] {text}")


_LOGGER = fmi2CallbackLoggerTYPE(_route_log)


OVERRIDES = "overrides"


def format_overrides(params: dict[str, Any]) -> str:
    """The `overrides` string of typed parameter values (name=value;..., floats by repr: exact)."""
    items = []
    for name, value in params.items():
        text = ("true" if value else "false") if isinstance(value, bool) else repr(value)
        if isinstance(value, str):
            text = value
            if ";" in value or "=" in value:
                raise InterfaceError(f"parameter {name}: a value for `overrides` cannot hold ';' or '='")
        items.append(f"{name}={text}")
    return ";".join(items)


def with_overrides(info: FmuInfo, params: dict[str, Any]) -> dict[str, Any]:
    """params, plus (for an FMU with a String parameter `overrides`, like ours) all of them in `overrides`.

    Our FMUs treat a single parameter equal to its declared start as not set, so that tools writing every
    start value back keep the chosen preset or release; `overrides` is applied after the preset or release
    whatever its values, so the user's values always apply. Other FMUs get the single parameters only."""
    var = info.variables.get(OVERRIDES)
    if var is None or var.type != "String" or var.causality != "parameter" or not params:
        return params
    if OVERRIDES in params:
        if len(params) > 1:
            raise InterfaceError(
                f"{info.role} FMU {info.path.name}: give either '{OVERRIDES}' or single parameters, not both"
            )
        return params
    return {**params, OVERRIDES: format_overrides(params)}


class _Slave:
    """One instantiated FMU with cached raw FMI functions and a tail of its log messages."""

    ctype: dict[str, Any] = {}  # the value buffers' ctypes per FMI type (set below, after _CTYPE)

    def __init__(self, info: FmuInfo, instance_name: str) -> None:
        self.info = info
        self.role = info.role
        self.log: deque[str] = deque(maxlen=20)
        self.instance_name = f"{instance_name}#{next(_instance_count)}"
        _LOG_TAILS[self.instance_name] = self.log
        self.unzip_dir = None
        try:
            self.unzip_dir = extract(str(info.path))
            self.fmu = FMU2Slave(
                guid=info.guid,
                unzipDirectory=self.unzip_dir,
                modelIdentifier=info.model_identifier,
                instanceName=self.instance_name,
            )
        except Exception as exc:  # a bad archive or a missing/unloadable binary for this platform
            if self.unzip_dir is not None:
                shutil.rmtree(self.unzip_dir, ignore_errors=True)
            _LOG_TAILS.pop(self.instance_name, None)
            raise FmuStopError(f"{self.role} FMU {info.path.name}: cannot be loaded ({exc})") from None
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _LOGGER
        from fmpy import calloc, free

        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(self.callbacks))
        except Exception:  # the proxy only formats printf-style messages; without it they arrive unformatted
            pass
        self.instantiated = False
        self.fatal = False
        f = self.fmu._functions
        self.do_step_fn = f["fmi2DoStep"]
        self.get = {"Real": f["fmi2GetReal"], "Integer": f["fmi2GetInteger"], "Boolean": f["fmi2GetBoolean"]}
        self.set = {"Real": f["fmi2SetReal"], "Integer": f["fmi2SetInteger"], "Boolean": f["fmi2SetBoolean"]}
        self.c: ctypes.c_void_p | None = None

    def last_messages(self) -> str:
        return ("; FMU log: " + " | ".join(self.log)) if self.log else ""

    def check(self, status: int, what: str, t_ms: int | None) -> None:
        if status > 1:
            self.fatal = self.fatal or status == 4
            at = f" at t = {t_ms / 1000:.3f} s" if t_ms is not None else ""
            name = STATUS_NAMES[status] if 0 <= status < 6 else str(status)
            raise FmuStopError(
                f"{self.role} FMU {self.info.path.name}: {what} returned {name}{at}{self.last_messages()}"
            )

    def setup(self, params: dict[str, Any], stop_time: float, start_time: float = 0.0) -> None:
        try:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        except Exception as exc:
            raise FmuStopError(
                f"{self.role} FMU {self.info.path.name}: instantiation failed ({exc}){self.last_messages()}"
            ) from None
        self.instantiated = True
        self.c = ctypes.c_void_p(self.fmu.component)
        try:
            self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
            # Strings first: a preset or release selects defaults that the single parameters then override.
            for name, value in sorted(
                with_overrides(self.info, params).items(),
                key=lambda kv: self.info.variables[kv[0]].type != "String",
            ):
                var = self.info.variables[name]
                setter = {
                    "Real": self.fmu.setReal,
                    "Integer": self.fmu.setInteger,
                    "Boolean": self.fmu.setBoolean,
                    "String": self.fmu.setString,
                }[var.type]
                setter([var.vr], [value])
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
        except FmuStopError:
            raise
        except Exception as exc:  # fmpy raises FMICallException with the failing function and status
            self.fatal = getattr(exc, "status", 0) == 4
            raise FmuStopError(
                f"{self.role} FMU {self.info.path.name}: initialisation failed ({exc}){self.last_messages()}"
            ) from None

    def parameters(self) -> dict[str, Any]:
        """Every parameter's value as the FMU holds it now (after initialisation: as applied)."""
        out: dict[str, Any] = {}
        getter = {
            "Real": self.fmu.getReal, "Integer": self.fmu.getInteger, "Boolean": self.fmu.getBoolean,
            "String": self.fmu.getString,
        }  # fmt: skip
        for name, var in self.info.variables.items():
            if var.causality == "parameter" and var.type in getter:
                try:
                    value = getter[var.type]([var.vr])[0]
                except Exception as exc:  # fmpy raises FMICallException with the failing status
                    self.fatal = self.fatal or getattr(exc, "status", 0) == 4
                    raise FmuStopError(
                        f"{self.role} FMU {self.info.path.name}: reading parameter {name} back failed "
                        f"({exc}){self.last_messages()}"
                    ) from None
                out[name] = value.decode() if isinstance(value, bytes) else value
        return out

    def close(self) -> None:
        # After fmi2Fatal no FMI function may be called on any instance of the FMU (FMI 2.0 §2.1.3): the
        # instance is left as it is (freeing a fatal pythonfmu instance crashed the next garbage collection).
        # The shared library is never unloaded: pythonfmu's wrapper leaves Python objects behind whose code
        # lives in it, and a dlclose made the interpreter abort at exit now and then ("corrupted
        # double-linked list"). A loaded library costs a few hundred kB per run.
        if self.instantiated and not self.fatal:
            try:
                self.fmu.fmi2FreeInstance(self.c)
            except Exception:  # a failed instance may refuse; nothing more can be done for it
                pass
        shutil.rmtree(self.unzip_dir, ignore_errors=True)
        _LOG_TAILS.pop(self.instance_name, None)


@dataclass
class _Transfer:
    """One batch of values moved from an FMU's outputs to the other's inputs, with buffers allocated once."""

    src: _Slave
    dst: _Slave
    src_type: str
    dst_type: str
    src_vr: Any
    dst_vr: Any
    src_buf: Any
    dst_buf: Any
    n: int

    def __post_init__(self) -> None:
        self.get_fn = self.src.get[self.src_type]
        self.set_fn = self.dst.set[self.dst_type]
        self.conv = (
            None if self.src_buf is self.dst_buf else (float if self.dst_type == "Real" else real_to_int)
        )

    def read(self, t_ms: int) -> None:
        status = self.get_fn(self.src.c, self.src_vr, self.n, self.src_buf)
        if status > 1:
            self.src.check(status, f"fmi2Get{self.src_type}", t_ms)

    def run(self, t_ms: int) -> None:
        self.read(t_ms)
        if self.conv is not None:
            for i in range(self.n):
                self.dst_buf[i] = self.conv(self.src_buf[i])
        status = self.set_fn(self.dst.c, self.dst_vr, self.n, self.dst_buf)
        if status > 1:
            self.dst.check(status, f"fmi2Set{self.dst_type}", t_ms)


_CTYPE = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
_Slave.ctype = _CTYPE


def _slave(info: FmuInfo, instance_name: str) -> Any:
    """An instantiated FMU of either FMI version (harness.cosim.fmi3 for 3.0), with the same calls."""
    if info.fmi_version == "3.0":
        from harness.cosim.fmi3 import Slave3

        return Slave3(info, instance_name, next(_instance_count), FmuStopError)
    return _Slave(info, instance_name)


def _transfers(
    src: _Slave, dst: _Slave, pairs: list[tuple[Variable, Variable]]
) -> tuple[list[_Transfer], dict]:
    """Group (source, destination) variable pairs by type pair; return the batches and, per source name, where
    its value sits after the transfer (batch, index)."""
    groups: dict[tuple[str, str], list[tuple[Variable, Variable]]] = {}
    for s, d in pairs:
        groups.setdefault((s.type, d.type), []).append((s, d))
    out, where = [], {}
    for (st, dt), items in groups.items():
        n = len(items)
        src_vr = (ctypes.c_uint * n)(*[s.vr for s, _ in items])
        dst_vr = (ctypes.c_uint * n)(*[d.vr for _, d in items])
        src_buf = (src.ctype[st] * n)()
        same = st == dt and src.ctype[st] is dst.ctype[dt]
        dst_buf = src_buf if same else (dst.ctype[dt] * n)()
        transfer = _Transfer(src, dst, st, dt, src_vr, dst_vr, src_buf, dst_buf, n)
        for i, (s, _) in enumerate(items):
            where[s.name] = (transfer, i)
        out.append(transfer)
    return out, where


class Master:
    """Loads two FMUs, checks their interfaces, and flies them together (see the module docstring)."""

    def __init__(
        self,
        plant: str | Path,
        controller: str | Path,
        *,
        mapping: dict[str, dict[str, str]] | None = None,
        plant_params: dict[str, Any] | None = None,
        controller_params: dict[str, Any] | None = None,
        plant_step_ms: int = 1,
        controller_step_ms: int = 1,
    ) -> None:
        mapping = mapping or {}
        self.mapping = mapping
        self.plant_info = read_fmu_info(plant, "plant")
        self.ctrl_info = read_fmu_info(controller, "controller")
        self.plant_names = check_interface(self.plant_info, mapping.get("plant"))
        self.ctrl_names = check_interface(self.ctrl_info, mapping.get("controller"))
        self.plant_params = self._check_params(self.plant_info, plant_params or {})
        self.ctrl_params = self._check_params(self.ctrl_info, controller_params or {})
        for label, step in (("plant", plant_step_ms), ("controller", controller_step_ms)):
            if not isinstance(step, int) or step < 1:
                raise ValueError(
                    f"{label} communication step must be a whole number of ms >= 1, got {step!r}"
                )
        self.plant_step_ms = plant_step_ms
        self.ctrl_step_ms = controller_step_ms

    @staticmethod
    def _check_params(info: FmuInfo, params: dict[str, Any]) -> dict[str, Any]:
        checked = {name: coerce_value(info, check_parameter(info, name), v) for name, v in params.items()}
        with_overrides(info, checked)  # refuses here, before any FMU is loaded, what it cannot pass on
        return checked

    def _resolve_record(self, names: list[str]) -> list[tuple[str, str, Variable | None]]:
        """Each recorded column -> (column, source, variable); source: 'setpoint', 'plant', 'controller'."""
        out = []
        for name in names:
            if name in SETPOINT_SIGNALS:
                out.append((name, "setpoint", None))
                continue
            role, _, bare = name.rpartition(".")
            candidates = []
            for info, names_map in ((self.plant_info, self.plant_names), (self.ctrl_info, self.ctrl_names)):
                if role and role != info.role:
                    continue
                var = info.variables.get(names_map.get(bare, bare))
                if var is not None and var.type in _CTYPE and (role or var.causality == "output"):
                    candidates.append((info.role, var))
            if not candidates:
                raise InterfaceError(f"cannot record '{name}': no FMU output of that name")
            if len(candidates) > 1:
                raise InterfaceError(
                    f"cannot record '{name}': both FMUs have it; write plant.{bare} or controller.{bare}"
                )
            out.append((name, *candidates[0]))
        return out

    def available_optional(self) -> list[str]:
        return [n for n in OPTIONAL_RECORD if n in self.plant_info.variables or n in self.ctrl_info.variables]

    def run(
        self,
        setpoints: SetpointSchedule,
        duration_ms: int,
        *,
        record: list[str] | None = None,
        record_interval_ms: int = 10,
        out: str | Path | None = None,
        progress: bool | None = None,
        label: str = "",
        on_progress: Callable[[int], None] | None = None,
        start_ms: int = 0,
    ) -> FlightResult:
        """Fly the schedule for duration_ms (from start_ms <= 0: a pre-roll, unrecorded); an FMU failure or
        divergence ends the run; the result says why."""
        if duration_ms < 0 or record_interval_ms < 1:
            raise ValueError("duration must be >= 0 ms and the record interval >= 1 ms")
        record = list(record) if record is not None else [*DEFAULT_RECORD, *self.available_optional()]
        resolved = self._resolve_record(record)
        units = {"t_s": "s"}
        for name, source, var in resolved:
            if source == "setpoint":
                units[name] = signal_unit(name) or "1"
            else:
                units[name] = var.unit or ("counts" if var.type == "Integer" else "1")
        recorder = Recorder(["t_s", *[r[0] for r in resolved]], units, out)
        meta = {
            "plant_fmu": self.plant_info.path.name,
            "controller_fmu": self.ctrl_info.path.name,
            "plant_params": self.plant_params,
            "controller_params": self.ctrl_params,
            "setpoints": setpoints.source,
            "record_interval_ms": record_interval_ms,
            "mapping": self.mapping,
            "start_ms": start_ms,
        }
        wall0 = time.perf_counter()
        slaves: list[Any] = []
        status, message, t_ms = "ok", "", 0
        try:
            plant = _slave(self.plant_info, "plant")
            slaves.append(plant)
            ctrl = _slave(self.ctrl_info, "controller")
            slaves.append(ctrl)
            stop_time = (duration_ms + max(self.ctrl_step_ms, self.plant_step_ms)) / 1000.0
            plant.setup(self.plant_params, stop_time, start_ms / 1000.0)
            ctrl.setup(self.ctrl_params, stop_time, start_ms / 1000.0)
            # the sidecar records what the FMUs hold, not what was asked for: preset defaults included
            for key, slave in (("plant_effective", plant), ("controller_effective", ctrl)):
                meta[key] = slave.parameters()
            backend = FmiBackend(self, plant, ctrl, resolved)
            status, message, t_ms = fly(
                backend, setpoints, duration_ms, recorder, record_interval_ms=record_interval_ms,
                controller_step_ms=self.ctrl_step_ms, plant_step_ms=self.plant_step_ms, progress=progress,
                label=label, on_progress=on_progress, start_ms=start_ms,
            )  # fmt: skip
        except FmuStopError as exc:
            status, message = "fmu-error", str(exc)
        except KeyboardInterrupt:  # a stop request outside the tick loop (loading, initialisation)
            status, message = "interrupted", f"interrupted at t = {t_ms / 1000:.3f} s"
        finally:
            for slave in reversed(slaves):
                slave.close()
        if interrupt.requested() and status != "ok":
            # what a signal broke on its way out (an FMU call it hit returns fmi2Fatal) is not a failure
            status, message = "interrupted", f"interrupted at t = {t_ms / 1000:.3f} s"
        return recorder.finish(status, message, t_ms / 1000.0, time.perf_counter() - wall0, meta)


class FmiBackend:
    """The loop's calls (harness.cosim.loop.Backend) on two set-up FMUs, with every buffer allocated once."""

    stop_errors = (FmuStopError,)

    def __init__(
        self, master: Master, plant: _Slave, ctrl: _Slave, resolved: list[tuple[str, str, Variable | None]]
    ) -> None:
        pn, cn = master.plant_names, master.ctrl_names
        pv, cv = master.plant_info.variables, master.ctrl_info.variables
        self.plant, self.ctrl = plant, ctrl
        self.state_tr, state_at = _transfers(plant, ctrl, [(pv[pn[s]], cv[cn[s]]) for s in STATE_SIGNALS])
        self.pwm_tr, pwm_at = _transfers(ctrl, plant, [(cv[cn[s]], pv[pn[s]]) for s in PWM_SIGNALS])
        self.check_at = [_buffer(state_at, pn[s]) for s in ("roll", "pitch", "vx", "vy", "vz")]

        # Setpoint inputs: one Boolean and four Reals, set only when the held value changes.
        self.sp_bool_vr = (ctypes.c_uint * 1)(cv[cn["sp_active"]].vr)
        self.sp_bool = (ctrl.ctype["Boolean"] * 1)()
        sp_real_vars = [cv[cn[s]] for s in SETPOINT_REALS]
        sp_real_type = sp_real_vars[0].type
        self.sp_real_vr = (ctypes.c_uint * 4)(*[v.vr for v in sp_real_vars])
        self.sp_real = (ctrl.ctype[sp_real_type] * 4)()
        self.set_bool, self.set_real = ctrl.set["Boolean"], ctrl.set[sp_real_type]
        self.held = HeldSetpoint()

        # Record sources: values already transferred this tick are read from the buffers; others in one
        # get per (FMU, type) on record ticks only.
        self.getters: list[Callable[[], float]] = []
        extras: dict[tuple[str, str], list[tuple[int, Variable]]] = {}
        for k, (name, source, var) in enumerate(resolved):
            if source == "setpoint":
                self.getters.append(self.held.getter(name))
                continue
            at = state_at if source == "plant" else pwm_at
            if var.name in at:
                buf, i = _buffer(at, var.name)
                self.getters.append(lambda b=buf, i=i: float(b[i]))
            else:
                extras.setdefault((source, var.type), []).append((k, var))
                self.getters.append(None)
        self.extra_reads = []
        for (source, vtype), items in extras.items():
            slave = plant if source == "plant" else ctrl
            n = len(items)
            vr = (ctypes.c_uint * n)(*[v.vr for _, v in items])
            buf = (slave.ctype[vtype] * n)()
            self.extra_reads.append((slave, slave.get[vtype], vtype, vr, buf, n))
            for i, (k, _) in enumerate(items):
                self.getters[k] = lambda b=buf, i=i: float(b[i])
        hc, hp = master.ctrl_step_ms / 1000.0, master.plant_step_ms / 1000.0
        c_do, p_do, cc, pc = ctrl.do_step_fn, plant.do_step_fn, ctrl.c, plant.c

        # The per-tick calls are closures over locals: this loop runs 230 000 times per validation flight.
        def step_controller(t_ms: int) -> None:
            status = c_do(cc, t_ms / 1000.0, hc, 1)
            if status > 1:
                ctrl.check(status, "fmi2DoStep", t_ms)

        def step_plant(t_ms: int) -> None:
            for tr in self.pwm_tr:
                tr.run(t_ms)
            status = p_do(pc, t_ms / 1000.0, hp, 1)
            if status > 1:
                plant.check(status, "fmi2DoStep", t_ms)

        state_tr = self.state_tr
        (rb, ri), (pb, pi), (xb, xi), (yb, yi), (zb, zi) = self.check_at

        def read_plant(t_ms: int) -> tuple[float, float, float, float, float]:
            for tr in state_tr:
                tr.run(t_ms)
            return rb[ri], pb[pi], xb[xi], yb[yi], zb[zi]

        self.step_controller, self.step_plant, self.read_plant = step_controller, step_plant, read_plant

    def apply_setpoint(self, sp: Setpoint, t_ms: int) -> None:
        self.held.value = sp
        ctrl, cc = self.ctrl, self.ctrl.c
        self.sp_bool[0] = 1 if sp.active else 0
        self.sp_real[0], self.sp_real[1], self.sp_real[2], self.sp_real[3] = sp.x, sp.y, sp.z, sp.yaw
        ctrl.check(self.set_bool(cc, self.sp_bool_vr, 1, self.sp_bool), "fmi2SetBoolean", t_ms)
        ctrl.check(self.set_real(cc, self.sp_real_vr, 4, self.sp_real), "fmi2SetReal", t_ms)

    def sample(self, t_ms: int) -> tuple[float, ...]:
        for tr in self.pwm_tr:
            tr.read(t_ms)
        for slave, get, vtype, vr, buf, n in self.extra_reads:
            slave.check(get(slave.c, vr, n, buf), f"fmi2Get{vtype}", t_ms)
        return tuple(g() for g in self.getters)

    @staticmethod
    def stop_message(exc: BaseException, t_ms: int) -> tuple[str, str]:
        return "fmu-error", str(exc)


def _buffer(where: dict, var_name: str) -> tuple[Any, int]:
    """Where a transferred variable's value sits after its transfer: (buffer, index)."""
    transfer, i = where[var_name]
    return transfer.src_buf, i
