"""Figures, report.md and report.html of a validation run: the paper's figures (isolated step responses of
x, y, z and yaw, roll and pitch during the y and x steps, motor PWM, the 3-D path) for any flight, plus what
tells overlapping curves apart: residuals (simulation − log) per channel and configuration, a step-metrics
table for the log and each configuration, RMSE per segment and the hover PWM offset in words.

Windows come from the flight's own setpoints (harness.validation.segments.windows): each channel's first
step, from 3 s before it to 10 s after its next change. The HTML page holds the same blocks as report.md
with its images inlined (harness.validation.html).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from harness.cosim.csvtable import Table
from harness.cosim.recorder import FlightResult, read_result
from harness.validation import segments
from harness.validation.html import write_both
from harness.validation.metrics import LATE_FROM_S, RMSE_KEYS, ValidationMetrics
from harness.validation.replay import VEHICLE_SCALE, replay_data
from harness.validation.tables import COLUMNS, TITLES, table_rows

_COLOURS = {
    "paper": "tab:red",
    "firmware-2023.11": "tab:blue",
    "firmware-2026.08": "tab:green",
    "literature": "tab:orange",
    "best": "tab:purple",
    "paper-lag": "tab:brown",
    "paper-lag-no-rotor-inertia": "tab:pink",
    "params": "darkcyan",  # olive was hard to see on white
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
    _finish(plt, fig, ax, path, title, f"{name} ({_UNITS[name]})")


_SIGN_NOTE = {
    "roll": "roll right-handed, + right side down",
    "pitch": "pitch right-handed, + nose down",
}


def _finish(plt, fig, ax, path: Path, title: str, ylabel: str) -> None:
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _legend_outside(ax) -> None:
    """The legend right of the axes, never over the data."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _residual_plot(plt, log: Table, results: dict[str, FlightResult], name: str, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(9, 3.2))
    log_ms = np.rint(log["t_s"] * 1000.0).astype(np.int64)
    for cfg, res in results.items():
        sim_ms = np.rint(res["t_s"] * 1000.0).astype(np.int64)
        _, i_sim, i_log = np.intersect1d(sim_ms, log_ms, assume_unique=True, return_indices=True)
        err = _sim_signal(res, name)[i_sim] - _log_signal(log, name)[i_log]
        if name == "yaw":
            err = (err + 180.0) % 360.0 - 180.0
        scale = 100.0 if _UNITS[name] == "m" else 1.0
        ax.plot(log["t_s"][i_log], scale * err, lw=0.6, color=_COLOURS.get(cfg), label=f"{cfg}")
    unit = "cm" if _UNITS[name] == "m" else "deg"
    _finish(plt, fig, ax, path, f"{name} residual, simulation − log, whole flight", f"{name} error ({unit})")


