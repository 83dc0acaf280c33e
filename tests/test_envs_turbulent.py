"""ChannelTurbulent-v0 (the turbulent minimal channel) and opposition control.

The env's own behaviour: defaults and the observation layout, seeded turbulent starts
(reproducible, distinct, turbulent), the v-plane reading against an independent
evaluation of the velocity field, zero net flux, the reward against the uncontrolled
turbulent drag, divergence handling and bad input; opposition control's closed form;
``flowenvs prepare`` and the benchmark rows.  The API contract (check_env, seeding,
pickling, vector == sync, bad actions, ...) is in test_env_contract.py.  Opposition
control's physical drag reduction is an expensive test (and scripts/channel_opposition.py).
"""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import flowenvs  # noqa: F401  (registers the ids)
from flowenvs.agents import DEFAULT_OPTIONS, make_agent
from flowenvs.controllers.opposition import OppositionControl
from flowenvs.envs.channel_turbulent import (
    TURBULENT_INFO_KEYS,
    ChannelTurbulentConfig,
    ChannelTurbulentEnv,
    ChannelTurbulentVectorEnv,
    turbulent_params,
)
from flowenvs.physics.channel import ChannelPlant
from flowenvs.physics.channel_turbulence import BOXES, box_params, turbulent_states

SMALL = dict(control_interval=2)  # the grid is that of the stored states; short env steps


@pytest.fixture(scope="module")
def snaps():
    return turbulent_states(box_params("minimal"))


def env_(**kw):
    return ChannelTurbulentEnv(**{**SMALL, **kw})


# ----------------------------------------------------------------------------- defaults
def test_defaults_and_layout(snaps):
    env = gym.make("ChannelTurbulent-v0").unwrapped
    cfg, p = env.config, env.params
    for k, v in BOXES["minimal"].items():
        assert getattr(p, k) == v
    assert p.Lx == pytest.approx(2.67) and p.Lz == pytest.approx(0.8)
    assert cfg.control_interval == 20 and env.control_dt == pytest.approx(0.1)
    assert env.max_steps == 150 and cfg.a_max == 0.1 and cfg.n_act == cfg.n_obs == 16
    assert cfg.reference_drag == snaps.mean_drag
    assert cfg.re_tau == pytest.approx(np.sqrt(snaps.mean_drag * 4200.0))
    assert 170 < cfg.re_tau < 190
    y = -1 + 15.0 / cfg.re_tau
    assert cfg.plane_y == pytest.approx((y, -y))
    assert env.observation_space.shape == (6, 16, 16) and env.action_space.shape == (2, 16, 16)
    assert cfg.observation_rows[:4] == ("du/dy' lower", "du/dy' upper", "dw/dy lower", "dw/dy upper")
    assert cfg.plane_rows == (4, 5)
    assert ChannelTurbulentConfig(plane_y_plus=None).observation_shape == (4, 16, 16)
    c = ChannelTurbulentConfig(observe_pressure=True, n_obs=8)
    assert c.observation_shape == (8, 8, 8) and c.plane_rows == (6, 7)
    assert ChannelTurbulentConfig(dt=0.0025).control_interval == 40
    assert ChannelTurbulentConfig(reference_drag=8.0).reference_drag == 8.0


