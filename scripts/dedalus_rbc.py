"""Reference 2D (or 3D) Rayleigh-Benard run with Dedalus 3 (issue 10 validation); NOT part of flowenvs.

Runs only in a separate environment with dedalus 3.0.5 (FFTW and MPI needed), e.g.

    apt-get install -y libfftw3-dev libfftw3-mpi-dev libopenmpi-dev openmpi-bin
    python3 -m venv /work/dedalus-venv
    CC=mpicc MPI_INCLUDE_PATH=/usr/lib/x86_64-linux-gnu/openmpi/include FFTW_PATH=/usr \\
        /work/dedalus-venv/bin/pip install dedalus==3.0.5
    OMP_NUM_THREADS=1 /work/dedalus-venv/bin/python scripts/dedalus_rbc.py --ra 1e5 --pr 7 \\
        --nx 256 --nz 64 --t-end 500 --start /work/runs/issue10/validation/ra1e+05_pr7_start.npz

The setup is that of the Dedalus 2D RBC example (examples/ivp_2d_rayleigh_benard:
RealFourier x ChebyshevT, first-order tau formulation with one lift, RK222, CFL-adaptive
step), written in the units of flowenvs (docs/units.md): length d (walls z = 0, 1), time
d^2 / kappa, velocity kappa / d, temperature Delta T, total temperature T (1 at z = 0, 0 at
z = 1), Ra on the full depth:

    dt(u) - Pr lap(u) + grad(p) - Pr Ra T e_z = -u.grad(u),   div(u) = 0,
    dt(T) - lap(T) = -u.grad(T),   u = 0 and T = 1, 0 at z = 0, 1,  Lx periodic.

With ``--ny`` the box is 3D (``--ly``, default ``--lx``; the same equations, RealFourier in
x and y) and ``--start`` reads the 3D format of ``scripts/rbc_grid_3d.py --export`` (Chebyshev
coefficients in z of u, v, w, theta at this very x-y grid's points).

Nu at each wall is the horizontal mean of -dT/dz there (flowenvs: 1 - d<theta>/dz); the record is
the mean of the two walls, plus the volume form 1 + <w T>.  Time in the JSON is in free-fall
times 1 / sqrt(Ra Pr) from the start.

``--start`` reads a state written by ``scripts/rbc_nu_validation.py`` (Fourier x Chebyshev
coefficients of u, w, theta: f(x, z) = Re sum_k (2 - delta_k0) c_kn T_n(2 z - 1) e^{i k x},
theta the perturbation of T = 1 - z) and evaluates it on this grid; without it the run
starts from conduction plus noise (as the example).  Output: ``--out``/<case>_dedalus.json
(Nu series, mean, run parameters); a checkpoint of the state (``..._dedalus_ckpt.npz``) is
written every ``--ckpt`` wall seconds and ``--resume`` continues from it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ra", type=float, required=True, help="Rayleigh number (layer depth)")
    ap.add_argument("--pr", type=float, required=True)
    ap.add_argument("--lx", type=float, default=2 * math.pi, help="box length (flowenvs: 2 pi)")
    ap.add_argument("--nx", type=int, default=256)
    ap.add_argument("--ny", type=int, default=0, help="Fourier points in y (0: the 2D run)")
    ap.add_argument("--ly", type=float, default=None, help="box width in y (default: --lx)")
    ap.add_argument("--nz", type=int, default=64)
    ap.add_argument("--t-end", type=float, default=300.0, help="free-fall times to run")
    ap.add_argument("--sample", type=float, default=0.1, help="Nu sampling interval, free-fall times")
    ap.add_argument("--safety", type=float, default=0.5, help="CFL safety factor (example: 0.5)")
    ap.add_argument("--max-dt", type=float, default=0.05, help="largest step, free-fall times")
    ap.add_argument("--timestepper", default="RK222")
    ap.add_argument("--start", default=None, help="npz from scripts/rbc_nu_validation.py")
    ap.add_argument("--seed", type=int, default=42)
    ap.add_argument("--out", default="/work/runs/issue10/validation")
    ap.add_argument("--tag", default="")
    ap.add_argument("--ckpt", type=float, default=300.0, help="wall seconds between checkpoints")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--export-at", type=float, default=None,
                    help="free-fall time at which to write the state (<case>_dedalus_start.npz, the --start format) "
                         "for scripts/rbc_nu_validation.py run --start-npz")
    ap.add_argument("--finalize", action="store_true",
                    help="write the JSON from the checkpoint of a run that was stopped (no dedalus needed)")
    args = ap.parse_args(argv)
    if args.finalize:
        return finalize(args)

    import dedalus.public as d3
    import logging

    logging.getLogger("dedalus").setLevel(logging.WARNING)

    Ra, Pr, Lx, Lz = args.ra, args.pr, args.lx, 1.0
    three = args.ny > 0
    Ly = (Lx if args.ly is None else args.ly) if three else None
    if three and args.export_at is not None:
        raise SystemExit("--export-at writes 2D states only")
    tff = 1.0 / math.sqrt(Ra * Pr)
    name = f"ra{Ra:.0e}_pr{Pr:g}" + (f"_{args.tag}" if args.tag else "")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def log(s):
        print(time.strftime("%H:%M:%S"), f"[{name} dedalus]", s, flush=True)

    hnames = ("x", "y") if three else ("x",)  # the periodic directions
    coords = d3.CartesianCoordinates(*hnames, "z")
    dist = d3.Distributor(coords, dtype=np.float64)
    xbasis = d3.RealFourier(coords["x"], size=args.nx, bounds=(0, Lx), dealias=3 / 2)
    hbases = (xbasis,) + ((d3.RealFourier(coords["y"], size=args.ny, bounds=(0, Ly), dealias=3 / 2),) if three else ())
    zbasis = d3.ChebyshevT(coords["z"], size=args.nz, bounds=(0, Lz), dealias=3 / 2)
    bases = hbases + (zbasis,)
    area = Lx * (Ly if three else 1.0)
    p = dist.Field(name="p", bases=bases)
    T = dist.Field(name="T", bases=bases)
    u = dist.VectorField(coords, name="u", bases=bases)
    tau_p = dist.Field(name="tau_p")
    tau_T1 = dist.Field(name="tau_T1", bases=hbases)
    tau_T2 = dist.Field(name="tau_T2", bases=hbases)
    tau_u1 = dist.VectorField(coords, name="tau_u1", bases=hbases)
    tau_u2 = dist.VectorField(coords, name="tau_u2", bases=hbases)
    grids = dist.local_grids(*bases)
    x, z = grids[0], grids[-1]
    ez = coords.unit_vector_fields(dist)[-1]
    lift_basis = zbasis.derivative_basis(1)

    def lift(A):
        return d3.Lift(A, lift_basis, -1)

    grad_u = d3.grad(u) + ez * lift(tau_u1)
    grad_T = d3.grad(T) + ez * lift(tau_T1)
    PrRa = Pr * Ra
    problem = d3.IVP([p, T, u, tau_p, tau_T1, tau_T2, tau_u1, tau_u2], namespace=locals())
    problem.add_equation("trace(grad_u) + tau_p = 0")
    problem.add_equation("dt(T) - div(grad_T) + lift(tau_T2) = - u@grad(T)")
    problem.add_equation("dt(u) - Pr*div(grad_u) + grad(p) - PrRa*T*ez + lift(tau_u2) = - u@grad(u)")
    problem.add_equation("T(z=0) = 1")
    problem.add_equation("u(z=0) = 0")
    problem.add_equation("T(z=Lz) = 0")
    problem.add_equation("u(z=Lz) = 0")
    problem.add_equation("integ(p) = 0")
    solver = problem.build_solver(getattr(d3, args.timestepper))

    ckpt = out / f"{name}_dedalus_ckpt.npz"
    series = dict(t=[], nu=[], nu_lower=[], nu_upper=[], nu_vol=[], ke=[])
    t_start = 0.0
    if args.resume and ckpt.exists():
        zc = np.load(ckpt, allow_pickle=False)
        T.change_scales(1)
        u.change_scales(1)
        T["g"] = zc["T"]
        u["g"] = zc["u"]
        for k in series:
            series[k] = list(zc[k])
        t_start = float(series["t"][-1]) * tff
        solver.sim_time = t_start
        log(f"resumed at t = {series['t'][-1]:.2f} t_ff")
    elif args.start and three:
        st = np.load(args.start, allow_pickle=False)
        if st["grid_coef"].shape[:2] != (args.ny, args.nx) or abs(float(st["Lx"]) - Lx) > 1e-9 \
                or abs(float(st["Ly"]) - Ly) > 1e-9:
            raise SystemExit(f"start state {st['grid_coef'].shape[:2]} on {float(st['Lx'])} x {float(st['Ly'])}; "
                             f"this run {(args.ny, args.nx)} on {Lx} x {Ly}")
        s = 2 * np.ravel(z) - 1
        # grid_coef: (ny, nx, field, ncheb) Chebyshev coefficients in z of u, v, w, theta at the
        # equispaced (y, x) points of this very grid; Dedalus' grid arrays are (x, y, z)
        vals = np.polynomial.chebyshev.chebval(s, np.moveaxis(st["grid_coef"], -1, 0))  # (ny, nx, field, Nz)
        vals = vals.transpose(2, 1, 0, 3)
        T.change_scales(1)
        u.change_scales(1)
        T["g"] = 1 - np.ravel(z)[None, None, :] + vals[3]
        for i in range(3):
            u["g"][i] = vals[i]
        log(f"start from {args.start} ({json.loads(str(st['meta']))})")
    elif args.start:
        st = np.load(args.start, allow_pickle=False)
        if abs(float(st["Lx"]) - Lx) > 1e-9:
            raise SystemExit(f"start state has Lx = {float(st['Lx'])}, this run {Lx}")
        kx = st["kx"]
        nk = min(len(kx), args.nx // 2)
        xs, zs = x.ravel(), z.ravel()
        s = 2 * zs - 1

        def field(c):  # c: (nkx, ncheb) complex -> values (Nx, Nz)
            Fz = np.polynomial.chebyshev.chebval(s, c[:nk].T)  # (nk, Nz)
            fac = np.where(np.arange(nk) == 0, 1.0, 2.0)
            E = np.exp(1j * np.outer(xs, kx[:nk]))  # (Nx, nk)
            return np.real(E @ (fac[:, None] * Fz))

        T.change_scales(1)
        u.change_scales(1)
        T["g"] = 1 - zs[None, :] + field(st["theta"])
        u["g"][0] = field(st["u"])
        u["g"][1] = field(st["w"])
        log(f"start from {args.start} ({json.loads(str(st['meta']))})")
    else:
        T.fill_random("g", seed=args.seed, distribution="normal", scale=1e-3)
        T["g"] *= z * (Lz - z)
        T["g"] += Lz - z

    # Nu at both walls (x-mean of -dT/dz) and 1 + <w T> (volume mean)
    dzT = d3.Differentiate(T, coords["z"])
    nu_lo_op = -d3.Integrate(dzT(z=0), hnames) / area
    nu_up_op = -d3.Integrate(dzT(z=Lz), hnames) / area
    nu_vol_op = 1 + d3.Integrate((u @ ez) * T) / (area * Lz)
    ke_op = d3.Integrate(0.5 * (u @ u)) / (area * Lz)

    def scalar(op):
        return float(np.ravel(op.evaluate()["g"])[0])

    cfl = d3.CFL(solver, initial_dt=1e-3 * tff, cadence=5, safety=args.safety, threshold=0.05,
                 max_change=1.5, min_change=0.5, max_dt=args.max_dt * tff)
    cfl.add_velocity(u)
    solver.stop_sim_time = args.t_end * tff
    next_sample = (series["t"][-1] + args.sample) * tff if series["t"] else t_start

    def record():
        series["t"].append(solver.sim_time / tff)
        lo, up = scalar(nu_lo_op), scalar(nu_up_op)
        series["nu_lower"].append(lo)
        series["nu_upper"].append(up)
        series["nu"].append(0.5 * (lo + up))
        series["nu_vol"].append(scalar(nu_vol_op))
        series["ke"].append(scalar(ke_op))

    def checkpoint():
        T.change_scales(1)
        u.change_scales(1)
        tmp = ckpt.with_name(ckpt.stem + ".tmp.npz")  # atomic: a run killed mid-write keeps the old one
        np.savez(tmp, T=np.array(T["g"]), u=np.array(u["g"]), **{k: np.array(v) for k, v in series.items()})
        tmp.replace(ckpt)

    def export(path):
        """The state as Fourier (kx >= 0, forward norm) x Chebyshev (T_n(2z-1)) coefficients
        of u, w, theta = T - (1 - z), fitted on this grid (the --start format)."""
        T.change_scales(1)
        u.change_scales(1)
        zs = np.ravel(z)
        s = 2 * zs - 1
        kx = 2 * np.pi / Lx * np.arange(args.nx // 2)

        def coef(f):  # f (Nx, Nz) grid values
            fk = np.fft.rfft(f, axis=0, norm="forward")[: args.nx // 2]  # (nk, Nz)
            cr = np.polynomial.chebyshev.chebfit(s, fk.real.T, args.nz - 1).T
            ci = np.polynomial.chebyshev.chebfit(s, fk.imag.T, args.nz - 1).T
            return cr + 1j * ci

        meta = dict(Ra=Ra, Pr=Pr, nx=args.nx, nz=args.nz, t_tff=solver.sim_time / tff, source="dedalus " + name,
                    seed=args.seed)
        np.savez(path, u=coef(np.array(u["g"][0])), w=coef(np.array(u["g"][1])),
                 theta=coef(np.array(T["g"]) - (1 - zs[None, :])), kx=kx, Lx=Lx, meta=json.dumps(meta))
        log(f"state at t = {solver.sim_time / tff:.2f} t_ff written to {path}")

    exported = args.export_at is None or bool(series["t"] and series["t"][-1] > args.export_at)
    t0 = time.time()
    last = time.time()
    n_steps = 0
    dts = []
    while solver.proceed:
        if solver.sim_time >= next_sample - 1e-12 * tff:
            record()
            next_sample += args.sample * tff
            if not exported and solver.sim_time >= args.export_at * tff - 1e-12 * tff:
                export(out / f"{name}_dedalus_start.npz")
                exported = True
            if not np.isfinite(series["nu"][-1]):
                raise SystemExit(f"non-finite Nu at t = {series['t'][-1]:.2f} t_ff")
        dt = cfl.compute_timestep()
        solver.step(dt)
        dts.append(dt / tff)
        n_steps += 1
        if time.time() - last > args.ckpt:
            checkpoint()
            last = time.time()
            nu = np.array(series["nu"])
            log(f"t = {series['t'][-1]:.1f} / {args.t_end:g} t_ff, Nu {nu[-1]:.4f}, mean {nu.mean():.4f}, "
                f"dt {dt / tff:.2e} t_ff, {n_steps} steps, {time.time() - t0:.0f} s")
    record()
    checkpoint()
    nu = np.array(series["nu"])
    rec = dict(
        code="dedalus", dedalus_version=__import__("dedalus").__version__, case=name, Ra=Ra, Pr=Pr, Lx=Lx,
        nx=args.nx, ny=args.ny, Ly=Ly, nz=args.nz, dealias=1.5, timestepper=args.timestepper, cfl_safety=args.safety,
        max_dt_tff=args.max_dt, start=args.start, t_unit="free-fall times 1/sqrt(Ra Pr), from the start",
        t_ff=tff, steps=n_steps, dt_mean_tff=float(np.mean(dts)) if dts else None,
        dt_min_tff=float(np.min(dts)) if dts else None, wall_s=time.time() - t0, **series,
        mean_all=float(nu.mean()),
    )
    with open(out / f"{name}_dedalus.json", "w") as fh:
        json.dump(rec, fh)
    log(f"done: {n_steps} steps, mean dt {rec['dt_mean_tff']:.3e} t_ff, Nu mean {nu.mean():.4f} "
        f"(vol {np.mean(series['nu_vol']):.4f}), {rec['wall_s']:.0f} s")
    return 0


def finalize(args):
    """The JSON of a run stopped before --t-end, from its last checkpoint (``cut_off``)."""
    Ra, Pr = args.ra, args.pr
    name = f"ra{Ra:.0e}_pr{Pr:g}" + (f"_{args.tag}" if args.tag else "")
    out = Path(args.out)
    z = np.load(out / f"{name}_dedalus_ckpt.npz", allow_pickle=False)
    series = {k: z[k].tolist() for k in ("t", "nu", "nu_lower", "nu_upper", "nu_vol", "ke")}
    rec = dict(code="dedalus", case=name, Ra=Ra, Pr=Pr, Lx=args.lx, nx=args.nx, nz=args.nz, dealias=1.5,
               timestepper=args.timestepper, cfl_safety=args.safety, max_dt_tff=args.max_dt, start=args.start,
               t_unit="free-fall times 1/sqrt(Ra Pr), from the start", t_ff=1.0 / math.sqrt(Ra * Pr),
               cut_off=True, t_end_requested=args.t_end, **series, mean_all=float(np.mean(series["nu"])))
    with open(out / f"{name}_dedalus.json", "w") as fh:
        json.dump(rec, fh)
    print(f"{name}: checkpoint to t = {series['t'][-1]:.1f} t_ff written as {name}_dedalus.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
