"""Per-lane state containers: every per-lane value is a numpy array whose first axis is the lane.

A lane that stops (diverged, finished, model error) is dropped from every array at once (`keep`), so the
remaining lanes pay nothing for it. Values shared by all lanes are kept as Python or numpy scalars, never as
arrays, so `keep` can tell the two apart by type alone.
"""

from __future__ import annotations

import numpy as np


class Lanes:
    """Base of every batch object: `keep(index)` selects lanes in all array attributes, recursively."""

    def keep(self, index: np.ndarray) -> None:
        for name, value in vars(self).items():
            setattr(self, name, _select(value, index))


def _select(value, index: np.ndarray):
    """value with its per-lane arrays (also inside lists, tuples, dicts and Lanes) reduced to index."""
    if isinstance(value, np.ndarray):
        return value[index] if value.ndim >= 1 else value
    if isinstance(value, Lanes):
        value.keep(index)
        return value
    if isinstance(value, (list, tuple)):
        return type(value)(_select(v, index) for v in value)
    if isinstance(value, dict):
        return {k: _select(v, index) for k, v in value.items()}
    return value


def where(mask: np.ndarray | None, new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """new on the lanes of mask, old elsewhere; mask None means every lane."""
    return new if mask is None else np.where(mask, new, old)


def column(values: list, dtype: type) -> np.ndarray:
    """One value per lane as an array (Python floats round to float32 exactly as np.float32(value) does)."""
    return np.array(values, dtype=dtype)
