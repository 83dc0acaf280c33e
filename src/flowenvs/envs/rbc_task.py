"""Task logic of the convection envs: :class:`RBCTask`, shared by the single and vector envs.

One :class:`RBCTask` holds a batched :class:`~flowenvs.physics.rbc.RBCPlant` of ``B``
members and implements, once for all members, what :mod:`flowenvs.envs.base` calls: action
parsing and scaling, the env step (zero-order hold, actuator lag, Ra schedule), sensor
readings (with the robustness options of docs/robustness-env.md), reward, divergence and
episode ends, the initial states of :mod:`flowenvs.envs.rbc_states`, and rendering.
docs/architecture.md describes the task interface.
"""

from __future__ import annotations

import numpy as np

from ..physics.rbc import TAIL_MAX, RBCPlant
from .base import clipped_actions, divergence, finish_members
from .rbc_config import RBCSuppressConfig, warn_once
from .rbc_states import developed_start, initial_rolls, unstable_modes

__all__ = ["RBCTask"]


class RBCTask:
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
        self.last_obs = np.zeros((batch,) + cfg.observation_shape, dtype=cfg.obs_dtype)
        self._planes = 2 if cfg.actuation == "both" else 1  # actuated walls (rows of the action)
        lead = 0 if self._planes == 1 else 1
        self._spatial = tuple(range(1 + lead, cfg.ndim + lead))  # horizontal axes of a batched action
        self._action_axes = tuple(range(1, cfg.ndim + lead))  # every axis but the batch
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
        self.rolls = initial_rolls(cfg, Ra, Pr) if cfg.initial_state == "rolls" else None
        self.developed = developed_start(cfg, Ra, Pr) if cfg.initial_state == "developed" else None
        if self.developed is not None:
            d = self.developed
            self._X0, self._Y0 = d.X.copy(), (None if d.Y is None else d.Y.copy())
            self.nu0 = d.nusselt_mean
            worst = max(d.tails.values()) if d.tails else 0.0
            key = ("tails", cfg.grid_text(), Ra, Pr, cfg.alpha_x)
            if worst > TAIL_MAX:
                warn_once(
                    key,
                    f"the developed start on {cfg.grid_text()} at Ra={Ra:g} is under-resolved by the spectral "
                    f"tails measure: {', '.join(f'{k} {v:.1e}' for k, v in d.tails.items())} (last coefficients "
                    f"over the peak; need < {TAIL_MAX:g}; docs/convection-presets.md)"
                    + ("" if cfg._user_grid else
                       ". This is the preset grid: the presets' time-mean Nu is checked against finer grids "
                       "from the same state in docs/convection-presets.md, 'Resolution'"),
                    stacklevel=2,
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
            self._modes = unstable_modes(p)
            self.energy0 = cfg.init_amplitude**2
        else:
            self._modes = None
            rolls = self.rolls is not None or self.developed is not None
            self.energy0 = float(self._theta_ms(self._X0[:, p.nz:2 * p.nz])) if rolls else cfg.init_amplitude**2
        if cfg.reward == "nusselt":
            self.divergence_cost = max(1.0, self.nu0 - 1.0)
        elif cfg.reward == "quadratic":
            self.divergence_cost = max(1.0, cfg.max_theta_rms**2 / self.energy0)
        else:  # log_quadratic
            self.divergence_cost = max(1.0, 0.5 * np.log(cfg.max_theta_rms**2 / self.energy0))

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
            X[:, p.nz:2 * p.nz] += p.fourier.to_spectral(f, padded=False).reshape(p.n_modes, p.nz)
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
        """``sum_j c_j v_j`` over the growing eigenmodes ``v_j`` of :func:`~flowenvs.envs.rbc_states.unstable_modes`,
        with independent complex standard normal ``c_j`` (random amplitudes and phases),
        made real-valued in physical space and scaled to a volume rms of theta equal to
        ``init_amplitude``."""
        p, cfg = self.plant, self.config
        idx, vec = self._modes
        c = rng.standard_normal(len(idx)) + 1j * rng.standard_normal(len(idx))
        X = np.zeros((p.n_modes, vec.shape[-1]), dtype=complex)  # [w | theta (| wall nodes)]
        np.add.at(X, idx, c[:, None] * vec)
        if self.params.ndim == 3:  # the kx = 0 column must be Hermitian in ky: project
            f = p.fourier.to_physical(p.spectral(X[None]), padded=False)
            X = p.flat(p.fourier.to_spectral(f, padded=False))[0]
        X *= cfg.init_amplitude / np.sqrt(self._theta_ms(X[:, p.nz:2 * p.nz]))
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
        return np.clip(out, -b, b).astype(self.config.obs_dtype)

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
        a, clipped = clipped_actions(actions, batched, self.batch, cfg.action_shape, self._action_axes)
        values = a * cfg.theta_max
        if cfg.zero_mean_action:
            values = values - values.mean(axis=self._spatial, keepdims=True)
        return values, clipped

    def advance(self, values):
        p = self.plant
        if self._lagged:
            self._advance_lagged(values)
        elif self._planes == 2:  # double-plane actuation: rows lower, upper
            with np.errstate(all="ignore"):
                p.step(p.wall_from_values(values[:, 0]), self.config.control_interval,
                       upper_hat=p.wall_from_values(values[:, 1]))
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
        theta_w is the plant's own wall value (``plant.wall``, and ``plant.wall_upper`` with
        double-plane actuation, the same lag on both walls; reset with the member)."""
        p, cfg = self.plant, self.config
        both = self._planes == 2
        cmd = np.asarray(p.wall_from_values(values[:, 0] if both else values)).reshape(self.batch, p.n_modes)
        tau = self.real_lag
        with np.errstate(divide="ignore", over="ignore"):
            a = np.where(tau > 0, np.exp(-cfg.dt / np.where(tau > 0, tau, 1.0)), 0.0)[:, None]
        ms = p.fourier.mean_square(p.spectral(cmd[:, :, None]))[..., 0]
        if both:
            cmd_up = np.asarray(p.wall_from_values(values[:, 1])).reshape(self.batch, p.n_modes)
            ms = ms + p.fourier.mean_square(p.spectral(cmd_up[:, :, None]))[..., 0]
        self.command_rms = np.sqrt(ms)
        with np.errstate(all="ignore"):
            for _ in range(cfg.control_interval):
                if both:
                    p.step(a * p.wall + (1.0 - a) * cmd, 1, upper_hat=a * p.wall_upper + (1.0 - a) * cmd_up)
                else:
                    p.step(a * p.wall + (1.0 - a) * cmd, 1)

    # ---------------------------------------------------------------- outputs
    def _read(self) -> np.ndarray:
        """Noise-free sensor readings (``observation_dtype``), on the realised planes."""
        dtype = self.config.obs_dtype
        with np.errstate(all="ignore"):
            if self._P is None:
                return self.plant.sensors(self.config.n_obs).astype(dtype)
            p = self.plant
            s = np.einsum("bmn,bpn->bpm", p.X[:, :, p.nz:2 * p.nz], self._P)
            s = s.reshape(s.shape[:2] + p.mode_shape)
            size = (int(self.config.n_obs),) * p.fourier.ndim
            return p.fourier.values(s, size=size).astype(dtype)

    def observe(self) -> np.ndarray:
        return self._noisy(self._read())

    def diagnostics(self) -> dict:
        p, cfg = self.plant, self.config
        with np.errstate(all="ignore"):
            nu = p.nusselt()
            ke, cfl = p.kinetic_energy_and_cfl()
            d = dict(
                nu_lower=nu[:, 0], nu_upper=nu[:, 1], kinetic_energy=ke,
                control_norm=p.wall_rms(), time=p.t.copy(), cfl=cfl, theta_rms=p.theta_rms(),
            )
            if self._planes == 2:  # both walls: the rms of the two applied patterns together
                ms_up = p.fourier.mean_square(p.spectral(p.wall_upper[:, :, None]))[..., 0]
                d["control_norm"] = np.sqrt(d["control_norm"] ** 2 + ms_up)
            d["Ra"] = np.full(self.batch, p.params.Ra)
            tests = {"the state is not finite": ~p.is_finite(),
                     f"theta_rms above max_theta_rms = {cfg.max_theta_rms:g} (or not finite)":
                         ~(d["theta_rms"] <= cfg.max_theta_rms)}
            if not cfg.linear:  # the linear plant has no advection, hence no CFL limit
                tests["CFL above 1 (or not finite)"] = ~(d["cfl"] <= 1.0)
            d["diverged"], d["diverged_reason"] = divergence(tests)
            if cfg.reward == "nusselt":
                d["reward"] = -(0.5 * (nu[:, 0] + nu[:, 1]) - 1.0) - cfg.control_penalty * d["control_norm"] ** 2
            else:
                cost = (d["theta_rms"] ** 2 + cfg.control_penalty * d["control_norm"] ** 2) / self.energy0
                # (log: a state decayed to exactly zero would earn +inf; the smallest float instead)
                d["reward"] = -cost if cfg.reward == "quadratic" else -0.5 * np.log(np.maximum(cost, np.finfo(float).tiny))
        return d

    def info(self, d: dict, i: int, clipped: int) -> dict:
        out = {k: float(d[k][i]) for k in ("nu_lower", "nu_upper", "kinetic_energy", "control_norm", "time", "cfl", "theta_rms")}
        out["Ra"] = float(d["Ra"][i])
        out["clipped"] = int(clipped)
        out["diverged"] = bool(d["diverged"][i])
        out["diverged_reason"] = str(d["diverged_reason"][i])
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
        clean = self._read()
        obs = self._noisy(clean)
        # diverging ends the episode early: the rest of it is charged at the uncontrolled rate
        return finish_members(self, stepped, d, clean, obs, self.config.observation_bound, self.divergence_cost)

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
            wall_up = f.values(p.spectral(p.wall_upper[:, :])[i : i + 1])[0] if self._planes == 2 else None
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
            if wall_up is not None:  # double-plane actuation: the upper wall dashed
                ax2.plot(x, np.nan_to_num(wall_up), "k--", lw=1)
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
