"""Figures and report.md of the validation run, mirroring the paper's: isolated step responses of x, y, z and
yaw, roll and pitch during the y and x steps, motor 1 PWM over the whole flight, and a 3-D view of the path.

Windows (s) follow the flight's schedule (harness/data/README.md): the x step at 10 s, y at 30 s, z at 50 s,
yaw at 150 s, each shown from 3 s before the step to 10 s after its return to hover.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult, read_result
from harness.validation.metrics import ValidationMetrics
from harness.validation.tables import render

STEP_WINDOWS = {"x": (7.0, 30.0), "y": (27.0, 50.0), "z": (47.0, 70.0), "yaw": (147.0, 170.0)}
_COLOURS = {
    "paper": "tab:red",
    "firmware-2023.11": "tab:blue",
    "firmware-2026.08": "tab:green",
    "best": "tab:purple",
}
_UNITS = {"x": "m", "y": "m", "z": "m", "yaw": "deg", "roll": "deg", "pitch": "deg"}


def _sim_signal(result: FlightResult, name: str) -> np.ndarray:
    values = result[name]
    return np.degrees(values) if name in ("roll", "pitch", "yaw", "yaw_sp") else values


def _log_signal(log: Table, name: str) -> np.ndarray:
    return log[f"{name}_deg"] if name in ("roll", "pitch", "yaw") else log[f"{name}_m"]


def _setpoint(log: Table, name: str) -> np.ndarray | None:
    column = {"x": "x_sp_m", "y": "y_sp_m", "z": "z_sp_m", "yaw": "yaw_sp_deg"}.get(name)
    return log[column] if column else None


def _window_plot(
    plt, log: Table, results: dict[str, FlightResult], name: str, window, title: str, path: Path
):
    fig, ax = plt.subplots(figsize=(8, 3.6))
    t_log = log["t_s"]
    mask = (t_log >= window[0]) & (t_log <= window[1])
    sp = _setpoint(log, name)
    if sp is not None:
        ax.step(t_log[mask], sp[mask], where="post", color="k", lw=1.0, ls="--", label="setpoint")
    ax.plot(t_log[mask], _log_signal(log, name)[mask], color="k", lw=1.6, label="flight log")
    for cfg, res in results.items():
        t = res["t_s"]
        m = (t >= window[0]) & (t <= window[1])
        ax.plot(t[m], _sim_signal(res, name)[m], lw=1.1, color=_COLOURS.get(cfg), label=f"sim: {cfg}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{name} ({_UNITS[name]})")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def make_figures(results: dict[str, FlightResult], log: Table, out_dir: Path) -> list[tuple[str, str]]:
    """Write the figures; return (file name, caption) pairs in report order."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    figures = []
    for name, window in STEP_WINDOWS.items():
        fname = f"step_{name}.png"
        title = f"{name} step response ({window[0]:g}-{window[1]:g} s)"
        _window_plot(plt, log, results, name, window, title, out_dir / fname)
        figures.append((fname, title))
    for name, step in (("roll", "y"), ("pitch", "x")):
        window = STEP_WINDOWS[step]
        fname = f"{name}_during_{step}_step.png"
        title = (
            f"{name} during the {step} step ({window[0]:g}-{window[1]:g} s; pitch right-handed, + nose down)"
        )
        _window_plot(plt, log, results, name, window, title, out_dir / fname)
        figures.append((fname, title))

    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(log["t_s"], log["m1_pwm"], color="k", lw=0.6, label="flight log")
    for cfg, res in results.items():
        ax.plot(res["t_s"], res["m1"], lw=0.6, color=_COLOURS.get(cfg), alpha=0.8, label=f"sim: {cfg}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("motor 1 PWM (counts)")
    ax.set_title("motor 1 PWM over the whole flight")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_dir / "m1_pwm.png", dpi=110)
    plt.close(fig)
    figures.append(("m1_pwm.png", "motor 1 PWM over the whole flight"))

    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(log["x_m"], log["y_m"], log["z_m"], color="k", lw=0.8, label="flight log")
    for cfg, res in results.items():
        ax.plot(res["x"], res["y"], res["z"], lw=0.7, color=_COLOURS.get(cfg), alpha=0.8, label=f"sim: {cfg}")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("path of the 230 s flight")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_dir / "path_3d.png", dpi=110)
    plt.close(fig)
    figures.append(("path_3d.png", "3-D overview of the path"))
    return figures


def write_report(metrics: ValidationMetrics, csvs: dict[str, Path], log: Table, out_dir: Path) -> Path:
    """Figures plus report.md in out_dir."""
    out_dir = Path(out_dir)
    results = {n: read_result(p) for n, p in csvs.items() if Path(p).exists()}
    figures = make_figures(results, log, out_dir)
    lines = [
        "# Validation: the paper's 230 s flight",
        "",
        f"Flight log: `{metrics.log}` (lukejrichardson/CrazyflieSimulation, see harness/data/README.md). "
        "Logged setpoints at 100 Hz, zero-order held; start at (0, 0, 0.5) m, level and at rest, controller "
        "as it boots; "
        f"samples {metrics.samples}; RMSE against the logged pose (pitch right-handed, yaw error wrapped to "
        "±180°) and the logged motor PWM. Path: "
        f"{'both FMUs through the fmpy master' if metrics.path == 'fmu' else 'in-process models (no FMI)'}.",
        "",
        "## RMSE (cm, deg, PWM counts)",
        "",
        render(metrics, markdown=True),
        "",
        f"Wall time of the whole run: {metrics.wall_s_total:.1f} s.",
        "",
        "## Configurations",
        "",
    ]
    for name, entry in metrics.configurations.items():
        plant = ", ".join(f"{k} = {v}" for k, v in entry.plant.items())
        lines.append(
            f"- **{name}**: {entry.description}. Controller release `{entry.release}`; "
            f"plant parameters that differ from the FMU's defaults: {plant}."
        )
    lines += ["", "## Figures", ""]
    for fname, caption in figures:
        lines += [f"### {caption}", "", f"![{caption}]({fname})", ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines))
    return path
