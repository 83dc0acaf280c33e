"""The LQG's design weights against the actuator bound, from convection (docs/onset-map.md).

From the rolls above Ra 1e4 the LQG designed at the plant's Ra saturates from the first step
to the last (the onset map).  Would a gentler design stay inside the bound?  For each Ra, each
control weight ``gamma`` (``LQGController``: the cost is the state's plus ``gamma`` times the
wall temperature's), each prescribed decay rate and each way of meeting the bound (``clip``
pointwise or ``scale`` the whole pattern), one episode of ``RBCSuppress-v0`` from its default
start (or ``--start modes``) on the preset grid and step at that Ra, recording per env step the
demand: the peak |wall temperature| the controller asks for over the bound
(``LQGController.demand``, before clipping or scaling; above 1 the action saturates).

A large ``gamma`` with decay rate 0 approaches the least-effort stabilising design (the
regulator then only reflects the unstable poles), so its demand is about the least any LQG of
this model asks for in that state.

Reported per case: the demand at the first env step, its median and its value at the end;
the fraction of steps saturated; the final and time-mean Nu - 1; "held" (the onset map's test,
``rbc_onset_map.holds``).

Usage::

    python scripts/rbc_lqg_weights.py [--ra 1e4,1.5e4,2e4,3e4] [--gammas 0.1,1e3,1e5]
        [--decay-rates 20,0] [--saturation clip,scale] [--start rolls|modes]
        [--init-amplitude 1e-4] [--seed 0] [--kw KEY=VALUE ...] [--out results/rbc/lqg_weights]

``--kw`` passes env keyword arguments (repeatable), for example another grid, step or actuator
count: ``--kw nx=64 --kw nz=33 --kw dt=1e-4 --kw control_interval=5 --kw n_act=48 --kw n_obs=48``.

Cost (one core): a case takes 1-4 s at Ra <= 1.5e4 (64 x 33) and 3-10 s at 2e4-3e4
(128 x 33); the designs of a new weight at a new Ra some seconds more.  Writes
``lqg_weights.md`` and ``lqg_weights.json`` under ``--out``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import flowenvs  # noqa: E402,F401
from flowenvs.agents import parse_kwargs  # noqa: E402
from flowenvs.controllers import LQGController  # noqa: E402
sys.path.insert(0, str(Path(__file__).resolve().parent))
from rbc_onset_map import holds, late_growth  # noqa: E402  (the onset map's test of "held")


def floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def run_case(env, ctl, seed: int) -> dict:
    """One episode of ``ctl`` on ``env``: its demand (first, median, last, fraction above 1) and
    its Nu - 1 (final, mean; held or not)."""
    obs, info = env.reset(seed=seed)
    ctl.reset()
    demand, nu1, start, diverged = [], [], True, False
    while True:
        a, _ = ctl.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        demand.append(float(ctl.demand[0]))
        obs, r, term, trunc, info = env.step(a)
        nu1.append(0.5 * (info["nu_lower"] + info["nu_upper"]) - 1.0)
        if term:
            diverged = bool(info.get("diverged", True))
            break
        if trunc:
            break
    cfg = env.unwrapped.config
    dt_env = cfg.control_interval * env.unwrapped.params.dt
    d = np.asarray(demand)
    final = float(nu1[-1])
    growth = late_growth(np.asarray(nu1), dt_env)
    return dict(
        demand_first=float(d[0]), demand_median=float(np.median(d)), demand_last=float(d[-1]),
        sat=float(np.mean(d > 1.0)), final=final, mean=float(np.mean(nu1)), diverged=diverged,
        steps=len(nu1), held=holds(final, growth, len(nu1) * dt_env, diverged),
    )


def table(rows: list[dict]) -> str:
    head = ("| Ra | gamma | decay rate | bound | demand / bound: first, median, last | steps saturated "
            "| final Nu - 1 | mean Nu - 1 | held |\n|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {r['Ra']:g} | {r['gamma']:g} | {r['decay_rate']:g} | {r['saturation']} | "
        f"{r['demand_first']:.3g}, {r['demand_median']:.3g}, {r['demand_last']:.3g} | {100 * r['sat']:.0f}% | "
        f"{r['final']:.2e}{' (diverged)' if r['diverged'] else ''} | {r['mean']:.2e} | "
        f"{'**yes**' if r['held'] else 'no'} |\n"
        for r in rows
    )
    return head + body


def parse(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ra", type=floats, default=floats("1e4,1.5e4,2e4,3e4"))
    ap.add_argument("--gammas", type=floats, default=floats("0.1,1e3,1e5"), help="control weights")
    ap.add_argument("--decay-rates", type=floats, default=floats("20,0"),
                    help="prescribed decay rates (1 / diffusion time); 20 is the package default")
    ap.add_argument("--saturation", default="clip,scale", help="comma list of clip, scale")
    ap.add_argument("--start", choices=("rolls", "modes"), default=None,
                    help="the env's default start (rolls up to 3e4) unless given")
    ap.add_argument("--init-amplitude", type=float, default=1e-4, help="with --start modes")
    ap.add_argument("--seed", type=int, default=0, help="reset seed of the episode")
    ap.add_argument("--kw", action="append", metavar="KEY=VALUE", help="env keyword argument (repeatable)")
    ap.add_argument("--out", type=Path, default=Path("results/rbc/lqg_weights"))
    a = ap.parse_args(argv)
    a.saturation = [s.strip() for s in a.saturation.split(",") if s.strip()]
    try:
        a.env_kw = parse_kwargs(a.kw)
    except ValueError as e:
        ap.error(str(e))
    bad = [s for s in a.saturation if s not in ("clip", "scale")]
    if bad:
        ap.error(f"--saturation takes clip and scale, got {bad}")
    if not a.ra or not a.gammas or not a.decay_rates:
        ap.error("--ra, --gammas and --decay-rates need at least one value each")
    return a


def main(argv=None):
    a = parse(argv)
    kw = dict(a.env_kw)
    if a.start is not None:
        kw["initial_state"] = a.start
    if a.start == "modes":
        kw["init_amplitude"] = a.init_amplitude
    cases = list(itertools.product(a.ra, a.gammas, a.decay_rates, a.saturation))
    rows, envs = [], {}
    for Ra, gamma, rate, sat in tqdm(cases, desc="LQG weights", unit="episode"):
        if Ra not in envs:
            envs[Ra] = gym.make("RBCSuppress-v0", Ra=Ra, **kw)
        env = envs[Ra]
        ctl = LQGController.from_env(env, gamma=gamma, decay_rate=rate, saturation=sat)
        rows.append(dict(Ra=Ra, gamma=gamma, decay_rate=rate, saturation=sat, **run_case(env, ctl, a.seed)))
        tqdm.write(table(rows[-1:]).splitlines()[-1])
    a.out.mkdir(parents=True, exist_ok=True)
    md = table(rows)
    (a.out / "lqg_weights.md").write_text(md)
    (a.out / "lqg_weights.json").write_text(json.dumps(dict(args={k: str(v) for k, v in vars(a).items()},
                                                            rows=rows), indent=1))
    print(md)
    print(f"wrote {a.out / 'lqg_weights.md'} and lqg_weights.json")


if __name__ == "__main__":
    main()
