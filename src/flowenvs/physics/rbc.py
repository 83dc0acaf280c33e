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

Options (docs/robustness.md): finite walls (``RBCParams.wall_lower`` / ``wall_upper``),
either quasi-steady, ``(thickness, k_wall / k_fluid)``, an exact Robin row per Fourier
mode at the fluid interface (:func:`wall_robin`), or dynamic, ``(thickness,
k_wall / k_fluid, kappa_wall / kappa_fluid)``, a heat equation of the wall on its own
Chebyshev nodes coupled implicitly to the fluid (:func:`walled_system`; the state then
carries the wall nodes after ``[w | theta]``), the actuator setting the wall's outer
surface in both cases; and an upper-wall temperature input (``RBCPlant.step(..., upper_hat=...)``,
double-plane actuation).  The defaults (isothermal walls, no upper input) are the plant
above, bit for bit.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ..core import BlockStepper, ChebyshevGrid
from ..core import kernels
from ..core.threads import run_parts, split_range, threads_for
from .plant_base import SpectralPlant
from . import rbc_kernels as rk
from .rbc_params import RBCParams
from .rbc_operators import (  # noqa: F401
    K_C,
    RA_C,
    WallLayout,
    check_wall,
    check_wall_kinds,
    conduction_profile,
    eta_system,
    field_buffers_3d,
    is_dynamic,
    mode_shares,
    rotational_products,
    spectral_fields_3d,
    wall_layout,
    wall_nodes,
    wall_robin,
    steady_wall_lift,
    walled_system,
    wtheta_system,
)
from .rbc_presets import check_rayleigh

__all__ = [
    "RBCParams", "RBCPlant", "RollState", "steady_rolls", "wtheta_system", "RA_C", "K_C",
    "check_wall", "wall_robin", "conduction_profile", "walled_system", "WallLayout", "wall_layout", "wall_nodes", "RA_MAX", "check_rayleigh", "PRESETS_2D",
    "PRESETS_3D", "Preset", "preset_for", "resolution_check", "spectral_tails", "nusselt_estimate",
    "DevelopedState", "developed_state", "default_spinup_time", "free_fall_time",
]
# This module is the plant; the rest of the convection physics lives in rbc_params
# (RBCParams), rbc_operators (operators, walls), rbc_presets (Ra range, resolution), rbc_rolls (steady rolls) and
# rbc_developed (developed states).  Their names stay importable from here (lazily: the
# latter two import the plant).
_MOVED = ("rbc_presets", "rbc_rolls", "rbc_developed", "..cache")


