"""`cfsim serve`: the argument parser and the command (harness/cli.py hooks it in).

Several vehicles can be split over worker processes (`--workers`): each worker serves a consecutive share of
the ports with its own clock, which is how ten vehicles keep real time on two cores (benchmarks/README.md,
"cfsim serve"). The vehicles never interact, so the split changes nothing but the speed.
"""

from __future__ import annotations

import argparse
import logging
import math
import multiprocessing
import os
import signal
import sys
from pathlib import Path
from typing import Any

from crazyflie_plant.params import PRESETS

from .server import BASE_PORT, MAX_VEHICLES, Server


def add_serve_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "serve",
        help="simulated Crazyflies on UDP ports 19850.. for cflib scripts and the Crazyflie client",
        description="Serve N simulated Crazyflies (the firmware twin and the plant in closed loop) on "
        "consecutive UDP ports of 127.0.0.1, paced to the wall clock, until Ctrl-C. Connect with "
        "cflib's URI udp://127.0.0.1:19850 (docs/SERVE.md).",
    )
    p.add_argument("--count", type=int, default=1, help=f"vehicles, 1..{MAX_VEHICLES} (default 1)")
    p.add_argument("--port", type=int, default=BASE_PORT, help=f"first UDP port (default {BASE_PORT})")
    p.add_argument("--release", default=None, help="firmware release of the twin (2023.11, 2026.08)")
    p.add_argument("--preset", default=None, help=f"plant preset ({', '.join(PRESETS)}; default best)")
    p.add_argument("--params", help="params.json (cfsim identify): plant preset, values and release")
    p.add_argument(
        "--controller-param", action="append", metavar="NAME=VALUE", help="controller parameter at boot"
    )
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (1.0)")
    p.add_argument("--record", metavar="DIR", help="write each vehicle's flight as cfsim run's CSV + sidecar")
    p.add_argument(
        "--start",
        metavar="X,Y,Z[,YAW]",
        help="first vehicle's start pose in m and deg (default 0,0,0,0); the others 0.5 m apart along y",
    )
    p.add_argument("--duration", type=float, help="stop after this many simulated seconds (default: Ctrl-C)")
    p.add_argument(
        "--workers",
        type=int,
        help="processes to share the vehicles (default: 1 up to 4 vehicles, else 2)",
    )
    p.add_argument(
        "--view",
        action="store_true",
        help="stream the vehicles to a rerun web viewer on 127.0.0.1 (needs the extra: pip install "
        "'crazyflie-fmi-twin[view]'); one process",
    )
    p.add_argument("--quiet", action="store_true", help="only warnings on stderr")
    p.set_defaults(func=run)


def _start(text: str | None) -> tuple[float, float, float, float]:
    if not text:
        return (0.0, 0.0, 0.0, 0.0)
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--start '{text}' must be X,Y,Z or X,Y,Z,YAW (numbers)") from None
    if len(values) not in (3, 4) or not all(math.isfinite(v) for v in values):
        raise ValueError(f"--start '{text}' must be X,Y,Z or X,Y,Z,YAW (finite numbers)")
    x, y, z, *yaw = values
    if z < 0:
        raise ValueError(f"--start height {z} m is below the floor")
    return (x, y, z, math.radians(yaw[0]) if yaw else 0.0)


def _options(args: argparse.Namespace) -> dict[str, Any]:
    """Server keyword arguments from the command line (ValueError naming a bad one)."""
    plant_params: dict[str, Any] = {}
    release, preset = args.release, args.preset
    if args.params:
        from harness.identify.paramsfile import read_params

        fitted = read_params(args.params)
        plant_params = dict(fitted["values"])
        preset = preset or fitted["preset"]
        release = release or fitted["release"]
    controller: dict[str, float] = {}
    for item in args.controller_param or []:
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--controller-param '{item}' must be NAME=VALUE")
        try:
            controller[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"--controller-param '{item}': {value!r} is not a number") from None
    from crazyflie_twin.params import check_parameters
    from crazyflie_twin.profiles import get_profile
    from crazyflie_twin.stabilizer import CONTROLLER_PARAM

    release = release or "2026.08"
    if release == "seed-simulink":
        raise ValueError(
            "--release seed-simulink is the paper's controller, not a firmware: serve 2023.11 or 2026.08"
        )
    get_profile(release)
    if CONTROLLER_PARAM in controller:  # the controller selection, checked as the param service checks it
        from crazyflie_twin.controller_full_state import resolve_controller

        value = controller[CONTROLLER_PARAM]
        if value != int(value):
            raise ValueError(f"--controller-param {CONTROLLER_PARAM} must be an integer, not {value!r}")
        controller[CONTROLLER_PARAM] = int(value)
        resolve_controller(release, int(value))
    check_parameters({k: v for k, v in controller.items() if k != CONTROLLER_PARAM})
    from crazyflie_plant.params import params_for_preset

    params_for_preset(preset or "best", **plant_params)  # a bad preset or value is named once, here
    if not (args.speed > 0 and math.isfinite(args.speed)):
        raise ValueError(f"--speed must be a positive number, got {args.speed}")
    return {
        "release": release,
        "preset": preset or "best",
        "controller_params": controller,
        "plant_params": plant_params,
    }


