"""System-level compliance checks: the closed loop in foreign masters, the SSP file, and swapped FMUs.

- libcosim (libcosimpy) flies the 20 s check flight. It must equal the fmpy Jacobi loop to round-off and
  stay within the one-step-delay bound (harness.compliance.masters) of the project's fmpy master
  (harness.cosim.fmi.Master, Gauss-Seidel order).
- dist/CrazyflieSystem.ssp holds both FMUs and their connections; fmpy.ssp.simulate_ssp and libcosim's SSP
  loader fly it with no setpoint source connected, so the controller's start values (docs/ARCHITECTURE.md)
  must make
  the vehicle take off and hover at 0.5 m; both differ from our master by the Jacobi delay only.
- The C fixture plant (not pythonfmu) flies with our controller in the project master, path swapped only;
  its renamed variant flies through an SSP mapping; a controller missing one input is refused before the
  first step with a message naming the input.
"""

from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path

import numpy as np

from harness.compliance.loop import RECORDED, run_loop
from harness.compliance.masters import (
    SENSITIVITY_PEAK,
    delay_bound,
    effective_gain,
    max_difference,
    run_fmpy_ssp,
    run_libcosim,
    run_libcosim_ssp,
)
from harness.compliance.result import CheckResult

STEP = 1e-3
FLIGHT_S = 20.0
SSP_FLIGHT_S = 10.0
HOVER_Z = 0.5  # m, the controller's start-value setpoint (docs/ARCHITECTURE.md)
HOVER_TOL = 0.02  # m: settled hover, the scale of the paper's position RMSE (2 cm)
POSE = ("x", "y", "z", "roll", "pitch", "yaw")
START_SETPOINT = "the start-value setpoint held by the master"
# libcosim's clock counts integer nanoseconds; the step sizes it hands the FMUs differ from 1e-3 s in the
# last bits, so its states drift from the fmpy Jacobi loop's by round-off only (~1e-11 m seen).
ROUNDOFF_TOL = 1e-6

# The 20 s check flight: start-value setpoint, then a step in x and yaw, in y and z, and back.
SCHEDULE = [
    (0.0, {"sp_active": True, "x_sp": 0.0, "y_sp": 0.0, "z_sp": 0.5, "yaw_sp": 0.0}),
    (5.0, {"x_sp": 0.3, "yaw_sp": 0.5}),
    (10.0, {"y_sp": 0.3, "z_sp": 0.8}),
    (15.0, {"x_sp": 0.0, "y_sp": 0.0, "z_sp": 0.5, "yaw_sp": 0.0}),
]


def _schedule_for_master(schedule):
    from harness.cosim.setpoints import Setpoint, SetpointSchedule

    held = {"sp_active": True, "x_sp": 0.0, "y_sp": 0.0, "z_sp": 0.5, "yaw_sp": 0.0}
    times, values = [], []
    for t, change in schedule:
        held.update(change)
        times.append(int(round(t * 1000)))
        values.append(Setpoint(held["sp_active"], held["x_sp"], held["y_sp"], held["z_sp"], held["yaw_sp"]))
    return SetpointSchedule(tuple(times), tuple(values), source="compliance check flight")


def run_master(plant, controller, stop_time, schedule=SCHEDULE, mapping=None) -> dict[str, np.ndarray]:
    """Fly with the project's fmpy master (Gauss-Seidel order); return the recorded pose and time."""
    from harness.cosim.fmi import Master

    master = Master(plant, controller, mapping={"plant": mapping} if mapping else None)
    result = master.run(
        _schedule_for_master(schedule), int(round(stop_time * 1000)), record_interval_ms=10, progress=False
    )
    if not result.ok:
        raise RuntimeError(f"project master run ended with {result.status}: {result.message}")
    out = {"time": result["t_s"]}
    for n in RECORDED:
        out[n] = result[n]
    return out


def _hover(run: dict[str, np.ndarray], label: str, source: str = "no setpoint source") -> CheckResult:
    z, x, y = run["z"][-1], run["x"][-1], run["y"][-1]
    ok = abs(z - HOVER_Z) <= HOVER_TOL and abs(x) <= HOVER_TOL and abs(y) <= HOVER_TOL
    return CheckResult(
        f"{label}: takes off and hovers at {HOVER_Z} m with {source}",
        bool(ok),
        [
            f"at t = {run['time'][-1]:.2f} s: x = {x:.4f} m, y = {y:.4f} m, z = {z:.4f} m "
            f"(tolerance {HOVER_TOL} m)"
        ],
    )


def _delay_check(label: str, run: dict, reference: dict, channels=POSE, extra: float = 0.0) -> CheckResult:
    details, ok = [], True
    for ch in channels:
        diff = max_difference(run, reference, ch)
        bound = delay_bound(reference, STEP, ch) + extra
        ok &= diff <= bound
        plus = f" + {extra:.3e}" if extra else ""
        gain = effective_gain(run, reference, STEP, ch)
        details.append(
            f"{ch}: max |difference| {diff:.3e}, "
            f"bound {SENSITIVITY_PEAK:g}*h*max|d{ch}/dt|{plus} = {bound:.3e}"
            f" (effective gain {gain:.2f})"
        )
    return CheckResult(label, bool(ok), details)


