"""The multi-agent view of an env: every actuator point an agent with local sensors.

The invariant multi-agent setup of Vignon et al. (2023) for convection and of Guastoni et
al. (2023) for the channel: the wall actuator is split into its ``n_act`` points (per
wall, for the channel); agent ``j`` sets the value at point ``j`` and sees the sensors in a
window centred on its own position, in coordinates relative to it.  Every agent sees the
flow the same way, so one shared policy can drive all of them, and one plant step gives a
sample to every agent.

This module holds the pure-numpy part (no pettingzoo, no SB3), used by
:mod:`flowenvs.envs.pettingzoo` (a PettingZoo ``ParallelEnv``), by
:class:`flowenvs.envs.sb3.SharedPolicyVecEnv` (the agents of a batched env stacked into
one SB3 ``VecEnv``, for training a shared policy) and by
:class:`flowenvs.controllers.sb3_agent.SharedPolicyAgent` (a shared policy as a controller
of the single-agent env):

- :func:`agent_layout`: how an env's observation and action split into agents: which
  observation rows belong to an agent's wall, with which sign (the channel's upper wall is
  seen mirrored, so that both walls look alike to the shared policy), and the local
  reward term.
- :class:`LocalView`: the gather of local windows, the history of past windows, the
  assembly of the agents' actions into the env's action, and the reward mix.

Reward of agent ``j``: ``r_j = (1 - local_weight) r + local_weight r_local_j``, with ``r``
the env's own (global) reward and ``r_local_j`` from the sensors at the agent's own
position (see :func:`agent_layout`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AgentLayout", "LocalView", "agent_layout", "RBC_LOCAL_SCALE"]

RBC_LOCAL_SCALE = 40.0
"""Convection: ``r_local_j = -RBC_LOCAL_SCALE * mean over planes of theta(x_j)^2``.  The
steady rolls of RBCSuppress-v0 have a plane-mean theta^2 of about 0.04, so the local term
is about -1.6 there, the global Nusselt reward of the rolls; 0 at conduction."""


@dataclass(frozen=True)
class AgentLayout:
    """How an env's arrays split into agents.

    ``groups``: one entry per wall that carries agents, ``(action_index, obs_rows,
    obs_sign, action_sign)``: the leading action index of that wall (``()`` when the action
    has no wall axis), the observation rows the wall's agents see, and the signs that map
    the wall's readings and actions to the shared frame.  ``local_reward(centre)`` maps the
    agents' (signed) readings at their own position, ``(..., rows)``, to their local
    rewards.  ``description`` says what the local reward is.
    """

    groups: tuple
    local_reward: object
    description: str


def _rbc_local(centre: np.ndarray) -> np.ndarray:
    return -RBC_LOCAL_SCALE * np.mean(centre**2, axis=-1)


def _channel_local(ref: float):
    def local(centre: np.ndarray) -> np.ndarray:
        # streamwise shear at the agent's own point (mirrored: +ref for laminar flow at both
        # walls): the local drag saving, in units of the reference drag
        return (ref - centre[..., 0]) / ref

    return local


def agent_layout(config) -> AgentLayout:
    """The :class:`AgentLayout` of an env config (convection or channel)."""
    obs_shape = tuple(config.observation_shape)
    if hasattr(config, "theta_max"):  # convection: one wall, every plane seen
        rows = tuple(range(obs_shape[0]))
        return AgentLayout(
            groups=(((), rows, np.ones(len(rows)), 1.0),),
            local_reward=_rbc_local,
            description=f"-{RBC_LOCAL_SCALE:g} * (plane mean of theta^2 at the agent's own point)",
        )
    if hasattr(config, "a_max") and hasattr(config, "observation_rows"):
        return _named_channel_layout(config)
    if hasattr(config, "a_max"):  # channel
        pressure = obs_shape[0] == 4
        ref = float(getattr(config, "reference_drag", 2.0))
        walls = getattr(config, "walls", "both")
        # rows (shear, [pressure]) of each wall; the upper wall is mirrored in y: its shear
        # and its wall velocity change sign, its pressure does not
        spec = {
            "lower": ((0, 2) if pressure else (0,), np.array([1.0, 1.0][: 2 if pressure else 1]), 1.0),
            "upper": ((1, 3) if pressure else (1,), np.array([-1.0, 1.0][: 2 if pressure else 1]), -1.0),
        }
        names = ("lower", "upper") if walls == "both" else (walls,)
        groups = []
        for k, name in enumerate(names):
            rows, osign, asign = spec[name]
            groups.append(((k,) if walls == "both" else (), rows, osign, asign))
        return AgentLayout(
            groups=tuple(groups),
            local_reward=_channel_local(ref),
            description="(D_ref - mirrored wall shear at the agent's own point) / D_ref",
        )
    raise ValueError(f"no multi-agent layout for config {type(config).__name__}")


_MIRROR_SIGN = {"du/dy'": -1.0, "dw/dy": -1.0, "p": 1.0, "v plane": -1.0}
"""Sign of each named channel reading at the upper wall in the mirrored frame (y -> -y):
the wall shears and v change sign, the pressure does not."""


def _named_channel_layout(config) -> AgentLayout:
    """Layout of a channel config whose observation rows are named ``"<quantity> <wall>"``
    (``ChannelTurbulent-v0``: the shear *fluctuations*, optionally the pressure and v on the
    detection planes).  Every agent sees all the quantities of its own wall; the local
    reward is ``-du/dy'(x_j) / D_ref``, the local drag saving about the wall mean (the mean
    saving is the global reward's)."""
    names = tuple(config.observation_rows)
    ref = float(config.reference_drag)
    walls = getattr(config, "walls", "both")
    wall_names = ("lower", "upper") if walls == "both" else (walls,)
    groups = []
    for k, wall in enumerate(wall_names):
        rows = [i for i, n in enumerate(names) if n.endswith(" " + wall)]
        quantities = [names[i][: -len(wall) - 1] for i in rows]
        unknown = [q for q in quantities if q not in _MIRROR_SIGN]
        if unknown:
            raise ValueError(f"no mirror sign for the observation rows {unknown} of {type(config).__name__}")
        if quantities[0] != "du/dy'":
            raise ValueError(f"the first observation row of each wall must be du/dy', got {quantities}")
        osign = np.array([_MIRROR_SIGN[q] if wall == "upper" else 1.0 for q in quantities])
        groups.append(((k,) if walls == "both" else (), tuple(rows), osign, -1.0 if wall == "upper" else 1.0))

    def local(centre: np.ndarray) -> np.ndarray:
        return -centre[..., 0] / ref

    return AgentLayout(groups=tuple(groups), local_reward=local,
                       description="-(mirrored wall-shear fluctuation at the agent's own point) / D_ref")


