"""The multi-agent view: local windows, action assembly, reward mix, the PettingZoo
ParallelEnv and the SB3 shared-policy VecEnv."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401
from flowenvs.envs.multiagent import RBC_LOCAL_SCALE, LocalView
from repo_scripts import load_script

ROOT = Path(__file__).resolve().parents[1]


def _cfg(env_id, **kw):
    return gym.make(env_id, **kw).unwrapped.config


def test_windows_are_the_observation_seen_from_each_agent():
    cfg = _cfg("RBCSuppress-v0", nx=32, nz=17)
    view = LocalView(cfg, window=7, history=1)
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((2,) + cfg.observation_shape).astype(np.float32)
    w = view.windows(obs)
    assert w.shape == (2, 32, 3, 7)
    for j in (0, 5, 31):
        expect = np.roll(obs, 3 - j, axis=-1)[:, :, :7]
        np.testing.assert_array_equal(w[:, j], expect)
    # shift equivariance: the flow shifted by one point is seen by the next agent
    w1 = view.windows(np.roll(obs, 1, axis=-1))
    np.testing.assert_array_equal(w1[:, 1:], w[:, :-1])


def test_a_symmetric_window_is_the_window_folded_about_the_agent():
    """``symmetric``: per row the own reading, then the mean of the two readings 1, 2, 3 points away;
    the flow seen in a mirror about an agent gives that agent the same view."""
    cfg = _cfg("RBCSuppress-v0", nx=32, nz=17)
    full, sym = LocalView(cfg, window=7), LocalView(cfg, window=7, symmetric=True)
    assert sym.agent_obs_shape == (3, 4) and sym.settings()["symmetric"] is True
    obs = np.random.default_rng(0).standard_normal((2,) + cfg.observation_shape).astype(np.float32)
    w, s = full.windows(obs), sym.windows(obs)
    assert s.shape == (2, 32, 3, 4)
    np.testing.assert_array_equal(s[..., 0], w[..., 3])
    for p in (1, 2, 3):
        np.testing.assert_array_equal(s[..., p], 0.5 * (w[..., 3 - p] + w[..., 3 + p]))
    mirrored = np.roll(obs[..., ::-1], 11, axis=-1)  # x -> -x about agent 5: point 5 + o -> 5 - o
    np.testing.assert_array_equal(sym.windows(mirrored)[:, 5], s[:, 5])
    assert not np.array_equal(full.windows(mirrored)[:, 5], w[:, 5])
    with pytest.raises(ValueError, match="one horizontal direction"):
        LocalView(_cfg("RBCSuppress3D-v0", nx=8, nz=17), window=3, symmetric=True)
    with pytest.raises(ValueError, match="True or False"):
        LocalView(cfg, window=3, symmetric="yes")


def test_3d_windows_and_assembly_round_trip():
    cfg = _cfg("RBCSuppress3D-v0", nx=8, nz=17)
    view = LocalView(cfg, window=3)
    obs = np.arange(np.prod(cfg.observation_shape), dtype=np.float32).reshape((1,) + cfg.observation_shape)
    w = view.windows(obs)  # agents row-major (y, x)
    assert w.shape == (1, 64, 3, 3, 3)
    k = 2 * 8 + 5  # agent at y = 2, x = 5
    np.testing.assert_array_equal(w[0, k, :, 1, 1], obs[0, :, 2, 5])
    np.testing.assert_array_equal(w[0, k, :, 0, 2], obs[0, :, 1, 6])
    a = np.random.default_rng(1).uniform(-1, 1, (1, 64))
    np.testing.assert_array_equal(view.assemble(a), a.reshape(1, 8, 8))  # float64 actions stay float64
    a32 = view.assemble(a.astype(np.float32))
    assert a32.dtype == np.float32
    np.testing.assert_array_equal(a32, a.reshape(1, 8, 8).astype(np.float32))


def test_channel_upper_wall_is_mirrored():
    cfg = _cfg("ChannelDrag-v0")
    view = LocalView(cfg, window=5)
    n = cfg.n_act
    assert view.n_agents == 2 * n
    obs = np.zeros((1,) + cfg.observation_shape, dtype=np.float32)
    obs[0, 0] = 2.0  # laminar: +2 at the lower wall, -2 at the upper
    obs[0, 1] = -2.0
    c = view.centres(obs)[0, :, 0]
    np.testing.assert_array_equal(c, np.full(2 * n, 2.0))
    np.testing.assert_allclose(view.rewards(np.array([0.3]), obs), 0.5 * 0.3)  # local term 0 at laminar
    a = np.ones((1, 2 * n))
    env_a = view.assemble(a)[0]
    np.testing.assert_array_equal(env_a[0], 1.0)  # lower: blowing (+y)
    np.testing.assert_array_equal(env_a[1], -1.0)  # upper: blowing into the fluid is -y


def test_reward_mix_and_history():
    cfg = _cfg("RBCSuppress-v0", nx=32, nz=17)
    view = LocalView(cfg, history=3, local_weight=0.25)
    obs = np.random.default_rng(2).standard_normal((2,) + cfg.observation_shape).astype(np.float32)
    r = view.rewards(np.array([-1.0, -2.0]), obs)
    local = -RBC_LOCAL_SCALE * np.mean(obs.astype(np.float64) ** 2, axis=1)  # (2, 32)
    np.testing.assert_allclose(r, 0.75 * np.array([[-1.0], [-2.0]]) + 0.25 * local, rtol=1e-6)
    view.reset_history(obs)
    view.push(obs + 1)
    o = view.agent_obs()
    assert o.shape == (2, 32, 9, 33)
    np.testing.assert_allclose(o[:, :, 0:3], view.windows(obs + 1))  # newest first
    np.testing.assert_allclose(o[:, :, 3:6], view.windows(obs))
    np.testing.assert_allclose(o[:, :, 6:9], view.windows(obs))
    view.reset_history(obs + 5, members=[1])
    np.testing.assert_allclose(view.agent_obs()[0], o[0])
    np.testing.assert_allclose(view.agent_obs()[1, :, 0:3], view.windows(obs + 5)[1])


@pytest.mark.parametrize("bad", [dict(window=4), dict(window=0), dict(history=0), dict(local_weight=1.5)])
def test_bad_settings(bad):
    with pytest.raises(ValueError):
        LocalView(_cfg("RBCSuppress-v0", nx=32, nz=17), **bad)


def test_sensor_grid_must_match_actuators():
    with pytest.raises(ValueError, match="n_obs = n_act"):
        LocalView(_cfg("RBCSuppress-v0", nx=32, nz=17, n_obs=16))


@pytest.mark.parametrize(
    "env_id, kw",
    [("RBCSuppress-v0", dict(nx=32, nz=17, history=2)), ("RBCSuppress3D-v0", dict(nx=8, nz=17, window=3)),
     ("ChannelDrag-v0", dict(window=9))],
)
def test_parallel_api(env_id, kw):
    pytest.importorskip("pettingzoo")
    from pettingzoo.test import parallel_api_test

    from flowenvs.envs.pettingzoo import parallel_env

    parallel_api_test(parallel_env(env_id, **kw), num_cycles=10)


def test_parallel_env_steps_the_plant_like_the_single_env():
    pytest.importorskip("pettingzoo")
    from flowenvs.envs.pettingzoo import parallel_env

    pz = parallel_env("RBCSuppress-v0", nx=32, nz=17, local_weight=0.0)
    single = gym.make("RBCSuppress-v0", nx=32, nz=17)
    obs, _ = pz.reset(seed=3)
    o1, _ = single.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(3):
        a = rng.uniform(-1, 1, 32).astype(np.float32)
        obs, rew, term, trunc, info = pz.step({f"agent_{k}": a[k : k + 1] for k in range(32)})
        o1, r1, *_ = single.step(a)
        assert all(v == pytest.approx(r1, rel=1e-12) for v in rew.values())  # global reward only
        np.testing.assert_array_equal(obs["agent_0"][:, 16], o1[:, 0])  # agent 0 sits at x_0


def test_shared_policy_vec_env_rows_and_episode_end():
    pytest.importorskip("stable_baselines3")
    from flowenvs.envs.sb3 import SharedPolicyVecEnv

    venv = gym.make_vec("RBCSuppress-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        nx=32, nz=17, episode_time=0.006)  # 3 env steps
    env = SharedPolicyVecEnv(venv, window=5, history=2, local_weight=0.5)
    assert env.num_envs == 64 and env.observation_space.shape == (6, 5)
    env.seed(0)
    obs = env.reset()
    assert obs.shape == (64, 6, 5)
    for step in range(3):
        obs, rew, done, infos = env.step(np.zeros((64, 1), np.float32))
    assert done.all() and infos[0]["TimeLimit.truncated"]
    assert infos[0]["env_episode"]["l"] == 3 and "terminal_observation" in infos[5]
    # the terminal observation's newest window is the member's final reading
    assert not np.allclose(infos[0]["terminal_observation"], obs[0])


def test_process_vec_env_equals_one_process():
    pytest.importorskip("stable_baselines3")
    from flowenvs.envs.sb3 import ProcessVecEnv, SB3VecEnv

    def make():
        return SB3VecEnv(gym.make_vec("RBCSuppress-v0", num_envs=2, vectorization_mode="vector_entry_point",
                                      nx=16, nz=13, n_act=8, n_obs=8, episode_time=0.004))

    multi = ProcessVecEnv([make, make])
    try:
        assert multi.num_envs == 4
        multi.seed(7)
        one, two = make(), make()
        one.seed(7)
        two.seed(100_007)  # worker w gets seed + 100000 w
        o = multi.reset()
        np.testing.assert_array_equal(o, np.concatenate([one.reset(), two.reset()]))
        a = np.random.default_rng(0).uniform(-1, 1, (4, 8)).astype(np.float32)
        for _ in range(3):  # past an episode end (2 steps): the autoreset too
            o, r, d, infos = multi.step(a)
            o1, r1, d1, _ = one.step(a[:2])
            o2, r2, d2, _ = two.step(a[2:])
            np.testing.assert_array_equal(o, np.concatenate([o1, o2]))
            np.testing.assert_array_equal(r, np.concatenate([r1, r2]))
            np.testing.assert_array_equal(d, np.concatenate([d1, d2]))
        assert multi.get_attr("config")[0].nx == 16
    finally:
        multi.close()


def test_shared_policy_agent_drives_the_single_env(tmp_path):
    """A shared policy trained through baselines/train.py loads as a controller of the
    single-agent env and acts as the policy on every agent's local view."""
    pytest.importorskip("stable_baselines3")
    from pathlib import Path

    import yaml

    from flowenvs.controllers.sb3_agent import SB3Agent, SharedPolicyAgent

    root = Path(__file__).resolve().parents[1]
    train = load_script("baselines/train.py")
    cfg = yaml.safe_load((root / "baselines" / "configs" / "RBCSuppress-v0.yaml").read_text())
    cfg["ppo"].update(n_steps=4, batch_size=64, multiagent={"window": 3, "history": 2, "local_weight": 0.0})
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(cfg))
    kw = dict(nx=32, nz=13, episode_time=0.01)
    rec = train.train("RBCSuppress-v0", "ppo", timesteps=512, num_envs=2, out=tmp_path / "m", env_kwargs=kw,
                      config_path=path, progress=False, eval_episodes=2)
    assert rec["multiagent"]["history"] == 2 and rec["env_steps"] == 512 // 32
    env = gym.make("RBCSuppress-v0", **kw)
    agent = SB3Agent.load(tmp_path / "m", env=env)
    assert isinstance(agent, SharedPolicyAgent)
    obs, _ = env.reset(seed=0)
    a, _ = agent.predict(obs, episode_start=np.array([True]))
    # by hand: the local windows (history = the first reading twice), normalised, the policy
    view = LocalView(env.unwrapped.config, window=3, history=2)
    view.reset_history(obs[None])
    rows = agent.obs_normalizer.normalize_obs(view.agent_obs()[0])
    expect = agent.model.predict(rows, deterministic=True)[0].reshape(32)
    np.testing.assert_allclose(a, np.clip(expect, -1, 1), rtol=1e-6)
    with pytest.raises(ValueError, match="shared multi-agent policy"):
        SB3Agent.load(tmp_path / "m")


