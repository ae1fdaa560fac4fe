"""`cfsim identify LOG [LOG ...] --fit NAME[,NAME...] --out params.json`: the command's work and report."""

from __future__ import annotations

import argparse
import datetime
import sys

import numpy as np

from harness.identify.fit import ENGINES, Evaluator, cross_validate, fit, rmse
from harness.identify.paramsfile import write_params
from harness.identify.problem import START_PROTOCOLS, Flight, Problem


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("logs", nargs="+", help="flight logs (any format harness.validation.logformats reads)")
    p.add_argument("--fit", required=True, help="comma-separated plant parameters to fit")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI", help="bounds of one")
    p.add_argument("--release", default="2023.11", help="controller release (default 2023.11)")
    p.add_argument("--preset", default="literature", help="plant preset the fit starts from (literature)")
    p.add_argument(
        "--start", choices=START_PROTOCOLS,
        help="start protocol, as in cfsim validate: paper (the paper's cold start at (0, 0, 0.5) m), log "
        "(the log's first pose), trimmed; default paper for the paper's flight, log for any other",
    )  # fmt: skip
    p.add_argument(
        "--cv", default="auto", choices=("auto", "time-split", "leave-one-out", "none"),
        help="cross-validation (auto: leave-one-out with several logs, else time-split)",
    )  # fmt: skip
    p.add_argument("--max-nfev", type=int, default=8, help="cost evaluations per fit (8)")
    p.add_argument("--jobs", type=int, default=2, help="processes for the Jacobian's flights (2)")
    p.add_argument(
        "--engine", default="inprocess", choices=ENGINES,
        help="inprocess: each flight in its own process (--jobs); batched: the Jacobian's flights as lanes "
        "of one harness.batch run (same residuals bit for bit; paper or log start)",
    )  # fmt: skip
    p.add_argument("--strict", action="store_true", help="exit 3 on an unidentifiable parameter")
    p.add_argument("--out", required=True, help="params.json to write (checked before the fit starts)")


def _bounds(items: list[str]) -> dict[str, tuple[float, float]]:
    out = {}
    for item in items:
        name, sep, rng = item.partition("=")
        lo, sep2, hi = rng.partition(":")
        try:
            if not (sep and sep2):
                raise ValueError
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise ValueError(f"--bounds {item!r}: expected NAME=LO:HI with numbers") from None
        if not out[name.strip()][0] < out[name.strip()][1]:
            raise ValueError(f"--bounds {item!r}: LO must be below HI")
    return out


def run(args: argparse.Namespace) -> int:
    from harness.files import check_output_file
    from harness.validation.logformats import read_flight_log
    from harness.validation.runs import default_start

    names = tuple(n.strip() for n in args.fit.split(",") if n.strip())
    if not names:
        raise ValueError("--fit names no parameter")
    out = check_output_file(args.out, "--out")
    start = args.start or default_start(args.logs)
    logs = [read_flight_log(path) for path in args.logs]
    for log in logs:
        for note in log.notes:
            print(f"{log.path.name}: note: {note}", file=sys.stderr)
    flights = [Flight.from_log(log) for log in logs]
    problem = Problem(flights, names, args.preset, args.release, start, _bounds(args.bounds))
    print(f"start protocol: {start}", file=sys.stderr)
    ev = Evaluator(problem, jobs=args.jobs, engine=args.engine)
    try:
        everything = [np.ones(f.t_ms.size, dtype=bool) for f in flights]
        result = fit(problem, ev, everything, max_nfev=args.max_nfev, label="all samples")
        in_sample = rmse(problem, ev.many([result.theta])[0], everything)
        method = args.cv if args.cv != "auto" else ("leave-one-out" if len(flights) > 1 else "time-split")
        cv = None if method == "none" else cross_validate(problem, ev, method, args.max_nfev)
        if cv is not None:  # a fold whose values diverge on the full flight is a warning about the fit
            result.warnings += [f"cross-validation fold {i + 1}: {w}" for i, fold in enumerate(cv["folds"])
                                for w in fold["warnings"] if "diverges" in w]  # fmt: skip
    finally:
        ev.close()
    provenance = {
        "tool": "cfsim identify",
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "logs": [str(p) for p in args.logs],
        "fit": list(names),
        "bounds": {n: [b if np.isfinite(b) else None for b in lh] for n, lh in problem.bounds.items()},
        "start": start,
        "noise_floor": {f.name: dict(zip(f.columns, f.floors.tolist(), strict=True)) for f in flights},
        "standard_errors": result.se,
        "standard_errors_inflated": result.se_inflated,
        "autocorrelation_inflation": result.inflation,
        "correlation": result.corr,
        "cost": {"start": result.cost0, "end": result.cost, "evaluations": result.nfev, "flights": ev.runs},
        "rmse_in_sample": in_sample,
        "cross_validation": cv,
        "warnings": result.warnings,
    }
    _report(result, in_sample, cv)
    if result.warnings and args.strict:
        print("identify: refused (--strict): " + "; ".join(result.warnings), file=sys.stderr)
        return 3
    write_params(out, args.preset, args.release, result.values, provenance)
    print(f"wrote {out}")
    return 0


def _report(result, in_sample: dict[str, float], cv: dict | None) -> None:  # noqa: ANN001
    print("parameter          value          SE (white)     SE (autocorr.)")
    for name in result.names:
        value, se, se_big = result.values[name], result.se[name], result.se_inflated[name]
        print(f"{name:18s} {value:<14.6g} {se:<14.3g} {se_big:.3g}")
    if len(result.names) > 1:
        print("correlation:")
        for name, row in zip(result.names, result.corr, strict=True):
            print(f"  {name:18s} " + " ".join(f"{v:+.3f}" for v in row))
    print("RMSE        " + " ".join(f"{_heading(c):>9s}" for c in in_sample))
    print("in-sample   " + " ".join(f"{_show(c, v):>9s}" for c, v in in_sample.items()))
    if cv is not None:
        print(f"{cv['method'][:11]:11s} " + " ".join(f"{_show(c, v):>9s}" for c, v in cv["rmse_cv"].items()))
    for w in result.warnings:
        print(f"warning: {w}")


def _heading(column: str) -> str:
    """A log column named for the unit _show prints it in: x_m -> x cm, roll_deg -> roll °."""
    for suffix, unit in (("_m", "cm"), ("_deg", "°"), ("_pwm", "counts"), ("_v", "V")):
        if column.endswith(suffix):
            return f"{column[: -len(suffix)]} {unit}"
    return column


def _show(column: str, value: float) -> str:
    """The value in the unit _heading names (positions in cm)."""
    if column.endswith("_m"):
        return f"{100.0 * value:.3f}"
    if column.endswith("_deg"):
        return f"{value:.3f}"
    return f"{value:.4g}"
