"""The static local law designed on the linear model (``ProportionalController.local_design``,
``linear.rbc_design.design_local_law``): the closed forms of the design, and the DNS against
the linear prediction at Ra 1.5e4 (the designed law holds conduction where the learners' law
(10, 30, 12) does not) and at 3e4 (no law of the class found is stable: it grows at twice its
linear rate)."""

from __future__ import annotations

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401
from flowenvs.controllers import ProportionalController
from flowenvs.linear.rbc_design import design_local_law, design_stencil_law, local_law_growth, stencil_gains
from repo_scripts import load_script


def _scalar(a, b, c):
    """A one-state model x+ = a x + b u, y = c x (the design reads only A, B, C)."""
    return SimpleNamespace(A=np.array([[a]]), B=np.array([[b]]), C=np.array([[c]]))


def test_local_law_design_closed_form():
    """Two scalar loops |1.2 - g| and |1.1 - 0.5 g|: the minimax gain is g = 2.3 / 1.5, where
    both are 1/3 (growth log(1/3) / dt); the growth of a given gain is log|a - b g c| / dt."""
    dt = 0.01
    ms = [_scalar(1.2, 1.0, 1.0), _scalar(1.1, 0.5, 1.0)]
    assert np.allclose(local_law_growth(ms, [0.5], dt), np.log([0.7, 0.85]) / dt, rtol=1e-12)
    d = design_local_law(ms, dt, starts=[(1.0,)], maxiter=400)
    assert abs(d.gains[0] - 2.3 / 1.5) < 2e-2
    assert abs(d.sigma_max - np.log(1 / 3) / dt) < 0.05 * abs(np.log(1 / 3) / dt)
    with pytest.raises(ValueError, match="each start needs 1 gains"):
        design_local_law(ms, dt, starts=[(1.0, 2.0)])
    with pytest.raises(ValueError, match="one-input model with 2 outputs"):
        local_law_growth(ms, [1.0, 2.0], dt)


def test_stencil_law_design_closed_form():
    """Three loops ``x+ = a_j x + u`` at ``k dx = 0, pi/2, pi`` (a = 2, 1, 0), each with a pole 0.5
    that no gain moves: no single gain holds all three (the best, g = 1, leaves |1 - g| = 1 at
    the two outer loops: growth 0), the symmetric stencil ``[s, c, s]`` (gains ``c + 2 s cos(k dx)``
    = 2, 1, 0 at c = 1, s = 1/2) brings all three to the floor ``log(0.5) / dt``."""
    dt, dx = 0.01, 1.0
    ks = np.array([0.0, np.pi / 2, np.pi])
    ms = [SimpleNamespace(A=np.diag([a, 0.5]), B=np.array([[1.0], [0.0]]), C=np.array([[1.0, 0.0]])) for a in (2.0, 1.0, 0.0)]
    one = design_local_law(ms, dt, starts=[(0.3,)])
    assert abs(one.sigma_max) < 0.5  # 0 at g = 1
    d = design_stencil_law(ms, ks, dx, dt, 3, starts=[one.gains])
    assert d.gains.shape == (1, 3) and d.gains[0, 0] == d.gains[0, 2]
    assert abs(d.sigma_max - np.log(0.5) / dt) < 1e-6 * abs(np.log(0.5) / dt)
    g = stencil_gains(d.gains, ks, dx)[:, 0]
    assert np.all(np.abs(np.array([2.0, 1.0, 0.0]) - g) <= 0.5 + 1e-9)
    np.testing.assert_allclose(d.sigma, local_law_growth(ms, stencil_gains(d.gains, ks, dx), dt))
    with pytest.raises(ValueError, match="odd window of at least 3"):
        design_stencil_law(ms, ks, dx, dt, 2, starts=[one.gains])
    with pytest.raises(ValueError, match="each start needs 1 gains"):
        design_stencil_law(ms, ks, dx, dt, 3, starts=[np.zeros((1, 5))])


