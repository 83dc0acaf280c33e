"""Convection from onset to Ra 1e6 (issue 10): presets chosen by Ra, the Ra limits, the
coarse-grid warning, the developed start and its disk cache (hit, miss, corrupt, stale,
diverging), finite walls in the roll start, and short runs under zero / random / constant
actions at moderate Ra.  The heavy checks (the presets at Ra 1e5 and above) are marked
``expensive``; scripts/rbc_presets_check.py runs them with a log."""

from __future__ import annotations

import json
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401
import flowenvs.envs.rbc as envrbc
import flowenvs.envs.rbc_config as envrbc_config
import flowenvs.envs.rbc_states as envrbc_states
import flowenvs.physics.rbc as rbc
import flowenvs.physics.rbc_developed as rbcdev
import flowenvs.physics.rbc_rolls as rbcrolls
from flowenvs.envs.rbc import RBCSuppress3DConfig, RBCSuppressConfig, ResolutionWarning, prepare
from flowenvs.physics.rbc import (
    PRESETS_2D,
    PRESETS_3D,
    RBCParams,
    RBCPlant,
    developed_state,
    preset_for,
    resolution_check,
    steady_rolls,
)
from seeded_states import theta_noise


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache dir and empty in-memory caches (and resolution warnings not yet given)."""
    monkeypatch.setenv("FLOWENVS_CACHE", str(tmp_path))
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    monkeypatch.setattr(envrbc_states, "_ROLLS", {})
    monkeypatch.setattr(envrbc_config, "_WARNED", set())
    return tmp_path / "v1"


# small, cheap developed-state plant (the resolution warning is expected on it)
TINY = dict(Ra=5e4, nx=16, nz=17, dt=5e-5)


# ----------------------------------------------------------------------------- presets
def test_default_config_unchanged():
    """The default env is today's, field by field (Ra 1e4: 64 x 33, dt 4e-4, 5, 0.6, rolls)."""
    c = RBCSuppressConfig()
    assert (c.nx, c.nz, c.dt, c.control_interval, c.episode_time) == (64, 33, 4e-4, 5, 0.6)
    assert c.initial_state == "rolls" and c.n_steps == 300
    c3 = RBCSuppress3DConfig()
    assert (c3.nx, c3.ny, c3.nz, c3.dt, c3.control_interval, c3.episode_time) == (16, 16, 25, 4e-4, 5, 0.6)
    cl = envrbc.RBCLinearConfig()
    assert (cl.nx, cl.nz, cl.dt, cl.control_interval, cl.episode_time) == (4, 17, 4e-4, 5, 0.05)
    # the linear plant keeps today's step at any Ra (no advective limit)
    assert envrbc.RBCLinearConfig(Ra=1e5).dt == 4e-4


@pytest.mark.parametrize(
    "Ra, grid, dt, ci",
    [(1e4, (64, 33), 4e-4, 5), (3e4, (128, 33), 5e-5, 20), (5e4, (192, 33), 2.5e-5, 30),
     (1e5, (256, 49), 1e-5, 50), (3e5, (384, 65), 1.5e-6, 200), (1e6, (512, 97), 5e-7, 400)],
)
def test_presets_by_ra(Ra, grid, dt, ci):
    c = RBCSuppressConfig(Ra=Ra)
    assert (c.nx, c.nz) == grid and c.dt == dt and c.control_interval == ci
    assert c.n_steps == 300
    assert c.initial_state == ("rolls" if Ra <= 3e4 else "developed")
    # the control interval is about half a free-fall time of the row's largest Ra
    row = next(r for r in PRESETS_2D if Ra <= r.Ra_max)
    assert 0.4 < c.control_dt / rbc.free_fall_time(row.Ra_max, 7.0) < 0.7


def test_presets_3d_and_rules():
    c = RBCSuppress3DConfig(Ra=1e5)
    assert (c.nx, c.ny, c.nz, c.dt) == (48, 48, 49, 1e-5)
    # user values win; episode_time follows a user step (300 env steps)
    c = RBCSuppressConfig(Ra=5e4, dt=1e-5)
    assert (c.nx, c.nz, c.dt, c.control_interval) == (192, 33, 1e-5, 30)
    assert math.isclose(c.episode_time, 300 * 30 * 1e-5)
    # Pr > 7: smaller step, same control time; Pr < 7: the table's step
    hi, base = preset_for(1e5, 2, 28.0), preset_for(1e5, 2, 7.0)
    assert math.isclose(hi["dt"], base["dt"] / 2) and hi["control_interval"] == 2 * base["control_interval"]
    assert preset_for(1e5, 2, 0.71)["dt"] == base["dt"]
    # a box twice as long gets twice the points (the first row keeps its grid)
    assert preset_for(1e5, 2, 7.0, Lx=4 * math.pi)["nx"] == 512
    assert preset_for(1e4, 2, 7.0, Lx=4 * math.pi)["nx"] == 64


