"""Validated, frozen physical parameters of the two-piece dumbbell (SI units).

Defaults are the paper's section 4.1 values; the lost ones are our choices (``docs/MODEL.md``).
"""
from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

EARTH_MU = 3.986004418e14  # m^3/s^2
EARTH_RATE = 7.2921e-5  # rad/s, the paper's lost omega0: the Earth's rotation rate (docs/MODEL.md)
EARTH_J2 = 1.08263e-3  # dimensionless, the Earth's second zonal harmonic (its oblateness)
EARTH_RADIUS = 6_378_137.0  # m, the Earth's equatorial radius (WGS 84), the reference of J2

#: Reference-circle radius of each formulation's reduced model, m (docs/MODEL.md).
ORBIT_RADIUS = {"A": 42_522e3, "C": 47_522e3}


def check_range(name: str, value, low=None, high=None, low_open=True, high_open=True):
    """Raise ``ValueError`` naming ``name`` and its allowed range unless value lies in it.
    ``value`` must be a real number: a string, a bool or a sequence is refused by name (``float``
    would read ``"240"`` as 240 and fail on a tuple with a ``TypeError`` naming nothing)."""
    scalar_array = (isinstance(value, np.ndarray) and value.ndim == 0
                    and np.issubdtype(value.dtype, np.number))
    if isinstance(value, (str, bytes, bool, np.bool_)) or not (
            isinstance(value, numbers.Real) or scalar_array):
        raise ValueError(f"{name} = {value!r} must be a real number (int or float), "
                         f"not {type(value).__name__}")
    v = float(value)
    ok = math.isfinite(v)
    if ok and low is not None:
        ok = v > low if low_open else v >= low
    if ok and high is not None:
        ok = v < high if high_open else v <= high
    if not ok:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        lb = "(" if low_open or low is None else "["
        hb = ")" if high_open or high is None else "]"
        raise ValueError(f"{name} = {value!r} is outside the allowed range {lb}{lo}, {hi}{hb}")
    return v


def check_int(name: str, value, low: int) -> int:
    """An integer >= low, else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} = {value!r} must be an integer in [{low}, inf)")
    return int(value)


@dataclasses.dataclass(frozen=True)
class TSSParams:
    """Physical parameters.

    Attributes:
        m_A, m_B, m_D: masses of end satellite A, climber B, end satellite D, kg.
        tether_length: total tether length L, m.
        mu: gravitational parameter of the Earth, m^3/s^2.
        orbit_radius: radius r0 of the reduced models' reference circle, m.
        orbit_rate: angular rate omega0 of that circle, rad/s (also the initial
            orbital rate of the free-libration state).
        l_min: closest approach of the climber to a tether end that simulations and
            environments accept, m; the mass matrix is singular at l1 = 0 and l1 = L.
        j2: the Earth's J2 zonal harmonic, dimensionless, >= 0 (default 0: the central field
            only; ``EARTH_J2`` = 1.08263e-3 is the Earth's). With it every mass feels the
            potential ``-mu/|R| - mu j2 earth_radius^2 / (2 |R|^3)`` per unit mass, the J2 field
            in the equatorial plane, which the planar model takes as its orbit plane
            (``docs/MODEL.md``).
        earth_radius: the equatorial radius that ``j2`` refers to, m (``EARTH_RADIUS``).
    """

    m_A: float = 10_000.0
    m_B: float = 100.0
    m_D: float = 10_000.0
    tether_length: float = 10_000e3
    mu: float = EARTH_MU
    orbit_radius: float = ORBIT_RADIUS["A"]
    orbit_rate: float = EARTH_RATE
    l_min: float = 50e3
    j2: float = 0.0
    earth_radius: float = EARTH_RADIUS

    def __post_init__(self):
        for name in ("m_A", "m_B", "m_D", "tether_length", "mu", "orbit_radius", "orbit_rate",
                     "earth_radius"):
            object.__setattr__(self, name, check_range(name, getattr(self, name), 0.0))
        check_range("l_min", self.l_min, 0.0, self.tether_length / 2)
        object.__setattr__(self, "l_min", float(self.l_min))
        object.__setattr__(self, "j2", check_range("j2", self.j2, 0.0, low_open=False))

    @classmethod
    def for_formulation(cls, formulation: str, **overrides) -> "TSSParams":
        """Defaults with the reference-circle radius of ``formulation`` ('A' or 'C')."""
        f = check_formulation(formulation)
        overrides.setdefault("orbit_radius", ORBIT_RADIUS[f])
        return cls(**overrides)

    def replace(self, **changes) -> "TSSParams":
        return dataclasses.replace(self, **changes)

    @property
    def total_mass(self) -> float:
        return self.m_A + self.m_B + self.m_D

    @property
    def mass_ratios(self) -> tuple[float, float, float]:
        """(mu_A, mu_B, mu_D) = m_i / M."""
        M = self.total_mass
        return self.m_A / M, self.m_B / M, self.m_D / M

    def check_l1(self, l1, name: str = "l1") -> float:
        """Validate a climber position 0 < l1 < L."""
        return check_range(name, l1, 0.0, self.tether_length)


def check_formulation(formulation: str) -> str:
    f = str(formulation).upper()
    if f not in ("A", "C"):
        raise ValueError(f"formulation = {formulation!r} is not one of 'A', 'C'")
    return f
