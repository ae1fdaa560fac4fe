"""A rerun recording (.rrd) of one or more flights, with the logged flight beside them when there is one.

What a recording holds (docs/VIEW.md lists it with the viewer's layout), all on one time line, TIMELINE (the
flight's time in s), so that scrubbing moves everything together:

    world                                    NWU, z up (harness.view.geometry)
    world/<track>/body                       the vehicle's pose: position and attitude, one per sample
    world/<track>/body/frame, .../rotors     its two diagonal arms, a heading arrow and its four rotors
    world/<track>/trail                      the path flown so far (shown from the start up to the cursor)
    world/<track>/end                        where a flight that did not finish stopped, and why
    world/setpoint                           the position setpoint held
    plots/position/<x|y|z>/<name>            m, simulated, logged and the setpoint
    plots/attitude/<roll|pitch|yaw>/<name>   deg, simulated and logged (and the yaw setpoint)
    plots/residual/<channel>/<name>          simulation − log (cm, deg), on the samples both have
    plots/pwm/<m1..m4>/<name>                motor PWM (counts), simulated and logged
    plots/vbat/<name>                        battery voltage (V)

<track> is a Track's path: `sim/<name>` for a simulated flight, `log` for the logged one,
`sweep/<status>/<name>` for a sweep's flights (so the diverged ones are one branch of the tree, drawn red).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult
from harness.files import check_output_file
from harness.view import geometry
from harness.view.sdk import rerun

TIMELINE = "time"
APPLICATION_ID = "cfsim"
LOG_COLOUR = (20, 20, 20)
SETPOINT_COLOUR = (230, 160, 0)
DIVERGED_COLOUR = (220, 20, 20)
# Distinct colours for simulated flights, in order (the validation report passes its own).
PALETTE = ((31, 119, 180), (148, 103, 189), (44, 160, 44), (255, 127, 14), (23, 190, 207), (140, 86, 75))

_POSITION = ("x", "y", "z")
_ATTITUDE = ("roll", "pitch", "yaw")


@dataclass
class Track:
    """One vehicle's samples: time (s), position (m, world), attitude (ZYX rad) and what else was recorded."""

    name: str
    path: str  # under world/: sim/<name>, log, sweep/<status>/<name>
    t_s: np.ndarray
    position_m: np.ndarray  # (N, 3)
    rpy_rad: np.ndarray  # (N, 3) roll, pitch (right-handed, + nose down), yaw
    pwm: np.ndarray | None = None  # (N, 4) counts, M1..M4
    vbat_v: np.ndarray | None = None
    setpoint_m: np.ndarray | None = None  # (N, 3) the position setpoint held
    yaw_sp_rad: np.ndarray | None = None
    colour: tuple[int, int, int] = PALETTE[0]
    status: str = "ok"
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def entity_part(name: str) -> str:
    """A name as one part of an entity path (a space or a slash in it escaped, as rerun spells them)."""
    return rerun().escape_entity_path_part(name)


def _columns(source: Any, names: Sequence[str]) -> np.ndarray | None:
    if not all(n in source for n in names):
        return None
    return np.column_stack([np.asarray(source[n], dtype=float) for n in names])


def track_from_result(
    result: FlightResult, name: str, *, path: str | None = None, colour: tuple[int, int, int] = PALETTE[0]
) -> Track:
    """A recorded flight (harness.cosim.recorder: columns x, y, z, roll, pitch, yaw in rad, m1..m4, vbat,
    x_sp.., yaw_sp) as a Track; the pose columns are required, the others used when present."""
    cols = set(result.columns)
    missing = [c for c in ("t_s", *_POSITION, *_ATTITUDE) if c not in cols]
    if missing:
        raise ValueError(
            f"{name}: the trajectory has no column(s) {', '.join(missing)} (has {', '.join(result.columns)})"
        )
    table = {c: result[c] for c in result.columns}
    return Track(
        name=name,
        path=path or f"sim/{entity_part(name)}",
        t_s=table["t_s"],
        position_m=_columns(table, _POSITION),
        rpy_rad=_columns(table, _ATTITUDE),
        pwm=_columns(table, ("m1", "m2", "m3", "m4")),
        vbat_v=table.get("vbat"),
        setpoint_m=_columns(table, ("x_sp", "y_sp", "z_sp")),
        yaw_sp_rad=table.get("yaw_sp"),
        colour=colour,
        status=result.status,
        message=result.message,
    )


