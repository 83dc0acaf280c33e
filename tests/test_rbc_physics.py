"""Physics of the convection plant against VALIDATION.md (published and independent numbers)."""

import numpy as np
import pytest

from flowenvs.core import kernels

from flowenvs.physics.rbc import RBCParams, RBCPlant, steady_rolls, wtheta_system

# Clever & Busse 1974 (as quoted in the seed, Table 1) and an independent Newton solver
NU_CB = {2000.0: 1.214, 2500.0: 1.475, 1.0e4: 2.618}
NU_NEWTON = {2000.0: 1.21292, 2500.0: 1.47502, 1.0e4: 2.60790}


@pytest.mark.parametrize("Ra", [2000.0, 2500.0, 1.0e4])
def test_steady_roll_nusselt(Ra):
    st = steady_rolls(Ra, 7.0, 3.117)
    assert st.nusselt == pytest.approx(NU_NEWTON[Ra], rel=2e-3)
    assert st.nusselt == pytest.approx(NU_CB[Ra], rel=5e-3)
    lo, up = st.nusselt_walls
    # heat-flux balance of a steady state
    assert abs(lo - up) < 1e-6
    assert st.residual < 1e-9


def test_steady_rolls_resolution_converged():
    a = steady_rolls(1.0e4, 7.0, 3.117, nz=33, nx=32).nusselt
    b = steady_rolls(1.0e4, 7.0, 3.117, nz=41, nx=48).nusselt
    assert abs(a - b) < 1e-5 * b


def test_steady_rolls_below_onset_raises():
    with pytest.raises(RuntimeError, match="conduction state is stable"):
        steady_rolls(1500.0, 7.0, 3.117, t_max=20.0)


def test_conduction_is_exact_fixed_point():
    for p in (RBCParams(nx=16, nz=17), RBCParams(nx=8, ny=8, alpha_y=1.0, nz=13)):
        plant = RBCPlant(p, batch=2)
        plant.step(np.zeros((2,) + plant.mode_shape), nsteps=20)
        assert np.all(plant.X == 0.0)
        if plant.Y is not None:
            assert np.all(plant.Y == 0.0)
        np.testing.assert_array_equal(plant.nusselt(), 1.0)


def _scheme_rate(scheme, sigma, dt):
    """Growth rate ``log(z) / dt`` of ``y' = sigma y`` stepped by the implicit part of the
    scheme (the DNS treats every linear term implicitly): ``z`` the principal root of one
    step, from the published coefficients."""
    mu = sigma * dt
    if scheme == "sbdf2":  # BDF2: (3 z^2 - 4 z + 1) / 2 = mu z^2
        z = np.roots([1.5 - mu, -2.0, 0.5]).real.max()
    elif scheme == "cnab2":  # Crank-Nicolson
        z = (1.0 + 0.5 * mu) / (1.0 - 0.5 * mu)
    else:  # ARS(4,4,3) implicit tableau (stiffly accurate): z = e_last (I - mu A)^-1 1
        A = np.array([
            [0, 0, 0, 0, 0],
            [0, 1 / 2, 0, 0, 0],
            [0, 1 / 6, 1 / 2, 0, 0],
            [0, -1 / 2, 1 / 2, 1 / 2, 0],
            [0, 3 / 2, -3 / 2, 1 / 2, 1 / 2],
        ])
        z = np.linalg.solve(np.eye(5) - mu * A, np.ones(5))[-1]
    return np.log(z) / dt


