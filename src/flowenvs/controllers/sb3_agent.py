"""A trained stable-baselines3 model as an agent beside the reference controllers.

:class:`SB3Agent` wraps a model (PPO, SAC, TD3, ...) and, when it was trained under
``VecNormalize``, the saved observation statistics, and offers the same
``predict(obs, state=None, episode_start=None, deterministic=True)`` as every
:class:`~flowenvs.controllers.base.Controller`, on one observation or a batch.  So
``flowenvs run``/``flowenvs benchmark`` and SB3's ``evaluate_policy`` treat trained
models and controllers alike.

A results folder written by ``baselines/train.py`` holds ``model.zip``,
``vecnormalize.pkl`` and ``config.yaml`` (with the algorithm); :meth:`SB3Agent.load`
takes the folder or the ``model.zip`` path.  stable-baselines3 is imported only on
loading (the ``rl`` extra).

A policy that is affine in its observation (ARS's linear policy, a PPO or A2C actor without
hidden layers, deterministic) acts in float64 here, its observation normalisation and clips
included (:meth:`SB3Agent.affine_law`): the float32 arithmetic of torch would bound what it can
resolve near the state it holds (about 1e-7 of its action at zero readings), and a learned law
that holds conduction would stop seeing perturbations below that and drift on them.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np

__all__ = ["SB3Agent", "SharedPolicyAgent", "ALGOS"]

ALGOS = ("ppo", "sac", "td3", "a2c", "ddpg", "ars", "tqc", "recurrentppo")
"""Algorithm names that :meth:`SB3Agent.load` knows (lower case): stable-baselines3's and
sb3-contrib's (ARS, TQC, RecurrentPPO)."""

_CONTRIB = {"ars": "ARS", "tqc": "TQC", "recurrentppo": "RecurrentPPO"}


def _algo_class(name: str):
    try:
        import stable_baselines3 as sb3
    except ImportError as e:
        raise ImportError(
            "loading a trained model needs stable-baselines3: install the 'rl' extra, "
            "pip install 'flowenvs[rl]'"
        ) from e
    name = name.lower()
    if name not in ALGOS:
        raise ValueError(f"unknown algorithm {name!r}; known: {ALGOS}")
    if name in _CONTRIB:
        try:
            import sb3_contrib
        except ImportError as e:
            raise ImportError(f"loading a {name} model needs sb3-contrib: pip install 'flowenvs[rl]'") from e
        return getattr(sb3_contrib, _CONTRIB[name])
    return getattr(sb3, name.upper())


