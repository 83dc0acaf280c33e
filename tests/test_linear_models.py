"""State-space models of the RBC conduction state (flowenvs.linear.rbc_statespace, issue 3).

Continuous-time (A, B, C, D) with the wall temperature as input, and the discrete-time
model that is the DNS's own linear step composed over one control interval.
Units: d, d^2/kappa, Delta T; Ra on the depth d.
"""

import numpy as np
import pytest
import scipy.linalg

from flowenvs.core import kernels
from flowenvs.linear.rbc import continuous_model, discrete_model, growth_rate
from flowenvs.physics.rbc import RBCParams, RBCPlant

RA, PR = 1.0e4, 7.0


# ----------------------------------------------------------------------------- continuous
def test_continuous_eigenvalues_are_the_growth_rates():
    m = continuous_model(RA, PR, 3.117, nz=33)
    assert m.eigenvalues()[0] == pytest.approx(growth_rate(RA, PR, 3.117, nz=33), abs=1e-9)
    assert m.eigenvalues()[0].real == pytest.approx(71.658, rel=1e-4)  # VALIDATION.md
    assert m.A.shape == (60, 60) and m.B.shape == (60, 1) and m.C.shape == (3, 60) and m.D.shape == (3, 1)


def test_mean_mode_is_heat_equation():
    """k = 0: theta obeys dTheta/dt = Theta'' (decay rates (m pi)^2), the mean flow U
    (Pr (m pi)^2) is decoupled and not driven by the wall temperature."""
    m = continuous_model(RA, PR, 0.0, nz=33)
    ev = np.sort(-m.eigenvalues().real)
    theta_rates = (np.pi * np.arange(1, 4)) ** 2
    for r in theta_rates:
        assert np.min(np.abs(ev - r)) < 1e-8 * r
    # steady response to a unit wall temperature: the conduction profile 1 - z at the sensors
    G0 = m.transfer(0.0)
    np.testing.assert_allclose(G0[:, 0], 1.0 - np.array([0.2, 0.5, 0.8]), atol=1e-10)


@pytest.mark.parametrize("tau", [None, 0.01])
def test_lifts_give_the_same_transfer_function(tau):
    """Node lift (no du/dt term) and smooth lift (wall value a state driven by its rate):
    G_smooth(s) = G_node(s) / s; with the actuator lag both are G_node(s) / (1 + tau s)."""
    node = continuous_model(RA, PR, 3.0, nz=25)
    node_lag = continuous_model(RA, PR, 3.0, nz=25, tau=0.01) if tau else None
    smooth = continuous_model(RA, PR, 3.0, nz=25, lift="smooth", tau=tau)
    for s in (1.0 + 2.0j, 30.0, -5.0 + 50.0j, 400.0j):
        G = node.transfer(s)
        if tau:
            ref = G / (1.0 + tau * s)
            np.testing.assert_allclose(node_lag.transfer(s), ref, rtol=1e-10, atol=1e-14)
        else:
            ref = G / s
        np.testing.assert_allclose(smooth.transfer(s), ref, rtol=1e-9, atol=1e-14)
    # the smooth lift has no feedthrough, the node lift has the wall node's Lagrange weight
    assert np.all(smooth.D == 0.0)
    assert np.any(node.D != 0.0)


def test_nodal_reconstruction_satisfies_boundary_conditions():
    m = continuous_model(RA, PR, 3.0, nz=17, lift="smooth")
    rng = np.random.default_rng(0)
    x = rng.standard_normal(m.n_states)
    X = m.nodal(x)
    n = 17
    assert X[0] == pytest.approx(0.0, abs=1e-13) and X[n - 1] == pytest.approx(0.0, abs=1e-13)  # w = 0
    assert X[n] == pytest.approx(x[-1], abs=1e-13)  # theta(0) = the wall state
    assert X[2 * n - 1] == pytest.approx(0.0, abs=1e-13)  # theta(1) = 0


def test_upper_wall_input_mirrors_lower_wall():
    """Boussinesq symmetry z -> 1 - z, (w, theta) -> -(w, theta): the response to the
    upper wall at z_s equals the response to the lower wall at 1 - z_s."""
    m = continuous_model(RA, PR, 3.0, nz=25, walls=("lower", "upper"))
    assert m.B.shape[1] == 2
    for s in (0.5, 10.0 + 10.0j):
        G = m.transfer(s)
        np.testing.assert_allclose(G[::-1, 1], G[:, 0], rtol=1e-9, atol=1e-14)