def test_local_gains_are_the_linear_policy_in_physical_units(tmp_path):
    """SharedPolicyAgent.local_gains of a linear shared policy (window 1) with weights w and
    bias b over observations normalised by mean m and variance s2: the action is
    w . (y - m) / sqrt(s2 + eps) + b, the wall temperature theta_max times it, so
    K = -w theta_max / sqrt(s2 + eps) exactly (the bias and the mean drop out); a law of window 3
    gives its stencil the same way, one gain per plane and point, oriented as the agent sees the
    points; a law with a history is refused."""
    pytest.importorskip("stable_baselines3")
    import torch

    import yaml

    from flowenvs.controllers.sb3_agent import SB3Agent

    train = load_script("baselines/train.py")
    cfg = yaml.safe_load((ROOT / "baselines" / "configs" / "RBCSuppress-v0.yaml").read_text())
    cfg["ppo"].update(n_steps=4, batch_size=64)
    (tmp_path / "w1.yaml").write_text(yaml.safe_dump(cfg))
    kw = dict(nx=32, nz=13, episode_time=0.01)
    train.train("RBCSuppress-v0", "ppo", timesteps=256, num_envs=2, out=tmp_path / "m", env_kwargs=kw,
                config_path=tmp_path / "w1.yaml", progress=False, eval_episodes=1)
    env = gym.make("RBCSuppress-v0", theta_max=0.75, **kw)  # another bound: the trained one (1.5) is kept
    agent = SB3Agent.load(tmp_path / "m", env=env)
    w, b = np.array([0.3, -0.8, 0.15]), 0.2
    with torch.no_grad():
        agent.model.policy.action_net.weight.copy_(torch.tensor(w[None], dtype=torch.float32))
        agent.model.policy.action_net.bias.fill_(b)
    rms = agent.obs_normalizer.obs_rms
    var = np.array([0.04, 0.25, 0.09])
    rms.mean, rms.var = np.array([0.01, -0.02, 0.03]).reshape(rms.mean.shape), var.reshape(rms.var.shape)
    expect = -w * 1.5 / np.sqrt(var + agent.obs_normalizer.epsilon)
    np.testing.assert_allclose(agent.local_gains(env), expect, rtol=1e-6)  # float64 (SB3Agent.affine_law)
    agent.use_affine = False
    np.testing.assert_allclose(agent.local_gains(env), expect, rtol=1e-4)  # through torch: float32
    agent.use_affine = True
    agent.model.policy.action_net.bias.data.fill_(1.0)
    with pytest.raises(ValueError, match="at the bound"):
        agent.local_gains(env)

    cfg = yaml.safe_load((ROOT / "baselines" / "configs" / "RBCSuppress-v0.yaml").read_text())
    cfg["ppo"].update(n_steps=4, batch_size=64, multiagent={"window": 3, "history": 1})
    (tmp_path / "w3.yaml").write_text(yaml.safe_dump(cfg))
    train.train("RBCSuppress-v0", "ppo", timesteps=256, num_envs=2, out=tmp_path / "w3", env_kwargs=kw,
                config_path=tmp_path / "w3.yaml", progress=False, eval_episodes=1)
    agent = SB3Agent.load(tmp_path / "w3", env=env)
    w3 = np.array([[0.1, 0.3, -0.05], [0.4, -0.8, 0.2], [0.0, 0.15, 0.6]])  # per plane: left, own, right point
    with torch.no_grad():
        agent.model.policy.action_net.weight.copy_(torch.tensor(w3.reshape(1, 9), dtype=torch.float32))
        agent.model.policy.action_net.bias.fill_(b)
    rms = agent.obs_normalizer.obs_rms
    var3 = np.array([[0.04, 0.05, 0.06], [0.25, 0.2, 0.3], [0.09, 0.1, 0.08]])
    rms.mean, rms.var = 0.01 * np.ones(rms.mean.shape), var3.reshape(rms.var.shape)
    # the stencil: K[i, 1 + o] the gain on plane i at o sensor points to the right of the agent's own
    np.testing.assert_allclose(agent.local_gains(env), -w3 * 1.5 / np.sqrt(var3 + agent.obs_normalizer.epsilon),
                               rtol=1e-6)
    cfg["ppo"]["multiagent"] = {"window": 3, "history": 2}
    (tmp_path / "h2.yaml").write_text(yaml.safe_dump(cfg))
    train.train("RBCSuppress-v0", "ppo", timesteps=256, num_envs=2, out=tmp_path / "h2", env_kwargs=kw,
                config_path=tmp_path / "h2.yaml", progress=False, eval_episodes=1)
    with pytest.raises(ValueError, match="not a static law"):
        SB3Agent.load(tmp_path / "h2", env=env).local_gains(env)


