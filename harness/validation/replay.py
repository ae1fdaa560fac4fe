"""The data of the HTML report's 3-D replay (the "replay" block of harness.validation.html, drawn by
replay.js beside this module): every configuration's flight and the logged one, resampled to one frame grid
of at most MAX_FRAMES frames, with the vehicle's rotor hubs from harness.view.geometry."""

from __future__ import annotations

from importlib.resources import files

import numpy as np

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult
from harness.view import geometry

MAX_FRAMES = 2400  # the paper's 230 s flight: a frame every 0.1 s, about 0.5 MB of JSON for six tracks
# The vehicle spans 9 cm, a flight a few metres: drawn this many times its size so that its attitude shows.
VEHICLE_SCALE = 4.0
LOG_COLOUR = "#000000"
SETPOINT_COLOUR = "#e6a000"


def script() -> str:
    """The replay's JavaScript, inlined into the page."""
    return files("harness.validation").joinpath("replay.js").read_text(encoding="utf-8")


def _hex(colour: str | None, fallback: str) -> str:
    if colour is None:
        return fallback
    from matplotlib.colors import to_hex

    return to_hex(colour)


def _resampled(t_s: np.ndarray, values: np.ndarray, grid: np.ndarray, angle: bool = False) -> list[float]:
    """values at the grid times up to the track's own end (angles unwrapped first, so that yaw crossing
    ±180 deg does not turn the vehicle the long way round between two frames)."""
    grid = grid[grid <= t_s[-1] + 1e-9]
    v = np.unwrap(values) if angle else values
    return [round(float(x), 4) for x in np.interp(grid, t_s, v)]


def _track(name: str, colour: str, t_s, x, y, z, roll, pitch, yaw, grid) -> dict:
    """Position (m) and the body's x and y axes in the world frame (harness.view.geometry) per frame."""
    out: dict = {"name": name, "colour": colour}
    for key, values in (("x", x), ("y", y), ("z", z)):
        out[key] = _resampled(t_s, np.asarray(values, dtype=float), grid)
    rpy = [_resampled(t_s, np.asarray(v, dtype=float), grid, angle=True) for v in (roll, pitch, yaw)]
    q = geometry.quaternions_xyzw(*(np.array(a) for a in rpy))
    for key, axis in (("ex", [1.0, 0.0, 0.0]), ("ey", [0.0, 1.0, 0.0])):
        out[key] = np.round(geometry.rotate(q, np.array(axis)), 4).tolist()
    return out


def replay_data(results: dict[str, FlightResult], log: Table | None, colours: dict[str, str]) -> dict | None:
    """The replay's JSON: frames every dt s over the longest flight, per track x, y, z (m) and the body
    axes ex, ey (unit vectors, world frame); None when there is nothing to replay."""
    flown = {n: r for n, r in results.items() if len(r.data) > 1}
    if not flown:
        return None
    span = max(float(r["t_s"][-1]) for r in flown.values())
    dt = max(0.01, float(np.ceil(span / (MAX_FRAMES - 1) * 100.0) / 100.0))  # whole 10 ms steps
    grid = np.round(np.arange(0.0, span + dt / 2, dt), 6)
    tracks = []
    if log is not None:
        keep = log["t_s"] <= span + 1e-9
        cols = [log[c][keep] for c in ("t_s", "x_m", "y_m", "z_m")]
        angles = [np.radians(log[c][keep]) for c in ("roll_deg", "pitch_deg", "yaw_deg")]
        tracks.append(_track("flight log", LOG_COLOUR, *cols, *angles, grid))
    for name, r in flown.items():
        tracks.append(
            _track(
                f"sim: {name}",
                _hex(colours.get(name), "#1f77b4"),
                r["t_s"],
                r["x"],
                r["y"],
                r["z"],
                r["roll"],
                r["pitch"],
                r["yaw"],
                grid,
            )  # fmt: skip
        )
    data: dict = {
        "dt": dt,
        "n": len(grid),
        "hubs": [[round(float(v), 5) for v in hub[:2]] for hub in geometry.rotor_hubs_m()],
        "prop_radius": geometry.PROP_RADIUS_M,
        "vehicle_scale": VEHICLE_SCALE,
        "tracks": tracks,
    }
    if log is not None and all(c in log for c in ("x_sp_m", "y_sp_m", "z_sp_m")):
        # the setpoint is held, so the grid takes the value last set (no interpolation between steps)
        idx = np.clip(np.searchsorted(log["t_s"], grid + 1e-9, side="right") - 1, 0, len(log["t_s"]) - 1)
        data["setpoint"] = {
            "colour": SETPOINT_COLOUR,
            **{a: [round(float(v), 4) for v in log[f"{a}_sp_m"][idx]] for a in ("x", "y", "z")},
        }
    return data
