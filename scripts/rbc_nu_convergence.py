"""Grid convergence of the time-mean Nusselt number of the 2D convection presets (issue 10).

For each preset row tried (its Ra, Pr = 7 unless ``--pr``, Lx = 2 pi): the plant on the preset grid and dt
and on a finer grid (``--factor`` times the points in each direction, Fourier even,
Chebyshev rounded down to an odd count, the same dt), both started from the same state:
the env's developed state on the preset grid (``developed_state``, 150 free-fall times,
seed 0), carried over to the finer grid as the same Fourier series and the same Chebyshev
polynomial (``rbc_nu_validation.regrid``).  Starting both from one state keeps them on
one roll state (2D periodic convection has several, with Nu a few percent apart), so that
the difference is the grid's.  The first ``--skip`` free-fall times of both records are
dropped; the means over the common window carry the standard error of block means.  The
table also says how long the two Nu(t) stay together pointwise (the largest difference up
to 5, 15 and 25 free-fall times, and the first 1% departure): before the chaos of the flow
separates them, that difference is the grid's alone, so a short fine-grid run bounds the
grid error where a long one costs too much (Ra 1e6: 768 x 145 is about 2.5 times the cost
of the preset's 512 x 97 per step).

Usage (outputs under /work/runs/issue10/convergence unless --out):

    export OPENBLAS_NUM_THREADS=1 FLOWENVS_FFT_WORKERS=1
    python scripts/rbc_nu_convergence.py --ra 3e4 --t-avg 1000
    python scripts/rbc_nu_convergence.py --ra 1e5 --t-avg 400
    python scripts/rbc_nu_convergence.py --ra 1e6 --pr 0.71 --t-avg 20 \
        --start-npz /work/runs/issue10/validation/ra1e+06_pr0.71_partial_start.npz
    python scripts/rbc_nu_convergence.py --ra 1e6 --pr 0.71 --t-avg 70 --seed-ra 1e5 --transient 25 \
        --out /work/runs/issue10/conv_pr071 --validation /work/runs/issue10/empty
    python scripts/rbc_nu_convergence.py --ra 1e6 --pr 0.71 --t-avg 70 --grids preset \
        --out /work/runs/issue10/conv_dev071 --validation /work/runs/issue10/empty &
    python scripts/rbc_nu_convergence.py --ra 1e6 --pr 0.71 --t-avg 70 --grids fine \
        --out /work/runs/issue10/conv_dev071 --validation /work/runs/issue10/empty    # side by side
    python scripts/rbc_nu_convergence.py --table --skip 0 --block 2
    python scripts/rbc_nu_convergence.py --table     # prints and writes convergence_table.md

The preset-grid record of a Ra is the validation run's (``rbc_nu_validation.py run``, same Pr)
when that exists in ``--validation`` (same start, grid and dt), else it is run here.

``--seed-ra RA0 --transient T``: a start without the env's 150 t_ff spin-up at this Ra (at
Ra 1e6, Pr 0.71 that is about 356 000 steps): the developed state of the preset at ``RA0``
(same Pr; cheap at 1e5) carried to this Ra's preset grid (``rbc_nu_validation.seed_start``),
then ``T`` free-fall times at this Ra on the preset grid (``<case>_transient_flowenvs.json``),
whose end state (``<case>_from<RA0>_dev<T>_start.npz``) starts both grids.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from rbc_nu_validation import (  # noqa: E402
    case_name, compare, export_start, plot_pairs, pointwise, pointwise_text, preset_params, run_case, seed_start,
)

DEFAULT_OUT = Path("/work/runs/issue10/convergence")
DEFAULT_VAL = Path("/work/runs/issue10/validation")
ROWS = ((3e4, 7.0), (1e5, 7.0), (1e6, 7.0), (1e6, 0.71))


def fine_grid(nx, nz, factor):
    nxf = int(2 * math.ceil(nx * factor / 2))
    nzf = int(math.floor(nz * factor))
    if nzf % 2 == 0:
        nzf -= 1
    return nxf, nzf


def run_row(Ra, Pr, t_avg, factor, out, val, sample, log, start_npz=None, grids="both", resume=False):
    """Run the preset grid's record (unless there) and the finer grid's; ``grids`` ``"preset"`` or
    ``"fine"`` runs only that one (two processes can then run the pair side by side); ``resume``
    continues a record from its checkpoint (``run_case``: bit for bit, the multistep history
    included)."""
    p = preset_params(Ra, Pr)
    base = Path(val) / f"{case_name(Ra, Pr)}_flowenvs.json"
    if not base.exists() and grids != "fine":
        base = Path(out) / f"{case_name(Ra, Pr)}_flowenvs.json"
        if not base.exists() or json.loads(base.read_text())["t"][-1] < t_avg - 1e-6:
            run_case(Ra, Pr, t_avg, sample, out, start_npz=start_npz, log=log, resume=resume)
    if grids == "preset":
        return
    nxf, nzf = fine_grid(p.nx, p.nz, factor)
    tag = f"fine{nxf}x{nzf}"
    run_case(Ra, Pr, t_avg, sample, out, nx=nxf, nz=nzf, tag=tag, start_npz=start_npz, log=log, resume=resume)


def transient_start(Ra, Pr, seed_ra, t_transient, out, sample, log):
    """``--seed-ra``: the start file of both grids (see the module docstring); reused if there."""
    import numpy as np

    from flowenvs.physics.rbc import RBCPlant

    path = Path(out) / f"{case_name(Ra, Pr)}_from{seed_ra:.0e}_dev{t_transient:g}_start.npz"
    if path.exists():
        log(f"start {path} exists: reused")
        return path
    seed = seed_start(Ra, Pr, seed_ra, out, log=log)
    run_case(Ra, Pr, t_transient, sample, out, tag="transient", start_npz=seed, log=log)
    z = np.load(Path(out) / f"{case_name(Ra, Pr, 'transient')}_flowenvs_ckpt.npz")  # the state at the end
    p = preset_params(Ra, Pr)
    plant = RBCPlant(p)
    plant.reset(z["X"][None])
    export_start(plant, path, dict(Ra=Ra, Pr=Pr, nx=p.nx, nz=p.nz, dt=p.dt, source=(
        f"the Ra {seed_ra:g}, Pr {Pr:g} developed_state (seed 0) regridded to {p.nx} x {p.nz}, "
        f"then {t_transient:g} t_ff at Ra {Ra:g}")))
    log(f"start after the transient written to {path}")
    return path


def start_text(rec):
    """Where a record started, for the table: the env's developed state, or a start file and what it says it is."""
    st = rec.get("start", {})
    if st.get("kind", "").startswith("developed_state"):
        return "the developed start"
    src = st.get("source")
    return f"the start {Path(st.get('path', '?')).name}" + (f" ({src})" if src else "")


