"""Closed-loop linear stability margin in Ra of the RBC LQG versus k (Appendix C, Fig. 3).

Units: docs/units.md (length d, time d^2/kappa; Ra on the depth d, Ra_c = 1707.762).  For
each wavenumber k the LQG of :mod:`flowenvs.controllers.lqg` is designed at Ra* = 1e4 on
the discrete model of RBCSuppress-v0 (nz = 33, dt = 4e-4, SBDF2, 5 solver steps per env
step, sensors z = 0.2, 0.5, 0.8, lower-wall actuator, gamma = 0.1, beta = 1e3) and held
fixed while the plant's Ra grows; the margin Ra_max(k) is the largest Ra for which the
closed loop (plant at Ra + compensator at Ra*, the steady closed-loop map
:func:`~flowenvs.controllers.lqg.closed_loop_matrix`) has spectral radius below 1 (scan
up from Ra* by factors of 1.05, then bisection).  The overall limit is the minimum over
k.  Also the open-loop neutral curve.

The margin is a property of the design, not of LQG as such, so the script draws a family
over the prescribed degree of stability ``decay_rate`` (both Riccati designs for
``exp(a dt_c) A``; the package default is 20).  Found (2026-12-13, minimum over
k = 0.5..12): the limit grows with the decay rate, 7.40 / 9.22 / 11.61 / 13.41 Ra_c for
20 / 50 / 100 / 200 (set by k ~ 9 at first, a mode nearly neutral at Ra* that the
default design barely acts on, then by k ~ 5.5), and falls again beyond (300: 12.4,
400: 9.7).  With higher gains as well (``--gamma 1e-3 --beta 1e6 --decay-rate 200``) it
is 14.18 Ra_c, within 2% of the seed's "about 14.5 Ra_c" (Or, Cortelezzi & Speyer 2001,
weights not quoted).  The price: those high-gain designs saturate the actuator on the
finite-amplitude rolls of RBCSuppress-v0 and do not suppress them (Nu - 1 about 1.4 at
t = 0.6), where the default design does; and the seed's own gain-scheduling case (its
Ra* = 1e4 gains diverge at Ra = 2e4 = 11.7 Ra_c) puts the margin of the design it used
there below 11.7 Ra_c.

A compensator designed at the plant's own Ra is stable at any Ra (separation
principle): the script checks it at 10, 20 and 40 Ra_c for k = 1..12 and prints the
largest closed-loop spectral radius.

Command: ``python scripts/rbc_stability_margin.py [--quick] [--decay-rate 20,50,100,200]
[--gamma G] [--beta B]`` (about 5 min; --quick: k = 1..12 and the default design only,
about 1 min).  Writes results/rbc/stability_margin.png; prints a table.
"""

import argparse
import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

from flowenvs.controllers.lqg import closed_loop_matrix, design_mode  # noqa: E402
from flowenvs.linear.rbc import discrete_model, neutral_rayleigh  # noqa: E402
from flowenvs.physics.rbc import RA_C  # noqa: E402

KW = dict(nz=33, dt=4e-4, scheme="sbdf2", control_interval=5, sensor_heights=(0.2, 0.5, 0.8))


def radius(Ra, design, k):
    plant = discrete_model(Ra, 7.0, k, **KW)
    return float(np.abs(np.linalg.eigvals(closed_loop_matrix(plant, design))).max())


def margin(k, Ra_star=1e4, decay_rate=20.0, Ra_cap=2e6, ratio=1.05, gamma=0.1, beta=1e3):
    """Largest plant Ra with a stable loop (np.inf if stable up to Ra_cap); and whether
    the loop is stable at Ra* itself."""
    design = design_mode(discrete_model(Ra_star, 7.0, k, **KW), gamma=gamma, beta=beta, decay_rate=decay_rate)
    f = lambda Ra: radius(Ra, design, k) - 1.0  # noqa: E731
    if f(Ra_star) >= 0:
        return np.nan
    lo = Ra_star
    while lo < Ra_cap:
        hi = lo * ratio
        if f(hi) >= 0:
            return brentq(lambda lr: f(np.exp(lr)), np.log(lo), np.log(hi), xtol=1e-4)
        lo = hi
    return np.inf