def libcosim_checks(plant: Path, controller: Path) -> tuple[list[CheckResult], dict]:
    """libcosim vs the fmpy Jacobi loop (round-off) and vs the project master (delay bound)."""
    results = []
    try:
        jac = run_loop(plant, controller, FLIGHT_S, "jacobi", STEP, schedule=SCHEDULE)
    except Exception as exc:
        return [
            CheckResult("plant and controller in one process (fmpy)", False, [f"{type(exc).__name__}: {exc}"])
        ], {}
    samples = len(jac["time"])
    finite = bool(np.isfinite(np.column_stack([jac[n] for n in RECORDED])).all())
    results.append(
        CheckResult(
            "plant and controller in one process (fmpy): 20 s closed loop, 20 000 steps each",
            finite and samples == int(round(FLIGHT_S / STEP / 10)) + 1,
            [f"{samples} samples, all finite: {finite}; final z = {jac['z'][-1]:.4f} m"],
        )
    )
    try:
        lc = run_libcosim(plant, controller, FLIGHT_S, STEP, schedule=SCHEDULE)
        ours = run_master(plant, controller, FLIGHT_S)
    except Exception as exc:
        results.append(
            CheckResult("libcosim and the fmpy master fly 20 s", False, [f"{type(exc).__name__}: {exc}"])
        )
        return results, {}
    details, ok = [], True
    for ch in POSE:
        diff = max_difference(lc, jac, ch)
        ok &= diff <= ROUNDOFF_TOL
        details.append(f"{ch}: max |libcosim - fmpy Jacobi| = {diff:.3e} (tolerance {ROUNDOFF_TOL:g})")
    results.append(
        CheckResult("libcosim 20 s flight equals the fmpy Jacobi loop to round-off", bool(ok), details)
    )
    results.append(
        _delay_check(
            "libcosim 20 s flight agrees with the project's fmpy master within the one-step-delay bound",
            lc,
            ours,
        )
    )
    figures = {
        ch: (max_difference(lc, ours, ch), delay_bound(ours, STEP, ch), effective_gain(lc, ours, STEP, ch))
        for ch in POSE
    }
    return results, figures


def _ssp_contents_match(ssp: Path, plant: Path, controller: Path) -> bool:
    try:
        with zipfile.ZipFile(ssp) as zf:
            return all(zf.read(f"resources/{fmu.name}") == fmu.read_bytes() for fmu in (plant, controller))
    except (KeyError, zipfile.BadZipFile, FileNotFoundError):
        return False


def ssp_checks(plant: Path, controller: Path, ssp: Path) -> list[CheckResult]:
    from harness.cosim.ssp import read_system_ssp

    if not _ssp_contents_match(ssp, plant, controller):
        # checked as shipped: rewriting it here would make the gate check its own output
        return [
            CheckResult(
                f"{ssp.name}: SSP 1.0 archive with both FMUs under test",
                False,
                [f"{ssp} is missing or holds other FMUs than those under test; rebuild it (cfsim build)"],
            )
        ]
    results = []
    notes: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        p, c, conns = read_system_ssp(ssp, extract_to=tmp)
        same = p.read_bytes() == plant.read_bytes() and c.read_bytes() == controller.read_bytes()
        results.append(
            CheckResult(
                f"{ssp.name}: SSP 1.0 archive with both FMUs and {len(conns)} connections",
                same and len(conns) == 17,
                notes
                + [
                    f"components: plant={p.name}, controller={c.name}",
                    "read back by harness.cosim.ssp.read_system_ssp",
                ],
            )
        )
    # `cfsim run --mapping <ssp>` goes through harness.run.run_flight, which reads the SSP with
    # harness.cosim.ssp.read_system_ssp: the SSP's FMUs, its connections as the mapping, our master.
    from harness.run import run_flight

    flown = run_flight(
        setpoints=_schedule_for_master(SCHEDULE[:1]),
        duration_s=SSP_FLIGHT_S,
        mapping=ssp,
        record=list(RECORDED),
        progress=False,
    )
    if not flown.ok:
        results.append(
            CheckResult(f"cfsim run accepts {ssp.name}", False, [f"{flown.status}: {flown.message}"])
        )
        return results
    ours = {"time": flown["t_s"], **{n: flown[n] for n in RECORDED}}
    results.append(
        _hover(
            ours,
            f"cfsim run --mapping {ssp.name} (project master, FMUs and connections from the SSP)",
            START_SETPOINT,
        )
    )
    runs = {}
    for label, runner in (("libcosim SSP loader", run_libcosim_ssp), ("fmpy.ssp.simulate_ssp", run_fmpy_ssp)):
        try:
            runs[label] = runner(ssp, SSP_FLIGHT_S, STEP)
        except Exception as exc:
            results.append(CheckResult(f"{ssp.name} in {label}", False, [f"{type(exc).__name__}: {exc}"]))
            continue
        results.append(_hover(runs[label], f"{ssp.name} in {label}"))
    lc = runs.get("libcosim SSP loader")
    if lc is not None:
        label = f"{ssp.name} in libcosim (Jacobi) vs the project master: within the one-step-delay bound"
        results.append(_delay_check(label, lc, ours, channels=("x", "y", "z")))
    fm = runs.get("fmpy.ssp.simulate_ssp")
    if fm is not None and lc is not None:
        # fmpy.ssp feeds 0 to every connected input in the first step (vbat = 0 V to the controller), a
        # second deviation besides the Jacobi delay. Reproduce it in the fmpy Jacobi loop: fmpy.ssp must
        # equal that to round-off, and its distance from our master may exceed the delay bound by no
        # more than the effect of the zero start, measured between two Jacobi runs.
        zero = run_loop(plant, controller, SSP_FLIGHT_S, "jacobi", STEP, zero_start_connections=True)
        diffs = {ch: max_difference(fm, zero, ch) for ch in ("x", "y", "z")}
        results.append(
            CheckResult(
                f"{ssp.name} in fmpy.ssp equals the fmpy Jacobi loop with fmpy's zero-initialised "
                "connections",
                all(d <= ROUNDOFF_TOL for d in diffs.values()),
                [f"{ch}: max |difference| {d:.3e} (tolerance {ROUNDOFF_TOL:g})" for ch, d in diffs.items()],
            )
        )
        extra = max_difference(zero, lc, "z")
        label = (
            f"{ssp.name} in fmpy.ssp vs the project master: within the delay bound plus the "
            "zero-start effect "
            f"({extra:.3e} m)"
        )
        results.append(_delay_check(label, fm, ours, channels=("x", "y", "z"), extra=extra))
    return results


