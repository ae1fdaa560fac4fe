"""Output files that are either the old version or the whole new one, never half written."""

from __future__ import annotations

import os
from pathlib import Path


def tmp_name(path: Path) -> Path:
    """A hidden name beside `path`, unique to this process, for a file renamed over `path` when whole."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def write_atomically(path: str | Path, data: str | bytes) -> Path:
    """Write `data` beside `path`, then rename it over: a failed write keeps the earlier file."""
    path = Path(path)
    tmp = tmp_name(path)
    if isinstance(data, bytes):
        tmp.write_bytes(data)
    else:
        tmp.write_text(data, encoding="utf-8")
    os.replace(tmp, path)
    return path