class LocalView:
    """Local windows, their history, and the assembly of actions, for B env members.

    Parameters
    ----------
    config :
        The env's config (``env.config``): observation and action shapes and the layout.
    window : int, optional
        Points of the sensor window per horizontal direction, centred on the agent (odd,
        at most ``n_obs + 1``; ``n_obs + 1`` sees the whole period, with the point opposite
        the agent at both ends).  Default: the whole period (``n_obs + 1``).
    history : int
        Number of past readings each agent sees (1: the current one only), newest first.
    local_weight : float
        Weight of the local reward in ``[0, 1]``.
    obs_scale : float
        Factor on every reading the agents see (default 1).  For training without
        observation normalisation on a plant whose readings are far from O(1) (the linear
        twin's start has theta of about 1e-2).
    symmetric : bool
        See the window folded about the agent (one horizontal direction only): per row the
        own reading, then the mean of the two readings 1, 2, ..., ``window // 2`` points away
        on either side, ``window // 2 + 1`` values in place of ``window``.  Any policy of
        these is then the same seen in a mirror (``x -> -x``), as the convection between
        isothermal walls is: a linear law is a stencil symmetric about the agent, whose gains on
        the mode ``exp(i k x)`` are real.

    The observation grid must match the actuator grid (``n_obs == n_act``): agent ``j``
    sits at the sensor column ``j``.
    """

    def __init__(self, config, window: int | None = None, history: int = 1, local_weight: float = 0.5,
                 obs_scale: float = 1.0, symmetric: bool = False):
        self.layout = agent_layout(config)
        obs_shape = tuple(config.observation_shape)
        act_shape = tuple(config.action_shape)
        lead = len(self.layout.groups[0][0])
        self.spatial = act_shape[lead:]
        if tuple(obs_shape[1:]) != self.spatial:
            raise ValueError(
                f"the multi-agent view needs the sensor grid to match the actuator grid: "
                f"observations {obs_shape[1:]} per row, actions {self.spatial} per wall "
                "(set n_obs = n_act)"
            )
        n = self.spatial[0]
        if window is None:
            window = n + 1
        if int(window) != window or window < 1 or window % 2 == 0 or window > n + 1:
            raise ValueError(f"window must be an odd integer in [1, {n + 1}], got {window!r}")
        if int(history) != history or history < 1:
            raise ValueError(f"history must be an integer >= 1, got {history!r}")
        if not 0.0 <= float(local_weight) <= 1.0:
            raise ValueError(f"local_weight must be in [0, 1], got {local_weight!r}")
        if not (np.isfinite(obs_scale) and obs_scale > 0):
            raise ValueError(f"obs_scale must be positive and finite, got {obs_scale!r}")
        self.window, self.history, self.local_weight = int(window), int(history), float(local_weight)
        self.obs_scale = float(obs_scale)
        if symmetric not in (True, False):
            raise ValueError(f"symmetric must be True or False, got {symmetric!r}")
        if symmetric and len(self.spatial) != 1:
            raise ValueError(f"a symmetric window folds one horizontal direction; this env's actuators have "
                             f"{len(self.spatial)}")
        self.symmetric = bool(symmetric)
        self.obs_shape, self.action_shape = obs_shape, act_shape
        self.rows = len(self.layout.groups[0][1])
        self.points = int(np.prod(self.spatial))
        self.n_agents = self.points * len(self.layout.groups)
        h = self.window // 2
        offsets = np.arange(-h, h + 1)
        # gather index per spatial axis: (points along axis, window)
        self._idx = [(np.arange(m)[:, None] + offsets[None, :]) % m for m in self.spatial]
        per_axis = h + 1 if self.symmetric else self.window
        self.agent_obs_shape = (self.history * self.rows,) + (per_axis,) * len(self.spatial)
        self._buf = None

    # ---------------------------------------------------------------- observations
    def windows(self, obs: np.ndarray) -> np.ndarray:
        """``(B, *obs_shape)`` -> ``(B, n_agents, rows, *window)`` (signed, per group; the window
        folded, ``window // 2 + 1`` values, where ``symmetric``)."""
        obs = np.asarray(obs, dtype=np.float32)
        out = []
        for _, rows, osign, _ in self.layout.groups:
            x = obs[:, list(rows)] * np.asarray(osign, dtype=np.float32).reshape((1, -1) + (1,) * len(self.spatial))
            if len(self.spatial) == 1:
                w = x[:, :, self._idx[0]]  # (B, rows, n, win)
                w = np.moveaxis(w, 2, 1)  # (B, n, rows, win)
                if self.symmetric:  # own, then the means of the pairs 1, 2, ... points away
                    h = self.window // 2
                    w = np.concatenate([w[..., h:h + 1], 0.5 * (w[..., h + 1:] + w[..., h - 1::-1][..., :h])], axis=-1)
            else:
                iy, ix = self._idx
                w = x[:, :, iy[:, None, :, None], ix[None, :, None, :]]  # (B, rows, ny, nx, wy, wx)
                w = np.moveaxis(w, (2, 3), (1, 2)).reshape((x.shape[0], self.points, len(rows)) + w.shape[-2:])
            out.append(w)
        return np.concatenate(out, axis=1)

    def centres(self, obs: np.ndarray) -> np.ndarray:
        """The signed readings at each agent's own point, ``(B, n_agents, rows)``."""
        obs = np.asarray(obs, dtype=np.float32)
        out = []
        for _, rows, osign, _ in self.layout.groups:  # no window needed: the own column only
            x = obs[:, list(rows)] * np.asarray(osign, dtype=np.float32).reshape((1, -1) + (1,) * len(self.spatial))
            out.append(np.moveaxis(x.reshape(x.shape[:2] + (self.points,)), 1, 2))
        return np.concatenate(out, axis=1)

    def reset_history(self, obs: np.ndarray, members=None) -> None:
        """Start the history of ``members`` (all if None) with ``obs`` repeated."""
        w = self.windows(obs)
        B = w.shape[0]
        if self._buf is None or self._buf.shape[0] != B or members is None:
            self._buf = np.repeat(w[:, :, None], self.history, axis=2)
            return
        m = np.asarray(members)
        self._buf[m] = np.repeat(w[m][:, :, None], self.history, axis=2)

    def push(self, obs: np.ndarray) -> None:
        """Add the newest readings to the history (after a step)."""
        w = self.windows(obs)
        if self._buf is None or self._buf.shape[0] != w.shape[0]:
            self.reset_history(obs)
            return
        self._buf = np.concatenate([w[:, :, None], self._buf[:, :, :-1]], axis=2)

    def agent_obs(self) -> np.ndarray:
        """The history as agent observations, ``(B, n_agents, *agent_obs_shape)``, times
        ``obs_scale``."""
        b = self._buf
        out = b.reshape(b.shape[:2] + self.agent_obs_shape)
        return out * np.float32(self.obs_scale) if self.obs_scale != 1.0 else out

    # ---------------------------------------------------------------- actions, rewards
    def assemble(self, actions: np.ndarray) -> np.ndarray:
        """Agents' actions ``(B, n_agents)`` -> the env's actions ``(B, *action_shape)`` (float32,
        float64 where the actions are)."""
        a = np.asarray(actions)
        a = a.astype(np.float64 if a.dtype == np.float64 else np.float32).reshape(-1, self.n_agents)
        out = np.zeros((a.shape[0],) + self.action_shape, dtype=a.dtype)
        for g, (index, _, _, asign) in enumerate(self.layout.groups):
            part = asign * a[:, g * self.points : (g + 1) * self.points].reshape((-1,) + self.spatial)
            out[(slice(None),) + tuple(index)] = part
        return out

    def rewards(self, reward: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Per-agent rewards ``(B, n_agents)`` from the env's reward ``(B,)`` and the
        observation after the step."""
        r = np.asarray(reward, dtype=np.float64)[:, None]
        if self.local_weight == 0.0:
            return np.repeat(r, self.n_agents, axis=1)
        loc = self.layout.local_reward(self.centres(obs).astype(np.float64))
        return (1.0 - self.local_weight) * r + self.local_weight * loc

    def settings(self) -> dict:
        return {"window": self.window, "history": self.history, "local_weight": self.local_weight,
                "obs_scale": self.obs_scale, "symmetric": self.symmetric}
