"""The guided learners of a training run, set up from their hyperparameters:

- ``ppo_residual`` / ``sac_residual``: the agent learns a bounded correction to SDRE-alpha at the
  task's ``sdre_alpha`` (:mod:`.residual`): its vector env applies ``clip(SDRE + scale * r)``, a
  fresh agent's actor head is zero (step 0 is SDRE exactly) and the actor stays frozen for the
  first ``warmup_steps`` env steps while the critic learns;
- ``ppo_bc`` / ``sac_bc``: before reinforcement learning, SDRE-alpha plays ``bc_steps`` steps of
  every copy of the run's own training env (its own reset seeds; at least one whole episode each,
  else a ValueError) and :func:`.warm_start.clone`
  fits the actor to its actions and the critic to its returns (SAC: the transitions also fill
  the replay buffer); ``warmup_steps`` may freeze the actor afterwards as for a residual. The
  teacher plays through the run's reward normalization (PPO's ``normalize: reward``), so the
  critic is fitted to the returns PPO goes on to learn, and those statistics start from the
  teacher's episodes. The held-out cost at step 0 is the clone's;
- ``ppo_imitation``: a residual learner as above whose actor is first fitted to the trajectory
  optimum's corrections to SDRE-alpha on ``bc_episodes`` of the run's own training starts
  (:mod:`.imitation`; on a task with a success criterion, the optimum among the episodes that
  succeed with the margin ``bc_success_fraction``); step 0 is that clone, not SDRE;
- ``ppo_shaped`` / ``sac_shaped``: the trainer's reward plus ``gamma Phi(s') - Phi(s)`` with
  ``Phi`` minus the cost-to-go of SDRE-alpha's LQR at the reference (:mod:`.shaping`; the optimal
  policies are unchanged); the agent acts on the observations alone.
"""
from __future__ import annotations

import numpy as np

from ..control.residual import DEFAULT_SCALE, ResidualSpec
from .hyperparams import guidance_of, sdre_alpha_for


def residual_spec(env_id: str, algo: str, hp: dict) -> ResidualSpec | None:
    """The base a residual (or imitation) learner adds its output to (None for the others): SDRE
    at the task's ``sdre_alpha`` (1/s), bounded by the entry's ``residual_scale`` (default 0.3)."""
    if guidance_of(algo) not in ("residual", "imitation"):
        return None
    return ResidualSpec(base="sdre", alpha=sdre_alpha_for(env_id),
                        scale=float(hp.get("residual_scale", DEFAULT_SCALE)))


def shaping_spec(env_id: str, algo: str, hp: dict):
    """The reward shaping of a shaped learner (None for the others): the potential of SDRE at
    the task's ``sdre_alpha`` (1/s), at the learner's ``gamma``, times the entry's
    ``shaping_scale`` (default 1)."""
    from .shaping import ShapingSpec

    if guidance_of(algo) != "shaped":
        return None
    return ShapingSpec(potential="sdre_lqr", alpha=sdre_alpha_for(env_id),
                       gamma=float(hp.get("gamma", 0.99)),
                       scale=float(hp.get("shaping_scale", 1.0)))


def warmup_steps_of(hp: dict) -> int:
    """The entry's ``warmup_steps`` (env steps with the actor frozen; 0: none)."""
    n = hp.get("warmup_steps", 0)
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ValueError(f"warmup_steps = {n!r} must be an integer in [0, inf)")
    return n


def _positive_int(hp: dict, key: str, default: int) -> int:
    n = hp.get(key, default)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"{key} = {n!r} must be an integer in [1, inf)")
    return n


def warm_start(model, venv, base_env, env_id: str, hp: dict, seed: int) -> dict:
    """SDRE-alpha's rollouts on ``venv`` (the run's training env, reset from its own seeds) and the
    clone of them into ``model`` (``base_env``: a single env of the task, whose nominal
    parameters the teacher believes; it decides on ``venv``'s batched observations); returns the record (teacher, env steps, the teacher's mean
    per-step reward as the trainer saw it, the fits' first and last losses)."""
    from ..control.sdre.policy import SDREPolicy
    from .warm_start import clone, collect

    alpha = sdre_alpha_for(env_id)
    n_steps = _positive_int(hp, "bc_steps", 360)
    epochs = _positive_int(hp, "bc_epochs", 20)
    batch = _positive_int(hp, "bc_batch_size", 256)
    lr = float(hp.get("bc_learning_rate", 1e-3))
    teacher = SDREPolicy(base_env, alpha=alpha)
    data = collect(venv, teacher, n_steps)
    unfinished = int((~data.dones.any(axis=0)).sum())
    if unfinished:
        # a copy that ends no episode has no known return to fit the critic to, and its clone
        # sees only the episode's first steps
        raise ValueError(
            f"bc_steps = {n_steps}: {unfinished} of {data.dones.shape[1]} env copies ended no "
            f"episode in the teacher's {n_steps} steps; bc_steps must be an integer at least the "
            f"training env's episode length (its env_kwargs episode_steps)")
    report = clone(model, data, gamma=float(hp.get("gamma", 0.99)), epochs=epochs,
                   batch_size=batch, learning_rate=lr, seed=int(seed))
    return {"teacher": {"base": "sdre", "alpha": alpha}, "steps_per_copy": n_steps,
            "env_steps": int(data.rewards.size), "epochs": epochs, "batch_size": batch,
            "learning_rate": lr, "teacher_mean_reward": float(np.mean(data.rewards)),
            "teacher_fallbacks": dict(teacher.fallback_counts), **report.as_dict()}
