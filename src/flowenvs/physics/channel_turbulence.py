"""Turbulent channel flow: boxes, seeded spin-ups with checkpoints, and statistics.

Units as in :mod:`flowenvs.physics.channel` (h, laminar centreline velocity U_c,
``Re = U_c h / nu``).  At constant flux ``Q = 4/3`` the bulk velocity is ``U_b = 2/3``, the
bulk Reynolds number on the full height ``Re_b = 2 h U_b / nu = (4/3) Re``, and with ``D``
the mean wall-shear rate (:meth:`ChannelPlant.drag`, laminar 2):

* friction velocity ``u_tau = sqrt(D / Re)``, ``Re_tau = u_tau h / nu = sqrt(D Re)``;
* skin friction on the bulk velocity ``C_f = tau_w / (U_b^2 / 2) = 2 D / (Re U_b^2) = 4.5 D / Re``.

Dean's correlation ``C_f = 0.073 Re_b^(-1/4)`` (Dean 1978) gives ``D = 4.5`` (Re_tau 95)
at Re 2000; Kim, Moin & Moser 1987 have ``C_f = 8.18e-3`` at Re_tau 180 (Re 4200 here).

Boxes (:data:`BOXES`): ``"minimal"``, the minimal channel of Guastoni et al. (2023),
``2.67 h x 2 h x 0.8 h`` at Re_tau 180 on 16 x 65 x 16 (the default of ``ChannelTurbulent-v0``),
and ``"report"``, the box of the report (Appendix D), ``4 pi h x 2 h x 4 pi/3 h`` at Re 2000.

:func:`spin_up` takes a plant from a seeded perturbation (or from a checkpoint) to time
``t_end``, sampling the drag and the fluctuation profiles, checkpointing the state with
its time series every ``checkpoint_every`` so an interrupted run resumes where it stopped
and continues bit for bit.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .channel import FLUX, ChannelParams, ChannelPlant
from .state_io import load_state, save_state

__all__ = [
    "BOXES",
    "box_params",
    "dean_drag",
    "friction",
    "SpinUp",
    "spin_up",
    "seeded_start",
    "interpolate_state",
    "Diverged",
]

U_BULK = FLUX / 2.0

BOXES = {
    "minimal": dict(Re=4200.0, alpha=2 * np.pi / 2.67, beta=2 * np.pi / 0.8, nx=16, nz=16, ny=65, dt=0.005),
    "report": dict(Re=2000.0, alpha=0.5, beta=1.5, nx=64, nz=64, ny=97, dt=0.01),
}
"""Parameters of the turbulent boxes (``ChannelParams`` keywords)."""

START_AMPLITUDE = {"minimal": 0.3, "report": 0.05}
"""rms of v of the seeded perturbation that triggers turbulence in each box (a larger one
at the report's long wavelengths gives velocities of order 1 and diverges)."""


class Diverged(RuntimeError):
    """The flow left the resolvable range (non-finite state)."""


def box_params(box: str = "minimal", **kw) -> ChannelParams:
    """``ChannelParams`` of a named box (:data:`BOXES`), with keyword overrides."""
    if box not in BOXES:
        raise ValueError(f"box must be one of {sorted(BOXES)}, got {box!r}")
    return ChannelParams(**{**BOXES[box], **kw})


def dean_drag(Re: float) -> float:
    """Mean wall-shear rate ``D`` from Dean's correlation at constant flux (``C_f = 0.073 Re_b^-1/4``)."""
    Re_b = 2.0 * U_BULK * Re
    return 0.073 * Re_b ** -0.25 * Re / 4.5


def friction(D, Re: float) -> dict:
    """``u_tau``, ``Re_tau`` and ``C_f`` (bulk) from the wall-shear rate ``D``."""
    D = np.asarray(D, dtype=float)
    return {"u_tau": np.sqrt(D / Re), "Re_tau": np.sqrt(D * Re), "C_f": 4.5 * D / Re}


def seeded_start(plant: ChannelPlant, seed: int, amplitude: float):
    """A random perturbation ``(V, E)`` of rms v ``amplitude`` for every member (member i
    from seed ``seed + i``), the seeded trigger of a spin-up."""
    Vs, Es = [], []
    for i in range(plant.batch):
        V, E = plant.random_perturbation(np.random.default_rng(seed + i), amplitude=amplitude)
        Vs.append(V[0])
        Es.append(E[0])
    return np.stack(Vs), np.stack(Es)


def _cheb_interp(y_from: np.ndarray, y_to: np.ndarray) -> np.ndarray:
    """Matrix of the polynomial interpolation from Chebyshev nodes ``y_from`` to points ``y_to``."""
    n = y_from.size
    T = np.polynomial.chebyshev.chebvander(y_from, n - 1)
    T2 = np.polynomial.chebyshev.chebvander(y_to, n - 1)
    return T2 @ np.linalg.inv(T)


def interpolate_state(src: ChannelPlant, dst: ChannelPlant) -> tuple[np.ndarray, np.ndarray]:
    """The state of ``src`` on the grid of ``dst`` (same box and Re; 3D): Fourier modes
    copied or truncated (zero-filled where ``dst`` has more), Chebyshev polynomial
    interpolation in y.  Returns ``(V, E)`` for ``dst.reset``; the wall values must be zero."""
    ps, pd = src.params, dst.params
    if ps.ndim != 3 or pd.ndim != 3 or (ps.alpha, ps.beta) != (pd.alpha, pd.beta) or src.batch != dst.batch:
        raise ValueError("interpolate_state needs two 3D plants of the same box and batch")
    if np.abs(src.wall).max() > 0:
        raise ValueError("interpolate_state needs zero wall velocities")
    Iy = _cheb_interp(src.y, dst.y)
    nzs, nxs = src.mode_shape
    nzd, nxd = dst.mode_shape
    kx = min(nxs, nxd)
    h = min(nzs, nzd) // 2  # spanwise modes 0..h-1 and -(h-1)..-1 (Nyquist rows left out)
    out = []
    for a in (src.V, src.E):
        S = src.spectral(a)  # (B, nz, nkx, ny)
        T = np.zeros((dst.batch, nzd, nxd, src.ny), dtype=complex)
        T[:, :h, :kx] = S[:, :h, :kx]
        T[:, nzd - h + 1:, :kx] = S[:, nzs - h + 1:, :kx]
        T = T @ Iy.T
        out.append(T.reshape(dst.batch, dst.n_modes, dst.ny))
    V, E = out
    # wall conditions exactly (interpolation errors are at round-off in y, but the mean
    # modes must keep zero flux)
    for a in (V, E):
        a[:, :, [0, -1]] = 0.0
        a[:, 0] -= (0.75 * dst.cheb.integrate(a[:, 0].real))[:, None] * (1 - dst.y**2)
    return V, E


@dataclass
class SpinUp:
    """Result of :func:`spin_up`: time series (per member) and time-mean profiles."""

    params: ChannelParams
    t: np.ndarray                      # (S,)
    drag: np.ndarray                   # (S, B) mean wall-shear rate
    fik: np.ndarray                    # (S, B) FIK drag of the instantaneous state
    energy: np.ndarray                 # (S, B) perturbation kinetic energy
    cfl: np.ndarray                    # (S, B)
    stats_from: float
    n_stats: int
    profiles: dict = field(default_factory=dict)  # time means over t >= stats_from, (B, ny)
    y: np.ndarray | None = None
    wall_s: float = 0.0

    def window(self, t0: float | None = None, t1: float | None = None) -> np.ndarray:
        t0 = self.stats_from if t0 is None else t0
        t1 = np.inf if t1 is None else t1
        return (self.t >= t0) & (self.t <= t1)

    def mean_drag(self, t0=None, t1=None) -> np.ndarray:
        """Time mean of D over a window (default from ``stats_from``), per member."""
        return self.drag[self.window(t0, t1)].mean(axis=0)


_SERIES = ("t", "drag", "fik", "energy", "cfl")
_PROFILES = ("U", "uu", "vv", "ww", "uv")


def spin_up(
    plant: ChannelPlant,
    t_end: float,
    *,
    seed: int = 0,
    amplitude: float = 0.3,
    checkpoint: str | Path | None = None,
    checkpoint_every: float = 25.0,
    sample_every: float = 0.5,
    stats_from: float | None = None,
    progress: bool = True,
    desc: str | None = None,
) -> SpinUp:
    """Advance ``plant`` without control to time ``t_end`` (h / U_c) and collect statistics.

    A fresh run starts from :func:`seeded_start` (``seed``, ``amplitude``); with
    ``checkpoint`` given and present, the run resumes from it instead (its state, time
    series and running sums; it must have been written for the same parameters, else
    :class:`~flowenvs.physics.state_io.StateMismatch`).  The checkpoint is rewritten every
    ``checkpoint_every`` and at the end.  Samples every ``sample_every``: D, FIK drag,
    energy, CFL; from ``stats_from`` on (default ``t_end / 2``) also the mean velocity
    and fluctuation profiles.  Raises :class:`Diverged` (the last checkpoint is kept) if
    the state stops being finite.  A tqdm bar shows the simulated time and the time left.
    """
    p = plant.params
    if p.ndim != 3:
        raise ValueError("spin_up is for 3D plants")
    if not t_end > 0:
        raise ValueError(f"t_end must be positive, got {t_end}")
    stats_from = 0.5 * t_end if stats_from is None else float(stats_from)
    nsample = max(1, int(round(sample_every / p.dt)))
    series = {k: [] for k in _SERIES}
    sums = {k: np.zeros((plant.batch, plant.ny)) for k in _PROFILES}
    n_stats = 0
    resumed = False
    if checkpoint is not None and Path(checkpoint).exists():
        meta, arrays = load_state(checkpoint, plant)
        for k in _SERIES:
            series[k] = list(arrays[k]) if k in arrays else []
        for k in _PROFILES:
            if "sum_" + k in arrays:
                sums[k] = np.array(arrays["sum_" + k])
        n_stats = int(meta.get("n_stats", 0))
        if float(meta.get("stats_from", stats_from)) != stats_from:
            raise ValueError(f"checkpoint {checkpoint} accumulated statistics from t={meta['stats_from']}, "
                             f"not {stats_from}")
        resumed = True
    else:
        plant.reset(*seeded_start(plant, seed, amplitude))

    def save():
        if checkpoint is None:
            return
        arrays = {k: np.asarray(v) for k, v in series.items()}
        arrays.update({"sum_" + k: v for k, v in sums.items()})
        save_state(checkpoint, plant, arrays, n_stats=n_stats, stats_from=stats_from, seed=seed,
                   amplitude=amplitude, t_end=t_end)

    def record():
        series["t"].append(float(plant.t[0]))
        series["drag"].append(plant.drag())
        series["fik"].append(plant.fik_drag())
        series["energy"].append(plant.kinetic_energy())
        series["cfl"].append(plant.cfl())

    if not resumed:
        record()
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=round(t_end, 6), initial=round(float(plant.t[0]), 6), unit="h/U_c",
                   desc=desc or f"spin-up Re={p.Re:g}", bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} "
                   "[{elapsed}<{remaining}]")
    wall0 = time.perf_counter()
    last_ck = float(plant.t[0])
    try:
        while plant.t[0] < t_end - 0.5 * p.dt:
            n = min(nsample, int(round((t_end - plant.t[0]) / p.dt)))
            plant.step(nsteps=n)
            if not plant.is_finite().all():
                raise Diverged(f"the channel diverged at t={plant.t[0]:.2f} (Re={p.Re}, grid {p.nx}x{p.ny}x{p.nz}, "
                               f"dt={p.dt}); the last checkpoint is kept")
            record()
            if plant.t[0] >= stats_from - 1e-9:
                prof = plant.fluctuation_profiles()
                sums["U"] += plant.mean_velocity()
                for k in ("uu", "vv", "ww", "uv"):
                    sums[k] += prof[k]
                n_stats += 1
            if bar is not None:
                bar.update(round(float(plant.t[0]) - bar.n, 6))
                bar.set_postfix(D=f"{series['drag'][-1].mean():.3f}")
            if plant.t[0] - last_ck >= checkpoint_every - 1e-9:
                save()
                last_ck = float(plant.t[0])
        save()
    finally:
        if bar is not None:
            bar.close()
    prof = {k: v / max(n_stats, 1) for k, v in sums.items()} if n_stats else {}
    return SpinUp(params=p, t=np.asarray(series["t"]), drag=np.asarray(series["drag"]),
                  fik=np.asarray(series["fik"]), energy=np.asarray(series["energy"]),
                  cfl=np.asarray(series["cfl"]), stats_from=stats_from, n_stats=n_stats,
                  profiles=prof, y=plant.y.copy(), wall_s=time.perf_counter() - wall0)
