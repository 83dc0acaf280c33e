"""Gain scheduling of the RBC LQG across a Rayleigh-number step (Appendix B, IV.B).

Units: docs/units.md (length d, time d^2/kappa, Ra on the depth d).  2D DNS
``RBCSuppress-v0`` (nx = 64, nz = 33, Pr = 7) from the steady rolls at Ra = 1e4, LQG on
the env's own discrete model; at ``t_step`` the env steps Ra to 2e4 (``ra_schedule``,
the wall temperature difference doubled).  Cases:

1. control cut after the step (zero action from t_step on);
2. gains not switched (the Ra = 1e4 design throughout, the controller not told);
3. high-Ra gains from the start (the Ra = 2e4 design throughout);
4. scheduled gains (``ScheduledLQG`` with designs at 1e4 and 2e4, told the new Ra from
   ``info["Ra"]``: gains switched, estimate rescaled to the new temperature unit).
Extra: 2b. Ra = 1e4 gains kept but the estimator told (rescaled, restarted): separates
the effect of the gains from that of the estimator bookkeeping.

Each case runs with two sets of design weights (one panel each):

* ``robust``: the package default (gamma 0.1, LTR weight beta 1e3, prescribed decay
  rate 20).  Cases 1, 2, 4 come out as in the seed; case 3 SUPPRESSES: the Ra = 2e4
  design is linearly stable on the Ra = 1e4 plant at every k (closed-loop spectral
  radius <= 0.96 for k = 1..15) and holds through the step.
* ``weak``: weak loop-transfer recovery and no prescribed decay (beta 10, decay 0).
  All four cases come out as the seed reports: the Ra = 2e4 gains saturate the
  actuator on the Ra = 1e4 rolls, never suppress them, and the loop diverges soon after
  the step.  So the seed's case 3 is a property of a weakly robust compensator, not of
  LQG gain scheduling as such.

``--gamma/--beta/--decay-rate`` replace the two sets by one of your own.

Command: ``python scripts/rbc_gain_scheduling.py [--quick]`` (about 15 s; --quick
shortens the episode).  Writes results/rbc/gain_scheduling.png and prints a markdown table.
"""

import argparse
import os
import time

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import flowenvs  # noqa: F401,E402
from flowenvs.controllers import LQGController, ScheduledLQG  # noqa: E402


def run(env, agent, cut_after=None, tell=False):
    obs, info = env.reset(seed=0)
    agent.reset()
    ts, nus = [0.0], [0.5 * (info["nu_lower"] + info["nu_upper"])]
    start = True
    Ra = info["Ra"]
    while True:
        a, _ = agent.predict(obs, episode_start=np.array([start]))
        start = False
        if cut_after is not None and info["time"] >= cut_after - 1e-12:
            a = np.zeros_like(a)
        obs, r, term, trunc, info = env.step(a)
        if tell and info["Ra"] != Ra:
            agent.set_rayleigh(info["Ra"])
        Ra = info["Ra"]
        ts.append(info["time"])
        nus.append(0.5 * (info["nu_lower"] + info["nu_upper"]))
        if term or trunc:
            break
    return np.array(ts), np.array(nus), info


DESIGNS = {
    "robust": dict(gamma=0.1, beta=1e3, decay_rate=20.0),
    "weak": dict(gamma=0.1, beta=10.0, decay_rate=0.0),
}


def run_cases(env, design, t_step, Ra1, Ra2):
    """The five cases with one set of design weights; returns table rows and curves."""
    lo = LQGController.from_env(env, Ra_design=Ra1, **design)
    hi = LQGController.from_env(env, Ra_design=Ra2, **design)
    cases = [
        ("control cut after the step", lambda: (lo, dict(cut_after=t_step))),
        ("gains not switched (Ra* = 1e4)", lambda: (lo, {})),
        ("high-Ra gains from the start (Ra* = 2e4)", lambda: (hi, {})),
        ("scheduled gains (1e4 -> 2e4)", lambda: (ScheduledLQG([lo, hi], Ra=Ra1), dict(tell=True))),
        ("1e4 gains, estimator told (extra)", lambda: (ScheduledLQG([lo], Ra=Ra1), dict(tell=True))),
    ]
    rows, curves = [], []
    for name, make in cases:
        t0 = time.time()
        agent, kw = make()
        t, nu, info = run(env, agent, **kw)
        dnu = nu - 1.0
        pre = np.abs(dnu[(t > t_step - 0.05) & (t <= t_step)]).max()
        outcome = "diverged" if info["diverged"] else ("suppressed" if abs(dnu[-1]) < 1e-3 else "convecting")
        rows.append((name, pre, t[-1], nu[-1], outcome, time.time() - t0))
        curves.append((name, t, dnu))
    return rows, curves


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="shorter episode (0.7 instead of 1.0)")
    ap.add_argument("--t-step", type=float, default=0.4, help="time of the Ra step (default 0.4)")
    ap.add_argument("--Ra2", type=float, default=2e4)
    ap.add_argument("--gamma", type=float, default=None, help="LQR control weight (one custom design)")
    ap.add_argument("--beta", type=float, default=None, help="LTR process-noise weight (one custom design)")
    ap.add_argument("--decay-rate", type=float, default=None, help="prescribed degree of stability (one custom design)")
    ap.add_argument("--out", default="results/rbc")
    args = ap.parse_args(argv)
    T = 0.7 if args.quick else 1.0
    Ra1, Ra2 = 1e4, args.Ra2
    designs = DESIGNS
    custom = dict(gamma=args.gamma, beta=args.beta, decay_rate=args.decay_rate)
    if any(v is not None for v in custom.values()):
        base = DESIGNS["robust"]
        designs = {"custom": {k: base[k] if v is None else v for k, v in custom.items()}}
    env = gym.make("RBCSuppress-v0", Ra=Ra1, episode_time=T, ra_schedule=((args.t_step, Ra2),),
                   random_phase=False)  # the rolls at the phase of the seed's case 3 (tests: phase matters)
    fig, axes = plt.subplots(1, len(designs), figsize=(6.5 * len(designs), 4.2), squeeze=False, sharey=True)
    print("| design | case | max abs(Nu-1) in [t_step-0.05, t_step] | t end | Nu at end | outcome | run s |")
    print("|---|---|---|---|---|---|---|")
    out = {}
    for ax, (dname, design) in zip(axes[0], designs.items()):
        rows, curves = run_cases(env, design, args.t_step, Ra1, Ra2)
        out[dname] = rows
        for name, pre, te, nue, oc, s in rows:
            print(f"| {dname} | {name} | {pre:.2e} | {te:.3f} | {nue:.6g} | {oc} | {s:.1f} |")
        for name, t, dnu in curves:
            ax.semilogy(t, np.maximum(np.abs(dnu), 1e-12), label=name)
        ax.axvline(args.t_step, color="k", ls=":", lw=1)
        ax.set_xlabel("t (diffusion times)")
        w = ", ".join(f"{k} {v:g}" for k, v in design.items())
        ax.set_title(f"{dname}: {w}", fontsize=9)
    axes[0, 0].set_ylabel("|Nu - 1|")
    axes[0, -1].legend(fontsize=7)
    fig.suptitle(f"RBCSuppress-v0: Ra {Ra1:.0e} -> {Ra2:.0e} at t = {args.t_step}")
    fig.tight_layout()
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "gain_scheduling.png")
    fig.savefig(path, dpi=120)
    env.close()
    print(f"wrote {path}")
    return out


if __name__ == "__main__":
    main()