def test_model_arguments_are_validated():
    with pytest.raises(ValueError, match="walls"):
        continuous_model(RA, PR, 3.0, walls="top")
    with pytest.raises(ValueError, match="lift"):
        continuous_model(RA, PR, 3.0, lift="cubic")
    with pytest.raises(ValueError, match="k must"):
        continuous_model(RA, PR, -1.0)
    with pytest.raises(ValueError, match="tau"):
        continuous_model(RA, PR, 3.0, tau=0.0)
    with pytest.raises(ValueError, match="sensor_heights"):
        discrete_model(RA, PR, 3.0, sensor_heights=(0.0, 0.5))
    with pytest.raises(ValueError, match="control_interval"):
        discrete_model(RA, PR, 3.0, control_interval=0)
    with pytest.raises(ValueError, match="scheme"):
        discrete_model(RA, PR, 3.0, scheme="rk4")


# ----------------------------------------------------------------------------- discrete vs DNS
def _dns_vs_model(scheme, j, N=5, J=100, amp=1e-12, nz=33, dt=4e-4, seed=0, kernel_setting="auto"):
    """Drive mode j of a 2D DNS (nx = 16, alpha = 1) with a random wall sequence held over
    each control interval, from a random small state; return (DNS, model) sensor series.
    ``kernel_setting``: the DNS's ``FLOWENVS_KERNELS`` (flowenvs.core.kernels)."""
    with kernels.use(kernel_setting):
        return _dns_vs_model_run(scheme, j, N, J, amp, nz, dt, seed)


def _dns_vs_model_run(scheme, j, N, J, amp, nz, dt, seed):
    plant = RBCPlant(RBCParams(Ra=RA, Pr=PR, nx=16, nz=nz, dt=dt, scheme=scheme))
    dm = discrete_model(RA, PR, float(j), nz, dt, scheme, N)
    rng = np.random.default_rng(seed)
    m = dm.n_homogeneous
    y0 = amp * (rng.standard_normal(m) + 1j * rng.standard_normal(m))
    if j == 0:
        y0 = y0.real.astype(complex)  # the mean mode is real
    X = np.zeros((1, plant.n_modes, 2 * plant.nz), dtype=complex)
    X[0, j] = dm.Z @ y0
    plant.reset(X)
    u = amp * (rng.standard_normal(J) + (0.0 if j == 0 else 1j) * rng.standard_normal(J))
    ys = []
    for k in range(J):
        ys.append(plant.sensors_spectral()[0, :, j])
        w = np.zeros((1, plant.n_modes), dtype=complex)
        w[0, j] = u[k]
        plant.step(w, N)
    ym, ss = dm.simulate(u[:, None], dm.from_nodal([X[0, j]], 0.0))
    return np.array(ys), ym, dm.nodal(ss[-1]), plant.X[0, j].copy(), dm, u, X[0, j]


@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
def test_discrete_model_matches_dns(scheme):
    """Small-amplitude DNS, one mode (k = 3, unstable: grows 5e5 times), random wall
    temperature held over each control interval (5 solver steps), 100 intervals: the
    discrete model reproduces the sensors to 6e-11 and the final state to 5e-11 (found:
    sensors 5.4e-12, 5.8e-12, 6.4e-12 and state 3.4e-12, 3.8e-12, 4.5e-12 for sbdf2, cnab2,
    ars443: round-off grown with the mode)."""
    ys, ym, x_model, x_dns, *_ = _dns_vs_model(scheme, 3)
    rel = np.abs(ym - ys).max(axis=1) / np.abs(ys).max(axis=1)
    assert rel.max() < 6e-11
    assert np.linalg.norm(x_model - x_dns) / np.linalg.norm(x_dns) < 5e-11
    assert np.abs(ys[-1]).max() / np.abs(ys[0]).max() > 1e5  # the mode really grew


