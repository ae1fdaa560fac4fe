"""`cfsim sweep report DIR`: the pictures exist, the page's images are the PNGs themselves, the tables say
what happened (diverged first among the worst cases), and bad input is an error, not a traceback."""

from __future__ import annotations

import base64
import re

import pytest
from conftest import write_spec

from harness.cli import main
from harness.sweep import run_sweep

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

MONTE_CARLO = """
[flight]
setpoints = "step_y.csv"
duration_s = 1.0

[sample]
method = "random"
n = 3
seed = 5

[sample.params]
mass = { dist = "uniform", low = 0.030, high = 0.034 }
"""


def embedded_images(page: str) -> list[bytes]:
    return [base64.b64decode(b) for b in re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)]


def test_grid_report_draws_a_heat_map_and_lists_the_diverged_flight_first(local_run, capsys):
    out, table = local_run
    assert main(["sweep", "report", str(out), "--metric", "max_tilt_deg"]) == 0
    assert "index.html" in capsys.readouterr().out
    report = out / "report"
    png = report / "heatmap_max_tilt_deg_default.png"
    page = (report / "index.html").read_text()
    images = embedded_images(page)
    assert images == [png.read_bytes()] and images[0].startswith(PNG_SIGNATURE)
    assert "src=" not in re.sub(r'src="data:image/png;base64,[^"]+"', "", page)  # nothing to fetch
    worst = page.split("Worst cases")[1]
    first_row = worst.split("<tr>")[2]
    assert ">diverged<" in first_row and ">10<" in first_row and "attitude past 90 deg" in first_row
    assert "<td>default</td><td>4</td><td>3</td><td>1</td><td>0</td><td>0</td><td>0.750</td>" in page


def test_monte_carlo_report_draws_histograms(tmp_path, built_fmus):
    spec = write_spec(tmp_path / "mc", MONTE_CARLO)
    out = tmp_path / "mc_out"
    run_sweep(spec, out=out, jobs=2, progress=False)
    assert main(["sweep", "report", str(out)]) == 0
    pngs = sorted(p.name for p in (out / "report").glob("*.png"))
    assert len(pngs) == 1 and pngs[0].startswith("histograms_")
    page = (out / "report" / "index.html").read_text()
    assert embedded_images(page) == [(out / "report" / pngs[0]).read_bytes()]
    assert "<td>default</td><td>3</td><td>3</td>" in page


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "report"], "needs the sweep's output directory"),
        (["sweep", "report", "no_such_dir"], "not a sweep directory"),
        (["sweep", "spec.toml"], "needs --out DIR"),
    ],
)
def test_cli_errors_exit_2_with_a_message(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_unknown_metric_names_the_nearest(local_run, capsys):
    out, _ = local_run
    assert main(["sweep", "report", str(out), "--metric", "max_tilt"]) == 2
    assert "did you mean 'max_tilt_deg'?" in capsys.readouterr().err


def test_cli_sweep_resumes_and_exits_0_although_a_flight_diverged(local_run, small_spec, tmp_path, capsys):
    import shutil

    out, _ = local_run
    shutil.copytree(out, tmp_path / "out")
    assert main(["sweep", str(small_spec), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "4 flights in" in printed and "(3 completed, 1 diverged)" in printed
