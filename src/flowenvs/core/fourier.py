"""Batched Fourier transforms in one or two periodic directions, with 3/2 dealiasing.

Layout conventions (used everywhere in the package):

* physical arrays: ``(..., [ny,] nx, nz)``  -- wall-normal axis last;
* spectral arrays: ``(..., [ny,] nkx, nz)`` with ``nkx = nx // 2`` real-FFT modes
  ``kx = 0 .. nx/2 - 1`` (the Nyquist mode is dropped) and, in 3D, ``ny`` complex
  modes in FFT order with the Nyquist row ``ny // 2`` held at zero.

Coefficients use the "forward" normalisation, ``f(x) = sum_k f_k exp(i k x)``, so they
do not depend on the number of grid points; padding for dealiasing is then just
zero-filling.
"""

from __future__ import annotations

import os

import numpy as np
import scipy.fft

from .threads import run_parts, split_range, threads_for

__all__ = ["FourierGrid"]

_WORKERS_SETTING = os.environ.get("FLOWENVS_FFT_WORKERS", "auto")
_BIG = 200_000  # elements above which a threaded transform pays off


def _workers(a: np.ndarray) -> int:
    """FFT threads: ``FLOWENVS_FFT_WORKERS`` (an integer) or ``auto`` (the default):
    up to 2 threads for large batched arrays, one for small ones (where threads cost
    more than they save)."""
    if _WORKERS_SETTING != "auto":
        return int(_WORKERS_SETTING)
    if a.size < _BIG:
        return 1
    return min(2, os.cpu_count() or 1)


def c2c_into(a: np.ndarray, axis: int, forward: bool, out: np.ndarray) -> np.ndarray:
    """Complex FFT of ``a`` along ``axis`` into ``out`` ("forward" normalisation: the forward
    transform divides by the length, the inverse does not); ``out`` may be a strided view
    (numpy >= 2 transforms into a given output)."""
    fn = np.fft.fft if forward else np.fft.ifft
    return fn(a, axis=axis, norm="forward", out=out)


def c2r_into(a: np.ndarray, n: int, axis: int, out: np.ndarray) -> np.ndarray:
    """Inverse real FFT (length ``n``, no scaling) of the half spectrum ``a`` into real ``out``."""
    return np.fft.irfft(a, n=n, axis=axis, norm="forward", out=out)


def r2c_into(f: np.ndarray, axis: int, out: np.ndarray) -> np.ndarray:
    """Forward real FFT (divided by the length) of real ``f`` into complex ``out``."""
    return np.fft.rfft(f, axis=axis, norm="forward", out=out)


def _padded_size(n: int, factor: float) -> int:
    m = int(np.ceil(n * factor))
    m += m % 2
    return max(m, n)


