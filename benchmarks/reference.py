"""Fingerprints of reference trajectories, to prove that an optimisation changed no result.

A fingerprint is the SHA-256 of each recorded column's float64 bytes (plus the shape), so two flights have the
same fingerprint only if every sample of every channel is bit-identical; per column, so a mismatch names the
channel that moved. benchmarks/reference_trajectories.json holds the fingerprints of flights made with the
models as they were before any speed work (the commits named in the file); tests/test_bench_bit_identity.py
flies the same flights with the current code and compares.

Regenerate only for an intended change of behaviour, never to make an optimisation pass:
`python benchmarks/reference.py --write` (say in the commit message which behaviour changed and why).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
REFERENCE_FILE = Path(__file__).resolve().parent / "reference_trajectories.json"

# (configuration, duration in ms, record interval in ms): the configurations with fixed models (both firmware
# releases on the paper's text plant, and the paper's Simulink model) over the take-off and the first steps at
# every tick, and the full validation flight of the benchmark's configuration at the paper's 10 ms. `best` is
# left out on purpose: its plant parameters are still being identified, so its trajectory is meant to change.
FLIGHTS = (
    ("firmware-2023.11", 20_000, 1),
    ("firmware-2026.08", 20_000, 1),
    ("paper", 20_000, 1),
    ("firmware-2023.11", 230_000, 10),
)


def flight_key(config: str, duration_ms: int, interval_ms: int) -> str:
    return f"{config}/{duration_ms}ms/every{interval_ms}ms"


def fingerprint(columns: list[str], data: np.ndarray) -> dict:
    """Per-column SHA-256 of the float64 samples, with the shape and the last row for a readable diff."""
    data = np.ascontiguousarray(data, dtype="<f8")
    return {
        "rows": int(data.shape[0]),
        "columns": {c: hashlib.sha256(data[:, i].tobytes()).hexdigest() for i, c in enumerate(columns)},
        "last_row": {c: float(data[-1, i]).hex() for i, c in enumerate(columns)},
    }


def fly(config: str, duration_ms: int, interval_ms: int, path: str = "direct", fmus: dict | None = None):
    """One flight of a validation configuration on the logged setpoints (harness.validation.runs)."""
    from harness.cosim.fmi import Master
    from harness.cosim.inprocess import make_models, run_direct
    from harness.cosim.setpoints import schedule_from_table
    from harness.validation.configurations import CONFIGURATIONS, INITIAL_POSE
    from harness.validation.logs import load_flight_log
    from harness.validation.runs import DEFAULT_LOG

    c = CONFIGURATIONS[config]
    schedule = schedule_from_table(load_flight_log(DEFAULT_LOG))
    if path == "direct":
        plant, twin = make_models(c.preset, c.release, {**INITIAL_POSE, **c.plant_overrides})
        result = run_direct(
            plant, twin, schedule, duration_ms, record_interval_ms=interval_ms, progress=False
        )
    else:
        master = Master(
            fmus["CrazyfliePlant"],
            fmus["CrazyflieController"],
            plant_params=c.plant_params(),
            controller_params={"release": c.release},
        )
        result = master.run(schedule, duration_ms, record_interval_ms=interval_ms, progress=False)
    if not result.ok:
        raise RuntimeError(f"{config}: flight ended with {result.status}: {result.message}")
    return result


def _model_commits() -> dict[str, str]:
    def last(path: str) -> str:
        out = subprocess.run(
            ["git", "log", "-1", "--format=%h", "--", path], cwd=REPO, capture_output=True, text=True
        )
        return out.stdout.strip() or "unknown"

    return {p: last(p) for p in ("fmu_src/crazyflie_plant", "fmu_src/crazyflie_twin", "harness/cosim")}


def write(path: Path = REFERENCE_FILE) -> dict:
    """Fly FLIGHTS with the models that are importable now and write their fingerprints."""
    ref = {
        "about": "SHA-256 per column of reference flights (benchmarks/reference.py); bit-identity reference",
        "model_sources": _model_commits(),
        "flights": {},
    }
    for config, duration_ms, interval_ms in FLIGHTS:
        result = fly(config, duration_ms, interval_ms)
        ref["flights"][flight_key(config, duration_ms, interval_ms)] = fingerprint(
            result.columns, result.data
        )
        print(f"{flight_key(config, duration_ms, interval_ms)}: {result.data.shape[0]} rows", file=sys.stderr)
    path.write_text(json.dumps(ref, indent=1) + "\n")
    return ref


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--write", action="store_true", help="fly the reference flights and write the fingerprints"
    )
    ap.add_argument("--out", type=Path, default=REFERENCE_FILE, help="where to write them")
    args = ap.parse_args(argv)
    if not args.write:
        ap.print_help()
        return 0
    write(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
