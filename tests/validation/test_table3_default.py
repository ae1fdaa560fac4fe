"""The paper configuration against the paper's Table 3 in the default run (issue 13, item 7).

The slow test (test_harness_validation.py) flies it through the FMUs at 0.02; this one flies the same models
in-process (the FMI path equals it bit for bit, tests/bench) at 1e-4 in the table's units (cm, deg), about
20 s. Expected values: the RMSE the paper's script prints (TABLE3_SCRIPT, harness/data/README.md).
"""

from __future__ import annotations

import pytest

from harness.validation.metrics import TABLE3_SCRIPT
from harness.validation.runs import run_validation


def test_paper_configuration_reproduces_table3_to_1e_4(tmp_path):
    metrics = run_validation(
        ["paper"], out_dir=tmp_path, path="direct", jobs=1, progress=False, figures=False
    )
    rmse = metrics.configurations["paper"].rmse
    assert rmse is not None, metrics.configurations["paper"]
    # measured: largest difference 5.3e-5 (z, cm); the printed values carry 5 to 6 digits
    for key, printed in TABLE3_SCRIPT.pose().items():
        assert getattr(rmse, key) == pytest.approx(printed, abs=1e-4), key