@pytest.mark.parametrize("kw", [dict(plane_y_plus=None), dict(observe_pressure=True, n_obs=8), dict(walls="lower")])
def test_check_env_options(kw):
    env = gym.make("ChannelTurbulent-v0", **SMALL, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


# ----------------------------------------------------------------------------- starts
def test_seeded_starts_reproducible_and_distinct():
    a, b = env_(), env_()
    firsts = []
    for seed in range(6):
        oa, _ = a.reset(seed=seed)
        ob, _ = b.reset(seed=seed)
        np.testing.assert_array_equal(oa, ob)  # bit-identical, in two envs
        np.testing.assert_array_equal(a.plant.V, b.plant.V)
        firsts.append(oa)
    for i in range(6):
        for j in range(i):
            assert not np.array_equal(firsts[i], firsts[j]), (i, j)
    np.testing.assert_array_equal(a.reset(seed=2)[0], firsts[2])  # the same env, back at seed 2
    vec = ChannelTurbulentVectorEnv(num_envs=3, **SMALL)
    ov, _ = vec.reset(seed=1)
    for i in range(3):
        np.testing.assert_array_equal(ov[i], firsts[1 + i])


def _snapshot_of(snaps, V):
    """Which stored snapshot a start came from: the even part of the mean profile U'(y) is
    invariant under every symmetry the starts apply (shifts, z and y reflections).
    Returns the index and the distances to all snapshots."""
    even = lambda u: u + u[::-1]  # noqa: E731
    d = np.array([np.abs(even(V[0].real) - even(S[0].real)).max() for S in snaps.V])
    return int(np.argmin(d)), np.sort(d)


def test_train_and_test_starts_come_from_disjoint_snapshots(snaps):
    train, test = set(snaps.indices("train").tolist()), set(snaps.indices("test").tolist())
    assert train.isdisjoint(test) and train | test == set(range(len(snaps))) and len(test) >= 1
    assert ChannelTurbulentConfig(snapshots="test").snapshots == "test"
    for split, allowed in (("train", train), ("test", test)):
        env = env_(snapshots=split)
        seen = set()
        for seed in range(12):
            env.reset(seed=seed)
            i, d = _snapshot_of(snaps, env.plant.V[0])
            assert d[0] < 1e-6 and d[1] > 1e-3  # identified (6e-10), and unambiguously
            assert i in allowed, (split, seed, i)
            seen.add(i)
        assert len(seen) > 1  # the seeds spread over the split


def test_start_is_turbulent(snaps):
    """Every start is turbulent: its drag far from laminar (2) and near the uncontrolled
    mean; the minimal channel's drag swings by about +-20% (the shipped snapshots lie
    within -21% and +4% of the mean), so each start within 25%, their mean within 15%."""
    assert len(snaps) >= 1 and snaps.mean_drag == pytest.approx(7.6, rel=0.15)
    env = env_()
    drags = []
    for seed in range(8):
        _, info = env.reset(seed=seed)
        drags.append(info["drag"])
        assert info["drag"] == pytest.approx(snaps.mean_drag, rel=0.25)
        assert info["drag_reduction"] == pytest.approx(100 * (1 - info["drag"] / snaps.mean_drag))
        # fluctuations of turbulent size: volume rms u' about 0.05 U_c (laminar 0)
        prof = env.plant.fluctuation_profiles()
        assert 0.03 < np.sqrt(env.plant.cheb.integrate(prof["uu"][0]) / 2) < 0.2
        assert not info["diverged"] and env.plant.t[0] == 0.0
    assert np.mean(drags) == pytest.approx(snaps.mean_drag, rel=0.15)
    plant = ChannelPlant(box_params("minimal"), batch=len(snaps))
    plant.reset(snaps.V, snaps.E)
    assert np.mean(plant.drag()) == pytest.approx(snaps.mean_drag, rel=0.15)


# ----------------------------------------------------------------------------- observation
def test_observation_finite_and_mean_free():
    env = env_()
    obs, _ = env.reset(seed=0)
    assert obs.shape == (6, 16, 16) and obs.dtype == np.float32 and np.isfinite(obs).all()
    p = env.plant
    shear = p.wall_field(p.wall_shear(), 16)[0]
    np.testing.assert_allclose(obs[:2], shear - shear.mean(axis=(1, 2), keepdims=True), rtol=1e-5, atol=1e-5)
    shear_z = p.wall_field(p.wall_shear_z(), 16)[0]
    np.testing.assert_allclose(obs[2:4], shear_z - shear_z.mean(axis=(1, 2), keepdims=True), rtol=1e-5, atol=1e-5)
    assert np.abs(obs.mean(axis=(1, 2))).max() < 1e-5
    assert 1.0 < obs[:4].std() < 10.0 and 0.005 < obs[4:].std() < 0.05  # wall shear rms ~4, v rms ~0.017


def test_plane_v_equals_independent_interpolation():
    """Rows 4, 5 = v(x, y_d, z) of the physical field, interpolated in y by the Chebyshev
    series of the nodal values (DCT coefficients and numpy's chebval, not the env's
    barycentric matrix)."""
    env = env_(plane_y_plus=12.5)
    obs, _ = env.reset(seed=4)
    for _ in range(2):
        obs, *_ = env.step(np.random.default_rng(0).uniform(-1, 1, env.action_space.shape))
    p = env.plant
    v = p.velocity_field(total=False)[1][0]  # (nz, nx, ny) physical v on the nodes
    coef = p.cheb.to_coefficients(v)
    y_lo, y_up = env.config.plane_y
    assert y_lo == pytest.approx(-1 + 12.5 / env.config.re_tau)
    for row, y in ((4, y_lo), (5, y_up)):
        want = np.polynomial.chebyshev.chebval(y, np.moveaxis(coef, -1, 0))
        scale = np.abs(want).max()
        assert scale > 1e-3
        np.testing.assert_allclose(obs[row], want, rtol=0, atol=2e-6 * scale)


# ----------------------------------------------------------------------------- opposition
def test_opposition_closed_form():
    env = env_()
    obs, _ = env.reset(seed=1)
    ag = OppositionControl.from_env(env)
    a, state = ag.predict(obs, episode_start=np.array([True]))
    v = obs[4:6].astype(float)
    want = np.clip(-(v - v.mean(axis=(1, 2), keepdims=True)) / env.config.a_max, -1, 1)
    assert a.shape == env.action_space.shape and a.dtype == np.float32 and state is None
    np.testing.assert_allclose(a, want, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(a, np.clip(-v / 0.1, -1, 1), rtol=1e-4, atol=1e-4)  # the plane mean of v is 0
    # a gain, a batch, clipping
    g = OppositionControl.from_env(env, gain=50.0)
    batch = np.stack([obs, 2 * obs])
    ab, _ = g.predict(batch)
    assert ab.shape == (2, 2, 16, 16) and np.abs(ab).max() == 1.0
    np.testing.assert_allclose(ab[1], np.clip(-50 * 2 * (v - v.mean(axis=(1, 2), keepdims=True)) / 0.1, -1, 1),
                               rtol=1e-5, atol=1e-6)
    # one actuated wall: that wall opposes its own plane
    up = env_(walls="upper")
    o, _ = up.reset(seed=1)
    au, _ = OppositionControl.from_env(up).predict(o)
    assert au.shape == (16, 16)
    np.testing.assert_allclose(au, want[1], rtol=1e-6, atol=1e-7)
    # the registry builds it, with its own gain option
    assert make_agent("opposition", env).gain == DEFAULT_OPTIONS.opposition_gain == 1.0
    assert make_agent("opposition", env, SimpleNamespace(opposition_gain=0.5)).gain == 0.5


def test_opposition_needs_the_plane():
    with pytest.raises(ValueError, match="plane"):
        OppositionControl.from_env(env_(plane_y_plus=None))
    with pytest.raises(ValueError, match="plane"):
        OppositionControl.from_env(gym.make("ChannelDrag3D-v0", nx=4, nz=4, ny=13, n_act=4, n_obs=4))
    with pytest.raises(ValueError, match="gain"):
        OppositionControl.from_env(env_(), gain=-1.0)


def test_opposition_applies_zero_net_flux_minus_plane_v():
    """The wall velocity applied is -v(y_d) at every wall point (unclipped, n_obs = n_act =
    nx = nz) with zero net flux on each wall."""
    env = env_()
    obs, _ = env.reset(seed=2)
    ag = OppositionControl.from_env(env)
    a, _ = ag.predict(obs)
    _, _, _, _, info = env.step(a)
    assert info["clipped"] == 0
    p = env.plant
    assert np.all(p.wall[:, :, 0] == 0)  # zero mean coefficient on both walls
    vw = p.wall_field(p.wall_velocity(), 16)[0]
    assert np.abs(vw.mean(axis=(1, 2))).max() < 1e-12
    np.testing.assert_allclose(vw, -obs[4:6], rtol=1e-5, atol=1e-6)


def test_random_action_zero_net_flux():
    env = env_()
    env.reset(seed=0)
    rng = np.random.default_rng(3)
    for _ in range(2):
        a = rng.uniform(-1, 1, env.action_space.shape) + 0.5  # a biased action: its mean is removed
        env.step(a)
        vw = env.plant.wall_field(env.plant.wall_velocity(), 16)[0]
        assert np.abs(vw.mean(axis=(1, 2))).max() < 1e-12 and np.abs(vw).max() > 0.01


# ----------------------------------------------------------------------------- reward and info
def test_zero_action_reward_is_the_drag_saving(snaps):
    env = env_()
    env.reset(seed=3)
    for _ in range(3):
        obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        assert sorted(info) == sorted(TURBULENT_INFO_KEYS + ("clipped", "diverged", "diverged_reason"))
        assert info["p_input"] == 0.0 and np.isnan(info["efficiency"])
        assert r == pytest.approx(1 - info["drag"] / snaps.mean_drag, rel=1e-12, abs=1e-15)
        assert info["drag_reduction"] == pytest.approx(100 * r)
        assert abs(r) < 0.3  # uncontrolled: the drag stays near its mean


def test_actuated_reward_and_efficiency():
    env = env_()
    obs, _ = env.reset(seed=3)
    a, _ = OppositionControl.from_env(env).predict(obs)
    _, r, _, _, info = env.step(a)
    P_ref = env.config.reference_power
    saved = P_ref - info["p_pump"]
    assert info["p_input"] != 0.0
    assert r == pytest.approx((saved - info["p_input"]) / P_ref, rel=1e-9)
    assert info["efficiency"] == pytest.approx(saved / info["p_input"], rel=1e-9)
    assert info["net_saving"] == r


# ----------------------------------------------------------------------------- divergence
@pytest.mark.parametrize("kw, act", [(dict(dt=0.5, control_interval=1), 0.0),
                                     (dict(a_max=20.0, control_interval=1), 1.0)], ids=["huge_dt", "huge_action"])
def test_divergence_is_flagged(kw, act):
    env = ChannelTurbulentEnv(**kw)
    obs0, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for k in range(5):
        a = act * np.sign(rng.uniform(-1, 1, env.action_space.shape))
        obs, r, term, trunc, info = env.step(a)
        assert np.isfinite(obs).all() and obs in env.observation_space
        if term:
            break
    assert term and info["diverged"] and not trunc
    assert r == -env.config.divergence_penalty * (env.max_steps - k)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(env.action_space.shape))


def test_divergence_in_vector_env_autoresets():
    vec = ChannelTurbulentVectorEnv(num_envs=2, dt=0.5, control_interval=1)
    vec.reset(seed=0)
    obs, r, term, trunc, info = vec.step(np.zeros(vec.action_space.shape))
    assert term.all() and info["diverged"].all() and np.isfinite(obs).all()
    obs, r, term, trunc, info = vec.step(np.zeros(vec.action_space.shape))  # autoreset: fresh starts
    assert np.isfinite(obs).all() and (r == 0).all() and not term.any()


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, match", [
    (dict(box="bogus"), "box"),
    (dict(box=3), "box"),
    (dict(plane_y_plus=-1.0), "plane_y_plus"),
    (dict(plane_y_plus=0.0), "plane_y_plus"),
    (dict(plane_y_plus="high"), "plane_y_plus"),
    (dict(plane_y_plus=500.0), "plane_y_plus"),
    (dict(plane_y_plus=float("nan")), "plane_y_plus"),
    (dict(initial_state="laminar"), "initial_state"),
    (dict(linear=True), "linear"),
    (dict(reference_drag=-1.0), "reference_drag"),
    (dict(dt=0.0), "dt"),
    (dict(a_max=0.0), "a_max"),
    (dict(snapshots="validation"), "snapshots"),
])
def test_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        ChannelTurbulentEnv(**kw)


