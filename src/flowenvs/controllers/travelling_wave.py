"""Open-loop travelling waves of wall blowing/suction (Min, Kang, Speyer & Kim).

The law (see docs/units.md), with ``c`` in units of U_c (``c < 0`` travels upstream):

    v_w(x, t) = a cos(alpha (x - c t)),

varicose: ``v(x, -1) = +v_w``, ``v(x, +1) = -v_w`` (blowing at both walls at the same
x); sinuous: ``v(x, +1) = +v_w``.  In 3D the wave is uniform in z.

The controller is an *agent* (see docs/architecture.md): it sees only what any agent sees.
The observation of the channel envs holds no clock, so the controller keeps its own:
it counts the env steps since ``episode_start`` (per batch member) and multiplies by
the env's public control interval ``control_dt``.  Over env step ``k`` (0-based) the
action is held (zero-order hold) for ``t in (k dt_c, (k + 1) dt_c]``; the controller
emits the wave at the midpoint of that hold, ``t_k = (k + 1/2) dt_c``, which removes
the hold's half-interval phase lag (the hold then differs from the continuous wave by
``O((alpha c dt_c)^2)``: 1e-3 in amplitude at the defaults).  The action is the wave's
values at the env's ``n_act`` actuator points ``x_j = j Lx / n_act`` divided by the env's
``a_max`` (so that the env, which multiplies by ``a_max``, applies ``v_w``).

Callers must pass ``episode_start`` (True on the first step of each episode, as SB3 and
``flowenvs run`` do); without it the clock keeps running across episodes.
"""

from __future__ import annotations

import math

import numpy as np

from .base import Controller

__all__ = ["TravellingWave", "MODES"]

MODES = ("varicose", "sinuous")
_WALLS = ("both", "lower", "upper")


