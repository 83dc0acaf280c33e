"""flowenvs.robustness: the nominal LQG on mismatched plants (docs/robustness.md)."""

import numpy as np
import pytest

from flowenvs import robustness as R
from flowenvs.controllers.lqg import cached_design
from flowenvs.linear.rbc import discrete_model

RA, PR, K = 2000.0, 7.0, 3.5
SMALL = R.Design(nz=17)  # a cheaper design model for most checks


def _separation_rate(comp, dt_c):
    """Separation principle: the nominal loop's eigenvalues are those of the regulator
    and of the estimator."""
    er, ee = comp.closed_loop_eigenvalues()
    return np.log(max(np.abs(er).max(), np.abs(ee).max())) / dt_c


def test_compensator_is_the_envs_design():
    d = R.Design()
    comp = R.compensator(K, Ra=1e4, Pr=PR, design=d)
    env = cached_design(1e4, PR, K, 33, 4e-4, "sbdf2", 5, (0.2, 0.5, 0.8), 0.1, 1e3, "theta", 1e-6, 20.0)
    assert comp is env  # the memoised design of LQGController for RBCSuppress-v0


@pytest.mark.parametrize(
    "design",
    [
        SMALL,
        SMALL.replace(walls=("lower", "upper")),  # double plane
        SMALL.replace(actuator_lag=0.003),  # the compensator knows the lag
        SMALL.replace(wall_lower=(0.2, 0.5), wall_upper=(0.1, 2.0)),  # C3 on its own plant
        SMALL.replace(model_nz=9),  # truncated, plant of the same size
        SMALL.replace(wall_lower=(0.2, 0.5, 0.3), wall_upper=(0.1, 2.0, 0.3)),  # dynamic walls
    ],
    ids=["single", "double", "lag", "walls", "model_nz", "dynamic-walls"],
)
def test_no_mismatch_obeys_the_separation_principle(design):
    comp = R.compensator(K, Ra=RA, Pr=PR, design=design)
    nz_plant = design.model_nz  # None: the design's own nz
    g = R.closed_loop_growth_rate(K, Ra=RA, Pr=PR, design=design, nz_plant=nz_plant)
    assert g == pytest.approx(_separation_rate(comp, design.control_dt), rel=1e-7)
    assert g < 0


def test_mismatches_change_the_rate_and_vanishing_ones_do_not():
    g0 = R.closed_loop_growth_rate(K, Ra=RA, Pr=PR, design=SMALL)
    assert R.closed_loop_growth_rate(K, Ra=RA, Pr=PR, design=SMALL, actuator_lag=1e-10) == pytest.approx(g0, rel=1e-6)
    wall = (1e-3, 1e6)  # kappa / d -> infinity: the isothermal plant
    assert R.closed_loop_growth_rate(K, Ra=RA, Pr=PR, design=SMALL, wall_lower=wall) == pytest.approx(g0, rel=1e-5)
    for kw in (dict(Ra_plant=3000.0), dict(Pr_plant=1.0), dict(delta_k=0.3), dict(actuator_lag=0.002),
               dict(sensor_heights=(0.25, 0.5, 0.8)), dict(wall_lower=(0.3, 0.5)), dict(input_gain=1.1)):
        assert abs(R.closed_loop_growth_rate(K, Ra=RA, Pr=PR, design=SMALL, **kw) - g0) > 1e-4 * abs(g0), kw


def test_sensor_heights_shortcut_matches_a_fresh_model():
    hs = (0.19, 0.53, 0.77)
    fast = R.plant_model(K, Ra=RA, Pr=PR, design=SMALL, sensor_heights=hs)
    ref = discrete_model(RA, PR, K, 17, 4e-4, "sbdf2", 5, sensor_heights=hs)
    np.testing.assert_allclose(fast.C, ref.C, rtol=1e-12, atol=1e-13)
    np.testing.assert_array_equal(fast.A, ref.A)


def test_rayleigh_limit_is_a_sign_change():
    Ra_max = R.mismatch_limit(K, "Ra_plant", 1e4, 1e6, Ra=1e4, design=SMALL)
    assert 1e4 < Ra_max < 1e6
    lo = R.closed_loop_growth_rate(K, Ra=1e4, design=SMALL, Ra_plant=Ra_max * (1 - 1e-4))
    hi = R.closed_loop_growth_rate(K, Ra=1e4, design=SMALL, Ra_plant=Ra_max * (1 + 1e-4))
    assert lo < 0 < hi


def test_small_gain_bounds_are_conservative():
    """The singular-value test is sufficient: the guaranteed actuator-gain band
    (1 -+ 1 / max sigma(T_i)) lies inside the exact gain margins, and the guaranteed lag
    lies below the exact lag margin."""
    Ra = 20 * 1707.762
    _, sv = R.input_sensitivity(K, Ra=Ra, design=SMALL, n_freq=200)
    a = 1.0 / sv.max()
    up = R.mismatch_limit(K, "input_gain", 1.0, 10.0, Ra=Ra, design=SMALL, num=12)
    down = R.mismatch_limit(K, "input_gain", 1.0, 0.05, Ra=Ra, design=SMALL, num=12)
    assert down <= 1.0 - a + 1e-9 and up >= 1.0 + a - 1e-9
    assert down > 0.05 and up < 10.0  # finite margins: the test is not vacuous
    tau_sv = R.lag_bound_sv(K, Ra=Ra, design=SMALL, n_freq=200)
    tau = R.mismatch_limit(K, "actuator_lag", 1e-5, 0.1, Ra=Ra, design=SMALL, num=16)
    assert 0 < tau_sv <= tau < 0.1


