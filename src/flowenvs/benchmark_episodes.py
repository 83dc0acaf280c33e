"""The episodes of ``flowenvs benchmark`` (:mod:`flowenvs.benchmark`): which agents run on an
env, one batched rollout per agent over the same seeds, and the metrics of each episode."""

from __future__ import annotations

import hashlib
import math
import sys
from pathlib import Path

import numpy as np

from .agents import CHANNEL_ONLY  # the other agents apply to every env whose factory accepts it;
# an agent whose factory raises for an env is skipped, with a note when it was asked for by name

__all__ = ["SHIPPED_MODELS", "shipped_name", "source_folder", "EVAL_KW", "QUICK", "QUICK_SEEDS", "NU_THRESHOLD", "EPISODE_KEYS", "is_channel", "find_models",
           "ra_matches", "sensors_match", "trained_sensor_heights", "agents_for", "agent_budget", "rollout", "episode_metrics", "jsonable"]

SHIPPED_MODELS = Path(__file__).resolve().parent / "models"
"""The trained models that ship with the package (``<ENV_ID>/<run>/model.zip`` and the
files ``baselines/train.py`` writes beside it); the benchmark loads them unless
``--no-shipped``."""


def shipped_name(folder: str | Path, models: Path = SHIPPED_MODELS) -> str | None:
    """``ENV_ID/NAME`` where ``folder`` is a model shipped with the package (one under
    ``models``), else None."""
    try:
        rel = Path(folder).resolve().relative_to(Path(models).resolve())
    except ValueError:
        return None
    return rel.as_posix() if len(rel.parts) == 2 else None


def source_folder(source: str | Path) -> Path:
    """The results folder of an ``init_from``: ``source`` itself where it is a folder, else the
    shipped model of that name (``ENV_ID/NAME``, as the shipped records name their sources)."""
    src = Path(source).expanduser()
    if not src.is_dir() and not src.is_absolute() and (SHIPPED_MODELS / src / "model.zip").is_file():
        return SHIPPED_MODELS / src
    return src


QUICK: dict = {
    "RBCSuppress-v0": dict(nx=32, nz=25, episode_time=0.3),
    "RBCSuppress3D-v0": dict(nx=8, nz=17, episode_time=0.15),
    "RBCLinear-v0": {},
    "ChannelDrag-v0": dict(episode_time=10.0),
    "ChannelDrag3D-v0": dict(episode_time=5.0),
    "ChannelLinear-v0": {},
    "ChannelTurbulent-v0": dict(episode_time=2.0),
}
"""Env keyword arguments of ``--quick``: coarser grids and shorter episodes (RBCLinear-v0
and ChannelLinear-v0 are cheap already; the other channel ids keep their grids, with episodes of 10 and 5 h/U_c
instead of 100: the start of the transient only; ChannelTurbulent-v0 keeps the grid of its stored states,
with 2 h/U_c instead of 15, about 20 s per agent: a smoke test, far too short for a drag reduction).
Ids not listed run at their defaults.  The default env list (every RBC id) holds no channel id, so a
bare ``--quick`` stays within its 3 minutes; the channel ids run when named with ``--env``."""

EVAL_KW: dict = {"ChannelTurbulent-v0": dict(snapshots="test")}
"""Env keyword arguments every benchmark run of the id uses (before ``--quick`` and ``--kw``):
the turbulent channel starts from its held-out "test" snapshots, which learners trained
with ``snapshots="train"`` (baselines/configs) have never seen."""

QUICK_SEEDS = 2
NU_THRESHOLD = 1e-2


# ----------------------------------------------------------------------------- agents
def is_channel(env_id: str, info: dict | None = None) -> bool:
    return env_id.lower().startswith("channel") or (info is not None and "drag" in info)


def find_models(results, env_id: str) -> list[Path]:
    """``model.zip`` files under ``results`` whose ``config.yaml`` names ``env_id``.

    Without the ``rl`` extra (stable-baselines3, pyyaml) no trained model can run, so none
    is looked for."""
    found = []
    if results is None:
        return found
    root = Path(results)
    if not root.is_dir():
        return found
    try:
        import yaml
    except ImportError:
        return found

    for z in sorted(root.rglob("model.zip")):
        cfg = z.parent / "config.yaml"
        if not cfg.is_file():
            continue
        try:
            rec = yaml.safe_load(cfg.read_text()) or {}
        except Exception:
            continue
        if rec.get("env_id") == env_id:
            found.append(z)
    return found


