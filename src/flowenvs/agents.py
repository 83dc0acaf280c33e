"""The agent registry: every reference controller by name, and the KEY=VALUE parsing of
env keyword arguments, shared by the ``flowenvs`` command, the benchmark and the training
scripts.

``AGENTS`` maps a name to a factory ``(env, options) -> agent``; ``options`` is any object
with the attributes of :data:`DEFAULT_OPTIONS` (the command line's parsed arguments).
:func:`make_agent` builds one by name, or a trained model from ``model:PATH``.
"""

from __future__ import annotations

from types import SimpleNamespace

__all__ = ["AGENTS", "CHANNEL_ONLY", "DEFAULT_OPTIONS", "make_agent", "parse_value", "parse_kwargs", "parse_gains", "parse_heights",
           "add_agent_options"]

DEFAULT_OPTIONS = SimpleNamespace(gain=3.0, z_s=0.5, gains=None, lqg_order=8, opposition_gain=1.0)
"""Agent options and their defaults: the proportional gain K and sensor plane (or ``gains``,
one per sensor plane: the static local law, which then replaces them; the agent ``local_law``
has them designed for the env), the states per
wavenumber of the reduced-order LQG, and the opposition-control gain (1, Choi, Moin & Kim
1994)."""


def _zero(env, opts):
    from .controllers import ZeroController

    return ZeroController.from_env(env)


def _proportional(env, opts):
    from .controllers import ProportionalController

    gains = getattr(opts, "gains", None)
    if gains is not None:
        return ProportionalController.from_env(env, gains=gains)
    return ProportionalController.from_env(env, gain=opts.gain, z_s=opts.z_s)


def _local_law(env, opts):
    """The static local law of the shipped learners' class with its gains designed for the env
    at its own Ra (:meth:`~flowenvs.controllers.ProportionalController.local_design`); convection
    envs only."""
    from .controllers import ProportionalController

    p = getattr(getattr(env, "unwrapped", env), "params", None)
    if not hasattr(p, "Ra") or not hasattr(p, "sensor_heights"):
        raise ValueError("local_law: a convection env is needed (its Ra and sensor planes)")
    return ProportionalController.local_design(env)


def _lqg(env, opts):
    from .controllers.lqg import LQGController

    return LQGController.from_env(env)


def _lqg_reduced(env, opts):
    from .controllers.lqg import LQGController

    return LQGController.from_env(env, order=getattr(opts, "lqg_order", 8), reduction="balanced")


def _channel_lqg(env, opts):
    """The channel LQG (Lee, Cortelezzi, Kim & Speyer 2001): per streamwise wavenumber in
    2D, per (kx, kz) pair in 3D (``ChannelDrag3D-v0``: du/dy sensors; ``ChannelTurbulent-v0``:
    du/dy and dw/dy, the wall-shear cost; docs/channel-lqg.md)."""
    from .controllers.channel_lqg import ChannelLQG

    gamma = getattr(opts, "channel_lqg_gamma", None)
    return ChannelLQG.from_env(env) if gamma is None else ChannelLQG.from_env(env, gamma=gamma)


def _travelling_wave(env, opts):
    """The report's wave (a = 0.1, c = -2, varicose) at alpha = 0.5, or, in a box that
    alpha = 0.5 does not fit (the minimal channel, Lx = 2.67), at the box's fundamental
    ``2 pi / Lx`` (2.35 there): the longest wave the box holds."""
    import math

    from .controllers.travelling_wave import TravellingWave

    u = getattr(env, "unwrapped", env)
    box_alpha = float(getattr(getattr(u, "config", None), "alpha", 0.5))
    h = 0.5 / box_alpha
    if abs(h - round(h)) <= 1e-9 * max(1.0, h) and round(h) >= 1:
        return TravellingWave.from_env(env)
    if not math.isfinite(box_alpha) or box_alpha <= 0:  # pragma: no cover (configs validate alpha)
        raise ValueError(f"travelling_wave: bad box wavenumber {box_alpha!r}")
    return TravellingWave.from_env(env, alpha=box_alpha)


