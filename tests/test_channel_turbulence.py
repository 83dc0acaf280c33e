"""Turbulent-channel machinery: checkpoints, resumed spin-ups, the symmetric implicit solver,
grid interpolation, seeded starts from snapshots, friction relations and the cache."""

import json

import numpy as np
import pytest

from flowenvs.cache import cache_dir, cache_key
from flowenvs.core.imex import SymmetricSolver
from flowenvs.physics.channel import ChannelParams, ChannelPlant
from flowenvs.physics.channel_turbulence import (
    Snapshots,
    box_params,
    dean_drag,
    friction,
    interpolate_state,
    save_snapshots,
    seeded_start,
    spin_up,
)
from flowenvs.physics.state_io import StateMismatch, load_state, read_meta, save_state

SMALL = dict(Re=2000.0, alpha=1.0, beta=2.0, nx=8, nz=8, ny=17, dt=0.01)


def _plant(batch=1, **kw):
    p = ChannelParams(**{**SMALL, **kw})
    pl = ChannelPlant(p, batch=batch)
    V, E = pl.random_perturbation(np.random.default_rng(1), 0.05)
    pl.reset(V, E)
    return pl


@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
def test_checkpoint_resumes_bit_for_bit(tmp_path, scheme):
    a = _plant(batch=2, scheme=scheme)
    a.step(a.travelling_wave(0.1, -2.0), nsteps=5)
    save_state(tmp_path / "ck.npz", a, {"x": np.arange(3)}, note="mid")
    a.step(a.travelling_wave(0.1, -2.0), nsteps=7)
    b = ChannelPlant(a.params, batch=2)
    meta, arrays = load_state(tmp_path / "ck.npz", b)
    assert meta == {"note": "mid"} and np.array_equal(arrays["x"], np.arange(3))
    b.step(b.travelling_wave(0.1, -2.0), nsteps=7)
    assert np.array_equal(a.V, b.V) and np.array_equal(a.E, b.E) and np.array_equal(a.t, b.t)


def test_checkpoint_refuses_other_plants_and_garbage(tmp_path):
    a = _plant()
    save_state(tmp_path / "ck.npz", a)
    with pytest.raises(StateMismatch, match="dt: file 0.01, plant 0.02"):
        load_state(tmp_path / "ck.npz", ChannelPlant(a.params.replace(dt=0.02)))
    with pytest.raises(StateMismatch, match="batch"):
        load_state(tmp_path / "ck.npz", ChannelPlant(a.params, batch=2))
    (tmp_path / "bad.npz").write_bytes(b"not a state")
    with pytest.raises(StateMismatch, match="not a readable"):
        read_meta(tmp_path / "bad.npz")
    assert read_meta(tmp_path / "ck.npz")["params"]["nx"] == 8


def test_interrupted_spin_up_equals_uninterrupted(tmp_path):
    p = ChannelParams(**SMALL)
    ck = tmp_path / "run.npz"
    spin_up(ChannelPlant(p), 0.6, amplitude=0.05, checkpoint=ck, checkpoint_every=0.2, stats_from=0.3,
            sample_every=0.1, progress=False)
    a = ChannelPlant(p)
    ra = spin_up(a, 1.0, amplitude=0.05, checkpoint=ck, stats_from=0.3, sample_every=0.1, progress=False)
    b = ChannelPlant(p)
    rb = spin_up(b, 1.0, amplitude=0.05, stats_from=0.3, sample_every=0.1, progress=False)
    assert np.array_equal(a.V, b.V)
    assert np.array_equal(ra.t, rb.t) and np.array_equal(ra.drag, rb.drag) and ra.n_stats == rb.n_stats == 8
    for k in ("U", "uu", "vv", "ww", "uv"):
        assert np.array_equal(ra.profiles[k], rb.profiles[k])
    with pytest.raises(ValueError, match="statistics from"):
        spin_up(ChannelPlant(p), 1.2, checkpoint=ck, stats_from=0.5, progress=False)


def test_symmetric_solver_equals_the_dense_inverse():
    pl = _plant()
    for s in (pl.sys_v, pl.sys_eta):
        S = s.solver(1.5, 0.02)
        assert isinstance(S, SymmetricSolver)
        A = s.operator(1.5, 0.02)
        x = np.random.default_rng(0).standard_normal((3, pl.n_modes, pl.ny)) * (1 + 1j)
        ref = np.stack([np.linalg.solve(A, xb[..., None])[..., 0] for xb in x])
        assert np.abs(S(x) - ref).max() < 1e-10 * np.abs(ref).max()
    # an operator that does not commute with the reflection is refused
    inv = np.linalg.inv(np.eye(5) + np.triu(np.ones((5, 5))))[None]
    with pytest.raises(ValueError, match="reflection"):
        SymmetricSolver(inv, np.zeros(1, int), np.ones(5))


