"""The RBC environments' own behaviour (tier 3 of the test tiers, docs/adding-a-plant.md).

Defaults, invalid arguments, divergence handling (also in a vector env), the steady-roll
start, its random phase, the mean of the action and clipping.  The API contract shared
by every registered id (check_env, seeding, pickling, VectorEnv == N single envs, bad
actions, ResetNeeded, rendering) is in test_env_contract.py.  Small grids keep the file fast.
"""

from __future__ import annotations

import re
from dataclasses import FrozenInstanceError

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import flowenvs  # noqa: F401  (registers the ids)
from flowenvs.envs.rbc import (
    RBCLinearEnv,
    RBCSuppress3DConfig,
    RBCSuppress3DEnv,
    RBCSuppressConfig,
    RBCSuppressEnv,
    RBCSuppressVectorEnv,
)
from flowenvs.physics.rbc import steady_rolls

# small grids per id (the contract of every registered id: test_env_contract.py)
SMALL = {
    "RBCSuppress-v0": dict(nx=16, nz=17, n_act=8, n_obs=8),
    "RBCSuppress3D-v0": dict(nx=8, nz=13, n_act=8, n_obs=8),
    "RBCLinear-v0": dict(nx=8, alpha_x=1.0, nz=13, n_act=8, n_obs=8),
}
SINGLE = {"RBCSuppress-v0": RBCSuppressEnv, "RBCSuppress3D-v0": RBCSuppress3DEnv, "RBCLinear-v0": RBCLinearEnv}


def small_env(env_id="RBCSuppress-v0", **kw):
    return SINGLE[env_id](**{**SMALL[env_id], **kw})


# ----------------------------------------------------------------------------- defaults
def test_default_spaces_and_config():
    env = gym.make("RBCSuppress-v0").unwrapped
    assert env.action_space.shape == (32,) and env.action_space.dtype == np.float32
    assert env.observation_space.shape == (3, 32)
    assert env.max_steps == 300 and env.params.nx == 64 and env.params.nz == 33
    env3 = gym.make("RBCSuppress3D-v0").unwrapped
    assert env3.action_space.shape == (16, 16)
    assert env3.observation_space.shape == (3, 16, 16)
    assert env3.params.alpha_y == 1.0 and env3.params.ny == 16 and env3.params.nz == 25
    assert RBCSuppress3DConfig(nx=64, ny=64).n_act == 32


# ----------------------------------------------------------------------------- vector env
def test_vector_divergence_and_autoreset():
    vec = RBCSuppressVectorEnv(num_envs=3, **SMALL["RBCSuppress-v0"])
    obs0, _ = vec.reset(seed=0)
    a = np.zeros(vec.action_space.shape, np.float32)
    obs1, *_ = vec.step(a)
    vec.plant.X[1] = np.nan
    obs2, rew, term, trunc, info = vec.step(a)
    np.testing.assert_array_equal(term, [False, True, False])
    assert not trunc.any()
    assert info["diverged"].tolist() == [False, True, False]
    assert info["diverged_reason"][1].startswith("the state is not finite") and info["diverged_reason"][0] == ""
    np.testing.assert_array_equal(obs2[1], obs1[1])  # last finite observation
    assert np.isfinite(obs2).all() and np.isfinite(rew).all()
    obs3, rew, term, trunc, info = vec.step(a)  # member 1 autoresets
    assert rew[1] == 0.0 and not term.any() and not trunc.any()
    assert info["time"][1] == 0.0 and info["time"][0] > 0.0
    assert vec.plant.is_finite().all()
    # back at the rolls (new noise, new phase): the same Fourier amplitudes on every plane
    amp = lambda o: np.abs(np.fft.rfft(o, axis=-1))  # noqa: E731
    np.testing.assert_allclose(amp(obs3[1]), amp(obs0[1]), atol=1e-4)
    assert not np.allclose(obs3[1], obs0[1], atol=1e-2)
    obs4, rew, term, *_ = vec.step(a)
    assert not term.any() and np.isfinite(obs4).all()


