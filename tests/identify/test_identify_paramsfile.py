"""params.json: written, read back, and refused with a clear message when wrong."""

from __future__ import annotations

import json

import pytest

from harness.identify.paramsfile import read_params, write_params


def test_params_round_trip(tmp_path):
    path = tmp_path / "p.json"
    write_params(path, "literature", "2023.11", {"drag_scale": 2.5}, {"tool": "test"})
    assert read_params(path) == {
        "preset": "literature",
        "release": "2023.11",
        "values": {"drag_scale": 2.5},
        "provenance": {"tool": "test"},
    }


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"values": {}}, "not a params file"),
        ({"format": "cfsim-params/1", "values": {"colour": 1}}, "unknown plant parameter"),
        ({"format": "cfsim-params/1", "values": {"mass": -1.0}}, "mass must be > 0"),
        ({"format": "cfsim-params/1", "preset": "nope", "values": {}}, "unknown plant preset"),
    ],
)
def test_bad_params_files_are_refused_by_name(tmp_path, doc, message):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=message):
        read_params(path)