def test_missing_states_name_the_prepare_command(tmp_path, monkeypatch):
    monkeypatch.setenv("FLOWENVS_CACHE", str(tmp_path))
    for kw in (dict(box="report"), dict(nx=32, nz=32)):
        with pytest.raises(FileNotFoundError, match="flowenvs prepare"):
            ChannelTurbulentEnv(**kw)
    with pytest.raises(ValueError, match="turbulent"):
        gym.make("ChannelDrag-v0", initial_state="turbulent")
    with pytest.raises(TypeError):
        ChannelTurbulentEnv(box_name="minimal")


# ----------------------------------------------------------------------------- prepare
def test_prepare_params():
    from flowenvs.cli import prepare_params

    assert turbulent_params() == box_params("minimal")
    assert turbulent_params(box="report") == box_params("report")
    assert turbulent_params(box="report", nx=32) == box_params("report", nx=32)
    assert prepare_params("ChannelTurbulent-v0", {"box": "report"}) == box_params("report")
    with pytest.raises(ValueError, match="turbulent"):
        prepare_params("ChannelDrag-v0", {})
    with pytest.raises(ValueError, match="unknown env"):
        prepare_params("Nope-v0", {})
    with pytest.raises(ValueError, match="box"):
        turbulent_params(box="x")


def test_prepare_command(tmp_path, monkeypatch, capsys):
    from flowenvs import cli
    from flowenvs.physics import channel_turbulence as ct

    assert cli.main(["prepare", "ChannelTurbulent-v0"]) == 0  # shipped: nothing to do
    assert "already exist" in capsys.readouterr().out
    assert cli.main(["prepare", "ChannelDrag-v0"]) == 2
    calls = []

    class Fake(SimpleNamespace):
        def __len__(self):
            return 6

    def fake2(params, build=False, progress=True, **kw):
        calls.append((params, build))
        if not build:
            raise FileNotFoundError("none")
        return Fake(path=tmp_path / "x.npz", mean_drag=4.5)

    monkeypatch.setattr(ct, "turbulent_states", fake2)
    assert cli.main(["prepare", "ChannelTurbulent-v0", "--kw", "box=report", "--quiet"]) == 0
    assert calls == [(box_params("report"), False), (box_params("report"), True)]
    assert "built 6 turbulent states" in capsys.readouterr().out