def agents_for(env_id, env, args, notes: list) -> dict:
    from .agents import AGENTS

    names = list(args.agent) if args.agent else list(AGENTS)
    agents = {}
    channel = is_channel(env_id)
    for name in names:
        if name not in AGENTS:
            raise ValueError(f"unknown agent {name!r}; available: {sorted(AGENTS)}")
        if not args.agent and name in CHANNEL_ONLY and not channel:
            continue  # not applicable to this kind of env
        if not args.quiet:  # model-based designs can take a while on large grids
            print(f"{env_id}: building {name} ...", file=sys.stderr, flush=True)
        try:
            agents[name] = AGENTS[name](env, args)
        except Exception as e:  # an agent that does not apply to this env
            if args.agent:
                notes.append(f"{env_id}: agent {name} skipped ({type(e).__name__}: {e})")
    paths = [Path(p) for p in (args.model or [])]
    shipped = set()
    if not getattr(args, "no_shipped", False):
        shipped = set(find_models(SHIPPED_MODELS, env_id))
        paths += sorted(shipped)
    if args.results:
        paths += find_models(args.results, env_id)
    seen = set()
    for p in paths:
        zip_path = p / "model.zip" if p.is_dir() else p
        try:  # the same model found twice (a shipped model and its training folder): once
            key = hashlib.sha1(zip_path.read_bytes()).hexdigest()
        except OSError:
            key = str(zip_path)
        if key in seen:
            continue
        seen.add(key)
        if p in shipped and not sensors_match(p, env):  # trained with other sensor planes
            rec = _training_record(p)
            notes.append(f"{env_id}: shipped model {p.parent.name} left out (trained with sensor planes "
                         f"{trained_sensor_heights(p, rec)} and {_training_env(rec).get('n_act')} actuator points; "
                         "it runs on an env made with them)")
            continue
        try:
            from .controllers.sb3_agent import SB3Agent

            a = SB3Agent.load(p, env=env)
        except Exception as e:
            notes.append(f"{env_id}: model {p} skipped ({type(e).__name__}: {e})")
            continue
        trained_on = a.config.get("env_id")
        if trained_on is not None and trained_on != env_id:
            notes.append(f"{env_id}: model {p} skipped (trained on {trained_on})")
            continue
        if p in shipped and not ra_matches(a.config, env):  # a shipped specialist of another Ra
            notes.append(f"{env_id}: shipped model {p.parent.name} left out (trained at Ra "
                         f"{float(a.config['env_kwargs']['Ra']):g}; --model runs it here)")
            continue
        name = a.name
        while name in agents:
            name += "'"
        agents[name] = a
    return agents


def ra_matches(record: dict, env) -> bool:
    """Whether a trained model belongs in a benchmark of ``env``: True unless its training named
    a Rayleigh number (``env_kwargs["Ra"]``, a shipped learner of a curriculum in Ra) other than
    the env's.  Learners trained at the id's default (no Ra given) run at any Ra."""
    ra = (record.get("env_kwargs") or {}).get("Ra")
    env_ra = getattr(getattr(getattr(env, "unwrapped", env), "config", None), "Ra", None)
    return ra is None or env_ra is None or math.isclose(float(ra), float(env_ra), rel_tol=1e-9)


def _training_record(path) -> dict:
    """A trained model's ``config.yaml`` record (``{}`` without a readable one)."""
    import yaml

    folder = Path(path)
    folder = folder.parent if folder.suffix == ".zip" else folder
    try:
        return yaml.safe_load((folder / "config.yaml").read_text()) or {}
    except (OSError, yaml.YAMLError):
        return {}


def _training_env(rec: dict) -> dict:
    """The ``env_config`` a trained model's record holds (over its ``env_kwargs``)."""
    return {**(rec.get("env_kwargs") or {}), **(rec.get("env_config") or {})}


def trained_sensor_heights(path, rec: dict | None = None) -> tuple | None:
    """The sensor planes a trained model's env was made with (``sensor_heights`` of the
    ``env_config`` its ``config.yaml`` records, else of its ``env_kwargs``), or None where the
    record has none (an env without sensor planes).  ``rec``: the record, where already read."""
    h = _training_env(_training_record(path) if rec is None else rec).get("sensor_heights")
    return None if h is None else tuple(float(z) for z in h)


def sensors_match(path, env) -> bool:
    """Whether a trained model reads the sensors of ``env`` as it was trained to: True unless it
    was trained with ``sensor_heights`` other than the env's (a model of nine planes cannot run
    on three) or, for a shared local policy whose window holds neighbouring points
    (``multiagent: {window: w > 1}``), with another number of actuator or sensor points per line
    (``n_act``, ``n_obs``: it reads its neighbours at the spacing it was trained on; a window-1
    law is the same law on any number of points)."""
    rec = _training_record(path)  # (one read: the records of a curriculum's stages are long)
    h = trained_sensor_heights(path, rec)
    cfg = getattr(getattr(env, "unwrapped", env), "config", None)
    env_h = getattr(cfg, "sensor_heights", None)
    if not (h is None or env_h is None or (len(h) == len(env_h) and np.allclose(h, env_h, atol=1e-12))):
        return False
    if int((rec.get("multiagent") or {}).get("window", 1)) == 1:
        return True
    trained = _training_env(rec)
    return all(trained.get(k) is None or getattr(cfg, k, None) is None or int(trained[k]) == int(getattr(cfg, k))
               for k in ("n_act", "n_obs"))


