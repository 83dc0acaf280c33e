"""Task logic of the channel envs: :class:`ChannelTask`, shared by the single and vector envs.

One :class:`ChannelTask` holds a batched :class:`~flowenvs.physics.channel.ChannelPlant`
of ``B`` members and implements, once for all members, what :mod:`flowenvs.envs.base`
calls: action parsing and scaling (zero net flux per wall), the env step with the time
averages of the drag and of the actuation power (energy balance), the wall-shear (and
pressure) readings, reward, divergence and episode ends, the initial states (laminar,
perturbed, or a stored turbulent state: :func:`load_turbulent_states`), and rendering.
docs/architecture.md describes the task interface; ``ChannelTurbulent-v0``
(:mod:`flowenvs.envs.channel_turbulent`) subclasses the task.
"""

from __future__ import annotations

import copy

import numpy as np

from ..physics.channel import D_LAMINAR, FLUX, ChannelParams, ChannelPlant
from .base import clipped_actions, divergence, finish_members
from .channel_config import INFO_KEYS, QUADRATIC_INFO_KEYS, ChannelDragConfig

__all__ = ["ChannelTask", "load_turbulent_states"]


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
class ChannelTask:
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
            return self.states.start(p, rng, getattr(self.config, "snapshots", "all"))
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
        a, clipped = clipped_actions(actions, batched, self.batch, cfg.action_shape, self._act_axes)
        v = a * cfg.a_max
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
                d["diverged"], d["diverged_reason"] = divergence({
                    "the state is not finite": ~p.is_finite(),
                    f"CFL above max_cfl = {cfg.max_cfl:g} (or not finite)": ~(d["cfl"] <= cfg.max_cfl),
                    "the net saving is not finite": ~np.isfinite(net)})
                d["reward"] = net
            else:
                ke = p.kinetic_energy()
                nw = float(cfg.params.wall_mask.sum())
                vw2 = p._plane_mean(p.wall).sum(axis=1) / nw  # mean square over the actuated walls
                d["kinetic_energy"] = ke
                d["control_norm"] = np.sqrt(vw2)
                d["reward"] = -(ke / self.energy0 + cfg.control_penalty * vw2 / cfg.a_max**2)
                tests = {"the state is not finite": ~p.is_finite(),
                         f"kinetic energy above max_energy_ratio = {cfg.max_energy_ratio:g} times its "
                         "initial value (or not finite)": ~(ke / self.energy0 <= cfg.max_energy_ratio),
                         "the reward is not finite": ~np.isfinite(d["reward"])}
                if not cfg.linear:  # the linear plant has no advection, hence no CFL limit
                    tests[f"CFL above max_cfl = {cfg.max_cfl:g} (or not finite)"] = ~(d["cfl"] <= cfg.max_cfl)
                d["diverged"], d["diverged_reason"] = divergence(tests)
        return d

    @staticmethod
    def info(d: dict, i: int, clipped: int) -> dict:
        out = {k: float(d[k][i]) for k in INFO_KEYS + tuple(k for k in QUADRATIC_INFO_KEYS if k in d)}
        out["clipped"] = int(clipped)
        out["diverged"] = bool(d["diverged"][i])
        out["diverged_reason"] = str(d["diverged_reason"][i])
        return out

    def finish(self, stepped: np.ndarray):
        """After :meth:`advance` (and re-setting any autoreset members): observations,
        rewards, terminated, truncated and diagnostics for all members.  Members not in
        ``stepped`` were just reset: reward 0, not done, their obs is the initial one."""
        self.steps[stepped] += 1
        d = self.diagnostics()
        obs = self.observe()
        return finish_members(self, stepped, d, obs, obs, self.config.obs_bound, self.config.divergence_penalty)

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
