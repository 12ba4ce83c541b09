"""The ``-v1`` IDs: Suppression observes the episode clock, FullOrbit ends at the angle bound.

Their dynamics, cost and start are those of the ``-v0`` IDs (same env class, one kwarg more):
from the same reset seed and actions the states and rewards agree exactly until the ``-v1``
episode ends; only the observation (Suppression) or the termination (FullOrbit) differ.
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from tss_gym.envs.task import ANGLE_SCALE, DEFAULT_ANGLE_BOUND
from tss_gym.envs.vector import make_vector

SUPPRESSION = ["tss_gym/Suppression-A-v1", "tss_gym/Suppression-C-v1"]
FULL_ORBIT = ["tss_gym/FullOrbit-A-v1", "tss_gym/FullOrbit-C-v1"]
V1 = FULL_ORBIT + SUPPRESSION


def v0_of(env_id: str) -> str:
    return env_id[:-2] + "v0"


def rollout(env_id, seed, actions, **kwargs):
    """(observations, rewards, infos, env) of ``actions`` (a list, or ``f(obs) -> action``)
    from ``reset(seed)`` until the episode ends or the actions run out."""
    env = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], [info]
    steps = env.unwrapped.episode_steps if callable(actions) else len(actions)
    for k in range(steps):
        a = actions(obs) if callable(actions) else actions[k]
        obs, r, term, trunc, info = env.step(np.asarray(a, dtype=np.float32))
        observations.append(obs)
        rewards.append(r)
        infos.append(info)
        if term or trunc:
            break
    return np.array(observations), np.array(rewards), infos, env


def test_v1_ids_are_registered_beside_the_unchanged_v0():
    for env_id in V1:
        assert env_id in tss_gym.ENV_IDS and env_id in gym.registry
        task, f = env_id.split("/")[1].split("-")[:2]
        assert gym.spec(env_id).kwargs == {"formulation": f, **tss_gym.V1_KWARGS[task]}
        assert gym.spec(env_id).max_episode_steps == gym.spec(v0_of(env_id)).max_episode_steps
        assert gym.spec(v0_of(env_id)).kwargs == {"formulation": f}
        robust = f"tss_gym/Robust{task}-{f}-v1"
        assert robust in tss_gym.ROBUST_IDS
        kw = gym.spec(robust).kwargs
        assert {k: kw[k] for k in tss_gym.V1_KWARGS[task]} == tss_gym.V1_KWARGS[task]
    # the literal bound in the registration (kept there so that it imports no env module)
    assert tss_gym.V1_KWARGS["FullOrbit"]["angle_bound"] == DEFAULT_ANGLE_BOUND


# ---- Suppression-v1: the clock -----------------------------------------------------------
@pytest.mark.parametrize("env_id", SUPPRESSION)
def test_clock_decodes_to_the_env_time(env_id):
    steps = 30
    acts = np.random.default_rng(4).uniform(-1, 1, (steps, 2))
    obs, rew, infos, _ = rollout(env_id, 21, acts, episode_steps=steps)
    obs0, rew0, _, _ = rollout(v0_of(env_id), 21, acts, episode_steps=steps)
    env = gym.make(env_id, episode_steps=steps)
    task = env.unwrapped.task
    assert env.observation_space.shape == (5,) and task.obs_names[-1] == "t/(episode_steps dt)"
    times = np.array([i["time"] for i in infos])
    assert times[0] == 0.0 and times[-1] == steps * task.dt
    t, x = task.decode(obs)
    np.testing.assert_allclose(t, times, rtol=0, atol=1e-6 * steps * task.dt)  # float32 clock
    np.testing.assert_allclose(obs[:, 4], times / (steps * task.dt), rtol=1e-6, atol=0)
    assert obs[0, 4] == 0.0 and obs[-1, 4] == 1.0
    # the state features and the rewards are the -v0 ones
    assert np.array_equal(obs[:, :4], obs0) and np.array_equal(rew, rew0)
    np.testing.assert_allclose(x, [i["state"] for i in infos], rtol=1e-6, atol=1e-9)
    # the batched encode (the vector env's) agrees with the single one
    np.testing.assert_array_equal(task.encode(times, np.array([i["state"] for i in infos])), obs)


@pytest.mark.parametrize("env_id", SUPPRESSION)
def test_vector_env_clock_matches_the_single_env(env_id):
    steps, n = 12, 3
    vec = make_vector(env_id, n, episode_steps=steps)
    obs, _ = vec.reset(seed=40)
    acts = np.random.default_rng(5).uniform(-1, 1, (steps, n, 2))
    seen = [obs]
    for k in range(steps - 1):
        obs, *_ = vec.step(acts[k])
        seen.append(obs)
    seen = np.array(seen)
    for i in range(n):
        single, _, _, _ = rollout(env_id, 40 + i, acts[:steps - 1, i], episode_steps=steps)
        np.testing.assert_allclose(seen[:, i], single, rtol=1e-6, atol=1e-7)
    assert (seen[:, :, 4] == (np.arange(steps) / steps)[:, None].astype(np.float32)).all()


@pytest.mark.parametrize("env_id", SUPPRESSION)
def test_sdre_alpha_acts_on_v1_as_on_v0(env_id):
    """SDRE-alpha decodes the -v1 observation (t, x) and acts as on -v0: the same states and
    costs from the same reset seed."""
    from agents.control.baselines import make_sdre

    steps = 150
    results = []
    for eid in (v0_of(env_id), env_id):
        env = gym.make(eid, episode_steps=steps)
        policy = make_sdre(env, alpha=tss_gym.TSSParams.for_formulation(
            env.unwrapped.model.formulation).orbit_rate * 0.05)
        obs, _ = env.reset(seed=1_000_000_000)
        states, rewards, start = [], [], True
        for _ in range(steps):
            a, _ = policy.predict(obs, episode_start=np.array([start]))
            start = False
            obs, r, term, trunc, info = env.step(a)
            states.append(info["state"])
            rewards.append(r)
            if term or trunc:
                break
        results.append((np.array(states), np.array(rewards), info["termination"]))
    (x0, r0, e0), (x1, r1, e1) = results
    assert len(r0) == len(r1) == steps and e0 is None and e1 is None
    assert np.array_equal(x0, x1) and np.array_equal(r0, r1)


# ---- FullOrbit-v1: the angle bound ---------------------------------------------------------
@pytest.mark.parametrize("env_id", FULL_ORBIT)
def test_full_orbit_v1_ends_at_the_bound_with_the_early_end_penalty(env_id):
    """A large constant torque (1e9 N*m, well above the default limit) tips the system over:
    -v1 ends at 60 deg with the penalty of the steps left; -v0 runs on, with the same rewards
    until then."""
    push = lambda obs: [1.0, -1.0, 0.0]  # noqa: E731
    obs, rew, infos, env_run = rollout(env_id, 7, push, torque_limit=1e9)
    obs0, rew0, infos0, _ = rollout(v0_of(env_id), 7, [[1.0, -1.0, 0.0]] * (len(rew) + 5),
                                 torque_limit=1e9)
    env = gym.make(env_id)
    u = env.unwrapped
    end = infos[-1]
    n = len(rew)
    assert end["termination"] == "angle_bound" and n < u.episode_steps
    assert np.abs(end["state"][[2, 3]]).max() > DEFAULT_ANGLE_BOUND
    assert all(np.abs(i["state"][[2, 3]]).max() <= DEFAULT_ANGLE_BOUND for i in infos[:-1])
    # c_bound: both angles at the bound (Q = 1 on them), every action at its limit (R = I3)
    c_bound = 2 * (DEFAULT_ANGLE_BOUND / ANGLE_SCALE) ** 2 + 3.0
    k = u.params.orbit_rate * u.dt
    assert end["penalty"] == pytest.approx((u.episode_steps - n) * k * c_bound, rel=1e-12)
    assert -rew[-1] == pytest.approx(end["cost_state"] + end["cost_action"] + end["penalty"])
    # the step's trapezoid charges c_bound in place of the end state's rate
    start, a = infos[-2]["state"], np.array([1.0, -1.0, 0.0])
    cs0 = float(env_run.unwrapped.task.state_cost(infos[-2]["time"], start))
    assert end["cost_state"] == pytest.approx(
        k / 2 * (cs0 + c_bound - float(u.task.action_cost(a))), rel=1e-9)
    # -v0 (no bound) passes the same step on: same rewards before the end, no termination
    assert len(rew0) == n + 5 and all(i["termination"] is None for i in infos0[1:])
    assert np.array_equal(rew[:-1], rew0[:n - 1])
    assert np.array_equal(obs[:-1], obs0[:n])


@pytest.mark.parametrize("env_id", FULL_ORBIT)
def test_sdre_within_the_bound_costs_on_v1_what_it_costs_on_v0(env_id):
    """A whole SDRE episode (alpha = 0, the task's) that stays inside 60 deg on -v0: -v1 gives
    the same states and cost."""
    from agents.control.baselines import make_sdre

    runs = []
    for eid in (v0_of(env_id), env_id):
        env = gym.make(eid)
        policy = make_sdre(env, alpha=0.0)
        start = [True]

        def act(obs):
            a, _ = policy.predict(obs, episode_start=np.array(start))
            start[0] = False
            return a

        _, rew, infos, _ = rollout(eid, 1_000_000_000, act)
        runs.append((np.array([i["state"] for i in infos]), rew, infos[-1]["termination"]))
    (x0, r0, e0), (x1, r1, e1) = runs
    assert np.abs(x0[:, [2, 3]]).max() < DEFAULT_ANGLE_BOUND  # the case the claim is about
    assert e0 is None and e1 is None and len(r0) == len(r1) == gym.spec(env_id).max_episode_steps
    assert np.array_equal(x0, x1) and -r1.sum() == -r0.sum()


@pytest.mark.parametrize("env_id", FULL_ORBIT)
def test_full_orbit_angle_features_stay_bounded(env_id):
    """Within the bound the angle features theta/0.1 stay in +-bound/0.1 (~10.5): they neither
    wrap nor grow. Zero, random and saturating actions; the last observation of an episode that
    ends early may lie beyond (a step that ends at the climber limit may also pass the bound)."""
    bound = DEFAULT_ANGLE_BOUND / ANGLE_SCALE
    rng = np.random.default_rng(9)
    cases = [(lambda obs: [0.0, 0.0, 0.0], {}),
             (lambda obs: rng.uniform(-1, 1, 3), {}),
             (lambda obs: [1.0, -1.0, 0.0], {"torque_limit": 1e9})]
    ended_at_bound = 0
    for policy, kw in cases:
        obs, _, infos, _ = rollout(env_id, 3, policy, **kw)
        # the episode goes on from every observation but the last of an early end
        inside = obs if infos[-1]["termination"] is None else obs[:-1]
        ended_at_bound += infos[-1]["termination"] == "angle_bound"
        assert np.abs(inside[:, 1:3]).max() <= np.float32(bound)
        np.testing.assert_allclose(inside[:, 1:3], [i["state"][[2, 3]] / ANGLE_SCALE
                                                    for i in infos[:len(inside)]], rtol=1e-6)
    assert ended_at_bound >= 1
    # without the bound (-v0) the same push leaves +-bound/0.1 far behind
    obs0, _, _, _ = rollout(v0_of(env_id), 3, [[1.0, -1.0, 0.0]] * 120, torque_limit=1e9)
    assert np.abs(obs0[:, 1:3]).max() > 2 * bound


def test_registration_literal_bound_is_the_circular_tasks_bound():
    assert math.isclose(tss_gym.V1_KWARGS["FullOrbit"]["angle_bound"], math.radians(60.0),
                        rel_tol=0, abs_tol=0)
    for f in "AC":
        assert gym.make(f"tss_gym/Libration-{f}-v0").unwrapped.angle_bound == \
            gym.make(f"tss_gym/FullOrbit-{f}-v1").unwrapped.angle_bound
