"""Gain-scheduled LQG for convection: a table of :class:`~flowenvs.controllers.lqg.LQGController`
designs over the announced Rayleigh number (the report's gain schedule)."""

from __future__ import annotations

import numpy as np

from ..core.chebyshev import ChebyshevGrid
from ..linear.rbc_design import ModeDesign
from ..physics.rbc_operators import is_dynamic, wall_layout
from .base import Controller
from .lqg import LQGController

__all__ = ["ScheduledLQG", "unit_map"]


def unit_map(design: ModeDesign, r: float) -> np.ndarray:
    """Map of a mode's (possibly reduced) state when the temperature unit changes from
    Delta T to r Delta T, as the plant's :meth:`~flowenvs.physics.rbc.RBCPlant.set_rayleigh`
    does it: theta / r at every history level (fluid and the nodes of dynamic walls), w and
    the held wall values unchanged, the wall value(s) the plant imposes at its input nodes
    kept (an isothermal wall's theta node, a dynamic wall's outer node; a quasi-steady wall's
    Robin row is imposed by the next step, so its nodes are scaled too).

    Isothermal walls: the block ``Z^T D Z`` per level (``D`` = 1/r on theta).  Finite walls
    (the design's model has ``wall_lower`` / ``wall_upper``): the newest level is
    ``y = Z^T (x - F g)``, so the change also couples the held value ``g`` into it:
    ``y' = Z^T P Z y + Z^T (P F + P_g - F) g``, with ``x' = P x + P_g g`` the plant's map
    (``P = D`` with the imposed rows zeroed, ``P_g`` the unit at them); the older levels
    (no lift) take ``Z^T D Z``.  The mean mode's shift of the conduction profile is not
    part of it (it is affine; the default designs leave the mean mode out).
    """
    m = design.model
    Z = m.Z
    h, mh = m.history, Z.shape[1]
    q = m.F.shape[1]
    finite = m.wall_lower is not None or m.wall_upper is not None
    if not finite:
        n = Z.shape[0] // 2
        D = np.ones(2 * n)
        D[n:] = 1.0 / r
        blk = Z.T @ (D[:, None] * Z)
        ns = h * mh + (m.B.shape[0] - h * mh if design.projection is None else q)
        M = np.eye(ns)
        for lev in range(h):
            M[lev * mh:(lev + 1) * mh, lev * mh:(lev + 1) * mh] = blk
    else:
        lay = wall_layout(ChebyshevGrid(m.nz, 0.0, 1.0), m.wall_lower, m.wall_upper)
        n, N = m.nz, Z.shape[0]
        D = np.ones(N)
        D[n:] = 1.0 / r  # fluid theta and the nodes of dynamic walls
        P = np.diag(D)
        Pg = np.zeros((N, q))
        for i, w in enumerate(m.walls):
            side = 0 if w == "lower" else 1
            spec = m.wall_lower if side == 0 else m.wall_upper
            if spec is None or is_dynamic(spec):  # the plant re-imposes the held value there
                row = lay.input_rows[side]
                P[row] = 0.0
                Pg[row, i] = 1.0
        ns = h * mh + q
        M = np.eye(ns)
        M[:mh, :mh] = Z.T @ P @ Z
        M[:mh, h * mh:] = Z.T @ (P @ m.F + Pg - m.F)
        blk = Z.T @ (D[:, None] * Z)
        for lev in range(1, h):
            M[lev * mh:(lev + 1) * mh, lev * mh:(lev + 1) * mh] = blk
    if design.projection is not None:
        T, W = design.projection
        M = W @ M @ T
    return M


def _checked_ra(Ra) -> float:
    Ra = float(Ra)
    if not (np.isfinite(Ra) and Ra > 0):
        raise ValueError(f"Ra must be positive and finite, got {Ra!r}")
    return Ra


def _nearest(table: np.ndarray, Ra: float) -> int:
    """Index of the entry of ``table`` nearest ``Ra`` in log Ra (the schedules' switch)."""
    return int(np.argmin(np.abs(np.log(table) - np.log(Ra))))


