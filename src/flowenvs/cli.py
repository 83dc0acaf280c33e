"""The ``flowenvs`` command.

``flowenvs run ENV_ID --agent NAME [--agent NAME ...]`` runs one episode per agent and
seed, prints a markdown table of the metrics and writes ``nusselt.png`` (convection) or
``drag.png`` (channel), the metric against time, and ``fields.png`` (the final temperature field of each agent) into
``--out``.  An agent is a registered name (:data:`flowenvs.agents.AGENTS`) or ``model:PATH``, a trained
stable-baselines3 model (``model.zip`` or the results folder of ``baselines/train.py``).

``flowenvs benchmark [--env ID ...] [--seeds N] [--quick]`` runs every applicable agent
and every trained model found under ``--results`` on every selected env over the same
seeds, and writes tables, plots and a provenance record (:mod:`flowenvs.benchmark`).
``flowenvs benchmark --robustness [--quick]`` runs them at nominal and under each mismatch
(actuator lag, sensor noise, sensor-plane height error, Ra +-20%; docs/robustness-env.md).

``flowenvs prepare ENV_ID [--kw KEY=VALUE ...]`` builds (once, with progress bars) and caches
the initial states that the env needs: the turbulent states of a channel box and grid
(``ChannelTurbulent-v0`` with ``--kw box=report``, or another grid), or the developed
convecting state of a convection env at high Ra (``RBCSuppress-v0 --kw Ra=1e6``); it only
reports where they are when they already exist (shipped with the package or cached).
"""

from __future__ import annotations

import os

# the solvers use many tiny BLAS calls: threads only add overhead and contention
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

__all__ = ["main", "make_agent", "AGENTS", "run_episode"]


from .agents import AGENTS, add_agent_options, make_agent, parse_kwargs, parse_value  # noqa: E402

_parse_value = parse_value  # deprecated alias (flowenvs 0.1); use flowenvs.agents.parse_value


def run_episode(env, agent, seed: int, progress=None):
    """One episode; returns a dict of time series (time, nu, reward) and the final env."""
    obs, info = env.reset(seed=seed)
    if hasattr(agent, "reset"):
        agent.reset(seed=seed)
    ts, nus, rews = [info.get("time", 0.0)], [_nu(info)], []
    start = True
    while True:
        action, _ = agent.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        obs, r, term, trunc, info = env.step(action)
        ts.append(info.get("time", np.nan))
        nus.append(_nu(info))
        rews.append(r)
        if progress is not None:
            progress.update(1)
        if term or trunc:
            break
    return {
        "metric": "Nu" if "nu_lower" in info else "D",
        "time": np.array(ts),
        "nu": np.array(nus),
        "reward": np.array(rews),
        "diverged": bool(info.get("diverged", False)),
    }


def _nu(info):
    if "nu_lower" in info:
        return 0.5 * (info["nu_lower"] + info["nu_upper"])
    return info.get("drag", np.nan)


