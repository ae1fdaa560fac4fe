"""`cfsim`: build the FMUs, fly a flight, run the validation, check compliance, benchmark.

Each sub-command is a thin shell over one function (docs/CONTRIBUTING.md, the fmpy example):
build -> harness.build.build_all, run -> harness.run.run_flight, validate ->
harness.validation.runs.run_validation, check -> harness.compliance.gate.main, bench ->
benchmarks.bench_cosim.main. FMUs that run, validate and check build themselves go to the cache directory
(harness.resources); outputs go where --out says, relative to the working directory.
Bad input ends with `cfsim: error: ...` and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from harness.cosim import interrupt
from harness.cosim.setpoints import SetpointSchedule
from harness.run import run_flight


def _key_values(items: list[str] | None, what: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ValueError(f"{what} '{item}' must be NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def _positive_seconds(text: str) -> float:
    """An argparse type: a finite number of seconds above zero."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (value > 0.0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text} s: the duration must be a positive number of seconds")
    return value


def _params_file(path: str | None) -> dict[str, Any] | None:
    """A params.json's {"preset", "release", "values"} (harness.identify.paramsfile), or None."""
    if not path:
        return None
    from harness.identify.paramsfile import read_params

    return read_params(path)


def _cmd_build(args: argparse.Namespace) -> int:
    from harness.build import build_all

    fitted = _params_file(args.params)
    plant = (fitted["preset"], fitted["values"]) if fitted else None
    if args.fmi == "3":
        from pathlib import Path

        from harness.build_fmi3 import build_all3

        built = build_all3(Path(args.out) / "fmi3", fitted=plant)
    else:
        built = build_all(dest=args.out, fitted=plant)
    for path in built:
        print(path)
    return 0


def _run_output_schedule(path: str) -> SetpointSchedule | None:
    """A CSV written by `cfsim run` (its columns sp_active, x_sp, y_sp, z_sp, yaw_sp in rad) as a setpoint
    schedule; None for any other CSV. The setpoint is the one held at each recorded sample, so a run
    recorded every 10 ms replays its setpoints at 10 ms resolution."""
    from harness.cosim.csvtable import read_table
    from harness.cosim.setpoints import Setpoint

    names = ("t_s", "sp_active", "x_sp", "y_sp", "z_sp", "yaw_sp")
    try:
        with open(path, encoding="utf-8-sig") as fh:
            header = [h.strip() for h in fh.readline().split(",")]
    except (OSError, UnicodeDecodeError):
        return None  # load_setpoints reports the problem with the file
    if not all(n in header for n in names) or "x_sp_m" in header:
        return None
    table = read_table(path, names)
    times: list[int] = []
    values: list[Setpoint] = []
    for i in range(len(table)):
        sp = Setpoint(bool(table["sp_active"][i] > 0.5), *(float(table[n][i]) for n in names[2:]))
        if not values or sp != values[-1]:
            times.append(round(float(table["t_s"][i]) * 1000.0))
            values.append(sp)
    return SetpointSchedule(tuple(times), tuple(values), f"{path} (a cfsim run's output)")


