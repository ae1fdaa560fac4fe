"""`cfsim sweep SPEC.toml --out DIR` and `cfsim sweep report DIR`: thin shells over run_sweep and
write_report. Registered into harness.cli's parser by add_sweep_parser; nothing heavy is imported here."""

from __future__ import annotations

import argparse


def add_sweep_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="fly a sweep or Monte Carlo spec (TOML) on local cores or Dask; `cfsim sweep report DIR`",
        usage="cfsim sweep SPEC.toml --out DIR [options]\n"
        "       cfsim sweep report DIR [--metric M] [--top N]",
        description="Fly every flight of a sweep spec and store one metrics row per flight in DIR; re-run "
        "the same command to resume. `cfsim sweep report DIR` draws the results.",
    )
    p.add_argument("spec", metavar="SPEC.toml|report", help="the sweep spec, or `report` to draw DIR")
    p.add_argument("dir", nargs="?", metavar="DIR", help="with `report`: the sweep's output directory")
    p.add_argument(
        "--out", metavar="DIR",
        help="output directory (manifest, parts/, results.parquet); required when flying a spec",
    )  # fmt: skip
    p.add_argument("--jobs", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--dask-local", type=int, metavar="N", help="run on a Dask LocalCluster of N workers")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on an existing Dask cluster")
    p.add_argument(
        "--engine", default="fmi",
        help="fmi (each flight through the FMUs, default) or batched (many flights as numpy lanes of "
        "harness.batch, bit-identical rows)",
    )  # fmt: skip
    p.add_argument(
        "--batch-size", type=int, metavar="N",
        help="batched: flights per batch (default 1024, fewer when a batch's samples would pass 2 GiB)",
    )  # fmt: skip
    p.add_argument("--keep-trajectories", action="store_true", help="keep each flight's CSV in DIR")
    p.add_argument(
        "--rrd", action="store_true",
        help="with --keep-trajectories: a rerun recording of every kept flight, DIR/sweep.rrd (extra 'view')",
    )  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--metric", help="report: the metric of the heat map and the worst-case ranking")
    p.add_argument("--top", type=int, default=10, help="report: how many worst cases to list (10)")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    if args.spec == "report":
        if not args.dir:
            raise ValueError(
                "`cfsim sweep report` needs the sweep's output directory: cfsim sweep report DIR"
            )
        from harness.sweep.report import write_report

        page = write_report(args.dir, metric=args.metric, top=args.top)
        print(f"wrote {page}")
        return 0
    if args.dir:
        raise ValueError(f"unexpected argument '{args.dir}' (the output directory is --out DIR)")
    if not args.out:
        raise ValueError("cfsim sweep needs --out DIR (where the rows go, and where a re-run resumes)")
    from harness.files import check_output_dir
    from harness.sweep import run_sweep

    check_output_dir(args.out, "--out")
    if args.rrd:
        if not args.keep_trajectories:
            raise ValueError("--rrd records the kept flights: give --keep-trajectories as well")
        from harness.view.sdk import rerun

        rerun()  # the optional extra, checked before the flights

    # the options keep run_sweep's names, so they pass straight through
    options = {
        k: getattr(args, k)
        for k in ("engine", "batch_size", "jobs", "dask_local", "scheduler", "keep_trajectories")
    }
    table = run_sweep(args.spec, out=args.out, progress=False if args.quiet else None, **options)
    counts = table["status"].value_counts().to_dict() if len(table) else {}
    summary = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
    print(f"{len(table)} flights in {args.out}/results.parquet ({summary or 'none'})")
    if args.rrd:
        from pathlib import Path

        from harness.sweep.recording import recording_from_sweep

        print(f"wrote {recording_from_sweep(Path(args.out))}")
    return 0  # a flight that diverged or failed is a result (a row), not a failure of the sweep