# ----------------------------------------------------------------------------- bad input
def test_unknown_kwargs_rejected():
    with pytest.raises(TypeError):
        RBCSuppressEnv(reynolds=100.0)
    with pytest.raises(TypeError):
        gym.make("RBCSuppress3D-v0", alpha_z=1.0)
    with pytest.raises(TypeError):
        RBCSuppressEnv(alpha_y=1.0)  # 3D-only argument


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(Ra=-1.0), "Ra"),
        (dict(nx=15), "nx"),
        (dict(nz=4), "nz"),
        (dict(dt=0.0), "dt"),
        (dict(scheme="rk4"), "scheme"),
        (dict(sensor_heights=(0.5, 1.2)), "sensor"),
        (dict(sensor_heights="0.2,0.5"), r"sensor_heights must be a non-empty sequence of heights in \(0, 1\), got '0.2,0.5'"),
        (dict(sensor_heights=()), "sensor_heights"),
        (dict(control_interval=0), "control_interval"),
        (dict(control_interval=2.5), "control_interval"),
        (dict(episode_time=0.0), "episode_time"),
        (dict(episode_time=1e-5), "episode_time"),
        (dict(theta_max=-1.0), "theta_max"),
        (dict(n_act=7), "n_act"),
        (dict(n_obs=2), "n_obs"),
        (dict(control_penalty=np.nan), "control_penalty"),
        (dict(noise=-1.0), "noise"),
        (dict(zero_mean_action="yes"), "zero_mean_action"),
        (dict(render_mode="human"), "render_mode"),
    ],
)
def test_invalid_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        RBCSuppressEnv(**kw)


# ----------------------------------------------------------------------------- divergence
def _nan(p):
    p.X[0, 3, p.nz + 5] = np.nan
    return lambda info: np.isnan(info["nu_lower"])


def _hot(p):
    p.X[0, :, p.nz + 1 : 2 * p.nz - 1] *= 80.0
    return lambda info: info["theta_rms"] > 10.0


def _fast(p):
    p.X[0, 1:, : p.nz] *= 12.0  # w 12 times larger: CFL about 1.3, theta still moderate
    return lambda info: info["cfl"] > 1.0 and info["theta_rms"] < 1.0


@pytest.mark.parametrize("corrupt, why", [(_nan, "^the state is not finite; theta_rms"),
                                          (_hot, "^theta_rms above max_theta_rms = 10 [(]or not finite[)]"),
                                          (_fast, "^CFL above 1 [(]or not finite[)]")], ids=["nan", "theta_rms", "cfl"])
def test_divergence_terminates(corrupt, why):
    env = small_env()
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape)
    obs1, info1 = env.step(a)[::4]
    assert info1["diverged_reason"] == ""
    criterion = corrupt(env.plant)
    obs2, rew, term, trunc, info = env.step(a)
    assert term and not trunc and info["diverged"] and criterion(info)
    assert re.search(why, info["diverged_reason"]), info["diverged_reason"]
    np.testing.assert_array_equal(obs2, obs1)
    assert np.isfinite(rew) and rew <= -(env.max_steps - 1) * max(1.0, env.initial_nusselt - 1.0) + 1e-12
    assert obs2 in env.observation_space
    with pytest.raises(ResetNeeded):
        env.step(a)
    obs, info = env.reset(seed=0)
    assert not info["diverged"] and np.isfinite(obs).all()


# ----------------------------------------------------------------------------- physics through the env
def test_zero_action_holds_steady_rolls():
    env = gym.make("RBCSuppress-v0")
    env.reset(seed=0)
    # the env converges the rolls on exactly the plant's x-modes: nx_roll = 2 ceil(32 / 3)
    nu_ref = steady_rolls(1.0e4, 7.0, 3.0, nz=33, nx=22).nusselt
    assert abs(env.unwrapped.initial_nusselt - nu_ref) < 1e-12
    a = np.zeros(env.action_space.shape, np.float32)
    for _ in range(20):
        obs, r, term, trunc, info = env.step(a)
        nu = 0.5 * (info["nu_lower"] + info["nu_upper"])
        assert abs(nu / nu_ref - 1.0) < 0.01
        assert abs(r + (nu - 1.0)) < 1e-12  # no control, no penalty
        assert not term and not trunc and info["cfl"] < 1.0


