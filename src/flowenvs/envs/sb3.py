"""stable-baselines3 adapter: a flowenvs batched VectorEnv as an SB3 ``VecEnv``.

The flowenvs vector envs (``gym.make_vec(id, vectorization_mode="vector_entry_point")``)
step all members in one solver call and follow the Gymnasium 1.x *next-step*
autoreset: the step after a member ends returns its initial observation (reward 0,
action ignored).  SB3 expects the *same-step* convention of its ``DummyVecEnv``: the step
that ends an episode returns ``done = True``, the reward of that last step, the first
observation of the next episode, and the final observation in
``info["terminal_observation"]`` (with ``info["TimeLimit.truncated"]`` telling a time
limit from a true termination).  :class:`SB3VecEnv` converts one into the other by
resetting the finished members at once, with the native env's
``options={"reset_mask": ...}``, so the native env never sees a pending autoreset.

With the same seeds, ``SB3VecEnv(gym.make_vec(id, n, ...))`` and
``DummyVecEnv([lambda: gym.make(id)] * n)`` return the same observations, rewards, dones
and infos step by step (tests/test_sb3.py), at the batched env's speed.

Needs the ``rl`` extra (``pip install 'flowenvs[rl]'``): this module imports
stable-baselines3 when it is imported, and nothing else in flowenvs imports it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from stable_baselines3.common.vec_env import VecEnv
except ImportError as e:  # pragma: no cover - exercised only without SB3
    raise ImportError(
        "flowenvs.envs.sb3 needs stable-baselines3 (and torch): install the 'rl' extra, "
        "pip install 'flowenvs[rl]'"
    ) from e

__all__ = ["SB3VecEnv", "SharedPolicyVecEnv", "ProcessVecEnv", "make_sb3_vec_env"]


def _split_infos(infos: dict, n: int, members) -> list[dict]:
    """Gymnasium vector infos (arrays with ``_key`` masks) -> one dict per member."""
    out: list[dict] = [{} for _ in range(n)]
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get("_" + key)
        for i in members:
            if mask is None or mask[i]:
                v = value[i]
                if isinstance(v, dict):
                    v = _split_infos(v, n, [i])[i]
                elif isinstance(v, np.generic):
                    v = v.item()
                out[i][key] = v
    return out


class SB3VecEnv(VecEnv):
    """Wrap a Gymnasium 1.x batched ``VectorEnv`` (next-step autoreset, ``reset_mask``
    support) as a ``stable_baselines3`` ``VecEnv`` (same-step autoreset).

    Parameters
    ----------
    venv : gymnasium.vector.VectorEnv
        A flowenvs vector env, e.g.
        ``gym.make_vec("RBCLinear-v0", num_envs=8, vectorization_mode="vector_entry_point")``.
        It must accept ``reset(options={"reset_mask": mask})``.

    Notes
    -----
    ``seed(s)`` gives member ``i`` the seed ``s + i`` at the next :meth:`reset`, as SB3's
    own vec envs.  Rewards are ``float32`` and infos plain Python scalars, as in
    ``DummyVecEnv``.  ``get_attr``/``env_method`` act on the batched env itself (its
    attributes are shared by all members), repeated once per requested index.
    """

    def __init__(self, venv):
        self.venv = venv
        n = int(venv.num_envs)
        super().__init__(n, venv.single_observation_space, venv.single_action_space)
        self.render_mode = getattr(venv, "render_mode", None)
        self.metadata = dict(getattr(venv, "metadata", {}))
        self._actions: np.ndarray | None = None

    # ---------------------------------------------------------------- VecEnv API
    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        opts = [o for o in self._options if o]
        options = None
        if opts:
            if len(opts) != self.num_envs or any(o != opts[0] for o in opts):
                raise ValueError("SB3VecEnv: reset options must be the same for every member")
            options = dict(opts[0])
        obs, infos = self.venv.reset(seed=seeds, options=options)
        self.reset_infos = _split_infos(infos, self.num_envs, range(self.num_envs))
        self._reset_seeds()
        self._reset_options()
        return np.array(obs, copy=True)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("SB3VecEnv: step_async() must come before step_wait()")
        actions, self._actions = self._actions, None
        return self.step_wait_for(actions)

    def step_wait_for(self, actions):
        """One step with ``actions``: ``(obs, rewards, dones, infos)`` as :meth:`step_wait`."""
        obs, rew, term, trunc, infos = self.venv.step(actions)
        obs = np.array(obs, copy=True)
        term = np.asarray(term, dtype=bool)
        trunc = np.asarray(trunc, dtype=bool)
        dones = term | trunc
        n = self.num_envs
        info_list = _split_infos(infos, n, range(n))
        for i in range(n):
            info_list[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
        if dones.any():
            for i in np.flatnonzero(dones):
                info_list[i]["terminal_observation"] = obs[i].copy()
            new_obs, new_infos = self.venv.reset(options={"reset_mask": dones.copy()})
            new_list = _split_infos(new_infos, n, np.flatnonzero(dones))
            for i in np.flatnonzero(dones):
                obs[i] = new_obs[i]
                self.reset_infos[i] = new_list[i]
        return obs, np.asarray(rew, dtype=np.float32).copy(), dones, info_list

    def close(self) -> None:
        self.venv.close()

    def get_images(self):
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        return list(self.venv.render())

    def render(self, mode: str | None = None):
        return super().render(mode=mode)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        idx = list(self._get_indices(indices))
        if len(idx) != self.num_envs:
            raise ValueError("SB3VecEnv: set_attr acts on the batched env, so on every member at once")
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


class SharedPolicyVecEnv(VecEnv):
    """The agents of a batched flowenvs env stacked into one SB3 ``VecEnv``: the rows are
    (member, agent) pairs, ``num_envs = members * n_agents``, so that one SB3 policy is
    trained as the shared policy of every agent (see :mod:`flowenvs.envs.multiagent`).

    Row ``b * n_agents + a`` sees agent ``a``'s local window (with its history) of member
    ``b``, sets that agent's action (shape ``(1,)``) and gets its mixed reward.  All rows
    of a member end their episode together; ``terminal_observation`` is the agent's last
    local observation.  The first row of a member carries the member's own (global)
    reward in ``info["env_reward"]`` and, when its episode ends, ``info["env_episode"] =
    {"r": return, "l": length}`` (the env's return, not the agents' mixed one).

    Parameters
    ----------
    venv : gymnasium.vector.VectorEnv
        A flowenvs batched env (``vector_entry_point``).
    window, history, local_weight, obs_scale, symmetric :
        See :class:`flowenvs.envs.multiagent.LocalView`.
    """

    def __init__(self, venv, window=None, history: int = 1, local_weight: float = 0.5, obs_scale: float = 1.0,
                 symmetric: bool = False):
        from gymnasium import spaces

        from .multiagent import LocalView

        self.inner = SB3VecEnv(venv)
        cfg = getattr(venv, "config", None) or venv.unwrapped.config
        self.view = LocalView(cfg, window=window, history=history, local_weight=local_weight, obs_scale=obs_scale,
                              symmetric=symmetric)
        b = float(cfg.observation_bound) * self.view.obs_scale
        self.members = self.inner.num_envs
        self.n_agents = self.view.n_agents
        obs_space = spaces.Box(-b, b, shape=self.view.agent_obs_shape, dtype=np.float32)
        act_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        super().__init__(self.members * self.n_agents, obs_space, act_space)
        self.render_mode = None
        self._actions = None
        self._ret = np.zeros(self.members)
        self._len = np.zeros(self.members, dtype=int)

    def _rows(self) -> np.ndarray:
        o = self.view.agent_obs()
        return o.reshape((-1,) + o.shape[2:]).copy()

    def seed(self, seed=None):
        """Member ``i`` gets ``seed + i`` at the next reset (all its agents share it)."""
        return self.inner.seed(seed)

    def reset(self):
        obs = self.inner.reset()
        self.view.reset_history(obs)
        self._ret[:] = 0.0
        self._len[:] = 0
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._rows()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.members, self.n_agents)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("SharedPolicyVecEnv: step_async() must come before step_wait()")
        obs, rew, dones, infos = self.inner.step_wait_for(self.view.assemble(self._actions))
        self._actions = None
        final = obs.copy()
        for i in np.flatnonzero(dones):
            final[i] = infos[i]["terminal_observation"]
        rewards = self.view.rewards(rew, final).astype(np.float32)
        self.view.push(final)
        A = self.n_agents
        out_infos = [{} for _ in range(self.num_envs)]
        if dones.any():
            term_rows = self.view.agent_obs()
            for i in np.flatnonzero(dones):
                trunc = infos[i].get("TimeLimit.truncated", False)
                for a in range(A):
                    out_infos[i * A + a] = {"terminal_observation": term_rows[i, a].copy(), "TimeLimit.truncated": trunc}
            self.view.reset_history(obs, members=np.flatnonzero(dones))
        self._ret += rew
        self._len += 1
        for i in range(self.members):
            out_infos[i * A]["env_reward"] = float(rew[i])
        for i in np.flatnonzero(dones):
            out_infos[i * A]["env_episode"] = {"r": float(self._ret[i]), "l": int(self._len[i])}
            self._ret[i], self._len[i] = 0.0, 0
        return self._rows(), rewards.reshape(-1), np.repeat(dones, A), out_infos

    def close(self) -> None:
        self.inner.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        value = getattr(self.inner.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise NotImplementedError("SharedPolicyVecEnv: set_attr is not supported")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        result = getattr(self.inner.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return [None] * self.num_envs


def _worker(remote, parent_remote, fn_wrapper) -> None:
    parent_remote.close()  # (a multiprocessing child: its steps keep to one thread, core.threads)
    venv = fn_wrapper.var()
    try:
        while True:
            cmd, data = remote.recv()
            if cmd == "step":
                venv.step_async(data)
                remote.send(venv.step_wait())
            elif cmd == "reset":
                remote.send(venv.reset())
            elif cmd == "seed":
                remote.send(venv.seed(data))
            elif cmd == "attr":  # an attribute of the VecEnv itself
                remote.send(getattr(venv, data))
            elif cmd == "get_attr":  # an attribute of the env behind it
                remote.send(venv.get_attr(data)[0])
            elif cmd == "close":
                venv.close()
                remote.close()
                break
    except KeyboardInterrupt:  # pragma: no cover
        pass


class ProcessVecEnv(VecEnv):
    """Several SB3 ``VecEnv`` (e.g. :class:`SB3VecEnv` or :class:`SharedPolicyVecEnv` of a
    batched env) each in its own process, concatenated into one: the way to train on all
    cores with the batched envs (SB3's ``SubprocVecEnv`` holds one single env per process).

    ``make_fns``: callables ``() -> VecEnv``, one per worker (pickled with cloudpickle);
    rows are worker 0's, then worker 1's, ...  ``seed(s)``: worker ``w`` gets
    ``s + w * seed_stride`` (its members ``+ i`` on top), so that workers never share a
    start (nor, with the default stride, do the training seeds of ``baselines/train.py``,
    1000 apart).
    """

    def __init__(self, make_fns, start_method: str = "forkserver", seed_stride: int = 100_000):
        import multiprocessing as mp

        from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper

        ctx = mp.get_context(start_method)
        self.remotes, self.processes = [], []
        for fn in make_fns:
            remote, work_remote = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(work_remote, remote, CloudpickleWrapper(fn)), daemon=True)
            proc.start()
            work_remote.close()
            self.remotes.append(remote)
            self.processes.append(proc)
        sizes = []
        for r in self.remotes:
            r.send(("attr", "num_envs"))
            sizes.append(r.recv())
        self.remotes[0].send(("attr", "observation_space"))
        obs_space = self.remotes[0].recv()
        self.remotes[0].send(("attr", "action_space"))
        act_space = self.remotes[0].recv()
        self.sizes = sizes
        self._bounds = np.cumsum([0] + sizes)
        super().__init__(int(sum(sizes)), obs_space, act_space)
        self._closed = False
        self.seed_stride = int(seed_stride)

    def seed(self, seed=None):
        if seed is None:
            return [None] * self.num_envs
        out = []
        for w, r in enumerate(self.remotes):
            r.send(("seed", int(seed) + self.seed_stride * w))
            out += list(r.recv())
        return out

    def reset(self):
        for r in self.remotes:
            r.send(("reset", None))
        obs = np.concatenate([r.recv() for r in self.remotes])
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions) -> None:
        actions = np.asarray(actions)
        for w, r in enumerate(self.remotes):
            r.send(("step", actions[self._bounds[w] : self._bounds[w + 1]]))

    def step_wait(self):
        res = [r.recv() for r in self.remotes]
        obs = np.concatenate([x[0] for x in res])
        rew = np.concatenate([x[1] for x in res])
        dones = np.concatenate([x[2] for x in res])
        infos = [i for x in res for i in x[3]]
        return obs, rew, dones, infos

    def close(self) -> None:
        if self._closed:
            return
        for r in self.remotes:
            r.send(("close", None))
        for p in self.processes:
            p.join()
        self._closed = True

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        self.remotes[0].send(("get_attr", attr_name))
        value = self.remotes[0].recv()
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise NotImplementedError("ProcessVecEnv: set_attr is not supported")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise NotImplementedError("ProcessVecEnv: env_method is not supported")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return [None] * self.num_envs


def make_sb3_vec_env(env_id: str, num_envs: int = 1, seed: int | None = None, **kwargs) -> VecEnv:
    """An SB3 ``VecEnv`` of ``num_envs`` members of ``env_id``: the batched
    ``vector_entry_point`` wrapped in :class:`SB3VecEnv` when the id has one, else SB3's
    ``DummyVecEnv`` over single envs.  ``seed``: member ``i`` gets ``seed + i`` at the
    first reset."""
    import gymnasium as gym

    spec = gym.spec(env_id)
    if spec.vector_entry_point is not None:
        venv: VecEnv = SB3VecEnv(
            gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
        )
    else:
        from stable_baselines3.common.vec_env import DummyVecEnv

        venv = DummyVecEnv([lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)])
    if seed is not None:
        venv.seed(seed)
    return venv
