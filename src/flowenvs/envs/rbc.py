"""Gymnasium environments: suppress Rayleigh-Benard convection with a lower-wall heater.

Thin adapters around :class:`flowenvs.physics.rbc.RBCPlant` (Or & Speyer's problem):
the agent sets the lower-wall temperature perturbation ``theta_c(x[, y])`` and reads
theta on three horizontal sensor planes; the goal is the conduction state, Nu = 1.

Units are those of docs/units.md: length d (layer depth), time d^2/kappa (thermal
diffusion time), temperature Delta T.  ``Ra`` is based on the layer depth d.

Every environment has a batched twin, a :class:`gymnasium.vector.VectorEnv` that
steps ``num_envs`` plants in one solver call (one ``RBCPlant(batch=num_envs)``), with
Gymnasium 1.x next-step autoreset::

    envs = gym.make_vec("RBCSuppress-v0", num_envs=8, vectorization_mode="vector_entry_point")

``RBCLinear-v0`` is the exact discrete-time linear twin (``linear=True``: the DNS's own
linear step), with the quadratic (LQR) reward and a random combination of the growing
eigenmodes as its start; the config fields ``linear``, ``reward``, ``initial_state`` and
``init_amplitude`` work on every RBC env.

The single env and its vector twin share all task logic (:class:`_RBCTask`), so member
``i`` of a vector env reset with ``seed=s`` follows the same trajectory as a single env
reset with ``seed=s + i`` (as with :class:`gymnasium.vector.SyncVectorEnv`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
from gymnasium.error import ResetNeeded

from ..core import ChebyshevGrid
from ..physics.rbc import (
    RBCParams,
    RBCPlant,
    TAIL_MAX,
    RollState,
    check_rayleigh,
    developed_state,
    preset_for,
    resolution_check,
    steady_rolls,
    wtheta_system,
)
from .base import TaskEnv, TaskVectorEnv, _check_int, _check_real, _wrap

__all__ = [
    "RBCSuppressConfig",
    "RBCSuppress3DConfig",
    "RBCLinearConfig",
    "RBCSuppressEnv",
    "RBCSuppress3DEnv",
    "RBCLinearEnv",
    "RBCSuppressVectorEnv",
    "RBCSuppress3DVectorEnv",
    "RBCLinearVectorEnv",
    "ROLL_PAIRS",
    "REWARDS",
    "INITIAL_STATES",
    "RA_ROLLS_MAX",
    "ResolutionWarning",
    "prepare",
]

ROLL_PAIRS = 3
"""Roll pairs per box in the initial state: steady rolls of wavenumber ``3 alpha_x``."""

REWARDS = ("nusselt", "quadratic")
"""Reward definitions (config field ``reward``); see the Rewards section of the env docs."""

INITIAL_STATES = ("rolls", "modes", "developed")
"""Initial states (config field ``initial_state``); see the Starting State section."""

RA_ROLLS_MAX = {2: 3.0e4, 3: 3.0e4}
"""Largest Ra whose default start is the steady rolls (``initial_state=None``); above it
the default start is a developed state from a seeded spin-up (docs/convection-presets.md)."""


class ResolutionWarning(UserWarning):
    """A user-set grid fails a resolution measure for its Ra (docs/convection-presets.md);
    issued once per process for each (env, grid, Ra, Pr, alpha_x)."""


_WARNED: set = set()

RANDOMIZABLE = ("Ra", "Pr", "actuator_lag")
"""Keys of the config field ``randomize``: parameters drawn per episode from a seeded
uniform distribution (docs/robustness-env.md)."""

_OWN_PARAMS = ("Ra", "Pr", "alpha_x", "alpha_y", "nx", "ny", "nz", "dt", "scheme", "sensor_heights")


# ----------------------------------------------------------------------------- config
def _check_schedule(sched) -> tuple:
    """``ra_schedule``: ``((t_1, Ra_1), (t_2, Ra_2), ...)`` with 0 < t_1 < t_2 < ... and Ra_i > 0."""
    try:
        pairs = tuple((float(t), float(r)) for t, r in sched)
    except (TypeError, ValueError):
        raise ValueError(f"ra_schedule must be a sequence of (time, Ra) pairs, got {sched!r}") from None
    for t, r in pairs:
        if not (math.isfinite(t) and t > 0 and math.isfinite(r) and r > 0):
            raise ValueError(f"ra_schedule needs times > 0 and Ra > 0, got {sched!r}")
    if any(b[0] <= a[0] for a, b in zip(pairs, pairs[1:])):
        raise ValueError(f"ra_schedule times must increase, got {sched!r}")
    return pairs


def _check_randomize(spec) -> tuple:
    """``randomize``: a mapping (or a tuple of pairs) ``{name: (lo, hi)}`` with names in
    :data:`RANDOMIZABLE`, ``lo <= hi`` finite; returned as a sorted tuple of
    ``(name, (lo, hi))`` pairs (hashable, as a frozen config needs)."""
    if spec is None:
        return ()
    try:
        items = dict(spec).items()
    except (TypeError, ValueError):
        raise ValueError(f"randomize must be a mapping {{name: (lo, hi)}}, got {spec!r}") from None
    out = []
    for name, rng in items:
        if name not in RANDOMIZABLE:
            raise ValueError(f"randomize: unknown parameter {name!r}; allowed: {RANDOMIZABLE}")
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError):
            raise ValueError(f"randomize[{name!r}] must be a pair (lo, hi), got {rng!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise ValueError(f"randomize[{name!r}] must be finite with lo <= hi, got {rng!r}")
        if name in ("Ra", "Pr") and lo <= 0:
            raise ValueError(f"randomize[{name!r}] must be positive, got {rng!r}")
        if name == "actuator_lag" and lo < 0:
            raise ValueError(f"randomize['actuator_lag'] must be non-negative, got {rng!r}")
        out.append((name, (lo, hi)))
    return tuple(sorted(out))


def _check_height_error(err, heights) -> float | tuple:
    """``sensor_height_error``: a std ``sigma >= 0`` (offsets drawn per episode) or one fixed
    offset per sensor plane; the planes must stay inside (0, 1) (for a std: within 5 sigma)."""
    hs = np.asarray(heights, dtype=float)
    if np.ndim(err) == 0:
        try:
            sigma = float(err)
        except (TypeError, ValueError):
            raise ValueError(
                f"sensor_height_error must be a std (float) or one offset per plane, got {err!r}"
            ) from None
        if not (math.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"sensor_height_error (a std) must be non-negative and finite, got {err!r}")
        if sigma > 0 and (np.any(hs - 5 * sigma <= 0) or np.any(hs + 5 * sigma >= 1)):
            raise ValueError(
                f"sensor_height_error={sigma}: the planes {tuple(hs)} +- 5 sigma must stay inside (0, 1)"
            )
        return sigma
    try:
        off = np.asarray(err, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"sensor_height_error must be a std (float) or one offset per plane, got {err!r}") from None
    if off.shape != hs.shape or not np.all(np.isfinite(off)):
        raise ValueError(
            f"sensor_height_error as offsets needs {hs.size} finite values (one per plane), got {err!r}"
        )
    if np.any(hs + off <= 0) or np.any(hs + off >= 1):
        raise ValueError(f"sensor_height_error={tuple(off)} moves a plane of {tuple(hs)} out of (0, 1)")
    return tuple(float(v) for v in off)


def _check_plant_kwargs(kw) -> tuple:
    """``plant_kwargs``: extra :class:`RBCParams` fields (e.g. wall properties), as a sorted
    tuple of ``(name, value)`` pairs; the env's own fields must be set directly."""
    if kw is None:
        return ()
    try:
        items = dict(kw).items()
    except (TypeError, ValueError):
        raise ValueError(f"plant_kwargs must be a mapping of RBCParams fields, got {kw!r}") from None
    for k, _ in items:
        if k in _OWN_PARAMS:
            raise ValueError(f"plant_kwargs: set {k!r} as an env argument, not in plant_kwargs")
    return tuple(sorted(items))


