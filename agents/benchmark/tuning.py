"""The baselines' settings chosen on validation episodes: SDRE's alpha from a grid
(:func:`tune_sdre_alpha`, ``sdre_tuning.json``), the PD law's gains from a grid of multiples of
its defaults (:func:`tune_pd_gains`, ``pd_tuning.json``) and MPC's horizon
(:func:`tune_mpc_horizon`, resumable, ``mpc_tuning.json``). The grid tunings record what they
spent: the env steps of their validation episodes and the CPU seconds."""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from ..control.baselines import PD_DEFAULT_GAINS, PD_GAIN_SCALES, PDPolicy, make_sdre
from ..control.mpc.defaults import DEFAULT_MPC_HORIZON, DEFAULT_MPC_VALIDATION_EPISODES, MPC_COUNTS
from ..control.sdre.defaults import ALPHA_GRID
from ..evaluation import seeds as seed_ranges
from ..evaluation.envs import make_env, task_name
from ..evaluation.rollout import rollout
from ..evaluation.seeds import DEFAULT_VALIDATION_EPISODES
from .episodes import validation_costs


class _CountedSteps:
    """A policy whose batched ``predict`` calls are counted: in the validation episodes' vector
    env each call is one step of all ``n_episodes`` copies (a copy whose episode ended first
    keeps stepping until the last one ends: those steps are spent too)."""

    def __init__(self, policy, n_episodes: int):
        self.policy, self.n_episodes, self.env_steps = policy, int(n_episodes), 0

    def __getattr__(self, name):  # the wrapped policy's attributes (alpha, task, gains, ...)
        if name == "policy":
            raise AttributeError(name)
        return getattr(self.policy, name)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.env_steps += self.n_episodes
        return self.policy.predict(observation, state=state, episode_start=episode_start,
                                   deterministic=deterministic)


def _spent_validation_cost(policy, env_id, n_episodes, env_kwargs) -> tuple[float, int]:
    """(mean validation cost, env steps the batched validation episodes took)."""
    counted = _CountedSteps(policy, n_episodes)
    return float(np.mean(validation_costs(counted, env_id, n_episodes, env_kwargs))), \
        counted.env_steps


def tune_sdre_alpha(env_id: str, grid=ALPHA_GRID, n_episodes: int = DEFAULT_VALIDATION_EPISODES,
                    env_kwargs=None) -> dict:
    """SDRE's alpha on validation episodes: every grid point's mean cost and the choice (the
    lowest; ties: the first, i.e. the smaller alpha). ``grid`` in multiples of omega0. Also the
    env steps (``env_steps``) and the CPU seconds of this process (``cpu_s``) the tuning spent."""
    cpu0 = time.process_time()
    env = make_env(env_id, env_kwargs)
    omega0 = float(env.unwrapped.task.omega0)
    points, steps = [], 0
    for k in grid:
        alpha = float(k) * omega0
        cost, n = _spent_validation_cost(make_sdre(env, alpha=alpha), env_id, n_episodes,
                                         env_kwargs)
        steps += n
        points.append({"alpha_omega0": float(k), "alpha_per_s": alpha, "validation_cost": cost})
    env.close()
    best = min(range(len(points)), key=lambda i: (points[i]["validation_cost"], i))
    return {"env_id": env_id, "omega0_per_s": omega0, "grid_omega0": [float(k) for k in grid],
            "validation_episodes": int(n_episodes),
            "first_validation_seed": seed_ranges.VALIDATION.start, "points": points,
            "chosen_alpha_omega0": points[best]["alpha_omega0"],
            "chosen_alpha_per_s": points[best]["alpha_per_s"],
            "env_steps": int(steps), "cpu_s": round(time.process_time() - cpu0, 3)}


def tune_pd_gains(env_id: str, kp_scales=PD_GAIN_SCALES, kd_scales=PD_GAIN_SCALES,
                  n_episodes: int = DEFAULT_VALIDATION_EPISODES, env_kwargs=None) -> dict:
    """The PD law's gains on validation episodes (reset seeds ``VALIDATION.start + i``), as
    :func:`tune_sdre_alpha` chooses SDRE's alpha: every point of the grid ``kp_scales`` x
    ``kd_scales`` (multiples of the default proportional gains ``kp``, ``kp_l`` and of the
    derivative gains ``kd``, ``kd_l``, :data:`~agents.control.baselines.PD_DEFAULT_GAINS`) is
    played with :meth:`PDPolicy.scaled`; its mean cost is recorded and the lowest chosen (ties:
    the first in the grid's order, kp scale major). Also the env steps (``env_steps``) and the
    CPU seconds of this process (``cpu_s``) the tuning spent."""
    kp_scales, kd_scales = [float(k) for k in kp_scales], [float(k) for k in kd_scales]
    if not kp_scales or not kd_scales:
        raise ValueError(f"kp_scales = {kp_scales!r}, kd_scales = {kd_scales!r}: each must hold "
                         "at least one real number in (0, inf)")
    cpu0 = time.process_time()
    env = make_env(env_id, env_kwargs)
    points, steps = [], 0
    try:
        for kp in kp_scales:
            for kd in kd_scales:
                policy = PDPolicy.scaled(env, kp, kd)
                cost, n = _spent_validation_cost(policy, env_id, n_episodes, env_kwargs)
                steps += n
                points.append({"kp_scale": kp, "kd_scale": kd, "gains": policy.gains,
                               "validation_cost": cost})
    finally:
        env.close()
    best = min(range(len(points)), key=lambda i: (points[i]["validation_cost"], i))
    return {"env_id": env_id, "default_gains": dict(PD_DEFAULT_GAINS),
            "grid_kp_scale": kp_scales, "grid_kd_scale": kd_scales,
            "validation_episodes": int(n_episodes),
            "first_validation_seed": seed_ranges.VALIDATION.start, "points": points,
            "chosen_kp_scale": points[best]["kp_scale"],
            "chosen_kd_scale": points[best]["kd_scale"],
            "chosen_gains": points[best]["gains"],
            "env_steps": int(steps), "cpu_s": round(time.process_time() - cpu0, 3)}


