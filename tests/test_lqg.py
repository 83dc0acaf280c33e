"""LQG controller of the RBC suppression envs (flowenvs.controllers.lqg, issue 3).

Gains against python-control, the estimator against the DNS, the agent interface, and
the seed's claims in the DNS envs (VALIDATION.md, "Rayleigh-Benard, controlled"):
LQG suppresses the steady rolls at Ra = 1e4, Pr = 7; proportional control does not, but
holds Ra = 3000 with K = 3 on the mid plane (its linear limit is 3538).
"""

import os

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401  (registers the ids)
from flowenvs.controllers import LQGController, ProportionalController
from flowenvs.controllers.lqg import design_mode, dlqr_gain, kalman_gain
from flowenvs.linear.rbc import discrete_model
from flowenvs.core.imex import apply_blocks
from flowenvs.physics.rbc import RBCParams, RBCPlant


@pytest.fixture(scope="module")
def model():
    return discrete_model(1e4, 7.0, 3.0, 17, 4e-4, "sbdf2", 5)


# ----------------------------------------------------------------------------- gains
def test_gains_match_python_control(model):
    control = pytest.importorskip("control")
    A, B, C = model.A, model.B, model.C
    Q = 0.5 * (model.Q_theta + model.Q_theta.T)
    d = design_mode(model, gamma=0.1, beta=1e3, reg=1e-6, decay_rate=0.0)
    K, S, _ = control.dlqr(A, B, Q, 0.1 * np.eye(1))
    np.testing.assert_allclose(d.K, K, rtol=1e-6, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(d.P_lqr, S, rtol=1e-6, atol=1e-9 * np.abs(S).max())
    W = 1e3 * (B @ B.T) + 1e-6 * np.eye(A.shape[0])
    Lp, P, _ = control.dlqe(A, np.eye(A.shape[0]), C, W, np.eye(C.shape[0]))
    # control.dlqe returns the predictor-form gain A L (L: our measurement-update gain)
    np.testing.assert_allclose(A @ d.L, Lp, rtol=1e-6, atol=1e-8 * np.abs(Lp).max())
    np.testing.assert_allclose(d.P_kf, P, rtol=1e-6, atol=1e-8 * np.abs(P).max())


def test_decay_rate_places_poles_inside_radius(model):
    a = 20.0
    d = design_mode(model, decay_rate=a)
    reg, est = d.closed_loop_eigenvalues()
    r = np.exp(-a * model.control_dt)
    assert np.abs(reg).max() < r and np.abs(est).max() < r
    # and it is the plain design of the scaled system
    rho = 1.0 / r
    K, _ = dlqr_gain(rho * model.A, rho * model.B, 0.5 * (model.Q_theta + model.Q_theta.T), 0.1 * np.eye(1))
    np.testing.assert_allclose(d.K, K, rtol=1e-10)
    # the open loop is unstable, the plain design is stable
    assert np.abs(np.linalg.eigvals(model.A)).max() > 1.0
    reg0, est0 = design_mode(model, decay_rate=0.0).closed_loop_eigenvalues()
    assert np.abs(reg0).max() < 1.0 and np.abs(est0).max() < 1.0


def test_kalman_gain_is_the_filtered_form():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((4, 4))
    C = rng.standard_normal((2, 4))
    L, P = kalman_gain(A, C, np.eye(4), np.eye(2))
    np.testing.assert_allclose(L, P @ C.T @ np.linalg.inv(C @ P @ C.T + np.eye(2)), rtol=1e-10)


def test_design_arguments_are_validated(model):
    with pytest.raises(ValueError, match="gamma"):
        design_mode(model, gamma=0.0)
    with pytest.raises(ValueError, match="weight"):
        design_mode(model, weight="energy")
    with pytest.raises(ValueError, match="decay_rate"):
        design_mode(model, decay_rate=-1.0)


# ----------------------------------------------------------------------------- agent
@pytest.fixture(scope="module")
def env2d():
    env = gym.make("RBCSuppress-v0")
    yield env
    env.close()


@pytest.fixture(scope="module")
def lqg2d(env2d):
    return LQGController.from_env(env2d)


def test_from_env_resolves_modes(env2d, lqg2d):
    u = env2d.unwrapped
    assert lqg2d.obs_shape == u.observation_space.shape
    assert lqg2d.action_shape == u.action_space.shape
    # n_act = n_obs = 32: modes 1..15 (the mean is not actuated, the Nyquist mode dropped)
    np.testing.assert_array_equal(lqg2d.modes, np.arange(1, 16))
    assert len(lqg2d.designs) == 15


def test_3d_designs_once_per_modulus():
    env = gym.make("RBCSuppress3D-v0")
    ctl = LQGController.from_env(env)
    # 16 x 16 grid: kx = 0..7, ky = -7..7 without the mean mode
    assert len(ctl.modes) == 8 * 15 - 1
    k2 = ctl.fourier.K2.reshape(-1)[ctl.modes]
    assert len(ctl.designs) == len(np.unique(np.round(k2, 9))) < len(ctl.modes)
    env.close()


def test_mean_mode_option_needs_mean_actuation(env2d):
    with pytest.raises(ValueError, match="zero_mean_action"):
        LQGController.from_env(env2d, mean_mode="lqg")
    env = gym.make("RBCSuppress-v0", zero_mean_action=False)
    ctl = LQGController.from_env(env, mean_mode="lqg")
    assert ctl.modes[0] == 0 and len(ctl._groups) == 2
    env.close()


def test_predict_batch_memory_and_episode_start(env2d):
    """Per-member estimator memory: a batch equals separate controllers, and a member
    flagged episode_start restarts as a fresh controller."""
    ctl = LQGController.from_env(env2d)
    rng = np.random.default_rng(0)
    obs = 0.1 * rng.standard_normal((6, 2) + ctl.obs_shape)
    # solo[i] sees member i's observations and episode_start flags
    solo = [LQGController.from_env(env2d) for _ in range(2)]
    fresh = LQGController.from_env(env2d)  # started at t = 3
    carried = LQGController.from_env(env2d)  # member 1's stream without the restart at t = 3
    for t in range(6):
        es = np.array([t == 0, t in (0, 3)])
        a, state = ctl.predict(obs[t], episode_start=es)
        assert state is None and a.shape == (2,) + ctl.action_shape and a.dtype == np.float32
        assert np.all(np.abs(a) <= 1.0)
        for i in range(2):
            ai, _ = solo[i].predict(obs[t, i], episode_start=np.array([es[i]]))
            assert ai.shape == ctl.action_shape
            np.testing.assert_allclose(a[i], ai, rtol=0, atol=1e-6)
        ac, _ = carried.predict(obs[t, 1], episode_start=np.array([t == 0]))
        if t < 3:
            np.testing.assert_allclose(a[1], ac, rtol=0, atol=1e-6)
        else:
            af, _ = fresh.predict(obs[t, 1], episode_start=np.array([t == 3]))
            np.testing.assert_allclose(a[1], af, rtol=0, atol=1e-6)
            # the restart matters: the memory carried from t < 3 changes the action
            assert np.abs(a[1] - ac).max() > 0.1


def test_saturation_feeds_applied_input(env2d):
    """A huge reading saturates; the estimator is then fed the clipped wall value."""
    ctl = LQGController.from_env(env2d)
    x = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    obs = np.broadcast_to(3.0 * np.cos(3 * x), ctl.obs_shape).astype(np.float32)
    a, _ = ctl.predict(obs, episode_start=np.array([True]))
    assert ctl.saturated[0] and np.abs(a).max() == pytest.approx(1.0)
    g = ctl._groups[0]
    applied = ctl.fourier.from_values(a.astype(np.float64)[None] * ctl.theta_max)[0]
    d = ctl.designs[9.0]
    i = list(g.modes).index(3)
    # prior = A s + B u_applied
    expect = d.model.A_start[0] @ g.post[0, i] + d.model.B_start[0][:, 0] * applied[3]
    np.testing.assert_allclose(g.prior[0, i], expect, rtol=1e-12, atol=1e-14)
    # `demand`: the peak of the pattern before the bound; scaling it by its peak gives the
    # same pattern, so where clipping left a point alone the two actions agree
    scaled = LQGController.from_env(env2d, saturation="scale")
    b, _ = scaled.predict(obs, episode_start=np.array([True]))
    assert scaled.demand[0] == pytest.approx(ctl.demand[0], rel=1e-12) and ctl.demand[0] > 1.0
    assert np.abs(b).max() == pytest.approx(1.0, rel=1e-6)
    free = np.abs(a) < 1.0
    assert free.any() and not free.all()
    np.testing.assert_allclose(b[free] * ctl.demand[0], a[free], rtol=0, atol=1e-5)


def test_estimator_tracks_small_amplitude_dns():
    """Closed loop on a small-amplitude DNS (linear regime, unstable modes seeded): the
    LQG stabilises it, and the estimate of the sensor outputs converges to the DNS."""
    p = RBCParams(Ra=1e4, Pr=7.0, nx=16, nz=25, dt=4e-4)
    plant = RBCPlant(p)
    ctl = LQGController(p, 5, 1.5, 16, 16, zero_mean_action=True)
    rng = np.random.default_rng(3)
    X = np.zeros((1, plant.n_modes, 2 * p.nz), dtype=complex)
    f = plant.fourier
    th = np.zeros(f.n + (p.nz,))
    th[:, 1:-1] = 1e-8 * rng.standard_normal((p.nx, p.nz - 2))
    X[0, :, p.nz:] = f.to_spectral(th, padded=False)
    X[0, 0] = 0.0
    plant.reset(X)
    rms0 = plant.theta_rms()[0]
    rel = []
    for j in range(150):
        obs = plant.sensors(16).astype(np.float32)
        a, _ = ctl.predict(obs[0], episode_start=np.array([j == 0]))
        g = ctl._groups[0]
        y_est = apply_blocks(g.C, g.post)
        y_dns = np.moveaxis(plant.sensors_spectral().reshape(1, 3, -1)[:, :, g.modes], 1, 2)
        rel.append(np.abs(y_est - y_dns).max() / np.abs(y_dns).max())
        plant.step(plant.wall_from_values(a.astype(np.float64)[None] * 1.5), 5)
    assert plant.theta_rms()[0] < 1e-2 * rms0  # t = 0.3: decayed (open loop grows ~e^24)
    # the estimation error decays with the estimator poles, the state with the regulator's
    # (found: 0.97 at the first step, 0.065 after 15, 4e-3 after 135)
    assert rel[0] > 0.5 and rel[-1] < 1e-2 and np.all(np.diff(rel[5:]) < 0)


# ----------------------------------------------------------------------------- DNS envs
def _episode(env, agent, seed=0):
    obs, info = env.reset(seed=seed)
    if hasattr(agent, "reset"):
        agent.reset()
    t, nu = [0.0], [0.5 * (info["nu_lower"] + info["nu_upper"])]
    start = True
    while True:
        a, _ = agent.predict(obs, episode_start=np.array([start]))
        start = False
        obs, r, term, trunc, info = env.step(a)
        t.append(info["time"])
        nu.append(0.5 * (info["nu_lower"] + info["nu_upper"]))
        if term or trunc:
            break
    return np.array(t), np.array(nu) - 1.0, info


def _suppressed_by(t, dnu, tol=1e-3):
    """First time after which |Nu - 1| stays below tol to the end (inf if never)."""
    bad = np.flatnonzero(np.abs(dnu) >= tol)
    if bad.size == 0:
        return t[0]
    return t[bad[-1] + 1] if bad[-1] + 1 < t.size else np.inf


def test_lqg_suppresses_rolls_2d(env2d, lqg2d):
    """RBCSuppress-v0 at Ra = 1e4, Pr = 7 from the steady rolls (Nu = 2.6): Nu - 1 below
    1e-3 within 0.5 diffusion times and to the end (found: from t = 0.27 on; 3e-4 at
    t = 0.3, 1e-7 at t = 0.5)."""
    assert env2d.unwrapped.config.Ra == 1e4 and env2d.unwrapped.config.Pr == 7.0
    t, dnu, info = _episode(env2d, lqg2d)
    assert dnu[0] > 1.5 and not info["diverged"] and t[-1] == pytest.approx(0.6)
    assert _suppressed_by(t, dnu) <= 0.5
    assert abs(dnu[-1]) < 1e-6


@pytest.mark.parametrize("gain", [1.0, 3.0, 6.0])
def test_proportional_fails_at_ra_1e4(env2d, gain):
    """theta_c = -K theta(z = 0.5) cannot suppress at Ra = 1e4 (linear limit 3.8 Ra_c)."""
    agent = ProportionalController.from_env(env2d, gain=gain)
    t, dnu, info = _episode(env2d, agent)
    assert _suppressed_by(t, dnu) == np.inf
    assert np.abs(dnu[t >= 0.5]).min() > 0.1


def test_proportional_holds_ra_3000():
    """K = 3 on the mid plane at Ra = 3000 (below its limit 3538): the rolls die out
    (found: |Nu - 1| < 1e-3 from t = 0.29, 3e-6 at t = 0.5)."""
    env = gym.make("RBCSuppress-v0", Ra=3000.0)
    agent = ProportionalController.from_env(env, gain=3.0)
    t, dnu, info = _episode(env, agent)
    env.close()
    assert dnu[0] > 0.5
    assert _suppressed_by(t, dnu) <= 0.5 and abs(dnu[-1]) < 1e-5


@pytest.mark.expensive
def test_lqg_suppresses_rolls_3d():
    """RBCSuppress3D-v0 (16 x 16 x 25, Ra = 1e4): the same LQG suppresses the rolls
    (found: |Nu - 1| < 1e-3 from t = 0.23, 2.5e-8 at t = 0.5; without decay_rate it stays saturated near Nu = 1.6).  About 10 s."""
    env = gym.make("RBCSuppress3D-v0")
    agent = LQGController.from_env(env)
    t, dnu, info = _episode(env, agent)
    env.close()
    assert dnu[0] > 1.0 and not info["diverged"]
    assert _suppressed_by(t, dnu) <= 0.5


class _Zero:
    def __init__(self, env):
        self.shape = env.action_space.shape

    def predict(self, obs, episode_start=None):
        return np.zeros(self.shape, np.float32), None


def test_lqg_suppresses_rolls_3d_coarse():
    """Default-run version of test_lqg_suppresses_rolls_3d: RBCSuppress3D-v0 on a 16 x 16
    x 17 grid, 0.35 diffusion times, seed 0 (a random roll phase and orientation).  The
    uncontrolled rolls are steady (Nu - 1 = 1.39 throughout); the LQG brings |Nu - 1|
    below 1e-3 from t = 0.234 on and to 9.4e-6 at t = 0.35 (seeds 0-3: from t = 0.228 to
    0.234, 7.8e-6 to 9.5e-6).  About 4 s."""
    env = gym.make("RBCSuppress3D-v0", nx=16, nz=17, episode_time=0.35)
    t, dnu, info = _episode(env, LQGController.from_env(env), seed=0)
    t0, dnu0, info0 = _episode(env, _Zero(env), seed=0)
    env.close()
    assert not info["diverged"] and not info0["diverged"] and t[-1] == pytest.approx(0.35)
    assert dnu[0] > 1.0 and np.abs(dnu0).min() > 1.0  # without control: no suppression
    assert _suppressed_by(t, dnu) <= 0.26
    assert abs(dnu[-1]) < 5e-5


@pytest.mark.expensive
def test_plain_lqg_without_decay_rate_2d():
    """The textbook design (decay_rate = 0) suppresses the unshifted rolls, but only just:
    |Nu - 1| < 1e-3 from t = 0.434 (the nearly neutral k = 9 and the k = 1 modes are slow).
    From the roll phases that seeds 0-7 draw (the default start) it saturates and fails at
    seven of them (found: Nu - 1 at the end 5.6e-3 to 1.1; seed 7 suppressed by t = 0.472),
    where the default design (decay_rate 20) suppresses all eight by t = 0.27-0.31
    (docs/linear-models.md, "LQG design")."""
    env = gym.make("RBCSuppress-v0", random_phase=False)
    agent = LQGController.from_env(env, decay_rate=0.0)
    t, dnu, info = _episode(env, agent)
    env.close()
    assert 0.4 < _suppressed_by(t, dnu) <= 0.5
    env = gym.make("RBCSuppress-v0")  # the roll phase seed 0 draws
    t, dnu, info = _episode(env, agent, seed=0)
    env.close()
    assert _suppressed_by(t, dnu) == np.inf and dnu[-1] > 0.1


def test_cli_runs_lqg(tmp_path):
    from flowenvs.cli import main

    rc = main([
        "run", "RBCSuppress-v0", "--agent", "lqg", "--agent", "zero", "--kw", "episode_time=0.02",
        "--kw", "nx=16", "--kw", "n_act=16", "--kw", "n_obs=16", "--out", str(tmp_path), "--quiet",
    ])
    assert rc == 0
    table = (tmp_path / "table.md").read_text()
    assert "| lqg |" in table and "| zero |" in table
    assert os.path.exists(tmp_path / "nusselt.png")


# ----------------------------------------------------------------------------- double-plane actuation
@pytest.mark.parametrize("actuation", ["lower", "both"])
def test_lqg_on_the_linear_env_is_the_linear_closed_loop(actuation):
    """LQGController.from_env on RBCLinear-v0, single- or double-plane (``actuation="both"``:
    two inputs per mode, the action (2, n_act)): the env's sensor coefficients of mode k = 3
    follow the closed loop of the discrete model and the compensator (start-up maps
    included) to the float32 rounding of the actions (found: 4.3e-8 lower, 6.1e-8 both);
    the double-plane loop decays faster (0.018 against 0.39 of the start after 0.1)."""
    from flowenvs.envs.rbc import RBCLinearEnv

    env = RBCLinearEnv(actuation=actuation, episode_time=0.1)
    ctl = LQGController.from_env(env)
    q = 2 if actuation == "both" else 1
    assert ctl.action_shape == env.action_space.shape and ctl.walls == (("lower", "upper") if q == 2 else ("lower",))
    obs, _ = env.reset(seed=0)
    p = env.unwrapped.plant
    (d,) = ctl.designs.values()
    m = d.model
    assert m.B.shape[1] == q
    s = m.from_nodal([p.X[0, 1].copy()], np.zeros(q)).astype(complex)
    e = np.zeros_like(s)
    got, ref = [], []
    for j in range(env.config.n_steps):
        got.append(p.sensors_spectral()[0, :, 1])
        y = m.C @ s
        ref.append(y)
        post = e + d.L @ (y - m.C @ e)
        u = -d.K @ post
        A, B = (m.A_start[0], m.B_start[0]) if j < len(m.A_start) else (m.A, m.B)
        s, e = A @ s + B @ u, A @ post + B @ u
        a, _ = ctl.predict(obs, episode_start=np.array([j == 0]))
        assert not ctl.saturated[0]
        obs, *_ = env.step(a)
    got, ref = np.array(got), np.array(ref)
    assert np.abs(got - ref).max() < 6e-7 * np.abs(ref).max()
    decay = np.abs(ref[-1]).max() / np.abs(ref[0]).max()
    assert decay < (0.05 if q == 2 else 0.6)


def test_double_plane_lqg_3d_runs():
    env = gym.make("RBCSuppress3D-v0", nx=8, nz=13, n_act=8, n_obs=8, actuation="both", episode_time=0.004)
    ctl = LQGController.from_env(env)
    obs, _ = env.reset(seed=0)
    a, _ = ctl.predict(obs)
    assert a.shape == (2, 8, 8) == env.action_space.shape and a.dtype == np.float32
    obs, r, term, trunc, info = env.step(a)
    assert np.isfinite(r) and not term


@pytest.mark.expensive
def test_double_plane_lqg_suppresses_where_single_plane_saturates():
    """RBCSuppress-v0 at Ra = 1.2e4 from the rolls (Nu 2.73): the single-plane LQG saturates
    and fails (found: lower-wall Nu - 1 = 1.53 at t = 0.6), the double-plane LQG
    (actuation="both", from_env designs for both walls) suppresses (found: wall-mean
    Nu - 1 = 1.3e-10 at t = 0.6, below 1e-3 from t = 0.198; return -29.8 against -335.7).
    About 20 s."""
    res = {}
    for actuation in ("lower", "both"):
        env = gym.make("RBCSuppress-v0", Ra=1.2e4, actuation=actuation)
        t, dnu, info = _episode(env, LQGController.from_env(env))
        res[actuation] = (t, dnu)
        assert dnu[0] > 1.7 and not info["diverged"]
    t, dnu = res["lower"]
    assert dnu[-1] > 0.5
    t, dnu = res["both"]
    assert _suppressed_by(t, dnu) <= 0.3 and abs(dnu[-1]) < 2e-9


@pytest.mark.parametrize("env_id", ["RBCSuppress-v0", "RBCSuppress3D-v0"])
def test_local_law_of_every_plane_suppresses_ra_1e4(env_id):
    """theta_c = -(10 theta(0.2) + 30 theta(0.5) + 12 theta(0.8)) pointwise: the static local law
    of the shipped learners' policy class (docs/learners.md) brings the rolls at Ra 1e4 back to
    conduction, in 2D and 3D (found: |Nu - 1| < 1e-3 from t = 0.234 (2D) and 0.218 (3D) on, 5.2e-10
    and 2.6e-10 at t = 0.6; the one-plane law above fails at every gain)."""
    env = gym.make(env_id)
    agent = ProportionalController.from_env(env, gains=(10.0, 30.0, 12.0))
    t, dnu, info = _episode(env, agent)
    env.close()
    assert dnu[0] > 1.0 and not info["diverged"] and t[-1] == pytest.approx(0.6)
    assert 0.2 < _suppressed_by(t, dnu) < 0.25
    assert abs(dnu[-1]) < 1e-8


def test_proportional_gains_per_plane(env2d):
    """One gain per plane with the others zero is the one-plane law; bad gains are refused."""
    obs, _ = env2d.reset(seed=1)
    one = ProportionalController.from_env(env2d, gain=3.0)
    per_plane = ProportionalController.from_env(env2d, gains=(0.0, 3.0, 0.0))
    a1, a2 = one.predict(obs)[0], per_plane.predict(obs)[0]
    assert np.abs(a1).max() > 0.1
    np.testing.assert_array_equal(a1, a2)
    with pytest.raises(ValueError, match="one per sensor plane"):
        ProportionalController.from_env(env2d, gains=(1.0, 2.0))
    with pytest.raises(ValueError, match="one per sensor plane"):
        ProportionalController.from_env(env2d, gains=(1.0, np.nan, 2.0))
    with pytest.raises(ValueError, match="not both"):
        ProportionalController.from_env(env2d, gains=(1.0, 2.0, 3.0), z_s=0.5)


def test_command_line_gains_per_plane(env2d):
    """``flowenvs run ... --agent proportional --gains 10,30,12`` builds the per-plane law."""
    from flowenvs.agents import make_agent
    from flowenvs.cli import build_parser

    args = build_parser().parse_args(["run", "RBCSuppress-v0", "--agent", "proportional", "--gains", "10,30,12"])
    assert args.gains == (10.0, 30.0, 12.0)
    agent = make_agent("proportional", env2d, args)
    np.testing.assert_array_equal(agent.gains, [10.0, 30.0, 12.0])
    assert make_agent("proportional", env2d).gain == 3.0  # without --gains: the one-plane default
    with pytest.raises(SystemExit):
        build_parser().parse_args(["benchmark", "--gains", "10,x,12"])