@dataclass(frozen=True)
class RBCSuppressConfig:
    """Parameters of ``RBCSuppress-v0`` (2D), validated at construction.

    Every field is a keyword argument of the env; unknown names raise ``TypeError`` and
    invalid values a ``ValueError`` naming the field.  See :class:`RBCSuppressEnv` for
    the meaning and units of each field.  ``n_act`` / ``n_obs`` of ``None`` resolve to
    32 (2D) or ``min(32, nx, ny)`` (3D).
    """

    Ra: float = 1.0e4
    Pr: float = 7.0
    alpha_x: float = 1.0
    nx: int | None = None
    nz: int | None = None
    dt: float | None = None
    scheme: str = "sbdf2"
    sensor_heights: tuple = (0.2, 0.5, 0.8)
    control_interval: int | None = None
    episode_time: float | None = None
    theta_max: float = 1.5
    n_act: int | None = None
    n_obs: int | None = None
    control_penalty: float = 1.0e-2
    noise: float = 1.0e-6
    zero_mean_action: bool = True
    max_theta_rms: float = 10.0
    linear: bool = False
    reward: str = "nusselt"
    initial_state: str | None = None
    init_amplitude: float = 1.0e-2
    ra_schedule: tuple = ()
    random_phase: bool = True
    actuator_lag: float = 0.0
    sensor_noise: float = 0.0
    sensor_height_error: float | tuple = 0.0
    randomize: tuple | dict | None = ()
    plant_kwargs: tuple | dict | None = ()
    spinup_time: float | None = None
    spinup_seed: int = 0

    ndim: ClassVar[int] = 2

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("plant_kwargs", _check_plant_kwargs(self.plant_kwargs))
        self._resolve_preset()
        # the plant validates Ra, Pr, alpha, grid, dt, scheme and sensor heights
        try:
            p = self.params
        except TypeError as e:  # an unknown RBCParams field in plant_kwargs
            raise ValueError(f"plant_kwargs: {e}") from None
        set_("sensor_heights", p.sensor_heights)
        if not self.linear:
            check_rayleigh(self.Ra, self.ndim)
        for k in ("Ra", "Pr", "alpha_x", "dt"):
            set_(k, float(getattr(self, k)))
        for k in ("nx", "nz"):
            set_(k, int(getattr(self, k)))
        set_("control_interval", _check_int("control_interval", self.control_interval, 1))
        set_("episode_time", _check_real("episode_time", self.episode_time, positive=True))
        set_("theta_max", _check_real("theta_max", self.theta_max, positive=True))
        set_("control_penalty", _check_real("control_penalty", self.control_penalty, nonneg=True))
        set_("noise", _check_real("noise", self.noise, nonneg=True))
        set_("max_theta_rms", _check_real("max_theta_rms", self.max_theta_rms, positive=True))
        if not isinstance(self.zero_mean_action, (bool, np.bool_)):
            raise ValueError(f"zero_mean_action must be a bool, got {self.zero_mean_action!r}")
        set_("zero_mean_action", bool(self.zero_mean_action))
        for k in ("linear", "random_phase"):
            if not isinstance(getattr(self, k), (bool, np.bool_)):
                raise ValueError(f"{k} must be a bool, got {getattr(self, k)!r}")
            set_(k, bool(getattr(self, k)))
        if self.reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {self.reward!r}")
        if self.linear and self.reward == "nusselt":
            raise ValueError(
                "reward='nusselt' is constant on the linear plant (linear=True keeps the mean "
                "temperature profile, hence Nu = 1): use reward='quadratic'"
            )
        if self.initial_state is None:
            if self.linear:
                set_("initial_state", "modes")
            else:
                set_("initial_state", "rolls" if self.Ra <= RA_ROLLS_MAX[self.ndim] else "developed")
        if self.initial_state not in INITIAL_STATES:
            raise ValueError(f"initial_state must be None or one of {INITIAL_STATES}, got {self.initial_state!r}")
        if self.linear and self.initial_state in ("rolls", "developed"):
            raise ValueError(
                f"initial_state={self.initial_state!r} needs the nonlinear plant (it is no state of "
                "linear=True): use initial_state='modes'"
            )
        if self.spinup_time is not None:
            set_("spinup_time", _check_real("spinup_time", self.spinup_time, positive=True))
        set_("spinup_seed", _check_int("spinup_seed", self.spinup_seed, 0))
        set_("init_amplitude", _check_real("init_amplitude", self.init_amplitude, positive=True))
        set_("ra_schedule", _check_schedule(self.ra_schedule))
        set_("actuator_lag", _check_real("actuator_lag", self.actuator_lag, nonneg=True))
        set_("sensor_noise", _check_real("sensor_noise", self.sensor_noise, nonneg=True))
        set_("sensor_height_error", _check_height_error(self.sensor_height_error, p.sensor_heights))
        set_("randomize", _check_randomize(self.randomize))
        rnd = dict(self.randomize)
        if "actuator_lag" in rnd and self.actuator_lag > 0:
            raise ValueError("give actuator_lag or randomize['actuator_lag'], not both")
        if ("Ra" in rnd or "Pr" in rnd) and self.ra_schedule:
            raise ValueError("randomize of Ra or Pr cannot be combined with ra_schedule")
        if not self.linear:
            if "Ra" in rnd:
                check_rayleigh(rnd["Ra"][1], self.ndim, "randomize['Ra'] upper bound")
            for t, r in self.ra_schedule:
                check_rayleigh(r, self.ndim, f"ra_schedule Ra at t={t:g}")
        if self.initial_state == "developed" and ("Ra" in rnd or "Pr" in rnd or self.ra_schedule):
            lo_hi = {k: v for k, v in rnd.items() if k in ("Ra", "Pr")}
            if any(lo != hi for lo, hi in lo_hi.values()):
                raise ValueError(
                    "initial_state='developed' with an interval of randomize['Ra'/'Pr'] would spin up a state "
                    "per episode; use lo == hi, or initial_state='rolls' at Ra <= "
                    f"{RA_ROLLS_MAX[self.ndim]:g}"
                )
        if self._user_grid and not self.linear:
            bad = resolution_check(p)
            key = (type(self).__name__, self._grid_text(), self.Ra, self.Pr, self.alpha_x)
            if bad and key not in _WARNED:  # once per grid and Ra (envs rebuilt from a spec, vector members)
                _WARNED.add(key)
                warnings.warn(
                    f"{type(self).__name__}: the grid {self._grid_text()} is too coarse for Ra={self.Ra:g}: "
                    + "; ".join(bad) + " (docs/convection-presets.md)",
                    ResolutionWarning, stacklevel=4,
                )
        default_n = 32 if self.ndim == 2 else min(32, p.nx, p.ny)
        for k in ("n_act", "n_obs"):
            v = getattr(self, k)
            set_(k, default_n if v is None else _check_int(k, v, 4, even=True))
        if self.n_steps < 1:
            raise ValueError(
                f"episode_time={self.episode_time} is shorter than one env step "
                f"(control_interval * dt = {self.control_dt})"
            )

    # ---------------------------------------------------------------- presets
    def _resolve_preset(self) -> None:
        """Fill ``nx``, ``nz`` (``ny``), ``dt``, ``control_interval``, ``episode_time`` left
        ``None`` from :func:`~flowenvs.physics.rbc.preset_for` at the config's Ra and Pr (the
        linear plant: the first row, today's defaults, whatever Ra).  Records whether the user
        set the grid (``_user_grid``: the resolution check then warns)."""
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        grid_keys = ("nx", "nz") + (("ny",) if self.ndim == 3 else ())
        set_("_user_grid", any(getattr(self, k) is not None for k in grid_keys))
        need = [k for k in grid_keys + ("dt", "control_interval", "episode_time") if getattr(self, k) is None]
        if not need:
            return
        try:
            Ra, Pr = float(self.Ra), float(self.Pr)
            ax = float(self.alpha_x)
            ay = float(self.alpha_y) if self.ndim == 3 else None
        except (TypeError, ValueError):
            raise ValueError(f"Ra, Pr and alpha must be numbers, got Ra={self.Ra!r}, Pr={self.Pr!r}") from None
        for k, v in (("Ra", Ra), ("Pr", Pr), ("alpha_x", ax)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{k} must be positive and finite, got {v!r}")
        if self.linear:
            pre = preset_for(min(Ra, 1.0e4), self.ndim, 7.0)
        else:
            check_rayleigh(Ra, self.ndim)
            Ly = 2 * math.pi / ay if ay and ay > 0 else None
            pre = preset_for(Ra, self.ndim, Pr, 2 * math.pi / ax, Ly)
        for k in need:
            if k == "episode_time":
                dt = self.dt if self.dt is not None else pre["dt"]
                ci = self.control_interval if self.control_interval is not None else pre["control_interval"]
                user_step = self.dt is not None or self.control_interval is not None
                try:
                    v = pre["row"].episode_steps * int(ci) * float(dt) if user_step else pre["episode_time"]
                except (TypeError, ValueError):
                    v = pre["episode_time"]  # a bad dt / control_interval is reported below
                set_(k, v)
            elif k == "ny":
                set_(k, self.nx if self.nx is not None else pre["ny"])
            else:
                set_(k, pre[k])

    def _grid_text(self) -> str:
        g = f"{self.nx} x {self.nz}" if self.ndim == 2 else f"{self.nx} x {self.ny} x {self.nz}"
        return g + (" (nx x nz)" if self.ndim == 2 else " (nx x ny x nz)")

    # ---------------------------------------------------------------- derived
    @property
    def params(self) -> RBCParams:
        """The plant's :class:`RBCParams`."""
        return RBCParams(
            Ra=self.Ra, Pr=self.Pr, alpha_x=self.alpha_x, nx=self.nx, nz=self.nz,
            dt=self.dt, scheme=self.scheme, sensor_heights=self.sensor_heights, **dict(self.plant_kwargs),
        )

    @property
    def control_dt(self) -> float:
        """Time per env step, ``control_interval * dt`` (diffusion times)."""
        return self.control_interval * self.dt

    @property
    def n_steps(self) -> int:
        """Env steps per episode, ``round(episode_time / control_dt)``."""
        return int(round(self.episode_time / self.control_dt))

    @property
    def observation_bound(self) -> float:
        """Bound of the observation box, ``2 (1 + theta_max_eff)``: twice the maximum-principle
        bound ``|theta| <= 1 + theta_max_eff`` (``theta_max_eff = theta_max``, or
        ``2 theta_max`` with ``zero_mean_action``).  A reading beyond it counts as divergence."""
        return 2.0 * (1.0 + self.theta_max * (2.0 if self.zero_mean_action else 1.0))

    @property
    def action_shape(self) -> tuple:
        return (self.n_act,) * (self.ndim - 1)

    @property
    def observation_shape(self) -> tuple:
        return (len(self.sensor_heights),) + (self.n_obs,) * (self.ndim - 1)

    @property
    def robust(self) -> bool:
        """Whether any robustness option is on (``actuator_lag``, ``sensor_noise``,
        ``sensor_height_error``, ``randomize``); all off by default."""
        return bool(
            self.actuator_lag > 0 or self.sensor_noise > 0 or self.randomize
            or (self.sensor_height_error != 0.0)
        )

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class RBCSuppress3DConfig(RBCSuppressConfig):
    """Parameters of ``RBCSuppress3D-v0``: as :class:`RBCSuppressConfig`, plus ``alpha_y``
    and ``ny`` (default ``ny = nx``), and smaller default grids (``nx = ny = 16, nz = 25``)."""

    alpha_y: float = 1.0
    ny: int | None = None

    ndim: ClassVar[int] = 3

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "alpha_y", float(self.alpha_y))
        object.__setattr__(self, "ny", int(self.ny))

    @property
    def params(self) -> RBCParams:
        return RBCParams(
            Ra=self.Ra, Pr=self.Pr, alpha_x=self.alpha_x, alpha_y=self.alpha_y, nx=self.nx,
            ny=self.ny, nz=self.nz, dt=self.dt, scheme=self.scheme, sensor_heights=self.sensor_heights,
            **dict(self.plant_kwargs),
        )


