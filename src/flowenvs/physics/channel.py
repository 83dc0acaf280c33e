"""Plane channel flow with wall blowing/suction (Lee, Cortelezzi, Kim & Speyer; Min et al.).

Units (docs/units.md): length h (channel half height), velocity U_c (laminar centreline
velocity), time h / U_c, pressure rho U_c^2; ``Re = U_c h / nu`` (2000 by default).
Walls at y = -1 and y = +1, periodic in x (streamwise, period ``Lx = 2 pi / alpha``)
and, in 3D, in z (spanwise, ``Lz = 2 pi / beta``).  The flow is driven at constant
mass flux ``Q = int U dy = 4/3`` (laminar ``U = 1 - y^2``, drag ``D = 2``).

The velocity is split into the laminar Poiseuille flow and a perturbation,
``u = (1 - y^2) e_x + u'``; the perturbation (its horizontal mean included) is
the state.  For every horizontal wavenumber ``k = (alpha_k, beta_k) != 0`` the
wall-normal velocity v and the wall-normal vorticity ``eta = du/dz - dw/dx`` obey the
Orr-Sommerfeld / Squire equations about the laminar flow plus explicit nonlinear
terms (Kim, Moin & Moser 1987),

    d/dt lap v = -i a U lap v + i a U'' v + (1/Re) lap^2 v + h_v,
    d/dt eta   = -i a U eta + (1/Re) lap eta - i b U' v + h_eta,

with ``h_v = -d/dy (i a H_x + i b H_z) - k^2 H_y``, ``h_eta = i b H_x - i a H_z`` and
``H = u' x omega'`` (rotational form on the 3/2-padded grid).  The Orr-Sommerfeld and
Squire operators are implicit (the same operators as :mod:`flowenvs.linear.orr_sommerfeld`);
the lift-up coupling ``-i b U' v`` is explicit (it is linear and not stiff).  Boundary
conditions (the actuator): ``v = v_w``, ``dv/dy = 0``, ``eta = 0`` at both walls, imposed
at the new time level of every step.  The mean mode (slot 0) holds the mean-flow
perturbation ``U'(y)`` in the v system and, in 3D, ``W'(y)`` in the eta system,

    dU'/dt = (1/Re) U'' + <H_x> + Pi_x(t),     U'(+-1) = 0,

with the pressure-gradient perturbation ``Pi_x`` chosen every step so that the flux of
``U'`` is exactly zero (influence solution ``U' = U_p + lambda U_1``, docs/numerics.md); the
same for ``W'``.

The full streamwise mean velocity is ``U(y) = 1 - y^2 + U'(y)``.

Mean-flow drive (``ChannelParams.drive``): ``"flux"`` (default) holds the flux at 4/3 as
above; ``"pressure"`` holds the mean pressure gradient at its laminar value
``-dP/dx = 2 / Re`` instead (``Pi_x = 0``; the flux is free); ``"none"`` drops the base
flow and the pressure gradient altogether: the fluid starts at rest (``U = 0``, no
``1 - y^2``), ``Pi_x = 0``, and any mean flow is driven by the actuator (the
no-mean-flow experiment of the report, section 3).  The same holds for ``W'`` in 3D.
The power-saving measures below (:meth:`ChannelPlant.power_saved`,
:meth:`ChannelPlant.efficiency`, :meth:`ChannelPlant.net_power_saving`) are the
constant-flux definitions.

Observables (all batched, per unit plan area of the channel where a power):

* drag ``D = (dU/dy|_{-1} - dU/dy|_{+1}) / 2`` (laminar 2); at constant flux the mean
  pressure gradient is exactly ``-dP/dx = D / Re``;
* FIK identity ``D = 2 + (3/2) Re int <u'v'> y dy`` (statistically steady states);
* wall shear du/dy, dw/dy and wall pressure, from the momentum equations at the wall,
  ``dp/dx = (1/Re) d2u/dy2 - v_w du/dy`` (per mode divided by ``i kx``);
* pumping power ``P_pump = Q (-dP/dx) = (4/3) D / Re``;
* actuation power ``P_input = <(p_w + v_w^2/2) v_w>_{y=-1} - <(p_w + v_w^2/2) v_w>_{y=+1}``,
  the flux of total head into the channel through both walls (positive when the
  actuator does work on the flow), so that ``dE/dt = P_pump + P_input - dissipation``;
* the two efficiency measures: ``eta = (P_pump(D_ref) - P_pump(D)) / P_input =
  (4/3)(D_ref - D) / (Re P_input)``, the pumping power saved per unit actuation power
  (Appendix D eq. 4.1 of the seed; :meth:`ChannelPlant.efficiency`), and the net saving
  ``(P_pump(D_ref) - P_pump(D) - P_input) / P_pump(D_ref)``, the fraction of the
  uncontrolled pumping power saved after paying for the actuation
  (:meth:`ChannelPlant.net_power_saving`; the env's reward per step).  Both use
  ``P_input`` summed over the two walls and ``P_pump`` for the whole channel, each per
  unit plan area, which is what closes the energy balance; an efficiency with ``P_input``
  averaged over the walls instead would be twice ``eta``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from ..core import BlockStepper, BlockSystem, ChebyshevGrid, FourierGrid
from ._checks import ParamChecker

__all__ = [
    "WALL_LAYER_LIMIT",
    "ChannelParams",
    "ChannelPlant",
    "BaseFlow",
    "laminar_base",
    "vorticity_systems",
    "coupled_system",
    "FLUX",
    "D_LAMINAR",
]

WALL_LAYER_LIMIT = 0.16
"""Largest ``h_1 max|v_w| Re`` (:meth:`ChannelPlant.wall_layer_resolution`) at which the
wall-pressure power is trusted (within about 0.3% of the energy balance)."""

FLUX = 4.0 / 3.0
"""Bulk flux ``Q = int_{-1}^{1} U dy`` held constant (laminar value, in U_c h)."""
D_LAMINAR = 2.0
"""Drag ``D = (dU/dy|_{-1} - dU/dy|_{+1}) / 2`` of laminar Poiseuille flow."""
_WALLS = ("both", "lower", "upper")
_DRIVES = ("flux", "pressure", "none")


@dataclass(frozen=True)
class ChannelParams:
    """Parameters of the channel plant (validated at construction).

    Attributes
    ----------
    Re : float
        Reynolds number ``U_c h / nu`` (> 0).
    alpha : float
        Fundamental streamwise wavenumber (``Lx = 2 pi / alpha``; default 0.5: Lx = 4 pi).
    beta : float or None
        Fundamental spanwise wavenumber (``Lz = 2 pi / beta``); ``None`` gives a 2D plant.
    nx : int
        Fourier points in x (even, >= 4); ``nx // 2`` streamwise modes are kept.
    nz : int or None
        Fourier points in z (even, >= 4); given with ``beta`` for a 3D plant.
    ny : int
        Chebyshev Gauss-Lobatto nodes in y (polynomial degree ny - 1), >= 13.
    dt : float
        Time step in h / U_c.
    scheme : str
        IMEX scheme: ``"sbdf2"``, ``"cnab2"`` or ``"ars443"``.
    walls : str
        Actuated walls: ``"both"``, ``"lower"`` (y = -1) or ``"upper"`` (y = +1); the
        wall value at a non-actuated wall is held at zero.
    dealias : float
        Padding factor of the nonlinear products (3/2 rule).
    drive : str
        Mean-flow drive: ``"flux"`` (constant flux 4/3, the default), ``"pressure"``
        (constant mean pressure gradient ``2 / Re`` about Poiseuille flow, free flux) or
        ``"none"`` (no base flow, no pressure gradient: fluid at rest, free flux).
    """

    Re: float = 2000.0
    alpha: float = 0.5
    beta: float | None = None
    nx: int = 32
    nz: int | None = None
    ny: int = 65
    dt: float = 0.01
    scheme: str = "sbdf2"
    walls: str = "both"
    dealias: float = 1.5
    drive: str = "flux"

    def __post_init__(self):
        c = ParamChecker(self)
        bad = c.bad
        c.numbers("Re", "alpha", "beta", "nx", "nz", "ny", "dt", "dealias")
        c.positive("Re", "alpha", "beta", "dt")
        c.paired("beta", "nz", "spanwise direction")
        c.fourier_sizes("nx", "nz")
        c.chebyshev_nodes("ny", 13)
        c.scheme()
        if self.walls not in _WALLS:
            bad(f"walls must be one of {_WALLS}, got {self.walls!r}")
        if not self.dealias >= 1:
            bad(f"dealias must be >= 1, got {self.dealias}")
        if self.drive not in _DRIVES:
            bad(f"drive must be one of {_DRIVES}, got {self.drive!r}")

    @property
    def ndim(self) -> int:
        """2 or 3 (space dimensions)."""
        return 2 if self.beta is None else 3

    @property
    def Lx(self) -> float:
        """Streamwise period in h."""
        return 2 * np.pi / self.alpha

    @property
    def Lz(self) -> float | None:
        """Spanwise period in h (``None`` in 2D)."""
        return None if self.beta is None else 2 * np.pi / self.beta

    @property
    def wall_mask(self) -> np.ndarray:
        """``(2,)`` floats: 1 for an actuated wall (lower, upper), else 0."""
        return np.array([self.walls in ("both", "lower"), self.walls in ("both", "upper")], dtype=float)

    def replace(self, **kw) -> "ChannelParams":
        return replace(self, **kw)


# ----------------------------------------------------------------------------- operators
@dataclass(frozen=True)
class BaseFlow:
    """A streamwise base flow ``U(y)`` with its first two derivatives at the nodes."""

    U: np.ndarray
    dU: np.ndarray
    d2U: np.ndarray


def laminar_base(cheb: ChebyshevGrid) -> BaseFlow:
    """Laminar Poiseuille flow ``U = 1 - y^2`` (exact derivatives) on ``cheb``'s nodes."""
    y = cheb.z
    return BaseFlow(U=1.0 - y**2, dU=-2.0 * y, d2U=np.full_like(y, -2.0))


