"""Opposition control (Choi, Moin & Kim 1994) against no control on ChannelTurbulent-v0.

Usage::

    python scripts/channel_opposition.py                        # minimal box, 3 seeds, 30 h/U_c
    python scripts/channel_opposition.py --seeds 1000 1001 1002 1003 --episode-time 40 \\
        --gain 1 --y-plus 15 --out results/channel_opposition
    python scripts/channel_opposition.py --kw box=report          # the report's box (prepare it first)
    python scripts/channel_opposition.py --kw box=report --episode-time 60 --no-zero   # opposition only

Both agents run from the same held-out seeded turbulent starts (default seeds 1000-1002,
not the 0.. of training and the benchmark), each as one batched episode
(``ChannelTurbulentVectorEnv``, one member per seed).  Over the second half of the
episode, per seed and then mean +- std: the mean drag ``<D>``, the drag reduction against
the env's reference (the uncontrolled time-mean drag of the stored run, ``D_ref``) and
against zero control on the same start, the actuation power ``<P_input>``, the efficiency
``eta = (P_ref - <P_pump>) / <P_input>`` (pumping power saved per actuation power, with
``P_ref = (4/3) D_ref / Re``) and the net saving ``(P_ref - <P_pump> - <P_input>) / P_ref``.
Choi, Moin & Kim report about 25% drag reduction at Re_tau 180 (y+ = 10, gain 1); the
minimal box and 16 x 65 x 16 grid are coarser than theirs.  Writes ``summary.json`` and
``drag.png`` (D against time, per agent: mean over seeds and min-max band) and the time
series (``series.npz``: ``<agent>_time``, ``_drag``, ``_p_input``, ``_p_pump``, ``_clipped``,
members x samples; and at the end of each env step ``_tke``, the fluctuation energy about the
horizontal means per unit plan area, ``int <u'u' + v'v' + w'w'>/2 dy``, and ``_fik``, the
drag the Reynolds stress accounts for, ``ChannelPlant.fik_drag``: 2 when laminar) into ``--out``.
About 0.15 s per env step per member on a shared 2-core CPU: 3 seeds x 300 steps x 2 agents
is about 5 minutes (the report's box: about 1.2 s per env step per member, 39 minutes).  One
h/U_c is t+ = Re_tau^2 / Re: 7.5 in the minimal box, 4.0 in the report's (there 30 h/U_c ends
at t+ 120, before opposition control has settled; ``--episode-time 60`` and ``--no-zero``, which
skips the zero-control run and so the reduction against it, halve the cost of a longer run).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def run(agent_name: str, seeds, env_kw: dict, gain: float, bar=None) -> dict:
    """One batched episode of ``agent_name`` from ``seeds``; per-member time series."""
    from types import SimpleNamespace

    from flowenvs.agents import make_agent
    from flowenvs.envs.channel_turbulent import ChannelTurbulentVectorEnv

    vec = ChannelTurbulentVectorEnv(num_envs=len(seeds), **env_kw)
    agent = make_agent(agent_name, vec, SimpleNamespace(opposition_gain=gain))
    obs, info = vec.reset(seed=[int(s) for s in seeds])
    series = {k: [np.asarray(info[k], dtype=float)] for k in ("time", "drag")}
    for k in ("p_input", "p_pump", "clipped", "tke", "fik"):
        series[k] = []
    plant = vec.plant
    start = np.ones(len(seeds), dtype=bool)
    diverged = np.zeros(len(seeds), dtype=bool)
    for _ in range(vec.max_steps):
        action, _ = agent.predict(obs, episode_start=start, deterministic=True)
        start[:] = False
        obs, r, term, trunc, info = vec.step(action)
        for k in ("time", "drag", "p_input", "p_pump", "clipped"):
            series[k].append(np.asarray(info[k], dtype=float))
        prof = plant.fluctuation_profiles()  # the state at the end of the env step
        series["tke"].append(0.5 * plant.cheb.integrate(prof["uu"] + prof["vv"] + prof["ww"]))
        series["fik"].append(plant.fik_drag())
        diverged |= np.asarray(info["diverged"], dtype=bool)
        if bar is not None:
            bar.update(1)
        if term.any():
            break
    out = {k: np.stack(v, axis=1) for k, v in series.items()}  # (members, samples)
    out["diverged"] = diverged
    out["config"] = vec.config
    vec.close()
    return out


def metrics(ep: dict, i: int, cfg) -> dict:
    """Second-half means of member ``i`` (the step infos, not the reset's)."""
    def half(key):
        a = ep[key][i][1:] if key in ("time", "drag") else ep[key][i]  # drop the reset's sample
        return float(np.mean(a[len(a) // 2:]))

    D_ref, P_ref = cfg.reference_drag, cfg.reference_power
    D, P_in, P_pump = half("drag"), half("p_input"), half("p_pump")
    eff = (P_ref - P_pump) / P_in if P_in > 1e-9 * P_ref else float("nan")
    return {"mean_drag": D, "drag_reduction_pct": 100.0 * (1.0 - D / D_ref), "p_input": P_in,
            "efficiency": eff, "net_saving": (P_ref - P_pump - P_in) / P_ref,
            "clipped_per_step": float(np.mean(ep["clipped"][i])), "diverged": bool(ep["diverged"][i])}


def main(argv=None):
    from tqdm.auto import tqdm

    from flowenvs.agents import parse_kwargs

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1000, 1001, 1002], help="held-out start seeds")
    ap.add_argument("--episode-time", type=float, default=30.0, help="h/U_c (default 30, t+ of about 230)")
    ap.add_argument("--gain", type=float, default=1.0, help="opposition gain (default 1)")
    ap.add_argument("--y-plus", type=float, default=15.0, help="detection plane y+ (default 15)")
    ap.add_argument("--kw", action="append", metavar="KEY=VALUE", help="env keyword argument (repeatable)")
    ap.add_argument("--no-zero", action="store_true",
                    help="run opposition only (half the cost; no drag reduction against zero on the same starts)")
    ap.add_argument("--out", default="results/channel_opposition")
    args = ap.parse_args(argv)
    agents = ("opposition",) if args.no_zero else ("zero", "opposition")

    env_kw = {**parse_kwargs(args.kw), "episode_time": args.episode_time, "plane_y_plus": args.y_plus}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from flowenvs.envs.channel_turbulent import ChannelTurbulentConfig

    cfg = ChannelTurbulentConfig(**env_kw)
    t0 = time.perf_counter()
    eps = {}
    with tqdm(total=len(agents) * cfg.n_steps, desc=", ".join(agents), unit="step") as bar:
        for name in agents:
            bar.set_postfix_str(name)
            eps[name] = run(name, args.seeds, env_kw, args.gain, bar=bar)
    wall = time.perf_counter() - t0
    per_seed = {name: [metrics(ep, i, cfg) for i in range(len(args.seeds))] for name, ep in eps.items()}
    for i in range(len(args.seeds) if "zero" in per_seed else 0):
        per_seed["opposition"][i]["drag_reduction_vs_zero_pct"] = 100.0 * (
            1.0 - per_seed["opposition"][i]["mean_drag"] / per_seed["zero"][i]["mean_drag"])

    def stat(name, key):
        a = np.array([m[key] for m in per_seed[name]], dtype=float)
        return {"mean": float(np.mean(a)), "std": float(np.std(a))}

    keys = ("mean_drag", "drag_reduction_pct", "p_input", "efficiency", "net_saving", "clipped_per_step")
    summary = {
        "env_kwargs": env_kw, "seeds": args.seeds, "gain": args.gain, "y_plus": args.y_plus,
        "D_ref": cfg.reference_drag, "Re_tau": cfg.re_tau, "plane_y": cfg.plane_y,
        "params": cfg.params.__dict__, "wall_s": round(wall, 1),
        "window": [args.episode_time / 2, args.episode_time],
        "mean": {name: {k: stat(name, k) for k in keys} for name in per_seed},
        "opposition_dr_vs_zero_pct": stat("opposition", "drag_reduction_vs_zero_pct") if "zero" in per_seed else None,
        "per_seed": per_seed,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    np.savez_compressed(out / "series.npz", seeds=np.asarray(args.seeds),
                        **{f"{name}_{k}": v for name, ep in eps.items() for k, v in ep.items()
                           if k in ("time", "drag", "p_input", "p_pump", "clipped", "tke", "fik")})
    print(f"ChannelTurbulent-v0 {env_kw}, seeds {args.seeds}, D_ref {cfg.reference_drag:.4g} "
          f"(Re_tau {cfg.re_tau:.1f}), second half of {args.episode_time:g} h/U_c, {wall:.0f} s\n")
    print("| agent | <D> | DR % vs D_ref | DR % vs zero | P_input | efficiency | net saving | clipped/step |")
    print("|---|---|---|---|---|---|---|---|")
    for name in per_seed:
        m = summary["mean"][name]
        vz = summary["opposition_dr_vs_zero_pct"] if name == "opposition" else None  # None without zero
        f = lambda s, fmt="{:.4g}": f"{fmt.format(s['mean'])} ± {s['std']:.2g}"  # noqa: E731
        print(f"| {name} | {f(m['mean_drag'])} | {f(m['drag_reduction_pct'], '{:.3g}')} | "
              f"{f(vz, '{:.3g}') if vz else '-'} | {f(m['p_input'], '{:.3g}')} | {f(m['efficiency'], '{:.3g}')} | "
              f"{f(m['net_saving'], '{:.3g}')} | {m['clipped_per_step']['mean']:.3g} |")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        for c, (name, ep) in enumerate(eps.items()):
            t = ep["time"][0]
            D = ep["drag"]
            ax.fill_between(t, D.min(axis=0), D.max(axis=0), color=f"C{c}", alpha=0.2, lw=0)
            ax.plot(t, D.mean(axis=0), color=f"C{c}", label=name)
        ax.axhline(cfg.reference_drag, color="k", ls="--", lw=1, label="D_ref (uncontrolled mean)")
        ax.set_xlabel("t (h/U_c)")
        ax.set_ylabel("D (step mean)")
        ax.set_title(f"opposition (gain {args.gain:g}, y+ {args.y_plus:g})" + ("" if args.no_zero else " vs zero")
                     + f", {len(args.seeds)} seeds")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "drag.png", dpi=110)
    except Exception as e:  # pragma: no cover
        print("no figure:", e)
    print(f"wrote {out / 'summary.json'}, {out / 'drag.png'}, {out / 'series.npz'}")
    return summary


if __name__ == "__main__":
    main()
