"""params.json: fitted plant parameters and where they came from.

Format (version 1), a JSON object:
    {
      "format": "cfsim-params/1",
      "preset": "literature",          # the plant preset the values apply to
      "release": "2023.11",            # the controller release the fit flew with
      "values": {"drag_scale": 2.7, "tau_motor": 0.083, "j_rotor": 1.1e-7},   # plant parameter -> value
      "provenance": {                  # informative; not read back
        "tool": "cfsim identify", "date": "2026-12-15T12:00:00Z", "logs": [...], "fit": [...],
        "bounds": {...}, "start": "paper", "noise_floor": {...}, "standard_errors": {...},
        "standard_errors_inflated": {...}, "correlation": [[...]], "rmse_in_sample": {...},
        "cross_validation": {...}, "warnings": [...]
      }
    }
"values" may hold any plant parameter (crazyflie_plant.params), also ones set by hand; `cfsim run`,
`cfsim validate` and `cfsim build --params` apply them on top of "preset".
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from harness.files import write_atomically

FORMAT = "cfsim-params/1"


def write_params(
    path: str | Path, preset: str, release: str, values: dict[str, Any], provenance: dict[str, Any]
) -> None:
    """Write params.json atomically (a failed write leaves an earlier file as it was)."""
    path = Path(path)
    doc = {"format": FORMAT, "preset": preset, "release": release, "values": values, "provenance": provenance}
    write_atomically(path, json.dumps(doc, indent=1, default=_plain) + "\n")


def _plain(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to params.json")


def read_params(path: str | Path) -> dict[str, Any]:
    """{"preset", "release", "values", "provenance"} of a params.json, checked; ValueError naming the
    problem."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except OSError as err:
        raise ValueError(f"{path}: cannot read: {err.strerror}") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON: {err}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f'{path}: not a params file (needs "format": "{FORMAT}")')
    values = doc.get("values")
    if not isinstance(values, dict):
        raise ValueError(f'{path}: "values" must be an object of plant parameter -> value')
    from crazyflie_plant.params import FIELD_NAMES, params_for_preset

    unknown = sorted(set(values) - set(FIELD_NAMES))
    if unknown:
        raise ValueError(f"{path}: unknown plant parameter(s): {', '.join(unknown)}")
    for name, v in values.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{path}: {name} = {v!r} is not finite")
    preset = doc.get("preset", "best")
    try:
        params_for_preset(preset, **values)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
    provenance = doc.get("provenance") if isinstance(doc.get("provenance"), dict) else {}
    return {"preset": preset, "release": doc.get("release"), "values": values, "provenance": provenance}
