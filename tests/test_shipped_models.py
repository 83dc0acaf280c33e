"""Every trained model shipped with the package still does what it did when it was shipped.

``baselines/ship.py`` recorded a short deterministic episode of each model in its
``check.yaml``; this replays it on the current plant.  The plant and the policy are
deterministic, so a replay on another machine differs only by floating-point round-off
(BLAS kernels, FFT plans): the tolerance 1e-4 on the return is far above that and far below
what a change of the physics or of the env interface does to a trained policy.
"""

from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

import flowenvs  # noqa: E402, F401
from flowenvs.benchmark import SHIPPED_MODELS  # noqa: E402
from flowenvs.cli import run_episode  # noqa: E402
from flowenvs.controllers.sb3_agent import SB3Agent  # noqa: E402

CHECKS = sorted(SHIPPED_MODELS.glob("*/*/check.yaml"))


def test_models_are_shipped():
    shipped = {p.parent.parent.name for p in CHECKS}
    assert {"RBCSuppress-v0", "RBCSuppress3D-v0", "RBCLinear-v0", "ChannelDrag-v0"} <= shipped, sorted(shipped)
    for check in CHECKS:
        for f in check.parent.iterdir():
            assert f.stat().st_size < 1_000_000, f


@pytest.mark.parametrize("check", CHECKS, ids=[f"{p.parent.parent.name}/{p.parent.name}" for p in CHECKS])
def test_shipped_model_reaches_its_recorded_result(check: Path):
    rec = yaml.safe_load(check.read_text())
    env = gym.make(rec["env_id"], **rec["env_kwargs"])
    agent = SB3Agent.load(check.parent, env=env)
    ep = run_episode(env, agent, rec["seed"])
    assert len(ep["reward"]) == rec["steps"]
    assert ep["reward"].sum() == pytest.approx(rec["return"], rel=1e-4)
    assert ep["nu"][-1] == pytest.approx(rec["final_metric"], rel=1e-4)


def test_a_model_keeps_its_physical_actions_on_an_env_with_another_bound():
    """The shipped ChannelDrag-v0 model was trained at a_max 0.25: on an env with a_max 0.5 it
    asks for half the normalised action (the same wall velocity), on one with 0.125 for twice
    as much, clipped to the bound."""
    folder = next((SHIPPED_MODELS / "ChannelDrag-v0").iterdir())
    acts = {}
    for a_max in (0.25, 0.5, 0.125):
        env = gym.make("ChannelDrag-v0", a_max=a_max)
        obs, _ = env.reset(seed=3)
        agent = SB3Agent.load(folder, env=env)
        assert agent.action_gain == pytest.approx(0.25 / a_max)
        acts[a_max] = agent.predict(obs)[0]
    assert np.abs(acts[0.25]).max() > 0.05
    assert np.allclose(acts[0.5], 0.5 * acts[0.25], atol=1e-7)
    assert np.allclose(acts[0.125], np.clip(2.0 * acts[0.25], -1, 1), atol=1e-7)
