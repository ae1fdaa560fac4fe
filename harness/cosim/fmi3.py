"""One FMI 3.0 co-simulation FMU as the master's loop sees it: the same calls as harness.cosim.fmi._Slave.

The loop moves Reals (Float64), Integers (Int32) and Booleans through raw ctypes functions with the FMI 2.0
call shape (instance, value references, n, values); FMI 3.0's getters and setters take the number of values
as well, which for scalars is n again. Its doStep returns four more flags through pointers, allocated once.
FMI 3.0 has no setupExperiment: start and stop time go to fmi3EnterInitializationMode.

fmpy's FMU3Slave.instantiate passes no instance environment, so the log callback could not tell instances
apart; the instance is therefore created here, with its number as the environment.
"""

from __future__ import annotations

import ctypes
import os
import shutil
from collections import deque
from typing import Any

from fmpy import extract
from fmpy.fmi3 import (
    FMU3Slave,
    fmi3Boolean,
    fmi3Float64,
    fmi3InstanceEnvironment,
    fmi3Int32,
    fmi3IntermediateUpdateCallback,
    fmi3LogMessageCallback,
    fmi3ValueReference,
)

from harness.cosim.interface import FmuInfo

STATUS_NAMES = ("fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal")
CTYPES = {"Real": fmi3Float64, "Integer": fmi3Int32, "Boolean": fmi3Boolean}
_FMI3_NAME = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
_TAILS: dict[int, deque[str]] = {}


def _route_log(env, status, category, message) -> None:
    tail = _TAILS.get(env or 0)
    if tail is not None:
        text = message.decode("utf-8", "replace") if message else ""
        tail.append(f"[{STATUS_NAMES[status] if 0 <= status < 5 else status}] {text}")


_LOGGER = fmi3LogMessageCallback(_route_log)


def _scalar_call(fn):
    """An FMI 3.0 get/set function in the FMI 2.0 shape (c, vr, n, values): n values for n references."""
    return lambda c, vr, n, values: fn(c, vr, n, values, n)


