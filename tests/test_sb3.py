"""The stable-baselines3 side: the VecEnv adapter, SB3's check_env on every id, and a
known-answer learning test (PPO beats zero control on the linear twin).

Skipped as a whole when stable-baselines3 is not installed (the ``rl`` extra).
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_checker import check_env as sb3_check_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import flowenvs  # noqa: E402, F401  (registers the ids)
from flowenvs.envs.sb3 import SB3VecEnv, make_sb3_vec_env  # noqa: E402
from flowenvs.registration import ENV_TABLE  # noqa: E402

IDS = [e["id"] for e in ENV_TABLE]
# small grids per id (every registered id needs an entry here)
SMALL = {
    "RBCSuppress-v0": dict(nx=16, nz=17, n_act=8, n_obs=8),
    "RBCSuppress3D-v0": dict(nx=8, nz=13, n_act=8, n_obs=8),
    "RBCLinear-v0": dict(nx=8, nz=13, n_act=8, n_obs=8),
    "ChannelDrag-v0": dict(nx=8, ny=17, n_act=8, n_obs=8, dt=0.02, control_interval=2),
    "ChannelDrag3D-v0": dict(nx=4, nz=4, ny=13, n_act=4, n_obs=4, dt=0.02, control_interval=2),
    "ChannelLinear-v0": dict(nx=8, ny=17, n_act=8, n_obs=8, dt=0.02, control_interval=2),
    "ChannelTurbulent-v0": dict(n_act=4, n_obs=4, control_interval=2),  # the grid of the stored states
}


def test_every_id_has_small_kwargs():
    assert set(IDS) <= set(SMALL)


# ----------------------------------------------------------------------------- check_env
def _sb3_check(env):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # the (planes, n_obs[, n_obs]) observation is not 1D: SB3 recommends flattening it
        # or, for the 3D env, guesses an image; recommendations only (the MlpPolicy
        # flattens the box, and a float32 box is never fed to a CnnPolicy by default)
        warnings.filterwarnings("ignore", message=r"(?s).*(unconventional shape|image)")
        sb3_check_env(env, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    env = gym.make(env_id, **SMALL[env_id]).unwrapped
    _sb3_check(env)
    env.close()


def test_sb3_check_env_linear_defaults():
    _sb3_check(gym.make("RBCLinear-v0").unwrapped)


# ----------------------------------------------------------------------------- adapter
def _assert_infos_equal(a: list, b: list, what: str):
    assert len(a) == len(b)
    for i, (x, y) in enumerate(zip(a, b)):
        assert sorted(x) == sorted(y), f"{what}: member {i} keys"
        for k in x:
            if k == "terminal_observation":
                np.testing.assert_allclose(x[k], y[k], rtol=1e-6, atol=1e-9, err_msg=f"{what}: {k}")
            elif isinstance(x[k], float):
                np.testing.assert_allclose(x[k], y[k], rtol=1e-9, atol=1e-12, err_msg=f"{what}: info[{k!r}]")
            else:
                assert x[k] == y[k], f"{what}: member {i} info[{k!r}]"


@pytest.mark.parametrize("env_id", ["RBCSuppress-v0", "RBCLinear-v0"])
def test_adapter_equals_dummy_vec_env(env_id):
    """Step by step, same seeds, through several episode ends (3 steps per episode, one
    member put out of phase by an early divergence)."""
    n = 3
    kw = dict(SMALL[env_id], episode_time=3 * 5 * 4e-4)
    ours = SB3VecEnv(gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw))
    ref = DummyVecEnv([lambda: gym.make(env_id, **kw) for _ in range(n)])
    ours.seed(7)
    ref.seed(7)
    o1, o2 = ours.reset(), ref.reset()
    np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-9)
    _assert_infos_equal(ours.reset_infos, ref.reset_infos, "reset")
    rng = np.random.default_rng(0)
    dones_seen = truncs_seen = 0
    for k in range(10):
        if k == 4:  # member 1 diverges on the next step (terminated, not truncated)
            ours.venv.plant.X[1] = np.nan
            ref.envs[1].unwrapped.plant.X[0] = np.nan
        a = rng.uniform(-1, 1, (n,) + ours.action_space.shape).astype(np.float32)
        r1 = ours.step(a)
        r2 = ref.step(a)
        np.testing.assert_allclose(r1[0], r2[0], rtol=1e-6, atol=1e-9, err_msg=f"step {k}: obs")
        assert r1[1].dtype == r2[1].dtype == np.float32
        np.testing.assert_allclose(r1[1], r2[1], rtol=1e-6, err_msg=f"step {k}: reward")
        np.testing.assert_array_equal(r1[2], r2[2], err_msg=f"step {k}: dones")
        _assert_infos_equal(r1[3], r2[3], f"step {k}")
        _assert_infos_equal(ours.reset_infos, ref.reset_infos, f"step {k}: reset infos")
        dones_seen += int(r1[2].sum())
        truncs_seen += sum(int(i["TimeLimit.truncated"]) for i in r1[3])
        if k == 4:
            assert r1[2][1] and not r1[3][1]["TimeLimit.truncated"] and r1[3][1]["diverged"]
    assert dones_seen >= 8 and truncs_seen >= 7  # time limits and one termination compared
    ours.close()
    ref.close()


def test_make_sb3_vec_env_and_attrs():
    venv = make_sb3_vec_env("RBCLinear-v0", num_envs=2, seed=3, **SMALL["RBCLinear-v0"])
    assert isinstance(venv, SB3VecEnv) and venv.num_envs == 2
    obs = venv.reset()
    assert obs.shape == (2,) + venv.observation_space.shape
    assert venv.get_attr("max_steps") == [venv.venv.max_steps] * 2
    assert venv.env_is_wrapped(gym.Wrapper) == [False, False]
    obs2 = make_sb3_vec_env("RBCLinear-v0", num_envs=2, seed=3, **SMALL["RBCLinear-v0"]).reset()
    np.testing.assert_array_equal(obs, obs2)


# ----------------------------------------------------------------------------- known answer
def _load_train_module():
    from repo_scripts import load_script

    return load_script("baselines/train.py")


@pytest.mark.rl
def test_ppo_beats_zero_control_on_linear_twin(tmp_path):
    """Known answer: PPO on RBCLinear-v0 (quadratic reward) with the hyperparameters of
    baselines/configs/RBCLinear-v0.yaml, trained for 30k steps (about 15-25 s on 2 busy
    cores), has a higher deterministic mean return than zero control over the same 16
    held-out initial states (seeds 10000-10015; typically 0.4-0.65 times zero's cost)."""
    train = _load_train_module()
    rec = train.train("RBCLinear-v0", "ppo", seed=0, out=tmp_path, progress=False, eval_episodes=16)
    ev = rec["evaluation"]
    assert ev["mean_return"] > ev["zero_control_mean_return"], ev
    assert (tmp_path / "model.zip").is_file() and (tmp_path / "vecnormalize.pkl").is_file()
