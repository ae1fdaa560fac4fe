"""Least-squares fit of a Problem, its statistics and its cross-validation.

- Optimiser: scipy.optimize.least_squares (trust-region reflective, bounds allowed) on the stacked weighted
  residuals of the selected samples. The Jacobian is a forward difference with a relative step of
  DIFF_STEP in θ, its columns flown in parallel processes: the controller runs in float32 and the PWM is an
  integer, so the residual is piecewise constant on a fine scale and a 1e-8 step would see zero or noise.
- Standard errors: s²·(JᵀJ)⁻¹ with s² = Σr²/(m − n) assume white residuals. Model error is not white, so
  they are also given inflated by √τ_int, τ_int = 1 + 2·Σρ_k (the residual's integrated autocorrelation up
  to its first zero crossing, median over the pose channels): the honest ones on a real flight.
- Identifiability: a parameter whose Jacobian column is (nearly) zero, or whose inflated standard error
  exceeds its value, does not move the fit (flat cost); two parameters with |corr| > CORR_LIMIT trade off.
  Both are reported as warnings; `cfsim identify --strict` refuses them.
- Cross-validation: time split (each log cut at its midpoint; fit on one half's samples, score the other
  half of the same full simulation, and vice versa) or, with several logs, leave one log out.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from harness.identify.problem import DIVERGED_RESIDUAL, Problem

DIFF_STEP = 0.03
CORR_LIMIT = 0.95
FLAT_COLUMN = 1e-9  # |J column| / |residual| below this: the parameter does not move the fit

_WORKER: Problem | None = None


def _init_worker(problem: Problem) -> None:
    global _WORKER
    _WORKER = problem


def _simulate(theta: tuple[float, ...], k: int) -> np.ndarray:
    assert _WORKER is not None
    return _WORKER.simulate(np.array(theta), k)


ENGINES = ("inprocess", "batched")
PROGRESS_S = 10.0  # the longest silence of a long step (flights in worker processes)


class Evaluator:
    """Flights for many θ at once, cached by θ: in `jobs` processes (engine "inprocess", each flight through
    harness.cosim.inprocess), or as the lanes of one harness.batch.run_batch call in this process (engine
    "batched": the base point and the Jacobian's perturbed points together, each lane bit-identical to the
    in-process flight, so the residuals are the same bit for bit)."""

    def __init__(
        self,
        problem: Problem,
        jobs: int = 2,
        log: Callable[[str], None] | None = None,
        engine: str = "inprocess",
    ) -> None:
        if engine not in ENGINES:
            raise ValueError(f"unknown engine {engine!r}; choose {' or '.join(ENGINES)}")
        self.problem = problem
        self.engine = engine
        self.cache: dict[tuple[float, ...], list[np.ndarray]] = {}
        parallel = jobs > 1 and engine == "inprocess"
        self.pool = (
            ProcessPoolExecutor(jobs, initializer=_init_worker, initargs=(problem,)) if parallel else None
        )
        self.runs = 0
        self.t0 = time.perf_counter()
        self.log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()

    def many(self, thetas: list[np.ndarray]) -> list[list[np.ndarray]]:
        keys = [tuple(float(v) for v in th) for th in thetas]
        todo = [(key, k) for key in dict.fromkeys(keys) if key not in self.cache
                for k in range(len(self.problem.flights))]  # fmt: skip
        if todo:
            if self.engine == "batched":
                results = self._batched(todo)
            elif self.pool is None:
                results = [self.problem.simulate(np.array(key), k) for key, k in todo]
            else:
                futures = [self.pool.submit(_simulate, key, k) for key, k in todo]
                self._wait(futures)
                results = [f.result() for f in futures]
            for (key, k), res in zip(todo, results, strict=True):
                self.cache.setdefault(key, [None] * len(self.problem.flights))[k] = res
            self.runs += len(todo)
            self.log(f"identify: {self.runs} flights, {time.perf_counter() - self.t0:.0f} s")
        return [self.cache[key] for key in keys]

    def _wait(self, futures: list) -> None:
        """Wait for the flights, saying every PROGRESS_S how many are done, so a long step is not silent."""
        from concurrent.futures import wait

        pending = set(futures)
        while pending:
            _, pending = wait(pending, timeout=PROGRESS_S)
            if pending:
                done = len(futures) - len(pending)
                self.log(
                    f"identify: {self.runs + done} flights ({done}/{len(futures)} of this step), "
                    f"{time.perf_counter() - self.t0:.0f} s"
                )

    def _batched(self, todo: list[tuple[tuple[float, ...], int]]) -> list[np.ndarray]:
        from harness.batch import run_batch
        from harness.identify.problem import SAMPLE_MS

        lanes = run_batch(
            [self.problem.lane(np.array(key), k) for key, k in todo], record_interval_ms=SAMPLE_MS
        )
        return [
            self.problem.score(k, lane, lane.status == "ok") for (_, k), lane in zip(todo, lanes, strict=True)
        ]


def _stack(mats: list[np.ndarray], select: list[np.ndarray]) -> np.ndarray:
    return np.concatenate([m[s].ravel() for m, s in zip(mats, select, strict=True)])


@dataclass
class Fit:
    names: tuple[str, ...]
    values: dict[str, float]
    theta: np.ndarray
    se: dict[str, float]  # white
    se_inflated: dict[str, float]
    inflation: float
    corr: np.ndarray
    cost0: float
    cost: float
    nfev: int
    status: str
    warnings: list[str] = field(default_factory=list)


def _integrated_autocorrelation(r: np.ndarray) -> float:
    r = r - r.mean()
    if not r.any():
        return 1.0
    spec = np.fft.rfft(r, 2 * r.size)
    acf = np.fft.irfft(spec * np.conj(spec))[: r.size]
    acf /= acf[0]
    below = np.nonzero(acf <= 0.0)[0]
    end = below[0] if below.size else r.size
    return float(1.0 + 2.0 * acf[1:end].sum())


def fit(
    problem: Problem, ev: Evaluator, select: list[np.ndarray], *, max_nfev: int = 8, label: str = "fit"
) -> Fit:
    """Fit θ on the selected samples (select[k]: boolean rows of flight k)."""
    n = len(problem.names)
    lo, hi = problem.theta_bounds()

    def fun(theta: np.ndarray) -> np.ndarray:
        return _stack(ev.many([theta])[0], select)

    def jac(theta: np.ndarray) -> np.ndarray:
        steps = DIFF_STEP * np.maximum(np.abs(theta), 1.0)
        points = []
        for j in range(n):
            step = steps[j] if theta[j] + steps[j] <= hi[j] else -steps[j]
            steps[j] = step
            points.append(theta + step * np.eye(n)[j])
        sims = ev.many([theta, *points])
        f0 = _stack(sims[0], select)
        return np.column_stack([(_stack(s, select) - f0) / steps[j] for j, s in enumerate(sims[1:])])

    x0 = np.clip(problem.theta0(), lo, hi)
    cost0 = 0.5 * float(np.sum(fun(x0) ** 2))
    res = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", xtol=1e-3, ftol=1e-4,
                        max_nfev=max_nfev)  # fmt: skip
    ev.log(f"identify: {label}: {res.message} (cost {cost0:.6g} -> {res.cost:.6g})")
    return _statistics(problem, ev, select, res, cost0)


def _statistics(problem: Problem, ev: Evaluator, select: list[np.ndarray], res: Any, cost0: float) -> Fit:
    names, n = problem.names, len(problem.names)
    jmat = np.asarray(res.jac)
    r = np.asarray(res.fun)
    m = r.size
    s2 = 2.0 * res.cost / max(m - n, 1)
    jtj = jmat.T @ jmat
    cov = s2 * np.linalg.pinv(jtj)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr = np.nan_to_num(corr)
    # τ_int from the pose channels of the solution's residual matrices
    mats = ev.many([res.x])[0]
    taus = [_integrated_autocorrelation(mat[s][:, j]) for mat, s in zip(mats, select, strict=True)
            for j in range(min(6, mat.shape[1]))]  # fmt: skip
    inflation = float(np.sqrt(max(np.median(taus), 1.0)))
    values = problem.values(res.x)
    scale = problem.scales
    warnings = []
    norm_r = float(np.linalg.norm(r)) or 1.0
    for j, name in enumerate(names):
        if np.linalg.norm(jmat[:, j]) < FLAT_COLUMN * norm_r:
            warnings.append(f"{name}: not identifiable from these logs (the cost does not change with it)")
        elif se[j] * inflation > abs(res.x[j]) and res.x[j] != 0.0:
            warnings.append(
                f"{name}: poorly identified (standard error {se[j] * inflation * scale[j]:.3g} exceeds "
                f"the value {res.x[j] * scale[j]:.3g})"
            )
    lo, hi = problem.theta_bounds()
    for j, name in enumerate(names):
        if np.isclose(res.x[j], lo[j], rtol=1e-6, atol=1e-12) or np.isclose(
            res.x[j], hi[j], rtol=1e-6, atol=1e-12
        ):
            warnings.append(f"{name}: at its bound {res.x[j] * scale[j]:.6g}; widen --bounds or fix it")
    warnings += diverged(problem, mats)
    for a in range(n):
        for b in range(a + 1, n):
            if abs(corr[a, b]) > CORR_LIMIT:
                warnings.append(
                    f"{names[a]} and {names[b]} trade off (correlation {corr[a, b]:+.3f}): fix one of them"
                )
    return Fit(
        names, values, np.array(res.x),
        {nm: float(se[j] * scale[j]) for j, nm in enumerate(names)},
        {nm: float(se[j] * scale[j] * inflation) for j, nm in enumerate(names)},
        inflation, corr, cost0, float(res.cost), int(res.nfev), str(res.message), warnings,
    )  # fmt: skip


def diverged(problem: Problem, mats: list[np.ndarray]) -> list[str]:
    """Warnings for the flights whose simulation with these values stopped early (diverged)."""
    out = []
    for flight, mat in zip(problem.flights, mats, strict=True):
        bad = np.nonzero(np.all(mat == DIVERGED_RESIDUAL, axis=1))[0]
        if bad.size:
            out.append(f"{flight.name}: the fitted plant diverges at t = {flight.t_ms[bad[0]] / 1000:.2f} s")
    return out


def rmse(problem: Problem, mats: list[np.ndarray], select: list[np.ndarray]) -> dict[str, float]:
    """RMSE per log column over the selected samples, in the column's unit (m, deg, counts, V)."""
    out: dict[str, list[np.ndarray]] = {}
    for flight, mat, s in zip(problem.flights, mats, select, strict=True):
        for j, col in enumerate(flight.columns):
            out.setdefault(col, []).append(mat[s, j] * flight.floors[j])
    return {col: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) for col, v in out.items()}


