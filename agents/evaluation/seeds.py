"""The three disjoint seed ranges of the benchmark protocol, enforced in code.

Every reset seed belongs to exactly one purpose:

==============  ===============================  ============================================
range           seeds                            used for
==============  ===============================  ============================================
``TRAINING``    [0, 1,000,000,000)               training envs: run ``s`` resets from its own
                                                 block ``[s * RUN_BLOCK, (s + 1) * RUN_BLOCK)``
                                                 (:func:`training_reset_seeds`)
``VALIDATION``  [1,000,000,000, 1,100,000,000)   every choice: alpha, checkpoints, the seed
                                                 picked to ship, hyperparameters
``TEST``        [1,100,000,000, 1,200,000,000)   reported numbers only
==============  ===============================  ============================================

The ranges stay below ``2**32`` (numpy's legacy seeding, which SB3's ``set_random_seed`` uses).
A run whose reset seeds would leave its range raises :class:`SeedRangeError` before it starts.

Two schemes made training runs (``run.json``'s ``seed_scheme``):

- ``"block"`` (runs made since the scheme was introduced): copy ``i`` of run ``s`` in its
  ``k``-th invocation (0 for the first, 1 for the first resume, ...) resets from
  ``s * RUN_BLOCK + k * n_envs + i``, so two runs never share a start stream
  (:func:`check_training_block`);
- ``"offset"`` (earlier runs, the committed agents): copy ``i`` of run ``s`` reset from
  ``s + i``, so runs 0..4 with 128 copies shared most of their streams
  (:func:`check_training_run`).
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


#: reset seeds of one training run under the ``"block"`` scheme
RUN_BLOCK = 1_000_000
#: the largest run seed whose block lies in the training range
MAX_RUN_SEED = TRAINING.stop // RUN_BLOCK - 1
SEED_SCHEMES = ("block", "offset")


def training_reset_seeds(seed: int, n_envs: int, invocation: int = 0) -> list[int]:
    """The ``"block"`` scheme: the reset seeds of the ``n_envs`` copies of run ``seed`` in its
    ``invocation``-th start (0: the first, 1: the first resume, ...), ``seed * RUN_BLOCK +
    invocation * n_envs + i``; :class:`SeedRangeError` unless they lie in the run's own block."""
    check_training_block(seed, n_envs, invocation)
    first = int(seed) * RUN_BLOCK + int(invocation) * int(n_envs)
    return [first + i for i in range(int(n_envs))]


def check_training_block(seed: int, n_envs: int, invocation: int = 0) -> None:
    """Raise :class:`SeedRangeError` unless run ``seed``'s copies in its ``invocation``-th start
    reset inside the run's block ``[seed * RUN_BLOCK, (seed + 1) * RUN_BLOCK)`` (so inside
    ``TRAINING``, and disjoint from every other run's)."""
    seed, n_envs, invocation = int(seed), int(n_envs), int(invocation)
    what = f"training run seed {seed} with {n_envs} envs, invocation {invocation}"
    if not 0 <= seed <= MAX_RUN_SEED:
        raise SeedRangeError(f"{what}: seed = {seed} must be an integer in [0, {MAX_RUN_SEED}] "
                             f"(one block of {RUN_BLOCK:,} reset seeds per run in the training "
                             f"range [{TRAINING.start:,}, {TRAINING.stop:,}))")
    if n_envs < 1 or invocation < 0:
        raise SeedRangeError(f"{what}: n_envs must be an integer in [1, inf) and invocation in "
                             "[0, inf)")
    block = SeedRange(f"run {seed}'s block", seed * RUN_BLOCK, (seed + 1) * RUN_BLOCK)
    block.check(seed * RUN_BLOCK + invocation * n_envs, n_envs, what=what)


def check_training_run(seed: int, n_envs: int, start_steps: int = 0) -> None:
    """The ``"offset"`` scheme of the earlier runs: a training run (or a resumed one) resets its
    ``n_envs`` copies from ``seed + start_steps + i``: all of them must be training seeds."""
    TRAINING.check(int(seed) + int(start_steps), int(n_envs),
                   what=f"training run seed {seed} with {n_envs} envs resumed at step {start_steps}")
