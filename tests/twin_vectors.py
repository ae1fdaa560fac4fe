"""Feed the firmware test vectors (tests/data/test_vectors, docs/FIRMWARE.md §15) through a controller twin
and compare every output column bitwise.
"""

from __future__ import annotations

import csv
import gzip
import struct
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
try:
    import crazyflie_twin  # noqa: F401  (installed with `pip install -e .`)
except ModuleNotFoundError:  # running from a plain checkout
    sys.path.insert(0, str(REPO / "fmu_src"))

VECTOR_DIR = Path(__file__).resolve().parent / "data" / "test_vectors"
SCENARIOS = ("closed_loop_10s", "hover_xstep", "saturation", "yaw_wrap", "zero_start")
RELEASES = ("2023.11", "2026.08")
INPUT_FIELDS = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r", "vbat")
SETPOINT_FIELDS = ("x_sp", "y_sp", "z_sp", "yaw_sp")
INT_COLUMNS = {
    "m1", "m2", "m3", "m4", "cmd_roll", "cmd_pitch", "cmd_yaw", "step", "u1", "u2", "u3", "u4",
    "bc1", "bc2", "bc3", "bc4", "capped", "duty1", "duty2", "duty3", "duty4",
}  # fmt: skip


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with gzip.open(path, "rt", newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def load_scenario(release: str, scenario: str):
    """(input dicts per row, output column names, output rows as strings)."""
    in_head, in_rows = read_csv(VECTOR_DIR / release / f"{scenario}_in.csv.gz")
    out_head, out_rows = read_csv(VECTOR_DIR / release / f"{scenario}_out.csv.gz")
    inputs = []
    for row in in_rows:
        rec = dict(zip(in_head, row, strict=True))
        active = any(rec[k] != "" for k in SETPOINT_FIELDS)
        d = {k: float(rec[k]) for k in INPUT_FIELDS}
        d["sp_active"] = active
        for k in SETPOINT_FIELDS:
            d[k] = float(rec[k]) if active else 0.0
        inputs.append(d)
    return inputs, out_head, out_rows


def f32_bits(x: float) -> int:
    return struct.unpack("<I", struct.pack("<f", x))[0]


def same(column: str, expected: str, got) -> bool:
    if column in INT_COLUMNS:
        return int(float(expected)) == int(got)
    return f32_bits(float(expected)) == f32_bits(float(got))


def apply_inputs(twin, rec: dict) -> None:
    for k, v in rec.items():
        setattr(twin, k, v)


def compare_run(got_rows: list[dict], out_head: list[str], out_rows: list[list[str]]):
    """Per column the number of bitwise-equal rows, and the number of rows equal in every column."""
    columns = [c for c in out_head if c != "t"]
    col_idx = {c: out_head.index(c) for c in columns}
    per_col = dict.fromkeys(columns, 0)
    rows_all = 0
    first_bad = None
    for k, (got, exp) in enumerate(zip(got_rows, out_rows, strict=True)):
        ok_row = True
        for c in columns:
            if same(c, exp[col_idx[c]], got[c]):
                per_col[c] += 1
            else:
                ok_row = False
                if first_bad is None:
                    first_bad = (k, c, exp[col_idx[c]], got[c])
        rows_all += ok_row
    return per_col, rows_all, first_bad


def run_twin(twin, inputs: list[dict], columns: list[str]) -> list[dict]:
    rows = []
    for rec in inputs:
        apply_inputs(twin, rec)
        twin.tick()
        rows.append({c: getattr(twin, c) for c in columns})
    return rows


def main() -> None:
    """Print the exact-match figures per release and scenario (python tests/twin_vectors.py)."""
    from crazyflie_twin import Stabilizer

    print("| release | scenario | ticks | rows equal in all 34 columns | m1..m4 rows | worst column |")
    print("|---|---|---|---|---|---|")
    for release in RELEASES:
        for scenario in SCENARIOS:
            inputs, head, rows = load_scenario(release, scenario)
            columns = [c for c in head if c != "t"]
            per_col, rows_equal, _ = compare_run(run_twin(Stabilizer(release), inputs, columns), head, rows)
            n = len(rows)
            motors = min(per_col[f"m{i}"] for i in range(1, 5))
            worst = min(per_col, key=per_col.get)
            print(
                f"| {release} | {scenario} | {n} | {100 * rows_equal / n:.2f} % | {100 * motors / n:.2f} % "
                f"| {worst} {100 * per_col[worst] / n:.2f} % |"
            )


if __name__ == "__main__":
    main()
