"""How far off its design Ra a convection plant may be before the LQG loop goes unstable, per
wavenumber and sensor-plane set (docs/onset-map.md, "What stops the ramp").

For each set of sensor planes, each design Ra and each wavenumber k: the interval of plant Ra
over design Ra in which the closed loop of the package's LQG (designed at the design Ra on the
DNS's discrete model with ``--nz`` nodes, step ``--dt`` and ``--control-interval`` solver steps
per control step: by default the gain-scheduled ramp's 64 x 33 setting, control time 5e-4)
stays stable (:func:`flowenvs.robustness.mismatch_limit` on ``Ra_plant``, scanned from the
design Ra to 3 times it and to a third of it).  A Ra step's transient mean temperature profile
is such a mismatch for the loop, so these margins decide how far the ramp of
``scripts/rbc_schedule_ramp.py`` gets.

Usage::

    python scripts/rbc_ra_margin.py [--ra 1e5,1.5e5,2e5,3e5] [--k 3,6,9,12,16,20]
        [--planes 0.2,0.5,0.8 --planes 0.2,0.4,0.6,0.8 --planes 0.1,0.3,0.5,0.7,0.9]
        [--nz 33 --dt 1e-4 --control-interval 5] [--out results/rbc/ra_margin]

Writes ``ra_margin.md`` (per plane set and Ra the interval at each k, and the narrowest),
``ra_margin.json`` and ``ra_margin.png`` (the narrowest interval's lower and upper ends against
Ra, one colour per plane set).  Cost: about 1 s per (set, Ra, k) at nz 33 (the defaults: 72
intervals, a minute or two).  Units: docs/units.md.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from flowenvs.agents import parse_gains, parse_heights  # noqa: E402

DEFAULT_PLANES = ((0.2, 0.5, 0.8), (0.2, 0.4, 0.6, 0.8), (0.1, 0.3, 0.5, 0.7, 0.9))
SPAN = 3.0
"""The scan reaches SPAN times the design Ra upwards and 1 / SPAN of it downwards."""


def parse(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ra", type=parse_gains, default=(1e5, 1.5e5, 2e5, 3e5), metavar="RA1,RA2,...",
                    help="design Rayleigh numbers (default 1e5,1.5e5,2e5,3e5)")
    ap.add_argument("--k", type=parse_gains, default=(3, 6, 9, 12, 16, 20), metavar="K1,K2,...",
                    help="wavenumbers, 1/d (default 3,6,9,12,16,20)")
    ap.add_argument("--planes", type=parse_heights, action="append", default=None, metavar="Z1,Z2,...",
                    help="a set of sensor-plane heights (repeatable; default three sets: the env's 0.2,0.5,0.8, "
                         "0.2,0.4,0.6,0.8 and 0.1,0.3,0.5,0.7,0.9)")
    ap.add_argument("--nz", type=int, default=33, help="Chebyshev nodes of the design model (default 33)")
    ap.add_argument("--dt", type=float, default=1e-4, help="solver step (default 1e-4)")
    ap.add_argument("--control-interval", type=int, default=5, help="solver steps per control step (default 5)")
    ap.add_argument("--out", type=Path, default=Path("results/rbc/ra_margin"))
    a = ap.parse_args(argv)
    a.planes = tuple(a.planes) if a.planes else DEFAULT_PLANES
    if any(r <= 0 for r in a.ra) or any(k <= 0 for k in a.k):
        ap.error("--ra and --k must be positive")
    if a.nz < 6 or a.dt <= 0 or a.control_interval < 1:
        ap.error("--nz must be at least 6, --dt positive, --control-interval at least 1")
    return a


def margin(k, Ra, planes, nz=33, dt=1e-4, control_interval=5) -> tuple:
    """``(lower, upper)``: the plant Ra / design Ra at which the loop at ``k`` goes unstable
    below and above the design (``0`` / ``inf`` where it stays stable to 1 / SPAN / SPAN times the
    design Ra; ``nan`` where it is unstable at the design Ra itself)."""
    from flowenvs import robustness as R

    d = R.Design(nz=nz, dt=dt, control_interval=control_interval, sensor_heights=tuple(planes))
    up = R.mismatch_limit(k, "Ra_plant", Ra * 1.0001, Ra * SPAN, Ra=Ra, design=d, num=30)
    lo = R.mismatch_limit(k, "Ra_plant", Ra * 0.9999, Ra / SPAN, Ra=Ra, design=d, num=30)
    return (0.0 if lo == -np.inf else lo / Ra), up / Ra


def _cell(lo, up) -> str:
    if np.isnan(lo) or np.isnan(up):
        return "unstable"
    low = f"below 1/{SPAN:g}" if lo == 0.0 else f"{lo:.4f}"
    high = f"above {SPAN:g}" if up == np.inf else f"{up:.4f}"
    return f"{low}-{high}"


def table(rows, ks) -> str:
    lines = ["Plant Ra / design Ra over which the LQG loop stays stable, per k (1/d); the narrowest "
             "interval (the largest lower end, the smallest upper end over k)", "",
             "| sensor planes | Ra | " + " | ".join(f"k = {k:g}" for k in ks) + " | narrowest |",
             "|---|---|" + "---|" * (len(ks) + 1)]
    for r in rows:
        cells = [_cell(lo, up) for lo, up in r["intervals"]]
        lines.append(f"| {', '.join(f'{z:g}' for z in r['planes'])} | {r['Ra']:g} | " + " | ".join(cells)
                     + f" | {_cell(*r['narrowest'])} |")
    return "\n".join(lines) + "\n"


def narrowest(intervals) -> tuple:
    lo = np.array([i[0] for i in intervals])
    up = np.array([i[1] for i in intervals])
    if np.isnan(lo).any() or np.isnan(up).any():
        return (np.nan, np.nan)
    return float(lo.max()), float(up.min())


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    sets = list(dict.fromkeys(tuple(r["planes"]) for r in rows))
    for i, planes in enumerate(sets):
        rs = [r for r in rows if tuple(r["planes"]) == planes and not np.isnan(r["narrowest"][0])]
        ra = np.array([r["Ra"] for r in rs])
        lo = np.array([r["narrowest"][0] for r in rs])
        up = np.array([r["narrowest"][1] for r in rs])
        label = ", ".join(f"{z:g}" for z in planes)
        ax.plot(ra, np.where(np.isfinite(up), up - 1.0, np.nan), "o-", color=f"C{i}", label=f"planes {label}: above")
        ax.plot(ra, np.where(lo > 0, 1.0 - lo, np.nan), "s--", color=f"C{i}", label="below")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("design Ra")
    ax.set_ylabel("|plant Ra / design Ra - 1| at the loss of stability")
    ax.set_title("LQG Ra margin (narrowest over k)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    from tqdm import tqdm

    a = parse(argv)
    rows = []
    cases = [(planes, Ra) for planes in a.planes for Ra in a.ra]
    with tqdm(total=len(cases) * len(a.k), desc="Ra margins", unit="k", disable=None) as bar:
        for planes, Ra in cases:
            intervals = []
            for k in a.k:
                intervals.append(margin(k, Ra, planes, a.nz, a.dt, a.control_interval))
                bar.update()
            rows.append(dict(planes=list(planes), Ra=Ra, intervals=intervals, narrowest=narrowest(intervals)))
    a.out.mkdir(parents=True, exist_ok=True)
    md = table(rows, a.k)
    (a.out / "ra_margin.md").write_text(md)
    args = dict(ra=list(a.ra), k=list(a.k), planes=[list(p) for p in a.planes], nz=a.nz, dt=a.dt,
                control_interval=a.control_interval)
    (a.out / "ra_margin.json").write_text(json.dumps(dict(args=args, rows=rows), indent=1))
    plot(rows, a.out / "ra_margin.png")
    print(md)
    print(f"wrote {a.out / 'ra_margin.md'}, ra_margin.json and ra_margin.png")
    return dict(args=args, rows=rows)


if __name__ == "__main__":
    main()