@dataclass(frozen=True)
class RBCLinearConfig(RBCSuppressConfig):
    """Parameters of ``RBCLinear-v0``, the exact discrete-time linear twin of
    ``RBCSuppress-v0``: the same fields, with ``linear=True`` (required),
    ``reward="quadratic"``, ``initial_state="modes"`` and a one-wavenumber default box
    that trains in seconds: ``alpha_x = 3`` (one roll pair, the wavenumber of
    RBCSuppress-v0's rolls), ``nx = 4`` (modes k = 0 and 3), ``nz = 17``,
    ``n_act = n_obs = 4``, ``episode_time = 0.05``, ``noise = 0``, ``max_theta_rms = 1``.
    ``nx=16, alpha_x=1, n_act=16, n_obs=16`` gives the full 2D box of RBCSuppress-v0
    (wavenumbers 1..7, all unstable at Ra = 1e4) on a small grid."""

    alpha_x: float = 3.0
    nx: int = 4
    nz: int = 17
    n_act: int | None = 4
    n_obs: int | None = 4
    episode_time: float = 0.05
    noise: float = 0.0
    max_theta_rms: float = 1.0
    linear: bool = True
    reward: str = "quadratic"

    def __post_init__(self):
        if self.linear is not True:
            raise ValueError(
                f"linear must be True for RBCLinear-v0 (the linear plant), got {self.linear!r}; "
                "use RBCSuppress-v0 for the nonlinear DNS"
            )
        super().__post_init__()


# ----------------------------------------------------------------------------- initial state
_ROLLS: dict = {}
_MODES: dict = {}


def _unstable_modes(plant: RBCPlant) -> tuple[np.ndarray, np.ndarray]:
    """Growing eigenmodes of the plant's own linearised (w, theta) operator (cached).

    For every active wavenumber with ``k > 0``, the eigenvectors of
    :meth:`~flowenvs.core.imex.BlockSystem.reduced` (the homogeneous boundary rows, i.e. no
    actuation) whose eigenvalue has a positive real part, as nodal ``[w | theta]`` vectors
    of unit 2-norm.  If no wavenumber grows (Ra below onset), the least-stable eigenvector
    of every wavenumber instead.  Returns ``(mode index, vector)`` arrays.
    """
    p = plant.params
    key = (p.Ra, p.Pr, p.alpha_x, p.alpha_y, p.nx, p.ny, p.nz)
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


def _initial_rolls(cfg: RBCSuppressConfig, Ra: float | None = None, Pr: float | None = None) -> RollState | None:
    """Steady rolls of ``ROLL_PAIRS`` pairs per box on the env's grid (cached), or ``None``
    when the conduction state is linearly stable at that wavenumber (no rolls exist).

    The roll solution uses exactly the x-modes the plant can hold (``nx_roll = 2
    ceil(nkx / 3)`` points per roll wavelength), so embedded it is a fixed point of the
    plant to round-off, not only of a finer grid.  ``Ra``, ``Pr``: the plant's values if
    they differ from the config's (a randomised or off-design plant).
    """
    Ra = cfg.Ra if Ra is None else float(Ra)
    Pr = cfg.Pr if Pr is None else float(Pr)
    alpha = ROLL_PAIRS * cfg.alpha_x
    nkx = cfg.nx // 2
    nx_roll = max(4, 2 * math.ceil(nkx / ROLL_PAIRS))
    pk = dict(cfg.plant_kwargs)
    wl, wu = pk.get("wall_lower"), pk.get("wall_upper")
    wl = None if wl is None else tuple(float(v) for v in wl)
    wu = None if wu is None else tuple(float(v) for v in wu)
    key = (Ra, Pr, alpha, cfg.nz, nx_roll) + (() if wl is None and wu is None else (wl, wu))
    if key not in _ROLLS:
        sys = wtheta_system(Ra, Pr, np.array([alpha**2]), ChebyshevGrid(cfg.nz, 0.0, 1.0), wl, wu)
        unstable = sys.eigenvalues(0)[0].real > 0
        _ROLLS[key] = _cached_rolls(Ra, Pr, alpha, cfg.nz, nx_roll, wl, wu) if unstable else None
    return _ROLLS[key]


ROLLS_VERSION = 1
"""Version of the on-disk roll entries (bump when steady_rolls' result changes)."""
_ROLLS_DISK_AFTER = 2.0
"""Rolls that took longer than this many CPU seconds to converge are kept on disk."""


def _rolls_spec(Ra, Pr, alpha, nz, nx, wl, wu) -> dict:
    return dict(version=ROLLS_VERSION, Ra=Ra, Pr=Pr, alpha=alpha, nz=nz, nx=nx, tol=1e-10,
                wall_lower=None if wl is None else list(wl), wall_upper=None if wu is None else list(wu))