def test_preset_step_of_a_prandtl_interval_is_that_of_its_largest_pr():
    """An env drawing Pr per episode keeps one step: that of the interval's largest Pr, so
    that no episode runs with a longer step than its own preset (Pr > 7 shrinks it by
    sqrt(7 / Pr); Pr <= 7 keeps the table's)."""
    assert RBCSuppressConfig(Pr=28.0).dt == 2e-4
    assert RBCSuppressConfig(randomize={"Pr": (5.0, 28.0)}).dt == 2e-4
    assert RBCSuppressConfig(Pr=28.0, randomize={"Pr": (28.0, 28.0)}).dt == 2e-4
    assert RBCSuppressConfig(Pr=0.71, randomize={"Pr": (0.5, 7.0)}).dt == 4e-4


def test_presets_pass_their_resolution_check():
    for row in PRESETS_2D:
        assert resolution_check(RBCParams(Ra=row.Ra_max, nx=row.nx, nz=row.nz)) == []
    for row in PRESETS_3D:
        p = RBCParams(Ra=row.Ra_max, nx=row.nx, ny=row.nx, alpha_y=1.0, nz=row.nz)
        assert resolution_check(p) == []


# ----------------------------------------------------------------------------- limits
def test_ra_limits():
    with pytest.raises(ValueError, match=r"Ra=2e\+06 exceeds the supported limit Ra <= 1e\+06 of the 2D"):
        RBCSuppressConfig(Ra=2e6)
    with pytest.raises(ValueError, match=r"limit Ra <= 100000 of the 3D"):
        RBCSuppress3DConfig(Ra=1.5e5)
    with pytest.raises(ValueError, match="exceeds the supported limit"):
        RBCPlant(RBCParams(Ra=1.1e6))
    with pytest.raises(ValueError, match="randomize"):
        RBCSuppressConfig(randomize={"Ra": (1e4, 2e6)})
    with pytest.raises(ValueError, match="ra_schedule"):
        RBCSuppressConfig(ra_schedule=((0.1, 3e6),))
    plant = RBCPlant(RBCParams(Ra=1e4))
    with pytest.raises(ValueError, match="exceeds the supported limit"):
        plant.set_rayleigh(5e6)
    # the linear plant has no limit
    RBCPlant(RBCParams(Ra=1e7), linear=True)
    RBCSuppressConfig(Ra=1e6)  # the limit itself is accepted


# ----------------------------------------------------------------------------- warning
def test_coarse_grid_warns_naming_the_measure(monkeypatch):
    monkeypatch.setattr(envrbc_config, "_WARNED", set())
    with pytest.warns(ResolutionWarning, match="horizontal resolution.*raise nx"):
        RBCSuppressConfig(Ra=1e5, nx=32, nz=65)
    with pytest.warns(ResolutionWarning, match="thermal boundary layer.*raise nz"):
        RBCSuppressConfig(Ra=1e6, nx=256, nz=17)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        RBCSuppressConfig(Ra=1e5)  # the preset
        RBCSuppressConfig(Ra=1e5, nx=256, nz=49)  # the preset's grid, given
        RBCSuppressConfig()  # the default
        RBCSuppressConfig(Ra=1e5, nx=32, nz=65)  # warned once per process, not again


def test_resolution_check_numbers():
    """delta = 1/(2 Nu), Nu = 0.138 Ra^0.285: at Ra 1e6 delta = 0.0706; nz = 17 has 2 nodes in it."""
    assert math.isclose(rbc.nusselt_estimate(1e6), 0.138 * 1e6**0.285)
    bad = resolution_check(RBCParams(Ra=1e6, nx=256, nz=17))
    assert len(bad) == 1 and "2 Chebyshev nodes" in bad[0] and "0.0706" in bad[0]


