"""Finite (quasi-steady) walls, upper-wall input and actuator lag of the RBC plant and
its linear models (docs/robustness.md)."""

import numpy as np
import pytest

from flowenvs.linear.rbc import (
    continuous_model,
    critical_rayleigh,
    discrete_model,
    growth_rate,
    neutral_rayleigh,
)
from flowenvs.physics.rbc import RA_C, RBCParams, RBCPlant, conduction_profile, wall_robin

WL, WU = (0.3, 0.5), (0.2, 2.0)  # (thickness, k_wall / k_fluid), deliberately different


def test_isothermal_limit_growth_rate_and_onset():
    """kappa / d -> infinity recovers the isothermal plant, with an error ~ d / kappa."""
    iso = growth_rate(1e4, 7.0, 3.117).real
    err = []
    for kap in (1e3, 1e5):
        w = (0.1, kap)
        err.append(abs(growth_rate(1e4, 7.0, 3.117, wall_lower=w, wall_upper=w).real - iso))
    assert err[1] < 1e-6 * abs(iso)
    assert 50 < err[0] / err[1] < 200  # first order in d / kappa
    Ra_c, k_c = critical_rayleigh(7.0, 33, wall_lower=(0.1, 1e6), wall_upper=(0.1, 1e6))
    assert Ra_c == pytest.approx(RA_C, rel=1e-4) and k_c == pytest.approx(3.1163, rel=1e-3)


def test_insulating_walls_onset_720_at_k_zero():
    """Both walls insulating (kappa -> 0): fixed-flux rigid-rigid onset, Ra_c = 720 at
    k_c = 0 (Sparrow, Goldstein & Jonsson, J. Fluid Mech. 18, 1964; Hurle, Jakeman & Pike,
    Proc. R. Soc. A 296, 1967).  The neutral curve rises from 720 as k grows."""
    w = (1.0, 1e-9)
    ras = [neutral_rayleigh(k, Pr=7.0, nz=25, wall_lower=w, wall_upper=w)[0] for k in (0.02, 0.3, 1.0)]
    assert ras[0] == pytest.approx(720.0, rel=1e-3)
    assert ras[0] < ras[1] < ras[2] < RA_C
    # a moderately conducting wall lies in between
    mid = neutral_rayleigh(3.0, Pr=7.0, nz=25, wall_lower=(0.5, 1.0), wall_upper=(0.5, 1.0))[0]
    iso = neutral_rayleigh(3.0, Pr=7.0, nz=25)[0]
    assert neutral_rayleigh(3.0, Pr=7.0, nz=25, wall_lower=w, wall_upper=w)[0] < mid < iso


def test_conduction_profile_closed_form():
    z = np.array([-0.3, -0.1, 0.0, 0.4, 1.0, 1.1, 1.2])
    T, f = conduction_profile(z, WL, WU)
    rl, ru = WL[0] / WL[1], WU[0] / WU[1]
    assert f == pytest.approx(1.0 / (1.0 + rl + ru))
    assert T[0] == pytest.approx(1.0) and T[-1] == pytest.approx(0.0, abs=1e-14)  # outer surfaces
    # flux continuity: k_wall dT/dz (wall) = dT/dz (fluid)
    g_fluid = (T[4] - T[2]) / 1.0
    assert WL[1] * (T[2] - T[0]) / 0.3 == pytest.approx(g_fluid)
    assert WU[1] * (T[-1] - T[4]) / 0.2 == pytest.approx(g_fluid)
    assert g_fluid == pytest.approx(-f)
    assert conduction_profile(z[2:5])[0] == pytest.approx(1.0 - z[2:5])  # isothermal


def test_dns_mean_mode_relaxes_to_modified_conduction_profile():
    """A uniform outer-surface heating u of the DNS relaxes to u T(z), T the modified
    conduction profile, and the interface fluxes (Nusselt) are those of the closed form."""
    p = RBCPlant(RBCParams(Ra=1000.0, nx=8, nz=17, dt=2e-3, wall_lower=WL, wall_upper=WU), linear=True)
    wh = np.zeros((1,) + p.mode_shape, complex)
    wh[0, 0] = u = 0.1
    p.step(wh, 2000)
    T, f = conduction_profile(p.cheb.z, WL, WU)
    np.testing.assert_allclose(p.mean_theta[0], u * T, atol=1e-8)
    np.testing.assert_allclose(p.nusselt()[0], 1.0 + u * f, atol=1e-8)


