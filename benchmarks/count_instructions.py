"""Instructions per 1 ms tick of the validation flight, counted by valgrind's callgrind (noise-free).

Wall and CPU times move by 10-20 % on a shared machine; an instruction count does not. Each path is flown
twice in a fresh interpreter under `valgrind --tool=callgrind` (PYTHONHASHSEED=0, so dict and set layouts
repeat), a short and a long flight of the benchmark's configuration (benchmarks/cases.py), and

    instructions per tick = (long total - short total) / (long ticks - short ticks),

so loading, building the schedule and initialising the models cancel out. On the machine of
benchmarks/README.md about 8 instructions take 1 ns. Needs valgrind (Debian package `valgrind`).

Run: `python benchmarks/count_instructions.py [--paths fmu,direct,floor] [--short 0.1] [--long 2.1]`.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

_CHILD = """
import json, sys
from pathlib import Path
sys.path.insert(0, {repo!r})
from benchmarks.cases import fly
fmus = json.loads({fmus!r})
fly({path!r}, {duration!r}, {{k: Path(v) for k, v in fmus.items()}} if fmus else None)
"""


def _total(out_file: Path) -> int:
    """The event total of a callgrind output file (its `summary:` or `totals:` line)."""
    text = out_file.read_text()
    found = re.search(r"^(?:summary|totals):\s+(\d+)", text, re.MULTILINE)
    if found is None:
        raise RuntimeError(f"no instruction total in {out_file.name}")
    return int(found.group(1))


def count(path: str, duration_s: float, fmus: dict[str, Path] | None, tmp: Path) -> int:
    """Instructions of one flight of `duration_s` seconds in a fresh interpreter under callgrind."""
    out_file = tmp / f"callgrind.{path}.{duration_s:g}.out"
    code = _CHILD.format(
        repo=str(REPO),
        fmus=json.dumps({k: str(v) for k, v in (fmus or {}).items()}),
        path="direct" if path == "direct" else "fmu",
        duration=duration_s,
    )
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out_file}", sys.executable, "-c", code]
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{path} flight under callgrind failed ({done.returncode}): {done.stderr[-2000:]}")
    return _total(out_file)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", default="fmu", help="comma-separated: fmu, floor, direct (default fmu)")
    ap.add_argument("--short", type=float, default=0.1, help="short flight in s (default 0.1)")
    ap.add_argument("--long", type=float, default=2.1, help="long flight in s (default 2.1)")
    args = ap.parse_args(argv)
    paths = [p.strip() for p in args.paths.split(",") if p.strip()]
    unknown = sorted(set(paths) - {"fmu", "floor", "direct"})
    if unknown or not paths:
        print(f"count_instructions: unknown path(s) {unknown}: choose fmu, floor, direct", file=sys.stderr)
        return 2
    if not 0 < args.short < args.long:
        print("count_instructions: need 0 < --short < --long", file=sys.stderr)
        return 2
    if shutil.which("valgrind") is None:
        print("count_instructions: valgrind is not installed", file=sys.stderr)
        return 2
    from benchmarks.floor import build_floor
    from harness.build import ensure_built

    ticks = round(args.long * 1000.0) - round(args.short * 1000.0)
    with tempfile.TemporaryDirectory(prefix="cfsim_callgrind_") as name:
        tmp = Path(name)
        for path in paths:
            fmus = None
            if path == "fmu":
                built = ensure_built()
                fmus = {"plant": built["CrazyfliePlant"], "controller": built["CrazyflieController"]}
            elif path == "floor":
                fmus = build_floor(tmp)
            per_tick = (count(path, args.long, fmus, tmp) - count(path, args.short, fmus, tmp)) / ticks
            flights = f"{args.short:g} s and {args.long:g} s flights"
            print(f"{path}: {per_tick:,.0f} instructions per tick ({flights})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