def _controller_without(controller: Path, dest: Path, name: str) -> Path:
    """A copy of the controller whose input `name` is renamed away (value references unchanged)."""
    out = dest / "ControllerMissingInput.fmu"
    with zipfile.ZipFile(controller) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(f'name="{name}"'.encode(), f'name="{name}_unused"'.encode(), 1)
            dst.writestr(item, data)
    return out


def swap_checks(controller: Path) -> list[CheckResult]:
    from harness.compliance.fixtures import build_c_plant, renamed_mapping
    from harness.cosim.interface import InterfaceError
    from harness.cosim.ssp import default_connections, plant_mapping, read_system_ssp, write_system_ssp

    results = []
    with tempfile.TemporaryDirectory(prefix="cfsim_swap_") as tmp:
        tmp = Path(tmp)
        try:
            c_plant = build_c_plant(tmp)
            renamed = build_c_plant(tmp, renamed=True)
        except ValueError as exc:
            return [CheckResult("C fixture plant compiles", False, [str(exc)])]
        results.append(
            CheckResult(
                "C fixture plant compiles (gcc, fmpy's FMI 2.0 headers)",
                True,
                [f"{c_plant.name}, {renamed.name}"],
            )
        )
        try:
            run = run_master(c_plant, controller, SSP_FLIGHT_S, schedule=SCHEDULE[:1])
            results.append(
                _hover(
                    run,
                    f"project master: {c_plant.name} (C, not pythonfmu) + {controller.name}",
                    START_SETPOINT,
                )
            )
        except Exception as exc:
            results.append(
                CheckResult(f"project master flies {c_plant.name}", False, [f"{type(exc).__name__}: {exc}"])
            )
        ssp = write_system_ssp(
            renamed, controller, tmp / "Renamed.ssp", connections=default_connections(renamed_mapping())
        )
        try:
            p, c, conns = read_system_ssp(ssp, extract_to=tmp / "renamed_ssp")
            run = run_master(p, c, SSP_FLIGHT_S, schedule=SCHEDULE[:1], mapping=plant_mapping(conns))
            label = f"project master through an SSP mapping: {renamed.name} (pwm_1.., pos_x..)"
            check = _hover(run, label, START_SETPOINT)
            results.append(check)
        except Exception as exc:
            results.append(
                CheckResult(f"renamed plant through SSP {ssp.name}", False, [f"{type(exc).__name__}: {exc}"])
            )
        try:
            run = run_libcosim_ssp(ssp, SSP_FLIGHT_S, STEP)
            results.append(_hover(run, f"libcosim SSP loader: {renamed.name} through the same SSP"))
        except Exception as exc:
            results.append(
                CheckResult("libcosim flies the renamed SSP", False, [f"{type(exc).__name__}: {exc}"])
            )
        broken = _controller_without(controller, tmp, "vbat")
        try:
            from harness.cosim.fmi import Master

            Master(c_plant, broken)
            results.append(
                CheckResult("controller missing input 'vbat' is refused", False, ["the master accepted it"])
            )
        except InterfaceError as exc:
            named = "'vbat'" in str(exc)
            results.append(
                CheckResult(
                    "controller missing input 'vbat' is refused before the first step",
                    named,
                    [str(exc).replace("\n", " ")],
                )
            )
    return results
