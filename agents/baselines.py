"""Reference policies with the SB3 ``predict`` interface: zero torque, and a loader for SDRE.

Any object with ``predict(obs, state=None, episode_start=None, deterministic=True) ->
(action, state)`` can be scored by :func:`agents.evaluate.evaluate_policy_on`; these are the
two non-learned references the comparison always includes.
"""
from __future__ import annotations

import numpy as np


class ZeroPolicy:
    """Applies zero action (zero torque, zero climber drive) whatever the observation."""

    name = "zero"

    def __init__(self, env_or_space):
        space = getattr(env_or_space, "action_space", env_or_space)
        self.action_space = space
        self._zero = np.zeros(space.shape, dtype=space.dtype)
        obs_space = getattr(env_or_space, "observation_space", None)
        self._obs_ndim = len(obs_space.shape) if obs_space is not None else 1

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if obs.ndim <= self._obs_ndim:
            return self._zero.copy(), state
        # a batch of observations (a vector env): one zero action per row
        return np.broadcast_to(self._zero, (obs.shape[0],) + self._zero.shape).copy(), state


class RandomPolicy:
    """Uniform random actions from a seeded generator (a floor for sanity checks)."""

    name = "random"

    def __init__(self, env_or_space, seed: int = 0):
        space = getattr(env_or_space, "action_space", env_or_space)
        self.action_space = space
        self.rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        low, high = self.action_space.low, self.action_space.high
        return self.rng.uniform(low, high).astype(self.action_space.dtype), state


def sdre_available() -> bool:
    """True when the SDRE baseline (``agents.SDREPolicy``) can be imported."""
    return _sdre_class() is not None


def _sdre_class():
    try:
        from agents import SDREPolicy  # the SDRE issue's export
        return SDREPolicy
    except Exception:
        pass
    try:
        from agents.sdre import SDREPolicy
        return SDREPolicy
    except Exception:
        return None


def make_sdre(env, alpha: float = 0.0, **kwargs):
    """``SDREPolicy(env, alpha=alpha)``; raises ImportError with a clear message if absent."""
    cls = _sdre_class()
    if cls is None:
        raise ImportError("the SDRE baseline (agents.SDREPolicy, agents/sdre.py) is not available")
    return cls(env, alpha=alpha, **kwargs)
