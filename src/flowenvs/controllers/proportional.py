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

__all__ = ["ProportionalController"]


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
        ``gain=0, plane=0``, or build with ``from_env(env, gains=...)``).
    """

    def __init__(self, gain: float, plane: int, obs_shape, action_shape, theta_max: float, gains=None):
        if not theta_max > 0:
            raise ValueError(f"theta_max must be positive, got {theta_max!r}")
        self.obs_shape = tuple(obs_shape)
        self.action_shape = tuple(action_shape)
        self.theta_max = float(theta_max)
        if gains is not None:
            g = np.asarray(gains, dtype=float)
            if g.shape != (self.obs_shape[0],) or not np.all(np.isfinite(g)):
                raise ValueError(f"gains must be {self.obs_shape[0]} finite numbers (one per sensor plane), got {gains!r}")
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

    def act(self, obs, episode_start):
        if self.gains is not None:
            s = np.tensordot(self.gains, obs, axes=([0], [1]))  # (B, *points)
            return -resample_periodic(s, self.action_shape) / self.theta_max
        s = obs[:, self.plane]
        s = resample_periodic(s, self.action_shape)
        return -self.gain * s / self.theta_max

    def __repr__(self) -> str:
        if self.gains is not None:
            return f"ProportionalController(gains={tuple(float(g) for g in self.gains)})"
        return f"ProportionalController(gain={self.gain:g}, plane={self.plane})"