def _conduction_mode(k, u_lo, u_up, wl, wu):
    """Interface temperatures of pure conduction of mode k through wall/fluid/wall: three
    pieces ``a c(s) + b s_(s)`` with ``c = cosh(k s)``, ``s_ = sinh(k s) / k`` (``s`` at k = 0),
    temperature and flux (conductivity ratio) continuous, outer values given (6x6 solve)."""
    dl, kl = wl
    du, ku = wu

    def c(s):
        return np.cosh(k * s)

    def sn(s):
        return np.sinh(k * s) / k if k > 0 else s

    def dc(s):
        return k * np.sinh(k * s)

    def dsn(s):
        return np.cosh(k * s)

    # unknowns: lower wall a1, b1 (in s = z + dl), fluid a2, b2 (s = z), upper a3, b3 (s = z - 1)
    M = np.zeros((6, 6))
    r = np.zeros(6)
    M[0, 0], r[0] = 1.0, u_lo  # T(-dl) = u_lo
    M[1, :4] = [c(dl), sn(dl), -1.0, 0.0]  # T continuous at z = 0
    M[2, :4] = [kl * dc(dl), kl * dsn(dl), 0.0, -1.0]  # flux continuous at z = 0
    M[3, 2:] = [c(1.0), sn(1.0), -1.0, 0.0]  # T continuous at z = 1
    M[4, 2:] = [dc(1.0), dsn(1.0), 0.0, -ku]  # flux continuous at z = 1
    M[5, 4:], r[5] = [c(du), sn(du)], u_up  # T(1 + du) = u_up
    a1, b1, a2, b2, a3, b3 = np.linalg.solve(M, r)
    return a2, a2 * c(1.0) + b2 * sn(1.0)


@pytest.mark.parametrize("k", [0.0, 2.0, 7.0])
def test_robin_rows_give_the_coupled_conduction_solution(k):
    """Steady state of the linear model at negligible buoyancy with both outer surfaces
    driven: interface temperatures equal the wall/fluid/wall conduction solution."""
    Ra = 1e-9
    m = continuous_model(Ra, 7.0, k, nz=25, walls=("lower", "upper"), wall_lower=WL, wall_upper=WU)
    u = np.array([0.7, -0.4])
    y = -np.linalg.solve(m.A, m.B @ u)
    x = m.nodal(y, u)
    n = 25
    th0, th1 = x[n], x[2 * n - 1]  # theta at z = 0 and z = 1 (nodes ascending)
    e0, e1 = _conduction_mode(k, u[0], u[1], WL, WU)
    assert th0 == pytest.approx(e0, abs=1e-9) and th1 == pytest.approx(e1, abs=1e-9)
    a, b, g = wall_robin(k, WL)
    assert a + b == pytest.approx(1.0)


@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
@pytest.mark.parametrize("lag", [None, 0.004])
def test_discrete_model_matches_dns_with_walls_double_plane_and_lag(scheme, lag):
    """The DNS-exact discrete model with finite walls, both walls actuated and (optionally)
    the exact per-solver-step actuator lag, against the linear DNS driven by the same
    commands with the lag update written out: theta_w <- e theta_w + (1 - e) theta_cmd."""
    k, N, dt = 3.0, 3, 5e-4
    prm = RBCParams(Ra=5000.0, alpha_x=k, nx=8, nz=21, dt=dt, scheme=scheme, wall_lower=WL, wall_upper=WU)
    pl = RBCPlant(prm, linear=True)
    m = discrete_model(
        5000.0, 7.0, k, nz=21, dt=dt, scheme=scheme, control_interval=N, walls=("lower", "upper"),
        wall_lower=WL, wall_upper=WU, actuator_lag=lag,
    )
    rng = np.random.default_rng(1)
    J = 30
    U = rng.standard_normal((J, 2)) + 1j * rng.standard_normal((J, 2))
    X0 = np.zeros((1, pl.n_modes, 2 * pl.nz), complex)
    X0[0, 1] = m.Z @ (1e-2 * rng.standard_normal(m.n_homogeneous))  # homogeneous BCs
    pl.reset(X0)
    ys, _ = m.simulate(U, s0=m.from_nodal([X0[0, 1]], np.zeros(2)).astype(complex))
    e = 1.0 if lag is None else np.exp(-dt / lag)
    th = np.zeros(2, complex)
    out = []
    lo = np.zeros((1,) + pl.mode_shape, complex)
    up = np.zeros_like(lo)
    for j in range(J):
        out.append(pl.sensors_spectral()[0, :, 1])
        for _ in range(N):
            th = e * th + (1 - e) * U[j] if lag is not None else U[j]
            lo[0, 1], up[0, 1] = th
            pl.step(lo, 1, upper_hat=up)
    out = np.array(out)
    assert np.abs(out - ys).max() < 1e-9 * np.abs(ys).max()