def test_spectral_tails_measure():
    """A smooth single mode has tiny tails; white noise on theta has tails near 1."""
    p = RBCPlant(RBCParams(Ra=1e4, nx=32, nz=17))
    z = p.cheb.z
    X = np.zeros_like(p.X)
    X[0, 1, p.nz:] = np.sin(np.pi * z)
    p.reset(X)
    t = rbc.spectral_tails(p)
    assert t["chebyshev"] < 1e-4 and t["fourier"] < 1e-12
    p.reset(theta_noise(p, 1.0, seed=0))
    t = rbc.spectral_tails(p)
    assert t["chebyshev"] > 0.1 and t["fourier"] > 0.1


# ----------------------------------------------------------------------------- cache
def test_developed_cache_miss_hit_corrupt_stale(cache, monkeypatch):
    p = RBCParams(**TINY)
    d = developed_state(p, 0.04, seed=3, progress=False)
    assert d.path is not None and d.path.exists() and d.path.parent == cache
    assert d.nusselt_mean > 1.5  # convecting
    assert d.path.name.startswith("rbc-developed-")
    X0 = d.X.copy()
    # hit: a new process (empty memory cache) reads the file, no spin-up
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    real = rbcdev._spin_up
    monkeypatch.setattr(rbcdev, "_spin_up", lambda *a, **k: pytest.fail("spin-up on a cache hit"))
    d2 = developed_state(p, 0.04, seed=3, progress=False)
    assert np.array_equal(d2.X, X0) and d2.nusselt_mean == d.nusselt_mean
    # another seed is another entry
    monkeypatch.setattr(rbcdev, "_spin_up", real)
    d3 = developed_state(p, 0.04, seed=4, progress=False)
    assert d3.path != d.path and not np.array_equal(d3.X, X0)
    # corrupt: detected, reported, rebuilt (deterministic: the same state again)
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    d.path.write_bytes(b"not an npz")
    with pytest.warns(RuntimeWarning, match="unusable"):
        d4 = developed_state(p, 0.04, seed=3, progress=False)
    assert np.array_equal(d4.X, X0)
    # stale: an entry recording other parameters at that path is rebuilt, never used
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    spec = rbc._state_spec(p, 0.04, 3, 1e-3)
    rbc.save_npz_entry(d.path, {**spec, "Ra": 6e4}, dict(nusselt_mean=9.0, nusselt_std=0.0, tails={}),
                       X=np.zeros_like(X0), times=np.zeros(2), nusselt=np.zeros(2))
    with pytest.warns(RuntimeWarning, match="stale"):
        d5 = developed_state(p, 0.04, seed=3, progress=False)
    assert np.array_equal(d5.X, X0) and d5.nusselt_mean != 9.0
    # a truncated (non-finite) state is rebuilt too
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    bad = X0.copy()
    bad[0, 0] = np.nan
    rbc.save_npz_entry(d.path, spec, dict(nusselt_mean=1.0, nusselt_std=0.0, tails={}),
                       X=bad, times=np.zeros(2), nusselt=np.zeros(2))
    with pytest.warns(RuntimeWarning, match="not finite"):
        assert np.array_equal(developed_state(p, 0.04, seed=3, progress=False).X, X0)


