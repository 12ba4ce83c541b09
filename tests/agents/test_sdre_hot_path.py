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


def test_observation_path_is_one_compiled_call_and_equals_the_row_path():
    """An env's own observation (float32, C-contiguous, writeable) is decoded and decided in
    one compiled call, through its overload's entry point after the first; a float64, a
    strided and a read-only copy of it take the decoded-row path; all give the general
    path's actions bit for bit. A non-finite observation raises and leaves the next decisions
    unchanged."""
    from agents.control.sdre import _sdc_fast
    env = gym.make("tss_gym/Suppression-A-v1")
    alpha = 0.05 * env.unwrapped.task.omega0
    fused, row, general = (SDREPolicy(env, alpha=alpha) for _ in range(3))
    obs, _ = env.reset(seed=3)
    for k in range(30):
        assert obs.dtype == np.float32 and obs.flags.c_contiguous and obs.flags.writeable
        a_fused, _ = fused.predict(obs)
        one = fused.controller.one_state_decision
        assert one.last_call[0] is _sdc_fast._observe_decide_kernel
        if k:
            assert one._observe_entries[one._turn] is not None
        variants = (obs.astype(np.float64), np.repeat(obs, 2)[::2], obs.copy())
        variants[2].setflags(write=False)
        a_row = [row.predict(v)[0] for v in variants]
        assert row.controller.one_state_decision.last_call[0] is _sdc_fast._decide_kernel
        a_general, _ = general.predict(obs, return_info=True)
        for a in (a_fused, *a_row):
            np.testing.assert_array_equal(a, a_general)
            assert a.dtype == np.float32
        if k == 10:  # a non-finite entry: an error naming it, nothing decided
            bad = obs.copy()
            bad[1] = np.nan
            with pytest.raises(ValueError, match="not finite"):
                fused.predict(bad)
        obs, _, term, trunc, _ = env.step(a_fused)
        assert not (term or trunc)
    assert sum(fused.fallback_counts.values()) == 30
    assert {k: 3 * v for k, v in fused.fallback_counts.items()} == row.fallback_counts
