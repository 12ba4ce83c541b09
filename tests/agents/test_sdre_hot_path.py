"""The SDRE policy's hot path: one observation through ``SDREController.decide_one`` (the
compiled one-call kernel without the batch plumbing) gives the actions and the route counts of
the general path, and the counts are integer increments equal to what ``np.unique`` over the
decisions' routes gives."""
import gymnasium as gym
import numpy as np
import pytest

import tss_gym  # noqa: F401
from agents import SDREPolicy
from agents.control.sdre.riccati import ROUTES
from agents.control.sdre.controller import GAIN_ROUTES


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-A-v0", "tss_gym/Libration-C-v0",
                                    "tss_gym/ClimberTransfer-A-v0"])
def test_one_observation_path_equals_the_general_path(env_id):
    env = gym.make(env_id)
    alpha = 0.05 * env.unwrapped.task.omega0
    fast, general = SDREPolicy(env, alpha=alpha), SDREPolicy(env, alpha=alpha)
    obs, _ = env.reset(seed=1)
    n = 0
    for _ in range(40):
        a_fast, _ = fast.predict(obs)
        a_general, _ = general.predict(obs, return_info=True)  # the batch route
        np.testing.assert_array_equal(a_fast, a_general)
        assert a_fast.dtype == np.float32 and a_fast.shape == env.action_space.shape
        obs, _, term, trunc, _ = env.step(a_fast)
        n += 1
        if term or trunc:
            break
    assert fast.fallback_counts == general.fallback_counts
    assert sum(fast.fallback_counts.values()) == n


def test_batched_counts_equal_np_unique():
    env = gym.make("tss_gym/Libration-A-v0")
    policy = SDREPolicy(env)
    ctrl = policy.controller
    rng = np.random.default_rng(0)
    routes = rng.integers(-1, len(ROUTES), 257)
    fallback = np.full(257, "", dtype=object)
    fallback[routes == -1] = rng.choice(["previous", "reference"], (routes == -1).sum())
    ctrl.reset_counts()
    ctrl._count(routes, fallback)
    ctrl._count(routes[:1])  # one decision
    want = dict.fromkeys(GAIN_ROUTES, 0)
    codes, counts = np.unique(np.concatenate([routes, routes[:1]]), return_counts=True)
    for c, k in zip(codes, counts):
        if c >= 0:
            want[ROUTES[c]] += int(k)
    for name in ("previous", "reference"):
        want[name] += int((fallback == name).sum())
    assert ctrl.fallback_counts == want
