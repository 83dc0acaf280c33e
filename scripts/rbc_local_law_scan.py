"""The static local law on the 2D convection DNS: which gains bring the start back to conduction.

The law (``ProportionalController`` with one gain per sensor plane), pointwise in x:

    theta_c(x) = -(K1 theta(x, 0.2) + K2 theta(x, 0.5) + K3 theta(x, 0.8)),

clipped by the actuator bound: the policy class of the shipped shared-policy learners of
``RBCSuppress-v0`` (a linear map of the three local readings; docs/learners.md).  A scan of
that class at one Ra says whether a learner of the class can do better than it did, before any
training: if no law of the scan holds conduction, a learner of the class is not expected to.

The laws: the zero law, with ``--design`` the law designed on the DNS's discrete linear model
at that Ra (``ProportionalController.local_design``: the smallest largest closed-loop growth
rate over the resolved wavenumbers), the ``--gains`` given, then ``--random`` draws, each gain
``s 10^u`` with ``u`` uniform in [-0.5, 2] and the sign ``s`` negative with probability 0.23
(``sign(uniform(-0.3, 1))``), from ``numpy.random.default_rng(--seed)``.  Each law runs one
episode from each of ``--members`` starts (reset seeds 0, 1, ...; the env's default start, or
``--start modes``: conduction plus the growing eigenmodes at rms theta ``--init-amplitude``),
batched in one vector env on the env's preset grid and step at that Ra.

Reported per law: the median return (reward ``-(Nu - 1) - 0.01 <theta_c^2>`` per env step),
the median and largest final Nu - 1, and how many starts end held (the onset map's test,
``rbc_onset_map.holds``: final Nu - 1 < 1e-3, not diverged, not growing at the end).

Usage::

    python scripts/rbc_local_law_scan.py --ra 1.5e4 [--start rolls|modes] [--random 60] [--seed 0]
        [--design] [--gains "10,30,12;2.5,8.5,2"] [--members 8] [--out results/rbc/local_laws]

Cost: a law (300 env steps of 8 members) takes about 4 s on 64 x 33 (Ra <= 1.5e4) on one core
(62 laws at 1.5e4: 255 s beside two other jobs); the 128 x 33 preset of 1.5e4 < Ra <= 3e4 steps
20 solver steps per env step on twice the points, against 5 (not timed).
Writes ``local_laws_ra<Ra>_<start>.json`` and ``.md`` (the laws sorted by median return).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import flowenvs  # noqa: E402,F401
from flowenvs.controllers import ProportionalController  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rbc_onset_map import holds, late_growth  # noqa: E402  (the onset map's test of "held")


def draws(n: int, seed: int) -> list[np.ndarray]:
    """``n`` random gain triples (see the module docstring)."""
    rs = np.random.default_rng(seed)
    return [np.sign(rs.uniform(-0.3, 1, 3)) * 10 ** rs.uniform(-0.5, 2, 3) for _ in range(n)]


def parse_gains(text: str | None) -> list[np.ndarray]:
    if not text:
        return []
    out = []
    for part in text.split(";"):
        g = np.array([float(v) for v in part.split(",")])
        if g.shape != (3,):
            raise SystemExit(f"--gains: three gains per law (K1,K2,K3), got {part!r}")
        out.append(g)
    return out


def run_law(env, cfg, gains, members: int) -> dict:
    """One episode from each start of ``env`` (a vector env of ``members``, its config ``cfg``)
    under the law."""
    agent = ProportionalController.from_env(env, gains=gains)
    obs, info = env.reset(seed=list(range(members)))
    ret, done, diverged = np.zeros(members), np.zeros(members, bool), np.zeros(members, bool)
    series = []
    while not done.all():
        obs, r, term, trunc, info = env.step(agent.predict(obs)[0].astype(np.float32))
        ret += np.where(done, 0.0, r)
        diverged |= ~done & np.asarray(term)
        series.append(0.5 * (np.asarray(info["nu_lower"]) + np.asarray(info["nu_upper"])) - 1.0)
        done |= np.asarray(term) | np.asarray(trunc)
    d = series[-1]
    growth = [late_growth(s, cfg.dt * cfg.control_interval) for s in np.array(series).T]
    held = [holds(d[m], growth[m], cfg.episode_time, diverged[m]) for m in range(members)]
    return dict(K=[float(k) for k in gains], ret_med=float(np.median(ret)), ret=ret.tolist(),
                nu1_med=float(np.median(d)), nu1_max=float(d.max()), nu1=d.tolist(), growth=growth,
                held=int(np.sum(held)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ra", type=float, required=True, help="Rayleigh number (the env's preset grid and step)")
    ap.add_argument("--start", default=None, choices=["rolls", "developed", "modes"], help="initial state (default the env's)")
    ap.add_argument("--init-amplitude", type=float, default=1e-4, help="with --start modes: rms theta (default 1e-4)")
    ap.add_argument("--random", type=int, default=60, help="random laws drawn (default 60)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random laws")
    ap.add_argument("--gains", default=None, help='laws to try first, "K1,K2,K3;K1,K2,K3"')
    ap.add_argument("--design", action="store_true",
                    help="also the law designed on the linear model at this Ra (ProportionalController.local_design)")
    ap.add_argument("--members", type=int, default=8, help="starts per law (reset seeds 0 ... members - 1)")
    ap.add_argument("--out", default="results/rbc/local_laws")
    a = ap.parse_args(argv)
    if a.members < 1 or a.random < 0:
        raise SystemExit("--members must be >= 1 and --random >= 0")
    kw = dict(Ra=a.ra)
    if a.start is not None:
        kw["initial_state"] = a.start
        if a.start == "modes":
            kw["init_amplitude"] = a.init_amplitude
    env = gym.make_vec("RBCSuppress-v0", num_envs=a.members, vectorization_mode="vector_entry_point", **kw)
    cfg = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
    laws = [np.zeros(3)] + parse_gains(a.gains) + draws(a.random, a.seed)
    if a.design:
        law = ProportionalController.local_design(env)
        print(f"designed law at Ra {a.ra:g}: K = {tuple(round(float(g), 2) for g in law.gains)}, "
              f"largest linear growth rate {law.sigma_plant:.1f} per diffusion time", flush=True)
        laws.insert(1, law.gains)
    from tqdm.auto import tqdm

    rows, t0 = [], time.perf_counter()
    for g in tqdm(laws, desc=f"local laws at Ra {a.ra:g}"):
        rows.append(run_law(env, cfg, g, a.members))
    env.close()
    start = cfg.initial_state
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"local_laws_ra{a.ra:g}_{start}"
    meta = dict(Ra=a.ra, start=start, grid=cfg.grid_text(), dt=cfg.dt, control_interval=cfg.control_interval,
                episode_time=cfg.episode_time, members=a.members, random=a.random, seed=a.seed,
                wall_s=time.perf_counter() - t0)
    (out / f"{stem}.json").write_text(json.dumps(dict(meta=meta, laws=rows), indent=1))
    order = sorted(range(len(rows)), key=lambda i: -rows[i]["ret_med"])
    lines = [f"Static local laws at Ra {a.ra:g}, start {start}, grid {cfg.grid_text()}, {a.members} starts per law "
             f"({len(rows)} laws, {meta['wall_s']:.0f} s); sorted by median return", "",
             "| K1, K2, K3 | median return | median final Nu - 1 | largest final Nu - 1 | held |", "|---|---|---|---|---|"]
    for i in order:
        r = rows[i]
        lines.append(f"| {', '.join(f'{k:.3g}' for k in r['K'])} | {r['ret_med']:.1f} | {r['nu1_med']:.2e} | "
                     f"{r['nu1_max']:.2e} | {r['held']} / {a.members} |")
    (out / f"{stem}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:14]))
    held = [rows[i] for i in order if rows[i]["held"] == a.members]
    print(f"laws holding every start: {len(held)} of {len(rows)}; written to {out / stem}.md/.json")


if __name__ == "__main__":
    main()
