"""Rayleigh-Benard convection with a lower-wall thermal actuator (Or & Speyer).

Units (docs/units.md): length d, time d^2/kappa, velocity kappa/d, temperature Delta T.
With theta the perturbation of the conduction profile ``T = 1 - z``,

    Pr^-1 (du/dt + u.grad u) = -grad pi + Ra theta e_z + lap u,
    dtheta/dt + u.grad theta = w + lap theta,          div u = 0,

no-slip walls at z = 0 and z = 1, theta(z=1) = 0 and theta(z=0) = theta_c (the
actuator, imposed as a boundary value at the new time level of every step).
``Ra`` here is based on the layer depth d (Ra_c = 1707.762).

Formulation: for every horizontal wavenumber k != 0 the wall-normal velocity w and
theta are advanced together (buoyancy and the w-source of theta implicit),

    d/dt lap w = Pr lap^2 w - Pr Ra k^2 theta + h_w,     w = dw/dz = 0 at both walls,
    d/dt theta = lap theta + w + h_theta,

and in 3D the vertical vorticity eta with eta = 0 at the walls.  The k = 0 slot of
the (w, theta) system holds the mean horizontal velocity U(z) and the mean
temperature Theta(z) (the slot of eta holds V(z)).  Nonlinear terms in rotational
form ``u x omega`` (velocity) and advective form (temperature) on the 3/2 grid.

A 2D plant is the 3D plant with one spanwise mode; it has a specialised (cheaper)
nonlinear term but shares operators, solvers and observables.

Options (docs/robustness.md): finite walls (``RBCParams.wall_lower`` / ``wall_upper`` =
``(thickness, k_wall / k_fluid)``), quasi-steady, i.e. an exact Robin row per Fourier mode
at the fluid interface (:func:`wall_robin`), the actuator then setting the wall's outer
surface; and an upper-wall temperature input (``RBCPlant.step(..., upper_hat=...)``,
double-plane actuation).  The defaults (isothermal walls, no upper input) are the plant
above, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..core import BlockStepper, BlockSystem, ChebyshevGrid, FourierGrid
from ._checks import ParamChecker

__all__ = [
    "RBCParams", "RBCPlant", "RollState", "steady_rolls", "wtheta_system", "RA_C", "K_C",
    "check_wall", "wall_robin", "conduction_profile", "RA_MAX", "check_rayleigh", "PRESETS_2D",
    "PRESETS_3D", "Preset", "preset_for", "resolution_check", "spectral_tails", "nusselt_estimate",
    "DevelopedState", "developed_state", "default_spinup_time", "free_fall_time",
]

RA_C = 1707.762
"""Critical Rayleigh number of the rigid-rigid layer (Chandrasekhar)."""
K_C = 3.1163
"""Critical horizontal wavenumber of the rigid-rigid layer."""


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
    wall_lower, wall_upper : (float, float) or None
        Finite walls (docs/robustness.md): ``(thickness, conductivity_ratio)`` of a solid
        wall below z = 0 (above z = 1), thickness in d, conductivity ratio
        ``k_wall / k_fluid``, both > 0.  The wall is quasi-steady (no heat capacity: an
        exact Robin condition per Fourier mode at the fluid interface, see
        :func:`wall_robin`); its outer surface carries the actuator temperature (lower
        wall) or the upper-wall input (0 without one).  ``Ra`` and the temperature unit
        stay those of the fluid layer's conduction drop.  ``None`` (default): isothermal
        walls, the temperature imposed at the fluid boundary itself.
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
        hs = np.atleast_1d(np.asarray(self.sensor_heights, dtype=float))
        if hs.ndim != 1 or hs.size == 0:
            bad("sensor_heights must be a non-empty sequence of heights")
        if np.any(~np.isfinite(hs)) or np.any(hs <= 0) or np.any(hs >= 1):
            bad(f"sensor heights must lie strictly inside (0, 1), got {tuple(hs)}")
        object.__setattr__(self, "sensor_heights", tuple(float(h) for h in hs))
        if self.dealias < 1:
            bad(f"dealias must be >= 1, got {self.dealias}")
        for name in ("wall_lower", "wall_upper"):
            try:
                object.__setattr__(self, name, check_wall(getattr(self, name), name))
            except ValueError as e:
                bad(str(e))

    @property
    def finite_walls(self) -> bool:
        """Whether either wall has a finite thickness/conductivity."""
        return self.wall_lower is not None or self.wall_upper is not None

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


# ----------------------------------------------------------------------------- walls
def check_wall(wall, name="wall", dynamic=False):
    """Validate a finite-wall spec: ``None`` or ``(thickness, conductivity_ratio)``, both
    positive and finite (a quasi-steady wall).  With ``dynamic=True`` (the linear models)
    also ``(thickness, conductivity_ratio, diffusivity_ratio)``: a wall with its own heat
    equation, ``diffusivity_ratio = kappa_wall / kappa_fluid`` (thermal diffusivities).
    Returns ``None`` or a tuple of floats."""
    if wall is None:
        return None
    what = "(thickness, conductivity_ratio" + (")" if not dynamic else "[, diffusivity_ratio])")
    try:
        vals = tuple(float(v) for v in wall)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be None or {what}, got {wall!r}") from None
    if len(vals) == 3 and not dynamic:
        raise ValueError(
            f"{name}: a dynamic wall (thickness, conductivity_ratio, diffusivity_ratio) is available in "
            f"the linear models only; the DNS has quasi-steady walls (thickness, conductivity_ratio)"
        )
    if len(vals) not in (2, 3):
        raise ValueError(f"{name} must be None or {what}, got {wall!r}")
    if not all(np.isfinite(v) and v > 0 for v in vals):
        raise ValueError(f"{name}: thickness and conductivity (and diffusivity) ratios must be positive and finite, got {wall!r}")
    return vals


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


# ----------------------------------------------------------------------------- plant
class RBCPlant:
    """Batched pseudo-spectral DNS of Rayleigh-Benard convection.

    Parameters
    ----------
    params : RBCParams
    batch : int
        Number of independent plants stepped together (leading axis of every array).
    linear : bool
        Drop the nonlinear terms: the plant is then the linearised conduction state
        advanced by exactly the DNS's linear step (the discrete-time linear twin).

    The state is ``X`` of shape ``(batch, modes, 2 nz)`` (``[w | theta]`` per mode,
    ``[U | Theta]`` in the mean mode) and, in 3D, ``Y`` of shape ``(batch, modes, nz)``
    (``eta``, ``V`` in the mean mode).  Modes are flattened from the Fourier mode shape
    ``(nx//2,)`` or ``(ny, nx//2)``; all fields are nodal values on the Chebyshev grid.
    """

    def __init__(self, params: RBCParams | None = None, batch: int = 1, linear: bool = False, **kw):
        if params is None:
            params = RBCParams(**kw)
        elif kw:
            params = params.replace(**kw)
        if int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be a positive integer, got {batch!r}")
        if not linear:
            check_rayleigh(params.Ra, params.ndim)
        self.params = p = params
        self.batch = int(batch)
        self.linear = bool(linear)
        if p.ndim == 2:
            self.fourier = FourierGrid((p.nx,), (p.Lx,), dealias=p.dealias)
        else:
            self.fourier = FourierGrid((p.ny, p.nx), (p.Ly, p.Lx), dealias=p.dealias)
        self.cheb = ChebyshevGrid(p.nz, 0.0, 1.0)
        f, c = self.fourier, self.cheb
        self.mode_shape = f.mode_shape
        self.n_modes = int(np.prod(f.mode_shape))
        n = c.n
        self.nz = n
        k2 = f.K2.reshape(-1)
        self._k2 = k2[:, None]
        self._ikx = (1j * f.KX.reshape(-1))[:, None]
        self._iky = (1j * f.KY.reshape(-1))[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(k2 > 0, 1.0 / np.where(k2 > 0, k2, 1.0), 0.0)
        self._inv_k2 = inv[:, None]
        self._DT = np.ascontiguousarray(c.D.T)
        self._D2T = np.ascontiguousarray(c.D2.T)
        self._active = f.active.reshape(-1)[:, None].astype(float)
        if p.ndim == 3:
            self._ky_mirror = (-np.arange(p.ny)) % p.ny  # index of -ky
        self.sys_wt = wtheta_system(p.Ra, p.Pr, k2, c, p.wall_lower, p.wall_upper)
        self.sys_wt.mass_fn = self._mass_wt
        # finite walls: the outer-surface value u enters the interface row as g(k) u
        kk = np.sqrt(k2)
        self._gain_lo = None if p.wall_lower is None else wall_robin(kk, p.wall_lower)[2]
        self._gain_up = None if p.wall_upper is None else wall_robin(kk, p.wall_upper)[2]
        systems = [self.sys_wt]
        if p.ndim == 3:
            self.sys_eta = eta_system(p.Pr, k2, c)
            self.sys_eta.mass_fn = np.copy  # M = I
            systems.append(self.sys_eta)
        self._D12 = np.concatenate([c.D, c.D2])  # [Dw; D2w] in the z-first layout of the 2D term
        self._cu = self._ikx * self._inv_k2  # u = (i kx / k^2) Dw in 2D
        self._D2Tc = self._D2T.astype(complex)  # numpy would convert a real one per product
        self.stepper = BlockStepper(systems, self._explicit, p.dt, p.scheme)
        self._sensor_P = c.interpolation_matrix(p.sensor_heights)
        self._nu_rows = np.stack([c.D[c.lower], c.D[c.upper]])  # d/dz at the walls
        self._bc = np.zeros((self.batch, self.n_modes, 2 * n), dtype=complex)
        self._last = (None, None)  # (state, D2w) of the last explicit evaluation
        self._buf = {}
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, X=None, Y=None):
        """Set the state (default: the conduction state, all zeros) and time 0."""
        B, m, n = self.batch, self.n_modes, self.nz
        self.X = np.zeros((B, m, 2 * n), dtype=complex) if X is None else self._check(X, (B, m, 2 * n))
        if self.params.ndim == 3:
            self.Y = np.zeros((B, m, n), dtype=complex) if Y is None else self._check(Y, (B, m, n))
        else:
            self.Y = None
        self.t = np.zeros(B)
        self.wall = np.zeros((B, m), dtype=complex)
        self.wall_upper = np.zeros((B, m), dtype=complex)
        self._last = (None, None)
        self.stepper.reset_history()

    def set_member(self, b, X, Y=None):
        """Replace the state of batch member(s) ``b`` (time reset to 0), leaving the others."""
        self.X[b] = X
        if self.Y is not None:
            self.Y[b] = 0.0 if Y is None else Y
        self.t[b] = 0.0
        self.wall[b] = 0.0
        self.wall_upper[b] = 0.0
        self._last = (None, None)
        self.stepper.reset_history(b)

    def set_rayleigh(self, Ra: float) -> None:
        """Step change of the Rayleigh number now, by a sudden change of the wall
        temperature difference from Delta T to r Delta T (r = Ra_new / Ra_old).

        The fluid does not feel the step at once: in units of the new Delta T the
        interior temperature is the old one divided by r, so the perturbation of the new
        conduction profile is ``theta / r - (1 - 1/r)(1 - z)``.  That horizontally uniform
        part is the transient conductive temperature: it relaxes by diffusion towards the
        new linear profile (the heat equation with the new wall values), while the
        perturbations evolve about it.  Velocities are unchanged (their units do not
        involve Delta T).  The implicit operators are rebuilt for the new Ra and the
        multistep history restarts (all members share one Ra).
        """
        Ra = float(Ra)
        new = self.params.replace(Ra=Ra)  # validates
        if not self.linear:
            check_rayleigh(Ra, new.ndim)
        r = Ra / self.params.Ra
        n = self.nz
        z = self.cheb.z
        X = self.X.copy()
        X[:, :, n:] /= r
        X[:, 0, n:] -= (1.0 - 1.0 / r) * (1.0 - z)
        # isothermal walls hold their imposed values: theta(1) = upper input (0 unless
        # actuated), theta(0) = actuator; a finite wall's Robin row is imposed by the next step
        if new.wall_upper is None:
            X[:, :, n + self.cheb.upper] = self.wall_upper
        if new.wall_lower is None:
            X[:, :, n + self.cheb.lower] = self.wall
        self.params = new
        k2 = self.fourier.K2.reshape(-1)
        self.sys_wt = wtheta_system(new.Ra, new.Pr, k2, self.cheb, new.wall_lower, new.wall_upper)
        self.sys_wt.mass_fn = self._mass_wt
        systems = [self.sys_wt] + ([self.sys_eta] if new.ndim == 3 else [])
        self.stepper = BlockStepper(systems, self._explicit, new.dt, new.scheme)
        self.X = X
        self._last = (None, None)

    def _check(self, a, shape):
        a = np.array(a, dtype=complex)
        if a.shape != shape:
            raise ValueError(f"state must have shape {shape}, got {a.shape}")
        return a

    def spectral(self, a):
        """Reshape a flat-mode array ``(B, modes, ...)`` to ``(B, *mode_shape, ...)``."""
        return a.reshape(a.shape[:1] + self.mode_shape + a.shape[2:])

    def flat(self, a):
        return a.reshape(a.shape[:1] + (self.n_modes,) + a.shape[1 + len(self.mode_shape):])

    # ------------------------------------------------------------------ stepping
    def step(self, wall_hat=None, nsteps: int = 1, upper_hat=None):
        """Advance ``nsteps`` solver steps with the wall temperatures held.

        ``wall_hat``: Fourier coefficients of theta_c (the lower-wall actuator), shape
        ``(B, *mode_shape)`` (see :meth:`wall_from_values`); ``None`` keeps the previous
        value.  ``upper_hat``: the same for an upper-wall actuator (double-plane
        actuation; the upper-wall temperature perturbation, default 0 forever); ``None``
        keeps the previous value.  With a finite wall (``RBCParams.wall_lower`` /
        ``wall_upper``) the value is that of the wall's outer surface.
        """
        if wall_hat is not None:
            w = np.asarray(wall_hat, dtype=complex).reshape(self.batch, self.n_modes)
            if not np.all(np.isfinite(w)):
                raise ValueError("wall temperature must be finite")
            self.wall = w * self._active[:, 0]
        if upper_hat is not None:
            w = np.asarray(upper_hat, dtype=complex).reshape(self.batch, self.n_modes)
            if not np.all(np.isfinite(w)):
                raise ValueError("upper_hat: wall temperature must be finite")
            self.wall_upper = w * self._active[:, 0]
        n = self.nz
        if self._gain_lo is None:
            self._bc[:, :, n + self.cheb.lower] = self.wall
        else:
            self._bc[:, :, n + self.cheb.lower] = self.wall * self._gain_lo
        if self._gain_up is None:
            self._bc[:, :, n + self.cheb.upper] = self.wall_upper
        else:
            self._bc[:, :, n + self.cheb.upper] = self.wall_upper * self._gain_up
        bc = [self._bc] if self.Y is None else [self._bc, None]
        for _ in range(int(nsteps)):
            states = [self.X] if self.Y is None else [self.X, self.Y]
            new = self.stepper.step(states, 0.0, bc)
            self.X = new[0]
            if self.Y is not None:
                self.Y = self._hermitian(new[1])
                self.X = self._hermitian(self.X)
            self.t = self.t + self.params.dt

    def _hermitian(self, a):
        """Project the kx = 0 column onto a(-ky) = conj(a(ky)) (3D only).

        The real transforms ignore the anti-Hermitian part of that column, so nothing
        physical sees or damps it, while the linear operators would let round-off in it
        grow at the open-loop rate; projecting every step keeps the state a real field.
        """
        ny, nkx = self.mode_shape
        b = a.reshape(a.shape[0], ny, nkx, a.shape[-1])
        col = b[:, :, 0]
        b[:, :, 0] = 0.5 * (col + np.conj(col[:, self._ky_mirror]))
        return a

    def wall_from_values(self, values) -> np.ndarray:
        """Fourier coefficients of a lower-wall temperature given at equispaced points.

        ``values``: ``(B, n_act)`` in 2D or ``(B, n_act_y, n_act_x)`` in 3D, on the
        periodic cell; the band-limited (trigonometric) interpolant is used.
        """
        return self.fourier.from_values(values)

    # ------------------------------------------------------------------ physics
    def _velocity(self, X, Y):
        """Spectral u, v, w, their vorticity and Dtheta helpers (flat modes)."""
        n = self.nz
        w = X[:, :, :n]
        th = X[:, :, n:]
        Dw = w @ self._DT
        D2w = w @ self._D2T
        ikx, iky, ik2 = self._ikx, self._iky, self._inv_k2
        wt = w.copy()
        wt[:, 0] = 0.0
        if Y is None:
            u = (ikx * ik2) * Dw
            u[:, 0] = w[:, 0]
            om_y = (ikx * ik2) * D2w - ikx * wt
            om_y[:, 0] = Dw[:, 0]
            return dict(u=u, w=wt, om_y=om_y, th=th)
        eta = Y
        Deta = eta @ self._DT
        u = ik2 * (ikx * Dw + iky * eta)
        v = ik2 * (iky * Dw - ikx * eta)
        Du = ik2 * (ikx * D2w + iky * Deta)
        Dv = ik2 * (iky * D2w - ikx * Deta)
        u[:, 0] = w[:, 0]
        v[:, 0] = eta[:, 0]
        Du[:, 0] = Dw[:, 0]
        Dv[:, 0] = Deta[:, 0]
        om_x = iky * wt - Dv
        om_y = Du - ikx * wt
        om_z = eta.copy()
        om_z[:, 0] = 0.0
        return dict(u=u, v=v, w=wt, om_x=om_x, om_y=om_y, om_z=om_z, th=th)

    def _mass_wt(self, x):
        """``M x`` of the (w, theta) system: ``[lap w, theta]`` (``[U, Theta]`` at k = 0)."""
        n = self.nz
        out = np.empty_like(x)
        out[:, :, n:] = x[:, :, n:]
        out[:, 0, :n] = x[:, 0, :n]
        w = x[:, 1:, :n]
        last, d2w = self._last  # D2w of the last explicit evaluation, z-first (B, n, m)
        d2w = np.swapaxes(d2w, 1, 2)[:, 1:] if last is x else w @ self._D2Tc
        np.multiply(self._k2[1:], w, out=out[:, 1:, :n])
        np.subtract(d2w, out[:, 1:, :n], out=out[:, 1:, :n])
        return out

    def _buffers(self, B):
        """Work arrays of the 2D nonlinear term for batch size ``B`` (reused every step).

        The nonlinear term works in the ``zfirst`` layout ``(B, field, nz, modes)``: the
        Fourier transforms then run along contiguous rows, and the real Chebyshev
        derivative matrices act on a complex field viewed as real ``(nz, 2 modes)``
        (one real matrix product instead of a complex one of four times the work).
        """
        buf = self._buf.get(B)
        if buf is None:
            m, n, npx = self.n_modes, self.nz, self.fourier.npad[-1]
            buf = self._buf[B] = dict(
                T=np.empty((B, 2, n, m), dtype=complex),  # w, theta
                d=np.empty((B, 3 * n, m), dtype=complex),  # Dw, D2w, Dtheta
                S=self.fourier.padded_work((B, 5), n),  # u, w, omega_y, dtheta/dx, dtheta/dz
                P=np.empty((B, 5, n, npx)),
                H=np.empty((B, 3, n, npx)),
                Ht=np.empty((B, 3, n, npx // 2 + 1), dtype=complex),
                Nt=np.empty((B, 2, n, m), dtype=complex),
                c=np.empty((B, n, m), dtype=complex),
                r=np.empty((B, n, npx)),
            )
        return buf

    _CHUNK = 8

    def _explicit_2d(self, X):
        B = X.shape[0]
        c = self._CHUNK
        if B <= c:
            N, D2w = self._explicit_2d_chunk(X)
            self._last = (X, D2w)
            return [N]
        N = np.empty_like(X)
        D2w = np.empty((B, self.nz, self.n_modes), dtype=complex)
        for i in range(0, B, c):
            D2w[i : i + c] = self._explicit_2d_chunk(X[i : i + c], N[i : i + c])[1]
        self._last = (X, D2w)
        return [N]

    def _explicit_2d_chunk(self, X, N=None):
        """The 2D nonlinear term of ``X`` (into ``N`` if given); returns ``(N, D2w)``, D2w
        a view of a work buffer (z-first)."""
        n, B, m = self.nz, X.shape[0], self.n_modes
        buf = self._buffers(B)
        ikx, cu, k2 = self._ikx[:, 0], self._cu[:, 0], self._k2[:, 0]  # broadcast along the modes
        T = buf["T"]
        np.copyto(T, X.reshape(B, m, 2, n).transpose(0, 2, 3, 1))  # z-first w, theta
        w, th = T[:, 0], T[:, 1]
        d = buf["d"]
        np.matmul(self._D12, w.view(float), out=d[:, : 2 * n].view(float))
        np.matmul(self.cheb.D, th.view(float), out=d[:, 2 * n :].view(float))
        Dw, D2w, Dth = d[:, :n], d[:, n : 2 * n], d[:, 2 * n :]
        S = buf["S"][..., :m]
        np.multiply(cu, Dw, out=S[:, 0])  # u
        S[:, 0, :, 0] = w[:, :, 0]  # mean flow U
        S[:, 1] = w
        S[:, 1, :, 0] = 0.0
        np.multiply(cu, D2w, out=S[:, 2])  # omega_y = Du - i kx w
        S[:, 2] -= np.multiply(ikx, w, out=buf["c"])
        S[:, 2, :, 0] = Dw[:, :, 0]  # dU/dz
        np.multiply(ikx, th, out=S[:, 3])  # dtheta/dx
        S[:, 4] = Dth
        P = self.fourier.to_physical_into(buf["S"], buf["P"])
        u, w_, om = P[:, 0], P[:, 1], P[:, 2]
        H = buf["H"]
        np.multiply(w_, om, out=H[:, 0])  # -H_x
        np.multiply(u, om, out=H[:, 1])  # H_z
        np.multiply(u, P[:, 3], out=H[:, 2])
        H[:, 2] += np.multiply(w_, P[:, 4], out=buf["r"])  # -H_theta
        F = self.fourier.to_spectral_into(H, buf["Ht"])  # (B, 3, n, m), z-first
        Nt = buf["Nt"]
        c = np.multiply(ikx, F[:, 0], out=buf["c"])
        np.matmul(self.cheb.D, c.view(float), out=Nt[:, 0].view(float))
        Nt[:, 0] -= np.multiply(k2, F[:, 1], out=buf["c"])
        Nt[:, 0, :, 0] = -F[:, 0, :, 0]
        np.negative(F[:, 2], out=Nt[:, 1])
        if N is None:
            N = np.empty((B, m, 2 * n), dtype=complex)
        np.copyto(N.reshape(B, m, 2, n), Nt.transpose(0, 3, 1, 2))
        return N, D2w

    _CHUNK_3D = 2

    def _explicit(self, states, t):
        X = states[0]
        Y = states[1] if len(states) > 1 else None
        if self.linear:
            return [np.zeros_like(s) for s in states]
        if Y is None:
            return self._explicit_2d(X)
        c = self._CHUNK_3D
        if X.shape[0] <= c:
            return self._explicit_3d(X, Y)
        # members in small groups: the working set stays in cache, the temporaries small
        out = [np.empty_like(X), np.empty_like(Y)]
        for i in range(0, X.shape[0], c):
            out[0][i : i + c], out[1][i : i + c] = self._explicit_3d(X[i : i + c], Y[i : i + c])
        return out

    def _explicit_3d(self, X, Y):
        q = self._velocity(X, Y)
        n = self.nz
        th = q["th"]
        thz = th @ self._DT
        ikx, iky = self._ikx, self._iky
        f = self.fourier
        B = X.shape[0]
        S = np.stack([q["u"], q["v"], q["w"], q["om_x"], q["om_y"], q["om_z"], ikx * th, iky * th, thz], axis=1)
        P = f.to_physical(self.spectral_stack(S), zfirst=True)
        u, v, w, ox, oy, oz, tx, ty, tz = (P[:, i] for i in range(9))
        H = np.stack([v * oz - w * oy, w * ox - u * oz, u * oy - v * ox, -(u * tx + v * ty + w * tz)], axis=1)
        Hh = f.to_spectral(H, zfirst=True).reshape(B, 4, self.n_modes, n)
        Hx, Hy, Hz, Ht = Hh[:, 0], Hh[:, 1], Hh[:, 2], Hh[:, 3]
        Nw = -((ikx * Hx + iky * Hy) @ self._DT) - self._k2 * Hz
        Nw[:, 0] = Hx[:, 0]
        Ne = ikx * Hy - iky * Hx
        Ne[:, 0] = Hy[:, 0]
        return [np.concatenate([Nw, Ht], axis=-1), Ne]

    def spectral_stack(self, S):
        """``(B, F, modes, nz)`` -> ``(B, F, *mode_shape, nz)``."""
        return S.reshape(S.shape[:2] + self.mode_shape + S.shape[3:])

    # ------------------------------------------------------------------ observables
    @property
    def theta(self) -> np.ndarray:
        """Spectral theta, ``(B, *mode_shape, nz)`` (perturbation of conduction)."""
        return self.spectral(self.X[:, :, self.nz:])

    @property
    def mean_theta(self) -> np.ndarray:
        """Horizontal-mean theta profile ``(B, nz)`` on the Chebyshev nodes."""
        return self.X[:, 0, self.nz:].real

    def nusselt(self) -> np.ndarray:
        """Nusselt number at the lower and upper walls, ``(B, 2)``: ``1 - d<theta>/dz``."""
        return 1.0 - self.mean_theta @ self._nu_rows.T

    def velocity(self):
        """Spectral ``(u, v, w)`` each ``(B, *mode_shape, nz)`` (``v`` is zeros in 2D)."""
        q = self._velocity(self.X, self.Y)
        v = q.get("v", np.zeros_like(q["u"]))
        return tuple(self.spectral(a) for a in (q["u"], v, q["w"]))

    def _volume_mean_square(self, a_flat):
        ms = self.fourier.mean_square(self.spectral(a_flat))
        return self.cheb.integrate(ms)

    def kinetic_energy(self) -> np.ndarray:
        """Volume-mean kinetic energy ``<|u|^2>/2`` in (kappa/d)^2, shape ``(B,)``."""
        q = self._velocity(self.X, self.Y)
        e = self._volume_mean_square(q["u"]) + self._volume_mean_square(q["w"])
        if "v" in q:
            e = e + self._volume_mean_square(q["v"])
        return 0.5 * e

    def theta_rms(self) -> np.ndarray:
        """Volume rms of theta, shape ``(B,)``."""
        return np.sqrt(self._volume_mean_square(self.X[:, :, self.nz:]))

    def wall_rms(self) -> np.ndarray:
        """rms over the lower wall of the actuator temperature theta_c, ``(B,)``."""
        ms = self.fourier.mean_square(self.spectral(self.wall[:, :, None]))[..., 0]
        return np.sqrt(ms)

    def sensors_spectral(self, heights=None) -> np.ndarray:
        """Spectral theta on the sensor planes, ``(B, planes, *mode_shape)``."""
        P = self._sensor_P if heights is None else self.cheb.interpolation_matrix(heights)
        s = self.X[:, :, self.nz:] @ P.T  # (B, modes, planes)
        s = np.moveaxis(s, -1, 1)
        return s.reshape(s.shape[:2] + self.mode_shape)

    def sensors(self, n_obs=None, heights=None) -> np.ndarray:
        """theta on the sensor planes at ``n_obs`` equispaced points per direction.

        Shape ``(B, planes, n_obs)`` in 2D and ``(B, planes, n_obs, n_obs)`` in 3D.
        """
        s = self.sensors_spectral(heights)
        size = self.fourier.n if n_obs is None else (int(n_obs),) * self.fourier.ndim
        return self.fourier.values(s, size=size)

    def temperature_field(self) -> np.ndarray:
        """Physical theta on the (unpadded) grid, ``(B, [ny,] nx, nz)``."""
        return self.fourier.to_physical(self.theta, padded=False)

    def cfl(self) -> np.ndarray:
        """Advective CFL number ``dt max_nodes(|u|/dx + |v|/dy + |w|/dz_local)``, ``(B,)``.

        ``dz_local`` is the smaller Chebyshev spacing next to each node (the spacing is
        smallest at the walls, where w vanishes, so a global max |w| over the smallest
        spacing would overstate the limit many times).
        """
        f = self.fourier
        dz = np.diff(self.cheb.z)
        dz_loc = np.minimum(np.r_[dz[0], dz], np.r_[dz, dz[-1]])
        u, v, w = (f.to_physical(a, padded=False) for a in self.velocity())
        c = np.abs(u) * (f.n[-1] / f.lengths[-1]) + np.abs(w) / dz_loc
        if f.ndim == 2:
            c = c + np.abs(v) * (f.n[0] / f.lengths[0])
        return self.params.dt * c.reshape(self.batch, -1).max(axis=1)

    def is_finite(self) -> np.ndarray:
        ok = np.isfinite(self.X).all(axis=(1, 2))
        if self.Y is not None:
            ok &= np.isfinite(self.Y).all(axis=(1, 2))
        return ok


# ----------------------------------------------------------------------------- steady rolls
@dataclass(frozen=True)
class RollState:
    """A converged steady 2D roll solution on one wavelength ``2 pi / alpha``.

    Attributes
    ----------
    X : (nx//2, 2 nz) complex array
        State of a 2D :class:`RBCPlant` (single member) with ``alpha_x = alpha``.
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
        Xs = np.zeros((1,) + plant.mode_shape + (2 * self.nz,), dtype=complex)
        Ys = np.zeros((1,) + plant.mode_shape + (self.nz,), dtype=complex) if p.ndim == 3 else None
        src = self.X
        if p.ndim == 2:
            j = np.arange(src.shape[0])
            keep = j * r < plant.mode_shape[0]
            Xs[0, j[keep] * r] = src[keep]
            return Xs.reshape(plant.n_modes, -1), None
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
        return Xs.reshape(plant.n_modes, -1), Ys.reshape(plant.n_modes, -1)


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
    wall_lower, wall_upper : (thickness, conductivity_ratio), optional
        Finite walls (as :class:`RBCParams`); default isothermal.

    Returns
    -------
    RollState
        With attribute ``nusselt`` (mean of the two walls).
    """
    nz = 33 if nz is None else int(nz)
    nx = 32 if nx is None else int(nx)
    key = (float(Ra), float(Pr), float(alpha), nz, nx, float(tol))
    wall_lower, wall_upper = check_wall(wall_lower, "wall_lower"), check_wall(wall_upper, "wall_upper")
    if wall_lower is not None or wall_upper is not None:
        key = key + (wall_lower, wall_upper)
    if key in _ROLL_CACHE:
        return _ROLL_CACHE[key]
    if dt is None:
        # today's step where it works (bit for bit); halved on divergence (higher Ra)
        dt = _default_dt(Ra)
        for _ in range(6):
            try:
                st = _march_rolls(Ra, Pr, alpha, nz, nx, tol, t_max, dt, progress, wall_lower, wall_upper)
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
            st = _march_rolls(Ra, Pr, alpha, nz, nx, tol, t_max, float(dt), progress, wall_lower, wall_upper)
        except _RollsDiverged:
            raise RuntimeError(
                f"steady_rolls diverged at Ra={Ra:g}, Pr={Pr:g}, alpha={alpha:g} on {nx} x {nz} with "
                f"dt={dt:g}; try a smaller dt"
            ) from None
    _ROLL_CACHE[key] = st
    return st


class _RollsDiverged(RuntimeError):
    pass


def _march_rolls(Ra, Pr, alpha, nz, nx, tol, t_max, dt, progress, wall_lower, wall_upper) -> RollState:
    plant = RBCPlant(RBCParams(Ra=Ra, Pr=Pr, alpha_x=alpha, nx=nx, nz=nz, dt=dt, scheme="sbdf2",
                               wall_lower=wall_lower, wall_upper=wall_upper))
    n = plant.nz
    X = np.zeros((1, plant.n_modes, 2 * n), dtype=complex)
    z = plant.cheb.z
    X[0, 1, n:] = 0.05 * np.sin(np.pi * z)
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
            if not plant.is_finite().all():
                raise _RollsDiverged(f"steady_rolls diverged at Ra={Ra}; try a smaller dt")
            norm = np.linalg.norm(plant.X)
            res = np.linalg.norm(plant.X - prev) / (norm * check * dt)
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


# ----------------------------------------------------------------------------- Ra range, presets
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
    Preset(3.0e4, 32, 33, 1.0e-4, 10),
    Preset(1.0e5, 48, 49, 1.0e-5, 50),
)
"""3D presets (Lx = Ly = 2 pi); see :data:`PRESETS_2D`."""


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

    s = min(1.0, math.sqrt(7.0 / float(Pr)))
    dt = row.dt * s if s < 1.0 else row.dt
    ci = row.control_interval if s == 1.0 else max(1, int(round(row.control_interval / s)))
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
    th = plant.spectral(plant.X[member : member + 1, :, n:])[0]  # (*mode_shape, nz)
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


# ----------------------------------------------------------------------------- developed state
DEVELOPED_VERSION = 1
"""Version of the developed-state recipe; a change in it (or in the plant's numerics)
bumps this and old cache entries are rebuilt."""


def default_spinup_time(Ra: float, Pr: float) -> float:
    """Spin-up length of a developed state: 150 free-fall times (diffusion times)."""
    return 150.0 * free_fall_time(Ra, Pr)


@dataclass(frozen=True)
class DevelopedState:
    """A developed (time-dependent) convecting state from a seeded spin-up.

    ``X`` (and ``Y`` in 3D) one member's state of an :class:`RBCPlant` with ``params``;
    ``nusselt_mean`` / ``nusselt_std``: time mean and std of the wall-mean Nu over the last
    third of the spin-up; ``times`` / ``nusselt``: the record; ``tails``: the spectral
    tails (:func:`spectral_tails`) of the final state; ``path``: the cache file or None."""

    params: RBCParams
    t_spin: float
    seed: int
    X: np.ndarray = field(repr=False)
    Y: np.ndarray | None = field(repr=False)
    nusselt_mean: float
    nusselt_std: float
    times: np.ndarray = field(repr=False)
    nusselt: np.ndarray = field(repr=False)
    tails: dict
    path: object = None


_DEVELOPED: dict = {}


def _state_spec(params: RBCParams, t_spin: float, seed: int, amplitude: float) -> dict:
    """Every parameter that changes a developed state (the cache key and its check)."""
    p = params
    return dict(
        version=DEVELOPED_VERSION, Ra=p.Ra, Pr=p.Pr, alpha_x=p.alpha_x, alpha_y=p.alpha_y, nx=p.nx,
        ny=p.ny, nz=p.nz, dt=p.dt, scheme=p.scheme, dealias=p.dealias,
        wall_lower=None if p.wall_lower is None else list(p.wall_lower),
        wall_upper=None if p.wall_upper is None else list(p.wall_upper),
        t_spin=float(t_spin), seed=int(seed), amplitude=float(amplitude),
    )


def load_npz_entry(path, spec: dict, arrays: tuple) -> dict | None:
    """Read a cache entry written by :func:`save_npz_entry`; ``None`` if absent.  A file that
    does not load, lacks an array, records another spec or holds non-finite values is
    reported (``RuntimeWarning``) and treated as absent, so the caller rebuilds it."""
    import json
    import warnings
    from pathlib import Path

    path = Path(path)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            got = {k: z[k] for k in arrays if k in z.files}
        want = json.loads(json.dumps(spec, sort_keys=True, default=float))
        if meta.get("spec") != want:
            raise ValueError("its recorded parameters differ from the requested ones (stale entry)")
        for k in arrays:
            if k not in got:
                raise ValueError(f"array {k!r} missing")
            if got[k].dtype.kind in "fc" and not np.all(np.isfinite(got[k])):
                raise ValueError(f"array {k!r} is not finite")
        got["meta"] = meta
        return got
    except Exception as e:  # noqa: BLE001  (any unreadable entry is rebuilt, never used)
        warnings.warn(f"flowenvs cache entry {path} is unusable ({e}); rebuilding it", RuntimeWarning, stacklevel=3)
        return None


def save_npz_entry(path, spec: dict, extra_meta: dict | None = None, **arrays) -> None:
    """Write a cache entry atomically (a temporary file, then a rename): the arrays plus a
    JSON ``meta`` holding ``spec`` (checked on load) and ``extra_meta``."""
    import json
    import os
    from pathlib import Path

    from .. import __version__

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = dict(spec=json.loads(json.dumps(spec, sort_keys=True, default=float)), flowenvs=__version__,
                **(extra_meta or {}))
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(meta, sort_keys=True, default=float)), **arrays)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def developed_state(
    params: RBCParams,
    t_spin: float | None = None,
    seed: int = 0,
    *,
    amplitude: float = 1.0e-3,
    cache: bool = True,
    progress: bool = True,
) -> DevelopedState:
    """A developed convecting state: the conduction state plus seeded noise on theta (std
    ``amplitude`` at the interior nodes), marched without control for ``t_spin`` diffusion
    times (default :func:`default_spinup_time`, 150 free-fall times) with the plant of
    ``params`` (its grid, ``dt`` and scheme).

    With ``cache=True`` the result is stored in the user's cache directory
    (:mod:`flowenvs.cache`, kind ``rbc-developed``, keyed by every parameter that changes
    the state, :data:`DEVELOPED_VERSION` included) and read back later; a corrupt or stale
    entry is detected and rebuilt.  ``progress``: a tqdm bar while building.  A spin-up
    that diverges raises ``RuntimeError`` naming the parameters and grid, and writes no
    entry.
    """
    from ..cache import cache_path

    p = params
    check_rayleigh(p.Ra, p.ndim)
    t_spin = default_spinup_time(p.Ra, p.Pr) if t_spin is None else float(t_spin)
    if not (math.isfinite(t_spin) and t_spin > 0):
        raise ValueError(f"t_spin must be positive, got {t_spin!r}")
    spec = _state_spec(p, t_spin, seed, amplitude)
    key = tuple(sorted((k, str(v)) for k, v in spec.items()))
    if key in _DEVELOPED:
        return _DEVELOPED[key]
    path = cache_path("rbc-developed", spec, create=False) if cache else None
    arrays = ("X", "times", "nusselt") + (("Y",) if p.ndim == 3 else ())
    got = load_npz_entry(path, spec, arrays) if cache else None
    if got is not None:
        m = got["meta"]
        st = DevelopedState(
            params=p, t_spin=t_spin, seed=int(seed), X=got["X"], Y=got.get("Y"),
            nusselt_mean=float(m["nusselt_mean"]), nusselt_std=float(m["nusselt_std"]),
            times=got["times"], nusselt=got["nusselt"], tails=dict(m["tails"]), path=path,
        )
        _DEVELOPED[key] = st
        return st
    st = _spin_up(p, t_spin, int(seed), amplitude, progress)
    if cache:
        arr = dict(X=st.X, times=st.times, nusselt=st.nusselt)
        if st.Y is not None:
            arr["Y"] = st.Y
        try:
            path = cache_path("rbc-developed", spec, create=True)
            save_npz_entry(path, spec, dict(nusselt_mean=st.nusselt_mean, nusselt_std=st.nusselt_std, tails=st.tails),
                           **arr)
            st = replace(st, path=path)
        except OSError as e:  # an unwritable cache: keep the state in memory, say so
            import warnings

            warnings.warn(f"could not write the spin-up to the flowenvs cache ({e}); it is kept in memory only",
                          RuntimeWarning, stacklevel=2)
    _DEVELOPED[key] = st
    return st


def _grid_text(p: RBCParams) -> str:
    g = f"{p.nx} x {p.nz}" if p.ndim == 2 else f"{p.nx} x {p.ny} x {p.nz}"
    return f"Ra={p.Ra:g}, Pr={p.Pr:g}, grid {g} (nx{' x ny' if p.ndim == 3 else ''} x nz), dt={p.dt:g}, {p.scheme}"


def _spin_up(p: RBCParams, t_spin: float, seed: int, amplitude: float, progress: bool) -> DevelopedState:
    plant = RBCPlant(p)
    rng = np.random.default_rng(seed)
    n = plant.nz
    grid = plant.fourier.n
    f = np.zeros(grid + (n,))
    f[..., 1:-1] = amplitude * rng.standard_normal(grid + (n - 2,))
    X = np.zeros((1, plant.n_modes, 2 * n), dtype=complex)
    X[0, :, n:] = plant.fourier.to_spectral(f, padded=False).reshape(plant.n_modes, n)
    plant.reset(X)
    total = int(math.ceil(t_spin / p.dt - 1e-9))
    chunk = max(1, min(total, int(round(0.5 * free_fall_time(p.Ra, p.Pr) / p.dt))))
    times, nus = [0.0], [1.0]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, desc=f"spin-up Ra={p.Ra:g} {p.nx}x{p.nz}", unit="step", leave=False)
    done = 0
    try:
        while done < total:
            k = min(chunk, total - done)
            with np.errstate(all="ignore"):
                plant.step(None, k)
            done += k
            if bar is not None:
                bar.update(k)
            ok = bool(plant.is_finite().all()) and float(plant.theta_rms()[0]) < 10.0
            if ok:
                with np.errstate(all="ignore"):
                    ok = float(plant.cfl()[0]) <= 1.0
            if not ok:
                raise RuntimeError(
                    f"the convection spin-up diverged at t={plant.t[0]:.4g} of {t_spin:.4g} ({_grid_text(p)}); "
                    f"use a smaller dt or a finer grid (the presets of docs/convection-presets.md are safe)"
                )
            times.append(float(plant.t[0]))
            nus.append(float(plant.nusselt()[0].mean()))
    finally:
        if bar is not None:
            bar.close()
    times, nus = np.array(times), np.array(nus)
    tail = times >= times[-1] * (2.0 / 3.0)
    return DevelopedState(
        params=p, t_spin=t_spin, seed=seed, X=plant.X[0].copy(),
        Y=None if plant.Y is None else plant.Y[0].copy(),
        nusselt_mean=float(nus[tail].mean()), nusselt_std=float(nus[tail].std()),
        times=times, nusselt=nus, tails=spectral_tails(plant), path=None,
    )
