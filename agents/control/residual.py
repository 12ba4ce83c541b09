"""A residual policy: a base controller's action plus a bounded learned correction,

    a = clip(base(obs) + scale * clip(r(obs), -1, 1), -1, 1),

with ``base`` SDRE with a prescribed degree of stability deciding on the same observation and
``r`` any model with SB3's ``predict`` (the trainer's side: :mod:`agents.rl.residual`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .sdre.policy import SDREPolicy

#: Default bound of the residual, in action units (the action box is [-1, 1]).
DEFAULT_SCALE = 0.3


@dataclass(frozen=True)
class ResidualSpec:
    """What a residual agent adds its output to.

    Attributes:
        base: the base controller, ``'sdre'`` (SDRE with a prescribed degree of stability).
        alpha: the base's degree of stability, 1/s (>= 0).
        scale: the residual's bound, action units in (0, 2].
    """

    base: str = "sdre"
    alpha: float = 0.0
    scale: float = DEFAULT_SCALE

    def __post_init__(self):
        if self.base != "sdre":
            raise ValueError(f"base = {self.base!r} is not one of ['sdre']")
        if not (isinstance(self.alpha, (int, float)) and np.isfinite(self.alpha) and self.alpha >= 0):
            raise ValueError(f"alpha = {self.alpha!r} must be a real number in [0, inf) 1/s")
        if not (isinstance(self.scale, (int, float)) and 0.0 < self.scale <= 2.0):
            raise ValueError(f"scale = {self.scale!r} must be a real number in (0, 2]")

    def as_dict(self) -> dict:
        return {"base": self.base, "alpha": float(self.alpha), "scale": float(self.scale)}

    @classmethod
    def from_dict(cls, d: dict) -> "ResidualSpec":
        unknown = sorted(set(d) - {"base", "alpha", "scale"})
        if unknown:
            raise ValueError(f"residual: unknown keys {unknown}; allowed: ['alpha', 'base', 'scale']")
        return cls(**d)

    def base_policy(self, env):
        """The base controller of ``env`` (a Gymnasium env, a native vector env or its SB3
        adapter), believing the env's nominal parameters."""
        return SDREPolicy(env, alpha=self.alpha)


def combine(base_action, residual, scale: float) -> np.ndarray:
    """``clip(base + scale * clip(residual, -1, 1), -1, 1)`` as float32."""
    r = np.clip(np.asarray(residual, dtype=np.float64), -1.0, 1.0)
    return np.clip(np.asarray(base_action, dtype=np.float64) + scale * r, -1.0, 1.0).astype(np.float32)


class ResidualPolicy:
    """``predict(obs)`` of a residual agent: the base's action plus ``scale`` times the residual
    model's (any object with SB3's ``predict``); deterministic by default."""

    def __init__(self, model, spec: ResidualSpec, env):
        self.model, self.spec = model, spec
        self.base = spec.base_policy(env)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        base, _ = self.base.predict(observation, episode_start=episode_start)
        r, state = self.model.predict(observation, state=state, episode_start=episode_start,
                                      deterministic=deterministic)
        return combine(base, r, self.spec.scale), state

    @property
    def alpha(self) -> float:
        """The base's degree of stability, 1/s (what the benchmark's rows record)."""
        return float(self.spec.alpha)

    @property
    def fallback_counts(self) -> dict:
        """The base's gain routes (SDRE fallbacks are counted, never silent)."""
        return self.base.fallback_counts

    def reset_counts(self) -> None:
        """Zero the base's route counts (per-episode counts, as :class:`SDREPolicy`'s)."""
        self.base.reset_counts()
