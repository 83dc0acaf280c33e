"""Horizontal grid study of a 3D convection preset from one state (issue 10, section 1).

The env's developed start of ``RBCSuppress3D-v0`` at ``--ra`` (cached; built on first use)
is carried to finer horizontal grids as the same Fourier series (padded with zeros; the
Chebyshev grid and ``dt`` are kept: the preset's Chebyshev tails are small), then every grid
runs ``--t-end`` free-fall times without control from that state.  Before chaos separates
two runs from one state, their difference is the grid's: the script prints, per finer grid,
the largest ``|dNu|`` (wall-mean Nu) up to 1, 2, 5 ... free-fall times, the means over the
window, the spectral tails at the end and the CPU time per step.

Usage::

    python scripts/rbc_grid_3d.py [--ra 1e5] [--factors 1.5,2] [--t-end 5] [--sample 0.05]
        [--out /work/runs/issue10/grid3d]

Writes ``<out>/grid3d_ra<Ra>.json`` (the Nu records) and ``<out>/grid3d_ra<Ra>.png`` (Nu(t) of
each pair and its difference) and prints a markdown table.

Against Dedalus (another code: ``scripts/dedalus_rbc.py``, 3D with ``--ny``), from the same
start: ``--export start.npz`` writes the developed start in that script's 3D ``--start``
format (Chebyshev coefficients in z of u, v, w, theta at the preset's x-y points), and
``--dedalus <its JSON>`` compares the preset's record with Dedalus' (time means over the
common window after ``--skip`` free-fall times, standard errors of ``--block`` blocks, and how
long the two stay together pointwise).  ``--factors none`` runs the preset alone::

    python scripts/rbc_grid_3d.py --factors none --t-end 60 --export /work/runs/issue10/ded3d/start.npz
    /work/dedalus-venv/bin/python scripts/dedalus_rbc.py --ra 1e5 --pr 7 --nx 48 --ny 48 --nz 64 \
        --t-end 60 --start /work/runs/issue10/ded3d/start.npz --out /work/runs/issue10/ded3d
    python scripts/rbc_grid_3d.py --factors none --t-end 60 --reuse \
        --dedalus /work/runs/issue10/ded3d/ra1e+05_pr7_dedalus.json

``--reuse`` takes each grid's record from ``<out>/grid3d_ra<Ra>.json`` when an earlier run there
had the same Ra, Pr, dt, sampling and start (a digest of the developed state) and reached
``--t-end`` (the last command above then only reads; without it the preset runs again, about 5
minutes per 10 t_ff at Ra 1e5).  The file keeps every grid's longest record.  ``--reuse`` also
takes a grid's record from its checkpoint (below) when that reached ``--t-end``: a window
shorter than the runs, after the fact.

Each grid's run writes a checkpoint ``<out>/grid3d_ra<Ra>_<grid>_ckpt.npz`` (its state with the
multistep history, its record, its CPU time) every 5 minutes and at the end; ``--resume`` goes on
from it when it holds the same run, so a long window can be stopped, or carried further with a
larger ``--t-end``, and ends on the uninterrupted record bit for bit::

    python scripts/rbc_grid_3d.py --factors 1.5 --t-end 300 --resume
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rbc_nu_validation import compare, plot_pairs, pointwise, pointwise_text  # noqa: E402


def pad_modes(a: np.ndarray, plant_from, plant_to) -> np.ndarray:
    """Flat-mode array ``a`` ``(modes, k)`` of ``plant_from`` as the same Fourier series on the
    (finer) mode grid of ``plant_to`` (:meth:`~flowenvs.core.fourier.FourierGrid.resized`)."""
    if any(t < f for f, t in zip(plant_from.mode_shape, plant_to.mode_shape)):
        raise ValueError("pad_modes refines only")
    spec = a.reshape(plant_from.mode_shape + a.shape[-1:])
    return plant_from.fourier.resized(spec, plant_to.fourier).reshape(plant_to.n_modes, -1)


def export_start(plant, X, Y, path, meta):
    """Write the state ``(X, Y)`` of ``plant`` for ``dedalus_rbc.py --ny ... --start``:
    ``grid_coef`` ``(ny, nx, 4, nz)``, the Chebyshev coefficients (``T_n(2 z - 1)``) of u, v, w
    and theta (the perturbation of T = 1 - z) at the plant's equispaced x-y points."""
    plant.reset(X[None], Y[None])
    f = plant.fourier
    fields = [f.to_physical(a, padded=False)[0] for a in plant.velocity()] + [plant.temperature_field()[0]]
    coef = plant.cheb.to_coefficients(np.stack(fields, axis=2))  # (ny, nx, 4, nz)
    ly, lx = f.lengths
    np.savez(path, grid_coef=coef, Lx=lx, Ly=ly, meta=json.dumps(meta))


