"""Ship a trained model with the package: copy a ``baselines/train.py`` results folder into
``src/flowenvs/models/<ENV_ID>/<NAME>/`` and record the check that the test suite replays.

Command (from the repository root; needs the ``rl`` extra)::

    python baselines/ship.py results/RBCSuppress-v0/ppo-seed0 [--name ppo-ma-seed0]
        [--check-time T] [--check-seed S] [--check-kw KEY=VALUE ...]

Copies ``model.zip``, ``vecnormalize.pkl``, ``config.yaml``, ``curve.csv`` and
``curve.png`` (each must be under 1 MB; in the copied ``config.yaml`` the sources of the
run's ``init_from`` chain that are shipped are named ``ENV_ID/NAME``, not by this machine's
paths), then runs one deterministic episode of ``--check-time`` (default: 0.1 of the env's
time unit, a short episode) from seed ``--check-seed`` with the shipped copy and writes
``check.yaml``: the env kwargs, the seed, the return and the final Nu - 1 (convection) or drag (channel).
``tests/test_shipped_models.py`` replays it: a change to the plant that changes what a
shipped model does fails the suite.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

MODELS = Path(__file__).resolve().parents[1] / "src" / "flowenvs" / "models"
FILES = ("model.zip", "vecnormalize.pkl", "config.yaml", "curve.csv", "curve.png")
MAX_BYTES = 1_000_000


def portable_sources(rec: dict, models: Path = MODELS) -> int:
    """Name the sources of a record's ``init_from`` chain (in place) by their shipped names
    (``ENV_ID/NAME``, which ``baselines/train.py --init`` accepts) where they are shipped: a
    path under ``models``, or a results folder whose ``model.zip`` is the very file of a shipped
    model (the folder it was shipped from).  Paths to folders not shipped stay as they are (the
    record of the machine that trained them).  Returns how many were renamed."""
    import hashlib

    from flowenvs.benchmark_episodes import shipped_name

    digest = lambda f: hashlib.sha256(f.read_bytes()).hexdigest()  # noqa: E731
    index = None
    renamed = 0
    node = rec.get("init_from")
    while isinstance(node, dict):
        path = node.get("path")
        named = path is not None and not Path(str(path)).is_absolute() and (models / str(path)).is_dir()
        if path is not None and not named:
            name = shipped_name(path, models)
            if name is None and (Path(path) / "model.zip").is_file():
                if index is None:
                    index = {digest(m): m.parent.relative_to(models).as_posix() for m in models.glob("*/*/model.zip")}
                name = index.get(digest(Path(path) / "model.zip"))
            if name is not None:
                node["path"] = name
                renamed += 1
        node = node.get("init_from")
    return renamed


def check_record(folder: Path, episode_time: float, seed: int, extra_kwargs: dict | None = None) -> dict:
    """Run the shipped model for one short deterministic episode; the numbers to replay."""
    import gymnasium as gym
    import yaml

    import flowenvs  # noqa: F401
    from flowenvs.cli import run_episode
    from flowenvs.controllers.sb3_agent import SB3Agent

    rec = yaml.safe_load((folder / "config.yaml").read_text())
    kwargs = {**(rec.get("env_kwargs") or {}), **(extra_kwargs or {}), "episode_time": float(episode_time)}
    env = gym.make(rec["env_id"], **kwargs)
    agent = SB3Agent.load(folder, env=env)
    ep = run_episode(env, agent, seed)
    return {
        "env_id": rec["env_id"],
        "env_kwargs": kwargs,
        "seed": int(seed),
        "steps": int(len(ep["reward"])),
        "return": float(ep["reward"].sum()),
        "final_metric": float(ep["nu"][-1]),
        "metric": "Nu" if ep["metric"] == "Nu" else "drag",
    }


def main(argv=None) -> int:
    import yaml

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="results folder of baselines/train.py")
    p.add_argument("--name", default=None, help="folder name under models/ENV_ID (default: the run's)")
    p.add_argument("--check-time", type=float, default=0.1)
    p.add_argument("--check-seed", type=int, default=0)
    p.add_argument("--check-kw", action="append", metavar="KEY=VALUE",
                   help="env keyword argument of the check episode only (e.g. initial_state=perturbed)")
    args = p.parse_args(argv)
    run = Path(args.run)
    rec = yaml.safe_load((run / "config.yaml").read_text())
    dest = MODELS / rec["env_id"] / (args.name or run.name)
    dest.mkdir(parents=True, exist_ok=True)
    for f in FILES:
        src = run / f
        if not src.is_file():
            if f == "vecnormalize.pkl":
                continue
            raise SystemExit(f"{src} is missing")
        if src.stat().st_size > MAX_BYTES:
            raise SystemExit(f"{src} is {src.stat().st_size} bytes: over the 1 MB a shipped file may have")
        shutil.copy2(src, dest / f)
    portable_sources(rec)
    (dest / "config.yaml").write_text(yaml.safe_dump(rec, sort_keys=False))
    from flowenvs.agents import parse_kwargs

    check = check_record(dest, args.check_time, args.check_seed, parse_kwargs(args.check_kw))
    (dest / "check.yaml").write_text(yaml.safe_dump(check, sort_keys=False))
    print(f"shipped {run} -> {dest}: check return {check['return']:.6g} over {check['steps']} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