def _cmd_run(args: argparse.Namespace) -> int:
    plant_params: dict[str, Any] = _key_values(args.param, "--param")
    ctrl_params: dict[str, Any] = _key_values(args.controller_param, "--controller-param")
    fitted = _params_file(args.params)
    if fitted:  # the file's preset and values; --preset, --param and --release still win
        plant_params = {"preset": fitted["preset"], **fitted["values"], **plant_params}
        ctrl_params.setdefault("release", fitted["release"] or "2023.11")
    if args.preset:
        plant_params["preset"] = args.preset
    if args.release:
        ctrl_params["release"] = args.release
    setpoints = args.setpoints
    duration = args.duration
    replay = _run_output_schedule(setpoints) if setpoints else None
    if replay is not None:
        setpoints = replay
        if duration is None:  # the run's own span, not just to its last setpoint change
            from harness.cosim.recorder import read_result

            duration = float(read_result(args.setpoints)["t_s"][-1])
    if not (args.plant or args.controller or args.mapping):
        _check_model_choices(plant_params, ctrl_params)
    if args.rrd:
        from harness.view.sdk import rerun

        rerun()  # the optional extra, checked before the flight
    with interrupt.stop_requests():
        result = _fly(args, setpoints, duration, plant_params, ctrl_params)
    written = result.meta.get("output", args.out)
    kind = "" if result.ok else "partial output "
    print(f"wrote {kind}{written} ({len(result.data)} samples, {result.wall_s:.1f} s wall)")
    if args.rrd and len(result.data):
        from harness.view.recording import write_run_recording

        print(f"wrote {write_run_recording(result, written)}")
    if result.status == "interrupted":
        print(f"cfsim: run {result.message}", file=sys.stderr)
        return interrupt.EXIT_STATUS
    if not result.ok:
        print(f"cfsim: run stopped: {result.message}", file=sys.stderr)
        return 1
    return 0


def _check_model_choices(plant_params: dict[str, Any], ctrl_params: dict[str, Any]) -> None:
    """The project's own FMUs: a release or preset name they would refuse at their first step is refused
    here, before anything is written."""
    from crazyflie_plant.params import PRESETS
    from crazyflie_twin.profiles import PROFILES

    from harness.names import did_you_mean

    release = ctrl_params.get("release")
    if release is not None and release not in PROFILES:
        raise ValueError(
            f"--release {release}: unknown release{did_you_mean(str(release), PROFILES)}; "
            f"known releases: {', '.join(PROFILES)}"
        )
    preset = plant_params.get("preset")
    if preset is not None and preset not in PRESETS:
        raise ValueError(
            f"--preset {preset}: unknown plant preset{did_you_mean(str(preset), PRESETS)}; "
            f"known presets: {', '.join(PRESETS)}"
        )


def _fly(
    args: argparse.Namespace,
    setpoints: Any,
    duration: float | None,
    plant_params: dict[str, Any],
    ctrl_params: dict[str, Any],
) -> Any:
    return run_flight(
        args.plant,
        args.controller,
        setpoints,
        duration_s=duration,
        plant_params=plant_params,
        controller_params=ctrl_params,
        mapping=args.mapping,
        record=args.record.split(",") if args.record else None,
        record_interval_s=args.record_interval,
        plant_step_s=args.plant_step,
        controller_step_s=args.controller_step,
        out=args.out,
        progress=False if args.quiet else None,
    )


def _cmd_validate(args: argparse.Namespace) -> int:
    from harness.files import check_output_dir
    from harness.validation.configurations import DEFAULT_CONFIGURATIONS
    from harness.validation.recording import RECORDING
    from harness.validation.runs import DEFAULT_LOG, run_validations
    from harness.validation.tables import render

    names = args.config
    fitted = _params_file(args.params)
    if fitted:  # the fit beside the defaults (or beside the --config ones), so the two can be compared
        from harness.validation.configurations import add_params_configuration

        names = [*(names or DEFAULT_CONFIGURATIONS), add_params_configuration(args.params, fitted)]
    check_output_dir(args.out, "--out")
    if args.rrd:
        from harness.view.sdk import rerun

        rerun()  # the optional extra, checked before the flights
    flights = run_validations(
        args.log or [str(DEFAULT_LOG)],
        out_dir=args.out,
        names=names,
        path=args.path,
        jobs=args.jobs,
        progress=False if args.quiet else None,
        duration_ms=None if args.duration is None else round(args.duration * 1000),
        pwm_source=args.pwm_source,
        fmu_dir=args.fmu_dir,
        start=args.start,
        rrd=args.rrd,
    )
    for metrics in flights:
        if len(flights) > 1:
            print(f"\n{metrics.flight.get('name', metrics.log)} ({metrics.start.get('protocol')} start)")
        print(render(metrics))
    wall = sum(m.wall_s_total for m in flights)
    extra = f", {RECORDING}" if args.rrd else ""
    print(f"\nwall time {wall:.1f} s; results in {args.out}/ (report.md, report.html, metrics.json{extra})")
    if any(m.interrupted for m in flights):
        print("cfsim: interrupted; metrics.json and the report cover the configurations that finished")
        return 130
    return 1 if any(m.failed for m in flights) else 0


