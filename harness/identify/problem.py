"""The identification problem: parameter vector -> weighted residuals of in-process flights against logs.

θ is the vector of fitted parameters, each divided by its scale (its value in the base preset, or the size
of its bounds when that is 0), so every component is O(1) for the optimiser and the finite-difference steps.
One evaluation flies every log's setpoints through harness.cosim.inprocess (controller release, plant preset
plus the fitted values) from the paper's cold start, and returns per log a (samples × channels) matrix of
(simulation − log) / noise floor. A flight that diverges scores DIVERGED_RESIDUAL on each remaining sample,
which keeps the optimiser out of unstable regions.

When the base preset's rotor inertia is the one its lag implies (params.rotor_inertia_from_lag) it is
re-derived for every θ, so fitting tau_motor or thrust_to_torque keeps J consistent.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from harness.cosim.setpoints import schedule_from_table
from harness.identify.noise import noise_floor
from harness.names import did_you_mean
from harness.validation.configurations import INITIAL_POSE

# (log column, plant output, factor to the column's unit); yaw is wrapped to ±180°
CHANNELS: tuple[tuple[str, str, float], ...] = (
    ("x_m", "x", 1.0),
    ("y_m", "y", 1.0),
    ("z_m", "z", 1.0),
    ("roll_deg", "roll", 180.0 / np.pi),
    ("pitch_deg", "pitch", 180.0 / np.pi),
    ("yaw_deg", "yaw", 180.0 / np.pi),
    ("m1_pwm", "m1", 1.0),
    ("m2_pwm", "m2", 1.0),
    ("m3_pwm", "m3", 1.0),
    ("m4_pwm", "m4", 1.0),
    ("vbat_v", "vbat", 1.0),
)
_SIMULATED = {c: (o, f) for c, o, f in CHANNELS}  # log column -> (simulated signal, factor to the log's unit)
DIVERGED_RESIDUAL = 100.0
SAMPLE_MS = 10
START_PROTOCOLS = ("paper", "log", "trimmed")  # harness.validation.start, as cfsim validate flies them


@dataclass
class Flight:
    """One log, prepared: its setpoints, sample times and weighted targets."""

    name: str
    schedule: Any
    duration_ms: int
    t_ms: np.ndarray  # sample times scored, ms
    columns: tuple[str, ...]  # log columns used
    floors: np.ndarray  # noise floor per column
    target: np.ndarray  # (samples, columns), log values
    log: Any = None  # the log itself: the "log" and "trimmed" starts read its first pose

    @classmethod
    def from_log(cls, log: Any, floors: dict[str, float] | None = None) -> Flight:
        floors = noise_floor(log) if floors is None else floors
        cols = tuple(c for c, _, _ in CHANNELS if c in log and c in floors)
        t_ms = np.rint(np.asarray(log["t_s"]) * 1000.0).astype(np.int64)
        keep = (t_ms % SAMPLE_MS == 0) & (t_ms >= 0)
        target = np.column_stack([np.asarray(log[c], dtype=float)[keep] for c in cols])
        name = Path(str(log.path)).name
        duration = int(t_ms[keep][-1])
        return cls(
            name, schedule_from_table(log, name), duration, t_ms[keep], cols,
            np.array([floors[c] for c in cols]), target, log,
        )  # fmt: skip


@dataclass
class Problem:
    flights: list[Flight]
    names: tuple[str, ...]
    preset: str = "literature"
    release: str = "2023.11"
    start: str = "paper"
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from crazyflie_plant.params import FIELD_NAMES, FIELD_TYPES, params_for_preset, rotor_inertia_from_lag

        if self.start not in START_PROTOCOLS:
            choices = ", ".join(START_PROTOCOLS)
            raise ValueError(f"start protocol {self.start!r} is not available; choose {choices}")
        for name in self.names:
            if name not in FIELD_NAMES or FIELD_TYPES[name] is not float:
                numeric = [n for n in FIELD_NAMES if FIELD_TYPES[n] is float]
                raise ValueError(
                    f"cannot fit {name!r}: not a numeric plant parameter{did_you_mean(name, numeric)}"
                )
        unknown = sorted(set(self.bounds) - set(self.names))
        if unknown:
            raise ValueError(f"--bounds for parameter(s) not fitted: {', '.join(unknown)}")
        self.bounds = self._physical_bounds(dict(self.bounds))
        base = params_for_preset(self.preset, **INITIAL_POSE)
        self.base_values = np.array([getattr(base, n) for n in self.names], dtype=float)
        self.consistent_inertia = base.j_rotor > 0.0 and base.j_rotor == rotor_inertia_from_lag(base)
        scales = []
        for name, value in zip(self.names, self.base_values, strict=True):
            ends = [abs(b) for b in self.bounds.get(name, ()) if np.isfinite(b)]
            width = max(ends, default=0.0)
            scales.append(abs(value) if value != 0.0 else (width or 1.0))
        self.scales = np.array(scales)

    def _physical_bounds(self, given: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        """--bounds within the plant's physical range (crazyflie_plant.params: no negative lag, drag or mass),
        so that no step of the fit or of its Jacobian flies a plant the model refuses."""
        from crazyflie_plant.params import NONNEGATIVE_FIELDS, POSITIVE_FIELDS

        out = dict(given)
        for name in self.names:
            if name not in POSITIVE_FIELDS and name not in NONNEGATIVE_FIELDS:
                continue
            lo, hi = given.get(name, (-np.inf, np.inf))
            floor = 0.0
            if hi <= floor:
                raise ValueError(f"--bounds {name}={lo:g}:{hi:g}: {name} cannot be negative")
            out[name] = (max(lo, floor), hi)
        return out

    # ------------------------------------------------------------------ θ <-> parameters
    def theta0(self) -> np.ndarray:
        return self.base_values / self.scales

    def theta_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.array([self.bounds.get(n, (-np.inf, np.inf))[0] for n in self.names]) / self.scales
        hi = np.array([self.bounds.get(n, (-np.inf, np.inf))[1] for n in self.names]) / self.scales
        return lo, hi

    def values(self, theta: np.ndarray) -> dict[str, float]:
        """The plant overrides θ stands for (the fitted parameters, and a re-derived rotor inertia)."""
        out = {n: float(v) for n, v in zip(self.names, np.asarray(theta) * self.scales, strict=True)}
        if self.consistent_inertia and "j_rotor" not in out:
            from crazyflie_plant.params import params_for_preset, rotor_inertia_from_lag

            out["j_rotor"] = rotor_inertia_from_lag(params_for_preset(self.preset, **out))
        return out

    # ------------------------------------------------------------------ simulation
    def _start(self, k: int):
        from harness.validation.start import make_start

        flight = self.flights[k]
        return make_start(self.start, flight.log) if flight.log is not None else make_start("paper", None)

    def simulate(self, theta: np.ndarray, k: int) -> np.ndarray:
        """Flight k's (samples × channels) residual matrix, in units of the noise floor."""
        from harness.cosim.inprocess import make_models, run_direct

        flight = self.flights[k]
        record = [_SIMULATED[c][0] for c in flight.columns]
        start = self._start(k)
        plant, ctrl = make_models(self.preset, self.release, {**start.plant, **self.values(theta)})
        result = run_direct(
            plant, ctrl, start.schedule(flight.schedule), flight.duration_ms, record=record,
            record_interval_ms=SAMPLE_MS, progress=False, start_ms=start.start_ms,
        )  # fmt: skip
        return self.score(k, result, result.ok)

    def lane(self, theta: np.ndarray, k: int):
        """Flight k with these values as a lane of harness.batch.run_batch (recorded every SAMPLE_MS), the
        same flight simulate flies; the trimmed start's pre-roll is not in the batched engine."""
        from harness.batch import LaneConfig

        start = self._start(k)
        if start.start_ms != 0:
            raise ValueError(
                f"start protocol {self.start!r} flies a pre-roll, which the batched engine does not; "
                "use --engine inprocess or --start paper/log"
            )
        plant = {**start.plant, **self.values(theta)}
        flight = self.flights[k]
        schedule = start.schedule(flight.schedule)
        return LaneConfig(schedule, flight.duration_ms, self.preset, self.release, plant, record=True)

    def score(self, k: int, result: Any, ok: bool) -> np.ndarray:
        """Flight k's residual matrix from its recorded samples (result[column]: a FlightResult or a recorded
        LaneResult); ok: the flight reached its end."""
        flight = self.flights[k]
        out = np.full(flight.target.shape, DIVERGED_RESIDUAL)
        sim_ms = np.rint(result["t_s"] * 1000.0).astype(np.int64)
        _, i_sim, i_log = np.intersect1d(sim_ms, flight.t_ms, assume_unique=True, return_indices=True)
        for j, col in enumerate(flight.columns):
            name, factor = _SIMULATED[col]
            err = result[name][i_sim] * factor - flight.target[i_log, j]
            if col == "yaw_deg":
                err = (err + 180.0) % 360.0 - 180.0
            out[i_log, j] = err / flight.floors[j]
        if not ok:  # the last samples before a divergence are not trusted either
            out[i_log[-1] :] = DIVERGED_RESIDUAL
        out[~np.isfinite(out)] = DIVERGED_RESIDUAL
        return out

    def with_flights(self, flights: list[Flight]) -> Problem:
        return replace(self, flights=flights)
