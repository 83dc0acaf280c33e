"""The learned local laws of the convection learners, as gains, and their linear stability.

A learner trained with the shared local linear policy of ``baselines/configs/RBCSuppress-v0.yaml``
(one policy for every actuator point, window 1, history 1) is a static local law

    theta_c(x) = -(K1 theta(x, z1) + K2 theta(x, z2) + ...),

one gain per sensor plane (:meth:`~flowenvs.controllers.sb3_agent.SharedPolicyAgent.local_gains`:
the deterministic policy linearised at zero readings, through its observation normalisation and
the action bound, in physical units; a law of a wider window, window 3 for example, as a stencil
of three gains per plane, on the readings to the left, at and to the right of the point).  For each
model this script prints those gains and, at each ``--ra``, the largest closed-loop growth rate
of the law on the DNS's discrete linear model
(:meth:`~flowenvs.controllers.ProportionalController.law_growth`: the model's own training grid, step,
control interval and sensor planes, at that Ra) and the wavenumber where it is reached.  Below
zero the law holds conduction against small perturbations at that Ra; how it does from the rolls
is the onset map's question (``scripts/rbc_onset_map.py --model PATH``).  Where the largest
rate is that of a mode the actuator and sensor lines do not resolve (open loop: no law on these
lines reaches it; in 2D with 32 points the Nyquist mode k = 16, growing above Ra 74610), the cell
says so (``*``) and gives the largest rate of the modes the law reaches beside it.  With
``--design`` the law designed for the smallest such rate on the same models
(:meth:`~flowenvs.controllers.ProportionalController.local_design`) is printed beside them.

Usage::

    python scripts/rbc_learned_gains.py [PATH ...] [--shipped] [--ra 1e4,1.5e4,2e4] [--design]
        [--out results/rbc/learned_gains]

``PATH``: ``baselines/train.py`` result folders (or ``model.zip`` files); ``--shipped``: every
shipped model of ``RBCSuppress-v0`` and ``RBCSuppress3D-v0``.  Cost: about a second per model
and Ra in 2D (the linear models of the resolved wavenumbers), 10-30 s per design.  Writes
``learned_gains.md`` and ``learned_gains.json`` under ``--out`` when it is given.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402
from tqdm import tqdm  # noqa: E402

import flowenvs  # noqa: E402,F401
from flowenvs.benchmark import SHIPPED_MODELS  # noqa: E402
from flowenvs.controllers import ProportionalController  # noqa: E402
from flowenvs.controllers.proportional import gains_text  # noqa: E402
from flowenvs.controllers.sb3_agent import SB3Agent, SharedPolicyAgent  # noqa: E402

ENVS = ("RBCSuppress-v0", "RBCSuppress3D-v0")
KEYS = ("Pr", "alpha_x", "alpha_y", "nx", "ny", "nz", "dt", "scheme", "sensor_heights", "control_interval",
        "theta_max", "n_act", "n_obs", "wall_lower", "wall_upper")
"""The training env's settings that fix the law's linear model (its grid, step, control time,
sensors, actuator); the start is irrelevant to the model and is set to ``modes`` (cheap)."""


def floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def training_env(folder: Path):
    """``(env_id, Ra, env)``: the env a model was trained on and its Ra, from its ``config.yaml``."""
    cfg_path = folder / "config.yaml"
    if not cfg_path.is_file():
        raise FileNotFoundError(f"{folder} has no config.yaml (a baselines/train.py results folder is needed)")
    cfg = yaml.safe_load(cfg_path.read_text()) or {}
    env_id = cfg.get("env_id")
    if env_id not in ENVS:
        raise ValueError(f"{folder}: trained on {env_id!r}; this script reads the convection learners {ENVS}")
    ec = dict(cfg.get("env_config") or {})
    kw = {k: ec[k] for k in KEYS if ec.get(k) is not None}
    if "sensor_heights" in kw:
        kw["sensor_heights"] = tuple(kw["sensor_heights"])
    return env_id, float(ec.get("Ra", 1e4)), gym.make(env_id, Ra=float(ec.get("Ra", 1e4)), initial_state="modes", **kw)


def growth(env, K, Ra: float) -> tuple:
    """``(sigma, k, sigma_law, k_law)``: the largest closed-loop growth rate (1 / diffusion time)
    at ``Ra`` on the env's discrete linear model and the |k| where it is reached, over every mode
    of the plant (those the lines do not resolve at their open-loop rates), and the same over the
    modes the law reaches."""
    ks, s = ProportionalController.law_growth(env, K, Ra=Ra)
    ku = ProportionalController.unresolved_growth(env, Ra=Ra)[0]
    own = ~np.isin(ks, ku)
    i, j = int(np.argmax(s)), int(np.argmax(np.where(own, s, -np.inf)))
    return float(s[i]), float(ks[i]), float(s[j]), float(ks[j])


def law_row(name: str, env_id: str, trained_ra, K, rates: dict) -> dict:
    return dict(name=name, env=env_id, trained_ra=trained_ra, gains=np.round(np.asarray(K, dtype=float), 4).tolist(),
                growth={f"{ra:g}": [round(g[0], 3), g[1], round(g[2], 3), g[3]] for ra, g in rates.items()})


def cell(g) -> str:
    """``+1.2 (16*; the law's -1.7 (3))`` where the largest rate is a mode the lines do not resolve."""
    if g[1] == g[3]:
        return f"{g[0]:+.1f} ({g[1]:.3g})"
    return f"{g[0]:+.1f} ({g[1]:.3g}*; law {g[2]:+.1f} ({g[3]:.3g}))"


def table(rows: list[dict], ras: list[float]) -> str:
    head = "| law | env | trained at Ra | K (one gain per sensor plane; a stencil per plane) | " + " | ".join(
        f"rate at {ra:g} (k)" for ra in ras) + " |"
    lines = [head, "|" + "---|" * (4 + len(ras))]
    for r in rows:
        tr = "-" if r["trained_ra"] is None else f"{r['trained_ra']:g}"
        if r["gains"] is None:
            lines.append(f"| {r['name']} | {r['env']} | {tr} | {r['note']} |" + " - |" * len(ras))
            continue
        cells = [cell(r["growth"][f"{ra:g}"]) for ra in ras]
        lines.append(f"| {r['name']} | {r['env']} | {tr} | {gains_text(r['gains'])} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="*", type=Path, help="baselines/train.py result folders or model.zip files")
    ap.add_argument("--shipped", action="store_true", help="every shipped convection model")
    ap.add_argument("--ra", type=floats, default=[1e4, 1.5e4, 2e4], help="Ra of the growth rates (default 1e4,1.5e4,2e4)")
    ap.add_argument("--design", action="store_true", help="also the law designed at each Ra on each model's env")
    ap.add_argument("--out", type=Path, default=None, help="folder for learned_gains.md and .json")
    a = ap.parse_args(argv)
    if any(not (np.isfinite(ra) and ra > 0) for ra in a.ra):
        ap.error(f"--ra must be positive: {a.ra}")
    folders = [p.parent if p.suffix == ".zip" else p for p in a.paths]
    if a.shipped:
        folders += sorted(d for e in ENVS for d in (SHIPPED_MODELS / e).iterdir() if (d / "model.zip").is_file())
    if not folders:
        ap.error("give model folders, or --shipped")
    rows, designed = [], {}
    for folder in tqdm(folders, desc="models", unit="model"):
        env_id, trained_ra, env = training_env(folder)
        agent = SB3Agent.load(folder, env=env)
        if not isinstance(agent, SharedPolicyAgent):
            raise ValueError(f"{folder}: not a shared local policy (trained without `multiagent`); it has no local gains")
        name = f"{folder.parent.name}/{folder.name}"
        try:
            K = agent.local_gains(env)
        except ValueError as e:  # no local law about zero readings (saturated there): said in the row
            rows.append(dict(name=name, env=env_id, trained_ra=trained_ra, gains=None, growth={}, note=str(e)))
        else:
            rows.append(law_row(name, env_id, trained_ra, K, {ra: growth(env, K, ra) for ra in a.ra}))
        tqdm.write(table(rows[-1:], a.ra).splitlines()[-1])
        key = (env_id, tuple(env.unwrapped.config.sensor_heights), env.unwrapped.params.nx, env.unwrapped.params.dt,
               env.unwrapped.config.control_interval)
        if a.design and key not in designed:
            for ra in a.ra:
                d = ProportionalController.local_design(env, Ra_design=ra)
                designed.setdefault(key, []).append(law_row(f"linear design at {ra:g}", env_id, None, d.gains,
                                                            {r: growth(env, d.gains, r) for r in a.ra}))
                tqdm.write(table(designed[key][-1:], a.ra).splitlines()[-1])
    rows += [r for laws in designed.values() for r in laws]
    md = ("Learned local laws: gains in physical units (wall temperature per unit of theta at each plane) and\n"
          "the largest closed-loop growth rate on the DNS's discrete linear model at each Ra (1 / diffusion time;\n"
          "below zero: holds conduction against small perturbations), on each model's training grid and step;\n"
          "*: a mode the actuator and sensor lines do not resolve, at its open-loop rate (no law reaches it),\n"
          "with the largest rate of the modes the law reaches beside it.\n\n"
          + table(rows, a.ra) + "\n")
    print(md)
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "learned_gains.md").write_text(md)
        (a.out / "learned_gains.json").write_text(json.dumps(dict(ra=a.ra, laws=rows), indent=1))
    return rows


if __name__ == "__main__":
    main()
