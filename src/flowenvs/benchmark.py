"""Head-to-head benchmark: every applicable agent on every selected env, same seeds.

``flowenvs benchmark`` (see :func:`add_parser`) runs the reference controllers (zero,
proportional, LQG and any other registered agent that applies) and trained SB3 models
(found under ``--results`` or given with ``--model``) on the same initial states: one
batched episode per agent, member ``i`` reset with seed ``i`` (identical to a single env
reset with that seed), so every agent starts from the same states.

Metrics per episode (then mean and spread over the seeds):

- convection (RBC ids): final ``Nu - 1``; the time until ``Nu - 1 < 1e-2`` (inf if never);
  the mean control power ``<theta_c^2>`` (wall mean square, averaged over the steps);
  the final volume rms of theta; the return; divergences.  On the linear twin Nu = 1
  throughout, so its time series shows theta_rms instead.
- channel ids (envs whose ``info`` has ``drag``): over the second half of the episode,
  the mean drag ``<D>``; the drag reduction ``100 (1 - <D> / D_ref)`` % against the env's
  ``reference_drag`` (laminar 2 by default); the mean actuation power ``P_input``
  (``info["p_input"]``); the efficiency ``(P_ref - P_pump) / P_input`` (pumping power
  saved per unit actuation power, ``P_pump = info["p_pump"]``, ``P_ref`` the env's
  ``reference_power``; NaN without actuation) and the net power saving
  ``(P_ref - P_pump - P_input) / P_ref``; the return.  For ``ChannelTurbulent-v0`` the
  reference is the uncontrolled turbulent drag of its box (``reference_drag`` defaults to
  the stored states' mean drag), so DR %, efficiency and net saving are against
  uncontrolled turbulence: ``flowenvs benchmark --env ChannelTurbulent-v0`` gives the rows
  of zero, opposition (Choi, Moin & Kim; ``--opposition-gain``) and the travelling wave
  (a = 0.1, c = -2, varicose, at the box's fundamental 2 pi / 2.67 in the minimal box).

Writes ``table.md``, ``table.csv``, ``results.json`` (package version, git commit, env
ids and kwargs, seeds, agents, per-seed metrics, wall times), ``timeseries_<env>.png``
(the metric against time per agent: mean over seeds, min-max band) and ``returns.png``
(bar chart of the mean return per agent and env) into ``--out``.

``--quick`` (<= 3 minutes on a 2-core machine) shrinks every env (see :data:`QUICK`) and
uses 2 seeds; the output says so.

``--robustness`` (:func:`run_robustness`) runs every agent, designed at nominal parameters,
at nominal and under each mismatch of :data:`ROBUSTNESS_SCENARIOS` (actuator lag, sensor
noise, sensor-plane height error, Ra +-20%; docs/robustness-env.md) and writes one table
(``robustness.md``, ``robustness.csv``) and one figure (``robustness.png``).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

__all__ = [
    "QUICK", "QUICK_SEEDS", "SHIPPED_MODELS", "ROBUSTNESS_SCENARIOS", "run_benchmark", "run_robustness",
    "add_parser", "find_models", "rollout",
]

SHIPPED_MODELS = Path(__file__).resolve().parent / "models"
"""The trained models that ship with the package (``<ENV_ID>/<run>/model.zip`` and the
files ``baselines/train.py`` writes beside it); the benchmark loads them unless
``--no-shipped``."""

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

QUICK_SEEDS = 2
NU_THRESHOLD = 1e-2
from .agents import CHANNEL_ONLY  # noqa: E402  (the other agents apply to every env whose
# factory accepts it; an agent whose factory raises for an env is skipped, with a note when
# it was asked for by name)


# ----------------------------------------------------------------------------- agents
def _is_channel(env_id: str, info: dict | None = None) -> bool:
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


def _agents_for(env_id, env, args, notes: list) -> dict:
    from .agents import AGENTS

    names = list(args.agent) if args.agent else list(AGENTS)
    agents = {}
    channel = _is_channel(env_id)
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
    if not getattr(args, "no_shipped", False):
        paths += find_models(SHIPPED_MODELS, env_id)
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
        name = a.name
        while name in agents:
            name += "'"
        agents[name] = a
    return agents


def _budget(agent) -> dict | None:
    """A trained model's training budget from its ``config.yaml`` record: env steps (plant
    steps of all members; for a shared multi-agent policy the SB3 steps over the agents),
    SB3 steps, wall time and seed; None for the reference controllers."""
    rec = getattr(agent, "config", None)
    if not rec or "timesteps" not in rec:
        return None
    return {
        "env_steps": int(rec.get("env_steps", rec["timesteps"])),
        "sb3_steps": int(rec["timesteps"]),
        "wall_s": float(rec.get("wall_s", math.nan)),
        "seed": rec.get("seed"),
    }


# ----------------------------------------------------------------------------- episodes
_KEYS = ("time", "nu_lower", "nu_upper", "theta_rms", "control_norm", "drag", "p_input", "p_pump", "net_saving")


def rollout(venv, agent, seeds, progress=None) -> dict:
    """One episode per member of the batched ``venv`` (member ``i`` seeded ``seeds[i]``),
    driven by ``agent``; returns per-member lists of the info time series and rewards."""
    n = len(seeds)
    obs, info = venv.reset(seed=[int(s) for s in seeds])
    if hasattr(agent, "reset"):
        agent.reset()
    series = {k: [[] for _ in range(n)] for k in _KEYS}
    rewards = [[] for _ in range(n)]
    diverged = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)

    def record(inf, members):
        for k in _KEYS:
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


def _episode_metrics(ep: dict, i: int, channel: bool, cfg=None) -> dict:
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
    else:
        if "control_norm" in s:
            m["control_power"] = float(np.mean(s["control_norm"][1:] ** 2)) if len(s["control_norm"]) > 1 else 0.0
        nu1 = 0.5 * (s["nu_lower"] + s["nu_upper"]) - 1.0
        m["final_nu_minus_1"] = float(nu1[-1])
        below = np.flatnonzero(nu1 < NU_THRESHOLD)
        m["time_to_nu_1e-2"] = float(t[below[0]]) if below.size else math.inf
        m["final_theta_rms"] = float(s["theta_rms"][-1])
    return m


# ----------------------------------------------------------------------------- tables
RBC_COLUMNS = [
    ("final_nu_minus_1", "final Nu-1", "{:.3g}"),
    ("time_to_nu_1e-2", "t(Nu-1<1e-2)", "{:.3g}"),
    ("control_power", "<θc²>", "{:.3g}"),
    ("final_theta_rms", "final θ_rms", "{:.3g}"),
    ("return", "return", "{:.4g}"),
]
CHANNEL_COLUMNS = [
    ("mean_drag", "<D> (2nd half)", "{:.4g}"),
    ("drag_reduction_pct", "DR %", "{:.3g}"),
    ("p_input", "P_input", "{:.3g}"),
    ("efficiency", "efficiency", "{:.3g}"),
    ("net_saving", "net saving", "{:.3g}"),
    ("return", "return", "{:.4g}"),
]


def _stat(values):
    a = np.array(values, dtype=float)
    if a.size == 0:
        return math.nan, math.nan
    if np.all(np.isinf(a)) and np.all(a > 0):
        return math.inf, 0.0
    if np.any(np.isinf(a)):
        return math.inf, math.nan  # some seeds never got there
    return float(np.mean(a)), float(np.std(a))


def _fmt(mean, std, fmt, n):
    if math.isnan(mean):
        return "n/a"
    if math.isinf(mean):
        return "inf"
    if n == 1 or math.isnan(std) or std <= 1e-6 * abs(mean) + 1e-14:
        return fmt.format(mean)  # a single seed, or the seeds agree (e.g. shifted starts)
    return f"{fmt.format(mean)} ± {std:.2g}"


def _tables(results: dict):
    md, rows = [], []
    for env_id, res in results.items():
        cols = CHANNEL_COLUMNS if res["channel"] else RBC_COLUMNS
        if not res["channel"] and all(
            m.get("final_nu_minus_1", 0.0) == 0.0 for ms in res["metrics"].values() for m in ms
        ):  # a linear twin: Nu is identically 1, its columns say nothing
            cols = [c for c in cols if c[0] not in ("final_nu_minus_1", "time_to_nu_1e-2")]
        n = len(res["seeds"])
        # how far each agent is from LQG: its cost (minus the return) over LQG's, per seed
        lqg = res["metrics"].get("lqg")
        md.append(f"### {env_id}  ({n} seed{'s' if n > 1 else ''}; kwargs {res['env_kwargs'] or 'default'})\n")
        reach = any(c[0] == "time_to_nu_1e-2" for c in cols)
        extra = (" | cost / LQG" if lqg else "") + (" | reached 1e-2" if reach else "")
        md.append("| agent | " + " | ".join(c[1] for c in cols) + extra + " | diverged | wall s | train env steps | train wall s |")
        md.append("|---|" + "---|" * (len(cols) + 4 + bool(lqg) + reach))
        for name, per_seed, lqg_ref in _rows_with_families(res["metrics"], lqg):
            cells = []
            row = {"env_id": env_id, "agent": name, "seeds": n}
            for key, label, fmt in cols:
                mean, std = _stat([m.get(key, math.nan) for m in per_seed])
                cells.append(_fmt(mean, std, fmt, n))
                row[f"{key}_mean"] = mean
                row[f"{key}_std"] = std
            if lqg:
                ratio = [m["return"] / q["return"] if q["return"] < 0 else math.nan for m, q in zip(per_seed, lqg_ref)]
                mean, std = _stat(ratio)
                cells.append(_fmt(mean, std, "{:.3g}", n))
                row["cost_over_lqg_mean"] = mean
                row["cost_over_lqg_std"] = std
            if reach:  # episodes in which Nu - 1 fell below the threshold
                k = sum(math.isfinite(m.get("time_to_nu_1e-2", math.inf)) for m in per_seed)
                cells.append(f"{k}/{len(per_seed)}")
                row["reached_nu_1e-2"] = k
            div = sum(m["diverged"] for m in per_seed)
            row["diverged"] = div
            members = name.family if isinstance(name, _Family) else [name]
            row["wall_s"] = sum(res["wall_s"][a] for a in members)
            budget = _family_budget([res.get("budgets", {}).get(a) or {} for a in members])
            steps, twall = budget.get("env_steps"), budget.get("wall_s")
            row["train_env_steps"] = steps
            row["train_wall_s"] = twall
            bcells = f" {steps:.3g} | {twall:.0f} |" if steps is not None and twall is not None else " - | - |"
            md.append(f"| {name} | " + " | ".join(cells) + f" | {div}/{len(per_seed)} | {row['wall_s']:.1f} |" + bcells)
            rows.append(row)
        md.append("")
    return "\n".join(md), rows


class _Family(str):
    """The row label of several trained models that differ only in their training seed."""

    family: list


def _rows_with_families(metrics: dict, lqg):
    """``(label, per-episode metrics, LQG's metrics on the same seeds)`` for every agent, and
    after the models named ``...-seed<k>`` a row pooling every training seed of a family
    (its spread is over training and evaluation seeds together)."""
    import re

    fams: dict = {}
    for name, per_seed in metrics.items():
        yield name, per_seed, lqg
        m = re.match(r"^(.*)-seed\d+$", name)
        if m:
            fams.setdefault(m.group(1), []).append(name)
    for base, names in fams.items():
        if len(names) < 2:
            continue
        label = _Family(f"{base} ({len(names)} training seeds)")
        label.family = names
        pooled = [e for a in names for e in metrics[a]]
        yield label, pooled, (None if lqg is None else list(lqg) * len(names))


def _family_budget(budgets: list) -> dict:
    """Per-model budget of a family (the same config): the mean env steps and wall time."""
    got = [b for b in budgets if b.get("env_steps") is not None]
    if not got or len(got) != len(budgets):
        return {}
    return {"env_steps": float(np.mean([b["env_steps"] for b in got])),
            "wall_s": float(np.mean([b["wall_s"] for b in got]))}


def _write_csv(rows, path: Path):
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)


# ----------------------------------------------------------------------------- plots
def _plots(results: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    for env_id, res in results.items():
        fig, ax = plt.subplots(figsize=(6.4, 4))
        for c, (name, eps) in enumerate(res["series"].items()):
            t, y = eps["time"], eps["metric"]
            if t.size == 0:
                continue
            color = f"C{c % 10}"
            with np.errstate(all="ignore"):
                mean = np.nanmean(y, axis=0)
                ax.fill_between(t, np.nanmin(y, axis=0), np.nanmax(y, axis=0), color=color, alpha=0.15, lw=0)
            ax.plot(t, mean, color=color, label=name)
        ax.set_xlabel("t  [h/U_c]" if res["channel"] else "t  [d²/κ]")
        if res["channel"]:
            D_ref = (res["env_config"] or {}).get("reference_drag")
            if D_ref is not None:
                ax.axhline(D_ref, color="k", ls=":", lw=1, label="reference D")
        ax.set_ylabel(res["metric_label"])
        if res["metric_log"]:
            ax.set_yscale("log")
        ax.set_title(f"{env_id}: mean over {len(res['seeds'])} seeds (band: min-max)", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fn = f"timeseries_{env_id}.png"
        fig.savefig(out / fn, dpi=120)
        plt.close(fig)
        files.append(fn)
    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(max(4.0, 3.6 * n), 3.8), squeeze=False)
    for ax, (env_id, res) in zip(axes[0], results.items()):
        names = list(res["metrics"])
        means, stds = [], []
        for name in names:
            m, s = _stat([e["return"] for e in res["metrics"][name]])
            means.append(m)
            stds.append(0.0 if math.isnan(s) else s)
        ax.bar(range(len(names)), means, yerr=stds, color=[f"C{i % 10}" for i in range(len(names))], capsize=3)
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
        ax.set_title(env_id, fontsize=10)
        ax.set_ylabel("return (mean ± std over seeds)")
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "returns.png", dpi=120)
    plt.close(fig)
    files.append("returns.png")
    return files


def _series_for_plot(ep: dict, n: int, channel: bool, linear: bool):
    """(time, metric array (members, steps) padded with NaN, label, log scale)."""
    key_t = ep["series"]["time"]
    L = max(len(v) for v in key_t) if key_t else 0
    t = np.array(max(key_t, key=len)) if L else np.zeros(0)
    Y = np.full((n, L), np.nan)
    for i in range(n):
        if channel:
            y = np.array(ep["series"]["drag"][i]) if ep["series"]["drag"][i] else np.full(len(key_t[i]), np.nan)
            y = y[: len(key_t[i])]
        elif linear:
            y = np.array(ep["series"]["theta_rms"][i])
        else:
            y = 0.5 * (np.array(ep["series"]["nu_lower"][i]) + np.array(ep["series"]["nu_upper"][i])) - 1.0
            y = np.maximum(y, 1e-16)
        Y[i, : len(y)] = y
    if channel:
        return t, Y, "<D>  (drag, step mean)", False
    if linear:
        return t, Y, "θ_rms  (volume rms of θ)", True
    return t, Y, "Nu - 1  (mean of both walls)", True


# ----------------------------------------------------------------------------- main
def default_env_ids() -> list[str]:
    from .registration import ENV_TABLE

    return [e["id"] for e in ENV_TABLE if e["id"].startswith("RBC")]


def run_benchmark(args) -> dict:
    """Run the benchmark described by the parsed ``args`` (see :func:`add_parser`);
    returns the results dict written to ``results.json``.  With ``args.robustness`` it runs
    :func:`run_robustness` instead."""
    if getattr(args, "robustness", False):
        return run_robustness(args)
    import gymnasium as gym
    from tqdm.auto import tqdm

    from . import __version__
    from .agents import parse_kwargs
    from .provenance import provenance

    t_start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env_ids = list(args.env) if args.env else default_env_ids()
    n_seeds = args.seeds if args.seeds is not None else (QUICK_SEEDS if args.quick else 5)
    if n_seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {n_seeds}")
    seeds = list(range(args.seed_start, args.seed_start + n_seeds))
    user_kw = parse_kwargs(args.kw)
    notes: list[str] = []
    results: dict = {}
    for env_id in env_ids:
        if env_id not in gym.registry:
            raise ValueError(f"unknown env id {env_id!r}; registered flowenvs ids: {default_env_ids()}")
        kw = {**(QUICK.get(env_id, {}) if args.quick else {}), **user_kw}
        env = gym.make(env_id, **kw)
        t_build = time.perf_counter()
        agents = _agents_for(env_id, env, args, notes)
        t_build = round(time.perf_counter() - t_build, 3)
        spec = gym.spec(env_id)
        mode = "vector_entry_point" if spec.vector_entry_point is not None else "sync"
        venv = gym.make_vec(env_id, num_envs=n_seeds, vectorization_mode=mode, **kw)
        u = env.unwrapped
        n_steps = getattr(u, "max_steps", None) or 0
        cfg = getattr(u, "config", None)
        linear = bool(getattr(cfg, "linear", False))
        episodes, wall = {}, {}
        for name, agent in agents.items():
            t0 = time.perf_counter()
            with tqdm(total=n_steps, desc=f"{env_id} {name}", disable=args.quiet, leave=False) as bar:
                episodes[name] = rollout(venv, agent, seeds, progress=bar)
            wall[name] = round(time.perf_counter() - t0, 3)
        first = next(iter(episodes.values()), None)
        channel = _is_channel(env_id) or (first is not None and any(first["series"]["drag"]))
        metrics = {
            name: [_episode_metrics(ep, i, channel, cfg) for i in range(n_seeds)] for name, ep in episodes.items()
        }
        plot_series = {}
        label, log = "", False
        for name, ep in episodes.items():
            t, Y, label, log = _series_for_plot(ep, n_seeds, channel, linear)
            plot_series[name] = {"time": t, "metric": Y}
        results[env_id] = {
            "env_kwargs": kw,
            "env_config": cfg.as_dict() if hasattr(cfg, "as_dict") else None,
            "seeds": seeds,
            "channel": channel,
            "linear": linear,
            "metrics": metrics,
            "wall_s": wall,
            "agent_build_s": t_build,
            "series": plot_series,
            "metric_label": label,
            "metric_log": log,
            "agents": {name: repr(a) if not hasattr(a, "name") else getattr(a, "name") for name, a in agents.items()},
            "budgets": {name: _budget(a) for name, a in agents.items()},
        }
        venv.close()
        env.close()
    table, rows = _tables(results)
    files = _plots(results, out)
    (out / "table.md").write_text(table)
    _write_csv(rows, out / "table.csv")
    total = time.perf_counter() - t_start
    record = {
        "package_version": __version__,
        "provenance": provenance(),
        "quick": bool(args.quick),
        "seeds": seeds,
        "notes": notes,
        "wall_s": round(total, 2),
        "envs": {
            env_id: {k: v for k, v in res.items() if k not in ("series",)} for env_id, res in results.items()
        },
    }
    (out / "results.json").write_text(json.dumps(_jsonable(record), indent=1, allow_nan=True))
    if True:  # the table is the point: printed even with --quiet (which only drops the bars)
        head = f"flowenvs benchmark: {len(env_ids)} env(s), seeds {seeds}"
        if args.quick:
            head += (
                "\nQUICK mode: coarser grids and shorter episodes than the env defaults, "
                f"{n_seeds} seeds: " + "; ".join(f"{e} {QUICK.get(e, {}) or 'defaults'}" for e in env_ids)
            )
        print(head + "\n")
        print(table)
        for n in notes:
            print("note:", n)
        print(f"wrote {out / 'table.md'}, table.csv, results.json, " + ", ".join(files) + f"  ({total:.1f} s)")
    return record


# ----------------------------------------------------------------------------- robustness
ROBUSTNESS_SCENARIOS: dict = {
    "nominal": {},
    "lag 0.001": dict(actuator_lag=1e-3),
    "lag 0.003": dict(actuator_lag=3e-3),
    "lag 0.005": dict(actuator_lag=5e-3),
    "noise 0.01": dict(sensor_noise=1e-2),
    "noise 0.05": dict(sensor_noise=5e-2),
    "heights σ 0.01": dict(sensor_height_error=1e-2),
    "Ra -20%": dict(Ra_factor=0.8),
    "Ra +20%": dict(Ra_factor=1.2),
}
"""The mismatches of ``flowenvs benchmark --robustness``: env options of docs/robustness-env.md.
``Ra_factor`` f stands for ``randomize={"Ra": (f Ra, f Ra)}``: the plant runs at f times
the configured (design) Ra, which the model-based agents see.  Lags in diffusion times
(the report's Fig. 7 values; one env step is 2e-3), noise std in Delta T (the rolls have
theta_rms 0.21), height error std in d (the report's Fig. 8)."""

ROBUSTNESS_ENVS = ("RBCSuppress-v0",)
"""Default env ids of ``--robustness`` (the ids with shipped learners and a DNS)."""


def _scenario_kwargs(spec: dict, base_kw: dict, Ra: float) -> dict:
    """The env kwargs of one scenario: ``base_kw`` plus the scenario's options, with
    ``Ra_factor`` turned into a fixed off-design plant Ra (``Ra``: the nominal one)."""
    kw = dict(spec)
    f = kw.pop("Ra_factor", None)
    if f is not None:
        kw["randomize"] = {"Ra": (f * Ra, f * Ra)}
    return {**base_kw, **kw}


def run_robustness(args) -> dict:
    """``flowenvs benchmark --robustness``: every agent at nominal and under each mismatch of
    :data:`ROBUSTNESS_SCENARIOS`, on the same (held-out) seeds.

    The agents are built once per env on the nominal env (the model-based ones design on its
    public parameters, i.e. at the nominal Ra, planes and without lag), then each runs one
    batched episode per scenario (member ``i`` seeded ``seed_start + i``; the mismatch draws
    do not touch the initial state, so every scenario starts from the same rolls).  The
    agents: the registered ones that apply, the shipped models (unless ``--no-shipped``) and
    any ``--model``; the ``--results`` folder is not searched here.  Writes
    ``robustness.md``, ``robustness.csv`` (one row per env, scenario and agent),
    ``robustness.json`` and ``robustness.png`` into ``--out`` (default
    ``results/robustness``)."""
    import gymnasium as gym
    from tqdm.auto import tqdm

    from . import __version__
    from .agents import parse_kwargs
    from .provenance import provenance

    t_start = time.perf_counter()
    out = Path(args.out if args.out != "results/benchmark" else "results/robustness")
    out.mkdir(parents=True, exist_ok=True)
    env_ids = list(args.env) if args.env else list(ROBUSTNESS_ENVS)
    n_seeds = args.seeds if args.seeds is not None else (QUICK_SEEDS if args.quick else 5)
    if n_seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {n_seeds}")
    seeds = list(range(args.seed_start, args.seed_start + n_seeds))
    user_kw = parse_kwargs(args.kw)
    names = list(getattr(args, "scenario", None) or ROBUSTNESS_SCENARIOS)
    for n in names:
        if n not in ROBUSTNESS_SCENARIOS:
            raise ValueError(f"unknown scenario {n!r}; available: {list(ROBUSTNESS_SCENARIOS)}")
    notes: list[str] = []
    results: dict = {}
    for env_id in env_ids:
        if env_id not in gym.registry or not env_id.startswith("RBC"):
            raise ValueError(f"--robustness needs a convection env id (RBC...), got {env_id!r}")
        base_kw = {**(QUICK.get(env_id, {}) if args.quick else {}), **user_kw}
        env = gym.make(env_id, **base_kw)
        # the shipped models and --model ones only: a local results folder holds whatever was
        # trained there, which is not a reproducible set
        agents = _agents_for(env_id, env, SimpleNamespace(**{**vars(args), "results": None}), notes)
        n_steps = getattr(env.unwrapped, "max_steps", None) or 0
        linear = bool(getattr(env.unwrapped.config, "linear", False))
        mode = "vector_entry_point" if gym.spec(env_id).vector_entry_point is not None else "sync"
        res = {"env_kwargs": base_kw, "seeds": seeds, "scenarios": {}, "metrics": {}, "wall_s": {}}
        total = n_steps * len(agents) * len(names)
        with tqdm(total=total, desc=f"{env_id} robustness", disable=args.quiet, leave=False) as bar:
            for sc in names:
                kw = _scenario_kwargs(ROBUSTNESS_SCENARIOS[sc], base_kw, float(env.unwrapped.config.Ra))
                res["scenarios"][sc] = {k: v for k, v in kw.items() if k not in base_kw or base_kw[k] != v}
                venv = gym.make_vec(env_id, num_envs=n_seeds, vectorization_mode=mode, **kw)
                for name, agent in agents.items():
                    bar.set_postfix_str(f"{sc}: {name}")
                    t0 = time.perf_counter()
                    ep = rollout(venv, agent, seeds, progress=bar)
                    res["wall_s"].setdefault(sc, {})[name] = round(time.perf_counter() - t0, 3)
                    res["metrics"].setdefault(sc, {})[name] = [
                        _episode_metrics(ep, i, False) for i in range(n_seeds)
                    ]
                venv.close()
        res["linear"] = linear
        res["agents"] = {name: getattr(a, "name", repr(a)) for name, a in agents.items()}
        results[env_id] = res
        env.close()
    md, rows = _robustness_tables(results, names)
    fig = _robustness_plot(results, names, out)
    (out / "robustness.md").write_text(md)
    _write_csv(rows, out / "robustness.csv")
    wall = time.perf_counter() - t_start
    record = {
        "package_version": __version__, "provenance": provenance(), "quick": bool(args.quick),
        "seeds": seeds, "notes": notes, "wall_s": round(wall, 2),
        "scenarios": {n: ROBUSTNESS_SCENARIOS[n] for n in names},
        "envs": results,
    }
    (out / "robustness.json").write_text(json.dumps(_jsonable(record), indent=1, allow_nan=True))
    head = f"flowenvs benchmark --robustness: {len(env_ids)} env(s), seeds {seeds}"
    if args.quick:
        head += "\nQUICK mode: " + "; ".join(f"{e} {QUICK.get(e, {}) or 'defaults'}" for e in env_ids)
    print(head + "\n")
    print(md)
    for n in notes:
        print("note:", n)
    print(f"wrote {out / 'robustness.md'}, robustness.csv, robustness.json, {fig}  ({wall:.1f} s)")
    return record


def _robustness_tables(results: dict, names: list):
    """Markdown: per env, agents x scenarios, each cell the mean return (± std over seeds)
    and the episodes that reached Nu - 1 < 1e-2 (theta_rms < 1e-2 times its start on a
    linear twin is not measured: there the cell is the return only); CSV: one row per env,
    scenario and agent."""
    md, rows = [], []
    for env_id, res in results.items():
        n = len(res["seeds"])
        lin = res["linear"]
        md.append(f"### {env_id}: return{'' if lin else ' [episodes with Nu-1 < 1e-2]'}, {n} seed"
                  f"{'s' if n > 1 else ''} {res['seeds']}; kwargs {res['env_kwargs'] or 'default'}\n")
        md.append("| agent | " + " | ".join(names) + " |")
        md.append("|---|" + "---|" * len(names))
        agents = list(next(iter(res["metrics"].values())))
        for a in agents:
            cells = []
            for sc in names:
                ms = res["metrics"][sc][a]
                mean, std = _stat([m["return"] for m in ms])
                cell = _fmt(mean, std, "{:.4g}", n)
                reached = sum(math.isfinite(m.get("time_to_nu_1e-2", math.inf)) for m in ms)
                div = sum(m["diverged"] for m in ms)
                if not lin:
                    cell += f" [{reached}/{n}]"
                if div:
                    cell += f" ({div} div.)"
                cells.append(cell)
                row = {"env_id": env_id, "scenario": sc, "agent": a, "seeds": n,
                       "return_mean": mean, "return_std": std, "reached_nu_1e-2": None if lin else reached,
                       "diverged": div, "wall_s": res["wall_s"][sc][a]}
                for key in ("final_nu_minus_1", "time_to_nu_1e-2", "control_power", "final_theta_rms"):
                    row[f"{key}_mean"], row[f"{key}_std"] = _stat([m.get(key, math.nan) for m in ms])
                rows.append(row)
            md.append(f"| {a} | " + " | ".join(cells) + " |")
        md.append("")
        md.append("Scenarios: " + "; ".join(f"{sc}: {res['scenarios'][sc] or 'none'}" for sc in names))
        md.append("")
    return "\n".join(md), rows


def _robustness_plot(results: dict, names: list, out: Path) -> str:
    """Grouped bars: the cost (minus the return, log scale) of every agent per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_env = len(results)
    fig, axes = plt.subplots(n_env, 1, figsize=(max(8.0, 1.1 * len(names) + 4), 3.8 * n_env), squeeze=False)
    for ax, (env_id, res) in zip(axes[:, 0], results.items()):
        agents = list(next(iter(res["metrics"].values())))
        w = 0.8 / max(1, len(agents))
        x = np.arange(len(names))
        for j, a in enumerate(agents):
            st = [_stat([-m["return"] for m in res["metrics"][sc][a]]) for sc in names]
            mean = np.array([s[0] for s in st])
            std = np.array([0.0 if math.isnan(s[1]) else s[1] for s in st])
            ax.bar(x + (j - (len(agents) - 1) / 2) * w, mean, w, yerr=std, capsize=2, color=f"C{j % 10}", label=a)
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=20, ha="right", fontsize=8)
        ax.set_yscale("log")
        ax.set_ylabel("cost = -return (mean ± std)")
        ax.set_title(f"{env_id}: cost at nominal and under each mismatch ({len(res['seeds'])} seeds)", fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    fig.savefig(out / "robustness.png", dpi=120)
    plt.close(fig)
    return "robustness.png"


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)  # "inf", "nan": strict JSON has no such numbers
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    return repr(x)


def add_parser(sub):
    """Add the ``benchmark`` subcommand to an argparse subparsers object."""
    b = sub.add_parser(
        "benchmark",
        help="run every applicable agent on every selected env over the same seeds; tables and plots",
        description=__doc__.split("\n\n")[0],
    )
    b.add_argument("--env", action="append", help="env id (repeatable); default every registered RBC id")
    b.add_argument("--agent", action="append", help="agent name (repeatable); default every applicable one")
    b.add_argument("--seeds", type=int, default=None, help=f"number of seeds (default 5; {QUICK_SEEDS} with --quick)")
    b.add_argument("--seed-start", type=int, default=0, help="first seed (default 0)")
    b.add_argument("--results", default="results", help="folder searched for trained SB3 models (default results)")
    b.add_argument("--no-shipped", dest="no_shipped", action="store_true",
                   help="do not load the trained models shipped with the package")
    b.add_argument("--model", action="append", metavar="PATH", help="trained SB3 model.zip or its folder (repeatable)")
    b.add_argument("--kw", action="append", metavar="KEY=VALUE", help="env keyword argument for every env (repeatable)")
    b.add_argument("--quick", action="store_true", help="small grids, short episodes, 2 seeds: <= 3 min")
    b.add_argument("--gain", type=float, default=3.0, help="proportional gain K (default 3)")
    b.add_argument("--z-s", dest="z_s", type=float, default=0.5, help="sensor plane of the proportional law")
    b.add_argument("--lqg-order", dest="lqg_order", type=int, default=8,
                   help="states per wavenumber of the balanced-truncation lqg_reduced compensator (default 8)")
    b.add_argument("--robustness", action="store_true",
                   help="every agent at nominal and under each mismatch (actuator lag, sensor noise, sensor-plane "
                        "height error, Ra +-20%%) on RBCSuppress-v0 (or --env): robustness.md/.csv/.png")
    b.add_argument("--scenario", action="append", metavar="NAME",
                   help="with --robustness: run only these scenarios (repeatable; default all)")
    b.add_argument("--out", default="results/benchmark",
                   help="output folder (default results/benchmark; results/robustness with --robustness)")
    b.add_argument("--quiet", action="store_true", help="no progress bars")
    return b
