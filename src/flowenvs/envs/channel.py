"""Gymnasium environments: lower the drag of plane channel flow with wall blowing/suction.

Thin adapters around :class:`flowenvs.physics.channel.ChannelPlant` (Lee, Cortelezzi, Kim
& Speyer; Min, Kang, Speyer & Kim): the agent sets the wall-normal velocity at evenly
spaced points on the walls (zero net mass flux on each wall) and reads the wall shear
(and optionally the wall pressure); the goal is the least total power, pumping plus
actuation, at the channel's constant flux.

Units are those of docs/units.md: length h (half height), velocity U_c (laminar centreline
velocity), time h / U_c, ``Re = U_c h / nu``; laminar drag D = 2.

Every environment has a batched twin, a :class:`gymnasium.vector.VectorEnv` that
steps ``num_envs`` plants in one solver call (one ``ChannelPlant(batch=num_envs)``), with
Gymnasium 1.x next-step autoreset::

    envs = gym.make_vec("ChannelDrag-v0", num_envs=8, vectorization_mode="vector_entry_point")

The single env and its vector twin share all task logic (:class:`_ChannelTask`), so
member ``i`` of a vector env reset with ``seed=s`` follows the same trajectory as a
single env reset with ``seed=s + i`` (as with :class:`gymnasium.vector.SyncVectorEnv`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
from gymnasium.error import ResetNeeded

from ..physics.channel import D_LAMINAR, FLUX, ChannelParams, ChannelPlant
from .base import TaskEnv, TaskVectorEnv, _check_int, _check_real, _wrap

__all__ = [
    "ChannelDragConfig",
    "ChannelDrag3DConfig",
    "ChannelDragEnv",
    "ChannelDrag3DEnv",
    "ChannelDragVectorEnv",
    "ChannelDrag3DVectorEnv",
    "ChannelLinearConfig",
    "ChannelLinearEnv",
    "ChannelLinearVectorEnv",
    "INITIAL_STATES",
    "REWARDS",
    "INFO_KEYS",
    "QUADRATIC_INFO_KEYS",
]

INITIAL_STATES = ("laminar", "perturbed", "turbulent")
"""Initial states (config field ``initial_state``); see the Starting State section.
``"turbulent"`` (3D, nonlinear only) draws a seeded start from the stored turbulent states of
the env's box and grid (:func:`flowenvs.physics.channel_turbulence.turbulent_states`; see
``ChannelTurbulent-v0``)."""

INFO_KEYS = ("drag", "delta_drag", "drag_end", "p_input", "p_pump", "efficiency", "net_saving", "time", "cfl")
"""Float entries of every ``info`` (plus ``clipped`` and ``diverged``)."""

REWARDS = ("power", "quadratic")
"""Rewards (config field ``reward``): the net power saving, or the LQR stage cost."""

QUADRATIC_INFO_KEYS = ("kinetic_energy", "control_norm")
"""Extra float entries of ``info`` with ``reward="quadratic"``: the perturbation kinetic
energy at the end of the step and the rms wall velocity of the actuated walls."""


# ----------------------------------------------------------------------------- config
def _check_bool(name: str, v) -> bool:
    if not isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{name} must be a bool, got {v!r}")
    return bool(v)


@dataclass(frozen=True)
class ChannelDragConfig:
    """Parameters of ``ChannelDrag-v0`` (2D), validated at construction.

    Every field is a keyword argument of the env; unknown names raise ``TypeError`` and
    invalid values a ``ValueError`` naming the field.  See :class:`ChannelDragEnv` for the
    meaning and units of each field.  ``n_act`` / ``n_obs`` of ``None`` resolve to
    ``min(32, nx)`` (2D) or ``min(16, nx, nz)`` (3D).
    """

    Re: float = 2000.0
    alpha: float = 0.5
    nx: int = 32
    ny: int = 65
    dt: float = 0.005
    scheme: str = "sbdf2"
    walls: str = "both"
    control_interval: int = 20
    episode_time: float = 100.0
    a_max: float = 0.25
    n_act: int | None = None
    n_obs: int | None = None
    observe_pressure: bool = False
    initial_state: str = "laminar"
    init_amplitude: float = 1.0e-2
    reference_drag: float = D_LAMINAR
    max_cfl: float = 3.0
    obs_bound: float = 1.0e4
    divergence_penalty: float = 10.0
    linear: bool = False
    reward: str = "power"
    control_penalty: float = 1.0
    max_energy_ratio: float = 1.0e4

    ndim: ClassVar[int] = 2

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        # the plant validates Re, alpha, (beta,) the grid, dt, scheme and walls
        for k in ("Re", "alpha", "dt") + (("beta",) if self.ndim == 3 else ()):
            set_(k, _check_real(k, getattr(self, k), positive=True))
        for k in ("nx", "ny") + (("nz",) if self.ndim == 3 else ()):
            set_(k, _check_int(k, getattr(self, k), 4 if k != "ny" else 13, even=k != "ny"))
        p = self.params
        if p.walls not in ("both", "lower", "upper"):  # pragma: no cover (the plant checks)
            raise ValueError(f"walls must be 'both', 'lower' or 'upper', got {self.walls!r}")
        set_("control_interval", _check_int("control_interval", self.control_interval, 1))
        set_("episode_time", _check_real("episode_time", self.episode_time, positive=True))
        set_("a_max", _check_real("a_max", self.a_max, positive=True))
        set_("observe_pressure", _check_bool("observe_pressure", self.observe_pressure))
        if self.initial_state not in INITIAL_STATES:
            raise ValueError(f"initial_state must be one of {INITIAL_STATES}, got {self.initial_state!r}")
        if self.initial_state == "turbulent" and (self.ndim != 3 or self.linear):
            raise ValueError("initial_state='turbulent' needs the 3D nonlinear channel (ChannelTurbulent-v0 or "
                             "ChannelDrag3D-v0 with linear=False)")
        set_("init_amplitude", _check_real("init_amplitude", self.init_amplitude, positive=True))
        set_("reference_drag", _check_real("reference_drag", self.reference_drag, positive=True))
        set_("max_cfl", _check_real("max_cfl", self.max_cfl, positive=True))
        set_("obs_bound", _check_real("obs_bound", self.obs_bound, positive=True))
        set_("divergence_penalty", _check_real("divergence_penalty", self.divergence_penalty, nonneg=True))
        set_("linear", _check_bool("linear", self.linear))
        if self.reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {self.reward!r}")
        if self.linear and self.reward == "power":
            raise ValueError(
                "reward='power' is constant on the linear plant (linear=True keeps the laminar mean "
                "flow, hence D = 2): use reward='quadratic'"
            )
        if self.linear and self.initial_state == "laminar":
            raise ValueError(
                "initial_state='laminar' is the zero state of the linear plant (nothing to control, "
                "and the quadratic reward's E_0 is zero): use initial_state='perturbed'"
            )
        if self.reward == "quadratic" and self.initial_state == "laminar":
            raise ValueError("reward='quadratic' scales by the initial perturbation energy: use "
                             "initial_state='perturbed'")
        set_("control_penalty", _check_real("control_penalty", self.control_penalty, nonneg=True))
        set_("max_energy_ratio", _check_real("max_energy_ratio", self.max_energy_ratio, positive=True))
        default_n = min(32, self.nx) if self.ndim == 2 else min(16, self.nx, self.nz)
        for k in ("n_act", "n_obs"):
            v = getattr(self, k)
            set_(k, default_n if v is None else _check_int(k, v, 4, even=True))
        if self.n_steps < 1:
            raise ValueError(
                f"episode_time={self.episode_time} is shorter than one env step "
                f"(control_interval * dt = {self.control_dt})"
            )

    # ---------------------------------------------------------------- derived
    @property
    def params(self) -> ChannelParams:
        """The plant's :class:`ChannelParams`."""
        return ChannelParams(Re=self.Re, alpha=self.alpha, nx=self.nx, ny=self.ny, dt=self.dt,
                             scheme=self.scheme, walls=self.walls)

    @property
    def observation_bound(self) -> float:
        """Bound of the observation box (``obs_bound``)."""
        return self.obs_bound

    @property
    def control_dt(self) -> float:
        """Time per env step, ``control_interval * dt`` (h / U_c)."""
        return self.control_interval * self.dt

    @property
    def n_steps(self) -> int:
        """Env steps per episode, ``round(episode_time / control_dt)``."""
        return int(round(self.episode_time / self.control_dt))

    @property
    def action_shape(self) -> tuple:
        return ((2,) if self.walls == "both" else ()) + (self.n_act,) * (self.ndim - 1)

    @property
    def observation_shape(self) -> tuple:
        return (4 if self.observe_pressure else 2,) + (self.n_obs,) * (self.ndim - 1)

    @property
    def reference_power(self) -> float:
        """Pumping power of the reference drag, ``P_ref = (4/3) reference_drag / Re``."""
        return FLUX * self.reference_drag / self.Re

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class ChannelDrag3DConfig(ChannelDragConfig):
    """Parameters of ``ChannelDrag3D-v0``: as :class:`ChannelDragConfig`, plus ``beta`` and
    ``nz``, with a small CPU grid by default (``nx = nz = 16, ny = 41``,
    ``Lz = 2 pi / beta = 4 pi / 3``, ``dt = 0.01``, ``control_interval = 10``)."""

    nx: int = 16
    ny: int = 41
    beta: float = 1.5
    nz: int = 16
    dt: float = 0.01
    control_interval: int = 10

    ndim: ClassVar[int] = 3

    @property
    def params(self) -> ChannelParams:
        return ChannelParams(Re=self.Re, alpha=self.alpha, beta=self.beta, nx=self.nx, nz=self.nz, ny=self.ny,
                             dt=self.dt, scheme=self.scheme, walls=self.walls)