def _serve(
    count: int, port: int, first_index: int, starts: list, options: dict, record: str | None,
    speed: float, duration: float | None, view: bool = False,
) -> int:  # fmt: skip
    live = None
    if view:
        from harness.view.live import LiveView

        live = LiveView(web=True)
        logging.getLogger("harness.serve").warning("viewer: %s", live.url)
    server = Server(
        count, port=port, starts=starts, record_dir=record, first_index=first_index, view=live, **options
    )
    # SIGTERM ends the server as Ctrl-C does (the recordings are finished); a background job ignores SIGINT
    signal.signal(signal.SIGTERM, _terminate)
    server.start()
    for i, uri in enumerate(server.uris):
        logging.getLogger("harness.serve").warning(
            "cf%d: %s (release %s, preset %s)", first_index + i, uri, options["release"], options["preset"]
        )
    status = "ok"
    try:
        server.run(speed, duration)
    except KeyboardInterrupt:
        pass
    finally:
        stopped = [e.vehicle.stopped for e in server.endpoints if e.vehicle.stopped]
        server.close(status, "; ".join(stopped))
    return 0


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _worker(*args: Any) -> None:
    logging.basicConfig(level=args[-1], format="%(message)s", stream=sys.stderr)
    try:
        _serve(*args[:-1])
    except KeyboardInterrupt:
        pass
    except (ValueError, OSError) as exc:
        print(f"cfsim: error: {exc}", file=sys.stderr)
        sys.exit(2)


def run(args: argparse.Namespace) -> int:
    if not 1 <= args.count <= MAX_VEHICLES:
        raise ValueError(f"--count must be 1..{MAX_VEHICLES}, got {args.count}")
    options = _options(args)
    first = _start(args.start)
    x, y, z, yaw = first
    starts = [(x, y + 0.5 * i, z, yaw) for i in range(args.count)]
    if args.record:
        Path(args.record).mkdir(parents=True, exist_ok=True)
    level = logging.WARNING if args.quiet else logging.INFO
    logging.basicConfig(level=level, format="%(message)s", stream=sys.stderr)
    workers = args.workers or (1 if args.count <= 4 else min(2, os.cpu_count() or 1))
    workers = max(1, min(workers, args.count))
    if args.view:
        if args.workers and args.workers > 1:
            raise ValueError("--view streams from one process: give --workers 1 (or leave it out)")
        from harness.view.sdk import rerun

        rerun()  # without the extra: the install hint, before any port is bound
        workers = 1
    if workers == 1:
        return _serve(
            args.count, args.port, 0, starts, options, args.record, args.speed, args.duration, args.view
        )
    shares = [args.count // workers + (1 if w < args.count % workers else 0) for w in range(workers)]
    procs = []
    index = 0
    ctx = multiprocessing.get_context("spawn")
    for share in shares:
        job = (share, args.port + index, index, starts[index : index + share], options, args.record,
               args.speed, args.duration, level)  # fmt: skip
        procs.append(ctx.Process(target=_worker, args=job, name=f"cfsim-serve-{index}"))
        index += share
    for p in procs:
        p.start()
    signal.signal(signal.SIGTERM, _terminate)
    try:
        for p in procs:
            p.join()
    except KeyboardInterrupt:  # the workers got the same Ctrl-C (one process group) and finish their files
        for p in procs:
            p.join()
    finally:
        for p in procs:  # a SIGTERM to this process is passed on
            if p.is_alive():
                p.terminate()
                p.join()
    failed = [p for p in procs if p.exitcode not in (0, None)]
    return 1 if failed else 0
