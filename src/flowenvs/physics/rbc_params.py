"""Parameters of the convection plant (:class:`RBCParams`; units: docs/units.md)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ._checks import ParamChecker, check_heights
from .rbc_operators import check_wall, check_wall_kinds, is_dynamic

__all__ = ["RBCParams"]


@dataclass(frozen=True)
class RBCParams:
    """Parameters of the convection plant (validated at construction).

    Attributes
    ----------
    Ra, Pr : float
        Rayleigh number (layer depth d) and Prandtl number, both > 0.
    alpha_x, alpha_y : float
        Fundamental wavenumbers (Lx = 2 pi / alpha_x).  ``alpha_y=None`` gives a 2D plant.
    nx, ny : int
        Fourier grid points in x (and y); even, >= 4.  ``ny`` must be given with ``alpha_y``.
    nz : int
        Chebyshev Gauss-Lobatto nodes in z (polynomial degree nz - 1), >= 9.
    dt : float
        Time step in thermal diffusion times.
    scheme : str
        IMEX scheme: ``"sbdf2"``, ``"cnab2"`` or ``"ars443"``.
    sensor_heights : tuple of float
        Heights of the temperature sensor planes, each in (0, 1).
    dealias : float
        Padding factor of the nonlinear products (3/2 rule).
    wall_lower, wall_upper : tuple or None
        Finite walls (docs/robustness.md) of a solid below z = 0 (above z = 1):
        ``(thickness, conductivity_ratio)``, thickness in d, conductivity ratio
        ``k_wall / k_fluid``, both > 0, is a quasi-steady wall (no heat capacity: an exact
        Robin condition per Fourier mode at the fluid interface, see :func:`wall_robin`);
        ``(thickness, conductivity_ratio, diffusivity_ratio)`` adds the wall's heat capacity
        (``diffusivity_ratio = kappa_wall / kappa_fluid``): a dynamic wall with its own heat
        equation on :func:`wall_nodes` Chebyshev nodes (:func:`walled_system`, the state
        layout :class:`WallLayout`).  Two finite walls must be of the same kind.  The outer
        surface carries the actuator temperature (lower wall) or the upper-wall input (0
        without one).  ``Ra`` and the temperature unit stay those of the fluid layer's
        conduction drop.  ``None`` (default): isothermal walls, the temperature imposed at
        the fluid boundary itself.
    """

    Ra: float = 1.0e4
    Pr: float = 7.0
    alpha_x: float = 1.0
    alpha_y: float | None = None
    nx: int = 64
    ny: int | None = None
    nz: int = 33
    dt: float = 4.0e-4
    scheme: str = "sbdf2"
    sensor_heights: tuple = (0.2, 0.5, 0.8)
    dealias: float = 1.5
    wall_lower: tuple | None = None
    wall_upper: tuple | None = None

    def __post_init__(self):
        c = ParamChecker(self)
        bad = c.bad
        c.numbers("Ra", "Pr", "alpha_x", "alpha_y", "nx", "ny", "nz", "dt", "dealias")
        c.positive("Ra", "Pr", "alpha_x", "alpha_y", "dt")
        c.paired("alpha_y", "ny", "y direction")
        c.fourier_sizes("nx", "ny")
        c.chebyshev_nodes("nz", 9)
        c.scheme()
        try:
            object.__setattr__(self, "sensor_heights", check_heights(self.sensor_heights))
        except ValueError as e:
            bad(str(e))
        if self.dealias < 1:
            bad(f"dealias must be >= 1, got {self.dealias}")
        for name in ("wall_lower", "wall_upper"):
            try:
                object.__setattr__(self, name, check_wall(getattr(self, name), name, dynamic=True))
            except ValueError as e:
                bad(str(e))
        try:
            check_wall_kinds(self.wall_lower, self.wall_upper)
        except ValueError as e:
            bad(str(e))

    @property
    def finite_walls(self) -> bool:
        """Whether either wall has a finite thickness/conductivity."""
        return self.wall_lower is not None or self.wall_upper is not None

    @property
    def dynamic_walls(self) -> bool:
        """Whether a wall has its own heat equation (three-entry wall: extra state nodes)."""
        return is_dynamic(self.wall_lower) or is_dynamic(self.wall_upper)

    @property
    def ndim(self) -> int:
        """2 or 3 (space dimensions)."""
        return 2 if self.alpha_y is None else 3

    @property
    def Lx(self) -> float:
        return 2 * np.pi / self.alpha_x

    @property
    def Ly(self) -> float | None:
        return None if self.alpha_y is None else 2 * np.pi / self.alpha_y

    def replace(self, **kw) -> "RBCParams":
        return replace(self, **kw)
