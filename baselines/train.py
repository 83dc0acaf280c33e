"""Train a stable-baselines3 agent on a flowenvs id.

Command (from the repository root; needs the ``rl`` extra)::

    python baselines/train.py RBCLinear-v0 --algo ppo [--timesteps N] [--seed S]
        [--num-envs N] [--out results/RBCLinear-v0/ppo-seed0] [--kw KEY=VALUE ...]

Hyperparameters come from ``baselines/configs/<ENV_ID>.yaml`` (one per registered id,
with ``ppo``, ``sac``, ``td3`` (and, where tuned, ``ars``) sections; the layout is described at the top of
``RBCLinear-v0.yaml``); the command line overrides the budget, the seed, the number of
envs, env keyword arguments and hyperparameters (``--hp KEY=VALUE``).  The batched env
(``vector_entry_point``) runs under :class:`flowenvs.envs.sb3.SB3VecEnv`, with ``VecMonitor``
(raw episode returns) and, when the config asks for it, ``VecNormalize``.  ``--init DIR`` (or the config's ``init_from``)
starts from the policy of an earlier run instead of a fresh one (a curriculum, for example
in Ra: :func:`warm_start`).

Writes into ``--out`` (default ``results/<ENV_ID>/<algo>-seed<S>``):

- ``model.zip``: the SB3 model; ``vecnormalize.pkl``: the observation/return statistics;
- ``config.yaml``: env id, env kwargs (given and resolved), algorithm, hyperparameters,
  seed, budget, package version, git commit, wall time and a final evaluation
  (deterministic mean return over ``--eval-episodes`` held-out initial states, with the
  zero-control return on the same states);
- ``curve.csv`` and ``curve.png``: the training curve (return of every finished training
  episode against the timestep, with its running mean).

Load the result anywhere a controller goes: ``flowenvs benchmark --model PATH`` or
``flowenvs.controllers.sb3_agent.SB3Agent.load(PATH)``.  Cost: the RBCLinear-v0 PPO
default (30k steps) takes about 20 s on 2 busy cores.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import functools  # noqa: E402
import csv  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from flowenvs.agents import parse_kwargs  # noqa: E402  (the CLI's KEY=VALUE parsing)

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ALGOS = ("ppo", "sac", "td3", "ars")
"""Algorithms of ``--algo``: stable-baselines3's PPO, SAC, TD3 and sb3-contrib's ARS
(augmented random search, a linear policy searched in parameter space)."""
TRAIN_SEEDS_FROM = 1_000_000
"""Training with ``--seed S`` resets member ``i`` first with the env seed
``TRAIN_SEEDS_FROM + 1000 S + i`` (then each member's own stream goes on), so no training
episode starts where the benchmark's evaluation seeds (0, 1, 2, ...) or this script's
final evaluation (``10000 + S ...``) do."""
_SECTION_KEYS = ("timesteps", "num_envs", "vecnormalize", "env_kwargs", "multiagent", "common_starts", "init_from",
                 "init_std")


# ----------------------------------------------------------------------------- config
def load_config(env_id: str, algo: str, path: str | Path | None = None) -> dict:
    """The resolved training config of ``env_id`` and ``algo``: ``env_kwargs``,
    ``num_envs``, ``timesteps``, ``vecnormalize`` (dict or None) and ``hyperparams``."""
    import yaml

    path = Path(path) if path is not None else CONFIG_DIR / f"{env_id}.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"no config for {env_id}: expected {path}")
    raw = yaml.safe_load(path.read_text()) or {}
    if algo not in raw:
        raise ValueError(f"{path} has no {algo!r} section (has {sorted(k for k in raw if k in ALGOS)})")
    sec = dict(raw[algo])
    cfg = {
        "env_kwargs": dict(raw.get("env_kwargs") or {}),
        "num_envs": int(raw.get("num_envs", 1)),
        "timesteps": int(raw.get("timesteps", 10_000)),
        "vecnormalize": raw.get("vecnormalize", None),
        "multiagent": raw.get("multiagent", None),
        "common_starts": bool(raw.get("common_starts", False)),
        "init_from": raw.get("init_from", None),
        "init_std": raw.get("init_std", None),
    }
    for k in _SECTION_KEYS:
        if k in sec:
            v = sec.pop(k)
            cfg[k] = {**cfg["env_kwargs"], **(v or {})} if k == "env_kwargs" else v
    cfg["num_envs"] = int(cfg["num_envs"])
    cfg["timesteps"] = int(cfg["timesteps"])
    if cfg["vecnormalize"] is True:
        cfg["vecnormalize"] = {}
    elif not cfg["vecnormalize"]:
        cfg["vecnormalize"] = None
    cfg["multiagent"] = dict(cfg["multiagent"]) if cfg["multiagent"] else None
    cfg["common_starts"] = bool(cfg["common_starts"])
    if cfg["common_starts"] and algo != "ars":
        raise ValueError(f"{path}: common_starts is for ARS (its candidates of one update), not {algo!r}")
    if cfg["init_from"] is not None:  # relative to the config file, like a path written beside it
        src = Path(str(cfg["init_from"])).expanduser()  # (or a shipped model's name, where no such folder is)
        if src.is_absolute() or (path.parent / src.parent).is_dir():
            cfg["init_from"] = str(src if src.is_absolute() else (path.parent / src).resolve())
    cfg["hyperparams"] = sec
    cfg["config_file"] = str(path)
    return cfg


def _activation(name):
    import torch.nn as nn

    table = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU, "gelu": nn.GELU}
    if not isinstance(name, str):
        return name
    if name.lower() not in table:
        raise ValueError(f"unknown activation_fn {name!r}; known: {sorted(table)}")
    return table[name.lower()]


SCHEDULED = ("learning_rate", "delta_std", "clip_range")
"""Hyperparameters that may be given as a schedule (SB3 takes a float or a function of the
remaining progress for these)."""


def schedule(value, key: str = "learning_rate"):
    """A float, or ``{linear: [start, end]}``: SB3's ``LinearSchedule`` from ``start`` at the
    beginning of training to ``end`` at its end (for example ARS's ``learning_rate`` and
    ``delta_std``: large steps away from the source law, small ones near the optimum)."""
    if not isinstance(value, dict):
        return value
    from stable_baselines3.common.utils import LinearSchedule

    if set(value) != {"linear"} or len(value["linear"]) != 2:
        raise ValueError(f"{key}: a schedule is {{linear: [start, end]}}, got {value!r}")
    start, end = (float(v) for v in value["linear"])
    if not (np.isfinite(start) and np.isfinite(end) and start > 0 and end > 0):
        raise ValueError(f"{key}: the linear schedule's start and end must be positive, got {value!r}")
    return LinearSchedule(start, end, 1.0)


def build_hyperparams(hp: dict, action_space) -> dict:
    """YAML hyperparameters -> SB3 constructor kwargs (activation by name, action noise,
    :func:`schedule` for the keys of :data:`SCHEDULED`)."""
    hp = copy.deepcopy(hp)
    for key in SCHEDULED:
        if key in hp:
            hp[key] = schedule(hp[key], key)
    pk = hp.get("policy_kwargs")
    if pk and "activation_fn" in pk:
        pk["activation_fn"] = _activation(pk["activation_fn"])
    noise = hp.pop("action_noise", None)
    if noise:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        kind = noise.get("type", "normal")
        sigma = float(noise.get("sigma", 0.1)) * np.ones(action_space.shape)
        mean = np.zeros(action_space.shape)
        if kind == "normal":
            hp["action_noise"] = NormalActionNoise(mean, sigma)
        elif kind == "ornstein_uhlenbeck":
            hp["action_noise"] = OrnsteinUhlenbeckActionNoise(mean, sigma)
        else:
            raise ValueError(f"unknown action_noise type {kind!r} (normal, ornstein_uhlenbeck)")
    return hp


# ----------------------------------------------------------------------------- callbacks
def make_callbacks(total: int, progress: bool = True):
    """``(tqdm progress callback, training-curve callback)``.

    SB3's own ``progress_bar=True`` needs ``rich`` as well as tqdm; this one needs only
    tqdm (a core dependency of flowenvs).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class TqdmCallback(BaseCallback):
        def __init__(self):
            super().__init__()
            self.bar = None

        def _on_training_start(self):
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, desc="training", unit="step", disable=not progress, dynamic_ncols=True)

        def _on_step(self):
            infos = self.locals.get("infos", [])
            key = "env_episode" if any("env_reward" in i for i in infos) else "episode"
            rets = [i[key]["r"] for i in infos if key in i]
            if rets:
                self.bar.set_postfix(ret=f"{np.mean(rets):.4g}", refresh=False)
            self.bar.update(min(self.num_timesteps, total) - self.bar.n)  # redraws at most 10/s
            return True

        def _on_training_end(self):
            self.bar.update(min(self.num_timesteps, total) - self.bar.n)
            self.bar.close()

    class CurveCallback(BaseCallback):
        """Every finished training episode (VecMonitor's ``info["episode"]``)."""

        def __init__(self):
            super().__init__()
            self.rows: list[tuple] = []
            self.t0 = time.perf_counter()

        def _on_step(self):
            infos = self.locals.get("infos", [])
            # a shared multi-agent policy: the env's own return (SharedPolicyVecEnv), not
            # every agent's mixed one
            key = "env_episode" if any("env_reward" in i for i in infos) else "episode"
            for info in infos:
                ep = info.get(key)
                if ep is not None:
                    self.rows.append((self.num_timesteps, float(ep["r"]), int(ep["l"]), time.perf_counter() - self.t0))
            return True

        def _on_rollout_end(self):
            # ARS (sb3-contrib) evaluates its candidates through evaluate_policy, which
            # passes no infos to the callback: take each candidate's episode from the
            # model's episode buffer (refilled at every update)
            if "ARS" in type(self.model).__name__:  # sb3-contrib's ARS or its common-starts form
                now = time.perf_counter() - self.t0
                for ep in self.model.ep_info_buffer:
                    self.rows.append((self.num_timesteps, float(ep["r"]), int(ep["l"]), now))

    return TqdmCallback(), CurveCallback()