def test_a_stencil_law_grows_in_the_dns_as_its_linear_model_says(tmp_path):
    """A shared linear law of window 3 (each point reads its neighbours too) acts on the mode
    exp(i k x) with the gains sum_o K_o exp(i k o dx) (``stencil_gains``), complex for a stencil
    that is not symmetric: the DNS's late growth of Nu - 1 from small modes is twice the largest
    rate of ``ProportionalController.law_growth`` on the stencil (measured 6.330 against 6.336 per
    diffusion time at k = 8, Ra 1e4, 32 x 13), where the window-1 law of the same gains summed
    decays at -37.7."""
    pytest.importorskip("stable_baselines3")
    import torch

    import yaml

    from flowenvs.controllers import ProportionalController
    from flowenvs.controllers.sb3_agent import SB3Agent

    train, onset = load_script("baselines/train.py"), load_script("scripts/rbc_onset_map.py")
    cfg = yaml.safe_load((ROOT / "baselines" / "configs" / "RBCSuppress-v0.yaml").read_text())
    cfg["ppo"].update(n_steps=4, batch_size=64, multiagent={"window": 3, "history": 1})
    (tmp_path / "w3.yaml").write_text(yaml.safe_dump(cfg))
    kw = dict(nx=32, nz=13)
    train.train("RBCSuppress-v0", "ppo", timesteps=256, num_envs=2, out=tmp_path / "w3", env_kwargs=dict(kw, episode_time=0.01),
                config_path=tmp_path / "w3.yaml", progress=False, eval_episodes=1)
    env = gym.make("RBCSuppress-v0", Ra=1e4, initial_state="modes", init_amplitude=1e-6, episode_time=1.2, **kw)
    agent = SB3Agent.load(tmp_path / "w3", env=env)
    K = np.outer([12.1, 33.7, 13.3], [0.1, 0.3, 0.6])  # the designed window-1 law spread over the points
    rms = agent.obs_normalizer.obs_rms
    rms.mean, rms.var = np.zeros(rms.mean.shape), np.ones(rms.var.shape)
    with torch.no_grad():
        w = -K * np.sqrt(1.0 + agent.obs_normalizer.epsilon) / env.unwrapped.config.theta_max
        agent.model.policy.action_net.weight.copy_(torch.tensor(w.reshape(1, -1)))
        agent.model.policy.action_net.bias.fill_(0.0)
    np.testing.assert_allclose(agent.local_gains(env), K, rtol=1e-6)
    ks, sigma = ProportionalController.law_growth(env, K)
    assert 6.0 < sigma.max() < 6.7 and ks[np.argmax(sigma)] == 8.0, (sigma.max(), ks[np.argmax(sigma)])
    assert ProportionalController.law_growth(env, K.sum(axis=1))[1].max() < -30.0
    with pytest.raises(ValueError, match="odd window"):
        ProportionalController.law_growth(env, K[:, :2])
    r = onset.summarise(onset.episode(env, agent, seed=0))
    assert abs(r["growth_late"] / (2 * sigma.max()) - 1.0) < 0.005, (r["growth_late"], sigma.max())
    law = onset.learned_law(env, agent)  # the onset map's row of the law
    np.testing.assert_allclose(law["gains"], K, rtol=1e-6)
    assert law["sigma_linear"] == pytest.approx(sigma.max()) and "left, own, right" in law["detail"]


