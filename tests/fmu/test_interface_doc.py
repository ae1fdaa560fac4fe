"""docs/INTERFACE.md is what tools/gen_interface_doc.py writes; the built FMUs declare exactly its rows."""

from pathlib import Path

import pytest
from fmpy import read_model_description

from tools.gen_interface_doc import DOC, declared_variables, render


def test_interface_doc_is_what_the_generator_writes():
    assert DOC.read_text(encoding="utf-8") == render(), (
        "docs/INTERFACE.md is stale: python -m tools.gen_interface_doc"
    )


@pytest.mark.parametrize("fmu_name", ["CrazyfliePlant", "CrazyflieController"])
def test_built_fmu_declares_the_documented_variables(built_fmus: dict[str, Path], fmu_name: str):
    md = read_model_description(str(built_fmus[fmu_name]))
    _, rows = declared_variables(fmu_name)
    built = [
        (v.name, v.causality, v.variability, v.type, v.unit or "", v.start or "", v.description or "")
        for v in md.modelVariables
    ]
    documented = [tuple(row.values()) for row in rows]
    assert built == documented


def test_doc_lists_each_variable_once_in_its_fmu_section():
    text = DOC.read_text(encoding="utf-8")
    for fmu_name in ("CrazyfliePlant", "CrazyflieController"):
        section = text.split(f"## {fmu_name}.fmu")[1].split("\n## ")[0]
        names = [
            line.split("|")[1].strip().strip("`") for line in section.splitlines() if line.startswith("| `")
        ]
        assert names == [row["name"] for row in declared_variables(fmu_name)[1]]