def run_key(p, sample, X, Y) -> dict:
    """What a saved record must share with this run to be reused: Ra, Pr, dt, the sampling
    interval and the start (a digest of the developed state's bytes)."""
    h = hashlib.sha1(np.ascontiguousarray(X).tobytes() + np.ascontiguousarray(Y).tobytes()).hexdigest()[:16]
    return dict(Ra=p.Ra, Pr=p.Pr, dt=p.dt, sample=sample, start=h)


def load_saved(path, key) -> dict:
    """The records of an earlier run in ``path`` (``grid3d_ra<Ra>.json``) if it had the same
    :func:`run_key`, else ``{}`` (and a line saying why nothing is reused)."""
    path = Path(path)
    if not path.exists():
        return {}
    old = json.loads(path.read_text())
    if old.get("key") != key:
        print(f"{path}: another Ra, Pr, dt, sampling or start; nothing reused", flush=True)
        return {}
    return old["records"]


def cut_record(t, t_end):
    """How many entries of the record times ``t`` (evenly spaced from 0) a run to ``t_end``
    writes (:func:`run` samples until it reaches ``t_end``); None if ``t`` stops before that."""
    n = 1 + int(math.ceil(t_end / (t[1] - t[0]) - 1e-9))
    return n if len(t) >= n else None


def saved_record(saved, name, t_end):
    """``(t, Nu, CPU s per step, tails at the end of the saved run)`` of grid ``name`` cut to
    the samples of a run to ``t_end``, if the saved records hold them; else None."""
    r = saved.get(name)
    n = None if r is None else cut_record(r["t"], t_end)
    if n is None:
        return None
    return np.array(r["t"][:n]), np.array(r["nu"][:n]), r["cpu_per_step"], r["tails_end"]


def checkpoint_record(ckpt, plant, key, t_end):
    """``(t, Nu, CPU s per step, tails)`` from the checkpoint ``ckpt`` of a :func:`run` with the
    same ``key`` and plant parameters that reached at least ``t_end``: its record cut to the
    samples of a run to ``t_end`` (:func:`cut_record`), with the spectral tails of the checkpoint's state,
    at the checkpoint's own end (``tails["t_ff"]``); else None.  Loads that state into ``plant``."""
    from flowenvs.physics.rbc import spectral_tails
    from flowenvs.physics.state_io import StateMismatch, load_state

    if not Path(ckpt).exists():
        return None
    try:
        meta, arrays = load_state(ckpt, plant)
    except StateMismatch:
        return None
    t = np.asarray(arrays["t"])
    n = cut_record(t, t_end) if meta.get("key") == key else None
    if n is None:
        return None
    cpu = float(meta["cpu_s"]) / ((len(t) - 1) * int(meta["k"]))
    return t[:n], np.asarray(arrays["nu"])[:n], cpu, dict(spectral_tails(plant), t_ff=float(t[-1]))


