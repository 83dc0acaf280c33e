"""Threads inside one step (flowenvs.core.threads): the split changes no result, bit for bit."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from flowenvs.core import threads
from flowenvs.physics.channel import ChannelParams, ChannelPlant


def test_split_range_covers_the_range_in_even_shares():
    for n, parts in ((97, 2), (10, 3), (3, 5), (1, 1)):
        r = threads.split_range(n, parts)
        assert r[0][0] == 0 and r[-1][1] == n and all(a[1] == b[0] for a, b in zip(r[:-1], r[1:]))
        sizes = [b - a for a, b in r]
        assert max(sizes) - min(sizes) <= 1 and len(r) == min(parts, n)


def test_run_parts_runs_every_part_and_reraises():
    seen = []
    threads.run_parts(lambda i: seen.append(i), [(i,) for i in range(3)])
    assert sorted(seen) == [0, 1, 2]

    def fail(i):
        if i == 1:
            raise KeyError("part 1")

    with pytest.raises(KeyError, match="part 1"):
        threads.run_parts(fail, [(0,), (1,)])


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork only")
def test_a_forked_child_makes_its_own_pool():
    """A child forked after the parent used the pool (gymnasium's async vector env forks) splits
    work on threads of its own instead of waiting for the parent's, which it does not have."""
    threads.run_parts(lambda i: None, [(0,), (1,)])  # the parent's pool exists
    pid = os.fork()
    if pid == 0:  # the child: exit 0 once a split has run (the test's wait bounds a hang)
        seen = []
        threads.run_parts(lambda i: seen.append(i), [(0,), (1,)])
        os._exit(0 if sorted(seen) == [0, 1] else 1)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            assert os.waitstatus_to_exitcode(status) == 0
            return
        time.sleep(0.05)
    os.kill(pid, 9)
    os.waitpid(pid, 0)
    pytest.fail("the forked child hung on the parent's thread pool")


def _child_counts(queue):
    """In a multiprocessing child: the thread counts ``auto`` gives a large step, by default
    and after ``limit_auto(2)`` (whatever FLOWENVS_THREADS the test run has)."""
    threads._SETTING = "auto"
    counts = [threads.threads_for(10**9)]
    threads.limit_auto(2)
    counts.append(threads.threads_for(10**9))
    queue.put(counts)


@pytest.mark.skipif(threads._cores() < 2, reason="one core: auto gives one thread anyway")
def test_auto_takes_one_thread_in_a_multiprocessing_child(monkeypatch):
    """The workers of a vector env share the cores already: under ``auto`` a child started by
    multiprocessing steps on one thread, unless ``limit_auto`` lets it take more."""
    import multiprocessing

    monkeypatch.setattr(threads, "_SETTING", "auto")
    monkeypatch.setattr(threads, "_AUTO_MAX", None)
    assert threads.threads_for(10**9) == 2  # this process (no multiprocessing parent)
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    child = ctx.Process(target=_child_counts, args=(queue,))
    child.start()
    counts = queue.get(timeout=120)
    child.join(timeout=60)
    assert counts == [1, 2]


def test_bad_setting_is_refused(monkeypatch):
    monkeypatch.setattr(threads, "_SETTING", "0")
    with pytest.raises(ValueError, match="FLOWENVS_THREADS"):
        threads.threads_for(10**9)


def test_use_sets_the_count_within_its_block_only():
    keep = threads._SETTING
    with threads.use(3):
        assert threads.threads_for(1) == 3
        with threads.use("auto"):
            assert threads.threads_for(1) == 1  # below the threshold
    assert threads._SETTING == keep
    for bad in ("0", "-1", "two", 1.5):
        with pytest.raises(ValueError, match="FLOWENVS_THREADS"):
            with threads.use(bad):
                pass
    assert threads._SETTING == keep


def _run(monkeypatch, setting, batch):
    monkeypatch.setattr(threads, "_SETTING", setting)
    p = ChannelParams(nx=16, ny=33, nz=16, Re=2000.0, alpha=0.5, beta=1.5, dt=0.005)
    pl = ChannelPlant(p, batch=batch)
    V, E = pl.random_perturbation(np.random.default_rng(1), amplitude=0.1, kmax=4)
    pl.reset(V, E)
    wall = np.random.default_rng(2).standard_normal((batch, 2) + tuple(pl.mode_shape)) * 0.01
    pl.step(wall, nsteps=4)
    return pl


@pytest.mark.parametrize("batch", [1, 2])
def test_threaded_channel_step_is_the_single_thread_step_bit_for_bit(monkeypatch, batch):
    one = _run(monkeypatch, "1", batch)
    three = _run(monkeypatch, "3", batch)  # an odd split: 33 levels in 11s, and 3 shares of the solves
    assert len(three._work["threads"]) == 3 and len(one._work["threads"]) == 1
    assert np.abs(one.V).max() > 1e-3  # the state moved
    assert np.array_equal(one.V, three.V) and np.array_equal(one.E, three.E)


def test_column_shares_of_a_product_are_the_one_thread_product_bit_for_bit():
    """matmul_columns: any share count gives the one-thread product bit for bit, also for
    column counts that are not a multiple of the kernels' blocks (1001, 4097: OpenBLAS's
    AVX-512 kernels round such a remainder differently in a call of another width, which a
    split at the block edges alone did not survive); the one-thread product is numpy's to
    round-off, and is numpy's itself when the count is a multiple of COLUMN_ALIGN."""
    rng = np.random.default_rng(0)
    for n, cols in ((33, 512), (65, 2176), (97, 8448), (33, 1001), (65, 1001), (97, 4097), (33, 40)):
        A, X = rng.standard_normal((n, n)), rng.standard_normal((2, n, cols))
        whole = np.matmul(A, X)
        one = np.empty_like(whole)
        threads.matmul_columns(A, X, one, 1)
        if cols % threads.COLUMN_ALIGN == 0:
            assert np.array_equal(one, whole), (n, cols)
        np.testing.assert_allclose(one, whole, rtol=0, atol=4 * n * np.finfo(float).eps * np.abs(whole).max())
        for parts in (2, 3, 4):
            out = np.empty_like(whole)
            threads.matmul_columns(A, X, out, parts)
            assert np.array_equal(one, out), (n, cols, parts)
    assert threads.split_range(512, 3, 64) == [(0, 192), (192, 320), (320, 512)]


@pytest.mark.parametrize("batch", [1, 3])
def test_threaded_convection_products_are_the_single_thread_ones_bit_for_bit(monkeypatch, batch):
    """The 3D convection term on two threads gives the one-thread state bit for bit: one
    member with its level blocks split (LevelProducts.THREAD_WORK), three with the member
    groups split (groups of 2 and 1, each thread with its own buffers, levels unsplit)."""
    from flowenvs.core.fourier import LevelProducts
    from flowenvs.physics.rbc import RBCParams, RBCPlant

    out = []
    for setting in ("1", "2"):
        monkeypatch.setattr(threads, "_SETTING", setting)
        monkeypatch.setattr(LevelProducts, "THREAD_WORK", 0)
        monkeypatch.setattr(RBCPlant, "THREAD_WORK_3D", 0)
        monkeypatch.setattr(RBCPlant, "_LEVELS_3D", 5)  # 4 level blocks
        pl = RBCPlant(RBCParams(Ra=5e3, nx=16, ny=16, alpha_y=1.0, nz=17, dt=4e-4), batch=batch)
        X = pl.X.copy()
        X[:, 1:] += 1e-2 * np.random.default_rng(0).standard_normal(X[:, 1:].shape)
        pl.reset(X=X)
        pl.step(None, nsteps=4)
        shares = {k: len(b["lp"].shares) for k, b in pl._buf.items() if k[0] == "3d"}
        out.append((shares, pl.X.copy()))
    if batch == 1:
        assert out[0][0] == {("3d", 1): 1} and out[1][0] == {("3d", 1): 2}
    else:
        assert out[0][0] == {("3d", 2): 1, ("3d", 1): 1}
        assert out[1][0] == {("3d", 2, 0): 1, ("3d", 1, 1): 1}
    assert np.abs(out[0][1]).max() > 1e-3 and np.array_equal(out[0][1], out[1][1])


def test_threaded_2d_convection_products_are_the_single_thread_ones_bit_for_bit(monkeypatch):
    """The 2D convection term on threads gives the one-thread state bit for bit: one member with
    its level ranges split (RBCPlant.THREAD_WORK_2D), a batch (THREAD_WORK_2D_BATCH) of 3 in member chunks (one chunk of
    2 and one of 1, each thread with its own buffers), and a batch of 20 (at most 8 members a
    chunk, as even as they go: two chunks of 5 on each thread)."""
    from flowenvs.physics.rbc import RBCParams, RBCPlant

    monkeypatch.setattr(RBCPlant, "THREAD_WORK_2D", 0)
    monkeypatch.setattr(RBCPlant, "THREAD_WORK_2D_BATCH", 0)
    for batch in (1, 3, 20):
        out = []
        for setting in ("1", "2"):
            monkeypatch.setattr(threads, "_SETTING", setting)
            pl = RBCPlant(RBCParams(Ra=2e4, nx=32, nz=17, dt=2e-4), batch=batch)
            X = pl.X.copy()
            X[:, 1:] += 1e-2 * np.random.default_rng(batch).standard_normal(X[:, 1:].shape)
            pl.reset(X=X)
            pl.step(None, nsteps=4)
            out.append(({k: v.levels for k, v in pl._buf.items()}, pl.X.copy()))
        if batch == 1:
            assert out[0][0] == {1: [(0, 17)]} and out[1][0] == {1: [(0, 8), (8, 17)]}
        elif batch == 3:
            assert out[0][0] == {3: [(0, 17)]} and out[1][0] == {(2, 0): [(0, 17)], (1, 1): [(0, 17)]}
        else:
            assert out[0][0] == {7: [(0, 17)], 6: [(0, 17)]}  # one thread: chunks of 7, 7, 6
            assert out[1][0] == {(5, 0): [(0, 17)], (5, 1): [(0, 17)]}
        assert np.abs(out[0][1] - X).max() > 1e-4 and np.array_equal(out[0][1], out[1][1])
