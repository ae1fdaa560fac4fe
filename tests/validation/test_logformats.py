"""Flight-log readers (harness/validation/logformats.py) against the paper's flight as the client writes it.

The cfclient fixture is built here from harness/data/flight230_validation.csv: the shipped log blocks
(harness/data/cfclient_log), firmware variable names, Timestamp in ms with +-2 ms jitter per block and row,
the legacy pitch sign (stateEstimate.pitch = the file's pitch_cf_deg), values written as cfclient writes them
(Python's str of the float or int), and rows dropped where a test says so. Expected values are the data
file's own columns; the firmware facts (which variable holds what, the pitch sign, ctrltarget.yaw being a
yaw rate) come from the firmware source, restated below rather than taken from the reader.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from harness.cosim.csvtable import FlightLogError
from harness.cosim.setpoints import SETPOINT_COLUMNS
from harness.resources import data_file
from harness.validation.logformats import (
    FLIGHT_COLUMNS,
    MAX_BLOCK_BYTES,
    OPTIONAL_COLUMNS,
    LogAlignmentWarning,
    log_blocks,
    read_flight_log,
    split_flights,
)
from harness.validation.logs import load_flight_log

REPO = Path(__file__).resolve().parents[2]
FLIGHT = data_file("flight230_validation.csv")
T0_MS = 5_000_123  # the firmware's tick count at the first row: any value, the reader must remove it

# firmware variable -> the data file's column holding the same quantity in the firmware's own sign and unit
FIRMWARE_TO_FILE = {
    "stateEstimate.x": "x_m",
    "stateEstimate.y": "y_m",
    "stateEstimate.z": "z_m",
    "stateEstimate.roll": "roll_deg",
    "stateEstimate.pitch": "pitch_cf_deg",  # legacy sign, positive nose up
    "stateEstimate.yaw": "yaw_deg",
    "ctrltarget.x": "x_sp_m",
    "ctrltarget.y": "y_sp_m",
    "ctrltarget.z": "z_sp_m",
    "controller.yaw": "yaw_sp_deg",  # the PID controller's yaw-angle setpoint
    **{f"motor.m{k}": f"m{k}_pwm" for k in range(1, 5)},
}


@pytest.fixture(scope="module")
def ref():
    return load_flight_log(FLIGHT)


def write_block(
    path: Path, ref, names: list[str], rows: np.ndarray, t_ms: np.ndarray, header: str = "Timestamp"
) -> Path:
    lines = [",".join([header, *names])]
    for i in rows:
        fields = [
            str(int(ref[FIRMWARE_TO_FILE[n]][i]))
            if n.startswith("motor")
            else str(float(ref[FIRMWARE_TO_FILE[n]][i]))
            for n in names
        ]
        lines.append(",".join([f"{int(t_ms[i])}", *fields]))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def write_cfclient_session(
    out: Path,
    ref,
    rows: slice = slice(None),
    drop: dict[str, list[int]] | None = None,
    seed: int = 7,
    offset_ms: dict[str, int] | None = None,
) -> Path:
    """The shipped blocks as cfclient writes them, with +-2 ms jitter per block and row.

    ``offset_ms`` delays a block's timer against the others (blocks are started one after another).
    """
    rng = np.random.default_rng(seed)
    out.mkdir(parents=True, exist_ok=True)
    index = np.arange(len(ref))[rows]
    nominal = T0_MS + np.rint(1000.0 * (ref["t_s"] - ref["t_s"][index[0]])).astype(np.int64)
    for block in log_blocks():
        names = [n for n, _ in block.variables if n in FIRMWARE_TO_FILE]
        if not names:
            continue  # velocity and vbat were not logged on the paper's flight
        t_ms = nominal + rng.integers(-2, 3, size=nominal.size) + (offset_ms or {}).get(block.name, 0)
        keep = np.setdiff1d(index, (drop or {}).get(block.name, []))
        write_block(out / f"cfsim-{block.name}-20261215T10-00-00.csv", ref, names, keep, t_ms)
    return out


@pytest.fixture(scope="module")
def session(tmp_path_factory, ref):
    drop = {"motors_gyro": [1000, 1001, 5000], "pose": [7000]}
    return write_cfclient_session(tmp_path_factory.mktemp("cfclient"), ref, drop=drop)


@pytest.fixture(scope="module")
def merged(session):
    return read_flight_log(session)


def test_cfclient_blocks_recover_positions_angles_and_setpoints(merged, ref):
    kept = np.flatnonzero(np.arange(len(ref)) != 7000)
    assert merged.format == "cfclient"
    assert len(merged) == len(ref) - 1
    for column in ("x_m", "y_m", "z_m", "roll_deg", "yaw_deg", "x_sp_m", "y_sp_m", "z_sp_m", "yaw_sp_deg"):
        np.testing.assert_array_equal(merged[column].astype(np.float32), ref[column][kept].astype(np.float32))


def test_legacy_pitch_sign_becomes_right_handed(merged, ref):
    kept = np.arange(len(ref)) != 7000
    np.testing.assert_array_equal(merged["pitch_deg"], ref["pitch_deg"][kept])
    # the file's own relation, independent of the reader: pitch_deg = -pitch_cf_deg, not identically zero
    assert np.abs(ref["pitch_deg"]).max() > 5.0
    np.testing.assert_array_equal(ref["pitch_deg"], -ref["pitch_cf_deg"])


def test_times_restart_at_zero_on_the_logs_grid_within_the_jitter(merged, ref):
    kept = np.arange(len(ref)) != 7000
    np.testing.assert_allclose(merged["t_s"], ref["t_s"][kept], rtol=0, atol=1e-9)
    assert abs(merged.t0_ms - T0_MS) <= 2.0
    assert merged.period_ms == 10.0
    for offset, jitter in merged.timing.values():
        assert abs(offset) <= 1.0 and jitter <= 2.0


def test_dropped_motor_packets_hold_the_previous_command(merged, ref):
    kept = np.flatnonzero(np.arange(len(ref)) != 7000)
    expected = ref["m1_pwm"][kept].copy()
    for row in (1000, 1001, 5000):
        expected[kept == row] = ref["m1_pwm"][row - 1 if row != 1001 else 999]
    np.testing.assert_array_equal(merged["m1_pwm"], expected)
    assert any("3 of 23008 packets missing" in n for n in merged.notes)


def test_a_block_started_late_keeps_one_sample_per_grid_point(tmp_path, ref):
    # its samples fall 2..6 ms after the grid: at 6 ms the nearest raw timestamp is the previous sample's
    session = write_cfclient_session(tmp_path / "s", ref, rows=slice(0, 2000), offset_ms={"motors_gyro": 4})
    log = read_flight_log(session)
    np.testing.assert_array_equal(log["m2_pwm"], ref["m2_pwm"][:2000])
    offset, jitter = log.timing[next(session.glob("cfsim-motors_gyro-*.csv")).name]
    assert abs(offset - 4.0) <= 0.5 and jitter <= 2.5


def test_a_dropped_pose_packet_leaves_the_sample_out(merged):
    assert not np.any(np.isclose(merged["t_s"], 70.00, atol=1e-9))
    assert any("1 sample(s) dropped" in n and "70.00" in n for n in merged.notes)


def test_signals_present_are_listed(merged):
    assert merged.present == ("yaw_sp_deg", "m1_pwm", "m2_pwm", "m3_pwm", "m4_pwm")
    assert set(merged.present) <= set(OPTIONAL_COLUMNS)
    assert merged.origin["pitch_deg"].startswith("stateEstimate.pitch")


def test_project_format_reads_as_load_flight_log(ref):
    log = read_flight_log(FLIGHT)
    assert log.format == "project" and log.t0_ms == 0.0
    for name, values in ref.columns.items():
        np.testing.assert_array_equal(log[name], values)


def test_a_utf8_bom_is_not_part_of_the_first_column_name(tmp_path, ref):
    text = FLIGHT.read_text(encoding="utf-8")
    bom = tmp_path / "excel.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    np.testing.assert_array_equal(read_flight_log(bom)["t_s"], ref["t_s"])
    session = write_cfclient_session(tmp_path / "s", ref, rows=slice(0, 500))
    for f in session.glob("*.csv"):
        f.write_bytes(b"\xef\xbb\xbf" + f.read_bytes())
    np.testing.assert_array_equal(read_flight_log(session)["x_m"], ref["x_m"][:500])


def test_excel_semicolons_and_decimal_commas(tmp_path, ref):
    session = write_cfclient_session(tmp_path / "s", ref, rows=slice(0, 300))
    for f in session.glob("*.csv"):
        f.write_text(
            f.read_text().replace(",", ";").replace(".", ",").replace("stateEstimate,", "stateEstimate.")
        )
    with pytest.raises(FlightLogError):
        read_flight_log(session)  # the header's dots became commas too: the names no longer match
    for f in session.glob("*.csv"):
        head, body = f.read_text().split("\n", 1)
        f.write_text(head.replace(",", ".") + "\n" + body)
    np.testing.assert_array_equal(read_flight_log(session)["z_m"], ref["z_m"][:300])


def _short_session(tmp_path: Path, ref) -> Path:
    return write_cfclient_session(tmp_path / "s", ref, rows=slice(0, 200))


def _edit_line(path: Path, line: int, new: str) -> None:
    lines = path.read_text().split("\n")
    lines[line - 1] = new
    path.write_text("\n".join(lines))


def test_error_names_file_row_and_column_of_a_malformed_number(tmp_path, ref):
    pose = next(_short_session(tmp_path, ref).glob("cfsim-pose-*.csv"))
    fields = pose.read_text().split("\n")[11].split(",")
    fields[3] = "0.52x"
    _edit_line(pose, 12, ",".join(fields))
    with pytest.raises(
        FlightLogError, match=rf"{pose.name}: row 12, column stateEstimate.z: '0.52x' is not a number"
    ):
        read_flight_log(pose.parent)


def test_error_names_the_missing_timestamp_column(tmp_path, ref):
    pose = next(_short_session(tmp_path, ref).glob("cfsim-pose-*.csv"))
    _edit_line(pose, 1, pose.read_text().split("\n")[0].replace("Timestamp", "Time"))
    with pytest.raises(
        FlightLogError, match=rf"{pose.name}: row 1 \(the header\), column Timestamp: no time column"
    ):
        read_flight_log(pose.parent)


def test_error_names_the_row_where_time_goes_back(tmp_path, ref):
    setpoint = next(_short_session(tmp_path, ref).glob("cfsim-setpoint-*.csv"))
    lines = setpoint.read_text().split("\n")
    lines[40], lines[41] = lines[41], lines[40]
    setpoint.write_text("\n".join(lines))
    with pytest.raises(FlightLogError, match=rf"{setpoint.name}: row 42, column Timestamp: time goes from"):
        read_flight_log(setpoint.parent)


def test_error_on_an_empty_file_and_on_a_header_alone(tmp_path, ref):
    session = _short_session(tmp_path, ref)
    motors = next(session.glob("cfsim-motors_gyro-*.csv"))
    motors.write_text("")
    with pytest.raises(FlightLogError, match=rf"{motors.name}: row 1: the file is empty"):
        read_flight_log(session)
    motors.write_text("Timestamp,motor.m1\n")
    with pytest.raises(FlightLogError, match=rf"{motors.name}: row 2: no data rows after the header"):
        read_flight_log(session)


def test_error_in_the_project_format_names_row_and_column(tmp_path):
    lines = FLIGHT.read_text().split("\n")
    fields = lines[99].split(",")
    fields[6] = "abc"
    lines[99] = ",".join(fields)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines))
    with pytest.raises(FlightLogError, match=r"bad.csv: row 100, column y_m: 'abc' is not a number"):
        read_flight_log(bad)


def test_a_line_cut_short_at_the_end_is_dropped_with_a_note(tmp_path, ref):
    session = _short_session(tmp_path, ref)
    pose = next(session.glob("cfsim-pose-*.csv"))
    pose.write_text(pose.read_text().rstrip("\n").rsplit(",", 3)[0] + "\n")
    log = read_flight_log(session)
    assert len(log) == 199
    assert any("cut short" in n for n in log.notes)


def test_blocks_that_overlap_badly_are_warned_about_and_trimmed(tmp_path, ref):
    session = _short_session(tmp_path, ref)
    setpoint = next(session.glob("cfsim-setpoint-*.csv"))
    lines = setpoint.read_text().split("\n")
    setpoint.write_text("\n".join([lines[0], *lines[101:]]))  # the setpoint block starts 1 s late
    with pytest.warns(LogAlignmentWarning, match="share only 50 %"):
        log = read_flight_log(session)
    assert len(log) == 100
    np.testing.assert_array_equal(log["x_m"], ref["x_m"][100:200])
    assert abs(log.t0_ms - (T0_MS + 1000)) <= 2.0


def test_a_required_block_at_another_rate_is_warned_about(tmp_path, ref):
    session = _short_session(tmp_path, ref)
    setpoint = next(session.glob("cfsim-setpoint-*.csv"))
    lines = setpoint.read_text().split("\n")
    setpoint.write_text("\n".join([lines[0], *lines[1::2]]))  # every other row: 50 Hz
    with pytest.warns(LogAlignmentWarning, match="logged every 20 ms, the time grid every 10 ms"):
        read_flight_log(session)


def test_a_well_formed_session_raises_no_warning(tmp_path, ref):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_flight_log(_short_session(tmp_path, ref))


def _cflib_csv(tmp_path: Path, ref, with_block_column: bool) -> Path:
    """One row per received packet, each block's own fields filled, as the docs' cflib script writes."""
    rng = np.random.default_rng(3)
    blocks = [b for b in log_blocks() if any(n in FIRMWARE_TO_FILE for n, _ in b.variables)]
    names = [n for b in blocks for n, _ in b.variables if n in FIRMWARE_TO_FILE]
    rows = []
    for b in blocks:
        own = [n for n, _ in b.variables if n in FIRMWARE_TO_FILE]
        for i in range(300):
            t_ms = T0_MS + 10 * i + int(rng.integers(-2, 3))
            cells = [str(float(ref[FIRMWARE_TO_FILE[n]][i])) if n in own else "" for n in names]
            rows.append((t_ms, b.name, cells))
    rows.sort(key=lambda r: r[0])
    head = ["timestamp", *(["block"] if with_block_column else []), *names]
    text = [",".join(head)] + [
        ",".join([str(t), *([b] if with_block_column else []), *cells]) for t, b, cells in rows
    ]
    path = tmp_path / f"cflib_{with_block_column}.csv"
    path.write_text("\n".join(text) + "\n")
    return path


@pytest.mark.parametrize("with_block_column", [True, False])
def test_a_sparse_cflib_csv_reads_like_the_cfclient_blocks(tmp_path, ref, with_block_column):
    log = read_flight_log(_cflib_csv(tmp_path, ref, with_block_column))
    assert log.format == "cflib"
    for column in ("x_m", "pitch_deg", "x_sp_m", "yaw_sp_deg", "m4_pwm"):
        np.testing.assert_array_equal(log[column], ref[column][:300])


def test_ctrltarget_yaw_is_the_yaw_rate_setpoint_not_the_yaw_angle(tmp_path, ref):
    session = _short_session(tmp_path, ref)
    setpoint = next(session.glob("cfsim-setpoint-*.csv"))
    text = setpoint.read_text().replace("controller.yaw", "ctrltarget.yaw")
    setpoint.write_text(text)
    log = read_flight_log(session)
    # the yaw-angle setpoint is not taken from the rate: it is the firmware's default yaw of 0, and said so
    np.testing.assert_array_equal(log["yaw_sp_deg"], np.zeros(len(log)))
    np.testing.assert_array_equal(log["yaw_rate_sp_dps"], ref["yaw_sp_deg"][:200])
    assert any("yaw-rate setpoint" in n for n in log.notes)
    assert any("yaw setpoint is taken as 0" in n for n in log.notes)


def test_the_24_bit_tick_count_wrapping_keeps_time_running(tmp_path, ref):
    session = _short_session(tmp_path, ref)
    for f in session.glob("*.csv"):
        head, *rows = f.read_text().strip().split("\n")
        shifted = []
        for row in rows:
            t, rest = row.split(",", 1)
            shifted.append(f"{(int(t) - T0_MS + (1 << 24) - 1000) % (1 << 24)},{rest}")
        f.write_text("\n".join([head, *shifted]) + "\n")
    log = read_flight_log(session)
    np.testing.assert_allclose(log["t_s"], ref["t_s"][:200], atol=1e-9)
    assert any("wrapped" in n for n in log.notes)


def test_linear_alignment_recovers_a_block_sampled_half_a_period_off(tmp_path, ref):
    """A gyro block sampled 5 ms after the pose block: A sin(wt) at the pose times, from physics."""
    amplitude, omega = 100.0, 2 * np.pi * 2.0  # deg/s, rad/s
    session = _short_session(tmp_path, ref)
    t_pose = np.arange(200) * 10.0  # the pose block's nominal times relative to T0
    t_gyro = t_pose + 5.0
    gyro = session / "gyro.csv"
    gyro.write_text(
        "Timestamp,gyro.x\n"
        + "".join(f"{T0_MS + int(t)},{float(amplitude * np.sin(omega * t / 1000.0))!r}\n" for t in t_gyro)
    )
    truth = amplitude * np.sin(omega * t_pose / 1000.0)
    linear = read_flight_log(session, align="linear")
    nearest = read_flight_log(session)
    inside = np.isfinite(linear["gyro_x_dps"])
    # linear interpolation over h = 10 ms errs by at most A (1 - cos(w h / 2)) ~ A w^2 h^2 / 8 = 0.197 deg/s;
    # nearest keeps the 5 ms shift, an error up to A w 5 ms = 6.3 deg/s
    assert inside.sum() >= 198
    bound = amplitude * (1.0 - np.cos(omega * 0.010 / 2.0))
    assert np.max(np.abs(linear["gyro_x_dps"][inside] - truth[: len(linear)][inside])) <= bound * (1 + 1e-9)
    err_nearest = np.abs(nearest["gyro_x_dps"] - truth[: len(nearest)])
    assert 4.0 < np.nanmax(err_nearest) <= amplitude * omega * 0.005 + 1e-9


def test_a_setpoint_only_read_needs_only_the_setpoint_block(tmp_path, ref):
    session = _short_session(tmp_path, ref)
    for f in session.glob("*.csv"):
        if "setpoint" not in f.name:
            f.unlink()
    with pytest.raises(FlightLogError, match="no column gives x_m"):
        read_flight_log(session)
    log = read_flight_log(session, require=SETPOINT_COLUMNS)
    np.testing.assert_array_equal(log["z_sp_m"], ref["z_sp_m"][:200])


def test_the_shipped_log_configuration_fits_the_radio_and_covers_validation():
    blocks = log_blocks()
    assert 1 <= len(blocks) <= 16  # firmware LOG_MAX_BLOCKS
    sizes = {"float": 4, "uint16_t": 2}  # firmware typeLength
    for block in blocks:
        assert sum(sizes[fetch] for _, fetch in block.variables) <= MAX_BLOCK_BYTES == 26
        assert block.period_ms == 10  # 100 Hz, the firmware's fastest log rate
    variables = {n for b in blocks for n, _ in b.variables}
    assert variables == {
        *(f"stateEstimate.{a}" for a in ("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz")),
        "ctrltarget.x",
        "ctrltarget.y",
        "ctrltarget.z",
        "controller.yaw",
        *(f"motor.m{k}" for k in range(1, 5)),
        "pm.vbat",
        "gyro.x",
        "gyro.y",
        "gyro.z",
    }


def test_a_log_of_the_shipped_blocks_gives_every_column(tmp_path):
    """Every variable of the shipped configuration is mapped: a 1 s log of it fills all columns."""
    lines_by_block = {}
    for block in log_blocks():
        names = [n for n, _ in block.variables]
        rows = [f"{T0_MS + 10 * i}," + ",".join("1" for _ in names) for i in range(100)]
        (tmp_path / f"{block.name}.csv").write_text(
            "\n".join([",".join(["Timestamp", *names]), *rows]) + "\n"
        )
        lines_by_block[block.name] = names
    log = read_flight_log(tmp_path)
    expected = set(FLIGHT_COLUMNS) | set(OPTIONAL_COLUMNS) - {"yaw_rate_sp_dps"}
    assert set(log.columns) == expected | {"t_s"}
    assert log["pitch_deg"][0] == -1.0


def test_a_dense_cflib_csv_with_time_in_seconds(tmp_path, ref):
    names = list(FIRMWARE_TO_FILE)
    rows = [",".join(["time_s", *names])]
    for i in range(150):
        cells = [str(float(ref[FIRMWARE_TO_FILE[n]][i])) for n in names]
        rows.append(",".join([f"{100.0 + i / 100:.2f}", *cells]))
    path = tmp_path / "dense.csv"
    path.write_text("\n".join(rows) + "\n")
    log = read_flight_log(path)
    assert log.format == "cflib" and log.t0_ms == 100_000.0
    np.testing.assert_array_equal(log["pitch_deg"], ref["pitch_deg"][:150])
    np.testing.assert_allclose(log["t_s"], ref["t_s"][:150], atol=1e-9)


def test_split_flights_groups_session_files_and_keeps_project_logs_apart(tmp_path, ref):
    one = _short_session(tmp_path / "a", ref)
    two = _short_session(tmp_path / "b", ref)
    files_two = sorted(two.glob("*.csv"))
    flights = split_flights([FLIGHT, one, *files_two])
    assert flights == [[FLIGHT], [one], files_two]
    assert [len(read_flight_log(f)) for f in flights] == [len(ref), 200, 200]


def test_validation_scores_the_cfclient_log_as_the_project_log(tmp_path, ref):
    """The first 12.5 s (hover, then the x step at 10 s) through the in-process twin: same RMSE."""
    from harness.cosim.csvtable import Table
    from harness.validation.configurations import CONFIGURATIONS
    from harness.validation.metrics import rmse_against_log
    from harness.validation.runs import fly_configuration

    merged = read_flight_log(write_cfclient_session(tmp_path / "s", ref, rows=slice(0, 1300)))
    config = CONFIGURATIONS["firmware-2023.11"]
    scores = []
    for log in (ref, merged):
        result = fly_configuration(config, log, path="direct", duration_ms=12_500, progress=False)
        scores.append(rmse_against_log(result, log))
    assert scores[0] == scores[1]
    # the window is one where the pitch sign matters: against the legacy sign the score would differ
    legacy = Table(ref.path, {**ref.columns, "pitch_deg": ref["pitch_cf_deg"]})
    assert abs(rmse_against_log(result, legacy).pitch_deg - scores[1].pitch_deg) > 0.1
