"""Proportional feedback from the sensor planes to the lower-wall temperature.

The law of the report (Appendix A, eq. 2.19), pointwise in the horizontal:

    theta_c(x) = -K theta(x, z_s)

with ``z_s`` one of the env's sensor planes, or with one gain per plane

    theta_c(x) = -(K_1 theta(x, z_1) + K_2 theta(x, z_2) + ...)

the static local law that the shipped shared-policy learners of ``RBCSuppress-v0``
represent (docs/learners.md).  The sensor signal is resampled (band-limited) from the
observation grid onto the actuator points and scaled by the env's ``theta_max`` into the
action box (the env clips it to the bound).
"""

from __future__ import annotations

import numpy as np

from .base import Controller, resample_periodic

__all__ = ["ProportionalController", "gains_text"]


def gains_text(K, digits: int = 2) -> str:
    """A local law's gains as text: ``(K1, K2, ...)``, one per sensor plane, or for a stencil
    ``(planes, w)`` one ``[left ... own ... right]`` per plane."""
    K = np.asarray(K, dtype=float)
    if K.ndim == 2:
        return "(" + ", ".join("[" + " ".join(f"{v:.{digits}f}" for v in row) + "]" for row in K) + ")"
    return "(" + ", ".join(f"{v:.{digits}f}" for v in K.ravel()) + ")"


