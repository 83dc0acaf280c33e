"""Operators of the convection plant: the implicit (w, theta) and eta systems of one
Fourier mode, the finite-wall conditions (docs/numerics.md, docs/robustness.md), and the
pieces of the 3D explicit term (the spectral fields and their products on the padded grid).

Shared by the DNS (:mod:`flowenvs.physics.rbc`) and the linear models
(:mod:`flowenvs.linear`): one discretisation for both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core import BlockSystem, ChebyshevGrid
from ..core.threads import aligned_shares, run_parts
from .plant_base import horizontal_velocity
from . import rbc_kernels as rk

__all__ = [
    "RA_C", "K_C", "check_wall", "check_wall_kinds", "is_dynamic", "wall_robin", "conduction_profile",
    "wtheta_system", "eta_system", "wall_nodes", "walled_system", "WallLayout", "wall_layout", "steady_wall_lift",
    "field_buffers_3d", "spectral_fields_3d", "rotational_products",
]

RA_C = 1707.762
"""Critical Rayleigh number of the rigid-rigid layer (Chandrasekhar)."""
K_C = 3.1163
"""Critical horizontal wavenumber of the rigid-rigid layer."""

def check_wall(wall, name="wall", dynamic=False):
    """Validate a finite-wall spec: ``None`` or ``(thickness, conductivity_ratio)`` (a
    quasi-steady wall); with ``dynamic=True`` also ``(thickness, conductivity_ratio,
    diffusivity_ratio)`` (a dynamic wall with its own heat equation,
    ``diffusivity_ratio = kappa_wall / kappa_fluid``, the ratio of thermal diffusivities:
    :func:`walled_system`).  Every entry positive and finite.  Returns ``None`` or a tuple
    of floats."""
    if wall is None:
        return None
    what = "(thickness, conductivity_ratio" + (")" if not dynamic else "[, diffusivity_ratio])")
    try:
        vals = tuple(float(v) for v in wall)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be None or {what}, got {wall!r}") from None
    if len(vals) == 3 and not dynamic:
        raise ValueError(
            f"{name}: a dynamic wall (thickness, conductivity_ratio, diffusivity_ratio) is not accepted "
            f"here; give a quasi-steady wall (thickness, conductivity_ratio)"
        )
    if len(vals) not in (2, 3):
        raise ValueError(f"{name} must be None or {what}, got {wall!r}")
    if not all(np.isfinite(v) and v > 0 for v in vals):
        raise ValueError(f"{name}: thickness and conductivity (and diffusivity) ratios must be positive and finite, got {wall!r}")
    return vals


def is_dynamic(wall) -> bool:
    """Whether a checked wall spec is a dynamic wall (three entries: its own heat equation)."""
    return wall is not None and len(wall) == 3


def check_wall_kinds(wall_lower, wall_upper) -> None:
    """Two finite walls must be of the same kind: both quasi-steady or both dynamic."""
    kinds = {len(w) for w in (wall_lower, wall_upper) if w is not None}
    if len(kinds) > 1:
        raise ValueError("wall_lower, wall_upper: both finite walls must be quasi-steady (2 entries) or both dynamic (3)")


def wall_robin(k, wall):
    """Quasi-steady finite wall of one Fourier mode: ``(a, b, g)`` of the interface row

        a theta(interface) -+ b dtheta/dz(interface) = g u     (- lower wall, + upper wall)

    for a wall of thickness ``d`` and conductivity ratio ``kappa = k_wall / k_fluid`` whose
    outer surface has the temperature perturbation ``u``.  The wall's steady heat equation
    ``theta_w'' = k^2 theta_w``, with temperature and flux (``kappa theta_w' = theta'``)
    continuous at the interface, gives ``theta -+ c theta' = u / cosh(k d)`` with
    ``c = tanh(k d) / (kappa k)`` (``d / kappa`` at k = 0); multiplied by
    ``kappa k coth(k d)`` this is ``kappa k coth(k d) theta -+ theta' = kappa k u / sinh(k d)``.
    The row is scaled so that ``a + b = 1``: ``a = 1 / (1 + c)``, ``b = c / (1 + c)``,
    ``g = a / cosh(k d)`` (bounded from the isothermal limit ``c -> 0``, ``(1, 0, 1)``, to
    the insulating one ``c -> inf``, ``(0, 1, 0)``).  ``wall=None`` gives ``(1, 0, 1)``.
    ``k`` may be an array.
    """
    k = np.asarray(k, dtype=float)
    if wall is None:
        return np.ones_like(k), np.zeros_like(k), np.ones_like(k)
    d, kappa = wall[0], wall[1]
    kd = k * d
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        c = np.where(kd > 1e-8, np.tanh(kd) / np.where(k > 0, kappa * k, 1.0), d / kappa)
        sech = np.where(kd < 700.0, 1.0 / np.cosh(np.minimum(kd, 700.0)), 0.0)
    a = 1.0 / (1.0 + c)
    return a, c * a, a * sech


def conduction_profile(z, wall_lower=None, wall_upper=None):
    """Conduction temperature ``T(z)`` in units of the *overall* difference between the
    outer wall surfaces (lower surface at 1, upper at 0), on ``z`` in units of the fluid
    depth d (fluid 0 < z < 1, lower wall -d_l < z < 0, upper wall 1 < z < 1 + d_u).

    Flux continuity makes the profile piecewise linear with slopes in the ratio
    ``1 / kappa`` in the walls; the fluid's share of the drop is
    ``f = 1 / (1 + d_l / kappa_l + d_u / kappa_u)``, so the Rayleigh number based on the
    overall difference is ``Ra / f`` for the fluid-based ``Ra`` of :class:`RBCParams`.
    Returns ``(T, f)``.
    """
    z = np.asarray(z, dtype=float)
    rl = 0.0 if wall_lower is None else wall_lower[0] / wall_lower[1]
    ru = 0.0 if wall_upper is None else wall_upper[0] / wall_upper[1]
    f = 1.0 / (1.0 + rl + ru)
    kl = np.inf if wall_lower is None else wall_lower[1]
    ku = np.inf if wall_upper is None else wall_upper[1]
    T_top_fluid = ru * f  # temperature at z = 1 (fluid side of the upper interface)
    # piecewise linear: gradient -f in the fluid, -f / kappa in the walls
    T = np.empty_like(z)
    lo, up = z < 0, z > 1
    fl = ~lo & ~up
    T[fl] = T_top_fluid + f * (1.0 - z[fl])
    T[lo] = (T_top_fluid + f) - (f / kl) * z[lo]
    T[up] = T_top_fluid - (f / ku) * (z[up] - 1.0)
    return T, f


# ----------------------------------------------------------------------------- operators
def wtheta_system(
    Ra: float, Pr: float, k2: np.ndarray, cheb: ChebyshevGrid, wall_lower=None, wall_upper=None
) -> BlockSystem:
    """Per-wavenumber (w, theta) operators of the linearised conduction state.

    ``k2``: squared horizontal wavenumbers, shape ``(m,)``; a zero entry is the mean
    mode (U, Theta).  The unknown vector of each mode is ``[w(z_j), theta(z_j)]``; the
    constraint rows are w = dw/dz = 0 at both walls (U = 0 for the mean mode) and
    theta at both walls.  The theta value at the lower wall is the actuator input.

    With a finite wall (``wall_lower`` / ``wall_upper`` = ``(thickness, conductivity_ratio)``)
    that wall's theta row is the quasi-steady Robin row of :func:`wall_robin`,
    ``a theta -+ b dtheta/dz``; its right-hand side is ``g u`` with ``u`` the outer-surface
    value (the plant multiplies the wall input by ``g``).  ``None``: ``theta`` itself.
    """
    n = cheb.n
    k2 = np.atleast_1d(np.asarray(k2, dtype=float))
    m = k2.size
    I = np.eye(n)
    D, D2 = cheb.D, cheb.D2
    lo, up = cheb.lower, cheb.upper
    M = np.zeros((m, 2 * n, 2 * n))
    L = np.zeros_like(M)
    C = np.zeros_like(M)
    con = np.zeros((m, 2 * n), dtype=bool)
    for i, q in enumerate(k2):
        lap = D2 - q * I
        if q == 0.0:
            M[i, :n, :n] = I
            L[i, :n, :n] = Pr * D2
            rows_w = (lo, up)
        else:
            M[i, :n, :n] = lap
            L[i, :n, :n] = Pr * (lap @ lap)
            L[i, :n, n:] = -Pr * Ra * q * I
            L[i, n:, :n] = I
            rows_w = (lo, lo + 1, up - 1, up)
            C[i, lo + 1, :n] = D[lo]
            C[i, up - 1, :n] = D[up]
        M[i, n:, n:] = I
        L[i, n:, n:] = lap
        C[i, lo, lo] = C[i, up, up] = 1.0
        C[i, n + lo, n + lo] = C[i, n + up, n + up] = 1.0
        if wall_lower is not None:
            a, b, _ = wall_robin(np.sqrt(q), wall_lower)
            C[i, n + lo, n:] = -float(b) * D[lo]
            C[i, n + lo, n + lo] += float(a)
        if wall_upper is not None:
            a, b, _ = wall_robin(np.sqrt(q), wall_upper)
            C[i, n + up, n:] = float(b) * D[up]
            C[i, n + up, n + up] += float(a)
        con[i, list(rows_w)] = True
        con[i, [n + lo, n + up]] = True
    return BlockSystem(M=M, L=L, C=C, constraint=con)


def eta_system(Pr: float, k2: np.ndarray, cheb: ChebyshevGrid) -> BlockSystem:
    """Vertical vorticity (and, in the mean slot, V) with zero wall values."""
    n = cheb.n
    k2 = np.atleast_1d(np.asarray(k2, dtype=float))
    m = k2.size
    I = np.eye(n)
    M = np.broadcast_to(I, (m, n, n)).copy()
    L = Pr * (cheb.D2[None] - k2[:, None, None] * I[None])
    C = np.zeros_like(M)
    con = np.zeros((m, n), dtype=bool)
    for r in (cheb.lower, cheb.upper):
        C[:, r, r] = 1.0
        con[:, r] = True
    return BlockSystem(M=M, L=L, C=C, constraint=con)


# ----------------------------------------------------------------------------- dynamic walls
def wall_nodes(nz: int) -> int:
    """Chebyshev nodes of a dynamic wall next to a fluid layer of ``nz`` nodes."""
    return max(9, (int(nz) + 1) // 2)


@dataclass(frozen=True)
class WallLayout:
    """Where the unknowns of one mode sit in the (w, theta) system with dynamic walls.

    The per-mode vector is ``[w (nz) | theta (nz) | lower wall (n_lower) | upper wall
    (n_upper)]``: the fluid first, exactly as without walls, then the nodal temperature
    perturbations of each dynamic wall on its own Chebyshev grid (``n_lower`` / ``n_upper``
    are 0 for a wall that is not dynamic).  ``lower`` / ``upper`` are the wall grids
    (``ChebyshevGrid`` over ``[-d_l, 0]`` and ``[1, 1 + d_u]``, nodes ascending in z, or
    ``None``); ``input_rows = (lower, upper)`` are the constraint rows whose right-hand side
    is that wall's input (the outer node of a dynamic wall, else the fluid's theta wall
    node); ``interface_rows`` the wall nodes at ``z = 0`` and ``z = 1`` (``None`` if not
    dynamic).
    """

    nz: int
    n_lower: int
    n_upper: int
    lower: object = field(repr=False)
    upper: object = field(repr=False)
    input_rows: tuple
    interface_rows: tuple

    @property
    def size(self) -> int:
        """Length of the per-mode vector."""
        return 2 * self.nz + self.n_lower + self.n_upper

    @property
    def fluid(self) -> slice:
        """``[w | theta]`` of the fluid."""
        return slice(0, 2 * self.nz)

    @property
    def theta(self) -> slice:
        """theta of the fluid."""
        return slice(self.nz, 2 * self.nz)

    @property
    def lower_wall(self) -> slice:
        return slice(2 * self.nz, 2 * self.nz + self.n_lower)

    @property
    def upper_wall(self) -> slice:
        return slice(2 * self.nz + self.n_lower, self.size)


def wall_layout(cheb: ChebyshevGrid, wall_lower=None, wall_upper=None) -> WallLayout:
    """The :class:`WallLayout` of the (w, theta) system on ``cheb`` with these (checked) walls."""
    n = cheb.n
    nw = wall_nodes(n)
    grids, sizes, inputs, ifaces = [], [], [n + cheb.lower, n + cheb.upper], [None, None]
    off = 2 * n
    for side, wall in enumerate((wall_lower, wall_upper)):
        if not is_dynamic(wall):
            grids.append(None)
            sizes.append(0)
            continue
        d = wall[0]
        g = ChebyshevGrid(nw, -d, 0.0) if side == 0 else ChebyshevGrid(nw, 1.0, 1.0 + d)
        outer, inner = (g.lower, g.upper) if side == 0 else (g.upper, g.lower)
        inputs[side] = off + outer
        ifaces[side] = off + inner
        grids.append(g)
        sizes.append(nw)
        off += nw
    return WallLayout(n, sizes[0], sizes[1], grids[0], grids[1], tuple(inputs), tuple(ifaces))


def walled_system(Ra: float, Pr: float, k2: np.ndarray, cheb: ChebyshevGrid, wall_lower=None, wall_upper=None):
    """The (w, theta) system of :func:`wtheta_system` extended by the nodes of dynamic walls.

    One discretisation for the DNS (:class:`~flowenvs.physics.rbc.RBCPlant`) and the linear
    models (:func:`flowenvs.linear.rbc_modes.mode_system`).  Walls given as ``None`` or
    ``(thickness, conductivity_ratio)`` are those of :func:`wtheta_system` (isothermal or the
    quasi-steady Robin row) and add no unknowns.  A dynamic wall
    ``(d, kappa, alpha)`` (thickness, conductivity ratio, diffusivity ratio) has its own
    nodal temperature perturbation ``theta_w`` on a Chebyshev grid of :func:`wall_nodes`
    points over ``[-d, 0]`` (lower) or ``[1, 1 + d]`` (upper), appended after ``[w | theta]``
    (:class:`WallLayout`), with

        d theta_w / dt = alpha (D_w^2 - k^2) theta_w         (M = I, L = alpha (D_w^2 - k^2))

    (time is the fluid's diffusion time) and the rows: outer node ``theta_w = u`` (the
    wall's input: the actuator at the lower wall); the wall's interface node
    ``theta_w = theta`` (temperature continuity); the fluid's theta wall row becomes the
    flux continuity ``theta' = kappa theta_w'``.  Both are imposed implicitly, in the same
    solve as the fluid.  The mean mode (``k2 = 0``) has the same wall rows.

    ``k2``: squared wavenumbers ``(m,)``.  Returns ``(BlockSystem, WallLayout)``; without
    dynamic walls this is ``wtheta_system`` itself.
    """
    k2 = np.atleast_1d(np.asarray(k2, dtype=float))
    qs = [None if is_dynamic(w) else w for w in (wall_lower, wall_upper)]
    base = wtheta_system(Ra, Pr, k2, cheb, *qs)
    lay = wall_layout(cheb, wall_lower, wall_upper)
    if lay.size == 2 * cheb.n:
        return base, lay
    n, m, N = cheb.n, k2.size, lay.size
    M = np.zeros((m, N, N))
    L = np.zeros_like(M)
    C = np.zeros_like(M)
    con = np.zeros((m, N), dtype=bool)
    f = lay.fluid
    M[:, f, f] = base.M
    L[:, f, f] = base.L
    C[:, f, f] = base.C
    con[:, f] = base.constraint
    D = cheb.D
    for side, (wall, g, sl) in enumerate(((wall_lower, lay.lower, lay.lower_wall), (wall_upper, lay.upper, lay.upper_wall))):
        if g is None:
            continue
        _, kappa, alpha = wall
        nw = g.n
        M[:, sl, sl] = np.eye(nw)
        L[:, sl, sl] = alpha * (g.D2[None] - k2[:, None, None] * np.eye(nw)[None])
        outer, inner = lay.input_rows[side], lay.interface_rows[side]
        fl = n + (cheb.lower if side == 0 else cheb.upper)  # the fluid's theta wall node
        C[:, outer, outer] = 1.0
        C[:, inner, inner] = 1.0
        C[:, inner, fl] = -1.0
        C[:, fl, :] = 0.0
        C[:, fl, n:2 * n] = D[fl - n]
        C[:, fl, sl] -= kappa * g.D[inner - sl.start]
        con[:, [outer, inner]] = True
    return BlockSystem(M=M, L=L, C=C, constraint=con), lay


def steady_wall_lift(layout, k2) -> list:
    """Per dynamic wall of ``layout`` (:class:`WallLayout`), ``(m, n_wall)``: the discrete
    steady wall temperature of every mode ``k2`` with a unit interface value and a zero
    outer value (``None`` for a wall without nodes)."""
    lay = layout
    k2 = np.asarray(k2, dtype=float)
    out = []
    for side, g in enumerate((lay.lower, lay.upper)):
        if g is None:
            out.append(None)
            continue
        nw = g.n
        A = g.D2[None] - k2[:, None, None] * np.eye(nw)[None]
        outer = lay.input_rows[side] - (lay.lower_wall if side == 0 else lay.upper_wall).start
        inner = lay.interface_rows[side] - (lay.lower_wall if side == 0 else lay.upper_wall).start
        A[:, [outer, inner], :] = 0.0
        A[:, outer, outer] = A[:, inner, inner] = 1.0
        rhs = np.zeros((k2.size, nw))
        rhs[:, inner] = 1.0
        out.append(np.linalg.solve(A, rhs[..., None])[..., 0])
    return out


# ----------------------------------------------------------------------------- 3D explicit term
def field_buffers_3d(B: int, modes: int, nz: int) -> dict:
    """The arrays :func:`spectral_fields_3d` writes into: ``S (B, 9, modes, nz)`` and
    ``(B, modes, nz)`` work arrays."""
    shape = (B, modes, nz)
    return dict(S=np.empty((B, 9) + shape[1:], dtype=complex),
                **{k: np.empty(shape, dtype=complex) for k in ("c", "Du", "Dv", "Dw", "D2w", "Deta", "Dth")})


def mode_shares(buf: dict, modes: int, threads: int) -> list:
    """The mode ranges of :func:`~flowenvs.core.threads.aligned_shares` for ``threads`` threads, as
    :func:`~flowenvs.core.threads.run_parts` arguments, kept in ``buf`` (one list per count)."""
    key = ("mode_shares", modes, threads)
    if key not in buf:
        buf[key] = [(g,) for g in aligned_shares(modes, threads)]
    return buf[key]


def spectral_fields_3d(X, Y, DT, D2T, ikx, iky, inv_k2, buf, compiled=False, threads=1, levels=None):
    """The 9 spectral fields of the 3D products, ``S (B, 9, modes, nz)`` (flat modes): u, v, w,
    omega, i kx theta, i ky theta, D theta (the mean mode: U, V, 0, -dV/dz, dU/dz, 0), and
    ``D^2 w``, for ``X = [w | theta ...]`` and ``Y = eta`` (``DT``, ``D2T``: the transposed
    Chebyshev derivatives; ``ikx``, ``iky``, ``inv_k2``: ``(modes, 1)``), into the arrays of
    ``buf`` (:func:`field_buffers_3d`).  ``compiled``: the element-wise part compiled
    (:func:`~flowenvs.physics.rbc_kernels.fields_3d`; the same values to round-off), the modes in
    ranges (:func:`~flowenvs.core.threads.aligned_shares`) on ``threads`` threads (the same
    values whatever the count); with ``levels`` (a :class:`~flowenvs.core.fourier.LevelProducts`
    of 9 inputs) the fields go straight into its levels-first ``spec`` for
    :meth:`~flowenvs.core.fourier.LevelProducts.in_place`, and ``S`` is returned as None."""
    n = Y.shape[-1]
    S, c, Du, Dv = buf["S"], buf["c"], buf["Du"], buf["Dv"]
    u, v, wt, ox, oy, oz, tx, ty, tz = (S[:, i] for i in range(9))
    w, th = X[:, :, :n], X[:, :, n:2 * n]
    if compiled:
        Dw, D2w, Deta, Dth = buf["Dw"], buf["D2w"], buf["Deta"], buf["Dth"]
        m = Y.shape[1]
        layout = buf.get(("layout", levels is None))
        if layout is None:  # where each mode's values go: (destination, strides, offsets)
            if levels is None:  # modes first: mode i's levels from i nz on
                layout = (S.reshape(-1), 9 * m * n, m * n, 1, np.arange(m, dtype=np.int64) * n)
            else:  # levels first, in the padded rows of the level products
                spec, rows = levels.spec, levels.mode_rows_in
                sb, sf, sz, sr = (st // spec.itemsize for st in spec.strides[:4])
                layout = (levels.spec_flat, sb, sf, sz, np.where(rows >= 0, rows * sr + levels.mode_kx, -1))
            buf[("layout", levels is None)] = layout
        dst, sb, sf, sz, off = layout

        def ranges(share):
            for a, b in share:
                r = slice(a, b)
                np.matmul(w[:, r], DT, out=Dw[:, r])
                np.matmul(w[:, r], D2T, out=D2w[:, r])
                np.matmul(Y[:, r], DT, out=Deta[:, r])
                np.matmul(th[:, r], DT, out=Dth[:, r])
                rk.fields_3d(w[:, r], th[:, r], Y[:, r], Dw[:, r], D2w[:, r], Deta[:, r], Dth[:, r], ikx[r, 0],
                             iky[r, 0], inv_k2[r, 0], dst, off[r], sb, sf, sz, a == 0)

        run_parts(ranges, mode_shares(buf, m, threads))
        return (S if levels is None else None), D2w
    Dw = w @ DT
    D2w = w @ D2T
    Deta = Y @ DT
    np.copyto(wt, w)
    wt[:, 0] = 0.0
    horizontal_velocity(ikx, iky, inv_k2, Dw, Y, out=(u, v), work=c)
    horizontal_velocity(ikx, iky, inv_k2, D2w, Deta, out=(Du, Dv), work=c)
    u[:, 0] = w[:, 0]
    v[:, 0] = Y[:, 0]
    Du[:, 0] = Dw[:, 0]
    Dv[:, 0] = Deta[:, 0]
    np.subtract(np.multiply(iky, wt, out=ox), Dv, out=ox)  # iky w - Dv
    np.subtract(Du, np.multiply(ikx, wt, out=oy), out=oy)  # Du - ikx w
    np.copyto(oz, Y)
    oz[:, 0] = 0.0
    np.multiply(ikx, th, out=tx)
    np.multiply(iky, th, out=ty)
    tz[...] = th @ DT
    return S, D2w


def rotational_products(P, H, T):
    """``u x omega`` and ``-u . grad theta`` at the padded nodes: ``P (B, 9, ...)`` the physical
    fields of :func:`spectral_fields_3d`, ``H (B, 4, ...)`` the products, ``T`` a work array
    (the operations of ``v * oz - w * oy``, ... in their order: the same values bit for bit)."""
    u, v, w, ox, oy, oz, tx, ty, tz = (P[:, i] for i in range(9))
    for i, (a, b, c, d) in enumerate(((v, oz, w, oy), (w, ox, u, oz), (u, oy, v, ox))):
        np.subtract(np.multiply(a, b, out=H[:, i]), np.multiply(c, d, out=T), out=H[:, i])
    h = H[:, 3]
    np.add(np.multiply(u, tx, out=h), np.multiply(v, ty, out=T), out=h)
    np.add(h, np.multiply(w, tz, out=T), out=h)
    np.negative(h, out=h)
