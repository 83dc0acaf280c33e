"""Compiled forms of the 2D convection term's element-wise stages (numba, when
:func:`flowenvs.core.kernels.enabled`; :meth:`RBCPlant._explicit_2d_chunk` keeps the numpy
form, which gives the same numbers to round-off).

Arrays are in the plant's ``zfirst`` layout ``(B, nz, modes)``; mode 0 is ``kx = 0`` (the mean
flow ``U`` and ``Theta``).  Each kernel replaces a run of numpy calls on small arrays whose
per-call cost dominates a small plant's step.
"""

from __future__ import annotations

from ..core.kernels import jit

__all__ = ["fields_2d", "products_2d", "terms_2d"]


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


fields_2d = jit(_fields_2d)
products_2d = jit(_products_2d)
terms_2d = jit(_terms_2d)