def test_discrete_model_matches_dns_mean_mode():
    """k = 0 (uniform wall temperature, mean profile) with SBDF2 (found: 4.5e-14)."""
    ys, ym, x_model, x_dns, *_ = _dns_vs_model("sbdf2", 0)
    rel = np.abs(ym - ys).max(axis=1) / np.abs(ys).max(axis=1)
    assert rel.max() < 5e-13


def test_startup_step_matters():
    """After a reset the DNS restarts SBDF2 with one SBDF1 step: the model's start-up map
    is needed for the first interval (found: the steady map there is off by 0.51, the
    start-up map by 1.0e-15).  The DNS runs numpy's code, whose dense solve the model's maps
    are taken from: with the compiled kernels a plant solves in the even/odd basis, which rounds
    differently (1.5e-14 here, where the first interval's sensors are 8e-13 in size; the compiled
    dense solve gives 1.5e-15); tests/test_kernels.py holds the compiled plant to numpy's."""
    ys, ym, _, _, dm, u, x0 = _dns_vs_model("sbdf2", 3, J=3, kernel_setting="numpy")
    assert len(dm.A_start) == 1 and not np.allclose(dm.A_start[0], dm.A)
    s0 = dm.from_nodal([x0], 0.0)
    y_wrong, _ = dm.simulate(u[:, None], s0, startup=False)
    assert np.abs(y_wrong[1] - ys[1]).max() / np.abs(ys[1]).max() > 0.1
    assert np.abs(ym[1] - ys[1]).max() / np.abs(ys[1]).max() < 1e-14


def test_discrete_model_3d_depends_on_modulus_of_k(mode_follows_model):
    """A 3D DNS mode (ky, kx) = (1, 2) follows the model of |k| = sqrt(5) (found: 5.2e-14)."""
    p = RBCParams(Ra=RA, Pr=PR, alpha_x=1.0, alpha_y=1.0, nx=8, ny=8, nz=17, dt=4e-4)
    plant = RBCPlant(p)
    dm = discrete_model(RA, PR, np.sqrt(5.0), 17, 4e-4, "sbdf2", 5)
    mi = 1 * plant.mode_shape[1] + 2
    assert mode_follows_model(plant, dm, mi, 40) < 5e-13


# one solver step of the model against one step of the linear DNS (found: sbdf2 4.5e-14,
# cnab2 1.9e-12 (Crank-Nicolson's explicit L x^n on a random, stiff state), ars443 3.0e-14;
# the mean mode 2.4e-16 to 6.8e-16)
ONE_STEP_TOL = {("sbdf2", 3): 5e-13, ("cnab2", 3): 2e-11, ("ars443", 3): 3e-13}


@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
@pytest.mark.parametrize("j", [3, 0])
def test_step_map_is_one_step_of_the_linear_dns(scheme, j):
    """``DiscreteModel.step_map`` (taken from the stepper applied to unit vectors) on a
    random state with a full history and a new wall value reproduces one solver step of
    ``RBCPlant(linear=True)`` (a separate plant: all modes, complex state, its own mass
    product) at round-off."""
    plant = RBCPlant(RBCParams(Ra=RA, Pr=PR, alpha_x=1.0, nx=8, nz=25, dt=4e-4, scheme=scheme), linear=True)
    dm = discrete_model(RA, PR, float(j), 25, 4e-4, scheme, 1)
    rng = np.random.default_rng(3)
    cplx = 0.0 if j == 0 else 1j  # the mean mode is real
    y0 = rng.standard_normal(dm.n_homogeneous) + cplx * rng.standard_normal(dm.n_homogeneous)
    X = np.zeros((1, plant.n_modes, 2 * plant.nz), dtype=complex)
    X[0, j] = dm.Z @ y0
    plant.reset(X)
    g = [0.3 + 0.2 * cplx, -0.7 + 0.1 * cplx, 0.5]
    w = np.zeros((1, plant.n_modes), dtype=complex)
    hist = [X[0, j].copy()]
    for gi in g[:2]:  # two steps: the history is full
        w[0, j] = gi
        plant.step(w, 1)
        hist.insert(0, plant.X[0, j].copy())
    S, SB = dm.step_map
    s1 = S @ dm.from_nodal(hist[:dm.history], g[1]) + SB[:, 0] * g[2]
    w[0, j] = g[2]
    plant.step(w, 1)
    x = plant.X[0, j]
    err = np.linalg.norm(dm.nodal(s1) - x) / np.linalg.norm(x)
    assert err < ONE_STEP_TOL.get((scheme, j), 7e-15), err


