"""A validation run as a rerun recording (harness.view.recording): every configuration's flight as a
simulated vehicle, the logged flight beside them, on the report's colours. Written by `cfsim validate
--rrd` into the run's directory, and by `cfsim view DIR` from a directory an earlier run wrote."""

from __future__ import annotations

import json
from pathlib import Path

from harness.cosim.csvtable import Table
from harness.cosim.recorder import read_result

RECORDING = "flight.rrd"


def _rgb(name: str | None, fallback: tuple[int, int, int]) -> tuple[int, int, int]:
    if name is None:
        return fallback
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(name)
    return round(255 * r), round(255 * g), round(255 * b)


def write_validation_recording(
    csvs: dict[str, Path], log: Table | None, out: Path, title: str
) -> Path | None:
    """The configurations' trajectories (name -> CSV) and the log as one recording at `out`; None, and no
    file, when no configuration recorded a sample (a run interrupted at its start)."""
    from harness.validation.report import _COLOURS
    from harness.view.recording import PALETTE, track_from_log, track_from_result, write_recording

    tracks = []
    for k, (name, csv) in enumerate(csvs.items()):
        result = read_result(csv) if Path(csv).is_file() else None
        if result is not None and len(result.data):
            colour = _rgb(_COLOURS.get(name), PALETTE[k % len(PALETTE)])
            tracks.append(track_from_result(result, name, colour=colour))
    if not tracks:
        return None
    return write_recording(out, tracks, track_from_log(log) if log is not None else None, title=title)


def recording_from_directory(directory: Path, log_paths: list[str] | None, out: Path | None) -> Path:
    """`cfsim view DIR` for a validation directory (its metrics.json names the trajectories). The log is
    the one given, else the shipped paper's flight when the run flew it, else none."""
    from harness.validation.logformats import read_flight_log
    from harness.validation.runs import DEFAULT_LOG

    metrics = json.loads((directory / "metrics.json").read_text())
    csvs = {}
    for name in metrics.get("configurations", {}):
        # a configuration that did not finish wrote <name>.partial.csv when an earlier file was in the way
        for csv in (directory / f"trajectory_{name}.csv", directory / f"trajectory_{name}.partial.csv"):
            if csv.is_file():
                csvs[name] = csv
                break
    if log_paths:
        log = read_flight_log(log_paths)
    elif "table3" in metrics:  # written for the paper's flight only (ValidationMetrics.to_json)
        log = read_flight_log([str(DEFAULT_LOG)])
    else:
        log = None
    name = metrics.get("flight", {}).get("name", metrics.get("log", directory.name))
    written = write_validation_recording(csvs, log, out or directory / RECORDING, f"validation: {name}")
    if written is None:
        raise ValueError(f"{directory}: no configuration's trajectory has a sample to record")
    return written
