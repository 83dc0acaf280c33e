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
  (a = 0.1, c = -2, varicose, at the box's fundamental 2 pi / 2.67 in the minimal box),
  from the held-out "test" snapshots (:data:`EVAL_KW`).

The pieces: :mod:`flowenvs.benchmark_episodes` (agents, rollouts, metrics),
:mod:`flowenvs.benchmark_report` (tables, figures), :mod:`flowenvs.benchmark_robustness`.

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

import json
import time
from pathlib import Path

from .benchmark_episodes import (  # noqa: F401  (re-exported: public names of this module)
    EVAL_KW,
    NU_THRESHOLD,
    QUICK,
    QUICK_SEEDS,
    SHIPPED_MODELS,
    agent_budget,
    agents_for,
    episode_metrics,
    find_models,
    is_channel,
    jsonable,
    rollout,
)
from .agents import add_agent_options
from .benchmark_report import benchmark_plots, benchmark_tables, series_for_plot, write_csv
from .benchmark_robustness import ROBUSTNESS_ENVS, ROBUSTNESS_SCENARIOS, run_robustness  # noqa: F401

__all__ = [
    "QUICK", "QUICK_SEEDS", "SHIPPED_MODELS", "ROBUSTNESS_SCENARIOS", "run_benchmark", "run_robustness",
    "add_parser", "find_models", "rollout",
]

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
        kw = {**EVAL_KW.get(env_id, {}), **(QUICK.get(env_id, {}) if args.quick else {}), **user_kw}
        env = gym.make(env_id, **kw)
        t_build = time.perf_counter()
        agents = agents_for(env_id, env, args, notes)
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
        channel = is_channel(env_id) or (first is not None and any(first["series"]["drag"]))
        metrics = {
            name: [episode_metrics(ep, i, channel, cfg) for i in range(n_seeds)] for name, ep in episodes.items()
        }
        plot_series = {}
        label, log = "", False
        for name, ep in episodes.items():
            t, Y, label, log = series_for_plot(ep, n_seeds, channel, linear)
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
            "budgets": {name: agent_budget(a) for name, a in agents.items()},
        }
        venv.close()
        env.close()
    table, rows = benchmark_tables(results)
    files = benchmark_plots(results, out)
    (out / "table.md").write_text(table)
    write_csv(rows, out / "table.csv")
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
    (out / "results.json").write_text(json.dumps(jsonable(record), indent=1, allow_nan=True))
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
    add_agent_options(b)
    b.add_argument("--robustness", action="store_true",
                   help="every agent at nominal and under each mismatch (actuator lag, sensor noise, sensor-plane "
                        "height error, Ra +-20%%) on RBCSuppress-v0 (or --env): robustness.md/.csv/.png")
    b.add_argument("--scenario", action="append", metavar="NAME",
                   help="with --robustness: run only these scenarios (repeatable; default all)")
    b.add_argument("--out", default="results/benchmark",
                   help="output folder (default results/benchmark; results/robustness with --robustness)")
    b.add_argument("--quiet", action="store_true", help="no progress bars")
    return b
