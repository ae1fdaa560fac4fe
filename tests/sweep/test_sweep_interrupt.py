"""A sweep survives being stopped: SIGKILL of the parent, Ctrl-C (exit 130), a busy Dask worker killed.

The parent and its workers run in their own session (start_new_session), so the test can end every process
it started by process group once it is done with them.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import REPO, comparable, write_spec

from harness.sweep import run_sweep


def start_sweep(spec: Path, out: Path, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "harness.cli", "sweep", str(spec), "--out", str(out), "--quiet", *extra]
    return subprocess.Popen(
        cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


def wait_for_parts(out: Path, n: int, proc: subprocess.Popen | None = None, timeout: float = 120.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        done = len(list((out / "parts").glob("*.parquet"))) if (out / "parts").is_dir() else 0
        if done >= n:
            return done
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the sweep ended before {n} flights: {proc.stderr.read()}")
        time.sleep(0.01)
    pytest.fail(f"no {n} finished flights within {timeout} s")


def end_group(proc: subprocess.Popen) -> None:
    """End what is left of a process group this test started (orphaned workers finishing a flight)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def test_sigkill_of_the_parent_then_rerun_gives_the_uninterrupted_table(local_run, small_spec, tmp_path):
    _, uninterrupted = local_run
    out = tmp_path / "killed"
    proc = start_sweep(small_spec, out, "--jobs", "1")
    try:
        done = wait_for_parts(out, 1, proc)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        end_group(proc)
    assert done < 4, "the sweep finished before it could be killed; the test proved nothing"
    assert not (out / "results.parquet").exists()
    (out / "parts" / ".deadbeef.123.tmp").write_bytes(b"half a part")  # what a kill mid-write leaves
    resumed = run_sweep(small_spec, out=out, jobs=2, progress=False)
    pd.testing.assert_frame_equal(comparable(resumed), comparable(uninterrupted))
    assert not list((out / "parts").glob(".*.tmp"))


def test_ctrl_c_stops_with_exit_130_and_keeps_what_is_done(small_spec, tmp_path):
    out = tmp_path / "interrupted"
    proc = start_sweep(small_spec, out, "--jobs", "1")
    try:
        wait_for_parts(out, 1, proc)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole foreground group
        _, stderr = proc.communicate(timeout=60)
    finally:
        end_group(proc)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    kept = list((out / "parts").glob("*.parquet"))
    assert 1 <= len(kept) < 4
    for part in kept:
        assert pd.read_parquet(part)["status"].iloc[0] in ("completed", "diverged")


def test_keep_trajectories_stores_each_flights_samples(small_spec, tmp_path, local_run):
    _, table = local_run
    out = tmp_path / "kept"
    run_sweep(small_spec, out=out, jobs=2, keep_trajectories=True, progress=False)
    for fid, t_end in zip(table["flight_id"], table["t_end_s"], strict=True):
        csv = pd.read_csv(out / "trajectories" / f"{fid}.csv")
        # the last 10 ms sample at or before the end (a divergence between samples ends the run there)
        assert t_end - 0.01 < csv["t_s"].iloc[-1] <= t_end
        assert (out / "trajectories" / f"{fid}.json").is_file()


def test_a_killed_dask_worker_has_its_flights_flown_elsewhere_exactly_once(tmp_path):
    from distributed import Client, LocalCluster

    spec = write_spec(tmp_path, duration=2.0, kp="[150.0, 200.0, 250.0, 300.0]")  # 8 flights
    out = tmp_path / "out"
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    result: dict = {}

    def sweep() -> None:
        try:
            result["table"] = run_sweep(spec, out=out, scheduler=cluster.scheduler_address, progress=False)
        except BaseException as exc:  # handed to the test thread below
            result["error"] = exc

    thread = threading.Thread(target=sweep)
    thread.start()
    try:
        done_at_kill = wait_for_parts(out, 2)
        pids = client.run(os.getpid)  # worker address -> pid of the worker process (not its nanny)
        busy = [addr for addr, keys in client.processing().items() if keys]
        assert busy, "no worker was flying when the test looked"
        os.kill(pids[busy[0]], signal.SIGKILL)
        thread.join(timeout=300)
    finally:
        client.close()
        cluster.close()
    assert "error" not in result, result.get("error")
    assert done_at_kill < 8, "the sweep finished before a worker could be killed"
    table = result["table"]
    assert len(table) == 8 and table["flight_id"].is_unique
    assert list(table["index"]) == list(range(8))
    assert set(table["status"]) == {"completed"}
    assert len(list((out / "parts").glob("*.parquet"))) == 8


def test_a_killed_local_worker_breaks_no_flight(tmp_path):
    """The OOM killer or a crash inside an FMU ends a worker process: its flight is flown again, alone."""
    import psutil

    spec = write_spec(tmp_path, duration=2.0, kp="[150.0, 200.0, 250.0]")  # 6 flights
    out = tmp_path / "out"
    result: dict = {}

    def sweep() -> None:
        try:
            result["table"] = run_sweep(spec, out=out, jobs=2, progress=False)
        except BaseException as exc:  # handed to the test thread below
            result["error"] = exc

    thread = threading.Thread(target=sweep)
    thread.start()
    done_at_kill = wait_for_parts(out, 1)
    workers = [
        p for p in psutil.Process().children(recursive=True) if "spawn_main" in " ".join(p.cmdline())
    ]  # the pool's workers (not multiprocessing's resource tracker)
    assert workers, "no worker process found"
    workers[0].kill()
    thread.join(timeout=300)
    assert "error" not in result, result.get("error")
    assert done_at_kill < 6, "the sweep finished before a worker could be killed"
    table = result["table"]
    assert list(table["index"]) == list(range(6)) and table["flight_id"].is_unique
    assert set(table["status"]) == {"completed"}
