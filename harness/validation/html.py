"""A report as a list of blocks, rendered once as Markdown (report.md beside its PNGs) and once as one
self-contained HTML page (every image inlined as a base64 data URI, no external file, opens offline).

Blocks: ("h1" | "h2" | "h3", text), ("p", text), ("list", [items]), ("table", header, rows),
("img", file name in the report's directory, caption), ("replay", data, caption): the 3-D replay of
harness.validation.replay, a canvas with play and scrub drawn by the page's own inlined script (no external
resource; report.md points to report.html for it). Text may hold `code` spans and **bold**.
"""

from __future__ import annotations

import base64
import html
import json
import re
from pathlib import Path

from harness.files import write_atomically

Block = tuple


def to_markdown(blocks: list[Block]) -> str:
    lines: list[str] = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2", "h3"):
            lines += ["#" * int(kind[1]) + " " + block[1], ""]
        elif kind == "p":
            lines += [block[1], ""]
        elif kind == "list":
            lines += [f"- {item}" for item in block[1]] + [""]
        elif kind == "table":
            header, rows = block[1], block[2]
            lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            lines += ["| " + " | ".join(r) + " |" for r in rows] + [""]
        elif kind == "img":
            lines += [f"![{block[2]}]({block[1]})", ""]
        elif kind == "replay":
            lines += [f"{block[2]}: open report.html for the replay (play, scrub, drag to turn).", ""]
    return "\n".join(lines)


def _inline(text: str) -> str:
    out = html.escape(text, quote=False)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", out)


def to_html(blocks: list[Block], directory: Path, title: str) -> str:
    body: list[str] = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2", "h3"):
            body.append(f"<{kind}>{_inline(block[1])}</{kind}>")
        elif kind == "p":
            body.append(f"<p>{_inline(block[1])}</p>")
        elif kind == "list":
            body.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in block[1]) + "</ul>")
        elif kind == "table":
            head = "".join(f"<th>{_inline(h)}</th>" for h in block[1])
            rows = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in block[2])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif kind == "img":
            data = base64.b64encode((Path(directory) / block[1]).read_bytes()).decode("ascii")
            caption = _inline(block[2])
            body.append(
                f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(block[2])}">'
                f"<figcaption>{caption}</figcaption></figure>"
            )
        elif kind == "replay":
            body.append(_replay(block[1], block[2]))
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em}"
        "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}"
        "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}"
        "img{max-width:100%}figcaption{font-size:0.9em;color:#444}"
    )
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{style}</style></head><body>\n"
        + "\n".join(body)
        + "\n</body></html>\n"
    )


def _replay(data: dict, caption: str) -> str:
    """The replay's canvas and controls, its data as JSON and its script, all inline."""
    from harness.validation.replay import script

    # "</" would end the script element early inside the JSON; "<\/" is the same JSON string
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (
        '<figure class="replay" id="replay"><canvas id="replay-canvas" width="900" height="560" '
        'style="border:1px solid #ccc;max-width:100%;cursor:grab"></canvas>'
        '<div><button id="replay-play" type="button">play</button> '
        '<input id="replay-time" type="range" min="0" value="0" step="1" style="width:60%"> '
        '<select id="replay-speed"><option value="1">1×</option><option value="5" selected>5×</option>'
        '<option value="20">20×</option></select> <span id="replay-clock"></span></div>'
        f"<figcaption>{_inline(caption)}</figcaption></figure>\n"
        f'<script type="application/json" id="replay-data">{payload}</script>\n'
        f"<script>\n{script()}</script>"
    )


def write_both(blocks: list[Block], directory: Path, title: str) -> tuple[Path, Path]:
    """report.md and report.html in directory; each written beside and renamed over the old one."""

    directory = Path(directory)
    out = []
    for name, text in (
        ("report.md", to_markdown(blocks)),
        ("report.html", to_html(blocks, directory, title)),
    ):
        out.append(write_atomically(directory / name, text))
    return out[0], out[1]