def make_figures(
    results: dict[str, FlightResult], log: Table, out_dir: Path, flight_name: str = "the flight"
) -> list[tuple[str, str]]:
    """Write the figures; return (file name, caption) pairs in report order."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    figures = []
    windows = segments.windows(log)
    for name, window in windows.items():
        fname = f"step_{name}.png"
        title = f"{name} step response ({window[0]:g}-{window[1]:g} s)"
        _window_plot(plt, log, results, name, window, title, out_dir / fname)
        figures.append((fname, title))
    for name, step in (("roll", "y"), ("pitch", "x")):
        if step not in windows:
            continue
        window = windows[step]
        fname = f"{name}_during_{step}_step.png"
        title = f"{name} during the {step} step ({window[0]:g}-{window[1]:g} s; {_SIGN_NOTE[name]})"
        _window_plot(plt, log, results, name, window, title, out_dir / fname)
        figures.append((fname, title))
    for name in ("x", "y", "z", "roll", "pitch", "yaw"):
        fname = f"residual_{name}.png"
        _residual_plot(plt, log, results, name, out_dir / fname)
        figures.append((fname, f"{name} residual (simulation − log) per configuration"))

    fig, ax = plt.subplots(figsize=(9, 3.6))
    if "m1_pwm" in log:
        ax.plot(log["t_s"], log["m1_pwm"], color="k", lw=0.6, label="flight log")
    for cfg, res in results.items():
        ax.plot(res["t_s"], res["m1"], lw=0.6, color=_COLOURS.get(cfg), alpha=0.8, label=f"sim: {cfg}")
    caption = "motor 1 PWM over the whole flight" + ("" if "m1_pwm" in log else " (the log has no PWM)")
    _finish(plt, fig, ax, out_dir / "m1_pwm.png", caption, "motor 1 PWM (counts)")
    figures.append(("m1_pwm.png", caption))

    fig = plt.figure(figsize=(6.5, 6.2))
    ax = fig.add_subplot(projection="3d")
    ax.plot(log["x_m"], log["y_m"], log["z_m"], color="k", lw=0.8, label="flight log")
    for cfg, res in results.items():
        ax.plot(res["x"], res["y"], res["z"], lw=0.7, color=_COLOURS.get(cfg), alpha=0.8, label=f"sim: {cfg}")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(f"path of {flight_name}")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.02), ncol=3, frameon=False)
    fig.tight_layout()
    fig.savefig(out_dir / "path_3d.png", dpi=110)
    plt.close(fig)
    figures.append(("path_3d.png", f"3-D overview of the path of {flight_name}"))
    return figures


def _rmse_table(metrics: ValidationMetrics, late: bool) -> tuple:
    rows, notes = table_rows(metrics, late)
    rows = [r if not r[1].endswith("(see below)") else [r[0], r[1], *[""] * (len(TITLES) - 2)] for r in rows]
    return ("table", TITLES, rows), notes


def _step_cell(step: dict | None) -> str:
    if step is None:
        return ""
    parts = []
    overshoot = step.get("overshoot_pct")
    for key, unit in (("rise_s", "s"), ("overshoot_pct", "%"), ("peak_s", "s"), ("settling_s", "s")):
        v = step[key]
        if key == "peak_s" and (overshoot is None or not overshoot > 0.0):
            parts.append("no peak")  # the largest value is then the window's end, not a peak
        else:
            parts.append("–" if v is None or v != v else f"{fixed(v)} {unit}")
    return " / ".join(parts)


def fixed(value: float, digits: int = 2) -> str:
    """A number to `digits` decimals, never "-0.00"."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def _step_blocks(metrics: ValidationMetrics) -> list[tuple]:
    names = [n for n, e in metrics.configurations.items() if e.rmse is not None]
    header = ["step", "log", *names]
    rows = []
    for k, step in enumerate(metrics.log_steps):
        unit = "deg" if step["channel"] == "yaw" else "m"
        label = (
            f"{step['channel']} {fixed(step['start'])} → {fixed(step['target'])} {unit} at {step['t0_s']:g} s"
        )
        cells = [_step_cell(step)]
        for n in names:
            sim_steps = metrics.configurations[n].steps
            cells.append(_step_cell(sim_steps[k] if k < len(sim_steps) else None))
        rows.append([label, *cells])
    text = (
        "Each cell: rise time 10–90 %, overshoot, time to peak, 2 % settling time, measured from the "
        "setpoint change to the next change (– : not reached within it; no peak: no overshoot)."
    )
    return [("h2", "Step metrics, log and configurations"), ("p", text), ("table", header, rows)]


def _segment_blocks(metrics: ValidationMetrics) -> list[tuple]:
    blocks: list[tuple] = [("h2", "RMSE per segment (cm, deg)")]
    blocks.append(("p", "Segments run from one setpoint change to the next; the first is the opening hover."))
    keys = RMSE_KEYS[:6]
    header = ["segment", *[c.title for c in COLUMNS if c.key in keys]]
    for name, entry in metrics.configurations.items():
        if not entry.segments:
            continue
        rows = [[seg["label"], *[f"{seg['rmse'][k]:.3f}" for k in keys]] for seg in entry.segments]
        blocks += [("h3", name), ("table", header, rows)]
    return blocks


