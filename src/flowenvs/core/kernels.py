"""Compiled kernels for the small per-step products numpy does slowly (optional: numba).

A small plant's step is some 40 numpy calls on arrays of a few thousand numbers, each paying
numpy's per-call cost, and one batched product of per-mode matrices with one right-hand side
each, which numpy runs as a loop of tiny matrix-vector products.  With numba installed (the
``fast`` extra: ``pip install "flowenvs[fast]"``) those run as compiled loops instead; without
it the numpy code runs, with the same results to round-off (the compiled sums may be
reassociated: ``fastmath``).

``FLOWENVS_KERNELS``: ``auto`` (the default: numba when it imports), ``numba`` (an error when
it does not) or ``numpy``.  :func:`use` switches in a running process (the tests compare the
two).  Nothing here knows about fluids.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import numpy as np

from .threads import run_parts, split_range, threads_for

__all__ = ["enabled", "use", "available", "jit", "real_blocks", "combine", "parity_blocks"]

try:  # pragma: no cover - depends on the installation
    import numba as _nb
except Exception:  # pragma: no cover
    _nb = None

_CHOICES = ("auto", "numba", "numpy")


def available() -> bool:
    """Whether numba imports here."""
    return _nb is not None


def _resolve(setting: str) -> bool:
    s = str(setting).strip().lower()
    if s not in _CHOICES:
        raise ValueError(f"FLOWENVS_KERNELS must be one of {', '.join(_CHOICES)}, got {setting!r}")
    if s == "numba" and _nb is None:
        raise ImportError("FLOWENVS_KERNELS=numba but numba does not import: pip install 'flowenvs[fast]'")
    return _nb is not None and s != "numpy"


_ON = _resolve(os.environ.get("FLOWENVS_KERNELS", "auto"))


def enabled() -> bool:
    """Whether the compiled kernels are in use."""
    return _ON


@contextmanager
def use(setting: str):
    """Within the block, ``setting`` (as ``FLOWENVS_KERNELS``) decides; restored after."""
    global _ON
    keep = _ON
    _ON = _resolve(setting)
    try:
        yield
    finally:
        _ON = keep


def jit(fn):
    """``fn`` compiled (numba ``njit``: ``fastmath``, cached on disk, releasing the GIL so that
    :func:`~flowenvs.core.threads.run_parts` can run it on threads), or None without numba.
    Callers keep a numpy path and call the compiled one only when :func:`enabled`."""
    if _nb is None:
        return None
    return _nb.njit(fastmath=True, cache=True, nogil=True)(fn)


def _real_blocks(A, modes, blk, x, out):
    B, m, k = x.shape
    n = A.shape[1]
    xr = np.empty((2, k))
    for b in range(B):
        for q in range(modes.shape[0]):
            i = modes[q]
            g = blk[q]
            for j in range(k):
                v = x[b, i, j]
                xr[0, j] = v.real
                xr[1, j] = v.imag
            for r in range(n):
                s0 = 0.0
                s1 = 0.0
                for j in range(k):
                    a = A[g, r, j]
                    s0 += a * xr[0, j]
                    s1 += a * xr[1, j]
                out[b, i, r] = complex(s0, s1)


_real_blocks_jit = jit(_real_blocks)
_IDENTITY = {}


def real_blocks(A: np.ndarray, x: np.ndarray, modes=None, blocks=None, out: np.ndarray | None = None,
                threads: int = 1) -> np.ndarray:
    """``out[b, modes[q]] = A[blocks[q]] @ x[b, modes[q]]`` for real ``A (r, n, k)`` and complex
    ``x (B, m, k)``; by default every mode with its own block (``A (m, n, k)``).  ``out``
    (``(B, m, n)``, given when several calls fill it) keeps other modes untouched; ``threads``:
    the modes in that many ranges on threads.  Compiled: call only when :func:`enabled`."""
    if modes is None:
        m = x.shape[1]
        modes = blocks = _IDENTITY.get(m)
        if modes is None:
            modes = blocks = _IDENTITY[m] = np.arange(m, dtype=np.int64)
    if out is None:
        out = np.empty(x.shape[:2] + (A.shape[1],), dtype=complex)
    _in_ranges(lambda q0, q1: _real_blocks_jit(A, modes[q0:q1], blocks[q0:q1], x, out), modes.shape[0], threads)
    return out


def _in_ranges(fn, n: int, threads: int) -> None:
    """``fn(i0, i1)`` over ``[0, n)``: one call, or ``threads`` ranges on threads."""
    if threads == 1:
        fn(0, n)
    else:
        run_parts(fn, split_range(n, threads))


def _combine(coefs, terms, con_m, con_r, g, has_g, out, i0, i1):
    B, m, n = out.shape
    for b in range(B):
        for i in range(i0, i1):
            for r in range(n):
                acc = coefs[0] * terms[0][b, i, r]
                for t in range(1, len(terms)):
                    acc += coefs[t] * terms[t][b, i, r]
                out[b, i, r] = acc
        for q in range(con_m.shape[0]):
            if i0 <= con_m[q] < i1:
                out[b, con_m[q], con_r[q]] = 0.0
        if has_g:
            for i in range(i0, i1):
                for r in range(n):
                    out[b, i, r] += g[b, i, r]


_combine_jit = jit(_combine)
_NO_G = np.zeros((1, 1, 1), dtype=complex)


def combine(coefs, terms, con_idx, g=None) -> np.ndarray | None:
    """``sum_t coefs[t] terms[t]`` with the entries ``con_idx`` (the (mode, row) index pair of
    every batch member) zeroed, plus ``g``: a multistep right-hand side in one pass.

    ``terms``: C-contiguous complex ``(B, m, n)`` arrays of one shape (and ``g`` likewise).
    Returns None where that does not hold (the caller's numpy path then runs)."""
    t0 = terms[0]
    shape = t0.shape
    for t in terms if g is None else (*terms, g):
        if t.dtype != np.complex128 or t.shape != shape or not t.flags.c_contiguous:
            return None
    out = np.empty(shape, dtype=complex)
    args = (np.asarray(coefs, dtype=float), tuple(terms), con_idx[0], con_idx[1], _NO_G if g is None else g,
            g is not None, out)
    nt = threads_for(out.size * len(terms), threshold=COMBINE_THREAD_WORK)
    _in_ranges(lambda i0, i1: _combine_jit(*args, i0, i1), shape[1], nt)
    return out


COMBINE_THREAD_WORK = 1_000_000
"""Values read by a :func:`combine` (terms x their size) from which its modes run on threads
(each mode's sums the same whatever the split).  On this 2-core machine (2026-12-24, four
terms, two threads against one): 8 x 544 x 66 (3D 32 x 32 x 33, N = 8; 1.1 million values)
261-268 against 510-536 us; 64 x 32 x 66 (540 000) 196-206 against 176-181 and 1 x 544 x 66
67-141 against 49-62: losses."""


def _parity_blocks(Ge, Go, rep, sign, seg, x, out, i0, i1):
    B, m, n = x.shape
    ns = n // seg
    h = ns // 2
    odd = ns - 2 * h
    ne = h + odd
    # the sums (e) and differences (o) of mirrored nodes of every member, real and imaginary
    # parts as rows: each block row is then read once for the whole batch
    e = np.empty((2 * B, seg * ne))
    o = np.empty((2 * B, seg * h))
    for i in range(i0, i1):
        g = rep[i]
        for b in range(B):
            for f in range(seg):
                for j in range(h):
                    lo = f * ns + j
                    hi = f * ns + ns - 1 - j
                    vl = x[b, i, lo] * sign[i, lo]
                    vh = x[b, i, hi] * sign[i, hi]
                    e[2 * b, f * ne + j] = vl.real + vh.real
                    e[2 * b + 1, f * ne + j] = vl.imag + vh.imag
                    o[2 * b, f * h + j] = vl.real - vh.real
                    o[2 * b + 1, f * h + j] = vl.imag - vh.imag
                if odd:
                    vm = x[b, i, f * ns + h] * sign[i, f * ns + h]
                    e[2 * b, f * ne + h] = vm.real
                    e[2 * b + 1, f * ne + h] = vm.imag
        for f in range(seg):
            for j in range(ne):
                r = f * ne + j
                ro = f * h + j
                for b in range(B):
                    s0 = 0.0
                    s1 = 0.0
                    for c in range(seg * ne):
                        a = Ge[g, r, c]
                        s0 += a * e[2 * b, c]
                        s1 += a * e[2 * b + 1, c]
                    if j < h:
                        t0 = 0.0
                        t1 = 0.0
                        for c in range(seg * h):
                            a = Go[g, ro, c]
                            t0 += a * o[2 * b, c]
                            t1 += a * o[2 * b + 1, c]
                        out[b, i, f * ns + j] = complex(s0 + t0, s1 + t1)
                        out[b, i, f * ns + ns - 1 - j] = complex(s0 - t0, s1 - t1)
                    else:
                        out[b, i, f * ns + h] = complex(s0, s1)


_parity_blocks_jit = jit(_parity_blocks)


def _parity_blocks_complex(Ge, Go, rep, sign, seg, x, out, i0, i1):
    """:func:`_parity_blocks` for complex blocks (the channel's operators carry ``i kx U``).
    The same mirrored-node sums and recombination in complex numbers; kept apart from the real
    kernel, whose real and imaginary rows make it 1.2-1.5 times faster on the convection's real
    blocks (64 x 33: 27 against 34 us at batch 1; the same numbers to 3e-16)."""
    B, m, n = x.shape
    ns = n // seg
    h = ns // 2
    odd = ns - 2 * h
    ne = h + odd
    e = np.empty((B, seg * ne), dtype=np.complex128)
    o = np.empty((B, seg * h), dtype=np.complex128)
    for i in range(i0, i1):
        g = rep[i]
        for b in range(B):
            for f in range(seg):
                for j in range(h):
                    lo = f * ns + j
                    hi = f * ns + ns - 1 - j
                    vl = x[b, i, lo] * sign[i, lo]
                    vh = x[b, i, hi] * sign[i, hi]
                    e[b, f * ne + j] = vl + vh
                    o[b, f * h + j] = vl - vh
                if odd:
                    e[b, f * ne + h] = x[b, i, f * ns + h] * sign[i, f * ns + h]
        for f in range(seg):
            for j in range(ne):
                r = f * ne + j
                ro = f * h + j
                for b in range(B):
                    s = 0j
                    for c in range(seg * ne):
                        s += Ge[g, r, c] * e[b, c]
                    if j < h:
                        t = 0j
                        for c in range(seg * h):
                            t += Go[g, ro, c] * o[b, c]
                        out[b, i, f * ns + j] = s + t
                        out[b, i, f * ns + ns - 1 - j] = s - t
                    else:
                        out[b, i, f * ns + h] = s


_parity_blocks_complex_jit = jit(_parity_blocks_complex)


def parity_blocks(Ge, Go, rep, sign, segments, x, out=None, threads: int = 1) -> np.ndarray:
    """The even/odd solve of :class:`~flowenvs.core.imex.SymmetricSolver` in one pass: the
    rows of ``x (B, m, n)`` scaled by ``sign (m, n)``, each of the ``segments`` fields split
    into the sums and differences of mirrored nodes, the real blocks ``Ge[rep[i]]`` and
    ``Go[rep[i]]`` (their normalisation folded in, as the solver keeps them) applied, and the
    halves recombined (real or complex blocks, both of one kind).  ``threads``: the modes in
    that many ranges on threads (each mode's result is the same whatever the split)."""
    if out is None:
        out = np.empty(x.shape, dtype=complex)
    seg = int(segments)
    fn = _parity_blocks_complex_jit if np.iscomplexobj(Ge) else _parity_blocks_jit
    _in_ranges(lambda i0, i1: fn(Ge, Go, rep, sign, seg, x, out, i0, i1), x.shape[1], threads)
    return out