# rel: tolerance on the DNS rate vs the eigenvalue, about 10 times the time-discretisation
# error found (sbdf2 1.70e-5, cnab2 4.28e-6, ars443 7.69e-9: the scheme's own error,
# (sigma dt)^2 / 3 and (sigma dt)^2 / 12 for the two-step schemes)
@pytest.mark.parametrize("scheme, rel", [("sbdf2", 2e-4), ("cnab2", 5e-5), ("ars443", 1e-7)])
def test_small_amplitude_dns_grows_at_eigenvalue_rate(scheme, rel):
    Ra, Pr, k = 1.0e4, 7.0, 3.117
    dt = 1e-4
    p = RBCParams(Ra=Ra, Pr=Pr, alpha_x=k, nx=16, nz=33, dt=dt, scheme=scheme)
    plant = RBCPlant(p)
    A, Z = plant.sys_wt.reduced(1)
    ev, vec = np.linalg.eig(A)
    i = np.argmax(ev.real)
    sigma = ev[i]
    X = np.zeros_like(plant.X)
    X[0, 1] = 1e-9 * (Z @ vec[:, i]) / np.linalg.norm(Z @ vec[:, i])
    plant.reset(X)
    plant.step(nsteps=20)
    a0, t0 = np.linalg.norm(plant.X), plant.t[0]
    plant.step(nsteps=400)
    rate = np.log(np.linalg.norm(plant.X) / a0) / (plant.t[0] - t0)
    assert abs(sigma.imag) < 1e-9
    assert rate == pytest.approx(sigma.real, rel=rel)
    # and exactly the scheme's discrete rate of that eigenvalue (found: 6e-13 to 1.1e-12)
    assert rate == pytest.approx(_scheme_rate(scheme, sigma.real, dt), rel=1e-11)
    assert sigma.real == pytest.approx(71.658, rel=1e-4)


def test_3d_rolls_along_x_and_y_same_nusselt():
    Ra, Pr, a = 2500.0, 7.0, 3.117
    st = steady_rolls(Ra, Pr, a, nz=21, nx=16)
    p = RBCParams(Ra=Ra, Pr=Pr, alpha_x=a, alpha_y=a, nx=16, ny=16, nz=21, dt=5e-4)
    nus = []
    for along in ("x", "y"):
        plant = RBCPlant(p)
        X, Y = st.embed(plant, along=along)
        # start from half the roll amplitude so the 3D code has to find the state itself
        X = X.copy()
        X[1:] *= 0.5
        plant.reset(X[None], Y[None])
        plant.step(nsteps=1500)
        nus.append(plant.nusselt()[0])
    nx_, ny_ = nus
    assert abs(nx_[0] - ny_[0]) < 2e-4 * nx_[0]
    assert abs(nx_[0] - st.nusselt) < 2e-4 * st.nusselt
    assert abs(nx_[0] - nx_[1]) < 1e-5


def test_2d_and_3d_codes_agree_on_a_2d_flow():
    p2 = RBCParams(Ra=5000.0, alpha_x=3.0, nx=16, nz=17, dt=5e-4)
    p3 = RBCParams(Ra=5000.0, alpha_x=3.0, alpha_y=2.0, nx=16, ny=4, nz=17, dt=5e-4)
    rng = np.random.default_rng(1)
    a, b = RBCPlant(p2), RBCPlant(p3)
    X = np.zeros_like(a.X)
    z = a.cheb.z
    X[0, 1:4, a.nz:] = (rng.standard_normal((3, 1)) + 1j * rng.standard_normal((3, 1))) * 0.1 * np.sin(np.pi * z)
    a.reset(X)
    X3 = np.zeros_like(b.X)
    X3[0, : a.n_modes] = X[0]  # ky = 0 row holds the 2D modes
    b.reset(X3)
    wall2 = np.zeros((1,) + a.mode_shape, complex)
    wall2[0, 2] = 0.3 - 0.1j
    wall3 = np.zeros((1,) + b.mode_shape, complex)
    wall3[0, 0, 2] = wall2[0, 2]
    a.step(wall2, nsteps=50)
    b.step(wall3, nsteps=50)
    np.testing.assert_allclose(b.X[0, : a.n_modes], a.X[0], atol=1e-12)
    assert np.max(np.abs(b.X[0, a.n_modes :])) < 1e-14
    np.testing.assert_allclose(b.nusselt(), a.nusselt(), atol=1e-12)


