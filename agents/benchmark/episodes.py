"""The benchmark's episodes: a policy's rows on test episodes (with its SDRE routes or MPC
solver counts), the costs on validation episodes, the optimum's rows, and the baselines by their
CSV names."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from ..control.baselines import PDPolicy, ZeroPolicy, make_sdre
from ..control.mpc.defaults import MPC_COUNTS
from ..control.mpc.optimal import solve_optimal
from ..evaluation import seeds as seed_ranges
from ..evaluation.envs import make_env
from ..evaluation.heldout import heldout_costs
from ..evaluation.rollout import ActionReplay, rollout
from .config import BASELINES
from .store import mpc_config

class _EndInfo:
    """Keeps the last step's info of the wrapped env (termination reason, success)."""

    def __init__(self, env):
        class Wrapper(gym.Wrapper):
            def reset(w, **kw):
                self.last = {}
                return w.env.reset(**kw)

            def step(w, action):
                out = w.env.step(action)
                self.last = out[4]
                return out

        self.last = {}
        self.env = Wrapper(env)


def play_test_episodes(policy, env_id: str, n_episodes: int, env_kwargs=None, first_seed=None,
                       episodes=None):
    """Per-episode rows (dicts) of ``policy`` on the test episodes ``first_seed + i``
    (default ``TEST.start``), ``i`` in ``range(n_episodes)`` or in the list ``episodes``; SDRE
    policies (with ``fallback_counts``) also give their routes, MPC policies (``stats`` and
    ``solve_time``) their solver counts per episode."""
    first = seed_ranges.TEST.start if first_seed is None else int(first_seed)
    episodes = list(range(int(n_episodes))) if episodes is None else [int(i) for i in episodes]
    for i in episodes:
        seed_ranges.TEST.check(first + i, 1, what=f"test episode {i}")
    rec = _EndInfo(make_env(env_id, env_kwargs))
    mpc = hasattr(policy, "stats") and hasattr(policy, "solve_time")
    rows = []
    try:
        for i in episodes:
            if hasattr(policy, "reset_counts"):
                policy.reset_counts()
            if mpc:
                before, t_before = dict(policy.stats), policy.solve_time
            ep = rollout(policy, rec.env, first + i)
            info = rec.last
            # the task's own success criterion where it has one, else the settling criterion
            success = info["success"] if "success" in info else ep.get("success", False)
            row = {"episode": i, "episode_seed": first + i, "cost": ep["cost"],
                   "success": int(bool(success)), "terminated": int(bool(ep["terminated"])),
                   "termination": info.get("termination") or "", "steps": ep["steps"],
                   "final_angle_deg": ep.get("final_angle_deg", math.nan)}
            if hasattr(policy, "fallback_counts"):
                row.update({f"route_{k}": v for k, v in policy.fallback_counts.items()})
                row["sdre_alpha"] = policy.alpha
            if mpc:
                diff = {k: int(v) - int(before.get(k, 0)) for k, v in policy.stats.items()}
                row.update({f"mpc_{k}": diff.get(k, 0) for k in MPC_COUNTS}, **mpc_config(policy),
                           solver_iterations=diff.get("iterations", 0),
                           solver_s=round(policy.solve_time - t_before, 3))
            rows.append(row)
    finally:
        rec.env.close()
    return rows


def validation_costs(policy, env_id: str, n_episodes: int, env_kwargs=None) -> np.ndarray:
    """Per-episode costs on the validation episodes ``VALIDATION.start + i`` (batched)."""
    seed_ranges.VALIDATION.check(seed_ranges.VALIDATION.start, n_episodes,
                                 what=f"{n_episodes} validation episodes")
    return heldout_costs(policy, env_id, int(n_episodes), seed_ranges.VALIDATION.start, env_kwargs)


def optimal_test_rows(env_id: str, episodes, env_kwargs=None, printer=None) -> list[dict]:
    """Rows of the open-loop optimum (``agents.control.mpc.optimal.solve_optimal``, default settings) on the
    test episodes ``TEST.start + i``, ``i`` in ``episodes``: its actions replayed through the
    evaluation loop (every metric); the replayed cost must equal the solver's to 1e-6 relative."""
    env = make_env(env_id, env_kwargs)
    rows = []
    try:
        for i in episodes:
            seed = seed_ranges.TEST.start + int(i)
            seed_ranges.TEST.check(seed, 1, what=f"test episode {i}")
            res = solve_optimal(env, seed=seed)
            row, = play_test_episodes(ActionReplay([res.actions]), env_id, 1, env_kwargs,
                                      episodes=[i])
            # the same reset, the same actions: the same number (the replay is the env's)
            if not math.isclose(row["cost"], res.cost, rel_tol=1e-6, abs_tol=0.0):
                raise RuntimeError(f"{env_id} test episode {i}: the optimum's replayed cost "
                                   f"{row['cost']} differs from its cost {res.cost}")
            row.update(solver_status=res.status, warm_start=res.warm_start,
                       solver_iterations=res.iterations, solver_s=round(res.solve_time, 3))
            if printer is not None:
                printer(f"  optimal test episode {i}: cost {res.cost:.6g} ({res.status}, warm "
                        f"start {res.warm_start}, {res.iterations} iterations, "
                        f"{res.solve_time:.1f} s)")
            rows.append(row)
    finally:
        env.close()
    return rows


def make_policy(name: str, env_id: str, env_kwargs=None, alpha_per_s: float | None = None,
                pd_scales: tuple | None = None):
    """A baseline by its CSV name: 'zero', 'pd', 'sdre' (alpha = 0), 'sdre_tuned'
    (``alpha_per_s``, 1/s) or 'pd_tuned' (``pd_scales`` = (kp scale, kd scale), multiples of
    the default gains)."""
    if name == "sdre_tuned" and alpha_per_s is None:
        raise ValueError("sdre_tuned needs alpha_per_s (the alpha chosen on validation)")
    if name == "pd_tuned" and pd_scales is None:
        raise ValueError("pd_tuned needs pd_scales (the gain scales chosen on validation)")
    env = make_env(env_id, env_kwargs)
    try:
        if name == "zero":
            return ZeroPolicy(env)
        if name == "pd":
            return PDPolicy(env)
        if name == "pd_tuned":
            return PDPolicy.scaled(env, *pd_scales)
        if name in ("sdre", "sdre_tuned"):
            return make_sdre(env, alpha=0.0 if name == "sdre" else float(alpha_per_s))
    finally:
        env.close()
    raise ValueError(f"name = {name!r} is not one of {BASELINES}")
