"""The held-out cost of a policy on many episodes at once: one batched vector env, one forward
pass per control step (what training monitors, sweeps score and the benchmark's tuning uses)."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import tss_gym  # noqa: F401  (registers the IDs)
from tss_gym.envs.vector import make_vector, supports

from ..control.residual import ResidualPolicy
from .seeds import VALIDATION


def heldout_costs(model, env_id: str, n_episodes: int = 20, seed: int | None = None,
                  env_kwargs: dict | None = None, residual=None) -> np.ndarray:
    """Per-episode cost (minus the return) of ``model``'s deterministic policy on the held-out
    starts ``reset(seed=seed + i)``: the costs of :func:`heldout_episodes` (see there)."""
    return heldout_episodes(model, env_id, n_episodes, seed, env_kwargs, residual)["costs"]


def heldout_episodes(model, env_id: str, n_episodes: int = 20, seed: int | None = None,
                     env_kwargs: dict | None = None, residual=None) -> dict:
    """{"costs": (n,) float, "success": (n,) bool or None}: per-episode cost (minus the return)
    of ``model``'s deterministic policy on the held-out initial states ``reset(seed=seed + i)``,
    i = 0 .. n_episodes-1 (``seed`` default: the first validation seed,
    ``agents.evaluation.seeds.VALIDATION.start``: what training monitors is a choice, never the
    test set), all episodes batched in one native vector env.

    The same episodes and numbers (to rounding: the vector env reproduces the single env) as
    ``agents.evaluation.evaluate_policy_on(model, env_id, n_episodes, seed, env_kwargs)``'s
    ``episodes[i]["cost"]``, in one batched forward pass per control step instead of one per
    episode and step. ``model``: anything with an SB3-style batched ``predict``. IDs or kwargs
    the batched env does not take (the robust variants: per-episode truth, sensing) run as
    Gymnasium's ``SyncVectorEnv`` of single envs, the same episodes.

    ``residual``: a :class:`~agents.control.residual.ResidualSpec` when ``model`` is the residual
    of a residual agent; the policy scored is then the combined one
    (:class:`~agents.control.residual.ResidualPolicy`, its base believing a single env's nominal
    task), what the agent acts with.

    "success": each episode's own success criterion at its last step (``info["success"]``, the
    tasks that have one: Suppression), None on a task without one."""
    if seed is None:
        seed = VALIDATION.start
    n = int(n_episodes)
    if n < 1:
        raise ValueError(f"n_episodes = {n_episodes!r} is outside the allowed range [1, inf)")
    kw = dict(env_kwargs or {})
    if residual is not None:
        model = ResidualPolicy(model, residual, gym.make(env_id, **kw))
    if supports(env_id, **kw):
        venv = make_vector(env_id, n, autoreset_mode=AutoresetMode.NEXT_STEP, **kw)
    else:
        venv = gym.make_vec(env_id, n, vectorization_mode="sync",
                            vector_kwargs={"autoreset_mode": AutoresetMode.NEXT_STEP}, **kw)
    try:
        obs, _ = venv.reset(seed=[int(seed) + i for i in range(n)])
        ret = np.zeros(n)
        success = np.zeros(n, dtype=bool)
        tracked = False
        running = np.ones(n, dtype=bool)
        while running.any():
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = venv.step(np.asarray(action).reshape(n, -1))
            ret[running] += reward[running]
            ended = running & (terminated | truncated)
            if "success" in info:  # the sync fallback marks the copies that report it
                tracked = True
                has = np.asarray(info.get("_success", np.ones(n, dtype=bool)), dtype=bool)
                success[ended & has] = np.asarray(info["success"], dtype=bool)[ended & has]
            running &= ~(terminated | truncated)  # the finished copies' next episodes are ignored
    finally:
        venv.close()
    if not np.all(np.isfinite(ret)):
        raise ValueError(f"non-finite held-out return in episodes {np.flatnonzero(~np.isfinite(ret))}")
    return {"costs": -ret, "success": success if tracked else None}
