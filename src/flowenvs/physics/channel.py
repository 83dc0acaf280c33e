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

Observables (drag, wall shear and pressure, the power budget): :mod:`flowenvs.physics.channel_budget`.
"""

from __future__ import annotations

import numpy as np

from ..core import BlockStepper, ChebyshevGrid
from ..core.chebyshev import rmul
from ..core.threads import matmul_columns, run_parts, split_range, threads_for
from .channel_budget import D_LAMINAR, FLUX, WALL_LAYER_LIMIT, ChannelBudget  # noqa: F401
from .channel_operators import BaseFlow, coupled_system, laminar_base, vorticity_systems  # noqa: F401
from .channel_params import ChannelParams
from .plant_base import SpectralPlant, horizontal_velocity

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

# ----------------------------------------------------------------------------- plant
class ChannelPlant(ChannelBudget, SpectralPlant):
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

    STATE = ("V", "E")
    INPUTS = {"wall": lambda self: (2, self.n_modes)}

    def __init__(self, params: ChannelParams | None = None, batch: int = 1, linear: bool = False, **kw):
        p = self._init_common(params, ChannelParams, batch, linear, kw)
        # the Fourier grid's first direction is the channel's spanwise z
        self.fourier = self._box(p, p.nx, p.Lx, p.nz, p.Lz, p.dealias)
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
        # real per-mode factors of the 3D explicit terms, each twice (they scale the real
        # and imaginary parts of a complex array viewed as floats): kx / k^2, kz / k^2, kx,
        # kz, -k^2 (see _nonlinear3d)
        ik2 = self._inv_k2[:, 0]
        self._fac3d = {key: np.repeat(val, 2) for key, val in
                       (("ax", self.kx * ik2), ("az", self.kz * ik2), ("kx", self.kx), ("kz", self.kz), ("mk2", -k2))}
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
        # it is -i kz U': i times a real profile, kept levels-first and twice over (for the
        # real and imaginary parts of a complex array viewed as floats, see _nonlinear3d)
        if np.any(self._lift.real):
            raise AssertionError("the lift-up coupling is expected to be imaginary")
        self._lift_t2 = np.repeat(np.ascontiguousarray(self._lift.imag.T), 2, axis=-1)
        self._set_structure(self.sys_v, sys_e)
        systems = [self.sys_v]
        if p.ndim == 3:
            self.sys_eta = sys_e
            systems.append(sys_e)
        else:
            self.sys_eta = None
        self.stepper = BlockStepper(systems, self._explicit, p.dt, p.scheme, explicit_mass=True)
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
        rep = self.fourier.mirror_modes()  # +kz and -kz (None in 2D)
        sign_v = np.ones((self.n_modes, n))
        sign_v[1:, self.cheb.upper - 1] = -1.0
        sys_v.shared_modes = sys_e.shared_modes = rep
        sys_v.reflect_sign = sign_v
        sys_e.reflect_sign = np.ones(n)
        sys_v.mass_fn = self._mass_v
        sys_e.mass_fn = np.copy

    def _mass_v(self, x, d2v=None):
        """``lap v = D^2 v - k^2 v`` per mode (``U'`` itself in the mean mode).

        ``d2v``: ``D^2 v`` of this very ``x`` when the caller has it (the nonlinear term
        computes it; it is overwritten); computed otherwise."""
        out = rmul(x, self._D2T) if d2v is None else d2v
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
        self._reset_state(V, E)

    def random_perturbation(self, rng: np.random.Generator, amplitude: float = 1e-3, kmax: int = 4):
        """A random smooth, real, divergence-free perturbation ``(V, E)`` for all members.

        Only modes with ``|kx index|, |kz index| <= kmax`` are excited, with profiles
        ``(1 - y^2)^2 p(y)`` for v and ``(1 - y^2) q(y)`` for eta (p, q random cubics),
        so all homogeneous wall conditions hold; scaled so that the rms of v is
        ``amplitude``.  ``E`` is ``None`` in 2D.
        """
        B, m = self.batch, self.n_modes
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
        self._advance(self._bc_v, nsteps, self._project)

    def _project(self, states):
        """The per-step constraint on the mean modes ``U'`` (and ``W'`` in 3D): real, and at
        constant flux ``U' = U_p + lambda U_1`` with ``lambda`` making the flux of ``U'``
        exactly zero (the influence solution; otherwise ``Pi_x = 0``)."""
        flux = self.params.drive == "flux"
        for a in states:
            if flux:
                lam = -self.cheb.integrate(a[:, 0].real) / self._flux_U1
                a[:, 0] = a[:, 0].real + lam[:, None] * self._U1
            else:
                a[:, 0] = a[:, 0].real
        return states

    # ------------------------------------------------------------------ fields
    def _fields(self, V, E):
        """Spectral perturbation velocity, vorticity and helpers (flat modes)."""
        ia, ib, ik2 = self._ia, self._ib, self._inv_k2
        Dv = rmul(V, self._DT)
        D2v = rmul(V, self._D2T)
        v = V.copy()
        v[:, 0] = 0.0
        if E is None:
            u = ia * ik2 * Dv
            Du = ia * ik2 * D2v
            u[:, 0] = V[:, 0]
            Du[:, 0] = Dv[:, 0]
            om_z = ia * v - Du
            return dict(u=u, v=v, Du=Du, om_z=om_z, D2v=D2v)
        Deta = rmul(E, self._DT)
        w, u = horizontal_velocity(ib, ia, ik2, Dv, E)  # right-handed (z, x, y)
        Dw, Du = horizontal_velocity(ib, ia, ik2, D2v, Deta)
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
        """The stepper's explicit terms and mass products of ``states`` (``explicit_mass``)."""
        V = states[0]
        E = states[1] if len(states) > 1 else None
        if self.linear:  # the explicit linear terms only: the lift-up coupling (3D)
            mass = [self._mass_v(V)] + ([E.copy()] if E is not None else [])
            if E is None:
                return [np.zeros_like(V)], mass
            Ne = self._lift * V
            Ne[:, 0] = 0.0
            return [np.zeros_like(V), Ne], mass
        if E is not None:
            Nv, Ne, Mv = self._nonlinear3d(V, E)
            return [Nv, Ne], [Mv, E.copy()]
        q = self._fields(V, E)
        N = self._nonlinear(V, E, q)
        # the mass product reuses the D^2 v of the nonlinear term (the last use of q)
        mass = [self._mass_v(V, q["D2v"])]
        return N, mass

    def _nonlinear(self, V, E, q):
        """The explicit terms of a 2D state ``V`` from its fields ``q`` (:meth:`_fields`)."""
        f = self.fourier
        ia = self._ia
        S = np.stack([q["u"], q["v"], q["om_z"]], axis=1)
        P = f.to_physical(S)
        u, v, oz = P[:, 0], P[:, 1], P[:, 2]
        H = np.stack([v * oz, -u * oz], axis=1)
        Hh = f.to_spectral(H)
        Hx, Hy = Hh[:, 0], Hh[:, 1]
        Nv = -rmul(ia * Hx, self._DT) - self._k2 * Hy
        Nv[:, 0] = Hx[:, 0]
        return [Nv]

    # 3D: the same terms as ``_fields`` + the rotational product, arranged for speed
    def _nonlinear3d(self, V, E):
        """``(h_v, h_eta + lift-up, lap v)`` of a 3D state, each ``(B, modes, ny)``.

        The arithmetic of :meth:`_fields` and the rotational product ``H = u x omega`` on the
        3/2-padded grid, arranged for speed (the same operations up to the order of sums):

        * the state is transposed once to levels-first ``(B, ny, modes)``, so that every
          y-derivative is one real matrix product ``D @ X`` for all modes (``[v | eta]``
          together, then ``D^2 v``);
        * the horizontal factors are imaginary (``i kx``, ``i kz``): the algebra runs on real
          factors and floats, ``u = i (kx Dv - kz eta) / k^2``, ``w = i (kz Dv + kx eta) / k^2``,
          ``omega_x = i (kz D^2v + kx D eta - kz k^2 v) / k^2 ...``, and the ``i`` is a swap
          of real and imaginary parts where the fields are copied into the padded spectra;
        * the transforms, the products and the transforms back run a few wall-normal levels
          at a time, so that they stay in cache (:meth:`FourierGrid.levels_to_physical`);
        * ``h_v = -i D (kx H_x + kz H_z) - k^2 H_y`` is one more real product, and the results
          are transposed back;
        * on a large grid the levels and the columns of the y-derivative products are shared
          between threads (:mod:`flowenvs.core.threads`; the same values bit for bit).
        """
        B, m, n = V.shape
        w = self._buffers3d(B)
        c = self.cheb
        X, DX, D2V = w["X"], w["DX"], w["D2V"]
        np.copyto(X[:, :, :m], V.transpose(0, 2, 1))
        np.copyto(X[:, :, m:], E.transpose(0, 2, 1))
        Xr, DXr, D2Vr = X.view(float), DX.view(float), D2V.view(float)
        nt = len(w["threads"])
        matmul_columns(c.D, Xr, DXr, nt)  # D v, D eta
        matmul_columns(c.D2, Xr[:, :, : 2 * m], D2Vr, nt)  # D^2 v
        # the wall-normal levels in one contiguous range per thread (each level's work is
        # independent of the others'; the same operations whatever the split)
        run_parts(self._levels3d, [(B, l0, l1, tw) for (l0, l1), tw in zip(split_range(n, nt), w["threads"])])
        Sc, Tc, Hm = w["S"], w["T"], w["Hm"]
        G = w["G"]
        matmul_columns(c.D, Sc.view(float), G.view(float), nt)
        # fresh results (the stepper keeps them as history)
        Nv, Ne, Mv = np.empty_like(V), np.empty_like(V), np.empty_like(V)
        np.add(G.transpose(0, 2, 1), w["HyN"].transpose(0, 2, 1), out=Nv)
        Nv[:, 0] = Hm[:, :, 0]  # <H_x>
        np.copyto(Ne, Tc.transpose(0, 2, 1))
        Ne[:, 0] = Hm[:, :, 1]  # <H_z>
        np.copyto(Mv, w["MvT"].transpose(0, 2, 1))
        Mv[:, 0] = V[:, 0]  # U' itself in the mean mode
        return Nv, Ne, Mv

    def _levels3d(self, B, lev0, lev1, bufs):
        """The work of :meth:`_nonlinear3d` on the levels ``lev0 <= l < lev1`` of the ``B``
        members, ``Lf`` levels at a time, with one thread's own buffers ``bufs`` (:meth:`_buffers3d`)."""
        f = self.fourier
        w = self._work
        m = self.n_modes
        m2 = 2 * m
        fac = self._fac3d
        ax, az, kx, kz, mk2 = fac["ax"], fac["az"], fac["kx"], fac["kz"], fac["mk2"]
        X, DX = w["X"], w["DX"]
        Xr, DXr, D2Vr = X.view(float), DX.view(float), w["D2V"].view(float)
        Sc, Tc, HyN, MvTr, Hm = w["S"], w["T"], w["HyN"].view(float), w["MvT"].view(float), w["Hm"]
        F, tmp, spec, Hc, hout = bufs["F"], bufs["tmp"], bufs["spec"], bufs["Hc"], bufs["hout"]
        Ff, tf, Hcf = F.view(float), tmp.view(float), Hc.view(float)
        bin_, bout, Hp, ptmp = bufs["bin"], bufs["bout"], bufs["H"], bufs["ptmp"]
        s_lo, d_lo, s_hi, d_hi = f.pad_rows()
        shape_f = f.mode_shape
        Lf, Lt = w["Lf"], w["Lt"]
        for b, l0 in ((b, l0) for b in range(B) for l0 in range(lev0, lev1, Lf)):
            l1 = min(lev1, l0 + Lf)
            L = l1 - l0
            sl = slice(l0, l1)
            v, e = Xr[b, sl, :m2], Xr[b, sl, m2:]
            dv, de, d2v = DXr[b, sl, :m2], DXr[b, sl, m2:], D2Vr[b, sl]
            tu, tw, tx, tz, t = Ff[0, :L], Ff[1, :L], Ff[2, :L], Ff[3, :L], tf[:L]
            # u, w, omega_x, omega_z over i (the mean modes are set below)
            np.multiply(dv, ax, out=tu)
            np.multiply(e, az, out=t)
            tu -= t
            np.multiply(dv, az, out=tw)
            np.multiply(e, ax, out=t)
            tw += t
            np.multiply(d2v, az, out=tx)
            np.multiply(de, ax, out=t)
            tx += t
            np.multiply(v, kz, out=t)
            tx -= t
            np.multiply(v, kx, out=tz)
            np.multiply(d2v, ax, out=t)
            tz -= t
            np.multiply(de, az, out=t)
            tz += t
            # into the padded spectra (times i): u, v, w, omega_x, omega_y = eta, omega_z
            sp = spec[:, :L]
            Fs = F[:, :L].reshape((4, L) + shape_f)
            for i, src in ((0, Fs[0]), (2, Fs[1]), (3, Fs[2]), (5, Fs[3])):
                for s_, d_ in ((s_lo, d_lo), (s_hi, d_hi)):
                    np.negative(src.imag[:, s_], out=sp[i].real[:, d_])
                    sp[i].imag[:, d_] = src.real[:, s_]
            for i, src in ((1, X[b, sl, :m]), (4, X[b, sl, m:])):
                src = src.reshape((L,) + shape_f)
                sp[i, :, d_lo] = src[:, s_lo]
                sp[i, :, d_hi] = src[:, s_hi]
            # mean modes: U', 0, W', dW'/dy, 0, -dU'/dy
            for i, val in ((0, X[b, sl, 0]), (2, X[b, sl, m]), (3, DX[b, sl, m]), (5, -DX[b, sl, 0]),
                           (1, 0.0), (4, 0.0)):
                sp[i, :, 0, 0] = val
            for t0 in range(0, L, Lt):
                t1 = min(L, t0 + Lt)
                P = f.levels_to_physical(sp[:, t0:t1], bin_)
                k = t1 - t0
                pu, pv, pw, pox, poy, poz = P
                H, pt = Hp[:, :k], ptmp[:k]
                for j, (a1, b1, a2, b2) in enumerate(((pv, poz, pw, poy), (pw, pox, pu, poz), (pu, poy, pv, pox))):
                    np.multiply(a1, b1, out=H[j])
                    np.multiply(a2, b2, out=pt)
                    H[j] -= pt
                f.levels_to_spectral(H, bout, hout[:, t0:t1])
            # the stored modes of H (Nyquist row zero)
            hc = Hc[:, :L].reshape((3, L) + shape_f)
            ho = hout[:, :L]
            hc[:, :, s_lo] = ho[:, :, d_lo]
            hc[:, :, s_hi] = ho[:, :, d_hi]
            Hx, Hy, Hz = Hcf[0, :L], Hcf[1, :L], Hcf[2, :L]
            Hm[b, sl, 0] = Hc[0, :L, 0]
            Hm[b, sl, 1] = Hc[2, :L, 0]
            # levels-first results, the factors i applied as swaps:
            # h_v = -i D (kx H_x + kz H_z) - k^2 H_y, h_eta + lift-up = i (kz H_x - kx H_z - kz U' v)
            tc = tmp[:L]
            np.multiply(Hy, mk2, out=HyN[b, sl])
            np.multiply(Hx, kx, out=t)
            np.multiply(Hz, kz, out=tu)
            t += tu
            np.copyto(Sc[b, sl].real, tc.imag)  # -i (kx H_x + kz H_z)
            np.negative(tc.real, out=Sc[b, sl].imag)
            np.multiply(Hx, kz, out=t)
            np.multiply(Hz, kx, out=tu)
            t -= tu
            np.multiply(v, self._lift_t2[sl], out=tu)  # the lift-up coupling, over i
            t += tu
            np.negative(tc.imag, out=Tc[b, sl].real)
            np.copyto(Tc[b, sl].imag, tc.real)
            # lap v = D^2 v - k^2 v
            np.multiply(v, mk2, out=MvTr[b, sl])
            MvTr[b, sl] += d2v

    def _buffers3d(self, B):
        """Work buffers of the 3D explicit terms for batch size ``B`` (kept between steps:
        fresh multi-megabyte arrays cost page faults comparable to the transforms); the
        per-level ones once per thread (``"threads"``, :func:`~flowenvs.core.threads.threads_for`)."""
        nt = threads_for(B * self.ny * self.n_modes, threshold=30_000)
        bufs = getattr(self, "_work", None)
        if bufs is not None and bufs["B"] == B and len(bufs["threads"]) == nt:
            return bufs
        f, n, m = self.fourier, self.ny, self.n_modes
        npy, npx = f.npad
        # levels per transform call: the padded fields of one call (about 1 MB) stay in cache
        per_level = 6 * npy * (npx // 2 + 1) * 16 + 6 * npy * npx * 8
        Lt = int(max(1, min(n, 1_000_000 // per_level)))
        Lf = int(min(n, max(Lt, 16)))
        cz = lambda *s: np.zeros(s, dtype=complex)  # noqa: E731
        # each thread's own work buffers (one set per thread, :meth:`_levels3d`)
        per_thread = [dict(
            F=cz(4, Lf, m), tmp=cz(Lf, m), spec=cz(6, Lf, npy, f.nkx), Hc=cz(3, Lf, m),
            hout=cz(3, Lf, npy, f.nkx),
            bin=f.level_buffers((6,), Lt), bout=f.level_buffers((3,), Lt),
            H=np.zeros((3, Lt, npy, npx)), ptmp=np.zeros((Lt, npy, npx)),
        ) for _ in range(nt)]
        bufs = dict(
            B=B, Lf=Lf, Lt=Lt, threads=per_thread,
            X=cz(B, n, 2 * m), DX=cz(B, n, 2 * m), D2V=cz(B, n, m), G=cz(B, n, m),
            S=cz(B, n, m), T=cz(B, n, m), HyN=cz(B, n, m), MvT=cz(B, n, m), Hm=cz(B, n, 2),
        )
        self._work = bufs
        return bufs
