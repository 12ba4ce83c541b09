"""A training run's cap on the cost of one env step (the yaml key ``step_cost_cap``).

Near the tether's ends the climber's segment is short and its libration rate grows as the
inverse square of its length: a single RK4 step there can return rates of ~1e3 orbit rates, and a
step cost of ~1e11 where a whole episode costs ~1e3. One such step among a run's first rollouts
sets ``VecNormalize``'s running return variance so high that every later normalized reward is
~0 and the run never learns (FullOrbit-A-v2, training seed 101: a step cost of 1.13e11 at step 56,
the validation cost then rising from the untrained policy's for 900k steps).

The cap replaces a step's reward ``r`` by ``max(r, -cap)`` in training only: the episode still
ends where the task ends it (its early-end penalty included, below the cap), the agent still
learns that the step is the worst it can take, and every evaluation scores the task's own cost.
Each capped step is counted, with the largest cost capped, in ``run.json``'s
``step_cost_cap`` (:meth:`VecStepCostCap.record`) and in the step's ``info``
(``step_cost_capped``: the task's cost of that step). :class:`StepCostCapWrapper` is the same cap
on a single env, for rl-zoo3 (``env_wrapper``).
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper  # the optional 'train' extra

#: the ``info`` key of a capped step: the task's own cost of that step (-reward)
INFO_KEY = "step_cost_capped"


def check_cap(cap):
    """``cap`` as a float, or None (no cap); anything but None or a finite number > 0 is an error
    that names the key."""
    if cap is None:
        return None
    if isinstance(cap, bool) or not isinstance(cap, (int, float)) or not math.isfinite(cap) \
            or cap <= 0:
        raise ValueError(f"step_cost_cap = {cap!r} must be null (no cap) or a finite number > 0 "
                         "(the largest cost of one env step that training sees)")
    return float(cap)


class StepCostCapWrapper(gym.Wrapper):
    """One env whose step reward is at least ``-cap`` (see the module doc); ``info`` names the
    task's cost of a capped step."""

    def __init__(self, env, cap: float):
        super().__init__(env)
        self.cap = check_cap(cap)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if reward < -self.cap:
            info = {**info, INFO_KEY: float(-reward)}
            reward = -self.cap
        return obs, reward, terminated, truncated, info


class VecStepCostCap(VecEnvWrapper):
    """A VecEnv whose step rewards are at least ``-cap``; ``capped``/``largest``: the count of
    capped steps and the largest cost capped so far (a resumed run passes its record's)."""

    def __init__(self, venv, cap: float, capped: int = 0, largest: float = 0.0):
        super().__init__(venv)
        self.cap = check_cap(cap)
        self.capped, self.largest = int(capped), float(largest)

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        over = rewards < -self.cap
        if over.any():
            for i in np.flatnonzero(over):
                infos[i][INFO_KEY] = float(-rewards[i])
            self.capped += int(over.sum())
            self.largest = max(self.largest, float(-rewards[over].min()))
            rewards = np.where(over, np.asarray(-self.cap, dtype=rewards.dtype), rewards)
        return obs, rewards, dones, infos

    def record(self) -> dict:
        """What ``run.json`` holds: the cap, the steps capped, the largest cost capped (0: none)."""
        return {"cap": self.cap, "capped_steps": self.capped, "largest_capped_cost": self.largest}