def test_reflections_commute_with_the_dns():
    """z -> -z and y -> -y are symmetries of the uncontrolled channel: reflecting, then
    stepping, equals stepping, then reflecting (through the drag, energy and wall shear)."""
    pl = _plant()
    pl.step(nsteps=3)
    snap_states = [(pl.V[0].copy(), pl.E[0].copy())]
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "s.npz"
        save_snapshots(path, pl.params, snap_states, mean_drag=2.0)
        snap = Snapshots(path)
        ref = ChannelPlant(pl.params)
        ref.reset(snap.V[:1], snap.E[:1])
        D0, E0 = ref.drag()[0], ref.kinetic_energy()[0]
        ref.step(nsteps=10)
        for seed in range(6):
            q = ChannelPlant(pl.params)
            V, E = snap.start(q, np.random.default_rng(seed))
            q.reset(V[None], E[None])
            assert abs(q.drag()[0] - D0) < 1e-12 * D0 and abs(q.kinetic_energy()[0] - E0) < 1e-10 * E0
            q.step(nsteps=10)
            assert abs(q.drag()[0] - ref.drag()[0]) < 1e-10 * D0
            assert abs(q.kinetic_energy()[0] - ref.kinetic_energy()[0]) < 1e-9 * E0
        starts = [Snapshots(path).start(ChannelPlant(pl.params), np.random.default_rng(s))[0] for s in (0, 0, 1)]
        assert np.array_equal(starts[0], starts[1]) and not np.allclose(starts[0], starts[2])
        with pytest.raises(ValueError, match="nx"):
            snap.check(pl.params.replace(nx=16))


def test_interpolation_to_a_finer_grid_is_exact():
    pl = _plant()
    pl.step(nsteps=4)
    fine = ChannelPlant(pl.params.replace(nx=12, nz=12, ny=25))
    pl.wall[:] = 0.0
    V, E = interpolate_state(pl, fine)
    fine.reset(V, E)
    assert abs(fine.drag()[0] - pl.drag()[0]) < 1e-10
    assert abs(fine.flux()[0] - 4 / 3) < 1e-13
    # back to the coarse grid: the same state (the fine one holds the same polynomials)
    V2, E2 = interpolate_state(fine, ChannelPlant(pl.params))
    scale = np.abs(pl.V).max()
    assert np.abs(V2 - pl.V).max() < 1e-12 * scale and np.abs(E2 - pl.E).max() < 1e-12 * np.abs(pl.E).max()


def test_friction_relations_and_dean():
    # Dean: C_f = 0.073 Re_b^-1/4 with Re_b = (4/3) Re, C_f = 4.5 D / Re
    D = dean_drag(2000.0)
    assert abs(4.5 * D / 2000.0 - 0.073 * (2000 * 4 / 3) ** -0.25) < 1e-15
    assert 4.50 < D < 4.53
    f = friction(7.71, 4200.0)
    assert abs(f["Re_tau"] - np.sqrt(7.71 * 4200)) < 1e-12 and 179 < f["Re_tau"] < 181
    # the fluctuation uv profile is the plant's Reynolds stress
    pl = _plant()
    pl.step(nsteps=2)
    assert np.allclose(pl.fluctuation_profiles()["uv"], pl.reynolds_stress(), rtol=0, atol=1e-15)
    V, E = seeded_start(pl, 3, 0.05)
    assert V.shape == pl.V.shape and np.array_equal(V[0], seeded_start(pl, 3, 0.05)[0][0])


def test_box_presets_and_cache(monkeypatch, tmp_path):
    p = box_params("minimal")
    assert (p.Re, p.nx, p.ny, p.nz) == (4200.0, 16, 65, 16) and abs(p.Lx - 2.67) < 1e-12 and abs(p.Lz - 0.8) < 1e-12
    with pytest.raises(ValueError, match="box"):
        box_params("huge")
    monkeypatch.setenv("FLOWENVS_CACHE", str(tmp_path))
    assert cache_dir() == tmp_path / "v1" and (tmp_path / "v1").is_dir()
    spec = {"Re": 4200.0, "nx": 16}
    assert cache_key("x", spec) == cache_key("x", json.loads(json.dumps(spec)))
    assert cache_key("x", spec) != cache_key("x", {**spec, "nx": 32})


@pytest.mark.expensive
def test_minimal_channel_sustains_turbulence_at_re_tau_180():
    """From the seeded trigger, the minimal box reaches and keeps turbulence: time-mean
    D over t = 100-200 within 8% of the Re_tau = 180 value (D = 180^2 / 4200 = 7.71);
    measured 7.6 over t = 100-1100 in the long run."""
    pl = ChannelPlant(box_params("minimal"))
    r = spin_up(pl, 200.0, amplitude=0.3, stats_from=100.0, progress=False)
    D = r.mean_drag()[0]
    assert abs(D / 7.71 - 1) < 0.08
    assert r.drag[r.window(), 0].min() > 4.0  # never relaminarised (laminar 2)
