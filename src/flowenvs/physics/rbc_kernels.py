"""Compiled forms of the convection terms' element-wise stages, 2D and 3D, and of the mass
product (numba, when :func:`flowenvs.core.kernels.enabled`; the plant keeps the numpy forms,
which give the same numbers to round-off).

The 2D arrays are in the plant's ``zfirst`` layout ``(B, nz, modes)``, the 3D ones mode-major
``(B, modes, nz)`` (flat modes); mode 0 is the mean mode (``U``, ``Theta``; in 3D also ``V``).  Each kernel replaces a run of numpy calls on small arrays whose
per-call cost dominates a small plant's step.
"""

from __future__ import annotations

from ..core.kernels import jit

__all__ = ["fields_2d", "products_2d", "terms_2d", "fields_3d", "products_3d", "flux_3d", "terms_3d",
           "mass_wt", "rotational_products"]


def _fields_2d(w, th, Dw, D2w, Dth, ikx, cu, k2, S, mass):
    """The physical-space inputs ``S (B, 5, nz, modes)``: u, w, omega_y, dtheta/dx,
    dtheta/dz (``u = (i kx / k^2) Dw``, ``omega_y = (i kx / k^2) D^2 w - i kx w``; in the mean
    mode ``U``, 0, ``dU/dz``, 0, ``dTheta/dz``); with ``mass`` ``w`` becomes the mass product
    ``D^2 w - k^2 w`` in place (``U`` kept)."""
    B, n, m = w.shape
    for b in range(B):
        for z in range(n):
            S[b, 0, z, 0] = w[b, z, 0]
            S[b, 1, z, 0] = 0.0
            S[b, 2, z, 0] = Dw[b, z, 0]
            S[b, 3, z, 0] = 0.0
            S[b, 4, z, 0] = Dth[b, z, 0]
            for j in range(1, m):
                wv = w[b, z, j]
                S[b, 0, z, j] = cu[j] * Dw[b, z, j]
                S[b, 1, z, j] = wv
                S[b, 2, z, j] = cu[j] * D2w[b, z, j] - ikx[j] * wv
                S[b, 3, z, j] = ikx[j] * th[b, z, j]
                S[b, 4, z, j] = Dth[b, z, j]
                if mass:
                    w[b, z, j] = D2w[b, z, j] - k2[j] * wv


def _products_2d(Pu, Pw, Pom, P3, P4, H):
    """``H (B, 3, nz, nx)``: ``w omega_y``, ``u omega_y``, ``u dtheta/dx + w dtheta/dz``."""
    B, n, nx = Pu.shape
    for b in range(B):
        for z in range(n):
            for i in range(nx):
                u = Pu[b, z, i]
                w = Pw[b, z, i]
                om = Pom[b, z, i]
                H[b, 0, z, i] = w * om
                H[b, 1, z, i] = u * om
                H[b, 2, z, i] = u * P3[b, z, i] + w * P4[b, z, i]


def _terms_2d(DF0, F0, F1, F2, w, th, ikx, k2, out):
    """The explicit terms and mass products in the stepper's layout ``out (q, B, modes, 2,
    nz)``: ``N_w = i kx D F0 - k^2 F1`` (``-F0`` in the mean mode), ``N_theta = -F2``; with
    ``q = 2`` also ``[w, theta]`` (the mass product already in ``w``).  ``DF0``: ``D F0``."""
    q = out.shape[0]
    B, n, m = w.shape
    for b in range(B):
        for j in range(m):
            for z in range(n):
                if j == 0:
                    out[0, b, j, 0, z] = -F0[b, z, 0]
                else:
                    out[0, b, j, 0, z] = ikx[j] * DF0[b, z, j] - k2[j] * F1[b, z, j]
                out[0, b, j, 1, z] = -F2[b, z, j]
                if q == 2:
                    out[1, b, j, 0, z] = w[b, z, j]
                    out[1, b, j, 1, z] = th[b, z, j]


def _fields_3d(w, th, Y, Dw, D2w, Deta, Dth, ikx, iky, inv_k2, S, off, sb, sf, sz, mean):
    """The 9 spectral fields of :func:`~flowenvs.physics.rbc_operators.spectral_fields_3d` (u, v,
    w, omega, i kx theta, i ky theta, D theta) from ``w``, ``theta``, ``eta = Y`` and ``Dw``,
    ``D^2 w``, ``D eta``, ``D theta`` (``mean``: the first mode of these arrays is the mean mode;
    they may be a range of modes), into the flat array ``S``: field ``f`` of member ``b``, mode
    ``i``, level ``z`` at ``S[b sb + f sf + off[i] + z sz]`` (``off[i] < 0``: the mode is not
    written), so that one kernel fills the modes-first ``(B, 9, modes, nz)`` layout or the
    levels-first padded spectra of a :class:`~flowenvs.core.fourier.LevelProducts`."""
    B, m, n = Y.shape
    for b in range(B):
        for i in range(m):
            o = off[i]
            if o < 0:
                continue
            kx = ikx[i]
            ky = iky[i]
            c = inv_k2[i]
            for z in range(n):
                q = b * sb + o + z * sz
                t = th[b, i, z]
                S[q + 6 * sf] = kx * t
                S[q + 7 * sf] = ky * t
                S[q + 8 * sf] = Dth[b, i, z]
                if mean and i == 0:  # the mean mode: U, V, 0, -dV/dz, dU/dz, 0
                    S[q] = w[b, 0, z]
                    S[q + sf] = Y[b, 0, z]
                    S[q + 2 * sf] = 0.0
                    S[q + 3 * sf] = -Deta[b, 0, z]
                    S[q + 4 * sf] = Dw[b, 0, z]
                    S[q + 5 * sf] = 0.0
                    continue
                wv = w[b, i, z]
                e = Y[b, i, z]
                dw = Dw[b, i, z]
                d2w = D2w[b, i, z]
                de = Deta[b, i, z]
                du = c * (kx * d2w + ky * de)
                dv = c * (ky * d2w - kx * de)
                S[q] = c * (kx * dw + ky * e)
                S[q + sf] = c * (ky * dw - kx * e)
                S[q + 2 * sf] = wv
                S[q + 3 * sf] = ky * wv - dv
                S[q + 4 * sf] = du - kx * wv
                S[q + 5 * sf] = e


