"""The Rayleigh-number range of the convection DNS and its resolution presets
(docs/convection-presets.md): grid, step and control interval by Ra, the a-priori
resolution measure and the a-posteriori spectral tails."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .rbc_operators import RA_C

if TYPE_CHECKING:
    from .rbc import RBCParams, RBCPlant

__all__ = ["RA_MAX", "check_rayleigh", "free_fall_time", "Preset", "PRESETS_2D", "PRESETS_3D", "preset_for",
           "nusselt_estimate", "resolution_check", "spectral_tails"]


RA_MAX = {2: 1.0e6, 3: 1.0e5}
"""Largest Rayleigh number of the nonlinear DNS per dimension (the presets below are
validated up to there; docs/convection-presets.md).  The linear plant has no limit."""


def check_rayleigh(Ra: float, ndim: int, what: str = "Ra") -> None:
    """Raise ``ValueError`` when ``Ra`` exceeds :data:`RA_MAX` of the ``ndim``-D DNS."""
    lim = RA_MAX[int(ndim)]
    if not float(Ra) <= lim * (1.0 + 1e-12):
        raise ValueError(
            f"{what}={float(Ra):g} exceeds the supported limit Ra <= {lim:g} of the {ndim}D convection DNS "
            f"(the resolution presets and time steps are validated up to there; docs/convection-presets.md)"
        )


def free_fall_time(Ra: float, Pr: float) -> float:
    """Free-fall time ``d / sqrt(g alpha Delta T d) = 1 / sqrt(Ra Pr)`` in diffusion times."""
    return 1.0 / math.sqrt(float(Ra) * float(Pr))


@dataclass(frozen=True)
class Preset:
    """One row of the resolution table: used for ``Ra <= Ra_max`` (Pr = 7, Lx = 2 pi).

    ``nx`` (= ``ny`` in 3D) Fourier points and ``nz`` Chebyshev nodes, the solver step
    ``dt`` and the control interval (solver steps per env step).  An episode is
    ``episode_steps`` env steps (300: 0.6 diffusion times at the defaults)."""

    Ra_max: float
    nx: int
    nz: int
    dt: float
    control_interval: int
    episode_steps: int = 300

    @property
    def control_dt(self) -> float:
        return self.dt * self.control_interval


PRESETS_2D = (
    Preset(1.5e4, 64, 33, 4.0e-4, 5),  # today's defaults, bit for bit
    Preset(3.0e4, 128, 33, 5.0e-5, 20),
    Preset(6.0e4, 192, 33, 2.5e-5, 30),
    Preset(1.5e5, 256, 49, 1.0e-5, 50),
    Preset(4.0e5, 384, 65, 1.5e-6, 200),
    Preset(1.0e6, 512, 97, 5.0e-7, 400),
)
"""2D presets (Lx = 2 pi).  ``dt``: about half the largest step that survives the first
plume burst from the conduction state (the hardest transient) under zero control in the
measurements of docs/convection-presets.md; the control interval is about half a
free-fall time ``1 / sqrt(Ra Pr)`` of the row's largest Ra."""

PRESETS_3D = (
    Preset(1.5e4, 16, 25, 4.0e-4, 5),  # today's defaults, bit for bit
    Preset(3.0e4, 32, 33, 5.0e-5, 20),
    Preset(1.0e5, 48, 49, 1.0e-5, 50),
)
"""3D presets (Lx = Ly = 2 pi); see :data:`PRESETS_2D`.  The 3e4 row's ``dt`` is set by
saturated inputs, not by the zero-control flow: a full-amplitude, sharp-edged wall pattern
(+-1 per actuator, or the clipped LQG) drives the vertical jets to 2.5-3 times the
speed of the uncontrolled rolls and 1e-4 diverges there (an explicit-advection instability
in the interior, at the peak of the vertical CFL part, at CFL about 0.42-0.56 of
:meth:`RBCPlant.cfl`), 5e-5 passes (docs/convection-presets.md, "3D check").  The first
row is kept bit for bit although its top Ra 1.5e4 diverges under the constant +-1 pattern
(``dt=2e-4, control_interval=10`` passes)."""


def preset_for(Ra: float, ndim: int = 2, Pr: float = 7.0, Lx: float = 2 * math.pi, Ly: float | None = None) -> dict:
    """Resolution and step chosen by ``Ra`` (docs/convection-presets.md).

    Returns a dict with ``nx``, ``nz`` (and ``ny`` in 3D), ``dt``, ``control_interval``,
    ``episode_time`` and the ``row`` (:class:`Preset`).  Rules on top of the table: boxes
    longer than 2 pi get proportionally more Fourier points (rounded up to even; the first
    row keeps its grid whatever the box, as before); ``Pr > 7`` shrinks ``dt`` by
    ``sqrt(7 / Pr)`` (the free-fall velocity ``sqrt(Ra Pr)`` grows) with the control
    interval scaled to keep the same control time; ``Pr <= 7`` keeps the table's step.
    Raises ``ValueError`` above :data:`RA_MAX`.
    """
    check_rayleigh(Ra, ndim)
    table = PRESETS_2D if ndim == 2 else PRESETS_3D
    row = next(r for r in table if float(Ra) <= r.Ra_max * (1 + 1e-12))
    first = row is table[0]

    def points(L):
        if first or L is None or L <= 2 * math.pi * (1 + 1e-9):
            return row.nx
        return int(2 * math.ceil(row.nx * L / (2 * math.pi) / 2))

    dt, ci = row.dt, row.control_interval
    if Pr > 7.0:
        s = math.sqrt(7.0 / float(Pr))
        dt, ci = row.dt * s, max(1, int(round(row.control_interval / s)))
    out = dict(nx=points(Lx), nz=row.nz, dt=dt, control_interval=ci, row=row)
    if ndim == 3:
        out["ny"] = points(Ly if Ly is not None else Lx)
    out["episode_time"] = row.episode_steps * row.control_dt if first else row.episode_steps * ci * dt
    return out


