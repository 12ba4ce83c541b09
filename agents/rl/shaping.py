"""Potential-based reward shaping from SDRE-alpha's value, for training only.

The trainer's reward becomes ``r + gamma Phi(s') - Phi(s)`` (Ng, Harada & Russell, "Policy
invariance under reward transformations", ICML 1999): summed over an episode the shaping
telescopes to ``gamma^T Phi(s_T) - Phi(s_0)``, so every policy's discounted return moves by a
term its actions cannot change and the optimal policies are the task's own. What it changes is
the credit assignment: with

    Phi(s) = -scale * w(t) * e' P e

(``P``: the Riccati solution of the LQR at the reference with SDRE-alpha's degree of stability,
:meth:`~agents.control.sdre.controller.SDREController.reference_value`; ``w(t)``: the task's cost
weight; ``e``: the scaled errors decoded from the observation), a torque that removes libration
energy is rewarded at the step it acts, where the task's own reward pays for it only hundreds of
steps later (Suppression damps its slow pendulum mode over several orbits). ``Phi`` is minus the
LQR's cost-to-go, in the reward's units.

An episode that ends (``terminated``) has ``Phi = 0`` after its last step; one cut by the time
limit keeps ``Phi`` of its last observation (SB3 bootstraps through truncations, so the episode
goes on for the learner). The shaped agent acts on the task's observations alone: the potential
is not needed to act, and every evaluation scores the task's own cost.
"""
from __future__ import annotations

import dataclasses

import numpy as np

#: the potentials a shaped learner may use
POTENTIALS = ("sdre_lqr",)


@dataclasses.dataclass(frozen=True)
class ShapingSpec:
    """The shaping of a run: ``potential`` (:data:`POTENTIALS`), SDRE's ``alpha`` (1/s) whose
    Riccati solution defines it, the learner's discount ``gamma`` (the shaping must use the
    learner's own) and a ``scale`` (> 0) on ``Phi``."""

    potential: str = "sdre_lqr"
    alpha: float = 0.0
    gamma: float = 0.99
    scale: float = 1.0

    def __post_init__(self):
        if self.potential not in POTENTIALS:
            raise ValueError(f"potential = {self.potential!r} is not one of {POTENTIALS}")
        if not (np.isfinite(self.alpha) and self.alpha >= 0):
            raise ValueError(f"alpha = {self.alpha!r} must lie in [0, inf) 1/s")
        if not (0.0 < self.gamma <= 1.0):
            raise ValueError(f"gamma = {self.gamma!r} must lie in (0, 1]")
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale = {self.scale!r} must lie in (0, inf)")

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "ShapingSpec":
        return cls(**{f.name: d[f.name] for f in dataclasses.fields(cls) if f.name in d})


class SDREPotential:
    """``Phi(obs)`` of :class:`ShapingSpec` on a task's observations (batched): decodes each
    observation (``task.decode``, the climber target where observed) and returns
    ``-scale * w(t) * e' P e``. ``env``: an env of the task (its nominal parameters)."""

    def __init__(self, env, spec: ShapingSpec):
        from ..control.sdre.policy import SDREPolicy

        self.spec = spec
        self._policy = SDREPolicy(env, alpha=spec.alpha)  # its task view and Riccati solution
        self.task = self._policy.task

    def __call__(self, obs) -> np.ndarray:
        obs = np.atleast_2d(np.asarray(obs, dtype=float))
        t, x = self.task.decode(obs)
        t = np.broadcast_to(np.asarray(t, dtype=float), obs.shape[:1])
        target = self.task.decode_target(obs) if hasattr(self.task, "decode_target") else None
        value = self._policy.controller.reference_value(t, x, target)
        return -self.spec.scale * self.task.cost_weight(t) * value


def _vec_env_wrapper():
    from stable_baselines3.common.vec_env import VecEnvWrapper
    return VecEnvWrapper


def make_shaped_vec_env(venv, spec: ShapingSpec, base_env):
    """``venv`` (an SB3 VecEnv of a tss-gym task) with its rewards shaped by ``spec`` (see the
    module doc); ``base_env``: a single env of the task, whose nominal parameters the potential
    believes. ``shaping_sum`` / ``task_reward_sum``: the shaping terms and the task's rewards
    summed over every step so far (the record of what the learner was paid)."""

    class ShapedVecEnv(_vec_env_wrapper()):
        def __init__(self):
            super().__init__(venv)
            self.spec = spec
            self.potential = SDREPotential(base_env, spec)
            self._phi = None
            self.shaping_sum = 0.0
            self.task_reward_sum = 0.0

        def reset(self):
            obs = self.venv.reset()
            self._phi = self.potential(obs)
            return obs

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            phi = self.potential(obs)  # after an autoreset: the next episode's first state
            phi_next = phi.copy()
            for i in np.flatnonzero(dones):
                if infos[i].get("TimeLimit.truncated", False):
                    phi_next[i] = self.potential(infos[i]["terminal_observation"])[0]
                else:  # the episode has ended: nothing follows its last state
                    phi_next[i] = 0.0
            shaping = self.spec.gamma * phi_next - self._phi
            self._phi = phi
            self.shaping_sum += float(shaping.sum())
            self.task_reward_sum += float(np.sum(rewards))
            return obs, (rewards + shaping).astype(rewards.dtype), dones, infos

    return ShapedVecEnv()
