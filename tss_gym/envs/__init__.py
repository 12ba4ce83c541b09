"""Gymnasium environments of the tss-gym task suite (see ``core`` for the shared contract)."""
from .climber_transfer import ClimberTransferEnv
from .climber_transit import ClimberTransitEnv
from .core import TaskSpec, TSSEnv
from .full_orbit import FullOrbitEnv
from .libration import LibrationEnv

__all__ = ["TaskSpec", "TSSEnv", "LibrationEnv", "ClimberTransitEnv", "ClimberTransferEnv",
           "FullOrbitEnv"]