def run(plant, X, Y, t_end, sample, tff, ckpt=None, key=None, resume=False, every=300.0, log=print):
    """Run ``plant`` from ``(X, Y)`` for ``t_end`` free-fall times without control, sampling the
    wall-mean Nu every ``sample``; returns ``(t, Nu, CPU s per step)``.

    With ``ckpt`` (a path), the plant's state (its multistep history included), the record so
    far and the CPU time spent are written there every ``every`` s of wall time and at the end
    (:func:`flowenvs.physics.state_io.save_state`).  With ``resume`` too, a run whose checkpoint
    holds the same ``key`` (:func:`run_key`) and plant parameters goes on from it: an interrupted run, or the
    same run carried to a later ``t_end``, gives the record of the uninterrupted run bit for
    bit.  A checkpoint of another run, or one beyond ``t_end``, is not used (and says why).
    """
    from flowenvs.physics.state_io import StateMismatch, load_state, save_state

    plant.reset(X[None], Y[None])
    k = max(1, int(round(sample * tff / plant.params.dt)))
    n = int(math.ceil(t_end * tff / (k * plant.params.dt)))
    t, nu = [0.0], [float(plant.nusselt()[0].mean())]
    cpu_before = 0.0
    if ckpt is not None and resume and Path(ckpt).exists():
        try:
            meta, arrays = load_state(ckpt, plant)
            if meta.get("key") != key or meta.get("k") != k:
                raise StateMismatch("another start, Ra, Pr, dt or sampling")
            if len(arrays["t"]) - 1 > n:
                raise StateMismatch(f"it reaches {arrays['t'][-1]:.1f} t_ff, beyond --t-end (--reuse cuts records)")
            t, nu, cpu_before = list(arrays["t"]), list(arrays["nu"]), float(meta["cpu_s"])
            log(f"  {ckpt}: resumed at {t[-1]:.2f} t_ff", flush=True)
        except StateMismatch as e:
            plant.reset(X[None], Y[None])
            log(f"  {ckpt} not used: {e}", flush=True)
    done = len(t) - 1
    c0 = time.process_time()
    last = time.time()

    def save():
        save_state(ckpt, plant, arrays=dict(t=np.array(t), nu=np.array(nu)), key=key, k=k,
                   cpu_s=cpu_before + time.process_time() - c0)

    for i in range(done, n):
        plant.step(nsteps=k)
        t.append(float(np.ravel(plant.t)[0]) / tff)
        nu.append(float(plant.nusselt()[0].mean()))
        if ckpt is not None and (time.time() - last > every or i == n - 1):
            if not plant.is_finite().all():
                break
            save()
            last = time.time()
            log(f"  t = {t[-1]:.1f} / {t_end:g} t_ff, Nu {nu[-1]:.4f}", flush=True)
    if not plant.is_finite().all():
        raise RuntimeError(f"the run on {plant.params.nx} x {plant.params.ny} diverged")
    return np.array(t), np.array(nu), (cpu_before + time.process_time() - c0) / max(1, n * k)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ra", type=float, default=1e5)
    ap.add_argument("--factors", default="1.5,2", help="horizontal refinement factors (even grids); none: the preset alone")
    ap.add_argument("--t-end", type=float, default=5.0, help="free-fall times from the start")
    ap.add_argument("--sample", type=float, default=0.05, help="Nu sampling interval, free-fall times")
    ap.add_argument("--out", default="/work/runs/issue10/grid3d")
    ap.add_argument("--export", default=None, help="write the start for dedalus_rbc.py --start here")
    ap.add_argument("--dedalus", default=None, help="a dedalus_rbc.py JSON (same start) to compare the preset with")
    ap.add_argument("--skip", type=float, default=5.0,
                    help="free-fall times left out of the windowed means (each finer grid, --dedalus)")
    ap.add_argument("--block", type=float, default=5.0, help="block length for their standard errors")
    ap.add_argument("--reuse", action="store_true",
                    help="take a grid's record from <out>/grid3d_ra<Ra>.json, or from its checkpoint, where it was "
                         "run before from the same start with the same Ra, Pr, dt and sampling to at least --t-end "
                         "(cut to --t-end), instead of running it again")
    ap.add_argument("--resume", action="store_true",
                    help="go on from each grid's checkpoint <out>/grid3d_ra<Ra>_<grid>_ckpt.npz (written every 5 "
                         "minutes and at the end) where it holds the same run: an interrupted run, or one carried "
                         "to a later --t-end, ends on the uninterrupted run's record bit for bit")
    a = ap.parse_args(argv)

    import gymnasium as gym

    import flowenvs  # noqa: F401  (registers the envs)
    from flowenvs.physics.rbc import RBCPlant, free_fall_time, spectral_tails

    env = gym.make("RBCSuppress3D-v0", Ra=a.ra)
    cfg = env.unwrapped.config
    d = env.unwrapped._task.developed
    if d is None:
        raise SystemExit(f"RBCSuppress3D-v0 at Ra {a.ra:g} starts from the rolls, not a developed state")
    p0 = d.params
    env.close()
    tff = free_fall_time(p0.Ra, p0.Pr)
    print(f"Ra {p0.Ra:g}, Pr {p0.Pr:g}: the preset {cfg.grid_text()}, dt {p0.dt:g}; developed start Nu "
          f"{d.nusselt_mean:.3f}, tails {d.tails}", flush=True)
    base = RBCPlant(p0)
    out = Path(a.out)
    saved_path = out / f"grid3d_ra{a.ra:.0e}.json"
    key = run_key(p0, a.sample, d.X, d.Y)
    saved = load_saved(saved_path, key) if a.reuse else {}

    def record(plant, X, Y, name):
        """``(t, Nu, CPU s per step, spectral tails at the end)`` of one grid: its saved record
        or the record of its checkpoint (``--reuse``), or a new run."""
        got = saved_record(saved, name, a.t_end)
        if got is not None:
            print(f"  {name}: the saved record, to {got[0][-1]:.1f} t_ff", flush=True)
            return got
        ckpt = out / f"grid3d_ra{a.ra:.0e}_{name}_ckpt.npz"
        got = checkpoint_record(ckpt, plant, key, a.t_end) if a.reuse else None
        if got is not None:
            print(f"  {name}: the record of its checkpoint, to {got[0][-1]:.1f} t_ff (tails at its end, "
                  f"{got[3]['t_ff']:.1f} t_ff)", flush=True)
            return got
        return run(plant, X, Y, a.t_end, a.sample, tff, ckpt=ckpt, key=key, resume=a.resume) + (spectral_tails(plant),)

    if a.export:
        export_start(base, d.X, d.Y, a.export, dict(Ra=p0.Ra, Pr=p0.Pr, nx=p0.nx, ny=p0.ny, nz=p0.nz, dt=p0.dt,
                                                     source="RBCSuppress3D-v0 developed start", tails=d.tails))
        print(f"start written to {a.export}", flush=True)
    records = {}
    t0, nu0, c0, tails0 = record(base, d.X, d.Y, f"{p0.nx}x{p0.ny}x{p0.nz}")
    records[f"{p0.nx}x{p0.ny}x{p0.nz}"] = dict(t=t0.tolist(), nu=nu0.tolist(), cpu_per_step=c0, tails_end=tails0)
    rows = [(f"{p0.nx} x {p0.ny} x {p0.nz}", None, nu0, c0, tails0)]
    factors = [] if a.factors == "none" else [float(x) for x in a.factors.split(",")]
    for f in factors:
        nx = int(2 * round(p0.nx * f / 2))
        ny = int(2 * round(p0.ny * f / 2))
        p = p0.replace(nx=nx, ny=ny)
        fine = RBCPlant(p)
        X = pad_modes(d.X, base, fine)
        Y = pad_modes(d.Y, base, fine)
        print(f"  {nx} x {ny} x {p.nz} ...", flush=True)
        t1, nu1, c1, tails1 = record(fine, X, Y, f"{nx}x{ny}x{p.nz}")
        records[f"{nx}x{ny}x{p.nz}"] = dict(t=t1.tolist(), nu=nu1.tolist(), cpu_per_step=c1, tails_end=tails1)
        rows.append((f"{nx} x {ny} x {p.nz}", np.abs(nu1 - nu0), nu1, c1, tails1))
    out.mkdir(parents=True, exist_ok=True)
    kept = {k: r for k, r in saved.items() if k not in records or r["t"][-1] > records[k]["t"][-1]}
    saved_path.write_text(json.dumps(dict(Ra=p0.Ra, Pr=p0.Pr, dt=p0.dt, t_ff=tff, key=key, records={**records, **kept})))
    marks = [m for m in (1, 2, 5, 10, 20, 50, 100, 200, 500) if m <= a.t_end + 1e-9]
    print(f"\n| grid | Nu mean, t_ff 0-{a.t_end:g} | " + " | ".join(f"max abs(dNu) up to {m} t_ff" for m in marks)
          + " | tails at the end (x / y / z) | CPU ms per step |")
    print("|---|---|" + "---|" * len(marks) + "---|---|")
    for name, dnu, nu, cpu, tails in rows:
        cells = ["(the preset)"] * len(marks) if dnu is None else [f"{dnu[t0 <= m + 1e-9].max():.1e}" for m in marks]
        tl = f"{tails['fourier']:.1e} / {tails['fourier_y']:.1e} / {tails['chebyshev']:.1e}"
        print(f"| {name} | {np.trapezoid(nu, t0) / t0[-1]:.4f} | " + " | ".join(cells) + f" | {tl} | {1e3 * cpu:.0f} |")

    mine = dict(t=t0.tolist(), nu=nu0.tolist())
    base_name = f"flowenvs {p0.nx} x {p0.ny} x {p0.nz}"
    pairs = [(f"Ra {p0.Ra:g}: the preset and {k.replace('x', ' x ')}", mine, r, base_name, k.replace("x", " x "))
             for k, r in list(records.items())[1:]]
    for title, ra, rb, na, nb in pairs:  # after chaos parts the pair: the time means, with block errors
        sa, sb, diff, err = compare(ra, rb, a.skip, a.block)
        print(f"\n{na} against {nb}, t_ff {a.skip:g}-{sa['t1']:.1f}: {sa['mean']:.4f} +- {sa['sem']:.4f} and "
              f"{sb['mean']:.4f} +- {sb['sem']:.4f} ({sa['n_blocks']} blocks of {a.block:g}), difference "
              f"{100 * diff:+.4f}% +- {100 * err:.3f}%; " + pointwise_text(pointwise(ra, rb, marks=marks)))
    if a.dedalus:
        ded = json.loads(Path(a.dedalus).read_text())
        pairs.append((f"Ra {p0.Ra:g}: flowenvs and Dedalus", mine, ded, base_name,
                      f"Dedalus {ded.get('nx')} x {ded.get('ny')} x {ded.get('nz')}"))
        sa, sb, diff, err = compare(mine, ded, a.skip, a.block)
        print(f"\nagainst Dedalus ({ded.get('nx')} x {ded.get('ny')} x {ded.get('nz')}, {ded.get('timestepper')}, "
              f"mean dt {ded.get('dt_mean_tff', float('nan')):.2e} t_ff), t_ff {a.skip:g}-{sa['t1']:.1f}: "
              f"flowenvs {sa['mean']:.4f} +- {sa['sem']:.4f}, Dedalus {sb['mean']:.4f} +- {sb['sem']:.4f}, "
              f"difference {100 * diff:+.4f}% +- {100 * err:.3f}%; "
              + pointwise_text(pointwise(mine, ded, marks=(1.0, 5.0, 10.0, 30.0, 50.0, 100.0, 200.0))))

    fig = plot_pairs(pairs, out / f"grid3d_ra{a.ra:.0e}.png")
    if fig:
        print(f"wrote {fig}")


if __name__ == "__main__":
    main()
