"""LQR and LQG for the 2D channel (Lee, Cortelezzi, Kim & Speyer 2001) on the linear twin.

Designed on the DNS's own discretisation, one streamwise wavenumber at a time, for
``ChannelLinear-v0`` (and any 2D channel env with the same actuator/sensor layout; on
the nonlinear ``ChannelDrag-v0`` it is the small-amplitude design).

Discrete model (:func:`channel_discrete_model`).  The linear 2D plant
(``ChannelPlant(params, linear=True)``) advances ``v`` of every Fourier mode by the
implicit Orr-Sommerfeld step of :class:`~flowenvs.core.imex.BlockStepper` (no explicit
term: the 2D linear plant has none), with the wall values imposed at the new time
level of every solver step.  That step is written as a matrix on the nodal history
``[v^n, v^{n-1}, ...]`` (the plant's own ``sys_v`` operators, its scheme's
coefficients and its cached inverse), reduced to coordinates ``[y, g]`` per history
level (``v = Z y + P g``: ``Z`` an orthonormal basis of ``{v = dv/dy = 0 at the walls}``,
``P`` Hermite-cubic lifts, ``g`` the wall values of that level), and composed over the
``control_interval`` solver steps of one env step with the wall value held (zero-order
hold).  The multistep history is part of the state (2 levels for SBDF2 / CNAB2, 1 for
ARS443); right after a reset the plant runs the start-up scheme (SBDF1 for the first
SBDF2 step), whose interval map is ``A_start``.  Outputs: the Fourier coefficients of the
perturbation wall shear du/dy at both walls, read off the plant's own
:meth:`~flowenvs.physics.channel.ChannelPlant.wall_shear` (probed on unit states).  The
test suite checks the model against the plant's env step to round-off.

Per mode ``k`` (state ``s_j`` at the start of env step ``j``, complex wall coefficients
``u_j`` of the actuated walls held over the step, sensors ``y_j = C s_j``)::

    s_{j+1} = A s_j + B u_j,    y_j = C s_j.

Cost (the env's quadratic reward, per mode): with ``E(s)`` the perturbation kinetic
energy ``int <|u'|^2>/2 dy`` of the mode (Parseval weight included, Clenshaw-Curtis
quadrature, exactly the env's ``kinetic_energy``) and ``<v_w^2>`` the mean square of the
wall velocity over the actuated walls (the env's ``control_norm**2``),

    J = sum_j  E(s_{j+1}) / e_ref + gamma <v_w^2>_j / a_max^2,

i.e. the env's ``-reward`` with ``E_0`` replaced by the fixed scale ``e_ref``
(:data:`E_REF_PER_A2` ``* init_amplitude**2``, the mean initial energy of the env's random
start per unit rms v squared), so ``gamma = control_penalty`` is the env's own weighting.
The end-of-step energy makes the cost ``s^H A^H Q A s + 2 Re s^H A^H Q B u + u^H (B^H Q B
+ R) u``: a DARE with cross term (:func:`scipy.linalg.solve_discrete_are`, complex).

Estimator (``ChannelLQG``): a stationary Kalman filter in the current form,

    s^-_j = A s_{j-1} + B u_{j-1},     s_j = s^-_j + L (y_j - C s^-_j),     u_j = -K s_j,

with time-varying gains ``L_j`` (``j`` steps since the reset, stationary after ``n_tv``)
from the prior covariance of the env's documented random start (``prior_amplitude``, by
:meth:`from_env` the env's ``init_amplitude`` when ``initial_state="perturbed"``; the
covariance of ``ChannelPlant.random_perturbation`` from a fixed generator, so public
information only), process noise ``W = (q_init e_ref + reg) I`` on the flow coordinates
of the newest level (none on the wall values, which are the known inputs) plus
``beta B B^H`` (loop transfer recovery), and sensor noise ``sigma^2 I`` per wall-shear
coefficient (default 1e-6; the float32 readings round at about 1e-7).  The plant is
the model, so the process noise is small (``q_init = 1e-9``; 1e-6 was already worse than
no control at seed 0).  Without a prior (``prior_amplitude=None``) the stationary gain
is used from the first step.  The first interval after a reset uses ``A_start``.  The estimator is fed the wall velocity
the env applies (coefficients of the clipped float32 action), so it stays consistent
with the plant under saturation.  Memory per batch member, restarted where
``episode_start`` is true (prior zero).

Controlled modes: every ``k = 1 .. K`` that the actuator and sensor grids both resolve
(``K = min(nx, n_act, n_obs) // 2 - 1``: 1..7 at the ChannelLinear-v0 defaults); the mean
mode is not actuated (zero net flux, and it is inert in the linear plant).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.fft
import scipy.linalg

from ..physics.channel import ChannelParams, ChannelPlant
from .base import Controller

__all__ = [
    "E_REF_PER_A2",
    "ChannelModeModel",
    "channel_discrete_model",
    "ChannelLQR",
    "ChannelLQG",
    "lqr_gain_end",
    "max_energy_growth",
]

E_REF_PER_A2 = 2.59
"""Energy scale of the cost per unit ``init_amplitude**2``: the mean initial perturbation
energy ``E_0 / init_amplitude**2`` of ``ChannelLinear-v0`` over seeds 0..19 (2.59, std 0.50)."""


# ----------------------------------------------------------------------------- model
@dataclass(frozen=True)
class ChannelModeModel:
    """Exact discrete-time model of one streamwise mode over one env step.

    State ``s = [y^n, g^n, y^{n-1}, g^{n-1}, ...]`` (``history`` levels, newest first),
    nodal ``v^{n-l} = Z y^{n-l} + P g^{n-l}``; see :meth:`nodal`, :meth:`from_nodal`.

    Attributes
    ----------
    A, B : complex arrays
        Steady interval maps; ``A_start, B_start`` the first interval after a reset.
    C : complex array
        Wall-shear coefficients (lower, upper) of the state.
    Q : complex array
        Perturbation kinetic energy of the mode (the env's ``kinetic_energy``): ``s^H Q s``.
    Rw : float
        ``<v_w^2> = Rw |u|^2`` per unit input coefficient (Parseval weight / actuated walls).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    A_start: np.ndarray
    B_start: np.ndarray
    Q: np.ndarray
    Z: np.ndarray
    P: np.ndarray
    kx: float
    index: int
    history: int
    walls: tuple
    Rw: float
    control_dt: float
    step_maps: tuple = field(default=(), repr=False)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def level_size(self) -> int:
        return self.Z.shape[1] + self.P.shape[1]

    def nodal(self, s, level: int = 0) -> np.ndarray:
        """Nodal ``v`` of history level ``level`` from state(s) ``s`` (last axis)."""
        m, q = self.Z.shape[1], self.P.shape[1]
        blk = s[..., level * (m + q):(level + 1) * (m + q)]
        return blk[..., :m] @ self.Z.T + blk[..., m:] @ self.P.T

    def from_nodal(self, v_hist, g_hist) -> np.ndarray:
        """State from nodal levels ``v_hist`` (newest first; missing levels zero) and their
        wall values ``g_hist`` (one ``(n_walls,)`` per level)."""
        parts = []
        for lev in range(self.history):
            if lev < len(v_hist):
                g = np.asarray(g_hist[lev], dtype=complex)
                y = self.Z.T @ (np.asarray(v_hist[lev]) - self.P @ g)
                parts += [y, g]
            else:
                parts += [np.zeros(self.Z.shape[1], complex), np.zeros(self.P.shape[1], complex)]
        return np.concatenate(parts)


def _one_step(sys_v, mode, sch, dt, lo, up):
    """One solver step of the plant on nodal vectors of flat mode ``mode``:
    ``v^{n+1} = sum_l T_l v^{n-l} + G g`` (``g`` the wall values at the new level),
    exactly as :meth:`BlockStepper._step_ms` / ``_step_rk`` do with no explicit term.
    Returns ``(list of T_l, G)``."""
    M, L = sys_v.M[mode], sys_v.L[mode]
    n = M.shape[0]
    mask = sys_v.equation_mask[mode][:, None]
    con = sys_v.constraint[mode]
    # wall rows: g enters at the value rows v(-1), v(+1) (the slope rows stay 0)
    Gin = np.zeros((n, 2))
    Gin[lo, 0] = 1.0
    Gin[up, 1] = 1.0
    assert con[lo] and con[up]
    if sch.kind == "multistep":
        inv = sys_v.inverse(sch.a[0], dt * sch.b[0], modes=[mode])[0]
        Ts = [inv @ (mask * (-sch.a[j] * M + dt * sch.b[j] * L)) for j in range(1, sch.steps + 1)]
        return Ts, inv @ Gin
    Ys = [(np.eye(n, dtype=complex), np.zeros((n, 2), dtype=complex))]
    for i in range(1, sch.stages):
        rx = M.astype(complex)
        rg = np.zeros((n, 2), dtype=complex)
        for j in range(i):
            if sch.A[i][j]:
                rx = rx + dt * sch.A[i][j] * (L @ Ys[j][0])
                rg = rg + dt * sch.A[i][j] * (L @ Ys[j][1])
        inv = sys_v.inverse(1.0, dt * sch.A[i][i], modes=[mode])[0]
        Ys.append((inv @ (mask * rx), inv @ (mask * rg + Gin)))
    return [Ys[-1][0]], Ys[-1][1]


def _probe_shear(params: ChannelParams) -> np.ndarray:
    """Wall-shear map of the plant: ``(modes, 2, ny)``, probed with unit nodal states."""
    ny = params.ny
    pl = ChannelPlant(params, batch=ny, linear=True)
    V = np.zeros((ny, pl.n_modes, ny), dtype=complex)
    V[np.arange(ny), :, np.arange(ny)] = 1.0
    V[:, 0] = 0.0
    pl.reset(V)
    S = pl.wall_shear().reshape(ny, 2, pl.n_modes)  # (probe, wall, mode)
    S[:, :, 0] = 0.0  # the mean coefficient holds the laminar shear, not a perturbation
    return np.transpose(S, (2, 1, 0))


def channel_discrete_model(params: ChannelParams, control_interval: int, modes=None) -> dict:
    """Exact per-mode discrete models of the linear 2D plant over one env step.

    Parameters
    ----------
    params : ChannelParams
        2D plant parameters (``ChannelLinearConfig.params``).
    control_interval : int
        Solver steps per env step (the wall value is held over them).
    modes : iterable of int, optional
        Streamwise mode indices (``kx = index * alpha``), default ``1 .. nx//2 - 1``.

    Returns
    -------
    dict ``index -> ChannelModeModel``.
    """
    if params.ndim != 2:
        raise ValueError("channel_discrete_model is for the 2D channel (beta=None)")
    N = int(control_interval)
    if N != control_interval or N < 1:
        raise ValueError(f"control_interval must be an integer >= 1, got {control_interval!r}")
    pl = ChannelPlant(params, batch=1, linear=True)
    sys_v = pl.sys_v
    main = pl.stepper.scheme
    chain = pl.stepper._chain()
    depth = main.steps if main.kind == "multistep" else 1
    n = pl.ny
    y = pl.y
    walls = tuple(i for i in range(2) if params.wall_mask[i] > 0)
    shear = _probe_shear(params)
    wq = pl.cheb.weights
    D = pl.cheb.D
    nw = float(params.wall_mask.sum())
    dt = params.dt
    if modes is None:
        modes = range(1, pl.n_modes)
    out = {}
    lifts = np.stack([(1 - y) ** 2 * (2 + y) / 4, (1 + y) ** 2 * (2 - y) / 4], axis=1)
    for k in modes:
        k = int(k)
        kx = float(pl.kx[k])
        con = sys_v.constraint[k]
        Z = scipy.linalg.null_space(sys_v.C[k][con].real)
        P = lifts[:, list(walls)]
        m, q = Z.shape[1], P.shape[1]
        ls = m + q
        ns = depth * ls
        Tlev = np.hstack([Z, P])  # nodal v of one level = Tlev [y; g]
        Tinv = np.linalg.pinv(Tlev)

        def reduced_step(sch):
            Ts, G = _one_step(sys_v, k, sch, dt, pl.cheb.lower, pl.cheb.upper)
            S = np.zeros((ns, ns), dtype=complex)
            SB = np.zeros((ns, q), dtype=complex)
            for l, T in enumerate(Ts):
                S[:ls, l * ls:(l + 1) * ls] = Tinv @ T @ Tlev
            SB[:ls] = Tinv @ G[:, list(walls)]
            for l in range(1, depth):  # shift the history
                S[l * ls:(l + 1) * ls, (l - 1) * ls:l * ls] = np.eye(ls)
            return S, SB

        cache = {}

        def step_for(avail):
            for sch in chain:
                if sch.kind == "rk" or sch.steps <= avail:
                    if sch.name not in cache:
                        cache[sch.name] = reduced_step(sch)
                    return cache[sch.name]
            raise RuntimeError("no scheme fits")  # pragma: no cover

        def interval(first):
            Aint = np.eye(ns, dtype=complex)
            Bint = np.zeros((ns, q), dtype=complex)
            for i in range(first, first + N):
                S, SB = step_for(min(i, depth))
                Aint = S @ Aint
                Bint = S @ Bint + SB
            return Aint, Bint

        A, B = interval(depth + N)
        A0, B0 = interval(1)
        C = np.zeros((2, ns), dtype=complex)
        C[:, :ls] = shear[k] @ Tlev
        # env's kinetic energy: 0.5 * parseval * int(|u|^2 + |v|^2), u = (i/kx) dv/dy
        par = float(pl.fourier.parseval.reshape(-1)[k])
        W = np.diag(wq)
        Qn = 0.5 * par * (D.T @ W @ D / kx**2 + W)
        Q = np.zeros((ns, ns), dtype=complex)
        Q[:ls, :ls] = Tlev.T @ Qn @ Tlev
        out[k] = ChannelModeModel(
            A=A, B=B, C=C, A_start=A0, B_start=B0, Q=0.5 * (Q + Q.conj().T), Z=Z, P=P, kx=kx, index=k,
            history=depth, walls=walls, Rw=par / nw, control_dt=N * dt, step_maps=step_for(depth),
        )
    return out


# ----------------------------------------------------------------------------- gains
def lqr_gain_end(A, B, Qe, R):
    """LQR for the end-of-step cost ``sum_j s_{j+1}^H Qe s_{j+1} + u_j^H R u_j``.

    With ``s_{j+1} = A s_j + B u_j`` the stage cost is ``s^H A^H Qe A s + 2 Re s^H A^H Qe B u
    + u^H (B^H Qe B + R) u``; returns ``(K, X)`` of ``u = -K s`` (``X`` the DARE solution).
    """
    R = np.atleast_2d(R)
    Qs = A.conj().T @ Qe @ A
    S = A.conj().T @ Qe @ B
    Rs = B.conj().T @ Qe @ B + R
    Qs = 0.5 * (Qs + Qs.conj().T)
    Rs = 0.5 * (Rs + Rs.conj().T)
    X = scipy.linalg.solve_discrete_are(A, B, Qs, Rs, s=S)
    K = np.linalg.solve(Rs + B.conj().T @ X @ B, B.conj().T @ X @ A + S.conj().T)
    return K, X


def max_energy_growth(A, Q, Z_in, n_steps: int, A_first=None) -> tuple[float, int]:
    """Largest energy growth ``max_j max_s0 E(s_j) / E(s_0)`` over ``j = 1 .. n_steps``.

    ``s0`` ranges over the columns' span of ``Z_in`` (e.g. the admissible starts with zero
    wall value); ``E(s) = s^H Q s``; the first step uses ``A_first`` (the start-up map)
    if given.  Returns ``(G_max, j_at_max)``.
    """
    Q0 = Z_in.conj().T @ Q @ Z_in
    Q0 = 0.5 * (Q0 + Q0.conj().T)
    F0 = scipy.linalg.cholesky(Q0)
    F0inv = np.linalg.inv(F0)
    Phi = (A if A_first is None else A_first) @ Z_in
    best, at = 0.0, 0
    for j in range(1, n_steps + 1):
        if j > 1:
            Phi = A @ Phi
        M = Phi.conj().T @ Q @ Phi
        g = float(np.max(scipy.linalg.eigvalsh(F0inv.conj().T @ M @ F0inv)))
        if g > best:
            best, at = g, j
    return best, at


# ----------------------------------------------------------------------------- controllers
class _ChannelBase(Controller):
    """Shared: models, actuator/sensor maps, per-member memory."""

    def __init__(self, params: ChannelParams, control_interval: int, a_max: float, n_act: int, n_obs: int,
                 gamma: float = 1.0, e_ref: float = 1.0, modes=None):
        if params.ndim != 2:
            raise ValueError("the channel LQR/LQG is for the 2D channel")
        if not gamma > 0:
            raise ValueError(f"gamma must be positive, got {gamma!r}")
        self.params = params
        self.a_max = float(a_max)
        self.n_act, self.n_obs = int(n_act), int(n_obs)
        self.gamma, self.e_ref = float(gamma), float(e_ref)
        nmax = min(params.nx, self.n_act, self.n_obs) // 2 - 1
        self.modes = tuple(range(1, nmax + 1)) if modes is None else tuple(int(k) for k in modes)
        if any(k < 1 or k > nmax for k in self.modes):
            raise ValueError(f"modes must lie in 1..{nmax}, got {self.modes}")
        self.models = channel_discrete_model(params, control_interval, self.modes)
        self.walls = tuple(i for i in range(2) if params.wall_mask[i] > 0)
        both = params.walls == "both"
        self.action_shape = ((2,) if both else ()) + (self.n_act,)
        self.obs_shape = (2, self.n_obs)
        self.K = {}
        for k, md in self.models.items():
            R = self.gamma * md.Rw / self.a_max**2 * np.eye(md.B.shape[1])
            self.K[k], _ = lqr_gain_end(md.A, md.B, md.Q / self.e_ref, R)
        self._batch = None

    @classmethod
    def _env_args(cls, env):
        u = getattr(env, "unwrapped", env)
        cfg = u.config
        return u, cfg

    # ---------------------------------------------------------------- maps
    def wall_coefficients(self, action) -> np.ndarray:
        """Applied wall coefficients ``(B, n_walls_actuated, modes)`` of a float32 action batch,
        as the env computes them (clip, a_max, rfft of the point values, mean removed)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0) * self.a_max
        if a.ndim == 2:  # one wall
            a = a[:, None]
        c = scipy.fft.rfft(a, axis=-1, norm="forward")
        return c[..., list(self.modes)]

    def action_from_coefficients(self, u) -> np.ndarray:
        """Point values / a_max of wall coefficients ``u`` (B, n_walls_actuated, modes)."""
        B = u.shape[0]
        c = np.zeros((B, u.shape[1], self.n_act // 2 + 1), dtype=complex)
        c[..., list(self.modes)] = u
        vals = scipy.fft.irfft(c, n=self.n_act, axis=-1, norm="forward") / self.a_max
        if self.params.walls != "both":
            vals = vals[:, 0]
        return vals

    def sensor_coefficients(self, obs) -> np.ndarray:
        """Wall-shear coefficients ``(B, 2, modes)`` of an observation batch."""
        c = scipy.fft.rfft(np.asarray(obs, dtype=np.float64)[:, :2], axis=-1, norm="forward")
        return c[..., list(self.modes)]

    def reset(self, seed=None):
        self._batch = None


class ChannelLQR(_ChannelBase):
    """Full-state LQR of the channel's discrete model (for model checks; not an env agent).

    :meth:`control` maps states ``{k: (B, n_states)}`` to wall coefficients ``{k: (B, q)}``.
    """

    def control(self, states: dict) -> dict:
        return {k: -(s @ self.K[k].T) for k, s in states.items()}

    def closed_loop(self, k) -> np.ndarray:
        md = self.models[k]
        return md.A - md.B @ self.K[k]

    @classmethod
    def from_env(cls, env, gamma=1.0, **kw):
        u, cfg = cls._env_args(env)
        e_ref = kw.pop("e_ref", E_REF_PER_A2 * cfg.init_amplitude**2)
        return cls(cfg.params, cfg.control_interval, cfg.a_max, cfg.n_act, cfg.n_obs, gamma=gamma, e_ref=e_ref, **kw)


class ChannelLQG(_ChannelBase):
    """LQG compensator: Kalman filter on the wall-shear readings + :class:`ChannelLQR` gains.

    Parameters (besides the plant's and the env's actuator/sensor layout)
    ----------
    gamma : float
        Control weight (the env's ``control_penalty`` for its own reward weighting).
    e_ref : float
        Energy scale of the state cost.
    q_init, beta : float
        Process noise ``q_init * Q_E / e_ref + beta B B^H`` (Q_E the energy weight).
    sigma : float
        Sensor noise standard deviation of a wall-shear coefficient.
    """

    def __init__(self, params, control_interval, a_max, n_act, n_obs, gamma=1.0, e_ref=1.0, modes=None,
                 q_init=1e-9, beta=0.0, sigma=1e-6, reg=1e-14, prior_amplitude=None, n_prior=256, n_tv=100):
        super().__init__(params, control_interval, a_max, n_act, n_obs, gamma=gamma, e_ref=e_ref, modes=modes)
        self.q_init, self.beta, self.sigma = float(q_init), float(beta), float(sigma)
        self.prior_amplitude = None if prior_amplitude is None else float(prior_amplitude)
        P0 = self._prior_covariance(n_prior) if self.prior_amplitude is not None else None
        self.L, self.L_tv = {}, {}
        for k, md in self.models.items():
            A, B, C = md.A, md.B, md.C
            # noise only on the flow coordinates y of the newest level: the wall values g
            # are the known inputs, the older level follows from the dynamics
            phys = np.zeros(A.shape[0])
            phys[:md.Z.shape[1]] = 1.0
            Pi = np.diag(phys)
            Wn = (self.q_init * self.e_ref + reg) * Pi + self.beta * (B @ B.conj().T)
            Wn = 0.5 * (Wn + Wn.conj().T)
            V = self.sigma**2 * np.eye(C.shape[0])
            Pf = scipy.linalg.solve_discrete_are(A.conj().T, C.conj().T, Wn, V)
            self.L[k] = np.linalg.solve(C @ Pf @ C.conj().T + V, C @ Pf).conj().T
            if P0 is not None:  # time-varying gains from the start's prior covariance
                Pm, gains = P0[k] + reg * Pi, []
                I = np.eye(A.shape[0])
                for j in range(int(n_tv)):
                    Lj = np.linalg.solve(C @ Pm @ C.conj().T + V, C @ Pm).conj().T
                    gains.append(Lj)
                    ImLC = I - Lj @ C
                    Pp = ImLC @ Pm @ ImLC.conj().T + Lj @ V @ Lj.conj().T  # Joseph form
                    Aj = md.A_start if j == 0 else A
                    Pm = Aj @ Pp @ Aj.conj().T + Wn
                    Pm = 0.5 * (Pm + Pm.conj().T)
                self.L_tv[k] = np.stack(gains)
        self.saturated = None

    def _prior_covariance(self, n_prior):
        """Covariance per mode of the env's documented random start
        (:meth:`ChannelPlant.random_perturbation` of rms v ``prior_amplitude``), from
        ``n_prior`` draws of a fixed generator."""
        pl = ChannelPlant(self.params, batch=int(n_prior), linear=True)
        V, _ = pl.random_perturbation(np.random.default_rng(12345), self.prior_amplitude)
        out = {}
        for k, md in self.models.items():
            S = np.stack([md.from_nodal([V[b, k]], [np.zeros(len(self.walls))]) for b in range(V.shape[0])])
            out[k] = S.T @ S.conj() / S.shape[0]
        return out

    @classmethod
    def from_env(cls, env, gamma=1.0, **kw):
        """Build from a 2D channel env's public parameters (``config``: ``params``,
        ``control_interval``, ``a_max``, ``n_act``, ``n_obs``, ``init_amplitude``)."""
        u, cfg = cls._env_args(env)
        e_ref = kw.pop("e_ref", E_REF_PER_A2 * cfg.init_amplitude**2)
        if cfg.initial_state == "perturbed":
            kw.setdefault("prior_amplitude", cfg.init_amplitude)
        return cls(cfg.params, cfg.control_interval, cfg.a_max, cfg.n_act, cfg.n_obs, gamma=gamma, e_ref=e_ref, **kw)

    def _ensure(self, B, es):
        if self._batch != B:
            self._batch = B
            self.prior = {k: np.zeros((B, md.n_states), dtype=complex) for k, md in self.models.items()}
            self.post = {k: np.zeros((B, md.n_states), dtype=complex) for k, md in self.models.items()}
            self.count = np.zeros(B, dtype=int)
            es = np.ones(B, dtype=bool)
        if es.any():
            for k in self.models:
                self.prior[k][es] = 0.0
            self.count[es] = 0

    def act(self, obs, episode_start):
        obs = np.asarray(obs, dtype=float)
        B = obs.shape[0]
        self._ensure(B, np.asarray(episode_start, dtype=bool))
        yc = self.sensor_coefficients(obs)  # (B, 2, modes)
        u = np.zeros((B, len(self.walls), len(self.modes)), dtype=complex)
        for i, k in enumerate(self.modes):
            md = self.models[k]
            pr = self.prior[k]
            innov = yc[:, :, i] - pr @ md.C.T
            if k in self.L_tv:
                Lb = self.L_tv[k][np.minimum(self.count, len(self.L_tv[k]) - 1)]  # (B, ns, 2)
                post = pr + np.einsum("bsy,by->bs", Lb, innov)
            else:
                post = pr + innov @ self.L[k].T
            self.post[k] = post
            u[:, :, i] = -(post @ self.K[k].T)
        vals = self.action_from_coefficients(u)
        self.saturated = np.abs(vals).reshape(B, -1).max(axis=1) > 1.0
        action = np.clip(vals, -1.0, 1.0).astype(np.float32)
        ua = self.wall_coefficients(action)  # what the env applies
        first = self.count == 0
        for i, k in enumerate(self.modes):
            md = self.models[k]
            nxt = self.post[k] @ md.A.T + ua[:, :, i] @ md.B.T
            if first.any():
                nxt[first] = self.post[k][first] @ md.A_start.T + ua[first, :, i] @ md.B_start.T
            self.prior[k] = nxt
        self.count += 1
        return action
