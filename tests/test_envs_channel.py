"""The channel environments' own behaviour (tier 3 of the test tiers, docs/adding-a-plant.md), and the physics
they must keep: check_env with the channel options, defaults, invalid arguments,
divergence handling (also in a vector env), clipping, the laminar fixed point and the
reward's energy bookkeeping.  The API contract shared by every registered id (check_env,
seeding, pickling, VectorEnv == N single envs, bad actions, ResetNeeded, rendering) is
in test_env_contract.py.  Small grids keep the file fast.
"""

from __future__ import annotations

import re
import pickle
import warnings
from dataclasses import FrozenInstanceError

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env

import flowenvs  # noqa: F401  (registers the ids)
from flowenvs.envs.channel import (
    INFO_KEYS,
    ChannelDrag3DConfig,
    ChannelDrag3DEnv,
    ChannelDragConfig,
    ChannelDragEnv,
    ChannelDragVectorEnv,
    ChannelLinearConfig,
    ChannelLinearEnv,
)
from flowenvs.physics.channel import FLUX
from flowenvs.registration import ENV_TABLE

# ChannelTurbulent-v0 (a turbulent start, no laminar fixed point) has its own tests: test_envs_turbulent.py
IDS = [e["id"] for e in ENV_TABLE if e["id"].startswith("Channel") and e["id"] != "ChannelTurbulent-v0"]
SMALL = {
    "ChannelDrag-v0": dict(nx=8, ny=17, n_act=8, n_obs=8, dt=0.02, control_interval=2),
    "ChannelDrag3D-v0": dict(nx=4, nz=4, ny=13, n_act=4, n_obs=4, dt=0.02, control_interval=2),
    "ChannelLinear-v0": dict(nx=8, ny=17, n_act=8, n_obs=8, dt=0.02, control_interval=2),
}
SINGLE = {"ChannelDrag-v0": ChannelDragEnv, "ChannelDrag3D-v0": ChannelDrag3DEnv, "ChannelLinear-v0": ChannelLinearEnv}
PERTURBED = dict(initial_state="perturbed", init_amplitude=0.02)


def small_env(env_id="ChannelDrag-v0", **kw):
    return SINGLE[env_id](**{**SMALL[env_id], **kw})


def random_actions(space, n, seed, scale=1.2):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-scale, scale, space.shape).astype(np.float32) for _ in range(n)]


