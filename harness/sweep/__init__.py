"""Sweeps and Monte Carlo: many flights of one spec, on local cores or a Dask cluster, to a Parquet table.

`run_sweep(spec)` is the one entry point (the CLI's `cfsim sweep` is a shell over it): parse and check the
spec against the FMUs, skip the flights already stored in `out`, fly the rest on the chosen executor, store
each as it finishes, and return the table (one row per flight, design order) as a pandas DataFrame.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from harness.sweep.spec import SpecError, SweepSpec, load_spec, parse_spec

__all__ = ["SpecError", "SweepSpec", "load_spec", "prepare", "run_sweep"]


def _fmu_entry(path: Path) -> tuple[str, str, bytes]:
    data = path.read_bytes()
    return path.name, hashlib.sha256(data).hexdigest(), data


def prepare(
    spec: SweepSpec | dict | str | Path, plant: str | Path | None = None, controller: str | Path | None = None
):
    """The spec, its checked flights and the FlightContext, without flying anything."""
    from harness.cosim.setpoints import default_scenario, load_setpoints, schedule_from_table
    from harness.sweep.flight import FlightContext
    from harness.sweep.fmu_params import check_names, checked_flights, read_catalog
    from harness.validation.logs import load_flight_log

    if isinstance(spec, dict):  # built in a notebook: the TOML's tables as a dict, paths relative to cwd
        data = spec
        spec = parse_spec(data, Path.cwd(), "<dict>")
        spec.text = json.dumps(data, sort_keys=True)
    elif not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    if plant is None or controller is None:
        from harness.build import ensure_built
        from harness.resources import fmu_cache_dir

        built = ensure_built(fmu_cache_dir())  # as run and validate: never inside an installed package
        plant = plant or built["CrazyfliePlant"]
        controller = controller or built["CrazyflieController"]
    catalog = read_catalog(plant, controller)
    check_names([*spec.fixed, *spec.varied_names], catalog, spec.source)
    flights = checked_flights(spec.flights(), catalog, spec.source, spec.digest())
    log = None
    if spec.log is not None:
        log = load_flight_log(spec.log)
        schedule, end_ms = schedule_from_table(log, spec.log.name), round(float(log["t_s"][-1]) * 1000.0)
    elif spec.setpoints is not None:
        schedule, end_ms = load_setpoints(spec.setpoints)
    else:
        schedule, end_ms = default_scenario()
    duration_s = spec.duration_s if spec.duration_s is not None else end_ms / 1000.0
    fmus = {"plant": _fmu_entry(Path(plant)), "controller": _fmu_entry(Path(controller))}
    ctx = FlightContext(fmus, schedule, duration_s, log, plant_model=catalog.models["plant"])
    return spec, flights, catalog, ctx


# lanes a batch below which the batched engine is slower than the FMUs. A batch costs a fixed ~0.43 ms a tick
# plus ~0.5 us per lane (bench_batch.py: 426 us a tick for 1 lane, 456 us for 64); a worker flying the same
# flights through the FMUs pays ~53 us per flight and tick (bench_cosim.py; 84 us for best). Break-even: about
# 8 lanes (best: about 11). Measured: 4 lanes a batch were 2x slower (bench_sweep_engines.py, 8 flights of
# 230 s), 21 lanes 2x faster (examples/stability_map.toml, 7.8 s against 15.5 s).
SMALL_BATCH = 8


def run_sweep(
    spec: SweepSpec | dict | str | Path,
    *,
    out: str | Path | None = None,
    engine: str = "fmi",
    batch_size: int | None = None,
    jobs: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    keep_trajectories: bool = False,
    progress: bool | None = None,
    plant: str | Path | None = None,
    controller: str | Path | None = None,
) -> Any:
    """Fly every flight of `spec` (a TOML path, a parsed SweepSpec, or the TOML's tables as a dict) not yet in
    `out` (a temporary directory when None); return the table.

    Executors: local processes (`jobs`, default one per core), a Dask LocalCluster (`dask_local` workers) or
    an existing Dask cluster (`scheduler`, tcp://HOST:PORT). Engines: "fmi" flies each flight through the
    FMUs; "batched" flies batches of at most `batch_size` flights (default 1024, fewer for long flights:
    harness.sweep.batched.lanes_per_batch) as lanes of harness.batch.run_batch, one batch per worker at a
    time, with the same rows. Ctrl-C stops the workers and re-raises KeyboardInterrupt with every finished
    flight stored.
    """
    from dataclasses import replace

    from harness.sweep.engines import check_engine, cpu_count, run_dask, run_local
    from harness.sweep.progress import SweepProgress
    from harness.sweep.store import SweepStore

    check_engine(engine)
    if batch_size is not None and batch_size < 1:
        raise ValueError(f"--batch-size needs a number of flights >= 1, got {batch_size}")
    if dask_local is not None and scheduler is not None:
        raise ValueError("give --dask-local or --scheduler, not both")
    if dask_local is not None and dask_local < 1:
        raise ValueError(f"--dask-local needs a number of workers >= 1, got {dask_local}")
    spec, flights, catalog, ctx = prepare(spec, plant, controller)
    ctx = replace(ctx, keep_trajectories=keep_trajectories)
    with tempfile.TemporaryDirectory(prefix="cfsim-sweep-") as tmp:
        store = SweepStore(out if out is not None else tmp)
        done = store.open(spec, flights, {role: entry[1] for role, entry in ctx.fmus.items()})
        todo = [f for f in flights if f.flight_id not in done]
        by_id = {f.flight_id: f for f in todo}
        tasks = []
        for f in todo:
            plant_params, ctrl_params = catalog.split(f.params)
            tasks.append(
                {"flight_id": f.flight_id, "plant_params": plant_params, "controller_params": ctrl_params}
            )
        if engine == "batched" and tasks:
            from harness.sweep.batched import DEFAULT_BATCH_SIZE, batches, check_batchable, lanes_per_batch

            check_batchable(catalog.models)
            workers = dask_local or (1 if scheduler else None) or jobs or cpu_count()
            flown = len(tasks)
            tasks = batches(tasks, lanes_per_batch(ctx.duration_s, batch_size or DEFAULT_BATCH_SIZE), workers)
            if flown / len(tasks) < SMALL_BATCH:
                print(
                    f"sweep: {flown} flights in {len(tasks)} batches: below about {SMALL_BATCH} lanes a "
                    "batch pays more per tick than it saves, and --engine fmi is faster (README, 'Batched "
                    "engine')",
                    file=sys.stderr,
                )
        meter = SweepProgress(len(flights), len(flights) - len(todo), progress)

        def on_result(result: dict[str, Any]) -> None:
            store.write(by_id[result["row"]["flight_id"]], result)
            meter.update(result["row"]["status"] == "completed")

        try:
            if tasks and (dask_local is not None or scheduler is not None):
                run_dask(ctx, tasks, on_result, local_workers=dask_local, scheduler=scheduler)
            elif tasks:
                run_local(ctx, tasks, on_result, jobs, meter.in_flight)
        except KeyboardInterrupt:
            meter.close()
            print(
                f"sweep: interrupted; {meter.skipped + meter.done} of {len(flights)} flights stored",
                file=sys.stderr,
            )
            raise
        meter.close()
        return store.compact()
