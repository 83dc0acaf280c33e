"""Statistics of the uncontrolled turbulent channel against the literature.

Usage::

    python scripts/channel_validation.py --run runs/minimal --run runs/report48 --out results/channel_validation

Reads the run folders of scripts/channel_spinup.py (``checkpoint.npz`` with the time series
and the running sums of the profiles, ``summary.json``) and prints, per run:

* the time-mean mean-wall-shear rate D with its spread over 5 blocks, Re_tau = sqrt(D Re) and
  the skin friction C_f = 4.5 D / Re against Dean's correlation (C_f = 0.073 Re_b^-1/4) and,
  at Re_tau 180, against Kim, Moin & Moser 1987 (C_f = 8.18e-3);
* the FIK identity: the time mean of D from (3/2) Re int <u'v'> y dy + 2 against the time
  mean of D itself (in % of D);
* the total shear stress (1/Re) dU/dy - <u'v'> against the straight line -(D/Re) y that the
  mean momentum balance requires in a statistically steady state (max deviation in % of the
  wall value D/Re);
* at Re 4200 (Re_tau about 180): U+, u_rms+, v_rms+, w_rms+ and -<u'v'>+ for y+ < 40 against
  Moser, Kim & Mansour 1999 (chan180, Re_tau 178.12; values below from the published
  chan180.means / chan180.reystress files), as differences at the tabulated heights.

Writes ``validation.json`` and ``profiles.png`` into ``--out``.  Cost: seconds (it reads
what the runs accumulated).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from channel_spinup import block_spread  # same folder

# Moser, Kim & Mansour 1999, Re_tau = 178.12 (chan180/profiles): y+, U+ (means) and
# R_uu, R_vv, R_ww, R_uv (reystress) at the same heights
MKM180_YPLUS = np.array([2.6224, 5.3381, 8.9902, 13.559, 19.019, 25.342, 30.019, 37.701])
MKM180_UPLUS = np.array([2.5939, 5.1133, 7.9052, 10.311, 12.066, 13.276, 13.870, 14.557])
MKM180_RUU = np.array([0.87690, 3.1074, 5.8261, 7.0531, 6.6864, 5.6373, 4.9093, 3.9764])
MKM180_RVV = np.array([1.8650e-3, 1.7023e-2, 6.6952e-2, 0.16551, 0.30396, 0.45163, 0.53880, 0.63686])
MKM180_RWW = np.array([0.15139, 0.37999, 0.63429, 0.86829, 1.0443, 1.1421, 1.1719, 1.1797])
MKM180_RUV = np.array([-1.4051e-2, -9.9746e-2, -0.29702, -0.51115, -0.65008, -0.71148, -0.72308, -0.71272])


def analyse(run: Path) -> dict:
    from flowenvs.physics.channel import ChannelParams, ChannelPlant
    from flowenvs.physics.channel_turbulence import dean_drag, friction

    with np.load(run / "checkpoint.npz", allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        ser = {k[6:]: z[k] for k in z.files if k.startswith("extra/")}
    p = ChannelParams(**meta["params"])
    n_stats = int(meta["extra"]["n_stats"])
    t0 = float(meta["extra"]["stats_from"])
    t = ser["t"]
    w = t >= t0
    D = ser["drag"][w, 0]
    fik = ser["fik"][w, 0]
    Dm = float(D.mean())
    fr = friction(Dm, p.Re)
    prof = {k: ser["sum_" + k][0] / n_stats for k in ("U", "uu", "vv", "ww", "uv")}
    plant = ChannelPlant(p)
    y = plant.y
    dU = plant.cheb.D @ prof["U"]
    total = dU / p.Re - prof["uv"]
    line = -(Dm / p.Re) * y
    out = dict(
        run=str(run), Re=p.Re, grid=f"{p.nx}x{p.ny}x{p.nz}", box=f"{p.Lx:.3g} x 2 x {p.Lz:.3g}", dt=p.dt,
        window=[t0, float(t[-1])], n_samples=int(w.sum()), mean_drag=Dm, drag_spread=block_spread(D),
        Re_tau=float(fr["Re_tau"]), C_f=float(fr["C_f"]), C_f_dean=float(4.5 * dean_drag(p.Re) / p.Re),
        dean_difference=Dm / dean_drag(p.Re) - 1, fik_mean=float(fik.mean()),
        fik_difference=float(fik.mean() / Dm - 1), total_stress_max_dev=float(np.abs(total - line).max() / (Dm / p.Re)),
        min_drag=float(D.min()),
    )
    if abs(p.Re - 4200) < 1:
        out["C_f_kmm"] = 8.18e-3
        out["C_f_kmm_difference"] = out["C_f"] / 8.18e-3 - 1
        ut = np.sqrt(Dm / p.Re)
        # fold the two walls: lower wall at y = -1 + y+/Re_tau, upper mirrored
        yq = -1 + MKM180_YPLUS / fr["Re_tau"]

        I_lo, I_up = plant.cheb.interpolation_matrix(yq), plant.cheb.interpolation_matrix(-yq)

        def fold(f, odd=False):
            lo, up = I_lo @ f, I_up @ f
            return 0.5 * (lo - up) if odd else 0.5 * (lo + up)

        U_plus = fold(prof["U"]) / ut
        urms = np.sqrt(fold(prof["uu"])) / ut
        vrms = np.sqrt(fold(prof["vv"])) / ut
        wrms = np.sqrt(fold(prof["ww"])) / ut
        uv = fold(prof["uv"], odd=True) / ut**2
        ref = dict(U=MKM180_UPLUS, urms=np.sqrt(MKM180_RUU), vrms=np.sqrt(MKM180_RVV), wrms=np.sqrt(MKM180_RWW),
                   uv=-MKM180_RUV)
        mine = dict(U=U_plus, urms=urms, vrms=vrms, wrms=wrms, uv=-uv)
        out["wall_units"] = {k: dict(y_plus=MKM180_YPLUS.tolist(), flowenvs=mine[k].tolist(), mkm=ref[k].tolist(),
                                     max_rel_diff=float(np.max(np.abs(mine[k] / ref[k] - 1)[1:])),
                                     max_abs_diff=float(np.max(np.abs(mine[k] - ref[k]))))
                             for k in ref}
    out["_profiles"] = dict(y=y, total=total, line=line, **prof)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", action="append", required=True)
    ap.add_argument("--out", default="results/channel_validation")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = [analyse(Path(r)) for r in args.run]
    clean = [{k: v for k, v in r.items() if k != "_profiles"} for r in res]
    (out / "validation.json").write_text(json.dumps(clean, indent=2, default=float))
    for r in clean:
        print(json.dumps({k: v for k, v in r.items() if k != "wall_units"}, indent=1, default=float))
        for k, v in r.get("wall_units", {}).items():
            print(f"  {k:5s} y+ {np.round(v['y_plus'], 1)}\n        flowenvs {np.round(v['flowenvs'], 3)}\n"
                  f"        MKM      {np.round(v['mkm'], 3)}   max rel diff (y+ > 3) {v['max_rel_diff']:.3f}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        for r in res:
            pr = r["_profiles"]
            ax[0].plot(pr["y"], pr["total"] * r["Re"] / r["mean_drag"], label=f"total stress, {r['grid']}")
            ax[0].plot(pr["y"], -pr["uv"] * r["Re"] / r["mean_drag"], ls="--", label=f"Reynolds, {r['grid']}")
            if "wall_units" in r:
                wu = r["wall_units"]
                for k, c in zip(("U", "urms", "vrms", "wrms", "uv"), "bgrcm"):
                    ax[1].plot(wu[k]["y_plus"], wu[k]["flowenvs"], c + "o-", ms=3, label=f"{k} flowenvs")
                    ax[1].plot(wu[k]["y_plus"], wu[k]["mkm"], c + "--", label=f"{k} MKM 1999")
        ax[0].plot([-1, 1], [1, -1], "k:", label="-y (steady balance)")
        ax[0].set_xlabel("y")
        ax[0].set_ylabel("stress / (D/Re)")
        ax[0].legend(fontsize=7)
        ax[1].set_xscale("log")
        ax[1].set_xlabel("y+")
        ax[1].set_ylabel("wall units")
        ax[1].legend(fontsize=6, ncol=2)
        fig.tight_layout()
        fig.savefig(out / "profiles.png", dpi=110)
    except Exception as e:
        print("no figure:", e)


if __name__ == "__main__":
    main()
