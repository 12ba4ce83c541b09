"""Pure-numpy physics of the two-piece dumbbell (no Gymnasium). SI units, batched."""
from .climber import ClimberProfile
from .equations import (SingularConfigurationError, check_configuration, full_terms,
                        reduced_terms, solve_accelerations)
from .full import STATE_NAMES, FullModel
from .integrate import SimResult, rk4_step, simulate, state_scale
from .kinematics import (angular_momentum, convert_state, energy, inertial_kinematics,
                         mass_center, state_from_kinematics)
from .reduced import CLIMBER_MODES, CircularModel

__all__ = [
    "ClimberProfile", "SingularConfigurationError", "check_configuration", "full_terms",
    "reduced_terms", "solve_accelerations", "STATE_NAMES", "FullModel", "SimResult", "rk4_step",
    "simulate", "state_scale", "angular_momentum", "convert_state", "energy",
    "inertial_kinematics", "mass_center", "state_from_kinematics", "CLIMBER_MODES",
    "CircularModel",
]