def _as_base(base, cheb) -> BaseFlow:
    if base is None:
        return laminar_base(cheb)
    if isinstance(base, BaseFlow):
        return base
    U = np.asarray(base, dtype=float)
    if U.shape != (cheb.n,):
        raise ValueError(f"base flow must have one value per node ({cheb.n}), got shape {U.shape}")
    return BaseFlow(U=U, dU=cheb.D @ U, d2U=cheb.D2 @ U)


def vorticity_systems(Re: float, kx, kz, cheb: ChebyshevGrid, base=None):
    """Per-wavenumber Orr-Sommerfeld (v) and Squire (eta) operators about ``base``.

    Parameters
    ----------
    Re : float
        Reynolds number.
    kx, kz : array_like, shape (m,)
        Streamwise and spanwise wavenumbers of the modes (flat).  A mode with
        ``kx = kz = 0`` is the mean mode: its v slot holds ``U'(y)`` and its eta slot
        ``W'(y)``, both with pure diffusion ``(1/Re) D^2`` and zero wall values.
    cheb : ChebyshevGrid
        Wall-normal grid on [-1, 1].
    base : None, array or BaseFlow
        Streamwise base flow (default laminar ``1 - y^2``).

    Returns
    -------
    sys_v, sys_eta : BlockSystem
        ``M d/dt x = L x`` per mode with constraint rows.  v: ``M = lap``,
        ``L = -i kx U lap + i kx U'' + lap^2 / Re``; rows ``v, dv/dy`` at both walls (the
        wall values of v are the actuator inputs).  eta: ``M = I``,
        ``L = -i kx U + lap / Re``; rows ``eta = 0`` at both walls.
    coupling : (m, n, n) complex array
        The lift-up term ``-i kz U'`` of the Squire equation, acting on v (zero for the
        mean mode): ``d eta/dt = L_eta eta + coupling v``.
    """
    kx = np.atleast_1d(np.asarray(kx, dtype=float))
    kz = np.atleast_1d(np.asarray(kz, dtype=float))
    if kx.shape != kz.shape or kx.ndim != 1:
        raise ValueError("kx and kz must be 1D arrays of the same length")
    bf = _as_base(base, cheb)
    n = cheb.n
    m = kx.size
    I = np.eye(n)
    D, D2 = cheb.D, cheb.D2
    lo, up = cheb.lower, cheb.upper
    Uc = bf.U[:, None]
    Mv = np.zeros((m, n, n))  # real: the mass products take numpy's fast real path
    Lv = np.zeros((m, n, n), dtype=complex)
    Cv = np.zeros((m, n, n))
    conv = np.zeros((m, n), dtype=bool)
    Me = np.broadcast_to(I, (m, n, n)).copy()
    Le = np.zeros((m, n, n), dtype=complex)
    Ce = np.zeros((m, n, n))
    cone = np.zeros((m, n), dtype=bool)
    cpl = np.zeros((m, n, n), dtype=complex)
    for i, (a, b) in enumerate(zip(kx, kz)):
        k2 = a * a + b * b
        lap = D2 - k2 * I
        if k2 == 0.0:
            Mv[i] = I
            Lv[i] = D2 / Re
            Cv[i, lo, lo] = Cv[i, up, up] = 1.0
            conv[i, [lo, up]] = True
            Le[i] = D2 / Re
        else:
            Mv[i] = lap
            Lv[i] = -1j * a * Uc * lap + 1j * a * np.diag(bf.d2U) + (lap @ lap) / Re
            Cv[i, lo, lo] = Cv[i, up, up] = 1.0
            Cv[i, lo + 1] = D[lo]
            Cv[i, up - 1] = D[up]
            conv[i, [lo, lo + 1, up - 1, up]] = True
            Le[i] = -1j * a * np.diag(bf.U) + lap / Re
            cpl[i] = -1j * b * np.diag(bf.dU)
        Ce[i, lo, lo] = Ce[i, up, up] = 1.0
        cone[i, [lo, up]] = True
    return (
        BlockSystem(M=Mv, L=Lv, C=Cv, constraint=conv),
        BlockSystem(M=Me, L=Le, C=Ce, constraint=cone),
        cpl,
    )


