"""The compiled kernels (flowenvs.core.kernels, flowenvs.physics.rbc_kernels) against the numpy
code they replace: the same products and the same plant steps to round-off."""

import numpy as np
import pytest

from flowenvs.core import kernels
from flowenvs.core.blocks import GroupedBlocks, apply_blocks
from flowenvs.physics.rbc import RBCParams, RBCPlant

numba_only = pytest.mark.skipif(not kernels.available(), reason="numba is not installed (the 'fast' extra)")


def test_setting_is_checked(monkeypatch):
    with pytest.raises(ValueError, match="FLOWENVS_KERNELS"):
        kernels._resolve("fastest")
    assert kernels._resolve("numpy") is False
    monkeypatch.setattr(kernels, "_nb", None)
    with pytest.raises(ImportError, match="fast"):
        kernels._resolve("numba")
    assert kernels._resolve("auto") is False
    with kernels.use("numpy"):
        assert not kernels.enabled()


@numba_only
@pytest.mark.parametrize("B", [1, 2])
def test_real_blocks_is_the_per_mode_product(B):
    rng = np.random.default_rng(0)
    A = rng.standard_normal((7, 10, 12))
    x = rng.standard_normal((B, 7, 12)) + 1j * rng.standard_normal((B, 7, 12))
    ref = np.einsum("mij,bmj->bmi", A, x)
    got = kernels.real_blocks(A, x)
    assert np.abs(got - ref).max() <= 1e-14 * np.abs(ref).max()
    # a strided right-hand side, as the plant passes views
    xs = np.concatenate([x, x], axis=-1)[..., ::2]
    ref_s = np.einsum("mij,bmj->bmi", A, xs)
    assert np.abs(kernels.real_blocks(A, xs) - ref_s).max() <= 1e-14 * np.abs(ref_s).max()


@numba_only
def test_grouped_blocks_kernel_matches_numpy():
    """Modes sharing one block (+ky and -ky of a 3D plant): the kernel applies each mode's
    block, as the grouped numpy product does."""
    rng = np.random.default_rng(1)
    base = rng.standard_normal((4, 9, 9))
    A = base[[0, 1, 1, 2, 3, 3, 0]]  # 7 modes, 4 distinct blocks (groups of 1 and 2)
    g = GroupedBlocks(A)
    assert g.n_distinct == 4
    x = rng.standard_normal((2, 7, 9)) + 1j * rng.standard_normal((2, 7, 9))
    with kernels.use("numpy"):
        ref = g(x)
    with kernels.use("numba"):
        got = g(x)
    assert np.abs(got - np.einsum("mij,bmj->bmi", A, x)).max() <= 1e-14 * np.abs(ref).max()
    assert np.abs(got - ref).max() <= 1e-14 * np.abs(ref).max()


@numba_only
def test_combine_is_the_multistep_sum(monkeypatch):
    rng = np.random.default_rng(2)
    shape = (2, 5, 8)
    terms = [rng.standard_normal(shape) + 1j * rng.standard_normal(shape) for _ in range(4)]
    coefs = [1.5, -0.5, 0.3, -0.1]
    con = np.zeros((5, 8), dtype=bool)
    con[:, 0] = con[:, -1] = True
    con[2, 3] = True
    g = np.zeros(shape, dtype=complex)
    g[:, con] = rng.standard_normal((2, int(con.sum())))
    ref = sum(c * t for c, t in zip(coefs, terms))
    ref[:, con] = 0.0
    ref += g
    got = kernels.combine(coefs, terms, np.nonzero(con), g)
    assert np.abs(got - ref).max() <= 1e-14 * np.abs(ref).max()
    assert np.array_equal(got[:, con], g[:, con])
    ref_nog = ref - g
    assert np.abs(kernels.combine(coefs, terms, np.nonzero(con)) - ref_nog).max() <= 1e-14 * np.abs(ref).max()
    # not its form: the caller's numpy path runs
    assert kernels.combine(coefs, [t[:, ::-1] for t in terms], np.nonzero(con)) is None
    # its modes on threads (ranges 0:2, 2:4, 4:5; the constraint rows fall in each): the same bits
    from flowenvs.core import threads

    monkeypatch.setattr(kernels, "COMBINE_THREAD_WORK", 0)
    with threads.use(3):
        assert np.array_equal(kernels.combine(coefs, terms, np.nonzero(con), g), got)


