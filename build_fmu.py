"""Build dist/CrazyfliePlant.fmu and dist/CrazyflieController.fmu from fmu_src/ (same as `cfsim build`)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness.build import build_all  # noqa: E402

if __name__ == "__main__":
    for path in build_all():
        print(path.relative_to(Path(__file__).resolve().parent))
