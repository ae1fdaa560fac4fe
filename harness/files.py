"""Output files and directories that are either the old version or the whole new one, never half written,
and output paths checked before any work."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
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


def check_output_file(path: str | Path, option: str = "--out") -> Path:
    """An output file's path, checked before any work: not a directory, its directory exists. A sentence
    naming the option otherwise."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option} {path} is a directory; give a file name (for example {path}/params.json)")
    if not path.parent.is_dir():
        what = "is not a directory" if path.parent.exists() else "does not exist"
        raise ValueError(f"{option} {path}: the directory {path.parent} {what}")
    return path


def check_output_dir(path: str | Path, option: str = "--out") -> Path:
    """An output directory's path, checked before any work: not an existing file, nor below one."""
    path = Path(path)
    for p in (path, *path.parents):
        if p.exists() and not p.is_dir():
            what = "it is a file" if p == path else f"{p} is a file"
            raise ValueError(f"{option} {path} must be a directory, but {what}; choose another {option}")
        if p.exists():
            break
    return path


OUTPUT_MARKER = ".cfsim-output"
"""The file that marks a directory as one run's whole output, which the next run may replace."""


def check_replaceable_dir(path: str | Path, option: str = "--out") -> Path:
    """An output directory that a run may replace as a whole: absent, empty, or an earlier run's output (it
    holds OUTPUT_MARKER, or metrics.json from before the marker existed). Anything else is refused before
    any work, so that no file of the user's is ever removed."""
    path = check_output_dir(path, option)
    if path.is_dir() and any(path.iterdir()):
        if not ((path / OUTPUT_MARKER).exists() or (path / "metrics.json").exists()):
            raise ValueError(
                f"{option} {path} holds files that no cfsim run wrote; a run replaces its output directory "
                f"as a whole, so give a new or empty directory"
            )
    return path


class Stage:
    """A run's output being written: `path` now, moved to `final` when the run ends normally. A run that
    ended early (interrupted) may point `final` elsewhere, so as not to replace a complete earlier output."""

    def __init__(self, path: Path, final: Path) -> None:
        self.path = path
        self.requested = final
        self.final = final
        self.had_output = final.is_dir() and any(final.iterdir())


@contextmanager
def staged_dir(final: str | Path, option: str = "--out") -> Iterator[Stage]:
    """A new directory beside `final` to write a run's output into. When the block ends normally it
    replaces `stage.final` as a whole (the earlier output is removed only then); when it raises, it is
    removed and `final` stays as it was. So a directory holds exactly one run's files, and a failed run
    loses nothing."""
    final = check_replaceable_dir(final, option)
    final.parent.mkdir(parents=True, exist_ok=True)
    stage = Stage(Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".new", dir=final.parent)), final)
    try:
        (stage.path / OUTPUT_MARKER).write_text(
            "written by cfsim; the next run into this directory replaces it\n"
        )
        yield stage
    except BaseException:
        shutil.rmtree(stage.path, ignore_errors=True)
        raise
    replace_dir(stage.path, stage.final)


def replace_dir(new: Path, final: Path) -> None:
    """Put directory `new` where `final` is: the old one is moved aside first and removed last."""
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.{os.getpid()}.old")
        os.replace(final, old)
    os.replace(new, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
