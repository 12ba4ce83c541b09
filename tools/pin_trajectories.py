"""Write ``tests/envs/data/pinned_trajectories.json``: seeded episodes of every registered ID.

The regression test ``tests/envs/test_pinned.py`` replays them and fails when an ID's dynamics,
sensing, reward, start or termination rule changes. For every ID of ``tss_gym.ENV_IDS`` and
``tss_gym.ROBUST_IDS`` the file holds:

- ``trajectories``: the observations and rewards of ``reset(seed=SEED)`` followed by ``STEPS``
  fixed actions; for a robust ID also the true states (``info['state']``, SI) and the truth drawn
  at reset (``info['params']``), so that a failure tells the sensing (noise, delay, lag,
  disturbance: observations move, states do not follow) from the dynamics (J2 and the drawn
  truth: states move) and from the draw;
- ``terminations``: how an episode from the same reset ends under a constant action, for each
  of :data:`ENDINGS`: the step index of its end, ``info['termination']`` (None when truncated),
  the return, the last reward (with its early-end penalty) and the observation before the last
  step (the end state of a step that crosses the climber limit is not pinned: on the IDs without
  ``climber_stage_check`` the compiled step integrates through the tether end where the numpy
  step stops at a singular configuration and keeps the step's start, so the two routes return
  different end observations there, with the same termination and reward; with it, every route
  keeps the step's start: ``tests/envs/test_climber_limit_routes.py``).

Regenerate only together with a version bump of the IDs whose behaviour changes on purpose
(``docs/CONTRIBUTING.md``, "Versioned contract")::

    python tools/pin_trajectories.py                 # every ID, both kinds
    python tools/pin_trajectories.py ID [ID ...]     # these IDs; the file's other pins kept
    python tools/pin_trajectories.py --kind terminations ID ...   # one kind of pin of these IDs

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
SEED = 123  #: reset seed of every pinned episode
STEPS = 25  #: steps per pinned trajectory
KINDS = ("trajectories", "terminations")

#: The constant-action episodes pinned to their end: name -> kwargs of ``gym.make``. Every torque
#: action is +1 and the climber force 0. At the registered torque limit (1 MN m, ~1e-3 of the
#: gravity-gradient torque) the angles stay small: ClimberTransfer and FullOrbit end at the
#: climber limit (the climber slides off), the others run to truncation. At 3 GN m (above the
#: gravity-gradient torque) the bound of 60 deg is crossed within ~100 steps wherever there is
#: one (FullOrbit-v0 has none and ends at the climber limit; its -v1 at the bound).
ENDINGS = {"registered_torque": {}, "large_torque": {"torque_limit": 3.0e9}}

#: The truth's fields that the robust variants draw (``tss_gym.ROBUST_OPTIONS``), and J2.
TRUTH_FIELDS = tuple(tss_gym.ROBUST_OPTIONS["randomize"]) + ("j2",)


def registered_ids() -> list[str]:
    """Every registered ID: the plain ones, then the robust variants."""
    return sorted(tss_gym.ENV_IDS) + sorted(tss_gym.ROBUST_IDS)


def pinned_actions(n_act: int) -> np.ndarray:
    """The fixed action sequence (STEPS, n_act) in [-1, 1], from its own generator."""
    return np.random.default_rng(2024).uniform(-1.0, 1.0, (STEPS, n_act))


def rollout(env_id: str):
    """(observations (STEPS + 1, obs_dim), rewards (STEPS,)) of ``env_id`` from ``SEED``."""
    obs, rew, _, _ = rollout_with_states(env_id)
    return obs, rew


def rollout_with_states(env_id: str):
    """As :func:`rollout`, plus the true states (STEPS, state_dim) after each step (SI) and the
    reset info's truth (``{field: value}`` of :data:`TRUTH_FIELDS`, None without a drawn truth)."""
    env = gym.make(env_id)
    obs, info = env.reset(seed=SEED)
    truth = None
    if "params" in info:
        truth = {name: float(getattr(info["params"], name)) for name in TRUTH_FIELDS}
    observations, rewards, states = [obs.astype(float)], [], []
    for a in pinned_actions(env.action_space.shape[0]):
        obs, r, term, trunc, info = env.step(a.astype(np.float32))
        observations.append(obs.astype(float))
        rewards.append(float(r))
        states.append(np.asarray(info["state"], dtype=float))
        if term or trunc:
            break
    env.close()
    return np.array(observations), np.array(rewards), np.array(states), truth