# ----------------------------------------------------------------------------- check_env
@pytest.mark.parametrize("kw", [dict(walls="lower"), dict(walls="upper", observe_pressure=True), PERTURBED])
def test_check_env_options(kw):
    env = gym.make("ChannelDrag-v0", **SMALL["ChannelDrag-v0"], **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_default_spaces_and_config():
    env = gym.make("ChannelDrag-v0").unwrapped
    assert env.action_space.shape == (2, 32) and env.action_space.dtype == np.float32
    assert env.observation_space.shape == (2, 32) and env.observation_space.dtype == np.float32
    p = env.params
    assert (p.Re, p.alpha, p.nx, p.ny, p.ndim) == (2000.0, 0.5, 32, 65, 2)
    assert p.Lx == pytest.approx(4 * np.pi)
    assert env.max_steps == 1000 and env.control_dt == pytest.approx(0.1)
    assert env.n_act == 32 and env.a_max == 0.25
    env3 = gym.make("ChannelDrag3D-v0").unwrapped
    assert env3.action_space.shape == (2, 16, 16)
    assert env3.observation_space.shape == (2, 16, 16)
    p3 = env3.params
    assert (p3.nx, p3.nz, p3.ny, p3.beta, p3.ndim) == (16, 16, 41, 1.5, 3)
    assert env3.max_steps == 1000 and env3.control_dt == pytest.approx(0.1)
    assert ChannelDragConfig(walls="lower").action_shape == (32,)
    assert ChannelDrag3DConfig(walls="upper", observe_pressure=True, nx=32).observation_shape == (4, 16, 16)
    cfg = ChannelDragConfig()
    with pytest.raises(FrozenInstanceError, match="cannot assign to field 'Re'"):
        cfg.Re = 1.0
    assert cfg.reference_power == pytest.approx(8.0 / (3.0 * 2000.0))


# ----------------------------------------------------------------------------- determinism
@pytest.mark.parametrize("env_id", [i for i in IDS if i != "ChannelLinear-v0"])  # linear: no laminar start
def test_laminar_start_does_not_depend_on_seed(env_id):
    """(Seeded reproducibility of the perturbed start: test_env_contract.py.)"""
    lam = small_env(env_id)
    np.testing.assert_array_equal(lam.reset(seed=1)[0], lam.reset(seed=2)[0])


# ----------------------------------------------------------------------------- vector env
def test_vector_divergence_and_autoreset():
    vec = ChannelDragVectorEnv(num_envs=3, **SMALL["ChannelDrag-v0"], **PERTURBED)
    obs0, _ = vec.reset(seed=0)
    a = np.zeros(vec.action_space.shape, np.float32)
    obs1, *_ = vec.step(a)
    vec.plant.V[1] = np.nan
    obs2, rew, term, trunc, info = vec.step(a)
    np.testing.assert_array_equal(term, [False, True, False])
    assert not trunc.any()
    assert info["diverged"].tolist() == [False, True, False]
    np.testing.assert_array_equal(obs2[1], obs1[1])  # last finite observation
    assert np.isfinite(obs2).all() and np.isfinite(rew).all()
    obs3, rew, term, trunc, info = vec.step(a)  # member 1 autoresets
    assert rew[1] == 0.0 and not term.any() and not trunc.any()
    assert info["time"][1] == 0.0 and info["time"][0] > 0.0
    assert vec.plant.is_finite().all()
    fresh = ChannelDragEnv(**SMALL["ChannelDrag-v0"], **PERTURBED)
    assert np.abs(obs3[1] - fresh.reset(seed=0)[0]).max() > 0  # a new draw from member 1's stream
    obs4, rew, term, *_ = vec.step(a)
    assert not term.any() and np.isfinite(obs4).all() and np.isfinite(rew).all()


# ----------------------------------------------------------------------------- bad input
def test_unknown_kwargs_rejected():
    with pytest.raises(TypeError):
        ChannelDragEnv(reynolds=100.0)
    with pytest.raises(TypeError):
        gym.make("ChannelDrag3D-v0", gamma=1.0)
    with pytest.raises(TypeError):
        ChannelDragEnv(beta=1.0)  # 3D-only argument


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(Re=-1.0), "Re"),
        (dict(alpha=0.0), "alpha"),
        (dict(nx=15), "nx"),
        (dict(ny=9), "ny"),
        (dict(dt=0.0), "dt"),
        (dict(scheme="rk4"), "scheme"),
        (dict(walls="left"), "walls"),
        (dict(control_interval=0), "control_interval"),
        (dict(control_interval=2.5), "control_interval"),
        (dict(episode_time=0.0), "episode_time"),
        (dict(episode_time=1e-4), "episode_time"),
        (dict(a_max=-0.1), "a_max"),
        (dict(a_max=np.nan), "a_max"),
        (dict(n_act=7), "n_act"),
        (dict(n_obs=2), "n_obs"),
        (dict(observe_pressure="yes"), "observe_pressure"),
        (dict(initial_state="turbulent"), "initial_state"),
        (dict(init_amplitude=0.0), "init_amplitude"),
        (dict(reference_drag=0.0), "reference_drag"),
        (dict(max_cfl=-1.0), "max_cfl"),
        (dict(obs_bound=np.inf), "obs_bound"),
        (dict(divergence_penalty=-1.0), "divergence_penalty"),
        (dict(render_mode="human"), "render_mode"),
    ],
)
def test_invalid_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        ChannelDragEnv(**{**SMALL["ChannelDrag-v0"], **kw})


@pytest.mark.parametrize("kw, match", [(dict(beta=0.0), "beta"), (dict(nz=6.5), "nz"), (dict(nz=2), "nz")])
def test_invalid_arguments_3d(kw, match):
    with pytest.raises(ValueError, match=match):
        ChannelDrag3DEnv(**{**SMALL["ChannelDrag3D-v0"], **kw})


# ----------------------------------------------------------------------------- divergence
def _nan(p):
    p.V[0, 2, 5] = np.nan
    return lambda info: np.isnan(info["drag_end"])


def _fast(p):
    # a fast zero-flux mean flow without wall shear: |U'| <= 300, CFL about 3.8
    p.V[0, 0] = 300.0 * (1 - p.y**2) ** 2 * (1 - 7 * p.y**2)
    return lambda info: info["cfl"] > 3.0 and np.abs(info["drag_end"]) < 100


