"""`cfsim view FILE|DIR [--out F.rrd] [--log LOG]`: a rerun recording of anything cfsim writes.

FILE is a trajectory CSV (cfsim run, a validation's trajectory_<name>.csv, a sweep's trajectories/<id>.csv)
or a flight log; DIR is a validation output directory (its metrics.json) or a sweep directory (its
manifest.json, flown with --keep-trajectories). The recording goes beside the input unless --out says where:
FILE.rrd, DIR/flight.rrd for a validation, DIR/sweep.rrd for a sweep. Needs the optional extra `view`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

VIEW_HINT = "open it with `rerun {out}`, or in a browser with `rerun --serve-web {out}`"


def add_view_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "view",
        help="write a rerun recording (.rrd) of a trajectory CSV, a flight log, a validation or a sweep "
        "directory (needs the extra 'view')",
        description="Write a rerun recording of a flight: the vehicle posed by its attitude, the trails, "
        "the setpoints and the time series, on one time line.",
    )
    p.add_argument(
        "source", metavar="FILE|DIR", help="trajectory CSV or flight log; validation or sweep directory"
    )
    p.add_argument("--out", metavar="F.rrd", help="the recording (default: beside the input)")
    p.add_argument(
        "--log", nargs="+", metavar="FILE",
        help="a flight log to show beside a trajectory or a validation (logged pose, residuals)",
    )  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from harness.files import check_output_file
    from harness.view.sdk import rerun

    rerun()  # the extra is checked before any work
    source = Path(args.source)
    if args.out:
        check_output_file(args.out, "--out")
    out = Path(args.out) if args.out else None
    if source.is_dir():
        if (source / "manifest.json").is_file():
            from harness.sweep.recording import recording_from_sweep

            if args.log:
                raise ValueError("--log applies to a trajectory or a validation, not to a sweep directory")
            written = recording_from_sweep(source, out)
        elif (source / "metrics.json").is_file():
            from harness.validation.recording import recording_from_directory

            written = recording_from_directory(source, args.log, out)
        else:
            raise ValueError(
                f"{source}: neither a validation directory (no metrics.json) nor a sweep directory (no "
                "manifest.json)"
            )
    elif source.is_file():
        written = _from_file(source, args.log, out or source.with_suffix(".rrd"))
    else:
        raise ValueError(f"{source}: no such file or directory")
    print(f"wrote {written}; {VIEW_HINT.format(out=written)}")
    return 0


def _from_file(source: Path, log_paths: list[str] | None, out: Path) -> Path:
    """A trajectory CSV (with the log, if given), or a flight log on its own."""
    from harness.validation.logformats import read_flight_log
    from harness.view.recording import track_from_log, track_from_result, write_recording

    log = read_flight_log(log_paths) if log_paths else None
    trajectory = _trajectory(source)
    if trajectory is None:
        if log is not None:
            raise ValueError(
                f"{source}: not a trajectory CSV that cfsim writes, so --log has nothing to go beside"
            )
        try:
            logged = read_flight_log([str(source)])
        except ValueError as exc:
            raise ValueError(
                f"{source}: not a trajectory CSV that cfsim writes (columns t_s, x, y, z, roll, pitch, yaw) "
                f"and not a flight log: {exc}"
            ) from None
        return write_recording(out, [], track_from_log(logged), title=source.name)
    track = track_from_result(trajectory, source.stem)
    return write_recording(out, [track], track_from_log(log) if log is not None else None, title=source.name)


def _trajectory(path: Path):
    """The recorder's CSV (harness.cosim.recorder) with the pose columns, or None for any other CSV."""
    from harness.cosim.recorder import read_result

    try:
        with path.open(encoding="utf-8-sig") as fh:
            header = {h.strip() for h in fh.readline().split(",")}
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read the file ({exc})") from None
    if not {"t_s", "x", "y", "z", "roll", "pitch", "yaw"} <= header:
        return None
    try:
        return read_result(path)
    except ValueError as exc:
        raise ValueError(f"{path}: not a trajectory CSV that cfsim writes ({exc})") from None
