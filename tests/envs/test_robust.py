"""The robust variants (``tss_gym.ROBUST_IDS``): registered, every option on as documented,
reproducible from the seed, single-env only, and evaluable by the training loop's held-out cost."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from tss_gym.envs.vector import make_vector, supports

ROBUST = sorted(tss_gym.ROBUST_IDS)


def test_one_robust_variant_per_task():
    assert len(ROBUST) == len(tss_gym.ENV_IDS)
    for env_id in tss_gym.ENV_IDS:
        task = env_id.split("/")[1]
        assert f"tss_gym/Robust{task}" in ROBUST
        assert gym.spec(f"tss_gym/Robust{task}").max_episode_steps == gym.spec(env_id).max_episode_steps


@pytest.mark.parametrize("env_id", ROBUST)
def test_every_option_is_on_and_reproducible(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    assert set(u.sensing.active()) == {"obs_noise", "action_delay", "actuator_lag",
                                       "disturbance_std"}
    assert u.rules.slack_terminates
    # the noise is on the state features only (no noise on the clock, the phase or the target)
    noisy = {n for n, s in zip(u.task.obs_names, u.sensing.obs_noise) if s > 0}
    assert noisy and noisy <= set(tss_gym.ROBUST_OBS_NOISE)
    assert all(not n.startswith(("t/", "min(t", "2 target")) for n in noisy)

    def run(seed):
        obs, info = env.reset(seed=seed)
        out = [obs]
        for k in range(6):
            obs, *_ = env.step(np.full(u.task.n_act, 0.5 * (-1) ** k))
            out.append(obs)
        assert info["params"].j2 == tss_gym.ROBUST_OPTIONS["j2"]
        return info["params"], np.array(out)

    p1, o1 = run(11)
    assert u.params.j2 == tss_gym.ROBUST_OPTIONS["j2"] > 0 and u.nominal_params.j2 == 0
    p2, o2 = run(11)
    p3, o3 = run(12)
    assert p1 == p2 and np.array_equal(o1, o2)  # same seed: same truth, same noisy observations
    assert p1 != p3 and not np.array_equal(o1, o3)
    nominal = u.nominal_params
    for name, r in tss_gym.ROBUST_OPTIONS["randomize"].items():
        rel = getattr(p1, name) / getattr(nominal, name) - 1
        assert abs(rel) <= r and rel != 0, name


def test_robust_ids_are_single_env_only():
    assert not supports("tss_gym/RobustLibration-A-v0")
    assert supports("tss_gym/Libration-A-v0")
    assert not supports("tss_gym/Libration-A-v0", action_delay=1)
    assert supports("tss_gym/Libration-A-v0", obs_noise=None, action_delay=0, j2=0.0)
    assert not supports("tss_gym/Libration-A-v0", j2=1e-3)
    with pytest.raises(ValueError, match="randomize"):
        make_vector("tss_gym/RobustLibration-A-v0", 2)


def test_obs_noise_by_name():
    env = gym.make("tss_gym/ClimberTransfer-A-v0", obs_noise={"theta1/0.1": 0.2})
    noise = env.unwrapped.sensing.obs_noise
    assert noise[0] == 0.2 and not noise[1:].any()
    with pytest.raises(ValueError, match="obs_noise.*allowed"):
        gym.make("tss_gym/Libration-A-v0", obs_noise={"theta3/0.1": 0.1})


def test_heldout_cost_runs_the_robust_variant_as_single_envs():
    pytest.importorskip("stable_baselines3")
    from agents import SDREPolicy
    from agents.evaluation.heldout import heldout_costs

    env_id, kw, n = "tss_gym/RobustLibration-A-v0", {"episode_steps": 12}, 2
    env = gym.make(env_id, **kw)
    policy = SDREPolicy(env)
    batched = heldout_costs(policy, env_id, n, seed=1_000_000_000, env_kwargs=kw)
    single = []
    for i in range(n):
        obs, _ = env.reset(seed=1_000_000_000 + i)
        cost, done = 0.0, False
        while not done:
            obs, r, te, tr, _ = env.step(policy.predict(obs)[0])
            cost -= r
            done = te or tr
        single.append(cost)
    np.testing.assert_allclose(batched, single, rtol=1e-9)
