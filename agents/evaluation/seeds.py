"""The three disjoint seed ranges of the benchmark protocol, enforced in code.

Every reset seed belongs to exactly one purpose:

==============  ===============================  ============================================
range           seeds                            used for
==============  ===============================  ============================================
``TRAINING``    [0, 1,000,000,000)               training envs: a run's ``--seed``, plus the
                                                 vector-env copy offset (``+ i``) and the resume
                                                 offset (``+ steps done``)
``VALIDATION``  [1,000,000,000, 1,100,000,000)   every choice: alpha, checkpoints, the seed
                                                 picked to ship, hyperparameters
``TEST``        [1,100,000,000, 1,200,000,000)   reported numbers only
==============  ===============================  ============================================

The ranges stay below ``2**32`` (numpy's legacy seeding, which SB3's ``set_random_seed`` uses).
A run whose reset seeds would leave its range raises :class:`SeedRangeError` before it starts.
"""
from __future__ import annotations

import dataclasses


class SeedRangeError(ValueError):
    """Seeds that would leave their protocol range (training reaching validation or test)."""


@dataclasses.dataclass(frozen=True)
class SeedRange:
    """Seeds ``[start, stop)`` reserved for one purpose."""

    name: str
    start: int
    stop: int

    def __contains__(self, seed) -> bool:
        return self.start <= int(seed) < self.stop

    def seeds(self, n: int, offset: int = 0) -> list[int]:
        """``n`` consecutive seeds from ``start + offset`` (all inside the range, else raises)."""
        self.check(self.start + offset, n, what=f"{n} {self.name} seeds from offset {offset}")
        return [self.start + offset + i for i in range(n)]

    def check(self, first: int, count: int = 1, what: str = "seeds") -> None:
        """Raise :class:`SeedRangeError` unless ``first .. first + count - 1`` lie in the range."""
        first, count = int(first), int(count)
        if count < 1:
            raise SeedRangeError(f"{what}: count = {count} must be an integer in [1, inf)")
        last = first + count - 1
        if first < self.start or last >= self.stop:
            raise SeedRangeError(f"{what}: seeds {first}..{last} leave the {self.name} range "
                                 f"[{self.start:,}, {self.stop:,})")


TRAINING = SeedRange("training", 0, 1_000_000_000)
VALIDATION = SeedRange("validation", 1_000_000_000, 1_100_000_000)
TEST = SeedRange("test", 1_100_000_000, 1_200_000_000)
RANGES = (TRAINING, VALIDATION, TEST)
#: validation episodes that score a finished run or a baseline's setting (sweeps, the benchmark)
DEFAULT_VALIDATION_EPISODES = 20


def purpose_of(seed: int) -> str:
    """The name of the range that holds ``seed`` ('training', 'validation', 'test')."""
    for r in RANGES:
        if seed in r:
            return r.name
    raise SeedRangeError(f"seed {seed} lies in no protocol range (largest {TEST.stop - 1:,})")


def check_training_run(seed: int, n_envs: int, start_steps: int = 0) -> None:
    """A training run (or a resumed one) resets its ``n_envs`` copies from
    ``seed + start_steps + i``: all of them must be training seeds."""
    TRAINING.check(int(seed) + int(start_steps), int(n_envs),
                   what=f"training run seed {seed} with {n_envs} envs resumed at step {start_steps}")
