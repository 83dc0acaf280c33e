"""flowenvs: Gymnasium environments for active flow control."""
__version__ = "0.2.0"

from .registration import register_envs as _register_envs

_register_envs()