def coupled_system(Re: float, kx, kz, cheb: ChebyshevGrid, base=None, squire: bool = True) -> BlockSystem:
    """The full linear Orr-Sommerfeld-Squire system per mode, unknowns ``[v | eta]``.

    Assembled from :func:`vorticity_systems` (the DNS's operators), with the lift-up
    coupling in the ``(eta, v)`` block.  ``squire=False`` returns the v (Orr-Sommerfeld)
    system alone.  Constraint rows: ``v, dv/dy`` at both walls (rows of v) and
    ``eta`` at both walls (rows ``n + lower``, ``n + upper``).
    """
    sv, se, cpl = vorticity_systems(Re, kx, kz, cheb, base)
    if not squire:
        return sv
    m, n, _ = sv.M.shape
    M = np.zeros((m, 2 * n, 2 * n))
    L = np.zeros((m, 2 * n, 2 * n), dtype=complex)
    C = np.zeros((m, 2 * n, 2 * n))
    M[:, :n, :n], M[:, n:, n:] = sv.M, se.M
    L[:, :n, :n], L[:, n:, n:], L[:, n:, :n] = sv.L, se.L, cpl
    C[:, :n, :n], C[:, n:, n:] = sv.C, se.C
    con = np.concatenate([sv.constraint, se.constraint], axis=1)
    return BlockSystem(M=M, L=L, C=C, constraint=con)