def pwm_offset_text(metrics: ValidationMetrics) -> str:
    """The hover PWM of log and simulation, motor by motor, in words computed from the data."""
    if not metrics.log_hover_pwm:
        return "The log has no motor PWM: the PWM columns are not scored."
    logged = metrics.log_hover_pwm
    parts = [
        f"In the hovers (at least {segments.HOVER_AFTER_S:g} s after a setpoint change) the logged motors "
        f"average m1..m4 = {', '.join(f'{v:.0f}' for v in logged)} counts."
    ]
    for name, entry in metrics.configurations.items():
        if not entry.hover_pwm:
            continue
        diff = [s - lg for s, lg in zip(entry.hover_pwm, logged, strict=True)]
        mean_pct = 100.0 * sum(diff) / sum(logged)
        direction = "below" if mean_pct < 0 else "above"
        parts.append(
            f"**{name}** averages {', '.join(f'{v:.0f}' for v in entry.hover_pwm)} "
            f"({', '.join(f'{d:+.0f}' for d in diff)}; {abs(mean_pct):.1f} % {direction} the log on average)."
        )
    parts.append(
        "A mean below the log's means the model needs fewer counts to carry the weight: its PWM-to-thrust "
        "map at its battery voltage gives more thrust per count than the real vehicle did (a heavier "
        "vehicle, weaker motors or propellers, or a lower battery voltage than the model's would all do "
        "that); above the log, the reverse."
    )
    pair = 0.5 * (logged[0] + logged[2]) - 0.5 * (logged[1] + logged[3])
    sim_pairs = [
        0.5 * (e.hover_pwm[0] + e.hover_pwm[2]) - 0.5 * (e.hover_pwm[1] + e.hover_pwm[3])
        for e in metrics.configurations.values()
        if e.hover_pwm
    ]
    largest = max((abs(v) for v in sim_pairs), default=0.0)
    need = (
        "none of it (their rotors' drag torques balance at equal commands)"
        if round(largest) == 0
        else f"at most {largest:.0f} counts of it"
    )
    parts.append(
        f"The logged vehicle runs the m1/m3 pair {pair:+.0f} counts against the m2/m4 pair; the two "
        "diagonal pairs spin in opposite directions, so this difference is the yaw-torque trim the real "
        f"vehicle needs (its rotors' drag torques do not balance at equal commands). The simulated vehicles "
        f"need {need}, so the motor 1 figure shows the model offset from the log by that trim as well as by "
        "the mean."
    )
    return " ".join(parts)


_KEY_FIGURES = ("step_", "roll_during", "pitch_during", "path_3d")


def report_blocks(
    metrics: ValidationMetrics, figures: list[tuple[str, str]], replay: dict | None = None
) -> list[tuple]:
    """The report: what was flown and the RMSE, then the figures a reader looks at first (steps, path),
    then the details (every table, the residual and PWM figures, the reader's notes)."""
    flight = metrics.flight
    name = flight.get("name", metrics.log)
    title = (
        f"Validation: the paper's {flight.get('simulated_s', 230):g} s flight"
        if metrics.paper_flight
        else f"Validation: flight `{name}`"
    )
    path = "both FMUs through the fmpy master" if metrics.path == "fmu" else "in-process models (no FMI)"
    summary = [
        f"flight `{name}` ({flight.get('format', 'project')} format): {flight.get('source', '')}; logged "
        f"{flight.get('log_duration_s', 0):.2f} s, simulated {flight.get('simulated_s', 0):.2f} s",
        f"{metrics.start_description}",
        f"path: {path}",
    ]
    if metrics.interrupted:
        summary.append("**interrupted**: only the configurations that finished are scored")
    blocks: list[tuple] = [
        ("h1", title),
        ("list", summary),
        ("h2", "RMSE over the whole flight (cm, deg, PWM)"),
    ]
    table, notes = _rmse_table(metrics, late=False)
    blocks.append(table)
    blocks += [("p", f"**{n}** did not finish: {m}.") for n, m in notes]
    key = [f for f in figures if f[0].startswith(_KEY_FIGURES)]
    rest = [f for f in figures if f not in key]
    blocks.append(("h2", "Step responses and path"))
    for fname, caption in key:
        blocks += [("h3", caption), ("img", fname, caption)]
    if replay is not None:
        caption = (
            f"3-D replay of {name}: the logged flight and each configuration, vehicles drawn "
            f"{VEHICLE_SCALE:g} times their size, the setpoint as a ring; drag to turn the view"
        )
        blocks += [("h3", "3-D replay"), ("replay", replay, caption)]

    blocks.append(("h2", "Details"))
    facts = [
        f"files: {', '.join(flight.get('files', []))}; {flight.get('samples', 0)} samples "
        f"({metrics.samples})",
        f"signals present: {', '.join(flight.get('signals', []))}",
        "logged setpoints zero-order held; RMSE against the logged pose (pitch right-handed, yaw error "
        "wrapped to ±180°) and the logged motor PWM where the log has it",
        *[f"reader note: {n}" for n in flight.get("reader_notes", [])],
        f"wall time of the whole run: {metrics.wall_s_total:.1f} s",
    ]
    blocks.append(("list", facts))
    if any(e.rmse_late is not None for e in metrics.configurations.values()):
        table, _ = _rmse_table(metrics, late=True)
        blocks += [("h2", f"RMSE from {LATE_FROM_S:g} s on (after the start transient)"), table]
    blocks.append(("h2", "Configurations"))
    items = []
    for cname, entry in metrics.configurations.items():
        plant = ", ".join(parameter_text(k, v) for k, v in entry.plant.items())
        items.append(
            f"**{cname}**: {entry.description}. Controller release `{entry.release}`; plant parameters that "
            f"differ from the FMU's defaults: {plant}."
        )
    blocks.append(("list", items))
    extras = sorted({k for e in metrics.configurations.values() for k in e.extra})
    if extras:
        rows = [
            [n, *(f"{e.extra[k]:.4g}" if k in e.extra else "" for k in extras)]
            for n, e in metrics.configurations.items()
        ]
        blocks += [
            ("h2", "Other logged signals (RMSE: V, deg/s, m/s)"),
            ("p", "Scored because the log has them: battery voltage, gyro body rates, estimated velocity."),
            ("table", ["configuration", *extras], rows),
        ]
    blocks += _step_blocks(metrics)
    blocks += [("h2", "Motor PWM in hover"), ("p", pwm_offset_text(metrics))]
    blocks += _segment_blocks(metrics)
    blocks.append(("h2", "More figures"))
    for fname, caption in rest:
        blocks += [("h3", caption), ("img", fname, caption)]
    return blocks