def test_a_stencil_law_acts_on_the_neighbours():
    """``ProportionalController`` with a stencil ``(planes, 3)`` (2D, sensor points on the actuator
    points): the wall temperature at x_j is ``-sum_i,o K[i, 1 + o] theta(x_{j + o}, z_i)`` (its
    growth in the DNS against ``law_growth``: tests/test_multiagent.py's learned stencil and the
    designed one below); an even window or sensors off the actuator points are refused."""
    kw = dict(nx=32, nz=13)
    env = gym.make("RBCSuppress-v0", Ra=1e4, initial_state="modes", **kw)
    K = np.outer([12.1, 33.7, 13.3], [0.1, 0.3, 0.6])
    law = ProportionalController.from_env(env, gains=K)
    obs = np.random.default_rng(0).standard_normal((2,) + env.observation_space.shape)
    theta_c = -(K[:, 0] @ np.roll(obs, 1, axis=-1) + K[:, 1] @ obs + K[:, 2] @ np.roll(obs, -1, axis=-1))
    np.testing.assert_allclose(law.act(obs, None) * env.unwrapped.config.theta_max, theta_c, rtol=1e-12)
    with pytest.raises(ValueError, match="odd window"):
        ProportionalController.from_env(env, gains=K[:, :2])
    with pytest.raises(ValueError, match="n_obs = n_act"):
        ProportionalController.local_design(gym.make("RBCSuppress-v0", n_obs=16, **kw), window=3)


def test_a_designed_symmetric_stencil_holds_2e4_faster_than_the_window_1_law():
    """``local_design(env, window=3)`` at Ra 2e4 (32 x 17, 32 actuators, dt 4e-4, 5 steps per env
    step; models of the plant's nz): from the window-1 design (-1.4 per diffusion time) the
    symmetric stencil reaches -7.3, its neighbour gains a tenth of the own-point ones; the DNS
    from rms theta 1e-3 under it ends at Nu - 1 = 7.9e-12 after 1.2 diffusion times, where the
    window-1 law's rate alone would leave some 4e-8.  About 50 s."""
    onset = load_script("scripts/rbc_onset_map.py")
    env = gym.make("RBCSuppress-v0", Ra=2e4, nx=32, nz=17, dt=4e-4, control_interval=5, initial_state="modes",
                   init_amplitude=1e-3, episode_time=1.2)
    one = ProportionalController.local_design(env, model_nz=None)
    law = ProportionalController.local_design(env, model_nz=None, window=3)
    assert -2.0 < one.sigma_plant < -1.0 and law.sigma_plant < -7.0, (one.sigma_plant, law.sigma_plant)
    K = law.gains
    assert K.shape == (3, 3) and np.array_equal(K, K[:, ::-1]) and np.abs(K[:, [0, 2]]).max() < 0.1 * np.abs(K[:, 1]).max()
    assert ProportionalController.law_growth(env, K)[1].max() == pytest.approx(law.sigma_plant, abs=1e-9)
    r = onset.summarise(onset.episode(env, law, seed=0))
    assert r["held"] and r["final"] < 1e-10, r["final"]


def local_law_growth_of(env, gains):
    from flowenvs.linear.rbc_statespace import discrete_model

    cfg, p = env.unwrapped.config, env.unwrapped.params
    ms = [discrete_model(p.Ra, p.Pr, float(k), p.nz, p.dt, p.scheme, cfg.control_interval) for k in range(1, 16)]
    return local_law_growth(ms, gains, p.dt * cfg.control_interval)


def test_designed_law_holds_1p5e4_where_the_learners_law_grows():
    """Ra 1.5e4 (2D preset): the designed law's closed loop decays at every resolved k (on the
    plant's nz), the learners' (10, 30, 12) grows at k = 4, 5; in the DNS from small
    perturbations the designed law brings Nu - 1 to round-off (held by the map's test)."""
    onset = load_script("scripts/rbc_onset_map.py")
    env = gym.make("RBCSuppress-v0", Ra=1.5e4, initial_state="modes", init_amplitude=1e-6)
    law = ProportionalController.local_design(env)
    assert law.k_design.size == 15 and np.allclose(law.k_design, np.arange(1, 16))  # 32 points: |k| <= 15
    assert law.sigma_plant < -15.0 and law.design.sigma_max < -15.0  # -19.0 and -19.4
    assert local_law_growth_of(env, (10.0, 30.0, 12.0)).max() > 0.0
    for seed in (0, 1):
        r = onset.summarise(onset.episode(env, law, seed=seed))
        assert r["held"] and r["final"] < 1e-12