class ProportionalController(Controller):
    """``theta_c = -gain * theta(z = sensor_heights[plane])``, or with ``gains`` (one per
    plane) ``theta_c = -sum_i gains[i] * theta(z = sensor_heights[i])``.

    Parameters
    ----------
    gain : float
        Feedback gain K (dimensionless) of the one plane ``plane``.
    plane : int
        Index of the sensor plane (0, 1, 2 for z = 0.2, 0.5, 0.8 by default).
    obs_shape, action_shape : tuple
        The env's observation ``(planes, n_obs[, n_obs])`` and action shapes.
    theta_max : float
        The env's action scale (theta_c = theta_max * action).
    gains : sequence of float, optional
        One gain per sensor plane (then ``gain`` and ``plane`` are not used; pass
        ``gain=0, plane=0``, or build with ``from_env(env, gains=...)``).  In 2D, with the
        sensor points on the actuator points, a stencil ``(planes, w)`` (odd ``w``) reads the
        neighbouring points too: ``theta_c(x_j) = -sum_i,o gains[i, h + o] theta(x_{j + o}, z_i)``,
        ``h = w // 2`` (a designed one: :meth:`local_design` with ``window``; a learned one:
        ``SharedPolicyAgent.local_gains``).
    """

    def __init__(self, gain: float, plane: int, obs_shape, action_shape, theta_max: float, gains=None):
        if not theta_max > 0:
            raise ValueError(f"theta_max must be positive, got {theta_max!r}")
        self.obs_shape = tuple(obs_shape)
        self.action_shape = tuple(action_shape)
        self.theta_max = float(theta_max)
        if gains is not None:
            g = np.asarray(gains, dtype=float)
            stencil = (g.ndim == 2 and g.shape[0] == self.obs_shape[0] and g.shape[1] % 2 == 1
                       and len(self.obs_shape) == 2 and self.action_shape == self.obs_shape[1:]
                       and g.shape[1] <= self.obs_shape[1])
            if not (g.shape == (self.obs_shape[0],) or stencil) or not np.all(np.isfinite(g)):
                raise ValueError(f"gains must be {self.obs_shape[0]} finite numbers (one per sensor plane), or in 2D "
                                 f"with the sensor points on the actuator points a ({self.obs_shape[0]}, odd window) "
                                 f"stencil, got {gains!r}")
            self.gains, self.gain, self.plane = g, None, None
            return
        if not np.isfinite(gain):
            raise ValueError(f"gain must be finite, got {gain!r}")
        if not 0 <= plane < self.obs_shape[0]:
            raise ValueError(f"plane must be in [0, {self.obs_shape[0]}), got {plane!r}")
        self.gains, self.gain, self.plane = None, float(gain), int(plane)

    @classmethod
    def from_env(cls, env, gain: float = 1.0, plane: int | None = None, z_s: float | None = None, gains=None):
        """Build from an env's public parameters; ``z_s`` picks the nearest sensor plane
        (default the mid plane 0.5); ``gains``: one gain per sensor plane instead."""
        u = getattr(env, "unwrapped", env)
        cfg = getattr(u, "config", u)
        obs_space = getattr(u, "single_observation_space", u.observation_space)
        act_space = getattr(u, "single_action_space", u.action_space)
        if gains is not None:
            if plane is not None or z_s is not None:
                raise ValueError("give either gains (one per plane) or a plane / z_s, not both")
            return cls(0.0, 0, obs_space.shape, act_space.shape, cfg.theta_max, gains=gains)
        heights = np.asarray(cfg.sensor_heights, dtype=float)
        if plane is None:
            target = 0.5 if z_s is None else float(z_s)
            plane = int(np.argmin(np.abs(heights - target)))
            if abs(heights[plane] - target) > 1e-9:
                raise ValueError(f"no sensor plane at z={target}; the env has {tuple(heights)}")
        return cls(gain, plane, obs_space.shape, act_space.shape, cfg.theta_max)

    @classmethod
    def local_design(cls, env, model_nz: int | None = 17, maxiter: int = 400, starts=None, Ra_design=None,
                     window: int = 1):
        """The static local law (one gain per sensor plane, the same at every point) designed
        for the env's plant at its own Ra (or at ``Ra_design``, for a schedule in Ra): the gains
        minimising the largest closed-loop growth rate of the conduction state over the
        wavenumbers the actuator and sensor lines resolve
        (:func:`flowenvs.linear.rbc_design.design_local_law`), on the DNS's own
        discrete linear model of each |k| (:func:`~flowenvs.linear.rbc_statespace.discrete_model`:
        the solver step, the scheme, the sample-and-hold over the control interval) with
        ``model_nz`` Chebyshev nodes (default 17, the reduced LQG's; ``None``: the plant's).

        Returns the controller, with ``design`` (the :class:`~flowenvs.linear.rbc_design.LocalLawDesign`
        on the design models), ``sigma_plant`` (the largest growth rate of the law on the
        models with the plant's own ``nz``; below zero: the law holds conduction against
        small perturbations, as far as the linear model of the resolved modes says),
        ``sigma_unresolved`` (the largest open-loop rate of the modes the lines do not resolve,
        :meth:`unresolved_growth`, which no law changes: above zero no law on these lines holds
        conduction), ``k_design`` (the |k| of the models, 1/d) and ``Ra_design``.  The plant's
        finite walls, if any, are in the models; an actuator lag is not.  Cost: a few seconds in
        2D, longer in 3D (one model per distinct |k|).

        ``window`` (odd, 2D, ``n_obs = n_act``): a law that also reads the sensor points up to
        ``window // 2`` to either side, symmetric about its own point (the form of a learned law
        of a mirror-symmetric window, ``multiagent: {window: w, symmetric: true}``): the stencil
        of :func:`~flowenvs.linear.rbc_design.design_stencil_law`, shape ``(planes, window)``,
        from ``starts`` (default: the window-1 design); a minute or more at nine planes."""
        from ..linear.rbc_design import design_local_law, design_stencil_law, local_law_growth, stencil_gains

        u = getattr(env, "unwrapped", env)
        if tuple(getattr(u.config, "actuated_walls", ("lower",))) != ("lower",):
            raise ValueError("local_design: the law drives the lower wall only (the env actuates both)")
        if int(window) != window or window < 1 or window % 2 == 0:
            raise ValueError(f"local_design: the window must be an odd number of points, got {window!r}")
        Ra = float(u.params.Ra if Ra_design is None else Ra_design)
        ks, models = cls.linear_models(env, Ra=Ra)
        dt_env = u.params.dt * u.config.control_interval
        design_models = models(u.params.nz if model_nz is None else int(model_nz))
        if window == 1:
            design = design_local_law(design_models, dt_env, starts=starts, maxiter=maxiter)
            per_k = design.gains
        else:
            dx = cls._stencil_spacing(u)
            if starts is None:
                starts = [design_local_law(design_models, dt_env, maxiter=maxiter).gains]
            design = design_stencil_law(design_models, ks, dx, dt_env, int(window), starts, maxiter=maxiter)
            per_k = stencil_gains(design.gains, ks, dx)
        c = cls.from_env(env, gains=design.gains)
        c.design, c.k_design, c.Ra_design = design, ks, Ra
        c.sigma_plant = (design.sigma_max if model_nz is None
                         else float(local_law_growth(models(u.params.nz), per_k, dt_env).max()))
        c.sigma_unresolved = float(np.max(cls.unresolved_growth(env, Ra=Ra)[1], initial=-np.inf))
        return c

    @staticmethod
    def _stencil_spacing(u) -> float:
        """The spacing of the sensor points a stencil law reads (the actuator points'), or
        ``ValueError`` where a stencil is not defined."""
        if u.params.ndim != 2:
            raise ValueError("a stencil of gains is defined for the 2D plant only")
        if u.config.n_act != u.config.n_obs:
            raise ValueError("a stencil needs the sensor points on the actuator points (n_obs = n_act)")
        return 2 * np.pi / (float(u.params.alpha_x) * u.config.n_act)

    @staticmethod
    def linear_models(env, Ra=None):
        """``(ks, models)``: the nonzero |k| (1/d) that the env's actuator and sensor lines both
        resolve, and ``models(nz)``, which builds the DNS's discrete linear model of each
        (:func:`~flowenvs.linear.rbc_statespace.discrete_model`: the env's step, scheme, control
        interval, sensor planes and finite walls) at ``Ra`` (default the env's) with ``nz``
        Chebyshev nodes.  With :func:`~flowenvs.linear.rbc_design.local_law_growth` they give
        the closed-loop growth rates of any static local law, a learned one included."""
        ks, _, models = ProportionalController._mode_models(env, Ra)
        if ks.size == 0:
            raise ValueError("local_design: the actuator and sensor lines resolve no nonzero wavenumber")
        return ks, models

    @staticmethod
    def unresolved_growth(env, Ra=None):
        """``(ks, sigma)``: the open-loop growth rate (1 / diffusion time, of the amplitude) of
        each nonzero |k| of the plant that the actuator or the sensor line does not resolve (on
        ``n`` points, the |k| from ``n / 2`` up: the band-limited actuation puts nothing there
        and the sensors see nothing of it, so no law on these lines changes it), on the DNS's
        discrete linear model with the plant's ``nz``, at ``Ra`` (default the env's).  Above
        zero, no controller on these lines holds conduction: in 2D with 32 points on the
        2 pi box the line's Nyquist mode k = 16 is neutral at Ra = 74610 (docs/onset-map.md).
        (The mean mode k = 0 is left out: where the action's mean is removed, the default, it
        decays at the diffusion rate whatever the law; with ``zero_mean_action=False`` the law's
        mean acts on it, which these rates do not cover.)"""
        from ..linear.rbc_design import local_law_growth

        u = getattr(env, "unwrapped", env)
        _, ks, models = ProportionalController._mode_models(env, Ra)
        if ks.size == 0:
            return ks, np.empty(0)
        ms = models(u.params.nz, ks)
        return ks, local_law_growth(ms, np.zeros(ms[0].C.shape[0]), u.params.dt * u.config.control_interval)

    @staticmethod
    def _mode_models(env, Ra=None):
        """``(resolved, unresolved, models)``: the nonzero |k| (1/d) of the plant's modes that the
        actuator and sensor lines both resolve, those of its modes that either does not, and
        ``models(nz, ks=resolved)`` building the DNS's discrete linear model of each."""
        from ..linear.rbc_statespace import discrete_model
        from .base import horizontal_grid, resolved_modes

        u = getattr(env, "unwrapped", env)
        cfg, p = u.config, u.params
        Ra = float(p.Ra if Ra is None else Ra)
        if not (np.isfinite(Ra) and Ra > 0):
            raise ValueError(f"the design Ra must be positive and finite, got {Ra!r}")
        line = (cfg.n_act,) * (p.ndim - 1)
        f = horizontal_grid(p)
        mask = resolved_modes(f, line, (cfg.n_obs,) * (p.ndim - 1)).reshape(-1)
        k2, held = f.K2.reshape(-1), f.active.reshape(-1) & (f.K2.reshape(-1) > 0)  # (3D: not the Nyquist row)
        resolved = np.unique(np.round(np.sqrt(k2[mask & held]), 9))
        unresolved = np.unique(np.round(np.sqrt(k2[~mask & held]), 9))
        walls = dict(wall_lower=getattr(p, "wall_lower", None), wall_upper=getattr(p, "wall_upper", None))

        def models(nz, ks=resolved):
            return [discrete_model(Ra, p.Pr, float(k), int(nz), p.dt, p.scheme, cfg.control_interval,
                                   sensor_heights=tuple(p.sensor_heights), **walls) for k in ks]

        return resolved, unresolved, models

    @classmethod
    def law_growth(cls, env, gains, Ra=None):
        """``(ks, sigma)``: the closed-loop growth rate (1 / diffusion time) of the static local
        law ``gains`` (one per sensor plane: a designed law's, or a learned one's from
        :meth:`~flowenvs.controllers.sb3_agent.SharedPolicyAgent.local_gains`) at each resolved
        |k| of :meth:`linear_models`, on the env's discrete linear model with its own ``nz``, at
        ``Ra`` (default the env's).  Below zero at every k: the law holds conduction against
        small perturbations, as far as the linear model says.  ``gains`` of shape ``(planes, w)``
        (2D) are a stencil over ``w`` neighbouring sensor points (a learned law of a wider window,
        ``local_gains``' form): its gains at each k are :func:`~flowenvs.linear.rbc_design.stencil_gains`
        on the spacing of the actuator points.  The |k| the lines do not resolve follow, sorted in
        with the others, at their open-loop rates (:meth:`unresolved_growth`): no law reaches
        them, and where one grows no law holds conduction."""
        from ..linear.rbc_design import local_law_growth, stencil_gains

        u = getattr(env, "unwrapped", env)
        ks, models = cls.linear_models(env, Ra=Ra)
        g = np.atleast_1d(np.asarray(gains, dtype=float))
        if g.ndim == 2:
            g = stencil_gains(g, ks, cls._stencil_spacing(u))
        elif g.ndim != 1:
            raise ValueError(f"law_growth: gains (planes,) or a 2D stencil (planes, window), got {g.shape}")
        sigma = local_law_growth(models(u.params.nz), g, u.params.dt * u.config.control_interval)
        ku, su = cls.unresolved_growth(env, Ra=Ra)
        k_all, s_all = np.concatenate([ks, ku]), np.concatenate([sigma, su])
        order = np.argsort(k_all, kind="stable")
        return k_all[order], s_all[order]

    def act(self, obs, episode_start):
        if self.gains is not None and self.gains.ndim == 2:  # a stencil: K[:, h + o] on the point o to the right
            h = self.gains.shape[1] // 2
            s = sum(np.tensordot(self.gains[:, h + o], np.roll(obs, -o, axis=-1), axes=([0], [1]))
                    for o in range(-h, h + 1))
            return -s / self.theta_max
        if self.gains is not None:
            s = np.tensordot(self.gains, obs, axes=([0], [1]))  # (B, *points)
            return -resample_periodic(s, self.action_shape) / self.theta_max
        s = obs[:, self.plane]
        s = resample_periodic(s, self.action_shape)
        return -self.gain * s / self.theta_max

    def __repr__(self) -> str:
        if self.gains is not None and self.gains.ndim == 2:
            return f"ProportionalController(stencil={gains_text(self.gains, 3)})"
        if self.gains is not None:
            return f"ProportionalController(gains={tuple(float(g) for g in self.gains)})"
        return f"ProportionalController(gain={self.gain:g}, plane={self.plane})"