def parameter_text(name: str, value: object) -> str:
    """`name = value unit` with at most 6 significant digits; angles also in degrees."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"{name} = {value}"
    try:
        from crazyflie_plant.params import PARAM_UNITS
    except ImportError:
        PARAM_UNITS = {}
    unit = PARAM_UNITS.get(name, "")
    text = f"{name} = {value:.6g}" + (f" {unit}" if unit and unit != "1" else "")
    if unit == "rad":
        import math

        text += f" ({math.degrees(value):.2f}°)"
    return text


def write_report(metrics: ValidationMetrics, csvs: dict[str, Path], log: Table, out_dir: Path) -> Path:
    """Figures plus report.md and report.html in out_dir; returns report.md's path."""
    out_dir = Path(out_dir)
    results = {n: read_result(p) for n, p in csvs.items() if Path(p).exists()}
    figures = make_figures(results, log, out_dir, metrics.flight.get("name", metrics.log))
    blocks = report_blocks(metrics, figures, replay_data(results, log, _COLOURS))
    md, _ = write_both(blocks, out_dir, blocks[0][1])
    return md


def write_summary(flights: list[ValidationMetrics], out_dir: Path) -> Path:
    """One report across several flights: each flight's RMSE table, then the RMSE pooled over all flights
    (every sample of every flight weighs the same)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    blocks: list[tuple] = [("h1", f"Validation across {len(flights)} flights")]
    pooled: dict[str, dict[str, list[float]]] = {}
    for m in flights:
        name = m.flight.get("name", m.log)
        blocks += [
            ("h2", f"{name}"),
            ("p", f"{m.start_description}; full report: `{m.subdir}/report.md` (and report.html)."),
            _rmse_table(m, late=False)[0],
        ]
        n = m.flight.get("samples", 1)
        for cname, entry in m.configurations.items():
            if entry.rmse is None:
                continue
            acc = pooled.setdefault(cname, {k: [0.0, 0.0] for k in RMSE_KEYS})
            for k, v in entry.rmse.as_dict().items():
                if v == v:
                    acc[k][0] += n * v * v
                    acc[k][1] += n
    rows = []
    for cname, acc in pooled.items():
        cells = []
        for col in COLUMNS:
            if col.key in acc and acc[col.key][1]:
                cells.append(format((acc[col.key][0] / acc[col.key][1]) ** 0.5, col.spec))
            else:
                cells.append("")
        rows.append([cname, *cells])
    blocks += [("h2", "RMSE across all flights (pooled over their samples)"), ("table", TITLES, rows)]
    md, _ = write_both(blocks, out_dir, blocks[0][1])
    return md
