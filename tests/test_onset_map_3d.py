"""The 3D controlled-onset map (scripts/rbc_onset_map.py --3d, issue 10): on a small 3D box
the conduction state grows from small perturbations without control and is held by the
LQG designed at the plant's Ra; the script's linear picture finds the growing band of the
box (none below onset, all of it controlled by the LQG) and the proportional loop unstable
at Ra 1e4, as the map reports."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401
from flowenvs.controllers import LQGController
from repo_scripts import load_script


@pytest.fixture(scope="module")
def onset():
    return load_script("scripts/rbc_onset_map.py")


def _env(Ra, **kw):
    # 8 x 8 x 17: kx, ky in -3..3, so the box's growing band at Ra 1e4 is |k| <= 4.24
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the coarse grid warns (resolution); fine for the linear regime
        return gym.make("RBCSuppress3D-v0", Ra=Ra, nx=8, ny=8, nz=17, initial_state="modes", init_amplitude=1e-4,
                        episode_time=0.16, **kw)


def test_3d_conduction_grows_uncontrolled_and_the_lqg_holds_it(onset):
    env = _env(1e4)
    free = onset.summarise(onset.episode(env, None, seed=0))
    lqg = LQGController.from_env(env)
    held = onset.summarise(onset.episode(env, lqg, seed=0))
    env.close()
    # growth rate ~80 per diffusion time: Nu - 1 rises from ~1e-8 to convection within 0.16
    assert not free["held"] and free["final"] > 0.1
    assert held["held"] and not held["diverged"]
    assert held["final"] < 1e-3 * free["final"]
    assert held["sat"] == 0.0  # a linear start: the LQG stays inside the actuator bound


def test_3d_linear_picture(onset):
    env = _env(1e4)
    lqg = LQGController.from_env(env, model_nz=17)
    li = onset.linear_picture(env, lqg, [8.0], nz=17)
    env.close()
    k_lo, k_hi = li["k_growing"]
    assert k_lo <= 3.2 <= k_hi  # the critical wavenumber 3.12 lies in the growing band
    assert k_hi <= np.sqrt(18) + 1e-9 and li["n_growing"] > 0 and li["sigma_max"] > 0
    assert li["uncontrolled"] == 0  # 8 actuators and sensors resolve every mode the 8 x 8 plant holds
    assert li["sigma_P8"] > 0  # one sensor plane at K = 8 does not stabilise Ra 1e4
    env = _env(1500.0)  # below Ra_c = 1708: nothing grows
    li = onset.linear_picture(env, LQGController.from_env(env, model_nz=17), [], nz=17)
    env.close()
    assert li["n_growing"] == 0 and li["sigma_max"] < 0


def test_grid_study_carries_the_fourier_series_to_a_finer_grid():
    """scripts/rbc_grid_3d.py: a 3D state padded to a finer horizontal grid is the same
    field (both series evaluated on one grid agree to round-off), and a coarser target is refused."""
    from flowenvs.physics.rbc import RBCParams, RBCPlant

    g = load_script("scripts/rbc_grid_3d.py")
    p0 = RBCParams(nx=8, ny=8, alpha_y=1.0, nz=9)
    a, b = RBCPlant(p0), RBCPlant(p0.replace(nx=12, ny=12))
    rng = np.random.default_rng(0)
    c = rng.standard_normal((8, 4, 3)) + 1j * rng.standard_normal((8, 4, 3))
    c[4] = 0.0  # the coarse grid's Nyquist row, which its transforms ignore
    mirror = (-np.arange(8)) % 8
    c[:, 0] = 0.5 * (c[:, 0] + np.conj(c[mirror, 0]))  # a real field
    fine = g.pad_modes(c.reshape(32, 3), a, b).reshape(12, 6, 3)
    va = a.fourier.to_physical(c, padded=False, size=(24, 24))
    vb = b.fourier.to_physical(fine, padded=False, size=(24, 24))
    assert np.abs(va).max() > 1.0
    np.testing.assert_allclose(vb, va, rtol=0, atol=1e-13 * np.abs(va).max())
    with pytest.raises(ValueError, match="refines"):
        g.pad_modes(fine.reshape(72, 3), b, a)


def test_grid_study_exports_the_start_for_dedalus(tmp_path):
    """scripts/rbc_grid_3d.py --export: the Chebyshev coefficients of theta at the plant's x-y
    points give, at a height between the nodes, the plant's own sensor plane there (another
    route: its interpolation matrix and band-limited values); w vanishes at the walls."""
    from flowenvs.physics.rbc import RBCParams, RBCPlant

    g = load_script("scripts/rbc_grid_3d.py")
    p = RBCPlant(RBCParams(nx=8, ny=6, alpha_y=1.0, nz=9))
    rng = np.random.default_rng(1)
    X = 0.1 * (rng.standard_normal(p.X.shape[1:]) + 1j * rng.standard_normal(p.X.shape[1:]))
    Y = 0.1 * (rng.standard_normal(p.Y.shape[1:]) + 1j * rng.standard_normal(p.Y.shape[1:]))
    for j in (p.cheb.lower, p.cheb.upper):  # w = theta = 0 at the walls
        X[:, j] = X[:, p.nz + j] = 0.0
    path = tmp_path / "start.npz"
    g.export_start(p, X, Y, path, dict(source="test"))
    st = np.load(path)
    coef = st["grid_coef"]
    assert coef.shape == (6, 8, 4, 9) and float(st["Ly"]) == pytest.approx(2 * np.pi)
    z = 0.37
    theta = np.polynomial.chebyshev.chebval(2 * z - 1, np.moveaxis(coef[:, :, 3], -1, 0))
    plane = p.sensors(heights=[z])[0, 0]  # (ny, nx) at the native points
    assert np.abs(plane).max() > 1e-2
    np.testing.assert_allclose(theta, plane, rtol=0, atol=1e-12 * np.abs(plane).max())
    walls = np.polynomial.chebyshev.chebval(np.array([-1.0, 1.0]), np.moveaxis(coef[:, :, 2], -1, 0))
    assert np.abs(walls).max() < 1e-12


def _small_3d_start(seed):
    """Params of a small 3D box just above onset and a random state of it (zero at the walls)."""
    from flowenvs.physics.rbc import RBCParams, RBCPlant

    p = RBCParams(Ra=3000.0, nx=8, ny=6, alpha_y=1.0, nz=9, dt=1e-3)
    plant = RBCPlant(p)
    rng = np.random.default_rng(seed)
    X = 1e-2 * (rng.standard_normal(plant.X.shape[1:]) + 0j)
    Y = 1e-2 * (rng.standard_normal(plant.Y.shape[1:]) + 0j)
    for j in (plant.cheb.lower, plant.cheb.upper):
        X[:, j] = X[:, plant.nz + j] = 0.0
    return p, X, Y


def test_grid_study_reuses_a_saved_record_only_from_the_same_run(tmp_path, capsys):
    """scripts/rbc_grid_3d.py --reuse: a record saved from a longer run, cut to a shorter
    window, is the new run of that window bit for bit (the same start, dt and sampling); a
    record of another start or sampling is not reused, nor one too short."""
    import json

    from flowenvs.physics.rbc import RBCPlant, free_fall_time

    g = load_script("scripts/rbc_grid_3d.py")
    p, X, Y = _small_3d_start(seed=2)
    plant = RBCPlant(p)
    tff = free_fall_time(p.Ra, p.Pr)
    sample = 0.5
    t, nu, cpu = g.run(plant, X, Y, 3.0, sample, tff)
    key = g.run_key(p, sample, X, Y)
    path = tmp_path / "grid3d.json"
    path.write_text(json.dumps(dict(key=key, records={"8x6x9": dict(t=t.tolist(), nu=nu.tolist(), cpu_per_step=cpu,
                                                                    tails_end={"fourier": 0.0})})))
    saved = g.load_saved(path, key)
    got = g.saved_record(saved, "8x6x9", 1.5)
    t2, nu2, _ = g.run(RBCPlant(p), X, Y, 1.5, sample, tff)
    assert t2[-1] >= 1.5 and len(t2) < len(t) and abs(nu2[-1] - 1.0) > 1e-6  # a shorter window, not still
    np.testing.assert_array_equal(got[0], t2)
    np.testing.assert_array_equal(got[1], nu2)
    assert g.saved_record(saved, "8x6x9", 4.0) is None  # too short
    assert g.saved_record(saved, "12x8x9", 1.5) is None  # another grid
    Y2 = Y.copy()
    Y2[1, 3] += 1e-12
    assert g.load_saved(path, g.run_key(p, sample, X, Y2)) == {}
    assert g.load_saved(path, g.run_key(p, 0.25, X, Y)) == {}
    assert "nothing reused" in capsys.readouterr().out


def test_grid_study_resumes_from_its_checkpoint_bit_for_bit(tmp_path):
    """scripts/rbc_grid_3d.py --resume: a run stopped after 1.5 t_ff (its checkpoint) and carried on
    to 3 t_ff gives the uninterrupted 3 t_ff record exactly (the multistep history is in the
    checkpoint: restarting SBDF2 there changes the record); a checkpoint of another start is not used."""
    from flowenvs.physics.rbc import RBCPlant, free_fall_time

    g = load_script("scripts/rbc_grid_3d.py")
    p, X, Y = _small_3d_start(seed=3)
    tff = free_fall_time(p.Ra, p.Pr)
    sample = 0.25
    key = g.run_key(p, sample, X, Y)
    t, nu, _ = g.run(RBCPlant(p), X, Y, 3.0, sample, tff)
    ck = tmp_path / "ckpt.npz"
    msgs = []
    t1, nu1, _ = g.run(RBCPlant(p), X, Y, 1.5, sample, tff, ckpt=ck, key=key, log=lambda *a, **k: msgs.append(a[0]))
    assert ck.exists() and len(t1) < len(t)
    t2, nu2, _ = g.run(RBCPlant(p), X, Y, 3.0, sample, tff, ckpt=ck, key=key, resume=True,
                       log=lambda *a, **k: msgs.append(a[0]))
    assert any(f"resumed at {t1[-1]:.2f} t_ff" in m for m in msgs)
    assert abs(nu[-1] - nu[len(t1) - 1]) > 1e-9  # the record still moves after the stop
    np.testing.assert_array_equal(t2, t)
    np.testing.assert_array_equal(nu2, nu)
    # --reuse: the record of the 3 t_ff checkpoint cut to 1.5 t_ff is the 1.5 t_ff run's
    got = g.checkpoint_record(ck, RBCPlant(p), key, 1.5)
    np.testing.assert_array_equal(got[0], t1)
    np.testing.assert_array_equal(got[1], nu1)
    assert got[3]["t_ff"] == t[-1] and got[2] > 0
    assert g.checkpoint_record(ck, RBCPlant(p), key, 4.0) is None  # too short
    # the same stop with the multistep history dropped: the record differs after it
    restarted = RBCPlant(p)
    restarted.reset(X[None], Y[None])
    restarted.step(nsteps=int(round(sample * tff / p.dt)) * (len(t1) - 1))
    restarted.stepper.reset_history()
    restarted.step(nsteps=int(round(sample * tff / p.dt)))
    assert abs(float(restarted.nusselt()[0].mean()) - nu[len(t1)]) > 1e-5  # found 3.8e-5 (Nu - 1 = -2.7e-3)
    # a checkpoint of another start starts afresh
    msgs.clear()
    t3, nu3, _ = g.run(RBCPlant(p), 2 * X, 2 * Y, 1.5, sample, tff, ckpt=ck, key=g.run_key(p, sample, 2 * X, 2 * Y),
                       resume=True, log=lambda *a, **k: msgs.append(a[0]))
    assert any("not used: another start" in m for m in msgs) and t3[0] == 0.0 and len(t3) == len(t1)
