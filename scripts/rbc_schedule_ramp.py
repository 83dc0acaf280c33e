"""The report's gain-scheduling route to high Ra: suppress at low Ra, then raise Ra in steps.

Issue 10, section 2 ("a schedule ... starting from a suppressed state as the report's gain
schedule does").  Units: docs/units.md (length d, time d^2/kappa, Ra on the depth d).

The onset map (``scripts/rbc_onset_map.py``, docs/onset-map.md) starts every Ra from
convection, where the LQG's demands exceed the actuator bound and nothing above Ra 1e4 is
brought back.  Here the 2D DNS (``RBCSuppress-v0``, Pr 7) starts from the steady rolls at
the first Ra of ``--ra`` (default 1e4), where the LQG brings conduction back, and the env
then steps Ra up (``ra_schedule``: the wall temperature difference raised, the plant's
state kept) through the rest of the list, one stage of ``--stage-time`` diffusion times
each.  Controllers (``predict`` told the env's announced ``info["Ra"]``):

* ``scheduled``: :class:`~flowenvs.controllers.ScheduledLQG` with one
  ``LQGController.from_env`` design per Ra of the list (the package's design weights),
  switched at each step with the estimate rescaled to the new temperature unit;
* ``first design kept``: the design at the first Ra throughout (the estimator told the
  new Ra, the gains not switched);
* ``zero after the first stage``: the same scheduled LQG until the first step, no control
  after (how fast conduction is lost without control).

``--cases scheduled`` runs the scheduled row alone (for long ramps, where the two reference
rows only repeat that conduction is lost).  ``--cases local`` gives the learners' class
instead (or as well: ``--cases lqg,local``): the
static local law designed at each Ra (``ProportionalController.local_design(env,
Ra_design=...)``), switched by :class:`~flowenvs.controllers.ScheduledLaw`, on the raw
readings and with their plane means removed (``ScheduledLaw(remove_mean=True)``: the
uniform conduction transient after a step otherwise drives every actuator point into the
bound at once, which after the env's mean removal applies nothing), and the first design
kept (means removed).  ``--model DIR`` runs a trained model unchanged through the ramp, ``--schedule-models
1e4=DIR,1.5e4=DIR2`` trained models switched by Ra (a learner per stage, for example from a
curriculum in Ra: baselines/configs/curriculum); each on the raw readings and with their plane
means removed.

A Ra step is a step of the wall temperature difference: the interior keeps its old
temperature, so a conduction transient (a thermal layer growing from each wall, decaying on
the diffusion time d^2/kappa) follows every step and Nu - 1 is not a measure of convection
until it has decayed (at 0.15 diffusion times after a step 1e4 -> 1.5e4 the wall Nu is still
far from 1 with no flow at all).  The measure of convection per stage is therefore the
kinetic energy at its end relative to that of the start (the rolls): "held" is
``KE / KE_0 < 1e-4`` (heat flux and kinetic energy are both quadratic in the amplitude: at
Ra 1e4, Nu - 1 of about 1.5e-4).  The last stage lasts ``--hold-time`` (default 0.8, long
enough for the transient to decay below 1e-3 in Nu) and its end also gets the onset map's
test: Nu - 1 < 1e-3, and not growing (the growth rate of KE over the last quarter of the last
stage, half of which is the amplitude's, times the stage's length at most 2: an e-fold of the
amplitude per stage).  Per controller and stage: KE / KE_0 and Nu - 1 at the end of the
stage, the largest |action| (1 = at the bound), and the largest Ra held (every stage up to
it held, no divergence).

Grid and step: 64 x 33, dt 1e-4, 5 solver steps per env step (control time 5e-4, that of
the presets from Ra 6e4 up) unless ``--grid`` / ``--dt`` / ``--control-interval`` are
given, or ``--preset`` takes those of the last Ra's preset (``preset_for``: 256 x 49 at
7e4 and 1e5, about ten times the cost).  64 x 33 is enough while the flow stays near
conduction, where only the linear modes matter (|k| <= 17 and smooth profiles up to 1e5);
it is too coarse for the convection that the uncontrolled reference develops, so that row
only shows how fast conduction is lost.  With the default control time of Ra 1e4 (2e-3 on
64 x 33 at dt 4e-4) the scheduled LQG loses the 7e4 stage: the closed loop sampled that
slowly does not hold the fastest modes there.  ``--n-act`` sets the actuator and sensor
points (32: resolves |k| <= 15; the conduction state at 1e5 is unstable up to k = 17,
docs/onset-map.md).  ``--obs-dtype float64`` gives the controllers float64 readings (the env's
``observation_dtype``): after a Ra step the readings carry the uniform conduction transient,
and its rounding to float32 (some 1e-9 of Delta T) is noise that the loop at high Ra
amplifies; on float64 readings the steps of 1e4 hold 1e5, which on float32 ones need steps of
at most 6% above 8e4 (docs/onset-map.md, "Reaching 1e5 and beyond").  ``--sensor-heights``
sets the sensor planes (default the env's 0.2, 0.5, 0.8): above about 1.2e5 the loop on three
planes tolerates a plant Ra only a fraction of a percent off its design, so the transient mean
profile after each step throws it off; five planes (0.1, 0.3, ..., 0.9) widen that margin
35-80 times and take the ramp to 3.7e5, where k = 24, beyond 48 actuators, turns unstable
(with 64 actuators to 5.2e5; docs/onset-map.md, "What stops the ramp").

Writes ``schedule_ramp.json`` and ``schedule_ramp.png`` (KE / KE_0 and |Nu - 1| against
time, the stages marked) into ``--out`` (default results/rbc/schedule_ramp) and prints a
markdown table.  Results and cost: docs/onset-map.md ("From a suppressed state upwards").

    python scripts/rbc_schedule_ramp.py                                        # 1e4 -> 7e4: held
    python scripts/rbc_schedule_ramp.py --ra 1e4,1.5e4,2e4,3e4,4e4,5e4,6e4,7e4,8e4,9e4,1e5 \
        --stage-time 0.2 --n-act 48                                            # held to 9e4 (float32)
    python scripts/rbc_schedule_ramp.py --ra 1e4,1.5e4,2e4,3e4,4e4,5e4,6e4,7e4,8e4,8.5e4,9e4,9.5e4,1e5 \
        --stage-time 0.2 --n-act 48 --cases scheduled                          # held to 1e5
    python scripts/rbc_schedule_ramp.py --ra 1e4,1.5e4,2e4,3e4,4e4,5e4,6e4,7e4,8e4,9e4,1e5 \
        --stage-time 0.2 --n-act 48 --cases scheduled --obs-dtype float64      # held to 1e5
    python scripts/rbc_schedule_ramp.py --ra 1e4,1.5e4,2e4,3e4,4e4,5e4,6e4,7e4,8e4,9e4,1e5,1.1e5,1.21e5,...,5.09e5 \
        --stage-time 0.2 --n-act 48 --cases scheduled --sensor-heights 0.1,0.3,0.5,0.7,0.9   # steps of 10%: 2.15e5
    python scripts/rbc_schedule_ramp.py --ra 1e4,1.5e4,2e4 --dt 4e-4 --cases local   # the local law: 2e4
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HELD = 1e-3
"""The onset map's test at the end of the last stage: Nu - 1 below this."""
KE_HELD = 1e-4
"""A stage holds conduction if its final kinetic energy is below this fraction of the start's."""