def tune_mpc_horizon(env_id: str, horizons=DEFAULT_MPC_HORIZON,
                     n_episodes: int = DEFAULT_MPC_VALIDATION_EPISODES, env_kwargs=None,
                     previous: dict | None = None, save=None, printer=None) -> dict:
    """MPC's horizon on validation episodes (reset seeds ``VALIDATION.start + i``): every
    horizon's mean cost, its decisions' outcomes and IPOPT time, and the choice (the lowest cost;
    ties: the shorter horizon). Incremental: the points of ``previous`` (an earlier result of the
    same task) made with the same episodes and climber constraint are kept, and ``save(result)``
    is called after every new point (an interrupted tuning resumes)."""
    from ..control.mpc.mpc import MPCPolicy  # casadi: the optional 'control' extra
    horizons = [int(h) for h in horizons]
    seed_ranges.VALIDATION.check(seed_ranges.VALIDATION.start, n_episodes,
                                 what=f"{n_episodes} MPC validation episodes")
    env = make_env(env_id, env_kwargs)
    first = seed_ranges.VALIDATION.start
    points = {}
    try:
        for h in horizons:
            policy = MPCPolicy(env, horizon=h)
            old = [p for p in (previous or {}).get("points", []) if int(p["horizon"]) == h
                   and p.get("validation_episodes") == int(n_episodes)
                   and p.get("climber_brake") == policy.climber_brake
                   and p.get("rules") == policy.RULES]
            if old:
                points[h] = old[0]
                continue
            costs = [float(rollout(policy, env, first + i)["cost"]) for i in range(int(n_episodes))]
            points[h] = {"horizon": h, "validation_cost": float(np.mean(costs)), "costs": costs,
                         "validation_episodes": int(n_episodes),
                         "climber_brake": policy.climber_brake, "rules": policy.RULES,
                         "decisions": int(policy.stats["decisions"]),
                         "solve_s": round(float(policy.solve_time), 3),
                         **{k: int(policy.stats[k]) for k in MPC_COUNTS}}
            if printer:
                printer(f"{task_name(env_id)} mpc horizon {h}: validation cost "
                        f"{points[h]['validation_cost']:.4g} ({points[h]['solve_s']:.0f} s IPOPT)")
            if save:
                save(_mpc_tuning_result(env_id, horizons, n_episodes, first, points))
        res = _mpc_tuning_result(env_id, horizons, n_episodes, first, points)
        old_sdre = (previous or {}).get("sdre_validation_cost")
        if old_sdre is not None and (previous or {}).get("validation_episodes") == int(n_episodes):
            res["sdre_validation_cost"] = old_sdre
        else:  # the yardstick on the same episodes: SDRE, alpha = 0
            sdre = make_sdre(env, alpha=0.0)
            res["sdre_validation_cost"] = float(np.mean(
                [rollout(sdre, env, first + i)["cost"] for i in range(int(n_episodes))]))
    finally:
        env.close()
    return res


def tune_mpc_into(out_dir, env_id: str, horizons=DEFAULT_MPC_HORIZON,
                  n_episodes: int = DEFAULT_MPC_VALIDATION_EPISODES, env_kwargs=None,
                  printer=print) -> dict:
    """:func:`tune_mpc_horizon` resumed from and saved to ``OUT/mpc_tuning.json`` (after every
    point; merged into the file as it is then, so tunings of other tasks may run beside it)."""
    path = Path(out_dir) / "mpc_tuning.json"
    task = task_name(env_id)

    def load():
        return json.loads(path.read_text()) if path.exists() else {}

    def save(res):
        now = load()
        now[task] = res
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(now, indent=1))
        os.replace(tmp, path)
    path.parent.mkdir(parents=True, exist_ok=True)
    res = tune_mpc_horizon(env_id, horizons, n_episodes, env_kwargs, previous=load().get(task),
                           save=save, printer=printer)
    save(res)
    printer(f"{task} mpc: horizon {res['chosen_horizon']} (validation costs "
            f"{[round(p['validation_cost'], 4) for p in res['points']]})")
    return res


def _mpc_tuning_result(env_id, horizons, n_episodes, first, points) -> dict:
    done = [h for h in horizons if h in points]
    res = {"env_id": env_id, "horizons": list(horizons), "validation_episodes": int(n_episodes),
           "first_validation_seed": int(first), "points": [points[h] for h in done]}
    if len(done) == len(horizons):
        res["chosen_horizon"] = min(done, key=lambda h: (points[h]["validation_cost"], h))
    return res
