"""Replay the firmware-made Kalman filter vectors (tests/data/kalman, docs/FIRMWARE.md §18) through the twin's
kernels (crazyflie_twin.kalman_core, estimator_kalman), plain or compiled, and compare every column bitwise.

Two replays:
- replay_calls: call by call, as the file lists them (init, predict with the sub-samplers' averages,
  process_noise, gyro/acc_accumulate, update_position/pose, finalize, bounds_check, externalize); each row's
  every filled column is compared with what the kernels give for it.
- replay_ticks: one estimator_kalman.kalman_tick per 1 ms of the inputs file (the driver's own schedule,
  order, resets); after each tick the externalized state and the full core state are compared with the
  firmware's at the end of that loop.
"""

from __future__ import annotations

import gzip
import hashlib
import io
import sys
import types
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
try:
    import crazyflie_twin  # noqa: F401  (installed with `pip install -e .`)
except ModuleNotFoundError:  # running from a plain checkout
    sys.path.insert(0, str(REPO / "fmu_src"))

import numpy as np  # noqa: E402
from crazyflie_twin import cmsis, estimator_kalman, kalman_core  # noqa: E402

KALMAN_DIR = Path(__file__).resolve().parent / "data" / "kalman"
RELEASES = ("2023.11", "2026.08")
EMPTY = 1e300  # stands for an empty cell: no float32 can be this large
f32 = np.float32

CALLS = (
    "init",
    "predict",
    "process_noise",
    "gyro_accumulate",
    "acc_accumulate",
    "update_position",
    "update_pose",
    "finalize",
    "bounds_check",
    "externalize",
)
# integer-valued columns (compared as integers, not as float32 bit patterns)
INT_COLUMNS = (
    "row",
    "now_ms",
    "flying",
    "assert",
    "sub_count",
    "pred_n_acc",
    "pred_n_gyro",
    "ret",
    "isUpdated",
    "lastPredictionMs",
    "lastProcessNoiseUpdateMs",
)
STATE_COLUMNS = (
    [f"S{i}" for i in range(9)]
    + [f"q{i}" for i in range(4)]
    + [f"R{i}{j}" for i in range(3) for j in range(3)]
    + [f"P{i}{j}" for i in range(9) for j in range(9)]
    + ["isUpdated", "lastPredictionMs", "lastProcessNoiseUpdateMs"]
)
EXT_COLUMNS = [
    *(f"ext_pos_{a}" for a in "xyz"),
    *(f"ext_vel_{a}" for a in "xyz"),
    *(f"ext_acc_{a}" for a in "xyz"),
    "ext_qw",
    "ext_qx",
    "ext_qy",
    "ext_qz",
    "ext_roll_deg",
    "ext_pitch_deg",
    "ext_yaw_deg",
]

_CACHE: dict[str, tuple[list[str], np.ndarray]] = {}


def scenarios(release: str) -> list[str]:
    return sorted(
        p.name[len("ekf_") : -len(".csv.gz")]
        for p in (KALMAN_DIR / release).glob("ekf_*.csv.gz")
        if not p.name.endswith("_inputs.csv.gz")
    )


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    """(header, float64 array) of a vector file; empty cells are EMPTY, the `call` column its CALLS index.

    Every float cell is `%.9g` of a float32, so float64 parsing and rounding to float32 gives its bits back.
    Files with the same bytes (the releases share the position-only scenarios) are parsed once."""
    raw = path.read_bytes()
    key = hashlib.sha256(raw).hexdigest()
    if key not in _CACHE:
        header, _, body = gzip.decompress(raw).decode("ascii").partition("\n")
        for index, name in enumerate(CALLS):
            body = body.replace(f",{name},", f",{index},")
        body = body.replace(",,", f",{EMPTY},").replace(",,", f",{EMPTY},").replace(",\n", f",{EMPTY}\n")
        if body.endswith(","):
            body += str(EMPTY)
        table = np.loadtxt(io.StringIO(body), delimiter=",", dtype=np.float64, ndmin=2)
        _CACHE[key] = (header.split(","), table)
    return _CACHE[key]