def test_linear_rbc_still_serves_every_name():
    """``flowenvs.linear.rbc`` (one module before the split) re-exports the public names
    of the modules it was split into, as the same objects, and keeps the private names
    that other modules imported from it."""
    from flowenvs.linear import _checks, rbc, rbc_modes, rbc_stability, rbc_statespace

    for mod in (rbc_modes, rbc_stability, rbc_statespace):
        for name in mod.__all__:
            assert getattr(rbc, name) is getattr(mod, name), name
            assert name in rbc.__all__, name
    assert rbc._MIN_NZ_MODEL == _checks.MIN_NZ_MODEL == 6
    assert rbc._check_heights is _checks.check_heights and rbc._check_walls is _checks.check_walls
    assert rbc._check_positive is _checks.check_positive and rbc._pencil is rbc_stability.rayleigh_pencil


# ----------------------------------------------------------------------------- discrete vs expm
ORDERS = {"sbdf2": 2, "cnab2": 2, "ars443": 3}


@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
def test_discrete_free_response_converges_to_expm_at_scheme_order(scheme):
    """On the slowest eigenmodes of A (the physical ones; the stiff Chebyshev modes are
    damped by neither, or mapped near -1 by Crank-Nicolson), the interval map A_d agrees
    with expm(A dt_c) to O(dt^p): halving dt at fixed dt_c divides the error by 2^p."""
    cm = continuous_model(RA, PR, 3.0, nz=25)
    ev, V = np.linalg.eig(cm.A)
    o = np.argsort(-ev.real)
    ev, V = ev[o][:4], V[:, o][:, :4]
    dtc = 2e-3
    E = scipy.linalg.expm(cm.A * dtc)
    errs = []
    for N in (4, 8, 16):
        dm = discrete_model(RA, PR, 3.0, 25, dtc / N, scheme, N)
        m = dm.n_homogeneous
        e = 0.0
        for i in range(4):
            hist = [V[:, i] * np.exp(-ev[i] * lev * dtc / N) for lev in range(dm.history)]  # exact history
            s = np.concatenate(hist + [np.zeros(1)])
            e = max(e, np.linalg.norm((dm.A @ s)[:m] - E @ V[:, i]) / np.linalg.norm(E @ V[:, i]))
        errs.append(e)
    p = ORDERS[scheme]
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(ratios > 0.8 * 2**p), (errs, ratios)
    assert errs[-1] < 1e-3


@pytest.mark.parametrize("scheme, order", [("sbdf2", 2), ("ars443", 3), ("cnab2", 1)])
def test_discrete_step_response_converges(scheme, order):
    """Sensor response to a unit wall step after 25 intervals (t = 0.05) vs the exact
    continuous response.  CNAB2 drops to first order here: Crank-Nicolson maps the stiff
    boundary-layer modes that a wall step excites to about -1, so they do not decay."""
    cm = continuous_model(RA, PR, 3.0, nz=25)
    dtc, J = 2e-3, 25
    n = cm.A.shape[0]
    T = J * dtc
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = cm.A * T
    aug[:n, n:] = cm.B * T
    yc = (cm.C @ scipy.linalg.expm(aug)[:n, n:] + cm.D)[:, 0]
    errs = []
    for N in (4, 8, 16):
        dm = discrete_model(RA, PR, 3.0, 25, dtc / N, scheme, N)
        y, _ = dm.simulate(np.ones((J + 1, 1)))
        errs.append(np.abs(y[-1] - yc).max() / np.abs(yc).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(ratios > 0.8 * 2**order), (errs, ratios)


def test_theta_energy_weight():
    """s^T Q_theta s is the integral of theta^2 of x^n (wall value included)."""
    dm = discrete_model(RA, PR, 3.0, 17, 4e-4, "sbdf2", 5)
    rng = np.random.default_rng(2)
    s = rng.standard_normal(dm.n_states)
    x = dm.nodal(s)
    from flowenvs.core import ChebyshevGrid

    w = ChebyshevGrid(17, 0.0, 1.0).weights
    assert s @ dm.Q_theta @ s == pytest.approx(w @ x[17:] ** 2, rel=1e-12)