def test_uniform_wall_heating_gives_conduction_profile():
    """A uniform theta_c = T0 relaxes to the linear profile theta = T0 (1 - z)."""
    p = RBCParams(Ra=1000.0, nx=8, nz=17, dt=2e-3)
    plant = RBCPlant(p)
    wall = np.zeros((1,) + plant.mode_shape, complex)
    wall[0, 0] = 0.2
    plant.step(wall, nsteps=2000)
    np.testing.assert_allclose(plant.mean_theta[0], 0.2 * (1 - plant.cheb.z), atol=1e-10)
    # Nu measured from the actual wall gradient: 1 - d<theta>/dz = 1.2 at both walls
    np.testing.assert_allclose(plant.nusselt()[0], [1.2, 1.2], atol=1e-9)


def test_operators_shared_with_linear_model():
    p = RBCParams(Ra=3000.0, alpha_x=2.0, nx=8, nz=17)
    plant = RBCPlant(p)
    sysk = wtheta_system(p.Ra, p.Pr, plant.fourier.K2.reshape(-1), plant.cheb)
    np.testing.assert_array_equal(sysk.L, plant.sys_wt.L)
    np.testing.assert_array_equal(sysk.M, plant.sys_wt.M)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(Ra=0.0), "Ra"),
        (dict(Ra=-5.0), "Ra"),
        (dict(Pr=0.0), "Pr"),
        (dict(sensor_heights=(0.0, 0.5)), "sensor"),
        (dict(sensor_heights=(0.5, 1.2)), "sensor"),
        (dict(nz=5), "nz"),
        (dict(nx=7), "nx"),
        (dict(nx=2), "nx"),
        (dict(dt=0.0), "dt"),
        (dict(scheme="euler"), "scheme"),
        (dict(alpha_y=1.0), "alpha_y"),
    ],
)
def test_invalid_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        RBCParams(**kw)


def test_unknown_keyword_rejected():
    with pytest.raises(TypeError):
        RBCParams(Rayleigh=1e4)


def test_rayleigh_step_transient_conduction():
    """A step Ra -> 2 Ra from conduction: the mean temperature is the old linear profile
    in new units and relaxes to the new one by pure diffusion (closed form: sine series)."""
    p = RBCParams(Ra=1000.0, nx=8, nz=25, dt=1e-4, scheme="ars443")
    plant = RBCPlant(p)
    plant.set_rayleigh(2000.0)
    z = plant.cheb.z
    # theta = -(1 - 1/r)(1 - z) at the step, r = 2; the walls keep theta(0) = 0, theta(1) = 0
    t_end = 0.02
    plant.step(nsteps=int(round(t_end / p.dt)))
    # exact: theta(z,t) = sum_m b_m sin(m pi z) exp(-m^2 pi^2 t) with the initial profile
    # -(1/2)(1 - z) on (0, 1] and 0 at z = 0: b_m = -(1/2) * 2 / (m pi)
    m = np.arange(1, 4000)[:, None]
    exact = np.sum(-(1.0 / (m * np.pi)) * np.sin(m * np.pi * z) * np.exp(-((m * np.pi) ** 2) * t_end), axis=0)
    np.testing.assert_allclose(plant.mean_theta[0], exact, atol=2e-5)
    assert plant.params.Ra == 2000.0
    # the implicit operators are those of the new Ra
    np.testing.assert_array_equal(plant.sys_wt.L, wtheta_system(2000.0, p.Pr, plant.fourier.K2.reshape(-1), plant.cheb).L)


def test_3d_state_stays_a_real_field():
    """The kx = 0 column keeps a(-ky) = conj(a(ky)): an anti-Hermitian part, invisible to
    the real transforms, would otherwise grow from round-off at the open-loop rate."""
    p = RBCParams(Ra=1e4, alpha_x=1.0, alpha_y=1.0, nx=8, ny=8, nz=13, dt=1e-3)
    plant = RBCPlant(p)
    rng = np.random.default_rng(3)
    X = 1e-3 * (rng.standard_normal(plant.X.shape) + 1j * rng.standard_normal(plant.X.shape))
    plant.reset(X, np.zeros_like(plant.Y))
    plant.step(nsteps=200)
    b = plant.spectral(plant.X)[0]
    mirror = (-np.arange(8)) % 8
    np.testing.assert_allclose(b[:, 0], np.conj(b[mirror, 0]), atol=1e-15 * np.abs(b).max())