@dataclass(frozen=True)
class ChannelLinearConfig(ChannelDragConfig):
    """Parameters of ``ChannelLinear-v0``, the exact discrete-time linear twin of
    ``ChannelDrag-v0``: the same fields, with ``linear=True`` (required),
    ``reward="quadratic"``, ``initial_state="perturbed"`` and cheap defaults with one
    unstable mode: ``Re = 8000``, ``alpha = 1`` (Lx = 2 pi; the Tollmien-Schlichting wave
    k = 1 grows), ``nx = 16`` (k = 0..7), ``ny = 49``, ``dt = 0.05``,
    ``control_interval = 20``, ``episode_time = 100`` (100 env steps), ``n_act = n_obs = 16``,
    ``a_max = 0.01`` (the size of the start, ``init_amplitude = 0.01``),
    ``divergence_penalty = max_energy_ratio = 1e4``."""

    Re: float = 8000.0
    alpha: float = 1.0
    nx: int = 16
    ny: int = 49
    dt: float = 0.05
    control_interval: int = 20
    episode_time: float = 100.0
    a_max: float = 0.01
    n_act: int | None = 16
    n_obs: int | None = 16
    initial_state: str = "perturbed"
    divergence_penalty: float = 1.0e4
    linear: bool = True
    reward: str = "quadratic"

    def __post_init__(self):
        if self.linear is not True:
            raise ValueError(
                f"linear must be True for ChannelLinear-v0 (the linear plant), got {self.linear!r}; "
                "use ChannelDrag-v0 for the nonlinear DNS"
            )
        super().__post_init__()


