"""A sweep's kept flights as one recording: one entity per flight, the diverged ones under their own branch
with a marker where they stopped, each vehicle's time line ending where its flight ended."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_recording import _read

from harness import cli

pytest.importorskip("rerun")

REPO = Path(__file__).resolve().parents[2]
# roll_kp = 10 without kd rolls the paper-lag plant over within 2 s (tests/sweep/test_sweep_batched.py)
SPEC = """
[flight]
setpoints = "step_y.csv"
duration_s = 2.0

[config]
release = "2023.11"
preset = "paper-lag"

[grid]
"pid_rate.roll_kp" = [10.0, 250.0]
"pid_rate.roll_kd" = [0.0]
"""


@pytest.fixture(scope="module")
def sweep(built_fmus, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("sweep_view")
    shutil.copy(REPO / "examples" / "step_y.csv", folder / "step_y.csv")
    (folder / "spec.toml").write_text(SPEC)
    out = folder / "out"
    argv = ["sweep", str(folder / "spec.toml"), "--out", str(out), "--jobs", "1", "--quiet"]
    assert cli.main([*argv, "--keep-trajectories", "--rrd"]) == 0
    return out


def test_each_flight_is_an_entity_and_the_diverged_one_is_marked(sweep):
    table = pd.read_parquet(sweep / "results.parquet").set_index("index")
    assert list(table["status"]) == ["diverged", "completed"]
    entities = _read(sweep / "sweep.rrd")
    diverged, completed = "/world/sweep/diverged/flight0", "/world/sweep/completed/flight1"
    for entity in (f"{diverged}/body", f"{diverged}/body/rotors", f"{diverged}/trail", f"{completed}/body"):
        assert entity in entities, sorted(entities)
    assert entities[f"{diverged}/end"]["static"] and f"{completed}/end" not in entities
    t_div = np.array(entities[f"{diverged}/body"]["time"])
    t_ok = np.array(entities[f"{completed}/body"]["time"])
    assert t_ok[-1] == pytest.approx(2.0)
    # the diverged flight's samples stop where the sweep says it diverged
    assert t_div[-1] <= table.loc[0, "diverged_at_s"] < t_div[-1] + 0.01
    assert "/plots/attitude/roll/flight0" in entities


def test_cfsim_view_of_the_sweep_directory_makes_the_same_entities(sweep, tmp_path):
    out = tmp_path / "again.rrd"
    assert cli.main(["view", str(sweep), "--out", str(out)]) == 0
    assert sorted(_read(out)) == sorted(_read(sweep / "sweep.rrd"))


def test_rrd_without_kept_trajectories_is_refused_before_flying(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--rrd"]) == 2
    assert "--keep-trajectories" in capsys.readouterr().err and not (tmp_path / "out").exists()
