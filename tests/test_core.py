"""Closed-form checks of the numerical core: Chebyshev grids, Fourier transforms,
block solvers and IMEX time schemes (flowenvs.core)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import Chebyshev
from numpy.polynomial import chebyshev as C
from scipy.integrate import solve_ivp

from flowenvs.core import (
    SCHEMES,
    BlockStepper,
    BlockSystem,
    ChebyshevGrid,
    FourierGrid,
    apply_blocks,
)

RNG_SEED = 1234


# =============================================================================
# Chebyshev
# =============================================================================
# smooth, non-polynomial test functions f = exp(sin(w z)) with exact derivatives
def _expsin(z, w):
    s, c = np.sin(w * z), np.cos(w * z)
    f = np.exp(s)
    fp = w * c * f
    fpp = (-(w**2) * s + (w * c) ** 2) * f
    return f, fp, fpp


CONVERGENCE_CASES = [(0.0, 1.0, 3.0), (-1.0, 1.0, 1.5)]


@pytest.mark.parametrize("a,b,w", CONVERGENCE_CASES)
def test_chebyshev_spectral_convergence_D_D2(a, b, w):
    ns = (9, 17, 25, 33)
    e1, e2 = [], []
    for n in ns:
        g = ChebyshevGrid(n, a, b)
        f, fp, fpp = _expsin(g.z, w)
        e1.append(np.max(np.abs(g.D @ f - fp)))
        # D2 on n=33 nodes carries a ~N^4 eps round-off floor: measure it relative
        e2.append(np.max(np.abs(g.D2 @ f - fpp)) / np.max(np.abs(fpp)))
    e1, e2 = np.array(e1), np.array(e2)
    # geometric decrease: every 8 extra nodes gain well over one digit
    assert np.all(e1[1:] < 0.05 * e1[:-1]), e1
    assert np.all(e2[1:] < 0.05 * e2[:-1]), e2
    assert e1[-1] < 1e-10
    assert e2[-1] < 1e-10
    # D applied along the last axis of a batch, as documented (f @ D.T)
    g = ChebyshevGrid(33, a, b)
    f, fp, _ = _expsin(g.z, w)
    F = np.stack([f, 2 * f, -f])
    np.testing.assert_allclose(F @ g.D.T, np.stack([fp, 2 * fp, -fp]), atol=1e-9, rtol=0)


@pytest.mark.parametrize("n,a,b", [(4, -1.0, 1.0), (7, 0.0, 1.0), (12, 0.5, 2.0), (16, -3.0, -1.0)])
def test_chebyshev_polynomial_exactness(n, a, b):
    rng = np.random.default_rng(RNG_SEED + n)
    g = ChebyshevGrid(n, a, b)
    p = Chebyshev(rng.standard_normal(n), domain=[a, b])  # degree n - 1
    f = p(g.z)
    scale = 2.0 / (b - a)
    np.testing.assert_allclose(g.D @ f, p.deriv(1)(g.z), atol=1e-11 * n**2 * scale, rtol=0)
    np.testing.assert_allclose(g.D2 @ f, p.deriv(2)(g.z), atol=1e-10 * n**4 * scale**2, rtol=0)
    # constants are annihilated, linears differentiate to the slope
    np.testing.assert_allclose(g.D @ np.ones(n), 0.0, atol=1e-12 * n**2 * scale)
    np.testing.assert_allclose(g.D @ g.z, 1.0, atol=1e-12 * n**2 * scale)
    np.testing.assert_allclose(g.D2 @ g.z, 0.0, atol=1e-11 * n**4 * scale**2)


def test_chebyshev_orientation():
    for n, a, b in [(4, -1.0, 1.0), (9, 0.0, 1.0), (33, 2.0, 5.0)]:
        g = ChebyshevGrid(n, a, b)
        assert g.z.shape == (n,)
        assert g.z[0] == a and g.z[g.lower] == a
        assert g.z[-1] == b and g.z[g.upper] == b
        assert g.lower == 0 and g.upper == n - 1
        assert np.all(np.diff(g.z) > 0)
        # Gauss-Lobatto: z_j = a + (b - a)(1 - cos(pi j / N)) / 2
        zj = a + (b - a) * (1 - np.cos(np.pi * np.arange(n) / (n - 1))) / 2
        np.testing.assert_allclose(g.z, zj, atol=1e-14 * (b - a))
        # symmetric about the midpoint
        np.testing.assert_allclose(g.z + g.z[::-1], a + b, atol=1e-14 * (abs(a) + abs(b)))
        # positive slope: D z = 1 (so "upper" really is upward)
        np.testing.assert_allclose(g.D @ g.z, 1.0, atol=1e-10)


def test_chebyshev_interpolation_matrix():
    a, b, w = 0.0, 1.0, 3.0
    g = ChebyshevGrid(33, a, b)
    f, _, _ = _expsin(g.z, w)
    rng = np.random.default_rng(RNG_SEED)
    zq = np.concatenate([rng.uniform(a, b, 50), [a, b, 0.5 * (a + b)]])
    P = g.interpolation_matrix(zq)
    assert P.shape == (zq.size, g.n)
    np.testing.assert_allclose(P @ f, _expsin(zq, w)[0], atol=1e-12, rtol=0)
    np.testing.assert_allclose(f @ P.T, P @ f, atol=1e-15)
    # rows sum to one (constants are reproduced)
    np.testing.assert_allclose(P.sum(axis=1), 1.0, atol=1e-13)
    # exact at the nodes
    assert np.array_equal(g.interpolation_matrix(g.z), np.eye(g.n))
    # scalar argument
    assert g.interpolation_matrix(0.25).shape == (1, g.n)
    # polynomials of degree <= n - 1 are reproduced anywhere
    g2 = ChebyshevGrid(10, -2.0, 3.0)
    p = Chebyshev(rng.standard_normal(10), domain=[-2.0, 3.0])
    zq2 = rng.uniform(-2.0, 3.0, 40)
    np.testing.assert_allclose(g2.interpolation_matrix(zq2) @ p(g2.z), p(zq2), atol=1e-12, rtol=0)


def test_chebyshev_weights():
    for n, a, b in [(4, -1.0, 1.0), (5, 0.0, 1.0), (12, 0.5, 2.0), (17, -1.0, 3.0)]:
        g = ChebyshevGrid(n, a, b)
        assert np.isclose(g.weights.sum(), b - a, rtol=0, atol=1e-14)
        assert np.all(g.weights > 0)
        np.testing.assert_allclose(g.weights, g.weights[::-1], atol=1e-15)
        # exact for every monomial up to degree n - 1: int_a^b z^k dz
        for k in range(n):
            exact = (b ** (k + 1) - a ** (k + 1)) / (k + 1)
            assert np.isclose(g.integrate(g.z**k), exact, rtol=1e-12, atol=1e-13), (n, k)
    # spectrally accurate for a smooth function: int_0^pi sin = 2
    g = ChebyshevGrid(21, 0.0, np.pi)
    assert abs(g.integrate(np.sin(g.z)) - 2.0) < 1e-13
    # batched along the last axis
    F = np.stack([np.ones(g.n), np.sin(g.z)])
    np.testing.assert_allclose(g.integrate(F), [np.pi, 2.0], atol=1e-13)


@pytest.mark.parametrize("n", [4, 5, 12, 33])
def test_chebyshev_coefficients(n):
    g = ChebyshevGrid(n, 0.0, 2.0)
    rng = np.random.default_rng(RNG_SEED + n)
    c = rng.standard_normal((3, n))
    f = g.from_coefficients(c)
    # f(xi) = sum_k c_k T_k(xi) at the (ascending) reference nodes
    np.testing.assert_allclose(f, C.chebval(g.xi, c.T), atol=1e-13 * n)
    np.testing.assert_allclose(g.to_coefficients(f), c, atol=1e-13 * n)
    v = rng.standard_normal((2, n))
    np.testing.assert_allclose(g.from_coefficients(g.to_coefficients(v)), v, atol=1e-13 * n)
    # T_k sampled on the nodes has coefficient vector e_k
    for k in range(n):
        Tk = np.cos(k * np.arccos(np.clip(g.xi, -1, 1)))
        np.testing.assert_allclose(g.to_coefficients(Tk), np.eye(n)[k], atol=1e-13 * n)
    # from_coefficients must not modify its input
    c0 = c.copy()
    g.from_coefficients(c)
    assert np.array_equal(c, c0)


def test_chebyshev_errors():
    for n in (0, 1, 3, 3.5):
        with pytest.raises(ValueError):
            ChebyshevGrid(n)
    with pytest.raises(ValueError):
        ChebyshevGrid(8, 1.0, 1.0)
    with pytest.raises(ValueError):
        ChebyshevGrid(8, 1.0, 0.0)
    g = ChebyshevGrid(8, 0.0, 1.0)
    for z in (-0.01, 1.01, [0.5, 2.0]):
        with pytest.raises(ValueError):
            g.interpolation_matrix(z)
    g.interpolation_matrix([0.0, 1.0])  # the ends themselves are fine


# =============================================================================
# Fourier
# =============================================================================
def _random_real_field(rng, grid, nz, padded):
    shape = (grid.npad if padded else grid.n) + (nz,)
    return rng.standard_normal((2,) + shape)


def _bandlimited_coeffs(rng, nz, kmax):
    """Random forward-normalised coefficients c_k, k = 0..kmax, of a real series."""
    c = rng.standard_normal((kmax + 1, nz)) + 1j * rng.standard_normal((kmax + 1, nz))
    c[0] = c[0].real
    return c


def _eval_series_1d(c, x, Lx):
    """f(x) = c_0 + sum_{k>0} (c_k e^{ikx} + cc), per height."""
    kx = 2 * np.pi / Lx * np.arange(c.shape[0])
    return 2 * (np.exp(1j * kx[None, :] * x[:, None]) @ c).real - c[0].real


def test_fourier_1d_round_trips():
    rng = np.random.default_rng(RNG_SEED)
    g = FourierGrid((16,), (3.0,))
    assert g.npad == (24,) and g.nkx == 8 and g.mode_shape == (8,)
    # spectral -> physical -> spectral is the identity (padded and unpadded)
    a = g.to_spectral(_random_real_field(rng, g, 3, padded=False), padded=False)
    assert a.shape == (2, 8, 3)
    for padded in (False, True):
        f = g.to_physical(a, padded=padded)
        assert f.shape == (2, (24 if padded else 16), 3)
        np.testing.assert_allclose(g.to_spectral(f, padded=padded), a, atol=1e-14)
    # physical -> spectral -> physical for a band-limited field (no Nyquist content)
    c = _bandlimited_coeffs(rng, 4, 7)
    f = _eval_series_1d(c, g.x, 3.0)
    s = g.to_spectral(f, padded=False)
    np.testing.assert_allclose(s, c, atol=1e-13)  # forward normalisation
    np.testing.assert_allclose(g.to_physical(s, padded=False), f, atol=1e-13)
    # the padded grid carries the same function, and maps back to the same modes
    xp = np.arange(24) * 3.0 / 24
    fp = _eval_series_1d(c, xp, 3.0)
    np.testing.assert_allclose(g.to_physical(s, padded=True), fp, atol=1e-13)
    np.testing.assert_allclose(g.to_spectral(fp, padded=True), c, atol=1e-13)


def _exact_spectrum_2d(f_big, grid):
    """Forward-normalised coefficients, in the grid's mode layout, of a field sampled on
    a grid fine enough to hold it exactly; shape (..., ny, nkx, nz)."""
    my, mx = f_big.shape[-3], f_big.shape[-2]
    c = np.fft.fft2(f_big, axes=(-3, -2)) / (my * mx)
    ny, nkx = grid.n[0], grid.nkx
    iy = np.fft.fftfreq(ny, 1.0 / ny).astype(int)
    out = c[..., iy % my, :, :][..., :nkx, :]
    out[..., ny // 2, :, :] = 0.0
    return out


def test_fourier_2d_round_trips_and_nyquist():
    rng = np.random.default_rng(RNG_SEED)
    g = FourierGrid((8, 12), (2.0, 5.0))
    assert g.npad == (12, 18) and g.mode_shape == (8, 6)
    for padded in (False, True):
        f = _random_real_field(rng, g, 3, padded)
        a = g.to_spectral(f, padded=padded)
        assert a.shape == (2, 8, 6, 3)
        # the y-Nyquist row is zero
        assert np.all(a[..., 4, :, :] == 0)
        # spectral -> physical -> spectral is the identity on both grids
        for p2 in (False, True):
            np.testing.assert_allclose(g.to_spectral(g.to_physical(a, padded=p2), padded=p2), a, atol=1e-14)
    # physical -> spectral -> physical for a band-limited real field
    y, x = g.y, g.x
    Y, X = np.meshgrid(y, x, indexing="ij")
    ky0, kx0 = 2 * np.pi / 2.0, 2 * np.pi / 5.0
    zz = np.array([0.1, 0.7])
    fxy = lambda Y, X: (  # noqa: E731
        1.0
        + np.cos(kx0 * X)[..., None] * zz
        + np.sin(3 * ky0 * Y - 2 * kx0 * X)[..., None]
        + 0.5 * np.cos(2 * ky0 * Y + 5 * kx0 * X + 0.3)[..., None] * zz**2
    )
    f = fxy(Y, X)
    s = g.to_spectral(f, padded=False)
    np.testing.assert_allclose(g.to_physical(s, padded=False), f, atol=1e-13)
    # and on the padded grid it is the same function
    Yp, Xp = np.meshgrid(np.arange(12) * 2.0 / 12, np.arange(18) * 5.0 / 18, indexing="ij")
    np.testing.assert_allclose(g.to_physical(s, padded=True), fxy(Yp, Xp), atol=1e-13)
    np.testing.assert_allclose(g.to_spectral(fxy(Yp, Xp), padded=True), s, atol=1e-14)
    # explicit coefficient checks (forward normalisation)
    assert np.isclose(s[0, 0, 0], 1.0)
    assert np.isclose(s[0, 1, 0], 0.5 * zz[0])
    # sin(3 ky y - 2 kx x): coefficient of e^{i(-3 ky y + 2 kx x)} = -1/(2i) = i/2
    assert np.isclose(s[-3, 2, 0], 0.5j)
    assert np.isclose(s[3, 2, 0], 0.0)
    # the Nyquist row in y stays zero for from_values too
    v = g.from_values(rng.standard_normal((8, 12)))
    assert np.all(v[4] == 0)


def test_fourier_derivative_factors():
    # 1D
    g = FourierGrid((16,), (3.0,))
    k0 = 2 * np.pi / 3.0
    x = g.x[:, None]
    f = np.sin(3 * k0 * x) + np.cos(5 * k0 * x) * np.array([1.0, 2.0])
    dfx = 3 * k0 * np.cos(3 * k0 * x) - 5 * k0 * np.sin(5 * k0 * x) * np.array([1.0, 2.0])
    ikx, iky = g.derivative_factors()
    assert np.all(iky == 0)
    a = g.to_spectral(f, padded=False)
    np.testing.assert_allclose(g.to_physical(ikx * a, padded=False), dfx, atol=1e-12)
    np.testing.assert_allclose(g.to_physical(ikx**2 * a, padded=True).shape, (24, 2))
    d2 = g.to_physical(ikx**2 * a, padded=False)
    np.testing.assert_allclose(d2, -((3 * k0) ** 2) * np.sin(3 * k0 * x) - (5 * k0) ** 2 * np.cos(5 * k0 * x) * [1.0, 2.0], atol=1e-10)
    # 2D
    g = FourierGrid((8, 12), (2.0, 5.0))
    ky0, kx0 = 2 * np.pi / 2.0, 2 * np.pi / 5.0
    Y, X = np.meshgrid(g.y, g.x, indexing="ij")
    ph = 2 * ky0 * Y + 3 * kx0 * X
    f = (np.sin(ph) + np.cos(kx0 * X) * np.cos(3 * ky0 * Y))[..., None]
    fx = (3 * kx0 * np.cos(ph) - kx0 * np.sin(kx0 * X) * np.cos(3 * ky0 * Y))[..., None]
    fy = (2 * ky0 * np.cos(ph) - 3 * ky0 * np.cos(kx0 * X) * np.sin(3 * ky0 * Y))[..., None]
    a = g.to_spectral(f, padded=False)
    ikx, iky = g.derivative_factors()
    np.testing.assert_allclose(g.to_physical(ikx * a, padded=False), fx, atol=1e-12)
    np.testing.assert_allclose(g.to_physical(iky * a, padded=False), fy, atol=1e-12)
    # Laplacian is -K2
    lap = g.to_physical(-g.K2[..., None] * a, padded=False)
    np.testing.assert_allclose(lap, g.to_physical((ikx**2 + iky**2) * a, padded=False), atol=1e-12)


def test_fourier_dealiasing_1d():
    g = FourierGrid((16,), (2 * np.pi,))
    x = g.x[:, None]
    # cos(6x) cos(5x) = (cos x + cos 11x)/2; 11 > Nyquist-8 is truncated exactly
    u, v = np.cos(6 * x), np.cos(5 * x)
    au, av = g.to_spectral(u, padded=False), g.to_spectral(v, padded=False)
    prod_pad = g.to_spectral(g.to_physical(au) * g.to_physical(av), padded=True)
    exact = np.zeros((8, 1), complex)
    exact[1] = 0.25  # cos x / 2 = (e^{ix} + e^{-ix}) / 4
    np.testing.assert_allclose(prod_pad, exact, atol=1e-15)
    # unpadded: e^{i11x} aliases onto e^{-i5x} -> spurious mode 5
    prod_raw = g.to_spectral(g.to_physical(au, padded=False) * g.to_physical(av, padded=False), padded=False)
    assert abs(prod_raw[5, 0]) > 0.2
    assert np.max(np.abs(prod_raw - exact)) > 0.2


def test_fourier_buffered_padded_transforms_1d():
    """The buffer API of the 2D plant's hot path (z-first, zero tail = 3/2 padding) gives the
    closed-form series on the padded grid and maps back to the modes, buffers reused."""
    rng = np.random.default_rng(RNG_SEED)
    g = FourierGrid((16,), (3.0,))
    work = g.padded_work((2,), 3)
    assert work.shape == (2, 3, 13) and not work.any()
    out = np.empty((2, 3, 24))
    xp = np.arange(24) * 3.0 / 24
    for _ in range(2):  # a second fill of the same buffers must give the same answer
        c = np.stack([_bandlimited_coeffs(rng, 3, 7) for _ in range(2)])  # (2, 8, 3): z last
        work[..., : g.nkx] = np.swapaxes(c, -1, -2)
        f = g.to_physical_into(work, out)
        assert f is out
        exact = np.stack([_eval_series_1d(cb, xp, 3.0) for cb in c])  # (2, 24, 3)
        np.testing.assert_allclose(f, np.swapaxes(exact, -1, -2), atol=1e-13)
        spec = g.to_spectral_into(f, np.empty_like(work))
        np.testing.assert_allclose(np.swapaxes(spec, -1, -2), c, atol=1e-13)
    with pytest.raises(ValueError, match="one periodic direction"):
        FourierGrid((8, 8), (1.0, 1.0)).padded_work((1,), 3)


def test_fourier_dealiasing_2d_random():
    rng = np.random.default_rng(RNG_SEED)
    g = FourierGrid((8, 12), (2.0, 5.0))
    a = g.to_spectral(rng.standard_normal((g.n + (2,))), padded=False)
    b = g.to_spectral(rng.standard_normal((g.n + (2,))), padded=False)
    big = (32, 48)  # twice every mode index the product can reach
    exact = _exact_spectrum_2d(g.to_physical(a, size=big) * g.to_physical(b, size=big), g)
    padded = g.to_spectral(g.to_physical(a) * g.to_physical(b), padded=True)
    np.testing.assert_allclose(padded, exact, atol=1e-13)
    raw = g.to_spectral(g.to_physical(a, padded=False) * g.to_physical(b, padded=False), padded=False)
    assert np.max(np.abs(raw - exact)) > 1e-2


@pytest.mark.parametrize("dealias", [1.5, 1.0])
def test_fourier_level_products_match_whole_transforms(dealias):
    """LevelProducts (a few levels at a time between kept buffers) gives the products of the
    whole-array zfirst transforms bit for bit, the Nyquist row included as to_physical has it."""
    rng = np.random.default_rng(RNG_SEED)
    g = FourierGrid((8, 12), (2.0, 5.0), dealias=dealias)
    B, nz, m = 2, 7, 8 * 6
    S = rng.standard_normal((B, 3, m, nz)) + 1j * rng.standard_normal((B, 3, m, nz))

    def product(P, H, T):
        np.multiply(P[:, 0], P[:, 1], out=H[:, 0])
        np.add(H[:, 0], np.multiply(P[:, 2], P[:, 2], out=T), out=H[:, 0])
        np.negative(P[:, 1], out=H[:, 1])

    P = g.to_physical(S.reshape((B, 3) + g.mode_shape + (nz,)), zfirst=True)
    H = np.stack([P[:, 0] * P[:, 1] + P[:, 2] * P[:, 2], -P[:, 1]], axis=1)
    ref = g.to_spectral(H, zfirst=True).reshape(B, 2, m, nz)
    for levels in (1, 3, nz):
        lp = g.level_products((B,), 3, 2, nz, levels)
        for _ in range(2):  # the kept buffers are refilled
            assert np.array_equal(lp(S, product), ref)
        # in place: the caller writes the levels-first spectra through the mode maps and reads
        # the products back through them (the Nyquist row: in without padding, never out)
        rin, rout, kx = lp.mode_rows_in, lp.mode_rows_out, lp.mode_kx
        nyq = np.arange(m) // 6 == 4
        assert np.all(rout[nyq] == -1) and np.all(rout[~nyq] >= 0)
        assert np.all(rin[nyq] == (4 if dealias == 1.0 else -1)) and np.all(rin[~nyq] >= 0)
        lp.spec[...] = 0.0
        keep = rin >= 0
        lp.spec[:, :, :, rin[keep], kx[keep]] = np.moveaxis(S[:, :, keep], -1, 2)
        H = lp.in_place(product)
        got = np.zeros_like(ref)
        got[:, :, rout >= 0] = np.moveaxis(H[:, :, :, rout[rout >= 0], kx[rout >= 0]], 2, -1)
        assert np.array_equal(got, ref)
    with pytest.raises(ValueError, match="two periodic directions"):
        FourierGrid((8,), (1.0,)).level_products((1,), 1, 1, 3)


def test_fourier_parseval():
    rng = np.random.default_rng(RNG_SEED)
    for g in (FourierGrid((16,), (3.0,)), FourierGrid((8, 12), (2.0, 5.0))):
        shape = (3,) + g.n + (4,)
        a = g.to_spectral(rng.standard_normal(shape), padded=False)
        ms = g.mean_square(a)
        assert ms.shape == (3, 4)
        axes = tuple(range(-1 - g.ndim, -1))
        for padded in (False, True):
            f = g.to_physical(a, padded=padded)
            np.testing.assert_allclose(ms, np.mean(f**2, axis=axes), rtol=1e-13)
    # closed form: mean of (1 + 2 cos x + 3 sin 2x)^2 = 1 + 2 + 4.5
    g = FourierGrid((16,), (2 * np.pi,))
    x = g.x[:, None]
    a = g.to_spectral(1 + 2 * np.cos(x) + 3 * np.sin(2 * x), padded=False)
    np.testing.assert_allclose(g.mean_square(a), [7.5], rtol=1e-14)


@pytest.mark.parametrize("n_from, n_to", [((12,), (20,)), ((8, 12), (12, 16)), ((12, 16), (8, 12))])
def test_fourier_resized_keeps_the_series(n_from, n_to):
    """A spectrum carried to another grid of the same box is the same band-limited field:
    padded, both evaluate to the same values on one grid; truncated, the modes both grids hold
    are kept and the rest dropped."""
    L = (2.0, 5.0)[: len(n_from)]
    g, h = FourierGrid(n_from, L), FourierGrid(n_to, L)
    rng = np.random.default_rng(RNG_SEED)
    f = rng.standard_normal(tuple(n_from) + (3,))
    a = g.to_spectral(f, padded=False)  # a real field's spectrum (its Nyquist content dropped)
    b = g.resized(a, h)
    assert b.shape == h.mode_shape + (3,)
    size = tuple(2 * max(p, q) for p, q in zip(n_from, n_to))
    if all(q >= p for p, q in zip(n_from, n_to)):
        np.testing.assert_allclose(h.to_physical(b, padded=False, size=size),
                                   g.to_physical(a, padded=False, size=size), rtol=0, atol=1e-13)
    back = h.resized(b, g)
    kept = np.abs(back) > 0
    nk = min(n_from[-1], n_to[-1]) // 2
    rows = min(n_from[0], n_to[0]) - 1 if len(n_from) == 2 else 1  # less the Nyquist row
    assert kept.sum() == nk * rows * 3
    np.testing.assert_array_equal(back[kept], a[kept])
    if len(n_from) == 2:
        with pytest.raises(ValueError, match="direction"):
            g.resized(a, FourierGrid((16,), (2.0,)))


def test_fourier_mirror_modes_pair_ky_with_minus_ky():
    g = FourierGrid((8, 12), (2.0, 5.0))
    rep = g.mirror_modes()
    ky, kx, k2 = (a.reshape(-1) for a in (g.KY, g.KX, g.K2))
    assert np.array_equal(k2[rep], k2) and np.array_equal(kx[rep], kx)
    assert np.all(ky[rep] >= 0) and np.all(np.abs(ky[rep]) == np.abs(ky))
    assert np.unique(rep).size == 5 * 6  # ky = 0 .. 4 (the Nyquist row its own), kx = 0 .. 5
    assert FourierGrid((16,), (3.0,)).mirror_modes() is None


def test_fourier_from_values_resampling():
    # 1D: 8 actuator samples of a band-limited signal (|k| <= 3) on a 16-point grid
    g = FourierGrid((16,), (4.0,))
    k0 = 2 * np.pi / 4.0
    sig = lambda x: 0.3 + np.cos(k0 * x) - 0.7 * np.sin(3 * k0 * x + 0.2)  # noqa: E731
    xs = np.arange(8) * 4.0 / 8
    a = g.from_values(np.stack([sig(xs), 2 * sig(xs)]))
    assert a.shape == (2, 8)
    xf = np.arange(40) * 4.0 / 40
    np.testing.assert_allclose(g.values(a, size=(40,)), np.stack([sig(xf), 2 * sig(xf)]), atol=1e-13)
    np.testing.assert_allclose(g.values(a), sig(g.x) * np.array([[1.0], [2.0]]), atol=1e-13)
    # finer samples (64 points) of a signal with |k| <= 7 down to the 16-point grid
    sig2 = lambda x: np.cos(7 * k0 * x) + np.sin(2 * k0 * x)  # noqa: E731
    a2 = g.from_values(sig2(np.arange(64) * 4.0 / 64))
    np.testing.assert_allclose(g.values(a2), sig2(g.x), atol=1e-13)
    np.testing.assert_allclose(a2, g.to_spectral(sig2(g.x)[:, None], padded=False)[:, 0], atol=1e-14)
    # 2D: samples on a (6, 4) actuator lattice, band-limited to |ky| <= 2, |kx| <= 1
    g = FourierGrid((8, 12), (2.0, 5.0))
    ky0, kx0 = 2 * np.pi / 2.0, 2 * np.pi / 5.0
    sig3 = lambda Y, X: 1 + np.cos(kx0 * X + 2 * ky0 * Y) + 0.5 * np.sin(ky0 * Y)  # noqa: E731
    Ys, Xs = np.meshgrid(np.arange(6) * 2.0 / 6, np.arange(4) * 5.0 / 4, indexing="ij")
    a3 = g.from_values(sig3(Ys, Xs))
    assert a3.shape == g.mode_shape
    assert np.all(a3[4] == 0)
    Yf, Xf = np.meshgrid(np.arange(10) * 2.0 / 10, np.arange(14) * 5.0 / 14, indexing="ij")
    np.testing.assert_allclose(g.values(a3, size=(10, 14)), sig3(Yf, Xf), atol=1e-13)
    Yg, Xg = np.meshgrid(g.y, g.x, indexing="ij")
    np.testing.assert_allclose(g.values(a3), sig3(Yg, Xg), atol=1e-13)


def test_fourier_errors():
    for n in ((15,), (8, 9), (9, 8), (2,), (8, 2)):
        with pytest.raises(ValueError):
            FourierGrid(n, (1.0,) * len(n))
    with pytest.raises(ValueError):
        FourierGrid((8,), (1.0, 2.0))
    with pytest.raises(ValueError):
        FourierGrid((8,), (0.0,))
    with pytest.raises(ValueError):
        FourierGrid((8,), (1.0,), dealias=0.5)
    with pytest.raises(AttributeError):
        FourierGrid((8,), (1.0,)).y


# =============================================================================
# Block solvers
# =============================================================================
def _dirichlet_constraints(m, n):
    I = np.eye(n)
    C = np.tile(I, (m, 1, 1))
    con = np.zeros((m, n), bool)
    con[:, [0, -1]] = True
    return C, con


@pytest.mark.parametrize("cplx_A", [False, True])
@pytest.mark.parametrize("cplx_x", [False, True])
@pytest.mark.parametrize("B", [1, 3])
def test_grouped_blocks_equal_dense_products(cplx_A, cplx_x, B, monkeypatch):
    """Blocks shared by several modes are applied once per group, bit for bit as the dense
    per-mode product (apply_blocks), for real and complex blocks and right-hand sides."""
    from flowenvs.core.imex import GroupedBlocks, split_complex

    small = np.zeros((4, 3, 3))
    assert isinstance(GroupedBlocks.of(split_complex(small)), tuple)  # a small stack: plain products
    monkeypatch.setattr(GroupedBlocks, "MIN_BYTES", 0)
    rng = np.random.default_rng(RNG_SEED)
    m, n = 11, 9
    rep = np.array([0, 1, 0, 2, 1, 0, 3, 4, 4, 2, 5])
    A = rng.standard_normal((6, n, n)) + (1j * rng.standard_normal((6, n, n)) if cplx_A else 0)
    A = A[rep]
    x = rng.standard_normal((B, m, n)) + (1j * rng.standard_normal((B, m, n)) if cplx_x else 0)
    g = GroupedBlocks.of(split_complex(A))
    assert isinstance(g, GroupedBlocks) and g.n_distinct == 6
    y = apply_blocks(g, x)
    assert y.shape == (B, m, n) and np.array_equal(y, apply_blocks(split_complex(A), x))
    np.testing.assert_allclose(y, np.einsum("mij,bmj->bmi", A, x), atol=1e-12)
    distinct = rng.standard_normal((m, n, n))
    assert isinstance(GroupedBlocks.of(split_complex(distinct)), tuple)  # nothing shared: the pair


@pytest.mark.parametrize("segments, n", [(1, 9), (2, 14), (2, 9 * 2), (3, 12)])
@pytest.mark.parametrize("B", [1, 4])
def test_symmetric_solver_segments_equal_the_dense_solve(segments, n, B):
    """Operators that commute with the reversal of the node order within each of
    ``segments`` fields (rows scaled by a sign) are solved on even and odd halves, from the
    inverse or from the operator itself, with modes sharing an operator: the same as the
    dense solve to round-off; an operator without the symmetry is refused."""
    from flowenvs.core.imex import SymmetricSolver

    rng = np.random.default_rng(RNG_SEED)
    ns = n // segments
    R = np.kron(np.eye(segments), np.eye(ns)[::-1])  # the reversal within each field
    r, m = 3, 5
    rep = np.array([0, 1, 0, 2, 1])
    sign = np.ones((m, n))
    sign[:, 1] = -1.0  # one row per mode taken with the opposite sign
    sign[rep == 2] = 1.0
    SA = rng.standard_normal((r, n, n)) + 1j * rng.standard_normal((r, n, n))
    SA = 0.5 * (SA + R @ SA @ R) + 3 * n * np.eye(n)  # S A commutes with R
    A = sign[[0, 1, 3]][..., None] * SA  # the operators themselves (S^2 = 1)
    x = rng.standard_normal((B, m, n)) + 1j * rng.standard_normal((B, m, n))
    ref = np.linalg.solve(A[rep][None], x[..., None])[..., 0]
    for S in (SymmetricSolver(np.linalg.inv(SA), rep, sign, segments=segments),
              SymmetricSolver(None, rep, sign, segments=segments, operator=SA)):
        np.testing.assert_allclose(S(x), ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    with pytest.raises(ValueError, match="reflection"):
        SymmetricSolver(None, rep, sign, segments=segments, operator=SA + 0.1 * rng.standard_normal((r, n, n)))
    with pytest.raises(ValueError, match="segments"):
        SymmetricSolver(None, rep, sign, segments=5, operator=SA)


def test_helmholtz_dirichlet_residual_and_closed_form():
    n = 24
    g = ChebyshevGrid(n, -1.0, 1.0)
    z = g.z
    ks = np.array([0.0, 0.5, 2.0, 10.0])
    m = ks.size
    I = np.eye(n)
    L = np.stack([g.D2 - k**2 * I for k in ks])
    M = np.zeros_like(L)
    C, con = _dirichlet_constraints(m, n)
    sysm = BlockSystem(M, L, C, con)
    # manufactured solutions u_k = cos(2z) + k z^3 + i sin(z), f = u'' - k^2 u
    u = np.stack([np.cos(2 * z) + k * z**3 + 1j * np.sin(z) for k in ks])
    upp = np.stack([-4 * np.cos(2 * z) + 6 * k * z - 1j * np.sin(z) for k in ks])
    f = upp - ks[:, None] ** 2 * u
    rhs = f.copy()
    rhs[:, 0], rhs[:, -1] = u[:, 0], u[:, -1]  # inhomogeneous Dirichlet values
    inv = sysm.inverse(0.0, -1.0)  # operator 0*M + L
    assert inv.shape == (m, n, n)
    assert sysm.inverse(0.0, -1.0) is inv  # cached
    sol = apply_blocks(inv, rhs[None])[0]
    res = np.einsum("mij,mj->mi", L, sol) - f
    scale = np.max(np.abs(L), axis=(1, 2)) * np.max(np.abs(sol))
    assert np.max(np.abs(res[:, 1:-1]) / scale[:, None]) < 1e-13
    assert np.max(np.abs(res[:, 1:-1])) < 1e-10
    np.testing.assert_allclose(sol[:, 0], u[:, 0], atol=1e-12)
    np.testing.assert_allclose(sol[:, -1], u[:, -1], atol=1e-12)
    np.testing.assert_allclose(sol, u, atol=1e-10)
    # and the batched form (B = 2) gives the same per plant
    sol2 = apply_blocks(inv, np.stack([rhs, 2 * rhs]))
    np.testing.assert_allclose(sol2[0], sol, atol=1e-14)
    np.testing.assert_allclose(sol2[1], 2 * sol, atol=1e-13)
    # the operator has C at the constraint rows
    op = sysm.operator(0.0, -1.0)
    np.testing.assert_array_equal(op[:, 0], C[:, 0])
    np.testing.assert_array_equal(op[:, -1], C[:, -1])


def test_clamped_fourth_order_closed_form():
    n = 24
    g = ChebyshevGrid(n, -1.0, 1.0)
    z = g.z
    D, D4 = g.D, g.D2 @ g.D2
    pi = np.pi
    # u'''' = 1 + cos(pi z) + sin(pi z), u = u' = 0 at z = +-1
    f = 1 + np.cos(pi * z) + np.sin(pi * z)
    u = (1 - z**2) ** 2 / 24 + (1 + np.cos(pi * z)) / pi**4 + np.sin(pi * z) / pi**4 + (z**3 - z) / (2 * pi**3)
    # second plant/mode: u'''' = 1 -> (1 - z^2)^2 / 24 exactly (a polynomial)
    f2 = np.ones(n)
    u2 = (1 - z**2) ** 2 / 24
    m = 2
    rows = [0, 1, n - 2, n - 1]
    Cm = np.zeros((n, n))
    Cm[0, 0] = 1.0
    Cm[n - 1, n - 1] = 1.0
    Cm[1] = D[0]
    Cm[n - 2] = D[n - 1]
    con = np.zeros((m, n), bool)
    con[:, rows] = True
    L = np.tile(D4, (m, 1, 1))
    sysm = BlockSystem(np.zeros_like(L), L, np.tile(Cm, (m, 1, 1)), con)
    rhs = np.stack([f, f2]).astype(complex)
    rhs[:, rows] = 0.0
    sol = apply_blocks(sysm.inverse(0.0, -1.0), rhs[None])[0]
    np.testing.assert_allclose(sol.real, np.stack([u, u2]), atol=1e-10)
    assert np.max(np.abs(sol.imag)) == 0
    np.testing.assert_allclose(sol[:, [0, -1]], 0.0, atol=1e-13)
    np.testing.assert_allclose((sol @ D.T)[:, [0, -1]], 0.0, atol=1e-11)
    res = (sol @ D4.T - np.stack([f, f2]))[:, 2:-2]
    assert np.max(np.abs(res)) / (np.max(np.abs(D4)) * np.max(np.abs(sol))) < 1e-13


def test_reduced_operator_heat_eigenvalues():
    n, nu = 24, 0.3
    g = ChebyshevGrid(n, -1.0, 1.0)
    I = np.eye(n)
    ks = np.array([0.0, 2.0])
    L = np.stack([nu * (g.D2 - k**2 * I) for k in ks])
    M = np.tile(I, (2, 1, 1))
    C, con = _dirichlet_constraints(2, n)
    M[con] = 0.0
    L[con] = C[con]
    sysm = BlockSystem(M, L, C, con)
    A, Z = sysm.reduced(1)
    assert A.shape == (n - 2, n - 2) and Z.shape == (n, n - 2)
    np.testing.assert_allclose(Z[[0, -1]], 0.0, atol=1e-14)
    for mode, k in enumerate(ks):
        ev = sysm.eigenvalues(mode)[:4]
        exact = -nu * ((np.pi * np.arange(1, 5) / 2) ** 2 + k**2)
        np.testing.assert_allclose(ev.real, exact, rtol=1e-9)
        np.testing.assert_allclose(ev.imag, 0.0, atol=1e-9)
    with pytest.raises(ValueError):
        BlockSystem(M, L[:, :-1], C, con)
    with pytest.raises(ValueError):
        BlockSystem(M, L, C, con[:, :-1])


# =============================================================================
# IMEX time schemes
# =============================================================================
# A small stiff reaction-diffusion system on n Chebyshev nodes, two modes:
#   du/dt = nu (u'' - k^2 u) - u^2 / 2 + cos(2 t) exp(-z^2),   u(-1) = gl, u(1) = gu.
NT, NU, T_END = 10, 0.05, 1.0
KS = np.array([0.0, 1.5])


def _heat_problem():
    g = ChebyshevGrid(NT, -1.0, 1.0)
    m, n = KS.size, NT
    I = np.eye(n)
    L = np.stack([NU * (g.D2 - k**2 * I) for k in KS])
    M = np.tile(I, (m, 1, 1))
    C, con = _dirichlet_constraints(m, n)
    M[con] = 0.0
    L[con] = C[con]
    forcing = np.exp(-(g.z**2))

    def nonlin(x, t):
        return -0.5 * x**2 + np.cos(2 * t) * forcing

    return g, BlockSystem(M, L, C, con), nonlin


def _initial_state(g, gl, gu, amp=1.0):
    z = g.z
    shape = np.cos(np.pi * z / 2)[None] * np.array([1.0, 0.5])[:, None]
    lift = gl * (1 - z) / 2 + gu * (1 + z) / 2
    return (amp * shape + lift).astype(complex)  # (m, n), satisfies the BCs


def _bc_array(gl, gu, B=1):
    gb = np.zeros((B, KS.size, NT), complex)
    gb[:, :, 0] = gl
    gb[:, :, -1] = gu
    return gb


def _reference(x0, gl, gu, sysm, nonlin):
    """Interior ODE integrated by Radau with tight tolerances (BCs eliminated)."""
    m, n = KS.size, NT
    L = sysm.L

    def full(y):
        x = np.empty((m, n))
        x[:, 1:-1] = y.reshape(m, n - 2)
        x[:, 0], x[:, -1] = gl, gu
        return x

    def rhs(t, y):
        x = full(y)
        d = np.einsum("mij,mj->mi", L, x) + nonlin(x, t)
        return d[:, 1:-1].ravel()

    sol = solve_ivp(rhs, (0.0, T_END), x0[:, 1:-1].real.ravel(), method="Radau", rtol=1e-13, atol=1e-14)
    assert sol.success
    return full(sol.y[:, -1])


_REF_CACHE = {}


def _run(scheme, nsteps, x0, gl, gu, sysm, nonlin, homogeneous_none=False):
    dt = T_END / nsteps
    st = BlockStepper([sysm], lambda s, t: [nonlin(s[0], t)], dt, scheme)
    bc = None if homogeneous_none else [_bc_array(gl, gu)]
    x = [x0[None].copy()]
    for j in range(nsteps):
        x = st.step(x, j * dt, bc)
    return x[0][0]


@pytest.mark.parametrize("bc", ["homogeneous", "inhomogeneous"])
@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
def test_scheme_observed_order(scheme, bc):
    gl, gu = (0.0, 0.0) if bc == "homogeneous" else (0.3, -0.2)
    g, sysm, nonlin = _heat_problem()
    x0 = _initial_state(g, gl, gu)
    if bc not in _REF_CACHE:
        _REF_CACHE[bc] = _reference(x0, gl, gu, sysm, nonlin)
    xref = _REF_CACHE[bc]
    steps = (40, 80, 160, 320)
    errs = []
    for nsteps in steps:
        x = _run(scheme, nsteps, x0, gl, gu, sysm, nonlin, homogeneous_none=(bc == "homogeneous"))
        # boundary values are imposed exactly at every step
        np.testing.assert_allclose(x[:, 0], gl, atol=1e-14)
        np.testing.assert_allclose(x[:, -1], gu, atol=1e-14)
        errs.append(np.max(np.abs(x - xref)))
    dts = T_END / np.array(steps)
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    expected = SCHEMES[scheme].order
    assert abs(order - expected) < 0.3, (scheme, bc, errs, order)
    assert errs[-1] < 1e-4


@pytest.mark.parametrize("scheme", ["sbdf1", "cnab1", "sbdf2", "cnab2", "ars443"])
def test_scheme_steady_state_inhomogeneous_bc(scheme):
    """Linear heat equation (N = 0, k = 0) with u(-1) = 1, u(1) = 3: every scheme's
    fixed point is the exact steady solution u = 2 + z, and is reached."""
    n = 8
    g = ChebyshevGrid(n, -1.0, 1.0)
    I = np.eye(n)
    L = (g.D2)[None].copy()
    M = I[None].copy()
    C, con = _dirichlet_constraints(1, n)
    M[con] = 0.0
    L[con] = C[con]
    sysm = BlockSystem(M, L, C, con)
    st = BlockStepper([sysm], lambda s, t: [np.zeros_like(s[0])], 0.05, scheme)
    gb = np.zeros((1, 1, n), complex)
    gb[0, 0, 0], gb[0, 0, -1] = 1.0, 3.0
    x = [np.zeros((1, 1, n), complex)]
    x[0][0, 0] = np.sin(3 * g.z)
    for j in range(400):
        x = st.step(x, 0.05 * j, [gb])
    np.testing.assert_allclose(x[0][0, 0], 2.0 + g.z, atol=1e-10)


def _batch_setup():
    g, sysm, nonlin = _heat_problem()
    bcs = [(0.3, -0.2), (0.0, 0.0), (-0.5, 0.4)]
    x0s = [_initial_state(g, gl, gu, amp) for (gl, gu), amp in zip(bcs, (1.0, -0.7, 0.4))]
    gb = np.concatenate([_bc_array(gl, gu) for gl, gu in bcs])
    return g, sysm, nonlin, bcs, x0s, gb


def _explicit(nonlin):
    return lambda s, t: [nonlin(s[0], t)]


@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
def test_batch_equals_separate_runs(scheme):
    g, sysm, nonlin, bcs, x0s, gb = _batch_setup()
    dt, nsteps = 0.02, 15
    st = BlockStepper([sysm], _explicit(nonlin), dt, scheme)
    x = [np.stack(x0s)]
    for j in range(nsteps):
        x = st.step(x, j * dt, [gb])
    for b in range(3):
        st1 = BlockStepper([sysm], _explicit(nonlin), dt, scheme)
        y = [x0s[b][None].copy()]
        for j in range(nsteps):
            y = st1.step(y, j * dt, [gb[b : b + 1]])
        np.testing.assert_allclose(x[0][b], y[0][0], rtol=0, atol=1e-14)


@pytest.mark.parametrize("scheme", ["sbdf2", "cnab2", "ars443"])
@pytest.mark.parametrize("members", ["index", "mask"])
def test_reset_history_member_restarts(scheme, members):
    g, sysm, nonlin, bcs, x0s, gb = _batch_setup()
    dt, n1, n2 = 0.02, 6, 8
    expl = _explicit(nonlin)

    def single(x0, b, t0, nsteps):
        st1 = BlockStepper([sysm], expl, dt, scheme)
        y = [x0[None].copy()]
        for j in range(nsteps):
            y = st1.step(y, t0 + j * dt, [gb[b : b + 1]])
        return y[0][0]

    st = BlockStepper([sysm], expl, dt, scheme)
    x = [np.stack(x0s)]
    for j in range(n1):
        x = st.step(x, j * dt, [gb])
    # set member 1 by hand and restart it
    xnew = _initial_state(g, *bcs[1], amp=1.3)
    x[0] = x[0].copy()
    x[0][1] = xnew
    st.reset_history(1 if members == "index" else np.array([False, True, False]))
    t0 = n1 * dt
    for j in range(n2):
        x = st.step(x, t0 + j * dt, [gb])
    # the restarted member equals a fresh run from its new state
    np.testing.assert_allclose(x[0][1], single(xnew, 1, t0, n2), rtol=0, atol=1e-14)
    # the others are untouched by the reset: they equal uninterrupted runs
    for b in (0, 2):
        np.testing.assert_allclose(x[0][b], single(x0s[b], b, 0.0, n1 + n2), rtol=0, atol=1e-14)
    if scheme != "ars443":
        # without the reset the stale history gives a visibly different trajectory
        st2 = BlockStepper([sysm], expl, dt, scheme)
        w = [np.stack(x0s)]
        for j in range(n1):
            w = st2.step(w, j * dt, [gb])
        w[0] = w[0].copy()
        w[0][1] = xnew
        for j in range(n2):
            w = st2.step(w, t0 + j * dt, [gb])
        assert np.max(np.abs(w[0][1] - x[0][1])) > 1e-6
