"""Validation against the paper's 230 s flight: configurations, flight logs, typed metrics, runs, the report
and its tables."""