# ----------------------------------------------------------------------------- turbulent states
_STATES: dict = {}


def load_turbulent_states(params: ChannelParams):
    """:func:`flowenvs.physics.channel_turbulence.turbulent_states` of ``params``, loaded once
    per process and box/grid (the envs and their configs share it; the start draws copy).
    Raises its ``FileNotFoundError`` (naming ``flowenvs prepare``) when none are stored."""
    from dataclasses import asdict

    from ..physics.channel_turbulence import turbulent_states

    key = tuple(sorted((k, v) for k, v in asdict(params).items() if k not in ("dt", "scheme", "walls")))
    if key not in _STATES:
        _STATES[key] = turbulent_states(params)
    return _STATES[key]


# ----------------------------------------------------------------------------- task logic
class _ChannelTask:
    """Batched task logic (actions, observations, reward, episode ends) for B plants.

    Shared by the single env (B = 1) and the vector env (B = num_envs).  Besides the plant
    it keeps, per member, the end-of-step total kinetic energy, dissipation and drag (the
    left ends of the next step's time averages) and the last step's averages.
    """

    def __init__(self, config: ChannelDragConfig, batch: int):
        self.config = cfg = config
        self.params = cfg.params
        self.plant = ChannelPlant(self.params, batch=batch, linear=cfg.linear)
        self.batch = batch
        self.n_steps = cfg.n_steps
        self.steps = np.zeros(batch, dtype=int)
        self.last_obs = np.zeros((batch,) + cfg.observation_shape, dtype=np.float32)
        self._act_axes = tuple(range(1, 1 + len(cfg.action_shape)))
        self._energy = np.zeros(batch)
        self._diss = np.zeros(batch)
        self._drag = np.zeros(batch)
        self.drag_mean = np.zeros(batch)
        self.p_input = np.zeros(batch)
        self.energy0 = np.ones(batch)  # perturbation kinetic energy of each member's start
        self.states = None  # the stored turbulent states (initial_state="turbulent")
        if cfg.initial_state == "turbulent":
            self.states = load_turbulent_states(self.params)
        self.refresh(np.ones(batch, dtype=bool))

    # ---------------------------------------------------------------- state
    def initial_state(self, rng: np.random.Generator):
        """``(V, E)`` of one member: laminar (zeros), laminar plus
        :meth:`ChannelPlant.random_perturbation` of rms v ``init_amplitude``, or a seeded
        turbulent start (``Snapshots.start``: a stored snapshot, shifted and reflected)."""
        p = self.plant
        if self.config.initial_state == "turbulent":
            return self.states.start(p, rng)
        shape = (p.n_modes, p.ny)
        if self.config.initial_state == "laminar":
            return np.zeros(shape, dtype=complex), (np.zeros(shape, dtype=complex) if p.E is not None else None)
        one = copy.copy(p)  # a one-member view: random_perturbation draws per member
        one.batch = 1
        V, E = one.random_perturbation(rng, self.config.init_amplitude)
        return V[0], (None if E is None else E[0])

    def refresh(self, mask: np.ndarray) -> None:
        """Reset the time-average bookkeeping of the members in ``mask`` (after a reset)."""
        p = self.plant
        with np.errstate(all="ignore"):
            self._energy[mask] = p.kinetic_energy(total=True)[mask]
            self._diss[mask] = p.dissipation()[mask]
            self._drag[mask] = p.drag()[mask]
            if self.config.reward == "quadratic":
                e0 = p.kinetic_energy()[mask]
                self.energy0[mask] = np.where(e0 > 0, e0, 1.0)
        self.drag_mean[mask] = self._drag[mask]
        self.p_input[mask] = 0.0

    def reset_member(self, i: int, rng: np.random.Generator):
        V, E = self.initial_state(rng)
        self.restore_member(i, V, E)
        return V, E

    def restore_member(self, i: int, V, E) -> None:
        self.plant.set_member(i, V, E)
        self.steps[i] = 0
        mask = np.zeros(self.batch, dtype=bool)
        mask[i] = True
        self.refresh(mask)

    # ---------------------------------------------------------------- actions
    def parse_actions(self, actions, batched: bool):
        """Validate actions, clip to [-1, 1], scale by a_max; wall point values of both
        walls ``(B, 2, [n_act,] n_act)`` and the count of clipped entries ``(B,)``."""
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
        if not np.isfinite(a).all():
            raise ValueError(
                f"action contains {int(np.isnan(a).sum())} NaN and {int(np.isinf(a).sum())} infinite entries"
            )
        clipped = np.count_nonzero(np.abs(a) > 1.0, axis=self._act_axes)
        v = np.clip(a, -1.0, 1.0) * cfg.a_max
        if cfg.walls == "both":
            values = v
        else:
            values = np.zeros((self.batch, 2) + v.shape[1:])
            values[:, 0 if cfg.walls == "lower" else 1] = v
        return values, clipped

    def advance(self, values):
        """One env step: ``control_interval`` solver steps with the wall values held, and
        the step's time averages of the drag and of the actuation power (energy balance)."""
        p, cfg = self.plant, self.config
        n = cfg.control_interval
        wall = p.wall_from_values(values)
        with np.errstate(all="ignore"):
            if cfg.linear:  # laminar mean flow: D = 2 and no power bookkeeping
                p.step(wall, n)
                self.drag_mean = p.drag()
                self.p_input = np.zeros(self.batch)
                return
            d_sum = 0.5 * self._diss
            D_sum = 0.5 * self._drag
            for j in range(n):
                p.step(wall if j == 0 else None)
                d, D = p.dissipation(), p.drag()
                w = 0.5 if j == n - 1 else 1.0
                d_sum = d_sum + w * d
                D_sum = D_sum + w * D
            E = p.kinetic_energy(total=True)
            self.drag_mean = D_sum / n
            # dE/dt = P_pump + P_input - dissipation, averaged over the step
            self.p_input = (E - self._energy) / cfg.control_dt + d_sum / n - FLUX * self.drag_mean / cfg.Re
        self._energy, self._diss, self._drag = E, d, D

    # ---------------------------------------------------------------- outputs
    def observe(self) -> np.ndarray:
        p, cfg = self.plant, self.config
        with np.errstate(all="ignore"):
            obs = p.wall_field(p.wall_shear(), cfg.n_obs)
            if cfg.observe_pressure:
                obs = np.concatenate([obs, p.wall_field(p.wall_pressure(), cfg.n_obs)], axis=1)
        return obs.astype(np.float32)

    def diagnostics(self) -> dict:
        p, cfg = self.plant, self.config
        with np.errstate(all="ignore"):
            D = p.drag()
            P_ref = cfg.reference_power
            p_pump = FLUX * self.drag_mean / cfg.Re
            saved = P_ref - p_pump
            net = (saved - self.p_input) / P_ref
            actuated = np.any(p.wall != 0.0, axis=(1, 2))
            eff = np.where(actuated & (self.p_input != 0.0), saved / np.where(self.p_input != 0, self.p_input, 1.0),
                           np.nan)
            d = dict(drag=self.drag_mean.copy(), delta_drag=self.drag_mean - D_LAMINAR, drag_end=D,
                     p_input=self.p_input.copy(), p_pump=p_pump,
                     efficiency=eff, net_saving=net, time=p.t.copy(), cfl=p.cfl())
            if cfg.linear:  # the power measures are not defined here: reported as 0
                d["efficiency"] = np.zeros(self.batch)
                d["net_saving"] = np.zeros(self.batch)
            if cfg.reward == "power":
                d["diverged"] = ~p.is_finite() | ~(d["cfl"] <= cfg.max_cfl) | ~np.isfinite(net)
                d["reward"] = net
            else:
                ke = p.kinetic_energy()
                nw = float(cfg.params.wall_mask.sum())
                vw2 = p._plane_mean(p.wall).sum(axis=1) / nw  # mean square over the actuated walls
                d["kinetic_energy"] = ke
                d["control_norm"] = np.sqrt(vw2)
                d["reward"] = -(ke / self.energy0 + cfg.control_penalty * vw2 / cfg.a_max**2)
                d["diverged"] = ~p.is_finite() | ~(ke / self.energy0 <= cfg.max_energy_ratio) | \
                    ~np.isfinite(d["reward"])
                if not cfg.linear:  # the linear plant has no advection, hence no CFL limit
                    d["diverged"] |= ~(d["cfl"] <= cfg.max_cfl)
        return d

    @staticmethod
    def info(d: dict, i: int, clipped: int) -> dict:
        out = {k: float(d[k][i]) for k in INFO_KEYS + tuple(k for k in QUADRATIC_INFO_KEYS if k in d)}
        out["clipped"] = int(clipped)
        out["diverged"] = bool(d["diverged"][i])
        return out

    def finish(self, stepped: np.ndarray):
        """After :meth:`advance` (and re-setting any autoreset members): observations,
        rewards, terminated, truncated and diagnostics for all members.  Members not in
        ``stepped`` were just reset: reward 0, not done, their obs is the initial one."""
        self.steps[stepped] += 1
        d = self.diagnostics()
        diverged = stepped & d["diverged"]
        obs = self.observe()
        with np.errstate(invalid="ignore"):
            outside = ~(np.abs(obs) <= self.config.obs_bound).reshape(self.batch, -1).all(axis=1)
        diverged |= stepped & outside
        d["diverged"] = diverged
        keep = ~diverged
        self.last_obs[keep] = obs[keep]
        reward = np.where(stepped, d["reward"], 0.0)
        left = self.n_steps - self.steps + 1
        reward = np.where(diverged, -self.config.divergence_penalty * left, reward).astype(np.float64)
        terminated = diverged.copy()
        truncated = stepped & ~diverged & (self.steps >= self.n_steps)
        return self.last_obs.copy(), reward, terminated, truncated, d

    # ---------------------------------------------------------------- render
    def render_frame(self, i: int) -> np.ndarray:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        p, cfg = self.plant, self.config
        with np.errstate(all="ignore"):
            u = p.velocity_field(total=False)[0][i]  # ([nz,] nx, ny)
            vw = p.wall_field(p.wall_velocity(), None)[i]  # (2, [nz,] nx)
            D = p.drag()[i]
        if cfg.ndim == 3:  # the x-y plane at z = 0
            u, vw = u[0], vw[:, 0]
        u, vw = np.nan_to_num(u), np.nan_to_num(vw)
        x, y = p.fourier.x, p.y
        fig = Figure(figsize=(6.4, 3.6), dpi=80)
        canvas = FigureCanvasAgg(fig)
        gs = fig.add_gridspec(2, 1, height_ratios=(4, 1), hspace=0.08)
        ax = fig.add_subplot(gs[0])
        lim = max(float(np.abs(u).max()), 1e-12)
        ax.pcolormesh(x, y, u.T, shading="gouraud", cmap="RdBu_r", vmin=-lim, vmax=lim)
        ax.set_ylabel("y")
        ax.set_xticks([])
        ax.set_title(f"u' (|u'| <= {lim:.3g})", fontsize=9)
        ax2 = fig.add_subplot(gs[1])
        ax2.plot(x, vw[0], "b-", lw=1, label="lower")
        ax2.plot(x, vw[1], "r-", lw=1, label="upper")
        ax2.set_xlim(x[0], x[-1])
        ax2.set_ylim(-2.1 * cfg.a_max, 2.1 * cfg.a_max)
        ax2.set_ylabel(r"$v_w$")
        ax2.set_xlabel("x")
        fig.suptitle(f"t = {p.t[i]:.2f}   D = {D:.4f}", fontsize=10)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