def _wild(p):
    # a slow zero-flux mean flow with a wall shear of 160 > obs_bound, CFL about 0.25
    p.V[0, 0] = 20.0 * (1 - p.y**2) * (5 * p.y**2 - 1)
    return lambda info: info["cfl"] < 3.0


@pytest.mark.parametrize("corrupt, why", [(_nan, "not finite"), (_fast, "^CFL above max_cfl = 3 "),
                                          (_wild, "^a sensor reading outside [+]-100 ")], ids=["nan", "cfl", "obs_bound"])
def test_divergence_terminates(corrupt, why):
    env = small_env(obs_bound=100.0, **PERTURBED)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape)
    obs1, info1 = env.step(a)[::4]
    assert info1["diverged_reason"] == ""
    criterion = corrupt(env.plant)
    obs2, rew, term, trunc, info = env.step(a)
    assert term and not trunc and info["diverged"] and criterion(info)
    assert re.search(why, info["diverged_reason"]), info["diverged_reason"]
    np.testing.assert_array_equal(obs2, obs1)
    assert rew == -env.config.divergence_penalty * (env.max_steps - 1)
    assert obs2 in env.observation_space
    with pytest.raises(ResetNeeded):
        env.step(a)
    obs, info = env.reset(seed=0)
    assert not info["diverged"] and np.isfinite(obs).all()


# ----------------------------------------------------------------------------- physics through the env
@pytest.mark.parametrize("env_id", [i for i in IDS if i != "ChannelLinear-v0"])  # linear: no laminar start
def test_zero_action_keeps_laminar_drag(env_id):
    kw = {} if env_id == "ChannelDrag-v0" else SMALL[env_id]
    env = gym.make(env_id, **kw)
    obs, info = env.reset(seed=0)
    a = np.zeros(env.action_space.shape, np.float32)
    for _ in range(10 if env_id == "ChannelDrag-v0" else 5):
        obs, r, term, trunc, info = env.step(a)
        assert abs(info["drag"] - 2.0) < 1e-10 and abs(info["drag_end"] - 2.0) < 1e-10
        assert abs(info["delta_drag"]) < 1e-10
        assert abs(r) < 1e-12 and abs(info["p_input"]) < 1e-15 and np.isnan(info["efficiency"])
        assert info["p_pump"] == pytest.approx(8.0 / 6000.0, rel=1e-12)
        assert not term and not trunc and info["cfl"] < 0.05
    np.testing.assert_allclose(obs[0], 2.0, atol=1e-10)
    np.testing.assert_allclose(obs[1], -2.0, atol=1e-10)