def _opposition(env, opts):
    from .controllers.opposition import OppositionControl

    return OppositionControl.from_env(env, gain=getattr(opts, "opposition_gain", 1.0))


AGENTS = {
    "zero": _zero,
    "proportional": _proportional,
    "local_law": _local_law,
    "lqg": _lqg,
    "lqg_reduced": _lqg_reduced,
    "travelling_wave": _travelling_wave,
    "channel_lqg": _channel_lqg,
    "opposition": _opposition,
}
"""Agent name -> factory ``(env, options) -> agent``."""

CHANNEL_ONLY = ("travelling_wave", "opposition", "channel_lqg")
"""Agents that apply to channel envs only."""


def make_agent(name: str, env, options=None):
    """Build the named agent for ``env``: a name of :data:`AGENTS`, or ``model:PATH`` for a
    trained SB3 model (:meth:`flowenvs.controllers.sb3_agent.SB3Agent.load`)."""
    if name.startswith("model:"):
        from .controllers.sb3_agent import SB3Agent

        return SB3Agent.load(name[len("model:"):], env=env)
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; available: {sorted(AGENTS)}")
    return AGENTS[name](env, options if options is not None else DEFAULT_OPTIONS)


def parse_value(v: str):
    """A command-line value: int, then float, then ``True``/``False``, ``None``, a tuple of
    numbers for comma-separated numbers (``sensor_heights=0.1,0.5,0.9``), else the string."""
    for cast in (int, float):
        try:
            return cast(v)
        except ValueError:
            pass
    if "," in v:
        items = [parse_value(x.strip()) for x in v.split(",")]
        if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in items):
            return tuple(items)
    if v in ("True", "False"):
        return v == "True"
    if v == "None":  # e.g. plane_y_plus=None
        return None
    return v


def parse_gains(text: str) -> tuple:
    """``"10,30,12"`` -> ``(10.0, 30.0, 12.0)`` (the ``--gains`` of the command line)."""
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"expected comma-separated numbers, got {text!r}") from None


def parse_heights(text: str) -> tuple:
    """``"0.1,0.5,0.9"`` -> ``(0.1, 0.5, 0.9)``: sensor-plane heights, each strictly between the
    walls (the scripts' ``--sensor-heights``); a ``ValueError`` otherwise."""
    from .linear._checks import check_heights

    return check_heights(parse_gains(text))


def add_agent_options(parser) -> None:
    """The command-line options of the agents (those of :data:`DEFAULT_OPTIONS`), for
    ``flowenvs run`` and ``flowenvs benchmark``."""
    d = DEFAULT_OPTIONS
    parser.add_argument("--gain", type=float, default=d.gain, help=f"proportional gain K (default {d.gain:g})")
    parser.add_argument("--z-s", dest="z_s", type=float, default=d.z_s, help="sensor plane of the proportional law")
    parser.add_argument("--gains", type=parse_gains, default=d.gains, metavar="K1,K2,...",
                        help="one proportional gain per sensor plane (the static local law; replaces --gain, --z-s)")
    parser.add_argument("--lqg-order", dest="lqg_order", type=int, default=d.lqg_order,
                        help=f"states per wavenumber of the balanced-truncation lqg_reduced compensator (default {d.lqg_order})")
    parser.add_argument("--opposition-gain", dest="opposition_gain", type=float, default=d.opposition_gain,
                        help=f"gain of opposition control, v_w = -gain v(y_d) (default {d.opposition_gain:g})")


def parse_kwargs(items) -> dict:
    """``["KEY=VALUE", ...]`` -> ``{KEY: parse_value(VALUE)}``; a ``ValueError`` for an
    item without ``=``."""
    out = {}
    for item in items or []:
        k, sep, v = item.partition("=")
        if not sep or not k:
            raise ValueError(f"expected KEY=VALUE, got {item!r}")
        out[k] = parse_value(v)
    return out
