"""Write ``tests/envs/data/pinned_trajectories.json``: a short seeded trajectory of every ID.

The regression test ``tests/envs/test_pinned.py`` replays these trajectories and fails when an
ID's observations or rewards change. Regenerate only together with a version bump of the IDs
whose behaviour changes on purpose (``docs/CONTRIBUTING.md``, "Versioned contract")::

    python tools/pin_trajectories.py                 # every ID
    python tools/pin_trajectories.py ID [ID ...]     # these IDs; the file's other pins kept

Pinning only the new IDs of a version bump leaves the pins of the others as they were made
(a full rerun rewrites them too, with differences of rounding on another machine or build).
"""
from __future__ import annotations

import argparse
import json
import pathlib

import gymnasium as gym
import numpy as np

import tss_gym

OUT = pathlib.Path(__file__).resolve().parents[1] / "tests" / "envs" / "data" / "pinned_trajectories.json"
SEED = 123  #: reset seed of every pinned trajectory
STEPS = 25  #: steps per pinned trajectory


def pinned_actions(n_act: int) -> np.ndarray:
    """The fixed action sequence (STEPS, n_act) in [-1, 1], from its own generator."""
    return np.random.default_rng(2024).uniform(-1.0, 1.0, (STEPS, n_act))


def rollout(env_id: str):
    """(observations (STEPS + 1, obs_dim), rewards (STEPS,)) of ``env_id`` from ``SEED``."""
    env = gym.make(env_id)
    obs, _ = env.reset(seed=SEED)
    observations, rewards = [obs.astype(float)], []
    for a in pinned_actions(env.action_space.shape[0]):
        obs, r, term, trunc, _ = env.step(a.astype(np.float32))
        observations.append(obs.astype(float))
        rewards.append(float(r))
        if term or trunc:
            break
    env.close()
    return np.array(observations), np.array(rewards)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ids", nargs="*", help="IDs to pin (default: every ID of tss_gym.ENV_IDS); "
                    "the pins of the others are kept from the file")
    args = ap.parse_args(argv)
    unknown = sorted(set(args.ids) - set(tss_gym.ENV_IDS))
    if unknown:
        ap.error(f"{unknown} are not registered IDs (tss_gym.ENV_IDS)")
    data = {}
    if args.ids:
        old = json.loads(OUT.read_text())
        if (old["seed"], old["steps"]) != (SEED, STEPS):
            ap.error(f"{OUT} was pinned with seed {old['seed']}, {old['steps']} steps; "
                     f"this tool pins seed {SEED}, {STEPS} steps: rerun it for every ID")
        data = {k: v for k, v in old["trajectories"].items() if k in tss_gym.ENV_IDS}
    for env_id in sorted(args.ids or tss_gym.ENV_IDS):
        obs, rew = rollout(env_id)
        data[env_id] = {"observations": obs.tolist(), "rewards": rew.tolist()}
    data = {k: data[k] for k in sorted(data)}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"seed": SEED, "steps": STEPS, "trajectories": data}, indent=1) + "\n")
    print(f"wrote {OUT} ({len(data)} IDs; pinned now: {len(args.ids or data)})")


if __name__ == "__main__":
    main()