@pytest.mark.parametrize("name", ["ars9-ra45k-seed2", "ppo9-local-seed2"])
def test_affine_policies_act_in_float64(name):
    """A shipped linear law (ARS's linear policy; a PPO actor without hidden layers) acts in
    float64: the same actions as torch's float32 policy to float32 rounding, and on readings
    12 orders below those of the rolls the response ``W (y - m) / sqrt(s2 + eps)`` of the
    closed form, exactly, where torch's float32 arithmetic around the action at zero readings
    (0.7 of the bound for the ARS law) loses it."""
    pytest.importorskip("stable_baselines3")
    from flowenvs.benchmark import SHIPPED_MODELS
    from flowenvs.controllers.sb3_agent import SB3Agent

    env = gym.make("RBCSuppress-v0", Ra=1e4, initial_state="modes", sensor_heights=[0.1 * i for i in range(1, 10)])
    agent = SB3Agent.load(SHIPPED_MODELS / "RBCSuppress-v0" / name, env=env)
    W, b = agent.affine_law()
    assert W.shape == (1, 9) and W.dtype == np.float64
    obs, _ = env.reset(seed=0)
    a64 = agent.predict(obs)[0]
    agent.use_affine = False
    a32 = agent.predict(obs)[0]
    assert a64.dtype == np.float64 and a32.dtype == np.float32
    np.testing.assert_allclose(a64, a32, atol=3e-7)

    rms, eps = agent.obs_normalizer.obs_rms, agent.obs_normalizer.epsilon
    y = np.zeros(obs.shape, np.float32)
    y[4] = 1e-10  # the mid plane, uniform over the points
    expect = W[0, 4] * float(y[4, 0]) / np.sqrt(rms.var.ravel()[4] + eps)
    responses = []
    for affine in (True, False):
        agent.use_affine = affine
        agent.reset()
        zero = np.asarray(agent.predict(np.zeros_like(y))[0], dtype=float)
        agent.reset()
        responses.append(np.asarray(agent.predict(y)[0], dtype=float) - zero)
    np.testing.assert_allclose(responses[0], expect, rtol=1e-7)
    assert np.abs(responses[1] - expect).max() > 0.1 * abs(expect)


