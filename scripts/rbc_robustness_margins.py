"""Stability margins of the nominal RBC LQG versus wavenumber (Or & Speyer, Appendix C).

Units: docs/units.md (length d, time d^2/kappa, Ra on the depth d, Ra_c = 1707.762).
For every wavenumber k the package's LQG (:mod:`flowenvs.robustness`, i.e. the design of
the envs' ``lqg`` agent: nz = 33, dt = 4e-4, SBDF2, 5 solver steps per control interval,
sensors 0.2 / 0.5 / 0.8, gamma = 0.1, beta = 1e3, decay rate 20) is designed at the
nominal point Ra* (default 20 Ra_c), Pr = 7, and the plant is detuned in one parameter
until the closed loop goes unstable (:func:`flowenvs.robustness.mismatch_limit`: scan,
then Brent).  Panels:

(a) Rayleigh number: the largest and smallest plant Ra, as ratios Ra / Ra*;
(b) wavenumber: the largest |Delta k| above and below k (plant mode k + Delta k);
(c) wall thickness: both walls of conductivity ratio ``--kappa-wall`` (k_wall / k_fluid);
    "C1" (isothermal compensator) on a plant with walls of thickness d: the largest d;
    "C3" (compensator designed for walls of thickness ``--d-wall``): the thickness range;
(d) single- vs double-plane actuation (both walls actuated): the largest Ra / Ra*.

Printed only (no panel): the Pr margin (plant Pr / design Pr, scanned over 1e-3 .. 1e3) and
the wall-material margin of C3 (plant conductivity ratio / design's, 1e-3 .. 1e3).

Finite walls are quasi-steady (docs/robustness.md); Ra is based on the fluid layer's
conduction drop, so a wall changes the plant at fixed Ra only through the boundary
condition.

Command: ``python scripts/rbc_robustness_margins.py [--quick] [--ra-star 20]
[--kappa-wall 1.0] [--d-wall 0.05]`` (measured: 196 s on one core for the 40 default
wavenumbers; ``--quick``: 10 wavenumbers, 34 s).  Writes
results/rbc/robustness_margins.png and .json; prints a table.
"""

import argparse
import json
import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

from flowenvs import robustness as R  # noqa: E402
from flowenvs.physics.rbc import RA_C  # noqa: E402