def _cached_rolls(Ra, Pr, alpha, nz, nx, wl, wu, force_disk: bool = False) -> RollState:
    """:func:`steady_rolls` with a disk cache (:mod:`flowenvs.cache`, kind ``rbc-rolls``) for
    the slow ones (more than :data:`_ROLLS_DISK_AFTER` CPU seconds, or ``force_disk``).  A
    corrupt or stale entry is reported and recomputed."""
    import time

    from ..cache import cache_path
    from ..physics.rbc import load_npz_entry, save_npz_entry

    spec = _rolls_spec(Ra, Pr, alpha, nz, nx, wl, wu)
    path = cache_path("rbc-rolls", spec, create=False)
    got = load_npz_entry(path, spec, ("X",))
    if got is not None and got["X"].shape == (nx // 2, 2 * nz):
        m = got["meta"]
        return RollState(Ra=Ra, Pr=Pr, alpha=alpha, nx=nx, nz=nz, X=got["X"], nusselt=float(m["nusselt"]),
                         nusselt_walls=tuple(m["nusselt_walls"]), residual=float(m["residual"]))
    t0 = time.process_time()
    st = steady_rolls(Ra, Pr, alpha, nz=nz, nx=nx, wall_lower=wl, wall_upper=wu, progress=force_disk)
    if force_disk or time.process_time() - t0 > _ROLLS_DISK_AFTER:
        save_npz_entry(cache_path("rbc-rolls", spec, create=True), spec,
                       dict(nusselt=st.nusselt, nusselt_walls=list(st.nusselt_walls), residual=st.residual), X=st.X)
    return st


def _developed(cfg: RBCSuppressConfig, Ra: float | None = None, Pr: float | None = None, progress: bool = True):
    """The developed start of ``cfg`` (spin-up of the plant's own parameters, cached)."""
    p = cfg.params
    if Ra is not None or Pr is not None:
        p = p.replace(Ra=p.Ra if Ra is None else float(Ra), Pr=p.Pr if Pr is None else float(Pr))
    return developed_state(p, cfg.spinup_time, cfg.spinup_seed, progress=progress)


def prepare(env_id: str, progress: bool = True, **config_kw):
    """Build the initial state of ``env_id`` with ``config_kw`` ahead of use and return the
    path of its cache file (``flowenvs prepare``).

    For a developed start (``initial_state="developed"``, the default above
    :data:`RA_ROLLS_MAX`) this runs (or finds) the spin-up; for a roll start it converges
    the rolls and stores them on disk too; a start with nothing to build (``"modes"``, or
    no rolls below onset) returns ``None``.  ``config_kw`` are the env's keyword arguments.
    """
    import gymnasium as gym

    spec = gym.spec(env_id)
    ep = spec.entry_point
    cls = ep if not isinstance(ep, str) else getattr(__import__(ep.split(":")[0], fromlist=["_"]), ep.split(":")[1])
    config_class = getattr(cls, "config_class", None)
    if config_class is None or not issubclass(config_class, RBCSuppressConfig):
        raise ValueError(f"prepare: {env_id} is not a convection env (RBCSuppress-v0, RBCSuppress3D-v0, ...)")
    cfg = config_class(**{**dict(spec.kwargs), **config_kw})
    rnd = dict(cfg.randomize)
    Ra = rnd["Ra"][0] if "Ra" in rnd else None
    Pr = rnd["Pr"][0] if "Pr" in rnd else None
    if cfg.initial_state == "developed":
        return _developed(cfg, Ra, Pr, progress=progress).path
    if cfg.initial_state == "rolls":
        Ra = cfg.Ra if Ra is None else Ra
        Pr = cfg.Pr if Pr is None else Pr
        alpha = ROLL_PAIRS * cfg.alpha_x
        nx_roll = max(4, 2 * math.ceil((cfg.nx // 2) / ROLL_PAIRS))
        pk = dict(cfg.plant_kwargs)
        wl, wu = pk.get("wall_lower"), pk.get("wall_upper")
        wl = None if wl is None else tuple(float(v) for v in wl)
        wu = None if wu is None else tuple(float(v) for v in wu)
        sys = wtheta_system(Ra, Pr, np.array([alpha**2]), ChebyshevGrid(cfg.nz, 0.0, 1.0), wl, wu)
        if not sys.eigenvalues(0)[0].real > 0:
            return None
        from ..cache import cache_path

        _cached_rolls(Ra, Pr, alpha, cfg.nz, nx_roll, wl, wu, force_disk=True)
        return cache_path("rbc-rolls", _rolls_spec(Ra, Pr, alpha, cfg.nz, nx_roll, wl, wu), create=False)
    return None


# ----------------------------------------------------------------------------- task logic
class _RBCTask:
    """Batched task logic (actions, observations, reward, episode ends) for B plants.

    Shared by the single env (B = 1) and the vector env (B = num_envs).
    """

    def __init__(self, config: RBCSuppressConfig, batch: int):
        self.config = cfg = config
        self.params = cfg.params
        self.batch = batch
        self.n_steps = cfg.n_steps
        rnd = dict(cfg.randomize)
        # a fixed off-design plant (randomize with lo == hi) is built once; an interval of
        # Ra or Pr rebuilds the plant at every reset (single envs only)
        plant_params = self.params
        self._redraw_plant = False
        for k in ("Ra", "Pr"):
            if k in rnd:
                lo, hi = rnd[k]
                if lo == hi:
                    plant_params = plant_params.replace(**{k: lo})
                elif batch != 1:
                    raise ValueError(
                        f"randomize[{k!r}] with lo < hi needs a single env: the members of a vector env share "
                        f"one plant, hence one {k} (use gym.make_vec(..., vectorization_mode='sync'), or lo == hi)"
                    )
                else:
                    self._redraw_plant = True
        self.plant = RBCPlant(plant_params, batch=batch, linear=cfg.linear)
        self._plants = {(plant_params.Ra, plant_params.Pr): self.plant}
        self._setup_start()
        p = self.plant
        self.steps = np.zeros(batch, dtype=int)
        self.last_obs = np.zeros((batch,) + cfg.observation_shape, dtype=np.float32)
        self._spatial = tuple(range(1, cfg.ndim))  # horizontal axes of a batched action
        if cfg.ra_schedule and batch != 1:
            raise ValueError("ra_schedule needs a single env (all members of a vector env share one Ra)")
        self._ra_next = 0  # index of the next pending Ra step
        self._interior = np.ones(p.nz, dtype=bool)
        self._interior[[p.cheb.lower, p.cheb.upper]] = False
        # robustness options (docs/robustness-env.md): per-member realised values
        self.robust = cfg.robust
        self._lagged = cfg.actuator_lag > 0 or "actuator_lag" in rnd
        self._height_mode = cfg.sensor_height_error != 0.0
        nplanes = len(cfg.sensor_heights)
        self.real_lag = np.full(batch, cfg.actuator_lag)
        self.real_noise = np.full(batch, cfg.sensor_noise)
        self.real_heights = np.tile(np.asarray(cfg.sensor_heights, dtype=float), (batch, 1))
        if isinstance(cfg.sensor_height_error, tuple):
            self.real_heights += np.asarray(cfg.sensor_height_error)
        self._P = None
        if self._height_mode:
            self._P = np.stack([p.cheb.interpolation_matrix(h) for h in self.real_heights])
        self._noise_seed = np.zeros(batch, dtype=np.uint64)
        self.command_rms = np.zeros(batch)
        assert self.real_heights.shape == (batch, nplanes)

    def _setup_start(self) -> None:
        """The initial-state data of the plant's (Ra, Pr): rolls (or the growing modes),
        their Nusselt number and theta energy, and the divergence cost."""
        cfg, p = self.config, self.plant
        Ra, Pr = p.params.Ra, p.params.Pr
        self.rolls = _initial_rolls(cfg, Ra, Pr) if cfg.initial_state == "rolls" else None
        self.developed = _developed(cfg, Ra, Pr) if cfg.initial_state == "developed" else None
        if self.developed is not None:
            d = self.developed
            self._X0, self._Y0 = d.X.copy(), (None if d.Y is None else d.Y.copy())
            self.nu0 = d.nusselt_mean
            worst = max(d.tails.values()) if d.tails else 0.0
            key = ("tails", cfg._grid_text(), Ra, Pr, cfg.alpha_x)
            if worst > TAIL_MAX and key not in _WARNED:
                _WARNED.add(key)
                warnings.warn(
                    f"the developed start on {cfg._grid_text()} at Ra={Ra:g} is under-resolved by the spectral "
                    f"tails measure: {', '.join(f'{k} {v:.1e}' for k, v in d.tails.items())} (last coefficients "
                    f"over the peak; need < {TAIL_MAX:g}; docs/convection-presets.md)",
                    ResolutionWarning, stacklevel=2,
                )
        elif self.rolls is None:
            self._X0 = np.zeros((p.n_modes, 2 * p.nz), dtype=complex)
            self._Y0 = np.zeros((p.n_modes, p.nz), dtype=complex) if self.params.ndim == 3 else None
            self.nu0 = 1.0
        else:
            self._X0, self._Y0 = self.rolls.embed(p, along="x")
            self.nu0 = self.rolls.nusselt
        # the rolls turned to vary in y (3D, square boxes only): the other orientation a
        # random start may draw
        self._XY0_y = None
        if self.rolls is not None and self.params.ndim == 3 and cfg.random_phase:
            q = self.params
            if q.nx == q.ny and q.alpha_x == q.alpha_y:
                self._XY0_y = self.rolls.embed(p, along="y")
        if cfg.initial_state == "modes":
            self._modes = _unstable_modes(p)
            self.energy0 = cfg.init_amplitude**2
        else:
            self._modes = None
            rolls = self.rolls is not None or self.developed is not None
            self.energy0 = float(self._theta_ms(self._X0[:, p.nz:])) if rolls else cfg.init_amplitude**2
        if cfg.reward == "nusselt":
            self.divergence_cost = max(1.0, self.nu0 - 1.0)
        else:
            self.divergence_cost = max(1.0, cfg.max_theta_rms**2 / self.energy0)

    # ---------------------------------------------------------------- state
    def initial_state(self, rng: np.random.Generator):
        """Steady rolls (``initial_state="rolls"``) or a random combination of the growing
        eigenmodes (``"modes"``, see :meth:`random_modes`), plus Gaussian noise of std
        ``noise`` on theta at every interior grid node, projected onto the resolved Fourier
        modes (so Hermitian symmetry and the boundary rows hold)."""
        p, cfg = self.plant, self.config
        if self._modes is None:
            X, Y = self._X0, self._Y0
            if (self.rolls is not None or self.developed is not None) and cfg.random_phase:
                X, Y = self.shifted_rolls(rng)
            X = X.copy()
        else:
            X = self.random_modes(rng)
            Y = self._Y0
        if cfg.noise > 0 or self._modes is None:  # the roll start always draws (stream kept)
            grid = p.fourier.n
            f = np.zeros(grid + (p.nz,))
            f[..., self._interior] = cfg.noise * rng.standard_normal(grid + (int(self._interior.sum()),))
            X[:, p.nz:] += p.fourier.to_spectral(f, padded=False).reshape(p.n_modes, p.nz)
        Y = None if Y is None else Y.copy()
        return X, Y

    def shifted_rolls(self, rng: np.random.Generator):
        """The steady rolls shifted by a random distance drawn uniformly over the box in
        every horizontal direction (and, in a square 3D box, turned to vary in y with
        probability 1/2): ``f(x) -> f(x - s)``, i.e. every Fourier mode times
        ``exp(-i (k_x s_x + k_y s_y))``.  The draws come first from ``rng``."""
        p = self.plant
        f = p.fourier
        X, Y = self._X0, self._Y0
        if self._XY0_y is not None and rng.random() < 0.5:
            X, Y = self._XY0_y
        sx = rng.uniform(0.0, 2.0 * np.pi / self.params.alpha_x)
        phase = f.KX * sx
        if self.params.ndim == 3:
            sy = rng.uniform(0.0, 2.0 * np.pi / self.params.alpha_y)
            phase = phase + f.KY * sy
        rot = np.exp(-1j * phase).reshape(-1, 1)
        return X * rot, (None if Y is None else Y * rot)

    def random_modes(self, rng: np.random.Generator) -> np.ndarray:
        """``sum_j c_j v_j`` over the growing eigenmodes ``v_j`` of :func:`_unstable_modes`,
        with independent complex standard normal ``c_j`` (random amplitudes and phases),
        made real-valued in physical space and scaled to a volume rms of theta equal to
        ``init_amplitude``."""
        p, cfg = self.plant, self.config
        idx, vec = self._modes
        c = rng.standard_normal(len(idx)) + 1j * rng.standard_normal(len(idx))
        X = np.zeros((p.n_modes, 2 * p.nz), dtype=complex)
        np.add.at(X, idx, c[:, None] * vec)
        if self.params.ndim == 3:  # the kx = 0 column must be Hermitian in ky: project
            f = p.fourier.to_physical(p.spectral(X[None]), padded=False)
            X = p.flat(p.fourier.to_spectral(f, padded=False))[0]
        X *= cfg.init_amplitude / np.sqrt(self._theta_ms(X[:, p.nz:]))
        return X

    def _theta_ms(self, th: np.ndarray) -> float:
        """Volume mean of theta^2 of one member's flat spectral theta ``(modes, nz)``."""
        p = self.plant
        return float(p.cheb.integrate(p.fourier.mean_square(p.spectral(th[None])))[0])

    def reset_member(self, i: int, rng: np.random.Generator):
        if self.config.ra_schedule:  # back to the configured Ra
            if self.plant.params.Ra != self.config.Ra:
                self.plant.set_rayleigh(self.config.Ra)
            self._ra_next = 0
        if self.robust:
            self._draw_mismatch(i, rng)
        X, Y = self.initial_state(rng)
        self.restore_member(i, X, Y)
        return X, Y

    # ---------------------------------------------------------------- robustness
    def _draw_mismatch(self, i: int, rng: np.random.Generator) -> None:
        """Draw member ``i``'s realised mismatch for the episode (docs/robustness-env.md).

        The draws come from a child generator spawned from ``rng``'s seed sequence
        (``rng.spawn(1)``), which does not advance ``rng`` itself: the initial state (roll
        phase, noise) of a seed is the same with and without the robustness options.  Order
        of the draws: Ra, Pr, actuator_lag (each uniform on its ``randomize`` interval),
        the sensor-plane offsets (Gaussian, std ``sensor_height_error``, redrawn in the
        rare case a plane leaves (0, 1)), the seed of the sensor noise.
        """
        cfg = self.config
        g = rng.spawn(1)[0]
        rnd = dict(cfg.randomize)
        vals = {}
        for k in ("Ra", "Pr", "actuator_lag"):
            if k in rnd:
                lo, hi = rnd[k]
                vals[k] = lo if lo == hi else float(g.uniform(lo, hi))
        if self._redraw_plant:  # batch 1: a plant at this episode's (Ra, Pr)
            Ra = vals.get("Ra", cfg.Ra)
            Pr = vals.get("Pr", cfg.Pr)
            if (Ra, Pr) != (self.plant.params.Ra, self.plant.params.Pr):
                plant = self._plants.get((Ra, Pr))
                if plant is None:
                    if len(self._plants) >= 8:  # keep a few (a finite set of values reuses them)
                        self._plants.pop(next(iter(self._plants)))
                    plant = RBCPlant(self.params.replace(Ra=Ra, Pr=Pr), batch=self.batch, linear=cfg.linear)
                    self._plants[(Ra, Pr)] = plant
                self.plant = plant
                self._setup_start()
        if "actuator_lag" in vals:
            self.real_lag[i] = vals["actuator_lag"]
        if isinstance(cfg.sensor_height_error, float) and cfg.sensor_height_error > 0:
            h0 = np.asarray(cfg.sensor_heights, dtype=float)
            while True:
                h = h0 + cfg.sensor_height_error * g.standard_normal(h0.size)
                if np.all((h > 0) & (h < 1)):
                    break
            self.real_heights[i] = h
            self._P[i] = self.plant.cheb.interpolation_matrix(h)
        if cfg.sensor_noise > 0:
            self._noise_seed[i] = g.integers(0, 2**63, dtype=np.uint64)

    def _noisy(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` plus the sensor noise of each member at its current step: Gaussian, std
        ``sensor_noise``, from a generator seeded by (the episode's noise seed, the step
        count), so a reading does not depend on how often it is taken; clipped to the box."""
        if not self.config.sensor_noise > 0:
            return obs
        out = obs.astype(np.float64)
        for i in range(self.batch):
            g = np.random.default_rng([int(self._noise_seed[i]), int(self.steps[i])])
            out[i] += self.real_noise[i] * g.standard_normal(obs.shape[1:])
        b = self.config.observation_bound
        return np.clip(out, -b, b).astype(np.float32)

    def restore_member(self, i: int, X, Y) -> None:
        """Put member ``i`` back at a state from :meth:`reset_member` (step count 0; the
        wall temperature, i.e. the actuator-lag state, back to 0)."""
        self.plant.set_member(i, X, Y)
        self.steps[i] = 0
        self.command_rms[i] = 0.0

    # ---------------------------------------------------------------- actions
    def parse_actions(self, actions, batched: bool):
        """Validate actions, clip to [-1, 1], scale to theta_c point values.

        Returns ``(values (B, *action_shape), clipped (B,) int)``.
        """
        cfg = self.config
        shape = ((self.batch,) if batched else ()) + cfg.action_shape
        try:
            a = np.asarray(actions)
        except Exception as e:  # ragged lists and such
            raise ValueError(f"action must be an array of shape {shape}: {e}") from None
        if a.dtype.kind not in "iuf":
            raise ValueError(f"action must hold real numbers, got dtype {a.dtype}")
        if a.shape != shape:
            raise ValueError(f"action must have shape {shape}, got {a.shape}")
        a = a.astype(np.float64).reshape((self.batch,) + cfg.action_shape)
        bad = ~np.isfinite(a)
        if bad.any():
            raise ValueError(
                f"action contains {int(np.isnan(a).sum())} NaN and {int(np.isinf(a).sum())} infinite entries"
            )
        clipped = np.count_nonzero(np.abs(a) > 1.0, axis=self._spatial)
        values = np.clip(a, -1.0, 1.0) * cfg.theta_max
        if cfg.zero_mean_action:
            values = values - values.mean(axis=self._spatial, keepdims=True)
        return values, clipped

    def advance(self, values):
        p = self.plant
        if self._lagged:
            self._advance_lagged(values)
        else:
            with np.errstate(all="ignore"):
                p.step(p.wall_from_values(values), self.config.control_interval)
        sched = self.config.ra_schedule
        while self._ra_next < len(sched) and p.t[0] >= sched[self._ra_next][0] - 1e-9 * self.config.dt:
            p.set_rayleigh(sched[self._ra_next][1])
            self._ra_next += 1

    def _advance_lagged(self, values) -> None:
        """One env step through the first-order actuator lag ``d theta_w/dt = (theta_cmd -
        theta_w) / tau_d``: per solver step ``theta_w <- a theta_w + (1 - a) theta_cmd``,
        ``a = exp(-dt / tau_d)`` (0 for tau_d = 0), the command held over the env step and
        the plant's step imposing the updated theta_w at its new time level.  The lag state
        theta_w is the plant's own wall value (``plant.wall``, reset with the member)."""
        p, cfg = self.plant, self.config
        cmd = np.asarray(p.wall_from_values(values)).reshape(self.batch, p.n_modes)
        tau = self.real_lag
        with np.errstate(divide="ignore", over="ignore"):
            a = np.where(tau > 0, np.exp(-cfg.dt / np.where(tau > 0, tau, 1.0)), 0.0)[:, None]
        ms = p.fourier.mean_square(p.spectral(cmd[:, :, None]))[..., 0]
        self.command_rms = np.sqrt(ms)
        with np.errstate(all="ignore"):
            for _ in range(cfg.control_interval):
                p.step(a * p.wall + (1.0 - a) * cmd, 1)

    # ---------------------------------------------------------------- outputs
    def _read(self) -> np.ndarray:
        """Noise-free sensor readings (float32), on the realised planes."""
        with np.errstate(all="ignore"):
            if self._P is None:
                return self.plant.sensors(self.config.n_obs).astype(np.float32)
            p = self.plant
            s = np.einsum("bmn,bpn->bpm", p.X[:, :, p.nz:], self._P)
            s = s.reshape(s.shape[:2] + p.mode_shape)
            size = (int(self.config.n_obs),) * p.fourier.ndim
            return p.fourier.values(s, size=size).astype(np.float32)

    def observe(self) -> np.ndarray:
        return self._noisy(self._read())

    def diagnostics(self) -> dict:
        p, cfg = self.plant, self.config
        with np.errstate(all="ignore"):
            nu = p.nusselt()
            d = dict(
                nu_lower=nu[:, 0], nu_upper=nu[:, 1], kinetic_energy=p.kinetic_energy(),
                control_norm=p.wall_rms(), time=p.t.copy(), cfl=p.cfl(), theta_rms=p.theta_rms(),
            )
            d["Ra"] = np.full(self.batch, p.params.Ra)
            d["diverged"] = ~p.is_finite() | ~(d["theta_rms"] <= cfg.max_theta_rms)
            if not cfg.linear:  # the linear plant has no advection, hence no CFL limit
                d["diverged"] |= ~(d["cfl"] <= 1.0)
            if cfg.reward == "nusselt":
                d["reward"] = -(0.5 * (nu[:, 0] + nu[:, 1]) - 1.0) - cfg.control_penalty * d["control_norm"] ** 2
            else:
                d["reward"] = -(d["theta_rms"] ** 2 + cfg.control_penalty * d["control_norm"] ** 2) / self.energy0
        return d

    def info(self, d: dict, i: int, clipped: int) -> dict:
        out = {k: float(d[k][i]) for k in ("nu_lower", "nu_upper", "kinetic_energy", "control_norm", "time", "cfl", "theta_rms")}
        out["Ra"] = float(d["Ra"][i])
        out["clipped"] = int(clipped)
        out["diverged"] = bool(d["diverged"][i])
        if self.robust:  # the realised mismatch of this episode
            out["Pr"] = float(self.plant.params.Pr)
            out["actuator_lag"] = float(self.real_lag[i])
            out["sensor_noise"] = float(self.real_noise[i])
            out["sensor_heights"] = self.real_heights[i].copy()
            if self._lagged:
                out["command_norm"] = float(self.command_rms[i])
        return out

    def finish(self, stepped: np.ndarray):
        """After :meth:`advance` (and re-setting any autoreset members): observations,
        rewards, terminated, truncated and diagnostics for all members.  Members not in
        ``stepped`` were just reset: reward 0, not done, their obs is the initial one."""
        self.steps[stepped] += 1
        d = self.diagnostics()
        diverged = stepped & d["diverged"]
        clean = self._read()
        with np.errstate(invalid="ignore"):
            outside = ~(np.abs(clean) <= self.config.observation_bound).reshape(self.batch, -1).all(axis=1)
        diverged |= stepped & outside
        obs = self._noisy(clean)
        d["diverged"] = diverged
        keep = ~diverged
        self.last_obs[keep] = obs[keep]
        reward = np.where(stepped, d["reward"], 0.0)
        # diverging ends the episode early: charge the rest of it at the uncontrolled rate
        left = self.n_steps - self.steps + 1
        reward = np.where(diverged, -self.divergence_cost * left, reward).astype(np.float64)
        terminated = diverged.copy()
        truncated = stepped & ~diverged & (self.steps >= self.n_steps)
        return self.last_obs.copy(), reward, terminated, truncated, d

    # ---------------------------------------------------------------- render
    def render_frame(self, i: int) -> np.ndarray:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        p, cfg = self.plant, self.config
        f = p.fourier
        z = p.cheb.z
        with np.errstate(all="ignore"):
            th = p.temperature_field()[i]  # ([ny,] nx, nz)
            T = th + (1.0 - z)
            wall = f.values(p.spectral(p.wall[:, :])[i : i + 1])[0]
            nu = p.nusselt()[i].mean()
        T = np.nan_to_num(T)
        wall = np.nan_to_num(wall)
        x = f.x
        fig = Figure(figsize=(6.4, 3.6), dpi=80)
        canvas = FigureCanvasAgg(fig)
        kw = dict(cmap="RdBu_r", vmin=0.0, vmax=1.0)
        if cfg.ndim == 2:
            gs = fig.add_gridspec(2, 1, height_ratios=(4, 1), hspace=0.08)
            ax = fig.add_subplot(gs[0])
            ax.pcolormesh(x, z, T.T, shading="gouraud", **kw)
            ax.set_ylabel("z")
            ax.set_xticks([])
            ax2 = fig.add_subplot(gs[1])
            ax2.plot(x, wall, "k-", lw=1)
            ax2.set_xlim(x[0], x[-1])
            ax2.set_ylim(-1.05 * cfg.theta_max, 1.05 * cfg.theta_max)
            ax2.set_ylabel(r"$\theta_c$")
            ax2.set_xlabel("x")
        else:
            y = f.y
            P = p.cheb.interpolation_matrix([0.5])[0]
            axa = fig.add_subplot(1, 2, 1)
            axa.pcolormesh(x, y, T @ P, shading="gouraud", **kw)
            axa.set_aspect("equal")
            axa.set_title("T at z = 0.5", fontsize=9)
            axa.set_xlabel("x")
            axa.set_ylabel("y")
            axb = fig.add_subplot(1, 2, 2)
            axb.pcolormesh(x, z, T[0].T, shading="gouraud", **kw)
            axb.set_title("T at y = 0", fontsize=9)
            axb.set_xlabel("x")
            axb.set_ylabel("z")
        fig.suptitle(f"t = {p.t[i]:.4f}   Nu = {nu:.4f}", fontsize=10)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


# ----------------------------------------------------------------------------- single envs
_DOC_COMMON = """
    ## Description

    A layer of fluid between no-slip walls at z = 0 and z = 1, periodic in x{y_text}, heated from
    below at Rayleigh number ``Ra`` (layer depth d; Ra_c = 1707.762) and Prandtl number ``Pr``.
    Pseudo-spectral DNS (Fourier{fourier_text} x Chebyshev, {scheme} IMEX) of the Boussinesq
    equations in units of d, d^2/kappa and Delta T (docs/units.md).  The actuator sets the
    lower-wall temperature perturbation ``theta_c`` (the upper wall stays at theta = 0);
    sensors read theta on horizontal planes.  Without control the layer convects in
    steady rolls (Nu = 2.60 at the 2D defaults); the task is to bring it back to the
    conduction state, Nu = 1 (Or & Speyer; the LQG of the seed does so in a few tenths of a
    diffusion time).

    {speed}

    ## Action Space

    ``Box(-1, 1, shape={act_shape}, float32)``: theta_c / theta_max at ``n_act`` evenly spaced
    points per direction{act_axes} of the lower wall, ``x_j = j Lx / n_act``.  The wall
    temperature applied is the band-limited (trigonometric) interpolant of these point values
    on the DNS grid (modes up to the smaller of the two Nyquist limits, the actuator's own
    Nyquist mode dropped), held constant over the env step (zero-order hold).  Entries outside
    [-1, 1] are clipped, and ``info["clipped"]`` counts them; NaN or infinite entries, and a
    wrong shape, raise ``ValueError``.

    The horizontal mean of theta_c: by default (``zero_mean_action=True``) the mean of the
    clipped, scaled point values is subtracted, so only the fluctuating part acts (point
    values then lie in [-2 theta_max, 2 theta_max]), as in the seed's suppression problem.
    With ``zero_mean_action=False`` the mean is applied too: it changes the temperature
    difference across the layer, hence the mean temperature profile and Nu at both walls.
    A uniform theta_c = c gives the conduction profile theta = c (1 - z) and Nu = 1 + c, and
    acts like an effective Rayleigh number Ra (1 + c): uniform cooling by
    c < -(1 - Ra_c / Ra) (c < -0.83 at Ra = 1e4) stops convection outright and gives Nu < 1,
    a positive reward that agents will find; that is why the mean is removed by default.

    ## Observation Space

    ``Box(-b, b, shape={obs_shape}, float32)``: theta (the perturbation of the conduction
    profile T = 1 - z, in units of Delta T) on the sensor planes ``z = sensor_heights``
    (default 0.2, 0.5, 0.8), at ``n_obs`` evenly spaced points per direction{obs_axes}.  The
    values are those of the field's Fourier series truncated to the sensor grid's Nyquist
    limit (an anti-aliased reading, not raw point samples when ``n_obs < nx``).
    ``T = 1 - z + theta`` obeys a maximum principle between the wall values 1 + theta_c and 0,
    so ``|theta| <= 1 + theta_max`` (``1 + 2 theta_max`` with ``zero_mean_action``); the box
    bound is twice that, ``b = 2 (1 + theta_max)`` (5 at the defaults), and a reading outside
    it counts as divergence, so every observation returned lies in the box.

    ## Rewards

    ``r = -(Nu - 1) - control_penalty * <theta_c^2>`` after each env step, with
    ``Nu = (Nu_lower + Nu_upper) / 2``, ``Nu_wall = 1 - d<theta>/dz`` at each wall (horizontal
    mean) and ``<theta_c^2>`` the wall mean square of the applied temperature
    (``info["control_norm"]**2``).  r = 0 at conduction with no control; about -1.6 for the
    uncontrolled rolls.  A diverging step (see Episode End) instead returns
    ``-max(1, Nu_0 - 1) * (steps left in the episode, this one included)``, Nu_0 the Nusselt
    number of the initial rolls: ending the episode by blowing up is never cheaper than
    leaving the rolls alone.

    With ``reward="quadratic"`` the reward is the (negated) LQR stage cost, scaled by the
    initial theta energy: ``r = -(<theta^2>_V + control_penalty * <theta_c^2>) / E_0``, with
    ``<theta^2>_V`` the volume mean of theta^2 (``info["theta_rms"]**2``) and ``E_0`` the
    ``<theta^2>_V`` of the initial state without the noise: ``init_amplitude**2`` for
    ``initial_state="modes"``, that of the rolls for ``"rolls"`` (``init_amplitude**2`` if
    there are none), so r is about -1 at the start with no control.  A diverging step then
    returns ``-max(1, max_theta_rms**2 / E_0)`` per step left (the cost of sitting on the
    divergence bound for the rest of the episode).  ``reward="nusselt"`` is rejected with
    ``linear=True``: the linear plant keeps the mean profile, so Nu = 1 throughout.

    ## Starting State

    Steady finite-amplitude 2D rolls, {rolls} roll pairs per box (wavenumber 3 alpha_x, roll
    axes{roll_axes}), converged on the plant's own x-modes (so they are a fixed point of the
    DNS to round-off; cached per parameters), shifted by a distance drawn from the seed
    (``random_phase=True``, the default: uniform over the box in every horizontal direction,
    and in a square 3D box turned to vary in y with probability 1/2), so that seeds give
    different starts and a policy must be a feedback law, not a replayed sequence; plus
    Gaussian noise of standard deviation
    ``noise`` on theta at every interior grid node, projected onto the resolved modes (the
    boundary rows and the Hermitian symmetry hold exactly).  If the conduction state is
    linearly stable at that wavenumber (Ra below onset) the start is conduction plus noise.

    With ``initial_state="developed"`` (the default above Ra = 3e4, where the steady rolls
    are no longer the state the layer settles in from a generic start): a developed
    convecting state, from a seeded spin-up of the env's own plant (conduction plus noise
    of std 1e-3, no control, ``spinup_time``, default 150 free-fall times), shifted by the
    seed's random distance as the rolls are, plus the ``noise``.  The spin-up is built once
    (tqdm bar) and kept in the user's cache directory (:mod:`flowenvs.cache`), keyed by
    every parameter that changes it; :func:`prepare` builds it ahead (``flowenvs
    prepare``).  ``initial_nusselt`` is then the time mean of Nu over its last third.

    With ``initial_state="modes"`` (the default with ``linear=True``): a random small
    perturbation of the conduction state made of the growing eigenmodes of the plant's own
    linearised operator (every resolved wavenumber k > 0 and every eigenvalue with positive
    real part; the least-stable mode of each wavenumber if none grows), each with an
    independent complex standard normal coefficient (random amplitude and phase), scaled to
    a volume rms of theta of ``init_amplitude`` (default 1e-2), plus the ``noise`` as above.
    ``linear=True`` with ``"rolls"`` is rejected (the rolls are no fixed point of the
    linear plant).

    ## Episode End

    - Truncation: after ``round(episode_time / (control_interval * dt))`` env steps (300 at
      the defaults, 0.6 diffusion times).
    - Termination (divergence): the state is not finite, or the advective CFL number
      ``info["cfl"]`` (local Chebyshev spacing) exceeds 1 (nonlinear plant only: the linear
      one has no advection), or the volume rms of theta exceeds
      ``max_theta_rms`` (default 10; the rolls have about 0.21), or a sensor reading leaves
      the observation box.  Then ``terminated=True``,
      ``info["diverged"]=True`` and the observation returned is the last finite one.

    Stepping a single env after its episode ended (or before reset) raises
    ``gymnasium.error.ResetNeeded``; the vector env autoresets (next step).

    ``info``: ``nu_lower``, ``nu_upper``, ``kinetic_energy`` (volume mean of |u|^2/2, in
    (kappa/d)^2), ``control_norm`` (rms of theta_c over the wall), ``time`` (diffusion times
    since reset), ``clipped``, ``cfl``, ``theta_rms``, ``diverged`` and ``Ra`` (the plant's
    Rayleigh number now; it changes only with ``ra_schedule``).

    ## Arguments

    - ``Ra`` (1e4): Rayleigh number, based on the layer depth.
    - ``Pr`` (7): Prandtl number.
    - ``alpha_x`` (1): fundamental wavenumber in x, ``Lx = 2 pi / alpha_x`` (units of d).{extra_args}
    - ``nx`` ({nx}){ny_text}: Fourier grid points (even, >= 4); ``nz`` ({nz}): Chebyshev nodes (>= 9).
    - ``dt`` (4e-4): solver time step (diffusion times); ``scheme`` ("sbdf2", or "cnab2",
      "ars443").
    - ``control_interval`` (5): solver steps per env step (the action is held over them).
    - ``episode_time`` (0.6): episode length in diffusion times.
    - The defaults of ``nx``{ny_text}, ``nz``, ``dt``, ``control_interval`` and
      ``episode_time`` (``None``) follow from ``Ra`` (and ``Pr``) by the preset table of
      docs/convection-presets.md (:data:`~flowenvs.physics.rbc.PRESETS_2D` /
      ``PRESETS_3D``); the values above are those of Ra <= 1.5e4.  Ra is limited to 1e6
      (2D) and 1e5 (3D) (``ValueError`` beyond).  A grid set by hand that fails a
      resolution measure for its Ra (:func:`~flowenvs.physics.rbc.resolution_check`: nodes
      in the thermal boundary layer, horizontal points per boundary-layer thickness) gets
      a :class:`ResolutionWarning` naming the measure.
    - ``spinup_time`` (None: 150 free-fall times ``1 / sqrt(Ra Pr)``), ``spinup_seed`` (0):
      the spin-up of the developed start (``initial_state="developed"``).
    - ``theta_max`` (1.5): theta_c for an action of +-1 (units of Delta T).
    - ``n_act`` ({n_def}), ``n_obs`` ({n_def}): actuator and sensor points per direction (even, >= 4).
    - ``sensor_heights`` ((0.2, 0.5, 0.8)): sensor planes, each in (0, 1).
    - ``control_penalty`` (1e-2): lambda in the reward.
    - ``noise`` (1e-6): std of the initial theta noise at each interior node.
    - ``zero_mean_action`` (True): remove the horizontal mean of theta_c.
    - ``max_theta_rms`` (10): divergence bound on the volume rms of theta.
    - ``linear`` (False): drop the nonlinear terms (``RBCPlant(..., linear=True)``: the
      DNS's own linear step, the exact discrete-time linear twin; see ``RBCLinear-v0``).
    - ``reward`` ("nusselt"): "nusselt" or "quadratic" (see Rewards).
    - ``initial_state`` (None): "rolls", "modes" or "developed" (see Starting State); None
      picks "rolls" for the nonlinear plant up to Ra = 3e4 (:data:`RA_ROLLS_MAX`),
      "developed" above, and "modes" for the linear one.
    - ``init_amplitude`` (1e-2): volume rms of theta of the "modes" start.
    - ``random_phase`` (True): draw the roll phase (and the 3D roll orientation) from the
      seed; False starts every seed from the same rolls (only the noise differs).
    - ``ra_schedule`` (()): step changes of the Rayleigh number during an episode,
      ``((t_1, Ra_1), (t_2, Ra_2), ...)`` (increasing times > 0, diffusion times since
      reset).  At the end of the first env step whose time reaches ``t_i`` the plant's Ra
      becomes ``Ra_i`` (``RBCPlant.set_rayleigh``: a step of the wall temperature
      difference, with the transient conductive temperature it brings), before the
      observation is read; ``info["Ra"]`` announces the value now.  Each reset returns to
      ``Ra``.  Single envs only (a vector env rejects it: its members share one Ra).
    - Robustness options (all off by default; docs/robustness-env.md).  The public
      ``params`` / ``config`` (what model-based controllers design on) keep the nominal
      values; only the plant and its sensors see the mismatch.
    - ``actuator_lag`` (0): time constant tau_d (diffusion times) of a first-order lag
      ``d theta_w/dt = (theta_cmd - theta_w) / tau_d`` between the action (theta_cmd, held
      over the env step) and the wall temperature theta_w, discretised exactly per solver
      step, ``theta_w <- a theta_w + (1 - a) theta_cmd`` with ``a = exp(-dt / tau_d)``; the
      lag state is the plant's wall value, reset with the episode.  ``info["control_norm"]``
      is then the rms of the applied theta_w and ``info["command_norm"]`` that of theta_cmd.
    - ``sensor_noise`` (0): std (Delta T) of Gaussian noise added to every reading, drawn
      from the episode's seed (a function of the seed and the step), clipped to the box.
    - ``sensor_height_error`` (0): offsets of the sensor planes from ``sensor_heights``:
      a std (offsets drawn per episode from the seed, Gaussian) or one fixed offset per
      plane.  The realised heights are ``info["sensor_heights"]``.
    - ``randomize`` ({{}}): ``{{name: (lo, hi)}}`` for ``Ra``, ``Pr``, ``actuator_lag``:
      drawn uniformly per episode from the seed (``lo == hi``: a fixed off-design plant).
      An interval of Ra or Pr rebuilds the plant at each reset (single envs only; the
      start is then the rolls of the realised Ra and Pr, about 0.3-0.5 s per new value).
    - ``plant_kwargs`` ({{}}): extra :class:`~flowenvs.physics.rbc.RBCParams` fields passed
      to the plant and to ``params`` (e.g. wall properties).
      With any robustness option on, ``info`` also holds the realised ``Pr``,
      ``actuator_lag``, ``sensor_noise`` and ``sensor_heights``.
    - ``render_mode`` (None or "rgb_array"): frames of the total temperature T = 1 - z + theta
      (colour range [0, 1]) drawn with matplotlib's Agg canvas.

    Unknown keyword arguments raise ``TypeError``; invalid values raise ``ValueError``.
    ``reset`` takes no options.

    ## Version History

    - v0: initial version; the roll phase drawn from the seed (``random_phase``) since
      flowenvs 0.2 (before, every seed started from the same rolls).  The robustness
      options (``actuator_lag``, ``sensor_noise``, ``sensor_height_error``, ``randomize``,
      ``plant_kwargs``) were added later, off by default: the default env is unchanged.
      Later still: Ra-dependent presets (grid, step, control interval, episode length), the
      Ra limits, the ``"developed"`` start (``spinup_time``, ``spinup_seed``), and the roll
      start of finite walls computed with those walls (before: the isothermal rolls).  At
      the default Ra (1e4) every number is unchanged.
"""


class _RBCEnvBase(TaskEnv):
    config_class: ClassVar[type] = RBCSuppressConfig
    task_class: ClassVar[type] = _RBCTask

    @property
    def initial_nusselt(self) -> float:
        """Nusselt number of the initial rolls (without the noise)."""
        return self._task.nu0


class RBCSuppressEnv(_RBCEnvBase):
    config_class = RBCSuppressConfig


class RBCSuppress3DEnv(_RBCEnvBase):
    config_class = RBCSuppress3DConfig


class RBCLinearEnv(_RBCEnvBase):
    """The exact discrete-time linear twin of ``RBCSuppress-v0`` (``RBCLinear-v0``).

    ## Description

    The plant of :class:`RBCSuppressEnv` with the nonlinear terms dropped
    (``RBCPlant(params, batch, linear=True)``): the linearised conduction state advanced by
    exactly the DNS's own linear step (same operators, scheme, ``dt`` and wall actuation),
    so a model-based controller designed from the env's parameters (LQG) sees its own
    design model, and a small-amplitude ``RBCSuppress-v0`` follows it to round-off.  The
    observation, action and reward definitions are those of ``RBCSuppress-v0`` (see that
    class; every argument of it is accepted here), with the quadratic reward,

        r = -(<theta^2>_V + control_penalty * <theta_c^2>) / E_0,    E_0 = init_amplitude^2,

    the LQR stage cost of the twin (r = -1 at the start without control), and a random
    combination of the growing eigenmodes as the initial state (volume rms of theta
    ``init_amplitude`` = 1e-2; see Starting State of :class:`RBCSuppressEnv`).

    Defaults (a one-wavenumber problem that PPO improves on within 30k steps, a few seconds
    of plant time): Ra = 1e4, Pr = 7, ``alpha_x = 3`` (Lx = 2 pi / 3: one roll pair, the
    wavenumber of RBCSuppress-v0's rolls), ``nx = 4`` (Fourier modes k = 0 and 3; the mean
    mode is inert in the linear plant), ``nz = 17``, ``n_act = n_obs = 4``,
    ``episode_time = 0.05`` (25 env steps of 2e-3), ``noise = 0``, ``max_theta_rms = 1``.
    The mode k = 3 grows at sigma = 69.4 per diffusion time, so without control theta grows
    about 30-fold in an episode (return about -4.3e3); the LQG of
    :mod:`flowenvs.controllers.lqg` ends it at about twice its initial rms (return about
    -1.3e3), PPO (baselines/configs/RBCLinear-v0.yaml, 30k steps) at about -2.6e3.  With one
    growing mode the random starts differ only in phase, i.e. by a shift in x, so
    shift-equivariant controllers get the same return from every seed.  About 1 ms per
    env step.
    ``nx=16, alpha_x=1, n_act=16, n_obs=16`` gives the full box of RBCSuppress-v0 on a
    small grid (wavenumbers 1..7, all growing at Ra = 1e4).

    ## Episode End

    Truncation after ``round(episode_time / (control_interval dt))`` steps (25); termination
    when theta is not finite, its volume rms exceeds ``max_theta_rms`` (1, 100 times the
    initial size) or a sensor leaves the observation box; the divergent step returns
    ``-max_theta_rms^2 / E_0`` (1e4) per step left.  No CFL criterion (no advection).

    ## Arguments

    Those of :class:`RBCSuppressEnv`; ``linear`` must stay True and ``reward="nusselt"`` is
    rejected (Nu = 1 throughout on the linear plant).

    ## Version History

    - v0: initial version.
    """

    config_class = RBCLinearConfig


RBCSuppressEnv.__doc__ = (
    "Suppress 2D Rayleigh-Benard convection rolls with a lower-wall heater (``RBCSuppress-v0``).\n"
    + _DOC_COMMON.format(
        y_text="", fourier_text="", scheme="SBDF2 by default",
        speed=_wrap(
            "Cost (shared 2-core CPU, one BLAS thread): about 400 env steps/s (2000 solver "
            "steps/s) for one env at the defaults (nx = 64, nz = 33), so a 300-step episode "
            "takes under a second; the vector env with 8 members gives about 700 env steps/s "
            "(SyncVectorEnv: about 400)."
        ),
        act_shape="(n_act,)", act_axes="", obs_shape="(planes, n_obs)", obs_axes="",
        rolls=ROLL_PAIRS, roll_axes=" along z-y", extra_args="", nx=64, ny_text="", nz=33, n_def=32,
    )
)

RBCSuppress3DEnv.__doc__ = (
    "Suppress 3D Rayleigh-Benard convection with a lower-wall heater (``RBCSuppress3D-v0``).\n"
    + _DOC_COMMON.format(
        y_text=" and y", fourier_text=" x Fourier", scheme="SBDF2 by default",
        speed=_wrap(
            "The seed's report used 32 x 32 Fourier modes; the default here is a smaller grid a "
            "CPU can step: nx = ny = 16, nz = 25 (Lx = Ly = 2 pi), about 90 env steps/s "
            "(450 solver steps/s) for one env (shared 2-core CPU, one BLAS thread), i.e. "
            "about 3 s per 300-step episode; a vector env of 4 members gives about 110 env "
            "steps/s.  At this resolution the initial rolls hold only the x-modes 0, 3 and 6 "
            "and have Nu = 2.39 (2.60 when converged in nx): a coarse but self-consistent "
            "plant.  nx=ny=32 gives Nu = 2.60 at about 20 env steps/s."
        ),
        act_shape="(n_act, n_act)", act_axes=" (array axes [y, x])",
        obs_shape="(planes, n_obs, n_obs)", obs_axes=" (array axes [plane, y, x])",
        rolls=ROLL_PAIRS, roll_axes=" parallel to y",
        extra_args="\n    - ``alpha_y`` (1): fundamental wavenumber in y, ``Ly = 2 pi / alpha_y``.",
        nx=16, ny_text=", ``ny`` (= nx)", nz=25, n_def="min(32, nx, ny)",
    )
)


# ----------------------------------------------------------------------------- vector envs
class _RBCVectorEnvBase(TaskVectorEnv):
    config_class: ClassVar[type] = RBCSuppressConfig
    task_class: ClassVar[type] = _RBCTask


class RBCSuppressVectorEnv(_RBCVectorEnvBase):
    """``RBCSuppress-v0`` batched: ``num_envs`` plants stepped in one solver call.

    Same arguments as :class:`RBCSuppressEnv` plus ``num_envs``.  Next-step autoreset
    (Gymnasium 1.x, ``metadata["autoreset_mode"]``): the step after a member terminates or
    truncates resets it, returning its initial observation, reward 0 and
    ``terminated = truncated = False`` (its action is ignored); ``info`` holds arrays with
    ``_key`` masks as in :class:`gymnasium.vector.SyncVectorEnv`.
    """

    config_class = RBCSuppressConfig


class RBCSuppress3DVectorEnv(_RBCVectorEnvBase):
    """``RBCSuppress3D-v0`` batched; see :class:`RBCSuppressVectorEnv` and :class:`RBCSuppress3DEnv`."""

    config_class = RBCSuppress3DConfig


class RBCLinearVectorEnv(_RBCVectorEnvBase):
    """``RBCLinear-v0`` batched; see :class:`RBCSuppressVectorEnv` and :class:`RBCLinearEnv`."""

    config_class = RBCLinearConfig