def test_interrupted_spinup_resumes_bit_for_bit(cache, monkeypatch):
    """A build stopped part-way (Ctrl-C) leaves its checkpoint; the next call resumes from it
    and ends on exactly the state and record of an uninterrupted build, then removes it."""
    p = RBCParams(**TINY)
    ref = rbcdev._spin_up(p, 0.04, 3, 1e-3, False)  # no checkpoint: the uninterrupted run
    monkeypatch.setattr(rbcdev, "CHECKPOINT_WALL_S", 0.0)  # a checkpoint after every chunk
    real_step, calls = rbc.RBCPlant.step, []

    def stop_at_fourth(self, *a, **k):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real_step(self, *a, **k)

    monkeypatch.setattr(rbc.RBCPlant, "step", stop_at_fourth)
    with pytest.raises(KeyboardInterrupt):
        developed_state(p, 0.04, seed=3, progress=False)
    (ck,) = cache.glob("*.partial.npz")
    from flowenvs.physics.state_io import read_meta

    assert read_meta(ck)["extra"]["done"] == 3 * round(0.5 * rbc.free_fall_time(5e4, 7.0) / 5e-5) < 800
    # the state where it stopped can be read (rbcdev.spinup_checkpoint): that of a spin-up of
    # exactly those steps, bit for bit; another seed has no checkpoint
    monkeypatch.setattr(rbc.RBCPlant, "step", real_step)
    plant, done = rbcdev.spinup_checkpoint(p, 0.04, seed=3)
    assert done == read_meta(ck)["extra"]["done"] and plant.t[0] == pytest.approx(done * p.dt, rel=1e-12)
    assert np.array_equal(plant.X[0], rbcdev._spin_up(p, done * p.dt, 3, 1e-3, False).X)
    assert rbcdev.spinup_checkpoint(p, 0.04, seed=4) is None and ck.exists()
    calls.clear()

    def count(self, *a, **k):
        calls.append(1)
        return real_step(self, *a, **k)

    monkeypatch.setattr(rbc.RBCPlant, "step", count)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checkpoint is used, not discarded
        d = developed_state(p, 0.04, seed=3, progress=False)
    assert len(calls) == len(ref.times) - 1 - 3  # only the chunks after the checkpoint
    monkeypatch.setattr(rbc.RBCPlant, "step", real_step)
    assert np.array_equal(d.X, ref.X) and np.array_equal(d.nusselt, ref.nusselt)
    assert np.array_equal(d.times, ref.times) and d.nusselt_mean == ref.nusselt_mean
    assert not ck.exists() and d.path.exists()
    # a checkpoint of another spin-up (here seed 4) at that path is reported and not used
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    d.path.unlink()
    other = rbc.RBCPlant(p)
    from flowenvs.physics.state_io import save_state

    save_state(ck, other, dict(times=np.zeros(2), nusselt=np.ones(2)),
               spec=json.loads(json.dumps(rbc._state_spec(p, 0.04, 4, 1e-3), default=float)), done=2)
    with pytest.warns(RuntimeWarning, match="another spin-up"):
        d2 = developed_state(p, 0.04, seed=3, progress=False)
    assert np.array_equal(d2.X, ref.X) and not ck.exists()


