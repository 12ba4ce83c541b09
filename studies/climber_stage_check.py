"""What the climber stage check changes: each new ID against the ID it succeeds.

``ClimberTransfer-<F>-v1`` is ``-v0`` and ``FullOrbit-<F>-v2`` is ``-v1`` with
``climber_stage_check=True`` (``tss_gym.VERSION_KWARGS``): a step one of whose RK4 stages puts the
free climber past a tether end fails, and the env keeps its start state. Run
``python -m studies.climber_stage_check`` from the repository root (about a minute on one core):
for every pair, zero-action episodes from the benchmark's first test seeds
(``agents.evaluation.seeds.TEST``) on the default route of both IDs, it prints how many
episodes change their termination reason (old -> new, counted), their last observation, their
step count and their return. Printed only: the CHANGELOG quotes it with this command.
"""
from __future__ import annotations

import argparse
from collections import Counter

import gymnasium as gym
import numpy as np

import tss_gym  # noqa: F401  (registers the IDs)
from agents.evaluation.seeds import TEST

#: (the earlier ID, the ID with the stage check): the registered successions
PAIRS = (("tss_gym/ClimberTransfer-A-v0", "tss_gym/ClimberTransfer-A-v1"),
         ("tss_gym/ClimberTransfer-C-v0", "tss_gym/ClimberTransfer-C-v1"),
         ("tss_gym/FullOrbit-A-v1", "tss_gym/FullOrbit-A-v2"),
         ("tss_gym/FullOrbit-C-v1", "tss_gym/FullOrbit-C-v2"))


def zero_action_episode(env_id: str, seed: int) -> tuple[int, str | None, float, np.ndarray]:
    """(steps, ``info['termination']``, return, last observation) of zero action from ``seed``."""
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    total, steps, done, info = 0.0, 0, False, {}
    while not done:
        obs, r, term, trunc, info = env.step(action)
        total += float(r)
        steps += 1
        done = term or trunc
    env.close()
    return steps, info["termination"], total, obs


def compare(old_id: str, new_id: str, seeds) -> dict:
    """Counts over ``seeds`` of the episodes of ``new_id`` that differ from ``old_id``'s."""
    reasons, obs_changed, steps_changed, return_changed = Counter(), 0, 0, 0
    for seed in seeds:
        n0, why0, g0, o0 = zero_action_episode(old_id, seed)
        n1, why1, g1, o1 = zero_action_episode(new_id, seed)
        if why0 != why1:
            reasons[(why0, why1)] += 1
        obs_changed += not np.array_equal(o0, o1)
        steps_changed += n0 != n1
        return_changed += g0 != g1
    return {"episodes": len(seeds), "reasons": dict(reasons), "last_observation": obs_changed,
            "steps": steps_changed, "return": return_changed}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.climber_stage_check",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=100,
                    help="zero-action episodes per ID, from the first test seed (default 100)")
    args = ap.parse_args(argv)
    seeds = TEST.seeds(args.episodes)
    print(f"zero action, reset seeds {seeds[0]:,} + 0..{len(seeds) - 1}, default route:")
    for old_id, new_id in PAIRS:
        c = compare(old_id, new_id, seeds)
        reasons = ", ".join(f"{n} {a} -> {b}" for (a, b), n in sorted(
            c["reasons"].items(), key=str)) or "none"
        print(f"  {new_id} vs {old_id}: termination changed: {reasons}; last observation "
              f"changed: {c['last_observation']}; steps changed: {c['steps']}; return changed: "
              f"{c['return']} (of {c['episodes']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
