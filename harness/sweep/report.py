"""`cfsim sweep report DIR`: a sweep's results as PNGs and one self-contained HTML page.

- A 2-D grid: a heat map of the chosen metric per scenario, cells of flights that did not complete marked
  (x diverged, E an FMU or harness error) and left uncoloured.
- Anything else (Monte Carlo, points, 1-D grids): histograms of the chosen metric and of the envelope metrics.
- Always: the status counts and fraction completed per scenario, and the worst cases (the flights that did
  not complete first, then the highest values of the metric) with the parameter values that produced them.

Higher is worse for every metric of harness.validation.flightmetrics (times, overshoot, tilt, speed,
saturation, energy, RMSE), so "worst" means largest. The PNGs are embedded in the page as base64, so the
page stands alone.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

from harness.names import did_you_mean
from harness.sweep.store import SweepStore

DEFAULT_METRICS = ("settling_s", "max_tilt_deg", "overshoot_pct", "energy_j")
HISTOGRAM_METRICS = ("max_tilt_deg", "max_speed_m_s", "saturation_s", "energy_j")
FAILED_MARK = {"diverged": "x", "fmu-error": "E", "error": "E"}


def _metric_choice(table, metric: str | None, non_metrics: set[str]) -> str:
    numeric = [c for c in table.columns if c not in non_metrics and table[c].dtype.kind in "fi"]
    if metric is not None:
        if metric not in numeric:
            hint = did_you_mean(metric, numeric) or f"; choose from {', '.join(numeric)}"
            raise ValueError(f"no metric '{metric}' in the sweep's table{hint}")
        return metric
    for name in DEFAULT_METRICS:
        if name in numeric and table[name].notna().any():
            return name
    return numeric[0]


def _heat_maps(table, manifest: dict[str, Any], metric: str, out: Path) -> list[Path]:
    import matplotlib.pyplot as plt
    import numpy as np

    (ny, y_values), (nx, x_values) = list(manifest["grid"].items())
    paths = []
    for scenario in manifest["scenarios"]:
        rows = table[table["scenario"] == scenario]
        grid = np.full((len(y_values), len(x_values)), np.nan)
        fig, ax = plt.subplots(
            figsize=(max(4.5, 1.5 + 0.75 * len(x_values)), max(3.5, 1.2 + 0.6 * len(y_values)))
        )
        for _, row in rows.iterrows():
            i, j = y_values.index(row[ny]), x_values.index(row[nx])
            if row["status"] == "completed":
                grid[i, j] = row[metric]
        image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", cmap="viridis", aspect="auto")
        for _, row in rows.iterrows():
            i, j = y_values.index(row[ny]), x_values.index(row[nx])
            mark = FAILED_MARK.get(row["status"])
            if mark:
                ax.text(j, i, mark, ha="center", va="center", color="crimson", fontsize=14, fontweight="bold")
            elif math.isnan(grid[i, j]):
                ax.text(j, i, "n/a", ha="center", va="center", color="grey", fontsize=7)
        ax.set_xticks(range(len(x_values)), [_label(v) for v in x_values], rotation=45)
        ax.set_yticks(range(len(y_values)), [_label(v) for v in y_values])
        ax.set_xlabel(nx)
        ax.set_ylabel(ny)
        ax.set_title(f"{metric} ({scenario}); x: diverged, E: error", fontsize=9)
        fig.colorbar(image, ax=ax, label=metric)
        fig.tight_layout()
        path = out / f"heatmap_{_slug(metric)}_{_slug(scenario)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _histograms(table, manifest: dict[str, Any], metric: str, out: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    names = [metric, *[m for m in HISTOGRAM_METRICS if m != metric and m in table.columns]]
    done = table[table["status"] == "completed"]
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 2.8), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        for scenario in manifest["scenarios"]:
            values = done.loc[done["scenario"] == scenario, name].dropna()
            if len(values):
                ax.hist(values, bins=min(30, max(5, len(values) // 4)), alpha=0.6, label=scenario)
        ax.set_xlabel(name)
        ax.set_ylabel("flights")
    labelled = [ax for ax in axes[0] if ax.get_legend_handles_labels()[0]]
    if len(manifest["scenarios"]) > 1 and labelled:
        labelled[0].legend(fontsize=7)
    fig.suptitle(f"completed flights ({len(done)} of {len(table)})", fontsize=9)
    fig.tight_layout()
    path = out / f"histograms_{_slug(metric)}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def _label(value: Any) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


def _base64(path: Path) -> str:
    return base64.b64encode(path.read_bytes()).decode()


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text)


def status_table(table, scenarios: list[str]) -> list[dict[str, Any]]:
    out = []
    for scenario in scenarios:
        rows = table[table["scenario"] == scenario]
        counts = rows["status"].value_counts().to_dict()
        n = len(rows)
        out.append(
            {
                "scenario": scenario,
                "flights": n,
                **{s: counts.get(s, 0) for s in ("completed", "diverged", "fmu-error", "error")},
                "fraction completed": f"{counts.get('completed', 0) / n:.3f}" if n else "-",
            }
        )
    return out


def worst_cases(table, metric: str, varied: list[str], top: int) -> list[dict[str, Any]]:
    """Flights that did not complete (earliest divergence first), then the largest values of the metric."""
    failed = table[table["status"] != "completed"].sort_values("t_end_s", kind="stable")
    done = table[table["status"] == "completed"].sort_values(metric, ascending=False, kind="stable")
    rows = []
    for _, row in [*failed.iterrows(), *done.iterrows()][:top]:
        entry = {"flight": int(row["index"]), "scenario": row["scenario"], "status": row["status"]}
        entry.update({name: row[name] for name in varied if name in row})
        entry[metric] = row[metric]
        entry["message"] = row["message"]
        rows.append(entry)
    return rows


def _html_table(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return "<p>none</p>"

    def cell(v: Any) -> str:
        if isinstance(v, float):
            return "-" if math.isnan(v) else f"{v:.6g}"
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(str(k))}</th>" for k in rows[0])
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r.values()) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_report(out_dir: str | Path, metric: str | None = None, top: int = 10) -> Path:
    """Draw DIR's results into DIR/report/ (PNGs and index.html); return the page's path."""
    import matplotlib

    matplotlib.use("Agg")
    store = SweepStore(out_dir)
    manifest = store.manifest()
    table = store.results()
    if not len(table):
        raise ValueError(f"{out_dir}: no flights finished yet, nothing to report")
    varied = manifest["varied"]
    metric = _metric_choice(table, metric, {"index", "t_end_s", "diverged_at_s", "wall_s", *varied})
    out = Path(out_dir) / "report"
    out.mkdir(exist_ok=True)
    grid2d = manifest["design"] == "grid" and len(manifest["grid"]) == 2
    pictures = (
        _heat_maps(table, manifest, metric, out) if grid2d else _histograms(table, manifest, metric, out)
    )
    images = "".join(
        f'<figure><img alt="{p.name}" src="data:image/png;base64,{_base64(p)}">'
        f"<figcaption>{p.name}</figcaption></figure>"
        for p in pictures
    )
    title = f"Sweep {html.escape(manifest['spec_file'])}: {len(table)} of {len(manifest['flights'])} flights"
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;margin:2em}} table{{border-collapse:collapse;font-size:90%}}
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}} img{{max-width:100%}}</style></head>
<body><h1>{title}</h1>
<p>Design: {html.escape(manifest["design"])}; varied: {html.escape(", ".join(varied) or "nothing")};
metric: <b>{html.escape(metric)}</b> (definitions: harness/validation/flightmetrics.py).
Metrics come from the flight's recorded samples (every 10 ms unless the spec says otherwise): a
diverged flight's max_tilt_deg is the largest tilt of its last recorded sample and those before, so it
can stay below the 90° its message names, which the master saw at a 1 ms tick between two samples.</p>
{images}
<h2>Status</h2>{_html_table(status_table(table, manifest["scenarios"]))}
<h2>Worst cases by {html.escape(metric)}</h2>{_html_table(worst_cases(table, metric, varied, top))}
</body></html>
"""
    path = out / "index.html"
    path.write_text(page)
    return path
