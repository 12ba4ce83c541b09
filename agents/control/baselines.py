"""Reference policies with the SB3 ``predict`` interface: zero torque, random, the PD law, SDRE.

Any object with ``predict(obs, state=None, episode_start=None, deterministic=True) ->
(action, state)`` can be scored by :func:`agents.evaluation.evaluate_policy_on`; zero torque and
SDRE are the references every comparison includes, the PD law a simple untuned floor.
"""
from __future__ import annotations

import numpy as np

from .sdre.policy import SDREPolicy, task_of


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


#: The PD law's default gains (action units per unit of the task's scaled error).
PD_DEFAULT_GAINS = {"kp": 0.5, "kd": 0.5, "kp_l": 1.0, "kd_l": 2.0}

#: Multiples of the default gains that the benchmark's tuned PD tries, on each of the two axes
#: (proportional gains ``kp``, ``kp_l``; derivative gains ``kd``, ``kd_l``): a 5 x 5 grid from a
#: quarter to four times the defaults, log-spaced.
PD_GAIN_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)


class PDPolicy:
    """A PD law on the task's scaled error, from the observation alone:
    ``a_k = -kp e_theta_k - kd e_theta_k_dot`` per angle and, where the climber is actuated,
    ``a_l = -kp_l e_l1 - kd_l e_l1_dot``; clipped to [-1, 1]. Order-one gains (no tuning):
    the defaults (:data:`PD_DEFAULT_GAINS`) are those of the env docs' zero-vs-PD measurement
    (``tss_gym.envs._measure``); :meth:`scaled` multiplies them."""

    name = "PD"

    def __init__(self, env, kp: float = 0.5, kd: float = 0.5, kp_l: float = 1.0, kd_l: float = 2.0):
        self.task = task_of(env)
        self.kp, self.kd, self.kp_l, self.kd_l = kp, kd, kp_l, kd_l

    @classmethod
    def scaled(cls, env, kp_scale: float = 1.0, kd_scale: float = 1.0) -> "PDPolicy":
        """The default gains with the proportional ones (``kp``, ``kp_l``) times ``kp_scale`` and
        the derivative ones (``kd``, ``kd_l``) times ``kd_scale`` (both real numbers > 0)."""
        for name, v in (("kp_scale", kp_scale), ("kd_scale", kd_scale)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) \
                    or not np.isfinite(v) or v <= 0:
                raise ValueError(f"{name} = {v!r} must be a real number in (0, inf)")
        g = PD_DEFAULT_GAINS
        return cls(env, kp=g["kp"] * kp_scale, kd=g["kd"] * kd_scale, kp_l=g["kp_l"] * kp_scale,
                   kd_l=g["kd_l"] * kd_scale)

    @property
    def gains(self) -> dict:
        """{"kp", "kd", "kp_l", "kd_l"}."""
        return {"kp": self.kp, "kd": self.kd, "kp_l": self.kp_l, "kd_l": self.kd_l}

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        task = self.task
        obs = np.asarray(observation, dtype=float)
        t, x = task.decode(obs)
        e = task.error(t, x, task.decode_target(obs))
        (i1, i2), (j1, j2) = task.angle_index, task.rate_index
        cols = [-self.kp * e[..., i1] - self.kd * e[..., j1],
                -self.kp * e[..., i2] - self.kd * e[..., j2]]
        if task.n_act == 3:
            k1, k2 = task.climber_index
            cols.append(-self.kp_l * e[..., k1] - self.kd_l * e[..., k2])
        return np.clip(np.stack(cols, axis=-1), -1.0, 1.0).astype(np.float32), state


def make_sdre(env, alpha: float = 0.0, **kwargs) -> SDREPolicy:
    """``SDREPolicy(env, alpha=alpha, **kwargs)``."""
    return SDREPolicy(env, alpha=alpha, **kwargs)
