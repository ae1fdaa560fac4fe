"""Speed measurements of the co-simulation: benchmark, floor FMUs, per-tick profile, references.

In a plain checkout (no `pip install -e .`) the model packages live in fmu_src/; importing this package
appends that folder to sys.path so the benchmark measures the same code either way.
"""

import importlib.util
import sys
from pathlib import Path

if any(importlib.util.find_spec(name) is None for name in ("crazyflie_plant", "crazyflie_twin")):
    sys.path.append(str(Path(__file__).resolve().parents[1] / "fmu_src"))
