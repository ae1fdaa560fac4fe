"""`cfsim check`: the FMI compliance and interoperability gate of the two FMUs.

Groups of checks, each in its own module:
- static (harness.compliance.static): fmpy's validator, units, dependencies="", no continuous
  Integer/Boolean, DefaultExperiment, no Python module shipped by both FMUs;
- sequence (harness.compliance.sequence): the FMI 2.0 calling sequence 20 times, fmi2Reset, two instances,
  FMU state get/set and serialize/deserialize, per FMU in a child process;
- misuse (harness.compliance.misuse): every misuse case in a child process, with the status returned;
- libcosim, ssp, swap (harness.compliance.system): the closed loop in libcosim against our fmpy master,
  dist/CrazyflieSystem.ssp in fmpy.ssp and libcosim, the C fixture plant, its renamed variant, and a
  controller missing an input;
- host (harness.compliance.host): both FMUs, and the SSP's closed loop, in C importers started with an
  empty environment (env -i);
- fmi3 (harness.compliance.edition3): the FMI 3.0 editions in <dist>/fmi3/ (built there with the 2.0 FMUs
  the gate builds): validator, units, the 2.0 interface, and the master's flight bit for bit as the 2.0 pair.

Exit status 0 when every check passes, 1 when one fails, 2 when the gate cannot run (message says why).
A Markdown report with every check and its evidence goes to results/compliance/report.md.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from harness.compliance.result import CheckResult
from harness.cosim import interrupt
from harness.files import write_atomically
from harness.resources import fmu_cache_dir

GROUPS = ("static", "sequence", "misuse", "libcosim", "ssp", "swap", "host", "fmi3")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--plant",
        type=Path,
        help="plant FMU (default: CrazyfliePlant.fmu in --dist, built if missing or stale)",
    )
    parser.add_argument(
        "--controller",
        type=Path,
        help="controller FMU (default: CrazyflieController.fmu in --dist, built if missing or stale)",
    )
    parser.add_argument(
        "--dist",
        type=Path,
        help="directory of the FMUs and CrazyflieSystem.ssp, built there if missing or stale "
        "(default: beside --plant when both FMUs are given, else the cache directory: $CFSIM_CACHE, else "
        "$XDG_CACHE_HOME/cfsim, else ~/.cache/cfsim)",
    )
    parser.add_argument(
        "--report",
        type=Path,
        default=Path("results") / "compliance" / "report.md",
        help="Markdown report path (default: results/compliance/report.md under the working directory)",
    )
    parser.add_argument(
        "--stabilizer-controller",
        metavar="CONTROLLER",
        help="check a controller FMU whose `controller` parameter starts at this firmware controller (a "
        "number or a name: pid, mellinger, brescianini), built into a folder of its own under the build "
        "folder; every closed-loop check then flies it",
    )
    parser.add_argument("--only", action="append", choices=GROUPS, help="run only these groups (repeatable)")
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="print the evidence of passing checks too"
    )


def _sequence_in_child(fmu: Path) -> list[CheckResult]:
    """Run the calling-sequence checks in a child process, so a crash of the FMU is a finding."""
    code = (
        "import json, sys; from harness.compliance.sequence import sequence_checks; "
        "print(json.dumps([r.__dict__ for r in sequence_checks(sys.argv[1])]))"
    )
    proc = subprocess.run([sys.executable, "-c", code, str(fmu)], capture_output=True, text=True)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("[")]
    if proc.returncode != 0 or not lines:
        why = (
            f"signal {-proc.returncode}"
            if proc.returncode < 0
            else (proc.stderr.strip().splitlines() or ["?"])[-1]
        )
        return [CheckResult(f"{fmu.name}: calling-sequence checks ran to the end", False, [why])]
    return [CheckResult(**d) for d in json.loads(lines[-1])]


def _resolve(args: argparse.Namespace) -> tuple[Path, Path, Path]:
    """The plant, the controller and the SSP of the two; what is not given is built into the build folder."""
    given = bool(args.plant and args.controller)
    selected = _selected_controller(getattr(args, "stabilizer_controller", None))
    if selected is not None and args.controller:
        raise ValueError("--stabilizer-controller builds its own controller FMU: do not give --controller")
    # FMUs given by path are checked with the SSP that `cfsim build` wrote beside them
    dist = args.dist or (args.plant.resolve().parent if given else fmu_cache_dir())
    if selected is not None:
        dist = dist / f"controller-{selected}"
    if given:
        plant, controller = args.plant.resolve(), args.controller.resolve()
    else:
        from harness.build import ensure_built

        built = ensure_built(dist, controller=selected)
        if "fmi3" in (args.only or GROUPS):
            from harness.build_fmi3 import ensure_built3

            ensure_built3(dist / "fmi3", controller=selected)
        plant = (args.plant or built["CrazyfliePlant"]).resolve()
        controller = (args.controller or built["CrazyflieController"]).resolve()
    for fmu in (plant, controller):
        if not fmu.is_file():
            raise ValueError(f"FMU not found: {fmu}")
    ssp = (dist / "CrazyflieSystem.ssp").resolve()
    if not (args.plant and args.controller):
        _build_ssp_if_older(ssp, plant, controller)
    # otherwise the SSP is checked as it is: one that holds other FMUs fails the ssp checks
    return plant, controller, ssp


def _selected_controller(choice: str | None) -> int | None:
    """The controller number of --stabilizer-controller (checked as the FMU checks it), None if not given."""
    if choice is None:
        return None
    from crazyflie_twin.controller_types import ControllerChoiceError, number_of

    try:
        return number_of("2026.08", choice)
    except ControllerChoiceError as err:
        raise ValueError(f"--stabilizer-controller: {err}") from None


def _build_ssp_if_older(ssp: Path, plant: Path, controller: Path) -> None:
    """Part of the build step: the system file of FMUs the gate built itself, when missing or older."""
    from harness.cosim.ssp import write_system_ssp

    newest = max(plant.stat().st_mtime, controller.stat().st_mtime)
    if not ssp.is_file() or ssp.stat().st_mtime < newest:
        print(f"building {ssp} ...", file=sys.stderr)
        write_system_ssp(plant, controller, ssp)


def run_checks(
    plant: Path, controller: Path, ssp: Path, groups=GROUPS
) -> tuple[list[tuple[str, CheckResult]], dict]:
    from harness.compliance import system
    from harness.compliance.misuse import misuse_checks
    from harness.compliance.static import static_checks

    results: list[tuple[str, CheckResult]] = []
    figures: dict = {}

    def add(group: str, items: list[CheckResult]) -> None:
        results.extend((group, r) for r in items)

    for group in groups:
        interrupt.raise_if_requested(f"before the {group} checks")
        t0 = time.perf_counter()
        if group == "static":
            add(group, static_checks([plant, controller]))
        elif group == "sequence":
            add(group, _sequence_in_child(plant) + _sequence_in_child(controller))
        elif group == "misuse":
            add(group, misuse_checks(plant) + misuse_checks(controller))
        elif group == "libcosim":
            items, figures["libcosim_vs_master"] = system.libcosim_checks(plant, controller)
            add(group, items)
        elif group == "ssp":
            add(group, system.ssp_checks(plant, controller, ssp))
        elif group == "swap":
            add(group, system.swap_checks(controller))
        elif group == "host":
            from harness.compliance.host import host_checks

            add(group, host_checks([plant, controller], ssp))
        elif group == "fmi3":
            from harness.compliance.edition3 import fmi3_checks

            add(group, fmi3_checks(plant, controller, plant.parent / "fmi3"))
        figures.setdefault("seconds", {})[group] = round(time.perf_counter() - t0, 1)
    return results, figures


def write_report(path: Path, plant: Path, controller: Path, results, figures) -> None:
    lines = [
        "# FMI compliance report (`cfsim check`)",
        "",
        f"- plant: `{plant.name}`",
        f"- controller: `{controller.name}`",
        "",
    ]
    for group in GROUPS:
        items = [r for g, r in results if g == group]
        if not items:
            continue
        lines += [f"## {group}", "", "| result | check | evidence |", "|---|---|---|"]
        for r in items:
            evidence = "<br>".join(d.replace("|", "\\|").replace("\n", " ") for d in r.details)
            lines.append(f"| {r.verdict} | {r.name.replace('|', '/')} | {evidence} |")
        lines.append("")
    if "libcosim_vs_master" in figures:
        lines += [
            "## libcosim vs the fmpy master (20 s flight)",
            "",
            "| channel | max difference | bound M h max(abs(dy/dt)) | effective gain |",
            "|---|---|---|---|",
        ]
        for ch, (diff, bound, gain) in figures["libcosim_vs_master"].items():
            lines.append(f"| {ch} | {diff:.3e} | {bound:.3e} | {gain:.2f} |")
        lines.append("")
    lines.append(f"Seconds per group: {figures.get('seconds', {})}")
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, "\n".join(lines) + "\n")  # a failed write keeps the old report


def main(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    try:
        plant, controller, ssp = _resolve(args)
        results, figures = run_checks(plant, controller, ssp, tuple(args.only or GROUPS))
    except ValueError as exc:
        print(f"cfsim check: {exc}", file=sys.stderr)
        return 2
    failed = [r for _, r in results if not r.passed]
    for group, r in results:
        print(f"{r.line()} ({group})")
        if args.verbose or not r.passed:
            for d in r.details:
                print(f"      {d}")
    try:
        write_report(args.report, plant, controller, results, figures)
        where = f"; report: {args.report}"
    except OSError as exc:
        where = f"; report not written: {exc}"
    na = sum(not r.applicable for _, r in results)
    counted = len(results) - na
    print(
        f"cfsim check: {counted - len(failed)}/{counted} checks passed"
        f"{f' ({na} not applicable)' if na else ''} in {time.perf_counter() - t0:.0f} s{where}"
    )
    return 1 if failed else 0
