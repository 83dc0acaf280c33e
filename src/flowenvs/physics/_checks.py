"""Shared validation of the plants' parameter dataclasses (named ValueErrors)."""

from __future__ import annotations

import numpy as np

from ..core.imex import PUBLIC_SCHEMES


class ParamChecker:
    """Checks one parameter object; every failure is a ValueError naming the class."""

    def __init__(self, obj):
        self.obj = obj
        self.owner = type(obj).__name__

    def bad(self, msg):
        raise ValueError(f"{self.owner}: {msg}")

    def numbers(self, *names):
        """Each named field is None or a real number (not a bool, not a string)."""
        for name in names:
            v = getattr(self.obj, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating))):
                self.bad(f"{name} must be a number, got {v!r}")

    def positive(self, *names):
        """Each named field (unless None) is positive and finite."""
        for name in names:
            v = getattr(self.obj, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                self.bad(f"{name} must be positive and finite, got {v!r}")

    def fourier_sizes(self, *names):
        for name in names:
            v = getattr(self.obj, name)
            if v is not None and (int(v) != v or v < 4 or v % 2):
                self.bad(f"{name} must be an even integer >= 4 (too few modes), got {v!r}")

    def chebyshev_nodes(self, name, minimum):
        v = getattr(self.obj, name)
        if int(v) != v or v < minimum:
            self.bad(f"{name} must be an integer >= {minimum} (too few Chebyshev nodes), got {v!r}")

    def paired(self, a, b, what):
        if (getattr(self.obj, a) is None) != (getattr(self.obj, b) is None):
            self.bad(f"give both {a} and {b} for a 3D plant, or neither for 2D ({what})")

    def scheme(self, name="scheme"):
        v = getattr(self.obj, name)
        if v not in PUBLIC_SCHEMES:
            self.bad(f"scheme must be one of {PUBLIC_SCHEMES}, got {v!r}")


def check_heights(heights) -> tuple:
    """Sensor heights: a non-empty sequence inside (0, 1), returned as a tuple of floats (a
    ValueError naming ``sensor_heights`` and the value otherwise)."""
    try:
        hs = np.atleast_1d(np.asarray(heights, dtype=float))
    except (TypeError, ValueError):
        hs = np.zeros(0)
    if hs.ndim != 1 or hs.size == 0 or np.any(~np.isfinite(hs)) or np.any(hs <= 0) or np.any(hs >= 1):
        raise ValueError(f"sensor_heights must be a non-empty sequence of heights in (0, 1), got {heights!r}")
    return tuple(float(h) for h in hs)