def test_designed_law_at_3e4_grows_at_twice_its_linear_rate():
    """Ra 3e4 (128 x 33, dt 5e-5, 20 steps per env step): the best law found has a positive
    largest growth rate (about 26 per diffusion time); the DNS from rms theta 1e-6 ends the
    episode below 1e-3 but Nu - 1 grows at 2 sigma (quadratic in the amplitude; 4% and 10%
    above it over the last quarter, where several modes of nearly equal rate beat): not held."""
    onset = load_script("scripts/rbc_onset_map.py")
    env = gym.make("RBCSuppress-v0", Ra=3e4, initial_state="modes", init_amplitude=1e-6)
    law = ProportionalController.local_design(env)
    assert law.sigma_plant > 15.0
    for seed in (0, 1):
        r = onset.summarise(onset.episode(env, law, seed=seed))
        assert r["final"] < 1e-3 and r["growing"] and not r["held"]
        assert abs(r["growth_late"] / (2 * law.sigma_plant) - 1.0) < 0.12, (r["growth_late"], 2 * law.sigma_plant)


def test_no_law_reaches_the_line_nyquist_mode_which_grows_above_74610():
    """32 actuator and sensor points on the 2 pi box (the learners' plant, 64 x 33) resolve
    |k| <= 15; the plant's k = 16 (the line's Nyquist) is neither actuated (the band-limited
    actuation puts nothing there) nor seen, so it evolves open loop whatever the law:
    ``unresolved_growth`` gives its rate, neutral between Ra 74600 and 74620 (-0.030 and +0.033),
    +9.0 at 7.75e4.  In the DNS from rms 1e-8 under two learned window-5 laws that hold every
    resolved mode there (-6.8 and -12.7 on the linear model) the k = 16 amplitude grows at that
    rate (8.994998 against 8.995008 over the last half of a diffusion time), the same under
    both.  So above 74610 no law on these lines holds conduction; law_growth reports the mode.
    48 points resolve |k| <= 23, and k = 24 decays at -446.4 there (about 5 s)."""
    from flowenvs.benchmark import SHIPPED_MODELS
    from flowenvs.controllers.sb3_agent import SB3Agent

    heights = tuple(np.round(np.arange(0.1, 0.95, 0.1), 1))
    env = gym.make("RBCSuppress-v0", Ra=7.75e4, nx=64, nz=33, dt=4e-4, control_interval=5, initial_state="modes",
                   init_amplitude=1e-8, sensor_heights=heights, episode_time=1.0)
    ku, su = ProportionalController.unresolved_growth(env)
    assert ku[0] == 16.0 and su[0] == pytest.approx(8.995, abs=1e-3) and np.all(su[1:] < -40)
    assert ProportionalController.unresolved_growth(env, Ra=74600)[1][0] < 0 < ProportionalController.unresolved_growth(
        env, Ra=74620)[1][0]
    u, t = env.unwrapped, 2e-3 * np.arange(1, 501)
    rates = []
    for name in ("ars9w5s-ra775k-seed0", "ars9w5s-ra775k-seed2"):
        agent = SB3Agent.load(SHIPPED_MODELS / "RBCSuppress-v0" / name, env=env)
        ks, sigma = ProportionalController.law_growth(env, agent.local_gains(env))
        assert ks[np.argmax(sigma)] == 16.0 and sigma.max() == su[0] and sigma[ks < 16].max() < -6.0
        obs, _ = env.reset(seed=0)
        agent.reset()
        amp = []
        for _ in range(500):
            obs, _, term, trunc, _ = env.step(agent.predict(obs)[0])
            assert not term
            amp.append(np.abs(u.plant.theta[0, 16]).max())
        rates.append(np.log(amp[-1] / amp[249]) / (t[-1] - t[249]))
    assert rates == pytest.approx([su[0]] * 2, rel=1e-5)
    # 48 points resolve |k| <= 23: what they leave out decays fast at this Ra
    env48 = gym.make("RBCSuppress-v0", Ra=7.75e4, nx=64, nz=33, dt=4e-4, control_interval=5, initial_state="modes",
                     sensor_heights=heights, n_act=48, n_obs=48)
    ku48, su48 = ProportionalController.unresolved_growth(env48)
    assert ku48[0] == 24.0 and su48.max() == pytest.approx(-446.4, abs=0.1)