def test_a_policy_with_hidden_layers_acts_through_torch():
    """An MLP actor is not affine: no float64 law, its actions are SB3's (float32)."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from flowenvs.controllers.sb3_agent import SB3Agent
    from flowenvs.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env("RBCLinear-v0", num_envs=1)
    for arch, affine in (([8], False), ([], True)):
        agent = SB3Agent(PPO("MlpPolicy", venv, seed=0, policy_kwargs={"net_arch": {"pi": arch, "vf": [8]}}))
        assert (agent.affine_law() is not None) == affine
        obs = venv.reset()
        a = agent.predict(obs)[0]
        assert a.dtype == (np.float64 if affine else np.float32)
        np.testing.assert_allclose(a, agent.model.predict(obs, deterministic=True)[0], atol=3e-7)
    venv.close()


LEARN_STEPS = 1_600_000  # SB3 steps (32 agents x 8 members per plant step): 6.25e3 env steps
LEARN_FRACTION = 0.5  # of zero control's cost; found 0.40 (-95.9 against -240; 0.71 at half the budget)


@pytest.mark.rl
def test_shared_local_policy_learns_to_suppress_convection(tmp_path):
    """Known answer: PPO with the shared local linear policy of
    baselines/configs/RBCSuppress-v0.yaml, on a coarse grid and a short episode, lowers the
    cost of the rolls well below zero control's on held-out phases within a small budget
    (the static local law it converges to suppresses the rolls; docs/learners.md).  About
    30 s on 2 idle cores."""
    pytest.importorskip("stable_baselines3")
    train = load_script("baselines/train.py")
    kw = dict(nx=32, nz=17, episode_time=0.3)
    rec = train.train("RBCSuppress-v0", "ppo", timesteps=LEARN_STEPS, seed=0, out=tmp_path, env_kwargs=kw,
                      progress=False, eval_episodes=2)
    ev = rec["evaluation"]
    assert ev["mean_return"] > LEARN_FRACTION * ev["zero_control_mean_return"], ev


@pytest.mark.parametrize("env_id, kw", [("RBCSuppress-v0", dict(nx=32, nz=17)), ("RBCSuppress3D-v0", dict(nx=8, nz=13)),
                                        ("ChannelDrag-v0", {})])
def test_centres_are_the_middle_of_the_windows(env_id, kw):
    cfg = _cfg(env_id, **kw)
    view = LocalView(cfg, window=3)
    obs = np.random.default_rng(0).standard_normal((2,) + cfg.observation_shape).astype(np.float32)
    mid = view.windows(obs)[(Ellipsis,) + (1,) * len(view.spatial)]
    np.testing.assert_array_equal(view.centres(obs), mid)


def test_turbulent_channel_agents_see_every_row_of_their_wall_mirrored():
    # ChannelTurbulent-v0 names its rows (du/dy', dw/dy, v on the detection planes, per
    # wall).  The y-mirror of a flow (an exact symmetry of the channel) swaps the walls, so
    # the lower-wall agents of the mirrored flow must read what the upper-wall agents read
    # in the original: that fixes the sign of every row.
    env = gym.make("ChannelTurbulent-v0").unwrapped
    cfg = env.config
    view = LocalView(cfg, window=1, local_weight=1.0)
    assert view.agent_obs_shape == (3, 1, 1) and view.n_agents == 2 * cfg.n_obs**2
    obs, _ = env.reset(seed=3)
    plant, task = env.plant, env._task
    V, E = plant.V.copy(), plant.E.copy()
    Vm = -V[:, :, ::-1]
    Vm[:, 0] = -Vm[:, 0]  # mode 0 holds U' (even in y), not v
    plant.V[:], plant.E[:] = Vm, E[:, :, ::-1]
    mirrored = task.observe()
    c, cm = view.centres(obs[None]), view.centres(mirrored)
    n = cfg.n_obs**2
    assert np.abs(c).min(axis=(0, 1)).max() > 0  # non-trivial readings
    np.testing.assert_allclose(cm[:, :n], c[:, n:], rtol=0, atol=2e-5 * np.abs(c).max())
    np.testing.assert_allclose(cm[:, n:], c[:, :n], rtol=0, atol=2e-5 * np.abs(c).max())
    # the local reward is the local saving about the wall mean: it averages to zero per wall
    loc = view.rewards(np.zeros(1), obs[None])[0]
    np.testing.assert_allclose([loc[:n].mean(), loc[n:].mean()], 0.0, atol=1e-6)
    np.testing.assert_allclose(loc, -c[0, :, 0] / cfg.reference_drag, rtol=1e-6)
    # a uniform blowing of every agent is blowing into the fluid at both walls
    a = view.assemble(np.ones((1, 2 * n)))[0]
    assert (a[0] == 1.0).all() and (a[1] == -1.0).all()