def margins(k, Ra, Pr, kappa_w, d_w):
    lim = R.mismatch_limit
    single, double = R.Design(), R.Design(walls=("lower", "upper"))
    c3 = R.Design(wall_lower=(d_w, kappa_w), wall_upper=(d_w, kappa_w))
    both = lambda d: {"wall_lower": (d, kappa_w), "wall_upper": (d, kappa_w)}  # noqa: E731
    out = dict(k=k)
    out["Ra_up"] = lim(k, "Ra_plant", Ra, 100 * Ra, Ra=Ra, Pr=Pr, num=40) / Ra
    out["Ra_down"] = lim(k, "Ra_plant", Ra, Ra / 100, Ra=Ra, Pr=Pr, num=20) / Ra
    out["dk_up"] = lim(k, "delta_k", 1e-3, 3 * k, Ra=Ra, Pr=Pr, num=30)
    out["dk_down"] = -lim(k, "delta_k", -1e-3, -0.999 * k, Ra=Ra, Pr=Pr, num=30, geometric=False)
    out["C1_d_max"] = lim(k, both, 1e-4, 2.0, Ra=Ra, Pr=Pr, num=30)
    out["C3_d_max"] = lim(k, both, d_w, 2.0, Ra=Ra, Pr=Pr, design=c3, num=25)
    out["C3_d_min"] = lim(k, both, d_w, 1e-5, Ra=Ra, Pr=Pr, design=c3, num=25)
    out["C1_on_walls"] = R.closed_loop_growth_rate(k, Ra=Ra, Pr=Pr, **both(d_w))
    out["C3_on_walls"] = R.closed_loop_growth_rate(k, Ra=Ra, Pr=Pr, design=c3)
    out["Pr_up"] = lim(k, "Pr_plant", Pr, 1e3 * Pr, Ra=Ra, Pr=Pr, num=16) / Pr
    out["Pr_down"] = lim(k, "Pr_plant", Pr, Pr / 1e3, Ra=Ra, Pr=Pr, num=16) / Pr
    mat = lambda x: {"wall_lower": (d_w, x), "wall_upper": (d_w, x)}  # noqa: E731  (wall material)
    out["C3_kw_up"] = lim(k, mat, kappa_w, 1e3 * kappa_w, Ra=Ra, Pr=Pr, design=c3, num=16) / kappa_w
    out["C3_kw_down"] = lim(k, mat, kappa_w, kappa_w / 1e3, Ra=Ra, Pr=Pr, design=c3, num=16) / kappa_w
    out["double_Ra_up"] = lim(k, "Ra_plant", Ra, 100 * Ra, Ra=Ra, Pr=Pr, design=double, num=40) / Ra
    out["single_rate"] = R.closed_loop_growth_rate(k, Ra=Ra, Pr=Pr, design=single)
    out["double_rate"] = R.closed_loop_growth_rate(k, Ra=Ra, Pr=Pr, design=double)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--ra-star", type=float, default=20.0, help="nominal Ra in units of Ra_c (default 20)")
    ap.add_argument("--pr", type=float, default=7.0)
    ap.add_argument("--kappa-wall", type=float, default=1.0, help="wall conductivity ratio k_wall / k_fluid")
    ap.add_argument("--d-wall", type=float, default=0.05, help="nominal wall thickness of C3 (units d)")
    ap.add_argument("--out", default="results/rbc")
    a = ap.parse_args()
    Ra = a.ra_star * RA_C
    ks = np.linspace(1.0, 19.0, 10) if a.quick else np.linspace(0.5, 20.0, 40)
    t0 = time.time()
    rows = [margins(float(k), Ra, a.pr, a.kappa_wall, a.d_wall) for k in tqdm(ks, desc="margins vs k")]
    cost = time.time() - t0
    keys = list(rows[0])
    print(f"Ra* = {a.ra_star:g} Ra_c = {Ra:.1f}, Pr = {a.pr:g}, walls (d, k_w/k_f) = ({a.d_wall:g}, {a.kappa_wall:g})")
    print(" ".join(f"{c:>11s}" for c in keys))
    for r in rows:
        print(" ".join(f"{r[c]:11.4g}" for c in keys))
    print("(+-inf: no instability in the scanned range; nan: already unstable at the nominal point)")
    col = lambda c: np.array([r[c] for r in rows])  # noqa: E731
    fin = lambda c: np.where(np.isfinite(col(c)), col(c), np.nan)  # noqa: E731  (no limit in range: not drawn)
    for c in ("Ra_up", "double_Ra_up", "dk_up", "dk_down", "C1_d_max", "C3_d_max", "Pr_up", "C3_kw_up"):
        v = col(c)
        if not np.isfinite(v).any():
            print(f"{c}: no limit in the scanned range at any k")
            continue
        i = int(np.nanargmin(np.where(np.isfinite(v), v, np.nan)))
        print(f"min over k of {c}: {v[i]:.4g} at k = {ks[i]:.3g}")
    for c in ("Ra_down", "C3_d_min", "Pr_down", "C3_kw_down"):
        v = col(c)
        if not np.isfinite(v).any():
            print(f"{c}: no limit in the scanned range at any k")
            continue
        i = int(np.nanargmax(np.where(np.isfinite(v), v, np.nan)))
        print(f"max over k of {c}: {v[i]:.4g} at k = {ks[i]:.3g}")
    print(f"cost: {cost:.0f} s for {len(ks)} wavenumbers")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "robustness_margins.json"), "w") as f:
        json.dump(dict(Ra_star=Ra, Pr=a.pr, kappa_wall=a.kappa_wall, d_wall=a.d_wall, rows=rows, cost_s=cost), f, indent=1)
    fig, ax = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    x = ks
    ax[0, 0].semilogy(x, fin("Ra_up"), "o-", label="Ra_max / Ra*")
    ax[0, 0].semilogy(x, fin("Ra_down"), "s-", label="Ra_min / Ra*")
    ax[0, 0].axhline(1, color="k", lw=0.5)
    ax[0, 0].set(xlabel="k", ylabel="plant Ra / Ra*", title=f"(a) Ra margin, Ra* = {a.ra_star:g} Ra_c")
    ax[0, 1].plot(x, fin("dk_up"), "o-", label="+Delta k")
    ax[0, 1].plot(x, fin("dk_down"), "s-", label="-Delta k")
    ax[0, 1].set(xlabel="k", ylabel="|Delta k| at instability", title="(b) wavenumber margin")
    ax[1, 0].semilogy(x, fin("C1_d_max"), "o-", label="C1 (isothermal design): d_max")
    ax[1, 0].semilogy(x, fin("C3_d_max"), "^-", label=f"C3 (design d = {a.d_wall:g}): d_max")
    ax[1, 0].semilogy(x, fin("C3_d_min"), "v-", label="C3: d_min")
    ax[1, 0].axhline(a.d_wall, color="k", lw=0.5)
    ax[1, 0].set(xlabel="k", ylabel="wall thickness d_w / d",
                 title=f"(c) wall thickness, k_w/k_f = {a.kappa_wall:g} (both walls)")
    ax[1, 1].semilogy(x, fin("Ra_up"), "o-", label="single plane (lower wall)")
    ax[1, 1].semilogy(x, fin("double_Ra_up"), "s-", label="double plane (both walls)")
    ax[1, 1].set(xlabel="k", ylabel="Ra_max / Ra*", title="(d) single vs double plane")
    for a_ in ax.flat:
        a_.legend(fontsize=8)
        a_.grid(alpha=0.3)
    fig.suptitle(f"Nominal LQG (RBCSuppress-v0 design), Pr = {a.pr:g}; {len(ks)} k, {cost:.0f} s "
                 "(a missing point: stable over the whole scanned range)")
    path = os.path.join(a.out, "robustness_margins.png")
    fig.savefig(path, dpi=120)
    print("wrote", path)


if __name__ == "__main__":
    main()