def test_double_plane_sensitivity_is_mimo():
    d = SMALL.replace(walls=("lower", "upper"))
    _, sv = R.input_sensitivity(K, Ra=RA, design=d, n_freq=20)
    assert sv.shape == (20,) and np.all(np.isfinite(sv))
    assert R.compensator(K, Ra=RA, design=d).K.shape[0] == 2


def test_bad_input():
    with pytest.raises(ValueError, match="delta_k"):
        R.closed_loop_growth_rate(K, Ra=RA, delta_k=-K)
    with pytest.raises(ValueError, match="k must"):
        R.closed_loop_growth_rate(0.0, Ra=RA)
    with pytest.raises(ValueError, match="Ra_plant"):
        R.closed_loop_growth_rate(K, Ra=RA, Ra_plant=-1.0)
    with pytest.raises(ValueError, match="sensor_heights"):
        R.closed_loop_growth_rate(K, Ra=RA, sensor_heights=(0.2, 0.5))
    with pytest.raises(ValueError, match="sequence of heights in \\(0, 1\\), got 'abc'"):
        R.closed_loop_growth_rate(K, Ra=RA, sensor_heights="abc")
    with pytest.raises(ValueError, match="design"):
        R.closed_loop_growth_rate(K, Ra=RA, design={"nz": 17})
    with pytest.raises(ValueError, match="parameter"):
        R.mismatch_limit(K, "Ra", 1.0, 2.0, Ra=RA)
    with pytest.raises(ValueError, match="wall_lower"):
        R.Design(wall_lower=(1.0, -1.0))
    with pytest.raises(ValueError, match="actuator_lag"):
        R.lag_bound_sv(K, Ra=RA, design=SMALL.replace(actuator_lag=0.001))


def _dns_rates(plant_walls, ctrl_walls, lag, k=5.0, steps=100, fit=50):
    """Closed-loop growth rates of the linear DNS (2D, modes k, 2k, 3k) run by the env's
    LQGController: log-slope of each mode's norm over the last ``fit`` env steps.  The
    actuator lag is applied per solver step as docs/robustness.md defines it; theta_max
    is huge, so nothing saturates."""
    from flowenvs.controllers.lqg import LQGController
    from flowenvs.physics.rbc import RBCParams, RBCPlant

    Ra = 20 * 1707.762
    prm = RBCParams(Ra=Ra, alpha_x=k, nx=8, nz=17, dt=4e-4, wall_lower=plant_walls, wall_upper=plant_walls)
    pl = RBCPlant(prm, linear=True)
    ctl = LQGController(prm, 5, 1e12, 8, 8, design_walls=ctrl_walls)
    rng = np.random.default_rng(3)
    X = np.zeros((1, pl.n_modes, 2 * pl.nz), complex)
    X[0, 1:, pl.nz + 1:pl.nz + pl.nz - 1] = 1e-3 * rng.standard_normal((pl.n_modes - 1, pl.nz - 2))
    pl.reset(X)
    e = 0.0 if lag is None else np.exp(-pl.params.dt / lag)
    wall = np.zeros((1,) + pl.mode_shape, complex)
    norms = []
    start = np.array([True])
    for _ in range(steps):
        cmd = pl.wall_from_values(ctl.act(pl.sensors(8), start) * 1e12)
        start = np.array([False])
        for _ in range(5):
            wall = e * wall + (1 - e) * cmd
            pl.step(wall, 1)
        norms.append(np.linalg.norm(pl.X[0, 1:], axis=1))
    n = np.log(np.array(norms))[-fit:]
    return np.polyfit(np.arange(fit) * 2e-3, n, 1)[0]  # one slope per mode k, 2k, 3k


@pytest.mark.parametrize(
    "plant_walls, ctrl_walls, lag",
    [((0.05, 1.0), "plant", None), ((0.05, 1.0), "isothermal", None), (None, "plant", 0.003)],
    ids=["C3-on-walls", "C1-on-walls", "lagged-plant"],
)
def test_linear_dns_with_the_env_controller_confirms_the_prediction(plant_walls, ctrl_walls, lag):
    """The robustness prediction (model) against the linear DNS in closed loop with the
    envs' LQGController: the same rates, stable (C3) and unstable (C1 on finite walls, a
    lag the compensator ignores)."""
    d = R.Design(nz=17, wall_lower=plant_walls if ctrl_walls == "plant" else None,
                 wall_upper=plant_walls if ctrl_walls == "plant" else None)
    kw = dict(wall_lower=plant_walls, wall_upper=plant_walls, actuator_lag=lag)
    pred = [R.closed_loop_growth_rate(kk, Ra=20 * 1707.762, design=d, **kw) for kk in (5.0, 10.0, 15.0)]
    got = _dns_rates(plant_walls, ctrl_walls, lag)
    assert got[0] == pytest.approx(pred[0], rel=0.03)
    if pred[0] < 0:
        assert got[1] == pytest.approx(pred[1], rel=0.03)
    # (with a growing k mode the float32 actions' round-off of it forces the other modes,
    # so only the dominant mode is compared in the unstable cases)
