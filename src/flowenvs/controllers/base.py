"""The controller interface shared by every reference controller.

A controller is an *agent*: it maps the env's observation to the env's action with
the signature of a stable-baselines3 policy,

    action, state = controller.predict(obs, state=None, episode_start=None, deterministic=True)

so that SB3's ``evaluate_policy`` and the benchmark harness treat controllers and
trained models alike.  ``obs`` may carry a leading batch axis (a VectorEnv); the
returned action then has the same leading axis.  Controllers with memory (an
estimator) keep it per batch member and restart a member where ``episode_start``
is true.  Model-based controllers are built from the env's own public parameters
(``Controller.from_env(env)``), never from hidden plant state.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Controller", "ZeroController", "resample_periodic", "resolved_modes", "horizontal_grid"]


def horizontal_grid(params):
    """The horizontal Fourier grid of a convection plant (``params``: its RBCParams), without
    dealiasing: the modes its fields carry."""
    from ..core.fourier import FourierGrid

    if params.ndim == 2:
        return FourierGrid((params.nx,), (params.Lx,), dealias=1.0)
    return FourierGrid((params.ny, params.nx), (params.Ly, params.Lx), dealias=1.0)


def resolved_modes(fourier, *sizes: tuple) -> np.ndarray:
    """Boolean mask over the modes of ``fourier`` (a :class:`~flowenvs.core.fourier.FourierGrid`)
    that a band-limited round trip through each of ``sizes`` points reproduces exactly (the
    modes that actuator and sensor lines of those sizes all resolve)."""
    rng = np.random.default_rng(0)
    R = fourier.to_spectral(rng.standard_normal(fourier.n + (1,)), padded=False)[..., 0]
    mask = np.abs(R) > 1e-12
    for size in sizes:
        R2 = fourier.from_values(fourier.values(R, size=size))
        mask &= np.isclose(R2, R, rtol=1e-9, atol=1e-14)
    return mask


def resample_periodic(values: np.ndarray, size: tuple) -> np.ndarray:
    """Band-limited resampling of periodic samples on the last ``len(size)`` axes."""
    values = np.asarray(values, dtype=float)
    nd = len(size)
    if values.shape[-nd:] == tuple(size):
        return values
    axes = tuple(range(-nd, 0))
    c = np.fft.fftn(values, axes=axes, norm="forward")
    out = np.zeros(values.shape[:-nd] + tuple(size), dtype=complex)
    slices_in, slices_out = [], []
    for ax, m_out in zip(axes, size):
        m_in = values.shape[ax]
        h = (min(m_in, m_out) - 1) // 2  # keep |k| <= h (drop Nyquist)
        slices_in.append(np.r_[0 : h + 1, m_in - h : m_in] if h > 0 else np.r_[0:1])
        slices_out.append(np.r_[0 : h + 1, m_out - h : m_out] if h > 0 else np.r_[0:1])
    out[(...,) + np.ix_(*slices_out)] = c[(...,) + np.ix_(*slices_in)]
    return np.fft.ifftn(out, axes=axes, norm="forward").real


class Controller:
    """Base class: subclasses implement :meth:`act` on a batch of observations."""

    #: shape of one observation and of one action (set by subclasses)
    obs_shape: tuple = ()
    action_shape: tuple = ()

    def reset(self, seed: int | None = None) -> None:
        """Forget any internal state (estimator memory)."""

    def act(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3-compatible: ``(action, state)`` for one observation or a batch of them."""
        obs = np.asarray(observation, dtype=float)
        single = obs.shape == tuple(self.obs_shape)
        if single:
            obs = obs[None]
        elif obs.shape[1:] != tuple(self.obs_shape):
            raise ValueError(f"{type(self).__name__}: observation shape {obs.shape} does not match {self.obs_shape}")
        B = obs.shape[0]
        if episode_start is None:
            es = np.zeros(B, dtype=bool)
        else:
            es = np.broadcast_to(np.asarray(episode_start, dtype=bool), (B,))
        a = np.clip(self.act(obs, es), -1.0, 1.0).astype(np.float32)
        return (a[0] if single else a), state

    def __call__(self, obs):
        return self.predict(obs)[0]


class ZeroController(Controller):
    """No control: the zero action."""

    def __init__(self, obs_shape, action_shape):
        self.obs_shape = tuple(obs_shape)
        self.action_shape = tuple(action_shape)

    @classmethod
    def from_env(cls, env):
        env = getattr(env, "unwrapped", env)
        obs_space = getattr(env, "single_observation_space", env.observation_space)
        act_space = getattr(env, "single_action_space", env.action_space)
        return cls(obs_space.shape, act_space.shape)

    def act(self, obs, episode_start):
        return np.zeros((obs.shape[0],) + self.action_shape)
