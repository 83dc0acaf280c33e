"""Shared validation of the arguments of the convection linear models (named ValueErrors).

Used by :mod:`flowenvs.linear.rbc_modes`, :mod:`~flowenvs.linear.rbc_stability`,
:mod:`~flowenvs.linear.rbc_statespace`, and by the controllers and the robustness
analysis that take the same arguments.
"""

from __future__ import annotations

import numpy as np

from ..physics._checks import check_heights  # noqa: F401  (one check for the plant and the models)
from ..physics.rbc import check_wall

__all__ = [
    "MIN_NZ",
    "MIN_NZ_MODEL",
    "check_positive",
    "check_nz",
    "check_gain",
    "check_sensor_height",
    "check_k",
    "check_heights",
    "check_walls",
    "check_wall_pair",
    "check_control_interval",
]

MIN_NZ = 9
"""Fewest Chebyshev nodes of the stability analysis (growth rates, thresholds)."""
MIN_NZ_MODEL = 6
"""Fewest Chebyshev nodes of a state-space model (coarse design models of reduced-order
compensators, ``LQGController(model_nz=...)``)."""

ACTUATED_WALLS = {"lower": 0, "upper": 1}


def check_positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


def check_nz(nz, minimum: int = MIN_NZ) -> int:
    if isinstance(nz, bool) or int(nz) != nz or nz < minimum:
        raise ValueError(f"nz must be an integer >= {minimum}, got {nz!r}")
    return int(nz)


def check_gain(K) -> float:
    try:
        v = float(K)
    except (TypeError, ValueError):
        raise ValueError(f"K must be a finite real number, got {K!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"K must be finite, got {K!r}")
    return v


def check_sensor_height(z_s) -> float:
    try:
        v = float(z_s)
    except (TypeError, ValueError):
        raise ValueError(f"z_s must be a height in (0, 1), got {z_s!r}") from None
    if not 0.0 < v < 1.0:
        raise ValueError(f"z_s must lie strictly inside the layer (0, 1), got {z_s!r}")
    return v


def check_k(k) -> float:
    """A horizontal wavenumber of a state-space model: >= 0 (0 is the mean mode)."""
    try:
        v = float(k)
    except (TypeError, ValueError):
        raise ValueError(f"k must be a non-negative number, got {k!r}") from None
    if not np.isfinite(v) or v < 0.0:
        raise ValueError(f"k must be non-negative and finite, got {k!r}")
    return v


def check_walls(walls) -> tuple:
    """The actuated walls: ``"lower"``, ``"upper"`` or both (one input each, in this order)."""
    if isinstance(walls, str):
        walls = (walls,)
    walls = tuple(walls)
    if not walls or any(w not in ACTUATED_WALLS for w in walls) or len(set(walls)) != len(walls):
        raise ValueError(f"walls must be 'lower', 'upper' or both, got {walls!r}")
    return walls


def check_wall_pair(wall_lower, wall_upper) -> tuple:
    """``(wall_lower, wall_upper)`` checked by :func:`flowenvs.physics.rbc.check_wall`:
    each None, quasi-steady ``(thickness, k_ratio)`` or dynamic ``(thickness, k_ratio,
    kappa_ratio)``; two finite walls must be of the same kind."""
    fin = (check_wall(wall_lower, "wall_lower", dynamic=True), check_wall(wall_upper, "wall_upper", dynamic=True))
    kinds = {len(w) for w in fin if w is not None}
    if len(kinds) > 1:
        raise ValueError("wall_lower, wall_upper: both finite walls must be quasi-steady (2 entries) or both dynamic (3)")
    return fin


def check_control_interval(control_interval) -> int:
    if isinstance(control_interval, bool) or int(control_interval) != control_interval or control_interval < 1:
        raise ValueError(f"control_interval must be an integer >= 1, got {control_interval!r}")
    return int(control_interval)
