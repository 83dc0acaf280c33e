"""Actuator lag and the singular-value robustness bound of the RBC LQG (Appendix C, Fig. 7).

Units: docs/units.md (time d^2/kappa; Ra on the depth d, Ra_c = 1707.762).  The nominal
LQG of :mod:`flowenvs.robustness` (the envs' design: nz = 33, dt = 4e-4, SBDF2,
dt_c = 2e-3, sensors 0.2 / 0.5 / 0.8, decay rate 20) is designed at Ra = 20 Ra_c,
Pr = 7, without a lag, and runs a plant whose wall temperature follows the command
through G_d = omega_d / (s + omega_d), applied exactly per solver step
(docs/robustness.md).  Three results:

(a) the closed-loop least-stable growth rate versus k for tau_d = 0.001, 0.003, 0.005
    (the report's Fig. 7), read two ways: tau_d = 1 / omega_d (the package's
    ``actuator_lag``) and tau_d = 2 pi / omega_d (as /work/shared/VALIDATION.md quotes
    the report), i.e. ``actuator_lag = tau_d / (2 pi)``;
(b) the exact lag margin (largest 1 / omega_d that keeps the loop stable at k) against
    the singular-value (small-gain) bound :func:`flowenvs.robustness.lag_bound_sv`;
(c) the exact actuator-gain margins against the band 1 -+ 1 / max sigma(T_i) that the
    same test guarantees;

and ``--double`` repeats (b) for double-plane actuation (a 2 x 2 MIMO T_i).

Command: ``python scripts/rbc_robustness_lag.py [--quick] [--double]`` (measured: 116 s on
one core for 40 wavenumbers with ``--double``; ``--quick --double``: 12 wavenumbers, 41 s).  Writes
results/rbc/robustness_lag.png and .json; prints a table.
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

TAUS = (0.001, 0.003, 0.005)


def band(ks, rates):
    """Wavenumber intervals where the rate is positive, as a string."""
    un = rates > 0
    if not un.any():
        return "none"
    out, i = [], 0
    while i < len(ks):
        if un[i]:
            j = i
            while j + 1 < len(ks) and un[j + 1]:
                j += 1
            out.append(f"{ks[i]:.2f}-{ks[j]:.2f}")
            i = j + 1
        else:
            i += 1
    return ", ".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--ra-star", type=float, default=20.0, help="design and plant Ra in units of Ra_c")
    ap.add_argument("--pr", type=float, default=7.0)
    ap.add_argument("--double", action="store_true", help="also the double-plane (MIMO) lag margin and bound")
    ap.add_argument("--out", default="results/rbc")
    a = ap.parse_args()
    Ra, Pr = a.ra_star * RA_C, a.pr
    ks = np.linspace(0.5, 16.0, 12) if a.quick else np.linspace(0.5, 20.0, 40)
    t0 = time.time()
    rates = {}
    for tau in tqdm(TAUS, desc="lags"):
        rates[f"1/omega={tau}"] = np.array([R.closed_loop_growth_rate(k, Ra=Ra, Pr=Pr, actuator_lag=tau) for k in ks])
        rates[f"2pi/omega={tau}"] = np.array(
            [R.closed_loop_growth_rate(k, Ra=Ra, Pr=Pr, actuator_lag=tau / (2 * np.pi)) for k in ks]
        )
    rates["no lag"] = np.array([R.closed_loop_growth_rate(k, Ra=Ra, Pr=Pr) for k in ks])
    designs = {"single": R.Design()}
    if a.double:
        designs["double"] = R.Design(walls=("lower", "upper"))
    marg = {}
    for name, d in designs.items():
        rows = []
        for k in tqdm(ks, desc=f"margins ({name})"):
            tau = R.mismatch_limit(k, "actuator_lag", 1e-6, 0.2, Ra=Ra, Pr=Pr, design=d, num=24)
            tau_sv = R.lag_bound_sv(k, Ra=Ra, Pr=Pr, design=d)
            _, sv = R.input_sensitivity(k, Ra=Ra, Pr=Pr, design=d)
            g_up = R.mismatch_limit(k, "input_gain", 1.0, 20.0, Ra=Ra, Pr=Pr, design=d, num=16)
            g_dn = R.mismatch_limit(k, "input_gain", 1.0, 0.02, Ra=Ra, Pr=Pr, design=d, num=16)
            rows.append(dict(k=float(k), tau=tau, tau_sv=tau_sv, sv_max=float(sv.max()), gain_up=g_up, gain_down=g_dn))
        marg[name] = rows
    cost = time.time() - t0
    print(f"Ra = {a.ra_star:g} Ra_c = {Ra:.1f}, Pr = {Pr:g}; closed-loop growth rate (1/diffusion time) vs k")
    print("k: " + " ".join(f"{k:7.2f}" for k in ks))
    for key, v in rates.items():
        print(f"{key:>16s}: " + " ".join(f"{x:7.1f}" for x in v) + f"   unstable k: {band(ks, v)}")
    for name, rows in marg.items():
        print(f"\n{name} plane: exact lag margin (1/omega_d) vs singular-value bound; gain margins vs guaranteed band")
        print(f"{'k':>6s} {'tau_exact':>10s} {'tau_sv':>10s} {'ratio':>6s} {'maxsvTi':>8s} {'g_down':>7s} {'1-1/sv':>7s} {'g_up':>7s} {'1+1/sv':>7s}")
        for r in rows:
            print(f"{r['k']:6.2f} {r['tau']:10.4g} {r['tau_sv']:10.4g} {r['tau_sv'] / r['tau']:6.2f} {r['sv_max']:8.3g} "
                  f"{r['gain_down']:7.3f} {1 - 1 / r['sv_max']:7.3f} {r['gain_up']:7.3f} {1 + 1 / r['sv_max']:7.3f}")
        t = np.array([r["tau"] for r in rows])
        ts = np.array([r["tau_sv"] for r in rows])
        i, j = int(np.nanargmin(t)), int(np.nanargmin(ts))
        print(f"min exact lag margin {t[i]:.4g} at k = {ks[i]:.2f} (as 2 pi / omega_d: {2 * np.pi * t[i]:.4g}); "
              f"min sv bound {ts[j]:.4g} at k = {ks[j]:.2f}")
    print(f"cost: {cost:.0f} s")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "robustness_lag.json"), "w") as f:
        json.dump(dict(Ra=Ra, Pr=Pr, k=ks.tolist(), rates={k: v.tolist() for k, v in rates.items()},
                       margins=marg, cost_s=cost), f, indent=1)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    for tau, c in zip(TAUS, ("C0", "C1", "C2")):
        ax[0].plot(ks, rates[f"1/omega={tau}"], "o-", color=c, ms=3, label=f"1/omega_d = {tau}")
        ax[0].plot(ks, rates[f"2pi/omega={tau}"], "--", color=c, label=f"2pi/omega_d = {tau}")
    ax[0].plot(ks, rates["no lag"], "k-", lw=1, label="no lag")
    ax[0].axhline(0, color="k", lw=0.5)
    ax[0].set(xlabel="k", ylabel="closed-loop growth rate", title=f"(a) lagged plant, Ra = {a.ra_star:g} Ra_c, Pr = {Pr:g}")
    ax[0].set_ylim(-150, 150)
    for name, rows in marg.items():
        ax[1].semilogy(ks, [r["tau"] for r in rows], "o-", label=f"exact ({name})")
        ax[1].semilogy(ks, [r["tau_sv"] for r in rows], "s--", label=f"singular-value bound ({name})")
    for tau in TAUS:
        ax[1].axhline(tau, color="grey", lw=0.5)
    ax[1].set(xlabel="k", ylabel="lag margin 1/omega_d", title="(b) lag margin vs small-gain bound")
    rows = marg["single"]
    ax[2].plot(ks, [r["gain_up"] for r in rows], "o-", label="exact upper gain margin")
    ax[2].plot(ks, [r["gain_down"] for r in rows], "s-", label="exact lower gain margin")
    ax[2].plot(ks, [1 + 1 / r["sv_max"] for r in rows], "k--", lw=1, label="guaranteed: 1 -+ 1/max sigma(T_i)")
    ax[2].plot(ks, [max(0.0, 1 - 1 / r["sv_max"]) for r in rows], "k--", lw=1)
    ax[2].set(xlabel="k", ylabel="actuator gain (missing: no limit in 0.02 .. 20)",
              title="(c) gain margins (single plane)", ylim=(0, 4))
    for a_ in ax:
        a_.legend(fontsize=7)
        a_.grid(alpha=0.3)
    path = os.path.join(a.out, "robustness_lag.png")
    fig.savefig(path, dpi=120)
    print("wrote", path)


if __name__ == "__main__":
    main()