# ----------------------------------------------------------------------------- single envs
_DOC_COMMON = """
    ## Description

    Plane channel flow between no-slip walls at y = -1 and y = +1, periodic in x{z_text},
    driven at constant flux ``Q = int U dy = 4/3`` (laminar ``U = 1 - y^2``), at Reynolds
    number ``Re = U_c h / nu`` (2000).  Pseudo-spectral DNS (Fourier{fourier_text} x
    Chebyshev, SBDF2 IMEX by default) in units of h, U_c and h / U_c (docs/units.md).  The
    actuator is wall-normal blowing/suction with zero net mass flux on each wall; sensors
    read the wall shear.  The drag is ``D = (dU/dy|_-1 - dU/dy|_+1) / 2`` (laminar 2).  The
    task (Min, Kang, Speyer & Kim): the least total power, pumping plus actuation, at this
    flux.  Upstream travelling waves (``flowenvs.controllers.travelling_wave``) lower D
    below the laminar value, but at an actuation cost above the saving (Bewley's bound: no
    zero-net-flux control beats laminar flow in net power), so from the laminar start the
    best return is about 0.

    {speed}

    ## Action Space

    ``Box(-1, 1, shape={act_shape}, float32)``: the wall-normal velocity ``v_w / a_max`` at
    ``n_act`` evenly spaced points per direction{act_axes}, ``x_j = j Lx / n_act``, on the
    lower (y = -1) and upper (y = +1) wall (``walls="both"``: axis 0 is [lower, upper]) or
    on one wall (``walls="lower"`` / ``"upper"``: no wall axis, the other wall is held at
    v = 0).  ``v > 0`` is along +y at both walls (blowing at the lower wall, suction at the
    upper).  The wall velocity applied is the band-limited (trigonometric) interpolant of
    ``a_max`` times the clipped point values, on the DNS modes up to the smaller of the two
    Nyquist limits (the actuator's own Nyquist mode dropped), with its mean removed on each
    wall (zero net mass flux: point values then lie in [-2 a_max, 2 a_max]), held constant
    over the env step (zero-order hold).  Entries outside [-1, 1] are clipped and
    ``info["clipped"]`` counts them; NaN or infinite entries, and a wrong shape, raise
    ``ValueError``.

    ## Observation Space

    ``Box(-obs_bound, obs_bound, shape={obs_shape}, float32)``: the streamwise wall shear
    du/dy (total velocity, so laminar +2 at y = -1 and -2 at y = +1) at ``n_obs`` evenly
    spaced points per direction{obs_axes} of the lower and upper wall (rows 0, 1); with
    ``observe_pressure=True`` also the wall pressure (rows 2, 3; rho U_c^2, mean removed).
    The values are those of the field's Fourier series truncated to the sensor grid's
    Nyquist limit (an anti-aliased reading); the mean of rows 0 and 1 gives D exactly:
    ``D = (mean(obs[0]) - mean(obs[1])) / 2``.  A reading outside the box
    (``obs_bound`` = 1e4; bang-bang actions at a_max = 0.25 give readings up to about 900)
    counts as divergence, so every observation returned lies in it.

    ## Rewards

    The net power saving relative to the reference (laminar) flow at the same flux,
    averaged over the env step, in units of the reference pumping power:

        r = (P_ref - P_pump - P_input) / P_ref,   P_ref = (4/3) D_ref / Re,
        P_pump = (4/3) <D> / Re,

    with ``D_ref = reference_drag`` (2, laminar; ``P_ref = 8 / (3 Re)``), ``<D>`` the step's
    time average of the drag (trapezoid rule over the solver steps) and ``P_input`` the
    step's mean power put into the flow by the actuator, per unit plan area (both walls),
    from the energy balance ``dE/dt = P_pump + P_input - dissipation``:
    ``P_input = Delta E / (control_interval dt) + <dissipation> - P_pump``.  The energy
    balance counts the work of the impulsive pressure at every change of the held wall
    velocity, which the instantaneous ``<p_w v_w>`` at the sampling instants misses (and
    an agent could exploit).  The time averages matter: every change of the held wall
    velocity starts a thin near-wall transient, so D swings within a hold.  For the a = 0.1
    travelling wave at the defaults (t = 40) the end-of-hold D is 2.01 while ``<D>`` is
    1.54, and ``<D>`` matches the DNS of the continuous wave (1.6430 against 1.6428 at
    t = 800).  The observation is sampled at the end of the hold, so it carries that
    transient too.
    ``r = 0`` for laminar flow without control.  The travelling wave a = 0.1, alpha = 0.5,
    c = -2 (``TravellingWave.from_env(env)``) earns about -0.2 per step once its drag has
    settled (<D> = 1.643, efficiency 0.48: the drag saving is about half the actuation
    power), after a one-off -165 in its first step: the work of switching the wave on at full
    amplitude from rest (the potential-flow energy of the impulsive start, independent of dt
    and ny).  The return divided by the number of steps is the episode's mean net saving.
    A diverging step (see Episode End) instead returns ``-divergence_penalty * (steps left in
    the episode, this one included)``.

    ## Starting State

    Laminar Poiseuille flow (``initial_state="laminar"``, the default; D = 2 exactly, and it
    stays there without control), or laminar flow plus a random smooth, divergence-free
    perturbation with rms wall-normal velocity ``init_amplitude`` drawn from the env's seeded
    generator (``initial_state="perturbed"``; ``ChannelPlant.random_perturbation``).  {turb}

    ## Episode End

    - Truncation: after ``round(episode_time / (control_interval * dt))`` env steps
      ({n_steps} at the defaults, {episode_time} h / U_c).
    - Termination (divergence): the state is not finite, or the advective CFL number
      ``info["cfl"]`` exceeds ``max_cfl`` (3), or a sensor reading leaves the observation box.
      Then ``terminated=True``, ``info["diverged"]=True`` and the observation returned is the
      last finite one.  ``info["cfl"]`` is conservative: it divides the wall-normal velocity
      by the local Chebyshev spacing, so the wall transpiration counts against the smallest
      spacing.  {cfl_note}

    Stepping a single env after its episode ended (or before reset) raises
    ``gymnasium.error.ResetNeeded``; the vector env autoresets (next step).

    ``info``: ``drag`` (``<D>``, the time average of D over the env step), ``delta_drag``
    (``<D> - 2``), ``drag_end`` (D at the end of the step), ``p_input`` (the step's mean
    actuation power, rho U_c^3 per unit plan area), ``p_pump`` (the step's mean pumping
    power ``(4/3) <D> / Re``), ``efficiency`` (``(P_ref - P_pump) / P_input``, the
    pumping power saved per unit actuation power, eq. 4.1 of the seed's Appendix D; NaN
    without actuation), ``net_saving`` (the reward before any divergence penalty), ``time``
    (h / U_c since reset), ``clipped``, ``cfl`` and ``diverged``.

    ## Arguments

    - ``Re`` (2000): Reynolds number ``U_c h / nu``.
    - ``alpha`` (0.5): fundamental streamwise wavenumber, ``Lx = 2 pi / alpha`` (4 pi).{extra_args}
    - ``nx`` ({nx}){nz_text}: Fourier points (even, >= 4); ``ny`` ({ny}): Chebyshev nodes (>= 13).
    - ``dt`` ({dt}): solver time step (h / U_c); ``scheme`` ("sbdf2", or "cnab2", "ars443";
      ars443 loses accuracy where the wall velocity changes: with a travelling wave updated
      every step at dt = 0.01 its Delta D was 2.5% off, SBDF2's 0.01%).
    - ``control_interval`` ({ci}): solver steps per env step (the action is held over them).
    - ``episode_time`` (100): episode length in h / U_c.  Travelling waves from laminar reach a
      steady drag only after several hundred h / U_c (the mean flow diffuses on the time
      scale Re / (pi/2)^2); 100 holds most of the transient.
    - ``a_max`` (0.25): wall velocity of an action of +-1 (U_c).
    - ``walls`` ("both"): actuated walls, "both", "lower" or "upper".
    - ``n_act`` ({n_def}), ``n_obs`` ({n_def}): actuator and sensor points per direction (even, >= 4).
    - ``observe_pressure`` (False): add the wall pressure to the observation.  The wall
      pressure comes from d^2u/dy^2 at the wall and needs the near-wall layer resolved: it is
      accurate at ny = 65 for a travelling wave with a <= 0.1, but off by tens of per cent at
      ny = 33 and, for a = 0.25, at ny = 65 (ny = 97 is fine); the reward does not use it.
    - ``initial_state`` ("laminar" or "perturbed"), ``init_amplitude`` (0.01): see Starting State.
    - ``reference_drag`` (2): D_ref of the reward (a turbulent mean drag for a turbulent start).
    - ``max_cfl`` (3), ``obs_bound`` (1e4): divergence bounds.
    - ``divergence_penalty`` (10): reward per step left charged at divergence.
    - ``linear`` (False): drop the nonlinear terms (``ChannelPlant(..., linear=True)``, the
      DNS's own linear step; see ``ChannelLinear-v0``); needs ``reward="quadratic"`` and
      ``initial_state="perturbed"``.
    - ``reward`` ("power"): "power" (see Rewards) or "quadratic":
      ``r = -(E / E_0 + control_penalty * <v_w^2> / a_max^2)``, E the perturbation kinetic
      energy at the end of the step, E_0 that of the start (needs ``initial_state="perturbed"``;
      adds ``kinetic_energy`` and ``control_norm`` to ``info``; divergence also when
      ``E / E_0 > max_energy_ratio``).
    - ``control_penalty`` (1), ``max_energy_ratio`` (1e4): of the quadratic reward.
    - ``render_mode`` (None or "rgb_array"): frames of u' (x-y plane{plane}) and the wall
      velocities, drawn with matplotlib's Agg canvas.

    Unknown keyword arguments raise ``TypeError``; invalid values raise ``ValueError``.
    ``reset`` takes no options.

    ## Version History

    - v0: initial version.
"""


