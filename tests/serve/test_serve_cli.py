"""`cfsim serve` on the command line, its recordings, and the notes for what the twin does not model."""

from __future__ import annotations

import struct

import pytest
from conftest import TEST_PORT, RawClient

from harness.cli import main
from harness.cosim.recorder import DEFAULT_RECORD, read_result
from harness.serve import Server


def test_record_writes_cfsim_run_csv_and_the_commands_received(tmp_path):
    server = Server(1, port=TEST_PORT, record_dir=tmp_path).start()
    client = RawClient(server)
    try:
        for _ in range(100):  # 2 s of a 50 Hz position stream to (0, 0, 0.5)
            client.send(7, 0, struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 0.0))
            server.step(20)
    finally:
        client.close()
        server.close()
    result = read_result(tmp_path / "vehicle0.csv")
    assert result.ok and set(DEFAULT_RECORD) <= set(result.columns)
    assert result.units["z"] == "m" and result.meta["path"] == "serve" and result.meta["release"] == "2026.08"
    t = result["t_s"]
    assert t[0] == 0.0 and t[1] - t[0] == pytest.approx(0.01)  # cfsim run's 10 ms samples, from power-on
    assert result["z"][-1] > 0.3  # it took off
    assert (result["sp_active"][-1], result["x_sp"][-1], result["z_sp"][-1]) == (1.0, 0.0, 0.5)
    assert result["sp_active"][0] == 0.0  # the null setpoint before the first packet
    lines = (tmp_path / "vehicle0_commands.csv").read_text().splitlines()
    assert lines[0] == "t_s,port,channel,data_hex" and len(lines) == 101
    first = lines[1].split(",")
    assert (first[1], first[2]) == ("7", "0") and float(first[0]) == pytest.approx(1.0)  # after the 1 s boot
    assert bytes.fromhex(first[3]) == struct.pack("<Bffff", 7, 0.0, 0.0, 0.5, 0.0)


def test_cli_serves_for_a_duration_and_records(tmp_path, capsys):
    status = main(["serve", "--port", str(TEST_PORT), "--duration", "0.3", "--speed", "4", "--record",
                   str(tmp_path), "--start", "1,2,0,90", "--quiet"])  # fmt: skip
    assert status == 0
    result = read_result(tmp_path / "vehicle0.csv")
    assert (result["x"][0], result["y"][0]) == (1.0, 2.0)
    assert result["yaw"][0] == pytest.approx(1.5707963, abs=1e-6)
    assert result["t_s"][-1] == pytest.approx(1.29)  # ticks 0 .. 1299 ms: the 1 s boot and 0.3 s served


@pytest.mark.parametrize(
    "args, message",
    [
        (["--count", "11"], "--count must be 1..10"),
        (["--speed", "0"], "--speed must be a positive number"),
        (["--start", "1,2"], "--start '1,2' must be"),
        (["--start", "0,0,-1"], "below the floor"),
        (["--release", "seed-simulink"], "not a firmware"),
        (["--release", "1999.01"], "unknown release"),
        (["--controller-param", "posCtlPid.nope=1"], "unknown controller parameter"),
        (["--preset", "nope", "--count", "5"], "unknown plant preset 'nope'"),
        (["--controller-param", "stabilizer.controller=3"], "INDI"),
        (["--controller-param", "stabilizer.controller=2.5"], "must be an integer"),
    ],
)
def test_cli_bad_arguments_are_named(args, message, capsys):
    assert main(["serve", "--port", str(TEST_PORT), "--duration", "0.01", *args]) == 2
    assert message in capsys.readouterr().err


def test_a_port_in_use_is_a_clear_error(capsys):
    with Server(1, port=TEST_PORT):
        assert main(["serve", "--port", str(TEST_PORT), "--duration", "0.01"]) == 2
    assert f"cannot listen on udp://127.0.0.1:{TEST_PORT}" in capsys.readouterr().err


def test_not_modelled_parameters_and_localization_are_accepted_with_a_note(stepped):
    server, client = stepped
    client.ask(6, 0, struct.pack("<fff", 0.1, 0.2, 0.3))  # an external position
    console = "\n".join(server.endpoints[0].console.lines)
    assert "localization packets accepted" in console


def test_cli_shares_vehicles_over_worker_processes(tmp_path):
    status = main(["serve", "--count", "3", "--workers", "2", "--port", str(TEST_PORT), "--duration", "0.2",
                   "--speed", "4", "--record", str(tmp_path), "--quiet"])  # fmt: skip
    assert status == 0
    starts = [read_result(tmp_path / f"vehicle{i}.csv")["y"][0] for i in range(3)]
    assert starts == [0.0, 0.5, 1.0]  # numbered and placed as one process would
    assert [read_result(tmp_path / f"vehicle{i}.csv").meta["uri"] for i in range(3)] == [
        f"udp://127.0.0.1:{TEST_PORT + i}" for i in range(3)
    ]


def test_a_vehicle_boots_on_the_chosen_controller():
    from harness.serve.vehicle import Vehicle

    vehicle = Vehicle(controller_params={"stabilizer.controller": 2})
    vehicle.controller.tick()
    assert vehicle.controller.controller == 2 and vehicle.controller._active == 2
