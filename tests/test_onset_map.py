"""The 2D controlled-onset map (scripts/rbc_onset_map.py, issue 10): a trained model given by its
folder (``--model``) runs as a row of the map, labelled with the Ra it was trained at."""

from __future__ import annotations

import gymnasium as gym
import pytest

import flowenvs  # noqa: F401
from repo_scripts import ROOT, load_script

pytest.importorskip("stable_baselines3")


def test_a_model_given_by_its_folder_is_a_row_of_the_map():
    """The shipped PPO seed 0 (trained at Ra 1e4) through ``--model``: it brings the rolls of seed 0
    back to conduction at Ra 1e4 (final Nu - 1 = 2.0e-8 in docs/onset-map.md)."""
    onset = load_script("scripts/rbc_onset_map.py")
    path = ROOT / "src" / "flowenvs" / "models" / "RBCSuppress-v0" / "ppo-local-seed0"
    a = onset.parse(["--ra", "1e4", "--model", str(path)])
    env = gym.make("RBCSuppress-v0", Ra=1e4, **onset.env_kwargs(a))
    rows = dict((name, make) for name, make in onset.controllers(env, a))
    label = "learner ppo-local-seed0 (trained at Ra 10000)"
    assert label in rows, list(rows)
    r = onset.summarise(onset.episode(env, rows[label](), seed=0))
    assert r["held"] and not r["diverged"]
    assert r["final"] < 1e-6
    assert r["reduction_pct"] > 80.0  # 87% in the map


def test_local_law_scan_runs_the_laws_it_lists(tmp_path):
    """scripts/rbc_local_law_scan.py at Ra 1e4, one start: the zero law leaves the steady rolls
    (Nu = 2.60), the law (10, 30, 12) takes them to conduction, and the one random law is the
    first draw of its seed."""
    import json

    scan = load_script("scripts/rbc_local_law_scan.py")
    scan.main(["--ra", "1e4", "--random", "1", "--members", "1", "--gains", "10,30,12", "--out", str(tmp_path)])
    rec = json.loads((tmp_path / "local_laws_ra10000_rolls.json").read_text())
    zero, law, drawn = rec["laws"]
    assert zero["K"] == [0.0, 0.0, 0.0] and zero["held"] == 0
    assert abs(zero["nu1_med"] - 1.598) < 1e-3
    assert law["K"] == [10.0, 30.0, 12.0] and law["held"] == 1 and law["nu1_max"] < 1e-8
    assert drawn["K"] == [float(k) for k in scan.draws(1, 0)[0]]
    assert (tmp_path / "local_laws_ra10000_rolls.md").read_text().count("\n| ") == 4  # header + 3 laws
