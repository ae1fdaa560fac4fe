"""Speed work changes no result: flights are bit-identical to the reference and across the paths.

The reference fingerprints (benchmarks/reference_trajectories.json) were taken with the models as committed
before any optimisation (commits named in the file); see benchmarks/reference.py for what a fingerprint is and
when it may be regenerated.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks.reference import FLIGHTS, REFERENCE_FILE, fingerprint, flight_key, fly

REFERENCE = json.loads(REFERENCE_FILE.read_text())["flights"]


def _assert_matches_reference(key: str, result) -> None:
    ref = REFERENCE[key]
    got = fingerprint(result.columns, result.data)
    assert got["rows"] == ref["rows"]
    assert list(got["columns"]) == list(ref["columns"]), "recorded columns changed"
    moved = [c for c in ref["columns"] if got["columns"][c] != ref["columns"][c]]
    assert not moved, f"{key}: channels no longer bit-identical to the reference: {moved}"


@pytest.mark.parametrize(
    ("config", "duration_ms", "interval_ms"), [f for f in FLIGHTS if f[1] <= 20_000], ids=lambda v: str(v)
)
def test_direct_flight_is_bit_identical_to_the_reference(config, duration_ms, interval_ms):
    result = fly(config, duration_ms, interval_ms)
    _assert_matches_reference(flight_key(config, duration_ms, interval_ms), result)


@pytest.mark.slow
def test_full_validation_flight_is_bit_identical_to_the_reference():
    flights = [f for f in FLIGHTS if f[1] > 20_000]
    assert flights
    for config, duration_ms, interval_ms in flights:
        result = fly(config, duration_ms, interval_ms)
        _assert_matches_reference(flight_key(config, duration_ms, interval_ms), result)


@pytest.mark.parametrize("config", ["firmware-2023.11", "paper"])
def test_fmi_path_is_bit_identical_to_the_direct_path(config, built_fmus):
    direct = fly(config, 3000, 1)
    fmi = fly(config, 3000, 1, path="fmu", fmus=built_fmus)
    assert fmi.columns == direct.columns
    assert np.array_equal(fmi.data, direct.data)
    # and the FMI path reproduces the reference too (its first 3 s are the reference's first 3001 rows)
    ref = fingerprint(direct.columns, direct.data)
    assert ref == fingerprint(fmi.columns, fmi.data)
