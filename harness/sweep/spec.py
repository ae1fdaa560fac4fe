"""The sweep spec: one TOML file that says which flight to fly, in which configuration, with which variations.

Layout (every table but [flight] optional; names of parameters as the FMUs name them):

    [flight]
    setpoints = "steps.csv"     # a setpoint CSV, or `log = "flight.csv"` (setpoints from the log, plus RMSE)
    duration_s = 5.0            # default: to the last setpoint row
    start = "paper"             # start protocol: the plant at (0, 0, 0.5) m, level, at rest

    [config]
    release = "2023.11"         # controller `release`
    preset = "best"             # plant `preset`
    params = "gains.json"       # JSON object name -> value, applied to every flight

    [grid]                      # full factorial over these axes
    "pid_rate.roll_kp" = { start = 100.0, stop = 400.0, num = 7 }   # inclusive linspace
    "pid_rate.roll_kd" = [1.0, 2.5, 4.0]                             # an explicit list of values

    [sample]                    # random or Latin-hypercube sampling (scipy.stats.qmc)
    method = "lhs"              # or "random"
    n = 100
    seed = 1
    [sample.params]
    mass = { dist = "uniform", low = 0.0288, high = 0.0352 }
    k_t = { dist = "normal", mean = 2.88e-8, std = 0.1e-8, low = 2.6e-8, high = 3.2e-8 }  # truncated

    [[points]]                  # explicit parameter sets (each one flight)
    mass = 0.030

    [[scenario]]                # each scenario flies the whole design with its own fixed values
    name = "2026.08"
    params = { release = "2026.08" }

The design is the product of the parts given (grid x sample x points); scenarios multiply it again. A
parameter may be varied in one part only. Paths are relative to the spec file.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.names import nearest
from harness.validation.configurations import INITIAL_POSE

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

# Start protocols: the plant parameters each sets. "paper" is the validation flight's (harness.validation):
# hovering height, level, at rest, the controller as it boots.
START_PROTOCOLS = {"paper": INITIAL_POSE}
FUTURE_START_PROTOCOLS = ("floor", "hover")
SAMPLE_METHODS = ("lhs", "random")
DISTRIBUTIONS = ("uniform", "normal")
TOP_LEVEL = ("flight", "config", "grid", "sample", "points", "scenario")


class SpecError(ValueError):
    """A sweep spec that cannot be flown; the message names the file, the table and the parameter."""


@dataclass(frozen=True)
class Flight:
    """One flight of a sweep: its place in the design, its stable id and every parameter it sets."""

    index: int
    scenario: str
    params: dict[str, Any]  # FMU parameter name -> value (both FMUs; fmu_params.Catalog.split)
    varied: dict[str, Any]  # the subset that the design and the scenario vary (the row's columns)
    flight_id: str = ""  # set once the values have their FMU types (fmu_params.checked_flights)


@dataclass
class SweepSpec:
    source: str
    base_dir: Path
    setpoints: Path | None = None
    log: Path | None = None
    duration_s: float | None = None
    start: str = "paper"
    release: str | None = None
    preset: str | None = None
    fixed: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)
    sample: dict[str, Any] | None = None
    points: list[dict[str, Any]] = field(default_factory=list)
    scenarios: list[tuple[str, dict[str, Any]]] = field(default_factory=lambda: [("default", {})])
    text: str = ""

    @property
    def varied_names(self) -> list[str]:
        names = list(self.grid)
        names += list(self.sample["params"]) if self.sample else []
        for point in self.points:
            names += [n for n in point if n not in names]
        for _, params in self.scenarios:
            names += [n for n in params if n not in names]
        return names

    @property
    def design(self) -> str:
        """'grid', 'sample' or 'points' when only that part is given, 'mixed' for several, 'single' for none
        (one flight per scenario); the report draws heat maps for a 2-D 'grid' and histograms otherwise."""
        parts = [p for p, on in (("grid", self.grid), ("sample", self.sample), ("points", self.points)) if on]
        return parts[0] if len(parts) == 1 else ("mixed" if parts else "single")

    def base_params(self) -> dict[str, Any]:
        out: dict[str, Any] = dict(START_PROTOCOLS[self.start])
        if self.preset is not None:
            out["preset"] = self.preset
        if self.release is not None:
            out["release"] = self.release
        out.update(self.fixed)
        return out

    def digest(self) -> str:
        """What every flight shares: the flight's inputs (file contents, not names) and the duration."""
        blob = {
            "setpoints": _file_digest(self.setpoints),
            "log": _file_digest(self.log),
            "duration_s": self.duration_s,
            "start": self.start,
        }
        return hashlib.sha256(json.dumps(blob, sort_keys=True).encode()).hexdigest()

    def flights(self) -> list[Flight]:
        base = self.base_params()
        out = []
        for scenario, fixed in self.scenarios:
            for point in design_points(self):
                varied = {**fixed, **point}
                params = {**base, **varied}
                out.append(Flight(len(out), scenario, params, varied))
        return out


