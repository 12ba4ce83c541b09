"""solve_optimal (agents/optimal.py) solves the env's own episode problem: its cost is the env's
(replaying the actions from the same reset gives it to 1e-6 relative), it equals the NLP's objective
(the NLP is the env's problem), it is never worse than the rollouts that seed it (SDRE, zero), and
it keeps inside the bounds (no early end, no penalty), on both formulations, the free orbit and a
weighted cost (Suppression's exp(2 stability_alpha t)); with ``success_fraction`` it keeps the last
orbit inside the success window. Short episodes keep the file fast."""
import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("casadi", reason="casadi is not installed (extra 'control')")

import tss_gym  # noqa: E402,F401
from agents.control.baselines import ZeroPolicy  # noqa: E402
from agents.control.mpc.optimal import replay, solve_optimal, success_window  # noqa: E402
from agents.control.sdre.policy import SDREPolicy  # noqa: E402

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


@pytest.mark.parametrize("env_id", [c[0] for c in CASES])
def test_the_tracking_law_is_the_returned_episode_and_rejects_a_disturbance(solved, env_id):
    """``result.tracking`` acts as the returned episode did (its action at each returned state is
    the returned action; played in float32 it keeps the cost to 1e-6), and it is feedback: from a
    start moved off the plan its states end nearer the plan than the open-loop actions' do."""
    from agents.control.mpc.optimal import replay_tracking
    env, results = solved[env_id]
    r = results[0]
    law = r.tracking
    assert law is not None and law.gains.shape == (len(r.actions), r.actions.shape[1],
                                                   r.states.shape[1])
    for k in range(len(r.actions)):
        np.testing.assert_array_equal(law.action(k, r.states[k]), r.actions[k])
    cost32, acts32, _, term32, _ = replay_tracking(env, r.states[0], r.target, law,
                                                   dtype=np.float32)
    assert not term32 and abs(cost32 - r.cost) <= 1e-6 * r.cost
    assert np.all(acts32 == acts32.astype(np.float32))  # the actions stepped were float32
    with pytest.raises(ValueError, match="outside the plan's steps"):
        law.action(len(r.actions), r.states[-1])
    # a start off the plan: 1% of each rate's scale added to every rate (q first, then q_dot)
    x0 = np.array(r.states[0], dtype=float)
    n_half = len(x0) // 2
    x0[n_half:] += 1e-2 * law.scale[n_half:]
    _, _, open_states, _ = replay(env, x0, r.target, actions=r.actions)
    _, _, fb_states, _, _ = replay_tracking(env, x0, r.target, law)
    off = lambda s: np.abs((s[-1] - law.plan_states[-1]) / law.scale).max()  # noqa: E731
    assert off(fb_states) < off(open_states)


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


def _last_orbit_angle(env, states):
    """The success rule's angle, recomputed from a replay: the largest |theta| (rad) over the
    states after the last ``success_steps`` steps."""
    u = env.unwrapped
    return float(np.abs(np.asarray(states)[-u.rules.success_steps:][:, list(u.task.angle_index)]).max())


def test_the_success_window_bounds_the_last_orbit():
    """Two orbits of Suppression from a small start (seed 4): the env's own optimum ends above
    half the success angle, the optimum with ``success_fraction=0.5`` ends inside it, costs
    more (a constraint added), and its replay succeeds by the env's own rule."""
    env = gym.make("tss_gym/Suppression-A-v1", episode_steps=718, init_angle=0.005)
    bound = 0.5 * env.unwrapped.rules.success_angle
    free = solve_optimal(env, seed=4, use_ppo=False)
    held = solve_optimal(env, seed=4, use_ppo=False, success_fraction=0.5)
    assert not free.fallback and _last_orbit_angle(env, free.states) > bound
    assert not held.fallback, held.status
    assert _last_orbit_angle(env, held.states) <= bound
    assert held.cost > free.cost
    # no rollout met the window, so the result is accepted above the best rollout's cost
    assert all(_last_orbit_angle(env, replay(env, held.states[0], None, policy=p)[2]) > bound
               for p in (SDREPolicy(env), ZeroPolicy(env)))
    obs, info = env.reset(options={"state": held.states[0]})
    for a in held.actions:
        obs, _, term, trunc, info = env.step(a)
    assert trunc and not term and info["success"]


def test_a_success_fraction_is_checked():
    sup = gym.make("tss_gym/Suppression-A-v1")
    for bad in (0, 1.5, -0.1, True, "0.5", float("nan")):
        with pytest.raises(ValueError, match=r"success_fraction = .* must be a real number in \(0, 1\]"):
            success_window(sup, bad)
    assert success_window(sup, None) is None
    nodes, angle = success_window(sup, 0.5)
    assert nodes == sup.unwrapped.rules.success_steps and angle == 0.5 * sup.unwrapped.rules.success_angle
    with pytest.raises(ValueError, match="success_fraction = 0.5: tss_gym/Libration-A-v0 has no success"):
        solve_optimal(gym.make("tss_gym/Libration-A-v0", episode_steps=30), seed=0, use_ppo=False,
                      success_fraction=0.5)


def test_the_warm_start_checks_the_shipped_agent_against_the_manifest(tmp_path, monkeypatch):
    """The optimum's PPO warm start loads a shipped zip only when its bytes are the manifest's:
    the same file loads, one changed byte is refused before anything is read from it."""
    import functools

    from agents.control.mpc import optimal
    from agents.pretrained import PRETRAINED, manifest
    src = PRETRAINED / "ppo_Libration-A-v0.zip"
    (tmp_path / manifest.MANIFEST_NAME).write_text(f"{manifest.sha256(src)}  {src.name}\n")
    monkeypatch.setattr(optimal, "PRETRAINED", tmp_path)
    monkeypatch.setattr(optimal, "verify", functools.partial(manifest.verify, root=tmp_path))
    env = gym.make("tss_gym/Libration-A-v0")
    (tmp_path / src.name).write_bytes(src.read_bytes())
    assert optimal.shipped_ppo(env) is not None
    changed = bytearray(src.read_bytes())
    changed[len(changed) // 2] ^= 0xFF
    (tmp_path / src.name).write_bytes(bytes(changed))
    with pytest.raises(manifest.ManifestError, match="differs from the manifest"):
        optimal.shipped_ppo(env)