class _ChannelActuator:
    """Actuator scales an open-loop agent reads (TravellingWave.from_env)."""

    @property
    def n_act(self) -> int:
        return self.config.n_act

    @property
    def a_max(self) -> float:
        return self.config.a_max


class _ChannelEnvBase(_ChannelActuator, TaskEnv):
    config_class: ClassVar[type] = ChannelDragConfig
    task_class: ClassVar[type] = _ChannelTask


class ChannelDragEnv(_ChannelEnvBase):
    config_class = ChannelDragConfig


class ChannelDrag3DEnv(_ChannelEnvBase):
    config_class = ChannelDrag3DConfig


class ChannelLinearEnv(_ChannelEnvBase):
    """The exact discrete-time linear twin of ``ChannelDrag-v0`` (``ChannelLinear-v0``).

    ## Description

    The plant of :class:`ChannelDragEnv` with the nonlinear terms dropped
    (``ChannelPlant(params, batch, linear=True)``): perturbations of laminar Poiseuille
    flow advanced by exactly the DNS's own linear step (the implicit Orr-Sommerfeld /
    Squire operators, scheme, ``dt`` and wall actuation; the mean flow stays laminar), so a
    model-based controller designed from the env's parameters sees its own design model,
    and a small-amplitude ``ChannelDrag-v0`` follows it to round-off (relative 1e-7 at
    amplitude 1e-8).  Observations and actions are those of ``ChannelDrag-v0`` (see that
    class; every argument of it is accepted here).  The reward is the (negated) LQR stage
    cost, scaled by the initial perturbation energy,

        r = -(E / E_0 + control_penalty * <v_w^2> / a_max^2),

    with ``E`` the perturbation kinetic energy ``int <|u'|^2>/2 dy`` at the end of the step
    (``info["kinetic_energy"]``), ``E_0`` that of the member's start, ``<v_w^2>`` the mean
    square of the held wall velocity over the actuated walls (``info["control_norm"]**2``)
    and ``control_penalty`` = 1; r = -1 at the start without control.  The power reward
    (``reward="power"``) is rejected: the drag stays 2 in the linear plant; the power
    entries of ``info`` are laminar (``drag`` 2) or 0 (``p_input``, ``efficiency``,
    ``net_saving``: not defined on the linear plant).

    Defaults (cheap, one growing mode, so control matters): Re = 8000, ``alpha = 1``
    (Lx = 2 pi), ``nx = 16`` (k = 0..7; the mean mode is inert), ``ny = 49``, ``dt = 0.05``
    (the 2D linear step is fully implicit), ``control_interval = 20``, ``episode_time = 100``
    (100 env steps of 1 h / U_c), ``n_act = n_obs = 16``, ``a_max = 0.01``, start
    ``initial_state = "perturbed"`` (seeded ``ChannelPlant.random_perturbation``, rms v
    ``init_amplitude`` = 0.01, modes k = 1..4).  The TS wave k = 1 grows at
    ``alpha c_i = 2.66e-3`` (``orr_sommerfeld.eigenvalues``; 2.57e-3 at ny = 33); every
    other mode decays (the slowest at 8.0e-3), so without control E first falls (the
    stable part of the start: 100-fold by t = 20 at seed 0, 3-fold by t = 40 at seed 3) and then grows as
    exp(5.3e-3 t) (zero-action return about -5 at seed 0).  About 2.5 ms per env step.

    ## Episode End

    Truncation after ``round(episode_time / (control_interval dt))`` steps (100);
    termination when the state is not finite, ``E / E_0`` exceeds ``max_energy_ratio`` (1e4)
    or a sensor leaves the observation box; the divergent step returns
    ``-divergence_penalty`` (1e4, the cost of sitting on the bound) per step left.  No CFL
    criterion (no explicit advection).

    ## Arguments

    Those of :class:`ChannelDragEnv`, plus ``control_penalty`` (1) and
    ``max_energy_ratio`` (1e4); ``linear`` must stay True, ``reward="power"`` and
    ``initial_state="laminar"`` (the zero state) are rejected.

    ## Version History

    - v0: initial version.
    """

    config_class = ChannelLinearConfig