class ScheduledLQG(Controller):
    """Gain-scheduled LQG: a table of :class:`LQGController` designs over Ra.

    The scheduling variable is the Rayleigh number, an *announced* parameter: the env
    publishes it (``info["Ra"]``, and the schedule ``ra_schedule`` is part of its public
    config), and whoever runs the agent passes it on with :meth:`set_rayleigh`, exactly as
    an agent would read it.  The controller never looks at the plant.

    :meth:`set_rayleigh` picks the design of nearest ``log Ra`` and switches the gains
    ``K, L`` and the estimator model, keeping the estimator memory.  With ``rescale``
    (default) the estimate is converted to the new temperature unit (theta / r with
    r = Ra_new / Ra_old: the plant's Ra step is a step of Delta T, so the temperature
    perturbation in the new units is the old one over r); with ``restart`` (default) the
    estimator's next time update uses the start-up map (the plant restarts its multistep
    history at a Ra step).  All designs must share the controlled modes and state sizes
    (full-order designs always do).

    Parameters
    ----------
    controllers : sequence of LQGController
        One per design Rayleigh number (``Ra_design``), same env.
    Ra : float, optional
        The Rayleigh number now (default the first design's plant Ra).
    """

    def __init__(self, controllers, Ra=None):
        ctls = sorted(controllers, key=lambda c: c.Ra_design)
        if not ctls:
            raise ValueError("ScheduledLQG needs at least one LQGController")
        ref = ctls[0]
        for c in ctls[1:]:
            same = (
                c.obs_shape == ref.obs_shape and c.action_shape == ref.action_shape
                and np.array_equal(c.modes, ref.modes)
                and c.mode_groups() == ref.mode_groups()
            )
            if not same:
                raise ValueError("all scheduled designs must share the env, modes and state sizes")
        if len({c.Ra_design for c in ctls}) != len(ctls):
            raise ValueError("design Rayleigh numbers must be distinct")
        self.controllers = ctls
        self.Ra_table = np.array([c.Ra_design for c in ctls])
        self.obs_shape, self.action_shape = ref.obs_shape, ref.action_shape
        self.Ra = float(ref.params.Ra if Ra is None else Ra)
        self.active = ctls[self._pick(self.Ra)]

    @classmethod
    def from_env(cls, env, Ra_table, **kw):
        """One :meth:`LQGController.from_env` per design Ra in ``Ra_table`` (other keyword
        arguments are passed on); the current Ra is the env's configured one."""
        u = getattr(env, "unwrapped", env)
        return cls([LQGController.from_env(env, Ra_design=float(R), **kw) for R in Ra_table], Ra=u.config.Ra)

    def _pick(self, Ra) -> int:
        return _nearest(self.Ra_table, Ra)

    @property
    def Ra_design(self) -> float:
        """Design Rayleigh number of the active gains."""
        return self.active.Ra_design

    @property
    def saturated(self):
        return self.active.saturated

    @property
    def demand(self):
        """The active design's :attr:`LQGController.demand` (peak demand over the bound)."""
        return self.active.demand

    def set_rayleigh(self, Ra, *, rescale=True, restart=True) -> None:
        """Announce the plant's Rayleigh number ``Ra`` (after a step); switches the gains.
        A call with the current Ra does nothing."""
        Ra = _checked_ra(Ra)
        if Ra == self.Ra:
            return
        old, new = self.active, self.controllers[self._pick(Ra)]
        r = Ra / self.Ra
        memory = old.estimator_memory()
        if memory is not None:
            transform = (lambda gi, i, design: unit_map(design, r)) if rescale else None
            new.load_estimator_memory(memory, transform=transform, restart=restart)
        self.active, self.Ra = new, Ra

    def reset(self, seed=None):
        for c in self.controllers:
            c.reset()

    def act(self, obs, episode_start):
        return self.active.act(obs, episode_start)


class ScheduledLaw:
    """A table of memoryless agents over Ra, switched as :class:`ScheduledLQG` switches its
    designs: :meth:`set_rayleigh` (the env's announced ``info["Ra"]``) picks the agent of
    nearest ``log Ra``.

    For static laws (:class:`~flowenvs.controllers.ProportionalController`, the local law of
    ``ProportionalController.local_design(env, Ra_design=...)``, or trained shared policies
    without history, one per Ra of a curriculum), whose action depends on the observation
    alone: nothing is carried over at a switch, and the temperature unit of a Ra step needs
    no conversion (each law reads the observation in the units the env gives).  Agents with
    memory (an estimator, a history of readings) are refused; use :class:`ScheduledLQG` for
    LQG designs.  A table of one agent runs that agent unchanged (with ``remove_mean`` if
    asked).

    Parameters
    ----------
    table : mapping of Ra to agent
        The agents, each with the SB3 ``predict`` signature, for one env.
    Ra : float
        The Rayleigh number now.
    remove_mean : bool
        Subtract each sensor plane's horizontal mean from the readings before the agent sees
        them, so that only their fluctuations are fed back.  The env removes the mean of the
        applied wall temperature anyway, so this changes the action only where it saturates:
        the large uniform reading of the conduction transient after a step of Ra
        (``ra_schedule``) otherwise drives every actuator point into the bound at once, and
        what is left after the env's mean removal is nothing.  Default False.
    """

    def __init__(self, table, Ra, remove_mean: bool = False):
        if not table:
            raise ValueError("ScheduledLaw needs at least one agent")
        items = sorted((float(r), a) for r, a in dict(table).items())
        if any(not (np.isfinite(r) and r > 0) for r, _ in items):
            raise ValueError(f"ScheduledLaw: the Ra of the table must be positive, got {[r for r, _ in items]}")
        for r, a in items:
            if callable(getattr(a, "estimator_memory", None)):
                raise ValueError(f"ScheduledLaw: the agent at Ra {r:g} keeps an estimator (use ScheduledLQG)")
            if getattr(getattr(a, "view", None), "history", 1) > 1:
                raise ValueError(f"ScheduledLaw: the agent at Ra {r:g} keeps a history of readings")
        self.Ra_table = np.array([r for r, _ in items])
        self.agents = [a for _, a in items]
        self.remove_mean = bool(remove_mean)
        self.Ra = None
        self.set_rayleigh(Ra)

    def set_rayleigh(self, Ra) -> None:
        """Announce the plant's Rayleigh number ``Ra``; switches to the agent of nearest log Ra."""
        self.Ra = _checked_ra(Ra)
        self.active = self.agents[_nearest(self.Ra_table, self.Ra)]

    def reset(self, seed=None) -> None:
        for a in self.agents:
            a.reset()

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """The active agent's ``predict`` (on the readings less their plane means with
        ``remove_mean``; the observation is ``(planes, points...)`` or a batch of them)."""
        if self.remove_mean:
            obs = np.asarray(observation)
            lead = obs.ndim - len(self.active.obs_shape)  # 0: one observation, 1: a batch
            observation = obs - obs.mean(axis=tuple(range(lead + 1, obs.ndim)), keepdims=True)
        return self.active.predict(observation, state=state, episode_start=episode_start, deterministic=deterministic)

    def __repr__(self) -> str:
        extra = ", remove_mean=True" if self.remove_mean else ""
        return f"ScheduledLaw(Ra={self.Ra_table.tolist()}, now {self.Ra:g}{extra})"