def test_local_design_refuses_two_actuated_walls():
    env = gym.make("RBCSuppress-v0", actuation="both")
    with pytest.raises(ValueError, match="lower wall only"):
        ProportionalController.local_design(env)


def test_3d_design_covers_the_actuator_wavevectors_and_matches_2d():
    """3D (16 x 16 actuators at Ra 1e4): one model per distinct |k| of the wavevectors the lines
    resolve (|kx|, |ky| < 8: 33 values up to |(7, 7)| = 9.9); the worst-case rate is set near
    k = 4, which the 2D design sees as well, so the two designs agree (-39.0 in both)."""
    env3 = gym.make("RBCSuppress3D-v0", initial_state="modes")
    law3 = ProportionalController.local_design(env3)
    k = np.unique(np.round(np.hypot(*np.meshgrid(np.arange(8), np.arange(8))), 9))[1:]
    assert np.allclose(law3.k_design, k) and k.size == 33
    law2 = ProportionalController.local_design(gym.make("RBCSuppress-v0", initial_state="modes"))
    assert law3.sigma_plant < -30.0 and abs(law3.sigma_plant - law2.sigma_plant) < 0.5
    assert np.allclose(law3.gains, law2.gains, rtol=0.02)


def test_local_law_agent():
    """``--agent local_law`` (``flowenvs run`` / ``flowenvs benchmark``) is the designed law of the
    env; a channel env is refused with a clear error."""
    from flowenvs.agents import make_agent

    env = gym.make("RBCSuppress-v0")
    agent = make_agent("local_law", env)
    assert agent.sigma_plant < -30.0  # -39.0 at Ra 1e4
    np.testing.assert_allclose(agent.gains, ProportionalController.local_design(env).gains)
    with pytest.raises(ValueError, match="a convection env is needed"):
        make_agent("local_law", gym.make("ChannelDrag-v0"))


@pytest.mark.rl
def test_learned_3d_law_grows_in_the_dns_at_twice_its_linear_rate():
    """scripts/rbc_learned_gains.py on the shipped 3D ARS learner of seed 2 (trained at Ra 1e4):
    its gains (the shared policy linearised at zero readings, ``SharedPolicyAgent.local_gains``)
    give a closed-loop growth rate of about +8.1 per diffusion time at Ra 1.5e4 on the DNS's
    discrete linear model of its training grid and step, and the 3D DNS from small perturbations
    (rms theta 1e-4) at 1.5e4 shows Nu - 1, quadratic in the amplitude, growing at twice it
    (0.989 and 0.991 of 2 sigma over the last quarter of the episode from starts 0 and 1)."""
    pytest.importorskip("stable_baselines3")
    from flowenvs.benchmark import SHIPPED_MODELS
    from flowenvs.controllers.sb3_agent import SB3Agent

    gains, onset = load_script("scripts/rbc_learned_gains.py"), load_script("scripts/rbc_onset_map.py")
    path = SHIPPED_MODELS / "RBCSuppress3D-v0" / "ars-local-seed2"
    (row,) = gains.main([str(path), "--ra", "1.5e4"])
    sigma = row["growth"]["15000"][0]
    assert row["env"] == "RBCSuppress3D-v0" and len(row["gains"]) == 3 and sigma > 5.0, row
    env = gym.make("RBCSuppress3D-v0", Ra=1.5e4, initial_state="modes", init_amplitude=1e-4)
    r = onset.summarise(onset.episode(env, SB3Agent.load(path, env=env), seed=0))
    assert abs(r["growth_late"] / (2 * sigma) - 1.0) < 0.02, (r["growth_late"], sigma)