class Slave3:
    """An instantiated FMI 3.0 FMU with the interface of harness.cosim.fmi._Slave."""

    ctype = CTYPES

    def __init__(self, info: FmuInfo, instance_name: str, number: int, stop_error: type[Exception]) -> None:
        self.info, self.role = info, info.role
        self.stop_error = stop_error
        self.log: deque[str] = deque(maxlen=20)
        self.instance_name = f"{instance_name}#{number}"
        self.number = number
        _TAILS[number] = self.log
        self.unzip_dir = None
        try:
            self.unzip_dir = extract(str(info.path))
            self.fmu = FMU3Slave(
                guid=info.guid,
                unzipDirectory=self.unzip_dir,
                modelIdentifier=info.model_identifier,
                instanceName=self.instance_name,
            )
        except Exception as exc:  # a bad archive or a missing/unloadable binary for this platform
            if self.unzip_dir is not None:
                shutil.rmtree(self.unzip_dir, ignore_errors=True)
            _TAILS.pop(number, None)
            raise stop_error(f"{self.role} FMU {info.path.name}: cannot be loaded ({exc})") from None
        f = self.fmu._functions
        self.get = {k: _scalar_call(f[f"fmi3Get{_FMI3_NAME[k]}"]) for k in CTYPES}
        self.set = {k: _scalar_call(f[f"fmi3Set{_FMI3_NAME[k]}"]) for k in CTYPES}
        raw_step = f["fmi3DoStep"]
        flags = [fmi3Boolean(), fmi3Boolean(), fmi3Boolean()]
        last = fmi3Float64()
        refs = [ctypes.byref(x) for x in flags] + [ctypes.byref(last)]

        def do_step(c, t: float, h: float, no_prior: int) -> int:
            return raw_step(c, t, h, bool(no_prior), *refs)

        self.do_step_fn = do_step
        self.instantiated = False
        self.fatal = False
        self.c: ctypes.c_void_p | None = None

    def last_messages(self) -> str:
        return ("; FMU log: " + " | ".join(self.log)) if self.log else ""

    def check(self, status: int, what: str, t_ms: int | None) -> None:
        if status > 1:
            self.fatal = self.fatal or status == 4
            at = f" at t = {t_ms / 1000:.3f} s" if t_ms is not None else ""
            name = STATUS_NAMES[status] if 0 <= status < 5 else str(status)
            what = what.replace("fmi2", "fmi3")
            raise self.stop_error(
                f"{self.role} FMU {self.info.path.name}: {what} returned {name}{at}{self.last_messages()}"
            )

    def setup(self, params: dict[str, Any], stop_time: float, start_time: float = 0.0) -> None:
        from harness.cosim.fmi import with_overrides

        fmu = self.fmu
        self.callback = _LOGGER
        self.no_update = fmi3IntermediateUpdateCallback()
        resources = os.path.join(self.unzip_dir, "resources") + os.path.sep
        fmu.component = fmu.fmi3InstantiateCoSimulation(
            self.instance_name.encode(), self.info.guid.encode(), resources.encode(),
            False, True, False, False, (fmi3ValueReference * 0)(), 0,
            fmi3InstanceEnvironment(self.number), self.callback, self.no_update,
        )  # fmt: skip
        if not fmu.component:
            raise self.stop_error(
                f"{self.role} FMU {self.info.path.name}: instantiation failed{self.last_messages()}"
            )
        self.instantiated = True
        self.c = ctypes.c_void_p(fmu.component)
        try:
            # Strings first: a preset or release selects defaults that the single parameters then override.
            for name, value in sorted(
                with_overrides(self.info, params).items(),
                key=lambda kv: self.info.variables[kv[0]].type != "String",
            ):
                var = self.info.variables[name]
                setter = {
                    "Real": fmu.setFloat64, "Integer": fmu.setInt32, "Boolean": fmu.setBoolean,
                    "String": fmu.setString,
                }[var.type]  # fmt: skip
                setter([var.vr], [value])
            fmu.enterInitializationMode(startTime=start_time, stopTime=stop_time)
            fmu.exitInitializationMode()
        except self.stop_error:
            raise
        except Exception as exc:  # fmpy raises FMICallException with the failing function and status
            self.fatal = getattr(exc, "status", 0) == 4
            raise self.stop_error(
                f"{self.role} FMU {self.info.path.name}: initialisation failed ({exc}){self.last_messages()}"
            ) from None

    def parameters(self) -> dict[str, Any]:
        """Every parameter's value as the FMU holds it now (after initialisation: as applied)."""
        fmu = self.fmu
        getter = {
            "Real": fmu.getFloat64, "Integer": fmu.getInt32, "Boolean": fmu.getBoolean,
            "String": fmu.getString,
        }  # fmt: skip
        out: dict[str, Any] = {}
        for name, var in self.info.variables.items():
            if var.causality == "parameter" and var.type in getter:
                try:
                    value = getter[var.type]([var.vr])[0]
                except Exception as exc:  # fmpy raises FMICallException with the failing status
                    self.fatal = self.fatal or getattr(exc, "status", 0) == 4
                    raise self.stop_error(
                        f"{self.role} FMU {self.info.path.name}: reading parameter {name} back failed "
                        f"({exc}){self.last_messages()}"
                    ) from None
                out[name] = value.decode() if isinstance(value, bytes) else value
        return out

    def close(self) -> None:
        # As harness.cosim.fmi._Slave.close: no call after fmi3Fatal, and the library is never unloaded.
        if self.instantiated and not self.fatal:
            try:
                self.fmu.fmi3FreeInstance(self.c)
            except Exception:  # a failed instance may refuse; nothing more can be done for it
                pass
        shutil.rmtree(self.unzip_dir, ignore_errors=True)
        _TAILS.pop(self.number, None)