def test_observation_holds_wall_shear_and_pressure():
    env = small_env(observe_pressure=True, **PERTURBED)
    env.reset(seed=4)
    obs, _, _, _, info = env.step(random_actions(env.action_space, 1, 3, scale=1.0)[0])
    wall = env.plant.wall_observations(n_obs=8)
    np.testing.assert_allclose(obs[:2], wall["shear_x"][0], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(obs[2:], wall["pressure"][0], rtol=1e-6, atol=1e-7)
    # the mean of the shear rows is the drag (end of step)
    assert 0.5 * (obs[0].mean() - obs[1].mean()) == pytest.approx(info["drag_end"], rel=1e-6)


@pytest.mark.parametrize("walls", ["both", "lower", "upper"])
def test_actuation_zero_net_flux_and_walls(walls):
    env = small_env(walls=walls)
    env.reset(seed=0)
    a = np.full(env.action_space.shape, 0.7)  # a uniform part, removed
    a[..., :3] = [-0.2, 1.0, 0.3]
    env.step(a)
    vw = env.plant.wall_field(env.plant.wall_velocity(), 8)[0]  # (2, 8)
    np.testing.assert_allclose(vw.mean(axis=-1), 0.0, atol=1e-15)
    zigzag = (-1.0) ** np.arange(8)
    for i, name in enumerate(("lower", "upper")):
        if walls in ("both", name):
            a_i = a[i] if walls == "both" else a
            # the applied values are a_max * (action - its mean - its actuator-Nyquist part)
            expect = a_i - a_i.mean() - np.mean(a_i * zigzag) * zigzag
            np.testing.assert_allclose(vw[i], 0.25 * expect, atol=1e-14)
        else:
            np.testing.assert_allclose(vw[i], 0.0, atol=1e-13)  # the solver's round-off


def test_clipping_is_counted_and_applied():
    env, ref = small_env(**PERTURBED), small_env(**PERTURBED)
    env.reset(seed=1)
    ref.reset(seed=1)
    a = np.zeros(env.action_space.shape)
    a[0, :4] = [2.0, -1.5, 1.0001, 1.0]  # three outside the box, one on its edge
    a[1, 5] = -7.0
    obs, r, _, _, info = env.step(a)
    obs_r, r_r, _, _, info_r = ref.step(np.clip(a, -1.0, 1.0))
    assert info["clipped"] == 4 and info_r["clipped"] == 0
    np.testing.assert_array_equal(obs, obs_r)
    assert r == r_r and info["p_input"] == info_r["p_input"]


def test_reward_is_the_net_power_saving():
    """r = (P_ref - P_pump - P_input) / P_ref with the step means."""
    env = small_env(**PERTURBED)
    env.reset(seed=2)
    P_ref = FLUX * 2.0 / env.config.Re
    t = 0.0
    for a in random_actions(env.action_space, 5, 7, scale=1.0):
        _, r, _, _, info = env.step(a)
        assert info["p_pump"] == pytest.approx(FLUX * info["drag"] / env.config.Re, rel=1e-14)
        assert r == pytest.approx((P_ref - info["p_pump"] - info["p_input"]) / P_ref, rel=1e-12, abs=1e-12)
        assert r == info["net_saving"]
        assert info["efficiency"] == pytest.approx((P_ref - info["p_pump"]) / info["p_input"], rel=1e-12)
        t += env.control_dt
    assert info["time"] == pytest.approx(t, rel=1e-12)


def test_energy_balance_input_equals_wall_pressure_work():
    """For a smooth wall motion (a travelling wave updated every solver step) the step mean
    P_input of the energy balance equals the work of the wall pressure, <(p_w + v_w^2/2) v_w>,
    of :meth:`ChannelPlant.actuation_power` (which needs ny = 65 to resolve the wall's
    Stokes layer; it is off by tens of per cent at ny = 33)."""
    from flowenvs.controllers.travelling_wave import TravellingWave

    env = ChannelDragEnv(nx=8, ny=65, n_act=8, n_obs=8, dt=0.01, control_interval=1)
    tw = TravellingWave.from_env(env, amplitude=0.05, speed=-2.0)
    obs, _ = env.reset(seed=0)
    bal, wall = [], []
    for k in range(700):
        a, _ = tw.predict(obs, episode_start=np.array([k == 0]))
        obs, _, _, _, info = env.step(a)
        if k >= 200:
            bal.append(info["p_input"])
            wall.append(env.plant.actuation_power()[0])
    assert np.mean(bal) > 0
    assert np.mean(bal) == pytest.approx(np.mean(wall), rel=5e-3)


def test_hold_average_drag_is_the_mean_of_the_solver_steps():
    env = small_env(control_interval=4, **PERTURBED)
    env.reset(seed=0)
    p = env.plant
    a = random_actions(env.action_space, 1, 0, scale=1.0)[0]
    D = [p.drag()[0]]
    clone = pickle.loads(pickle.dumps(env))
    cp = clone.plant
    wall = cp.wall_from_values(clone._task.parse_actions(a, batched=False)[0])
    for j in range(4):
        cp.step(wall if j == 0 else None)
        D.append(cp.drag()[0])
    _, _, _, _, info = env.step(a)
    trap = (0.5 * D[0] + sum(D[1:4]) + 0.5 * D[4]) / 4
    assert info["drag"] == pytest.approx(trap, rel=1e-13)
    assert info["drag_end"] == pytest.approx(D[4], rel=1e-13)


def test_info_keys():
    env = small_env()
    _, info = env.reset(seed=0)
    assert set(info) == set(INFO_KEYS) | {"clipped", "diverged", "diverged_reason"}
    assert isinstance(info["clipped"], int) and isinstance(info["diverged"], bool)


# ----------------------------------------------------------------------------- linear twin
def test_linear_defaults_and_quadratic_reward():
    env = gym.make("ChannelLinear-v0").unwrapped
    cfg = env.config
    assert isinstance(cfg, ChannelLinearConfig) and env.plant.linear
    assert cfg.reward == "quadratic" and cfg.initial_state == "perturbed"
    assert (cfg.Re, cfg.alpha, cfg.nx, cfg.ny, env.max_steps) == (8000.0, 1.0, 16, 49, 100)
    _, info = env.reset(seed=0)
    assert set(info) == set(INFO_KEYS) | {"kinetic_energy", "control_norm", "clipped", "diverged", "diverged_reason"}
    assert info["drag"] == 2.0 and info["p_input"] == 0.0
    a = np.full(env.action_space.shape, 0.5)
    a[:, ::2] = -0.5
    _, r, *_, info = env.step(a)
    E0 = env._task.energy0[0]
    vw2 = np.mean(env.plant.wall_field(env.plant.wall_velocity(), 64)[0] ** 2)
    assert r == pytest.approx(-(info["kinetic_energy"] / E0 + cfg.control_penalty * vw2 / cfg.a_max**2), rel=1e-10)
    assert info["control_norm"] ** 2 == pytest.approx(vw2, rel=1e-10)
    assert info["drag"] == pytest.approx(2.0, abs=1e-12)


def test_linear_zero_action_follows_the_linear_model():
    """Zero action: the env's state after T = 40 is exp(A T) of its start, A the
    Orr-Sommerfeld operator of each mode (osm.os_system); energy to the time error."""
    import scipy.linalg as sl

    from flowenvs.linear import orr_sommerfeld as osm
    from flowenvs.physics.channel import ChannelPlant

    env = ChannelLinearEnv(episode_time=40.0)
    _, info = env.reset(seed=3)
    p = env.plant
    V0 = p.V.copy()
    for _ in range(40):
        _, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
    assert trunc and not term
    Vp = np.zeros_like(V0)
    for m in range(1, p.n_modes):
        if not np.any(V0[0, m]):
            continue
        A, Z = osm.os_system(p.kx[m], 8000.0, 0.0, n=p.ny, squire=False)[0].reduced(0)
        z0 = np.linalg.lstsq(Z, V0[0, m], rcond=None)[0]
        Vp[0, m] = Z @ (sl.expm(A * p.t[0]) @ z0)
    q = ChannelPlant(p.params, linear=True)
    q.reset(Vp)
    assert info["kinetic_energy"] == pytest.approx(q.kinetic_energy()[0], rel=2e-3)
    assert np.abs(p.V - Vp).max() < 2e-2 * np.abs(Vp).max()
    # the stable part of the start decays first (the TS wave k = 1 grows only later)
    assert info["kinetic_energy"] < 0.5 * env._task.energy0[0]


def test_linear_agents_run():
    from flowenvs.cli import make_agent
    from flowenvs.controllers.travelling_wave import TravellingWave

    env = ChannelLinearEnv(episode_time=10.0)
    for agent in (make_agent("zero", env), TravellingWave.from_env(env, amplitude=0.01, alpha=1.0)):
        obs, _ = env.reset(seed=1)
        start, ret, done = True, 0.0, False
        while not done:
            a = agent.act(obs[None], np.array([start]))[0]
            obs, r, term, trunc, info = env.step(a)
            ret, start, done = ret + r, False, term or trunc
        assert np.isfinite(ret) and not term


@pytest.mark.parametrize(
    "cls, kw, match",
    [
        (ChannelLinearEnv, dict(linear=False), "linear must be True"),
        (ChannelLinearEnv, dict(reward="power"), "reward='power' is constant"),
        (ChannelLinearEnv, dict(initial_state="laminar"), "initial_state='laminar'"),
        (ChannelDragEnv, dict(linear=True), "reward='power' is constant"),
        (ChannelDragEnv, dict(reward="quadratic"), "reward='quadratic' scales"),
        (ChannelDragEnv, dict(reward="lqr"), "reward must be one of"),
        (ChannelDragEnv, dict(linear=1), "linear must be a bool"),
        (ChannelDragEnv, dict(reward="quadratic", initial_state="perturbed", control_penalty=-1.0), "control_penalty"),
    ],
)
def test_invalid_linear_arguments(cls, kw, match):
    with pytest.raises(ValueError, match=match):
        cls(**{**SMALL["ChannelDrag-v0"], **kw})