class TravellingWave(Controller):
    """Open-loop ``v_w = amplitude cos(alpha (x - speed t))`` from the env's clock.

    Parameters
    ----------
    amplitude : float
        Wave amplitude ``a`` in U_c (>= 0, at most ``a_max``).
    alpha : float
        Streamwise wavenumber of the wave (a positive integer multiple of the box's
        fundamental ``2 pi / Lx``, below the actuator's Nyquist limit).
    speed : float
        Phase speed ``c`` in U_c (negative: upstream).
    mode : str
        ``"varicose"`` or ``"sinuous"``.
    control_dt : float
        The env's time per env step (h / U_c).  Keyword arguments from here on describe
        the env; the defaults are those of ``ChannelDrag-v0``, and
        :meth:`from_env` reads them from any channel env.
    a_max : float
        The env's action scale (wall velocity of an action of 1).
    n_act : int
        Actuator points per direction.
    Lx : float
        Streamwise period of the box.
    walls : str
        ``"both"`` (action ``(2, [n_act,] n_act)``: lower, upper), ``"lower"`` or
        ``"upper"`` (action ``([n_act,] n_act)``).
    ndim : int
        2 or 3 (in 3D the action has a spanwise axis before x; the wave is uniform in z).
    obs_shape : tuple
        The env's observation shape (only checked; the law is open-loop).
    """

    def __init__(self, amplitude: float, alpha: float, speed: float, mode: str = "varicose", *,
                 control_dt: float = 0.1, a_max: float = 0.25, n_act: int = 32, Lx: float = 4 * math.pi,
                 walls: str = "both", ndim: int = 2, obs_shape: tuple = (2, 32)):
        def bad(msg):
            raise ValueError(f"TravellingWave: {msg}")

        for name, v in (("amplitude", amplitude), ("alpha", alpha), ("speed", speed), ("control_dt", control_dt),
                        ("a_max", a_max), ("Lx", Lx)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
                bad(f"{name} must be a finite real number, got {v!r}")
        if mode not in MODES:
            bad(f"mode must be one of {MODES}, got {mode!r}")
        if walls not in _WALLS:
            bad(f"walls must be one of {_WALLS}, got {walls!r}")
        if ndim not in (2, 3):
            bad(f"ndim must be 2 or 3, got {ndim!r}")
        if not (control_dt > 0 and a_max > 0 and Lx > 0):
            bad("control_dt, a_max and Lx must be positive")
        if int(n_act) != n_act or n_act < 4 or n_act % 2:
            bad(f"n_act must be an even integer >= 4, got {n_act!r}")
        if amplitude < 0:
            bad(f"amplitude must be >= 0, got {amplitude!r}")
        if amplitude > a_max * (1 + 1e-12):
            bad(f"amplitude {amplitude} exceeds the env's a_max = {a_max} (actions are clipped to [-1, 1])")
        h = alpha * Lx / (2 * math.pi)
        if not (alpha > 0 and abs(h - round(h)) <= 1e-9 * max(1.0, h)):
            bad(f"alpha = {alpha} must be a positive integer multiple of the box's 2 pi / Lx = {2 * math.pi / Lx}")
        if round(h) >= n_act // 2:
            bad(f"alpha = {alpha} (harmonic {round(h)}) is not below the actuator's Nyquist limit "
                f"(harmonic {n_act // 2} with n_act = {n_act})")
        self.amplitude = float(amplitude)
        self.alpha = float(alpha)
        self.speed = float(speed)
        self.mode = mode
        self.control_dt = float(control_dt)
        self.a_max = float(a_max)
        self.n_act = int(n_act)
        self.Lx = float(Lx)
        self.walls = walls
        self.ndim = int(ndim)
        self.harmonic = int(round(h))
        self.x = np.arange(self.n_act) * self.Lx / self.n_act
        line = (self.n_act,) * (self.ndim - 1)
        self.action_shape = ((2,) if walls == "both" else ()) + line
        self.obs_shape = tuple(obs_shape)
        self._k: np.ndarray | None = None

    @classmethod
    def from_env(cls, env, amplitude: float = 0.1, alpha: float = 0.5, speed: float = -2.0,
                 mode: str = "varicose") -> "TravellingWave":
        """Build from a channel env's public parameters (``control_dt``, ``n_act``,
        ``a_max``, the box length, the actuated walls and the spaces).

        Defaults from the report: ``a = 0.1``, ``alpha = 0.5``, ``c = -2``, varicose.
        ``env`` may be wrapped, a single env or a vector env.
        """
        u = getattr(env, "unwrapped", env)
        cfg = getattr(u, "config", u)
        act_space = getattr(u, "single_action_space", u.action_space)
        obs_space = getattr(u, "single_observation_space", u.observation_space)
        tw = cls(amplitude, alpha, speed, mode, control_dt=u.control_dt, a_max=cfg.a_max, n_act=cfg.n_act,
                 Lx=2 * math.pi / cfg.alpha, walls=cfg.walls, ndim=cfg.ndim, obs_shape=obs_space.shape)
        if tw.action_shape != tuple(act_space.shape):
            raise ValueError(f"TravellingWave: action shape {tw.action_shape} does not match the env's {act_space.shape}")
        nx = getattr(cfg, "nx", None)
        if nx is not None and tw.harmonic >= nx // 2:
            raise ValueError(f"TravellingWave: alpha = {alpha} is not resolved by the env's nx = {nx}")
        return tw

    # ---------------------------------------------------------------- the law
    def wall_velocity(self, t) -> np.ndarray:
        """``v_w(x_j, t)`` at the actuator points for times ``t`` ``(B,)``: ``(B, n_act)``."""
        t = np.asarray(t, dtype=float).reshape(-1, 1)
        return self.amplitude * np.cos(self.alpha * (self.x[None, :] - self.speed * t))

    def action_at(self, t) -> np.ndarray:
        """The action that applies the wave at times ``t`` ``(B,)``: ``(B, *action_shape)``."""
        vw = self.wall_velocity(t) / self.a_max
        sign = -1.0 if self.mode == "varicose" else 1.0
        lower, upper = vw, sign * vw
        if self.walls == "both":
            a = np.stack([lower, upper], axis=1)
        else:
            a = lower if self.walls == "lower" else upper
        if self.ndim == 3:  # uniform in z: the spanwise axis sits before x
            a = np.broadcast_to(a[..., None, :], a.shape[:-1] + (self.n_act, self.n_act))
        return np.array(a)

    @property
    def steps(self) -> np.ndarray | None:
        """Env steps counted since each member's episode start (None before the first act)."""
        return None if self._k is None else self._k.copy()

    def reset(self, seed: int | None = None) -> None:
        """Restart the clocks (the next act starts every member at t = 0)."""
        self._k = None

    def act(self, obs, episode_start):
        B = obs.shape[0]
        if self._k is None or self._k.shape != (B,):
            self._k = np.zeros(B, dtype=np.int64)
        self._k[np.asarray(episode_start, dtype=bool)] = 0
        t = (self._k + 0.5) * self.control_dt
        self._k += 1
        return self.action_at(t)

    def __repr__(self) -> str:
        return (f"TravellingWave(amplitude={self.amplitude}, alpha={self.alpha}, speed={self.speed}, "
                f"mode={self.mode!r}, control_dt={self.control_dt}, a_max={self.a_max}, n_act={self.n_act})")
