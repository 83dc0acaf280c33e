"""Sensor-plane depth Monte Carlo of the RBC LQG (Or & Speyer, Appendix C, Fig. 8).

Units: docs/units.md (length d, time d^2/kappa; Ra on the depth d).  The compensator is
designed for sensor planes at z = 0.2, 0.5, 0.8 at Ra* = 2000, k* = 3.5, Pr = 7; the
plant's planes are at 0.2 + e1, 0.5 + e2, 0.8 + e3 with independent zero-mean Gaussian
errors of standard deviation sigma = 0.01 (seeded).  Each realisation gives the
closed-loop least-stable growth rate (:func:`flowenvs.robustness.closed_loop_growth_rate`
with ``sensor_heights``); the stable fraction is the share with a negative rate.

Two compensators: "C3", designed for (and run on) a plant with finite walls of thickness
``--d-wall`` and conductivity ratio ``--kappa-wall`` at both walls (the report's
finite-wall compensator; the report's wall values are not known here, see
docs/robustness.md), and "C1", the isothermal compensator on the isothermal plant.  The
design is otherwise the envs' (nz = 33, dt = 4e-4, SBDF2, dt_c = 2e-3, gamma = 0.1,
beta = 1e3, decay rate 20).  ``--decay-rate 0`` gives the plain LQG (no prescribed degree
of stability), which is much less robust.

The picture: the realisations in the (e1, e2), (e1, e3), (e2, e3) planes, stable and
unstable, over the zero-level contour of the growth rate on the slice where the third
error is 0 (the stable region), and a histogram of the rates.

Command: ``python scripts/rbc_sensor_montecarlo.py [--quick] [-n 5000] [--sigma 0.01]``
(measured: 318 s on one core for 2 x 5000 realisations, 2 x 2 x 1000 at the extra sigmas and
2 x 3 x 31^2 slice points; ``--quick``: 500 realisations and 15^2 slices, 46 s).  Writes
results/rbc/sensor_montecarlo.png and .json; prints the stable fractions.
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

H0 = np.array([0.2, 0.5, 0.8])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("-n", type=int, default=5000, help="realisations per compensator")
    ap.add_argument("--sigma", type=float, default=0.01)
    ap.add_argument("--ra", type=float, default=2000.0)
    ap.add_argument("--k", type=float, default=3.5)
    ap.add_argument("--pr", type=float, default=7.0)
    ap.add_argument("--d-wall", type=float, default=0.05)
    ap.add_argument("--kappa-wall", type=float, default=1.0)
    ap.add_argument("--decay-rate", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--slice-range", type=float, default=0.19, help="half-width of the slices (keeps planes in (0, 1))")
    ap.add_argument("--sigmas", default="0.03,0.1", help="extra sigmas for the stable fraction (n/5 realisations each)")
    ap.add_argument("--out", default="results/rbc")
    a = ap.parse_args()
    n = 500 if a.quick else a.n
    ns = 15 if a.quick else 31
    w = (a.d_wall, a.kappa_wall)
    designs = {
        "C3": R.Design(wall_lower=w, wall_upper=w, decay_rate=a.decay_rate),
        "C1": R.Design(decay_rate=a.decay_rate),
    }
    rng = np.random.default_rng(a.seed)
    E = a.sigma * rng.standard_normal((n, 3))
    t0 = time.time()
    res = {}
    for name, d in designs.items():
        g0 = R.closed_loop_growth_rate(a.k, Ra=a.ra, Pr=a.pr, design=d)
        g = np.array([
            R.closed_loop_growth_rate(a.k, Ra=a.ra, Pr=a.pr, design=d, sensor_heights=H0 + e)
            for e in tqdm(E, desc=f"Monte Carlo {name}")
        ])
        s = np.linspace(-a.slice_range, a.slice_range, ns)
        slices = {}
        for (i, j) in ((0, 1), (0, 2), (1, 2)):
            G = np.empty((ns, ns))
            for p in tqdm(range(ns), desc=f"slice e{i + 1}-e{j + 1} {name}", leave=False):
                for q in range(ns):
                    e = np.zeros(3)
                    e[i], e[j] = s[p], s[q]
                    G[q, p] = R.closed_loop_growth_rate(a.k, Ra=a.ra, Pr=a.pr, design=d, sensor_heights=H0 + e)
            slices[(i, j)] = G
        extra = {}
        for sig in [float(v) for v in a.sigmas.split(",") if v.strip()]:
            Ex = np.clip(sig * rng.standard_normal((max(n // 5, 10), 3)), -0.195, 0.195)
            gx = np.array([R.closed_loop_growth_rate(a.k, Ra=a.ra, Pr=a.pr, design=d, sensor_heights=H0 + e)
                           for e in tqdm(Ex, desc=f"sigma {sig:g} {name}", leave=False)])
            extra[sig] = (float(np.mean(gx < 0)), len(gx))
        res[name] = dict(nominal=g0, rates=g, stable=float(np.mean(g < 0)), slices=slices, grid=s, extra=extra)
    cost = time.time() - t0
    print(f"Ra = {a.ra:g}, k = {a.k:g}, Pr = {a.pr:g}, sigma = {a.sigma:g}, {n} realisations, seed {a.seed}, "
          f"walls of C3 (d, k_w/k_f) = {w}, decay rate {a.decay_rate:g}")
    for name, r in res.items():
        g = r["rates"]
        print(f"{name}: nominal rate {r['nominal']:.2f}; stable fraction {r['stable']:.4f} "
              f"(+- {np.sqrt(r['stable'] * (1 - r['stable']) / n):.4f}); rate quantiles 5/50/95%: "
              + " / ".join(f"{v:.2f}" for v in np.percentile(g, [5, 50, 95])))
        for sig, (fr, m) in r["extra"].items():
            print(f"    sigma {sig:g} (errors clipped to +-0.195): stable fraction {fr:.4f} of {m}")
    print(f"cost: {cost:.0f} s")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "sensor_montecarlo.json"), "w") as f:
        json.dump(dict(args=vars(a), n=n, cost_s=cost,
                       results={k: dict(nominal=v["nominal"], stable_fraction=v["stable"],
                                        rate_quantiles=np.percentile(v["rates"], [1, 5, 50, 95, 99]).tolist(),
                                        stable_fraction_other_sigmas={str(s_): f_ for s_, f_ in v["extra"].items()})
                                for k, v in res.items()}), f, indent=1)
    fig, ax = plt.subplots(2, 4, figsize=(17, 8), constrained_layout=True)
    for row, (name, r) in enumerate(res.items()):
        g, s = r["rates"], r["grid"]
        st = g < 0
        for c, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
            A = ax[row, c]
            A.contourf(s, s, r["slices"][(i, j)] < 0, levels=[-0.5, 0.5, 1.5], colors=["#f4c7c3", "#cfe8cf"], alpha=0.8)
            A.contour(s, s, r["slices"][(i, j)], levels=[0.0], colors="k", linewidths=1)
            A.plot(E[st, i], E[st, j], ".", ms=2, color="g", label="stable")
            A.plot(E[~st, i], E[~st, j], ".", ms=2, color="r", label="unstable")
            A.set(xlabel=f"e{i + 1} (plane {H0[i]:g})", ylabel=f"e{j + 1} (plane {H0[j]:g})",
                  title=f"{name}: slice e{3 - i - j + 1} = 0")
            A.set_aspect("equal")
        ax[row, 0].legend(fontsize=7, loc="upper left")
        ax[row, 3].hist(g, bins=60, color="grey")
        ax[row, 3].axvline(0, color="r")
        ax[row, 3].set(xlabel="closed-loop growth rate", ylabel="count",
                       title=f"{name}: stable {100 * r['stable']:.1f}% of {n}")
    fig.suptitle(f"Sensor-depth Monte Carlo: Ra = {a.ra:g}, k = {a.k:g}, Pr = {a.pr:g}, sigma = {a.sigma:g} "
                 f"(green region: stable on the slice); {cost:.0f} s")
    path = os.path.join(a.out, "sensor_montecarlo.png")
    fig.savefig(path, dpi=110)
    print("wrote", path)


if __name__ == "__main__":
    main()