def flight_id(spec_digest: str, scenario: str, params: dict[str, Any]) -> str:
    """Stable across runs and machines: the spec digest, the scenario and the parameters, canonical JSON."""
    blob = json.dumps({"spec": spec_digest, "scenario": scenario, "params": params}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _file_digest(path: Path | None) -> str | None:
    return None if path is None else hashlib.sha256(path.read_bytes()).hexdigest()


# --------------------------------------------------------------------------------------------- parsing


def load_spec(path: str | Path) -> SweepSpec:
    """Read and parse a spec file (SpecError for anything wrong with it; FMU checks are check_spec's)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SpecError(f"sweep spec {path}: cannot be read ({exc.strerror or exc})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"sweep spec {path}: not valid TOML ({exc})") from None
    spec = parse_spec(data, path.resolve().parent, str(path))
    spec.text = text
    return spec


def parse_spec(data: dict[str, Any], base_dir: Path, source: str = "<spec>") -> SweepSpec:
    def fail(msg: str) -> SpecError:
        return SpecError(f"sweep spec {source}: {msg}")

    unknown = [k for k in data if k not in TOP_LEVEL]
    if unknown:
        raise fail(f"unknown table [{unknown[0]}]{_nearest(unknown[0], TOP_LEVEL)}")
    spec = SweepSpec(source=source, base_dir=base_dir)
    _parse_flight(spec, _table(data, "flight", fail, required=True), fail)
    _parse_config(spec, _table(data, "config", fail), fail)
    spec.grid = {name: _axis(name, value, fail) for name, value in _table(data, "grid", fail).items()}
    if "sample" in data:
        spec.sample = _parse_sample(_table(data, "sample", fail), fail)
    if "points" in data:
        spec.points = [dict(_checked_table(p, "[[points]]", fail)) for p in _array(data, "points", fail)]
    if "scenario" in data:
        spec.scenarios = _parse_scenarios(_array(data, "scenario", fail), fail)
    owners: dict[str, str] = {}
    parts = [("[grid]", spec.grid), ("[sample.params]", spec.sample["params"] if spec.sample else {})]
    parts += [("[[points]]", set().union(*spec.points) if spec.points else set())]
    for part, names in parts:
        for name in names:
            if name in owners:
                raise fail(f"parameter '{name}' is varied in both {owners[name]} and {part}")
            owners[name] = part
    for scen, params in spec.scenarios:
        clash = sorted(set(params) & set(owners))
        if clash:
            raise fail(f"scenario '{scen}' fixes '{clash[0]}', which {owners[clash[0]]} varies")
    return spec


def _table(data: dict, key: str, fail, required: bool = False) -> dict[str, Any]:
    if key not in data:
        if required:
            raise fail(f"missing table [{key}]")
        return {}
    return _checked_table(data[key], f"[{key}]", fail)


def _checked_table(value: Any, what: str, fail) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise fail(f"{what} must be a table, got {value!r}")
    return value


def _array(data: dict, key: str, fail) -> list:
    value = data[key]
    if not isinstance(value, list) or not value:
        raise fail(f"[[{key}]] must be an array of tables with at least one entry")
    return value


def _keys(table: dict, allowed: tuple[str, ...], what: str, fail) -> None:
    for key in table:
        if key not in allowed:
            raise fail(f"{what}: unknown key '{key}'{_nearest(key, allowed)}")


def _number(value: Any, what: str, fail) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise fail(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _parse_flight(spec: SweepSpec, flight: dict, fail) -> None:
    _keys(flight, ("setpoints", "log", "duration_s", "start"), "[flight]", fail)
    if "setpoints" in flight and "log" in flight:
        raise fail("[flight] takes `setpoints` or `log`, not both (a log's setpoints are flown)")
    for key in ("setpoints", "log"):
        if key in flight:
            path = spec.base_dir / str(flight[key])
            if not path.is_file():
                raise fail(f"[flight] {key} = '{flight[key]}': no such file ({path.name})")
            setattr(spec, key, path)
    if "duration_s" in flight:
        spec.duration_s = _number(flight["duration_s"], "[flight] duration_s", fail)
        if spec.duration_s <= 0.0:
            raise fail(f"[flight] duration_s must be > 0, got {spec.duration_s:g}")
    start = flight.get("start", "paper")
    if start in FUTURE_START_PROTOCOLS:
        raise fail(f"[flight] start = '{start}' is not yet supported; the only start protocol now is 'paper'")
    if start not in START_PROTOCOLS:
        raise fail(f"[flight] unknown start protocol '{start}'; supported: {', '.join(START_PROTOCOLS)}")
    spec.start = start


def _parse_config(spec: SweepSpec, config: dict, fail) -> None:
    _keys(config, ("release", "preset", "params"), "[config]", fail)
    for key in ("release", "preset"):
        if key in config:
            if not isinstance(config[key], str):
                raise fail(f"[config] {key} must be a string, got {config[key]!r}")
            setattr(spec, key, config[key])
    if "params" in config:
        path = spec.base_dir / str(config["params"])
        try:
            values = json.loads(path.read_text())
        except OSError:
            raise fail(f"[config] params = '{config['params']}': no such file") from None
        except json.JSONDecodeError as exc:
            raise fail(f"[config] params file {path.name}: not valid JSON ({exc})") from None
        if not isinstance(values, dict):
            raise fail(f"[config] params file {path.name}: must hold a JSON object of name -> value")
        spec.fixed = values


def _axis(name: str, value: Any, fail) -> list[Any]:
    """One grid axis: a list of values, or {start, stop, num} (inclusive, evenly spaced)."""
    where = f"[grid] '{name}'"
    if isinstance(value, list):
        if not value:
            raise fail(f"{where}: empty list of values")
        return list(value)
    if not isinstance(value, dict):
        raise fail(f"{where}: give a list of values or {{start, stop, num}}, got {value!r}")
    _keys(value, ("start", "stop", "num"), where, fail)
    missing = [k for k in ("start", "stop", "num") if k not in value]
    if missing:
        raise fail(f"{where}: missing '{missing[0]}' (a range needs start, stop and num)")
    start, stop = (
        _number(value["start"], f"{where} start", fail),
        _number(value["stop"], f"{where} stop", fail),
    )
    num = value["num"]
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise fail(f"{where}: empty range, num must be an integer >= 1, got {num!r}")
    if num > 1 and start == stop:
        raise fail(f"{where}: empty range, start and stop are both {start:g} with num = {num}")
    if num == 1:
        return [start]
    return [start + (stop - start) * i / (num - 1) for i in range(num)]


def _parse_sample(sample: dict, fail) -> dict[str, Any]:
    _keys(sample, ("method", "n", "seed", "params"), "[sample]", fail)
    method = sample.get("method", "lhs")
    if method not in SAMPLE_METHODS:
        raise fail(f"[sample] method '{method}' unknown; choose {' or '.join(SAMPLE_METHODS)}")
    n = sample.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise fail(f"[sample] n must be an integer >= 1 (the number of samples), got {n!r}")
    seed = sample.get("seed")
    if seed is None or isinstance(seed, bool) or not isinstance(seed, int):
        raise fail(f"[sample] needs an integer seed (so that a re-run draws the same flights), got {seed!r}")
    params = _checked_table(sample.get("params", {}), "[sample.params]", fail)
    if not params:
        raise fail("[sample.params] is empty: name at least one parameter and its distribution")
    return {
        "method": method,
        "n": n,
        "seed": seed,
        "params": {k: _dist(k, v, fail) for k, v in params.items()},
    }


def _dist(name: str, value: Any, fail) -> dict[str, float | str]:
    where = f"[sample.params] '{name}'"
    value = _checked_table(value, where, fail)
    kind = value.get("dist")
    if kind not in DISTRIBUTIONS:
        raise fail(f"{where}: dist must be {' or '.join(DISTRIBUTIONS)}, got {kind!r}")
    if kind == "uniform":
        _keys(value, ("dist", "low", "high"), where, fail)
        for key in ("low", "high"):
            if key not in value:
                raise fail(f"{where}: a uniform distribution needs low and high")
        low, high = _number(value["low"], f"{where} low", fail), _number(value["high"], f"{where} high", fail)
        if not low < high:
            raise fail(f"{where}: empty range, low = {low:g} is not below high = {high:g}")
        return {"dist": kind, "low": low, "high": high}
    _keys(value, ("dist", "mean", "std", "low", "high"), where, fail)
    for key in ("mean", "std"):
        if key not in value:
            raise fail(f"{where}: a normal distribution needs mean and std (low and high optional)")
    out: dict[str, float | str] = {
        "dist": kind,
        "mean": _number(value["mean"], f"{where} mean", fail),
        "std": _number(value["std"], f"{where} std", fail),
        "low": _number(value["low"], f"{where} low", fail) if "low" in value else -math.inf,
        "high": _number(value["high"], f"{where} high", fail) if "high" in value else math.inf,
    }
    if out["std"] <= 0.0:
        raise fail(f"{where}: std must be > 0, got {out['std']:g}")
    if not out["low"] < out["high"]:
        raise fail(f"{where}: empty range, low = {out['low']:g} is not below high = {out['high']:g}")
    if not out["low"] <= out["mean"] <= out["high"]:
        raise fail(f"{where}: the mean {out['mean']:g} lies outside [low, high]")
    return out


def _parse_scenarios(items: list, fail) -> list[tuple[str, dict[str, Any]]]:
    out, seen = [], set()
    for i, item in enumerate(items):
        item = _checked_table(item, f"[[scenario]] #{i + 1}", fail)
        _keys(item, ("name", "params"), f"[[scenario]] #{i + 1}", fail)
        name = item.get("name")
        if not isinstance(name, str) or not name:
            raise fail(f"[[scenario]] #{i + 1} needs a name")
        if name in seen:
            raise fail(f"two scenarios are named '{name}'")
        seen.add(name)
        out.append((name, dict(_checked_table(item.get("params", {}), f"scenario '{name}' params", fail))))
    return out


# --------------------------------------------------------------------------------------------- design


def sample_points(sample: dict[str, Any]) -> list[dict[str, float]]:
    """n points drawn from the distributions: unit-cube points (LHS or pseudo-random, seeded) through the
    inverse CDFs, so both methods share one mapping and a truncated normal stays inside its bounds."""
    import numpy as np
    from scipy.stats import norm, qmc

    names = list(sample["params"])
    n, seed = sample["n"], sample["seed"]
    if sample["method"] == "lhs":
        unit = qmc.LatinHypercube(d=len(names), seed=seed).random(n)
    else:
        unit = np.random.default_rng(seed).random((n, len(names)))
    columns = []
    for k, name in enumerate(names):
        d, u = sample["params"][name], unit[:, k]
        if d["dist"] == "uniform":
            columns.append(d["low"] + (d["high"] - d["low"]) * u)
        else:
            lo, hi = norm.cdf([(d["low"] - d["mean"]) / d["std"], (d["high"] - d["mean"]) / d["std"]])
            columns.append(d["mean"] + d["std"] * norm.ppf(lo + (hi - lo) * u))
    return [{name: float(columns[k][i]) for k, name in enumerate(names)} for i in range(n)]


def design_points(spec: SweepSpec) -> list[dict[str, Any]]:
    parts: list[list[dict[str, Any]]] = []
    if spec.grid:
        names = list(spec.grid)
        parts.append(
            [dict(zip(names, combo, strict=True)) for combo in itertools.product(*spec.grid.values())]
        )
    if spec.sample:
        parts.append(sample_points(spec.sample))
    if spec.points:
        parts.append(spec.points)
    out = []
    for combo in itertools.product(*parts):
        point: dict[str, Any] = {}
        for piece in combo:
            point.update(piece)
        out.append(point)
    return out


def _nearest(name: str, choices) -> str:
    close = nearest(name, choices, cutoff=0.5)
    return f" (did you mean '{close}'?)" if close else ""
