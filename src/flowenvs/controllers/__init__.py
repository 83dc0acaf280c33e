"""Reference controllers, each an agent with the SB3 ``predict`` signature."""

from .base import Controller, ZeroController, resample_periodic
from .lqg import LQGController
from .scheduled_lqg import ScheduledLaw, ScheduledLQG
from .opposition import OppositionControl
from .proportional import ProportionalController
from .travelling_wave import TravellingWave

__all__ = ["Controller", "ZeroController", "ProportionalController", "LQGController", "ScheduledLQG", "ScheduledLaw",
           "TravellingWave",
           "OppositionControl", "resample_periodic"]