def _products_3d(P, H):
    """``u x omega`` and ``-u . grad theta`` at the padded nodes (``P (B, 9, L, ny, nx)``, ``H
    (B, 4, L, ny, nx)``): :func:`~flowenvs.physics.rbc_operators.rotational_products`."""
    B, _, L, ny, nx = P.shape
    for b in range(B):
        for l in range(L):
            for y in range(ny):
                for x in range(nx):
                    u = P[b, 0, l, y, x]
                    v = P[b, 1, l, y, x]
                    w = P[b, 2, l, y, x]
                    ox = P[b, 3, l, y, x]
                    oy = P[b, 4, l, y, x]
                    oz = P[b, 5, l, y, x]
                    H[b, 0, l, y, x] = v * oz - w * oy
                    H[b, 1, l, y, x] = w * ox - u * oz
                    H[b, 2, l, y, x] = u * oy - v * ox
                    H[b, 3, l, y, x] = -(u * P[b, 6, l, y, x] + v * P[b, 7, l, y, x] + w * P[b, 8, l, y, x])


def _flux_3d(H, rows, kx, ikx, iky, G):
    """``G = i kx H_x + i ky H_y`` (``G (B, modes, nz)``, whose ``D`` the caller forms) from the
    levels-first spectra ``H (B, 4, nz, rows, cols)`` of a
    :class:`~flowenvs.core.fourier.LevelProducts`: mode ``i`` at row ``rows[i]`` (-1: zero),
    column ``kx[i]``."""
    B, m, n = G.shape
    for b in range(B):
        for i in range(m):
            r = rows[i]
            k = kx[i]
            if r < 0:
                for z in range(n):
                    G[b, i, z] = 0.0
                continue
            for z in range(n):
                G[b, i, z] = ikx[i] * H[b, 0, z, r, k] + iky[i] * H[b, 1, z, r, k]


def _terms_3d(H, rows, kx, DG, ikx, iky, k2, N, Ne, mean):
    """``N = [h_w | h_theta]`` and ``h_eta`` of the 3D term: ``h_w = -D G - k^2 H_z``, ``h_theta
    = H_theta``, ``h_eta = i kx H_y - i ky H_x``; in the mean mode ``H_x`` and ``H_y`` (the mean
    flow's forcing; ``mean``: the first mode of these arrays is the mean mode; they may be a
    range of modes).  ``H``, ``rows``, ``kx``: as for :func:`_flux_3d`."""
    B, m, n = DG.shape
    for b in range(B):
        for i in range(m):
            r = rows[i]
            k = kx[i]
            for z in range(n):
                if r < 0:
                    hx = hy = hz = ht = 0j
                else:
                    hx = H[b, 0, z, r, k]
                    hy = H[b, 1, z, r, k]
                    hz = H[b, 2, z, r, k]
                    ht = H[b, 3, z, r, k]
                if mean and i == 0:
                    N[b, 0, z] = hx
                    Ne[b, 0, z] = hy
                else:
                    N[b, i, z] = -DG[b, i, z] - k2[i] * hz
                    Ne[b, i, z] = ikx[i] * hy - iky[i] * hx
                N[b, i, n + z] = ht


def _mass_wt(x, d2w1, k2, n, out):
    """``M x`` of the (w, theta) system (:meth:`~flowenvs.physics.rbc.RBCPlant._mass_wt`) into
    ``out``: ``D^2 w - k^2 w`` in the first ``n`` columns of the modes ``1:`` (``d2w1``: their
    ``D^2 w``), ``x`` itself elsewhere (the mean mode, theta, a dynamic wall's nodes)."""
    B, m, c = x.shape
    for b in range(B):
        for z in range(c):
            out[b, 0, z] = x[b, 0, z]
        for i in range(1, m):
            for z in range(n):
                out[b, i, z] = d2w1[b, i - 1, z] - k2[i] * x[b, i, z]
            for z in range(n, c):
                out[b, i, z] = x[b, i, z]


def rotational_products(P, H, T):
    """:func:`~flowenvs.physics.rbc_operators.rotational_products` compiled (the product a
    :class:`~flowenvs.core.fourier.LevelProducts` call takes; ``T`` is not needed)."""
    products_3d(P, H)


fields_2d = jit(_fields_2d)
products_2d = jit(_products_2d)
terms_2d = jit(_terms_2d)
fields_3d = jit(_fields_3d)
products_3d = jit(_products_3d)
flux_3d = jit(_flux_3d)
terms_3d = jit(_terms_3d)
mass_wt = jit(_mass_wt)