def track_from_log(log: Table, name: str = "log") -> Track:
    """A flight log (harness.validation.logformats' Table: x_m.., roll_deg, pitch_deg right-handed, yaw_deg,
    m1_pwm.., vbat_v, x_sp_m..) as the logged Track."""
    cols = log.columns
    return Track(
        name=name,
        path="log",
        t_s=np.asarray(log["t_s"], dtype=float),
        position_m=_columns(cols, ("x_m", "y_m", "z_m")),
        rpy_rad=np.radians(_columns(cols, ("roll_deg", "pitch_deg", "yaw_deg"))),
        pwm=_columns(cols, ("m1_pwm", "m2_pwm", "m3_pwm", "m4_pwm")),
        vbat_v=cols.get("vbat_v"),
        setpoint_m=_columns(cols, ("x_sp_m", "y_sp_m", "z_sp_m")),
        yaw_sp_rad=np.radians(cols["yaw_sp_deg"]) if "yaw_sp_deg" in cols else None,
        colour=LOG_COLOUR,
    )


def residuals(sim: Track, log: Track) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """sim − log on the milliseconds both have: times (s) and x, y, z in cm, roll, pitch, yaw in deg (yaw
    wrapped to ±180 deg, as the report's residuals are)."""
    sim_ms = np.rint(sim.t_s * 1000.0).astype(np.int64)
    log_ms = np.rint(log.t_s * 1000.0).astype(np.int64)
    _, i_sim, i_log = np.intersect1d(sim_ms, log_ms, return_indices=True)
    out: dict[str, np.ndarray] = {}
    for k, axis in enumerate(_POSITION):
        out[axis] = 100.0 * (sim.position_m[i_sim, k] - log.position_m[i_log, k])
    for k, axis in enumerate(_ATTITUDE):
        err = np.degrees(sim.rpy_rad[i_sim, k] - log.rpy_rad[i_log, k])
        out[axis] = (err + 180.0) % 360.0 - 180.0 if axis == "yaw" else err
    return sim.t_s[i_sim], out


def log_shape(rec: Any, base: str, name: str, colour: tuple[int, int, int]) -> None:
    """The vehicle's static shape under base/body (posed by base/body's transform) and the trail's style:
    the two diagonal arms, a heading arrow along body x, the four rotors with their spin, its centre."""
    rr = rerun()
    hubs = geometry.rotor_hubs_m()
    rec.log(
        f"{base}/body/frame",
        rr.LineStrips3D([hubs[[0, 2]], hubs[[1, 3]]], colors=[colour], radii=[0.002]),
        static=True,
    )
    rec.log(f"{base}/body/heading", rr.Arrows3D(vectors=[[0.06, 0.0, 0.0]], colors=[colour], radii=[0.002]),
            static=True)  # fmt: skip
    spins = geometry.rotor_spins()
    rec.log(
        f"{base}/body/rotors",
        rr.LineStrips3D(
            [geometry.rotor_circle(h) for h in hubs],
            colors=[colour] * 4,
            radii=[0.0015] * 4,
            labels=[f"M{k + 1} {'ccw' if s > 0 else 'cw'}" for k, s in enumerate(spins)],
            show_labels=False,
        ),
        static=True,
    )
    rec.log(f"{base}/body", rr.Points3D([[0.0, 0.0, 0.0]], colors=[colour], radii=[0.006], labels=[name]),
            static=True)  # fmt: skip
    rec.log(f"{base}/trail", rr.Points3D.from_fields(colors=[colour], radii=[0.0015]), static=True)


