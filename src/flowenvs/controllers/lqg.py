"""LQG compensator for Rayleigh-Benard convection, designed on the DNS's own discretisation.

Or & Speyer's controller, one wavenumber at a time.  For every horizontal mode that
both the actuator grid and the sensor grid resolve, the plant is the discrete-time
model of :func:`flowenvs.linear.rbc.discrete_model`: the DNS's linear step (same
``nz``, ``dt``, time scheme, sensor heights) composed over one env step of
``control_interval`` solver steps with the wall temperature held, its multistep
history in the state and the scheme's start-up step after every reset.  With a
small-amplitude plant, model and DNS agree to round-off.

The design (regulator, estimator, degree of stability, reduced orders):
:mod:`flowenvs.linear.rbc_design`.

The horizontal-mean mode (k = 0): by default (``mean_mode="zero"``) it is not
actuated, i.e. the action has zero mean (the env's ``zero_mean_action`` removes the
mean anyway); the mean temperature relaxes by diffusion once convection stops.
``mean_mode="lqg"`` (only for an env with ``zero_mean_action=False``) adds a separate
LQG design on the mean profile (uniform wall temperature, theta-energy weight).  It
also suppresses, but Nu converges more slowly (uniform heating moves Nu directly), so
it is not the default.

One call of :meth:`LQGController.predict`: FFT of each sensor plane (band-limited
coefficients of the observation grid) -> per-mode estimator update -> ``u = -K s`` ->
wall temperature coefficients -> values at the ``n_act`` actuator points (the inverse
transform) / theta_max -> into [-1, 1].  Saturation: the rolls demand more than
theta_max at first (the default 2D and 3D runs saturate for about the first 0.05
diffusion times).  The demand is clipped pointwise (``saturation="clip"``, default) or
the whole pattern scaled into the box (``"scale"``); either way the estimator is fed
the wall temperature the env will apply (the coefficients of the clipped float32
action, mean removed as the env does), so it stays consistent with the plant
(observer-based anti-windup).  ``saturated`` records which members hit the bound.

The estimator memory is kept per batch member and restarted (prior mean zero, the
start-up model of the first interval) where ``episode_start`` is true.
"""

from __future__ import annotations

import numpy as np

from ..core.imex import apply_blocks
from ..linear._checks import MIN_NZ_MODEL
from ..linear.rbc_design import (  # noqa: F401  (the design's names, importable from here since 0.1)
    REDUCTIONS,
    ModeDesign,
    cached_design,
    closed_loop_matrix,
    design_mode,
    dlqr_gain,
    kalman_gain,
    reduce_model,
)
from .base import Controller, horizontal_grid, resolved_modes

__all__ = ["LQGController", "ScheduledLQG", "ModeDesign", "design_mode", "cached_design", "dlqr_gain", "kalman_gain",
           "reduce_model", "closed_loop_matrix"]


