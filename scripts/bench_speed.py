"""Speed benchmark of the plants and envs (medians over repeats; this machine is noisy).

Usage::

    python scripts/bench_speed.py [--repeats 7] [--quick] [--presets] [--only-rbc]
        [--clock wall|process] [--out results/bench]
    python scripts/bench_speed.py --even-odd [--rounds 9] [--batches 1 8]   # the split solve against the dense one
    python scripts/bench_speed.py --kernels [--presets] [--rounds 9] [--batches 1 8 64]   # compiled against numpy
    python scripts/bench_speed.py --threads [--presets] [--rounds 9] [--batches 1 8 64]   # one thread against auto
    python scripts/bench_speed.py --parts [--batches 1 8] [--repeats 7] [--out results/bench]   # where a 2D
        # convection step's time goes (also writes parts.csv and parts.png: the parts as stacked bars)

Prints, for each configuration, microseconds per solver step (per batch and per
plant) and env steps per second, and the cost of the FFTs a step needs (the
reference of the speed targets: 8 dealiased 2D transforms for the 2D convection
plant).  Writes ``bench.md`` and ``bench.csv`` into ``--out``.  The plants run with the compiled
kernels where numba is installed (``FLOWENVS_KERNELS``, flowenvs.core.kernels; printed first).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import csv  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


CLOCK = time.perf_counter
"""The timer (``--clock process`` selects ``time.process_time``: CPU time of this process,
less sensitive to other jobs on a shared machine; compare runs with FLOWENVS_FFT_WORKERS=1)."""


def median_time(fn, n_inner: int, repeats: int) -> float:
    fn()  # warm up
    ts = []
    for _ in range(repeats):
        t = CLOCK()
        for _ in range(n_inner):
            fn()
        ts.append((CLOCK() - t) / n_inner)
    return float(np.median(ts))


def fft_reference(plant, repeats):
    """Median time of the transforms of one explicit evaluation (inverse + forward)."""
    f = plant.fourier
    B = plant.batch
    n_inv, n_fwd = (5, 3) if f.ndim == 1 else (9, 4)
    a = np.random.default_rng(0).standard_normal((B, n_inv) + f.mode_shape + (plant.nz,)) + 0j
    phys = f.to_physical(a, zfirst=True)  # the layout the plant's nonlinear term uses
    b = np.ascontiguousarray(phys[:, :n_fwd])
    return median_time(lambda: (f.to_physical(a, zfirst=True), f.to_spectral(b, zfirst=True)), 5, repeats)


def rbc_plant(p, batch, even_odd=True):
    """A convection plant of ``p`` holding a small seeded random state (``even_odd=False``: with
    the dense (w, theta) solve whatever the grid)."""
    from flowenvs.physics.rbc import RBCPlant

    keep = RBCPlant.REFLECT_MIN_ROWS, RBCPlant.REFLECT_MIN_ROWS_COMPILED
    if not even_odd:
        RBCPlant.REFLECT_MIN_ROWS = RBCPlant.REFLECT_MIN_ROWS_COMPILED = 10**9
    try:
        plant = RBCPlant(p, batch=batch)
    finally:
        RBCPlant.REFLECT_MIN_ROWS, RBCPlant.REFLECT_MIN_ROWS_COMPILED = keep
    rng = np.random.default_rng(0)
    X = 1e-3 * rng.standard_normal(plant.X.shape) + 0j
    Y = None if plant.Y is None else 1e-3 * rng.standard_normal(plant.Y.shape) + 0j
    plant.reset(X, Y)
    return plant


def bench_rbc_plant(cfg, batch, repeats):
    from flowenvs.physics.rbc import RBCParams

    p = RBCParams(**cfg)
    plant = rbc_plant(p, batch)
    cost = p.nx * p.nz * (p.ny or 1) / (64 * 33)  # relative to the 64 x 33 plant
    n_inner = max(2, int(200 / (batch * cost)))
    t = median_time(lambda: plant.step(nsteps=1), n_inner, repeats)
    return t, fft_reference(plant, repeats)


def bench_env(env_id, batch, kwargs, repeats, n_steps=10):
    import gymnasium as gym

    import flowenvs  # noqa: F401

    if batch == 1:
        env = gym.make(env_id, **kwargs)
    else:
        env = gym.make_vec(env_id, num_envs=batch, vectorization_mode="vector_entry_point", **kwargs)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    t = median_time(lambda: env.step(a), n_steps, repeats)
    env.close()
    return batch / t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="fewer configurations")
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--presets", action="store_true",
                    help="add the convection presets' grids (plant only; docs/convection-presets.md)")
    ap.add_argument("--only-rbc", action="store_true", help="skip the channel rows")
    ap.add_argument("--clock", choices=("wall", "process"), default="wall",
                    help="perf_counter (wall) or process_time (CPU time of this process)")
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.process_time if args.clock == "process" else time.perf_counter
    if args.clock == "process" and os.environ.get("FLOWENVS_THREADS", "auto") != "1":
        print("note: the process clock adds up the CPU time of every thread: rows of grids that step on "
              "threads (2D from 384 x 65, or 128 x 65 at N = 8; 3D from 48 x 48 x 49) are not wall times "
              "(FLOWENVS_THREADS=1 for single-thread rows, --clock wall for threaded ones)")
    from flowenvs.core import kernels

    ktext = "compiled kernels (numba)" if kernels.enabled() else "numpy (no compiled kernels)"
    print(f"convection plants: {ktext}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    configs = [
        ("RBC 2D", "64 x 33", dict(nx=64, nz=33), "RBCSuppress-v0", dict(nx=64, nz=33)),
        ("RBC 2D", "128 x 65", dict(nx=128, nz=65), "RBCSuppress-v0", dict(nx=128, nz=65)),
        ("RBC 3D", "32 x 32 x 33", dict(nx=32, ny=32, alpha_y=1.0, nz=33), "RBCSuppress3D-v0", dict(nx=32, ny=32, nz=33)),
    ]
    if args.presets:  # the preset grids beyond those above (plant only: the env would spin up)
        first = [(name.split()[1], cfg) for name, _, cfg, *_ in configs]
        for dim, cfg in _preset_grids(first)[len(first):]:
            g = f"{cfg['nx']} x {cfg['nz']}" if dim == "2D" else f"{cfg['nx']} x {cfg['ny']} x {cfg['nz']}"
            configs.append((f"RBC {dim}", g, cfg, None, None))
    batches = (1, 8) if args.quick else (1, 8, 64)
    for plant_name, grid, cfg, env_id, env_kw in configs:
        big = cfg["nx"] * cfg["nz"] * cfg.get("ny", 1) > 128 * 65
        for B in batches:
            if plant_name == "RBC 3D" and B == 64 and args.quick:
                continue
            if (big or env_id is None) and B > 8:
                continue
            t, t_fft = bench_rbc_plant(cfg, B, args.repeats)
            sps = float("nan")
            if env_id is not None:
                try:
                    sps = bench_env(env_id, B, env_kw, max(3, args.repeats // 2), n_steps=3 if "3D" in plant_name else 10)
                except Exception as e:  # the env may not accept a grid: still report the plant
                    print(f"  env {env_id} B={B}: {e}")
            row = dict(
                plant=plant_name, grid=grid, batch=B,
                us_per_step=t * 1e6, us_per_plant_step=t * 1e6 / B,
                fft_us=t_fft * 1e6, ratio_to_fft=t / t_fft, env_steps_per_s=sps,
            )
            rows.append(row)
            print(
                f"{plant_name:7s} {grid:13s} N={B:3d}: {row['us_per_step']:9.0f} us/step "
                f"{row['us_per_plant_step']:8.0f} us/plant-step  (FFTs {row['fft_us']:7.0f} us, "
                f"ratio {row['ratio_to_fft']:.2f})  env {sps:8.1f} steps/s",
                flush=True,
            )
    try:
        from flowenvs.physics import channel  # noqa: F401

        if not args.only_rbc:
            rows += bench_channel(batches, args.repeats)
    except ImportError:
        pass
    header = "| plant | grid | N | µs / solver step | µs / plant-step | FFTs µs | step / FFTs | env steps/s (all N) |"
    lines = [header, "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['plant']} | {r['grid']} | {r['batch']} | {r['us_per_step']:.0f} | {r['us_per_plant_step']:.0f} "
            f"| {r['fft_us']:.0f} | {r['ratio_to_fft']:.2f} | {r['env_steps_per_s']:.0f} |"
        )
    (out / "bench.md").write_text(f"Convection plants: {ktext}.\n\n" + "\n".join(lines) + "\n")
    with open(out / "bench.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    print("\n" + "\n".join(lines))
    print(f"\nwrote {out / 'bench.md'} and {out / 'bench.csv'}")


def bench_channel(batches, repeats, grids=None):
    """Channel plant rows: 2D 32 x 65 and the 3D grids (minimal box 16 x 65 x 16, 32 x 65 x 32,
    48 x 65 x 48 and the report's 64 x 97 x 64), each 3D step against the cost of its parts
    (:func:`channel_parts`: transforms, implicit solves, y-derivative products); "other" is the
    rest of the step (the pointwise products on the padded grid, the spectral algebra of the
    velocity, vorticity and explicit terms, transposes, the multistep sums, the flux correction).
    ``grids``: only these (``"64x97x64"``)."""
    from flowenvs.physics import channel

    rows = []
    for name, grid, cfg in (
        ("Channel 2D", "32 x 65", dict(nx=32, ny=65)),
        ("Channel 3D", "16 x 65 x 16", dict(nx=16, ny=65, nz=16, alpha=2.353, beta=7.854, Re=4200.0)),
        ("Channel 3D", "32 x 65 x 32", dict(nx=32, ny=65, nz=32, beta=1.5)),
        ("Channel 3D", "48 x 65 x 48", dict(nx=48, ny=65, nz=48, beta=1.5)),
        ("Channel 3D", "64 x 97 x 64", dict(nx=64, ny=97, nz=64, beta=1.5)),
    ):
        if grids and grid.replace(" ", "") not in [g.replace(" ", "") for g in grids]:
            continue
        for B in batches:
            if "3D" in name and B > 8:
                continue
            try:
                plant = channel.ChannelPlant(channel.ChannelParams(**cfg), batch=B)
            except Exception as e:
                print(f"  {name}: {e}")
                break
            V, E = plant.random_perturbation(np.random.default_rng(0), 0.05)
            plant.reset(V, E)
            plant.step(nsteps=2)
            cost = plant.n_modes * plant.ny * B
            n_inner = max(2, int(2e6 / cost))
            t = median_time(lambda: plant.step(nsteps=1), n_inner, repeats)
            t_fft = t_solve = t_deriv = float("nan")
            if plant.E is not None:
                t_fft, t_deriv, t_solve = channel_parts(plant, n_inner, repeats)
            rest = t - t_fft - t_solve - t_deriv
            nt = len(plant._work["threads"]) if plant.E is not None else 1
            rows.append(dict(plant=name, grid=grid, batch=B, threads=nt, us_per_step=t * 1e6, us_per_plant_step=t * 1e6 / B,
                             fft_us=t_fft * 1e6, ratio_to_fft=t / t_fft, env_steps_per_s=float("nan"),
                             solve_us=t_solve * 1e6, deriv_us=t_deriv * 1e6, other_us=rest * 1e6))
            print(f"{name} {grid} N={B}, {nt} thread(s): {t * 1e3:.1f} ms/step, {t * 1e3 / B:.1f} ms/plant-step; transforms "
                  f"{t_fft * 1e3:.1f} ms, solves {t_solve * 1e3:.1f} ms, y-derivative products {t_deriv * 1e3:.1f} ms, "
                  f"other {rest * 1e3:.1f} ms", flush=True)
    return rows


def channel_parts(plant, n_inner, repeats):
    """Median times of the parts of one 3D channel step, each done as the step does it:
    the transforms (6 padded inverse and 3 forward 2-direction transforms of the rotational
    term, a few wall-normal levels at a time between the plant's buffers), the y-derivative
    products (the three real matrix products ``D [v | eta]``, ``D^2 v``, ``D (kx H_x + kz H_z)``)
    and the two implicit solves (v and eta, :class:`~flowenvs.core.imex.SymmetricSolver`), on
    the threads the step uses (:mod:`flowenvs.core.threads`)."""
    from flowenvs.core.threads import matmul_columns, run_parts, split_range

    f, B, n, m = plant.fourier, plant.batch, plant.ny, plant.n_modes
    w = plant._buffers3d(B)
    Lf, Lt, tws = w["Lf"], w["Lt"], w["threads"]
    nt = len(tws)

    def levels(l0, l1, tw):  # one thread's share of the levels, with its buffers
        for _ in range(B):
            for a in range(l0, l1, Lf):
                L = min(l1, a + Lf) - a
                for t0 in range(0, L, Lt):
                    t1 = min(L, t0 + Lt)
                    f.levels_to_physical(tw["spec"][:, t0:t1], tw["bin"])
                    f.levels_to_spectral(tw["H"][:, : t1 - t0], tw["bout"], tw["hout"][:, t0:t1])

    def transforms():
        run_parts(levels, [(a, b, tw) for (a, b), tw in zip(split_range(n, nt), tws)])

    D, D2 = plant.cheb.D, plant.cheb.D2
    Xr, DXr, D2Vr, Sr, Gr = (w[k].view(float) for k in ("X", "DX", "D2V", "S", "G"))

    def derivatives():
        matmul_columns(D, Xr, DXr, nt)
        matmul_columns(D2, Xr[:, :, : 2 * m], D2Vr, nt)
        matmul_columns(D, Sr, Gr, nt)

    sch = plant.stepper.scheme
    if sch.kind == "multistep":
        solvers = [s.solver(sch.a[0], plant.params.dt * sch.b[0]) for s in plant.stepper.systems]
    else:
        solvers = [s.solver(1.0, plant.params.dt * sch.A[-1][-1]) for s in plant.stepper.systems]
    x = plant.V.copy()
    return (median_time(transforms, n_inner, repeats), median_time(derivatives, n_inner, repeats),
            median_time(lambda: [S(x) for S in solvers], n_inner, repeats))


def channel_main(argv=None):
    """``python scripts/bench_speed.py --channel``: the channel rows alone."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--channel", action="store_true")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--batches", type=int, nargs="+", default=[1])
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--presets", action="store_true",
                    help="add the convection presets' grids (plant only; docs/convection-presets.md)")
    ap.add_argument("--only-rbc", action="store_true", help="skip the channel rows")
    ap.add_argument("--clock", choices=("wall", "process"), default="wall",
                    help="perf_counter (wall) or process_time (CPU time of this process)")
    ap.add_argument("--grids", nargs="+", default=None,
                    help="only these grids, e.g. 64x97x64 (default: all channel grids)")
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.process_time if args.clock == "process" else time.perf_counter
    if args.clock == "process" and os.environ.get("FLOWENVS_THREADS", "auto") != "1":
        print("note: the process clock adds up the CPU time of every thread: the threaded grids' rows "
              "are not wall times (FLOWENVS_THREADS=1 for single-thread rows, --clock wall for threaded ones)")
    rows = bench_channel(tuple(args.batches), args.repeats, args.grids)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    lines = ["| plant | grid | N | threads | ms / step | transforms ms | solves ms | y-derivatives ms | other ms "
             "| step / transforms |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t, tf, ts, td, to = (r[k] / 1e3 for k in ("us_per_step", "fft_us", "solve_us", "deriv_us", "other_us"))
        lines.append(f"| {r['plant']} | {r['grid']} | {r['batch']} | {r['threads']} | {t:.1f} | {tf:.1f} | {ts:.1f} | {td:.1f} | "
                     f"{to:.1f} | {r['ratio_to_fft']:.2f} |")
    (out / "bench_channel.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def _preset_grids(first):
    """``first`` (a list of ``(dim, RBCParams kwargs)``) and then the convection presets' grids
    not in it."""
    from flowenvs.physics.rbc import PRESETS_2D, PRESETS_3D

    grids = list(first)
    have = {(c["nx"], c["nz"], c.get("ny")) for _, c in grids}
    for dim, rows in (("2D", PRESETS_2D), ("3D", PRESETS_3D)):
        for r in rows:
            c = dict(nx=r.nx, nz=r.nz, dt=r.dt) if dim == "2D" else dict(nx=r.nx, ny=r.nx, alpha_y=1.0, nz=r.nz, dt=r.dt)
            if (c["nx"], c["nz"], c.get("ny")) not in have:
                grids.append((dim, c))
                have.add((c["nx"], c["nz"], c.get("ny")))
    return grids


def _paired_row(p, dim, B, runs, rounds, clock):
    """Step the plants of ``runs`` (``(plant, context)``: each steps within its context manager)
    in turn, ``rounds`` times; print the markdown row: the first two medians (µs per plant-step)
    and the median of their paired ratios."""
    n = max(2, int(150 * 64 * 33 / (p.nx * p.nz * (p.ny or 1) * B)))
    times = [[] for _ in runs]
    for _ in range(rounds):
        for (pl, ctx), acc in zip(runs, times):
            with ctx():
                t = clock()
                pl.step(nsteps=n)
                acc.append((clock() - t) / n / B)
    a, b = (np.array(t) for t in times)
    grid = f"{p.nx} x {p.nz}" if dim == "2D" else f"{p.nx} x {p.ny} x {p.nz}"
    print(f"| {grid} | {B} | {np.median(a) * 1e6:.0f} | {np.median(b) * 1e6:.0f} | {np.median(a / b):.2f} |", flush=True)


def kernels_main(argv=None):
    """``--kernels``: the convection step with the compiled kernels (numba) against the numpy
    code, two plants of one grid and batch stepping in turn in one process (each built and
    stepped under its setting); prints the medians and the median of the paired ratios
    (compiled / numpy)."""
    from flowenvs.core import kernels

    if not kernels.available():
        raise SystemExit("--kernels needs numba (pip install 'flowenvs[fast]')")
    args = _paired_args("--kernels", "process", argv)
    print("| grid | N | compiled µs / plant-step | numpy µs / plant-step | compiled / numpy (paired median) |")
    print("|---|---|---|---|---|")
    _paired_settings(args, kernels.use, ("numba", "numpy"))


def _paired_args(flag, clock, argv):
    """The options of the paired modes (``--kernels``, ``--threads``)."""
    ap = argparse.ArgumentParser()
    ap.add_argument(flag, action="store_true")
    ap.add_argument("--presets", action="store_true", help="add the convection presets' grids")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 8, 64])
    ap.add_argument("--clock", choices=("wall", "process"), default=clock)
    return ap.parse_args(argv)