def clipped(track: Track, t_end_s: float) -> Track:
    """The track's samples up to t_end_s (a log longer than the simulated span is shown over that span)."""
    keep = track.t_s <= t_end_s + 1e-9
    if keep.all():
        return track

    def cut(a):
        return None if a is None else a[keep]

    return replace(
        track, t_s=track.t_s[keep], position_m=track.position_m[keep], rpy_rad=track.rpy_rad[keep],
        pwm=cut(track.pwm), vbat_v=cut(track.vbat_v), setpoint_m=cut(track.setpoint_m),
        yaw_sp_rad=cut(track.yaw_sp_rad),
    )  # fmt: skip


class _Writer:
    """Sends the columns of each track to one recording stream."""

    def __init__(self, rec: Any) -> None:
        self.rr = rerun()
        self.rec = rec

    def series(self, entity: str, t_s: np.ndarray, values: np.ndarray, name: str, colour) -> None:
        rr = self.rr
        self.rec.log(entity, rr.SeriesLines(colors=[colour], names=[name], widths=[1.2]), static=True)
        self.rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t_s, dtype=float))],
            columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
        )

    def vehicle(self, track: Track) -> None:
        """The body posed at every sample, its static shape, the trail and an end marker."""
        rr = self.rr
        base = f"world/{track.path}"
        time = [rr.TimeColumn(TIMELINE, duration=track.t_s)]
        quats = geometry.quaternions_xyzw(*track.rpy_rad.T)
        self.rec.send_columns(
            f"{base}/body",
            indexes=time,
            columns=rr.Transform3D.columns(translation=track.position_m, quaternion=quats),
        )
        log_shape(self.rec, base, track.name, track.colour)
        self.rec.send_columns(
            f"{base}/trail",
            indexes=time,
            columns=rr.Points3D.columns(positions=track.position_m).partition([1] * len(track.t_s)),
        )
        if track.status != "ok" and len(track.t_s):
            why = f"{track.name}: {track.status} at t = {track.t_s[-1]:.2f} s"
            if track.message:
                why += f" ({track.message})"
            self.rec.log(
                f"{base}/end",
                rr.Points3D([track.position_m[-1]], colors=[DIVERGED_COLOUR], radii=[0.02], labels=[why]),
                static=True,
            )

    def plots(self, track: Track, log: Track | None) -> None:
        key = entity_part(track.name)
        for k, axis in enumerate(_POSITION):
            self.series(f"plots/position/{axis}/{key}", track.t_s, track.position_m[:, k],
                        f"{track.name} {axis} (m)", track.colour)  # fmt: skip
        for k, axis in enumerate(_ATTITUDE):
            self.series(f"plots/attitude/{axis}/{key}", track.t_s, np.degrees(track.rpy_rad[:, k]),
                        f"{track.name} {axis} (deg)", track.colour)  # fmt: skip
        if track.pwm is not None:
            for k in range(4):
                self.series(f"plots/pwm/m{k + 1}/{key}", track.t_s, track.pwm[:, k],
                            f"{track.name} m{k + 1} (counts)", track.colour)  # fmt: skip
        if track.vbat_v is not None:
            self.series(f"plots/vbat/{key}", track.t_s, track.vbat_v, f"{track.name} vbat (V)", track.colour)
        if log is not None and track is not log:
            t, err = residuals(track, log)
            for axis, values in err.items():
                unit = "cm" if axis in _POSITION else "deg"
                self.series(f"plots/residual/{axis}/{key}", t, values,
                            f"{track.name} {axis} − log ({unit})", track.colour)  # fmt: skip

    def setpoint(self, track: Track) -> None:
        rr = self.rr
        if track.setpoint_m is None:
            return
        time = [rr.TimeColumn(TIMELINE, duration=track.t_s)]
        self.rec.log("world/setpoint", rr.Points3D.from_fields(colors=[SETPOINT_COLOUR], radii=[0.01],
                                                               labels=["setpoint"]), static=True)  # fmt: skip
        self.rec.send_columns(
            "world/setpoint",
            indexes=time,
            columns=rr.Points3D.columns(positions=track.setpoint_m).partition([1] * len(track.t_s)),
        )
        for k, axis in enumerate(_POSITION):
            self.series(f"plots/position/{axis}/setpoint", track.t_s, track.setpoint_m[:, k],
                        f"setpoint {axis} (m)", SETPOINT_COLOUR)  # fmt: skip
        if track.yaw_sp_rad is not None:
            self.series("plots/attitude/yaw/setpoint", track.t_s, np.degrees(track.yaw_sp_rad),
                        "setpoint yaw (deg)", SETPOINT_COLOUR)  # fmt: skip


