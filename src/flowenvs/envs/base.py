"""Shared Gymnasium machinery of the flowenvs envs: a single env and a batched VectorEnv
over one *task* object.

A task (``envs.rbc._RBCTask``, ``envs.channel._ChannelTask``) holds a batched plant of B
members and implements the env logic once, for all members: ``parse_actions``,
``advance``, ``observe``, ``finish`` (reward, termination, truncation), ``diagnostics``,
``info``, ``reset_member`` / ``restore_member`` and ``render_frame``.  :class:`TaskEnv`
is the task with B = 1; :class:`TaskVectorEnv` steps N members in one solver call with
Gymnasium's next-step autoreset, so that it equals N single envs step by step.
A concrete env sets ``config_class`` (a frozen, validated dataclass with
``action_shape``, ``observation_shape``, ``observation_bound``, ``control_dt`` and
``n_steps``) and ``task_class``.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

__all__ = ["TaskEnv", "TaskVectorEnv"]


def check_int(name: str, v, minimum: int, even: bool = False) -> int:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer, float, np.floating)) or int(v) != v:
        raise ValueError(f"{name} must be an integer, got {v!r}")
    v = int(v)
    if v < minimum or (even and v % 2):
        raise ValueError(f"{name} must be {'an even integer' if even else 'an integer'} >= {minimum}, got {v!r}")
    return v


def check_real(name: str, v, *, positive: bool = False, nonneg: bool = False) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {v!r}") from None
    if not math.isfinite(f) or (positive and f <= 0) or (nonneg and f < 0):
        req = "positive and finite" if positive else ("non-negative and finite" if nonneg else "finite")
        raise ValueError(f"{name} must be {req}, got {v!r}")
    return f


def _check_render_mode(cls, render_mode):
    if render_mode is not None and render_mode not in cls.metadata["render_modes"]:
        raise ValueError(f"render_mode must be None or one of {cls.metadata['render_modes']}, got {render_mode!r}")
    return render_mode


def _check_options(options, allowed=()):
    if options:
        unknown = set(options) - set(allowed)
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; this env takes none")


def wrap_doc(text: str) -> str:
    return textwrap.fill(text, width=88, subsequent_indent="    ")


class TaskConfig:
    """What every env config shares (a mixin of the frozen config dataclasses): the env-step
    time, the episode length in env steps and the fields as a dict.  Times are in the
    plant's time unit (docs/units.md)."""

    @property
    def control_dt(self) -> float:
        """Time per env step, ``control_interval * dt``."""
        return self.control_interval * self.dt

    @property
    def n_steps(self) -> int:
        """Env steps per episode, ``round(episode_time / control_dt)``."""
        return int(round(self.episode_time / self.control_dt))

    @property
    def obs_dtype(self) -> type:
        """The numpy type of the observations: float32 (the convection configs' field
        ``observation_dtype`` can make it float64)."""
        return np.float32

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def clipped_actions(actions, batched: bool, batch: int, action_shape: tuple, axes: tuple):
    """Validate an action (or a batch of them), as float64 ``(batch, *action_shape)``, clipped to
    ``[-1, 1]``; also the number of clipped entries per member (summed over ``axes``).
    Raises ``ValueError`` naming the shape, dtype or the count of NaN / infinite entries."""
    shape = ((batch,) if batched else ()) + tuple(action_shape)
    try:
        a = np.asarray(actions)
    except Exception as e:  # ragged lists and such
        raise ValueError(f"action must be an array of shape {shape}: {e}") from None
    if a.dtype.kind not in "iuf":
        raise ValueError(f"action must hold real numbers, got dtype {a.dtype}")
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    a = a.astype(np.float64).reshape((batch,) + tuple(action_shape))
    if not np.isfinite(a).all():
        raise ValueError(f"action contains {int(np.isnan(a).sum())} NaN and {int(np.isinf(a).sum())} infinite entries")
    clipped = np.count_nonzero(np.abs(a) > 1.0, axis=axes)
    return np.clip(a, -1.0, 1.0), clipped


def divergence(tests: dict) -> tuple[np.ndarray, np.ndarray]:
    """Named divergence tests ``{reason: mask}`` (one bool per member) combined: the mask of
    diverged members and, per member, the reasons of the tests that fired, joined by ``"; "``
    (``""`` for a member that did not diverge); ``info["diverged_reason"]`` reports them."""
    masks = [(why, np.asarray(m, dtype=bool)) for why, m in tests.items()]
    diverged = np.logical_or.reduce([m for _, m in masks])
    reasons = np.array(["; ".join(why for why, m in masks if m[i]) for i in range(diverged.size)], dtype=object)
    return diverged, reasons


def finish_members(task, stepped: np.ndarray, d: dict, clean: np.ndarray, obs: np.ndarray,
                   bound: float, penalty: float):
    """The end of a task's env step, shared by the plants' tasks (their ``finish``).

    ``d``: the task's diagnostics (``"diverged"``, ``"diverged_reason"`` from
    :func:`divergence`, ``"reward"``); ``clean``: the sensor readings, a member whose
    readings leave ``[-bound, bound]`` (or are not finite) counts as diverged (and says so in
    its reason); ``obs``: what the agent gets (``clean`` plus any sensor noise).  A diverged
    member keeps its last finite observation, ends the episode (terminated) and is charged
    ``penalty`` per env step left; members not in ``stepped`` (just reset) get reward 0.
    Returns ``(obs, reward, terminated, truncated, d)``."""
    diverged = stepped & d["diverged"]
    with np.errstate(invalid="ignore"):
        outside = ~(np.abs(clean) <= bound).reshape(task.batch, -1).all(axis=1)
    diverged |= stepped & outside
    d["diverged"] = diverged
    why = np.where(diverged, d["diverged_reason"], "").astype(object)
    for i in np.flatnonzero(stepped & outside):
        why[i] = "; ".join(filter(None, (why[i], f"a sensor reading outside +-{bound:g} (obs_bound) or not finite")))
    d["diverged_reason"] = why
    keep = ~diverged
    task.last_obs[keep] = obs[keep]
    reward = np.where(stepped, d["reward"], 0.0)
    left = task.n_steps - task.steps + 1
    reward = np.where(diverged, -penalty * left, reward).astype(np.float64)
    terminated = diverged.copy()
    truncated = stepped & ~diverged & (task.steps >= task.n_steps)
    return task.last_obs.copy(), reward, terminated, truncated, d


