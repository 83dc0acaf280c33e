"""The linear twin ``RBCLinear-v0`` and the config fields behind it (``linear``, ``reward``,
``initial_state``, ``init_amplitude``) on the RBC envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401  (registers the ids)
from flowenvs.controllers import LQGController, ZeroController
from flowenvs.envs.rbc import RBCLinearConfig, RBCLinearEnv, RBCSuppress3DEnv, RBCSuppressEnv
from flowenvs.linear.rbc import growth_rate

TWIN = dict(nx=4, alpha_x=3.0, nz=17, n_act=4, n_obs=4, episode_time=0.05)  # RBCLinear-v0's box


def test_defaults():
    env = gym.make("RBCLinear-v0").unwrapped
    cfg = env.config
    assert isinstance(cfg, RBCLinearConfig)
    assert cfg.linear and cfg.reward == "quadratic" and cfg.initial_state == "modes"
    assert (cfg.Ra, cfg.alpha_x, cfg.nx, cfg.nz, cfg.n_act, cfg.n_obs) == (1e4, 3.0, 4, 17, 4, 4)
    assert env.max_steps == 25 and env.plant.linear
    assert env.action_space.shape == (4,) and env.observation_space.shape == (3, 4)
    assert env.initial_nusselt == 1.0


def test_reset_is_a_seeded_eigenmode_combination():
    env = RBCLinearEnv()
    obs, info = env.reset(seed=0)
    assert abs(info["theta_rms"] - 1e-2) < 1e-12
    assert info["nu_lower"] == 1.0 and info["nu_upper"] == 1.0
    X0 = env.plant.X.copy()
    env.reset(seed=0)
    np.testing.assert_array_equal(env.plant.X, X0)
    env.reset(seed=1)
    assert not np.allclose(env.plant.X, X0)
    # only the k = 3 mode is excited, and the start grows at the leading growth rate
    assert np.all(X0[0, 0] == 0) and np.any(X0[0, 1] != 0)
    sigma = growth_rate(1e4, 7.0, 3.0, nz=17).real
    a = np.zeros(env.action_space.shape)
    env.reset(seed=0)
    rms = []
    for _ in range(10):
        rms.append(env.step(a)[4]["theta_rms"])
    rate = np.log(rms[-1] / rms[-2]) / env.control_dt
    assert abs(rate / sigma - 1.0) < 2e-3, (rate, sigma)


def test_quadratic_reward_formula():
    env = RBCLinearEnv(control_penalty=0.5)
    env.reset(seed=2)
    a = np.array([0.3, -0.2, 0.1, 0.05], dtype=np.float32)
    _, r, _, _, info = env.step(a)
    expected = -(info["theta_rms"] ** 2 + 0.5 * info["control_norm"] ** 2) / 1e-4
    assert abs(r - expected) < 1e-9 * abs(expected) and info["control_norm"] > 0


def test_log_quadratic_reward_reads_the_growth_rate_on_every_scale():
    """``reward="log_quadratic"``: -ln of the quadratic cost's square root.  With no control
    the twin's start grows at the leading eigenvalue, so r_n = -sigma t_n; the linear plant
    gives the same rewards from rms 1e-2 and 1e-6; with a control penalty r = -ln(-r_quad) / 2
    on the same trajectory; a divergence costs ln(max_theta_rms / rms_0) per step left."""
    sigma = growth_rate(1e4, 7.0, 3.0, nz=17).real
    zero = np.zeros(4)
    runs = {}
    for amp in (1e-2, 1e-6):
        env = RBCLinearEnv(reward="log_quadratic", control_penalty=0.0, init_amplitude=amp)
        env.reset(seed=3)
        runs[amp] = np.array([env.step(zero)[1] for _ in range(10)])
    r = runs[1e-2]
    np.testing.assert_allclose(runs[1e-6], r, rtol=1e-12)
    assert np.all(np.diff(r) < 0)  # a growing start costs more at every step
    rate = -(r[-1] - r[-2]) / env.control_dt
    assert abs(rate / sigma - 1.0) < 1e-3, (rate, sigma)  # 2.5e-4 here
    assert abs(-r[-1] / (10 * env.control_dt) / sigma - 1.0) < 2e-3  # 6.6e-4: the start-up steps

    a = np.array([0.3, -0.2, 0.1, 0.05], dtype=np.float32)
    out = {}
    for reward in ("quadratic", "log_quadratic"):
        env = RBCLinearEnv(reward=reward, control_penalty=0.5)
        env.reset(seed=2)
        out[reward] = [env.step(a)[1] for _ in range(3)]
    np.testing.assert_allclose(out["log_quadratic"], -0.5 * np.log(-np.array(out["quadratic"])), rtol=1e-12)

    env = RBCLinearEnv(reward="log_quadratic")
    env.reset(seed=0)
    env.step(zero)
    env.plant.X[0] *= 200.0  # theta rms 2 > max_theta_rms = 1
    _, r, term, _, info = env.step(zero)
    assert term and info["diverged"]
    assert r == pytest.approx(-(env.max_steps - 1) * np.log(1.0 / 1e-2))


def test_small_amplitude_dns_follows_linear_twin():
    """The twin property: the nonlinear DNS from the same tiny start, under the same tiny
    actions, agrees with the linear plant to the size of the neglected quadratic terms."""
    amp = 1e-7
    kw = dict(TWIN, init_amplitude=amp, initial_state="modes", reward="quadratic", noise=0.0)
    lin = RBCLinearEnv(**kw)
    dns = RBCSuppressEnv(**kw)
    assert not dns.plant.linear and lin.plant.linear
    o1, _ = lin.reset(seed=4)
    o2, _ = dns.reset(seed=4)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = (amp * 30 * rng.standard_normal(lin.action_space.shape)).astype(np.float32)
        o1, r1, *_ = lin.step(a)
        o2, r2, *_ = dns.step(a)
        scale = np.abs(o1).max()
        assert np.abs(o1 - o2).max() < 1e-5 * scale
        assert abs(r1 - r2) < 1e-5 * abs(r1)


def test_linear_divergence_cost():
    env = RBCLinearEnv()
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape)
    env.step(a)
    env.plant.X[0] *= 200.0  # theta rms 2 > max_theta_rms = 1
    _, r, term, trunc, info = env.step(a)
    assert term and not trunc and info["diverged"]
    assert r == pytest.approx(-(env.max_steps - 1) * 1.0**2 / 1e-4)


def test_modes_start_3d_is_real_and_scaled():
    env = RBCSuppress3DEnv(nx=8, nz=13, n_act=8, n_obs=8, linear=True, reward="quadratic", noise=0.0)
    obs, info = env.reset(seed=0)
    assert abs(info["theta_rms"] - 1e-2) < 1e-12 and np.isfinite(obs).all()
    p = env.plant
    X = p.spectral(p.X)
    back = p.fourier.to_spectral(p.fourier.to_physical(X, padded=False), padded=False)
    np.testing.assert_allclose(back, X, atol=1e-15)  # a real field (Hermitian kx = 0 column)


def test_nonlinear_env_with_quadratic_reward_and_modes():
    env = RBCSuppressEnv(nx=16, nz=17, n_act=8, n_obs=8, reward="quadratic", noise=0.0)
    _, info = env.reset(seed=0)
    e0 = env._task.energy0
    assert e0 == pytest.approx(info["theta_rms"] ** 2, rel=1e-12)  # the rolls' energy (a shift keeps it)
    _, r, *_ = env.step(np.zeros(env.action_space.shape))
    assert -1.1 < r < -0.9
    env2 = RBCSuppressEnv(nx=16, nz=17, n_act=8, n_obs=8, initial_state="modes")
    _, info2 = env2.reset(seed=0)
    assert abs(info2["theta_rms"] - 1e-2) < 1e-6 and env2.initial_nusselt == 1.0


@pytest.mark.parametrize(
    "cls, kw, match",
    [
        (RBCSuppressEnv, dict(linear=True), "reward='nusselt'"),
        (RBCSuppressEnv, dict(linear=True, reward="quadratic", initial_state="rolls"), "initial_state='rolls'"),
        (RBCSuppressEnv, dict(linear="yes"), "linear"),
        (RBCSuppressEnv, dict(reward="drag"), "reward"),
        (RBCSuppressEnv, dict(initial_state="noise"), "initial_state"),
        (RBCSuppressEnv, dict(init_amplitude=0.0), "init_amplitude"),
        (RBCLinearEnv, dict(linear=False), "linear must be True"),
        (RBCLinearEnv, dict(reward="nusselt"), "reward='nusselt'"),
    ],
)
def test_invalid_linear_arguments(cls, kw, match):
    with pytest.raises(ValueError, match=match):
        cls(**kw)


def _batched_return(agent, n=4, seed=100):
    venv = gym.make_vec("RBCLinear-v0", num_envs=n, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=seed)
    ret = np.zeros(n)
    start = np.ones(n, dtype=bool)
    for _ in range(venv.max_steps):
        a, _ = agent.predict(obs, episode_start=start)
        start[:] = False
        obs, r, term, trunc, _ = venv.step(a)
        ret += r
        assert not term.any()
    assert trunc.all()
    return ret.mean()


def test_lqg_beats_zero_control_on_linear_twin():
    env = gym.make("RBCLinear-v0")
    zero = _batched_return(ZeroController.from_env(env))
    ctrl = _batched_return(LQGController.from_env(env))
    assert ctrl > zero, (ctrl, zero)
    assert ctrl > 0.5 * zero  # it holds the growing mode: about 0.3 times the cost of zero control