ChannelDragEnv.__doc__ = (
    "Lower the drag of 2D plane channel flow with wall blowing/suction (``ChannelDrag-v0``).\n"
    + _DOC_COMMON.format(
        z_text="", fourier_text="",
        speed=_wrap(
            "Defaults from the seed (Min et al.): Re = 2000, a 4 pi x 2 box (alpha = 0.5), "
            "32 x 65 points, but dt = 0.005 (the seed's dt = 0.01 is unstable with SBDF2 and "
            "CNAB2 for the a = 0.25 wave).  Cost (shared 2-core CPU, one BLAS thread): "
            "about 90 env steps/s (20 solver steps each, about 0.55 ms per solver step, half of it "
            "the reward's dissipation integral) for one env, so a 1000-step episode takes about "
            "11 s; the vector env with 8 members gives about 200 env steps/s (both about half "
            "that when the machine is loaded)."
        ),
        act_shape="(2, n_act)", act_axes="", obs_shape="(2, n_obs)", obs_axes="",
        turb="", n_steps=1000, episode_time=100,
        cfl_note=("At the defaults SBDF2 ran stable (to t = 60-200) for travelling waves up to a = 0.3\n"
                  "      (``cfl`` up to 1.3) and for uniform and bang-bang random actions (``cfl`` up to 2)."),
        extra_args="", nx=32, nz_text="", ny=65, dt=0.005, ci=20, n_def=32, plane="",
    )
)

