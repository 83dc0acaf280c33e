"""Configuration of the convection envs: the validated config dataclasses and their constants.

:class:`RBCSuppressConfig` (``RBCSuppress-v0``), :class:`RBCSuppress3DConfig`
(``RBCSuppress3D-v0``) and :class:`RBCLinearConfig` (``RBCLinear-v0``) hold every keyword
argument of an env, check it at construction and derive the plant's
:class:`~flowenvs.physics.rbc.RBCParams`, the spaces' shapes, ``control_dt`` and
``n_steps``.  Defaults left ``None`` follow from Ra by the preset table
(docs/convection-presets.md).  Users import these names from :mod:`flowenvs.envs.rbc`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..physics.rbc import RBCParams, check_rayleigh, preset_for, resolution_check
from .base import TaskConfig, check_int, check_real

__all__ = [
    "RBCSuppressConfig",
    "RBCSuppress3DConfig",
    "RBCLinearConfig",
    "ROLL_PAIRS",
    "REWARDS",
    "INITIAL_STATES",
    "RA_ROLLS_MAX",
    "RANDOMIZABLE",
    "ACTUATIONS",
    "ResolutionWarning",
    "warn_once",
]

ROLL_PAIRS = 3
"""Roll pairs per box in the initial state: steady rolls of wavenumber ``3 alpha_x``."""

REWARDS = ("nusselt", "quadratic", "log_quadratic")
"""Reward definitions (config field ``reward``); see the Rewards section of the env docs."""

INITIAL_STATES = ("rolls", "modes", "developed")
"""Initial states (config field ``initial_state``); see the Starting State section."""

RA_ROLLS_MAX = {2: 3.0e4, 3: 3.0e4}
"""Largest Ra whose default start is the steady rolls (``initial_state=None``); above it
the default start is a developed state from a seeded spin-up (docs/convection-presets.md)."""


class ResolutionWarning(UserWarning):
    """A grid fails a resolution measure for its Ra (docs/convection-presets.md): a grid the
    user sets, by the a-priori measures; any developed start, the preset's own included (the
    3D presets are coarse by necessity), by its spectral tails.  Issued once per process for
    each (env, grid, Ra, Pr, alpha_x)."""


_WARNED: set = set()


def warn_once(key, message: str, stacklevel: int = 1) -> None:
    """Issue ``message`` as a :class:`ResolutionWarning` unless ``key`` was warned about in
    this process already (envs rebuilt from a spec, vector members); ``stacklevel`` as in
    :func:`warnings.warn`, counted from the caller."""
    if key in _WARNED:
        return
    _WARNED.add(key)
    warnings.warn(message, ResolutionWarning, stacklevel=stacklevel + 1)


OBSERVATION_DTYPES = ("float32", "float64")
"""Precision of the readings (config field ``observation_dtype``): float32, as RL libraries
expect, or float64, the plant's own.  float32 keeps about 7 significant digits of each
reading: where the readings carry a large horizontally uniform part (the conduction transient
after an ``ra_schedule`` step) its rounding, some 1e-9 of Delta T, acts on a feedback loop as
sensor noise at every wavenumber (docs/onset-map.md, "From a suppressed state upwards")."""

ACTUATIONS = ("lower", "both")
"""Actuated walls (config field ``actuation``): the lower wall (action ``([n_act,] n_act)``)
or both (double-plane actuation, action ``(2, [n_act,] n_act)``: lower, upper);
docs/robustness-env.md."""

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
class RBCSuppressConfig(TaskConfig):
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
    observation_dtype: str = "float32"
    sensor_height_error: float | tuple = 0.0
    randomize: tuple | dict | None = ()
    plant_kwargs: tuple | dict | None = ()
    spinup_time: float | None = None
    spinup_seed: int = 0
    actuation: str = "lower"

    ndim: ClassVar[int] = 2

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("plant_kwargs", _check_plant_kwargs(self.plant_kwargs))
        set_("randomize", _check_randomize(self.randomize))  # the preset step depends on it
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
        set_("control_interval", check_int("control_interval", self.control_interval, 1))
        set_("episode_time", check_real("episode_time", self.episode_time, positive=True))
        set_("theta_max", check_real("theta_max", self.theta_max, positive=True))
        set_("control_penalty", check_real("control_penalty", self.control_penalty, nonneg=True))
        set_("noise", check_real("noise", self.noise, nonneg=True))
        set_("max_theta_rms", check_real("max_theta_rms", self.max_theta_rms, positive=True))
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
            set_("spinup_time", check_real("spinup_time", self.spinup_time, positive=True))
        set_("spinup_seed", check_int("spinup_seed", self.spinup_seed, 0))
        if self.actuation not in ACTUATIONS:
            raise ValueError(f"actuation must be one of {ACTUATIONS}, got {self.actuation!r}")
        set_("init_amplitude", check_real("init_amplitude", self.init_amplitude, positive=True))
        set_("ra_schedule", _check_schedule(self.ra_schedule))
        set_("actuator_lag", check_real("actuator_lag", self.actuator_lag, nonneg=True))
        set_("sensor_noise", check_real("sensor_noise", self.sensor_noise, nonneg=True))
        if self.observation_dtype not in OBSERVATION_DTYPES:
            raise ValueError(f"observation_dtype must be one of {OBSERVATION_DTYPES}, got {self.observation_dtype!r}")
        set_("sensor_height_error", _check_height_error(self.sensor_height_error, p.sensor_heights))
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
            key = (type(self).__name__, self.grid_text(), self.Ra, self.Pr, self.alpha_x)
            if bad:  # once per grid and Ra (envs rebuilt from a spec, vector members)
                warn_once(
                    key,
                    f"{type(self).__name__}: the grid {self.grid_text()} is too coarse for Ra={self.Ra:g}: "
                    + "; ".join(bad) + " (docs/convection-presets.md)",
                    stacklevel=4,
                )
        default_n = 32 if self.ndim == 2 else min(32, p.nx, p.ny)
        for k in ("n_act", "n_obs"):
            v = getattr(self, k)
            set_(k, default_n if v is None else check_int(k, v, 4, even=True))
        if self.n_steps < 1:
            raise ValueError(
                f"episode_time={self.episode_time} is shorter than one env step "
                f"(control_interval * dt = {self.control_dt})"
            )

    # ---------------------------------------------------------------- presets
    def _resolve_preset(self) -> None:
        """Fill ``nx``, ``nz`` (``ny``), ``dt``, ``control_interval``, ``episode_time`` left
        ``None`` from :func:`~flowenvs.physics.rbc.preset_for` at the config's Ra and Pr (with
        ``randomize['Pr']``, the step of the interval's largest Pr; the linear plant: the first
        row, today's defaults, whatever Ra).  Records whether the user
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
            rnd = dict(self.randomize)  # an interval of Pr: the step of its largest Pr (the fastest free fall)
            Pr_step = max(Pr, rnd["Pr"][1]) if "Pr" in rnd else Pr
            pre = preset_for(Ra, self.ndim, Pr_step, 2 * math.pi / ax, Ly)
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

    def grid_text(self) -> str:
        """The grid as text, e.g. ``"64 x 33 (nx x nz)"`` (for messages and logs)."""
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
    def observation_bound(self) -> float:
        """Bound of the observation box, ``2 (1 + theta_max_eff)``: twice the maximum-principle
        bound ``|theta| <= 1 + theta_max_eff`` (``theta_max_eff = theta_max``, or
        ``2 theta_max`` with ``zero_mean_action``).  A reading beyond it counts as divergence."""
        return 2.0 * (1.0 + self.theta_max * (2.0 if self.zero_mean_action else 1.0))

    @property
    def action_shape(self) -> tuple:
        """``([n_act,] n_act)``, with a leading axis of 2 (lower, upper wall) for
        ``actuation="both"``."""
        return ((2,) if self.actuation == "both" else ()) + (self.n_act,) * (self.ndim - 1)

    @property
    def actuated_walls(self) -> tuple:
        """``("lower",)`` or, for ``actuation="both"``, ``("lower", "upper")`` (the rows of
        the action, in the convention of :func:`flowenvs.linear.rbc.discrete_model`)."""
        return ("lower", "upper") if self.actuation == "both" else ("lower",)

    @property
    def observation_shape(self) -> tuple:
        return (len(self.sensor_heights),) + (self.n_obs,) * (self.ndim - 1)

    @property
    def obs_dtype(self) -> type:
        """The numpy type of the observations (``observation_dtype``)."""
        return np.float64 if self.observation_dtype == "float64" else np.float32

    @property
    def robust(self) -> bool:
        """Whether any robustness option is on (``actuator_lag``, ``sensor_noise``,
        ``sensor_height_error``, ``randomize``); all off by default."""
        return bool(
            self.actuator_lag > 0 or self.sensor_noise > 0 or self.randomize
            or (self.sensor_height_error != 0.0)
        )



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