def nusselt_estimate(Ra: float) -> float:
    """A rough Nu(Ra) of 2D convection for the resolution checks: ``0.138 Ra^0.285``
    (Johnston & Doering 2009, 2D, no-slip, fixed temperature), at least 1."""
    return max(1.0, 0.138 * float(Ra) ** 0.285)


BL_NODES_MIN = 4
"""Chebyshev nodes required inside the thermal boundary layer ``1 / (2 Nu)``."""
BL_POINTS_MIN = 1.5
"""Horizontal grid points required per boundary-layer thickness (plume stems), 2D."""
BL_POINTS_MIN_3D = 0.5
"""The same in 3D, where the presets are coarse by necessity (docs/convection-presets.md)."""
TAIL_MAX = 1.0e-4
"""Largest tail of the spectra (last coefficients over the peak) of a resolved state."""


def resolution_check(params: RBCParams, Nu: float | None = None) -> list[str]:
    """A priori resolution measures of a grid for its Ra; returns the failed ones (text).

    ``delta = 1 / (2 Nu)`` with ``Nu`` from :func:`nusselt_estimate` unless given:
    (1) "thermal boundary layer": at least :data:`BL_NODES_MIN` Chebyshev nodes with
    ``0 < z <= delta``; (2) "horizontal resolution": at least :data:`BL_POINTS_MIN`
    (3D: :data:`BL_POINTS_MIN_3D`) Fourier points per ``delta`` in each horizontal direction.  Below onset nothing fails.
    """
    if params.Ra <= RA_C:
        return []
    Nu = nusselt_estimate(params.Ra) if Nu is None else float(Nu)
    delta = 0.5 / Nu
    n = params.nz
    z = 0.5 * (1.0 - np.cos(np.pi * np.arange(n) / (n - 1)))
    nodes = int(np.count_nonzero((z > 0) & (z <= delta)))
    bad = []
    if nodes < BL_NODES_MIN:
        bad.append(
            f"thermal boundary layer: {nodes} Chebyshev nodes inside delta = 1/(2 Nu) = {delta:.3g} "
            f"(Nu ~ {Nu:.2f}), need >= {BL_NODES_MIN} (raise nz)"
        )
    need = BL_POINTS_MIN if params.ndim == 2 else BL_POINTS_MIN_3D
    for name, npts, L in (("nx", params.nx, params.Lx), ("ny", params.ny, params.Ly)):
        if npts is None:
            continue
        per = delta / (L / npts)
        if per < need:
            bad.append(
                f"horizontal resolution: {per:.2f} points of {name} per boundary-layer thickness {delta:.3g}, "
                f"need >= {need} (raise {name})"
            )
    return bad


def spectral_tails(plant: RBCPlant, member: int = 0) -> dict:
    """Tails of the temperature spectra of one member: ``{"fourier": r_x, "chebyshev": r_z}``
    (and ``"fourier_y"`` in 3D), each the largest magnitude among the last two resolved
    coefficients over the peak coefficient (Fourier: max over z of ``|theta_k(z)|``;
    Chebyshev: coefficients of the nodal profiles, max over the modes).  A resolved state
    has tails below :data:`TAIL_MAX` (docs/convection-presets.md)."""
    n = plant.nz
    th = plant.spectral(plant.X[member : member + 1, :, n : 2 * n])[0]  # (*mode_shape, nz): the fluid
    act = plant.fourier.active
    a = np.abs(th) * act[..., None]
    out = {}
    if a.ndim == 3:
        ax, act_x = a.max(axis=(0, 2)), act.any(axis=0)
    else:
        ax, act_x = a.max(axis=-1), act
    last = np.flatnonzero(act_x)[-2:]  # the two highest resolved kx
    out["fourier"] = float(ax[last].max() / max(ax[1:].max(), 1e-300))
    if a.ndim == 3:
        ny = a.shape[0]
        ay, act_y = a.max(axis=(1, 2))[: ny // 2], act.any(axis=1)[: ny // 2]  # ky >= 0
        last = np.flatnonzero(act_y)[-2:]
        out["fourier_y"] = float(ay[last].max() / max(ay[1:].max(), 1e-300))
    N = n - 1
    j = np.arange(n)
    T = np.cos(np.pi * np.outer(j, j) / N)
    w = np.ones(n)
    w[[0, -1]] = 0.5
    c = (T * w) @ th.reshape(-1, n).T * (2.0 / N)  # (n, modes): Chebyshev coefficients
    c[[0, -1]] *= 0.5
    cz = np.abs(c).max(axis=1)
    out["chebyshev"] = float(cz[-2:].max() / max(cz.max(), 1e-300))
    return out
