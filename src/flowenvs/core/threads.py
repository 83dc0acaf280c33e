"""Threads for the independent parts of one step (blocks of wall-normal levels, groups of
modes): numpy's element-wise operations, its FFTs and BLAS release the GIL, so on a
multi-core machine a few threads of one process share the work of one large step.

The split changes no result: every part does exactly the operations it would do on one
thread, on its own slice (the results are the same bit for bit; tests/test_threads.py; matrix
products are split at block edges of the BLAS kernels, :data:`COLUMN_ALIGN`).

``FLOWENVS_THREADS``: an integer, or ``auto`` (the default): up to 2 threads (the cores
this process may use, at most 2) for steps large enough that the threads pay off, one
otherwise.  Under ``auto`` a process started by :mod:`multiprocessing` (the workers of SB3's
``SubprocVecEnv``, of gymnasium's async vector env, of a pool) takes one thread: its siblings
share the cores already (:func:`limit_auto` or an explicit count overrides this).
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numpy as np

__all__ = ["threads_for", "limit_auto", "use", "run_parts", "split_range", "aligned_shares", "matmul_columns"]

_SETTING = os.environ.get("FLOWENVS_THREADS", "auto")
_AUTO_MAX: int | None = None  # None: 2, or 1 in a multiprocessing child (_auto_max)
_pool: ThreadPoolExecutor | None = None
_pool_size = 0


def _forget_pool() -> None:
    """In a forked child: the parent's pool threads do not exist there (a fresh pool is made
    on the next split; without this a child would wait for them forever)."""
    global _pool, _pool_size
    _pool, _pool_size = None, 0


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def limit_auto(n: int) -> None:
    """At most ``n`` threads under ``auto`` (an explicit ``FLOWENVS_THREADS`` is kept), in this
    process whatever started it: 1 for worker processes that each already take a core, or 2 to
    let a multiprocessing child (one thread by default) split its steps."""
    global _AUTO_MAX
    _AUTO_MAX = max(1, int(n))


def _auto_max() -> int:
    """The most threads ``auto`` gives: :func:`limit_auto`'s, else 1 in a process that
    :mod:`multiprocessing` started (asked at each call: a spawned child learns its parent
    only after it has imported this module), else 2.  Two workers of the 3D 32 x 32 x 33 env
    on this 2-core machine (gymnasium's async vector env, 2026-12-24): 45-49 env steps/s with
    one thread each against 41-44 with two."""
    if _AUTO_MAX is not None:
        return _AUTO_MAX
    return 1 if multiprocessing.parent_process() is not None else 2


@contextmanager
def use(setting):
    """Within the block, ``setting`` (as ``FLOWENVS_THREADS``: a positive integer or ``auto``)
    decides; restored after.  Work arrays made inside keep the split they were made with (the
    level shares of a plant's buffers), so make and step a plant under the same setting."""
    global _SETTING
    setting = str(setting)
    if setting != "auto" and not (setting.isdigit() and int(setting) >= 1):
        raise ValueError(f"FLOWENVS_THREADS must be a positive integer or 'auto', got {setting!r}")
    keep = _SETTING
    _SETTING = setting
    try:
        yield
    finally:
        _SETTING = keep


def threads_for(work: int, threshold: int = 100_000) -> int:
    """Threads for a step of ``work`` elements (``threshold`` or more: threaded)."""
    if _SETTING != "auto":
        n = int(_SETTING)
        if n < 1:
            raise ValueError(f"FLOWENVS_THREADS must be a positive integer or 'auto', got {_SETTING!r}")
        return n
    if work < threshold:
        return 1
    return max(1, min(_auto_max(), _cores()))


def split_range(n: int, parts: int, align: int = 1) -> list[tuple[int, int]]:
    """``[0, n)`` as ``parts`` contiguous ranges as even as they go, the inner edges at
    multiples of ``align`` (empty ranges dropped)."""
    parts = max(1, min(int(parts), n))
    edges = [0] + [min(n, align * round(i * n / parts / align)) for i in range(1, parts)] + [n]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def run_parts(fn, args: list) -> None:
    """``fn(*a)`` for every tuple ``a`` of ``args``: the first on this thread, the others on
    the pool's; re-raises the first error.  One part: a plain call."""
    global _pool, _pool_size
    if len(args) == 1:
        fn(*args[0])
        return
    if _pool_size < len(args) - 1:  # (re)made for the largest split asked for so far
        if _pool is not None:
            _pool.shutdown(wait=False)
        _pool_size = len(args) - 1
        _pool = ThreadPoolExecutor(max_workers=_pool_size, thread_name_prefix="flowenvs")
    futures = [_pool.submit(fn, *a) for a in args[1:]]
    err = None
    try:
        fn(*args[0])
    except BaseException as e:  # wait for the others before raising
        err = e
    for f in futures:
        try:
            f.result()
        except BaseException as e:
            err = err or e
    if err is not None:
        raise err


COLUMN_ALIGN = 64
"""Edges of the column shares of :func:`matmul_columns`: BLAS kernels work on blocks of a few
columns and may round a block's remainder differently, so a share starts at a multiple of a
block, and the columns beyond the last multiple are always a product of their own (with
OpenBLAS the products are then the same bit for bit whatever the share count;
tests/test_threads.py)."""


def aligned_shares(n: int, parts: int) -> list[list[tuple[int, int]]]:
    """``[0, n)`` in ``parts`` shares of ranges for matrix products split along one axis: the
    inner edges at multiples of :data:`COLUMN_ALIGN`, and the last ``n % COLUMN_ALIGN`` a range
    of its own (on the last share) whatever ``parts``, one included (why: :data:`COLUMN_ALIGN`)."""
    main = n - n % COLUMN_ALIGN
    groups = [[r] for r in split_range(main, parts, COLUMN_ALIGN)] or [[]]  # ([] when main is 0)
    if main < n:
        groups[-1].append((main, n))
    return groups


def matmul_columns(A, X, out, parts: int):
    """``np.matmul(A, X, out=out)`` with the columns (last axis) of ``X`` and ``out`` in
    ``parts`` contiguous shares (edges at multiples of :data:`COLUMN_ALIGN`), one per thread.

    The last ``ncols % COLUMN_ALIGN`` columns are a product of their own (on the last
    share's thread), whatever ``parts``, one included: OpenBLAS rounds the few columns beyond
    its last full block differently depending on how many columns the call had (its AVX-512
    kernels do, for counts that are not a multiple of 8), so without that the share count
    could change them."""
    ncols = X.shape[-1]
    groups = aligned_shares(ncols, parts)
    if groups == [[(0, ncols)]]:
        return np.matmul(A, X, out=out)

    def work(ranges):
        for a, b in ranges:
            np.matmul(A, X[..., a:b], out=out[..., a:b])

    run_parts(work, [(g,) for g in groups])
    return out
