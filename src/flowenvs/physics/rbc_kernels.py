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


def _fields_3d(w, th, Y, Dw, D2w, Deta, ikx, iky, inv_k2, S, mean):
    """The first 8 of the 9 spectral fields of :func:`~flowenvs.physics.rbc_operators.spectral_fields_3d`
    into ``S (B, 9, modes, nz)`` (u, v, w, omega, i kx theta, i ky theta; the ninth, D theta, is
    the caller's product), from ``w``, ``theta``, ``eta = Y`` and ``Dw``, ``D^2 w``, ``D eta``
    (``mean``: the first mode of these arrays is the mean mode; they may be a range of modes)."""
    B, m, n = Y.shape
    for b in range(B):
        if mean:
            for z in range(n):  # the mean mode: U, V, 0, -dV/dz, dU/dz, 0
                S[b, 0, 0, z] = w[b, 0, z]
                S[b, 1, 0, z] = Y[b, 0, z]
                S[b, 2, 0, z] = 0.0
                S[b, 3, 0, z] = -Deta[b, 0, z]
                S[b, 4, 0, z] = Dw[b, 0, z]
                S[b, 5, 0, z] = 0.0
                S[b, 6, 0, z] = ikx[0] * th[b, 0, z]
                S[b, 7, 0, z] = iky[0] * th[b, 0, z]
        for i in range(1 if mean else 0, m):
            kx = ikx[i]
            ky = iky[i]
            c = inv_k2[i]
            for z in range(n):
                wv = w[b, i, z]
                e = Y[b, i, z]
                dw = Dw[b, i, z]
                d2w = D2w[b, i, z]
                de = Deta[b, i, z]
                t = th[b, i, z]
                du = c * (kx * d2w + ky * de)
                dv = c * (ky * d2w - kx * de)
                S[b, 0, i, z] = c * (kx * dw + ky * e)
                S[b, 1, i, z] = c * (ky * dw - kx * e)
                S[b, 2, i, z] = wv
                S[b, 3, i, z] = ky * wv - dv
                S[b, 4, i, z] = du - kx * wv
                S[b, 5, i, z] = e
                S[b, 6, i, z] = kx * t
                S[b, 7, i, z] = ky * t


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


def _flux_3d(Hh, ikx, iky, G):
    """``G = i kx H_x + i ky H_y`` (``Hh (B, 4, modes, nz)``), whose ``D`` the caller forms."""
    B, _, m, n = Hh.shape
    for b in range(B):
        for i in range(m):
            for z in range(n):
                G[b, i, z] = ikx[i] * Hh[b, 0, i, z] + iky[i] * Hh[b, 1, i, z]


def _terms_3d(Hh, DG, ikx, iky, k2, N, Ne, mean):
    """``N = [h_w | h_theta]`` and ``h_eta`` of the 3D term: ``h_w = -D G - k^2 H_z``, ``h_theta
    = H_theta``, ``h_eta = i kx H_y - i ky H_x``; in the mean mode ``H_x`` and ``H_y`` (the mean
    flow's forcing; ``mean``: the first mode of these arrays is the mean mode; they may be a
    range of modes)."""
    B, _, m, n = Hh.shape
    for b in range(B):
        for i in range(m):
            for z in range(n):
                if mean and i == 0:
                    N[b, 0, z] = Hh[b, 0, 0, z]
                    Ne[b, 0, z] = Hh[b, 1, 0, z]
                else:
                    N[b, i, z] = -DG[b, i, z] - k2[i] * Hh[b, 2, i, z]
                    Ne[b, i, z] = ikx[i] * Hh[b, 1, i, z] - iky[i] * Hh[b, 0, i, z]
                N[b, i, n + z] = Hh[b, 3, i, z]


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
