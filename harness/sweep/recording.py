"""A sweep as one rerun recording (harness.view.recording): every flight kept with --keep-trajectories as a
vehicle of its own, under world/sweep/<status>/, the diverged ones drawn red with a marker where they stopped.
Written by `cfsim view DIR` (and `cfsim sweep ... --keep-trajectories --rrd`) to DIR/sweep.rrd."""

from __future__ import annotations

import math
from pathlib import Path

RECORDING = "sweep.rrd"
# A sweep can hold thousands of flights: past this many the time series are left out (the 3-D scene and the
# trails stay), so that the recording stays small enough for the viewer.
MAX_PLOTTED_FLIGHTS = 50


def _label(row: dict, varied: list[str]) -> str:
    parts = []
    for name in varied:
        value = row.get(name)
        if isinstance(value, float) and not math.isnan(value):
            parts.append(f"{name}={value:.4g}")
        elif value is not None:
            parts.append(f"{name}={value}")
    return ", ".join(parts)


def recording_from_sweep(directory: Path, out: Path | None = None) -> Path:
    """The sweep directory's kept trajectories as one recording at `out` (default DIR/sweep.rrd)."""
    from harness.cosim.recorder import read_result
    from harness.sweep.store import SweepStore
    from harness.view.recording import DIVERGED_COLOUR, PALETTE, track_from_result, write_recording

    store = SweepStore(directory)
    manifest = store.manifest()
    table = store.results()
    rows = {r["flight_id"]: r for r in table.to_dict("records")} if len(table) else {}
    varied = list(manifest.get("varied", []))
    tracks = []
    for flight in manifest["flights"]:
        csv = store.trajectories / f"{flight['flight_id']}.csv"
        if not csv.is_file():
            continue
        row = rows.get(flight["flight_id"], {})
        status = str(row.get("status", "completed"))
        name = f"flight{flight['index']}" + (
            f"_{flight['scenario']}" if len(manifest["scenarios"]) > 1 else ""
        )
        colour = DIVERGED_COLOUR if status != "completed" else PALETTE[len(tracks) % len(PALETTE)]
        track = track_from_result(read_result(csv), name, path=f"sweep/{status}/{name}", colour=colour)
        label = _label(row, varied)
        if label:
            track.message = f"{track.message}; {label}" if track.message else label
        tracks.append(track)
    if not tracks:
        raise ValueError(
            f"{directory}: no kept trajectories (fly the sweep with --keep-trajectories to record its "
            "flights)"
        )
    title = f"sweep {manifest.get('spec_file', directory.name)}"
    return write_recording(
        out or directory / RECORDING, tracks, None, title=title, plots=len(tracks) <= MAX_PLOTTED_FLIGHTS
    )
