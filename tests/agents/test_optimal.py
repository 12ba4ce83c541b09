"""solve_optimal (agents/optimal.py) solves the env's own episode problem: its cost is the env's
(replaying the actions from the same reset gives it to 1e-6 relative), it equals the NLP's objective
(the NLP is the env's problem), it is never worse than the rollouts that seed it (SDRE, zero), and
it keeps inside the bounds (no early end, no penalty), on both formulations, the free orbit and a
weighted cost (Suppression's exp(2 stability_alpha t)). Short episodes keep the file fast."""
import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("casadi", reason="casadi is not installed (extra 'control')")

import tss_gym  # noqa: E402,F401
from agents.control.mpc.optimal import replay, solve_optimal  # noqa: E402

TEST_START = 1_100_000_000  # agents.evaluation.seeds.TEST.start
# (id, episode_steps, seeds, env kwargs); Suppression's weight at 2e-4 1/s grows by
# exp(2 * 2e-4 * 40 * 240) ~ 47 over the episode, so an NLP without it would miss the env's
# cost by far more than the 1e-6 checked (its default 3.6e-6 1/s changes 40 steps by 7% only)
CASES = [("tss_gym/Libration-A-v0", 50, (10_000, 10_001), {}),
         ("tss_gym/ClimberTransfer-A-v0", 40, (10_000, 10_002), {}),
         ("tss_gym/Libration-C-v0", 40, (TEST_START,), {}),
         ("tss_gym/ClimberTransfer-C-v0", 30, (TEST_START,), {}),
         ("tss_gym/FullOrbit-C-v0", 30, (TEST_START,), {}),
         ("tss_gym/Suppression-C-v0", 40, (TEST_START,), {"stability_alpha": 2e-4})]


@pytest.fixture(scope="module")
def solved():
    out = {}
    for env_id, steps, seeds, kw in CASES:
        env = gym.make(env_id, episode_steps=steps, **kw)
        out[env_id] = (env, [solve_optimal(env, seed=s, use_ppo=False) for s in seeds])
    return out


@pytest.mark.parametrize("env_id", [c[0] for c in CASES])
def test_optimum_beats_sdre_and_replays(solved, env_id):
    env, results = solved[env_id]
    for r in results:
        assert not r.fallback, r.status
        assert r.status in ("optimal", "acceptable")
        assert r.cost <= r.candidates["SDRE"] and r.cost <= r.candidates["zero"]
        assert r.cost < r.candidates["SDRE"] * (1 - 1e-3)  # a real improvement, not a tie
        assert r.actions.shape == (env.unwrapped.episode_steps, env.action_space.shape[0])
        assert np.all(np.abs(r.actions) <= 1.0) and not r.terminated
        # replay from the same reset: the env's number
        cost, _, states, terminated = replay(env, r.states[0], r.target, actions=r.actions)
        assert abs(cost - r.cost) <= 1e-6 * abs(r.cost) and not terminated
        np.testing.assert_array_equal(states, r.states)
        # the NLP's objective is the env's cost of the plan (the same discrete problem)
        assert abs(r.nlp_cost - r.cost) <= 1e-6 * r.cost


def test_weighted_cost_is_the_envs():
    """The episode NLP weights its cost as the env does: the per-node weights are the env's
    ``cost_weight`` at the node times (t from the reset)."""
    from agents.control.mpc.optimal import episode_nlp
    env = gym.make("tss_gym/Suppression-C-v0", episode_steps=40, stability_alpha=2e-4)
    task, nlp = env.unwrapped.task, episode_nlp(env)
    t = task.dt * np.arange(nlp.steps + 1)
    np.testing.assert_allclose(nlp.weights, task.cost_weight(t), rtol=1e-14, atol=0.0)
    assert nlp.weights[-1] > 40.0


def test_seeded_start_is_the_env_reset(solved):
    env, results = solved["tss_gym/Libration-A-v0"]
    _, info = env.reset(seed=10_000)
    np.testing.assert_array_equal(results[0].states[0], info["state"])


def test_state_and_target_options():
    env = gym.make("tss_gym/ClimberTransfer-A-v0", episode_steps=20)
    x0 = env.unwrapped.model.initial_state(0.03, -0.02, 0.0, 0.0)
    r = solve_optimal(env, state=x0, target=6.0e6, use_ppo=False)
    assert r.target == 6.0e6
    np.testing.assert_array_equal(r.states[0], x0)
    assert r.cost <= min(r.candidates.values())


def test_a_failed_solve_keeps_the_best_rollout():
    """IPOPT stopped after one iteration cannot converge: the best rollout comes back, said so."""
    env = gym.make("tss_gym/Libration-A-v0", episode_steps=30)
    r = solve_optimal(env, seed=3, use_ppo=False, ipopt_options={"max_iter": 1})
    assert r.fallback and r.status.startswith("warm start kept")
    assert r.cost == min(r.candidates.values())
    assert r.cost == pytest.approx(replay(env, r.states[0], r.target, actions=r.actions)[0], rel=1e-12)
