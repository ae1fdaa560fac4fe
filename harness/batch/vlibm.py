"""The C library's math functions over numpy arrays, element by element, bit-identical to the scalar calls.

The twin calls glibc's tanf/sinf/cosf/cbrtf through ctypes (crazyflie_twin/libm.py) and the plant calls
Python's math.sin/cos/atan2/asin, which are glibc's sin/cos/atan2/asin. numpy's own float32 and float64
transcendental functions are other implementations (SIMD ones on this class of CPU) and differ in the last
bit on many arguments. So the batch calls the same C functions per lane, at C speed, through a tiny C shim
that loops over an array. The shim is compiled at first use with the system C compiler into a cache folder
(like the compliance gate's C host); without a compiler the same functions are called lane by lane through
ctypes, which gives the same bits, only slower.

math.atan2 handles NaN, infinities and zeros itself before it calls atan2(3); glibc's atan2 gives the same
values for those (C99 Annex F), so only the payload of a NaN could differ, and a NaN attitude ends a lane.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

# -fno-builtin: gcc must not fold or replace the calls; no -ffast-math (it could vectorise them with libmvec).
_SOURCE = r"""
#include <math.h>
#define UNARY(name, type, fn) \
    void name(const type *x, type *y, long n) { for (long i = 0; i < n; i++) y[i] = fn(x[i]); }
UNARY(v_sinf, float, sinf)
UNARY(v_cosf, float, cosf)
UNARY(v_tanf, float, tanf)
UNARY(v_cbrtf, float, cbrtf)
UNARY(v_sin, double, sin)
UNARY(v_cos, double, cos)
UNARY(v_asin, double, asin)
UNARY(v_exp, double, exp)
void v_atan2(const double *y, const double *x, double *out, long n) {
    for (long i = 0; i < n; i++) out[i] = atan2(y[i], x[i]);
}
"""
_FLAGS = ["-O2", "-fPIC", "-shared", "-fno-builtin", "-fno-fast-math", "-std=c99"]

FLOAT_FUNCTIONS = ("sinf", "cosf", "tanf", "cbrtf")
DOUBLE_FUNCTIONS = ("sin", "cos", "asin", "exp")


def cache_dir() -> Path:
    """Where the compiled shim is kept: $CFSIM_CACHE, else $XDG_CACHE_HOME/cfsim, else ~/.cache/cfsim."""
    if os.environ.get("CFSIM_CACHE"):
        return Path(os.environ["CFSIM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "cfsim"


def _compile_shim() -> Path | None:
    """The shim's shared library, compiled once per source and flags; None without a working compiler."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None or os.environ.get("CFSIM_NO_CC"):
        return None
    tag = hashlib.sha256((_SOURCE + " ".join(_FLAGS)).encode()).hexdigest()[:16]
    target = cache_dir() / f"vlibm_{tag}.so"
    if target.is_file():
        return target
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            src = Path(tmp) / "vlibm.c"
            src.write_text(_SOURCE)
            out = Path(tmp) / "vlibm.so"
            proc = subprocess.run([cc, *_FLAGS, str(src), "-o", str(out), "-lm"], capture_output=True)
            if proc.returncode != 0:
                return None
            os.replace(out, target)  # atomic: a concurrent first use sees the old state or the whole file
    except OSError:
        return None
    return target


def _scalar_libm() -> ctypes.CDLL:
    return ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")


class VectorLibm:
    """sinf, cosf, tanf, cbrtf over float32 arrays; sin, cos, asin, exp, atan2 over float64 arrays."""

    def __init__(self, use_shim: bool = True) -> None:
        path = _compile_shim() if use_shim else None
        self.kind = "C shim" if path is not None else "ctypes per lane"
        self._lib = ctypes.CDLL(str(path)) if path is not None else None
        self._scalar = _scalar_libm()
        for name in FLOAT_FUNCTIONS:
            setattr(self, name, self._unary(name, np.float32, ctypes.c_float))
        for name in DOUBLE_FUNCTIONS:
            setattr(self, name, self._unary(name, np.float64, ctypes.c_double))
        if self._lib is not None:
            fn = self._lib.v_atan2
            fn.restype = None
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long]
            self._atan2 = fn
        else:
            fn = self._scalar.atan2
            fn.restype = ctypes.c_double
            fn.argtypes = [ctypes.c_double, ctypes.c_double]
            self._atan2 = fn

    def _unary(self, name: str, dtype: type, ctype: type) -> Callable[[np.ndarray], np.ndarray]:
        if self._lib is not None:
            fn = getattr(self._lib, "v_" + name)
            fn.restype = None
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long]

            def call(x: np.ndarray) -> np.ndarray:
                x = np.ascontiguousarray(x, dtype=dtype)
                y = np.empty_like(x)
                fn(x.ctypes.data, y.ctypes.data, ctypes.c_long(x.size))
                return y

            return call
        scalar = getattr(self._scalar, name)
        scalar.restype = ctype
        scalar.argtypes = [ctype]

        def per_lane(x: np.ndarray) -> np.ndarray:
            x = np.ascontiguousarray(x, dtype=dtype)
            return np.array([scalar(v) for v in x.tolist()], dtype=dtype).reshape(x.shape)

        return per_lane

    def atan2(self, y: np.ndarray, x: np.ndarray) -> np.ndarray:
        y = np.ascontiguousarray(y, dtype=np.float64)
        x = np.ascontiguousarray(x, dtype=np.float64)
        if self._lib is not None:
            out = np.empty_like(y)
            self._atan2(y.ctypes.data, x.ctypes.data, out.ctypes.data, ctypes.c_long(y.size))
            return out
        return np.array([self._atan2(a, b) for a, b in zip(y.tolist(), x.tolist(), strict=True)])


_DEFAULT: VectorLibm | None = None


def vlibm() -> VectorLibm:
    """The process's VectorLibm (compiled or found in the cache at first use)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = VectorLibm()
    return _DEFAULT