class _TaskAccessors:
    """Public read-only views shared by the single and the vector env."""

    @property
    def plant(self):
        """The DNS plant (batch 1 in a single env, num_envs in a vector env)."""
        return self._task.plant

    @property
    def params(self):
        return self._task.params

    @property
    def control_dt(self) -> float:
        return self.config.control_dt

    @property
    def max_steps(self) -> int:
        return self.config.n_steps


class TaskEnv(_TaskAccessors, gym.Env):
    """A single env over a batched task of one member (see the module docstring)."""

    config_class: ClassVar[type]
    task_class: ClassVar[type]
    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, *, render_mode: str | None = None, **kwargs: Any):
        self.render_mode = _check_render_mode(type(self), render_mode)
        self.config = cfg = self.config_class(**kwargs)
        self._task = self.task_class(cfg, batch=1)
        self.action_space = spaces.Box(-1.0, 1.0, shape=cfg.action_shape, dtype=np.float32)
        b = cfg.observation_bound
        self.observation_space = spaces.Box(-b, b, shape=cfg.observation_shape, dtype=cfg.obs_dtype)
        self._needs_reset = True

    # ---------------------------------------------------------------- accessors

    # ---------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        _check_options(options)
        t = self._task
        t.reset_member(0, self.np_random)
        t.last_obs[:] = t.observe()
        self._needs_reset = False
        return t.last_obs[0].copy(), t.info(t.diagnostics(), 0, 0)

    def step(self, action):
        if self._needs_reset:
            raise ResetNeeded("call reset() before step(): the episode has not started or has ended")
        t = self._task
        values, clipped = t.parse_actions(action, batched=False)
        t.advance(values)
        obs, reward, term, trunc, d = t.finish(np.ones(1, dtype=bool))
        self._needs_reset = bool(term[0] or trunc[0])
        return obs[0], float(reward[0]), bool(term[0]), bool(trunc[0]), t.info(d, 0, clipped[0])

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        return self._task.render_frame(0)




class TaskVectorEnv(_TaskAccessors, VectorEnv):
    """N members of a batched task stepped in one solver call (see the module docstring)."""

    config_class: ClassVar[type]
    task_class: ClassVar[type]
    metadata = {"render_modes": ["rgb_array"], "render_fps": 30, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, render_mode: str | None = None, **kwargs: Any):
        self.num_envs = check_int("num_envs", num_envs, 1)
        self.render_mode = _check_render_mode(type(self), render_mode)
        self.config = cfg = self.config_class(**kwargs)
        self._task = self.task_class(cfg, batch=self.num_envs)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=cfg.action_shape, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        b = cfg.observation_bound
        self.single_observation_space = spaces.Box(-b, b, shape=cfg.observation_shape, dtype=cfg.obs_dtype)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False


    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        return self._rngs[i]

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        """Reset all members (or those in ``options["reset_mask"]``).

        ``seed``: None, an int ``s`` (member i gets ``s + i``) or a list of ``num_envs``
        ints/None, as :class:`gymnasium.vector.SyncVectorEnv`.
        """
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"a list of seeds must have num_envs={n} entries, got {len(seeds)}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        _check_options(options)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            if not isinstance(mask, np.ndarray) or mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
            if not mask.any():
                raise ValueError("options['reset_mask'] must select at least one member")
            if not self._started:
                raise ResetNeeded("the first reset must reset every member (no reset_mask)")
        t = self._task
        for i in np.flatnonzero(mask):
            if seeds[i] is not None:
                self._rngs[i], _ = seeding.np_random(int(seeds[i]))
            t.reset_member(i, self._rng(i))
        obs = t.observe()
        t.last_obs[mask] = obs[mask]
        self._autoreset[mask] = False
        self._started = True
        d = t.diagnostics()
        infos: dict = {}
        for i in np.flatnonzero(mask):
            infos = self._add_info(infos, t.info(d, i, 0), i)
        return t.last_obs.copy(), infos

    def step(self, actions):
        if not self._started:
            raise ResetNeeded("call reset() before step()")
        t = self._task
        values, clipped = t.parse_actions(actions, batched=True)
        resets = np.flatnonzero(self._autoreset)
        fresh = {}
        for i in resets:  # reset before the step too, so no NaN member is stepped
            fresh[i] = t.reset_member(i, self._rng(i))
        t.advance(values)
        for i in resets:
            t.restore_member(i, *fresh[i])
        stepped = ~self._autoreset
        obs, reward, term, trunc, d = t.finish(stepped)
        infos: dict = {}
        for i in range(self.num_envs):
            infos = self._add_info(infos, t.info(d, i, clipped[i] if stepped[i] else 0), i)
        self._autoreset = term | trunc
        return obs, reward, term, trunc, infos

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        return tuple(self._task.render_frame(i) for i in range(self.num_envs))


_check_int, _check_real, _wrap = check_int, check_real, wrap_doc  # former names
