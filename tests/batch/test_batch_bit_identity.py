"""Each batch lane equals a scalar run of the same lane (harness.cosim.inprocess.run_direct), bit for bit
(issue 14).

Lanes differ in mass, inertia, start state, rotor lag and inertia (paper-lag, literature, best), firmware
gains and setpoints; some start on the floor with the motors off, one flips (its rate loop has the wrong
sign) and must stop at the tick the scalar run stops, one saturates its motors, some cut the motors mid-air.
Every release (2023.11, 2026.08, seed-simulink with both PWM sources) is flown on every plant preset, the
effects of literature and best included (test_batch_effects.py varies the effects themselves). The default
run is short; the full one (64 lanes, 10 s) is marked slow.
"""

from __future__ import annotations

import pytest
from lanes_support import DIAGNOSTICS, PRESETS, RELEASES, bit_differences, scalar_run, varied_lanes

from harness.batch import run_batch

CASES = [(r, p) for r in RELEASES for p in PRESETS]


def _check(release: str, preset: str, n: int, duration_ms: int, seed: int) -> None:
    lanes = varied_lanes(release, preset, n, duration_ms, seed)
    results = run_batch(lanes, diagnostics=DIAGNOSTICS)
    problems = []
    for config, got in zip(lanes, results, strict=True):
        problems += bit_differences(config, got, scalar_run(config))
    assert not problems, "\n".join(problems)
    statuses = {r.status for r in results}
    assert "diverged" in statuses, "the flipping lane did not diverge: the test lost a branch"


@pytest.mark.parametrize(("release", "preset"), CASES, ids=[f"{r}-{p}" for r, p in CASES])
def test_short_lanes_bit_identical(release: str, preset: str) -> None:
    _check(release, preset, n=4, duration_ms=1200, seed=14)


@pytest.mark.slow
@pytest.mark.parametrize(("release", "preset"), CASES, ids=[f"{r}-{p}" for r, p in CASES])
def test_64_lanes_bit_identical(release: str, preset: str) -> None:
    _check(release, preset, n=64, duration_ms=10_000, seed=1400)