def _paired_settings(args, use, settings):
    """For each grid (the default three, with ``args.presets`` the presets' too) and batch of
    ``args.batches``: two plants, each made and stepped within ``use(setting)`` of its setting,
    stepping in turn (:func:`_paired_row`)."""
    from flowenvs.physics.rbc import RBCParams

    clock = time.process_time if args.clock == "process" else time.perf_counter
    grids = [("2D", dict(nx=64, nz=33)), ("2D", dict(nx=128, nz=65)), ("3D", dict(nx=32, ny=32, alpha_y=1.0, nz=33))]
    if args.presets:
        grids = _preset_grids(grids)
    for dim, cfg in grids:
        p = RBCParams(**cfg)
        for B in args.batches:
            if B * p.nx * p.nz * (p.ny or 1) > 64 * 64 * 33 * 8:  # the large grids: small batches only
                continue
            runs = []
            for setting in settings:
                with use(setting):
                    pl = rbc_plant(p, B)
                    pl.step(nsteps=2)
                runs.append((pl, lambda setting=setting: use(setting)))
            _paired_row(p, dim, B, runs, args.rounds, clock)


def core_probe(rounds: int = 5) -> float:
    """Median over ``rounds`` of (two threads) / (one thread) wall time of the same independent
    BLAS work: about 0.5 when two cores are free for this process, about 1 when the second is
    taken (on a shared machine it comes and goes; the threads' rows are worth what it says)."""
    from flowenvs.core.threads import run_parts

    a = np.random.default_rng(0).standard_normal((300, 300))

    def work(_):
        for _ in range(40):
            a @ a

    ratios = []
    for _ in range(rounds):
        t = time.perf_counter()
        work(0), work(1)
        t1 = time.perf_counter() - t
        t = time.perf_counter()
        run_parts(work, [(0,), (1,)])
        ratios.append((time.perf_counter() - t) / t1)
    return float(np.median(ratios))