def test_upper_wall_input_default_zero_and_set_member():
    p = RBCPlant(RBCParams(Ra=2000.0, nx=8, nz=17, dt=1e-3), batch=2, linear=True)
    up = np.zeros((2,) + p.mode_shape, complex)
    up[:, 1] = 0.2
    p.step(None, 3, upper_hat=up)
    n = p.nz
    assert np.allclose(p.X[:, 1, 2 * n - 1], 0.2)  # isothermal upper wall holds the input
    p.set_member(0, np.zeros((p.n_modes, 2 * n)))
    assert p.wall_upper[0].max() == 0 and p.wall_upper[1, 1] == 0.2


def test_wall_and_lag_validation():
    with pytest.raises(ValueError, match="wall_lower"):
        RBCParams(wall_lower=(0.0, 1.0))
    with pytest.raises(ValueError, match="wall_upper"):
        RBCParams(wall_upper=(0.1,))
    with pytest.raises(ValueError, match="actuator_lag"):
        discrete_model(2000.0, 7.0, 3.0, nz=13, actuator_lag=-1.0)
    with pytest.raises(ValueError, match="wall_lower"):
        discrete_model(2000.0, 7.0, 3.0, nz=13, wall_lower=(0.1, np.inf))
    with pytest.raises(ValueError, match="smooth"):
        continuous_model(2000.0, 7.0, 3.0, nz=13, lift="smooth", wall_lower=(0.1, 1.0))
    with pytest.raises(ValueError, match="k_bounds"):
        critical_rayleigh(7.0, 13, k_bounds=(2.0, 1.0))


def test_dynamic_walls_share_the_stationary_onset_and_tend_to_quasi_steady():
    """Walls with their own heat equation (linear models): at a stationary onset the wall
    is steady, so the neutral Ra equals the quasi-steady (Robin) one for any wall
    diffusivity; growth rates tend to the quasi-steady ones as the diffusivity ratio grows,
    with an error ~ 1 / alpha."""
    for k in (0.5, 3.0, 6.0):
        qs = neutral_rayleigh(k, Pr=7.0, nz=21, wall_lower=WL, wall_upper=WU)[0]
        dy = neutral_rayleigh(k, Pr=7.0, nz=21, wall_lower=WL + (0.05,), wall_upper=WU + (0.05,))[0]
        assert dy == pytest.approx(qs, rel=1e-7)
    qs = growth_rate(1e4, 7.0, 3.1, nz=21, wall_lower=WL, wall_upper=WU).real
    err = [abs(growth_rate(1e4, 7.0, 3.1, nz=21, wall_lower=WL + (a,), wall_upper=WU + (a,)).real - qs)
           for a in (10.0, 100.0)]
    assert err[0] > 1e-3 and 5 < err[0] / err[1] < 20


@pytest.mark.parametrize("k", [0.0, 2.0])
def test_dynamic_walls_steady_conduction(k):
    m = continuous_model(1e-9, 7.0, k, nz=21, walls=("lower", "upper"), wall_lower=WL + (0.3,), wall_upper=WU + (0.3,))
    u = np.array([0.7, -0.4])
    x = m.nodal(-np.linalg.solve(m.A, m.B @ u), u)
    e0, e1 = _conduction_mode(k, u[0], u[1], WL, WU)
    assert x[21] == pytest.approx(e0, abs=1e-9) and x[41] == pytest.approx(e1, abs=1e-9)


def test_dynamic_walls_are_linear_only():
    with pytest.raises(ValueError, match="linear models only"):
        RBCParams(wall_lower=(0.1, 1.0, 1.0))
    with pytest.raises(ValueError, match="both finite walls"):
        discrete_model(2000.0, 7.0, 3.0, nz=13, wall_lower=(0.1, 1.0, 1.0), wall_upper=(0.1, 1.0))


def test_dns_convects_below_the_isothermal_onset_with_poorly_conducting_walls():
    """Nonlinear DNS with finite walls: at Ra = 1600 < 1707.76 the isothermal layer is
    stable, but walls of d = 1, k_w/k_f = 0.1 (linear onset 883.7 at k = 1.48) give
    steady rolls; their heat flux is the same through both interfaces."""
    w = (1.0, 0.1)
    assert growth_rate(1600.0, 7.0, 2.5, nz=17).real < 0 < growth_rate(1600.0, 7.0, 2.5, nz=17, wall_lower=w, wall_upper=w).real
    from flowenvs.physics.rbc import steady_rolls

    st = steady_rolls(1600.0, 7.0, 2.5, nz=17, nx=16, tol=1e-7, dt=2e-3, wall_lower=w, wall_upper=w)
    assert st.nusselt > 1.005
    assert abs(st.nusselt_walls[0] - st.nusselt_walls[1]) < 1e-8