def test_shipped_state_comes_before_the_cache_and_is_checked(cache, monkeypatch, tmp_path):
    """A developed state shipped with the package (a file named like the cache entry, in
    SHIPPED_DIR) is returned without a spin-up and before the cache; one that records other
    parameters is reported and not used; ``cache=False`` spins up whatever is shipped."""
    import shutil

    ship = tmp_path / "shipped"
    ship.mkdir()
    monkeypatch.setattr(rbcdev, "SHIPPED_DIR", ship)
    p = RBCParams(**TINY)
    d = developed_state(p, 0.04, seed=3, progress=False)  # built into the (test) cache
    X0 = d.X.copy()
    spec = rbc._state_spec(p, 0.04, 3, 1e-3)
    assert rbcdev.shipped_path(spec) == ship / d.path.name
    shutil.move(d.path, ship / d.path.name)  # "shipped", not cached
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    real = rbcdev._spin_up
    monkeypatch.setattr(rbcdev, "_spin_up", lambda *a, **k: pytest.fail("spin-up although shipped"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d2 = developed_state(p, 0.04, seed=3, progress=False)
    assert d2.path == ship / d.path.name and np.array_equal(d2.X, X0) and d2.nusselt_mean == d.nusselt_mean
    assert not list(cache.glob("rbc-developed-*"))  # nothing copied into the cache
    # another seed is not shipped: a spin-up
    monkeypatch.setattr(rbcdev, "_spin_up", real)
    assert developed_state(p, 0.04, seed=4, progress=False).path.parent == cache
    # cache=False: a spin-up, not the shipped file
    calls = []
    monkeypatch.setattr(rbcdev, "_spin_up", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    assert np.array_equal(developed_state(p, 0.04, seed=3, cache=False, progress=False).X, X0) and calls
    # a shipped file recording other parameters under that name: reported, then the cache / a spin-up
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    rbc.save_npz_entry(ship / d.path.name, {**spec, "Ra": 6e4}, dict(nusselt_mean=9.0, nusselt_std=0.0, tails={}),
                       X=np.zeros_like(X0), times=np.zeros(2), nusselt=np.zeros(2))
    with pytest.warns(RuntimeWarning, match="stale entry.*looking in the user's cache instead"):
        d3 = developed_state(p, 0.04, seed=3, progress=False)
    assert np.array_equal(d3.X, X0) and d3.path.parent == cache and d3.nusselt_mean != 9.0


def test_rbc_state_file_round_trip_3d(tmp_path):
    """A 3D convection plant written to disk and read back continues bit for bit (its
    params hold tuples, which the file keeps as lists); another grid is refused."""
    from flowenvs.physics.state_io import StateMismatch, load_state, save_state

    p = RBCParams(Ra=5e4, nx=8, ny=8, alpha_y=1.0, nz=13, dt=5e-5)
    a = RBCPlant(p)
    a.reset(theta_noise(a, 1e-3, seed=1))
    a.step(None, 3)
    save_state(tmp_path / "s.npz", a)
    b = RBCPlant(p)
    load_state(tmp_path / "s.npz", b)
    a.step(None, 4)
    b.step(None, 4)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.Y, b.Y) and np.array_equal(a.t, b.t)
    with pytest.raises(StateMismatch, match="nz: file 13, plant 17"):
        load_state(tmp_path / "s.npz", RBCPlant(RBCParams(Ra=5e4, nx=8, ny=8, alpha_y=1.0, nz=17, dt=5e-5)))


def test_diverging_spinup_raises_and_leaves_no_entry(cache):
    p = RBCParams(Ra=1e5, nx=32, nz=17, dt=2e-4)
    with pytest.raises(RuntimeError, match=r"diverged.*Ra=100000, Pr=7, grid 32 x 17.*dt=0\.0002"):
        developed_state(p, 0.05, progress=False)
    assert not cache.exists() or not list(cache.iterdir())


def test_tails_warning_of_a_preset_grid_says_so(cache):
    """A developed start on the preset's own grid that fails the tails measure (here a spin-up
    far too short: the seeded noise is still there) warns too, and says that the grid is the
    preset's and where its Nu was checked against finer grids."""
    with pytest.warns(ResolutionWarning, match=r"spectral tails.*This is the preset grid.*'Resolution'"):
        env = gym.make("RBCSuppress-v0", Ra=5e4, spinup_time=0.002)
    cfg = env.unwrapped.config
    assert (cfg.nx, cfg.nz) == (192, 33) and not cfg._user_grid


def test_prepare_then_env_uses_the_entry(cache, monkeypatch):
    kw = dict(TINY, spinup_time=0.04, episode_time=10 * 15 * 5e-5, control_interval=15)
    with pytest.warns(ResolutionWarning, match="horizontal resolution"):
        path = prepare("RBCSuppress-v0", progress=False, **kw)
    assert path.exists() and path.parent == cache
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    monkeypatch.setattr(rbcdev, "_spin_up", lambda *a, **k: pytest.fail("spin-up although prepared"))
    with pytest.warns(ResolutionWarning, match="spectral tails") as rec:  # the grid itself: warned once already
        env = gym.make("RBCSuppress-v0", **kw)
    assert not any("preset grid" in str(w.message) for w in rec)  # the user set this grid
    assert env.unwrapped.config.initial_state == "developed"
    assert env.unwrapped._task.developed.path == path
    assert max(env.unwrapped._task.developed.tails.values()) > 1e-4  # 16 x 17 at 5e4: under-resolved
    o0, _ = env.reset(seed=0)
    o1, _ = env.reset(seed=1)
    assert not np.allclose(o0, o1)  # random phase
    assert env.unwrapped.initial_nusselt > 1.5
    for _ in range(10):
        _, r, term, trunc, info = env.step(env.action_space.sample())
        assert not term
    assert trunc and np.isfinite(r)
    # a roll start is prepared on disk too
    p2 = prepare("RBCSuppress-v0", progress=False, Ra=3e4)
    assert p2.exists() and p2.name.startswith("rbc-rolls-")
    assert prepare("RBCLinear-v0") is None
    with pytest.raises(ValueError, match="not a convection env"):
        prepare("ChannelDrag-v0")


def test_developed_3d_cheap(cache):
    kw = dict(Ra=5e4, nx=8, nz=13, dt=5e-5, control_interval=10, episode_time=5 * 10 * 5e-5, spinup_time=0.04)
    with pytest.warns(ResolutionWarning):
        env = gym.make("RBCSuppress3D-v0", **kw)
    env.reset(seed=0)
    assert env.unwrapped.config.initial_state == "developed"
    for _ in range(5):
        _, r, term, trunc, info = env.step(env.action_space.sample())
        assert not term and info["nu_lower"] > 1.0


# ----------------------------------------------------------------------------- walls
def test_roll_start_uses_finite_walls(cache):
    wall = (0.2, 0.5)
    c_iso = RBCSuppressConfig()
    c_w = RBCSuppressConfig(plant_kwargs={"wall_lower": wall})
    r_iso = envrbc._initial_rolls(c_iso)
    r_w = envrbc._initial_rolls(c_w)
    ref = steady_rolls(1e4, 7.0, 3.0, nz=33, nx=22, wall_lower=wall)
    assert np.array_equal(r_w.X, ref.X)
    assert abs(r_w.nusselt - r_iso.nusselt) > 0.05  # a poorly conducting wall changes the rolls
    # the rolls are a fixed point of the finite-wall plant: a short run leaves them be
    env = gym.make("RBCSuppress-v0", plant_kwargs={"wall_lower": wall}, noise=0.0, random_phase=False,
                   episode_time=0.02)
    env.reset(seed=0)
    nu0 = env.unwrapped.initial_nusselt
    for _ in range(10):
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    assert abs(0.5 * (info["nu_lower"] + info["nu_upper"]) - nu0) < 1e-6


def test_roll_onset_check_uses_walls():
    """Below the isothermal onset of wavenumber 3 nothing convects; a finite wall of low
    conductivity lowers the onset, so rolls then exist at the same Ra."""
    Ra = 1900.0  # above Ra_c = 1707.8 of k = 3.12, but the k = 3 onset is about 1709
    lo = rbc.wtheta_system(Ra, 7.0, np.array([9.0]), rbc.ChebyshevGrid(33, 0.0, 1.0)).eigenvalues(0)[0].real
    assert lo > 0  # sanity: k = 3 grows at 1900 with isothermal walls
    Ra = 1650.0
    iso = envrbc._initial_rolls(RBCSuppressConfig(Ra=Ra))
    assert iso is None
    r = envrbc._initial_rolls(RBCSuppressConfig(Ra=Ra, plant_kwargs={"wall_lower": (0.5, 0.2), "wall_upper": (0.5, 0.2)}))
    assert r is not None and r.nusselt > 1.0


# ----------------------------------------------------------------------------- runs
@pytest.mark.parametrize("action", ["zero", "random", "constant"])
def test_ra3e4_preset_runs_an_episode(cache, action):
    """The issue's case: Ra 3e4 diverged within 20 env steps under a constant action on the
    old grid and step; the preset runs whole episodes (zero, full-amplitude random, constant)."""
    env = gym.make("RBCSuppress-v0", Ra=3e4)
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    const = np.where(np.arange(32) < 16, 1.0, -1.0).astype(np.float32)
    n = 0
    while True:
        a = {"zero": np.zeros(32), "random": rng.uniform(-1, 1, 32), "constant": const}[action]
        _, r, term, trunc, info = env.step(a.astype(np.float32))
        n += 1
        assert not term, f"diverged after {n} steps (cfl {info['cfl']:.2f})"
        if trunc:
            break
    assert n == 300 and info["cfl"] < 0.8


def test_steady_rolls_retries_smaller_dt(monkeypatch):
    """A default roll step that diverges is halved until the march is stable; the fixed
    point does not depend on the step (same Nu as today's step to 1e-8)."""
    ref = steady_rolls(1e4, 7.0, 3.0, nz=17, nx=12)
    monkeypatch.setattr(rbcrolls, "_ROLL_CACHE", {})
    monkeypatch.setattr(rbcrolls, "_default_dt", lambda Ra: 2e-2)  # diverges at Ra 1e4
    st = steady_rolls(1e4, 7.0, 3.0, nz=17, nx=12)
    assert st.residual < 1e-10 and abs(st.nusselt - ref.nusselt) < 1e-8
    monkeypatch.setattr(rbcrolls, "_ROLL_CACHE", {})
    with pytest.raises(RuntimeError, match=r"diverged at Ra=10000, Pr=7, alpha=3 on 12 x 17 with dt=0.05"):
        steady_rolls(1e4, 7.0, 3.0, nz=17, nx=12, dt=0.05)


# ----------------------------------------------------------------------------- heavy
@pytest.mark.expensive
@pytest.mark.parametrize("Ra", [1e5, 3e5])
def test_preset_developed_random_actions(cache, Ra):
    """The preset's developed start and an episode of full-amplitude random actions."""
    env = gym.make("RBCSuppress-v0", Ra=Ra)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for i in range(env.unwrapped.config.n_steps):
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 32).astype(np.float32))
        assert not term, f"diverged at env step {i}"
    assert trunc
