"""The warm start of an imitation learner (``ppo_imitation``): a residual on SDRE-alpha whose actor
first clones the trajectory optimum.

The teacher is :func:`agents.control.mpc.optimal.solve_optimal` on ``bc_episodes`` of the run's
own training starts (reset seeds ``seed * RUN_BLOCK + i``, the first episodes of its first copies),
on a task with a success criterion constrained to succeed with the margin ``bc_success_fraction``
(the env's own optimum may give up the criterion for cost). Each demonstration is replayed in the
single env (float64 actions, the arithmetic the optimum's cost is scored in) to record the
observations the agent will see; the residual's target at each is

    r = clip((a_optimum - SDRE-alpha(obs)) / residual_scale, -1, 1),

so that the combined policy ``clip(SDRE + scale * r)`` reproduces the optimum's action where the
bound allows (the clipped targets are counted). Only the actor is fitted
(:func:`.warm_start.clone_actor`); the critic learns during ``warmup_steps`` with the actor frozen,
as for a residual learner.
"""
from __future__ import annotations

import time

import numpy as np

from ..evaluation.seeds import RUN_BLOCK, check_training_block
from .guided import _positive_int


def demonstration(env, seed: int, success_fraction, alpha: float):
    """One teacher episode from ``env.reset(seed=seed)``: (observations (T, obs_dim), optimum
    actions (T, n_act), SDRE-alpha's actions at those observations (T, n_act), the
    :class:`~agents.control.mpc.optimal.OptimalResult`, SDRE-alpha's own episode cost)."""
    from ..control.mpc.optimal import solve_optimal
    from ..control.sdre.policy import SDREPolicy

    label = "SDRE-alpha (the residual's base)"
    result = solve_optimal(env, seed=seed, use_ppo=False, success_fraction=success_fraction,
                           policies=[(label, SDREPolicy(env, alpha=alpha))])
    obs, _ = env.reset(seed=seed)
    observations = []
    for a in result.actions:
        observations.append(obs)
        obs = env.step(np.asarray(a, dtype=float))[0]
    base = SDREPolicy(env, alpha=alpha)
    base_actions = np.array([base.predict(o)[0] for o in observations], dtype=float)
    return (np.asarray(observations, dtype=np.float32), np.asarray(result.actions, dtype=float),
            base_actions, result, float(result.candidates[label]))


def imitation_warm_start(model, base_env, hp: dict, seed: int, spec) -> dict:
    """Clone the optimum's corrections to SDRE-alpha into ``model``'s actor (see the module doc);
    returns the record (teacher, its episodes' costs against SDRE-alpha's, solve times,
    fallbacks, clipped targets, the fit's first and last losses)."""
    from ..control.mpc.optimal import success_window
    from .warm_start import clone_actor

    episodes = _positive_int(hp, "bc_episodes", 8)
    epochs = _positive_int(hp, "bc_epochs", 60)
    batch = _positive_int(hp, "bc_batch_size", 256)
    lr = float(hp.get("bc_learning_rate", 1e-3))
    fraction = hp.get("bc_success_fraction")
    try:  # before any solve: the yaml key the user set is named
        success_window(base_env, fraction)
    except ValueError as err:
        raise ValueError(f"bc_success_fraction: {err}") from None
    check_training_block(seed, episodes)  # the run's own starts, no other run's
    seeds = [int(seed) * RUN_BLOCK + i for i in range(episodes)]
    obs, targets, per_episode = [], [], []
    t0 = time.process_time()
    for s in seeds:
        o, a, base, res, sdre_cost = demonstration(base_env, s, fraction, spec.alpha)
        r = (a - base) / spec.scale
        obs.append(o)
        targets.append(np.clip(r, -1.0, 1.0))
        per_episode.append({"reset_seed": s, "cost": float(res.cost), "sdre_alpha_cost": sdre_cost,
                            "status": res.status, "fallback": bool(res.fallback),
                            "solve_s": round(float(res.solve_time), 3),
                            "clipped_targets": int((np.abs(r) > 1.0).any(axis=1).sum())})
    teacher_cpu = time.process_time() - t0
    first, last = clone_actor(model, np.concatenate(obs), np.concatenate(targets), epochs=epochs,
                              batch_size=batch, learning_rate=lr, seed=int(seed))
    steps = int(sum(len(o) for o in obs))
    return {"teacher": {"base": "optimal", "success_fraction": fraction, "episodes": episodes,
                        "reset_seeds": [seeds[0], seeds[-1]]},
            "residual_of": {"base": spec.base, "alpha": spec.alpha, "scale": spec.scale},
            "env_steps": steps, "epochs": epochs, "batch_size": batch, "learning_rate": lr,
            "teacher_cpu_s": round(teacher_cpu, 3),
            "teacher_fallbacks": int(sum(e["fallback"] for e in per_episode)),
            "clipped_targets": int(sum(e["clipped_targets"] for e in per_episode)),
            "teacher_cost_mean": float(np.mean([e["cost"] for e in per_episode])),
            "sdre_alpha_cost_mean": float(np.mean([e["sdre_alpha_cost"] for e in per_episode])),
            "episodes": per_episode, "actor_loss_first_last": [first, last]}
