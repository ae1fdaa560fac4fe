"""The compiled lanes run the scalar kernels' IEEE operations as written: no multiply-add is contracted into
an FMA (one rounding instead of two would change the lanes' bits against the FMUs' plain Python), and the
detector is shown to see one where fastmath allows it."""

from __future__ import annotations

import numba
import pytest

from harness.batch import compiled

_FMA = ("vfmadd", "vfmsub", "vfnmadd", "vfnmsub")


def _fma_count(dispatcher) -> int:
    asm = "\n".join(dispatcher.inspect_asm().values())
    return sum(asm.count(op) for op in _FMA)


def test_no_fma_in_the_compiled_plant() -> None:
    compiled.warm_up()
    counts = {"rk4_lanes": _fma_count(compiled.rk4_lanes)}
    counts.update({name: _fma_count(f) for name, f in compiled.PLANT.items()})
    assert not any(counts.values()), counts


def test_the_detector_sees_a_contracted_multiply_add() -> None:
    with open("/proc/cpuinfo") as f:
        if " fma " not in f.read():
            pytest.skip("this CPU has no FMA instructions")

    @numba.njit(fastmath=True)
    def muladd(a, b, c):  # noqa: ANN001, ANN202
        return a * b + c

    muladd(1.0, 2.0, 3.0)
    assert _fma_count(muladd) > 0