def __getattr__(name):  # the scheduler imports this module: serve its names lazily
    if name in ("ScheduledLQG", "unit_map", "_unit_map"):
        from . import scheduled_lqg

        return getattr(scheduled_lqg, name.lstrip("_"))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Group:
    """Modes sharing a state dimension, their stacked matrices and estimator memory."""

    def __init__(self, modes, designs):
        self.modes = np.asarray(modes, dtype=int)  # flat plant-mode indices
        self.designs = designs
        stack = lambda f: np.ascontiguousarray(np.stack([f(d) for d in designs]))  # noqa: E731
        self.A = stack(lambda d: d.model.A)
        self.q = q = designs[0].model.B.shape[1]  # inputs per mode: 1, or 2 (both walls)
        self.B = stack(lambda d: d.model.B[:, 0])[..., None] if q == 1 else stack(lambda d: d.model.B)
        self.C = stack(lambda d: d.model.C)
        self.K = stack(lambda d: d.K)
        self.L = stack(lambda d: d.L)
        n_start = len(designs[0].model.A_start)
        self.A_start = [stack(lambda d, i=i: d.model.A_start[i]) for i in range(n_start)]
        if q == 1:
            self.B_start = [stack(lambda d, i=i: d.model.B_start[i][:, 0])[..., None] for i in range(n_start)]
        else:
            self.B_start = [stack(lambda d, i=i: d.model.B_start[i]) for i in range(n_start)]
        self.ns = self.A.shape[-1]
        self.prior = None  # (batch, modes, ns) complex: a-priori estimates
        self.count = None  # env steps since the member's reset

    def reset(self, batch, members=None):
        if self.prior is None or self.prior.shape[0] != batch:
            self.prior = np.zeros((batch, len(self.modes), self.ns), dtype=complex)
            self.count = np.zeros(batch, dtype=int)
        elif members is not None:
            self.prior[members] = 0.0
            self.count[members] = 0

    def update(self, y):
        """Measurement update with sensor coefficients ``y`` (batch, modes, planes);
        returns the wall coefficients ``-K s`` (batch, modes), or (batch, modes, 2) for two
        actuated walls, and keeps ``s``."""
        s = self.prior
        innov = y - apply_blocks(self.C, s)
        self.post = s + apply_blocks(self.L, innov)
        u = -apply_blocks(self.K, self.post)
        return u[..., 0] if self.q == 1 else u

    def predict(self, u_applied):
        """Time update with the applied wall coefficients (batch, modes) (or (batch, modes, 2))."""
        u = u_applied[..., None] if self.q == 1 else u_applied
        new = apply_blocks(self.A, self.post) + apply_blocks(self.B, u)
        for i in range(len(self.A_start)):
            sel = self.count == i
            if sel.any():
                new[sel] = (apply_blocks(self.A_start[i], self.post[sel]) + apply_blocks(self.B_start[i], u[sel]))
        self.prior = new
        self.count = self.count + 1


