"""SDRE with a prescribed degree of stability: :mod:`.controller` (``SDREController``, the
decisions), :mod:`.riccati` (the CARE solver routes), :mod:`._sdc_fast` (the compiled
factorization), :mod:`.policy` (``SDREPolicy``, SB3's ``predict``) and :mod:`.defaults`."""
from .controller import SDREController
from .policy import SDREPolicy

__all__ = ["SDREController", "SDREPolicy"]