def _cmd_run(args) -> int:
    import gymnasium as gym
    from tqdm.auto import tqdm

    import flowenvs  # noqa: F401  (registers the ids)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kwargs = parse_kwargs(args.kw)
    results = {}
    fields = {}
    for name in args.agent:
        env = gym.make(args.env_id, **kwargs)
        agent = make_agent(name, env, args)
        u = env.unwrapped
        n_steps = getattr(u, "max_steps", None)
        runs = []
        t0 = time.perf_counter()
        with tqdm(total=(n_steps or 0) * len(args.seed), desc=name, disable=args.quiet, leave=False) as bar:
            for seed in args.seed:
                runs.append(run_episode(env, agent, seed, progress=bar))
        wall = time.perf_counter() - t0
        results[name] = (runs, wall)
        if hasattr(u, "plant") and hasattr(u.plant, "temperature_field"):
            fields[name] = (u.plant.temperature_field()[0], u.plant)
        env.close()
    metric = next(iter(results.values()))[0][0]["metric"]
    lines = [
        f"| agent | final {metric} | mean {metric} (last 20%) | min {metric} | return | diverged | wall s |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, (runs, wall) in results.items():
        fin = np.array([r["nu"][-1] for r in runs])
        tail = np.array([np.mean(r["nu"][int(0.8 * len(r["nu"])) :]) for r in runs])
        mn = np.array([np.min(r["nu"]) for r in runs])
        ret = np.array([np.sum(r["reward"]) for r in runs])
        div = sum(r["diverged"] for r in runs)
        lines.append(
            f"| {name} | {_pm(fin)} | {_pm(tail)} | {_pm(mn)} | {_pm(ret, 3)} | {div}/{len(runs)} | {wall:.1f} |"
        )
    table = "\n".join(lines)
    print(f"\n{args.env_id}, seeds {args.seed}\n")
    print(table)
    (out / "table.md").write_text(table + "\n")
    _plot(results, fields, out, metric, args.env_id)
    png = "nusselt.png" if metric == "Nu" else "drag.png"
    print(f"\nwrote {out / 'table.md'}, {out / png}" + (f", {out / 'fields.png'}" if fields else ""))
    return 0


def _pm(a, digits=5):
    a = np.asarray(a, dtype=float)
    if a.size == 1:
        return f"{a[0]:.{digits}f}"
    return f"{a.mean():.{digits}f} ± {a.std():.{digits}f}"


def _plot(results, fields, out: Path, metric: str, env_id: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, (runs, _) in results.items():
        for i, r in enumerate(runs):
            ax.plot(r["time"], r["nu"], color=f"C{list(results).index(name)}", label=name if i == 0 else None)
    ax.set_xlabel("t  [d²/κ]" if metric == "Nu" else "t  [h/U_c]")
    ax.set_ylabel("Nu  (mean of both walls)" if metric == "Nu" else "D")
    ax.set_title(env_id)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / ("nusselt.png" if metric == "Nu" else "drag.png"), dpi=120)
    plt.close(fig)
    if not fields:
        return
    fig, axes = plt.subplots(len(fields), 1, figsize=(7, 2.2 * len(fields)), squeeze=False)
    for ax, (name, (f, plant)) in zip(axes[:, 0], fields.items()):
        if f.ndim == 3:  # 3D: the x-z slice at y = 0
            f = f[0]
        x = plant.fourier.x
        z = plant.cheb.z
        im = ax.pcolormesh(x, z, f.T, shading="auto", cmap="RdBu_r")
        fig.colorbar(im, ax=ax, label="θ")
        ax.set_title(f"{name}: final temperature perturbation")
        ax.set_ylabel("z")
    axes[-1, 0].set_xlabel("x")
    fig.tight_layout()
    fig.savefig(out / "fields.png", dpi=120)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flowenvs", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run agents on an env and print a table of the metrics")
    r.add_argument("env_id")
    r.add_argument("--agent", action="append", help="agent name (repeatable); default zero and proportional")
    r.add_argument("--seed", type=int, action="append", help="seed (repeatable); default 0")
    add_agent_options(r)
    r.add_argument("--kw", action="append", metavar="KEY=VALUE",
                   help="env keyword argument (repeatable; numbers, True/False, None, comma-separated numbers as a tuple)")
    r.add_argument("--out", default="results/run", help="output folder (default results/run)")
    r.add_argument("--quiet", action="store_true", help="no progress bars")
    from .benchmark import add_parser as _add_benchmark

    _add_benchmark(sub)
    pr = sub.add_parser("prepare", help="build and cache the initial states of an env (once)",
                        description="Build (with progress bars) and cache the initial states that ENV_ID needs "
                                    "(turbulent channel states for its box and grid; convection rolls or a developed "
                                    "state at its Ra); a no-op when they exist (shipped or cached).")
    pr.add_argument("env_id")
    pr.add_argument("--kw", action="append", metavar="KEY=VALUE", help="env keyword argument (repeatable)")
    pr.add_argument("--quiet", action="store_true", help="no progress bars")
    return p


