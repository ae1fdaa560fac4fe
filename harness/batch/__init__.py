"""The batched engine: N Crazyflie flights at once, each lane bit-identical to the scalar models.

`run_batch(configs)` flies a list of LaneConfig and returns one LaneResult per config, for every plant
preset. Modules: plant.py (the paper's plant over lanes), effects.py (the plant with the plant effects of
literature and best), twin.py (the firmware twin over lanes; its PIDs and filters are the twin's own kernels),
compiled.py (the models' kernels compiled with numba and their lane loops), vlibm.py (glibc's math functions
per lane), metrics.py (RMSE against a log, max tilt and speed, saturation time), engine.py (the loop).
"""

from harness.batch.engine import RECORD_COLUMNS, LaneConfig, LaneResult, run_batch, schedule_of

__all__ = ["LaneConfig", "LaneResult", "RECORD_COLUMNS", "run_batch", "schedule_of"]
