"""Gymnasium environment: lower the drag of *turbulent* channel flow (``ChannelTurbulent-v0``).

The 3D channel of :mod:`flowenvs.envs.channel` (same plant, actions, reward bookkeeping and
divergence handling) started from a statistically steady turbulent state instead of
laminar flow, with an observation made for turbulent drag control (wall shear
fluctuations of both components and, optionally, v on a detection plane) and a reward
relative to the *uncontrolled turbulent* drag.  See docs/turbulent-channel.md.

Boxes (:data:`flowenvs.physics.channel_turbulence.BOXES`), picked with ``box=``:

- ``"minimal"`` (default): the minimal channel of Guastoni et al. (2023),
  ``2.67 h x 2 h x 0.8 h`` at Re = 4200 (Re_tau 180), 16 x 65 x 16 points, dt = 0.005.
  Its states ship with the package, so the env works on a fresh install.
- ``"report"``: the box of the report, ``4 pi h x 2 h x 4 pi/3 h`` at Re = 2000 on
  64 x 97 x 64, dt = 0.01.  Its states are built once into the user's cache with
  ``flowenvs prepare ChannelTurbulent-v0 --kw box=report`` (about an hour); until then
  making the env raises the ``FileNotFoundError`` that names that command.

Every box keyword (``Re``, ``alpha``, ``beta``, ``nx``, ``ny``, ``nz``, ``dt``) can be
overridden; the turbulent states must exist for the resulting box and grid (``dt``,
``scheme`` and ``walls`` may differ from those the states were built with): otherwise
``flowenvs prepare ChannelTurbulent-v0 --kw KEY=VALUE ...`` builds them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..physics.channel import ChannelParams
from ..physics.channel_turbulence import BOXES, Snapshots
from .base import check_real
from .channel import ChannelEnvBase as _ChannelEnvBase
from .channel import ChannelVectorEnvBase as _ChannelVectorEnvBase
from .channel_config import INFO_KEYS, QUADRATIC_INFO_KEYS, ChannelDrag3DConfig
from .channel_task import ChannelTask as _ChannelTask
from .channel_task import load_turbulent_states

__all__ = [
    "ChannelTurbulentConfig",
    "ChannelTurbulentEnv",
    "ChannelTurbulentVectorEnv",
    "TURBULENT_INFO_KEYS",
    "CONTROL_TIME",
    "turbulent_params",
]

CONTROL_TIME = 0.1
"""Default time per env step (h / U_c): ``control_interval = round(CONTROL_TIME / dt)``."""

TURBULENT_INFO_KEYS = INFO_KEYS + ("drag_reduction",)
"""Float entries of the ``info`` of ``ChannelTurbulent-v0`` (plus ``clipped`` and ``diverged``)."""

_BOX_FIELDS = ("Re", "alpha", "beta", "nx", "nz", "ny", "dt")


@dataclass(frozen=True)
class ChannelTurbulentConfig(ChannelDrag3DConfig):
    """Parameters of ``ChannelTurbulent-v0``, validated at construction.

    The fields of :class:`~flowenvs.envs.channel.ChannelDrag3DConfig`, with these changes:

    - ``box`` ("minimal" or "report") fills ``Re, alpha, beta, nx, ny, nz, dt`` left at
      ``None`` from :data:`~flowenvs.physics.channel_turbulence.BOXES`;
    - ``control_interval`` ``None`` -> ``round(0.1 / dt)`` (20 solver steps in the minimal box);
    - ``episode_time`` 15, ``a_max`` 0.1, ``initial_state`` "turbulent" (required);
    - ``reference_drag`` ``None`` -> the time-mean drag of the uncontrolled turbulent run the
      stored states come from (``Snapshots.mean_drag``; 7.52 in the minimal box);
    - ``plane_y_plus`` (15, or ``None``): height in wall units of the detection plane whose
      v is observed (see :attr:`observation_rows`);
    - ``snapshots`` ("all", "train" or "test"): which stored snapshots the starts come from
      (``Snapshots.indices``: train and test are disjoint stretches of the stored run; train
      learners on "train", evaluate them on "test").

    Making the config looks up the turbulent states of its box and grid
    (``FileNotFoundError`` naming ``flowenvs prepare`` when there are none).
    """

    Re: float | None = None
    alpha: float | None = None
    nx: int | None = None
    ny: int | None = None
    dt: float | None = None
    control_interval: int | None = None
    episode_time: float = 15.0
    a_max: float = 0.1
    initial_state: str = "turbulent"
    reference_drag: float | None = None
    beta: float | None = None
    nz: int | None = None
    box: str = "minimal"
    plane_y_plus: float | None = 15.0
    snapshots: str = "all"

    def __post_init__(self):
        self._resolve(load_states=True)

    def _resolve(self, load_states: bool):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if not isinstance(self.box, str) or self.box not in BOXES:
            raise ValueError(f"box must be one of {sorted(BOXES)}, got {self.box!r}")
        spec = BOXES[self.box]
        for k in _BOX_FIELDS:
            if getattr(self, k) is None:
                set_(k, spec[k])
        if self.initial_state != "turbulent":
            raise ValueError(f"initial_state must be 'turbulent' for ChannelTurbulent-v0, got {self.initial_state!r} "
                             "(laminar and perturbed starts: ChannelDrag3D-v0)")
        if self.linear is not False:
            raise ValueError(f"linear must be False for ChannelTurbulent-v0 (turbulence is nonlinear), "
                             f"got {self.linear!r}")
        if self.control_interval is None:
            dt = check_real("dt", self.dt, positive=True)
            set_("control_interval", max(1, int(round(CONTROL_TIME / dt))))
        resolve_ref = self.reference_drag is None
        if resolve_ref:
            set_("reference_drag", 1.0)  # placeholder for the checks; set from the states below
        if self.plane_y_plus is not None:
            set_("plane_y_plus", check_real("plane_y_plus", self.plane_y_plus, positive=True))
        super().__post_init__()
        if not load_states:
            return
        if self.snapshots not in Snapshots.SPLITS:
            raise ValueError(f"snapshots must be one of {Snapshots.SPLITS}, got {self.snapshots!r}")
        states = load_turbulent_states(self.params)
        states.indices(self.snapshots)  # a split the stored states allow
        if resolve_ref:
            if states.mean_drag is None:
                raise ValueError(f"the turbulent states in {states.path} carry no mean drag: pass reference_drag=")
            set_("reference_drag", float(states.mean_drag))
        if self.plane_y_plus is not None and not self.plane_y_plus < self.re_tau:
            raise ValueError(f"plane_y_plus must lie below the centreline, y+ < Re_tau = {self.re_tau:.4g} "
                             f"(from reference_drag), got {self.plane_y_plus!r}")

    # ---------------------------------------------------------------- derived
    @property
    def re_tau(self) -> float:
        """Friction Reynolds number of the reference flow, ``sqrt(reference_drag Re)`` (178 minimal box)."""
        return math.sqrt(self.reference_drag * self.Re)

    @property
    def plane_y(self) -> tuple | None:
        """Heights ``(lower, upper)`` of the detection planes, ``y = -1 + y+/Re_tau`` and its
        mirror image, or None without ``plane_y_plus``."""
        if self.plane_y_plus is None:
            return None
        y = -1.0 + self.plane_y_plus / self.re_tau
        return (y, -y)

    @property
    def observation_rows(self) -> tuple:
        """Names of the observation rows (axis 0), in order; each row is an
        ``(n_obs, n_obs)`` [z, x] array of one wall or plane."""
        rows = ["du/dy' lower", "du/dy' upper", "dw/dy lower", "dw/dy upper"]
        if self.observe_pressure:
            rows += ["p lower", "p upper"]
        if self.plane_y_plus is not None:
            rows += ["v plane lower", "v plane upper"]
        return tuple(rows)

    @property
    def plane_rows(self) -> tuple | None:
        """Indices of the rows ``v(y_lower plane)``, ``v(y_upper plane)``, or None."""
        if self.plane_y_plus is None:
            return None
        n = len(self.observation_rows)
        return (n - 2, n - 1)

    @property
    def observation_shape(self) -> tuple:
        return (len(self.observation_rows), self.n_obs, self.n_obs)


def turbulent_params(**kwargs) -> ChannelParams:
    """The plant parameters of ``ChannelTurbulent-v0`` with these keyword arguments, without
    looking up the turbulent states (for ``flowenvs prepare``, which builds them)."""
    kw = dict(kwargs)
    kw.setdefault("reference_drag", 1.0)
    kw["plane_y_plus"] = None
    cfg = object.__new__(ChannelTurbulentConfig)
    _init_fields(cfg, kw)
    cfg._resolve(load_states=False)
    return cfg.params


def _init_fields(cfg, kw):
    """Set the dataclass fields of ``cfg`` from ``kw`` (defaults for the rest) without
    running ``__post_init__``; unknown names raise ``TypeError`` as the constructor does."""
    from dataclasses import MISSING, fields

    names = {f.name: f for f in fields(cfg)}
    unknown = set(kw) - set(names)
    if unknown:
        raise TypeError(f"unexpected keyword arguments {sorted(unknown)}")
    for name, f in names.items():
        v = kw[name] if name in kw else (f.default if f.default is not MISSING else f.default_factory())
        object.__setattr__(cfg, name, v)


# ----------------------------------------------------------------------------- task
class _TurbulentTask(_ChannelTask):
    """The channel task with the turbulent observation (wall shear fluctuations and the v
    planes) and the drag reduction in ``info``; actions, reward and episode ends are those
    of :class:`~flowenvs.envs.channel._ChannelTask`."""

    def __init__(self, config: ChannelTurbulentConfig, batch: int):
        super().__init__(config, batch)
        ys = config.plane_y
        # nodal v per mode -> v at the two plane heights: (ny, 2), Chebyshev interpolation
        self._plane_interp = None if ys is None else np.ascontiguousarray(self.plant.cheb.interpolation_matrix(ys).T)

    def advance(self, values):
        """The channel step (:meth:`_ChannelTask.advance`), with ``P_input = 0`` for members
        whose walls were not actuated over the step.  In turbulence the discrete energy
        balance does not close exactly (a spatial-resolution effect: the work of the
        discrete nonlinear term), and with actuation that residual stays in ``P_input``;
        its size: docs/turbulent-channel.md, "Energy balance"."""
        super().advance(values)
        idle = ~np.any(self.plant.wall != 0.0, axis=(1, 2))
        self.p_input[idle] = 0.0

    def plane_velocity(self) -> np.ndarray:
        """Spectral v on the detection planes ``(B, 2, nz, nx//2)`` [lower, upper] (mean mode 0)."""
        p = self.plant
        vp = np.moveaxis(p.V @ self._plane_interp, -1, 1)  # (B, 2, modes)
        vp[:, :, 0] = 0.0  # mode 0 of V holds U', not v (the mean of v is zero on every plane)
        return p.spectral(vp.reshape(p.batch * 2, p.n_modes)).reshape((p.batch, 2) + p.mode_shape)

    def observe(self) -> np.ndarray:
        p, cfg = self.plant, self.config
        with np.errstate(all="ignore"):
            sx = p.wall_shear()
            sz = p.wall_shear_z()
            sx[:, :, 0, 0] = 0.0  # fluctuations: the wall's mean shear removed
            sz[:, :, 0, 0] = 0.0
            rows = [sx, sz]
            if cfg.observe_pressure:
                rows.append(p.wall_pressure())
            if self._plane_interp is not None:
                rows.append(self.plane_velocity())
            obs = p.wall_field(np.concatenate(rows, axis=1), cfg.n_obs)
        return obs.astype(np.float32)

    def diagnostics(self) -> dict:
        d = super().diagnostics()
        with np.errstate(all="ignore"):
            d["drag_reduction"] = 100.0 * (1.0 - d["drag"] / self.config.reference_drag)
        return d

    @staticmethod
    def info(d: dict, i: int, clipped: int) -> dict:
        out = {k: float(d[k][i]) for k in TURBULENT_INFO_KEYS + tuple(k for k in QUADRATIC_INFO_KEYS if k in d)}
        out["clipped"] = int(clipped)
        out["diverged"] = bool(d["diverged"][i])
        out["diverged_reason"] = str(d["diverged_reason"][i])
        return out


# ----------------------------------------------------------------------------- envs
class ChannelTurbulentEnv(_ChannelEnvBase):
    """Lower the drag of turbulent 3D channel flow with wall blowing/suction (``ChannelTurbulent-v0``).

    ## Description

    Plane channel flow between no-slip walls at y = -1 and y = +1, periodic in x and z,
    at constant flux ``Q = 4/3`` (units of h, the laminar centreline velocity U_c and
    h / U_c; ``Re = U_c h / nu``; docs/units.md), pseudo-spectral DNS (Fourier x Chebyshev x
    Fourier, SBDF2).  Every episode starts from a fully developed turbulent state; the agent
    sets the wall-normal velocity on both walls (zero net mass flux on each) and is paid the
    net power saving against the uncontrolled turbulent flow.  Opposition control
    (``flowenvs.controllers.opposition``, Choi, Moin & Kim 1994) is the reference agent.

    Default box (``box="minimal"``): the minimal channel of Guastoni et al. (2023),
    ``Lx x Ly x Lz = 2.67 h x 2 h x 0.8 h`` at Re = 4200, i.e. Re_tau = sqrt(D Re) = 178
    (D = 7.52 uncontrolled), on 16 x 65 x 16 points (dx+ = 30, dz+ = 9, first node
    y+ = 0.2) with dt = 0.005 (t+ = 0.04): the smallest box that sustains near-wall
    turbulence at Re_tau 180.  ``box="report"`` is the report's 4 pi x 2 x 4 pi/3 box at
    Re = 2000 (64 x 97 x 64, dt = 0.01); its states come from the user's cache
    (``flowenvs prepare ChannelTurbulent-v0 --kw box=report``).  Validation and speed of
    both boxes: docs/turbulent-channel.md.

    Why these defaults:

    - control interval ``round(0.1 / dt)`` solver steps, 0.1 h / U_c = t+ 0.75 (t+ = t D):
      well below the time scales of the near-wall cycle (the life time of the near-wall
      structures opposition control acts on is t+ of order 10-100; Guastoni et al. act
      every t+ of about 0.4-1); a longer hold lets the actuation lag the flow it opposes.
    - ``episode_time`` 15 h / U_c (150 env steps, t+ 113): an order of the bursting period of
      the minimal channel (t+ of about 400 is the full regeneration cycle), short enough
      for many episodes per hour; longer episodes (``episode_time=40``) for evaluation.
    - actuators on the full 16 x 16 DNS wall grid of each wall (``n_act = n_obs = 16``, the
      inherited ``min(16, nx, nz)``): one actuator per wall grid point, so an opposition
      or learned law acts at the resolution the DNS has (dz+ = 9 resolves the streak
      spacing of about 100 wall units; a coarser 8 x 8 grid would be dz+ = 18), and
      sensors and actuators coincide.
    - ``a_max`` = 0.1 U_c = 2.3 u_tau: six times the rms v (0.015-0.02) on the y+ = 15 plane,
      so opposition control is hardly ever clipped, and the a = 0.1 travelling wave fits.

    ## Action Space

    ``Box(-1, 1, shape=(2, n_act, n_act), float32)``, axes [wall, z, x]: ``v_w / a_max`` at
    ``n_act x n_act`` evenly spaced points of the lower (y = -1) and upper (y = +1) wall
    (``walls="lower"``/``"upper"``: one wall, no wall axis).  ``v > 0`` points along +y at both
    walls.  As in ``ChannelDrag3D-v0``: clipped to [-1, 1] (``info["clipped"]`` counts),
    scaled by ``a_max``, band-limited interpolation on the DNS modes, mean removed on each
    wall (zero net flux), held over the env step.

    ## Observation Space

    ``Box(-obs_bound, obs_bound, shape=(rows, n_obs, n_obs), float32)``, axes [row, z, x],
    at the ``n_obs x n_obs`` points ``x_j = j Lx / n_obs``, ``z_k = k Lz / n_obs`` (the
    actuator points when ``n_obs = n_act``).  Rows (``config.observation_rows``):

    - 0, 1: ``du/dy`` at y = -1 and y = +1 with the wall's mean removed (fluctuation of the
      streamwise wall shear; rms 3 to 4, about 0.45 D);
    - 2, 3: ``dw/dy`` at y = -1 and y = +1 with its (near-zero) mean removed (rms 4 to 6);
    - with ``observe_pressure=True``: the wall pressure at both walls (next two rows; see
      ``ChannelDrag3D-v0`` for its resolution limits);
    - with ``plane_y_plus`` (default 15): the last two rows are the wall-normal velocity ``v``
      on the detection planes ``y = -1 + y+/Re_tau`` (lower) and ``y = 1 - y+/Re_tau``
      (upper), ``Re_tau = sqrt(reference_drag Re)`` (``config.plane_y``; y = -0.9156 and
      0.9156 in the minimal box), each the Chebyshev interpolant in y of the nodal v of
      every Fourier mode (rms about 0.017 U_c = 0.4 u_tau at y+ = 15).  v is in the global
      sign convention (positive along +y), the same as the action's.

    Readings are the fields' Fourier series truncated to the sensor grid's Nyquist limit
    (exact point values when ``n_obs`` = nx = nz).  The mean drag is not in the observation
    (the rows are fluctuations); it is ``info["drag"]``.  A reading outside the box
    (``obs_bound`` = 1e4) counts as divergence.

    ## Rewards

    The net power saving relative to the uncontrolled *turbulent* flow at the same flux,
    averaged over the env step, in units of its pumping power:

        r = (P_ref - P_pump - P_input) / P_ref,   P_ref = (4/3) D_ref / Re,   P_pump = (4/3) <D> / Re,

    the quantity of ``ChannelPlant.net_power_saving(D_ref)`` with ``D_ref = reference_drag``
    (default the stored states' uncontrolled time-mean drag, ``Snapshots.mean_drag``),
    ``<D>`` the step's time-average drag and ``P_input`` the step's actuation power from
    the energy balance (``ChannelDrag3D-v0``: it counts the impulsive pressure work at
    every change of the held wall velocity, and does not depend on resolving the wall
    pressure's third derivative).  So ``r`` is about 0 for no control (on average: the
    minimal channel's drag swings by up to 20% about D_ref), positive for a saving
    after paying for the actuation; 0.25 would be a 25% drag reduction at no cost.
    Divergence returns ``-divergence_penalty`` (10) per step left.

    ## Starting State

    ``Snapshots.start`` of the stored turbulent states of the box and grid
    (:func:`~flowenvs.physics.channel_turbulence.turbulent_states`): one snapshot of a long
    uncontrolled run, chosen by the seeded generator, shifted by a random distance in x
    and z and reflected at random in z and about the mid-plane (symmetries of the
    channel), so every start is turbulent, the same seed gives the bit-identical start and
    different seeds different ones.

    ## Episode End

    Truncation after ``round(episode_time / control_dt)`` env steps (150); termination on
    divergence (non-finite state, ``info["cfl"]`` above ``max_cfl`` = 3, or a reading
    outside the box), with ``info["diverged"]`` True, ``info["diverged_reason"]`` naming the
    tests that fired, and the last finite observation.

    ``info``: those of ``ChannelDrag3D-v0`` (``drag`` the step's mean D, ``delta_drag``
    ``<D> - 2`` against *laminar*, ``drag_end``, ``p_input``, ``p_pump``, ``efficiency``
    ``(P_ref - P_pump) / P_input`` against D_ref (``ChannelPlant.efficiency(D_ref)`` over the
    step; NaN without actuation), ``net_saving``, ``time``, ``cfl``, ``clipped``,
    ``diverged``, ``diverged_reason``) plus ``drag_reduction``, ``100 (1 - <D> / D_ref)`` %.

    ## Arguments

    - ``box`` ("minimal" or "report"): the preset of ``Re, alpha, beta, nx, ny, nz, dt``
      (each may be given to override it; states must exist for the result).
    - ``plane_y_plus`` (15; None for wall sensing only): detection plane height in wall
      units, 0 < y+ < Re_tau.
    - ``snapshots`` ("all"): "train" or "test" draw the starts from two disjoint stretches
      of the stored run (two thirds / one third of the snapshots): train a learner on
      "train" and evaluate it on "test" so that no evaluation flow was seen in training.
    - ``control_interval`` (None: round(0.1 / dt)), ``episode_time`` (15), ``a_max`` (0.1),
      ``walls``, ``n_act``, ``n_obs`` (16), ``observe_pressure``, ``reference_drag`` (None:
      ``Snapshots.mean_drag``), ``max_cfl``, ``obs_bound``, ``divergence_penalty``,
      ``scheme``, ``reward`` ("power" or "quadratic"), ``control_penalty``,
      ``max_energy_ratio``, ``render_mode``: as in ``ChannelDrag3D-v0``.
    - ``initial_state`` must stay "turbulent" and ``linear`` False.

    Unknown keyword arguments raise ``TypeError``; invalid values ``ValueError`` naming the
    argument.  ``reset`` takes no options.

    ## Version History

    - v0: initial version.
    """

    config_class = ChannelTurbulentConfig
    task_class = _TurbulentTask


class ChannelTurbulentVectorEnv(_ChannelVectorEnvBase):
    """``ChannelTurbulent-v0`` batched: ``num_envs`` plants in one solver call, next-step
    autoreset; see :class:`ChannelTurbulentEnv` and
    :class:`~flowenvs.envs.channel.ChannelDragVectorEnv`.  Member ``i`` reset with seed
    ``s`` starts from the same turbulent state as a single env reset with ``s + i``."""

    config_class: ClassVar[type] = ChannelTurbulentConfig
    task_class: ClassVar[type] = _TurbulentTask