class FourierGrid:
    """Periodic grid in x (and y) with real/complex FFTs along the horizontal axes.

    Parameters
    ----------
    n : tuple of int
        ``(nx,)`` or ``(ny, nx)``: grid points per direction, each even and >= 4.
    lengths : tuple of float
        Periods ``(Lx,)`` or ``(Ly, Lx)``.
    dealias : float
        Padding factor for products (3/2 rule by default; 1 disables padding).
    """

    def __init__(self, n, lengths, dealias: float = 1.5):
        n = tuple(int(v) for v in np.atleast_1d(n))
        lengths = tuple(float(v) for v in np.atleast_1d(lengths))
        if len(n) not in (1, 2) or len(lengths) != len(n):
            raise ValueError(f"FourierGrid needs 1 or 2 directions with a length each, got n={n}, lengths={lengths}")
        for v in n:
            if v < 4 or v % 2:
                raise ValueError(f"Fourier grid sizes must be even and >= 4, got {n}")
        if any(L <= 0 for L in lengths):
            raise ValueError(f"periods must be positive, got {lengths}")
        if dealias < 1:
            raise ValueError(f"dealias factor must be >= 1, got {dealias}")
        self.ndim = len(n)
        self.n = n
        self.lengths = lengths
        self.dealias = float(dealias)
        self.npad = tuple(_padded_size(v, dealias) for v in n)
        nx = n[-1]
        self.nkx = nx // 2
        self.kx = 2 * np.pi / lengths[-1] * np.arange(self.nkx)
        if self.ndim == 2:
            ny = n[0]
            iy = np.fft.fftfreq(ny, 1.0 / ny)
            iy[ny // 2] = ny // 2  # Nyquist row: kept at zero, but given k != 0
            self.ky = 2 * np.pi / lengths[0] * iy
            self.mode_shape = (ny, self.nkx)
            KY, KX = np.meshgrid(self.ky, self.kx, indexing="ij")
            self.KX, self.KY = KX, KY
            mask = np.ones(self.mode_shape, dtype=bool)
            mask[ny // 2, :] = False
            self.active = mask
        else:
            self.ky = np.zeros(1)
            self.mode_shape = (self.nkx,)
            self.KX = self.kx.copy()
            self.KY = np.zeros_like(self.KX)
            self.active = np.ones(self.mode_shape, dtype=bool)
        self.K2 = self.KX**2 + self.KY**2
        # weight of each stored mode in a horizontal mean of |f|^2 (Parseval)
        self.parseval = np.where(self.KX > 0, 2.0, 1.0) * self.active

    # ---------------------------------------------------------------- helpers
    @property
    def axes(self) -> tuple[int, ...]:
        """Axes of the horizontal directions for arrays with the z axis last."""
        return (-2,) if self.ndim == 1 else (-3, -2)

    @property
    def x(self) -> np.ndarray:
        return np.arange(self.n[-1]) * self.lengths[-1] / self.n[-1]

    @property
    def y(self) -> np.ndarray:
        if self.ndim == 1:
            raise AttributeError("a 1D Fourier grid has no y")
        return np.arange(self.n[0]) * self.lengths[0] / self.n[0]

    @staticmethod
    def _resize_y(a: np.ndarray, m_out: int, axis: int = -3) -> np.ndarray:
        """Zero-pad or truncate the complex y-spectrum (along ``axis``) to ``m_out``
        modes, keeping FFT order; the output Nyquist row is zero."""
        a = np.moveaxis(a, axis, 0)
        m_in = a.shape[0]
        h = min(m_in, m_out) // 2
        out = np.zeros((m_out,) + a.shape[1:], dtype=a.dtype)
        out[:h] = a[:h]
        if h > 1:
            out[m_out - h + 1 :] = a[m_in - h + 1 :]
        return np.moveaxis(out, 0, axis)

    # ------------------------------------------------------------- transforms
    def padded_work(self, lead: tuple, nz: int) -> np.ndarray:
        """A zeroed complex buffer ``(*lead, nz, npad//2 + 1)`` for :meth:`to_physical_into`.

        A 1-direction grid only.  The caller writes spectral values (``zfirst`` layout:
        ``nz`` before the modes) into ``work[..., :nkx]``; the slots beyond stay zero
        (they are the 3/2 padding), so the buffer can be refilled step after step.
        """
        if self.ndim != 1:
            raise ValueError("padded_work is for one periodic direction")
        return np.zeros(tuple(lead) + (nz, self.npad[-1] // 2 + 1), dtype=complex)

    def to_physical_into(self, work: np.ndarray, out: np.ndarray) -> np.ndarray:
        """The padded ``zfirst`` transform of a 1-direction grid between caller-owned buffers.

        ``work``: from :meth:`padded_work`, spectral values in ``work[..., :nkx]`` and
        zeros beyond; ``out``: real ``(..., nz, npad)``.  Reusing the buffers step after
        step avoids fresh multi-megabyte allocations (whose page faults cost as much as
        the transform in a batched step) and the zero-padding copy.  Returns ``out``.
        """
        if self.ndim != 1:
            raise ValueError("to_physical_into is for one periodic direction")
        return np.fft.irfft(work, n=self.npad[-1], axis=-1, norm="forward", out=out)

    def to_spectral_into(self, f: np.ndarray, work: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`to_physical_into`: ``f`` real ``(..., nz, npad)``, ``work``
        complex ``(..., nz, npad//2 + 1)``; returns the view ``work[..., :nkx]`` (the
        spectral values in the ``zfirst`` layout)."""
        if self.ndim != 1:
            raise ValueError("to_spectral_into is for one periodic direction")
        np.fft.rfft(f, axis=-1, norm="forward", out=work)
        return work[..., : self.nkx]

    # 2-direction transforms of a few wall-normal levels at a time (``zfirst`` layout), so
    # that a whole nonlinear product (transforms, pointwise products, transforms back)
    # runs in cache; the 3D channel's hot path
    def pad_rows(self) -> tuple[slice, slice, slice, slice]:
        """Where the stored first-direction modes sit in a padded spectrum:
        ``(src_low, dst_low, src_high, dst_high)`` slices (the Nyquist row is dropped)."""
        if self.ndim != 2:
            raise ValueError("pad_rows is for two periodic directions")
        ny, npy = self.n[0], self.npad[0]
        h = ny // 2
        return slice(0, h), slice(0, h), slice(ny - h + 1, ny), slice(npy - h + 1, npy)

    def level_buffers(self, lead: tuple, levels: int) -> dict:
        """Zeroed buffers for :meth:`levels_to_physical` / :meth:`levels_to_spectral` on
        ``(*lead, levels, npad_y, ...)`` arrays: ``"half"`` complex ``(..., npad_x//2 + 1)``
        (its columns beyond ``nkx`` stay zero: the x padding) and ``"phys"`` real ``(..., npad_x)``."""
        if self.ndim != 2:
            raise ValueError("level_buffers is for two periodic directions")
        npy, npx = self.npad
        shape = tuple(lead) + (levels, npy)
        return {"half": np.zeros(shape + (npx // 2 + 1,), dtype=complex), "phys": np.zeros(shape + (npx,))}

    def levels_to_physical(self, spec: np.ndarray, buf: dict) -> np.ndarray:
        """Padded physical values of ``spec`` ``(..., L, npad_y, nkx)`` (zeros in the padding
        rows, see :meth:`pad_rows`; left unchanged) into ``buf["phys"][..., :L, :, :]`` (returned)."""
        L = spec.shape[-3]
        half = buf["half"][..., :L, :, :]
        c2c_into(spec, -2, False, half[..., : self.nkx])
        return c2r_into(half, self.npad[-1], -1, buf["phys"][..., :L, :, :])

    def levels_to_spectral(self, f: np.ndarray, buf: dict, out: np.ndarray) -> np.ndarray:
        """Padded spectrum ``out`` ``(..., L, npad_y, nkx)`` of padded physical ``f``
        ``(..., L, npad_y, npad_x)`` (``buf`` from :meth:`level_buffers` with the leading shape of
        ``f``; its ``"half"`` is overwritten: keep separate buffers for the two directions).
        The caller keeps the rows :meth:`pad_rows` names."""
        L = f.shape[-3]
        half = buf["half"][..., :L, :, :]
        r2c_into(f, -1, half)
        return c2c_into(half[..., : self.nkx], -2, True, out)

    def level_products(self, lead: tuple, n_in: int, n_out: int, nz: int, levels: int | None = None,
                       threads: int | None = None) -> "LevelProducts":
        """Kept buffers and transforms for :class:`LevelProducts` (two periodic directions)."""
        return LevelProducts(self, lead, n_in, n_out, nz, levels, threads)

    def to_physical(self, a: np.ndarray, padded: bool = True, size=None, zfirst: bool = False) -> np.ndarray:
        """Spectral ``(..., *mode_shape, nz)`` to physical ``(..., *grid, nz)``.

        ``padded`` selects the dealiasing grid; ``size`` (a tuple like ``n``) evaluates
        the same series on any other even grid (modes beyond its Nyquist are dropped).
        ``zfirst=True`` returns the physical array as ``(..., nz, *grid)`` instead: the
        transforms then run along contiguous axes (about twice as fast for batches).
        """
        if size is None:
            size = self.npad if padded else self.n
        size = tuple(int(v) for v in np.atleast_1d(size))
        nkx_out = size[-1] // 2
        if nkx_out < self.nkx:
            a = a[..., :nkx_out, :]
        wk = _workers(a)
        if zfirst:
            at = np.ascontiguousarray(np.moveaxis(a, -1, -1 - self.ndim))
            if self.ndim == 1:
                return scipy.fft.irfft(at, n=size[-1], axis=-1, norm="forward", workers=wk)
            if size[0] != self.n[0]:
                at = self._resize_y(at, size[0], axis=-2)
            b = scipy.fft.ifft(at, axis=-2, norm="forward", workers=wk)
            return scipy.fft.irfft(b, n=size[-1], axis=-1, norm="forward", workers=wk)
        if self.ndim == 1:
            return scipy.fft.irfft(a, n=size[-1], axis=-2, norm="forward", workers=wk)
        if size[0] != self.n[0]:
            a = self._resize_y(a, size[0])
        b = scipy.fft.ifft(a, axis=-3, norm="forward", workers=wk)
        return scipy.fft.irfft(b, n=size[-1], axis=-2, norm="forward", workers=wk)

    def to_spectral(self, f: np.ndarray, padded: bool = True, zfirst: bool = False) -> np.ndarray:
        """Physical ``(..., *grid, nz)`` (padded grid if ``padded``) to spectral
        ``(..., *mode_shape, nz)``; ``zfirst=True`` takes ``(..., nz, *grid)``."""
        wk = _workers(f)
        if zfirst:
            c = scipy.fft.rfft(f, axis=-1, norm="forward", workers=wk)[..., : self.nkx]
            if self.ndim == 2:
                c = scipy.fft.fft(c, axis=-2, norm="forward", workers=wk)
                c = self._resize_y(c, self.n[0], axis=-2)
            return np.ascontiguousarray(np.moveaxis(c, -1 - self.ndim, -1))
        if self.ndim == 1:
            c = scipy.fft.rfft(f, axis=-2, norm="forward", workers=wk)
            return c[..., : self.nkx, :]
        c = scipy.fft.rfft(f, axis=-2, norm="forward", workers=wk)[..., : self.nkx, :]
        c = scipy.fft.fft(c, axis=-3, norm="forward", workers=wk)
        npy = f.shape[-3]
        ny = self.n[0]
        if npy == ny:
            c[..., ny // 2, :, :] = 0.0
            return c
        return self._resize_y(c, ny)

    def derivative_factors(self):
        """``(i kx, i ky)`` broadcastable against spectral arrays (z axis last)."""
        return 1j * self.KX[..., None], 1j * self.KY[..., None]

    def mean_square(self, a: np.ndarray) -> np.ndarray:
        """Horizontal mean of ``|f|^2`` per height, from spectral ``a``: ``(..., nz)``."""
        axes = tuple(range(-1 - self.ndim, -1))
        return np.sum(self.parseval[..., None] * np.abs(a) ** 2, axis=axes)

    def from_values(self, f: np.ndarray) -> np.ndarray:
        """Spectral coefficients ``(..., *mode_shape)`` of equispaced samples ``(..., [my,] mx)``.

        The samples may be on any even grid (e.g. actuator points); the trigonometric
        interpolant is kept up to the smaller of the two Nyquist limits, so the result
        is the smooth band-limited interpolant of the samples.
        """
        f = np.asarray(f, dtype=float)
        mx = f.shape[-1]
        k = min(mx // 2, self.nkx)
        c = scipy.fft.rfft(f, axis=-1, norm="forward")[..., :k]
        out = np.zeros(f.shape[: f.ndim - self.ndim] + self.mode_shape, dtype=complex)
        if self.ndim == 1:
            out[..., :k] = c
            return out
        my = f.shape[-2]
        c = scipy.fft.fft(c, axis=-2, norm="forward")
        ny = self.n[0]
        h = min(my, ny) // 2
        out[..., :h, :k] = c[..., :h, :]
        if h > 1:
            out[..., ny - h + 1 :, :k] = c[..., my - h + 1 :, :]
        return out

    def values(self, a: np.ndarray, size=None) -> np.ndarray:
        """Physical values of spectral ``(..., *mode_shape)`` (no z axis) on ``size``."""
        return self.to_physical(a[..., None], padded=False, size=size)[..., 0]

    def mirror_modes(self) -> np.ndarray | None:
        """For a 2-direction grid, the flat mode index ``rep[i]`` of the mode that has the
        same ``kx`` and the opposite first wavenumber (``-ky``), taking the one with
        ``ky >= 0`` (the Nyquist row is its own): operators that depend on ``ky`` only through
        ``ky^2`` are the same for ``i`` and ``rep[i]``.  ``None`` for one direction."""
        if self.ndim == 1:
            return None
        ny, nkx = self.mode_shape
        jy = np.arange(ny)
        jrep = np.where(jy <= ny // 2, jy, ny - jy)
        return (jrep[:, None] * nkx + np.arange(nkx)[None, :]).reshape(-1)

    def resized(self, a: np.ndarray, other: "FourierGrid") -> np.ndarray:
        """Spectral ``(..., *mode_shape, nz)`` of this grid as the same series on the modes of
        ``other`` (same directions and box): zero-padded or truncated, FFT order kept; a y row
        without a partner on the target (its Nyquist row) is left zero."""
        if other.ndim != self.ndim:
            raise ValueError(f"resized: a {self.ndim}-direction grid to a {other.ndim}-direction one")
        b = self._resize_y(a, other.mode_shape[0], axis=-3) if self.ndim == 2 else a
        out = np.zeros(a.shape[: a.ndim - self.ndim - 1] + other.mode_shape + a.shape[-1:], dtype=a.dtype)
        k = min(self.nkx, other.nkx)
        out[..., :k, :] = b[..., :k, :]
        return out


def _level_array(lead: tuple, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """A zeroed complex ``(*lead, rows, cols)`` array whose levels (the last axis of ``lead``)
    lie one cache line (4 values) further apart than ``rows x cols``, and the flat array it views.
    Levels ``rows x cols x 16`` bytes apart (a multiple of 4096 on the convection's grids) would all
    fall into the same set of the level-1 cache, so that a loop across the levels of one mode
    evicts what it just wrote."""
    size = rows * cols
    base = np.zeros(tuple(lead[:-1]) + (lead[-1], size + 4), dtype=complex)
    return base[..., :size].reshape(tuple(lead) + (rows, cols)), base.reshape(-1)


class LevelProducts:
    """Dealiased pointwise products of spectral fields on a 2-direction grid, computed a few
    wall-normal levels at a time between kept buffers (:meth:`FourierGrid.levels_to_physical`),
    so that the padded physical fields of a level block stay in cache and no step allocates them.

    Called as ``lp(S, product)``: ``S`` ``(*lead, n_in, modes, nz)`` spectral fields (flat
    modes, wall-normal axis last); ``product(P, H, T)`` writes the ``n_out`` physical products
    ``H`` ``(*lead, n_out, L, npad_y, npad_x)`` of the padded physical fields ``P``
    ``(*lead, n_in, L, npad_y, npad_x)`` of ``L`` levels (``T``: a real work array
    ``(*lead, L, npad_y, npad_x)``).  Returns the spectra of the products,
    ``(*lead, n_out, modes, nz)``, in a kept buffer (overwritten by the next call).  The
    transforms are those of ``to_physical`` / ``to_spectral`` with ``zfirst=True`` (pocketfft
    gives the same values whatever the layout), so the results are the same bit for bit.
    ``threads``: the level blocks on that many threads (None: :data:`THREAD_WORK` decides).

    :meth:`in_place` skips the two transposes: the caller writes the spectra levels first into
    :attr:`spec` and reads the products from :attr:`hout` (flat mode ``i`` at padded row
    ``mode_rows_in[i]`` / ``mode_rows_out[i]`` and column ``mode_kx[i]``; -1: not in the
    padded spectrum, the Nyquist row).
    """

    BLOCK_BYTES = 3 << 18
    """The padded physical fields of one level block, about (``levels=None`` picks the count)."""
    THREAD_WORK = 300_000
    """Padded physical values of the inputs (all levels) from which the blocks run on threads
    (:func:`~flowenvs.core.threads.threads_for`): on this 2-core machine (2026-12-24, with the
    compiled products, wall clock) two threads took the single 32 x 32 x 33 convection step
    (684 000 values) from 7.5-7.7 to 5.8-6.0 ms (paired medians 0.79-0.81), 48 x 48 x 49 0.79;
    16 x 16 x 25 (130 000) measured 0.8 in one run and 1.11-1.12 in two paired ones: left on one."""

    def __init__(self, grid: FourierGrid, lead: tuple, n_in: int, n_out: int, nz: int, levels: int | None = None,
                 threads: int | None = None):
        if grid.ndim != 2:
            raise ValueError("LevelProducts is for two periodic directions")
        lead = tuple(lead)
        (ny, nkx), (npy, npx) = grid.mode_shape, grid.npad
        if levels is None:
            levels = round(self.BLOCK_BYTES / (8 * n_in * int(np.prod(lead)) * npy * npx))
        levels = max(1, min(int(levels), nz))
        self.grid, self.nz = grid, nz
        s_lo, d_lo, s_hi, d_hi = grid.pad_rows()
        # rows into the padded spectrum (without padding the Nyquist row takes part, as in
        # to_physical) and rows back (the Nyquist row stays zero, as to_spectral leaves it)
        self.rows_in = [(slice(0, ny), slice(0, ny))] if npy == ny else [(s_lo, d_lo), (s_hi, d_hi)]
        self.rows_out = [(s_lo, d_lo), (s_hi, d_hi)]
        self.spec, self.spec_flat = _level_array(lead + (n_in, nz), npy, nkx)
        self.hout, _ = _level_array(lead + (n_out, nz), npy, nkx)
        self._out_shape = lead + (n_out, ny, nkx, nz)
        self.out = None  # the modes-first products of __call__ (made at its first call; in_place needs none)
        self.n_modes = ny * nkx
        rows_in, rows_out = np.full(ny, -1, dtype=np.int64), np.full(ny, -1, dtype=np.int64)
        for rows, pairs in ((rows_in, self.rows_in), (rows_out, self.rows_out)):
            for src, dst in pairs:
                rows[src] = np.arange(npy)[dst]
        self.mode_rows_in = np.repeat(rows_in, nkx)
        self.mode_rows_out = np.repeat(rows_out, nkx)
        self.mode_kx = np.tile(np.arange(nkx, dtype=np.int64), ny)
        # the levels in one contiguous run per thread, as even as they go, each run in blocks of
        # at most ``levels`` (as even as they go), each thread with its own work buffers (the
        # levels are independent: the same results whatever the split)
        nt = threads if threads is not None else \
            threads_for(int(np.prod(lead)) * n_in * nz * npy * npx, threshold=self.THREAD_WORK)
        self.shares = []
        for a, b in split_range(nz, nt):
            blocks = [(a + c, a + d) for c, d in split_range(b - a, -(-(b - a) // levels))]
            L = max(d - c for c, d in blocks)
            self.shares.append((blocks, dict(
                H=np.empty(lead + (n_out, L, npy, npx)), T=np.empty(lead + (L, npy, npx)),
                bin=grid.level_buffers(lead + (n_in,), L), bout=grid.level_buffers(lead + (n_out,), L))))

    def _blocks(self, S5, blocks, buf, product):
        g = self.grid
        if S5 is not None:
            a = S5.ndim - 3
            perm, back = tuple(range(a)) + (a + 2, a, a + 1), tuple(range(a)) + (a + 1, a + 2, a)
        for l0, l1 in blocks:
            spec, hout = self.spec[..., l0:l1, :, :], self.hout[..., l0:l1, :, :]
            if S5 is not None:
                for src, dst in self.rows_in:  # (..., rows, nkx, levels) -> (..., levels, rows, nkx)
                    spec[..., dst, :] = S5[..., src, :, l0:l1].transpose(perm)
            P = g.levels_to_physical(spec, buf["bin"])
            H = buf["H"][..., : l1 - l0, :, :]
            product(P, H, buf["T"][..., : l1 - l0, :, :])
            g.levels_to_spectral(H, buf["bout"], hout)
            if S5 is not None:
                for src, dst in self.rows_out:  # (..., levels, rows, nkx) -> (..., rows, nkx, levels)
                    self.out[..., src, :, l0:l1] = hout[..., dst, :].transpose(back)

    def __call__(self, S: np.ndarray, product) -> np.ndarray:
        g, nz = self.grid, self.nz
        ny, nkx = g.mode_shape
        S5 = S.reshape(S.shape[:-2] + (ny, nkx, nz))
        if self.out is None:
            self.out = np.zeros(self._out_shape, dtype=complex)
        # each block's levels transposed in and back on the thread that transforms them
        run_parts(self._blocks, [(S5, blocks, buf, product) for blocks, buf in self.shares])
        return self.out.reshape(self.out.shape[:-3] + (self.n_modes, nz))

    def in_place(self, product) -> np.ndarray:
        """``product`` on the spectra the caller wrote into :attr:`spec` ``(*lead, n_in, nz,
        npad_y, nkx)`` (levels first; mode ``i`` at row ``mode_rows_in[i]``, column
        ``mode_kx[i]``; the other rows are the padding and stay zero): their products'
        spectra in :attr:`hout` ``(*lead, n_out, nz, npad_y, nkx)`` (returned; mode ``i`` at row
        ``mode_rows_out[i]``, none where it is -1), the values of :meth:`__call__` without its
        transposes in and out."""
        run_parts(self._blocks, [(None, blocks, buf, product) for blocks, buf in self.shares])
        return self.hout