# ----------------------------------------------------------------------------- outputs
def write_curve(rows, out: Path, title: str, zero_return: float | None = None):
    with open(out / "curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["timestep", "episode_return", "episode_length", "wall_s"])
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    if rows:
        t = np.array([r[0] for r in rows])
        ret = np.array([r[1] for r in rows])
        ax.plot(t, ret, ".", ms=2, alpha=0.3, color="C0", label="episode")
        k = max(1, min(50, len(ret) // 10))
        run = np.convolve(ret, np.ones(k) / k, mode="valid")
        ax.plot(t[k - 1 :], run, "-", color="C0", label=f"running mean ({k})")
    if zero_return is not None:
        ax.axhline(zero_return, color="k", ls="--", lw=1, label="zero control (eval)")
    ax.set_xlabel("timestep")
    ax.set_ylabel("episode return (training, stochastic policy)")
    ax.set_title(title)
    if rows and np.all(ret < 0) and ret.min() / min(ret.max(), -1e-12) > 100:
        ax.set_yscale("symlog")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=120)
    plt.close(fig)


def evaluate(env_id: str, env_kwargs: dict, policy, n: int, seed: int) -> np.ndarray:
    """Deterministic returns of ``policy(obs batch) -> actions`` over ``n`` initial states
    (seeds ``seed .. seed + n - 1``), one batched episode."""
    from flowenvs.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(env_id, num_envs=n, seed=seed, **env_kwargs)
    obs = venv.reset()
    ret = np.zeros(n)
    done = np.zeros(n, dtype=bool)
    while not done.all():
        obs, r, d, _ = venv.step(policy(obs))
        ret += np.where(done, 0.0, r)
        done |= d
    venv.close()
    return ret


def _yaml_safe(x):
    if isinstance(x, dict):
        return {str(k): _yaml_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_yaml_safe(v) for v in x]
    if isinstance(x, (np.generic,)):
        return x.item()
    if isinstance(x, bool) or x is None:
        return x
    for t in (str, int, float):  # plain types only (torch's version is a str subclass)
        if isinstance(x, t):
            return t(x)
    return repr(x)


# ----------------------------------------------------------------------------- train
def _env_config(env_id: str, kwargs: dict):
    import gymnasium as gym

    import flowenvs  # noqa: F401

    return gym.make(env_id, **kwargs).unwrapped.config


def _make_vec(env_id: str, n_envs: int, kwargs: dict, multiagent: dict | None):
    """The SB3 VecEnv of one process: the batched env, or its agents for a shared policy."""
    import gymnasium as gym

    import flowenvs  # noqa: F401
    from flowenvs.envs.sb3 import SharedPolicyVecEnv, make_sb3_vec_env

    if multiagent:
        return SharedPolicyVecEnv(
            gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **kwargs), **multiagent
        )
    return make_sb3_vec_env(env_id, num_envs=n_envs, **kwargs)


def warm_start(model, venv, source: str | Path, algo: str, std: float | None = None,
               multiagent: dict | None = None) -> dict:
    """Start ``model`` from the policy of an earlier run (a curriculum: for example the
    learner trained at Ra 1e4 continued at 1.5e4).

    ``source``: a results folder (``model.zip``, ``config.yaml``, and ``vecnormalize.pkl``
    where the run normalised), or a shipped model by its name ``ENV_ID/NAME``
    (``flowenvs.benchmark_episodes.source_folder``; the record then names it so, not by this
    machine's path).  Its algorithm, observation and action spaces and policy parameters must
    match ``model``'s (a ``ValueError`` says what differs), except that an ARS run may start from
    a PPO source whose actor is linear (``net_arch: {pi: []}``): its mean action, weights and bias, is ARS's ``LinearPolicy`` with ``with_bias: true`` (both clip to
    the bound), so the search over the law's parameters starts from the law PPO learned; its parameters
    replace ``model``'s, and its observation and return statistics those of ``venv`` (a
    ``VecNormalize`` exactly when the source has one), so the first update starts from the
    source's very law.  ``std``: the exploration (the action std of a Gaussian policy, PPO's
    ``log_std``) to restart from instead of the source's; a converged source has little left
    (PPO then moves its mean by a fraction of that std per update: a few 1e-3 of the action
    bound).  ``multiagent``: this run's shared-policy settings; a linear law may then start from a
    source of a narrower sensor window (the same rows and history): its weights at the window's
    centre, zeros beside, the new points' normalisation that of the centre
    (:func:`_window_widening`), so the wider law starts as the source's and the search can use
    the neighbours; into a symmetric window (``multiagent: {symmetric: true}``) a linear law of a
    window no wider goes in as its part symmetric about the agent, itself where it has no other
    (:func:`_symmetric_fold`).  Returns the record kept in ``config.yaml``: the source's path, env kwargs,
    budget (SB3 steps, env steps, wall time), seed and evaluation, ``std``, and the source's own
    ``init_from`` (so the chain of a curriculum and its whole budget stay on record), and
    ``window`` (the source's and this run's) where the window was widened or folded, with
    ``symmetric`` (the source's and this run's) where it was folded."""
    import pickle

    import yaml
    from stable_baselines3.common.vec_env import VecNormalize

    from flowenvs.benchmark_episodes import shipped_name, source_folder

    src = source_folder(source)
    if not (src / "model.zip").is_file() or not (src / "config.yaml").is_file():
        raise FileNotFoundError(f"init_from: {src} must be a results folder with model.zip and config.yaml, "
                                "or a shipped model ENV_ID/NAME")
    rec = yaml.safe_load((src / "config.yaml").read_text()) or {}
    linear_ppo_to_ars = rec.get("algo") == "ppo" and algo == "ars"
    if rec.get("algo") != algo and not linear_ppo_to_ars:
        raise ValueError(f"init_from: {src} was trained with {rec.get('algo')!r}, this run is {algo!r}")
    from stable_baselines3 import PPO

    old = (PPO if linear_ppo_to_ars else type(model)).load(str(src / "model.zip"), device=model.device)
    if old.action_space.shape != model.action_space.shape:
        raise ValueError(f"init_from: {src} has the action_space shape {old.action_space.shape}, "
                         f"this run {model.action_space.shape}")
    vn_path = src / "vecnormalize.pkl"
    if isinstance(venv, VecNormalize) != vn_path.is_file():
        raise ValueError(f"init_from: {src} {'has' if vn_path.is_file() else 'has no'} vecnormalize.pkl, "
                         f"this run {'normalises' if isinstance(venv, VecNormalize) else 'does not'}")
    stats = None
    if vn_path.is_file():
        with open(vn_path, "rb") as fh:
            stats = pickle.load(fh)
    widen = fold = None
    if old.observation_space.shape != model.observation_space.shape:
        args = (src, rec.get("multiagent"), multiagent, old.observation_space.shape, model.observation_space.shape)
        if (multiagent or {}).get("symmetric"):
            fold = _symmetric_fold(*args)
        else:
            widen = _window_widening(*args)
    mine, theirs = model.policy.state_dict(), old.policy.state_dict()
    if linear_ppo_to_ars:  # a linear PPO actor (net_arch pi: []) is ARS's linear policy with a bias
        if any(k.startswith("mlp_extractor.policy_net") for k in theirs):
            raise ValueError(f"init_from: {src} has a PPO actor with hidden layers; ARS starts only from a "
                             "linear one (net_arch pi: [])")
        if set(mine) != {"action_net.0.weight", "action_net.0.bias"}:
            raise ValueError("init_from: an ARS run from a PPO source needs the linear policy with a bias "
                             "(policy: LinearPolicy, policy_kwargs: {with_bias: true})")
        theirs = {"action_net.0.weight": theirs["action_net.weight"], "action_net.0.bias": theirs["action_net.bias"]}
    if widen is not None or fold is not None:
        if set(mine) != {"action_net.0.weight", "action_net.0.bias"}:
            raise ValueError(f"init_from: {src} has another sensor window than this run's: only a linear law "
                             "(ARS's LinearPolicy, or a PPO actor without hidden layers into it) can start there")
    if widen is not None:
        theirs = dict(theirs, **{"action_net.0.weight": widen(theirs["action_net.0.weight"], fill=0.0)})
    if fold is not None:  # the law and its observation statistics are mapped together
        import torch

        n_in = int(np.prod(old.observation_space.shape))
        mean = stats.obs_rms.mean if stats is not None else np.zeros(n_in)
        var = stats.obs_rms.var if stats is not None else np.ones(n_in)
        eps = float(venv.epsilon) if stats is not None else 0.0
        W, b, mean, var = fold(theirs["action_net.0.weight"].detach().cpu().numpy().astype(np.float64),
                               theirs["action_net.0.bias"].detach().cpu().numpy().astype(np.float64), mean, var, eps)
        theirs = {"action_net.0.weight": torch.as_tensor(W, dtype=theirs["action_net.0.weight"].dtype),
                  "action_net.0.bias": torch.as_tensor(b, dtype=theirs["action_net.0.bias"].dtype)}
        if stats is not None:
            stats.obs_rms.mean = mean.reshape(venv.obs_rms.mean.shape)
            stats.obs_rms.var = var.reshape(venv.obs_rms.var.shape)
    if set(mine) != set(theirs) or any(mine[k].shape != theirs[k].shape for k in mine):
        raise ValueError(f"init_from: the policy of {src} does not match this run's (another policy or net_arch)")
    model.policy.load_state_dict(theirs)
    if getattr(model, "weights", None) is not None:  # ARS searches from its own copy of the parameters
        import torch

        model.weights = torch.nn.utils.parameters_to_vector(model.policy.parameters()).detach()
    if std is not None:
        log_std = getattr(model.policy, "log_std", None)
        if log_std is None or not float(std) > 0:
            raise ValueError(f"init_std needs a positive std and a policy with log_std (PPO), got {std!r}")
        import torch

        with torch.no_grad():
            log_std.fill_(float(np.log(float(std))))
    if stats is not None:
        if widen is not None:
            stats.obs_rms.mean = widen(stats.obs_rms.mean, fill=None).reshape(venv.obs_rms.mean.shape)
            stats.obs_rms.var = widen(stats.obs_rms.var, fill=None).reshape(venv.obs_rms.var.shape)
        if stats.obs_rms.mean.shape != venv.obs_rms.mean.shape:
            raise ValueError(f"init_from: {src}'s observation statistics have the shape "
                             f"{stats.obs_rms.mean.shape}, this run's {venv.obs_rms.mean.shape}")
        venv.obs_rms, venv.ret_rms = copy.deepcopy(stats.obs_rms), copy.deepcopy(stats.ret_rms)
    out = {"path": shipped_name(src) or str(src), "env_kwargs": rec.get("env_kwargs"),
           "timesteps": rec.get("timesteps"),
           "env_steps": rec.get("env_steps"), "wall_s": rec.get("wall_s"), "seed": rec.get("seed"),
           "evaluation": rec.get("evaluation"), "std": std, "init_from": rec.get("init_from")}
    if widen is not None or fold is not None:
        out["window"] = [int((rec.get("multiagent") or {}).get("window")), int(multiagent["window"])]
    if fold is not None:
        out["symmetric"] = [bool((rec.get("multiagent") or {}).get("symmetric", False)), True]
    return out


def _symmetric_fold(src, theirs: dict | None, mine: dict | None, shape_old: tuple, shape_new: tuple):
    """The map of a linear shared law and its observation statistics into this run's symmetric
    window (``multiagent: {symmetric: true}``, :class:`~flowenvs.envs.multiagent.LocalView`: per
    row the own reading, then the means of the pairs 1, 2, ... points away), from a source of the
    same rows and history and a window no wider, or ``ValueError``.

    The returned ``fold(weight, bias, mean, var, eps)`` gives ``(weight, bias, mean, var)`` of this
    run: the source's law, written on the raw readings as ``sum_o c_o y_o + b`` (``c_o = W_o /
    sqrt(var_o + eps)``, ``b`` the bias less ``sum_o c_o mean_o``), becomes the law with the
    coefficient ``c_-p + c_p`` on the mean of the pair ``p`` points away: the source's law itself
    for a source of window 1 or of a symmetric window, its part symmetric about the agent for any
    other (the part that a mirror reverses is dropped).  The folded features' statistics are the
    means of the two sides', those of new pairs the centre's (every point of a window sees the same
    field, shifted); the weights and the bias follow from them so that the law on the raw readings
    is exactly that one."""
    what = f"init_from: {src} has the observation shape {tuple(shape_old)}, this run {tuple(shape_new)}"
    if not (theirs and mine):
        raise ValueError(what)
    w_old, w_new = int(theirs.get("window") or 0), int(mine.get("window") or 0)
    sym_old = bool(theirs.get("symmetric", False))
    h_old, h_new = w_old // 2, w_new // 2
    f_old = h_old + 1 if sym_old else w_old
    rows = shape_old[0] if len(shape_old) == 2 else None
    if not (len(shape_old) == 2 and len(shape_new) == 2 and int(theirs.get("history", 1)) == int(mine.get("history", 1))
            and shape_new[0] == rows and w_new >= w_old >= 1 and tuple(shape_old[1:]) == (f_old,)
            and tuple(shape_new[1:]) == (h_new + 1,)):
        raise ValueError(what + " (a symmetric window may start from a source of the same sensor rows and "
                         "history and a window no wider, in one horizontal direction)")

    def fold(weight, bias, mean, var, eps):
        n_out = weight.shape[0]
        W = weight.reshape(n_out, rows, f_old)
        m, v = np.asarray(mean, float).reshape(rows, f_old), np.asarray(var, float).reshape(rows, f_old)
        c = W / np.sqrt(v + eps)
        b = bias - (c * m).sum(axis=(1, 2))
        C = np.zeros((n_out, rows, h_new + 1))
        M, V = np.empty((rows, h_new + 1)), np.empty((rows, h_new + 1))
        if sym_old:
            C[..., :f_old], M[:, :f_old], V[:, :f_old] = c, m, v
        else:
            C[..., 0], M[:, 0], V[:, 0] = c[..., h_old], m[:, h_old], v[:, h_old]
            for p in range(1, h_old + 1):
                C[..., p] = c[..., h_old - p] + c[..., h_old + p]
                M[:, p] = 0.5 * (m[:, h_old - p] + m[:, h_old + p])
                V[:, p] = 0.5 * (v[:, h_old - p] + v[:, h_old + p])
        M[:, h_old + 1:], V[:, h_old + 1:] = M[:, :1], V[:, :1]
        return (C * np.sqrt(V + eps)).reshape(n_out, -1), b + (C * M).sum(axis=(1, 2)), M.reshape(-1), V.reshape(-1)

    return fold


def _window_widening(src, theirs: dict | None, mine: dict | None, shape_old: tuple, shape_new: tuple):
    """The map of a shared local policy's observation-wise arrays from the source's sensor window to
    this run's wider one (``init_from`` across windows), or ``ValueError`` where the two runs'
    observations differ otherwise.

    An agent's observation is ``(history * rows,) + (window,) * d`` (:class:`~flowenvs.envs.multiagent.LocalView`,
    ``d`` the horizontal directions), the window centred on the agent.  The returned
    ``widen(array, fill)`` places the source's values at the centre of the wider window: with a
    ``fill`` (0 for the policy's weights, whose last axis runs over the flat observation: the run
    starts from the source's very law) the new points get it; with ``fill=None`` (the normalisation
    statistics, of the observation's shape) they get the value at the centre of the same row:
    every point of a window sees the same field, shifted."""
    what = f"init_from: {src} has the observation shape {tuple(shape_old)}, this run {tuple(shape_new)}"
    if not (theirs and mine):
        raise ValueError(what)
    w_old, w_new = int(theirs.get("window") or 0), int(mine.get("window") or 0)
    d = len(shape_old) - 1
    same = (int(theirs.get("history", 1)) == int(mine.get("history", 1)) and len(shape_new) == len(shape_old)
            and d >= 1 and shape_old[0] == shape_new[0])
    if not (same and w_new > w_old >= 1 and tuple(shape_old[1:]) == (w_old,) * d
            and tuple(shape_new[1:]) == (w_new,) * d):
        raise ValueError(what + " (a source may differ only by a narrower sensor window, with the same "
                         "sensor rows and history)")
    o = (w_new - w_old) // 2
    centre = (slice(o, o + w_old),) * d

    def widen(a, fill):
        t = a.detach().cpu().numpy() if hasattr(a, "detach") else np.asarray(a)
        lead = t.shape[:-1] if fill is not None else ()  # weights: (out, obs); statistics: the obs shape
        x = t.reshape(lead + tuple(shape_old))
        if fill is None:
            c = x[(Ellipsis, slice(None)) + (slice(w_old // 2, w_old // 2 + 1),) * d]
            y = np.broadcast_to(c, lead + tuple(shape_new)).copy()
        else:
            y = np.full(lead + tuple(shape_new), fill, dtype=t.dtype)
        y[(Ellipsis, slice(None)) + centre] = x
        y = y.reshape(lead + (-1,)) if lead else y
        if hasattr(a, "detach"):
            import torch

            return torch.as_tensor(y, dtype=a.dtype)
        return y

    return widen


def _common_starts_ars(starts):
    """sb3-contrib's ARS with common random numbers: the ``2 n_delta`` candidates of one update
    all start from the same initial states (the seed ``starts.base + update``), so that the
    differences of their returns, which drive the update, come from the candidates and not
    from the starts (on a turbulent plant the spread of returns over starts is larger than
    the effect of a small parameter step).  The starts still change from update to update."""
    from sb3_contrib import ARS

    class CommonStartsARS(ARS):
        def evaluate_candidates(self, candidate_weights, callback, async_eval):
            if async_eval is not None:
                raise ValueError("common_starts needs the synchronous candidate evaluation")
            starts.hold(starts.base + self._n_updates)
            try:
                return super().evaluate_candidates(candidate_weights, callback, async_eval)
            finally:
                starts.release()

    return CommonStartsARS


def _common_starts_wrapper(venv, base: int):
    """``venv`` whose explicit ``reset()`` reseeds it with the held seed (see
    :func:`_common_starts_ars`); the resets inside ``step`` at the end of an episode are the
    env's own."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class CommonStarts(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv)
            self.base, self.held = int(base), None

        def hold(self, seed: int) -> None:
            self.held = int(seed)

        def release(self) -> None:
            self.held = None

        def reset(self):
            if self.held is not None:
                self.venv.seed(self.held)
            return self.venv.reset()

        def step_wait(self):
            return self.venv.step_wait()

    return CommonStarts(venv)


def train(
    env_id: str, algo: str = "ppo", timesteps: int | None = None, seed: int = 0, num_envs: int | None = None,
    out: str | Path | None = None, env_kwargs: dict | None = None, config_path=None, progress: bool = True,
    eval_episodes: int = 8, device: str = "cpu", threads: int = 1, verbose: int = 0, workers: int = 1,
    init_from: str | Path | None = None, init_std: float | None = None, hyperparams: dict | None = None,
) -> dict:
    """Train, save and return the training record (what ``config.yaml`` holds).

    ``init_from``: a results folder whose policy the run starts from (:func:`warm_start`;
    ``{seed}`` in it is replaced by ``seed``), overriding the config's ``init_from``; ``init_std``
    the exploration to restart from (overriding the config's ``init_std``); ``hyperparams``: the
    algorithm's keyword arguments in place of the config's (``--hp``; the record keeps the ones used)."""
    import torch
    import yaml
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import flowenvs
    from flowenvs.provenance import provenance

    if algo not in ALGOS:
        raise ValueError(f"--algo must be one of {ALGOS}, got {algo!r}")
    torch.set_num_threads(int(threads))
    cfg = load_config(env_id, algo, config_path)
    cfg["hyperparams"] = {**cfg["hyperparams"], **(hyperparams or {})}
    kwargs = {**cfg["env_kwargs"], **(env_kwargs or {})}
    n_envs = int(num_envs or cfg["num_envs"])
    total = int(timesteps or cfg["timesteps"])
    out = Path(out) if out is not None else Path("results") / env_id / f"{algo}-seed{seed}"
    out.mkdir(parents=True, exist_ok=True)

    ma = cfg["multiagent"]
    env_cfg = _env_config(env_id, kwargs)
    n_agents = 1
    if ma:
        from flowenvs.envs.multiagent import LocalView

        n_agents = LocalView(env_cfg, **ma).n_agents
    make = functools.partial(_make_vec, env_id, n_envs, kwargs, ma)
    if workers > 1:
        from flowenvs.envs.sb3 import ProcessVecEnv

        venv = ProcessVecEnv([make] * int(workers))
    else:
        venv = make()
    env_seed = TRAIN_SEEDS_FROM + 1000 * int(seed)
    starts = None
    if cfg["common_starts"]:
        venv = starts = _common_starts_wrapper(venv, env_seed)
    env_config = env_cfg.as_dict()
    venv = VecMonitor(venv)
    hp = build_hyperparams(cfg["hyperparams"], venv.action_space)
    policy = hp.pop("policy", "MlpPolicy")
    vn_kw = cfg["vecnormalize"]
    if vn_kw is not None:
        vn_kw = {"gamma": hp.get("gamma", 0.99), **vn_kw}
        venv = VecNormalize(venv, **vn_kw)
    if algo == "ars":
        from sb3_contrib import ARS as Algo

        if starts is not None:
            Algo = _common_starts_ars(starts)
    else:
        Algo = {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]
    model = Algo(policy, venv, seed=seed, device=device, verbose=verbose, **hp)
    init = None
    source = init_from if init_from is not None else cfg["init_from"]
    if source is not None:
        std = init_std if init_std is not None else cfg["init_std"]
        init = warm_start(model, venv, str(source).format(seed=seed), algo, std, multiagent=ma)
    venv.seed(env_seed)  # after the constructor, which seeds the env with `seed` itself
    bar, curve = make_callbacks(total, progress)
    t0 = time.perf_counter()
    model.learn(total_timesteps=total, callback=[bar, curve])
    wall = time.perf_counter() - t0

    model.save(out / "model.zip")
    if isinstance(venv, VecNormalize):
        venv.save(str(out / "vecnormalize.pkl"))
        venv.training = False

    evaluation = None
    if eval_episodes > 0:
        import gymnasium as gym

        norm = venv.normalize_obs if isinstance(venv, VecNormalize) else (lambda o: o)
        s0 = 10_000 + seed
        single = gym.make(env_id, **kwargs)
        shape = single.action_space.shape
        if ma:
            from flowenvs.controllers.sb3_agent import SharedPolicyAgent

            agent = SharedPolicyAgent(model, venv if isinstance(venv, VecNormalize) else None, single, ma)
            policy_fn = lambda o: agent.predict(o)[0]  # noqa: E731
        else:
            policy_fn = lambda o: model.predict(norm(o), deterministic=True)[0]  # noqa: E731
        # held-out starts: other seeds and, for stored turbulent states, the test snapshots
        eval_kw = {**kwargs, "snapshots": "test"} if kwargs.get("snapshots") == "train" else kwargs
        ret = evaluate(env_id, eval_kw, policy_fn, eval_episodes, s0)
        zero = evaluate(env_id, eval_kw, lambda o: np.zeros((len(o),) + shape, np.float32), eval_episodes, s0)
        evaluation = {
            "episodes": int(eval_episodes), "seeds_from": 10_000 + seed, "env_kwargs": eval_kw,
            "mean_return": float(ret.mean()), "std_return": float(ret.std()),
            "zero_control_mean_return": float(zero.mean()),
        }

    record = {
        "env_id": env_id,
        "env_kwargs": kwargs,
        "env_config": env_config,
        "algo": algo,
        "policy": policy,
        "hyperparams": cfg["hyperparams"],
        "vecnormalize": vn_kw,
        "multiagent": ma,
        "common_starts": cfg["common_starts"],
        "init_from": init,
        "seed": int(seed),
        "train_env_seeds_from": env_seed,
        "num_envs": n_envs,
        "workers": int(workers),
        "timesteps": total,
        "env_steps": total // n_agents,
        "config_file": cfg["config_file"],
        "wall_s": round(wall, 2),
        "evaluation": evaluation,
        "package_version": flowenvs.__version__,
        "provenance": provenance(),
        "command": " ".join(sys.argv),
    }
    (out / "config.yaml").write_text(yaml.safe_dump(_yaml_safe(record), sort_keys=False))
    write_curve(curve.rows, out, f"{env_id}: {algo.upper()} seed {seed}",
                evaluation["zero_control_mean_return"] if evaluation else None)
    venv.close()
    return record


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("env_id")
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--timesteps", type=int, default=None, help="training budget (default: the config's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num-envs", type=int, default=None, help="batched env members (default: the config's)")
    p.add_argument("--out", default=None, help="results folder (default results/ENV_ID/ALGO-seedS)")
    p.add_argument("--config", default=None, help="YAML config (default baselines/configs/ENV_ID.yaml)")
    p.add_argument("--kw", action="append", metavar="KEY=VALUE", help="env keyword argument (repeatable)")
    p.add_argument("--hp", action="append", metavar="KEY=VALUE",
                   help="the algorithm's hyperparameter in place of the config's, VALUE in YAML (repeatable; "
                        "e.g. --hp delta_std=0.01 --hp 'learning_rate={linear: [0.02, 0.002]}')")
    p.add_argument("--init", default=None, metavar="DIR",
                   help="start from the policy of this results folder or shipped model ENV_ID/NAME ('{seed}' "
                        "is replaced by --seed; default: the config's init_from, if any); a linear shared law "
                        "may come from a narrower sensor window (multiagent: window)")
    p.add_argument("--init-std", type=float, default=None,
                   help="with --init: the action std to restart exploration from (default: the config's init_std, "
                        "else the source's)")
    p.add_argument("--eval-episodes", type=int, default=8, help="final deterministic evaluation episodes (0: none)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--workers", type=int, default=1,
                   help="processes, each stepping its own batched env of --num-envs members (default 1)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity")
    args = p.parse_args(argv)
    import yaml

    kw = parse_kwargs(args.kw)
    hp = {}
    for item in args.hp or []:
        k, sep, v = item.partition("=")
        if not sep or not k:
            p.error(f"--hp expects KEY=VALUE, got {item!r}")
        hp[k] = yaml.safe_load(v)
    rec = train(
        args.env_id, args.algo, args.timesteps, args.seed, args.num_envs, args.out, kw, args.config,
        progress=not args.quiet, eval_episodes=args.eval_episodes, device=args.device, threads=args.threads,
        verbose=args.verbose, workers=args.workers, init_from=args.init, init_std=args.init_std, hyperparams=hp,
    )
    out = args.out or f"results/{args.env_id}/{args.algo}-seed{args.seed}"
    print(f"trained {args.algo.upper()} on {args.env_id} for {rec['timesteps']} steps in {rec['wall_s']:.1f} s")
    if rec["evaluation"]:
        e = rec["evaluation"]
        print(f"deterministic return {e['mean_return']:.4g} ± {e['std_return']:.2g} over {e['episodes']} "
              f"held-out states (zero control {e['zero_control_mean_return']:.4g})")
    print(f"wrote {out}/model.zip, vecnormalize.pkl, config.yaml, curve.csv, curve.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
