"""The true parameters of an episode, drawn at each reset (``randomize`` kwarg of every task).

The env's ``params`` (and ``task``, ``model``) are the episode's truth; ``nominal_params`` and
``nominal_task`` stay the ones the env was made with, the belief a controller is entitled to by
default. ``randomize`` is

- a dict ``{name: r}`` of :class:`~tss_gym.params.TSSParams` fields and relative half-ranges
  ``r`` in [0, 1): each drawn uniformly in ``nominal * [1 - r, 1 + r]``, one ``random()`` double
  per name in sorted order (e.g. ``{"m_B": 0.5, "m_D": 0.3, "tether_length": 0.2}``);
- or a callable ``f(rng) -> TSSParams`` taking the episode's parameter generator.

``j2`` (every task, default 0) is the Earth's J2 of the truth only, an unmodelled perturbation:
the truth is drawn around ``nominal.replace(j2=j2)`` (a dict may randomize ``j2`` too), while
``nominal_params`` keep the ``j2`` of the env's ``params`` (0 by default), what a controller
models. Without ``randomize`` that truth is the same every episode. A callable sets the whole
truth itself, so it does not combine with the ``j2`` kwarg (set ``j2`` in the ``TSSParams`` it
returns).

The generator is spawned from the reset seed's ``SeedSequence`` before the sensing options' one,
so the start states do not change and the same seed draws the same truth.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..params import TSSParams, check_range

#: The parameters a dict may randomize (every float field of TSSParams).
FIELDS = tuple(f.name for f in dataclasses.fields(TSSParams))


def check_j2(j2) -> float:
    """The ``j2`` kwarg (dimensionless, the truth's J2) in [0, inf), else ValueError naming it."""
    if isinstance(j2, bool) or not isinstance(j2, (int, float, np.integer, np.floating)):
        raise ValueError(f"j2 = {j2!r} must be a number in [0, inf)")
    return check_range("j2", j2, 0.0, low_open=False)


@dataclasses.dataclass(frozen=True)
class ParamDistribution:
    """How an episode's true parameters are drawn (module doc)."""

    nominal: TSSParams  # the centre of the draws: the env's parameters with the truth's j2
    ranges: tuple = ()  # ((name, r), ...) in sorted order
    sampler: object = None  # a callable f(rng) -> TSSParams, or None

    @property
    def fixed(self) -> bool:
        """Whether nothing is drawn: the truth is ``nominal`` in every episode (``j2`` alone)."""
        return not self.ranges and self.sampler is None

    @classmethod
    def build(cls, randomize, nominal: TSSParams, j2=0.0) -> "ParamDistribution | None":
        """The distribution of ``randomize`` and the truth's ``j2`` (None: the truth is
        ``nominal``); ValueError naming bad entries and the allowed ranges."""
        j2 = check_j2(j2)
        centre = nominal.replace(j2=j2) if j2 > 0 else nominal
        if randomize is None:
            return None if j2 == 0 else cls(centre)
        if callable(randomize):
            if j2 > 0:
                raise ValueError(f"j2 = {j2!r} with a callable randomize: the callable returns the "
                                 "whole truth; set j2 in the TSSParams it returns")
            return cls(nominal, (), randomize)
        if not isinstance(randomize, dict) or not randomize:
            raise ValueError(f"randomize = {randomize!r} must be None, a non-empty dict "
                             f"{{name: relative half-range}} of {FIELDS}, or a callable rng -> "
                             "TSSParams")
        ranges = []
        for name in sorted(randomize):
            if name not in FIELDS:
                raise ValueError(f"randomize[{name!r}]: not a TSSParams field; one of {FIELDS}")
            value = randomize[name]
            if isinstance(value, (tuple, list, np.ndarray)):
                raise ValueError(f"randomize[{name!r}] = {value!r}: expected one number, the "
                                 f"relative half-range r in [0, 1] (the truth is drawn uniformly "
                                 f"in nominal * [1 - r, 1 + r]); a (low, high) pair of factors is "
                                 f"not accepted")
            r = check_range(f"randomize[{name!r}]", value, 0.0, 1.0, low_open=False)
            ranges.append((name, r))
        return cls(centre, tuple(ranges), None)

    def draw(self, rng: np.random.Generator | None) -> TSSParams:
        """The truth of one episode (``rng`` unused when :attr:`fixed`)."""
        if self.fixed:
            return self.nominal
        if self.sampler is not None:
            p = self.sampler(rng)
            if not isinstance(p, TSSParams):
                raise ValueError(f"randomize's callable returned {p!r}; expected a TSSParams")
            return p
        values = {name: getattr(self.nominal, name) * (1.0 - r + 2.0 * r * rng.random())
                  for name, r in self.ranges}
        return dataclasses.replace(self.nominal, **values)