ChannelDrag3DEnv.__doc__ = (
    "Lower the drag of 3D plane channel flow with wall blowing/suction (``ChannelDrag3D-v0``).\n"
    + _DOC_COMMON.format(
        z_text=" and z", fourier_text=" x Fourier",
        speed=_wrap(
            "The seed's turbulent box is 4 pi x 2 x 4 pi / 3 (beta = 1.5) at Re = 2000; the "
            "default here is a small grid a CPU can step, nx = nz = 16, ny = 41, dt = 0.01 "
            "(the coarser wall spacing of 41 nodes allows it): far too coarse for turbulence, "
            "but a self-consistent laminar/transitional plant; turbulence is ChannelTurbulent-v0.  "
            "Cost (shared 2-core CPU, one BLAS thread): about 28 env steps/s (10 solver steps "
            "each) for one env, about 35 s per 1000-step episode; the vector env with 8 members "
            "gives only about 22 env steps/s in all (the batched 3D plant is slower per member "
            "than a single one)."
        ),
        act_shape="(2, n_act, n_act)", act_axes=" (array axes [wall, z, x])",
        obs_shape="(2, n_obs, n_obs)", obs_axes=" (array axes [row, z, x])",
        turb=("``initial_state=\"turbulent\"`` starts from stored turbulent states of the box and grid\n"
              "    (none at these defaults: see ``ChannelTurbulent-v0`` and ``flowenvs prepare``)."),
        n_steps=1000, episode_time=100,
        cfl_note=("At the defaults SBDF2 ran stable (to t = 30) for the a = 0.25 travelling wave and\n"
                  "      for uniform random actions; bang-bang actions (jumps of 2 a_max every env step) are\n"
                  "      not resolved by ny = 41 and end as diverged within a few h / U_c (ny = 33 does\n"
                  "      not even resolve the a = 0.25 wave)."),
        extra_args="\n    - ``beta`` (1.5): fundamental spanwise wavenumber, ``Lz = 2 pi / beta`` (4 pi / 3).",
        nx=16, nz_text=", ``nz`` (16)", ny=41, dt=0.01, ci=10, n_def="min(16, nx, nz)", plane=" at z = 0",
    )
)


