"""Controllers for the tss-gym tasks: the SDRE baseline (``SDREPolicy``) and the RL agents."""
from .policy import SDREPolicy
from .sdre import SDREController

__all__ = ["SDREPolicy", "SDREController"]
