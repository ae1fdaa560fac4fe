"""A sweep's output directory: the manifest, one Parquet part per finished flight, the compacted table.

    DIR/manifest.json          the spec, the FMUs' SHA-256, the design and every flight (id, index, values)
    DIR/parts/<id>.parquet     one row per finished flight, written to a temporary name and renamed, so a
                               part is either complete or absent (a SIGKILL loses only flights in flight)
    DIR/trajectories/<id>.csv  the flight's samples (with --keep-trajectories), and its <id>.json sidecar
    DIR/results.parquet        all rows of the current spec in design order, rewritten at the end

Resuming is re-running the same command: flights whose part exists are skipped. A part is looked up by the
flight's id (a hash of its values and the spec's inputs), so extending a grid reuses the flights already
flown. Results of other FMUs are never mixed in: a directory whose manifest names other FMU contents is
refused.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from harness.files import tmp_name, write_atomically
from harness.sweep.spec import Flight, SweepSpec

MANIFEST = "manifest.json"
RESULTS = "results.parquet"
ROW_KEYS = ("index", "flight_id", "scenario")


class SweepStore:
    def __init__(self, out_dir: str | Path) -> None:
        self.dir = Path(out_dir)
        self.parts = self.dir / "parts"
        self.trajectories = self.dir / "trajectories"

    # ------------------------------------------------------------------ setup and resume
    def open(self, spec: SweepSpec, flights: list[Flight], fmu_digests: dict[str, str]) -> set[str]:
        """Create or reopen the directory for this spec; return the ids of the flights already done."""
        self.parts.mkdir(parents=True, exist_ok=True)
        old = self.manifest() if (self.dir / MANIFEST).is_file() else None
        if old is not None and old.get("fmus") != fmu_digests:
            raise ValueError(
                f"{self.dir}: its flights were flown with other FMUs ({_describe(old.get('fmus'))}, now "
                f"{_describe(fmu_digests)}); use a new --out directory"
            )
        for stale in self.parts.glob(".*.tmp"):  # parts a killed run did not finish renaming
            stale.unlink(missing_ok=True)
        manifest = {
            "spec_file": Path(spec.source).name,
            "spec_text": spec.text,
            "spec_digest": spec.digest(),
            "fmus": fmu_digests,
            "design": spec.design,
            "grid": spec.grid,
            "sample": spec.sample,
            "varied": spec.varied_names,
            "scenarios": [name for name, _ in spec.scenarios],
            "log": spec.log.name if spec.log else None,
            "flights": [
                {"flight_id": f.flight_id, "index": f.index, "scenario": f.scenario} for f in flights
            ],
        }
        write_atomically(
            self.dir / MANIFEST, (json.dumps(manifest, indent=1, default=_jsonable) + "\n").encode()
        )
        return self.done_ids()

    def manifest(self) -> dict[str, Any]:
        path = self.dir / MANIFEST
        try:
            return json.loads(path.read_text())
        except FileNotFoundError:
            raise ValueError(f"{self.dir}: not a sweep directory (no {MANIFEST})") from None

    def done_ids(self) -> set[str]:
        return {p.stem for p in self.parts.glob("*.parquet")}

    # ------------------------------------------------------------------ writing
    def write(self, flight: Flight, result: dict[str, Any]) -> None:
        """Store one finished flight: the trajectory first, then its row (the row marks it done)."""
        import pandas as pd

        if result.get("trajectory") is not None:
            self.trajectories.mkdir(exist_ok=True)
            csv_text, sidecar = result["trajectory"]
            write_atomically(self.trajectories / f"{flight.flight_id}.json", sidecar.encode())
            write_atomically(self.trajectories / f"{flight.flight_id}.csv", csv_text.encode())
        row = {"index": flight.index, "scenario": flight.scenario, **flight.varied, **result["row"]}
        part = self.parts / f"{flight.flight_id}.parquet"
        tmp = tmp_name(part)
        pd.DataFrame([row]).to_parquet(tmp, index=False)
        os.replace(tmp, part)

    # ------------------------------------------------------------------ reading
    def table(self):
        """The rows of the current manifest's flights, in design order (from the parts)."""
        import pandas as pd

        flights = self.manifest()["flights"]
        frames = []
        for f in flights:
            part = self.parts / f"{f['flight_id']}.parquet"
            if part.is_file():
                frame = pd.read_parquet(part)
                frame["index"], frame["scenario"] = f["index"], f["scenario"]
                frames.append(frame)
        if not frames:
            return pd.DataFrame(columns=list(ROW_KEYS))
        return pd.concat(frames, ignore_index=True).sort_values("index", kind="stable").reset_index(drop=True)

    def compact(self):
        """Write results.parquet from the parts (atomically) and return the table."""
        frame = self.table()
        tmp = tmp_name(self.dir / RESULTS)
        frame.to_parquet(tmp, index=False)
        os.replace(tmp, self.dir / RESULTS)
        return frame

    def results(self):
        """The compacted table if it is current, else the parts read afresh (a sweep still running)."""
        import pandas as pd

        path = self.dir / RESULTS
        if path.is_file() and path.stat().st_mtime >= max(
            (p.stat().st_mtime for p in self.parts.glob("*.parquet")), default=0.0
        ):
            return pd.read_parquet(path)
        return self.table()


def _describe(digests: dict[str, str] | None) -> str:
    return ", ".join(f"{k} {v[:12]}" for k, v in (digests or {}).items()) or "unknown"


def _jsonable(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    raise TypeError(f"cannot write {value!r} to the manifest")