# ----------------------------------------------------------------------------- vector envs
class _ChannelVectorEnvBase(_ChannelActuator, TaskVectorEnv):
    config_class: ClassVar[type] = ChannelDragConfig
    task_class: ClassVar[type] = _ChannelTask


class ChannelDragVectorEnv(_ChannelVectorEnvBase):
    """``ChannelDrag-v0`` batched: ``num_envs`` plants stepped in one solver call.

    Same arguments as :class:`ChannelDragEnv` plus ``num_envs``.  Next-step autoreset
    (Gymnasium 1.x, ``metadata["autoreset_mode"]``): the step after a member terminates or
    truncates resets it, returning its initial observation, reward 0 and
    ``terminated = truncated = False`` (its action is ignored); ``info`` holds arrays with
    ``_key`` masks as in :class:`gymnasium.vector.SyncVectorEnv`.
    """

    config_class = ChannelDragConfig


class ChannelDrag3DVectorEnv(_ChannelVectorEnvBase):
    """``ChannelDrag3D-v0`` batched; see :class:`ChannelDragVectorEnv` and :class:`ChannelDrag3DEnv`."""

    config_class = ChannelDrag3DConfig


class ChannelLinearVectorEnv(_ChannelVectorEnvBase):
    """``ChannelLinear-v0`` batched; see :class:`ChannelDragVectorEnv` and :class:`ChannelLinearEnv`."""

    config_class = ChannelLinearConfig
