"""A live view of vehicles while they fly: what a server (`cfsim serve --view`, `--record`) calls each tick.

    view = LiveView(web=True)                # a web viewer on 127.0.0.1; view.url is the page to open
    view = LiveView(record="flight.rrd")     # or a recording written as it flies (both may be given)
    view.log_vehicle("cf1", t_s, {"x": .., "y": .., "z": .., "roll": .., "pitch": .., "yaw": .., ...})
    view.close()

The state uses the recorder's column names (harness.cosim.recorder): x, y, z (m), roll, pitch, yaw (rad,
ZYX, right-handed), and optionally m1..m4 (PWM counts), vbat (V), x_sp, y_sp, z_sp (m) and yaw_sp (rad).
Each vehicle gets the entities of harness.view.recording under world/serve/<name> and plots/.../<name>, on
the same one time line (TIMELINE, the simulated time in s). A server ticks at 1 kHz; the view keeps one
sample per vehicle every 1/rate_hz simulated seconds, which is what a viewer can draw.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from harness.files import check_output_file
from harness.view import geometry
from harness.view.recording import PALETTE, SETPOINT_COLOUR, TIMELINE, blueprint, entity_part, log_shape
from harness.view.sdk import rerun

REQUIRED = ("x", "y", "z", "roll", "pitch", "yaw")


class LiveView:
    """Streams vehicles to a rerun web viewer on loopback, to a running viewer, or to a file."""

    def __init__(
        self,
        *,
        web: bool = False,
        web_port: int = 9090,
        grpc_port: int = 9876,
        connect: str | None = None,
        record: str | Path | None = None,
        rate_hz: float = 50.0,
        application_id: str = "cfsim-serve",
    ) -> None:
        rr = rerun()
        if not (web or connect or record):
            raise ValueError("a live view needs somewhere to go: web=True, connect=URL or record=FILE.rrd")
        if not rate_hz > 0.0:
            raise ValueError(f"rate_hz must be positive, got {rate_hz!r}")
        self._rr = rr
        self._period_s = 1.0 / rate_hz
        self._vehicles: dict[str, dict[str, Any]] = {}
        self._streams: list[Any] = []
        self.url: str | None = None
        if record is not None:
            path = check_output_file(record, "--record")
            rec = self._stream(application_id)
            rec.save(path)
        if connect is not None:
            rec = self._stream(application_id)
            rec.connect_grpc(connect)
        if web:
            rec = self._stream(application_id)
            # loopback only: the viewer and its data never leave this machine
            grpc = rec.serve_relay(bind_ip="127.0.0.1", grpc_port=grpc_port)
            rr.serve_web_viewer(bind_ip="127.0.0.1", web_port=web_port, open_browser=False, connect_to=grpc)
            self.url = f"http://127.0.0.1:{web_port}/?url={grpc}"
        for rec in self._streams:
            rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def _stream(self, application_id: str) -> Any:
        rec = self._rr.RecordingStream(application_id)
        # one time line: the simulated time only, not the wall clock and log order rerun adds by default
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        self._streams.append(rec)
        return rec

    def log_vehicle(self, name: str, t_s: float, state: Mapping[str, float]) -> None:
        """One vehicle's state at simulated time t_s (s); kept if rate_hz's period has passed since the
        vehicle's last kept sample (the first is always kept)."""
        missing = [k for k in REQUIRED if k not in state]
        if missing:
            raise ValueError(f"vehicle {name}: the state has no {', '.join(missing)}")
        vehicle = self._vehicles.get(name)
        if vehicle is None:
            vehicle = self._add(name)
        elif t_s < vehicle["last_t"] + self._period_s - 1e-9:
            return
        vehicle["last_t"] = t_s
        rr = self._rr
        base, key = vehicle["base"], vehicle["key"]
        position = [float(state["x"]), float(state["y"]), float(state["z"])]
        q = geometry.quaternions_xyzw(float(state["roll"]), float(state["pitch"]), float(state["yaw"]))
        for rec in self._streams:
            rec.set_time(TIMELINE, duration=float(t_s))
            rec.log(f"{base}/body", rr.Transform3D(translation=position, quaternion=np.asarray(q)))
            rec.log(f"{base}/trail", rr.Points3D([position]))
            for axis, value in zip("xyz", position, strict=True):
                rec.log(f"plots/position/{axis}/{key}", rr.Scalars(value))
            for axis in ("roll", "pitch", "yaw"):
                rec.log(f"plots/attitude/{axis}/{key}", rr.Scalars(math.degrees(float(state[axis]))))
            for k in range(1, 5):
                if f"m{k}" in state:
                    rec.log(f"plots/pwm/m{k}/{key}", rr.Scalars(float(state[f"m{k}"])))
            if "vbat" in state:
                rec.log(f"plots/vbat/{key}", rr.Scalars(float(state["vbat"])))
            if all(f"{a}_sp" in state for a in "xyz"):
                setpoint = [float(state[f"{a}_sp"]) for a in "xyz"]
                rec.log(f"world/serve/{key}/setpoint", rr.Points3D([setpoint]))
                for axis, value in zip("xyz", setpoint, strict=True):
                    rec.log(f"plots/position/{axis}/{key}_setpoint", rr.Scalars(value))
            if "yaw_sp" in state:
                rec.log(
                    f"plots/attitude/yaw/{key}_setpoint", rr.Scalars(math.degrees(float(state["yaw_sp"])))
                )

    def _add(self, name: str) -> dict[str, Any]:
        """A vehicle seen for the first time: its shape, its series' styles, and a layout that trails it."""
        rr = self._rr
        colour = PALETTE[len(self._vehicles) % len(PALETTE)]
        key = entity_part(name)
        vehicle = {"base": f"world/serve/{key}", "key": key, "colour": colour, "last_t": -math.inf}
        self._vehicles[name] = vehicle
        layout = blueprint([f"serve/{v['key']}" for v in self._vehicles.values()], with_residuals=False)
        for rec in self._streams:
            log_shape(rec, vehicle["base"], name, colour)
            setpoint_style = rr.Points3D.from_fields(colors=[SETPOINT_COLOUR], radii=[0.01])
            rec.log(f"{vehicle['base']}/setpoint", setpoint_style, static=True)
            series = [*(f"position/{a}" for a in "xyz"), *(f"attitude/{a}" for a in ("roll", "pitch", "yaw"))]
            series += [f"pwm/m{k}" for k in range(1, 5)] + ["vbat"]
            for s in series:
                rec.log(
                    f"plots/{s}/{key}", rr.SeriesLines(colors=[colour], names=[f"{name} {s}"]), static=True
                )
            rec.send_blueprint(layout)
        return vehicle

    def close(self) -> None:
        """Flush every stream (a recording is complete on disk after this)."""
        for rec in self._streams:
            rec.flush()
            rec.disconnect()
        self._streams = []

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