class LQGController(Controller):
    """Per-wavenumber discrete-time LQG of the RBC suppression envs.

    See the module docstring for the design.  Build it with :meth:`from_env`; the
    constructor takes the env's parameters explicitly.

    Parameters
    ----------
    params : flowenvs.physics.rbc.RBCParams
        The plant's parameters (grid, ``dt``, scheme, sensor heights, Ra, Pr).
    control_interval : int
        Solver steps per env step.
    theta_max : float
        Wall temperature of an action of 1.
    n_act, n_obs : int
        Actuator and sensor points per direction.
    zero_mean_action : bool
        Whether the env removes the mean of the wall temperature.
    gamma, beta : float
        Control weight of the LQR and process-noise weight of the Kalman filter.
    Ra_design, Pr_design : float, optional
        Design point (default the plant's Ra, Pr).
    weight : "theta" or "outputs"
        LQR state weight (theta energy of the mode, or its squared sensor outputs).
    mean_mode : "zero" or "lqg"
        The horizontal-mean mode: not actuated (zero mean action, the default) or a
        separate LQG design on the mean temperature profile (needs an env that applies
        the mean, ``zero_mean_action=False``).
    reg : float
        Process-noise regularisation of the Kalman filter.
    decay_rate : float
        Prescribed degree of stability of both Riccati designs, in 1 / diffusion time
        (see :func:`design_mode`); default 20.
    model_nz : int, optional
        Chebyshev points of the design model (default: the plant's ``nz``).  A smaller
        value gives the reduced-order compensator of Appendix B counted in Chebyshev
        modes: the model is the same discretisation on a coarser wall-normal grid (so
        ``2 model_nz`` nodal values of w and theta, fewer states per |k|), and the
        compensator designed on it runs against the full DNS.
    order : int, optional
        Reduced-order compensator: the number of real states per |k| of the design model
        (default None: the full DNS-exact model); see :func:`reduce_model`.  The unstable
        modes are always kept.
    reduction : "modal" or "balanced"
        The reduction of ``order`` (modal truncation by the score of Appendix B eq. 19, or
        balanced truncation of the stable part).
    saturation : "clip" or "scale"
        How a demand beyond theta_max is brought into the action box: pointwise clipping
        (default) or scaling the whole wall pattern down (same shape).  Either way the
        estimator is fed the wall temperature actually applied.
    design_walls : "plant" or "isothermal"
        With finite walls in ``params`` (``RBCParams.wall_lower`` / ``wall_upper``): design
        for them ("plant", default: the report's C3 compensator) or for isothermal walls
        ("isothermal": C1).  No effect on an isothermal plant.
    actuator_lag : float, optional
        Actuator time constant ``tau_d = 1 / omega_d`` (diffusion times) the design model
        includes (:func:`flowenvs.linear.rbc.discrete_model`); default None (no lag).  The
        estimator is then fed the command, the lag being part of its model.
    walls : "lower" or ("lower", "upper")
        Actuated walls.  Both (double-plane actuation, the env's ``actuation="both"``): the
        design has two inputs per mode and the action is ``(2, [n_act,] n_act)``, rows lower
        and upper wall.

    Attributes
    ----------
    modes : ndarray of int
        Flat plant-mode indices controlled (the mean mode 0 included if designed).
    designs : dict
        ``|k|^2 (rounded) -> ModeDesign``.
    saturated : ndarray of bool
        Per batch member, whether the last action hit the bound (before clipping).
    demand : ndarray of float
        Per batch member, the largest |wall temperature| the last action demanded, over
        theta_max, before clipping or scaling (``saturated`` is ``demand > 1``).
    """

    def __init__(
        self, params, control_interval, theta_max, n_act, n_obs, zero_mean_action=False, *,
        gamma=0.1, beta=1e3, Ra_design=None, Pr_design=None, weight="theta", mean_mode="zero", reg=1e-6,
        decay_rate=20.0, saturation="clip", order=None, reduction="modal", model_nz=None,
        design_walls="plant", actuator_lag=None, walls="lower",
    ):
        if not theta_max > 0:
            raise ValueError(f"theta_max must be positive, got {theta_max!r}")
        if mean_mode not in ("lqg", "zero"):
            raise ValueError(f"mean_mode must be 'zero' or 'lqg', got {mean_mode!r}")
        if mean_mode == "lqg" and zero_mean_action:
            raise ValueError("mean_mode='lqg' needs an env without zero_mean_action (the mean is not actuated)")
        if order is not None and (isinstance(order, bool) or int(order) != order or order < 1):
            raise ValueError(f"order must be None or a positive integer, got {order!r}")
        if reduction not in REDUCTIONS:
            raise ValueError(f"reduction must be one of {REDUCTIONS}, got {reduction!r}")
        if model_nz is not None and (isinstance(model_nz, bool) or int(model_nz) != model_nz or model_nz < MIN_NZ_MODEL):
            raise ValueError(f"model_nz must be None or an integer >= {MIN_NZ_MODEL}, got {model_nz!r}")
        self.model_nz = int(params.nz if model_nz is None else model_nz)
        self.order = None if order is None else int(order)
        self.reduction = reduction
        if saturation not in ("clip", "scale"):
            raise ValueError(f"saturation must be 'clip' or 'scale', got {saturation!r}")
        self.params = p = params
        if design_walls not in ("plant", "isothermal"):
            raise ValueError(f"design_walls must be 'plant' or 'isothermal', got {design_walls!r}")
        self.design_walls = design_walls
        self.actuator_lag = None if actuator_lag is None else float(actuator_lag)
        if self.actuator_lag is not None and not (np.isfinite(self.actuator_lag) and self.actuator_lag > 0):
            raise ValueError(f"actuator_lag must be None or positive, got {actuator_lag!r}")
        use = design_walls == "plant"
        wl = getattr(p, "wall_lower", None) if use else None
        wu = getattr(p, "wall_upper", None) if use else None
        self.control_interval = int(control_interval)
        self.theta_max = float(theta_max)
        self.zero_mean_action = bool(zero_mean_action)
        self.mean_mode = mean_mode
        self.saturation = saturation
        self.gamma, self.beta, self.decay_rate = float(gamma), float(beta), float(decay_rate)
        self.Ra_design = float(p.Ra if Ra_design is None else Ra_design)
        self.Pr_design = float(p.Pr if Pr_design is None else Pr_design)
        self.weight = weight
        d = p.ndim
        self.fourier = horizontal_grid(p)
        self.walls = walls = (walls,) if isinstance(walls, str) else tuple(walls)
        if walls not in (("lower",), ("lower", "upper")):
            raise ValueError(f"walls must be 'lower' or ('lower', 'upper'), got {walls!r}")
        self.n_planes = len(walls)
        self.n_act, self.n_obs = int(n_act), int(n_obs)
        self._line = (self.n_act,) * (d - 1)  # the actuator points of one wall
        self.action_shape = ((2,) if self.n_planes == 2 else ()) + self._line
        self.obs_shape = (len(p.sensor_heights),) + (self.n_obs,) * (d - 1)
        self._spatial = tuple(range(1, d)) if self.n_planes == 1 else tuple(range(2, d + 1))
        f = self.fourier
        resolved = resolved_modes(f, self._line, (self.n_obs,) * (d - 1))
        resolved = resolved.reshape(-1)
        resolved[0] = mean_mode == "lqg"
        self.modes = np.flatnonzero(resolved)
        k2 = f.K2.reshape(-1)
        self.designs: dict = {}
        groups: dict = {}
        for mi in self.modes:
            key = round(float(k2[mi]), 9)
            if key not in self.designs:
                self.designs[key] = cached_design(
                    self.Ra_design, self.Pr_design, float(np.sqrt(k2[mi])), self.model_nz, p.dt, p.scheme,
                    self.control_interval, tuple(p.sensor_heights), float(gamma), float(beta), weight,
                    float(reg), float(decay_rate), self.order, reduction,
                    wall_lower=wl, wall_upper=wu, actuator_lag=self.actuator_lag, walls=walls,
                )
            ds = self.designs[key]
            groups.setdefault(ds.model.n_states, []).append((mi, ds))
        self._groups = [_Group([m for m, _ in g], [ds for _, ds in g]) for g in groups.values()]
        self._batch = None
        self.saturated = np.zeros(0, dtype=bool)
        self.demand = np.zeros(0)

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_env(cls, env, gamma=0.1, beta=1e3, Ra_design=None, **kw):
        """Build from an RBC suppression env (single or vector, wrapped or not) and its
        public parameters: ``params`` (the plant's RBCParams) and ``config``
        (``control_interval``, ``theta_max``, ``n_act``, ``n_obs``, ``zero_mean_action``,
        ``actuation``: both walls give the double-plane design).  Other keyword arguments
        as the constructor."""
        u = getattr(env, "unwrapped", env)
        cfg = u.config
        kw.setdefault("walls", tuple(getattr(cfg, "actuated_walls", ("lower",))))
        return cls(
            u.params, cfg.control_interval, cfg.theta_max, cfg.n_act, cfg.n_obs,
            getattr(cfg, "zero_mean_action", False), gamma=gamma, beta=beta, Ra_design=Ra_design, **kw,
        )

    # ---------------------------------------------------------------- running
    def reset(self, seed=None):
        """Forget the estimator memory of every member (the next call starts afresh)."""
        self._batch = None

    def _ensure(self, B, episode_start):
        if self._batch != B:
            self._batch = B
            for g in self._groups:
                g.prior = None
                g.reset(B)
            episode_start = np.ones(B, dtype=bool)
        if episode_start.any():
            for g in self._groups:
                g.reset(B, episode_start)

    def act(self, obs, episode_start):
        obs = np.asarray(obs, dtype=float)
        B = obs.shape[0]
        self._ensure(B, np.asarray(episode_start, dtype=bool))
        f = self.fourier
        yhat = f.from_values(obs).reshape(B, obs.shape[1], -1)  # (B, planes, modes)
        if self.n_planes == 2:
            return self._act_both(yhat)
        uhat = np.zeros((B, f.K2.size), dtype=complex)
        for g in self._groups:
            y = np.moveaxis(yhat[:, :, g.modes], 1, 2)  # (B, modes, planes)
            uhat[:, g.modes] = g.update(y)
        vals = f.values(uhat.reshape((B,) + f.mode_shape), size=self.action_shape) / self.theta_max
        self.demand = peak = np.abs(vals).reshape(B, -1).max(axis=1)
        self.saturated = peak > 1.0
        if self.saturation == "scale":  # same shape, scaled into the box
            vals = vals * (1.0 / np.maximum(peak, 1.0)).reshape((B,) + (1,) * len(self.action_shape))
        action = np.clip(vals, -1.0, 1.0).astype(np.float32)
        # the wall temperature the env will apply (clipped, float32, mean removed)
        applied = action.astype(np.float64) * self.theta_max
        if self.zero_mean_action:
            applied = applied - applied.mean(axis=self._spatial, keepdims=True)
        ua = f.from_values(applied).reshape(B, -1)
        for g in self._groups:
            g.predict(ua[:, g.modes])
        return action

    def _act_both(self, yhat):
        """:meth:`act` for two actuated walls: the action ``(B, 2, *line)`` (lower, upper)."""
        f = self.fourier
        B = yhat.shape[0]
        uhat = np.zeros((B, 2, f.K2.size), dtype=complex)
        for g in self._groups:
            y = np.moveaxis(yhat[:, :, g.modes], 1, 2)  # (B, modes, planes)
            uhat[:, :, g.modes] = np.moveaxis(g.update(y), -1, 1)
        vals = f.values(uhat.reshape((B, 2) + f.mode_shape), size=self._line) / self.theta_max
        self.demand = peak = np.abs(vals).reshape(B, -1).max(axis=1)
        self.saturated = peak > 1.0
        if self.saturation == "scale":
            vals = vals * (1.0 / np.maximum(peak, 1.0)).reshape((B,) + (1,) * len(self.action_shape))
        action = np.clip(vals, -1.0, 1.0).astype(np.float32)
        applied = action.astype(np.float64) * self.theta_max
        if self.zero_mean_action:
            applied = applied - applied.mean(axis=self._spatial, keepdims=True)
        ua = f.from_values(applied).reshape(B, 2, -1)
        for g in self._groups:
            g.predict(np.moveaxis(ua[:, :, g.modes], 1, 2))
        return action

    # ---------------------------------------------------------------- memory
    def mode_groups(self) -> list:
        """``[(modes, n_states), ...]``: the flat plant-mode indices of each group of modes
        that share a state size (designs with equal groups can hand over their memory)."""
        return [(tuple(int(m) for m in g.modes), int(g.ns)) for g in self._groups]

    def estimator_memory(self) -> dict | None:
        """The estimator memory of every member (``None`` before the first call): the
        batch size and, per group of modes, the a-priori estimates ``prior`` (batch,
        modes, states), the latest a-posteriori ones ``post`` and ``count``, the env steps
        since each member's reset.  Copies; see :meth:`load_estimator_memory`."""
        if self._batch is None:
            return None
        groups = [dict(modes=g.modes.copy(), prior=g.prior.copy(), count=g.count.copy(),
                       post=None if getattr(g, "post", None) is None else g.post.copy()) for g in self._groups]
        return dict(batch=self._batch, groups=groups)

    def load_estimator_memory(self, memory: dict | None, transform=None, restart: bool = False) -> None:
        """Continue from another design's :meth:`estimator_memory` (same modes and state
        sizes).  ``transform(group_index, mode_position, design) -> matrix`` maps each
        mode's a-priori estimate (``s -> M s``; None keeps it); ``restart`` makes the next
        time update use the start-up map (count 0)."""
        if memory is None:
            self._batch = None
            return
        if len(memory["groups"]) != len(self._groups):
            raise ValueError("estimator memory of another design (different mode groups)")
        for gi, (g, m) in enumerate(zip(self._groups, memory["groups"])):
            if not np.array_equal(g.modes, m["modes"]) or m["prior"].shape[-1] != g.ns:
                raise ValueError("estimator memory of another design (modes or state sizes differ)")
            prior = m["prior"].copy()
            if transform is not None:
                for i, ds in enumerate(g.designs):
                    M = transform(gi, i, ds)
                    if M is not None:
                        prior[:, i] = prior[:, i] @ np.asarray(M).T
            g.prior = prior
            g.count = np.zeros_like(m["count"]) if restart else m["count"].copy()
            g.post = None if m["post"] is None else m["post"].copy()
        self._batch = int(memory["batch"])

    # ---------------------------------------------------------------- diagnostics
    def estimate(self) -> dict:
        """Latest a-posteriori state estimates, ``flat mode index -> (batch, n_states)``."""
        out = {}
        for g in self._groups:
            post = getattr(g, "post", None)
            if post is None:
                continue
            for i, m in enumerate(g.modes):
                out[int(m)] = post[:, i]
        return out
