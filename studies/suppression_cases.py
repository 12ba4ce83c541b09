"""SDRE with a prescribed degree of stability on the suppression task: the data of
``docs/envs.md``'s block ``suppression``.

``python -m studies.suppression_cases --docs`` runs SDRE (``agents.SDREPolicy``) with alpha in
``ALPHAS`` (times omega0) on the reset seeds ``SEEDS`` of both Suppression IDs (about a minute per
formulation on one core) and writes the episodes to ``docs/data/suppression_cases.json``;
``python docs/_scripts/envs.py`` writes the block from it. A measurement at the end of the chain:
it runs a policy on the envs.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents import SDREPolicy
from tss_gym.envs.suppression import SUCCESS_ANGLE, SUPPRESSION_ALPHA

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "suppression_cases.json"


ALPHAS = (0.0, 0.05, 0.1, 0.2)  #: SDRE's alpha, times omega0
SEEDS = (0, 1, 2)  #: reset seeds of the measured episodes


def sdre_episode(env_id: str, alpha_w: float, seed: int, **kwargs) -> dict:
    """One episode of SDRE with ``alpha = alpha_w omega0``: its cost (minus the return), success,
    last-orbit angle (deg), termination, how many steps used the full torque on an angle, and the
    settling time (orbits until both angles stay below ``SUCCESS_ANGLE``; NaN: not by the end)."""
    env = gym.make(env_id, **kwargs)
    orbit_rate = env.unwrapped.params.orbit_rate
    policy = SDREPolicy(env, alpha=alpha_w * env.unwrapped.params.orbit_rate)
    obs, _ = env.reset(seed=seed)
    cost, saturated, start, last_above = 0.0, 0, True, 0
    while True:
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        start = False
        saturated += int(np.any(np.abs(action) >= 1.0))
        obs, reward, terminated, truncated, info = env.step(action)
        cost -= reward
        if np.abs(info["state"][:2]).max() >= SUCCESS_ANGLE:
            last_above = info["step"]
        if terminated or truncated:
            env.close()
            return {"cost": float(cost), "success": bool(info["success"]),
                    "angle_deg": math.degrees(info["last_orbit_max_angle"]),
                    "termination": info["termination"], "saturated_steps": saturated,
                    "steps": int(info["step"]),
                    "settle_orbits": (math.nan if last_above == info["step"] else
                                      last_above * env.unwrapped.dt * orbit_rate / (2 * math.pi))}


def measure(formulations=("A", "C"), alphas=ALPHAS, seeds=SEEDS, **kwargs) -> dict:
    """Per formulation and SDRE alpha, the episodes of ``seeds`` on the task (its weighted cost)
    and on ``stability_alpha=0`` (the unweighted cost): the data of
    ``docs/data/suppression_cases.json``."""
    cells = []
    for f in formulations:
        env_id = f"tss_gym/Suppression-{f}-v0"
        for a in alphas:
            cells.append({"env_id": env_id, "alpha_w": a,
                          "episodes": [sdre_episode(env_id, a, s, **kwargs) for s in seeds],
                          "unweighted": [sdre_episode(env_id, a, s, stability_alpha=0.0, **kwargs)
                                         for s in seeds]})
    return {"seeds": list(seeds), "suppression_alpha": SUPPRESSION_ALPHA,
            "success_angle_deg": math.degrees(SUCCESS_ANGLE), "cells": cells}


def _strict(value):
    """``value`` with every NaN float (an episode that did not settle) as None: strict JSON."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_strict(v) for v in value]
    return None if isinstance(value, float) and math.isnan(value) else value


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--docs", action="store_true",
                    help=f"write the episodes to {DATA.relative_to(DATA.parents[2])} "
                         "(python docs/_scripts/envs.py writes the block 'suppression')")
    args = ap.parse_args(argv)
    data = measure()
    for cell in data["cells"]:
        eps = cell["episodes"]
        print(f"{cell['env_id']} alpha {cell['alpha_w']:g} omega0: success "
              f"{sum(e['success'] for e in eps)}/{len(eps)}, mean cost "
              f"{np.mean([e['cost'] for e in eps]):.4g}", flush=True)
    if args.docs:
        DATA.parent.mkdir(parents=True, exist_ok=True)
        DATA.write_text(json.dumps(_strict(data), indent=1, allow_nan=False) + "\n")
        print("wrote", DATA)


if __name__ == "__main__":
    main()
