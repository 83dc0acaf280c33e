"""Hyperparameter search for ``baselines/train.py`` with Optuna (the rl-zoo3 way: a sampler
over the algorithm's hyperparameters, one short training per trial, the deterministic
return on held-out initial states as the objective).

Command (from the repository root; needs the ``rl`` extra)::

    python baselines/tune.py RBCSuppress-v0 --algo ppo --trials 20 --timesteps 2000000 \\
        [--storage sqlite:///results/tune.db] [--study NAME] [--seed S] [--kw KEY=VALUE ...]

Each trial starts from the env's config section (``baselines/configs/<ENV_ID>.yaml``),
overrides the sampled keys (see :func:`sample_ppo`: learning rate, discount, rollout
length, epochs, initial exploration noise, network width and, for a ``multiagent``
config, the history and the window of the shared policy), trains with
:func:`train.train` into ``results/tune/<ENV_ID>/trial-<N>`` and returns the mean
deterministic return over ``--eval-episodes`` held-out states.  The best trial's YAML
section is printed at the end, ready to paste into the config (and saved as
``best.yaml``).  Optuna's default TPE sampler, seeded with ``--seed``; a ``--storage``
makes the study resumable.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import train as _train  # noqa: E402


def sample_ppo(trial, section: dict) -> dict:
    """PPO keys sampled into a copy of ``section`` (the config's ``ppo`` section)."""
    s = copy.deepcopy(section)
    s["learning_rate"] = trial.suggest_float("learning_rate", 3e-5, 3e-3, log=True)
    s["gamma"] = trial.suggest_categorical("gamma", [0.9, 0.95, 0.98, 0.99, 0.995])
    s["n_epochs"] = trial.suggest_categorical("n_epochs", [3, 5, 10])
    s["n_steps"] = trial.suggest_categorical("n_steps", [32, 64, 100, 200])
    pk = dict(s.get("policy_kwargs") or {})
    pk["log_std_init"] = trial.suggest_float("log_std_init", -3.0, -0.5)
    width = trial.suggest_categorical("width", [32, 64, 128])
    pk["net_arch"] = [width, width]
    s["policy_kwargs"] = pk
    ma = s.get("multiagent")
    if ma:
        ma = dict(ma)
        ma["history"] = trial.suggest_int("history", 1, 4)
        ma["window"] = trial.suggest_categorical("window", [1, 3, 5, 9])
        ma["local_weight"] = trial.suggest_categorical("local_weight", [0.0, 0.1, 0.5])
        s["multiagent"] = ma
    return s


SAMPLERS = {"ppo": sample_ppo}


def main(argv=None) -> int:
    import optuna
    import yaml

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("env_id")
    p.add_argument("--algo", choices=sorted(SAMPLERS), default="ppo")
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--timesteps", type=int, default=None, help="budget per trial (default: the config's)")
    p.add_argument("--eval-episodes", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--storage", default=None, help="Optuna storage URL (resumable study)")
    p.add_argument("--study", default=None, help="study name (default tune-ENV_ID-ALGO)")
    p.add_argument("--out", default=None, help="trial folders (default results/tune/ENV_ID)")
    p.add_argument("--kw", action="append", metavar="KEY=VALUE", help="env keyword argument (repeatable)")
    args = p.parse_args(argv)
    from flowenvs.agents import parse_kwargs

    kw = parse_kwargs(args.kw)
    base_path = _train.CONFIG_DIR / f"{args.env_id}.yaml"
    raw = yaml.safe_load(base_path.read_text()) or {}
    if args.algo not in raw:
        raise SystemExit(f"{base_path} has no {args.algo!r} section")
    out = Path(args.out or Path("results") / "tune" / args.env_id)
    out.mkdir(parents=True, exist_ok=True)

    def objective(trial):
        section = SAMPLERS[args.algo](trial, raw[args.algo])
        # n_steps * members must divide into batches: keep the config's batch size unless it
        # exceeds the rollout, then use the whole rollout
        cfg = {**raw, args.algo: section}
        folder = out / f"trial-{trial.number}"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "trial.yaml"
        path.write_text(yaml.safe_dump(_train._yaml_safe(cfg), sort_keys=False))
        rec = _train.train(
            args.env_id, args.algo, args.timesteps, args.seed, out=folder, env_kwargs=kw, config_path=path,
            progress=False, eval_episodes=args.eval_episodes,
        )
        trial.set_user_attr("wall_s", rec["wall_s"])
        return rec["evaluation"]["mean_return"]

    study = optuna.create_study(
        direction="maximize", storage=args.storage, load_if_exists=bool(args.storage),
        study_name=args.study or f"tune-{args.env_id}-{args.algo}",
        sampler=optuna.samplers.TPESampler(seed=args.seed),
    )
    study.optimize(objective, n_trials=args.trials)
    best = study.best_trial
    section = SAMPLERS[args.algo](optuna.trial.FixedTrial(best.params), raw[args.algo])
    text = yaml.safe_dump(_train._yaml_safe({args.algo: section}), sort_keys=False)
    (out / "best.yaml").write_text(text)
    print(f"best trial {best.number}: return {best.value:.4g} (trial folders under {out})")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
