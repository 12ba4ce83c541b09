"""Residual learning on a classical controller: the agent learns a bounded correction to SDRE.

The trainer's view (:class:`ResidualVecEnv`, an SB3 ``VecEnvWrapper``): the agent sees the task's
own observation and its action ``r`` in [-1, 1]^n_act is applied as

    a = clip(base(obs) + scale * r, -1, 1)

with ``base`` the SDRE-alpha policy deciding on the same observation. Two choices make the first
policy the base exactly and keep learning from unlearning it:

- :func:`zero_residual_head` sets the actor's last layer to zero, so the deterministic residual is
  0 and a fresh agent acts as SDRE (PPO: the Gaussian mean; SAC/TQC: tanh of a zero mean);
- :class:`CriticWarmup` freezes the actor for the first ``warmup_steps`` env steps, so the critic
  learns the base's values before the actor's gradient follows it (a random critic would push
  the actor off the base at once).

:class:`ResidualPolicy` acts on the registered ID's observations with the base and a loaded
residual model; it is what ``load_agent`` returns for a residual run.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
        from agents.policy import SDREPolicy

        return SDREPolicy(env, alpha=self.alpha)


def combine(base_action, residual, scale: float) -> np.ndarray:
    """``clip(base + scale * clip(residual, -1, 1), -1, 1)`` as float32."""
    r = np.clip(np.asarray(residual, dtype=np.float64), -1.0, 1.0)
    return np.clip(np.asarray(base_action, dtype=np.float64) + scale * r, -1.0, 1.0).astype(np.float32)


def _vec_env_wrapper():
    from stable_baselines3.common.vec_env import VecEnvWrapper
    return VecEnvWrapper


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
    def fallback_counts(self) -> dict:
        """The base's gain routes (SDRE fallbacks are counted, never silent)."""
        return self.base.fallback_counts


def make_residual_vec_env(venv, spec: ResidualSpec):
    """``venv`` (an SB3 VecEnv of a tss-gym task) as the residual agent sees it."""

    class ResidualVecEnv(_vec_env_wrapper()):
        """SB3 VecEnv whose actions are residuals on ``spec``'s base (see the module doc).
        ``base_fallbacks`` counts the base's gain routes over training."""

        def __init__(self):
            super().__init__(venv)
            self.spec = spec
            self.base = spec.base_policy(venv)
            self._obs = None

        def reset(self):
            self._obs = self.venv.reset()
            return self._obs

        def step_async(self, actions):
            base, _ = self.base.predict(self._obs)
            self.venv.step_async(combine(base, actions, self.spec.scale))

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            self._obs = obs  # after an autoreset: the next episode's first observation
            return obs, rewards, dones, infos

        @property
        def base_fallbacks(self) -> dict:
            return self.base.fallback_counts

    return ResidualVecEnv()


def actor_head(model):
    """The actor's last linear layer of an SB3 PPO, SAC or TQC model."""
    policy = model.policy
    if hasattr(policy, "action_net"):  # on-policy: the Gaussian mean
        return policy.action_net
    actor = getattr(policy, "actor", None)
    if actor is not None and hasattr(actor, "mu"):
        return actor.mu
    raise ValueError(f"{type(model).__name__}: no actor head (action_net or actor.mu) found")


def actor_parameters(model) -> list:
    """The parameters the actor's gradient moves (not the critic's)."""
    policy = model.policy
    if hasattr(policy, "action_net"):
        params = list(policy.mlp_extractor.policy_net.parameters())
        params += list(policy.action_net.parameters())
        if getattr(policy, "log_std", None) is not None:
            params.append(policy.log_std)
        if not policy.share_features_extractor:
            params += list(policy.pi_features_extractor.parameters())
        return params
    return list(policy.actor.parameters())


def zero_residual_head(model) -> None:
    """Zero the actor's last layer: the deterministic residual is 0 for every observation."""
    import torch

    head = actor_head(model)
    with torch.no_grad():
        head.weight.zero_()
        if head.bias is not None:
            head.bias.zero_()


def make_critic_warmup(warmup_steps: int):
    """An SB3 callback freezing the actor for the first ``warmup_steps`` env steps."""
    from stable_baselines3.common.callbacks import BaseCallback

    if isinstance(warmup_steps, bool) or not isinstance(warmup_steps, int) or warmup_steps < 0:
        raise ValueError(f"warmup_steps = {warmup_steps!r} must be an integer in [0, inf)")

    class CriticWarmup(BaseCallback):
        """Actor frozen (no gradient) until ``num_timesteps >= warmup_steps``; the critic learns
        from the start. ``frozen_updates`` counts the rollouts/steps trained with it frozen."""

        def __init__(self):
            super().__init__()
            self.warmup_steps = warmup_steps
            self.frozen = False
            self.frozen_updates = 0

        def _set(self, frozen: bool):
            for p in actor_parameters(self.model):
                p.requires_grad_(not frozen)
            self.frozen = frozen

        def _on_training_start(self):
            self._set(self.model.num_timesteps < self.warmup_steps)

        def _on_rollout_end(self):
            if self.frozen:
                self.frozen_updates += 1
                if self.model.num_timesteps >= self.warmup_steps:
                    self._set(False)

        def _on_step(self) -> bool:
            if self.frozen and self.model.num_timesteps >= self.warmup_steps:
                self._set(False)
            return True

    return CriticWarmup()
