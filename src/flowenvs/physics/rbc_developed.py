"""Developed (time-dependent) convecting states from a seeded spin-up, cached on disk
(:mod:`flowenvs.cache`): the initial state of the convection envs above the roll range."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..cache import load_npz_entry, save_npz_entry
from .rbc import RBCParams, RBCPlant
from .rbc_presets import check_rayleigh, free_fall_time, spectral_tails

__all__ = ["CHECKPOINT_WALL_S", "DEVELOPED_VERSION", "SHIPPED_DIR", "DevelopedState", "default_spinup_time",
           "developed_state", "shipped_path", "spinup_checkpoint"]


DEVELOPED_VERSION = 1
"""Version of the developed-state recipe; a change in it (or in the plant's numerics)
bumps this and old cache entries are rebuilt."""

CHECKPOINT_WALL_S = 120.0
"""Wall-clock seconds between the checkpoints of a spin-up that builds a cache entry."""

SHIPPED_DIR = Path(__file__).resolve().parent.parent / "data"
"""Where the package keeps the developed states it ships: the spin-ups too long for a first
use (the Ra 1e6 presets at Pr 7 and 0.71: 20 and about 60 minutes on a 2-core machine), each
in the format and under the name of its cache entry (:func:`shipped_path`).  Written by
``scripts/ship_rbc_states.py``; docs/convection-presets.md ("Shipped developed states")."""


def default_spinup_time(Ra: float, Pr: float) -> float:
    """Spin-up length of a developed state: 150 free-fall times (diffusion times)."""
    return 150.0 * free_fall_time(Ra, Pr)


@dataclass(frozen=True)
class DevelopedState:
    """A developed (time-dependent) convecting state from a seeded spin-up.

    ``X`` (and ``Y`` in 3D) one member's state of an :class:`RBCPlant` with ``params``;
    ``nusselt_mean`` / ``nusselt_std``: time mean and std of the wall-mean Nu over the last
    third of the spin-up; ``times`` / ``nusselt``: the record; ``tails``: the spectral
    tails (:func:`spectral_tails`) of the final state; ``path``: the cache file or None."""

    params: RBCParams
    t_spin: float
    seed: int
    X: np.ndarray = field(repr=False)
    Y: np.ndarray | None = field(repr=False)
    nusselt_mean: float
    nusselt_std: float
    times: np.ndarray = field(repr=False)
    nusselt: np.ndarray = field(repr=False)
    tails: dict
    path: object = None


_DEVELOPED: dict = {}


def shipped_path(spec: dict) -> Path:
    """The file a shipped developed state of ``spec`` (:func:`_state_spec`) would have (it may
    not exist): the cache entry's name, in :data:`SHIPPED_DIR`."""
    from ..cache import cache_key

    return SHIPPED_DIR / (cache_key("rbc-developed", spec) + ".npz")


def _state_spec(params: RBCParams, t_spin: float, seed: int, amplitude: float) -> dict:
    """Every parameter that changes a developed state (the cache key and its check)."""
    p = params
    return dict(
        version=DEVELOPED_VERSION, Ra=p.Ra, Pr=p.Pr, alpha_x=p.alpha_x, alpha_y=p.alpha_y, nx=p.nx,
        ny=p.ny, nz=p.nz, dt=p.dt, scheme=p.scheme, dealias=p.dealias,
        wall_lower=None if p.wall_lower is None else list(p.wall_lower),
        wall_upper=None if p.wall_upper is None else list(p.wall_upper),
        t_spin=float(t_spin), seed=int(seed), amplitude=float(amplitude),
    )


def developed_state(
    params: RBCParams,
    t_spin: float | None = None,
    seed: int = 0,
    *,
    amplitude: float = 1.0e-3,
    cache: bool = True,
    progress: bool = True,
) -> DevelopedState:
    """A developed convecting state: the conduction state plus seeded noise on theta (std
    ``amplitude`` at the interior nodes), marched without control for ``t_spin`` diffusion
    times (default :func:`default_spinup_time`, 150 free-fall times) with the plant of
    ``params`` (its grid, ``dt`` and scheme).

    With ``cache=True`` the result is stored in the user's cache directory
    (:mod:`flowenvs.cache`, kind ``rbc-developed``, keyed by every parameter that changes
    the state, :data:`DEVELOPED_VERSION` included) and read back later; a corrupt or stale
    entry is detected and rebuilt.  Before the cache, the states shipped with the package
    are looked up (:data:`SHIPPED_DIR`, the same key and checks): where one exists for these
    very parameters it is returned, with no spin-up (``cache=False`` always spins up).
    While it builds, the spin-up is checkpointed beside the entry (``<key>.partial.npz``,
    every :data:`CHECKPOINT_WALL_S` seconds of wall time, :mod:`flowenvs.physics.state_io`),
    so an interrupted build resumes where it stopped and ends bit for bit where an
    uninterrupted one would; the checkpoint is removed when the entry is written.
    ``progress``: a tqdm bar while building.  A spin-up that diverges raises ``RuntimeError``
    naming the parameters and grid, and writes no entry (and keeps no checkpoint).
    """
    from ..cache import cache_path

    p = params
    check_rayleigh(p.Ra, p.ndim)
    t_spin = default_spinup_time(p.Ra, p.Pr) if t_spin is None else float(t_spin)
    if not (math.isfinite(t_spin) and t_spin > 0):
        raise ValueError(f"t_spin must be positive, got {t_spin!r}")
    spec = _state_spec(p, t_spin, seed, amplitude)
    key = tuple(sorted((k, str(v)) for k, v in spec.items()))
    if key in _DEVELOPED:
        return _DEVELOPED[key]
    arrays = ("X", "times", "nusselt") + (("Y",) if p.ndim == 3 else ())
    if cache:
        for path, instead in ((shipped_path(spec), "looking in the user's cache instead"),
                              (cache_path("rbc-developed", spec, create=False), "rebuilding it")):
            got = load_npz_entry(path, spec, arrays, instead)
            if got is not None:
                m = got["meta"]
                st = DevelopedState(
                    params=p, t_spin=t_spin, seed=int(seed), X=got["X"], Y=got.get("Y"),
                    nusselt_mean=float(m["nusselt_mean"]), nusselt_std=float(m["nusselt_std"]),
                    times=got["times"], nusselt=got["nusselt"], tails=dict(m["tails"]), path=path,
                )
                _DEVELOPED[key] = st
                return st
    ckpt = None
    if cache:
        try:
            ckpt = cache_path("rbc-developed", spec, suffix=".partial.npz", create=True)
        except OSError:  # an unwritable cache: no checkpoint (the warning comes with the entry)
            pass
    st = _spin_up(p, t_spin, int(seed), amplitude, progress, checkpoint=ckpt)
    if cache:
        arr = dict(X=st.X, times=st.times, nusselt=st.nusselt)
        if st.Y is not None:
            arr["Y"] = st.Y
        try:
            path = cache_path("rbc-developed", spec, create=True)
            save_npz_entry(path, spec, dict(nusselt_mean=st.nusselt_mean, nusselt_std=st.nusselt_std, tails=st.tails),
                           **arr)
            st = replace(st, path=path)
            if ckpt is not None:
                ckpt.unlink(missing_ok=True)
        except OSError as e:  # an unwritable cache: keep the state in memory, say so
            import warnings

            warnings.warn(f"could not write the spin-up to the flowenvs cache ({e}); it is kept in memory only",
                          RuntimeWarning, stacklevel=2)
    _DEVELOPED[key] = st
    return st


def spinup_checkpoint(params: RBCParams, t_spin: float | None = None, seed: int = 0, *,
                      amplitude: float = 1.0e-3):
    """The state of :func:`developed_state`'s spin-up (same arguments) where its checkpoint in
    the cache last stopped, while the entry is still being built: ``(plant, done)``, an
    ``RBCPlant`` holding it and the solver steps done, or ``None`` if there is no usable
    checkpoint (an unusable one is reported and removed, as :func:`developed_state` does).
    For a look at, or a start from, a spin-up too long for one sitting."""
    from ..cache import cache_path

    p = params
    t_spin = default_spinup_time(p.Ra, p.Pr) if t_spin is None else float(t_spin)
    spec = _state_spec(p, t_spin, seed, amplitude)
    plant = RBCPlant(p)
    got = _load_checkpoint(cache_path("rbc-developed", spec, suffix=".partial.npz", create=False), plant,
                           _file_spec(spec))
    return None if got is None else (plant, got[0])


def _file_spec(spec: dict) -> dict:
    """``spec`` as a checkpoint file holds it (JSON: tuples become lists, keys sorted)."""
    return json.loads(json.dumps(spec, sort_keys=True, default=float))


def _grid_text(p: RBCParams) -> str:
    g = f"{p.nx} x {p.nz}" if p.ndim == 2 else f"{p.nx} x {p.ny} x {p.nz}"
    return f"Ra={p.Ra:g}, Pr={p.Pr:g}, grid {g} (nx{' x ny' if p.ndim == 3 else ''} x nz), dt={p.dt:g}, {p.scheme}"


def _load_checkpoint(path, plant, spec: dict):
    """``(done, times, nusselt)`` from a spin-up checkpoint written for ``spec`` into
    ``plant``, or ``None`` if there is none; an unreadable or foreign one is reported
    (``RuntimeWarning``), removed and ignored (the spin-up starts afresh)."""
    import warnings
    from pathlib import Path

    from .state_io import load_state

    if path is None or not Path(path).exists():
        return None
    try:
        meta, arrays = load_state(path, plant)
        if meta.get("spec") != spec:
            raise ValueError("it records another spin-up")
        done, times, nus = int(meta["done"]), np.asarray(arrays["times"]), np.asarray(arrays["nusselt"])
        if not (len(times) == len(nus) and np.all(np.isfinite(nus)) and plant.is_finite().all()):
            raise ValueError("its record is inconsistent or not finite")
        return done, list(times), list(nus)
    except Exception as e:  # noqa: BLE001  (any unusable checkpoint is discarded, never trusted)
        warnings.warn(f"spin-up checkpoint {path} is unusable ({e}); starting the spin-up afresh",
                      RuntimeWarning, stacklevel=4)
        Path(path).unlink(missing_ok=True)
        return None


def _spin_up(p: RBCParams, t_spin: float, seed: int, amplitude: float, progress: bool,
             checkpoint=None) -> DevelopedState:
    """March the seeded conduction state for ``t_spin``; with ``checkpoint`` (a path), save
    the run there every :data:`CHECKPOINT_WALL_S` and resume from it when present."""
    import time
    from pathlib import Path

    from .state_io import save_state

    plant = RBCPlant(p)
    spec = _file_spec(_state_spec(p, t_spin, seed, amplitude))
    total = int(math.ceil(t_spin / p.dt - 1e-9))
    chunk = max(1, min(total, int(round(0.5 * free_fall_time(p.Ra, p.Pr) / p.dt))))
    resumed = _load_checkpoint(checkpoint, plant, spec)
    if resumed is None:
        rng = np.random.default_rng(seed)
        n = plant.nz
        grid = plant.fourier.n
        f = np.zeros(grid + (n,))
        f[..., 1:-1] = amplitude * rng.standard_normal(grid + (n - 2,))
        X = np.zeros((1, plant.n_modes, 2 * n), dtype=complex)
        X[0, :, n:] = plant.fourier.to_spectral(f, padded=False).reshape(plant.n_modes, n)
        plant.reset(X)
        done, times, nus = 0, [0.0], [1.0]
    else:
        done, times, nus = resumed

    def save():
        nonlocal checkpoint
        try:
            save_state(checkpoint, plant, dict(times=np.asarray(times), nusselt=np.asarray(nus)), spec=spec, done=done)
        except OSError as e:  # a full or unwritable disk: go on without checkpoints, say so
            import warnings

            warnings.warn(f"could not write the spin-up checkpoint {checkpoint} ({e}); going on without one",
                          RuntimeWarning, stacklevel=3)
            checkpoint = None

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, initial=done, desc=f"spin-up Ra={p.Ra:g} {p.nx}x{p.nz}", unit="step", leave=False)
    last_save = time.monotonic()
    try:
        while done < total:
            k = min(chunk, total - done)
            with np.errstate(all="ignore"):
                plant.step(None, k)
            done += k
            if bar is not None:
                bar.update(k)
            ok = bool(plant.is_finite().all()) and float(plant.theta_rms()[0]) < 10.0
            if ok:
                with np.errstate(all="ignore"):
                    ok = float(plant.cfl()[0]) <= 1.0
            if not ok:
                if checkpoint is not None:
                    Path(checkpoint).unlink(missing_ok=True)
                raise RuntimeError(
                    f"the convection spin-up diverged at t={plant.t[0]:.4g} of {t_spin:.4g} ({_grid_text(p)}); "
                    f"use a smaller dt or a finer grid (the presets of docs/convection-presets.md are safe)"
                )
            times.append(float(plant.t[0]))
            nus.append(float(plant.nusselt()[0].mean()))
            if checkpoint is not None and done < total and time.monotonic() - last_save >= CHECKPOINT_WALL_S:
                save()
                last_save = time.monotonic()
    finally:
        if bar is not None:
            bar.close()
    times, nus = np.array(times), np.array(nus)
    tail = times >= times[-1] * (2.0 / 3.0)
    return DevelopedState(
        params=p, t_spin=t_spin, seed=seed, X=plant.X[0].copy(),
        Y=None if plant.Y is None else plant.Y[0].copy(),
        nusselt_mean=float(nus[tail].mean()), nusselt_std=float(nus[tail].std()),
        times=times, nusselt=nus, tails=spectral_tails(plant), path=None,
    )