# ---- kernels, plain or compiled ------------------------------------------------------------------------

KERNEL_MODULES = (cmsis, kalman_core, estimator_kalman)


def _kernel_functions() -> dict[str, Callable]:
    """Every kernel of the modules: their module-level functions without annotations (the plain-Python
    helpers that make the arrays are annotated)."""
    out = {}
    for module in KERNEL_MODULES:
        for name, obj in vars(module).items():
            if (
                isinstance(obj, types.FunctionType)
                and obj.__module__ == module.__name__
                and not obj.__annotations__
            ):
                out[name] = obj
    return out


def plain_kernels() -> types.SimpleNamespace:
    return types.SimpleNamespace(**_kernel_functions())


def compiled_kernels() -> types.SimpleNamespace:
    """Every kernel compiled with harness.batch.compiled.compile_kernel, callees first, each bound to its
    callees' compiled versions under the global names it uses."""
    from harness.batch.compiled import compile_kernel

    functions = _kernel_functions()
    by_id = {id(f): name for name, f in functions.items()}
    done: dict[str, Callable] = {}

    def build(name: str) -> Callable:
        if name not in done:
            func = functions[name]
            callees = {}
            for global_name in func.__code__.co_names:
                target = func.__globals__.get(global_name)
                if target is not None and id(target) in by_id:
                    callees[global_name] = build(by_id[id(target)])
            done[name] = compile_kernel(func, callees)
        return done[name]

    for name in functions:
        build(name)
    return types.SimpleNamespace(**done)


# ---- replays -------------------------------------------------------------------------------------------


class Mismatch(AssertionError):
    pass


def _column_kinds(header: list[str]) -> tuple[np.ndarray, np.ndarray]:
    is_int = np.array([h in INT_COLUMNS for h in header])
    is_call = np.array([h == "call" for h in header])
    return is_int, is_call


def compare_rows(header: list[str], expected: np.ndarray, got: np.ndarray, what: str) -> int:
    """Raise Mismatch naming the first differing (row, column); every filled cell of expected must be
    produced (got) and no other. Floats compare as float32 bit patterns (NaN by its bits), integers exactly.
    Returns the number of compared values."""
    is_int, is_call = _column_kinds(header)
    filled_e = expected != EMPTY
    filled_g = got != EMPTY
    bad = filled_e != filled_g
    fl = filled_e & ~is_int & ~is_call
    e32 = np.where(fl, expected, 0.0).astype(np.float32).view(np.uint32)
    g32 = np.where(fl, got, 0.0).astype(np.float32).view(np.uint32)
    bad |= fl & (e32 != g32)
    ints = filled_e & (is_int | is_call)
    bad |= ints & (np.where(ints, expected, 0) != np.where(ints, got, 0))
    if bad.any():
        r, c = np.argwhere(bad)[0]
        e, g = expected[r, c], got[r, c]
        raise Mismatch(
            f"{what}: row {r} ({CALLS[int(expected[r, 2])]}), column {header[c]}: firmware "
            f"{'empty' if e == EMPTY else repr(f32(e)) if not is_int[c] else int(e)}, twin "
            f"{'empty' if g == EMPTY else repr(f32(g)) if not is_int[c] else int(g)} "
            f"({int(bad.sum())} mismatching cells)"
        )
    return int(filled_e.sum())