def _run_check(argv: list[str]) -> int:
    """`cfsim check`: harness.compliance is imported only here, so the other commands never depend on it."""
    try:
        from harness.compliance import gate as compliance
    except Exception as exc:  # missing module, or one that fails to import
        print(
            f"cfsim check: the compliance gate (harness/compliance.py) is not available: {exc}",
            file=sys.stderr,
        )
        return 2
    parser = argparse.ArgumentParser(prog="cfsim check", description="FMI compliance gate of the FMUs")
    compliance.add_arguments(parser)
    args = parser.parse_args(argv)
    return _interruptible(lambda: compliance.main(args))


def _run_bench(argv: list[str]) -> int:
    """`cfsim bench ARGS`: benchmarks.bench_cosim's main(ARGS), imported only here."""
    try:
        from benchmarks import bench_cosim
    except ImportError as exc:
        print(f"cfsim bench: the benchmarks package is not available: {exc}", file=sys.stderr)
        return 2
    return _interruptible(lambda: bench_cosim.main(argv))


def _interruptible(command: Any) -> int:
    """Run a command under interrupt.stop_requests; a stop request ends it with status 130."""
    with interrupt.stop_requests():
        try:
            status = int(command() or 0)
        except interrupt.Interrupted:
            status = interrupt.EXIT_STATUS
    if interrupt.requested():
        print("cfsim: interrupted", file=sys.stderr)
        return interrupt.EXIT_STATUS
    return status


