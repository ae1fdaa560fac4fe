"""`cfsim`: build the FMUs, fly a flight, run the validation, check compliance, benchmark.

Each sub-command is a thin shell over one function (STYLE.md, the fmpy example):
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

from harness.run import run_flight


def _key_values(items: list[str] | None, what: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ValueError(f"{what} '{item}' must be NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def _params_file(path: str | None) -> dict[str, Any] | None:
    """A params.json's {"preset", "release", "values"} (harness.identify.paramsfile), or None."""
    if not path:
        return None
    from harness.identify.paramsfile import read_params

    return read_params(path)


def _cmd_build(args: argparse.Namespace) -> int:
    from harness.build import build_all

    fitted = _params_file(args.params)
    for path in build_all(dest=args.out, fitted=(fitted["preset"], fitted["values"]) if fitted else None):
        print(path)
    return 0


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
    result = run_flight(
        args.plant,
        args.controller,
        args.setpoints,
        duration_s=args.duration,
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
    print(f"wrote {args.out} ({len(result.data)} samples, {result.wall_s:.1f} s wall)")
    if not result.ok:
        print(f"cfsim: run stopped: {result.message}", file=sys.stderr)
        return 1
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from harness.validation.runs import run_validation
    from harness.validation.tables import render

    names = args.config
    fitted = _params_file(args.params)
    if fitted:
        from harness.validation.configurations import add_params_configuration

        names = [*(names or []), add_params_configuration(args.params, fitted)]
    metrics = run_validation(
        names,
        log_path=args.log,
        out_dir=args.out,
        path=args.path,
        jobs=args.jobs,
        progress=False if args.quiet else None,
        duration_ms=round(args.duration * 1000),
        pwm_source=args.pwm_source,
        fmu_dir=args.fmu_dir,
    )
    print(render(metrics))
    print(f"\nwall time {metrics.wall_s_total:.1f} s; results in {args.out}/ (report.md, metrics.json)")
    return 1 if metrics.failed else 0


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
    return int(compliance.main(parser.parse_args(argv)) or 0)


def _run_bench(argv: list[str]) -> int:
    """`cfsim bench ARGS`: benchmarks.bench_cosim's main(ARGS), imported only here."""
    try:
        from benchmarks import bench_cosim
    except ImportError as exc:
        print(f"cfsim bench: the benchmarks package is not available: {exc}", file=sys.stderr)
        return 2
    return int(bench_cosim.main(argv) or 0)


def _cmd_identify(args: argparse.Namespace) -> int:
    from harness.identify.command import run

    return run(args)


def build_parser() -> argparse.ArgumentParser:
    from harness.validation.configurations import CONFIGURATIONS
    from harness.validation.runs import DEFAULT_LOG, DEFAULT_OUT, DURATION_MS

    parser = argparse.ArgumentParser(
        prog="cfsim", description="Crazyflie 2.1 FMI twin: build, fly, validate."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="build CrazyfliePlant.fmu, CrazyflieController.fmu and the SSP")
    p.add_argument(
        "--out", "--dest", default="dist", help="output directory (default: dist under the working directory)"
    )
    p.add_argument("--params", help="params.json (cfsim identify): the plant FMU's default values")
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("run", help="fly a setpoint CSV or flight log (default: the built-in scenario)")
    p.add_argument("setpoints", nargs="?", help="CSV with t_s, x_sp_m, y_sp_m, z_sp_m[, yaw_sp_deg, active]")
    p.add_argument("--plant", help="plant FMU (default: built into the cache if needed)")
    p.add_argument("--controller", help="controller FMU (default: built into the cache)")
    p.add_argument("--release", help="controller release parameter (2023.11, 2026.08, seed-simulink)")
    p.add_argument("--preset", help="plant preset parameter (paper-simulink, paper-text, best)")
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
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("validate", help="replay the paper's 230 s flight and compare with Table 3")
    p.add_argument(
        "--config", action="append", choices=list(CONFIGURATIONS), help="one configuration (repeatable)"
    )
    p.add_argument(
        "--log", default=str(DEFAULT_LOG), help="flight log (default: the shipped flight230_validation.csv)"
    )
    p.add_argument("--out", default=str(DEFAULT_OUT), help=f"output directory (default {DEFAULT_OUT})")
    p.add_argument(
        "--fmu-dir",
        help="where the FMUs are built if missing or stale (default: the cache, harness.resources)",
    )
    p.add_argument("--path", choices=("fmu", "direct"), default="fmu", help="through the FMUs or in-process")
    p.add_argument("--jobs", type=int, help="parallel processes (default: one per core)")
    p.add_argument("--duration", type=float, default=DURATION_MS / 1000, help=argparse.SUPPRESS)
    p.add_argument(
        "--pwm-source",
        choices=("m", "pwm"),
        default="m",
        help="direct path only: plant fed integer m1..4 or pwm1..4",
    )
    p.add_argument("--params", help="params.json (cfsim identify): one more configuration, 'params'")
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