def constant_action_episode(env_id: str, ending: str) -> dict:
    """The episode of ``ENDINGS[ending]`` from ``reset(seed=SEED)``, run to its end: ``steps``
    (the 1-based index of the last step), ``termination`` (``info['termination']``, None when
    truncated), ``truncated``, ``return`` and ``last_reward`` (of the same scaled cost units as
    the rewards), ``observation_before_end`` (after step ``steps - 1``; module doc)."""
    env = gym.make(env_id, **ENDINGS[ending])
    env.reset(seed=SEED)
    n_act = env.action_space.shape[0]
    action = np.zeros(n_act, dtype=np.float32)
    action[:2] = 1.0  # the two torques; a climber force (third action) stays 0
    total, steps, term, trunc, obs, before = 0.0, 0, False, False, None, None
    while not (term or trunc):
        before = obs
        obs, r, term, trunc, info = env.step(action)
        total += float(r)
        steps += 1
    env.close()
    return {"steps": steps, "termination": info["termination"], "truncated": bool(trunc),
            "return": total, "last_reward": float(r),
            "observation_before_end": np.asarray(before, dtype=float).tolist()}


def trajectory_pin(env_id: str) -> dict:
    obs, rew, states, truth = rollout_with_states(env_id)
    pin = {"observations": obs.tolist(), "rewards": rew.tolist()}
    if env_id in tss_gym.ROBUST_IDS:
        pin.update(states=states.tolist(), truth=truth)
    return pin


def termination_pin(env_id: str) -> dict:
    return {ending: constant_action_episode(env_id, ending) for ending in ENDINGS}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ids", nargs="*", help="IDs to pin (default: every registered ID, "
                    "tss_gym.ENV_IDS and tss_gym.ROBUST_IDS); the pins of the others are kept "
                    "from the file")
    ap.add_argument("--kind", choices=("both",) + KINDS, default="both",
                    help="which pins of these IDs to write (default: both); the other kind's "
                    "pins are kept from the file")
    args = ap.parse_args(argv)
    args.kind = list(KINDS) if args.kind == "both" else [args.kind]
    every = registered_ids()
    unknown = sorted(set(args.ids) - set(every))
    if unknown:
        ap.error(f"{unknown} are not registered IDs (tss_gym.ENV_IDS, tss_gym.ROBUST_IDS)")
    partial = bool(args.ids) or set(args.kind) != set(KINDS)
    data = {kind: {} for kind in KINDS}
    if partial:
        old = json.loads(OUT.read_text())
        if (old["seed"], old["steps"]) != (SEED, STEPS):
            ap.error(f"{OUT} was pinned with seed {old['seed']}, {old['steps']} steps; "
                     f"this tool pins seed {SEED}, {STEPS} steps: rerun it for every ID")
        for kind in KINDS:
            data[kind] = {k: v for k, v in old.get(kind, {}).items() if k in every}
    targets = sorted(args.ids or every)
    pinners = {"trajectories": trajectory_pin, "terminations": termination_pin}
    for kind in args.kind:
        for env_id in targets:
            data[kind][env_id] = pinners[kind](env_id)
    out = {"seed": SEED, "steps": STEPS}
    out.update({kind: {k: data[kind][k] for k in sorted(data[kind])} for kind in KINDS})
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    for kind in KINDS:
        missing = sorted(set(every) - set(out[kind]))
        print(f"{kind}: {len(out[kind])} IDs pinned"
              + (f" ({len(targets)} now)" if kind in args.kind else " (kept)")
              + (f"; not pinned: {missing}" if missing else ""))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
