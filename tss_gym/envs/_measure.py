"""Measurements behind the numbers in the env docstrings and the README's envs section.

Run ``.venv/bin/python -m tss_gym.envs._measure`` (about a minute on one core). It prints

- env.step throughput (steps/s, one env, zero action, no rendering) of every ID;
- the RK4 energy and angular-momentum drift of FullOrbit-A/C from the paper's section 4.1 state
  with zero action (substeps 1, 2, 4), until the climber reaches a tether end;
- the episode cost (minus the return) of zero torque and of :func:`pd_policy` on the default start
  distribution (seeds 0-4), for every ID.
"""
from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

from ..dynamics.kinematics import angular_momentum_of, energy_of


def pd_policy(env, obs, kp: float = 0.5, kd: float = 0.5, kp_l: float = 1.0, kd_l: float = 2.0):
    """A simple PD law in the scaled error of the task (no tuning beyond order-one gains):
    ``a_k = -kp e_theta_k - kd e_theta_k_dot`` per angle and, where the climber is actuated,
    ``a_l = -kp_l e_l1 - kd_l e_l1_dot``; clipped to [-1, 1]. It uses only the observation."""
    task = env.unwrapped.task
    t, x = task.decode(obs)
    e = task.error(t, x, task.decode_target(obs))
    (i1, i2), (j1, j2) = task.angle_index, task.rate_index
    a = [-kp * e[i1] - kd * e[j1], -kp * e[i2] - kd * e[j2]]
    if task.n_act == 3:
        i, j = task.climber_index
        a.append(-kp_l * e[i] - kd_l * e[j])
    return np.clip(np.array(a), -1.0, 1.0)


def episode_cost(env_id: str, policy, seed: int, **kwargs) -> tuple[float, str | None]:
    """(minus the return, termination reason) of one episode; ``policy(env, obs)`` or None (zero)."""
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        a = np.zeros(env.action_space.shape) if policy is None else policy(env, obs)
        obs, r, terminated, truncated, info = env.step(a)
        total -= r
        if terminated or truncated:
            env.close()
            return total, info["termination"]


def steps_per_second(env_id: str, n: int = 2000, **kwargs) -> float:
    env = gym.make(env_id, **kwargs).unwrapped  # the env itself, no checker wrappers
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape)
    for _ in range(20):  # compile / warm up
        env.step(zero)
    env.reset(seed=0)
    done, t = 0, time.perf_counter()
    while done < n:
        _, _, te, tr, _ = env.step(zero)
        done += 1
        if te or tr:
            env.reset()
    return n / (time.perf_counter() - t)


def free_flight_drift(formulation: str, substeps: int = 2):
    """Zero action from the section 4.1 state: (steps, termination, max |E - E0| / |E0|,
    max |H - H0| / |H0|) over the episode, from ``info['positions']``/``['velocities']``."""
    env = gym.make(f"tss_gym/FullOrbit-{formulation}-v0", substeps=substeps).unwrapped
    _, info = env.reset(options={"state": env.model.initial_state()})
    p = env.params
    E0 = energy_of(info["positions"], info["velocities"], p)
    H0 = angular_momentum_of(info["positions"], info["velocities"], p)
    dE = dH = 0.0
    n = 0
    while True:
        _, _, te, tr, info = env.step(np.zeros(3))
        n += 1
        if te or tr:
            break
        dE = max(dE, abs(energy_of(info["positions"], info["velocities"], p) - E0) / abs(E0))
        dH = max(dH, abs(angular_momentum_of(info["positions"], info["velocities"], p) - H0) / abs(H0))
    return n, info["termination"], dE, dH


def main():
    import tss_gym

    print("env.step throughput (zero action, unwrapped env, one core):")
    for env_id in tss_gym.ENV_IDS:
        print(f"  {env_id:32s} {steps_per_second(env_id):8.0f} steps/s")
    print("FullOrbit, zero action from the section 4.1 state (until the climber limit):")
    for f in "AC":
        for sub in (1, 2, 4):
            n, why, dE, dH = free_flight_drift(f, sub)
            print(f"  {f} substeps={sub}: {n} steps ({why}), max|dE|/|E0| = {dE:.2e}, "
                  f"max|dH|/|H0| = {dH:.2e}")
    print("Episode cost (minus the return), seeds 0-4, default kwargs: zero torque vs PD:")
    for env_id in tss_gym.ENV_IDS:
        z = [episode_cost(env_id, None, s) for s in range(5)]
        d = [episode_cost(env_id, pd_policy, s) for s in range(5)]
        zc, dc = np.mean([c for c, _ in z]), np.mean([c for c, _ in d])
        ends = sum(w is not None for _, w in z)
        print(f"  {env_id:32s} zero {zc:9.1f} ({ends}/5 ended early)   PD {dc:8.1f}   ratio {zc / dc:5.1f}")


if __name__ == "__main__":
    main()
