"""Steady 2D convection rolls of the DNS (the attractor just above onset, and the
initial state of the convection envs up to moderate Ra)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rbc import RBCParams, RBCPlant
from .rbc_operators import check_wall, is_dynamic

__all__ = ["RollState", "steady_rolls"]


@dataclass(frozen=True)
class RollState:
    """A converged steady 2D roll solution on one wavelength ``2 pi / alpha``.

    Attributes
    ----------
    X : (nx//2, 2 nz) complex array
        State of a 2D :class:`RBCPlant` (single member) with ``alpha_x = alpha``; with
        dynamic walls ``(nx//2, layout.size)``, the wall nodes after ``[w | theta]``.
    nusselt : float
        Mean of the wall Nusselt numbers.
    nusselt_walls : tuple
        (lower, upper) wall Nusselt numbers.
    residual : float
        Relative change of the state over the last unit of convergence checks.
    """

    Ra: float
    Pr: float
    alpha: float
    nx: int
    nz: int
    X: np.ndarray = field(repr=False)
    nusselt: float
    nusselt_walls: tuple
    residual: float

    def embed(self, plant: RBCPlant, along: str = "x") -> tuple[np.ndarray, np.ndarray | None]:
        """This roll state as one member's ``(X, Y)`` of ``plant``.

        ``plant`` must have the same nz, and ``alpha`` must be an integer multiple of its
        fundamental wavenumber in the roll direction: rolls varying in x (``along="x"``,
        roll axes parallel to y) or, in 3D, varying in y (``along="y"``).
        """
        p = plant.params
        if plant.nz != self.nz:
            raise ValueError(f"plant has nz={plant.nz}, roll state nz={self.nz}")
        base = p.alpha_x if along == "x" else p.alpha_y
        if base is None:
            raise ValueError("a 2D plant has no y direction")
        r = self.alpha / base
        if abs(r - round(r)) > 1e-9 or round(r) < 1:
            raise ValueError(f"roll wavenumber {self.alpha} is not a multiple of the box's {base}")
        r = int(round(r))
        size = self.X.shape[-1]
        if size != plant.layout.size and size != 2 * self.nz:
            raise ValueError(f"roll state has {size} entries per mode, the plant {plant.layout.size} (other walls)")
        Xs = np.zeros((1,) + plant.mode_shape + (size,), dtype=complex)
        Ys = np.zeros((1,) + plant.mode_shape + (self.nz,), dtype=complex) if p.ndim == 3 else None
        src = self.X
        if p.ndim == 2:
            j = np.arange(src.shape[0])
            keep = j * r < plant.mode_shape[0]
            Xs[0, j[keep] * r] = src[keep]
            return _fill_walls(plant, Xs.reshape(plant.n_modes, -1)), None
        ny, nkx = plant.mode_shape
        j = np.arange(src.shape[0])
        if along == "x":
            keep = j * r < nkx
            Xs[0, 0, j[keep] * r] = src[keep]
        else:
            keep = (j * r < ny // 2)
            Xs[0, j[keep] * r, 0] = src[keep]
            jj = j[keep][1:]
            Xs[0, ny - jj * r, 0] = np.conj(src[jj])
            # the mean flow U of the 2D rolls becomes V in the rotated frame
            Ys[0, 0, 0] = Xs[0, 0, 0, : self.nz]
            Xs[0, 0, 0, : self.nz] = 0.0
        return _fill_walls(plant, Xs.reshape(plant.n_modes, -1)), Ys.reshape(plant.n_modes, -1)


def _fill_walls(plant: RBCPlant, X: np.ndarray) -> np.ndarray:
    """A fluid-only roll state given the wall nodes of ``plant``'s dynamic walls."""
    return X if X.shape[-1] == plant.layout.size else plant.with_wall_nodes(X)


_ROLL_CACHE: dict = {}


def _default_dt(Ra: float) -> float:
    return float(min(1e-3, 1e-3 * np.sqrt(2500.0 / Ra)))


def steady_rolls(
    Ra: float,
    Pr: float,
    alpha: float,
    nz: int | None = None,
    nx: int | None = None,
    *,
    tol: float = 1e-10,
    t_max: float = 200.0,
    dt: float | None = None,
    progress: bool = False,
    wall_lower=None,
    wall_upper=None,
) -> RollState:
    """Converged steady 2D convection rolls of wavenumber ``alpha`` (no control).

    The plant is marched in time from a small single-mode perturbation until the
    relative change of the state per unit time falls below ``tol``; at a fixed point the
    IMEX step is exactly the discrete steady equations, so the result is the steady
    state of the spatial discretisation (independent of ``dt``).  Results are cached in
    memory per arguments.

    Parameters
    ----------
    Ra, Pr, alpha : float
        Rayleigh number (must exceed the onset value at ``alpha``), Prandtl number and
        roll wavenumber (one roll pair per period ``2 pi / alpha``).
    nz, nx : int, optional
        Chebyshev nodes and Fourier points per wavelength (defaults 33 and 32).
    tol : float
        Convergence threshold on ``|dX/dt| / |X|``.
    t_max : float
        Give up (RuntimeError) after this many diffusion times.
    wall_lower, wall_upper : tuple, optional
        Finite walls (as :class:`RBCParams`); default isothermal.  Dynamic walls (three
        entries) have the fixed point of the quasi-steady walls of the same thickness and
        conductivity (the steady fluid state is the same): those rolls are computed first,
        their wall nodes filled with the steady wall temperature, and the dynamic plant is
        marched from there to ``tol``.

    Returns
    -------
    RollState
        With attribute ``nusselt`` (mean of the two walls).
    """
    nz = 33 if nz is None else int(nz)
    nx = 32 if nx is None else int(nx)
    key = (float(Ra), float(Pr), float(alpha), nz, nx, float(tol))
    wall_lower = check_wall(wall_lower, "wall_lower", dynamic=True)
    wall_upper = check_wall(wall_upper, "wall_upper", dynamic=True)
    start = None
    if is_dynamic(wall_lower) or is_dynamic(wall_upper):
        qs = [None if w is None else w[:2] for w in (wall_lower, wall_upper)]
        start = steady_rolls(Ra, Pr, alpha, nz, nx, tol=tol, t_max=t_max, dt=dt, wall_lower=qs[0], wall_upper=qs[1]).X
    if wall_lower is not None or wall_upper is not None:
        key = key + (wall_lower, wall_upper)
    if key in _ROLL_CACHE:
        return _ROLL_CACHE[key]
    if dt is None:
        # today's step where it works (bit for bit); halved on divergence (higher Ra)
        dt = _default_dt(Ra)
        for _ in range(6):
            try:
                st = _march_rolls(Ra, Pr, alpha, nz, nx, tol, t_max, dt, progress, wall_lower, wall_upper, start)
                break
            except _RollsDiverged:
                dt *= 0.5
        else:
            raise RuntimeError(
                f"steady_rolls diverged at Ra={Ra:g}, Pr={Pr:g}, alpha={alpha:g} on {nx} x {nz} down to "
                f"dt={dt * 2:.3g}; give a smaller dt"
            )
    else:
        try:
            st = _march_rolls(Ra, Pr, alpha, nz, nx, tol, t_max, float(dt), progress, wall_lower, wall_upper, start)
        except _RollsDiverged:
            raise RuntimeError(
                f"steady_rolls diverged at Ra={Ra:g}, Pr={Pr:g}, alpha={alpha:g} on {nx} x {nz} with "
                f"dt={dt:g}; try a smaller dt"
            ) from None
    _ROLL_CACHE[key] = st
    return st


class _RollsDiverged(RuntimeError):
    pass


def _march_rolls(Ra, Pr, alpha, nz, nx, tol, t_max, dt, progress, wall_lower, wall_upper, start=None) -> RollState:
    plant = RBCPlant(RBCParams(Ra=Ra, Pr=Pr, alpha_x=alpha, nx=nx, nz=nz, dt=dt, scheme="sbdf2",
                               wall_lower=wall_lower, wall_upper=wall_upper))
    n = plant.nz
    if start is None:
        X = np.zeros((1, plant.n_modes, 2 * n), dtype=complex)
        z = plant.cheb.z
        X[0, 1, n:] = 0.05 * np.sin(np.pi * z)
    else:  # a fluid state (the quasi-steady rolls): the wall nodes are filled by reset
        X = np.asarray(start)[None, :, : 2 * n]
    plant.reset(X)
    check = max(1, int(round(0.05 / dt)))
    steps = 0
    prev = plant.X.copy()
    res = np.inf
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=int(t_max / dt), desc=f"steady rolls Ra={Ra:g}", leave=False)
    try:
        while steps * dt < t_max:
            with np.errstate(all="ignore"):  # a diverging march is caught just below
                plant.step(nsteps=check)
            steps += check
            if bar is not None:
                bar.update(check)
            with np.errstate(all="ignore"):  # a state near overflow has an infinite norm
                norm = np.linalg.norm(plant.X)
                res = np.linalg.norm(plant.X - prev) / (norm * check * dt)
            if not (plant.is_finite().all() and np.isfinite(norm) and np.isfinite(res)):
                raise _RollsDiverged(f"steady_rolls diverged at Ra={Ra}; try a smaller dt")
            prev = plant.X.copy()
            if norm < 1e-8 and steps * dt > 5.0:
                raise RuntimeError(f"no convection at Ra={Ra}, alpha={alpha}: the conduction state is stable")
            if res < tol and norm > 1e-6:
                break
        else:
            raise RuntimeError(f"steady_rolls did not converge within t={t_max} (residual {res:.2e})")
    finally:
        if bar is not None:
            bar.close()
    nu = plant.nusselt()[0]
    st = RollState(
        Ra=float(Ra), Pr=float(Pr), alpha=float(alpha), nx=nx, nz=nz, X=plant.X[0].copy(),
        nusselt=float(nu.mean()), nusselt_walls=(float(nu[0]), float(nu[1])), residual=float(res),
    )
    return st
