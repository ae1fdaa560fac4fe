"""`cfsim serve`: the twin as a Crazyflie that cflib scripts and the Crazyflie client fly, over UDP.

Python API (tests, notebooks): ``Server(count, release=..., preset=...)``, ``start()`` binds the sockets,
``step(ms)`` advances the simulated clock without sleeping, ``start_thread(speed)`` paces it to the wall
clock in a thread, ``close()`` stops and finishes the recordings. Users' guide: docs/SERVE.md.
"""

from harness.serve.server import BASE_PORT, MAX_VEHICLES, Server
from harness.serve.vehicle import Vehicle

__all__ = ["BASE_PORT", "MAX_VEHICLES", "Server", "Vehicle"]