def parse(argv=None):
    from flowenvs.agents import parse_heights
    from flowenvs.envs.rbc_config import OBSERVATION_DTYPES

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ra", default="1e4,1.5e4,2e4,3e4,5e4,7e4", help="comma-separated increasing Ra of the stages")
    ap.add_argument("--first-stage-time", type=float, default=0.6,
                    help="diffusion times at the first Ra (suppression from the rolls)")
    ap.add_argument("--stage-time", type=float, default=0.15, help="diffusion times at each later Ra")
    ap.add_argument("--hold-time", type=float, default=0.8,
                    help="diffusion times at the last Ra (the conduction transient decays)")
    ap.add_argument("--grid", default="64x33", help="NXxNZ (default 64x33)")
    ap.add_argument("--dt", type=float, default=1e-4, help="solver step (default 1e-4)")
    ap.add_argument("--control-interval", type=int, default=5, help="solver steps per env step (default 5)")
    ap.add_argument("--preset", action="store_true",
                    help="grid, step and control interval of the last Ra's preset (overrides the three above)")
    ap.add_argument("--n-act", type=int, default=None, help="actuator and sensor points (default: the env's)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sensor-heights", type=parse_heights, default=None, metavar="Z1,Z2,...",
                    help="the sensor planes' heights (default: the env's 0.2,0.5,0.8)")
    ap.add_argument("--obs-dtype", default="float32", choices=OBSERVATION_DTYPES,
                    help="the readings' precision (the env's observation_dtype; default float32)")
    ap.add_argument("--cases", default="lqg",
                    help="comma-separated families of rows: lqg (the three LQG rows), scheduled (the scheduled LQG "
                         "row alone), local (the static local law designed at each Ra, scheduled, and its first "
                         "design kept)")
    ap.add_argument("--model", action="append", default=[], metavar="DIR",
                    help="a trained model (results folder) kept through the whole ramp: one row each (repeatable)")
    ap.add_argument("--schedule-models", action="append", default=[], metavar="RA=DIR,RA=DIR...",
                    help="trained models switched by Ra (the one of nearest log Ra acts): one row each (repeatable)")
    ap.add_argument("--out", default="results/rbc/schedule_ramp")
    a = ap.parse_args(argv)
    a.families = [c.strip() for c in a.cases.split(",") if c.strip()]
    bad = sorted(set(a.families) - {"lqg", "scheduled", "local"})
    if bad or not (a.families or a.model or a.schedule_models):
        ap.error(f"--cases takes lqg, scheduled and local (got {a.cases!r}); give at least one case")
    try:
        a.schedules = [{float(r): d for r, d in (item.split("=", 1) for item in sm.split(",") if item.strip())}
                       for sm in a.schedule_models]
    except ValueError:
        ap.error(f"--schedule-models must be RA=DIR pairs separated by commas, got {a.schedule_models!r}")
    try:
        a.ras = [float(s) for s in a.ra.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--ra must be comma-separated numbers, got {a.ra!r}")
    if len(a.ras) < 2 or any(r1 <= r0 for r0, r1 in zip(a.ras, a.ras[1:])) or a.ras[0] <= 0:
        ap.error(f"--ra needs at least two increasing positive values, got {a.ra!r}")
    if min(a.first_stage_time, a.stage_time, a.hold_time) <= 0:
        ap.error("stage times must be positive")
    if not a.preset:
        try:
            a.nx, a.nz = (int(s) for s in a.grid.lower().split("x"))
        except ValueError:
            ap.error(f"--grid must be NXxNZ, got {a.grid!r}")
    return a


def make_env(a):
    import gymnasium as gym

    import flowenvs  # noqa: F401
    from flowenvs.physics.rbc_presets import preset_for

    if a.preset:
        pre = preset_for(a.ras[-1])
        kw = dict(nx=pre["nx"], nz=pre["nz"], dt=pre["dt"], control_interval=pre["control_interval"])
    else:
        kw = dict(nx=a.nx, nz=a.nz, dt=a.dt, control_interval=a.control_interval)
    if a.n_act is not None:
        kw.update(n_act=a.n_act, n_obs=a.n_act)
    kw.update(observation_dtype=a.obs_dtype)
    if a.sensor_heights is not None:
        kw.update(sensor_heights=a.sensor_heights)
    starts = np.cumsum([a.first_stage_time] + [a.stage_time] * (len(a.ras) - 2) + [a.hold_time])
    sched = tuple((float(t), float(r)) for t, r in zip(starts[:-1], a.ras[1:]))
    env = gym.make("RBCSuppress-v0", Ra=a.ras[0], initial_state="rolls", ra_schedule=sched,
                   episode_time=float(starts[-1]), **kw)
    return env, kw, starts


def episode(env, agent, a, starts, cut_after=None, desc=""):
    """One episode; per env step: time, Ra, Nu - 1, kinetic energy, max |action| (1: the bound)."""
    from tqdm import tqdm

    obs, info = env.reset(seed=a.seed)
    agent.reset()
    rec = dict(t=[float(info["time"])], Ra=[float(info["Ra"])],
               dnu=[0.5 * (info["nu_lower"] + info["nu_upper"]) - 1.0], ke=[float(info["kinetic_energy"])],
               amax=[0.0])
    start = True
    Ra = info["Ra"]
    bar = tqdm(total=float(starts[-1]), desc=desc, unit="t", leave=False, disable=None,
               bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} [{elapsed}<{remaining}]")
    while True:
        act, _ = agent.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        if cut_after is not None and info["time"] >= cut_after - 1e-12:
            act = np.zeros_like(act)
        obs, _, term, trunc, info = env.step(act)
        if info["Ra"] != Ra:
            agent.set_rayleigh(info["Ra"])
            Ra = info["Ra"]
        bar.update(float(info["time"]) - bar.n)
        rec["t"].append(float(info["time"]))
        rec["Ra"].append(float(info["Ra"]))
        rec["dnu"].append(0.5 * (info["nu_lower"] + info["nu_upper"]) - 1.0)
        rec["ke"].append(float(info["kinetic_energy"]))
        rec["amax"].append(float(np.max(np.abs(act))))
        if term or trunc:
            break
    bar.close()
    rec["diverged"] = bool(info.get("diverged", False))
    return rec


def stages(rec, a, starts):
    """Per stage: KE / KE_0 and Nu - 1 at its end, the largest |action|; the largest Ra held.

    A stage's samples are the env steps that ended at its Ra (the env steps Ra after the
    step that reaches the stage's end, so that step's reading already has the new Ra)."""
    t, Ra_rec = np.array(rec["t"]), np.array(rec["Ra"])
    dnu, ke, amax = (np.array(rec[k]) for k in ("dnu", "ke", "amax"))
    ke0 = ke[0]
    rows = []
    for i, (Ra, t1) in enumerate(zip(a.ras, starts)):
        m = np.isclose(Ra_rec, Ra, rtol=1e-12)
        m[0] = False  # the reset
        if i + 1 < len(a.ras):
            reached = bool(np.isclose(Ra_rec, a.ras[i + 1], rtol=1e-12).any())
        else:
            reached = bool(t[-1] >= t1 - 1e-9) and not rec["diverged"]
        if not m.any():
            rows.append(dict(Ra=Ra, reached=False, held=False))
            continue
        last = np.flatnonzero(m)[-1]
        r = dict(Ra=Ra, ke=float(ke[last] / ke0), dnu=float(dnu[last]), amax=float(amax[m].max()), reached=reached)
        r["held"] = bool(reached and r["ke"] < KE_HELD)
        if i + 1 == len(a.ras):
            t0 = starts[i - 1] if i > 0 else 0.0
            late = np.flatnonzero(m & (t >= t1 - 0.25 * (t1 - t0)) & (ke > 0))
            r["ke_rate"] = float(np.polyfit(t[late], np.log(ke[late]), 1)[0]) if late.size >= 3 else float("nan")
            grows = np.isfinite(r["ke_rate"]) and 0.5 * r["ke_rate"] * (t1 - t0) > 1.0
            r["held_map"] = bool(reached and abs(r["dnu"]) < HELD and not grows)
        rows.append(r)
    held_to = None
    for r in rows:  # every stage up to it held
        if not r["held"]:
            break
        held_to = r["Ra"]
    return rows, held_to


def build_cases(a, env, starts):
    """``[(name, make agent, cut_after)]`` of the rows asked for (``--cases``, ``--model``,
    ``--schedule-models``)."""
    from flowenvs.controllers import LQGController, ProportionalController, ScheduledLaw, ScheduledLQG
    from flowenvs.controllers.sb3_agent import SB3Agent

    cases = []
    if {"lqg", "scheduled"} & set(a.families):
        t0 = time.time()
        designs = [LQGController.from_env(env, Ra_design=r) for r in a.ras]
        print(f"{len(designs)} LQG designs: {time.time() - t0:.0f} s")
        cases.append(("scheduled", lambda: ScheduledLQG(designs, Ra=a.ras[0]), None))
    if "lqg" in a.families:
        cases += [
            ("first design kept", lambda: ScheduledLQG(designs[:1], Ra=a.ras[0]), None),
            ("zero after the first stage", lambda: ScheduledLQG(designs, Ra=a.ras[0]), float(starts[0])),
        ]
    if "local" in a.families:
        t0 = time.time()
        laws = {r: ProportionalController.local_design(env, Ra_design=r) for r in a.ras}
        print(f"{len(laws)} local-law designs: {time.time() - t0:.0f} s; gains "
              + ", ".join(f"{r:g}: ({', '.join(f'{g:.1f}' for g in c.gains)}) sigma {c.sigma_plant:+.1f}"
                          for r, c in laws.items()))
        cases += [
            ("local law scheduled", lambda: ScheduledLaw(laws, Ra=a.ras[0]), None),
            ("local law scheduled, plane means removed", lambda: ScheduledLaw(laws, Ra=a.ras[0], remove_mean=True), None),
            ("local law, first design kept, plane means removed",
             lambda: ScheduledLaw({a.ras[0]: laws[a.ras[0]]}, Ra=a.ras[0], remove_mean=True), None),
        ]
    tables = [({a.ras[0]: d}, "kept: " + Path(d).name) for d in a.model]
    tables += [(t, "scheduled: " + ", ".join(f"{r:g} {Path(d).name}" for r, d in sorted(t.items()))) for t in a.schedules]
    for table, name in tables:
        agents = {r: SB3Agent.load(d, env=env) for r, d in table.items()}
        for rm in (False, True):
            cases.append((name + (", plane means removed" if rm else ""),
                          lambda agents=agents, rm=rm: ScheduledLaw(agents, Ra=a.ras[0], remove_mean=rm), None))
    return cases


def main(argv=None):
    a = parse(argv)
    env, kw, starts = make_env(a)
    print(f"grid {kw['nx']} x {kw['nz']}, dt {kw['dt']:g}, control interval {kw['control_interval']}, "
          f"n_act {env.unwrapped.config.n_act}, sensor planes {env.unwrapped.config.sensor_heights}, "
          f"{a.obs_dtype} readings; "
          f"stages {a.ras} ending at t = {np.round(starts, 4).tolist()}")
    cases = build_cases(a, env, starts)
    out = dict(ra=a.ras, starts=starts.tolist(), grid=[kw["nx"], kw["nz"]], dt=kw["dt"],
               control_interval=kw["control_interval"], n_act=env.unwrapped.config.n_act, seed=a.seed,
               observation_dtype=a.obs_dtype, sensor_heights=list(env.unwrapped.config.sensor_heights), cases={})
    for name, make, cut in cases:
        t0 = time.time()
        rec = episode(env, make(), a, starts, cut_after=cut, desc=name)
        rows, held_to = stages(rec, a, starts)
        out["cases"][name] = dict(record=rec, stages=rows, held_to=held_to, wall_s=time.time() - t0)
        print(f"{name}: largest Ra held {held_to}, {time.time() - t0:.0f} s")
    env.close()

    head = " | ".join(f"{r:.3g}" for r in a.ras)
    print(f"\n| controller | {head} | largest Ra held | KE rate at the end | Nu - 1 < 1e-3 at the end, not growing |")
    print("|---|" + "---|" * len(a.ras) + "---|---|---|")
    for name, c in out["cases"].items():
        cells = []
        for r in c["stages"]:
            v = f"{r['ke']:.1e} / {r['dnu']:.1e} ({r['amax']:.1e})" if "ke" in r else "-"
            cells.append(f"**{v}**" if r["held"] else v)
        top = c["stages"][-1]
        print(f"| {name} | " + " | ".join(cells) + f" | {c['held_to'] if c['held_to'] else 'none'} | "
              f"{top.get('ke_rate', float('nan')):+.1f} | {'yes' if top.get('held_map') else 'no'} |")
    print("(per stage at its end: KE / KE_0 / Nu - 1, in brackets the largest |action| over it, 1 = the bound; "
          f"bold: held, KE / KE_0 < {KE_HELD:g}; KE rate: d ln KE / dt over the last quarter of the last stage, "
          "per diffusion time; growing: the amplitude (half that rate) e-folds within the last stage)")

    path = Path(a.out)
    path.mkdir(parents=True, exist_ok=True)
    with open(path / "schedule_ramp.json", "w") as fh:
        json.dump(out, fh)
    figure(out, path / "schedule_ramp.png")
    print(f"wrote {path / 'schedule_ramp.json'} and {path / 'schedule_ramp.png'}")
    return out


def figure(out, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, c in out["cases"].items():
        r = c["record"]
        ke = np.array(r["ke"])
        axes[0].semilogy(r["t"], np.maximum(ke / ke[0], 1e-30), label=name)
        axes[1].semilogy(r["t"], np.maximum(np.abs(r["dnu"]), 1e-16), label=name)
    edges = [0.0] + out["starts"]
    for ax in axes:
        for i in range(len(out["ra"])):
            ax.axvspan(edges[i], edges[i + 1], color="0.92" if i % 2 else "white", zorder=0)
    for i, Ra in enumerate(out["ra"]):
        axes[0].text(0.5 * (edges[i] + edges[i + 1]), 1.0, f"Ra {Ra:.2g}", ha="center", va="bottom", fontsize=7)
    axes[0].axhline(KE_HELD, color="k", ls=":", lw=1)
    axes[1].axhline(HELD, color="k", ls=":", lw=1)
    axes[0].set_ylabel("KE / KE(0)")
    axes[1].set_ylabel("|Nu - 1| (wall mean)")
    axes[1].set_xlabel("t (diffusion times)")
    nx, nz = out["grid"]
    axes[0].set_title(f"RBCSuppress-v0 from the rolls, Ra raised in steps; {nx} x {nz}, n_act {out['n_act']}",
                      fontsize=9)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
