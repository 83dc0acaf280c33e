"""The controlled-onset map of convection (issue 10, section 2): how far each controller
holds (or brings back) the conduction state, in one code, with one actuator.

For each Ra (2D ``RBCSuppress-v0``, or with ``--3d`` the 3D ``RBCSuppress3D-v0``; the
env's preset grid, step and start at that Ra unless ``--grid`` / ``--dt`` fix them for all
Ra) and each controller:

* ``zero``: no control;
* ``P best``: proportional feedback ``theta_c = -K theta(z = 0.5)``, the gain ``K`` of
  ``--gains`` that holds conduction, else with the smallest final Nu - 1, at that Ra;
* ``LQG full``: :class:`~flowenvs.controllers.LQGController` designed at that Ra on the
  env's own discrete model (package default weights);
* ``LQG full, scaled``: the same design with ``saturation="scale"`` (a demand beyond the
  actuator bound scales the whole wall pattern instead of clipping it pointwise);
* ``LQG reduced``: the same with a coarser wall-normal design model (``model_nz``,
  ``--reduced-nz``, default 17);
* ``local law, linear design``: the static local law of the shipped learners' class,
  ``theta_c(x) = -(K1 theta(x, 0.2) + K2 theta(x, 0.5) + K3 theta(x, 0.8))``, with the gains
  that minimise its largest closed-loop growth rate on the DNS's discrete linear model at
  that Ra (:meth:`~flowenvs.controllers.ProportionalController.local_design`; the gains and
  that rate are in the note column; ``--no-local-design`` skips it; a learner whose policy is a
  static local law, one gain per plane, gets its gains and rate there too);
* shipped learners (``--learners``): the models under ``src/flowenvs/models/<env id>``
  run as they are (2D: trained at Ra 1e4 on 64 x 33; 3D: one shared local policy trained
  at Ra 1e4 on 16 x 16 x 25, which runs on any actuator grid; at other Ra and grids they
  run out of their training distribution; those trained with other sensor planes than the
  map's are left out with a note: ``--sensor-heights`` runs them);
* other trained models (``--model PATH``, repeatable: ``baselines/train.py`` folders, for
  example learners trained at another Ra with ``--kw Ra=1.5e4``), labelled with the Ra of
  their training.

Reported per (Ra, controller): the final Nu - 1 (end of the episode), the time mean of
Nu - 1 over the episode, whether the episode diverged, the late growth rate (of Nu - 1 over
the last quarter of the episode, :func:`late_growth`), "held" (:func:`holds`: final Nu - 1 <
1e-3, not diverged, and not growing by more than a factor e per episode length at the end, so
that slow growth from a small start is not called held), the Nu reduction in percent against
the start, ``100 (1 - <Nu-1> / (Nu_0 - 1))``, the fraction of env steps whose action is at the bound |a| = 1 somewhere
("sat", over the whole episode and its last fifth) and the wall time of the episode.
Per Ra, the linear picture of the box (``--no-linear`` skips it): the growing
wavevectors of the conduction state (``linear.rbc_stability.growth_rate``), how many of
them the LQG does not control (not resolved by its actuator and sensor grids), and the
largest closed-loop growth rate over the box's wavevectors of each proportional gain
(``feedback_system``).  The last lines per controller: the largest Ra it holds.

Units: docs/units.md.  Starts: the env's default start at each Ra (steady rolls up to
Ra 3e4, the developed state from the cached spin-up above; docs/convection-presets.md),
or with ``--start modes --init-amplitude A`` the conduction state plus the growing
eigenmodes at rms theta ``A`` (whether a controller *holds* conduction against small
perturbations, as a linear design should, rather than bringing it back from convection).

Usage::

    python scripts/rbc_onset_map.py [--3d] [--quick] [--ra 1e4,2e4,...] [--grid 64x33 --dt 1e-4]
        [--episode-time T] [--gains 0.5,1,2,4] [--learners] [--model PATH ...] [--only TEXT ...]
        [--n-act N] [--sensor-heights Z1,Z2,...] [--out results/rbc/onset_map]
    python scripts/rbc_onset_map.py --from-json OUT/onset_map.json --out OUT   # tables, figure again

``--quick``: 2D: Ra 1e4, 2e4, 3e4 on 64 x 33 with dt 5e-5 and control interval 20
(1e-3 per env step), episodes of 0.3 diffusion times, gains 1, 2, 4, no learners (a few
minutes on one core); 3D: Ra 1e4, 1.5e4 on their preset 16 x 16 x 25, episodes of 0.2,
gains 2, 4, 8 (about 1.5 minutes).  Default Ra: 2D 1e4 ... 1e5 (seven values), 3D 1e4,
1.5e4, 2e4, 3e4 (an episode of 300 env steps costs about 6 s on 16 x 16 x 25 up to
1.5e4 and 60-80 s on 32 x 32 x 33 at 2e4-3e4; 1e5 on 48 x 48 x 49 about 15 min per
episode plus a spin-up of similar length).  Writes ``onset_map.md``, ``onset_map.json``
and ``onset_map.png`` under ``--out`` (default ``results/rbc/onset_map``, 3D
``results/rbc/onset_map_3d``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import flowenvs  # noqa: E402,F401
from flowenvs.agents import parse_heights  # noqa: E402
from flowenvs.benchmark_episodes import sensors_match, trained_sensor_heights  # noqa: E402

HELD = 1e-3  # final Nu - 1 below it (and not growing, not diverged): conduction held
FLOOR = 1e-10  # final Nu - 1 below it: conduction to round-off, no growth rate fitted
SAT = 1.0 - 1e-6  # |a| at or above this: the action is at its bound
ENVS = ("RBCSuppress-v0", "RBCSuppress3D-v0")
DEFAULT_RA = {"RBCSuppress-v0": "1e4,1.5e4,2e4,3e4,5e4,7e4,1e5", "RBCSuppress3D-v0": "1e4,1.5e4,2e4,3e4"}
DEFAULT_OUT = {"RBCSuppress-v0": "results/rbc/onset_map", "RBCSuppress3D-v0": "results/rbc/onset_map_3d"}


def _bar(total, desc, leave=False):
    try:
        from tqdm.auto import tqdm

        return tqdm(total=total, desc=desc, leave=leave, mininterval=2.0, dynamic_ncols=True)
    except ImportError:  # tqdm missing: no bar
        class _No:
            def update(self, n=1):
                pass

            def close(self):
                pass

        return _No()


def episode(env, agent, seed=0, desc=None):
    """One episode; returns dict(final, mean (of Nu - 1), diverged, nu0, steps, growth_late
    (:func:`late_growth`, 1 / diffusion time), episode_time, cfl_max,
    theta_rms_end (at the last step: a divergence is CFL > 1 or theta rms > max_theta_rms),
    sat (fraction of steps with the action at its bound somewhere), sat_late (the same over
    the last fifth), wall_s)."""
    t0 = time.perf_counter()
    obs, info = env.reset(seed=seed)
    if agent is not None and hasattr(agent, "reset"):
        agent.reset()
    nu0 = env.unwrapped.initial_nusselt
    start, nus, sats, cfl, diverged, n = True, [], [], 0.0, False, 0
    bar = _bar(getattr(env.unwrapped.config, "n_steps", None), desc) if desc else None
    while True:
        if agent is None:
            a = np.zeros(env.action_space.shape, dtype=np.float32)
        else:
            a, _ = agent.predict(obs, episode_start=np.array([start]), deterministic=True)
            a = np.asarray(a, dtype=np.float32).reshape(env.action_space.shape)
        start = False
        sats.append(bool(np.abs(a).max() >= SAT))
        obs, r, term, trunc, info = env.step(a)
        n += 1
        if bar is not None:
            bar.update()
        nus.append(0.5 * (info["nu_lower"] + info["nu_upper"]) - 1.0)
        cfl = max(cfl, float(info.get("cfl", 0.0)))
        if term:
            diverged = bool(info.get("diverged", True))
            break
        if trunc:
            break
    if bar is not None:
        bar.close()
    late = sats[-max(1, len(sats) // 5):]
    cfg = env.unwrapped.config
    dt_env = cfg.dt * cfg.control_interval
    return dict(final=float(nus[-1]), mean=float(np.mean(nus)), diverged=diverged, nu0=float(nu0), steps=n,
                growth_late=late_growth(nus, dt_env), episode_time=float(cfg.episode_time),
                cfl_max=cfl, theta_rms_end=float(info.get("theta_rms", np.nan)), sat=float(np.mean(sats)), sat_late=float(np.mean(late)), wall_s=time.perf_counter() - t0)


def late_growth(nu1, dt_env: float) -> float:
    """The exponential growth rate (1 / diffusion time) of ``nu1`` (Nu - 1 per env step, env
    steps ``dt_env`` apart) over the last quarter of the series: the least-squares slope of
    log(Nu - 1) on time over the points of that quarter above :data:`FLOOR`; nan where the
    series ends at or below FLOOR or fewer than 3 of those points are above it."""
    nu1 = np.asarray(nu1, dtype=float)
    if nu1.size < 3 or not nu1[-1] > FLOOR:
        return float("nan")
    i = np.arange(nu1.size - max(3, nu1.size // 4), nu1.size)
    i = i[nu1[i] > FLOOR]
    if i.size < 3:
        return float("nan")
    return float(np.polyfit(i * dt_env, np.log(nu1[i]), 1)[0])


def holds(final: float, growth: float, episode_time: float, diverged: bool) -> bool:
    """The map's test of a held conduction state: the episode did not diverge, its final Nu - 1
    is below :data:`HELD`, and Nu - 1 is not growing at the end: final Nu - 1 at or below
    :data:`FLOOR`, or a late growth rate (:func:`late_growth`) of at most one e-fold per
    episode length (``growth * episode_time <= 1``)."""
    growing = final > FLOOR and np.isfinite(growth) and growth * episode_time > 1.0
    return bool(final < HELD and not diverged and not growing)


def summarise(res):
    res["held"] = holds(res["final"], res["growth_late"], res["episode_time"], res["diverged"])
    res["growing"] = bool(res["final"] < HELD and not res["diverged"] and not res["held"])  # below 1e-3, growing
    d0 = res["nu0"] - 1.0
    res["reduction_pct"] = float(100.0 * (1.0 - res["mean"] / d0)) if d0 > 1e-9 else float("nan")
    return res


def linear_picture(env, lqg, gains, nz=33):
    """The box's linear stability at the env's Ra: the growing wavevectors of the conduction
    state (half-plane Fourier modes of the LQG's grid), those the LQG ``lqg`` does not
    control, and per proportional gain the largest closed-loop growth rate over the box's
    wavevectors (sensor at z = 0.5); growth rates in 1 / diffusion time."""
    from flowenvs.linear.rbc_stability import _leading, feedback_system, growth_rate

    p = env.unwrapped.params
    f = lqg.fourier
    k = np.sqrt(f.K2.reshape(-1))
    active = f.active.reshape(-1) & (k > 0)
    shells = np.unique(np.round(k[active], 9))
    nz = max(nz, p.nz)
    sig0 = {s: growth_rate(p.Ra, p.Pr, s, nz=nz).real for s in shells}
    grow = np.array([active[i] and sig0[round(k[i], 9)] > 0 for i in range(k.size)])
    out = dict(n_growing=int(grow.sum()), sigma_max=float(max(sig0.values())),
               uncontrolled=int((grow & ~np.isin(np.arange(k.size), lqg.modes)).sum()))
    ks = shells[[sig0[s] > 0 for s in shells]]
    out["k_growing"] = [float(ks.min()), float(ks.max())] if ks.size else []
    for g in gains:
        sp = [_leading(feedback_system(p.Ra, p.Pr, s, K=g, z_s=0.5, nz=nz).eigenvalues(0)).real for s in shells]
        out[f"sigma_P{g:g}"] = float(max(sp))
        out[f"k_P{g:g}"] = float(shells[int(np.argmax(sp))])
    return out


def check_models(args):
    """Load every trained model of the map once on its env at the first Ra, before any episode,
    so that one that cannot run there (another count of sensor planes or actuator points:
    ``SB3Agent.load`` names the shapes) stops the map at once rather than after the rows
    before it."""
    import warnings

    if not (args.learners or args.model):
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make(args.env, Ra=float(args.ra.split(",")[0]), **env_kwargs(args))
    for name, make in controllers(env, args):
        if name.startswith("learner "):
            make()


def controllers(env, args):
    from flowenvs.controllers import LQGController, ProportionalController

    out = [("zero", lambda: None)]
    out.append(("P best", [(f"P K={g:g}", (lambda g=g: ProportionalController.from_env(env, gain=g))) for g in args.gains]))
    out.append(("LQG full", lambda: LQGController.from_env(env)))
    out.append(("LQG full, scaled", lambda: LQGController.from_env(env, saturation="scale")))
    if not args.no_local_design:
        out.append(("local law, linear design", lambda: ProportionalController.local_design(env)))
    nz = env.unwrapped.config.nz
    if args.reduced_nz < nz:
        out.append((f"LQG reduced (nz={args.reduced_nz})", lambda: LQGController.from_env(env, model_nz=args.reduced_nz)))
    if args.learners or args.model:
        from flowenvs.controllers.sb3_agent import SB3Agent
    if args.learners:
        root = Path(__file__).resolve().parents[1] / "src" / "flowenvs" / "models" / args.env
        for d in sorted(root.glob("*/model.zip")):
            if not sensors_match(d.parent, env):  # other sensor planes (--sensor-heights) or points (--n-act)
                print(f"learner {d.parent.name} left out: trained with sensor planes {trained_sensor_heights(d.parent)} "
                      "or other actuator and sensor points (give them with --sensor-heights, --n-act)", file=sys.stderr)
                continue
            out.append((f"learner {d.parent.name}", (lambda d=d: SB3Agent.load(d.parent, env=env))))
    for path in args.model:
        out.append((model_label(path), (lambda path=path: SB3Agent.load(path, env=env))))
    if args.only:
        out = [(name, make) for name, make in out if any(o.lower() in name.lower() for o in args.only)]
    return out


def learned_law(env, agent) -> dict:
    """A shared local linear learner's law as the designed law's row shows it: its gains
    (``SharedPolicyAgent.local_gains``) and their largest closed-loop growth rate on the DNS's
    discrete linear model of this env (its grid, step and Ra); empty for other policies."""
    from flowenvs.controllers import ProportionalController
    from flowenvs.controllers.proportional import gains_text

    if not hasattr(agent, "local_gains"):
        return {}
    try:
        K = agent.local_gains(env)
    except ValueError as e:  # a history, or the action at its bound about zero readings
        return dict(detail=str(e).removeprefix("local_gains: "))
    sigma = float(ProportionalController.law_growth(env, K)[1].max())
    K = np.asarray(K, dtype=float)
    return dict(gains=K.tolist(), sigma_linear=sigma,
                detail=f"K = {gains_text(K, 1)}{' (per plane: left, own, right point)' if K.ndim == 2 else ''}, "
                       f"linear sigma_max {sigma:.1f}")


def model_label(path) -> str:
    """``learner <folder> (trained at Ra R)`` for a model folder of ``baselines/train.py`` (the Ra
    from its ``config.yaml``, when there)."""
    d = Path(path)
    d = d.parent if d.suffix == ".zip" else d
    try:
        import yaml

        Ra = (yaml.safe_load((d / "config.yaml").read_text()) or {}).get("env_config", {}).get("Ra")
    except (ImportError, OSError, AttributeError):
        Ra = None
    return f"learner {d.name}" + (f" (trained at Ra {float(Ra):g})" if Ra is not None else "")


def parse(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0].replace("\n", " "),
        epilog="Example (3D, both starts): python scripts/rbc_onset_map.py --3d --learners --gains 2,4,8; "
        "python scripts/rbc_onset_map.py --3d --learners --gains 2,4,8 --start modes --init-amplitude 1e-4",
    )
    ap.add_argument("--env", default="RBCSuppress-v0", choices=ENVS, help="the convection env (default 2D)")
    ap.add_argument("--3d", dest="three_d", action="store_true", help="shorthand for --env RBCSuppress3D-v0")
    ap.add_argument("--quick", action="store_true", help="a short smoke map (see the module docstring)")
    ap.add_argument("--ra", default=None, help="comma-separated Ra (default 2D: 1e4,...,1e5; 3D: 1e4,1.5e4,2e4,3e4)")
    ap.add_argument("--grid", default=None, help="NXxNZ (2D) or NXxNYxNZ (3D) for every Ra (default: each Ra's preset)")
    ap.add_argument("--dt", type=float, default=None, help="solver step for every Ra (default: the preset's)")
    ap.add_argument("--control-interval", type=int, default=None, help="solver steps per env step (default: preset)")
    ap.add_argument("--episode-time", type=float, default=None, help="episode length, diffusion times (default: 300 env steps)")
    ap.add_argument("--gains", default="0.5,1,2,4,8", help="proportional gains tried; the best per Ra is reported")
    ap.add_argument("--reduced-nz", type=int, default=17, help="wall-normal nodes of the reduced LQG design model")
    ap.add_argument("--no-local-design", action="store_true",
                    help="skip the static local law designed on the linear model (ProportionalController.local_design)")
    ap.add_argument("--learners", action="store_true", help="also run the shipped models of the env")
    ap.add_argument("--model", action="append", default=[], metavar="PATH",
                    help="also run this trained model (a baselines/train.py folder; repeatable)")
    ap.add_argument("--only", action="append", default=[], metavar="TEXT",
                    help="run only the controllers whose name contains TEXT (case-insensitive; repeatable), "
                         "e.g. --only 'local law' --only ars")
    ap.add_argument("--no-linear", action="store_true", help="skip the linear stability picture per Ra")
    ap.add_argument("--n-act", type=int, default=None,
                    help="actuator and sensor points per direction (default: the env's, 32 in 2D)")
    ap.add_argument("--sensor-heights", type=parse_heights, default=None, metavar="Z1,Z2,...",
                    help="the sensor planes' heights (default: the env's 0.2,0.5,0.8)")
    ap.add_argument("--seed", type=int, default=0, help="reset seed of every episode")
    ap.add_argument("--start", default=None, choices=["rolls", "developed", "modes"],
                    help="initial state for every Ra (default each Ra's env default)")
    ap.add_argument("--init-amplitude", type=float, default=None, help="with --start modes: rms theta of the start")
    ap.add_argument("--from-json", default=None, metavar="JSON",
                    help="rewrite the tables and the figure from an onset_map.json (no runs)")
    ap.add_argument("--out", default=None, help="output folder (default results/rbc/onset_map, 3D .../onset_map_3d)")
    a = ap.parse_args(argv)
    if a.three_d:
        a.env = "RBCSuppress3D-v0"
    if a.quick and a.env == "RBCSuppress3D-v0":
        a.ra = a.ra or "1e4,1.5e4"
        a.episode_time = a.episode_time or 0.2
        a.gains = "2,4,8"
    elif a.quick:
        a.ra = a.ra or "1e4,2e4,3e4"
        a.grid = a.grid or "64x33"
        a.dt = a.dt or 5e-5
        a.control_interval = a.control_interval or 20
        a.episode_time = a.episode_time or 0.3
        a.gains = "1,2,4"
    if a.n_act is not None and a.n_act < 2:
        ap.error(f"--n-act must be at least 2, got {a.n_act}")
    a.ra = a.ra or DEFAULT_RA[a.env]
    a.out = a.out or DEFAULT_OUT[a.env]
    a.gains = [float(g) for g in a.gains.split(",")]
    return a


def env_kwargs(a):
    kw = {}
    if a.grid:
        n = [int(v) for v in a.grid.lower().split("x")]
        keys = ("nx", "nz") if a.env == "RBCSuppress-v0" else ("nx", "ny", "nz")
        if len(n) != len(keys):
            raise SystemExit(f"--grid for {a.env} is {'x'.join(k.upper() for k in keys)}, got {a.grid!r}")
        kw.update(zip(keys, n))
    for k, v in (("dt", a.dt), ("control_interval", a.control_interval), ("episode_time", a.episode_time),
                 ("initial_state", a.start), ("init_amplitude", a.init_amplitude), ("n_act", a.n_act),
                 ("n_obs", a.n_act), ("sensor_heights", a.sensor_heights)):
        if v is not None:
            kw[k] = v
    return kw


def run_ra(Ra, a, kw, results, lin):
    import warnings

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a fixed coarse --grid warns at high Ra; reported in the table
        env = gym.make(a.env, Ra=Ra, **kw)
    cfg = env.unwrapped.config
    print(f"Ra={Ra:g}: grid {cfg.grid_text()} dt={cfg.dt:g} ci={cfg.control_interval} "
          f"episode {cfg.episode_time:g} ({cfg.n_steps} steps) start={cfg.initial_state} "
          f"(made in {time.perf_counter() - t0:.0f} s)", flush=True)
    lqg = None
    for name, make in controllers(env, a):
        if isinstance(make, list):  # the best of a family
            best, wall = None, 0.0
            for sub, mk in make:
                r = summarise(episode(env, mk(), a.seed, desc=f"Ra {Ra:g} {sub}"))
                wall += r["wall_s"]
                print(f"    {sub:28s} final {r['final']:.3e} mean {r['mean']:.3e} div={r['diverged']} "
                      f"sat {r['sat']:.2f} ({r['wall_s']:.0f} s)", flush=True)
                key = (r["diverged"], not r["held"], r["final"])  # held first, then the smallest final
                if best is None or key < best[0]:
                    best = (key, sub, r)
            _, sub, r = best
            r.update(detail=sub, wall_family_s=wall)
        else:
            td = time.perf_counter()
            try:
                agent = make()
            except Exception as e:  # a learner whose spaces differ, a design that fails
                print(f"    {name}: skipped ({e})", flush=True)
                continue
            design_s = time.perf_counter() - td
            if name == "LQG full":
                lqg = agent
            r = summarise(episode(env, agent, a.seed, desc=f"Ra {Ra:g} {name}"))
            r["build_s"] = design_s
            if hasattr(agent, "sigma_plant"):  # the designed local law: its gains and linear growth rate
                r.update(gains=[float(g) for g in agent.gains], sigma_linear=agent.sigma_plant,
                         detail="K = (" + ", ".join(f"{g:.1f}" for g in agent.gains) + f"), linear sigma_max {agent.sigma_plant:.1f}")
            elif name.startswith("learner "):
                r.update(learned_law(env, agent))
        r.update(Ra=Ra, controller=name, grid=cfg.grid_text(), dt=cfg.dt, control_interval=cfg.control_interval,
                 episode_time=cfg.episode_time, start=cfg.initial_state)
        results.append(r)
        print(f"  {name:28s} final Nu-1 {r['final']:.3e}  mean {r['mean']:.3e}  growth {r['growth_late']:.2f}  held={r['held']}  "
              f"div={r['diverged']}  reduction {r['reduction_pct']:.1f}%  sat {r['sat']:.2f}/{r['sat_late']:.2f}  "
              f"{r['wall_s']:.0f} s (+{r.get('build_s', 0):.0f} s build)  {r.get('detail', '')}", flush=True)
    if lqg is not None and not a.no_linear:
        lin[f"{Ra:g}"] = li = linear_picture(env, lqg, a.gains)
        print(f"  linear: {li}", flush=True)
    env.close()
    print(f"  (Ra {Ra:g}: {time.perf_counter() - t0:.0f} s wall)", flush=True)


def reduction_vs_zero(results):
    """Add ``vs_zero_pct``, ``100 (1 - <Nu-1> / <Nu-1>_zero)`` against the zero-control episode
    of the same Ra (the Nu reduction of a start near conduction, where Nu_0 - 1 is ~0)."""
    zero = {r["Ra"]: r["mean"] for r in results if r["controller"] == "zero"}
    for r in results:
        z = zero.get(r["Ra"])
        r["vs_zero_pct"] = float(100.0 * (1.0 - r["mean"] / z)) if z and z > 1e-9 else float("nan")


def why(r):
    """Where and why an episode diverged (the note of the long table)."""
    if not r["diverged"]:
        return ""
    s = f" diverged at env step {r['steps']}"
    if "cfl_max" in r:
        s += f" (CFL max {r['cfl_max']:.2f}, theta rms {r['theta_rms_end']:.2f})"
    return s


def fmt(r):
    """One cell of the per-start table: final / mean Nu - 1, bold where held, the reduction
    where not (against the start, or against zero control where the start is conduction)."""
    s = f"{r['final']:.1e} / {r['mean']:.1e}"
    if r["held"]:
        return f"**{s}**"
    red = r["reduction_pct"] if np.isfinite(r["reduction_pct"]) else r.get("vs_zero_pct", float("nan"))
    if r.get("growing"):
        return s + f" (growing, {r['growth_late']:.1f} / diffusion time)"
    if r["diverged"]:
        return s + " (diverged)"
    return s + (f" ({red:.0f}%)" if np.isfinite(red) else " (not held)")  # no zero-control run to compare with


def tables(results, lin, a):
    reduction_vs_zero(results)
    names = list(dict.fromkeys(r["controller"] for r in results))
    ras = list(dict.fromkeys(r["Ra"] for r in results))
    cell = {(r["controller"], r["Ra"]): r for r in results}
    setup = "" if a.n_act is None else f", {a.n_act} actuator and sensor points"
    if a.sensor_heights is not None:
        setup += ", sensor planes " + ", ".join(f"{z:g}" for z in a.sensor_heights)
    lines = [f"{a.env}{setup}, start {results[0]['start'] if results else '-'}: final / time-mean Nu - 1 "
             "(bold: held, below 1e-3 and not growing at the end; else the Nu reduction %, against the start, "
             "or against zero control where the start is conduction, or the late growth rate where it grows)", "",
             "| controller | " + " | ".join(f"{R:g}" for R in ras) + " | largest Ra held |",
             "|---|" + "---|" * (len(ras) + 1)]
    for n in names:
        held = [R for R in ras if (n, R) in cell and cell[(n, R)]["held"]]
        row = " | ".join(fmt(cell[(n, R)]) if (n, R) in cell else "-" for R in ras)
        lines.append(f"| {n} | {row} | {max(held):g} |" if held else f"| {n} | {row} | none |")
    lines += ["", "| Ra | controller | final Nu-1 | mean Nu-1 | late growth | held | diverged | Nu reduction % "
              "| vs zero % | sat (all / last 5th) | wall s | note |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        wall = f"{r['wall_s']:.0f}" + (f" (+{r['build_s']:.0f} build)" if r.get("build_s", 0) >= 1 else "")
        if "wall_family_s" in r:
            wall += f" ({r['wall_family_s']:.0f} all gains)"
        lines.append(f"| {r['Ra']:g} | {r['controller']} | {r['final']:.2e} | {r['mean']:.2e} | "
                     f"{r.get('growth_late', float('nan')):.2f} | {r['held']} | "
                     f"{r['diverged']} | {r['reduction_pct']:.1f} | {r['vs_zero_pct']:.1f} | {r['sat']:.2f} / {r['sat_late']:.2f} | {wall} | "
                     f"{r.get('detail', '')}{why(r)} |")
    if lin:
        gs = [f"{g:g}" for g in a.gains]
        lines += ["", "Linear picture (growth rates per diffusion time; half-plane modes of the box):", "",
                  "| Ra | growing modes | growing k | sigma_max | not controlled by the LQG | "
                  + " | ".join(f"P K={g}: max sigma (k)" for g in gs) + " |", "|---|---|---|---|---|" + "---|" * len(gs)]
        for R, li in lin.items():
            kg = "-".join(f"{v:.2f}" for v in li["k_growing"]) or "-"
            lines.append(f"| {R} | {li['n_growing']} | {kg} | {li['sigma_max']:.1f} | {li['uncontrolled']} | "
                         + " | ".join(f"{li['sigma_P' + g]:.1f} ({li['k_P' + g]:.2f})" for g in gs) + " |")
    return names, lines


def figure(results, names, a, out):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axs = plt.subplots(1, 2, figsize=(10, 4))
        for n in names:
            rr = [r for r in results if r["controller"] == n]
            x = [r["Ra"] for r in rr]
            for ax, k in zip(axs, ("final", "mean")):
                ax.loglog(x, [max(r[k], 1e-8) for r in rr], "o-", label=n)
        start = results[0]["start"] if results else ""
        for ax, t in zip(axs, ("final Nu - 1", "time-mean Nu - 1")):
            ax.axhline(HELD, color="k", lw=0.5, ls="--")
            ax.set_xlabel("Ra")
            ax.set_title(f"{a.env} ({start}): {t}", fontsize=9)
        axs[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "onset_map.png", dpi=120)
    except Exception as e:  # noqa: BLE001
        print(f"(no figure: {e})")


def main(argv=None):
    a = parse(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if a.from_json:
        old = json.loads(Path(a.from_json).read_text())
        results, lin = old["results"], old.get("linear", {})
        for k in ("env", "gains", "n_act", "sensor_heights"):
            setattr(a, k, old["args"].get(k))
        wall = sum(r.get("wall_family_s", r["wall_s"]) + r.get("build_s", 0.0) for r in results)
        total = f"Episodes and designs {wall:.0f} s wall (from {a.from_json})."
    else:
        results, lin = [], {}
        check_models(a)
        for Ra in (float(r) for r in a.ra.split(",")):
            run_ra(Ra, a, env_kwargs(a), results, lin)
        total = f"Total wall time {time.perf_counter() - t0:.0f} s."
    names, lines = tables(results, lin, a)
    lines += ["", total]
    (out / "onset_map.md").write_text("\n".join(lines) + "\n")
    (out / "onset_map.json").write_text(json.dumps(dict(args={k: v for k, v in vars(a).items()}, results=results,
                                                        linear=lin), indent=1))
    print("\n" + "\n".join(lines))
    figure(results, names, a, out)
    print(f"wrote {out}/onset_map.md, .json, .png")


if __name__ == "__main__":
    main()
