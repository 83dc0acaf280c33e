"""Channel LQR / LQG (Lee, Cortelezzi, Kim & Speyer 2001) on ChannelLinear-v0."""

import gymnasium as gym
import numpy as np
import pytest
import scipy.fft

import flowenvs  # noqa: F401  (registers the envs)
from flowenvs.controllers.channel_lqg import ChannelLQG, ChannelLQR, channel_discrete_model, max_energy_growth
from flowenvs.linear.orr_sommerfeld import max_transient_growth, temporal_eigenvalues

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def env():
    e = gym.make("ChannelLinear-v0")
    yield e
    e.close()


@pytest.fixture(scope="module")
def lqg(env):
    return ChannelLQG.from_env(env)


@pytest.fixture(scope="module")
def lqr(env):
    return ChannelLQR.from_env(env)


def _episode(env, ctrl, seed):
    obs, _ = env.reset(seed=seed)
    R, start = 0.0, True
    while True:
        a = np.zeros(env.action_space.shape, np.float32) if ctrl is None else ctrl.predict(obs, episode_start=start)[0]
        start = False
        obs, r, term, trunc, _ = env.step(a)
        R += r
        if term or trunc:
            return R


def test_model_reproduces_plant_step(env):
    """Per-mode interval maps (start-up and steady) against the plant's own steps under
    random wall inputs: nodal v and the wall shear to round-off."""
    u = env.unwrapped
    cfg = u.config
    models = channel_discrete_model(cfg.params, cfg.control_interval)
    assert sorted(models) == list(range(1, 8))
    env.reset(seed=4)
    pl = u._task.plant
    s = {k: md.from_nodal([pl.V[0, k]], [np.zeros(2)]) for k, md in models.items()}
    rng = np.random.default_rng(0)
    err_v, err_y, err_e = 0.0, 0.0, 0.0
    for j in range(8):
        a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        ua = scipy.fft.rfft(a.astype(float) * cfg.a_max, axis=-1, norm="forward")
        for k, md in models.items():
            A, B = (md.A_start, md.B_start) if j == 0 else (md.A, md.B)
            s[k] = A @ s[k] + B @ ua[:, k]
        _, _, _, _, info = env.step(a)
        scale_v = np.abs(pl.V[0]).max()
        shear = pl.wall_shear()[0]
        scale_y = np.abs(shear[:, 1:]).max()
        for k, md in models.items():
            err_v = max(err_v, np.abs(md.nodal(s[k]) - pl.V[0, k]).max() / scale_v)
            err_y = max(err_y, np.abs(md.C @ s[k] - shear[:, k]).max() / scale_y)
        E = sum((s[k].conj() @ md.Q @ s[k]).real for k, md in models.items())
        err_e = max(err_e, abs(E - info["kinetic_energy"]) / info["kinetic_energy"])
    # measured (relative to the largest entry): v 1.1e-12, wall shear 3.8e-11 (D^2 at the wall
    # amplifies round-off), energy 3.6e-13; tolerances about 10x
    assert err_v < 1e-11
    assert err_y < 4e-10
    assert err_e < 4e-12


def test_model_growth_rate_matches_orr_sommerfeld(lqr):
    """The discrete k = 1 map grows at the TS rate of the continuous operator (same nodes);
    SBDF2 at dt = 0.05 is second order: measured relative difference 2e-4."""
    md = lqr.models[1]
    rate = np.log(np.abs(np.linalg.eigvals(md.A)).max()) / md.control_dt
    lam = temporal_eigenvalues(1.0, 8000.0, n=49, squire=False)[0].real
    assert rate == pytest.approx(lam, rel=1e-3)
    assert rate > 0  # the TS wave is unstable at Re = 8000


def test_lqg_beats_zero_control(env, lqg, lqr):
    """Measured returns, seeds 0, 1, 2: zero -5.25, -10.73, -27.00; LQG -4.34, -4.30, -4.75
    (the full-state LQR from the true state reaches -4.13, -4.22, -4.70)."""
    for seed in SEEDS:
        r0 = _episode(env, None, seed)
        r1 = _episode(env, lqg, seed)
        assert r1 > r0 + 0.5, (seed, r0, r1)
        assert r1 > -5.0, (seed, r1)