def threads_main(argv=None):
    """``--threads``: the convection step on one thread (``FLOWENVS_THREADS=1``) against the
    default (``auto``: up to 2 threads, where a step is large enough), two plants of one grid and
    batch stepping in turn in one process, wall clock; prints the medians and the median of the
    paired ratios (auto / one thread)."""
    from flowenvs.core import threads

    args = _paired_args("--threads", "wall", argv)
    print(f"{args.clock} clock, {len(os.sched_getaffinity(0))} cores for this process; core probe "
          f"(independent work on two threads / one, about 0.5 with two free cores): {core_probe():.2f}")
    print("| grid | N | auto µs / plant-step | one thread µs / plant-step | auto / one (paired median) |")
    print("|---|---|---|---|---|")
    _paired_settings(args, threads.use, ("auto", "1"))
    print(f"core probe at the end: {core_probe():.2f}")


def even_odd_main(argv=None):
    """``--even-odd``: the convection step with the even/odd split of the (w, theta) solve
    against the same plant with the dense solve (``RBCPlant.REFLECT_MIN_ROWS`` raised), the two
    stepping in turn in one process; prints the medians and the median of the paired ratios
    (split / dense) per grid and batch, for the grids that use the split (nz >= 48; every grid
    with the compiled kernels)."""
    from contextlib import nullcontext

    from flowenvs.core import kernels
    from flowenvs.physics.rbc import RBCParams, RBCPlant

    ap = argparse.ArgumentParser()
    ap.add_argument("--even-odd", action="store_true")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 8])
    ap.add_argument("--clock", choices=("wall", "process"), default="process")
    args = ap.parse_args(argv)
    clock = time.process_time if args.clock == "process" else time.perf_counter
    print("| grid | N | split µs / plant-step | dense µs / plant-step | split / dense (paired median) |")
    print("|---|---|---|---|---|")
    for dim, cfg in _preset_grids([("2D", dict(nx=128, nz=65))]):
        if 2 * cfg["nz"] < (RBCPlant.REFLECT_MIN_ROWS_COMPILED if kernels.enabled() else RBCPlant.REFLECT_MIN_ROWS):
            continue
        p = RBCParams(**cfg)
        for B in args.batches:
            if dim == "3D" and B > 1:
                continue
            split, dense = rbc_plant(p, B), rbc_plant(p, B, even_odd=False)
            for pl in (split, dense):
                pl.step(nsteps=2)
            _paired_row(p, dim, B, [(split, nullcontext), (dense, nullcontext)], args.rounds, clock)


