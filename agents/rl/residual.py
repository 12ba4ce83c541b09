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

:class:`~agents.control.residual.ResidualPolicy` acts on the registered ID's observations with
the base and a loaded residual model; it is what ``load_agent`` returns for a residual run.
"""
from __future__ import annotations

from ..control.residual import DEFAULT_SCALE, ResidualPolicy, ResidualSpec, combine

__all__ = ["DEFAULT_SCALE", "ResidualPolicy", "ResidualSpec", "combine", "make_residual_vec_env",
           "actor_head", "actor_parameters", "zero_residual_head", "make_critic_warmup"]


def _vec_env_wrapper():
    from stable_baselines3.common.vec_env import VecEnvWrapper
    return VecEnvWrapper


def make_residual_vec_env(venv, spec: ResidualSpec, base_env=None):
    """``venv`` (an SB3 VecEnv of a tss-gym task) as the residual agent sees it. ``base_env``: the
    env whose nominal task the base believes (default ``venv`` itself; a single env of the task
    for vector envs the base cannot read its task from, e.g. SB3's ``DummyVecEnv``)."""

    class ResidualVecEnv(_vec_env_wrapper()):
        """SB3 VecEnv whose actions are residuals on ``spec``'s base (see the module doc).
        ``base_fallbacks`` counts the base's gain routes over training."""

        def __init__(self):
            super().__init__(venv)
            self.spec = spec
            self.base = spec.base_policy(venv if base_env is None else base_env)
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