def agent_budget(agent) -> dict | None:
    """A trained model's training budget from its ``config.yaml`` record: env steps (plant
    steps of all members; for a shared multi-agent policy the SB3 steps over the agents),
    SB3 steps, wall time and seed, summed over the runs of a curriculum (``init_from``, each
    with its own budget; ``stages``: how many); None for the reference controllers."""
    rec = getattr(agent, "config", None)
    if not rec or "timesteps" not in rec:
        return None
    out = {"env_steps": 0, "sb3_steps": 0, "wall_s": 0.0, "seed": rec.get("seed"), "stages": 0}
    while rec and rec.get("timesteps") is not None:  # a warm start counts the runs it continued
        steps, wall = rec.get("env_steps"), rec.get("wall_s")
        out["env_steps"] += int(steps if steps is not None else rec["timesteps"])
        out["sb3_steps"] += int(rec["timesteps"])
        out["wall_s"] += float(wall) if wall is not None else math.nan
        out["stages"] += 1
        rec = rec.get("init_from")
    return out


# ----------------------------------------------------------------------------- episodes
EPISODE_KEYS = ("time", "nu_lower", "nu_upper", "theta_rms", "control_norm", "drag", "p_input", "p_pump", "net_saving")


def rollout(venv, agent, seeds, progress=None) -> dict:
    """One episode per member of the batched ``venv`` (member ``i`` seeded ``seeds[i]``),
    driven by ``agent``; returns per-member lists of the info time series and rewards."""
    n = len(seeds)
    obs, info = venv.reset(seed=[int(s) for s in seeds])
    if hasattr(agent, "reset"):
        agent.reset()
    series = {k: [[] for _ in range(n)] for k in EPISODE_KEYS}
    rewards = [[] for _ in range(n)]
    diverged = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)

    def record(inf, members):
        for k in EPISODE_KEYS:
            if k in inf:
                v = np.asarray(inf[k], dtype=float)
                for i in members:
                    series[k][i].append(float(v[i]))

    record(info, range(n))
    start = np.ones(n, dtype=bool)
    while not done.all():
        action, _ = agent.predict(obs, episode_start=start, deterministic=True)
        start = np.zeros(n, dtype=bool)
        obs, r, term, trunc, info = venv.step(action)
        live = np.flatnonzero(~done)
        record(info, live)
        for i in live:
            rewards[i].append(float(r[i]))
        if "diverged" in info:
            diverged[live] |= np.asarray(info["diverged"], dtype=bool)[live]
        done |= np.asarray(term, dtype=bool) | np.asarray(trunc, dtype=bool)
        if progress is not None:
            progress.update(1)
    return {"series": series, "rewards": rewards, "diverged": diverged.tolist()}


def episode_metrics(ep: dict, i: int, channel: bool, cfg=None) -> dict:
    s = {k: np.array(v[i]) for k, v in ep["series"].items() if v[i]}
    rew = np.array(ep["rewards"][i])
    t = s.get("time", np.arange(len(rew) + 1, dtype=float))
    m = {"return": float(rew.sum()), "diverged": bool(ep["diverged"][i]), "steps": int(len(rew))}
    if channel:
        # the step infos (index 1 on) over the second half of the episode
        def half_mean(key):
            a = s.get(key)
            if a is None or len(a) < 2:
                return math.nan
            a = a[1:]
            return float(np.mean(a[len(a) // 2 :]))

        D_ref = float(getattr(cfg, "reference_drag", 2.0))
        P_ref = float(getattr(cfg, "reference_power", math.nan))
        m["mean_drag"] = half_mean("drag")
        m["drag_reduction_pct"] = 100.0 * (1.0 - m["mean_drag"] / D_ref)
        m["p_input"] = half_mean("p_input")
        m["p_pump"] = half_mean("p_pump")
        pin = m["p_input"]
        m["efficiency"] = (P_ref - m["p_pump"]) / pin if pin > 1e-9 * P_ref else math.nan  # NaN: no actuation
        m["net_saving"] = (P_ref - m["p_pump"] - pin) / P_ref if P_ref else math.nan
        if m["diverged"]:  # the readings of a blowing-up flow (finite but huge): not a drag
            for key in ("mean_drag", "drag_reduction_pct", "p_input", "p_pump", "efficiency", "net_saving"):
                m[key] = math.nan
    else:
        if "control_norm" in s:
            m["control_power"] = float(np.mean(s["control_norm"][1:] ** 2)) if len(s["control_norm"]) > 1 else 0.0
        nu1 = 0.5 * (s["nu_lower"] + s["nu_upper"]) - 1.0
        m["final_nu_minus_1"] = float(nu1[-1])
        below = np.flatnonzero(nu1 < NU_THRESHOLD)
        m["time_to_nu_1e-2"] = float(t[below[0]]) if below.size else math.inf
        m["final_theta_rms"] = float(s["theta_rms"][-1])
    return m


def jsonable(x):
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)  # "inf", "nan": strict JSON has no such numbers
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    return repr(x)