def prepare_params(env_id: str, kwargs: dict):
    """The plant parameters whose turbulent states ``env_id`` made with ``kwargs`` starts from
    (``ValueError`` for an env that does not start turbulent)."""
    import gymnasium as gym

    import flowenvs  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}")
    ep = gym.spec(env_id).entry_point
    if not isinstance(ep, str):  # pragma: no cover (flowenvs registers strings)
        raise ValueError(f"{env_id}: cannot inspect its entry point")
    import importlib

    module, name = ep.split(":")
    cls = getattr(importlib.import_module(module), name)
    from .envs.channel_turbulent import ChannelTurbulentConfig, turbulent_params

    cfg_cls = getattr(cls, "config_class", None)
    if cfg_cls is not None and issubclass(cfg_cls, ChannelTurbulentConfig):
        return turbulent_params(**kwargs)
    if cfg_cls is not None and kwargs.get("initial_state") == "turbulent":
        return cfg_cls(**kwargs).params  # e.g. ChannelDrag3D-v0 --kw initial_state=turbulent
    raise ValueError(f"{env_id} does not start from turbulent states (nothing to prepare): use ChannelTurbulent-v0 "
                     "or a 3D channel id with --kw initial_state=turbulent")


def _cmd_prepare(args) -> int:
    import gymnasium as gym

    import flowenvs  # noqa: F401  (registers the ids)
    from .physics.channel_turbulence import turbulent_states

    kwargs = parse_kwargs(args.kw)
    if args.env_id in gym.registry and str(gym.spec(args.env_id).entry_point).startswith("flowenvs.envs.rbc:"):
        # convection: rolls or a developed state from a cached spin-up (flowenvs.envs.rbc.prepare)
        from .envs.rbc import prepare
        from .physics.rbc_developed import SHIPPED_DIR

        t0 = time.perf_counter()
        path = prepare(args.env_id, progress=not args.quiet, **kwargs)
        if path is None:
            print(f"{args.env_id}: its initial state needs nothing built ahead")
        elif path.parent == SHIPPED_DIR:
            print(f"the initial state of {args.env_id} is shipped with the package, nothing to build: {path}")
        else:
            print(f"initial state of {args.env_id} ready in {time.perf_counter() - t0:.0f} s: {path}")
        return 0
    params = prepare_params(args.env_id, kwargs)
    grid = f"Re={params.Re:g}, box {params.Lx:.4g} x 2 x {params.Lz:.4g}, grid {params.nx}x{params.ny}x{params.nz}"
    try:
        snap = turbulent_states(params)
    except FileNotFoundError:
        print(f"building the turbulent states of {args.env_id} ({grid}); an interrupted build resumes from its "
              "checkpoint when run again", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        snap = turbulent_states(params, build=True, progress=not args.quiet)
        print(f"built {len(snap)} turbulent states in {time.perf_counter() - t0:.0f} s: {snap.path}"
              + (f" (uncontrolled mean drag {snap.mean_drag:.4g})" if snap.mean_drag is not None else ""))
        return 0
    print(f"turbulent states of {args.env_id} ({grid}) already exist, nothing to do: {snap.path} "
          f"({len(snap)} states" + (f", mean drag {snap.mean_drag:.4g})" if snap.mean_drag is not None else ")"))
    return 0


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.cmd == "run":
        args.agent = args.agent or ["zero", "proportional"]
        args.seed = args.seed or [0]
        try:
            return _cmd_run(args)
        except (ValueError, TypeError, FileNotFoundError) as e:
            print(f"flowenvs: error: {e}", file=sys.stderr)
            return 2
    if args.cmd == "prepare":
        try:
            return _cmd_prepare(args)
        except (ValueError, TypeError) as e:
            print(f"flowenvs: error: {e}", file=sys.stderr)
            return 2
    if args.cmd == "benchmark":
        from .benchmark import run_benchmark

        try:
            run_benchmark(args)
        except (ValueError, TypeError, FileNotFoundError) as e:
            print(f"flowenvs: error: {e}", file=sys.stderr)
            return 2
        return 0
    return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
