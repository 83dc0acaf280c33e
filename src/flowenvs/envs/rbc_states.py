"""Initial states of the convection envs: steady rolls, growing eigenmodes, developed states.

- :func:`initial_rolls`: the steady rolls of ``ROLL_PAIRS`` pairs per box on the env's own
  x-modes (cached in memory; the slow ones also on disk, :mod:`flowenvs.cache` kind
  ``rbc-rolls``).
- :func:`unstable_modes`: the growing eigenmodes of the plant's linearised operator (the
  ``"modes"`` start).
- :func:`developed_start`: the developed state of a seeded spin-up
  (:func:`flowenvs.physics.rbc.developed_state`, the ``"developed"`` start).
- :func:`prepare`: builds a start ahead of use (``flowenvs prepare``).

How the tasks use them: :class:`flowenvs.envs.rbc_task.RBCTask`.  The presets and the
cache keys: docs/convection-presets.md.  Users import ``prepare`` from
:mod:`flowenvs.envs.rbc`.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import ChebyshevGrid
from ..physics.rbc import RBCPlant, RollState, developed_state, steady_rolls, wall_layout, walled_system
from .rbc_config import ROLL_PAIRS, RBCSuppressConfig

__all__ = [
    "ROLLS_VERSION",
    "unstable_modes",
    "initial_rolls",
    "cached_rolls",
    "developed_start",
    "env_config",
    "prepare",
]

_ROLLS: dict = {}
_MODES: dict = {}


def unstable_modes(plant: RBCPlant) -> tuple[np.ndarray, np.ndarray]:
    """Growing eigenmodes of the plant's own linearised (w, theta) operator (cached).

    For every active wavenumber with ``k > 0``, the eigenvectors of
    :meth:`~flowenvs.core.imex.BlockSystem.reduced` (the homogeneous boundary rows, i.e. no
    actuation) whose eigenvalue has a positive real part, as nodal ``[w | theta]`` vectors
    of unit 2-norm (with dynamic walls the wall nodes follow, as in the plant's state).  If no wavenumber grows (Ra below onset), the least-stable eigenvector
    of every wavenumber instead.  Returns ``(mode index, vector)`` arrays.
    """
    p = plant.params
    key = (p.Ra, p.Pr, p.alpha_x, p.alpha_y, p.nx, p.ny, p.nz, p.wall_lower, p.wall_upper)
    if key in _MODES:
        return _MODES[key]
    sys = plant.sys_wt
    k2 = plant.fourier.K2.reshape(-1)
    active = plant.fourier.active.reshape(-1)
    grow_idx, grow_vec, lead_idx, lead_vec = [], [], [], []
    for m in np.flatnonzero(active & (k2 > 0)):
        A, Z = sys.reduced(int(m))
        ev, V = np.linalg.eig(A)
        order = np.argsort(-ev.real)
        ev, V = ev[order], V[:, order]
        X = Z @ V
        for j in range(len(ev)):
            v = X[:, j]
            v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))  # real for a real eigenvalue
            v = v / np.linalg.norm(v)
            if abs(ev[j].imag) <= 1e-9 * max(1.0, abs(ev[j])):
                v = v.real.astype(complex)
            if j == 0:
                lead_idx.append(m)
                lead_vec.append(v)
            if ev[j].real > 0:
                grow_idx.append(m)
                grow_vec.append(v)
            else:
                break
    idx, vec = (grow_idx, grow_vec) if grow_idx else (lead_idx, lead_vec)
    _MODES[key] = (np.array(idx, dtype=int), np.array(vec))
    return _MODES[key]


def _roll_args(cfg: RBCSuppressConfig, Ra: float, Pr: float) -> tuple:
    """``(Ra, Pr, alpha, nz, nx_roll, wall_lower, wall_upper)`` of the rolls of ``cfg`` at
    (Ra, Pr): wavenumber ``ROLL_PAIRS alpha_x``, ``nx_roll = 2 ceil(nkx / ROLL_PAIRS)`` points
    per roll wavelength (the x-modes the plant can hold), the walls of ``plant_kwargs``."""
    alpha = ROLL_PAIRS * cfg.alpha_x
    nkx = cfg.nx // 2
    nx_roll = max(4, 2 * math.ceil(nkx / ROLL_PAIRS))
    pk = dict(cfg.plant_kwargs)
    wl, wu = pk.get("wall_lower"), pk.get("wall_upper")
    wl = None if wl is None else tuple(float(v) for v in wl)
    wu = None if wu is None else tuple(float(v) for v in wu)
    return Ra, Pr, alpha, cfg.nz, nx_roll, wl, wu


def _rolls_exist(Ra, Pr, alpha, nz, wl, wu) -> bool:
    """Whether the conduction state is linearly unstable at wavenumber ``alpha`` (rolls exist)."""
    sys, _ = walled_system(Ra, Pr, np.array([alpha**2]), ChebyshevGrid(nz, 0.0, 1.0), wl, wu)
    return bool(sys.eigenvalues(0)[0].real > 0)


def initial_rolls(cfg: RBCSuppressConfig, Ra: float | None = None, Pr: float | None = None) -> RollState | None:
    """Steady rolls of ``ROLL_PAIRS`` pairs per box on the env's grid (cached), or ``None``
    when the conduction state is linearly stable at that wavenumber (no rolls exist).

    The roll solution uses exactly the x-modes the plant can hold (``nx_roll = 2
    ceil(nkx / 3)`` points per roll wavelength), so embedded it is a fixed point of the
    plant to round-off, not only of a finer grid.  ``Ra``, ``Pr``: the plant's values if
    they differ from the config's (a randomised or off-design plant).
    """
    Ra = cfg.Ra if Ra is None else float(Ra)
    Pr = cfg.Pr if Pr is None else float(Pr)
    Ra, Pr, alpha, nz, nx_roll, wl, wu = _roll_args(cfg, Ra, Pr)
    key = (Ra, Pr, alpha, nz, nx_roll) + (() if wl is None and wu is None else (wl, wu))
    if key not in _ROLLS:
        unstable = _rolls_exist(Ra, Pr, alpha, nz, wl, wu)
        _ROLLS[key] = cached_rolls(Ra, Pr, alpha, nz, nx_roll, wl, wu) if unstable else None
    return _ROLLS[key]


ROLLS_VERSION = 1
"""Version of the on-disk roll entries (bump when steady_rolls' result changes)."""
_ROLLS_DISK_AFTER = 2.0
"""Rolls that took longer than this many CPU seconds to converge are kept on disk."""


def _rolls_spec(Ra, Pr, alpha, nz, nx, wl, wu) -> dict:
    return dict(version=ROLLS_VERSION, Ra=Ra, Pr=Pr, alpha=alpha, nz=nz, nx=nx, tol=1e-10,
                wall_lower=None if wl is None else list(wl), wall_upper=None if wu is None else list(wu))


def cached_rolls(Ra, Pr, alpha, nz, nx, wl, wu, force_disk: bool = False) -> RollState:
    """:func:`steady_rolls` with a disk cache (:mod:`flowenvs.cache`, kind ``rbc-rolls``) for
    the slow ones (more than :data:`_ROLLS_DISK_AFTER` CPU seconds, or ``force_disk``).  A
    corrupt or stale entry is reported and recomputed."""
    import time

    from ..cache import cache_path
    from ..physics.rbc import load_npz_entry, save_npz_entry

    spec = _rolls_spec(Ra, Pr, alpha, nz, nx, wl, wu)
    path = cache_path("rbc-rolls", spec, create=False)
    got = load_npz_entry(path, spec, ("X",))
    size = wall_layout(ChebyshevGrid(nz, 0.0, 1.0), wl, wu).size  # 2 nz, plus dynamic-wall nodes
    if got is not None and got["X"].shape == (nx // 2, size):
        m = got["meta"]
        return RollState(Ra=Ra, Pr=Pr, alpha=alpha, nx=nx, nz=nz, X=got["X"], nusselt=float(m["nusselt"]),
                         nusselt_walls=tuple(m["nusselt_walls"]), residual=float(m["residual"]))
    t0 = time.process_time()
    st = steady_rolls(Ra, Pr, alpha, nz=nz, nx=nx, wall_lower=wl, wall_upper=wu, progress=force_disk)
    if force_disk or time.process_time() - t0 > _ROLLS_DISK_AFTER:
        save_npz_entry(cache_path("rbc-rolls", spec, create=True), spec,
                       dict(nusselt=st.nusselt, nusselt_walls=list(st.nusselt_walls), residual=st.residual), X=st.X)
    return st


def developed_start(cfg: RBCSuppressConfig, Ra: float | None = None, Pr: float | None = None, progress: bool = True):
    """The developed start of ``cfg`` (spin-up of the plant's own parameters, cached)."""
    p = cfg.params
    if Ra is not None or Pr is not None:
        p = p.replace(Ra=p.Ra if Ra is None else float(Ra), Pr=p.Pr if Pr is None else float(Pr))
    return developed_state(p, cfg.spinup_time, cfg.spinup_seed, progress=progress)


def env_config(env_id: str, **config_kw) -> RBCSuppressConfig:
    """The configuration ``gym.make(env_id, **config_kw)`` would have (without making the env);
    ``ValueError`` if ``env_id`` is not a convection env."""
    import gymnasium as gym

    spec = gym.spec(env_id)
    ep = spec.entry_point
    cls = ep if not isinstance(ep, str) else getattr(__import__(ep.split(":")[0], fromlist=["_"]), ep.split(":")[1])
    config_class = getattr(cls, "config_class", None)
    if config_class is None or not issubclass(config_class, RBCSuppressConfig):
        raise ValueError(f"{env_id} is not a convection env (RBCSuppress-v0, RBCSuppress3D-v0, ...)")
    return config_class(**{**dict(spec.kwargs), **config_kw})


def prepare(env_id: str, progress: bool = True, **config_kw):
    """Build the initial state of ``env_id`` with ``config_kw`` ahead of use and return the
    path of its cache file, or of the file shipped with the package where there is one
    (``flowenvs prepare``).

    For a developed start (``initial_state="developed"``, the default above
    :data:`~flowenvs.envs.rbc_config.RA_ROLLS_MAX`) this runs (or finds) the spin-up; for a
    roll start it converges the rolls and stores them on disk too; a start with nothing to
    build (``"modes"``, or no rolls below onset) returns ``None``.  ``config_kw`` are the
    env's keyword arguments.
    """
    cfg = env_config(env_id, **config_kw)
    rnd = dict(cfg.randomize)
    Ra = rnd["Ra"][0] if "Ra" in rnd else None
    Pr = rnd["Pr"][0] if "Pr" in rnd else None
    if cfg.initial_state == "developed":
        return developed_start(cfg, Ra, Pr, progress=progress).path
    if cfg.initial_state == "rolls":
        Ra = cfg.Ra if Ra is None else Ra
        Pr = cfg.Pr if Pr is None else Pr
        args = _roll_args(cfg, Ra, Pr)
        Ra, Pr, alpha, nz, _, wl, wu = args
        if not _rolls_exist(Ra, Pr, alpha, nz, wl, wu):
            return None
        from ..cache import cache_path

        cached_rolls(*args, force_disk=True)
        return cache_path("rbc-rolls", _rolls_spec(*args), create=False)
    return None
