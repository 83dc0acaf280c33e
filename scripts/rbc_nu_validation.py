"""Time-mean Nusselt number of the 2D convection DNS against Dedalus (issue 10, section 1).

Cases: Ra = 1e5 and 1e6 (on the layer depth d), Pr = 7 and 0.71, the package's periodic box
Lx = 2 pi (alpha_x = 1, aspect ratio Lx / d = 2 pi), no-slip isothermal walls, no control.

flowenvs side (this venv): the plant of the preset (``preset_for``: grid and dt) started
from the env's developed state (``developed_state``: 150 free-fall times from conduction
plus seeded noise, seed 0, cached), then marched ``--t-avg`` free-fall times more with the
wall-mean Nu ``(Nu_lower + Nu_upper) / 2`` sampled every ``--sample`` free-fall times.
The start state is also written as Fourier x Chebyshev coefficients
(``<case>_start.npz``) so that ``scripts/dedalus_rbc.py`` starts from the same flow (the
same roll state: 2D periodic convection has several coexisting roll states whose Nu differ
by more than the 2% tolerance, so two independent spin-ups may not compare like with like).

Reference side: ``scripts/dedalus_rbc.py`` (its own venv with dedalus 3.0.5) writes
``<case>_dedalus.json``.  ``table`` reads both series, drops the first ``--skip`` free-fall
times of each (the adjustment after the start / the change of code), takes the common
window, and reports the time means with the std of block means (``--block`` free-fall
times) and the standard error std / sqrt(blocks).

Usage (outputs under /work/runs/issue10/validation unless --out):

    export OPENBLAS_NUM_THREADS=1 FLOWENVS_FFT_WORKERS=1
    python scripts/rbc_nu_validation.py run --ra 1e5 --pr 7 --t-avg 500
    /work/dedalus-venv/bin/python scripts/dedalus_rbc.py --ra 1e5 --pr 7 --t-end 500 \\
        --start /work/runs/issue10/validation/ra1e+05_pr7_start.npz
    python scripts/rbc_nu_validation.py table     # prints and writes validation_table.md, validation_nu.png

Where the env's 150 t_ff spin-up does not fit in one sitting, ``partial --ra RA --pr PR``
writes ``<case>_partial_start.npz`` from the spin-up's checkpoint in the cache (the state
where it stopped); ``run --start-npz`` and ``dedalus_rbc.py --start`` then both start there.

``run`` checkpoints (``<case>_flowenvs_ckpt.npz``: the state, the record so far and the
multistep history) and resumes with ``--resume``, bit for bit where the uninterrupted run would
be.  (Checkpoints written before 2026-12-23 hold no history: a run resumed from one restarts
SBDF2 from one state, as ``RBCPlant.reset`` does.)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

DEFAULT_OUT = Path("/work/runs/issue10/validation")
CASES = [(1e5, 7.0), (1e5, 0.71), (1e6, 7.0), (1e6, 0.71)]


def case_name(Ra: float, Pr: float, tag: str = "") -> str:
    return f"ra{Ra:.0e}_pr{Pr:g}" + (f"_{tag}" if tag else "")


# ----------------------------------------------------------------------------- statistics
def block_stats(t, nu, t0, t1, block):
    """Mean of ``nu`` over ``t0 <= t <= t1`` and the spread of its block means.

    Returns dict(mean, n_blocks, block_std, sem, t0, t1, std): ``block_std`` is the std
    (ddof 1) of the means of consecutive blocks of ``block`` (time units of ``t``) and
    ``sem = block_std / sqrt(n_blocks)`` the standard error of the mean, valid when the
    blocks are longer than the correlation time."""
    t = np.asarray(t, float)
    nu = np.asarray(nu, float)
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    t, nu = t[m], nu[m]
    out = dict(t0=float(t0), t1=float(t1), mean=float("nan"), std=float("nan"), n_blocks=0,
               block_std=float("nan"), sem=float("nan"))
    if t.size < 2:
        return out
    # time mean by the trapezoidal rule (samples are equispaced but need not be)
    out["mean"] = float(np.trapezoid(nu, t) / (t[-1] - t[0])) if hasattr(np, "trapezoid") else \
        float(np.trapz(nu, t) / (t[-1] - t[0]))
    out["std"] = float(nu.std())
    nb = int(math.floor((t[-1] - t[0]) / block + 1e-9))
    if nb >= 2:
        edges = t[0] + block * np.arange(nb + 1)
        means = np.array([nu[(t >= a) & (t < b)].mean() for a, b in zip(edges[:-1], edges[1:])])
        out["n_blocks"] = nb
        out["block_std"] = float(means.std(ddof=1))
        out["sem"] = float(out["block_std"] / math.sqrt(nb))
        out["block_means"] = [float(v) for v in means]
    return out


# ----------------------------------------------------------------------------- flowenvs side
def preset_params(Ra, Pr, nx=None, nz=None, dt=None):
    from flowenvs.physics.rbc import RBCParams, preset_for

    pre = preset_for(Ra, 2, Pr)
    return RBCParams(Ra=Ra, Pr=Pr, nx=int(nx or pre["nx"]), nz=int(nz or pre["nz"]), dt=float(dt or pre["dt"]))


def regrid(X, plant_from, plant_to):
    """A state ``X`` (modes, 2 nz) of ``plant_from`` on the grid of ``plant_to`` (one member):
    the same Fourier series (padded with zeros or truncated) and the same Chebyshev
    polynomial in z (re-evaluated at the new nodes: wall values and w' = 0 are kept)."""
    n0, n1 = plant_from.nz, plant_to.nz
    P = plant_from.cheb.interpolation_matrix(plant_to.cheb.z)  # (n1, n0)
    m = min(plant_from.n_modes, plant_to.n_modes)
    Xn = np.zeros((plant_to.n_modes, 2 * n1), dtype=complex)
    Xn[:m, :n1] = X[:m, :n0] @ P.T
    Xn[:m, n1:] = X[:m, n0:] @ P.T
    return Xn


def export_start(plant, path, meta):
    """Write the state of member 0 as Fourier (kx >= 0, forward normalisation) x Chebyshev
    (T_n(2 z - 1)) coefficients of u, w and theta (the perturbation of T = 1 - z), the format
    ``scripts/dedalus_rbc.py --start`` reads: f(x, z) = Re sum_k (2 - delta_k0) c_kn T_n(2z-1) e^{i k x}."""
    u, _, w = plant.velocity()
    th = plant.theta
    to_c = plant.cheb.to_coefficients
    np.savez(
        path, u=to_c(u[0]), w=to_c(w[0]), theta=to_c(th[0]), kx=plant.fourier.kx,
        Lx=plant.params.Lx, meta=json.dumps(meta),
    )


def import_start(path, plant):
    """A state of ``plant`` (one member, (modes, 2 nz)) from a coefficient file in the
    :func:`export_start` format (e.g. written by ``scripts/dedalus_rbc.py --export-at``):
    w (U in the mean mode) and theta re-evaluated at this grid's nodes, walls set to 0."""
    st = np.load(path, allow_pickle=False)
    if abs(float(st["Lx"]) - plant.params.Lx) > 1e-9:
        raise ValueError(f"{path}: Lx {float(st['Lx'])} differs from the plant's {plant.params.Lx}")
    n = plant.nz
    s = 2 * plant.cheb.z - 1
    m = min(plant.n_modes, st["kx"].size)
    X = np.zeros((plant.n_modes, 2 * n), dtype=complex)
    ev = np.polynomial.chebyshev.chebval
    X[:m, :n] = ev(s, st["w"][:m].T)
    X[0, :n] = ev(s, st["u"][0])
    X[:m, n:] = ev(s, st["theta"][:m].T)
    X[0] = X[0].real
    for j in (plant.cheb.lower, plant.cheb.upper):
        X[:, j] = 0.0
        X[:, n + j] = 0.0
    return X, json.loads(str(st["meta"]))


def run_case(Ra, Pr, t_avg, sample, out, nx=None, nz=None, dt=None, tag="", resume=False, ckpt_every=300.0,
             start_npz=None, log=print):
    """flowenvs side of one case; returns the record written to ``<case>_flowenvs.json``."""
    from flowenvs.physics.rbc import RBCPlant, developed_state, free_fall_time, spectral_tails

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    name = case_name(Ra, Pr, tag)
    p_pre = preset_params(Ra, Pr)
    p = preset_params(Ra, Pr, nx, nz, dt)
    tff = free_fall_time(Ra, Pr)
    t_wall0 = time.time()
    plant = RBCPlant(p)
    if start_npz is not None:
        X0, smeta = import_start(start_npz, plant)
        start_info = dict(kind="external", path=str(start_npz), **smeta)
        log(f"[{name}] start from {start_npz}: {smeta}")
    else:
        st = developed_state(p_pre, progress=False)  # the env's own developed start (cached)
        log(f"[{name}] developed start of {p_pre.nx} x {p_pre.nz}, dt {p_pre.dt:g}: spin-up Nu "
            f"{st.nusselt_mean:.4f} +- {st.nusselt_std:.4f} (last third of {st.t_spin / tff:.0f} t_ff), "
            f"tails {st.tails}, {time.time() - t_wall0:.0f} s")
        if (p.nx, p.nz) == (p_pre.nx, p_pre.nz):
            X0 = st.X
        else:
            X0 = regrid(st.X, RBCPlant(p_pre), plant)
        start_info = dict(kind="developed_state" + ("" if (p.nx, p.nz) == (p_pre.nx, p_pre.nz) else " regridded"),
                          grid=[p_pre.nx, p_pre.nz], dt=p_pre.dt, t_spin_tff=st.t_spin / tff, seed=st.seed,
                          spinup_nu_mean=st.nusselt_mean, spinup_nu_std=st.nusselt_std,
                          spinup_t=(st.times / tff).tolist(), spinup_nu=st.nusselt.tolist())
    plant.reset(X0[None])
    start_path = out / f"{case_name(Ra, Pr)}_start.npz"
    if not tag and start_npz is None and not start_path.exists():
        export_start(plant, start_path, dict(Ra=Ra, Pr=Pr, nx=p.nx, nz=p.nz, dt=p.dt, t_spin_tff=st.t_spin / tff,
                                            seed=st.seed, source="flowenvs developed_state"))
        log(f"[{name}] start state written to {start_path}")
    k = max(1, int(round(sample * tff / p.dt)))  # solver steps per sample
    n_samples = int(math.ceil(t_avg / (k * p.dt / tff)))
    ts, nl, nu_u, ke = [0.0], [], [], []
    nwall = plant.nusselt()[0]
    nl.append(float(nwall[0]))
    nu_u.append(float(nwall[1]))
    ke.append(float(plant.kinetic_energy()[0]))
    ckpt = out / f"{name}_flowenvs_ckpt.npz"
    done = 0
    cfl_max = 0.0
    if resume and ckpt.exists():
        with np.load(ckpt, allow_pickle=False) as z:
            plant.reset(z["X"][None])
            ts, nl, nu_u, ke = (list(z[a]) for a in ("t", "nu_lower", "nu_upper", "ke"))
            if "plant_t" in z.files:  # the multistep history too: the run goes on bit for bit
                state = plant.get_state()
                state.update({k: z[k] for k in z.files if k.startswith("stepper/")}, t=z["plant_t"])
                plant.set_state(state)
                cfl_max = float(z["cfl_max"])
        done = len(ts) - 1
        log(f"[{name}] resumed at t = {ts[-1]:.2f} t_ff ({done} samples)")
    last_ckpt = time.time()
    t_run0 = time.time()
    for i in range(done, n_samples):
        with np.errstate(all="ignore"):
            plant.step(None, k)
        if not bool(plant.is_finite()[0]):
            raise RuntimeError(f"[{name}] non-finite state at sample {i}")
        nwall = plant.nusselt()[0]
        ts.append(ts[-1] + k * p.dt / tff)
        nl.append(float(nwall[0]))
        nu_u.append(float(nwall[1]))
        if i % 10 == 0:
            ke.append(float(plant.kinetic_energy()[0]))
            cfl_max = max(cfl_max, float(plant.cfl()[0]))
        else:
            ke.append(ke[-1])
        if time.time() - last_ckpt > ckpt_every or i == n_samples - 1:
            tmp = ckpt.with_name(ckpt.stem + ".tmp.npz")  # atomic: a run killed mid-write keeps the old one
            hist = {"stepper/" + k: v for k, v in plant.stepper.history_state().items()}
            np.savez(tmp, X=plant.X[0], t=np.array(ts), nu_lower=np.array(nl), nu_upper=np.array(nu_u),
                     ke=np.array(ke), plant_t=plant.t, cfl_max=np.array(cfl_max), **hist)
            tmp.replace(ckpt)
            last_ckpt = time.time()
            nu = 0.5 * (np.array(nl) + np.array(nu_u))
            el = time.time() - t_run0
            log(f"[{name}] t = {ts[-1]:.1f} / {t_avg:g} t_ff, Nu now {nu[-1]:.4f}, running mean {nu.mean():.4f}, "
                f"CFL max {cfl_max:.3f}, {el:.0f} s")
    tails = spectral_tails(plant)
    nu = 0.5 * (np.array(nl) + np.array(nu_u))
    rec = dict(
        code="flowenvs", case=name, Ra=Ra, Pr=Pr, Lx=p.Lx, nx=p.nx, nz=p.nz, dt=p.dt, scheme=p.scheme,
        start=start_info,
        t_unit="free-fall times 1/sqrt(Ra Pr), from the start", t_ff=tff,
        t=ts, nu=nu.tolist(), nu_lower=nl, nu_upper=nu_u, ke=ke, cfl_max=cfl_max, tails_end=tails,
        wall_s=time.time() - t_wall0,
    )
    with open(out / f"{name}_flowenvs.json", "w") as fh:
        json.dump(rec, fh)
    log(f"[{name}] done: Nu mean {nu.mean():.4f} (whole record, {ts[-1]:.0f} t_ff), tails {tails}, "
        f"{time.time() - t_wall0:.0f} s")
    return rec


def seed_start(Ra, Pr, from_ra, out, log=print):
    """A start for a case whose own developed state is too costly here: the developed
    state of ``from_ra`` (same Pr, its preset) carried to the preset grid of ``Ra``
    (:func:`regrid`) and written as ``<case>_seeded_start.npz``; both codes then start from
    it and go through the same transient to Ra (drop it with ``table --skip``)."""
    from flowenvs.physics.rbc import RBCPlant, developed_state

    p0, p1 = preset_params(from_ra, Pr), preset_params(Ra, Pr)
    st = developed_state(p0, progress=False)
    plant = RBCPlant(p1)
    plant.reset(regrid(st.X, RBCPlant(p0), plant)[None])
    path = Path(out) / f"{case_name(Ra, Pr)}_seeded_start.npz"
    Path(out).mkdir(parents=True, exist_ok=True)
    export_start(plant, path, dict(Ra=Ra, Pr=Pr, nx=p1.nx, nz=p1.nz, source=f"flowenvs developed_state at Ra={from_ra:g} "
                                   f"({p0.nx} x {p0.nz}, 150 t_ff, seed 0) regridded"))
    log(f"seeded start for Ra={Ra:g}, Pr={Pr:g} from Ra={from_ra:g} written to {path}")
    return path


def partial_start(Ra, Pr, out, log=print):
    """A start from the env's developed-state spin-up of the case while it is still being
    built: the state of its checkpoint in the cache (``<key>.partial.npz``,
    :func:`flowenvs.physics.rbc.developed_state`), written as ``<case>_partial_start.npz``.
    For a comparison of the two codes when the 150 t_ff spin-up does not fit in one sitting;
    the record says how far the spin-up had gone."""
    from flowenvs.physics.rbc import free_fall_time
    from flowenvs.physics.rbc_developed import default_spinup_time, spinup_checkpoint

    p = preset_params(Ra, Pr)
    got = spinup_checkpoint(p)  # developed_state's own spin-up (seed 0), as the env builds it
    if got is None:
        raise SystemExit(f"no usable spin-up checkpoint for Ra={Ra:g}, Pr={Pr:g} in the cache")
    plant, done = got
    t_spin = default_spinup_time(Ra, Pr)
    tff = free_fall_time(Ra, Pr)
    t_tff = float(plant.t[0]) / tff
    path = Path(out) / f"{case_name(Ra, Pr)}_partial_start.npz"
    Path(out).mkdir(parents=True, exist_ok=True)
    export_start(plant, path, dict(Ra=Ra, Pr=Pr, nx=p.nx, nz=p.nz, dt=p.dt, seed=0, t_spin_tff=t_tff, steps=done,
                                   source="flowenvs developed_state spin-up checkpoint (partial)"))
    log(f"start from the spin-up checkpoint at {t_tff:.1f} of {t_spin / tff:.0f} t_ff ({done} steps) written to {path}")
    return path


# ----------------------------------------------------------------------------- comparison
def load(path):
    with open(path) as fh:
        return json.load(fh)


def load_record(out, name, code):
    """The record of ``code`` ("flowenvs" or "dedalus") for case ``name``: the final JSON,
    else the last checkpoint of a run still going (or cut off), marked ``partial``; None."""
    out = Path(out)
    f = out / f"{name}_{code}.json"
    if f.exists():
        return load(f)
    c = out / f"{name}_{code}_ckpt.npz"
    if not c.exists():
        return None
    z = np.load(c, allow_pickle=False)
    t = z["t"].tolist()
    nu = (0.5 * (z["nu_lower"] + z["nu_upper"])).tolist()
    rec = dict(code=code, case=name, t=t, nu=nu, partial=True)
    if code == "flowenvs":
        # grid and step of a run in progress: the preset's
        Ra, Pr = (float(v) for v in name.replace("ra", "").replace("pr", "").split("_")[:2])
        p = preset_params(Ra, Pr)
        rec.update(nx=p.nx, nz=p.nz, dt=p.dt)
    else:
        rec.update(nx="?", nz="?", timestepper="RK222")
    return rec


def compare(a, b, skip, block, t_max=None):
    """Time means of two records over their common window [skip, min(ends)]."""
    t1 = min(a["t"][-1], b["t"][-1])
    if t_max is not None:
        t1 = min(t1, t_max)
    sa = block_stats(a["t"], a["nu"], skip, t1, block)
    sb = block_stats(b["t"], b["nu"], skip, t1, block)
    diff = (sa["mean"] - sb["mean"]) / sb["mean"]
    err = math.hypot(sa["sem"], sb["sem"]) / sb["mean"] if sa["n_blocks"] and sb["n_blocks"] else float("nan")
    return sa, sb, diff, err


def pointwise(a, b, marks=(5.0, 15.0, 25.0), rel=0.01):
    """How long two records from one start stay together, before chaos separates them.

    Returns dict(max_abs={mark: max |Nu_a - Nu_b| over t <= mark}, first_departure=the first
    t at which they differ by more than ``rel`` of ``Nu_b`` (None: never)) on the samples of
    ``a`` (``b`` interpolated onto them); marks beyond the common window are left out."""
    ta, na = np.asarray(a["t"], float), np.asarray(a["nu"], float)
    tb, nb = np.asarray(b["t"], float), np.asarray(b["nu"], float)
    m = ta <= min(ta[-1], tb[-1]) + 1e-9
    ta, na = ta[m], na[m]
    d = np.abs(na - np.interp(ta, tb, nb))
    out = {float(t): float(d[ta <= t + 1e-9].max()) for t in marks if t <= ta[-1] + 1e-9}
    far = np.flatnonzero(d > rel * np.abs(np.interp(ta, tb, nb)))
    return dict(max_abs=out, first_departure=float(ta[far[0]]) if far.size else None)


def pointwise_text(pw):
    s = ", ".join(f"{v:.1e} up to {t:g}" for t, v in pw["max_abs"].items())
    dep = pw["first_departure"]
    return f"max abs(dNu) {s} t_ff; first 1% departure " + ("none" if dep is None else f"at {dep:.0f} t_ff")


def plot_pairs(pairs, path):
    """Nu(t) of record pairs from one start, one column per pair: both curves on top and
    ``|Nu_a - Nu_b|`` (``b`` interpolated onto ``a``'s samples, log scale) below.  ``pairs``:
    ``(title, a, b, label_a, label_b)`` with records ``{"t": ..., "nu": ...}``.  Writes ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(pairs)
    if n == 0:
        return None
    fig, ax = plt.subplots(2, n, figsize=(4.2 * n, 5.2), sharex="col", squeeze=False,
                           gridspec_kw=dict(height_ratios=(3, 2)))
    for j, (title, a, b, la, lb) in enumerate(pairs):
        ta, na = np.asarray(a["t"], float), np.asarray(a["nu"], float)
        tb, nb = np.asarray(b["t"], float), np.asarray(b["nu"], float)
        ax[0, j].plot(ta, na, lw=1.0, label=la)
        ax[0, j].plot(tb, nb, lw=1.0, ls="--", label=lb)
        ax[0, j].set_title(title, fontsize=9)
        ax[0, j].legend(fontsize=7)
        m = ta <= tb[-1] + 1e-9
        d = np.abs(na[m] - np.interp(ta[m], tb, nb))
        ax[1, j].semilogy(ta[m], np.maximum(d, 1e-16), lw=0.8, color="k")
        ax[1, j].set_xlabel("t / t_ff")
    ax[0, 0].set_ylabel("Nu")
    ax[1, 0].set_ylabel("|dNu|")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def table(out, skip, block, tol=0.02, md_name="validation_table.md"):
    out = Path(out)
    rows, pairs = [], []
    lines = [
        "| quantity | case (Lx = 2 pi, no-slip, isothermal) | flowenvs | reference (Dedalus 3.0.5) | difference | "
        "tolerance | window | source / command |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for Ra, Pr in CASES:
        name = case_name(Ra, Pr)
        a, b = load_record(out, name, "flowenvs"), load_record(out, name, "dedalus")
        if a is None or b is None:
            lines.append(f"| time-mean Nu | Ra {Ra:.0e}, Pr {Pr:g} | {'-' if a is None else 'run'} | "
                         f"{'-' if b is None else 'run'} | not compared | {tol:.0%} | - | missing: "
                         f"{', '.join(c for c, r in (('flowenvs', a), ('dedalus', b)) if r is None)} |")
            continue
        if a["t"][-1] < skip + 2 * block or b["t"][-1] < skip + 2 * block:
            lines.append(f"| time-mean Nu | Ra {Ra:.0e}, Pr {Pr:g} | reached {a['t'][-1]:.0f} t_ff | reached "
                         f"{b['t'][-1]:.0f} t_ff | too short | {tol:.0%} | - | - |")
            continue
        sa, sb, diff, err = compare(a, b, skip, block)
        part = " (partial: run cut off)" if a.get("partial") or b.get("partial") else ""
        ok = abs(diff) <= tol
        pw = pointwise(a, b)
        rows.append(dict(case=name, flowenvs=sa, dedalus=sb, diff=diff, err=err, ok=ok, pointwise=pw))
        pairs.append((f"Ra {Ra:.0e}, Pr {Pr:g}", a, b, f"flowenvs {a['nx']} x {a['nz']}",
                      f"Dedalus {b['nx']} x {b['nz']}"))
        lines.append(
            f"| time-mean Nu | Ra {Ra:.0e}, Pr {Pr:g} | {sa['mean']:.3f} +- {sa['sem']:.3f} ({a['nx']} x {a['nz']}, "
            f"dt {a['dt']:g}) | {sb['mean']:.3f} +- {sb['sem']:.3f} ({b['nx']} x {b['nz']}, {b.get('timestepper', '')}) | "
            f"{diff:+.3%} +- {err:.3%}; {pointwise_text(pw)} | {tol:.0%} {'passes' if ok else '**fails**'} | t_ff {sa['t0']:.0f}-{sa['t1']:.0f} "
            f"after the start{part} ({sa['n_blocks']} blocks of {block:g}) | scripts/rbc_nu_validation.py, "
            f"scripts/dedalus_rbc.py |"
        )
    text = "\n".join(lines)
    print(text)
    (out / md_name).write_text(text + "\n")
    with open(out / "validation_summary.json", "w") as fh:
        json.dump(rows, fh, indent=1)
    fig = plot_pairs(pairs, out / "validation_nu.png")
    if fig:
        print(f"wrote {fig}")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="flowenvs side of one case")
    r.add_argument("--ra", type=float, required=True)
    r.add_argument("--pr", type=float, required=True)
    r.add_argument("--t-avg", type=float, default=300.0, help="free-fall times after the developed start")
    r.add_argument("--sample", type=float, default=0.1, help="sampling interval of Nu in free-fall times")
    r.add_argument("--resume", action="store_true")
    r.add_argument("--ckpt", type=float, default=300.0, help="wall seconds between checkpoints")
    r.add_argument("--start-npz", default=None,
                   help="start from this coefficient file (e.g. Dedalus's --export-at state) instead of developed_state")
    r.add_argument("--out", default=str(DEFAULT_OUT))
    t = sub.add_parser("table", help="compare the flowenvs and Dedalus records")
    t.add_argument("--skip", type=float, default=10.0, help="free-fall times dropped after the start")
    t.add_argument("--block", type=float, default=10.0, help="block length (free-fall times) of the error bars")
    t.add_argument("--out", default=str(DEFAULT_OUT))
    t.add_argument("--md", default="validation_table.md")
    sd = sub.add_parser("seed", help="write a start at Ra from the developed state of a lower Ra")
    sd.add_argument("--ra", type=float, required=True)
    sd.add_argument("--pr", type=float, required=True)
    sd.add_argument("--from-ra", type=float, required=True)
    sd.add_argument("--out", default=str(DEFAULT_OUT))
    pa = sub.add_parser("partial", help="write a start from the env's spin-up checkpoint (a spin-up in progress)")
    pa.add_argument("--ra", type=float, required=True)
    pa.add_argument("--pr", type=float, required=True)
    pa.add_argument("--out", default=str(DEFAULT_OUT))
    a = sub.add_parser("all", help="every case's flowenvs side, then the table (hours)")
    a.add_argument("--t-avg", type=float, default=300.0)
    a.add_argument("--out", default=str(DEFAULT_OUT))
    args = ap.parse_args(argv)

    def log(s):
        print(time.strftime("%H:%M:%S"), s, flush=True)

    if args.cmd == "run":
        run_case(args.ra, args.pr, args.t_avg, args.sample, args.out, resume=args.resume, start_npz=args.start_npz,
                 ckpt_every=args.ckpt,
                 log=log)
    elif args.cmd == "seed":
        seed_start(args.ra, args.pr, args.from_ra, args.out, log=log)
    elif args.cmd == "partial":
        partial_start(args.ra, args.pr, args.out, log=log)
    elif args.cmd == "table":
        table(args.out, args.skip, args.block, md_name=args.md)
    else:
        for Ra, Pr in CASES:
            run_case(Ra, Pr, args.t_avg, 0.1, args.out, log=log)
        table(args.out, 10.0, 10.0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
