"""The parameters a sweep may set, read from the FMUs' model descriptions, and the check of every flight.

Names, types and declared min/max come from each FMU's modelDescription.xml (fmpy), so a sweep can only name
what the FMUs offer. The project's own FMUs validate more than the XML says (mass > 0, a positive definite
inertia, uint16 gains): for them the models' own validators run on every flight before anything flies,
so a bad corner of a grid fails the spec, not the flight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.cosim.fmi import OVERRIDES
from harness.names import did_you_mean
from harness.sweep.spec import Flight, SpecError, flight_id

PROJECT_PLANT = "CrazyfliePlant"
PROJECT_CONTROLLER = "CrazyflieController"


@dataclass(frozen=True)
class Param:
    name: str
    role: str  # "plant" or "controller"
    type: str  # FMI type: Real, Integer, Boolean, String
    min: float | None
    max: float | None


@dataclass
class Catalog:
    """Every parameter of both FMUs by name, and which model each FMU is."""

    params: dict[str, Param]
    models: dict[str, str]  # role -> modelName

    def split(self, values: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
        """A flight's parameters as (plant parameters, controller parameters)."""
        plant = {k: v for k, v in values.items() if self.params[k].role == "plant"}
        return plant, {k: v for k, v in values.items() if self.params[k].role == "controller"}


def _bound(text: str | None) -> float | None:
    return None if text is None else float(text)


def read_catalog(plant: str | Path, controller: str | Path) -> Catalog:
    from fmpy import read_model_description

    params: dict[str, Param] = {}
    models = {}
    for role, path in (("plant", plant), ("controller", controller)):
        md = read_model_description(str(path), validate=False)
        models[role] = md.modelName
        for sv in md.modelVariables:
            if sv.causality != "parameter" or sv.name == OVERRIDES:
                continue  # `overrides` carries the flight's values to the FMU (harness.cosim.fmi)
            if sv.name in params:
                raise SpecError(f"both FMUs have a parameter '{sv.name}'; a sweep cannot tell them apart")
            params[sv.name] = Param(sv.name, role, sv.type, _bound(sv.min), _bound(sv.max))
    return Catalog(params, models)


def check_names(names: list[str], catalog: Catalog, source: str) -> None:
    for name in names:
        if name not in catalog.params:
            hint = did_you_mean(name, catalog.params)
            raise SpecError(f"sweep spec {source}: unknown parameter '{name}' (neither FMU has it){hint}")


def coerce(param: Param, value: Any) -> Any:
    """The value as the FMU's type, or ValueError saying why it is not one."""
    if param.type == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"'{param.name}' is a Real parameter, got {value!r}")
        value = float(value)
    elif param.type == "Integer":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not float(value).is_integer():
            raise ValueError(f"'{param.name}' is an Integer parameter, got {value!r}")
        value = int(value)
    elif param.type == "Boolean":
        if not isinstance(value, bool):
            raise ValueError(f"'{param.name}' is a Boolean parameter (true or false), got {value!r}")
    elif not isinstance(value, str):
        raise ValueError(f"'{param.name}' is a String parameter, got {value!r}")
    if param.min is not None and value < param.min:
        raise ValueError(f"'{param.name}' = {value!r} is below the FMU's minimum {param.min:g}")
    if param.max is not None and value > param.max:
        raise ValueError(f"'{param.name}' = {value!r} is above the FMU's maximum {param.max:g}")
    return value


def _check_plant_model(plant: dict[str, Any]) -> None:
    from crazyflie_plant.params import params_for_preset

    rest = {k: v for k, v in plant.items() if k != "preset"}
    params_for_preset(plant.get("preset", "best"), **rest)


def _check_controller_model(ctrl: dict[str, Any]) -> None:
    from crazyflie_twin import PROFILES, PROPELLERS
    from crazyflie_twin.params import check_parameters

    for key, choices in (("release", PROFILES), ("propellers", PROPELLERS)):
        if key in ctrl and ctrl[key] not in choices:
            raise ValueError(f"unknown controller {key} {ctrl[key]!r}; choose one of {', '.join(choices)}")
    if "controller" in ctrl:  # stabilizer.controller: a controller of the release the twin runs
        from crazyflie_twin.controller_full_state import resolve_controller
        from crazyflie_twin.profiles import DEFAULT_RELEASE

        resolve_controller(ctrl.get("release", DEFAULT_RELEASE), ctrl["controller"])
    check_parameters({k: v for k, v in ctrl.items() if k not in ("release", "propellers", "controller")})


def checked_flights(flights: list[Flight], catalog: Catalog, source: str, digest: str) -> list[Flight]:
    """Every flight's values coerced to the FMU types and validated (the first bad one is a SpecError), with
    its id computed from the coerced values, so that 250 and 250.0 name the same flight."""
    out = []
    seen: dict[tuple, int] = {}
    for flight in flights:
        where = (
            f"sweep spec {source}: flight {flight.index} (scenario '{flight.scenario}'{_show(flight.varied)})"
        )
        try:
            params = {k: coerce(catalog.params[k], v) for k, v in flight.params.items()}
            plant, ctrl = catalog.split(params)
            if catalog.models["plant"] == PROJECT_PLANT:
                _check_plant_model(plant)
            if catalog.models["controller"] == PROJECT_CONTROLLER:
                _check_controller_model(ctrl)
        except ValueError as exc:
            raise SpecError(f"{where}: {exc}") from None
        key = (flight.scenario, tuple(sorted(params.items())))
        if key in seen:
            raise SpecError(f"{where}: the same flight as flight {seen[key]} (a value is listed twice)")
        seen[key] = flight.index
        varied = {k: params[k] for k in flight.varied}
        fid = flight_id(digest, flight.scenario, params)
        out.append(Flight(flight.index, flight.scenario, params, varied, fid))
    return out


def _show(varied: dict[str, Any]) -> str:
    return "".join(f", {k} = {v!r}" for k, v in varied.items())