def table(out, val, skip, block, tol=0.01):
    out, val = Path(out), Path(val)
    lines = [
        "| quantity | case (Lx = 2 pi) | preset grid (dt) | Nu preset | finer grid | Nu finer | difference | "
        "tolerance | window | pointwise (one start) | spectral tails preset (Fourier / Chebyshev) | command |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    rows, pairs = [], []
    for Ra, Pr in ROWS:
        name = case_name(Ra, Pr)
        base = val / f"{name}_flowenvs.json"
        if not base.exists():
            base = out / f"{name}_flowenvs.json"
        fines = sorted(out.glob(f"{name}_fine*_flowenvs.json"))
        if not base.exists() or not fines:
            lines.append(f"| time-mean Nu | Ra {Ra:.0e}, Pr {Pr:g} | - | - | - | - | not run | {tol:.0%} | - | - | - | - |")
            continue
        a = json.loads(base.read_text())
        for fb in fines:
            b = json.loads(fb.read_text())
            sa, sb, d, e = compare(a, b, skip, block)
            ok = abs(d) <= tol
            pw = pointwise(a, b)
            rows.append(dict(Ra=Ra, Pr=Pr, preset=sa, fine=sb, diff=d, err=e, ok=ok, fine_grid=[b["nx"], b["nz"]],
                             pointwise=pw))
            pairs.append((f"Ra {Ra:.0e}, Pr {Pr:g}", a, b, f"{a['nx']} x {a['nz']}", f"{b['nx']} x {b['nz']}"))
            lines.append(
                f"| time-mean Nu | Ra {Ra:.0e}, Pr {Pr:g} | {a['nx']} x {a['nz']} ({a['dt']:g}) | {sa['mean']:.4f} +- {sa['sem']:.4f} | "
                f"{b['nx']} x {b['nz']} ({b['dt']:g}) | {sb['mean']:.4f} +- {sb['sem']:.4f} | {100 * d:+.2g}% +- {e:.3%} | "
                f"{tol:.0%} {'passes' if ok else '**fails**'} | t_ff {sa['t0']:.0f}-{sa['t1']:.0f} after {start_text(a)} "
                f"({sa['n_blocks']} blocks of {block:g}) | {pointwise_text(pw)} | "
                f"{a['tails_end']['fourier']:.1e} / {a['tails_end']['chebyshev']:.1e} | "
                f"scripts/rbc_nu_convergence.py --ra {Ra:.0e} --pr {Pr:g} |"
            )
    text = "\n".join(lines)
    print(text)
    (out / "convergence_table.md").write_text(text + "\n")
    (out / "convergence_summary.json").write_text(json.dumps(rows, indent=1))
    fig = plot_pairs(pairs, out / "convergence_nu.png")
    if fig:
        print(f"wrote {fig}")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ra", type=float, action="append", help="preset row(s) to run (the row's Ra)")
    ap.add_argument("--pr", type=float, default=7.0, help="Prandtl number of the rows run")
    ap.add_argument("--start-npz", default=None,
                    help="start both grids from this coefficient file (rbc_nu_validation.py format) "
                         "instead of the developed state")
    ap.add_argument("--seed-ra", type=float, default=None,
                    help="start from the developed state of this Ra (same Pr) after --transient t_ff at the row's Ra")
    ap.add_argument("--transient", type=float, default=25.0, help="free-fall times of the --seed-ra transient")
    ap.add_argument("--t-avg", type=float, default=400.0, help="free-fall times after the developed start")
    ap.add_argument("--factor", type=float, default=1.5)
    ap.add_argument("--sample", type=float, default=0.1)
    ap.add_argument("--skip", type=float, default=20.0)
    ap.add_argument("--block", type=float, default=20.0)
    ap.add_argument("--grids", choices=("both", "preset", "fine"), default="both",
                    help="run only the preset grid's record or only the finer grid's (say, in two processes)")
    ap.add_argument("--resume", action="store_true",
                    help="continue a record from its checkpoint (bit for bit)")
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    ap.add_argument("--validation", default=str(DEFAULT_VAL))
    args = ap.parse_args(argv)

    def log(s):
        print(time.strftime("%H:%M:%S"), s, flush=True)

    if args.seed_ra is not None and args.start_npz is not None:
        ap.error("give --seed-ra or --start-npz, not both")
    for Ra in args.ra or []:
        start = args.start_npz
        if args.seed_ra is not None:
            start = transient_start(Ra, args.pr, args.seed_ra, args.transient, args.out, args.sample, log)
        run_row(Ra, args.pr, args.t_avg, args.factor, args.out, args.validation, args.sample, log, start_npz=start,
                grids=args.grids, resume=args.resume)
    if args.table or not args.ra:
        table(args.out, args.validation, args.skip, args.block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