class SB3Agent:
    """A trained SB3 model (plus optional ``VecNormalize`` statistics) as an agent.

    Parameters
    ----------
    model : stable_baselines3.common.base_class.BaseAlgorithm
    obs_normalizer : stable_baselines3.common.vec_env.VecNormalize, optional
        Only its observation statistics are used (``normalize_obs``); no env is needed.
    name : str, optional
        Label in tables (default the model's class name).
    config : dict, optional
        The training record (``config.yaml``), kept for reference.
    """

    def __init__(self, model, obs_normalizer=None, name: str | None = None, config: dict | None = None):
        self.model = model
        self.obs_normalizer = obs_normalizer
        self.name = name or type(model).__name__.lower()
        self.config = dict(config or {})
        self.obs_shape = tuple(model.observation_space.shape)
        self.action_shape = tuple(model.action_space.shape)
        self.action_gain = 1.0
        self.use_affine = True
        """Let an affine policy act in float64 (:meth:`affine_law`); False: always through torch."""
        self._affine = None  # the policy's linear layer, when it acts as an affine law
        self._affine_checked = False

    ACTION_BOUNDS = ("a_max", "theta_max")
    """Env settings that turn the normalised action into a physical one (wall velocity,
    wall temperature): ``physical = action * bound``."""

    def match_action_bound(self, env) -> None:
        """Make the model act in the physical units it was trained in on an env with another
        action bound: actions times ``bound_trained / bound_env`` (:attr:`action_gain`),
        clipped to the env's ``[-1, 1]`` (an env with a smaller bound saturates them)."""
        trained = (self.config.get("env_config") or {})
        u = getattr(env, "unwrapped", env)
        cfg = getattr(u, "config", None)
        for key in self.ACTION_BOUNDS:
            if key in trained and cfg is not None and hasattr(cfg, key):
                self.action_gain = float(trained[key]) / float(getattr(cfg, key))
                return

    def _scale(self, action):
        if self.action_gain == 1.0:
            return action
        a = np.asarray(action)
        if a.dtype != np.float64:
            return np.clip(a.astype(np.float32) * np.float32(self.action_gain), -1.0, 1.0)
        return np.clip(a * self.action_gain, -1.0, 1.0)

    def affine_law(self):
        """``(W, b)`` (float64, the policy's present parameters) when the deterministic policy is
        an affine map of the normalised observation, ``action = clip(W o + b)`` with ``o`` the
        observation normalised and clipped as ``VecNormalize`` does: ARS's linear policy (no tanh),
        a PPO or A2C actor without hidden layers (no state-dependent exploration).  Else ``None``
        (the policy then acts through torch, in float32).  Whether it is affine is decided once,
        from the layers and a check against the policy's own float32 actions on random
        observations (to float32 rounding); a mismatch means the affine form is not used."""
        if not self.use_affine:
            return None
        if not self._affine_checked:
            self._affine_checked = True
            net = self._affine_layer()
            if net is not None:
                o = np.random.default_rng(0).standard_normal((16,) + tuple(self.model.observation_space.shape))
                want = np.asarray(self.model.predict(o.astype(np.float32), deterministic=True)[0], dtype=np.float64)
                got = self._affine_act(self._parameters(net), o)
                if np.abs(got - want).max() <= 1e-5 * max(1.0, np.abs(want).max()):
                    self._affine = net
        return None if self._affine is None else self._parameters(self._affine)

    @staticmethod
    def _parameters(net):
        W = net.weight.detach().cpu().numpy().astype(np.float64)
        return W, (np.zeros(W.shape[0]) if net.bias is None else net.bias.detach().cpu().numpy().astype(np.float64))

    def _affine_layer(self):
        """The policy's one linear layer from observations to actions, or None."""
        import torch.nn as nn
        from gymnasium import spaces

        m, pol = self.model, getattr(self.model, "policy", None)
        if pol is None or not isinstance(m.action_space, spaces.Box) or not isinstance(m.observation_space, spaces.Box):
            return None
        if getattr(pol, "squash_output", False) or getattr(pol, "use_sde", False) or hasattr(pol, "lstm_actor"):
            return None
        if type(getattr(pol, "features_extractor", None)).__name__ != "FlattenExtractor":
            return None
        net = getattr(pol, "action_net", None)
        if hasattr(pol, "mlp_extractor"):  # PPO / A2C: latent_pi -> action_net
            if len(list(pol.mlp_extractor.policy_net.children())) != 0:
                return None
        elif type(pol).__name__.startswith("ARS"):
            layers = list(net.children()) if isinstance(net, nn.Sequential) else [net]
            if len(layers) != 1:
                return None
            net = layers[0]
        else:
            return None
        return net if isinstance(net, nn.Linear) else None

    def _affine_act(self, law, obs):
        """``law`` on observations already normalised, ``(B, *obs_shape)`` float64."""
        W, b = law
        space = self.model.action_space
        a = obs.reshape(obs.shape[0], -1) @ W.T + b
        return np.clip(a, space.low.astype(np.float64), space.high.astype(np.float64)).reshape(
            (obs.shape[0],) + tuple(space.shape))

    def _normalize64(self, obs):
        """``VecNormalize.normalize_obs`` in float64 (SB3's rounds its result to float32; its
        float64 helper ``_normalize_obs`` is private, so the one line is restated here)."""
        vn = self.obs_normalizer
        obs = np.asarray(obs, dtype=np.float64)
        if vn is None or not getattr(vn, "norm_obs", True):
            return obs
        return np.clip((obs - vn.obs_rms.mean) / np.sqrt(vn.obs_rms.var + vn.epsilon), -vn.clip_obs, vn.clip_obs)

    def _policy_actions(self, obs, state=None, episode_start=None, deterministic=True):
        """The model's actions on raw observations (one or a batch): float64 through
        :meth:`affine_law` for a deterministic affine policy, else SB3's ``predict`` (float32)."""
        law = self.affine_law() if deterministic and state is None else None
        if law is not None:
            o = self._normalize64(obs)
            single = o.shape == tuple(self.model.observation_space.shape)
            a = self._affine_act(law, o[None] if single else o)
            return (a[0] if single else a), None
        obs = np.asarray(obs, dtype=np.float32)
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs).astype(np.float32)
        action, state = self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
        return np.asarray(action, dtype=np.float32), state

    # ---------------------------------------------------------------- loading
    @classmethod
    def load(cls, path, env=None, algo: str | None = None, device: str = "cpu", name: str | None = None):
        """Load ``model.zip`` (or a results folder holding it), the ``vecnormalize.pkl``
        beside it if there is one, and ``config.yaml`` for the algorithm name.

        ``env``: when given, its (single) observation and action spaces must match the
        model's (a ``ValueError`` says what differs), and an env whose action bound (``a_max``,
        ``theta_max``) differs from the training env's gets the trained physical actions
        (:meth:`match_action_bound`).  ``algo``: overrides the algorithm
        of ``config.yaml``; without either, each of :data:`ALGOS` is tried.
        """
        path = Path(path)
        model_path = path / "model.zip" if path.is_dir() else path
        if not model_path.is_file():
            raise FileNotFoundError(f"no trained model at {model_path}")
        folder = model_path.parent
        config: dict = {}
        cfg_path = folder / "config.yaml"
        if cfg_path.is_file():
            import yaml

            config = yaml.safe_load(cfg_path.read_text()) or {}
        algo = algo or config.get("algo")
        names = [algo] if algo else list(ALGOS)
        model, errors = None, []
        for a in names:
            try:
                model = _algo_class(a).load(str(model_path), device=device)
                algo = a
                break
            except ImportError:
                raise
            except Exception as e:  # wrong algorithm for this zip: try the next
                errors.append(f"{a}: {e}")
        if model is None:
            raise ValueError(f"could not load {model_path} with any of {names}: {'; '.join(errors)}")
        normalizer = None
        vn_path = folder / "vecnormalize.pkl"
        if vn_path.is_file():
            with open(vn_path, "rb") as f:
                normalizer = pickle.load(f)
            normalizer.training = False
        label = name or (f"{algo}:{folder.name}" if folder.name else str(algo))
        if config.get("multiagent"):
            if env is None:
                raise ValueError(f"{model_path} is a shared multi-agent policy: load it with env=")
            agent = SharedPolicyAgent(model, normalizer, env, config["multiagent"], name=label, config=config)
        else:
            agent = cls(model, normalizer, name=label, config=config)
        if env is not None:
            agent.check_env(env)
            agent.match_action_bound(env)
        return agent

    def check_env(self, env) -> None:
        """Raise ``ValueError`` unless ``env``'s single spaces match the model's."""
        u = getattr(env, "unwrapped", env)
        obs_space = getattr(u, "single_observation_space", None) or u.observation_space
        act_space = getattr(u, "single_action_space", None) or u.action_space
        if tuple(obs_space.shape) != self.obs_shape or tuple(act_space.shape) != self.action_shape:
            raise ValueError(
                f"model {self.name!r} was trained on observations {self.obs_shape} and actions "
                f"{self.action_shape}; this env has {tuple(obs_space.shape)} and {tuple(act_space.shape)}"
            )

    # ---------------------------------------------------------------- agent API
    def reset(self, seed: int | None = None) -> None:
        """Agents keep no memory between episodes (recurrent state goes through ``state``)."""

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3 ``predict`` on raw env observations (normalised here if trained so; an affine
        policy in float64, :meth:`affine_law`)."""
        action, state = self._policy_actions(np.asarray(observation), state, episode_start, deterministic)
        return self._scale(action), state

    def __call__(self, obs):
        return self.predict(obs)[0]

    def __repr__(self) -> str:
        return f"SB3Agent({self.name!r})"


class SharedPolicyAgent(SB3Agent):
    """A policy trained on :class:`flowenvs.envs.sb3.SharedPolicyVecEnv` (one policy shared
    by every actuator point, each seeing its local sensor window) as a controller of the
    single-agent env: it splits the env's observation into the agents' local views (with
    their history, kept per batch member and restarted at ``episode_start``), asks the
    policy for every agent at once and assembles the env's action.

    ``settings``: the :class:`~flowenvs.envs.multiagent.LocalView` arguments of training
    (``window``, ``history``, ``local_weight``), as ``config.yaml`` records them under
    ``multiagent``.
    """

    def __init__(self, model, obs_normalizer, env, settings: dict, name=None, config=None):
        from ..envs.multiagent import LocalView

        super().__init__(model, obs_normalizer, name=name, config=config)
        u = getattr(env, "unwrapped", env)
        self.view = LocalView(u.config, **dict(settings))
        if tuple(self.view.agent_obs_shape) != tuple(model.observation_space.shape):
            raise ValueError(
                f"model {self.name!r} was trained on local observations {tuple(model.observation_space.shape)}; "
                f"this env gives {self.view.agent_obs_shape}"
            )
        self.obs_shape = tuple(u.config.observation_shape)
        self.action_shape = tuple(u.config.action_shape)
        self._members = None

    def check_env(self, env) -> None:
        u = getattr(env, "unwrapped", env)
        if tuple(u.config.observation_shape) != self.obs_shape or tuple(u.config.action_shape) != self.action_shape:
            raise ValueError(f"model {self.name!r} was set up for another env's spaces")

    def reset(self, seed: int | None = None) -> None:
        self._members = None

    def local_gains(self, env, eps: float = 1e-3) -> np.ndarray:
        """The policy's local law as gains in physical units, linearised at zero readings
        (the conduction or laminar state): ``K`` with ``physical action = -K . y`` at every
        point, ``y`` the readings of the point's sensor rows (2D convection: theta at the
        sensor planes over Delta T; ``K[i]`` is wall temperature per unit of the reading of
        row ``i``).  Shape ``(n_rows,)`` for one action per point, ``(n_groups, n_rows)``
        for several (a channel's two walls).  A law of a wider window (``w`` points per
        horizontal direction, ``h = w // 2``) is a stencil: ``K`` then has the window's axes
        after the rows, ``(n_rows, w)`` in 2D, ``K[i, h + o]`` the gain on row ``i`` at ``o``
        sensor points to the agent's right (``action(x_j) = -sum_i,o K[i, h + o] y_i(x_{j + o})``).

        Measured by central differences of the deterministic action under a reading ``+-eps``
        (the observation normalisation and the action bound included, the bound of ``env``): on
        a whole row, uniform over the points, for window 1 (a law whose response is not the same
        at every point raises ``ValueError``); at one sensor point for a wider window, the
        response of each agent whose window holds it giving one gain (a response outside the
        window raises ``ValueError``).  A history longer than 1 (the law is then not a static
        one) or an action within ``eps`` of its bound raises ``ValueError``.  With
        :meth:`ProportionalController.law_growth` the gains give the learned law's closed-loop
        growth rate on the DNS's linear model (``scripts/rbc_learned_gains.py``).
        """
        if self.view.history != 1:
            raise ValueError(f"local_gains: the law of history {self.view.history} is not a static law "
                             "of the readings (history 1 is)")
        if not (np.isfinite(eps) and eps > 0):
            raise ValueError(f"eps must be positive, got {eps!r}")
        u = getattr(env, "unwrapped", env)
        bound = next((float(getattr(u.config, k)) for k in self.ACTION_BOUNDS if hasattr(u.config, k)), None)
        if bound is None:
            raise ValueError(f"local_gains: the env has none of the action bounds {self.ACTION_BOUNDS}")
        zero = np.zeros(self.obs_shape, np.float32)

        def act(o):
            self.reset()
            return np.asarray(self.predict(o)[0], dtype=float)

        a0 = act(zero)
        if np.abs(a0).max() > 1.0 - 10 * eps:
            raise ValueError(f"local_gains: the action at zero readings is at the bound ({a0.flat[0]:+.3f}); "
                             "the law is flat there, with no gains")
        groups = [tuple(g[0]) for g in self.view.layout.groups]  # the action index of each wall
        w, spatial = self.view.window, self.view.spatial
        h = w // 2
        if w > 1 and w > min(spatial):
            raise ValueError(f"local_gains: a window of {w} points wraps around the {min(spatial)} points of a line")
        K = np.empty((len(groups), self.obs_shape[0]) + ((w,) * len(spatial) if w > 1 else ()))
        # the agents whose window holds the point 0 and their offsets to it: agent p sees it at -p
        offsets = list(np.ndindex(*(w,) * len(spatial)))
        holders = [tuple((h - np.array(o)) % n for o, n in zip(off, spatial)) for off in offsets]
        for i in range(self.obs_shape[0]):
            o = zero.copy()
            at = (i,) if w == 1 else (i,) + (0,) * len(spatial)
            o[at] = eps
            plus = act(o)
            o[at] = -eps
            da = (plus - act(o)) * bound / (2 * eps)
            for g, idx in enumerate(groups):
                d = da[idx]
                if w == 1:
                    if np.ptp(d) > 1e-5 * max(abs(d).max(), 1e-12):
                        raise ValueError(f"local_gains: the response to row {i} differs between points "
                                         f"(spread {np.ptp(d):.3g})")
                    K[g, i] = -d.mean() + 0.0  # (no negative zeros)
                    continue
                inside = np.zeros(d.shape, bool)
                for off, p in zip(offsets, holders):
                    K[(g, i) + off] = -d[p] + 0.0
                    inside[p] = True
                if np.abs(d[~inside]).max(initial=0.0) > 1e-5 * max(abs(d).max(), 1e-12):
                    raise ValueError(f"local_gains: the response to a reading of row {i} reaches beyond "
                                     f"the window of {w} points")
        self.reset()
        return K[0] if len(groups) == 1 else K

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.shape == self.obs_shape
        if single:
            obs = obs[None]
        B = obs.shape[0]
        start = np.zeros(B, dtype=bool) if episode_start is None else np.broadcast_to(np.asarray(episode_start, dtype=bool), (B,))
        if self._members != B:
            self.view.reset_history(obs)
            self._members = B
        else:
            self.view.push(obs)
            if start.any():
                self.view.reset_history(obs, members=np.flatnonzero(start))
        rows = self.view.agent_obs()
        flat = rows.reshape((-1,) + rows.shape[2:])
        a, _ = self._policy_actions(flat, deterministic=deterministic)
        action = self._scale(self.view.assemble(np.asarray(a).reshape(B, -1)))
        return (action[0] if single else action), state
