"""docs/INTERFACE.md lists every variable the built FMUs declare, with its causality, type and unit."""

from pathlib import Path

import pytest
from fmpy import read_model_description

DOC = Path(__file__).resolve().parents[2] / "docs" / "INTERFACE.md"


@pytest.mark.parametrize("fmu_name", ["CrazyfliePlant", "CrazyflieController"])
def test_interface_doc_lists_every_variable(built_fmus, fmu_name):
    text = DOC.read_text()
    section = text.split(f"## {fmu_name}.fmu")[1].split("\n## ")[0]
    table = [line for line in section.splitlines() if line.startswith("| `")]
    rows = {line.split("|")[1].strip().strip("`"): line for line in table}
    md = read_model_description(str(built_fmus[fmu_name]))
    for v in md.modelVariables:
        assert v.name in rows, f"{v.name} missing from docs/INTERFACE.md"
        cells = [c.strip() for c in rows[v.name].split("|")[1:-1]]
        assert cells[1:5] == [v.causality, v.variability, v.type, v.unit or ""], v.name
    assert len(rows) == len(md.modelVariables)
