"""Peak memory of `cfsim validate` (target: at most 300 MB), measured from outside the process tree.

`cfsim validate` flies its configurations in worker processes, so one process's ru_maxrss does not tell the
whole story. This runs it as a child (through harness.cli.main in a fresh interpreter), samples the resident
memory of the child and all its descendants from /proc every 20 ms, and reports both the largest single
process (ru_maxrss from wait4, exact) and the peak of the tree's sum (sampled, so a lower bound).

Run: `python benchmarks/mem_validate.py [-- cfsim validate arguments]`, e.g. `-- --duration 30`.
Linux only (/proc, wait4).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PAGE_KB = os.sysconf("SC_PAGE_SIZE") // 1024


def _tree_rss_kb(root: int) -> int:
    """Sum of VmRSS over root and its descendants (processes that vanish mid-read are skipped)."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            ppid, pages = int(fields[1]), int(fields[21])
        except (OSError, IndexError, ValueError):
            continue
        pid = int(entry)
        children.setdefault(ppid, []).append(pid)
        rss[pid] = pages * PAGE_KB
    total, todo = 0, [root]
    while todo:
        pid = todo.pop()
        total += rss.get(pid, 0)
        todo.extend(children.get(pid, []))
    return total


def measure(cli_args: list[str]) -> dict:
    with tempfile.TemporaryDirectory(prefix="cfsim_mem_") as tmp:
        args = ["validate", "--quiet", "--out", tmp, *cli_args]
        code = (
            f"import sys; sys.path.insert(0, {str(REPO)!r}); "
            f"from harness.cli import main; sys.exit(main({args!r}))"
        )
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, stdout=subprocess.PIPE, text=True)
        peak_tree = 0
        while proc.poll() is None:
            peak_tree = max(peak_tree, _tree_rss_kb(proc.pid))
            time.sleep(0.02)
        # poll() reaped the child: its rusage, and that of the workers it waited for, is in RUSAGE_CHILDREN

        largest = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        out = proc.stdout.read()
    return {
        "command": "cfsim " + " ".join(args[:1] + cli_args),
        "exit_code": proc.returncode,
        "wall_s": time.perf_counter() - t0,
        "largest_process_mb": largest / 1024.0,
        "process_tree_peak_mb_sampled": peak_tree / 1024.0,
        "target_mb": 300.0,
        "stdout_tail": out.strip().splitlines()[-3:],
    }


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--"]:
        argv = argv[1:]
    result = measure(argv)
    print(json.dumps(result, indent=2))
    return 0 if result["exit_code"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
