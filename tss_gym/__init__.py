"""tss-gym: libration control of a tethered satellite system (two-piece dumbbell)."""
from .params import TSSParams

__version__ = "0.1.0"
__all__ = ["TSSParams"]