def _cmd_identify(args: argparse.Namespace) -> int:
    from harness.identify.command import run

    return run(args)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("crazyflie-fmi-twin")
    except PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    from crazyflie_plant.params import PRESETS
    from crazyflie_twin.profiles import DEFAULT_RELEASE, PROFILES

    from harness.validation.configurations import CONFIGURATIONS
    from harness.validation.runs import DEFAULT_OUT
    from harness.validation.start import PREROLL_MS, PROTOCOLS

    parser = argparse.ArgumentParser(
        prog="cfsim", description="Crazyflie 2.1 FMI twin: build, fly, validate."
    )
    parser.add_argument("--version", action="version", version=f"cfsim {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="build CrazyfliePlant.fmu, CrazyflieController.fmu and the SSP")
    p.add_argument(
        "--out", "--dest", default="dist", help="output directory (default: dist under the working directory)"
    )
    p.add_argument("--params", help="params.json (cfsim identify): the plant FMU's default values")
    p.add_argument(
        "--fmi", choices=("2", "3"), default="2", help="FMI version: 2 (default), or 3 (into <out>/fmi3/)"
    )
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("run", help="fly a setpoint CSV or flight log (default: the built-in scenario)")
    p.add_argument(
        "setpoints",
        nargs="?",
        help="CSV with t_s, x_sp_m, y_sp_m, z_sp_m[, yaw_sp_deg, active], or a CSV that cfsim run wrote",
    )
    p.add_argument("--plant", help="plant FMU (default: built into the cache if needed)")
    p.add_argument("--controller", help="controller FMU (default: built into the cache)")
    p.add_argument("--release", help=f"controller release ({', '.join(PROFILES)}; default {DEFAULT_RELEASE})")
    p.add_argument("--preset", help=f"plant preset ({', '.join(PRESETS)}; default best)")
    p.add_argument(
        "--param", action="append", metavar="NAME=VALUE", help="plant parameter override (repeatable)"
    )
    p.add_argument("--controller-param", action="append", metavar="NAME=VALUE", help="controller parameter")
    p.add_argument("--mapping", help="JSON table or SSP file connecting FMUs whose variable names differ")
    p.add_argument("--duration", type=float, help="simulated seconds (default: to the last setpoint row)")
    p.add_argument("--record", help="comma-separated variables to record (default: pose, setpoint, PWM)")
    p.add_argument("--record-interval", type=float, default=0.01, help="seconds between samples (0.01)")
    p.add_argument("--plant-step", type=float, default=0.001, help="plant communication step in s (0.001)")
    p.add_argument(
        "--controller-step", type=float, default=0.001, help="controller communication step (0.001)"
    )
    p.add_argument("--params", help="params.json (cfsim identify): plant preset, values and release")
    p.add_argument("--out", default="results/run.csv", help="CSV to write (units in <out>.json)")
    p.add_argument(
        "--rrd", action="store_true", help="a rerun recording beside the CSV (<out>.rrd; extra 'view')"
    )
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser(
        "validate",
        help="replay flight logs (default: the paper's 230 s flight) and score the twin against them",
    )
    p.add_argument(
        "--config", action="append", choices=list(CONFIGURATIONS), help="one configuration (repeatable)"
    )
    p.add_argument(
        "--log",
        nargs="+",
        metavar="FILE",
        help="flight log(s): a project CSV, cfclient block files or their directory, a cflib CSV; several "
        "flights give one report across them (default: the shipped flight230_validation.csv)",
    )
    p.add_argument(
        "--start",
        choices=PROTOCOLS,
        help="start protocol: paper (0, 0, 0.5 m at rest, cold controller), log (the log's first pose and "
        f"velocity), trimmed (hover at the first pose after a {PREROLL_MS // 1000} s pre-roll); "
        "default paper for the paper's flight, log for any other",
    )
    p.add_argument("--out", default=str(DEFAULT_OUT), help=f"output directory (default {DEFAULT_OUT})")
    p.add_argument(
        "--fmu-dir",
        help="where the FMUs are built if missing or stale (default: the cache, harness.resources)",
    )
    p.add_argument("--path", choices=("fmu", "direct"), default="fmu", help="through the FMUs or in-process")
    p.add_argument("--jobs", type=int, help="parallel processes (default: one per core)")
    p.add_argument(
        "--duration",
        type=_positive_seconds,
        help="simulated seconds, at most the log's span (default: the log's own; the paper's flight: 230)",
    )
    p.add_argument(
        "--pwm-source",
        choices=("m", "pwm"),
        default="m",
        help="direct path only: plant fed integer m1..4 or pwm1..4",
    )
    p.add_argument(
        "--params",
        help="params.json (cfsim identify): adds a configuration 'params' beside the others (the five "
        "defaults, or the --config ones), so the fit and the defaults share one report",
    )
    p.add_argument(
        "--rrd", action="store_true", help="a rerun recording of the flights, flight.rrd (extra 'view')"
    )
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_cmd_validate)

    from harness.identify.command import add_arguments as add_identify_arguments

    p = sub.add_parser("identify", help="fit plant parameters to flight logs (harness.identify)")
    add_identify_arguments(p)
    p.set_defaults(func=_cmd_identify)

    sub.add_parser("check", help="FMI compliance gate of the FMUs (harness.compliance.gate)", add_help=False)

    sub.add_parser("bench", help="co-simulation benchmark (benchmarks/bench_cosim.py; `cfsim bench -h`)")

    from harness.sweep.cli import add_sweep_parser

    add_sweep_parser(sub)

    from harness.serve.cli import add_serve_parser

    add_serve_parser(sub)

    from harness.view_command import add_view_parser

    add_view_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        # check and bench hand their arguments to modules owned elsewhere, imported only when asked for
        if argv[:1] == ["check"]:
            return _run_check(argv[1:])
        if argv[:1] == ["bench"]:
            return _run_bench(argv[1:])
        args = build_parser().parse_args(argv)
        return args.func(args)
    except KeyboardInterrupt:
        print("cfsim: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        print(f"cfsim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
