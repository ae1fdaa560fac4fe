"""Mappings that connect FMUs whose variable names differ from the contract (docs/ARCHITECTURE.md,
"Same-named output and
input are connected by default ... Otherwise it needs a mapping").

Two forms:
- a small JSON table: {"plant": {"m1": "pwm_1", ...}, "controller": {"x": "pos_x", ...}}, contract name ->
  the FMU's name; a flat table without the role keys renames plant variables (the layout of
  harness/compliance/fixture_sources/c_plant/renamed_variables.json); keys starting with "_" are comments;
- an SSP 1.0 archive (read by harness.cosim.ssp): its connections give the renaming, and it also names the
  FMUs.
"""

from __future__ import annotations

import json
from pathlib import Path

ROLES = ("plant", "controller")


def _table(data: object, path: Path) -> dict[str, dict[str, str]]:
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a mapping table must be a JSON object")
    if any(k in data for k in ROLES):
        unknown = [k for k in data if k not in ROLES and not k.startswith("_")]
        if unknown:
            raise ValueError(f"{path}: unknown key(s) {', '.join(unknown)}; use 'plant' and 'controller'")
        tables = {role: data.get(role, {}) for role in ROLES}
    else:
        tables = {"plant": data, "controller": {}}
    out: dict[str, dict[str, str]] = {}
    for role, table in tables.items():
        if not isinstance(table, dict):
            raise ValueError(f"{path}: '{role}' must map contract names to variable names")
        clean = {k: v for k, v in table.items() if not k.startswith("_")}
        bad = [k for k, v in clean.items() if not isinstance(v, str)]
        if bad:
            raise ValueError(f"{path}: {role} mapping of {', '.join(bad)} is not a variable name")
        out[role] = clean
    return out


def load_mapping(
    path: str | Path, extract_to: Path | None = None
) -> tuple[dict[str, dict[str, str]], Path | None, Path | None]:
    """Read a mapping; return (mapping, plant FMU, controller FMU).

    FMUs come only from an SSP, extracted into `extract_to` (without it, the SSP's connections are read and
    no FMU is returned)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"mapping file not found: {path}")
    if path.suffix.lower() == ".ssp":
        from harness.cosim.ssp import plant_mapping, read_system_ssp

        plant, controller, connections = read_system_ssp(path, extract_to)
        mapping = {"plant": plant_mapping(connections), "controller": {}}
        return (mapping, plant, controller) if extract_to else (mapping, None, None)
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable JSON mapping table ({exc})") from None
    return _table(data, path), None, None
