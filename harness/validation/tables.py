"""The RMSE table of a validation run, one column list, rendered as aligned text (terminal) or Markdown.

Rows: Table 3 as printed in the paper and as its analysis script printed it (the paper's flight only), then
one row per configuration; a configuration that did not finish shows its status and message instead of
numbers. `late=True` gives the scores from 10 s on (no Table 3 rows: the paper scores the whole flight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from harness.validation.metrics import TABLE3, TABLE3_SCRIPT, ValidationMetrics


@dataclass(frozen=True)
class Column:
    key: str  # an Rmse field, or wall_s
    title: str
    spec: str  # format spec of a configuration's value


COLUMNS: tuple[Column, ...] = (
    Column("x_cm", "x cm", ".4f"),
    Column("y_cm", "y cm", ".4f"),
    Column("z_cm", "z cm", ".4f"),
    Column("roll_deg", "roll °", ".4f"),
    Column("pitch_deg", "pitch °", ".4f"),
    Column("yaw_deg", "yaw °", ".4f"),
    *(Column(f"m{k}_pwm", f"m{k}", ".0f") for k in range(1, 5)),
    Column("wall_s", "wall s", ".1f"),
)
LABEL_WIDTH, CELL_WIDTH = 26, 9


def _cells(values: dict[str, float], spec: str | None = None) -> list[str]:
    out = []
    for col in COLUMNS:
        v = values.get(col.key)
        out.append("" if v is None or math.isnan(v) else format(v, spec or col.spec))
    return out


def table_rows(
    metrics: ValidationMetrics, late: bool = False
) -> tuple[list[list[str]], list[tuple[str, str]]]:
    """The table's rows (label, then one cell per column) and the notes on configurations that failed."""
    rows = []
    if metrics.paper_flight and not late:
        rows = [
            ["Table 3 (paper, printed)", *_cells(TABLE3.pose(), ".2f")],
            ["Table 3 (paper's script)", *_cells(TABLE3_SCRIPT.pose(), "g")],
        ]
    notes = []
    for name, entry in metrics.configurations.items():
        rmse = entry.rmse_late if late else entry.rmse
        if rmse is None:
            status = [f"{entry.status} (see below)", *[""] * (len(COLUMNS) - 2), f"{entry.wall_s:.1f}"]
            rows.append([name, *status])
            notes.append((name, entry.message))
        else:
            rows.append([name, *_cells({**rmse.as_dict(), "wall_s": entry.wall_s})])
    return rows, notes


TITLES = ["configuration", *[c.title for c in COLUMNS]]


def render(metrics: ValidationMetrics, markdown: bool = False, late: bool = False) -> str:
    """The table as Markdown (report.md) or as aligned text (the terminal)."""
    rows, notes = table_rows(metrics, late)
    titles = TITLES
    if markdown:
        lines = ["| " + " | ".join(titles) + " |", "|" + "---|" * len(titles)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        if notes:
            lines += ["", *(f"- **{name}** did not finish: {message}." for name, message in notes)]
        return "\n".join(lines)

    def line(cells: list[str]) -> str:
        return (f"{cells[0]:<{LABEL_WIDTH}}" + "".join(f"{c:>{CELL_WIDTH}}" for c in cells[1:])).rstrip()

    head = line(titles)
    body = []
    for r in rows:
        # a failed configuration's status is wider than a cell: it runs across the row
        body.append(f"{r[0]:<{LABEL_WIDTH}}{r[1]}" if r[1].endswith("(see below)") else line(r))
    body += [f"{name} did not finish: {message}" for name, message in notes]
    return "\n".join([head, "-" * len(head), *body])