def own_design_radius(Ra, k, gamma, beta, decay_rate):
    """Spectral radius of the loop with the compensator designed at the plant's Ra."""
    plant = discrete_model(Ra, 7.0, k, **KW)
    return radius(Ra, design_mode(plant, gamma=gamma, beta=beta, decay_rate=decay_rate), k)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="k = 1..12 step 1 and the default design only")
    ap.add_argument("--decay-rate", default=None, help="comma list of decay rates (default 20,50,100,200; quick 20)")
    ap.add_argument("--gamma", type=float, default=0.1, help="LQR control weight (default 0.1)")
    ap.add_argument("--beta", type=float, default=1e3, help="LTR process-noise weight (default 1e3)")
    ap.add_argument("--out", default="results/rbc")
    args = ap.parse_args(argv)
    rates = args.decay_rate or ("20" if args.quick else "20,50,100,200")
    rates = [float(v) for v in str(rates).split(",")]
    ks = np.arange(1.0, 12.01, 1.0) if args.quick else np.round(np.arange(0.5, 12.01, 0.5), 3)
    t0 = time.time()
    Ra_open = np.array([neutral_rayleigh(float(k), Pr=7.0, nz=33)[0] for k in ks])
    table = {}
    for a in rates:
        lrs = [margin(float(k), decay_rate=a, gamma=args.gamma, beta=args.beta) for k in tqdm(ks, desc=f"decay_rate {a:g}", leave=False)]
        table[a] = np.array([np.exp(v) if np.isfinite(v) else v for v in lrs])
    head = " | ".join(f"decay {a:g}" for a in rates)
    print(f"| k | open-loop neutral Ra / Ra_c | Ra_max / Ra_c of the LQG designed at Ra* = 1e4: {head} |")
    print("|---|---|" + "---|" * len(rates))
    for i, k in enumerate(ks):
        cells = " | ".join(f"{table[a][i] / RA_C:.3f}" for a in rates)
        print(f"| {k:g} | {Ra_open[i] / RA_C:.3f} | {cells} |")
    print()
    for a in rates:
        r = table[a]
        fin = np.isfinite(r)
        i = int(np.argmin(np.where(fin, r, np.inf)))
        print(f"decay_rate {a:g}: overall LQG stability limit (min over k) Ra = {r[i]:.0f} = {r[i] / RA_C:.2f} Ra_c at k = {ks[i]:g}")
    print("(seed: about 14.5 Ra_c)")
    own = max(own_design_radius(f * RA_C, float(k), args.gamma, args.beta, rates[0])
              for f in (10.0, 20.0, 40.0) for k in range(1, 13))
    print(f"design at the plant's own Ra (10, 20, 40 Ra_c; k = 1..12; decay_rate {rates[0]:g}): "
          f"largest closed-loop spectral radius {own:.4f} (< 1: stable)")
    print(f"{time.time() - t0:.0f} s")
    fig, ax = plt.subplots(figsize=(6.8, 4.4))
    ax.semilogy(ks, Ra_open / RA_C, "k--", label="open loop (neutral)")
    for a in rates:
        ax.semilogy(ks, table[a] / RA_C, "o-", ms=3, label=f"LQG at Ra* = 1e4, decay_rate {a:g}")
    ax.axhline(1e4 / RA_C, color="grey", ls=":", lw=1)
    ax.axhline(14.5, color="r", ls=":", lw=1, label="seed: 14.5 Ra_c")
    ax.set_xlabel("k")
    ax.set_ylabel("Ra / Ra_c")
    ax.set_title(f"Linear closed-loop stability limit, Pr = 7 (gamma {args.gamma:g}, beta {args.beta:g})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "stability_margin.png")
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    return ks, Ra_open, table


if __name__ == "__main__":
    main()