# ----------------------------------------------------------------------------- plant
def _rmul(a: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``a @ R`` for complex ``a (..., n)`` and real ``R (n, k)``, as two real products
    (much faster than numpy's mixed complex-real matmul)."""
    W = a.reshape(-1, a.shape[-1])
    out = np.empty((W.shape[0], R.shape[1]), dtype=complex)
    out.real = W.real @ R
    out.imag = W.imag @ R
    return out.reshape(a.shape[:-1] + (R.shape[1],))


class ChannelPlant:
    """Batched pseudo-spectral DNS of plane channel flow with wall transpiration.

    Parameters
    ----------
    params : ChannelParams
    batch : int
        Number of independent plants stepped together (leading axis of every array).

    State: ``V`` of shape ``(batch, modes, ny)`` (v per mode; ``U'`` in the mean mode) and,
    in 3D, ``E`` of shape ``(batch, modes, ny)`` (eta; ``W'`` in the mean mode), nodal
    values on the ascending Chebyshev grid ``y`` (node 0 at y = -1).  Modes are flattened
    from the Fourier mode shape ``(nx//2,)`` (2D) or ``(nz, nx//2)`` (3D, spanwise
    modes in FFT order first); :meth:`spectral` restores that shape.  The actuator is
    the wall-normal velocity at both walls, ``wall`` of shape ``(batch, 2, modes)``
    (lower, upper) in forward-normalised Fourier coefficients.

    Powers are per unit plan area of the channel (both walls together), in
    rho U_c^3; see :meth:`pumping_power`, :meth:`actuation_power`, :meth:`efficiency`.

    linear : bool
        Drop the nonlinear terms ``h_v``, ``h_eta`` (and the mean-flow forcing ``<H>``):
        the plant is then the linearised DNS about the base flow, advanced by exactly the
        DNS's own step (same implicit Orr-Sommerfeld / Squire operators, the same explicit
        lift-up coupling ``-i b U' v``, scheme, ``dt`` and wall actuation): the
        discrete-time linear twin.  The mean mode gets no forcing, so ``U'``, ``W'`` stay
        as they start (zero from an admissible perturbation) and the drag stays laminar.
    """

    def __init__(self, params: ChannelParams | None = None, batch: int = 1, linear: bool = False, **kw):
        if params is None:
            params = ChannelParams(**kw)
        elif kw:
            params = params.replace(**kw)
        if int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be a positive integer, got {batch!r}")
        if not isinstance(linear, (bool, np.bool_)):
            raise ValueError(f"linear must be a bool, got {linear!r}")
        self.params = p = params
        self.batch = int(batch)
        self.linear = bool(linear)
        if p.ndim == 2:
            self.fourier = FourierGrid((p.nx,), (p.Lx,), dealias=p.dealias)
        else:
            # FourierGrid's "y" direction is the channel's spanwise z
            self.fourier = FourierGrid((p.nz, p.nx), (p.Lz, p.Lx), dealias=p.dealias)
        self.cheb = c = ChebyshevGrid(p.ny, -1.0, 1.0)
        f = self.fourier
        self.y = c.z
        self.ny = n = c.n
        self.mode_shape = f.mode_shape
        self.n_modes = m = int(np.prod(f.mode_shape))
        self.kx = f.KX.reshape(-1).copy()
        self.kz = f.KY.reshape(-1).copy()
        k2 = self.kx**2 + self.kz**2
        self._k2 = k2[:, None]
        self._ia = (1j * self.kx)[:, None]
        self._ib = (1j * self.kz)[:, None]
        self._inv_k2 = np.where(k2 > 0, 1.0 / np.where(k2 > 0, k2, 1.0), 0.0)[:, None]
        self._active = f.active.reshape(-1).astype(float)
        self._act_nonmean = self._active.copy()
        self._act_nonmean[0] = 0.0
        self._DT = np.ascontiguousarray(c.D.T)
        self._D2T = np.ascontiguousarray(c.D2.T)
        lo, up = c.lower, c.upper
        self._wrows = (lo, up)
        self._Dw = np.stack([c.D[lo], c.D[up]])  # d/dy at the walls
        self._D2w = np.stack([c.D2[lo], c.D2[up]])
        self._D3w = self._D2w @ c.D
        if p.drive == "none":  # fluid at rest: no base flow
            self.base = BaseFlow(U=np.zeros(n), dU=np.zeros(n), d2U=np.zeros(n))
        else:
            self.base = laminar_base(c)
        self._dU0w = self.base.dU[[lo, up]]  # (2, -2) about Poiseuille flow
        self.sys_v, sys_e, cpl = vorticity_systems(p.Re, self.kx, self.kz, c, self.base)
        # the lift-up coupling is diagonal in y: keep it as a profile per mode (explicit)
        self._lift = np.ascontiguousarray(np.diagonal(cpl, axis1=1, axis2=2))
        self._set_structure(self.sys_v, sys_e)
        systems = [self.sys_v]
        if p.ndim == 3:
            self.sys_eta = sys_e
            systems.append(sys_e)
        else:
            self.sys_eta = None
        self.stepper = BlockStepper(systems, self._explicit, p.dt, p.scheme)
        # influence solution of the mean mode: the implicit solve of the final stage with a
        # uniform unit forcing (a pressure gradient) and zero wall values
        sch = self.stepper.scheme
        if sch.kind == "multistep":
            inv = self.sys_v.inverse(sch.a[0], p.dt * sch.b[0], modes=[0])
        else:
            inv = self.sys_v.inverse(1.0, p.dt * sch.A[-1][-1], modes=[0])
        e = np.ones(n)
        e[[lo, up]] = 0.0
        self._U1 = (inv[0] @ (p.dt * e)).real
        self._flux_U1 = float(c.integrate(self._U1))
        self._bc_v = np.zeros((self.batch, m, n), dtype=complex)
        self.reset()

    def _set_structure(self, sys_v, sys_e):
        """Declare what the implicit solves may exploit (exact symmetries, see
        :class:`~flowenvs.core.imex.SymmetricSolver`): the operators depend on kz only through
        kz^2, so modes +kz and -kz share an inverse; the base flow is even in y, so with the
        dv/dy row of the upper wall negated (the mean mode has no such row) each operator
        commutes with y -> -y.  The mass products are structured: ``lap v`` and ``eta``."""
        n = self.ny
        if self.params.ndim == 3:
            nz, nkx = self.mode_shape
            jz = np.arange(nz)
            jrep = np.where(jz <= nz // 2, jz, nz - jz)
            rep = (jrep[:, None] * nkx + np.arange(nkx)[None, :]).reshape(-1)
        else:
            rep = None
        sign_v = np.ones((self.n_modes, n))
        sign_v[1:, self.cheb.upper - 1] = -1.0
        sys_v.shared_modes = sys_e.shared_modes = rep
        sys_v.reflect_sign = sign_v
        sys_e.reflect_sign = np.ones(n)
        sys_v.mass_fn = self._mass_v
        sys_e.mass_fn = np.copy

    def _mass_v(self, x):
        """``lap v = D^2 v - k^2 v`` per mode (``U'`` itself in the mean mode)."""
        last = getattr(self, "_last_D2", None)
        # D^2 v was just computed for the nonlinear term of this very array (not a copy:
        # the stepper evaluates the explicit terms, then the mass, of the same state)
        out = last[1].copy() if last is not None and last[0] is x else _rmul(x, self._D2T)
        self._last_D2 = None
        out -= self._k2 * x
        out[:, 0] = x[:, 0]
        return out

    # ------------------------------------------------------------------ state
    def reset(self, V=None, E=None):
        """Set the perturbation state (default laminar, all zeros), zero wall values, t = 0.

        ``V``: ``(batch, modes, ny)`` (v, with ``U'`` in mode 0); ``E`` in 3D (eta, ``W'``).
        The state should satisfy the wall conditions (``v = dv/dy = 0`` with the wall
        values reset to zero, ``eta = 0``) and the zero-flux condition of ``U'``, ``W'``.
        """
        B, m, n = self.batch, self.n_modes, self.ny
        self.V = np.zeros((B, m, n), dtype=complex) if V is None else self._check(V, (B, m, n))
        if self.params.ndim == 3:
            self.E = np.zeros((B, m, n), dtype=complex) if E is None else self._check(E, (B, m, n))
        else:
            if E is not None:
                raise ValueError("a 2D plant has no eta state")
            self.E = None
        self.t = np.zeros(B)
        self.wall = np.zeros((B, 2, m), dtype=complex)
        self.stepper.reset_history()
        self._last_D2 = None

    def set_member(self, b, V, E=None):
        """Replace the state of batch member(s) ``b`` (time and wall values reset)."""
        self.V[b] = V
        if self.E is not None:
            self.E[b] = 0.0 if E is None else E
        self.t[b] = 0.0
        self.wall[b] = 0.0
        self.stepper.reset_history(b)
        self._last_D2 = None  # V changed in place

    def get_state(self) -> dict:
        """Everything the next steps depend on, as arrays: ``V``, ``E`` (3D), ``t``, ``wall``
        and the stepper's multistep history (keys ``stepper/...``).  :meth:`set_state` on a
        plant with the same parameters and batch continues bit for bit
        (:mod:`flowenvs.physics.state_io` writes it to disk)."""
        out = {"V": self.V.copy(), "t": self.t.copy(), "wall": self.wall.copy()}
        if self.E is not None:
            out["E"] = self.E.copy()
        out.update({"stepper/" + k: v for k, v in self.stepper.history_state().items()})
        return out

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` dict (shapes are checked)."""
        B, m, n = self.batch, self.n_modes, self.ny
        self.V = self._check(state["V"], (B, m, n))
        if self.params.ndim == 3:
            if "E" not in state:
                raise ValueError("a 3D plant state needs 'E'")
            self.E = self._check(state["E"], (B, m, n))
        elif "E" in state:
            raise ValueError("a 2D plant has no eta state")
        t = np.array(state["t"], dtype=float)
        if t.shape != (B,):
            raise ValueError(f"t must have shape {(B,)}, got {t.shape}")
        self.t = t
        self.wall = self._check(state["wall"], (B, 2, m))
        self._last_D2 = None
        self.stepper.set_history_state({k[8:]: v for k, v in state.items() if k.startswith("stepper/")})

    def _check(self, a, shape):
        a = np.array(a, dtype=complex)
        if a.shape != shape:
            raise ValueError(f"state must have shape {shape}, got {a.shape}")
        return a

    def spectral(self, a):
        """Reshape a flat-mode array ``(B, modes, ...)`` to ``(B, *mode_shape, ...)``."""
        return a.reshape(a.shape[:1] + self.mode_shape + a.shape[2:])

    def _unflat(self, a, axis):
        return a.reshape(a.shape[:axis] + self.mode_shape + a.shape[axis + 1:])

    def random_perturbation(self, rng: np.random.Generator, amplitude: float = 1e-3, kmax: int = 4):
        """A random smooth, real, divergence-free perturbation ``(V, E)`` for all members.

        Only modes with ``|kx index|, |kz index| <= kmax`` are excited, with profiles
        ``(1 - y^2)^2 p(y)`` for v and ``(1 - y^2) q(y)`` for eta (p, q random cubics),
        so all homogeneous wall conditions hold; scaled so that the rms of v is
        ``amplitude``.  ``E`` is ``None`` in 2D.
        """
        B, m, n = self.batch, self.n_modes, self.ny
        y = self.y
        P = np.stack([y**j for j in range(4)])  # (4, n)
        f = self.fourier

        def rand(shape):
            return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)

        ix = np.rint(self.kx / self.params.alpha).astype(int)
        iz = np.rint(self.kz / self.params.beta).astype(int) if self.params.ndim == 3 else np.zeros(m, int)
        sel = (np.abs(ix) <= kmax) & (np.abs(iz) <= kmax) & (self._act_nonmean > 0)
        V = (rand((B, m, 4)) @ P) * ((1 - y**2) ** 2) * sel[None, :, None]
        E = None
        if self.params.ndim == 3:
            E = (rand((B, m, 4)) @ P) * (1 - y**2) * sel[None, :, None]
        # make the fields real (Hermitian in the kx = 0 column) by a round trip
        V = self._realify(V)
        if E is not None:
            E = self._realify(E)
        rms = np.sqrt(self.cheb.integrate(f.mean_square(self.spectral(V))) / 2.0)
        scale = amplitude / np.where(rms > 0, rms, 1.0)
        V = V * scale[:, None, None]
        if E is not None:
            E = E * scale[:, None, None]
        return V, E

    def _realify(self, a):
        f = self.fourier
        sa = self.spectral(a)
        return f.to_spectral(f.to_physical(sa, padded=False), padded=False).reshape(a.shape)

    # ------------------------------------------------------------------ actuation
    def project_wall(self, wall_hat) -> np.ndarray:
        """Admissible wall values from Fourier coefficients ``(B, 2, *mode_shape)``.

        Removes the mean coefficient (zero net flux per wall), the inactive (Nyquist)
        modes and the non-actuated wall, and makes the kx = 0 column Hermitian (real
        wall velocity).  Returns flat ``(B, 2, modes)``.
        """
        w = np.asarray(wall_hat, dtype=complex)
        if w.shape != (self.batch, 2) + tuple(self.mode_shape):
            raise ValueError(f"wall values must have shape {(self.batch, 2) + tuple(self.mode_shape)}, got {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ValueError("wall velocities must be finite")
        if self.params.ndim == 3:
            nz = self.mode_shape[0]
            col = w[..., 0]
            flip = np.conj(col[..., (-np.arange(nz)) % nz])
            w = w.copy()
            w[..., 0] = 0.5 * (col + flip)
        w = w.reshape(self.batch, 2, self.n_modes)
        return w * self._act_nonmean * self.params.wall_mask[:, None]

    def wall_from_values(self, values) -> np.ndarray:
        """Fourier coefficients ``(B, 2, *mode_shape)`` of wall velocities at equispaced points.

        ``values``: ``(B, 2, n_act)`` in 2D or ``(B, 2, n_act_z, n_act_x)`` in 3D (lower,
        upper wall) on the periodic cell; the band-limited interpolant is used.
        """
        return self.fourier.from_values(values)

    def travelling_wave(self, a: float, c: float, t=None, mode: str = "varicose", harmonic: int = 1) -> np.ndarray:
        """Wall values of ``v_w = a cos(alpha_w (x - c t))``, ``alpha_w = harmonic * alpha``.

        Varicose: ``v(-1) = +v_w``, ``v(+1) = -v_w`` (blowing at both walls at the same
        x); sinuous: ``v(+1) = +v_w``.  ``t`` defaults to the plants' current times plus
        ``dt`` (the new time level at which the next step imposes wall values).
        Returns ``(B, 2, *mode_shape)``.
        """
        if mode not in ("varicose", "sinuous"):
            raise ValueError(f"mode must be 'varicose' or 'sinuous', got {mode!r}")
        h = int(harmonic)
        if h != harmonic or h < 1 or h >= self.mode_shape[-1]:
            raise ValueError(f"harmonic must be an integer in [1, {self.mode_shape[-1] - 1}], got {harmonic!r}")
        t = self.t + self.params.dt if t is None else np.broadcast_to(np.asarray(t, dtype=float), (self.batch,))
        aw = h * self.params.alpha
        out = np.zeros((self.batch, 2) + tuple(self.mode_shape), dtype=complex)
        coef = 0.5 * a * np.exp(-1j * aw * c * t)
        sign = -1.0 if mode == "varicose" else 1.0
        if self.params.ndim == 2:
            out[:, 0, h] = coef
            out[:, 1, h] = sign * coef
        else:
            out[:, 0, 0, h] = coef
            out[:, 1, 0, h] = sign * coef
        return out

    # ------------------------------------------------------------------ stepping
    def step(self, wall_hat=None, nsteps: int = 1):
        """Advance ``nsteps`` solver steps with the wall velocities held.

        ``wall_hat``: Fourier coefficients of the wall-normal velocity at the lower and
        upper walls, ``(B, 2, *mode_shape)``, projected by :meth:`project_wall`;
        ``None`` keeps the previous values.
        """
        if wall_hat is not None:
            self.wall = self.project_wall(wall_hat)
        lo, up = self._wrows
        self._bc_v[:, :, lo] = self.wall[:, 0]
        self._bc_v[:, :, up] = self.wall[:, 1]
        bc = [self._bc_v] if self.E is None else [self._bc_v, None]
        c = self.cheb
        for _ in range(int(nsteps)):
            states = [self.V] if self.E is None else [self.V, self.E]
            new = self.stepper.step(states, 0.0, bc)
            V = new[0]
            flux = self.params.drive == "flux"
            # constant flux: U' = U_p + lambda U_1 with zero flux of U' (else Pi_x = 0)
            if flux:
                lam = -c.integrate(V[:, 0].real) / self._flux_U1
                V[:, 0] = V[:, 0].real + lam[:, None] * self._U1
            else:
                V[:, 0] = V[:, 0].real
            self.V = V
            if self.E is not None:
                E = new[1]
                if flux:
                    lam = -c.integrate(E[:, 0].real) / self._flux_U1
                    E[:, 0] = E[:, 0].real + lam[:, None] * self._U1
                else:
                    E[:, 0] = E[:, 0].real
                self.E = E
            self.t = self.t + self.params.dt

    # ------------------------------------------------------------------ fields
    def _fields(self, V, E):
        """Spectral perturbation velocity, vorticity and helpers (flat modes)."""
        ia, ib, ik2 = self._ia, self._ib, self._inv_k2
        Dv = _rmul(V, self._DT)
        D2v = _rmul(V, self._D2T)
        v = V.copy()
        v[:, 0] = 0.0
        if E is None:
            u = ia * ik2 * Dv
            Du = ia * ik2 * D2v
            u[:, 0] = V[:, 0]
            Du[:, 0] = Dv[:, 0]
            om_z = ia * v - Du
            return dict(u=u, v=v, Du=Du, om_z=om_z, D2v=D2v)
        Deta = _rmul(E, self._DT)
        u = ik2 * (ia * Dv - ib * E)
        w = ik2 * (ib * Dv + ia * E)
        Du = ik2 * (ia * D2v - ib * Deta)
        Dw = ik2 * (ib * D2v + ia * Deta)
        u[:, 0] = V[:, 0]
        w[:, 0] = E[:, 0]
        Du[:, 0] = Dv[:, 0]
        Dw[:, 0] = Deta[:, 0]
        eta = E.copy()
        eta[:, 0] = 0.0
        om_x = Dw - ib * v
        om_z = ia * v - Du
        return dict(u=u, v=v, w=w, Du=Du, Dw=Dw, om_x=om_x, om_y=eta, om_z=om_z, D2v=D2v)

    def _explicit(self, states, t):
        V = states[0]
        E = states[1] if len(states) > 1 else None
        if self.linear:  # the explicit linear terms only: the lift-up coupling (3D)
            if E is None:
                return [np.zeros_like(V)]
            Ne = self._lift * V
            Ne[:, 0] = 0.0
            return [np.zeros_like(V), Ne]
        q = self._fields(V, E)
        # the stepper's mass product of this very state (next) reuses D^2 v
        self._last_D2 = (V, q["D2v"])
        f = self.fourier
        B, m, n = V.shape
        ia, ib = self._ia, self._ib
        if E is None:
            S = np.stack([q["u"], q["v"], q["om_z"]], axis=1)
            P = f.to_physical(S)
            u, v, oz = P[:, 0], P[:, 1], P[:, 2]
            H = np.stack([v * oz, -u * oz], axis=1)
            Hh = f.to_spectral(H)
            Hx, Hy = Hh[:, 0], Hh[:, 1]
            Nv = -_rmul(ia * Hx, self._DT) - self._k2 * Hy
            Nv[:, 0] = Hx[:, 0]
            return [Nv]
        bufs = self._buffers(B)
        b6, b3, H, Hh = bufs["in"], bufs["out"], bufs["H"], bufs["Hh"]
        for i, key in enumerate(("u", "v", "w", "om_x", "om_y", "om_z")):
            f.fill_padded(b6, self._unflat(q[key], 1), index=(slice(None), i))
        P = f.to_physical2_into(b6)
        u, v, w, ox, oy, oz = (P[:, i] for i in range(6))
        tmp = bufs["tmp"]
        for j, (a1, b1, a2, b2) in enumerate(((v, oz, w, oy), (w, ox, u, oz), (u, oy, v, ox))):
            np.multiply(a1, b1, out=H[:, j])
            np.multiply(a2, b2, out=tmp)
            H[:, j] -= tmp
        f.to_spectral2_into(b3, H, Hh)
        Hf = Hh.reshape(B, 3, m, n)
        Hx, Hy, Hz = Hf[:, 0], Hf[:, 1], Hf[:, 2]
        Nv = -_rmul(ia * Hx + ib * Hz, self._DT) - self._k2 * Hy
        Nv[:, 0] = Hx[:, 0]
        Ne = ib * Hx - ia * Hz + self._lift * V
        Ne[:, 0] = Hz[:, 0]
        return [Nv, Ne]

    def _buffers(self, B):
        """Work buffers of the 3D nonlinear term for batch size ``B`` (kept between steps:
        fresh multi-megabyte arrays cost page faults comparable to the transforms)."""
        bufs = getattr(self, "_work", None)
        if bufs is None or bufs["B"] != B:
            f, n = self.fourier, self.ny
            bufs = {"B": B, "in": f.buffers2((B, 6), n), "out": f.buffers2((B, 3), n)}
            bufs["H"] = np.zeros_like(bufs["out"]["phys"])
            bufs["tmp"] = np.zeros_like(bufs["H"][:, 0])
            bufs["Hh"] = np.zeros((B, 3) + tuple(self.mode_shape) + (n,), dtype=complex)
            self._work = bufs
        return bufs

    def velocity(self):
        """Spectral perturbation velocity ``(u', v, w')`` each ``(B, *mode_shape, ny)``.

        The mean mode holds ``U'``, 0, ``W'``; the total velocity adds ``1 - y^2`` to the
        mean of u.  ``w'`` is zeros in 2D.
        """
        q = self._fields(self.V, self.E)
        w = q.get("w", np.zeros_like(q["u"]))
        return tuple(self.spectral(a) for a in (q["u"], q["v"], w))

    def velocity_field(self, total: bool = True):
        """Physical velocity ``(u, v, w)`` on the unpadded grid, each ``(B, [nz,] nx, ny)``.

        ``total`` adds the laminar profile to u.
        """
        out = [self.fourier.to_physical(a, padded=False) for a in self.velocity()]
        if total:
            out[0] = out[0] + self.base.U
        return tuple(out)

    # ------------------------------------------------------------------ mean flow, drag
    def mean_velocity(self) -> np.ndarray:
        """Total streamwise mean profile ``U(y) = 1 - y^2 + U'(y)``, ``(B, ny)``."""
        return self.base.U + self.V[:, 0].real

    def mean_spanwise_velocity(self) -> np.ndarray:
        """Spanwise mean profile ``W(y)``, ``(B, ny)`` (zeros in 2D)."""
        if self.E is None:
            return np.zeros((self.batch, self.ny))
        return self.E[:, 0].real.copy()

    def flux(self) -> np.ndarray:
        """Streamwise flux ``int U dy`` (held at 4/3 with ``drive="flux"``), ``(B,)``."""
        return self.cheb.integrate(self.mean_velocity())

    def wall_drag(self) -> np.ndarray:
        """Mean wall shear of each wall, ``(B, 2)``: ``(dU/dy|_{-1}, -dU/dy|_{+1})``.

        Laminar values 2 and 2; the drag :meth:`drag` is their average.
        """
        dUp = self.V[:, 0].real @ self._Dw.T
        return (self._dU0w + dUp) * np.array([1.0, -1.0])

    def drag(self) -> np.ndarray:
        """Drag ``D = (dU/dy|_{-1} - dU/dy|_{+1}) / 2`` (laminar 2), ``(B,)``.

        At constant flux the mean pressure gradient is ``-dP/dx = D / Re``.
        """
        return self.wall_drag().mean(axis=1)

    def reynolds_stress(self) -> np.ndarray:
        """Horizontal mean ``<u'v'>(y)`` of the fluctuations, ``(B, ny)`` in U_c^2."""
        q = self._fields(self.V, self.E)
        wgt = self.fourier.parseval.reshape(-1)[:, None]
        return np.sum(wgt * (q["u"] * np.conj(q["v"])).real, axis=1)

    def fluctuation_profiles(self) -> dict:
        """Horizontal means of the fluctuation products per height, each ``(B, ny)``:
        ``"uu"``, ``"vv"``, ``"ww"``, ``"uv"`` (``<u'u'>`` ..., in U_c^2; fluctuations about
        the horizontal mean, so the mean mode is left out)."""
        q = self._fields(self.V, self.E)
        wgt = (self.fourier.parseval.reshape(-1) * self._act_nonmean)[:, None]
        u, v = q["u"], q["v"]
        w = q.get("w", np.zeros_like(u))
        prod = lambda a, b: np.sum(wgt * (a * np.conj(b)).real, axis=1)  # noqa: E731
        return {"uu": prod(u, u), "vv": prod(v, v), "ww": prod(w, w), "uv": prod(u, v)}

    def fik_drag(self) -> np.ndarray:
        """Drag from the Fukagata-Iwamoto-Kasagi identity, ``(B,)``.

        ``D = (3/2) Q + (3/2) Re int_{-1}^{1} <u'v'> y dy`` with ``Q`` the flux
        (:meth:`flux`; 4/3 at constant flux, so ``D = 2 + ...``); equal to :meth:`drag` at
        a statistically steady state (the identity omits d/dt of the mean flow).
        """
        uv = self.reynolds_stress()
        base = D_LAMINAR if self.params.drive == "flux" else 1.5 * self.flux()
        return base + 1.5 * self.params.Re * self.cheb.integrate(uv * self.y)

    # ------------------------------------------------------------------ wall observables
    def wall_velocity(self) -> np.ndarray:
        """Spectral wall-normal velocity at the walls, ``(B, 2, *mode_shape)``."""
        lo, up = self._wrows
        return self._unflat(np.stack([self.V[:, :, lo], self.V[:, :, up]], axis=1), 2) * self._mean_free()

    def _mean_free(self):
        z = np.ones(self.mode_shape)
        z.reshape(-1)[0] = 0.0
        return z

    def _wall_gradients(self):
        """Flat spectral du/dy, dw/dy (total, mean included) and d2u/dy2, d2w/dy2 at the
        walls, each ``(B, 2, modes)``."""
        V, E = self.V, self.E
        ia, ib, ik2 = self._ia[:, 0], self._ib[:, 0], self._inv_k2[:, 0]
        D2v = np.moveaxis(_rmul(V, self._D2w.T), -1, 1)  # (B, 2, m)
        D3v = np.moveaxis(_rmul(V, self._D3w.T), -1, 1)
        if E is None:
            Du = ia * ik2 * D2v
            D2u = ia * ik2 * D3v
            Dw = np.zeros_like(Du)
            D2w = np.zeros_like(Du)
        else:
            Deta = np.moveaxis(_rmul(E, self._Dw.T), -1, 1)
            D2eta = np.moveaxis(_rmul(E, self._D2w.T), -1, 1)
            Du = ik2 * (ia * D2v - ib * Deta)
            D2u = ik2 * (ia * D3v - ib * D2eta)
            Dw = ik2 * (ib * D2v + ia * Deta)
            D2w = ik2 * (ib * D3v + ia * D2eta)
            Dw[:, :, 0] = Deta[:, :, 0].real  # dW'/dy
            D2w[:, :, 0] = 0.0
        Dmean = _rmul(V[:, 0], self._Dw.T)  # (B, 2)
        Du[:, :, 0] = self._dU0w + Dmean.real
        D2u[:, :, 0] = 0.0
        return Du, Dw, D2u, D2w

    def wall_shear(self) -> np.ndarray:
        """Spectral streamwise wall shear ``du/dy`` at the walls, ``(B, 2, *mode_shape)``.

        Total velocity: the mean coefficient is ``dU/dy`` at that wall (laminar +2 at
        y = -1 and -2 at y = +1).
        """
        return self._unflat(self._wall_gradients()[0], 2)

    def wall_shear_z(self) -> np.ndarray:
        """Spectral spanwise wall shear ``dw/dy`` at the walls, ``(B, 2, *mode_shape)``
        (zeros in 2D)."""
        return self._unflat(self._wall_gradients()[1], 2)

    def wall_pressure(self) -> np.ndarray:
        """Spectral wall pressure at both walls, ``(B, 2, *mode_shape)``, in rho U_c^2.

        From the momentum equations at a wall (u = w = 0 there):
        ``dp/dx = (1/Re) d2u/dy2 - v_w du/dy`` per mode divided by ``i kx``; for the
        modes with ``kx = 0`` (3D) the spanwise equation ``dp/dz = (1/Re) d2w/dy2 -
        v_w dw/dy`` divided by ``i kz``.  The product ``v_w du/dy`` (total shear) is
        formed on the padded grid.  The mean pressure is set to zero (it does no work
        when the net wall flux is zero); the mean gradient ``-D/Re`` is not included.

        Resolution: ``d2u/dy2`` at the wall is ``d3v/dy3`` there, the most sensitive
        quantity of the Chebyshev solution (its error weights the coefficient of ``T_n``
        by about ``n^6``).  Strong suction makes a wall layer of thickness about
        ``1 / (|v_w| Re)`` that the drag and the volume integrals resolve long before this
        third derivative does: for the steady wave ``a = 0.25, alpha = 0.5, c = -2`` at
        Re = 2000 :meth:`actuation_power` is ``-0.047 a^2`` on 32 x 65 against
        ``+0.02958 a^2`` from the energy balance (which is converged there), ``0.0289 a^2`` on
        ny = 97 and within 0.3% of the balance for ny >= 129 (0.07% with dt = 0.0025);
        x-resolution does not help.  :meth:`wall_layer_resolution` measures it, and
        :meth:`actuation_power_walls` warns where it is not resolved.
        """
        f = self.fourier
        Du, Dw, D2u, D2w = self._wall_gradients()
        vw = np.stack([self.V[:, :, self._wrows[0]], self.V[:, :, self._wrows[1]]], axis=1)
        vw = vw * self._act_nonmean
        stack = np.stack([vw, Du, Dw], axis=2)  # (B, 2, 3, m)
        P = f.to_physical(self._unflat(stack, 3)[..., None])[..., 0]
        prod = f.to_spectral(np.stack([P[:, :, 0] * P[:, :, 1], P[:, :, 0] * P[:, :, 2]], axis=2)[..., None])[..., 0]
        prod = prod.reshape(self.batch, 2, 2, self.n_modes)
        Re = self.params.Re
        gx = D2u / Re - prod[:, :, 0]
        gz = D2w / Re - prod[:, :, 1]
        kx, kz = self.kx, self.kz
        with np.errstate(divide="ignore", invalid="ignore"):
            px = np.where(kx != 0, gx / (1j * np.where(kx != 0, kx, 1.0)), 0.0)
            pz = np.where(kz != 0, gz / (1j * np.where(kz != 0, kz, 1.0)), 0.0)
        p = np.where(kx != 0, px, pz) * self._act_nonmean
        return self._unflat(p, 2)

    def wall_field(self, spectral, n_obs=None) -> np.ndarray:
        """Physical values of a wall quantity ``(B, 2, *mode_shape)`` at ``n_obs``
        equispaced points per direction: ``(B, 2, n_obs)`` or ``(B, 2, n_obs, n_obs)``."""
        size = self.fourier.n if n_obs is None else (int(n_obs),) * self.fourier.ndim
        return self.fourier.values(spectral, size=size)

    # ------------------------------------------------------------------ energy and power
    def _plane_mean(self, a, b=None):
        """Horizontal mean of Re(a conj b) for flat spectral (..., modes) arrays."""
        b = a if b is None else b
        wgt = self.fourier.parseval.reshape(-1)
        return np.sum(wgt * (a * np.conj(b)).real, axis=-1)

    def mean_pressure_gradient(self) -> np.ndarray:
        """``-dP/dx``, ``(B,)``: ``D / Re`` at constant flux, ``2 / Re`` with
        ``drive="pressure"``, 0 with ``drive="none"``."""
        drive = self.params.drive
        if drive == "flux":
            return self.drag() / self.params.Re
        return np.full(self.batch, D_LAMINAR / self.params.Re if drive == "pressure" else 0.0)

    def pumping_power(self) -> np.ndarray:
        """Pumping power ``P_pump = Q (-dP/dx) = (4/3) D / Re``, ``(B,)``.

        Per unit plan area of the channel, in rho U_c^3 (laminar ``8 / (3 Re)``).  With
        ``drive="pressure"`` it is ``Q (2 / Re)``, with ``drive="none"`` zero.
        """
        if self.params.drive == "flux":
            return FLUX * self.drag() / self.params.Re
        return self.flux() * self.mean_pressure_gradient()

    def actuation_power_walls(self) -> np.ndarray:
        """Power put into the flow at each wall, ``(B, 2)``, per unit plan area.

        ``<(p_w + v_w^2/2) v_w>`` at y = -1 and ``-<(p_w + v_w^2/2) v_w>`` at y = +1:
        the flux of total head into the domain through each wall (outward normals -y
        and +y).  Positive when the actuator does work on the flow.  ``p_w`` from
        :meth:`wall_pressure` (its mean does no work as the mean of v_w is zero).
        """
        f = self.fourier
        p = self.wall_pressure().reshape(self.batch, 2, self.n_modes)
        vw = self.wall_velocity().reshape(self.batch, 2, self.n_modes)
        pv = self._plane_mean(p, vw)
        size = tuple(2 * v for v in f.n)
        vph = f.values(self._unflat(vw, 2), size=size)
        axes = tuple(range(2, vph.ndim))
        v3 = 0.5 * np.mean(vph**3, axis=axes)
        r = self._wall_layer_ratio(vph)
        if np.any(r > WALL_LAYER_LIMIT):
            warnings.warn(
                f"the wall pressure does not resolve the suction layer (h_1 max|v_w| Re = {r.max():.2f} > "
                f"{WALL_LAYER_LIMIT}): P_input from it can be far off (even of the wrong sign); use more "
                "Chebyshev nodes ny or the energy balance dE/dt + dissipation - P_pump (as ChannelDrag-v0 does)",
                RuntimeWarning, stacklevel=2,
            )
        return (pv + v3) * np.array([1.0, -1.0])

    def _wall_layer_ratio(self, vph):
        """``h_1 max|v_w| Re`` from physical wall velocities ``(B, 2, ...)``."""
        return abs(self.y[1] - self.y[0]) * np.abs(vph).reshape(self.batch, -1).max(axis=1) * self.params.Re

    def wall_layer_resolution(self) -> np.ndarray:
        """``h_1 max|v_w| Re`` per plant, ``(B,)``: the first Chebyshev spacing ``h_1`` over
        the thickness ``1 / (|v_w| Re)`` of the suction layer at the walls.

        :meth:`wall_pressure` (and :meth:`actuation_power`, :meth:`efficiency`,
        :meth:`net_power_saving` through it) takes ``d3v/dy3`` at the wall, which needs that
        layer resolved long before the flow itself does.  Measured on the steady wave
        alpha = 0.5, c = -2, Re = 2000 (P_input from the wall pressure against the
        converged energy balance): ratio 0.12 (a = 0.05, ny = 65) 0.1% off, 0.151 (a = 0.25,
        ny = 129) 0.3%, 0.24 and 0.27 (a = 0.1, ny = 65; a = 0.25, ny = 97) 2.4%, 0.6
        (a = 0.25, ny = 65) of the wrong sign.  :meth:`actuation_power_walls` warns above
        ``WALL_LAYER_LIMIT`` (0.16).
        """
        size = tuple(2 * v for v in self.fourier.n)
        return self._wall_layer_ratio(self.fourier.values(self.wall_velocity(), size=size))

    def actuation_power(self) -> np.ndarray:
        """Total power input of the actuator ``P_input`` (sum of both walls), ``(B,)``.

        Same units as :meth:`pumping_power`, so the energy balance reads
        ``dE/dt = P_pump + P_input - dissipation``.
        """
        return self.actuation_power_walls().sum(axis=1)

    def power_saved(self, D_ref: float = D_LAMINAR) -> np.ndarray:
        """Pumping power saved against a reference drag: ``(4/3) (D_ref - D) / Re``, ``(B,)``."""
        return FLUX * (D_ref - self.drag()) / self.params.Re

    def efficiency(self, D_ref: float = D_LAMINAR) -> np.ndarray:
        """Actuation efficiency ``eta = (P_pump(D_ref) - P_pump(D)) / P_input``, ``(B,)``.

        ``P_pump = (4/3) D / Re`` (flux times mean pressure gradient) and
        ``P_input`` from :meth:`actuation_power`; ``D_ref`` is the uncontrolled drag
        (laminar 2 by default; the mean turbulent drag for a turbulent reference).
        ``eta > 1`` means the saving exceeds the power spent.  NaN where no power is
        put in.  Instantaneous: average the numerator and denominator over time
        separately for a statistically steady state.
        """
        Pin = self.actuation_power()
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(Pin != 0, self.power_saved(D_ref) / Pin, np.nan)

    def net_power_saving(self, D_ref: float = D_LAMINAR) -> np.ndarray:
        """Net saving ratio ``(P_pump(D_ref) - P_pump(D) - P_input) / P_pump(D_ref)``, ``(B,)``."""
        P0 = FLUX * D_ref / self.params.Re
        return (self.power_saved(D_ref) - self.actuation_power()) / P0

    def kinetic_energy(self, total: bool = False) -> np.ndarray:
        """``int <|u|^2>/2 dy`` per unit plan area, ``(B,)``; perturbation only unless ``total``."""
        q = self._fields(self.V, self.E)
        u = q["u"]
        if total:
            u = u.copy()
            u[:, 0] = u[:, 0] + self.base.U
        e = self._plane_mean(np.moveaxis(u, 1, -1)) + self._plane_mean(np.moveaxis(q["v"], 1, -1))
        if "w" in q:
            e = e + self._plane_mean(np.moveaxis(q["w"], 1, -1))
        return 0.5 * self.cheb.integrate(e)

    def dissipation(self) -> np.ndarray:
        """Viscous dissipation of the total flow ``(1/Re) int <|grad u|^2> dy``, ``(B,)``.

        Per unit plan area (laminar ``8 / (3 Re)``, equal to the pumping power).
        """
        q = self._fields(self.V, self.E)
        ia, ib = self._ia, self._ib
        comps = [q["u"], q["v"]] + ([q["w"]] if "w" in q else [])
        Du = q["Du"].copy()
        Du[:, 0] = Du[:, 0] + self.base.dU
        Dv = _rmul(q["v"], self._DT)
        grads = [Du, Dv] + ([q["Dw"]] if "w" in q else [])
        tot = 0.0
        for a, da in zip(comps, grads):
            for g in (ia * a, ib * a, da):
                tot = tot + self._plane_mean(np.moveaxis(g, 1, -1))
        return self.cheb.integrate(tot) / self.params.Re

    # ------------------------------------------------------------------ health
    def max_velocity(self) -> np.ndarray:
        """Max |u|, |v|, |w| of the total velocity over the grid per plant, ``(B, 3)``."""
        out = []
        for a in self.velocity_field(total=True):
            out.append(np.abs(a).reshape(self.batch, -1).max(axis=1))
        return np.stack(out, axis=1)

    def cfl(self) -> np.ndarray:
        """Advective CFL number of the total velocity, ``(B,)``.

        ``dt max over grid points of (|u|/dx + |v|/dy_j + |w|/dz)`` with ``dy_j`` the
        smaller spacing next to node j.  The laminar part of the advection is implicit,
        so this is a conservative measure of the explicit terms' limit.
        """
        p = self.params
        dyl = np.diff(self.y)
        dy = np.minimum(np.r_[dyl[0], dyl], np.r_[dyl, dyl[-1]])
        u, v, w = self.velocity_field(total=True)
        c = np.abs(u) / (p.Lx / p.nx) + np.abs(v) / dy
        if p.ndim == 3:
            c = c + np.abs(w) / (p.Lz / p.nz)
        return p.dt * c.reshape(self.batch, -1).max(axis=1)

    def wall_observations(self, n_obs=None) -> dict:
        """Physical wall fields at ``n_obs`` equispaced points per direction (default the grid).

        Returns a dict of ``(B, 2, [n_obs_z,] n_obs_x)`` arrays (lower, upper wall):
        ``"shear_x"`` (du/dy, total, so laminar +2 / -2), ``"shear_z"`` (dw/dy; 3D only),
        ``"pressure"`` (mean removed) and ``"v_wall"`` (the imposed wall velocity).
        """
        out = {
            "shear_x": self.wall_field(self.wall_shear(), n_obs),
            "pressure": self.wall_field(self.wall_pressure(), n_obs),
            "v_wall": self.wall_field(self.wall_velocity(), n_obs),
        }
        if self.params.ndim == 3:
            out["shear_z"] = self.wall_field(self.wall_shear_z(), n_obs)
        return out

    def is_finite(self) -> np.ndarray:
        ok = np.isfinite(self.V).all(axis=(1, 2))
        if self.E is not None:
            ok &= np.isfinite(self.E).all(axis=(1, 2))
        return ok