# ----------------------------------------------------------------------------- agents, benchmark
def test_kw_none():
    from flowenvs.agents import parse_kwargs

    assert parse_kwargs(["plane_y_plus=None", "box=report", "n_obs=8"]) == {"plane_y_plus": None, "box": "report",
                                                                           "n_obs": 8}


def test_kw_comma_separated_numbers_are_a_tuple():
    """``--kw sensor_heights=0.1,0.5,0.9`` gives the env a tuple (mixed text stays a string)."""
    from flowenvs.agents import parse_kwargs, parse_value

    kw = parse_kwargs(["sensor_heights=0.1,0.3,0.5,0.7,0.9", "grid=64, 33"])
    assert kw == {"sensor_heights": (0.1, 0.3, 0.5, 0.7, 0.9), "grid": (64, 33)}
    assert parse_value("1,a") == "1,a" and parse_value("True,1") == "True,1"
    env = gym.make("RBCSuppress-v0", **parse_kwargs(["sensor_heights=0.1,0.3,0.5,0.7,0.9"]))
    assert env.observation_space.shape == (5, 32)


def test_travelling_wave_fits_the_box():
    env = env_()
    tw = make_agent("travelling_wave", env)
    assert tw.alpha == pytest.approx(2 * np.pi / 2.67) and tw.harmonic == 1
    assert (tw.amplitude, tw.speed, tw.mode) == (0.1, -2.0, "varicose")
    assert make_agent("travelling_wave", gym.make("ChannelDrag-v0")).alpha == 0.5  # unchanged elsewhere