def replay_calls(k: types.SimpleNamespace, release: str, scenario: str) -> int:
    """Drive the kernels call by call as the vector file lists the calls; returns the compared cell count."""
    header, table = read_table(KALMAN_DIR / release / f"ekf_{scenario}.csv.gz")
    col = {h: i for i, h in enumerate(header)}
    state_idx = np.array([col[c] for c in STATE_COLUMNS])
    ext_idx = np.array([col[c] for c in EXT_COLUMNS])
    got = np.full_like(table, EMPTY)
    params = kalman_core.make_params(release)
    x, P, meta = kalman_core.make_core()
    est, drv = estimator_kalman.make_estimator()
    E = estimator_kalman

    def cell(r: int, name: str) -> np.float32:
        return f32(table[r, col[name]])

    for r in range(table.shape[0]):
        row = table[r]
        call = CALLS[int(row[col["call"]])]
        now = int(row[col["now_ms"]])
        flying = bool(row[col["flying"]])
        out = got[r]
        out[col["row"]] = row[col["row"]]
        out[col["now_ms"]] = now
        out[col["call"]] = row[col["call"]]
        out[col["flying"]] = row[col["flying"]]
        out[col["assert"]] = 0  # the twin has no ASSERT; the firmware's count is 0 in every row here
        changed = True
        if call == "init":
            k.estimator_init(x, P, meta, est, drv, params, now)
        elif call == "predict":
            out[col["pred_dt"]] = k.elapsed_s(now, meta[kalman_core.M_LAST_PREDICTION_MS])
            out[col["pred_n_acc"]] = drv[E.D_ACC_COUNT]
            out[col["pred_n_gyro"]] = drv[E.D_GYRO_COUNT]
            # f32(): numba returns float32 results as Python floats (exact); keep them float32 between calls
            ax, ay, az = (f32(v) for v in k.sub_sampler_finalize(est, drv, E.E_ACC, E.D_ACC_COUNT))
            gx, gy, gz = (f32(v) for v in k.sub_sampler_finalize(est, drv, E.E_GYRO, E.D_GYRO_COUNT))
            for name, v in zip(("x", "y", "z"), (ax, ay, az)):  # noqa: B905
                out[col[f"pred_acc_{name}"]] = v
            for name, v in zip(("x", "y", "z"), (gx, gy, gz)):  # noqa: B905
                out[col[f"pred_gyro_{name}"]] = v
            k.predict(x, P, meta, params, ax, ay, az, gx, gy, gz, now, flying)
        elif call == "process_noise":
            k.add_process_noise(P, meta, params, now)
        elif call in ("gyro_accumulate", "acc_accumulate"):
            sx, sy, sz = cell(r, "imu_x"), cell(r, "imu_y"), cell(r, "imu_z")
            base, count = (
                (E.E_GYRO, E.D_GYRO_COUNT) if call == "gyro_accumulate" else (E.E_ACC, E.D_ACC_COUNT)
            )
            latest = E.E_GYRO_LATEST if call == "gyro_accumulate" else E.E_ACC_LATEST
            k.sub_sampler_accumulate(est, drv, base, count, sx, sy, sz)
            est[latest], est[latest + 1], est[latest + 2] = sx, sy, sz
            out[col["imu_x"]], out[col["imu_y"]], out[col["imu_z"]] = sx, sy, sz
            for i, name in enumerate("xyz"):
                out[col[f"sub_sum_{name}"]] = est[base + E.SUB_SUM + i]
            out[col["sub_count"]] = drv[count]
            changed = False
        elif call == "update_position":
            m = [cell(r, c) for c in ("meas_x", "meas_y", "meas_z", "meas_std_pos")]
            for c, v in zip(("meas_x", "meas_y", "meas_z", "meas_std_pos"), m):  # noqa: B905
                out[col[c]] = v
            k.update_with_position(x, P, meta, m[0], m[1], m[2], m[3])
        elif call == "update_pose":
            names = ("meas_x", "meas_y", "meas_z", "meas_qx", "meas_qy", "meas_qz", "meas_qw")
            m = [cell(r, c) for c in (*names, "meas_std_pos", "meas_std_quat")]
            for c, v in zip((*names, "meas_std_pos", "meas_std_quat"), m):  # noqa: B905
                out[col[c]] = v
            k.update_with_pose(x, P, meta, params, *m)
        elif call == "finalize":
            changed = bool(k.finalize(x, P, meta))
            out[col["ret"]] = changed
        elif call == "bounds_check":
            out[col["ret"]] = bool(k.is_state_within_bounds(x, params))
            changed = False
        elif call == "externalize":
            acc = est[E.E_ACC_LATEST : E.E_ACC_LATEST + 3]
            out[ext_idx] = k.externalize(x, acc[0], acc[1], acc[2])
            changed = False
        if changed:
            out[state_idx] = np.concatenate((x[: kalman_core.I_QI], P.ravel(), meta))
    return compare_rows(header, table, got, f"{release} {scenario} call by call")