def __getattr__(name):
    import importlib

    for mod in _MOVED:
        m = importlib.import_module(mod if mod.startswith("..") else "." + mod, __package__)
        if hasattr(m, name):
            return getattr(m, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _chunks(B: int, most: int, threads: int) -> list[tuple[int, int]]:
    """The member ranges of a batch of ``B`` stepped in chunks of at most ``most`` members on
    ``threads`` threads: the same number of chunks for every thread, their sizes as even as
    they go."""
    per_thread = -(-B // (threads * most))
    return split_range(B, threads * per_thread)


def _in_member_chunks(B: int, most: int, threads: int, fn) -> None:
    """``fn(a, b, slot)`` for the member chunks ``a:b`` of :func:`_chunks`, each thread's chunks
    in turn on that thread (``slot``: the thread's index for its own work buffers; None on one
    thread)."""
    ranges = _chunks(B, most, threads)
    shares = split_range(len(ranges), threads)

    def run(c0, c1, slot):
        for a, b in ranges[c0:c1]:
            fn(a, b, slot)

    run_parts(run, [(c0, c1, None if len(shares) == 1 else s) for s, (c0, c1) in enumerate(shares)])


class RBCPlant(SpectralPlant):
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
    (``eta``, ``V`` in the mean mode).  With dynamic walls, ``X`` has ``layout.size``
    entries per mode: ``[w | theta | lower-wall nodes | upper-wall nodes]``
    (:class:`WallLayout`, ``plant.layout``; the wall nodes are the temperature
    perturbation of the solid about its conduction profile, ascending in z).  Every
    observable reads the fluid part only.  :meth:`reset` and :meth:`set_member` also take
    a fluid-only ``[w | theta]`` state and fill the wall nodes (:meth:`with_wall_nodes`).  Modes are flattened from the Fourier mode shape
    ``(nx//2,)`` or ``(ny, nx//2)``; all fields are nodal values on the Chebyshev grid.
    The held wall inputs are ``wall`` (the actuator) and ``wall_upper``, each
    ``(batch, modes)`` Fourier coefficients.
    """

    STATE = ("X", "Y")
    INPUTS = {"wall": lambda self: (self.n_modes,), "wall_upper": lambda self: (self.n_modes,)}

    def __init__(self, params: RBCParams | None = None, batch: int = 1, linear: bool = False, **kw):
        p = self._init_common(params, RBCParams, batch, linear, kw)
        if not self.linear:
            check_rayleigh(p.Ra, p.ndim)
        self.fourier = self._box(p, p.nx, p.Lx, p.ny, p.Ly, p.dealias)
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
        self.sys_wt, self.layout = walled_system(p.Ra, p.Pr, k2, c, p.wall_lower, p.wall_upper)
        self._nstate = self.layout.size  # 2 nz, plus the nodes of dynamic walls
        self._dynamic = self._nstate > 2 * n
        # quasi-steady finite walls: the outer-surface value u enters the interface row as
        # g(k) u; a dynamic wall takes u at its outer node itself
        kk = np.sqrt(k2)
        qs_lo = p.wall_lower is not None and not is_dynamic(p.wall_lower)
        qs_up = p.wall_upper is not None and not is_dynamic(p.wall_upper)
        self._gain_lo = wall_robin(kk, p.wall_lower)[2] if qs_lo else None
        self._gain_up = wall_robin(kk, p.wall_upper)[2] if qs_up else None
        self._wall_lift = steady_wall_lift(self.layout, k2) if self._dynamic else None
        systems = [self.sys_wt]
        if p.ndim == 3:
            self.sys_eta = eta_system(p.Pr, k2, c)
            self.sys_eta.mass_fn = np.copy  # M = I
            systems.append(self.sys_eta)
        self._set_structure(self.sys_wt)
        self._D12 = np.concatenate([c.D, c.D2])  # [Dw; D2w] in the z-first layout of the 2D term
        self._cu = self._ikx * self._inv_k2  # u = (i kx / k^2) Dw in 2D
        self._D2Tc = self._D2T.astype(complex)  # numpy would convert a real one per product
        self.stepper = BlockStepper(systems, self._explicit, p.dt, p.scheme, explicit_mass=True)
        self._sensor_P = c.interpolation_matrix(p.sensor_heights)
        self._nu_rows = np.stack([c.D[c.lower], c.D[c.upper]])  # d/dz at the walls
        self._bc = np.zeros((self.batch, self.n_modes, self._nstate), dtype=complex)
        self._buf = {}
        # members per chunk of the 2D term: the largest power of two (1 to _CHUNK) that
        # CHUNK_WORK_2D holds (powers of two split the usual batches evenly)
        fit = max(1, min(self._CHUNK, self.CHUNK_WORK_2D // (5 * n * self.fourier.npad[-1])))
        self._chunk_2d = 1 << (fit.bit_length() - 1)
        self.reset()

    def _set_structure(self, sys_wt):
        """Declare what the implicit solves may exploit (exact symmetries, see
        :class:`~flowenvs.core.imex.SymmetricSolver`) and the structured mass products.

        With isothermal walls the conduction state is symmetric about mid-depth: with the
        ``dw/dz`` row of the upper wall negated (the mean mode has none), each (w, theta)
        operator commutes with ``z -> 1 - z`` applied to w and theta alike, and its solve splits
        into even and odd halves (a quarter of the flops, half the memory).  The split pays
        where the dense inverses' memory traffic dominates, from about 96 unknowns per mode
        (``nz >= 48``; 512 x 97: half the time of the dense solve at batch 1, 0.74 at batch 8; the
        whole step 0.64-0.74 of the dense one's at batch 1, about the same at batch 8:
        ``scripts/bench_speed.py --even-odd``); below that the sums and differences cost more
        than they save (64 x 33: 1.35 times the dense solve), and the dense stack (:class:`~flowenvs.core.blocks.GroupedBlocks`, which
        also keeps one copy of the blocks that ``+ky`` and ``-ky`` share in 3D) is kept.  Finite
        walls (a Robin row or the nodes of a dynamic wall) break the symmetry.  With the compiled
        kernels (:mod:`flowenvs.core.kernels`) the split is one compiled pass that reads each
        block once for the whole batch, faster than numpy's dense product at every grid and
        batch measured (64 x 33: 33 against 101 us at batch 1, 20 against 28 per member at 8),
        so there it is used at every size (:attr:`REFLECT_MIN_ROWS_COMPILED`); the two solves
        agree to round-off."""
        sys_wt.mass_fn = self._mass_wt
        p, n = self.params, self.nz
        rows = self.REFLECT_MIN_ROWS_COMPILED if kernels.enabled() else self.REFLECT_MIN_ROWS
        if p.wall_lower is None and p.wall_upper is None and 2 * n >= rows:
            sys_wt.shared_modes = self.fourier.mirror_modes()  # k^2 only: +ky and -ky (None in 2D)
            sign = np.ones((self.n_modes, 2 * n))
            sign[self._k2[:, 0] > 0, self.cheb.upper - 1] = -1.0
            sys_wt.reflect_sign, sys_wt.reflect_segments = sign, 2

    REFLECT_MIN_ROWS = 96
    """Unknowns per mode from which the (w, theta) solve uses the even/odd split (see
    :meth:`_set_structure`)."""
    REFLECT_MIN_ROWS_COMPILED = 0
    """The same with the compiled kernels (decided when the plant is made)."""

    def __getstate__(self):
        """Pickled (and deep-copied) without the work arrays: they hold views into each other,
        which a copy would tear apart; the next step makes them again."""
        return {**self.__dict__, "_buf": {}}

    # ------------------------------------------------------------------ state
    def _state_shapes(self):
        B, m, n = self.batch, self.n_modes, self.nz
        return (B, m, self._nstate), (B, m, n)

    def reset(self, X=None, Y=None):
        """Set the state (default: the conduction state, all zeros), zero wall inputs, time 0.

        ``X``: ``(batch, modes, 2 nz)`` (with dynamic walls also ``(batch, modes,
        layout.size)``; a fluid-only ``X`` gets its wall nodes from :meth:`with_wall_nodes`);
        ``Y`` (3D only): ``(batch, modes, nz)``."""
        self._reset_state(None if X is None else self._full_state(X), Y)

    def set_member(self, b, main, second=None):
        """Replace the state of batch member(s) ``b`` (see :meth:`SpectralPlant.set_member`);
        with dynamic walls a fluid-only ``main`` gets its wall nodes from
        :meth:`with_wall_nodes`."""
        super().set_member(b, self._full_state(main), second)

    def _full_state(self, X):
        if not self._dynamic:
            return X
        X = np.asarray(X)
        return self.with_wall_nodes(X) if X.shape[-1] == 2 * self.nz else X

    def with_wall_nodes(self, X) -> np.ndarray:
        """A fluid-only state ``(..., modes, 2 nz)`` extended to the plant's layout: the
        nodes of each dynamic wall hold that mode's discrete steady wall temperature for the
        fluid's interface value and a zero outer surface (no actuation).  Without dynamic
        walls ``X`` itself."""
        X = np.asarray(X)
        if not self._dynamic:
            return X
        n, lay = self.nz, self.layout
        if X.shape[-1] != 2 * n:
            raise ValueError(f"with_wall_nodes takes a fluid-only state of {2 * n} entries per mode, got {X.shape}")
        out = np.zeros(X.shape[:-1] + (self._nstate,), dtype=np.result_type(X, complex))
        out[..., :2 * n] = X
        for side, sl in enumerate((lay.lower_wall, lay.upper_wall)):
            h = self._wall_lift[side]
            if h is not None:
                th = X[..., n + (self.cheb.lower if side == 0 else self.cheb.upper)]
                out[..., sl] = th[..., None] * h
        return out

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
        X[:, 0, n:2 * n] -= (1.0 - 1.0 / r) * (1.0 - z)
        # isothermal walls hold their imposed values: theta(1) = upper input (0 unless
        # actuated), theta(0) = actuator; a finite wall's Robin row is imposed by the next step
        if new.wall_upper is None:
            X[:, :, n + self.cheb.upper] = self.wall_upper
        if new.wall_lower is None:
            X[:, :, n + self.cheb.lower] = self.wall
        lay = self.layout
        if self._dynamic:  # the solid's conduction profile (slope -1/kappa) and outer values
            for side, (w, g, sl) in enumerate(((new.wall_lower, lay.lower, lay.lower_wall),
                                               (new.wall_upper, lay.upper, lay.upper_wall))):
                if g is None:
                    continue
                base = 1.0 - g.z / w[1] if side == 0 else -(g.z - 1.0) / w[1]
                X[:, 0, sl] -= (1.0 - 1.0 / r) * base
                X[:, :, lay.input_rows[side]] = self.wall if side == 0 else self.wall_upper
        self.params = new
        k2 = self.fourier.K2.reshape(-1)
        self.sys_wt, self.layout = walled_system(new.Ra, new.Pr, k2, self.cheb, new.wall_lower, new.wall_upper)
        systems = [self.sys_wt] + ([self.sys_eta] if new.ndim == 3 else [])
        self._set_structure(self.sys_wt)
        self.stepper = BlockStepper(systems, self._explicit, new.dt, new.scheme, explicit_mass=True)
        self.X = X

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
        r_lo, r_up = self.layout.input_rows  # the theta wall nodes, or a dynamic wall's outer node
        if self._gain_lo is None:
            self._bc[:, :, r_lo] = self.wall
        else:
            self._bc[:, :, r_lo] = self.wall * self._gain_lo
        if self._gain_up is None:
            self._bc[:, :, r_up] = self.wall_upper
        else:
            self._bc[:, :, r_up] = self.wall_upper * self._gain_up
        self._advance(self._bc, nsteps, self._project)

    def _project(self, states):
        """The per-step constraint: in 3D the kx = 0 column of each field is made Hermitian."""
        if self.is_3d:
            for a in states[::-1]:
                self._hermitian(a)
        return states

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
    def _fields_3d(self, X, Y, buf=None):
        """The 9 spectral fields of the 3D products and ``D^2 w`` (:func:`spectral_fields_3d`;
        its element-wise part compiled when :func:`flowenvs.core.kernels.enabled`, then on as
        many threads as the level products of ``buf``)."""
        buf = field_buffers_3d(X.shape[0], self.n_modes, self.nz) if buf is None else buf
        nt = len(buf["lp"].shares) if "lp" in buf else 1  # on the threads of the level products
        return spectral_fields_3d(X, Y, self._DT, self._D2T, self._ikx, self._iky, self._inv_k2, buf,
                                  compiled=kernels.enabled(), threads=nt, levels=buf.get("lp"))

    def _velocity(self, X, Y):
        """Spectral u, v, w, their vorticity and theta (flat modes)."""
        n = self.nz
        w = X[:, :, :n]
        th = X[:, :, n:2 * n]  # the fluid (dynamic walls' nodes follow)
        if Y is not None:
            S = self._fields_3d(X, Y)[0]
            return dict(u=S[:, 0], v=S[:, 1], w=S[:, 2], om_x=S[:, 3], om_y=S[:, 4], om_z=S[:, 5], th=th)
        Dw = w @ self._DT
        D2w = w @ self._D2T
        ikx, ik2 = self._ikx, self._inv_k2
        wt = w.copy()
        wt[:, 0] = 0.0
        u = (ikx * ik2) * Dw
        u[:, 0] = w[:, 0]
        om_y = (ikx * ik2) * D2w - ikx * wt
        om_y[:, 0] = Dw[:, 0]
        return dict(u=u, w=wt, om_y=om_y, th=th)

    def _mass_wt(self, x, d2w=None):
        """``M x`` of the (w, theta) system: ``[lap w, theta]`` (``[U, Theta]`` at k = 0).

        ``d2w``: ``D^2 w`` of the modes ``1:`` of this very ``x``, ``(B, modes - 1, nz)`` (any
        strides), when the caller has it (the nonlinear terms compute it); computed otherwise."""
        n = self.nz
        out = np.empty_like(x)
        if d2w is not None and kernels.enabled():  # the same operations in one compiled pass
            rk.mass_wt(x, d2w, self._k2[:, 0], n, out)
            return out
        out[:, :, n:] = x[:, :, n:]
        out[:, 0, :n] = x[:, 0, :n]
        w = x[:, 1:, :n]
        d2w = w @ self._D2Tc if d2w is None else d2w
        np.multiply(self._k2[1:], w, out=out[:, 1:, :n])
        np.subtract(d2w, out[:, 1:, :n], out=out[:, 1:, :n])
        return out

    def _buffers(self, B, slot=None):
        """Work arrays of the 2D nonlinear term for batch size ``B`` and their views (made once:
        a step only fills them).  ``slot``: the buffers of one thread of the member chunks of a
        large batch (:meth:`_explicit_2d`; their levels in one share: the thread is the split).

        The nonlinear term works in the ``zfirst`` layout ``(B, field, nz, modes)``: the
        Fourier transforms then run along contiguous rows, and the real Chebyshev
        derivative matrices act on a complex field viewed as real ``(nz, 2 modes)``
        (one real matrix product instead of a complex one of four times the work).
        """
        key = B if slot is None else (B, slot)
        v = self._buf.get(key)
        if v is None:
            m, n, npx = self.n_modes, self.nz, self.fourier.npad[-1]
            Q = np.empty((B, 2, 2, n, m), dtype=complex)  # [N_w, N_theta], [w, theta] (then M x)
            d = np.empty((B, 3 * n, m), dtype=complex)  # Dw, D2w, Dtheta
            Sw = self.fourier.padded_work((B, 5), n)  # u, w, omega_y, dtheta/dx, dtheta/dz
            P, H, c = np.empty((B, 5, n, npx)), np.empty((B, 3, n, npx)), np.empty((B, n, m), dtype=complex)
            Ht = np.empty((B, 3, n, npx // 2 + 1), dtype=complex)
            S, F, (Nt, T), q = Sw[..., :m], Ht[..., :m], (Q[:, 0], Q[:, 1]), 1 if self._dynamic else 2
            w, th, Dw, D2w = T[:, 0], T[:, 1], d[:, :n], d[:, n : 2 * n]
            v = self._buf[key] = SimpleNamespace(
                T=T, w=w, th=th, wf=w.view(float), thf=th.view(float), w1=w[..., 1:], wc0=w[:, :, 0],
                d12f=d[:, : 2 * n].view(float), dthf=d[:, 2 * n :].view(float), d12=d[:, : 2 * n].reshape(B, 2, n, m),
                Dth=d[:, 2 * n :], Dwc0=Dw[:, :, 0], D2w=D2w, D2w1=D2w[..., 1:],
                Sw=Sw, S02=S[:, 0:3:2], S0c0=S[:, 0, :, 0], S1=S[:, 1], S1c0=S[:, 1, :, 0], S2=S[:, 2],
                S2c0=S[:, 2, :, 0], S3=S[:, 3], S4=S[:, 4], c=c, c1=c[..., 1:], cf=c.view(float),
                P=P, r=np.empty((B, n, npx)), H=H, Ht=Ht, F0=F[:, 0], F1=F[:, 1], F2=F[:, 2],
                F0c0=F[:, 0, :, 0], Nt0=Nt[:, 0], Nt0f=Nt[:, 0].view(float), Nt0c0=Nt[:, 0, :, 0], Nt1=Nt[:, 1],
                q=q, Qt=Q[:, :q].transpose(1, 0, 4, 2, 3))
            if kernels.available():  # the compiled path's operands, made once (rbc_kernels)
                one = B == 1  # 2D operands: numpy's stacked product of one member costs more
                D, pick = self.cheb.D, (lambda a: a[0] if one else a)
                kx, k2c = self._ikx[:, 0], self._k2[:, 0]
                v.DF = np.empty((B, n, m), dtype=complex)
                v.mm_pre = ((self._D12, pick(v.wf), pick(v.d12f)), (D, pick(v.thf), pick(v.dthf)))
                v.mm_post = (D, pick(F[:, 0].view(float)), pick(v.DF.view(float)))
                v.fields_args = (w, th, Dw, D2w, d[:, 2 * n :], kx, self._cu[:, 0], k2c, S,
                                 not self._dynamic)
                v.terms_args = (v.DF, F[:, 0], F[:, 1], F[:, 2], w, th, kx, k2c)
            nt = 1 if slot is not None else threads_for(B * 5 * n * npx, threshold=self.THREAD_WORK_2D)
            v.levels = split_range(n, nt)
            v.shares = [(self._level_views(v, l0, l1),) for l0, l1 in v.levels]
        return v

    _CHUNK = 8
    CHUNK_WORK_2D = 200_000
    """Padded physical input values (members x 5 fields x nz x padded nx) of one member chunk of
    the 2D term, at most: a chunk takes the largest power of two of members that fits, from 1 to
    8, so that its work arrays stay in cache (each member is stepped as a plant of its own
    whatever the chunk: the same bits).  On this machine (2026-12-24, one thread, the chunk sizes
    in turn in one process, medians of paired ratios to chunks of 8): 128 x 65 N = 8 in chunks of 2
    0.84 (4: 0.88, 3: 0.93), N = 64 0.89; 192 x 33 N = 8 (4) 0.92-0.97 (3: 1.06); 256 x 49 (2)
    0.88-0.90 (1: 0.86); 384 x 65 (1) 0.88; 512 x 97 (1) 0.90; 64 x 33 keeps 8 (chunks of 4 and 2:
    1.06 and 1.12), 128 x 33 gets 4 (8, 4 and 2 within 2%)."""

    def _explicit_2d(self, X):
        """The 2D nonlinear term, the mass product (None with dynamic walls) and ``D^2 w``
        (z-first) of ``X``, in member chunks."""
        B = X.shape[0]
        nt = 1 if B == 1 else threads_for(B * 5 * self.nz * self.fourier.npad[-1], threshold=self.THREAD_WORK_2D_BATCH)
        if nt == 1 and B <= self._chunk_2d:  # one chunk (every single plant): no split to make
            return self._explicit_2d_chunk(X)
        out = np.empty((1 if self._dynamic else 2,) + X.shape, dtype=complex)
        D2w = np.empty((B, self.nz, self.n_modes), dtype=complex)

        def chunk(a, b, slot):
            D2w[a:b] = self._explicit_2d_chunk(X[a:b], out[:, a:b], slot)[2]

        _in_member_chunks(B, self._chunk_2d, nt, chunk)
        return out[0], (None if self._dynamic else out[1]), D2w

    def _explicit_2d_chunk(self, X, out=None, slot=None):
        """``(N, Mx, D2w)`` of ``X``: the 2D nonlinear term and (without dynamic walls) the
        mass product, into ``out`` ``(2, B, modes, 2 nz)`` if given, and ``D^2 w`` (z-first,
        a view of a work buffer; ``slot``: :meth:`_buffers`)."""
        n, B, m = self.nz, X.shape[0], self.n_modes
        v = self._buffers(B, slot)
        np.copyto(v.T, X.reshape(B, m, 2, n).transpose(0, 2, 3, 1))  # z-first w, theta
        if out is None:
            out = np.empty((v.q, B, m, 2 * n), dtype=complex)
        if kernels.enabled():  # the same stages compiled (rbc_kernels)
            for A, a, o in v.mm_pre:  # Dw, D2w; Dtheta
                np.matmul(A, a, out=o)
            rk.fields_2d(*v.fields_args)
            run_parts(self._products_2d, v.shares)
            A, a, o = v.mm_post  # D F0
            np.matmul(A, a, out=o)
            rk.terms_2d(*v.terms_args, out.reshape(v.q, B, m, 2, n))
            return out[0], (None if self._dynamic else out[1]), v.D2w
        ikx, cu, k2 = self._ikx[:, 0], self._cu[:, 0], self._k2[:, 0]  # broadcast along the modes
        np.matmul(self._D12, v.wf, out=v.d12f)  # Dw, D2w
        np.matmul(self.cheb.D, v.thf, out=v.dthf)  # Dtheta
        np.multiply(cu, v.d12, out=v.S02)  # u = (i kx / k^2) Dw and Du
        np.copyto(v.S0c0, v.wc0)  # mean flow U
        np.copyto(v.S1, v.w)
        v.S1c0[...] = 0.0
        np.subtract(v.S2, np.multiply(ikx, v.w, out=v.c), out=v.S2)  # omega_y = Du - i kx w
        np.copyto(v.S2c0, v.Dwc0)  # dU/dz
        np.multiply(ikx, v.th, out=v.S3)  # dtheta/dx
        np.copyto(v.S4, v.Dth)
        if not self._dynamic:  # T becomes M x = [lap w, theta] ([U, Theta] at k = 0), in place
            np.multiply(k2, v.w, out=v.c)
            np.subtract(v.D2w1, v.c1, out=v.w1)
        run_parts(self._products_2d, v.shares)  # F: (B, 3, n, m), z-first
        np.multiply(ikx, v.F0, out=v.c)
        np.matmul(self.cheb.D, v.cf, out=v.Nt0f)
        np.subtract(v.Nt0, np.multiply(k2, v.F1, out=v.c), out=v.Nt0)
        np.negative(v.F0c0, out=v.Nt0c0)
        np.negative(v.F2, out=v.Nt1)
        np.copyto(out.reshape(v.q, B, m, 2, n), v.Qt)
        return out[0], (None if self._dynamic else out[1]), v.D2w

    @staticmethod
    def _level_views(v, l0, l1):
        """The views of the work arrays that :meth:`_products_2d` uses on the levels ``l0:l1``
        (made once per buffer: a step only fills them)."""
        z = slice(l0, l1)
        P, H = v.P[:, :, z], v.H[:, :, z]
        return (v.Sw[:, :, z], P, v.Ht[:, :, z], v.r[:, z], H) + tuple(P[:, i] for i in range(5)) \
            + tuple(H[:, i] for i in range(3))

    def _products_2d(self, views):
        """The padded transforms, products and transforms back of the 2D term on one range of
        levels (:meth:`_level_views`; each level's rows are independent: the same values
        whatever the split)."""
        Sw, P, Ht, r, H, Pu, Pw, Pom, P3, P4, H0, H1, H2 = views
        self.fourier.to_physical_into(Sw, P)
        if kernels.enabled():  # the products below, compiled
            rk.products_2d(Pu, Pw, Pom, P3, P4, H)
            self.fourier.to_spectral_into(H, Ht)
            return
        np.multiply(Pw, Pom, out=H0)  # -H_x
        np.multiply(Pu, Pom, out=H1)  # H_z
        np.multiply(Pu, P3, out=H2)
        np.add(H2, np.multiply(Pw, P4, out=r), out=H2)  # -H_theta
        self.fourier.to_spectral_into(H, Ht)

    THREAD_WORK_2D = 150_000
    """Padded physical input values of a 2D chunk (members x 5 fields x nz x padded nx) stepped as
    one (a single member, or a batch below :data:`THREAD_WORK_2D_BATCH`) from which its
    transforms and products run on threads, level ranges split between them
    (:func:`~flowenvs.core.threads.threads_for`; ``FLOWENVS_THREADS``).  On this 2-core machine
    (2026-12-23, paired step medians two threads / one): 512 x 97 0.88, 384 x 65 0.86 and, in
    chunks of 8 members, 192 x 49 0.82 and 128 x 65 0.92 (work 187 000 to 564 000); 256 x 49
    alone (94 000) 1.07-1.15, a loss."""

    THREAD_WORK_2D_BATCH = 200_000
    """Padded physical input values of a 2D batch (all members) from which its member chunks run
    on threads, each thread its own chunks and buffers, levels unsplit.  Wall clock on this
    2-core machine (2026-12-24, `bench_speed.py --threads`, paired medians two threads / one):
    64 x 33 N = 64 0.63 (93-95 against 151-152 us per plant-step), N = 16 0.63-0.78; 128 x 65
    N = 8 0.59-0.84, 192 x 33 N = 8 0.60-0.72, 256 x 49 N = 8 0.58-0.66.  Below it the gain is
    small and not always there (64 x 33 N = 8 in chunks of 4: 0.77-0.90 in a quiet half hour,
    1.04-1.25 earlier; N = 10-12 0.78-1.13; the shipped 8-member PPO recipe's training time
    unchanged, 16.3-17.9 against 17.5-17.8 s)."""

    _CHUNK_3D = 2
    THREAD_WORK_3D = 200_000
    """Padded physical input values of a 3D batch (members x 9 fields x nz x padded grid) from
    which its member groups run on threads, each thread its own groups and buffers
    (:func:`~flowenvs.core.threads.threads_for`).  Wall clock on this 2-core machine (2026-12-24,
    paired medians two threads / one): 32 x 32 x 33 N = 8 0.56-0.63, N = 2 0.58; 16 x 16 x 25
    N = 2 (259 000 values) 0.72, N = 8 0.61-0.89."""
    _LEVELS_3D = None  # wall-normal levels per block of the 3D products (None: LevelProducts picks)

    def _explicit(self, states, t):
        """The stepper's explicit terms and mass products of ``states`` (``explicit_mass``).

        With dynamic walls the fluid's terms come from ``[w | theta]`` and are zero in the
        (solid) wall nodes; the mass product is that of the full state (``M = I`` in the walls)."""
        X = states[0]
        Y = states[1] if len(states) > 1 else None
        n2 = 2 * self.nz
        Xf = np.ascontiguousarray(X[:, :, :n2]) if self._dynamic else X
        N, d2w, mx = self._fluid_explicit(Xf, Y)
        if self._dynamic:
            N0 = np.zeros_like(X)
            N0[:, :, :n2] = N[0]
            N = [N0] + N[1:]
        if mx is None:  # D^2 w of the modes 1: is the product the mass needs
            mx = self._mass_wt(X, None if d2w is None else d2w[:, 1:])
        return N, [mx] + ([Y.copy()] if Y is not None else [])

    def _fluid_explicit(self, X, Y):
        """The explicit terms of the fluid state ``X = [w | theta]`` (and ``Y``), ``D^2 w``
        ``(B, modes, nz)`` (None for the linear plant) and the mass product where the 2D term
        has it (else None)."""
        if self.linear:
            return [np.zeros_like(X)] + ([np.zeros_like(Y)] if Y is not None else []), None, None
        if Y is None:
            N, mx, d2w = self._explicit_2d(X)
            return [N], np.swapaxes(d2w, 1, 2), mx
        # members in small groups: the working set stays in cache, the temporaries small; on
        # threads, each thread its own groups (the same values whatever the split)
        B = X.shape[0]
        nt = 1 if B == 1 else threads_for(B * 9 * self.nz * int(np.prod(self.fourier.npad)), self.THREAD_WORK_3D)
        if nt == 1 and B <= self._CHUNK_3D:
            N, d2w = self._explicit_3d(X, Y)
            return N, d2w, None
        N = [np.empty_like(X), np.empty_like(Y)]
        d2w = np.empty_like(Y)

        def chunk(a, b, slot):
            (N[0][a:b], N[1][a:b]), d2w[a:b] = self._explicit_3d(X[a:b], Y[a:b], slot)

        _in_member_chunks(B, self._CHUNK_3D, nt, chunk)
        return N, d2w, None

    def _explicit_3d(self, X, Y, slot=None):
        """The 3D nonlinear terms of ``X``, ``Y`` and ``D^2 w``: the fields of :meth:`_fields_3d`
        in kept arrays, their products on the padded grid a few levels at a time
        (:class:`~flowenvs.core.fourier.LevelProducts`).  ``slot``: the buffers of one thread
        of the member groups (their levels on that thread alone)."""
        B, n = X.shape[0], self.nz
        key = ("3d", B) if slot is None else ("3d", B, slot)
        buf = self._buf.get(key)
        if buf is None:
            buf = self._buf[key] = field_buffers_3d(B, self.n_modes, n)
            buf["lp"] = self.fourier.level_products((B,), 9, 4, n, self._LEVELS_3D,
                                                    threads=None if slot is None else 1)
        S, D2w = self._fields_3d(X, Y, buf)
        if kernels.enabled():  # the same stages compiled (rbc_kernels), on the levels-first spectra
            ikx, iky, k2 = self._ikx[:, 0], self._iky[:, 0], self._k2[:, 0]
            lp = buf["lp"]
            H = lp.in_place(rk.rotational_products)  # the fields went straight into lp.spec
            rows, cols = lp.mode_rows_out, lp.mode_kx
            if "G" not in buf:
                buf["G"], buf["DG"] = (np.empty((B, self.n_modes, n), dtype=complex) for _ in range(2))
            G, DG, DT = buf["G"], buf["DG"], self._DT
            N = np.empty((B, self.n_modes, 2 * n), dtype=complex)
            Ne = np.empty((B, self.n_modes, n), dtype=complex)

            def ranges(share):  # the modes on the threads of the level products
                for a, b in share:
                    r = slice(a, b)
                    rk.flux_3d(H, rows[r], cols[r], ikx[r], iky[r], G[:, r])
                    np.matmul(G[:, r], DT, out=DG[:, r])
                    rk.terms_3d(H, rows[r], cols[r], DG[:, r], ikx[r], iky[r], k2[r], N[:, r], Ne[:, r], a == 0)

            run_parts(ranges, mode_shares(buf, self.n_modes, len(lp.shares)))  # those of the fields
            return [N, Ne], D2w
        ikx, iky = self._ikx, self._iky
        Hh = buf["lp"](S, rotational_products)
        Hx, Hy, Hz, Ht = (Hh[:, i] for i in range(4))
        N = np.empty((B, self.n_modes, 2 * n), dtype=complex)
        Nw = N[:, :, :n]
        np.negative((ikx * Hx + iky * Hy) @ self._DT, out=Nw)
        np.subtract(Nw, self._k2 * Hz, out=Nw)
        Nw[:, 0] = Hx[:, 0]
        N[:, :, n:] = Ht
        Ne = ikx * Hy - iky * Hx
        Ne[:, 0] = Hy[:, 0]
        return [N, Ne], D2w

    # ------------------------------------------------------------------ observables
    @property
    def theta(self) -> np.ndarray:
        """Spectral theta, ``(B, *mode_shape, nz)`` (perturbation of conduction)."""
        return self.spectral(self.X[:, :, self.nz:2 * self.nz])

    @property
    def mean_theta(self) -> np.ndarray:
        """Horizontal-mean theta profile ``(B, nz)`` on the Chebyshev nodes."""
        return self.X[:, 0, self.nz:2 * self.nz].real

    def wall_theta(self, side: str = "lower") -> np.ndarray | None:
        """Spectral temperature perturbation of a dynamic wall on its nodes,
        ``(B, *mode_shape, n_wall)`` (nodes ascending in z, ``layout.lower.z`` /
        ``layout.upper.z``), or ``None`` if that wall is not dynamic."""
        if side not in ("lower", "upper"):
            raise ValueError(f"side must be 'lower' or 'upper', got {side!r}")
        sl = self.layout.lower_wall if side == "lower" else self.layout.upper_wall
        return None if sl.stop == sl.start else self.spectral(self.X[:, :, sl])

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

    def kinetic_energy(self, _q=None) -> np.ndarray:
        """Volume-mean kinetic energy ``<|u|^2>/2`` in (kappa/d)^2, shape ``(B,)``."""
        q = self._velocity(self.X, self.Y) if _q is None else _q
        e = self._volume_mean_square(q["u"]) + self._volume_mean_square(q["w"])
        if "v" in q:
            e = e + self._volume_mean_square(q["v"])
        return 0.5 * e

    def theta_rms(self) -> np.ndarray:
        """Volume rms of theta, shape ``(B,)``."""
        return np.sqrt(self._volume_mean_square(self.X[:, :, self.nz:2 * self.nz]))

    def wall_rms(self) -> np.ndarray:
        """rms over the lower wall of the actuator temperature theta_c, ``(B,)``."""
        ms = self.fourier.mean_square(self.spectral(self.wall[:, :, None]))[..., 0]
        return np.sqrt(ms)

    def sensors_spectral(self, heights=None) -> np.ndarray:
        """Spectral theta on the sensor planes, ``(B, planes, *mode_shape)``."""
        P = self._sensor_P if heights is None else self.cheb.interpolation_matrix(heights)
        s = self.X[:, :, self.nz:2 * self.nz] @ P.T  # (B, modes, planes)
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

    def kinetic_energy_and_cfl(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`kinetic_energy` and :meth:`cfl` from one evaluation of the velocity (the same
        numbers; what an env reads every step)."""
        q = self._velocity(self.X, self.Y)
        return self.kinetic_energy(q), self.cfl(q)

    def cfl(self, _q=None) -> np.ndarray:
        """Advective CFL number ``dt max_nodes(|u|/dx + |v|/dy + |w|/dz_local)``, ``(B,)``.

        ``dz_local`` is the smaller Chebyshev spacing next to each node (the spacing is
        smallest at the walls, where w vanishes, so a global max |w| over the smallest
        spacing would overstate the limit many times).
        """
        f = self.fourier
        dz_loc = self._local_spacing()
        q = self._velocity(self.X, self.Y) if _q is None else _q
        # u, w (and v in 3D) in one transform call (2D has no v to transform)
        fields = [q["u"], q["w"]] + ([q["v"]] if f.ndim == 2 else [])
        a = np.stack(fields, axis=1)
        phys = f.to_physical(a.reshape(a.shape[:2] + self.mode_shape + a.shape[-1:]), padded=False)
        c = np.abs(phys[:, 0]) * (f.n[-1] / f.lengths[-1]) + np.abs(phys[:, 1]) / dz_loc
        if f.ndim == 2:
            c = c + np.abs(phys[:, 2]) * (f.n[0] / f.lengths[0])
        return self.params.dt * c.reshape(self.batch, -1).max(axis=1)
