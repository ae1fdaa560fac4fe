"""Flights to watch: the vehicle's pose and geometry (geometry.py, no rerun needed), rerun recordings of
flights (recording.py) and a live stream for a server (live.py). rerun-sdk is the optional extra `view`;
only recording.py and live.py need it, and they say how to install it when it is missing (sdk.py)."""
