"""The crazyflow case of bench_batch: N drones flown by crazyflow (JAX on the CPU) for the same flight length.

Run by bench_batch.py with the Python of a separate environment that has crazyflow installed (never a
dependency of this project), for example:
    python3 -m venv ../crazyflow-venv && ../crazyflow-venv/bin/pip install crazyflow==0.4.0
    python benchmarks/bench_batch.py --crazyflow ../crazyflow-venv/bin/python
It imports nothing from this repository. Setup: one drone per world, N worlds, state control (crazyflow's
Mellinger port: position at 100 Hz, attitude at 500 Hz), dynamics at 1 kHz with its default integrator. The
setpoint is held per second of flight from the setpoint list given on the command line (x, y, z, yaw per
second; the validation flight's, sampled by bench_batch), so each second is one jitted scan of 1000 steps;
that scan is compiled once before the clock starts. Prints one JSON line: lanes, wall_s, cpu_s (all threads),
peak_rss_mb.
"""

from __future__ import annotations

import json
import resource
import sys
import time


def main(argv: list[str]) -> int:
    n, duration_s = int(argv[0]), float(argv[1])
    setpoints = json.loads(argv[2])  # [[x, y, z, yaw], ...], one per second of flight
    import crazyflow  # noqa: F401 - fail here, clearly, when the environment lacks it
    import jax
    import numpy as np
    from crazyflow.sim import Sim

    sim = Sim(n_worlds=n, n_drones=1, control="state", freq=1000, state_freq=100, device="cpu")
    chunk = 1000
    cmd = np.zeros((n, 1, 16))
    cmd[..., 12] = 1.0  # qw of the yaw attitude; qx..qz zero

    def command(x: float, y: float, z: float, yaw: float) -> np.ndarray:
        cmd[..., 0], cmd[..., 1], cmd[..., 2] = x, y, z
        cmd[..., 11], cmd[..., 12] = np.sin(0.5 * yaw), np.cos(0.5 * yaw)
        return cmd

    sim.reset()
    sim.state_control(command(*setpoints[0]))
    sim.step(chunk)  # compiles the 1000-step scan
    jax.block_until_ready(sim.data.states.pos)
    sim.reset()
    seconds = round(duration_s)
    c0, t0 = time.process_time(), time.perf_counter()
    for k in range(seconds):
        sim.state_control(command(*setpoints[min(k, len(setpoints) - 1)]))
        sim.step(chunk)
    jax.block_until_ready(sim.data.states.pos)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    z = np.asarray(sim.data.states.pos)[..., 2]
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out = {
        "lanes": n,
        "wall_s": wall,
        "cpu_s": cpu,
        "peak_rss_mb": rss_mb,
        "statuses": {"ok": n},
        "flown_s": seconds,
        "final_z_mean_m": float(z.mean()),
        "crazyflow": getattr(sys.modules["crazyflow"], "__version__", "0.4.0"),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