def test_below_onset_starts_from_conduction():
    env = small_env(Ra=1500.0)
    obs, info = env.reset(seed=0)
    assert env.initial_nusselt == 1.0
    assert abs(info["nu_lower"] - 1.0) < 1e-3 and np.abs(obs).max() < 1e-4


def test_clipping_is_counted_and_applied():
    env = small_env()
    ref = small_env()
    env.reset(seed=1)
    ref.reset(seed=1)
    a = np.zeros(env.action_space.shape)
    a[:4] = [2.0, -1.5, 1.0001, 1.0]  # three outside the box, one on its edge
    obs, r, _, _, info = env.step(a)
    obs_r, r_r, _, _, info_r = ref.step(np.clip(a, -1.0, 1.0))
    assert info["clipped"] == 3 and info_r["clipped"] == 0
    np.testing.assert_array_equal(obs, obs_r)
    assert r == r_r and info["control_norm"] == info_r["control_norm"] > 0


def test_mean_of_action():
    a = np.full(SMALL["RBCSuppress-v0"]["n_act"], 0.5)
    env = small_env(zero_mean_action=False)
    env.reset(seed=0)
    _, r, _, _, info = env.step(a)
    assert abs(env.plant.wall[0, 0].real - 0.75) < 1e-12  # the mean is applied
    assert abs(info["control_norm"] - 0.75) < 1e-12
    env0 = small_env()  # the default removes the mean
    env0.reset(seed=0)
    _, r0, _, _, info0 = env0.step(a)
    assert abs(env0.plant.wall[0, 0]) < 1e-12 and info0["control_norm"] < 1e-12
    assert info["nu_lower"] > info0["nu_lower"]  # a warmer lower wall raises its heat flux
    assert env0.observation_space.high.max() == 2.0 * (1.0 + 2.0 * 1.5)


def test_config_is_frozen_dataclass():
    cfg = RBCSuppressConfig()
    with pytest.raises(FrozenInstanceError, match="cannot assign to field 'Ra'"):
        cfg.Ra = 2.0
    assert cfg.n_steps == 300 and cfg.observation_shape == (3, 32)


# ----------------------------------------------------------------------------- random phase
def test_random_phase_shifts_the_rolls():
    kw = dict(nx=32, nz=17, noise=0.0)
    env = gym.make("RBCSuppress-v0", **kw)
    fixed = gym.make("RBCSuppress-v0", random_phase=False, **kw)
    o_fixed, _ = fixed.reset(seed=0)
    amp = lambda o: np.abs(np.fft.rfft(o, axis=-1))  # noqa: E731
    starts = []
    for s in range(3):
        o, info = env.reset(seed=s)
        np.testing.assert_allclose(amp(o), amp(o_fixed), rtol=1e-5, atol=1e-7)  # the same rolls
        assert info["nu_lower"] == pytest.approx(env.unwrapped.initial_nusselt, rel=1e-9)
        starts.append(o)
    assert not np.allclose(starts[0], starts[1], atol=1e-3)  # at another phase
    np.testing.assert_array_equal(env.reset(seed=1)[0], starts[1])  # reproducible
    np.testing.assert_array_equal(fixed.reset(seed=5)[0], o_fixed)  # no noise: identical
    # the phase is exactly a shift: fixed rolls shifted by s have Fourier phases exp(-i k s)
    c0 = np.fft.rfft(o_fixed[1])
    c1 = np.fft.rfft(starts[1][1])
    k = 3  # the rolls' wavenumber (3 pairs per box)
    shift = -np.angle(c1[k] / c0[k]) / k
    np.testing.assert_allclose(c1[2 * k], c0[2 * k] * np.exp(-2j * k * shift), atol=1e-6)


def test_random_phase_3d_draws_both_orientations():
    env = gym.make("RBCSuppress3D-v0", **SMALL["RBCSuppress3D-v0"])
    along_y = []
    for s in range(8):
        o, _ = env.reset(seed=s)
        mid = o[1]  # (y, x) on the mid plane
        along_y.append(bool(np.allclose(mid, mid[:, :1], atol=1e-4)))  # constant in x: rolls vary in y
    assert any(along_y) and not all(along_y)