def _twin_obs(md_all, ctrl, s0, n_steps, walls_mean=(2.0, -2.0)):
    """The model's closed loop: outputs of the per-mode models as float32 sensor readings,
    fed to ``ctrl``; returns the obs sequence."""
    s = dict(s0)
    n_obs = ctrl.n_obs
    out = []
    start = True
    for j in range(n_steps):
        c = np.zeros((2, n_obs // 2 + 1), dtype=complex)
        c[:, 0] = walls_mean
        for k, md in md_all.items():
            c[:, k] = md.C @ s[k]
        obs = scipy.fft.irfft(c, n=n_obs, axis=-1, norm="forward").astype(np.float32)
        out.append(obs)
        a = ctrl.predict(obs, episode_start=start)[0]
        start = False
        ua = ctrl.wall_coefficients(a[None])[0]
        for i, k in enumerate(ctrl.modes):
            md = md_all[k]
            A, B = (md.A_start, md.B_start) if j == 0 else (md.A, md.B)
            s[k] = A @ s[k] + B @ ua[:, i]
    return np.array(out)


def test_closed_loop_matches_model(env, lqg):
    u = env.unwrapped
    obs, _ = env.reset(seed=1)
    pl = u._task.plant
    s0 = {k: md.from_nodal([pl.V[0, k]], [np.zeros(2)]) for k, md in lqg.models.items()}
    seen, start = [], True
    for _ in range(30):
        seen.append(obs)
        a = lqg.predict(obs, episode_start=start)[0]
        start = False
        obs, *_ = env.step(a)
    seen = np.array(seen)
    twin = _twin_obs(lqg.models, lqg, s0, 30)
    pert = np.abs(seen - np.array([2.0, -2.0])[:, None]).max()
    err = np.abs(twin - seen).max()
    # measured: the float32 readings agree bit for bit (err 0) over 30 steps, perturbation
    # readings up to 2.04; allow a few float32 ulps at |obs| ~ 4
    assert pert > 0.1
    assert err < 1e-6, (err, pert)


def test_batch_members_have_own_memory(env, lqg):
    """Two members fed the same readings act alike; restarting one does not touch the other."""
    obs, _ = env.reset(seed=2)
    a2, _ = lqg.predict(np.stack([obs, obs]), episode_start=np.array([True, True]))
    assert np.array_equal(a2[0], a2[1])
    obs1, *_ = env.step(a2[0])
    b, _ = lqg.predict(np.stack([obs1, obs1]), episode_start=np.array([False, True]))
    single = ChannelLQG.from_env(env)
    r0 = single.predict(obs1, episode_start=True)[0]
    np.testing.assert_array_equal(b[1], r0)
    assert not np.array_equal(b[0], b[1])


def test_lqr_reduces_transient_growth(lqr):
    """Largest energy growth over 100 env steps of the k = 1 mode from admissible starts with
    zero wall velocity: uncontrolled 50.753 (at t = 21) against the continuous optimum of
    the same operator (Reddy & Henningson) 50.710 at t = 20.68 (SBDF2 at dt = 0.05 and the
    env's Clenshaw-Curtis energy: 8.6e-4 apart); LQR closed loop 11.34 (measured)."""
    md = lqr.models[1]
    m = md.Z.shape[1]
    Zin = np.zeros((md.n_states, m))
    Zin[:m, :m] = np.eye(m)
    G0, j0 = max_energy_growth(md.A, md.Q, Zin, 100, md.A_start)
    Gc, _ = max_energy_growth(lqr.closed_loop(1), md.Q, Zin, 100, md.A_start - md.B_start @ lqr.K[1])
    Gcont, tcont = max_transient_growth(1.0, 0.0, 8000.0, n=49, t_max=100.0)
    assert abs(j0 - tcont) < 1.5  # sampled at whole time units
    assert G0 == pytest.approx(Gcont, rel=5e-3)
    assert Gc < 0.5 * G0