@pytest.mark.parametrize("ndim, B, chunk", [(2, 11, None), (2, 11, 2), (3, 5, None)])
def test_batched_plant_equals_single_plants(ndim, B, chunk, monkeypatch):
    """The nonlinear term runs the batch in groups of members (cache); a batch larger
    than a group must step every member exactly as a plant of its own (``chunk``: 2D chunks of
    that many members, as a wider grid gets them from RBCPlant.CHUNK_WORK_2D)."""
    kw = dict(nx=16, nz=17, Ra=1e4) if ndim == 2 else dict(nx=8, ny=8, alpha_y=1.0, nz=13, Ra=5e3)
    p = RBCParams(**kw)
    rng = np.random.default_rng(3)
    if chunk is not None:  # 5 fields x 17 levels x 24 padded points a member
        monkeypatch.setattr(RBCPlant, "CHUNK_WORK_2D", chunk * 5 * 17 * 24)
    plant = RBCPlant(p, batch=B)
    assert chunk is None or plant._chunk_2d == chunk
    X = 1e-2 * (rng.standard_normal(plant.X.shape) + 1j * rng.standard_normal(plant.X.shape))
    Y = None if plant.Y is None else 1e-2 * (rng.standard_normal(plant.Y.shape) + 1j * rng.standard_normal(plant.Y.shape))
    X[:, :, p.nz:][:, :, [0, -1]] = 0.0  # theta at the walls: the values the step imposes
    plant.reset(X, Y)
    wall = plant.wall_from_values(0.1 * rng.standard_normal((B,) + (p.nx,) * (ndim - 1)))
    plant.step(wall, 4)
    assert plant.is_finite().all() and np.abs(plant.X).max() > 1e-3
    for b in (0, B // 2, B - 1):
        one = RBCPlant(p, batch=1)
        one.reset(X[b : b + 1], None if Y is None else Y[b : b + 1])
        one.step(wall[b : b + 1], 4)
        np.testing.assert_allclose(one.X[0], plant.X[b], rtol=0, atol=1e-13 * np.abs(plant.X).max())
        if Y is not None:
            np.testing.assert_allclose(one.Y[0], plant.Y[b], rtol=0, atol=1e-13 * np.abs(plant.Y).max())


@pytest.mark.parametrize("kw", [dict(nx=16, nz=49), dict(nx=8, ny=8, alpha_y=1.0, nz=49)], ids=["2d", "3d"])
def test_even_odd_solve_is_a_backward_stable_solve(kw):
    """From 96 unknowns per mode (at every size with the compiled kernels) the (w, theta) solve
    works on even and odd halves (z -> 1 - z; in 3D one inverse also serves +ky and -ky): it
    solves the dense operator as well as its dense inverse does (backward error near eps, both
    about 1e-15)."""
    from flowenvs.core.blocks import apply_blocks, split_complex
    from flowenvs.core.imex import SymmetricSolver

    pl = RBCPlant(RBCParams(**kw))
    s, sch = pl.sys_wt, pl.stepper.scheme
    a, b = sch.a[0], pl.params.dt * sch.b[0]
    S = s.solver(a, b)
    assert isinstance(S, SymmetricSolver)
    A = s.operator(a, b)
    x = np.random.default_rng(0).standard_normal((2, pl.n_modes, A.shape[-1])) * (1 + 1j)
    scale = np.abs(A).max(axis=(1, 2))[None, :, None]
    for y in (apply_blocks(S, x), apply_blocks(split_complex(s.inverse(a, b)), x)):
        r = np.einsum("mij,bmj->bmi", A, y) - x
        assert (np.abs(r) / (scale * np.abs(y).max(axis=2, keepdims=True))).max() < 5e-15
    for kind in ("numba", "numpy") if kernels.available() else ("numpy",):
        with kernels.use(kind):
            y = apply_blocks(S, x)  # the compiled split, and numpy's
        r = np.einsum("mij,bmj->bmi", A, y) - x
        assert (np.abs(r) / (scale * np.abs(y).max(axis=2, keepdims=True))).max() < 5e-15
    # where the split does not pay (numpy, below nz = 48), or a finite wall breaks the symmetry,
    # the solve stays dense
    with kernels.use("numpy"):
        assert not isinstance(RBCPlant(RBCParams(**dict(kw, nz=33))).sys_wt.solver(a, b), SymmetricSolver)
    if kernels.available():
        with kernels.use("numba"):
            assert isinstance(RBCPlant(RBCParams(**dict(kw, nz=33))).sys_wt.solver(a, b), SymmetricSolver)
    assert not isinstance(RBCPlant(RBCParams(**dict(kw, wall_lower=(0.1, 1.0)))).sys_wt.solver(a, b), SymmetricSolver)


@pytest.mark.parametrize("ndim", [2, 3])
def test_even_odd_solve_steps_as_the_dense_one(ndim, monkeypatch):
    """A nonlinear, actuated flow at nz = 49 stepped 40 times with the even/odd solve and
    with the dense one stays the same to round-off (the two differ in the order of the sums
    only; the growing flow amplifies the difference a little)."""
    if ndim == 2:
        p = RBCParams(Ra=5e4, nx=32, nz=49, dt=5e-5)
        modes, wall_shape, grow, tol = [1, 2, 3, 4], (1, 32), 1.3, 1e-11  # 2.3e-12 reached
    else:
        p = RBCParams(Ra=2e4, nx=8, ny=8, alpha_y=1.0, nz=49, dt=1e-4)
        # (ky, kx) = (0, 1), (0, 2), (1, 0), (1, 1)
        modes, wall_shape, grow, tol = [1, 2, 8, 9], (1, 8, 8), 1.1, 2e-11  # 5.7e-12 (X), 4.8e-12 (Y) reached
    rng = np.random.default_rng(5)
    plants = [RBCPlant(p)]
    monkeypatch.setattr(RBCPlant, "REFLECT_MIN_ROWS", 10**9)
    monkeypatch.setattr(RBCPlant, "REFLECT_MIN_ROWS_COMPILED", 10**9)
    plants.append(RBCPlant(p))
    z = plants[0].cheb.z
    X = np.zeros(plants[0].X.shape, complex)
    Y = None if ndim == 2 else np.zeros(plants[0].Y.shape, complex)
    fields = 2 if ndim == 2 else 3  # w, theta (and eta)
    amp = 0.1 * (rng.standard_normal((fields, 4)) + 1j * rng.standard_normal((fields, 4)))
    for i, m in enumerate(modes):
        X[0, m, : p.nz] = amp[0, i] * np.sin(np.pi * z) ** 2  # w = dw/dz = 0 at the walls
        X[0, m, p.nz :] = amp[1, i] * np.sin(np.pi * z)
        if Y is not None:
            Y[0, m] = amp[2, i] * np.sin(np.pi * z)
    x = np.cos(2 * np.pi * np.arange(wall_shape[-1]) / wall_shape[-1])
    wall = plants[0].wall_from_values(0.2 * np.broadcast_to(x, wall_shape))
    for pl in plants:
        pl.reset(X, Y)
        pl.step(wall, 40)
    kinds = [type(pl.stepper.systems[0].solver(1.5, 1e-4)).__name__ for pl in plants]
    assert kinds[0] == "SymmetricSolver" and kinds[1] != kinds[0]
    assert plants[1].nusselt()[0, 0] > grow  # the flow has grown beyond the start
    for name in ("X",) + (("Y",) if Y is not None else ()):
        a, b = (getattr(pl, name) for pl in plants)
        d = np.abs(a - b).max()
        assert 0 < d < tol * np.abs(b).max()
