"""Long uncontrolled turbulent-channel runs, checkpointed and resumable.

Usage::

    python scripts/channel_spinup.py --box minimal --t-end 1100 --stats-from 100 --out runs/minimal
    python scripts/channel_spinup.py --box report --grid 32,65,32 --t-end 200 --out runs/report-coarse
    python scripts/channel_spinup.py --box report --grid 64,65,64 --dt 0.02 --from runs/report-coarse \\
        --t-end 1200 --stats-from 300 --out runs/report

Run it again with the same arguments after an interruption: it resumes from
``OUT/checkpoint.npz`` and continues bit for bit.  ``--from DIR`` starts from another run's
final state interpolated onto this grid (for example a coarse spin-up), with the time
carried over.  Writes ``OUT/series.csv`` (t, D, FIK D, energy, CFL), ``OUT/summary.json``
(time-mean D and its spread over blocks, Re_tau, C_f against Dean's correlation) and
``OUT/drag.png``.  Cost on this machine (2 cores, one process): about 0.9 s per h/U_c for the
minimal box (16 x 65 x 16, dt 0.005), see scripts/bench_speed.py for the larger grids.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def block_spread(x: np.ndarray, n_blocks: int = 5) -> float:
    """Standard deviation of the means of ``n_blocks`` consecutive blocks (a spread of a time mean)."""
    if x.size < n_blocks:
        return float("nan")
    return float(np.std([b.mean() for b in np.array_split(x, n_blocks)], ddof=1))


def main(argv=None):
    from flowenvs.physics.channel import ChannelPlant
    from flowenvs.physics.channel_turbulence import (
        START_AMPLITUDE, box_params, dean_drag, friction, interpolate_state, spin_up,
    )
    from flowenvs.physics.state_io import load_state, read_meta

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--box", default="minimal")
    ap.add_argument("--grid", default=None, help="nx,ny,nz (default the box's)")
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--t-end", type=float, required=True)
    ap.add_argument("--stats-from", type=float, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--amplitude", type=float, default=None)
    ap.add_argument("--checkpoint-every", type=float, default=25.0)
    ap.add_argument("--from", dest="src", default=None, help="start from DIR/checkpoint.npz (interpolated)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)

    kw = {}
    if args.grid:
        nx, ny, nz = (int(v) for v in args.grid.split(","))
        kw.update(nx=nx, ny=ny, nz=nz)
    if args.dt:
        kw["dt"] = args.dt
    p = box_params(args.box, **kw)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ck = out / "checkpoint.npz"
    plant = ChannelPlant(p)
    if args.src and not ck.exists():
        src_ck = Path(args.src) / "checkpoint.npz"
        sp = read_meta(src_ck)["params"]
        src = ChannelPlant(p.replace(nx=sp["nx"], ny=sp["ny"], nz=sp["nz"], dt=sp["dt"]))
        load_state(src_ck, src)
        V, E = interpolate_state(src, plant)
        plant.reset(V, E)
        plant.t[:] = src.t
        # a fresh checkpoint at the start time, so that the run below resumes from it
        from flowenvs.physics.state_io import save_state

        save_state(ck, plant, {}, n_stats=0, stats_from=args.stats_from if args.stats_from is not None
                   else 0.5 * args.t_end, start_from=str(src_ck), start_time=float(src.t[0]))
    amp = START_AMPLITUDE.get(args.box, 0.1) if args.amplitude is None else args.amplitude
    r = spin_up(plant, args.t_end, seed=args.seed, amplitude=amp, checkpoint=ck,
                checkpoint_every=args.checkpoint_every, stats_from=args.stats_from,
                desc=f"{args.box} {p.nx}x{p.ny}x{p.nz}")

    D = r.drag[:, 0]
    with open(out / "series.csv", "w") as fh:
        fh.write("t,drag,fik,energy,cfl\n")
        for row in zip(r.t, D, r.fik[:, 0], r.energy[:, 0], r.cfl[:, 0]):
            fh.write(",".join(f"{v:.6g}" for v in row) + "\n")
    w = r.window()
    summary = {"params": p.__dict__, "t_end": float(r.t[-1]), "stats_from": r.stats_from}
    if w.any():
        Dm = float(D[w].mean())
        fr = friction(Dm, p.Re)
        summary.update(
            mean_drag=Dm, drag_spread=block_spread(D[w]), mean_fik=float(r.fik[w, 0].mean()),
            Re_tau=float(fr["Re_tau"]), C_f=float(fr["C_f"]), dean_drag=dean_drag(p.Re),
            dean_difference=Dm / dean_drag(p.Re) - 1.0, min_drag=float(D[w].min()), n_samples=int(w.sum()),
        )
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    np.savez(out / "profiles.npz", y=r.y, **{k: v[0] for k, v in r.profiles.items()})
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 3))
        ax.plot(r.t, D, lw=0.8, label="D (wall shear)")
        ax.axhline(2.0, color="k", ls=":", label="laminar")
        ax.axhline(dean_drag(p.Re), color="r", ls="--", label="Dean")
        ax.set_xlabel("t (h/U_c)")
        ax.set_ylabel("D")
        ax.legend(fontsize=8)
        ax.set_title(f"{args.box} box, Re {p.Re:g}, {p.nx}x{p.ny}x{p.nz}, dt {p.dt}")
        fig.tight_layout()
        fig.savefig(out / "drag.png", dpi=110)
    except Exception as e:  # a figure is a convenience, not a result
        print("no figure:", e)
    print(json.dumps({k: v for k, v in summary.items() if k != "params"}, indent=1, default=float))


if __name__ == "__main__":
    main()