def parts_main(argv=None):
    """``--parts``: where the time of a 2D convection step goes, for the 64 x 33 plant and the 2D
    presets' grids, on one thread with the compiled kernels (medians of ``--repeats``, process
    clock): the whole step, the plant's own transforms, the Chebyshev derivative products, the
    (w, theta) solve, the multistep sum, the compiled element-wise stages (and the copy into the
    z-first layout), and the rest (the step less those: Python between the stages, cache misses
    between them).  The parts of the term are timed on one member chunk (``RBCPlant.CHUNK_WORK_2D``)
    and counted per member.  Also the generic transforms of the plain run (the targets' reference);
    writes ``parts.csv`` and ``parts.png`` (stacked bars scaled by the generic transforms) into
    ``--out``."""
    from flowenvs.core import kernels, threads
    from flowenvs.physics import rbc_kernels as rk
    from flowenvs.physics.rbc import RBCParams

    ap = argparse.ArgumentParser(description="where a 2D convection step's time goes")
    ap.add_argument("--parts", action="store_true")
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 8])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", default="results/bench")
    args = ap.parse_args(argv)
    if not kernels.enabled():
        raise SystemExit("--parts times the compiled stages: it needs numba (pip install 'flowenvs[fast]')")
    global CLOCK
    CLOCK = time.process_time
    print("one thread, process clock, microseconds per plant-step (medians); ratios to the plant's own transforms;"
          " 'generic' the transforms of the table of the plain run (FourierGrid's calls on the whole batch)")
    print("| grid | N | chunk | step | transforms | derivative products | solve | multistep sum | compiled stages "
          "| rest | step / transforms | (step - solve) / transforms | generic transforms | step / generic |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    grids = [c for dim, c in _preset_grids([("2D", dict(nx=64, nz=33))]) if dim == "2D"]
    rows = []
    for cfg in grids:
        for B in args.batches:
            with threads.use(1):
                rows.append(_parts_row(RBCParams(**cfg), B, args.repeats, rk))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "parts.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    _parts_figure(rows, out / "parts.png")
    print(f"\nwrote {out / 'parts.csv'} and {out / 'parts.png'}")


PARTS = (("transforms", "transforms (the plant's own)"), ("derivatives", "Chebyshev derivative products"),
         ("solve", "(w, theta) solve"), ("sum", "multistep sum"), ("stages", "compiled element-wise stages"),
         ("rest", "rest (Python, cache misses)"))


def _parts_figure(rows, path):
    """Stacked bars of the parts of each step (µs per plant-step), each grid's bar scaled by its
    generic transforms, with the target (2 times the transforms) marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 0.4 * len(rows) + 2.0), layout="constrained")
    labels = [f"{r['nx']} x {r['nz']}, N = {r['N']}" for r in rows]
    y = np.arange(len(rows))[::-1]
    left = np.zeros(len(rows))
    for key, name in PARTS:
        width = np.array([max(r[key], 0.0) / r["generic"] for r in rows])
        ax.barh(y, width, left=left, label=name)
        left += width
    ax.axvline(2.0, color="k", ls="--", lw=1, label="target: 2 x the transforms")
    ax.set_yticks(y, labels)
    ax.set_xlabel("time per plant-step / the generic transforms' time (one thread)")
    ax.set_title("Where a 2D convection step's time goes")
    fig.legend(fontsize=7, ncol=3, loc="outside lower center")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _parts_row(p, B, repeats, rk):
    pl = rbc_plant(p, B)
    pl.step(nsteps=3)
    n, m = pl.nz, pl.n_modes
    c = min(B, pl._chunk_2d)  # the term's parts: one member chunk, counted per member
    Xc = np.ascontiguousarray(pl.X[:c])
    v = pl._buffers(c)
    st, sy = pl.stepper, pl.sys_wt
    sch = st.scheme
    terms, coefs = st._terms(sch)
    arrs = [st._hist[j - 1][0][key] for j, key in terms]
    solver = sy.solver(sch.a[0], st.dt * sch.b[0])
    out = np.empty((v.q, c, m, 2, n), dtype=complex)
    f = pl.fourier
    from flowenvs.core import kernels

    def transforms():
        for (views,) in v.shares:
            f.to_physical_into(views[0], views[1])
            f.to_spectral_into(views[4], views[2])

    def derivatives():
        for A, a, o in v.mm_pre + (v.mm_post,):
            np.matmul(A, a, out=o)

    def stages():
        np.copyto(v.T, Xc.reshape(c, m, 2, n).transpose(0, 2, 3, 1))
        rk.fields_2d(*v.fields_args)
        for (views,) in v.shares:
            rk.products_2d(*views[5:10], views[4])
        rk.terms_2d(*v.terms_args, out)

    cost = p.nx * p.nz / (64 * 33)
    k = max(3, int(300 / (B * cost)))
    t = {name: median_time(fn, k, repeats) / size * 1e6 for name, fn, size in (
        ("step", lambda: pl.step(nsteps=1), B), ("transforms", transforms, c), ("derivatives", derivatives, c),
        ("solve", lambda: solver(pl.X), B), ("sum", lambda: kernels.combine(coefs, arrs, sy._con_idx, pl._bc), B),
        ("stages", stages, c))}
    t["rest"] = t["step"] - sum(t[k] for k in ("transforms", "derivatives", "solve", "sum", "stages"))
    t["generic"] = fft_reference(pl, repeats) / B * 1e6
    print(f"| {p.nx} x {p.nz} | {B} | {c} | {t['step']:.0f} | {t['transforms']:.0f} | {t['derivatives']:.0f} | "
          f"{t['solve']:.0f} | {t['sum']:.0f} | {t['stages']:.0f} | {t['rest']:.0f} | {t['step'] / t['transforms']:.2f} | "
          f"{(t['step'] - t['solve']) / t['transforms']:.2f} | {t['generic']:.0f} | {t['step'] / t['generic']:.2f} |",
          flush=True)
    return dict(nx=p.nx, nz=p.nz, N=B, chunk=c, **{k: round(v, 1) for k, v in t.items()})


if __name__ == "__main__":
    import sys

    if "--channel" in sys.argv:
        channel_main()
    elif "--even-odd" in sys.argv:
        even_odd_main()
    elif "--kernels" in sys.argv:
        kernels_main()
    elif "--threads" in sys.argv:
        threads_main()
    elif "--parts" in sys.argv:
        parts_main()
    else:
        main()
