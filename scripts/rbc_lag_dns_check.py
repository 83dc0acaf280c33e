"""Nonlinear check of the LQG's actuator-lag margin in the 2D DNS (issue 13, Appendix C).

1. Linear: the LQG of ``RBCSuppress-v0`` (``LQGController.from_env``, designed without
   lag) closed around the DNS's own discrete model of every controlled wavenumber with
   the first-order actuator lag ``d theta_w/dt = (theta_cmd - theta_w) / tau_d``
   augmented, discretised exactly as the env does (docs/robustness-env.md): per solver
   step ``theta_w <- a theta_w + (1 - a) theta_cmd``, ``a = exp(-dt / tau_d)``, the command
   held over the control interval, the step imposing the new theta_w at its new time
   level.  The lag state is the held wall value ``g`` that the discrete model already
   carries, so with the steady one-step map ``s+ = S s + S_B g`` the lagged step is
   ``s+ = (S + a S_B E) s + (1 - a) S_B u`` (``E`` picks ``g`` from ``s``); composed over
   ``control_interval`` steps it gives the lagged interval map, and
   ``controllers.lqg.closed_loop_matrix`` the closed loop.  The lag margin ``tau*`` is
   the smallest tau_d at which the spectral radius of some wavenumber's loop reaches 1
   (bisection after a scan).
   ``flowenvs.robustness.closed_loop_growth_rate`` (issue 13's public API, where present)
   computes the same loop; the script prints it as a cross-check.
2. Nonlinear: the DNS env with the LQG at ``tau_in = (1 - f) tau*`` and
   ``tau_out = (1 + f) tau*`` from a small random combination of the growing modes
   (theta_rms 1e-6, no noise: the linear regime, where the margin applies) and from the steady rolls (the env's
   task), printing the growth rate of theta_rms measured in the DNS next to the linear
   prediction ``log(rho) / control_dt`` and whether the layer is suppressed.

Usage::

    OPENBLAS_NUM_THREADS=1 python scripts/rbc_lag_dns_check.py [--3d] [--Ra 1e4] [--f 0.25]
        [--nx 64 --nz 33] [--episode-time 1.0] [--out results/lag_dns_check]

Cost (2-core CPU): about 1 minute at the defaults (the linear scan takes seconds, each of
the four DNS episodes about 5-10 s).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

from flowenvs.controllers.lqg import LQGController, closed_loop_matrix  # noqa: E402
from flowenvs.envs.rbc import RBCSuppress3DEnv, RBCSuppressEnv  # noqa: E402
from flowenvs.linear.rbc import discrete_model  # noqa: E402


def lagged_model(model, tau: float):
    """``model`` (a :class:`~flowenvs.linear.rbc.DiscreteModel`) with the actuator lag of
    time constant ``tau`` (0: none) in front of its wall input, by the env's exact
    per-solver-step discretisation; returns the model with ``A, B`` replaced."""
    S, SB = model.step_map
    q = SB.shape[1]
    a = float(np.exp(-model.dt / tau)) if tau > 0 else 0.0
    E = np.zeros((q, S.shape[0]))
    E[:, -q:] = np.eye(q)  # the held wall value g (the lag state) is the last state
    S_l = S + a * SB @ E
    SB_l = (1.0 - a) * SB
    A = np.eye(S.shape[0])
    B = np.zeros_like(SB)
    for _ in range(model.control_interval):
        A = S_l @ A
        B = S_l @ B + SB_l
    return dataclasses.replace(model, A=A, B=B)


def plant_models(env, Ra_plant=None):
    """The DNS's discrete model of every |k| the LQG controls, at the plant's Ra."""
    lqg = LQGController.from_env(env)
    p, cfg = env.params, env.config
    Ra = p.Ra if Ra_plant is None else Ra_plant
    out = {}
    for key, ds in lqg.designs.items():
        k = float(np.sqrt(key))
        out[key] = (discrete_model(Ra, p.Pr, k, p.nz, p.dt, p.scheme, cfg.control_interval,
                                   sensor_heights=p.sensor_heights), ds)
    return lqg, out


def radii(models, tau: float) -> dict:
    """Closed-loop spectral radius per |k|^2 with the lag ``tau``."""
    return {key: float(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(lagged_model(m, tau), ds)))))
            for key, (m, ds) in models.items()}


def lag_margin(models, tau_max=0.05, n_scan=60):
    """The smallest tau with max_k rho = 1 (scan on a log grid, then bisection); returns
    ``(tau*, |k| of the mode that goes first, scan)``."""
    taus = np.concatenate([[0.0], np.geomspace(1e-5, tau_max, n_scan)])
    scan = []
    for t in tqdm(taus, desc="lag scan", leave=False):
        r = radii(models, t)
        scan.append((float(t), max(r.values()), float(np.sqrt(max(r, key=r.get)))))
    worst = np.array([s[1] for s in scan])
    if worst[0] >= 1:
        raise RuntimeError(f"the loop is unstable without lag (rho = {worst[0]:.4f})")
    above = np.flatnonzero(worst >= 1.0)
    if not above.size:
        return np.inf, None, scan
    lo, hi = taus[above[0] - 1], taus[above[0]]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if max(radii(models, mid).values()) >= 1.0:
            hi = mid
        else:
            lo = mid
    r = radii(models, hi)
    return float(0.5 * (lo + hi)), float(np.sqrt(max(r, key=r.get))), scan


def _env_class(args):
    return RBCSuppress3DEnv if args.three_d else RBCSuppressEnv


def dns_run(tau, start, args, seed=0):
    """One DNS episode with the LQG at lag ``tau``; returns time, theta_rms and Nu series."""
    kw = dict(Ra=args.Ra, nx=args.nx, nz=args.nz, episode_time=args.episode_time, actuator_lag=tau)
    if start == "modes":
        kw.update(initial_state="modes", init_amplitude=args.amplitude, noise=0.0)
    env = _env_class(args)(**kw)
    lqg = LQGController.from_env(env)
    obs, info = env.reset(seed=seed)
    t, th, nu = [info["time"]], [info["theta_rms"]], [0.5 * (info["nu_lower"] + info["nu_upper"])]
    start_ = True
    ret = 0.0
    while True:
        a, _ = lqg.predict(obs, episode_start=np.array([start_]))
        start_ = False
        obs, r, term, trunc, info = env.step(a)
        ret += r
        t.append(info["time"])
        th.append(info["theta_rms"])
        nu.append(0.5 * (info["nu_lower"] + info["nu_upper"]))
        if term or trunc:
            break
    return dict(time=np.array(t), theta_rms=np.array(th), nu=np.array(nu), ret=ret, diverged=info["diverged"])


def growth_rate(t, y, frac=0.5, linear_max=1e-2, floor=1e-12):
    """Least-squares slope of log y (1/diffusion time) over the last ``frac`` of the samples
    that lie in the linear regime, ``floor < y < linear_max`` (all samples if none do)."""
    t, y = np.asarray(t), np.asarray(y)
    idx = np.flatnonzero((y < linear_max) & (y > floor))
    if idx.size < 4:
        idx = np.arange(len(t))
    idx = idx[int((1 - frac) * idx.size):]
    return float(np.polyfit(t[idx], np.log(np.maximum(y[idx], 1e-300)), 1)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--Ra", type=float, default=1e4, help="Rayleigh number of design and plant (default 1e4)")
    ap.add_argument("--3d", dest="three_d", action="store_true", help="the 3D DNS (RBCSuppress3D-v0)")
    ap.add_argument("--nx", type=int, default=None, help="Fourier points (default 64 in 2D, 16 in 3D)")
    ap.add_argument("--nz", type=int, default=None, help="Chebyshev nodes (default 33 in 2D, 25 in 3D)")
    ap.add_argument("--f", type=float, default=0.25, help="DNS at (1 -+ f) tau* (default 0.25)")
    ap.add_argument("--episode-time", dest="episode_time", type=float, default=1.0)
    ap.add_argument("--amplitude", type=float, default=1e-6,
                    help="theta rms of the small start (default 1e-6: linear over the whole episode)")
    ap.add_argument("--roll-lags", dest="roll_lags", type=float, nargs="*", default=[0.0, 5e-4, 1e-3, 2e-3, 3e-3, 4e-3],
                    help="lags of the extra roll-start episodes (default 0 5e-4 1e-3 2e-3 3e-3 4e-3; none: skip)")
    ap.add_argument("--out", default="results/lag_dns_check")
    args = ap.parse_args(argv)
    args.nx = args.nx or (16 if args.three_d else 64)
    args.nz = args.nz or (25 if args.three_d else 33)
    t0 = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    env = _env_class(args)(Ra=args.Ra, nx=args.nx, nz=args.nz)
    lqg, models = plant_models(env)
    # the lag-free lagged model is the env's own model (a self-check of the augmentation)
    m0, _ = next(iter(models.values()))
    err = max(np.abs(lagged_model(m0, 0.0).A - m0.A).max(), np.abs(lagged_model(m0, 0.0).B - m0.B).max())
    print(f"self-check: tau=0 augmentation reproduces discrete_model to {err:.1e}")
    r0 = radii(models, 0.0)
    print(f"Ra = {args.Ra:g}, Pr = {env.params.Pr:g}, {len(models)} wavenumbers |k| = "
          f"{', '.join(f'{np.sqrt(k):g}' for k in models)}; control_dt = {env.config.control_dt:g}")
    print(f"no lag: max closed-loop spectral radius {max(r0.values()):.5f}")
    tau_star, k_star, scan = lag_margin(models)
    print(f"linear lag margin: tau* = {tau_star:.6g} diffusion times (= {tau_star / env.config.control_dt:.3g} "
          f"control intervals), first unstable |k| = {k_star:g}")
    tau_in, tau_out = (1 - args.f) * tau_star, (1 + args.f) * tau_star
    try:  # the same margin from the public API of issue 13, where it exists
        from flowenvs import robustness as R

        rates = [R.closed_loop_growth_rate(k_star, Ra=args.Ra, Pr=env.params.Pr, design=R.Design(nz=args.nz),
                                           actuator_lag=t) for t in (tau_in, tau_out)]
        print(f"cross-check, flowenvs.robustness.closed_loop_growth_rate at |k| = {k_star:g}: "
              f"{rates[0]:+.4f} (tau_in), {rates[1]:+.4f} (tau_out)")
    except Exception as e:  # noqa: BLE001  (optional: another module's API)
        print(f"cross-check with flowenvs.robustness skipped ({type(e).__name__}: {e})")
    rows = []
    dt_c = env.config.control_dt
    for tau in (tau_in, tau_out):
        r = radii(models, tau)
        kk = max(r, key=r.get)
        rho = r[kk]
        pred = float(np.log(rho) / dt_c)
        band = [f"{np.sqrt(k):g}" for k, v in r.items() if v >= 1.0]
        for start in ("modes", "rolls"):
            ep = dns_run(tau, start, args)
            th = ep["theta_rms"]
            meas = growth_rate(ep["time"], th)
            nu1 = ep["nu"][-1] - 1.0
            if start == "modes":
                ok = bool(th[-1] < th[0] and not ep["diverged"])
            else:
                ok = bool(nu1 < 1e-2 and not ep["diverged"])
            rows.append(dict(tau=tau, start=start, rho=rho, k=float(np.sqrt(kk)), unstable_band=band,
                             predicted_rate=pred, dns_rate=meas, theta_rms_0=float(th[0]), theta_rms_end=float(th[-1]),
                             final_nu_minus_1=float(nu1), ret=float(ep["ret"]), diverged=bool(ep["diverged"]),
                             suppressed=ok))
            print(f"tau = {tau:.5g} ({'inside' if tau < tau_star else 'outside'}), start {start}: linear max rho "
                  f"{rho:.5f} at |k| = {np.sqrt(kk):g} (unstable |k|: {band or 'none'}), predicted rate {pred:+.2f}; "
                  f"DNS rate {meas:+.2f}, theta_rms {th[0]:.3g} -> {th[-1]:.3g}, final Nu-1 {nu1:.3g}, "
                  f"return {ep['ret']:.4g} -> {'SUPPRESSED' if ok else 'NOT suppressed'}")
    # the env's task (finite-amplitude rolls, saturating actuator): which lags still suppress
    roll_rows = []
    for tau in tqdm(args.roll_lags, desc="rolls vs lag", leave=False):
        ep = dns_run(tau, "rolls", args)
        nu1 = float(ep["nu"][-1] - 1.0)
        below = np.flatnonzero(ep["nu"] - 1.0 < 1e-2)
        t_sup = float(ep["time"][below[0]]) if below.size else float("inf")
        roll_rows.append(dict(tau=float(tau), final_nu_minus_1=nu1, time_to_nu_1e_2=t_sup, ret=float(ep["ret"])))
    if roll_rows:
        print(f"from the rolls (episode {args.episode_time:g}): " + "; ".join(
            f"tau {r['tau']:g}: Nu-1 {r['final_nu_minus_1']:.3g}, t(Nu-1<1e-2) {r['time_to_nu_1e_2']:.3g}, "
            f"return {r['ret']:.4g}" for r in roll_rows))
    wall = time.perf_counter() - t0
    rec = dict(dim=3 if args.three_d else 2, Ra=args.Ra, Pr=env.params.Pr, nx=args.nx, nz=args.nz,
               control_dt=dt_c, tau_star=tau_star, rolls_vs_lag=roll_rows,
               k_star=k_star, f=args.f, runs=rows, scan=scan, wall_s=round(wall, 1))
    (out / "lag_dns_check.json").write_text(json.dumps(rec, indent=1, default=float))
    _plot(scan, tau_star, out)
    print(f"wrote {out / 'lag_dns_check.json'}, {out / 'lag_scan.png'}  ({wall:.1f} s)")


def _plot(scan, tau_star, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([s[0] for s in scan])[1:]
    r = np.array([s[1] for s in scan])[1:]
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    ax.semilogx(t, r, "k.-")
    ax.axhline(1.0, color="r", lw=0.8)
    ax.axvline(tau_star, color="C0", ls="--", lw=0.8, label=f"tau* = {tau_star:.4g}")
    ax.set_xlabel(r"actuator lag $\tau_d$  [d²/κ]")
    ax.set_ylabel("max over k of closed-loop spectral radius")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "lag_scan.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