def replay_ticks(k: types.SimpleNamespace, release: str, scenario: str) -> int:
    """Run estimator_kalman.kalman_tick once per inputs row; after each tick compare the externalized state
    and the whole core state with the firmware's at the end of that loop. Returns the compared cell count."""
    header, table = read_table(KALMAN_DIR / release / f"ekf_{scenario}.csv.gz")
    in_header, inputs = read_table(KALMAN_DIR / release / f"ekf_{scenario}_inputs.csv.gz")
    col = {h: i for i, h in enumerate(header)}
    icol = {h: i for i, h in enumerate(in_header)}
    calls = table[:, col["call"]].astype(int)
    has_state = table[:, col["S0"]] != EMPTY
    # the last row carrying the core state at or before each row
    last_state = np.maximum.accumulate(np.where(has_state, np.arange(len(table)), -1))
    ext_rows = np.flatnonzero(calls == CALLS.index("externalize"))
    if len(ext_rows) != len(inputs):
        raise Mismatch(f"{release} {scenario}: {len(ext_rows)} externalize rows for {len(inputs)} input rows")
    state_idx = np.array([col[c] for c in STATE_COLUMNS])
    ext_idx = np.array([col[c] for c in EXT_COLUMNS])
    cols = np.concatenate((ext_idx, state_idx))
    expected = np.concatenate(
        (table[ext_rows][:, ext_idx], table[last_state[ext_rows]][:, state_idx]), axis=1
    )
    got = np.empty_like(expected)

    x, P, meta, est, drv, params = estimator_kalman.make_kalman(release, 0)
    # the first row of the vector file is estimatorKalmanInit at now_ms 0 (made above)
    names = [
        "gyro_x_dps", "gyro_y_dps", "gyro_z_dps", "acc_x_g", "acc_y_g", "acc_z_g", "pos_x", "pos_y", "pos_z",
        "pos_std", "pose_x", "pose_y", "pose_z", "pose_qx", "pose_qy", "pose_qz", "pose_qw", "pose_std_pos",
        "pose_std_quat",
    ]  # fmt: skip
    floats = np.where(inputs[:, [icol[n] for n in names]] == EMPTY, 0.0, inputs[:, [icol[n] for n in names]])
    floats = floats.astype(np.float32)
    now_ms = inputs[:, icol["now_ms"]].astype(np.int64)
    flying = inputs[:, icol["flying"]] != 0
    has_pos = inputs[:, icol["has_pos"]] != 0
    has_pose = inputs[:, icol["has_pose"]] != 0
    for t in range(len(inputs)):
        v = floats[t]
        ext = k.kalman_tick(
            x, P, meta, est, drv, params, int(now_ms[t]), bool(flying[t]),
            True, v[0], v[1], v[2], True, v[3], v[4], v[5],
            bool(has_pos[t]), v[6], v[7], v[8], v[9],
            bool(has_pose[t]), v[10], v[11], v[12], v[13], v[14], v[15], v[16], v[17], v[18],
        )  # fmt: skip
        got[t, : len(ext_idx)] = ext
        got[t, len(ext_idx) :] = np.concatenate((x[: kalman_core.I_QI], P.ravel(), meta))
    sub_header = [header[c] for c in cols]
    # compare_rows reports the call of column 2; give it the externalize rows' own prefix for the message
    e = np.concatenate((table[ext_rows][:, :3], expected), axis=1)
    g = np.concatenate((table[ext_rows][:, :3], got), axis=1)
    compared = compare_rows(header[:3] + sub_header, e, g, f"{release} {scenario} tick by tick")
    return compared - 3 * len(ext_rows)  # the copied row/now_ms/call prefix is not a comparison