def _plants(cfg, B, dense=False):
    """A numpy-stepped and a kernel-stepped plant from one seeded random state (``dense``: the
    kernel-stepped one without the even/odd split)."""
    keep = RBCPlant.REFLECT_MIN_ROWS_COMPILED
    out = []
    try:
        for mode in ("numpy", "numba"):
            if dense:
                RBCPlant.REFLECT_MIN_ROWS_COMPILED = 10**9
            with kernels.use(mode):
                pl = RBCPlant(RBCParams(**cfg), batch=B)
            rng = np.random.default_rng(3)
            X = 1e-2 * (rng.standard_normal(pl.X.shape) + 1j * rng.standard_normal(pl.X.shape))
            Y = None if pl.Y is None else 1e-2 * (rng.standard_normal(pl.Y.shape) + 0j)
            pl.reset(X, Y)
            out.append((pl, mode))
    finally:
        RBCPlant.REFLECT_MIN_ROWS_COMPILED = keep
    return out


@numba_only
@pytest.mark.parametrize("cfg, B, dense, solver", [
    (dict(nx=32, nz=17), 1, True, "tuple"),  # dense solve, the compiled product
    (dict(nx=32, nz=17), 2, False, "SymmetricSolver"),  # the even/odd solve compiled (every size)
    (dict(nx=32, nz=17), 3, False, "SymmetricSolver"),  # ... and batch; the dense one above 2: numpy's
    (dict(nx=32, nz=17), 3, True, "tuple"),
    (dict(nx=32, nz=17, wall_lower=(0.1, 1.0, 1.0), wall_upper=(0.1, 1.0, 1.0)), 1,
     False, "tuple"),  # dynamic walls: dense; no mass product from the term (q = 1)
    (dict(nx=8, ny=8, nz=13, alpha_y=1.0), 2, False, "SymmetricSolver"),  # 3D: +-ky share blocks
    (dict(nx=8, ny=8, nz=13, alpha_y=1.0), 1, True, "tuple"),  # 3D, dense: the compiled 3D term alone
    (dict(nx=8, ny=8, nz=13, alpha_y=1.0, wall_lower=(0.1, 1.0, 1.0)), 2,
     False, "tuple"),  # 3D, a dynamic wall: the mass product over the wall's nodes too
])
def test_plant_steps_agree_with_numpy(cfg, B, dense, solver):
    """40 steps (with the start-up step) of a perturbed plant (Ra 1e4) give the numpy path's
    state (the dense solve below nz = 48) to round-off: the kernels do the same operations,
    summed in another order, or solve the same systems in the even/odd basis."""
    (a, _), (b, _) = pairs = _plants(cfg, B, dense)
    s = b.stepper.systems[0]
    assert type(s.solver(b.stepper.scheme.a[0], b.stepper.dt * b.stepper.scheme.b[0])).__name__ == solver
    wall = 0.1 * np.random.default_rng(4).standard_normal((B, a.n_modes))
    for pl, mode in pairs:
        with kernels.use(mode):
            pl.step(wall * a._active[:, 0], nsteps=40)
    scale = np.abs(a.X).max()
    assert scale > 1e-4  # the state still carries the perturbation
    assert np.abs(a.X - b.X).max() <= 1e-12 * scale
    if a.Y is not None:
        assert np.abs(a.Y - b.Y).max() <= 1e-12 * np.abs(a.Y).max()
    # the observables read the fields the compiled term builds (3D: velocity, vorticity)
    ke = []
    for pl, mode in pairs:
        with kernels.use(mode):
            ke.append(pl.kinetic_energy())
    assert np.all(ke[0] > 0) and np.allclose(ke[1], ke[0], rtol=1e-11, atol=0)


