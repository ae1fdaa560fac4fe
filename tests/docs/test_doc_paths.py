"""Every repository path that the docs name, and that the reports write into their text, exists.

The docs are the repository's Markdown files; the reports' text is every string literal of the modules that
write report.md, report.html and the sweep's index.html. A path is a word starting with one of the
repository's top-level folders and ending in a file name or a folder (`harness/validation/runs.py`,
`docs/figures/`); placeholders (`<release>`, `*`) are not paths.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ROOTS = ("harness", "fmu_src", "tests", "docs", "benchmarks", "tools", "examples", ".ci")
_ROOTS = "|".join(re.escape(r) for r in ROOTS)
PATH = re.compile(rf"(?<![\w./-])((?:{_ROOTS})/[A-Za-z0-9_./-]*[A-Za-z0-9_/])")
REPORT_MODULES = ("harness/validation/report.py", "harness/sweep/report.py", "harness/validation/runs.py")


def _docs() -> list[Path]:
    skip = {".venv", ".git", "build", "dist", "results"}
    return sorted(
        p for p in REPO.rglob("*.md") if not skip & set(p.relative_to(REPO).parts) and "cache" not in str(p)
    )


def paths_in(text: str) -> set[str]:
    found = set()
    for m in PATH.finditer(text):
        path = m.group(1).rstrip(".")
        if text[m.end() : m.end() + 1] in ("<", "*", "{"):
            continue  # a pattern such as tests/data/planner/<release>/, not a path
        found.add(path)
    return found


def test_the_path_pattern_finds_paths_and_skips_placeholders():
    text = (
        "see `harness/validation/runs.py`, docs/figures/ and tests/data/planner/<release>/ or harness/*.py."
    )
    assert paths_in(text) == {"harness/validation/runs.py", "docs/figures/"}


@pytest.mark.parametrize("doc", _docs(), ids=lambda p: str(p.relative_to(REPO)))
def test_every_path_a_doc_names_exists(doc):
    missing = sorted(p for p in paths_in(doc.read_text(encoding="utf-8")) if not (REPO / p).exists())
    assert not missing, f"{doc.relative_to(REPO)} names paths that do not exist: {missing}"


@pytest.mark.parametrize("module", REPORT_MODULES)
def test_every_path_a_report_writes_exists(module):
    tree = ast.parse((REPO / module).read_text(encoding="utf-8"))
    text = "\n".join(
        node.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
    )
    missing = sorted(p for p in paths_in(text) if not (REPO / p).exists())
    assert not missing, f"{module} writes paths that do not exist: {missing}"


LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


@pytest.mark.parametrize("doc", _docs(), ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_resolves(doc):
    links = [m.group(1) for m in LINK.finditer(doc.read_text(encoding="utf-8"))]
    local = [target for target in links if "://" not in target and not target.startswith("mailto:")]
    missing = sorted(t for t in local if not (doc.parent / t).exists())
    assert not missing, f"{doc.relative_to(REPO)} links to files that do not exist: {missing}"
