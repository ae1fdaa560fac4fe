"""The optional rerun-sdk: imported only when a recording is written, with a clear message when missing."""

from __future__ import annotations

from types import ModuleType

INSTALL_HINT = "pip install 'crazyflie-fmi-twin[view]' (or: pip install rerun-sdk)"


class MissingViewExtra(ValueError):
    """rerun-sdk is not installed; a ValueError so that the command line reports it with exit status 2."""


def rerun() -> ModuleType:
    """The rerun module, or MissingViewExtra naming how to install it."""
    try:
        import rerun as rr
    except ImportError:
        raise MissingViewExtra(
            f"writing a rerun recording needs the optional extra 'view' (rerun-sdk): {INSTALL_HINT}"
        ) from None
    return rr