@numba_only
def test_apply_blocks_uses_the_kernel_only_where_it_applies():
    rng = np.random.default_rng(5)
    A = rng.standard_normal((3, 4, 4))
    x = rng.standard_normal((1, 3, 4)) + 1j * rng.standard_normal((1, 3, 4))
    with kernels.use("numba"):
        got = apply_blocks((A, None), x)
        real_x = apply_blocks((A, None), x.real)  # real right-hand side: numpy
    assert np.abs(got - np.einsum("mij,bmj->bmi", A, x)).max() <= 1e-14 * np.abs(got).max()
    assert real_x.dtype == float and np.allclose(real_x, np.einsum("mij,bmj->bmi", A, x.real), rtol=1e-14, atol=0)


@numba_only
def test_mode_ranges_on_threads_change_nothing():
    """The compiled solves split their modes between threads, and batch members are independent:
    the same numbers bit for bit."""
    pl = _plants(dict(nx=32, nz=17), 1)[1][0]
    sol = pl.stepper.systems[0].solver(pl.stepper.scheme.a[0], pl.stepper.dt * pl.stepper.scheme.b[0])
    Ge, Go, sign = sol._kernel
    rng = np.random.default_rng(6)
    x = rng.standard_normal(pl.X.shape) + 1j * rng.standard_normal(pl.X.shape)
    one = kernels.parity_blocks(Ge, Go, sol._rep_index, sign, 2, x)
    three = kernels.parity_blocks(Ge, Go, sol._rep_index, sign, 2, x, threads=3)
    assert np.array_equal(one, three)
    # each member as in a batch of its own: a batched plant steps as single ones
    xb = rng.standard_normal((3,) + x.shape[1:]) + 1j * rng.standard_normal((3,) + x.shape[1:])
    whole = kernels.parity_blocks(Ge, Go, sol._rep_index, sign, 2, xb)
    for b in range(3):
        assert np.array_equal(whole[b : b + 1], kernels.parity_blocks(Ge, Go, sol._rep_index, sign, 2, xb[b : b + 1]))
    A = rng.standard_normal((pl.n_modes, 2 * pl.nz, 2 * pl.nz))
    assert np.array_equal(kernels.real_blocks(A, x), kernels.real_blocks(A, x, threads=2))


@numba_only
@pytest.mark.parametrize("three_d", [False, True])
def test_channel_steps_agree_with_numpy(three_d):
    """The channel's even/odd solves (complex blocks: the mean flow's advection is implicit)
    compiled: a perturbed, actuated channel stepped 30 times gives numpy's state to round-off."""
    from flowenvs.physics.channel import ChannelParams, ChannelPlant

    kw = dict(nx=8, ny=25, dt=0.02) if not three_d else dict(nx=8, nz=8, beta=1.0, ny=17, dt=0.02)
    p = ChannelParams(**kw)
    plants = []
    for mode in ("numpy", "numba"):
        with kernels.use(mode):
            pl = ChannelPlant(p)
            sol = pl.stepper.systems[0].solver(pl.stepper.scheme.a[0], pl.stepper.dt * pl.stepper.scheme.b[0])
            assert type(sol).__name__ == "SymmetricSolver" and np.iscomplexobj(sol._kernel[0])
            V, E = pl.random_perturbation(np.random.default_rng(7), 0.05)
            pl.reset(V, E)
            pl.step(pl.travelling_wave(0.05, -2.0), nsteps=30)
        plants.append(pl)
    a, b = plants
    for name in ("V", "E") if three_d else ("V",):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x).max() > 1e-4 and np.abs(x - y).max() <= 1e-12 * np.abs(x).max(), name