def blueprint(trail_paths: Sequence[str], with_residuals: bool, points: np.ndarray | None = None) -> Any:
    """The viewer's layout: the 3-D scene beside the time series, the trails (world/<path>/trail) drawn up
    to the time cursor; points (m, world), when given, place the camera."""
    rr = rerun()
    rrb = rr.blueprint
    trail_range = rr.VisibleTimeRange(
        TIMELINE, start=rr.TimeRangeBoundary.infinite(), end=rr.TimeRangeBoundary.cursor_relative()
    )
    overrides = {f"world/{p}/trail": [trail_range] for p in trail_paths}
    eye = None
    if points is not None and len(points):
        # south-east of the flights and above them, looking at where they spend most time (the median
        # position: a hover, not the empty middle of a box of steps), far enough back to see the whole box
        target = np.median(points, axis=0)
        size = max(float(np.max(points.max(axis=0) - points.min(axis=0))), 0.5)
        eye = rrb.EyeControls3D(position=target + size * np.array([-0.9, -0.9, 0.6]), look_target=target)
    scene = rrb.Spatial3DView(name="3-D", origin="/world", overrides=overrides, eye_controls=eye)
    tabs = [rrb.TimeSeriesView(name=f"pwm {m}", origin=f"/plots/pwm/{m}") for m in ("m1", "m2", "m3", "m4")]
    tabs.append(rrb.TimeSeriesView(name="vbat", origin="/plots/vbat"))
    if with_residuals:
        tabs.insert(0, rrb.TimeSeriesView(name="residuals", origin="/plots/residual"))
    plots = rrb.Vertical(
        rrb.TimeSeriesView(name="position", origin="/plots/position"),
        rrb.TimeSeriesView(name="attitude", origin="/plots/attitude"),
        rrb.Tabs(*tabs),
    )
    return rrb.Blueprint(rrb.Horizontal(scene, plots, column_shares=[3, 2]), rrb.TimePanel(timeline=TIMELINE))


def write_recording(
    out: str | Path,
    tracks: Sequence[Track],
    log: Track | None = None,
    *,
    title: str = "cfsim flight",
    plots: bool = True,
) -> Path:
    """Write the tracks (and the logged one) as one recording at `out`; returns its path. `plots=False`
    leaves out the time series (a sweep of many flights: the 3-D scene only)."""
    rr = rerun()
    out = check_output_file(out, "recording")
    spans = [float(t.t_s[-1]) for t in tracks if len(t.t_s)]
    if log is not None and spans:
        log = clipped(log, max(spans))
    everything = [*tracks, *([log] if log is not None else [])]
    rec = rr.RecordingStream(APPLICATION_ID, send_properties=True)
    tmp = out.with_name(f".{out.name}.partial")
    points = np.concatenate([t.position_m for t in everything if len(t.t_s)] or [np.zeros((1, 3))])
    layout = blueprint([t.path for t in everything], with_residuals=log is not None and plots, points=points)
    rec.save(tmp, default_blueprint=layout)
    rec.send_recording_name(title)
    w = _Writer(rec)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    setpoint_source = log if log is not None and log.setpoint_m is not None else next(
        (t for t in tracks if t.setpoint_m is not None), None
    )  # fmt: skip
    if setpoint_source is not None:
        w.setpoint(setpoint_source)
    for track in everything:
        w.vehicle(track)
        if plots:
            w.plots(track, log)
    rec.flush()
    rec.disconnect()
    tmp.replace(out)
    return out


def write_run_recording(result: FlightResult, csv: str | Path) -> Path:
    """`cfsim run --rrd`: the flight as <csv stem>.rrd beside its CSV."""
    csv = Path(csv)
    return write_recording(csv.with_suffix(".rrd"), [track_from_result(result, "run")], title=csv.name)