def halves(problem: Problem) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per flight: the samples before and from its midpoint."""
    first = [f.t_ms < f.t_ms[-1] / 2 for f in problem.flights]
    return first, [~s for s in first]


def cross_validate(problem: Problem, ev: Evaluator, method: str, max_nfev: int) -> dict[str, Any]:
    """Fit on one part, score on the other: 'time-split' or 'leave-one-out' (several logs)."""
    nflights = len(problem.flights)
    if method == "time-split":
        first, second = halves(problem)
        parts = [(first, second), (second, first)]
    elif method == "leave-one-out":
        if nflights < 2:
            raise ValueError("leave-one-out cross-validation needs two or more logs")
        everything = [np.ones(f.t_ms.size, dtype=bool) for f in problem.flights]
        nothing = [np.zeros(f.t_ms.size, dtype=bool) for f in problem.flights]
        parts = []
        for k in range(nflights):
            train = [e if i != k else nothing[i] for i, e in enumerate(everything)]
            test = [e if i == k else nothing[i] for i, e in enumerate(everything)]
            parts.append((train, test))
    else:
        raise ValueError(f"unknown cross-validation {method!r}; choose time-split, leave-one-out or none")
    scored: list[np.ndarray] = [np.zeros((f.t_ms.size, len(f.columns))) for f in problem.flights]
    insample: list[np.ndarray] = [np.zeros((f.t_ms.size, len(f.columns))) for f in problem.flights]
    folds = []
    for i, (train, test) in enumerate(parts):
        part = fit(problem, ev, train, max_nfev=max_nfev, label=f"fold {i + 1}/{len(parts)}")
        mats = ev.many([part.theta])[0]
        for k in range(nflights):
            scored[k][test[k]] = mats[k][test[k]]
            insample[k][train[k]] = mats[k][train[k]]
        folds.append({"values": part.values, "se_inflated": part.se_inflated, "cost": part.cost,
                      "warnings": part.warnings})  # fmt: skip
    covered = [np.ones(f.t_ms.size, dtype=bool) for f in problem.flights]
    out = {"method": method, "folds": folds, "rmse_cv": rmse(problem, scored, covered)}
    if method == "time-split":
        out["rmse_in_sample_folds"] = rmse(problem, insample, covered)
    return out
