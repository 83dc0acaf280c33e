"""One table of every Gymnasium id that flowenvs provides, registered on ``import flowenvs``.

Each id has an ``entry_point`` (a single :class:`gymnasium.Env`) and a
``vector_entry_point`` (a batched :class:`gymnasium.vector.VectorEnv` that steps all
members in one solver call), so both of these work::

    env = gym.make("RBCSuppress-v0")
    envs = gym.make_vec("RBCSuppress-v0", num_envs=8, vectorization_mode="vector_entry_point")

Episodes end inside the envs (after ``episode_time``), so no ``max_episode_steps`` /
TimeLimit wrapper is registered.
"""

from __future__ import annotations

__all__ = ["ENV_TABLE", "register_envs"]

ENV_TABLE: tuple[dict, ...] = (
    dict(
        id="RBCSuppress-v0",
        entry_point="flowenvs.envs.rbc:RBCSuppressEnv",
        vector_entry_point="flowenvs.envs.rbc:RBCSuppressVectorEnv",
        nondeterministic=False,
    ),
    dict(
        id="RBCSuppress3D-v0",
        entry_point="flowenvs.envs.rbc:RBCSuppress3DEnv",
        vector_entry_point="flowenvs.envs.rbc:RBCSuppress3DVectorEnv",
        nondeterministic=False,
    ),
    dict(
        id="RBCLinear-v0",
        entry_point="flowenvs.envs.rbc:RBCLinearEnv",
        vector_entry_point="flowenvs.envs.rbc:RBCLinearVectorEnv",
        nondeterministic=False,
    ),
    dict(
        id="ChannelDrag-v0",
        entry_point="flowenvs.envs.channel:ChannelDragEnv",
        vector_entry_point="flowenvs.envs.channel:ChannelDragVectorEnv",
        nondeterministic=False,
    ),
    dict(
        id="ChannelDrag3D-v0",
        entry_point="flowenvs.envs.channel:ChannelDrag3DEnv",
        vector_entry_point="flowenvs.envs.channel:ChannelDrag3DVectorEnv",
        nondeterministic=False,
    ),
    dict(
        id="ChannelLinear-v0",
        entry_point="flowenvs.envs.channel:ChannelLinearEnv",
        vector_entry_point="flowenvs.envs.channel:ChannelLinearVectorEnv",
        nondeterministic=False,
    ),
    dict(
        id="ChannelTurbulent-v0",
        entry_point="flowenvs.envs.channel_turbulent:ChannelTurbulentEnv",
        vector_entry_point="flowenvs.envs.channel_turbulent:ChannelTurbulentVectorEnv",
        nondeterministic=False,
    ),
)
"""Every registered id, with the keyword arguments passed to :func:`gymnasium.register`."""


def register_envs() -> list[str]:
    """Register every id of :data:`ENV_TABLE` that is not registered yet (idempotent).

    Returns the ids of the table.
    """
    import gymnasium as gym

    for entry in ENV_TABLE:
        if entry["id"] not in gym.registry:
            gym.register(**entry)
    return [e["id"] for e in ENV_TABLE]
