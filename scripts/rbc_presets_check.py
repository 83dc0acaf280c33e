"""Stress check of the convection presets (docs/convection-presets.md, issue 10).

For each preset row, at the row's largest Ra (or ``--ra``): the default start (rolls, or
the developed state: a spin-up from the conduction state through the first plume burst,
zero control; cached like the env's), then one episode each of the ``--kinds`` of action:

* ``zero``: no control;
* ``random``: full-amplitude random actions, uniform on [-1, 1] per actuator and env step
  (``numpy.random.default_rng(0)``);
* ``square``: the constant square wave, +1 on half the actuators (in x), -1 on the other
  half (the harshest bang-bang input of the 2D table; called "constant" before);
* ``signs``: a constant full-amplitude pattern, +-1 per actuator with a seeded random sign
  (``default_rng(1)``), held all episode: saturated and sharp-edged (the wall temperature
  jumps between the bounds from point to point);
* ``lqg``: the LQG designed at the plant's Ra (``LQGController.from_env``), its demand
  clipped pointwise into the box (saturated at the start).

Every episode starts from ``env.reset(seed=0)``.  Prints pass/fail, the env step at which
an episode ended early and why (the env's divergence criteria: non-finite state, theta rms
above ``max_theta_rms``, CFL > 1, a sensor reading beyond the observation bound), the
largest CFL and the CFL of the step before, the time-mean Nu of the start and the tails.

Usage::

    python scripts/rbc_presets_check.py [--rows 0,1,2,3] [--dim 2] [--steps 300] [--ra RA]
        [--kinds zero,random,square] [--nx N --nz N --dt DT --ci N] [--pr PR] [--log results/rbc_presets_check.md]

The default kinds are ``zero,random,square`` in 2D and all five in 3D.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import flowenvs  # noqa: E402,F401
from flowenvs.physics.rbc import PRESETS_2D, PRESETS_3D  # noqa: E402

KINDS = ("zero", "random", "square", "signs", "lqg")


def _why(env, info, obs_clean) -> str:
    """Which divergence criterion of the env ended the episode."""
    cfg = env.unwrapped.config
    p = env.unwrapped.plant
    if not bool(p.is_finite()[0]):
        return "non-finite"
    if not info["theta_rms"] <= cfg.max_theta_rms:
        return f"theta rms {info['theta_rms']:.3g} > {cfg.max_theta_rms:g}"
    if not info["cfl"] <= 1.0:
        return f"CFL {info['cfl']:.3g} > 1"
    return f"sensor |theta| {np.abs(obs_clean).max():.3g} > bound {cfg.observation_bound:g}"


def run_row(env_id, Ra, steps, kw, kinds, out):
    t0 = time.process_time()
    env = gym.make(env_id, Ra=Ra, **kw)
    task = env.unwrapped._task
    cfg = env.unwrapped.config
    d = task.developed
    head = (f"Ra={Ra:g} Pr={cfg.Pr:g} grid={cfg.grid_text()} dt={cfg.dt:g} ci={cfg.control_interval} "
            f"start={cfg.initial_state} Nu0={env.unwrapped.initial_nusselt:.3f}")
    if d is not None:
        head += f" (+-{d.nusselt_std:.3f} over the last third of {d.t_spin:.3g}) tails={d.tails}"
    out(head + f" setup_cpu={time.process_time() - t0:.0f}s")
    shape = env.action_space.shape
    n = shape[-1]
    square = np.where(np.arange(n) < n // 2, 1.0, -1.0)
    square = np.broadcast_to(square, shape).astype(np.float32)
    signs = np.where(np.random.default_rng(1).random(shape) < 0.5, -1.0, 1.0).astype(np.float32)
    results = {}
    for kind in kinds:
        ctrl = None
        if kind == "lqg":
            from flowenvs.controllers import LQGController

            t0 = time.process_time()
            ctrl = LQGController.from_env(env)
            out(f"   (LQG design cpu={time.process_time() - t0:.0f}s)")
        obs, _ = env.reset(seed=0)
        rng = np.random.default_rng(0)
        cmax, cprev, nus, ok, why = 0.0, 0.0, [], True, ""
        t0 = time.process_time()
        for i in range(min(steps, cfg.n_steps)):
            if kind == "zero":
                a = np.zeros(shape, np.float32)
            elif kind == "random":
                a = rng.uniform(-1, 1, shape).astype(np.float32)
            elif kind == "square":
                a = square
            elif kind == "signs":
                a = signs
            else:
                a, _ = ctrl.predict(obs, episode_start=(i == 0))
            obs, _, term, trunc, info = env.step(a)
            if term:
                ok = False
                why = _why(env, info, task._read())
                break
            cprev = info["cfl"]
            cmax = max(cmax, info["cfl"])
            nus.append(0.5 * (info["nu_lower"] + info["nu_upper"]))
        nu_txt = f"Nu_mean={np.mean(nus):.3f} Nu_end={nus[-1]:.3f}" if nus else ""
        end = "" if ok else f" ended at env step {i + 1} ({why}; CFL of the step before {cprev:.3f})"
        out(f"   {kind:8s} ok={ok} steps={i + 1} maxCFL={cmax:.3f} {nu_txt} cpu={time.process_time() - t0:.0f}s{end}")
        results[kind] = dict(ok=ok, steps=i + 1, max_cfl=cmax, cfl_before=cprev, why=why)
    env.close()
    return results


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", default="0,1,2,3")
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3))
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--ra", type=float, default=None, help="one Ra instead of each row's largest")
    ap.add_argument("--kinds", default=None, help=f"comma-separated subset of {','.join(KINDS)}")
    ap.add_argument("--nx", type=int, default=None)
    ap.add_argument("--nz", type=int, default=None)
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--ci", type=int, default=None, help="control interval (solver steps per env step)")
    ap.add_argument("--pr", type=float, default=None, help="Prandtl number (default: the env's, 7)")
    ap.add_argument("--log", default=None)
    a = ap.parse_args(argv)
    table = PRESETS_2D if a.dim == 2 else PRESETS_3D
    env_id = "RBCSuppress-v0" if a.dim == 2 else "RBCSuppress3D-v0"
    kw = {k: v for k, v in (("nx", a.nx), ("nz", a.nz), ("dt", a.dt), ("control_interval", a.ci), ("Pr", a.pr))
          if v is not None}
    kinds = tuple(a.kinds.split(",")) if a.kinds else (("zero", "random", "square") if a.dim == 2 else KINDS)
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        ap.error(f"unknown kinds {bad}; choose from {KINDS}")
    fh = open(a.log, "a") if a.log else None

    def out(s):
        print(s, flush=True)
        if fh:
            fh.write(s + "\n")
            fh.flush()

    rows = [table[int(r)] for r in a.rows.split(",")]
    for row in rows:
        run_row(env_id, a.ra if a.ra else row.Ra_max, a.steps, kw, kinds, out)


if __name__ == "__main__":
    main()
