"""Linear stability of the Rayleigh-Benard conduction state, with and without feedback.

Units (docs/units.md): length d (the layer depth, walls at z = 0 and z = 1), time
d^2/kappa (thermal diffusion time), temperature Delta T.  ``Ra`` is based on the
depth d, so the uncontrolled rigid-rigid layer goes unstable at Ra_c = 1707.762,
k_c = 3.1163.

Everything here is built from :func:`flowenvs.physics.rbc.wtheta_system`, the very
collocation operators that the DNS advances implicitly, so the eigenvalues below are
those of the small-amplitude DNS (the spatial discretisation, not a separate model).
For one horizontal wavenumber ``k`` the perturbation ``[w(z_j), theta(z_j)]`` obeys

    d/dt lap w = Pr lap^2 w - Pr Ra k^2 theta,      w = dw/dz = 0 at z = 0, 1,
    d/dt theta = lap theta + w,                     theta(1) = 0,

with ``lap = d^2/dz^2 - k^2``, and at the lower wall either ``theta(0) = 0`` (no
actuation) or the proportional feedback law of the actuator on one sensor plane,

    theta(0) = -K theta(z_s).

The growth rates ``sigma`` (perturbations ~ exp(sigma t)) are the eigenvalues of the
operator restricted to the subspace that satisfies the homogeneous boundary rows
(:meth:`flowenvs.core.imex.BlockSystem.reduced`).

Finite walls (``wall_lower`` / ``wall_upper`` keywords, docs/robustness.md): a pair
``(thickness, k_wall / k_fluid)`` is the DNS's quasi-steady wall (a Robin row per mode);
a triple ``(thickness, k_wall / k_fluid, kappa_wall / kappa_fluid)`` is a dynamic wall
with its own heat equation (extra nodal unknowns, linear models only).  ``discrete_model``
also takes an ``actuator_lag`` (first-order, exact per solver step).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
import scipy.linalg
from scipy.optimize import brentq, minimize_scalar

from ..core.chebyshev import ChebyshevGrid
from ..core.imex import BlockSystem
from ..physics.rbc import RA_C, check_wall, wall_robin, wtheta_system

__all__ = [
    "growth_rate",
    "critical_rayleigh",
    "feedback_system",
    "proportional_threshold",
    "neutral_rayleigh",
]

_MIN_NZ = 9
_MIN_NZ_MODEL = 6  # state-space models: coarse design models (reduced-order compensators)


# ----------------------------------------------------------------------------- validation
def _check_positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


def _check_nz(nz, minimum: int = _MIN_NZ) -> int:
    if isinstance(nz, bool) or int(nz) != nz or nz < minimum:
        raise ValueError(f"nz must be an integer >= {minimum}, got {nz!r}")
    return int(nz)


def _check_gain(K) -> float:
    try:
        v = float(K)
    except (TypeError, ValueError):
        raise ValueError(f"K must be a finite real number, got {K!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"K must be finite, got {K!r}")
    return v


def _check_zs(z_s) -> float:
    try:
        v = float(z_s)
    except (TypeError, ValueError):
        raise ValueError(f"z_s must be a height in (0, 1), got {z_s!r}") from None
    if not 0.0 < v < 1.0:
        raise ValueError(f"z_s must lie strictly inside the layer (0, 1), got {z_s!r}")
    return v


@lru_cache(maxsize=16)
def _grid(nz: int) -> ChebyshevGrid:
    return ChebyshevGrid(nz, 0.0, 1.0)


# ----------------------------------------------------------------------------- operators
def _build(Ra: float, Pr: float, k: float, K: float, z_s: float, nz: int, walls=(None, None)) -> BlockSystem:
    """Unvalidated :func:`feedback_system` (accepts Ra = 0)."""
    cheb = _grid(nz)
    base, rows = _system(Ra, Pr, k, nz, walls)
    n = cheb.n
    C = base.C.copy()
    if K != 0.0:
        # actuator row: theta(0) + K theta(z_s) = 0, the interpolation row in the theta block
        P = cheb.interpolation_matrix([z_s])[0]
        if walls[0] is None:
            C[0, n + cheb.lower, n:2 * n] += K * P
        elif len(walls[0]) == 3:  # dynamic wall: its outer node is at -K theta(z_s)
            C[0, rows[0], n:2 * n] += K * P
        else:  # finite wall: the outer surface is at -K theta(z_s); row a theta - b theta' = g u
            g = float(wall_robin(k, walls[0])[2])
            C[0, n + cheb.lower, n:] += g * K * P
    return BlockSystem(M=base.M, L=base.L, C=C, constraint=base.constraint.copy())


def _walls(wall_lower, wall_upper) -> tuple:
    fin = (check_wall(wall_lower, "wall_lower", dynamic=True), check_wall(wall_upper, "wall_upper", dynamic=True))
    kinds = {len(w) for w in fin if w is not None}
    if len(kinds) > 1:
        raise ValueError("wall_lower, wall_upper: both finite walls must be quasi-steady (2 entries) or both dynamic (3)")
    return fin


def _wall_nodes(nz: int) -> int:
    """Chebyshev nodes of a dynamic wall."""
    return max(9, (nz + 1) // 2)


def _system(Ra: float, Pr: float, k: float, nz: int, fin=(None, None)):
    """The (w, theta) system of one mode, extended by dynamic walls if ``fin`` has any.

    Returns ``(BlockSystem, rows)`` with ``rows = (lower, upper)`` the constraint rows
    whose right-hand side is that wall's input: the theta wall node (isothermal or
    quasi-steady wall) or the outer node of a dynamic wall.

    A dynamic wall ``(d, kappa, alpha)`` has its own nodal unknowns ``theta_w`` on a
    Chebyshev grid of :func:`_wall_nodes` points over ``[-d, 0]`` (lower) or ``[1, 1 + d]``
    (upper), appended after ``[w | theta]``, with ``M = I`` and
    ``L = alpha (D_w^2 - k^2)`` (``alpha`` the diffusivity ratio: time is the fluid's
    diffusion time).  Rows: outer node ``theta_w = u``; wall interface node
    ``theta_w = theta`` (temperature continuity); the fluid's theta wall row becomes the
    flux continuity ``theta' = kappa theta_w'``.
    """
    cheb = _grid(nz)
    n = cheb.n
    q = k * k
    dyn = [w is not None and len(w) == 3 for w in fin]
    if not any(dyn):
        sysm = wtheta_system(Ra, Pr, np.array([q]), cheb, *fin)
        return sysm, (n + cheb.lower, n + cheb.upper)
    base = wtheta_system(Ra, Pr, np.array([q]), cheb)
    nw = _wall_nodes(nz)
    sizes = [2 * n] + [nw for d in dyn if d]
    N = sum(sizes)
    M = np.zeros((1, N, N))
    L = np.zeros_like(M)
    C = np.zeros_like(M)
    con = np.zeros((1, N), dtype=bool)
    M[0, :2 * n, :2 * n] = base.M[0]
    L[0, :2 * n, :2 * n] = base.L[0]
    C[0, :2 * n, :2 * n] = base.C[0]
    con[0, :2 * n] = base.constraint[0]
    rows = [n + cheb.lower, n + cheb.upper]
    off = 2 * n
    D = cheb.D
    for side, wall in enumerate(fin):
        if wall is None:
            continue
        d, kappa, alpha = wall
        g = ChebyshevGrid(nw, -d, 0.0) if side == 0 else ChebyshevGrid(nw, 1.0, 1.0 + d)
        sl = slice(off, off + nw)
        M[0, sl, sl] = np.eye(nw)
        L[0, sl, sl] = alpha * (g.D2 - q * np.eye(nw))
        outer, inner = (off + g.lower, off + g.upper) if side == 0 else (off + g.upper, off + g.lower)
        fl = n + (cheb.lower if side == 0 else cheb.upper)  # the fluid's theta wall node
        C[0, outer, outer] = 1.0
        C[0, inner, inner] = 1.0
        C[0, inner, fl] = -1.0
        C[0, fl, :] = 0.0
        C[0, fl, n:2 * n] = D[fl - n]
        C[0, fl, sl] -= kappa * g.D[(inner - off)]
        con[0, [outer, inner]] = True
        rows[side] = outer
        off += nw
    return BlockSystem(M=M, L=L, C=C, constraint=con), tuple(rows)


def feedback_system(Ra, Pr, k, K=0.0, z_s=0.5, nz=33, *, wall_lower=None, wall_upper=None) -> BlockSystem:
    """Linearised (w, theta) system of one wavenumber with proportional wall feedback.

    The lower-wall (actuator) boundary row of :func:`~flowenvs.physics.rbc.wtheta_system`
    is replaced by the closed-loop law ``theta(0) + K theta(z_s) = 0``, with
    ``theta(z_s)`` the Chebyshev interpolant at the sensor height.  ``K = 0`` gives the
    uncontrolled system (``theta(0) = 0``) exactly.

    Parameters
    ----------
    Ra : float
        Rayleigh number based on the layer depth d, > 0.
    Pr : float
        Prandtl number, > 0.
    k : float
        Horizontal wavenumber in units of 1/d, > 0.
    K : float, optional
        Proportional gain (dimensionless: wall temperature per sensed temperature).
        Positive K opposes the sensed temperature.
    z_s : float, optional
        Sensor height in units of d, strictly inside (0, 1).
    nz : int, optional
        Chebyshev Gauss-Lobatto nodes in z, >= 9.
    wall_lower, wall_upper : (thickness, conductivity_ratio), optional
        Finite (quasi-steady) walls, see :func:`flowenvs.physics.rbc.wall_robin`; with a
        finite lower wall the feedback sets its outer surface, ``u = -K theta(z_s)``.

    Returns
    -------
    BlockSystem
        One mode, unknowns ``[w(z_j), theta(z_j)]``; its :meth:`~BlockSystem.eigenvalues`
        are growth rates in units of kappa/d^2.

    Raises
    ------
    ValueError
        On non-positive Ra, Pr or k, non-finite K, ``z_s`` outside (0, 1) or ``nz < 9``.
    """
    Ra = _check_positive("Ra", Ra)
    Pr = _check_positive("Pr", Pr)
    k = _check_positive("k", k)
    K = _check_gain(K)
    z_s = _check_zs(z_s)
    nz = _check_nz(nz)
    return _build(Ra, Pr, k, K, z_s, nz, _walls(wall_lower, wall_upper))


def _pencil(Pr: float, k: float, K: float, z_s: float, nz: int, walls=(None, None)):
    """``(A0, A1)`` with ``A0 + Ra A1`` the reduced operator of :meth:`BlockSystem.reduced`.

    The boundary rows, hence the constrained basis ``Z`` and ``E M Z``, do not depend on
    Ra, and ``L`` is affine in Ra, so the reduced operator is affine in Ra too.
    """
    s0 = _build(0.0, Pr, k, K, z_s, nz, walls)
    s1 = _build(1.0, Pr, k, K, z_s, nz, walls)
    con = s0.constraint[0]
    E = ~con
    Z = scipy.linalg.null_space(s0.C[0][con])
    MZ = s0.M[0][E] @ Z
    rhs = np.concatenate([s0.L[0][E] @ Z, (s1.L[0] - s0.L[0])[E] @ Z], axis=1)
    sol = np.linalg.solve(MZ, rhs)
    m = Z.shape[1]
    return sol[:, :m], sol[:, m:]


def _leading(ev: np.ndarray) -> complex:
    """Eigenvalue of largest real part; of a conjugate pair, the one with imag >= 0."""
    re = ev.real
    top = re.max()
    tie = np.abs(re - top) <= 1e-10 * max(1.0, abs(top))
    cand = ev[tie]
    return complex(cand[np.argmax(cand.imag)])


# ----------------------------------------------------------------------------- growth rate
def growth_rate(Ra, Pr, k, nz=33, *, wall_lower=None, wall_upper=None) -> complex:
    """Leading eigenvalue of the uncontrolled linearised conduction state.

    Parameters
    ----------
    Ra : float
        Rayleigh number based on the layer depth d, > 0.
    Pr : float
        Prandtl number, > 0.
    k : float
        Horizontal wavenumber in units of 1/d, > 0.
    nz : int, optional
        Chebyshev Gauss-Lobatto nodes in z, >= 9.

    Returns
    -------
    complex
        The eigenvalue ``sigma`` with the largest real part (perturbations grow as
        ``exp(sigma t)``), in units of kappa/d^2 (inverse thermal diffusion times).
        Walls are no-slip with ``theta = 0`` on both (no actuation), or, with
        ``wall_lower`` / ``wall_upper`` = ``(thickness, conductivity_ratio)``, finite
        quasi-steady walls with ``theta = 0`` on their outer surfaces.

    Raises
    ------
    ValueError
        On non-positive Ra, Pr or k, or ``nz < 9``.

    Examples
    --------
    >>> growth_rate(1708.0, 1.0, 3.117).real  # doctest: +ELLIPSIS
    0.00181255...
    """
    sysm = feedback_system(Ra, Pr, k, K=0.0, nz=nz, wall_lower=wall_lower, wall_upper=wall_upper)
    return _leading(sysm.eigenvalues(0))


# ----------------------------------------------------------------------------- thresholds
def _first_crossing(A0, A1, Ra_min=10.0, Ra_max=1e7, ratio=1.15):
    """Smallest Ra at which ``max Re eig(A0 + Ra A1)`` crosses zero.

    Scans a geometric grid from ``Ra_min`` (after checking Ra = 0) and refines the first
    sign change with Brent's method.  Returns ``(Ra, sigma)`` with ``sigma`` the leading
    eigenvalue there; ``Ra = 0`` if unstable without buoyancy, ``inf`` if never unstable
    below ``Ra_max``.
    """

    def lead(Ra):
        return _leading(np.linalg.eigvals(A0 + Ra * A1))

    def f(Ra):
        return lead(Ra).real

    s0 = lead(0.0)
    if s0.real >= 0.0:
        return 0.0, s0
    lo = 0.0
    Ra = Ra_min
    while Ra <= Ra_max:
        fr = f(Ra)
        if fr >= 0.0:
            root = brentq(f, lo, Ra, xtol=1e-12, rtol=4 * np.finfo(float).eps, maxiter=200)
            return float(root), lead(root)
        lo = Ra
        Ra *= ratio
    return np.inf, complex(np.nan)


def neutral_rayleigh(k, K=0.0, z_s=0.5, Pr=7.0, nz=33, *, wall_lower=None, wall_upper=None) -> tuple[float, float]:
    """Smallest Rayleigh number at which wavenumber ``k`` goes unstable under feedback.

    Parameters
    ----------
    k : float
        Horizontal wavenumber in units of 1/d, > 0.
    K, z_s, Pr, nz
        As in :func:`proportional_threshold`.
    wall_lower, wall_upper : (thickness, conductivity_ratio), optional
        Finite walls (as :func:`feedback_system`).

    Returns
    -------
    Ra : float
        Neutral Rayleigh number (layer depth d); ``0.0`` if the loop is unstable even
        without buoyancy, ``inf`` if no instability is found below Ra = 1e7.
    omega : float
        ``|Im sigma|`` of the neutral eigenvalue, in units of kappa/d^2 (0 for a
        stationary onset).
    """
    k = _check_positive("k", k)
    K = _check_gain(K)
    z_s = _check_zs(z_s)
    Pr = _check_positive("Pr", Pr)
    nz = _check_nz(nz)
    Ra, s = _first_crossing(*_pencil(Pr, k, K, z_s, nz, _walls(wall_lower, wall_upper)))
    return Ra, (abs(s.imag) if np.isfinite(Ra) else np.nan)


def critical_rayleigh(Pr=7.0, nz=33, *, wall_lower=None, wall_upper=None, k_bounds=(2.5, 4.0)) -> tuple[float, float]:
    """Critical Rayleigh number and wavenumber of the uncontrolled rigid-rigid layer.

    For each wavenumber the neutral Ra (``Re sigma = 0``) is found with Brent's method,
    and the neutral curve is minimised over k with a bounded scalar minimisation.  The
    onset is stationary (exchange of stabilities), so Ra_c does not depend on Pr; the
    argument is kept so that the independence can be checked.

    Parameters
    ----------
    Pr : float, optional
        Prandtl number, > 0.
    nz : int, optional
        Chebyshev Gauss-Lobatto nodes in z, >= 9.
    wall_lower, wall_upper : (thickness, conductivity_ratio), optional
        Finite walls (as :func:`feedback_system`); ``Ra`` is then based on the fluid
        layer's conduction temperature drop.
    k_bounds : (float, float), optional
        Interval searched for the minimum of the neutral curve (poorly conducting walls
        move it towards k = 0).

    Returns
    -------
    Ra_c : float
        Critical Rayleigh number based on the depth d (1707.762 for the exact problem).
    k_c : float
        Critical horizontal wavenumber in units of 1/d (3.1163).

    Raises
    ------
    ValueError
        On non-positive Pr or ``nz < 9``.
    """
    Pr = _check_positive("Pr", Pr)
    nz = _check_nz(nz)
    walls = _walls(wall_lower, wall_upper)
    k_lo, k_hi = (float(v) for v in k_bounds)
    if not 0.0 < k_lo < k_hi or not np.isfinite(k_hi):
        raise ValueError(f"k_bounds must be 0 < k_lo < k_hi, got {k_bounds!r}")

    def neutral(k):
        A0, A1 = _pencil(Pr, k, 0.0, 0.5, nz, walls)

        def f(Ra):
            return np.linalg.eigvals(A0 + Ra * A1).real.max()

        lo, hi = 0.0, 2.0 * RA_C
        while f(hi) < 0.0:
            lo, hi = hi, 2.0 * hi
        return brentq(f, lo, hi, xtol=1e-12, rtol=4 * np.finfo(float).eps, maxiter=200)

    res = minimize_scalar(neutral, bounds=(k_lo, k_hi), method="bounded", options={"xatol": 1e-7})
    return float(res.fun), float(res.x)


def proportional_threshold(
    K, z_s=0.5, Pr=7.0, nz=33, *, k_range=(1.0, 8.0), n_k=29
) -> tuple[float, float, float]:
    """Linear stability limit of proportional feedback ``theta(0) = -K theta(z_s)``.

    For each wavenumber the smallest Ra at which the leading growth rate crosses zero is
    found (geometric scan in Ra, then Brent's method; the crossing may be stationary or
    oscillatory), and the resulting neutral curve is minimised over k (scan of ``n_k``
    points over ``k_range``, then a bounded scalar minimisation around the best one).

    Parameters
    ----------
    K : float
        Proportional gain (dimensionless); K = 0 is the uncontrolled layer.
    z_s : float, optional
        Sensor height in units of d, strictly inside (0, 1).
    Pr : float, optional
        Prandtl number, > 0 (the feedback makes the onset depend on Pr).
    nz : int, optional
        Chebyshev Gauss-Lobatto nodes in z, >= 9.
    k_range : (float, float), optional
        Wavenumber interval (units 1/d) searched for the minimum of the neutral curve.
    n_k : int, optional
        Points of the initial wavenumber scan (>= 3).

    Returns
    -------
    Ra_c : float
        Closed-loop critical Rayleigh number (depth d); ``0.0`` if the loop is unstable
        even without buoyancy, ``inf`` if stable up to Ra = 1e7 over ``k_range``.
    k_c : float
        Critical wavenumber in units of 1/d.
    omega : float
        ``|Im sigma|`` of the critical eigenvalue at onset, in units of kappa/d^2
        (0 for a stationary onset).

    Raises
    ------
    ValueError
        On non-finite K, ``z_s`` outside (0, 1), non-positive Pr, ``nz < 9`` or a bad
        ``k_range`` / ``n_k``.
    """
    K = _check_gain(K)
    z_s = _check_zs(z_s)
    Pr = _check_positive("Pr", Pr)
    nz = _check_nz(nz)
    k_lo, k_hi = (float(v) for v in k_range)
    if not 0.0 < k_lo < k_hi or not np.isfinite(k_hi):
        raise ValueError(f"k_range must be 0 < k_lo < k_hi, got {k_range!r}")
    if int(n_k) != n_k or n_k < 3:
        raise ValueError(f"n_k must be an integer >= 3, got {n_k!r}")

    memo: dict = {}

    def neutral(k):
        if k not in memo:
            memo[k] = _first_crossing(*_pencil(Pr, k, K, z_s, nz))
        return memo[k]

    ks = np.linspace(k_lo, k_hi, int(n_k))
    ras = np.array([neutral(k)[0] for k in ks])
    if not np.any(np.isfinite(ras)):
        return np.inf, np.nan, np.nan
    i = int(np.argmin(ras))
    if ras[i] == 0.0:
        s = neutral(ks[i])[1]
        return 0.0, float(ks[i]), abs(s.imag)
    dk = ks[1] - ks[0]
    a, b = max(k_lo, ks[i] - dk), min(k_hi, ks[i] + dk)
    res = minimize_scalar(lambda k: neutral(k)[0], bounds=(a, b), method="bounded", options={"xatol": 1e-6})
    k_c = float(res.x)
    if neutral(k_c)[0] > ras[i]:  # keep the scan point if the refinement did worse
        k_c = float(ks[i])
    Ra_c, s = neutral(k_c)
    return float(Ra_c), k_c, abs(s.imag)


# ============================================================================= state space
# Per-wavenumber state-space models of the conduction state with the wall temperature
# as the input, built from the same collocation operators as the DNS.

__all__ += [
    "ContinuousModel",
    "DiscreteModel",
    "continuous_model",
    "discrete_model",
]

_WALLS = {"lower": 0, "upper": 1}


def _check_walls(walls) -> tuple:
    if isinstance(walls, str):
        walls = (walls,)
    walls = tuple(walls)
    if not walls or any(w not in _WALLS for w in walls) or len(set(walls)) != len(walls):
        raise ValueError(f"walls must be 'lower', 'upper' or both, got {walls!r}")
    return walls


def _check_heights(heights) -> tuple:
    hs = np.atleast_1d(np.asarray(heights, dtype=float))
    if hs.ndim != 1 or hs.size == 0 or np.any(~np.isfinite(hs)) or np.any(hs <= 0) or np.any(hs >= 1):
        raise ValueError(f"sensor_heights must be a non-empty sequence of heights in (0, 1), got {heights!r}")
    return tuple(float(h) for h in hs)


def _check_k(k) -> float:
    try:
        v = float(k)
    except (TypeError, ValueError):
        raise ValueError(f"k must be a non-negative number, got {k!r}") from None
    if not np.isfinite(v) or v < 0.0:
        raise ValueError(f"k must be non-negative and finite, got {k!r}")
    return v


class _Pieces:
    """The operators of one mode split by the boundary rows (shared by both models).

    ``x = Z y + F g``: ``Z`` (N, m) an orthonormal basis of the homogeneous constraint
    space ``{x : C x = 0}`` (so ``y = Z^T x``), ``F`` (2n, n_in) the nodal lift of the wall
    values ``g`` (unit theta at the wall node, zero elsewhere: ``C F`` is the unit vector of
    the wall's constraint row and ``Z^T F = 0``).  ``E`` selects the equation rows.

    Finite walls (``fin = (wall_lower, wall_upper)``, see
    :func:`~flowenvs.physics.rbc.wall_robin`): the theta rows of such a wall are Robin rows
    whose right-hand side is ``g u`` (``u`` the outer-surface value), so ``G`` holds ``g``
    at the row, and ``F`` is the lift supported on the two theta wall nodes with
    ``C F = G`` (still ``E M F = 0``).  Then ``Z^T F != 0`` and the homogeneous part is
    ``y = Z^T (x - F g)`` (``ZtF`` holds ``Z^T F``; ``None`` for isothermal walls).
    Dynamic walls (three entries, see :func:`_system`) append their nodes to the state
    (``N = 2n + wall nodes``); their inputs sit at the outer nodes, and the lift is built
    the same way (``C F = G`` on the constrained temperature nodes).
    """

    def __init__(self, Ra, Pr, k, nz, walls, heights, fin=(None, None)):
        self.cheb = cheb = _grid(nz)
        self.sys, in_rows = _system(Ra, Pr, k, nz, fin)
        n = cheb.n
        self.n = n
        self.N = N = self.sys.M.shape[-1]  # 2 n, plus the nodes of dynamic walls
        con = self.sys.constraint[0]
        self.con = con
        self.E = ~con
        self.Z = scipy.linalg.null_space(self.sys.C[0][con])
        rows = [in_rows[0] if w == "lower" else in_rows[1] for w in walls]
        self.rows = rows
        F = np.zeros((N, len(rows)))
        F[rows, range(len(rows))] = 1.0
        G = F.copy()
        self.ZtF = None
        dynamic = any(w is not None and len(w) == 3 for w in fin)
        if fin[0] is not None or fin[1] is not None:
            if not dynamic:  # quasi-steady: the Robin row's right-hand side is g u
                gains = [float(wall_robin(k, fin[0 if w == "lower" else 1])[2]) for w in walls]
                G = F * np.array(gains)
            # lift supported on the constrained temperature nodes (theta walls, wall nodes)
            # with C F = G exactly: the Robin / flux rows couple those nodes
            nodes = np.flatnonzero(con[n:]) + n
            Csub = self.sys.C[0][np.ix_(nodes, nodes)]
            F = np.zeros_like(G)
            F[nodes] = np.linalg.solve(Csub, G[nodes])
            self.ZtF = self.Z.T @ F
        self.F = F
        # sensor rows acting on the full nodal vector [w | theta (| wall nodes)]
        P = np.zeros((len(heights), N))
        P[:, n:2 * n] = cheb.interpolation_matrix(heights)
        self.P = P
        # theta energy  int_0^1 theta^2 dz  of the fluid
        Wt = np.zeros(N)
        Wt[n:2 * n] = cheb.weights
        self.W = np.diag(Wt)
        self.M = self.sys.M[0]
        self.L = self.sys.L[0]
        # boundary-value vectors g (2n, n_in): the values sit at the constraint rows
        self.G = G


@dataclass(frozen=True)
class ContinuousModel:
    """Continuous-time model ``dx/dt = A x + B u``, ``y = C x + D u`` of one wavenumber.

    ``y`` holds theta at the sensor heights.  The layout of the state depends on the lift
    (see :func:`continuous_model`); ``nodal(x, u)`` returns the full nodal vector
    ``[w(z_j) | theta(z_j)]`` of the DNS for a model state (and input).

    Attributes
    ----------
    A, B, C, D : arrays
        Real state-space matrices (a complex Fourier mode is two copies, real and
        imaginary parts).
    Z, F : arrays
        ``x_nodal = Z y_h + F theta_wall``: orthonormal basis of the homogeneous boundary
        conditions and the lift of the wall values.
    Q_theta : array
        Weight with ``x^T Q_theta x = int_0^1 theta^2 dz`` (for the node lift without lag
        this is the homogeneous part only; see ``nodal``).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Z: np.ndarray
    F: np.ndarray
    Q_theta: np.ndarray
    Ra: float
    Pr: float
    k: float
    nz: int
    sensor_heights: tuple
    walls: tuple
    lift: str
    tau: float | None

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_homogeneous(self) -> int:
        """Number of entries of the homogeneous part ``y_h`` (first in the state)."""
        return self.Z.shape[1]

    def nodal(self, x, u=None) -> np.ndarray:
        """Full nodal ``[w | theta]`` (length 2 nz) of state ``x`` (and input ``u``)."""
        x = np.asarray(x)
        m = self.n_homogeneous
        if self.lift == "node" and self.tau is None:
            u = np.zeros(self.F.shape[1]) if u is None else np.atleast_1d(u)
            return self.Z @ x[:m] + self.F @ u
        F = self.F if self.lift == "node" else _smooth_lift(self.Z.shape[0] // 2, self.walls, self.nz)
        return self.Z @ x[:m] + F @ x[m:]

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A`` by decreasing real part."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.argsort(-ev.real)]

    def transfer(self, s) -> np.ndarray:
        """Frequency response ``C (s I - A)^{-1} B + D`` at complex ``s``."""
        n = self.A.shape[0]
        return self.C @ np.linalg.solve(s * np.eye(n) - self.A, self.B) + self.D


def _smooth_lift(n, walls, nz):
    """Linear conduction-like lift: theta = 1 - z (lower wall) or z (upper), w = 0."""
    z = _grid(nz).z
    F = np.zeros((2 * n, len(walls)))
    for i, w in enumerate(walls):
        F[n:, i] = (1.0 - z) if w == "lower" else z
    return F


def continuous_model(
    Ra, Pr, k, nz=33, *, sensor_heights=(0.2, 0.5, 0.8), walls="lower", lift="node", tau=None,
    wall_lower=None, wall_upper=None,
) -> ContinuousModel:
    """Continuous-time state space of one wavenumber with the wall temperature as input.

    The DNS's collocation system (:func:`~flowenvs.physics.rbc.wtheta_system`) of one
    mode, ``M dx/dt = L x`` at the equation rows and ``C x = g`` at the boundary rows
    (``g`` holds the actuated wall temperatures), is turned into an explicit ODE by
    splitting ``x = Z y + F g`` with ``Z`` an orthonormal basis of ``{C x = 0}``:

        E M Z dy/dt + E M F dg/dt = E L Z y + E L F g        (E: the equation rows).

    The boundary input enters through a lift ``F``, and its rate ``dg/dt`` appears unless
    ``E M F = 0``.  Two exact choices:

    - ``lift="node"`` (default): ``F`` is the unit theta value at the wall node (the
      collocation "elimination of the boundary row").  The theta block of ``M`` is the
      identity and the wall row is a constraint row, so ``E M F = 0`` identically: no
      ``dg/dt`` term, ``dy/dt = A y + B g`` with ``A = (E M Z)^{-1} E L Z``,
      ``B = (E M Z)^{-1} E L F``, and the sensors ``y_s = P (Z y + F g)`` have a
      feedthrough ``D = P F`` (the wall node's Lagrange polynomial at the sensor height).
    - ``lift="smooth"``: ``F`` is the conduction-like profile (theta = 1 - z for the lower
      wall, z for the upper, w = 0).  Then ``E M F != 0`` and the ``dg/dt`` term is kept
      explicit by making the wall value a state driven by its rate: state ``[y; g]``,
      input ``v = dg/dt``,

          dy/dt = A y + (E M Z)^{-1} E L F g - (E M Z)^{-1} E M F v,    dg/dt = v,

      with ``D = 0``.  Its transfer function is that of the node lift divided by ``s``.

    With ``tau`` (Appendix C, eq. 15) the wall temperature follows the command through a
    first-order lag, ``tau dtheta_c/dt = -theta_c + u``: the state is ``[y; theta_c]`` and
    the input ``u`` for either lift (for the smooth lift ``v = (u - theta_c)/tau``).

    Parameters
    ----------
    Ra, Pr : float
        Rayleigh (depth d) and Prandtl numbers, > 0.
    k : float
        Horizontal wavenumber |k| (1/d), >= 0; ``k = 0`` is the horizontal-mean mode
        (mean flow U, decoupled and uncontrollable, and the mean temperature).
    nz : int
        Chebyshev nodes, as the DNS (>= 6: a coarser grid than the DNS's gives a
        reduced-order design model, see ``LQGController(model_nz=...)``).
    sensor_heights : sequence of float
        Heights of the theta outputs, in (0, 1).
    walls : "lower", "upper" or both
        Actuated walls (one input each, in this order); the DNS actuates the lower wall.
    lift : "node" or "smooth"
    tau : float, optional
        Actuator time constant (diffusion times), > 0.
    wall_lower, wall_upper : (thickness, conductivity_ratio), optional
        Finite quasi-steady walls (:func:`~flowenvs.physics.rbc.wall_robin`); the inputs
        are then the outer-surface temperatures.  Only with ``lift="node"``.

    Returns
    -------
    ContinuousModel
    """
    Ra = _check_positive("Ra", Ra)
    Pr = _check_positive("Pr", Pr)
    k = _check_k(k)
    nz = _check_nz(nz, _MIN_NZ_MODEL)
    heights = _check_heights(sensor_heights)
    walls = _check_walls(walls)
    if lift not in ("node", "smooth"):
        raise ValueError(f"lift must be 'node' or 'smooth', got {lift!r}")
    if tau is not None:
        tau = _check_positive("tau", tau)
    fin = _walls(wall_lower, wall_upper)
    if lift == "smooth" and fin != (None, None):
        raise ValueError("lift='smooth' is not available with finite walls (use lift='node')")
    p = _Pieces(Ra, Pr, k, nz, walls, heights, fin)
    E, Z = p.E, p.Z
    F = p.F if lift == "node" else _smooth_lift(p.n, walls, nz)
    EMZ = p.M[E] @ Z
    A = np.linalg.solve(EMZ, p.L[E] @ Z)
    BL = np.linalg.solve(EMZ, p.L[E] @ F)
    BM = np.linalg.solve(EMZ, p.M[E] @ F)
    m, q = A.shape[0], F.shape[1]
    I, O = np.eye(q), np.zeros((q, q))
    Cy, Cg = p.P @ Z, p.P @ F
    Wz = Z.T @ p.W @ Z
    if lift == "node":
        if np.max(np.abs(BM)) > 1e-12 * max(1.0, np.max(np.abs(BL))):
            raise RuntimeError("node lift: E M F should vanish")  # pragma: no cover
        if tau is None:
            AA, BB, CC, DD = A, BL, Cy, Cg
            Q = Wz
        else:
            AA = np.block([[A, BL], [np.zeros((q, m)), -I / tau]])
            BB = np.vstack([np.zeros((m, q)), I / tau])
            CC, DD = np.hstack([Cy, Cg]), np.zeros((len(heights), q))
            Q = _energy_weight(Z, F, p.W)
    else:
        if tau is None:
            AA = np.block([[A, BL], [np.zeros((q, m)), O]])
            BB = np.vstack([-BM, I])
        else:
            AA = np.block([[A, BL + BM / tau], [np.zeros((q, m)), -I / tau]])
            BB = np.vstack([-BM / tau, I / tau])
        CC, DD = np.hstack([Cy, Cg]), np.zeros((len(heights), q))
        Q = _energy_weight(Z, F, p.W)
    return ContinuousModel(
        A=AA, B=BB, C=CC, D=DD, Z=Z, F=F, Q_theta=Q, Ra=Ra, Pr=Pr, k=k, nz=nz,
        sensor_heights=heights, walls=walls, lift=lift, tau=tau,
    )


def _energy_weight(Z, F, W):
    """Weight of ``int theta^2 dz`` on the state ``[y; g]`` with ``x = Z y + F g``."""
    T = np.hstack([Z, F])
    return T.T @ W @ T


# ----------------------------------------------------------------------------- discrete
@dataclass(frozen=True)
class DiscreteModel:
    """The DNS's own linear step of one wavenumber, composed over one control interval.

    The state at the start of control interval ``j`` is

        s_j = [y^n, y^{n-1}, ..., y^{n-h+1}, g_{j-1}]

    with ``y^i = Z^T x^i`` the homogeneous part of the nodal vector at solver step ``i``
    (``h`` history levels: 2 for SBDF2 and CNAB2, 1 for ARS443) and ``g_{j-1}`` the wall
    temperature(s) held over the previous interval, so that ``x^n = Z y^n + F g_{j-1}``
    exactly.  With the wall value ``u_j`` held over the ``control_interval`` solver steps
    (zero-order hold, imposed at the new time level of every step, as the DNS does):

        s_{j+1} = A s_j + B u_j,        y_j = C s_j   (theta at the sensor heights at the
                                                       start of the interval: the env's
                                                       observation before action u_j)

    After a history reset (the DNS's ``reset_history``: env reset) the scheme restarts
    with its start-up steps (SBDF1 for the first solver step of SBDF2): the first
    interval maps are ``A_start[0], B_start[0]`` (they ignore the older history slots),
    then ``A, B``.  ``A_start`` has more entries only if the start-up outlasts one interval.

    Attributes
    ----------
    A, B, C : arrays
        Steady interval maps (real; apply to real and imaginary parts of a mode).
    A_start, B_start : tuple of arrays
        Interval maps right after a history reset.
    Q_theta : array
        ``s^T Q_theta s = int_0^1 theta^2 dz`` of ``x^n`` (the full field, wall included).
    Z, F : arrays
        Reconstruction ``x^n = Z y^n + F g``; see :meth:`nodal` and :meth:`from_nodal`.
    step_map : tuple
        ``(S, S_B)`` of one steady solver step (same layout), for diagnostics.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    A_start: tuple
    B_start: tuple
    Q_theta: np.ndarray
    Z: np.ndarray
    F: np.ndarray
    step_map: tuple = field(repr=False)
    Ra: float = 0.0
    Pr: float = 0.0
    k: float = 0.0
    nz: int = 0
    dt: float = 0.0
    scheme: str = ""
    control_interval: int = 1
    sensor_heights: tuple = ()
    walls: tuple = ()
    history: int = 1
    wall_lower: tuple | None = None
    wall_upper: tuple | None = None
    actuator_lag: float | None = None

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_homogeneous(self) -> int:
        return self.Z.shape[1]

    def with_sensors(self, sensor_heights) -> "DiscreteModel":
        """The same model with the sensor planes at ``sensor_heights`` (only ``C`` changes:
        the outputs are theta of ``x^n = Z y^n + F g`` interpolated at the new heights)."""
        heights = _check_heights(sensor_heights)
        n = _grid(self.nz).n
        P = _grid(self.nz).interpolation_matrix(heights)
        m, q = self.n_homogeneous, self.F.shape[1]
        C = np.zeros((len(heights), self.n_states))
        C[:, :m] = P @ self.Z[n:2 * n]
        C[:, self.history * m:] = P @ self.F[n:2 * n]
        return replace(self, C=C, sensor_heights=heights)

    @property
    def control_dt(self) -> float:
        return self.dt * self.control_interval

    def nodal(self, s, level: int = 0) -> np.ndarray:
        """Nodal ``[w | theta]`` (length 2 nz) of one state ``s`` at history level ``level``
        (0: the newest, ``x^n = Z y^n + F g``; older levels without their wall values,
        which the step does not use)."""
        s = np.asarray(s)
        m, q = self.n_homogeneous, self.F.shape[1]
        x = self.Z @ s[level * m:(level + 1) * m]
        return x + self.F @ s[-q:] if level == 0 else x

    def from_nodal(self, x_hist, g_prev) -> np.ndarray:
        """State from nodal vectors ``x_hist = [x^n, x^{n-1}, ...]`` (newest first; missing
        levels are zero) and the wall value(s) ``g_prev`` of the previous interval."""
        x_hist = [np.asarray(x) for x in x_hist]
        m = self.n_homogeneous
        parts = []
        for lev in range(self.history):
            parts.append(self.Z.T @ x_hist[lev] if lev < len(x_hist) else np.zeros(m, dtype=x_hist[0].dtype))
        g = np.atleast_1d(np.asarray(g_prev))
        if self.wall_lower is not None or self.wall_upper is not None:
            parts[0] = parts[0] - self.Z.T @ (self.F @ g)  # y = Z^T (x - F g) (finite walls)
        parts.append(g)
        return np.concatenate(parts)

    def simulate(self, u, s0=None, startup: bool = True):
        """Outputs ``y_j`` (before each input) and states for the input sequence ``u``
        (``(J, n_in)``, real or complex), from ``s0`` (default zero) right after a reset
        (``startup=True``) or in the steady regime."""
        u = np.atleast_2d(np.asarray(u))
        if u.shape[0] == 1 and u.shape[1] != self.B.shape[1]:
            u = u.T
        s = np.zeros(self.n_states, dtype=np.result_type(u, float)) if s0 is None else np.asarray(s0)
        ys, ss = [], [s]
        for j, uj in enumerate(u):
            ys.append(self.C @ s)
            if startup and j < len(self.A_start):
                s = self.A_start[j] @ s + self.B_start[j] @ uj
            else:
                s = self.A @ s + self.B @ uj
            ss.append(s)
        return np.array(ys), np.array(ss)


def _step_full(p: _Pieces, sch, dt: float, history: int):
    """One solver step of scheme ``sch`` on full nodal vectors.

    Returns ``(T, G)`` with ``x^{n+1} = T [x^n; ...; x^{n-h+1}] + G g`` (``g``: the wall
    values at the new level), built as the DNS's :class:`~flowenvs.core.imex.BlockStepper`
    does with no explicit term: masked right-hand side, boundary values at the constraint
    rows, the stepper's own stacked inverse.
    """
    s = p.sys
    n2 = p.N
    mask = s.equation_mask[0][:, None]
    T = np.zeros((n2, history * n2))
    if sch.kind == "multistep":
        for j in range(1, sch.steps + 1):
            blk = -sch.a[j] * p.M + dt * sch.b[j] * p.L
            T[:, (j - 1) * n2:j * n2] = mask * blk
        inv = s.inverse(sch.a[0], dt * sch.b[0])[0]
        return inv @ T, inv @ p.G
    # additive RK, explicit part zero: Y_i = inv_i (mask (M x^n + dt sum_j A_ij L Y_j) + g)
    Ys = [(np.eye(n2), np.zeros_like(p.G))]  # (map from x^n, map from g)
    for i in range(1, sch.stages):
        rx = p.M.copy()
        rg = np.zeros_like(p.G)
        for j in range(i):
            if sch.A[i][j]:
                rx = rx + dt * sch.A[i][j] * (p.L @ Ys[j][0])
                rg = rg + dt * sch.A[i][j] * (p.L @ Ys[j][1])
        inv = s.inverse(1.0, dt * sch.A[i][i])[0]
        Ys.append((inv @ (mask * rx), inv @ (mask * rg + p.G)))
    T[:, :n2] = Ys[-1][0]
    return T, Ys[-1][1]


def _reduced_step(p: _Pieces, sch, dt: float, history: int):
    """One solver step on the reduced state ``[y^n, ..., y^{n-h+1}, g_prev]``."""
    n2, m, q = p.N, p.Z.shape[1], p.F.shape[1]
    T, G = _step_full(p, sch, dt, history)
    # boundary values of the older levels must not matter (they are not in the state)
    for lev in range(1, history):
        blk = T[:, lev * n2:(lev + 1) * n2] @ p.F
        if np.max(np.abs(blk)) > 1e-10 * max(1.0, np.max(np.abs(T))):
            raise NotImplementedError(f"scheme {sch.name}: wall values of older levels enter the step")
    ns = history * m + q
    S = np.zeros((ns, ns))
    SB = np.zeros((ns, q))
    ZT = p.Z.T
    for lev in range(history):
        S[:m, lev * m:(lev + 1) * m] = ZT @ T[:, lev * n2:(lev + 1) * n2] @ p.Z
    S[:m, history * m:] = ZT @ T[:, :n2] @ p.F  # g_prev enters through x^n
    SB[:m] = ZT @ G if p.ZtF is None else ZT @ G - p.ZtF  # y = Z^T (x - F g)
    for lev in range(1, history):  # shift the history
        S[lev * m:(lev + 1) * m, (lev - 1) * m:lev * m] = np.eye(m)
    SB[history * m:] = np.eye(q)  # the held value becomes g_prev
    return S, SB


def discrete_model(
    Ra, Pr, k, nz=33, dt=4e-4, scheme="sbdf2", control_interval=1, *,
    sensor_heights=(0.2, 0.5, 0.8), walls="lower", wall_lower=None, wall_upper=None, actuator_lag=None,
) -> DiscreteModel:
    """Discrete-time model of one wavenumber that matches the DNS to round-off.

    The linear part of the DNS step (:class:`~flowenvs.core.imex.BlockStepper` on
    :func:`~flowenvs.physics.rbc.wtheta_system`, nonlinear term off) is written as a
    matrix on the history of nodal vectors, reduced to the homogeneous parts
    ``y = Z^T x`` (the wall values are carried as a state), and composed over
    ``control_interval`` solver steps with the wall temperature held (zero-order hold).
    Multistep schemes carry their history in the state; the start-up steps after a reset
    are the separate maps ``A_start, B_start``.  See :class:`DiscreteModel`.

    Parameters
    ----------
    Ra, Pr : float
        Rayleigh (depth d) and Prandtl numbers, > 0.
    k : float
        Horizontal wavenumber |k| (1/d), >= 0 (0: the mean mode).
    nz : int
        Chebyshev nodes, >= 6 (as :func:`continuous_model`).
    dt : float
        Solver time step (diffusion times), > 0.
    scheme : str
        ``"sbdf2"``, ``"cnab2"`` or ``"ars443"`` (as the DNS).
    control_interval : int
        Solver steps per control interval (the input held over them), >= 1.
    sensor_heights : sequence of float
        Heights of the theta outputs, in (0, 1).
    walls : "lower", "upper" or both
        Actuated walls (one input each).
    wall_lower, wall_upper : (thickness, conductivity_ratio), optional
        Finite quasi-steady walls (:func:`~flowenvs.physics.rbc.wall_robin`), as the DNS
        with ``RBCParams(wall_lower=..., wall_upper=...)``; the inputs are then the
        outer-surface temperatures.
    actuator_lag : float, optional
        Time constant ``tau_d = 1 / omega_d`` (diffusion times, > 0) of a first-order
        actuator, ``dtheta_w/dt = omega_d (theta_cmd - theta_w)``: the input is the command
        ``theta_cmd`` (held over the interval) and the held-value state ``g`` becomes the
        wall temperature ``theta_w``, updated exactly at every solver step before it,
        ``theta_w <- e theta_w + (1 - e) theta_cmd``, ``e = exp(-dt / tau_d)``; the step
        then imposes the updated ``theta_w`` at the new time level (no extra state: the
        held value already is one).  ``None``: no lag.

    Returns
    -------
    DiscreteModel
    """
    from ..core.imex import get_scheme

    Ra = _check_positive("Ra", Ra)
    Pr = _check_positive("Pr", Pr)
    k = _check_k(k)
    nz = _check_nz(nz, _MIN_NZ_MODEL)
    dt = _check_positive("dt", dt)
    if isinstance(control_interval, bool) or int(control_interval) != control_interval or control_interval < 1:
        raise ValueError(f"control_interval must be an integer >= 1, got {control_interval!r}")
    N = int(control_interval)
    heights = _check_heights(sensor_heights)
    walls = _check_walls(walls)
    fin = _walls(wall_lower, wall_upper)
    lag = None if actuator_lag is None else _check_positive("actuator_lag", actuator_lag)
    main = get_scheme(scheme)
    chain = [main]
    while getattr(chain[-1], "startup", None):
        chain.append(get_scheme(chain[-1].startup))
    depth = main.steps if main.kind == "multistep" else 1
    history = depth
    p = _Pieces(Ra, Pr, k, nz, walls, heights, fin)
    steps = {}
    q_in = len(walls)

    def with_lag(S, SB):
        """Fold the exact per-step lag update of the held value into the step map."""
        e = float(np.exp(-dt / lag))
        S = S.copy()
        S[:, -q_in:] += e * SB
        return S, (1.0 - e) * SB

    def step_for(avail):
        for sch in chain:
            if sch.kind == "rk" or sch.steps <= avail:
                if sch.name not in steps:
                    st = _reduced_step(p, sch, dt, history)
                    steps[sch.name] = st if lag is None else with_lag(*st)
                return steps[sch.name]
        raise RuntimeError("no scheme in the start-up chain fits")  # pragma: no cover

    def interval(first_step):
        """Map over one interval whose first solver step is number ``first_step`` (1-based)."""
        ns = steps_ns
        Aint = np.eye(ns)
        Bint = np.zeros((ns, len(walls)))
        for i in range(first_step, first_step + N):
            S, SB = step_for(min(i, depth))
            Aint = S @ Aint
            Bint = S @ Bint + SB
        return Aint, Bint

    m, q = p.Z.shape[1], len(walls)
    steps_ns = history * m + q
    A, B = interval(depth + N)  # every step has its full history
    A_start, B_start = [], []
    first = 1
    while first < depth:  # intervals that still contain a start-up step
        a0, b0 = interval(first)
        A_start.append(a0)
        B_start.append(b0)
        first += N
    C = np.zeros((len(heights), steps_ns))
    C[:, :m] = p.P @ p.Z
    C[:, history * m:] = p.P @ p.F
    T = np.zeros((p.N, steps_ns))
    T[:, :m] = p.Z
    T[:, history * m:] = p.F
    Q = T.T @ p.W @ T
    return DiscreteModel(
        A=A, B=B, C=C, A_start=tuple(A_start), B_start=tuple(B_start), Q_theta=Q, Z=p.Z, F=p.F,
        step_map=step_for(depth), Ra=Ra, Pr=Pr, k=k, nz=nz, dt=dt, scheme=main.name,
        control_interval=N, sensor_heights=heights, walls=walls, history=history,
        wall_lower=fin[0], wall_upper=fin[1], actuator_lag=lag,
    )