def test_benchmark_rows(tmp_path):
    from flowenvs.benchmark import run_benchmark
    from flowenvs.cli import build_parser

    args = build_parser().parse_args([
        "benchmark", "--env", "ChannelTurbulent-v0", "--agent", "zero", "--agent", "opposition",
        "--agent", "travelling_wave", "--seeds", "1", "--kw", "episode_time=0.4", "--results", "",
        "--no-shipped", "--out", str(tmp_path), "--quiet"])
    rec = run_benchmark(args)
    res = rec["envs"]["ChannelTurbulent-v0"]
    assert set(res["metrics"]) == {"zero", "opposition", "travelling_wave"}
    z = res["metrics"]["zero"][0]
    assert z["steps"] == 4 and not z["diverged"]
    # the reference is the uncontrolled turbulent drag: zero control's DR is its net saving
    assert z["drag_reduction_pct"] == pytest.approx(100 * z["net_saving"], abs=1e-9)
    assert np.isnan(z["efficiency"])
    o = res["metrics"]["opposition"][0]
    assert np.isfinite(o["efficiency"]) and np.isfinite(o["net_saving"])
    table = (tmp_path / "table.md").read_text()
    assert "opposition" in table and "DR %" in table


@pytest.mark.expensive
def test_opposition_reduces_the_drag():
    """Choi, Moin & Kim: opposition at y+ = 15, gain 1, lowers the drag of the Re_tau 180
    channel by about 25%.  Here: 3 held-out seeds, 30 h/U_c (t+ 226), the mean drag over the
    second half against zero control on the same starts: at least 10% lower (measured
    20.7% +- 2.0 with these seeds and the shipped states by scripts/channel_opposition.py,
    the same computation; about 5 minutes on 2 cores)."""
    seeds = [1000, 1001, 1002]
    kw = dict(episode_time=30.0)
    out = {}
    for name in ("zero", "opposition"):
        vec = ChannelTurbulentVectorEnv(num_envs=len(seeds), **kw)
        ag = make_agent(name, vec)
        obs, _ = vec.reset(seed=seeds)
        drags, start = [], np.ones(len(seeds), bool)
        for _ in range(vec.max_steps):
            a, _ = ag.predict(obs, episode_start=start)
            start[:] = False
            obs, r, term, trunc, info = vec.step(a)
            assert not term.any()
            drags.append(info["drag"])
        out[name] = np.mean(drags[len(drags) // 2:])
    dr = 100 * (1 - out["opposition"] / out["zero"])
    assert dr > 10.0, out
