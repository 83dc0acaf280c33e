"""PettingZoo ``ParallelEnv`` of any flowenvs convection or channel id: every actuator point
is an agent that sees its local sensors (see :mod:`flowenvs.envs.multiagent`).

::

    from flowenvs.envs.pettingzoo import parallel_env

    env = parallel_env("RBCSuppress-v0", history=2, local_weight=0.5)
    obs, infos = env.reset(seed=0)
    actions = {a: env.action_space(a).sample() for a in env.agents}
    obs, rewards, terminations, truncations, infos = env.step(actions)

Agents are named ``agent_<k>``: in a convection env ``k`` is the actuator point (row-major
``(y, x)`` in 3D); in a channel env with both walls, ``k < n_act`` are the lower-wall points
and the rest the upper wall's (which sees its readings and sets its velocity mirrored in
y).  All agents step together (one plant step) and end together.  An agent's observation
is ``(history * rows, window[, window])``, its action one number in [-1, 1], its reward
``(1 - local_weight) r + local_weight r_local`` (see :class:`~flowenvs.envs.multiagent.LocalView`).
``infos[agent]`` holds the env's info and its own reward under ``"env_reward"``.

Needs the ``rl`` extra (pettingzoo).  To train one policy shared by every agent with SB3,
use :class:`flowenvs.envs.sb3.SharedPolicyVecEnv` (the same agents, batched over several
env members), as ``baselines/train.py`` does when the config has a ``multiagent`` entry.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
from gymnasium import spaces

try:
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover - exercised only without pettingzoo
    raise ImportError("flowenvs.envs.pettingzoo needs pettingzoo: pip install 'flowenvs[rl]'") from e

from .multiagent import LocalView

__all__ = ["FlowParallelEnv", "parallel_env"]


class FlowParallelEnv(ParallelEnv):
    """A flowenvs env split into one agent per actuator point (see the module docstring).

    Parameters
    ----------
    env_id : str
        A registered convection or channel id (``RBCSuppress-v0``, ``ChannelDrag-v0``, ...).
    window, history, local_weight, obs_scale, symmetric :
        See :class:`~flowenvs.envs.multiagent.LocalView`.
    **kwargs :
        Keyword arguments of the env (``n_obs`` must equal ``n_act``).
    """

    metadata = {"name": "flowenvs_parallel_v0", "render_modes": ["rgb_array"]}

    def __init__(self, env_id: str, window=None, history: int = 1, local_weight: float = 0.5,
                 obs_scale: float = 1.0, symmetric: bool = False, render_mode=None, **kwargs):
        self.env = gym.make(env_id, render_mode=render_mode, **kwargs).unwrapped
        self.render_mode = render_mode
        self.view = LocalView(self.env.config, window=window, history=history, local_weight=local_weight,
                              obs_scale=obs_scale, symmetric=symmetric)
        self.possible_agents = [f"agent_{k}" for k in range(self.view.n_agents)]
        self.agents: list[str] = []
        b = float(self.env.config.observation_bound) * self.view.obs_scale
        self._obs_space = spaces.Box(-b, b, shape=self.view.agent_obs_shape, dtype=np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return self._obs_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return self._act_space

    def _obs_dict(self):
        rows = self.view.agent_obs()[0]
        return {a: rows[k].copy() for k, a in enumerate(self.possible_agents)}

    def reset(self, seed=None, options=None):
        """Reset the plant (``seed`` as the env's).  The envs take no reset options;
        ``options`` is accepted for the PettingZoo API and ignored."""
        obs, info = self.env.reset(seed=seed)
        self.view.reset_history(obs[None])
        self.agents = list(self.possible_agents)
        return self._obs_dict(), {a: dict(info) for a in self.agents}

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError("step() after the episode ended: call reset()")
        missing = set(self.agents) - set(actions)
        if missing:
            raise ValueError(f"actions missing for {len(missing)} agents, e.g. {sorted(missing)[:3]}")
        a = np.array([np.asarray(actions[k], dtype=np.float32).reshape(-1)[0] for k in self.possible_agents])
        env_action = self.view.assemble(a[None])[0]
        obs, reward, term, trunc, info = self.env.step(env_action)
        self.view.push(obs[None])
        r = self.view.rewards(np.array([reward]), obs[None])[0]
        names = self.possible_agents
        obs_d = self._obs_dict()
        rewards = {k: float(r[i]) for i, k in enumerate(names)}
        terms = {k: bool(term) for k in names}
        truncs = {k: bool(trunc) for k in names}
        infos = {k: {**info, "env_reward": float(reward)} for k in names}
        if term or trunc:
            self.agents = []
        return obs_d, rewards, terms, truncs, infos

    def render(self):
        return self.env.render()

    def close(self):
        self.env.close()


def parallel_env(env_id: str, **kwargs) -> FlowParallelEnv:
    """A :class:`FlowParallelEnv` of ``env_id`` (keyword arguments as there)."""
    return FlowParallelEnv(env_id, **kwargs)
