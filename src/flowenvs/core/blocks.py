"""Per-mode block products, the form the implicit solves of :mod:`flowenvs.core.imex` take:
``A (m, n, k)`` applied to ``x (B, m, k)`` for every mode at once (:func:`apply_blocks`), and
:class:`GroupedBlocks` for stacks in which many modes share one block."""

from __future__ import annotations

import numpy as np

from . import kernels
from .threads import threads_for

__all__ = ["apply_blocks", "split_complex", "GroupedBlocks"]


def split_complex(A: np.ndarray):
    """``A`` as the pair of contiguous real arrays ``(Re A, Im A)`` (``Im A`` is None for
    real ``A``): the form :func:`apply_blocks` multiplies fastest."""
    if np.iscomplexobj(A):
        return (np.ascontiguousarray(A.real), np.ascontiguousarray(A.imag))
    return (A, None)


def apply_blocks(A, x: np.ndarray) -> np.ndarray:
    """Batched per-mode product: ``A (m, n, k)`` applied to ``x (B, m, k)`` -> ``(B, m, n)``.

    ``A`` may be an array or a pair from :func:`split_complex`.  Complex ``x`` is
    multiplied as real products on its interleaved real and imaginary parts,
    ``A x = Re A [x] + i Im A [x]`` (a real ``A`` costs half the flops of a complex
    product; a complex one avoids numpy's slow complex batched matmul).
    """
    if callable(A):  # a structured solver (SymmetricSolver, GroupedBlocks)
        return A(x)
    Ar, Ai = A if isinstance(A, tuple) else split_complex(A)
    if Ai is None and x.shape[0] <= KERNEL_MAX_BATCH and kernels.enabled() and np.iscomplexobj(x):
        return kernels.real_blocks(Ar, x, threads=_kernel_threads(Ar, x))
    xf, B = _modes_first(x)
    y = np.matmul(Ar, xf)
    if np.iscomplexobj(x):
        y = y.view(np.complex128)
        if Ai is not None:
            y = y + 1j * np.matmul(Ai, xf).view(np.complex128)
    elif Ai is not None:
        y = y + 1j * np.matmul(Ai, xf)
    return _batch_first(y, B)


KERNEL_MAX_BATCH = 2
"""Up to this batch a real stack multiplies a complex ``x`` in the compiled kernel
(:func:`flowenvs.core.kernels.real_blocks`, when enabled); above it numpy's batched product
(BLAS on ``2 B`` columns) is as fast."""


def _kernel_threads(A, x) -> int:
    """Threads for a compiled product of ``x (B, m, k)`` by ``(m, n, k)`` blocks (as the
    even/odd solve's: from 2e6 multiply-adds)."""
    return threads_for(x.shape[0] * x.shape[1] * x.shape[2] * A.shape[1], threshold=2_000_000)


def _modes_first(x: np.ndarray):
    """``x (B, m, k)`` as the contiguous ``(m, k, B)`` (complex: viewed as ``(m, k, 2B)`` reals)
    that :func:`apply_blocks` multiplies, and ``B``."""
    B = x.shape[0]
    if B == 1 and x.flags.c_contiguous:
        xt = x.reshape(x.shape[1:] + (1,))
    else:
        xt = np.ascontiguousarray(x.transpose(1, 2, 0))
    return (xt.view(np.float64) if np.iscomplexobj(x) else xt), B


def _batch_first(y: np.ndarray, B: int) -> np.ndarray:
    """Inverse of :func:`_modes_first` for a product ``y (m, n, B)``."""
    return np.ascontiguousarray(y.transpose(2, 0, 1)) if B > 1 else y.reshape((1,) + y.shape[:2])


class GroupedBlocks:
    """Per-mode blocks of which many are bitwise identical (modes with the same operator, for
    example the same ``|k|`` of a convection plant): each distinct block is kept once and
    applied to all its modes in one broadcast matrix product per group size.  Every mode gets
    exactly the product :func:`apply_blocks` forms (its own matrix, the same matrix shapes), so
    the results are the same bit for bit, with a fraction of the memory traffic.

    ``GroupedBlocks.of(pair)`` returns the grouped form of a :func:`split_complex` pair, or the
    pair itself when no two blocks are equal or the stack is small (:attr:`MIN_BYTES`).
    """

    def __init__(self, Ar: np.ndarray, Ai: np.ndarray | None = None):
        m = Ar.shape[0]
        first, members = {}, {}
        for i in range(m):
            key = Ar[i].tobytes() + (b"" if Ai is None else Ai[i].tobytes())
            members.setdefault(first.setdefault(key, i), []).append(i)
        by_size = {}
        for mm in members.values():
            by_size.setdefault(len(mm), []).append(mm)
        self.shape = Ar.shape
        self.n_distinct = len(members)
        self.complex = Ai is not None
        self.groups = []
        for size in sorted(by_size):
            idx = np.array(by_size[size])  # (r, size): the modes of each distinct block
            blocks = [np.ascontiguousarray(P[idx[:, 0]][:, None]) for P in ((Ar,) if Ai is None else (Ar, Ai))]
            self.groups.append((idx, blocks))

    def _kernel_groups(self):
        """Per group: its modes, the index of each one's block and the distinct blocks
        ``(r, n, k)`` (views of the kept ones), for :func:`~flowenvs.core.kernels.real_blocks`."""
        if getattr(self, "_kg", None) is None:
            self._kg = []
            for idx, blocks in self.groups:
                r, size = idx.shape
                self._kg.append((np.ascontiguousarray(idx.reshape(-1), dtype=np.int64),
                                 np.repeat(np.arange(r, dtype=np.int64), size),
                                 tuple(P.reshape((r,) + P.shape[2:]) for P in blocks)))
        return self._kg

    MIN_BYTES = 8 << 20
    """Below this size of the dense stack the plain product is as fast (it stays in cache)."""

    @classmethod
    def of(cls, pair):
        if pair[0].shape[0] < 2 or sum(P.nbytes for P in pair if P is not None) < cls.MIN_BYTES:
            return pair
        g = cls(*pair)
        return g if g.n_distinct < g.shape[0] else pair

    def __call__(self, x: np.ndarray) -> np.ndarray:
        m, n, _ = self.shape
        if not self.complex and x.shape[0] <= KERNEL_MAX_BATCH and kernels.enabled() and np.iscomplexobj(x):
            out = np.empty(x.shape[:2] + (n,), dtype=complex)
            nt = _kernel_threads(self, x)
            for modes, blocks, (Ar,) in self._kernel_groups():
                kernels.real_blocks(Ar, x, modes, blocks, out, threads=nt)
            return out
        xf, B = _modes_first(x)
        cplx_x = np.iscomplexobj(x)
        if not self.complex:
            y = np.empty((m, n, xf.shape[-1]))
            for idx, (Ar,) in self.groups:
                y[idx] = np.matmul(Ar, xf[idx])
            return _batch_first(y.view(np.complex128) if cplx_x else y, B)
        y = np.empty((m, n, B), dtype=complex)
        for idx, (Ar, Ai) in self.groups:
            xs = xf[idx]
            if cplx_x:
                y[idx] = np.matmul(Ar, xs).view(np.complex128) + 1j * np.matmul(Ai, xs).view(np.complex128)
            else:
                y[idx] = np.matmul(Ar, xs) + 1j * np.matmul(Ai, xs)
        return _batch_first(y, B)
