"""Opposition control (Choi, Moin & Kim 1994, J. Fluid Mech. 262) for the turbulent channel.

The law: the wall-normal velocity at each wall point opposes the wall-normal velocity
sensed above it on a detection plane at height ``y_d`` (y+ of about 10 to 15),

    v_w(x, z, t) = -gain * v(x, y_d, z, t),

at both walls, each wall opposing its own plane (the lower wall the plane
``y = -1 + y+/Re_tau``, the upper wall its mirror image ``y = 1 - y+/Re_tau``).  v is in the
global convention (positive along +y at both walls, docs/units.md), so the same minus sign
serves both walls: a sweep towards the lower wall (v < 0 above it) is met by blowing
(v_w > 0), one towards the upper wall (v > 0 below it) by blowing there too (v_w < 0).
Choi et al. report about 25% drag reduction at Re_tau 180 with y+ = 10 and gain 1.

The controller is an *agent* (docs/architecture.md): it reads only the observation, whose
last two rows are the v planes of ``ChannelTurbulent-v0`` (``plane_y_plus``; the
rows are named by the env's ``config.plane_rows``), and returns the action
``clip(-gain (v - <v>) / a_max, -1, 1)`` per wall point, ``<v>`` the mean over the wall's
points (zero net flux; the plane mean of v is zero anyway, and the env removes any mean
left after clipping).  Sensor and actuator points coincide at the defaults
(``n_obs = n_act``); otherwise the plane readings are resampled band-limited to the
actuator grid.  No memory, no clock.
"""

from __future__ import annotations

import math

import numpy as np

from .base import Controller, resample_periodic

__all__ = ["OppositionControl"]

_WALLS = ("both", "lower", "upper")


class OppositionControl(Controller):
    """``v_w = -gain * v(y_d)`` from the v-plane rows of the observation.

    Parameters
    ----------
    gain : float
        Opposition gain (>= 0; 1 is Choi, Moin & Kim's).
    plane_rows : tuple of int
        Observation rows of v on the lower and the upper detection plane.
    obs_shape, action_shape : tuple
        The env's observation ``(rows, n_obs, n_obs)`` and action shape
        (``(2, n_act, n_act)``, or ``(n_act, n_act)`` for one actuated wall).
    a_max : float
        The env's action scale (wall velocity of an action of 1, U_c).
    walls : str
        The actuated walls of the env, ``"both"``, ``"lower"`` or ``"upper"``.
    """

    def __init__(self, gain: float, plane_rows, obs_shape, action_shape, a_max: float, walls: str = "both"):
        def bad(msg):
            raise ValueError(f"OppositionControl: {msg}")

        if isinstance(gain, bool) or not isinstance(gain, (int, float, np.integer, np.floating)) \
                or not math.isfinite(gain) or gain < 0:
            bad(f"gain must be a finite real number >= 0, got {gain!r}")
        if not (isinstance(a_max, (int, float, np.integer, np.floating)) and math.isfinite(a_max) and a_max > 0):
            bad(f"a_max must be positive, got {a_max!r}")
        if walls not in _WALLS:
            bad(f"walls must be one of {_WALLS}, got {walls!r}")
        self.obs_shape = tuple(int(v) for v in obs_shape)
        self.action_shape = tuple(int(v) for v in action_shape)
        if len(self.obs_shape) != 3:
            bad(f"needs a 3D channel observation (rows, n_obs, n_obs), got shape {self.obs_shape}")
        rows = tuple(int(r) for r in plane_rows)
        if len(rows) != 2 or not all(0 <= r < self.obs_shape[0] for r in rows):
            bad(f"plane_rows must be two row indices of the observation, got {plane_rows!r}")
        want = ((2,) if walls == "both" else ()) + self.action_shape[-2:]
        if self.action_shape != want or len(self.action_shape[-2:]) != 2:
            bad(f"action shape {self.action_shape} does not fit walls={walls!r}")
        self.gain = float(gain)
        self.plane_rows = rows
        self.a_max = float(a_max)
        self.walls = walls

    @classmethod
    def from_env(cls, env, gain: float = 1.0) -> "OppositionControl":
        """Build from a channel env's public configuration: the rows of the v planes
        (``config.plane_rows``), ``a_max``, the actuated walls and the spaces.  Raises
        ``ValueError`` for an env without the plane observation."""
        u = getattr(env, "unwrapped", env)
        cfg = getattr(u, "config", None)
        rows = getattr(cfg, "plane_rows", None)
        if rows is None:
            name = getattr(getattr(u, "spec", None), "id", None) or type(u).__name__
            raise ValueError(
                f"opposition control needs the wall-normal velocity on a detection plane, which {name} does not "
                "observe: use ChannelTurbulent-v0 with plane_y_plus set (default 15; plane_y_plus=None drops it)")
        obs_space = getattr(u, "single_observation_space", u.observation_space)
        act_space = getattr(u, "single_action_space", u.action_space)
        return cls(gain, rows, obs_space.shape, act_space.shape, cfg.a_max, walls=cfg.walls)

    def wall_velocity(self, obs) -> np.ndarray:
        """The law's wall velocities ``-gain (v - <v>)`` (U_c) of a batch of observations:
        ``(B, 2, n_act, n_act)`` [lower, upper], before clipping."""
        obs = np.asarray(obs, dtype=float)
        v = obs[:, list(self.plane_rows)]
        v = resample_periodic(v, self.action_shape[-2:])
        v = v - v.mean(axis=(-2, -1), keepdims=True)
        return -self.gain * v

    def act(self, obs, episode_start):
        a = self.wall_velocity(obs) / self.a_max
        if self.walls == "lower":
            a = a[:, 0]
        elif self.walls == "upper":
            a = a[:, 1]
        return a  # Controller.predict clips to [-1, 1]

    def __repr__(self) -> str:
        return f"OppositionControl(gain={self.gain}, plane_rows={self.plane_rows}, a_max={self.a_max})"
