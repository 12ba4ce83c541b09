"""Tether tensions (``tss_gym.envs.tension``): the closed form at formulation A's radial
equilibrium, Newton's third law on the free full model, the compiled link formula against the
complex step of the generated kinematics, and the slack rule (counted, or ending the episode)."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from tss_gym import _jit
from tss_gym.envs.task import TERMINATION_REASONS
from tss_gym.envs.tension import TensionStep, inertial_accelerations, tether_tensions


@pytest.mark.parametrize("fused", [True, False])
def test_closed_form_at_the_radial_equilibrium(fused):
    """Libration-A, theta = 0 at rest in the rotating frame, zero torque: outer = m_D (omega0^2
    r_D - mu / r_D^2), inner = that + m_B (omega0^2 r_B - mu / r_B^2)."""
    env = gym.make("tss_gym/Libration-A-v0", info_tension=True)
    env.unwrapped.fused_step = fused
    u = env.unwrapped
    p = u.params
    _, info = env.reset(seed=0, options={"state": np.zeros(4)})
    w, mu, r0, L, l1 = p.orbit_rate, p.mu, p.orbit_radius, p.tether_length, u.model.l1_fixed
    r_B, r_D = r0 + l1, r0 + L
    outer = p.m_D * (w ** 2 * r_D - mu / r_D ** 2)
    inner = outer + p.m_B * (w ** 2 * r_B - mu / r_B ** 2)
    assert outer > 1000.0  # N: a real pull, not a trivially small number
    np.testing.assert_allclose(info["tension"], [inner, outer], rtol=1e-12)
    _, _, _, _, info = env.step(np.zeros(2))  # the equilibrium holds: same tensions a step later
    np.testing.assert_allclose(info["tension"], [inner, outer], rtol=1e-9)
    assert info["slack_steps"] == 0


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_newton_on_the_free_full_model(formulation):
    """FullOrbit with zero forces: no constraint, no actuator. The tether's force on A is
    m_A a_A - F_A, along A->B with the inner tension; on D along D->B with the outer one; the free
    climber slides without friction, so both segments carry the same tension."""
    env = gym.make(f"tss_gym/FullOrbit-{formulation}-v0", info_tension=True)
    u = env.unwrapped
    p = u.params
    env.reset(seed=3)
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(3))
    t, x, Q = u.time, u.state, np.zeros(5)
    R, acc = inertial_accelerations(u.model, t, x, Q)
    m = np.array([p.m_A, p.m_B, p.m_D])
    net = m[:, None] * acc + p.mu * m[:, None] * R / np.linalg.norm(R, axis=-1, keepdims=True) ** 3
    T = tether_tensions(u.model, t, x, Q)
    u_AB = (R[1] - R[0]) / np.linalg.norm(R[1] - R[0])
    u_DB = (R[1] - R[2]) / np.linalg.norm(R[1] - R[2])
    scale = np.abs(net).max()
    np.testing.assert_allclose(net[0], T[0] * u_AB, atol=1e-11 * scale)
    np.testing.assert_allclose(net[2], T[1] * u_DB, atol=1e-11 * scale)
    assert T[0] == pytest.approx(T[1], rel=1e-10)
    np.testing.assert_allclose(info["tension"], T, rtol=1e-10)


@pytest.mark.skipif(not _jit.ENABLED, reason="the compiled route needs numba")
@pytest.mark.parametrize("env_id", sorted(tss_gym.ENV_IDS))
def test_compiled_link_formula_equals_the_complex_step(env_id):
    env = gym.make(env_id, angle_bound=None, info_tension=True)
    u = env.unwrapped
    rng = np.random.default_rng(0)
    ts = TensionStep(u.model)
    assert ts.compiled
    states, times, forces = [], [], []
    env.reset(seed=1)
    for k in range(6):
        a = rng.uniform(-1, 1, env.action_space.shape)
        _, _, _, _, info = env.step(a)
        states.append(info["state"])
        times.append(info["time"])
        forces.append(info["forces"])
    X, T, F = np.array(states), np.array(times), np.array(forces)
    want = tether_tensions(u.model, T, X, F)
    np.testing.assert_allclose(ts(T, X, F), want, rtol=1e-11)
    np.testing.assert_allclose(ts.one(T[2], X[2], F[2]), want[2], rtol=1e-11)
    np.testing.assert_allclose(info["tension"], want[-1], rtol=1e-11)


def _slack_start(env):
    """A state whose segments are slack: both angles at 1.4 rad turning backwards at omega0 (the
    gravity gradient pushes and the rotation does not pull)."""
    u = env.unwrapped
    w = u.params.orbit_rate
    if u.task.nu_index is not None:
        x = u.model.initial_state().copy()
        x[2] = x[3] = 1.4
        x[7] = x[8] = -w
        return x
    return np.array([1.4, 1.4, -w, -w])


@pytest.mark.parametrize("fused", [True, False])
@pytest.mark.parametrize("env_id", ["tss_gym/Libration-A-v0", "tss_gym/FullOrbit-C-v0"])
def test_slack_is_counted_by_default(env_id, fused):
    env = gym.make(env_id, angle_bound=None, init_angle=0.0, info_tension=True)
    env.unwrapped.fused_step = fused
    _, info = env.reset(seed=0, options={"state": _slack_start(env)})
    assert (info["tension"] < 0).all() and info["slack_steps"] == 0
    for n in range(1, 4):
        _, _, term, _, info = env.step(np.zeros(env.action_space.shape))
        assert not term and info["termination"] is None
        assert info["slack_steps"] == n and (info["tension"] < 0).any()
    env.reset(seed=0)  # the counter is per episode
    assert env.unwrapped._slack_steps == 0


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-C-v0", "tss_gym/FullOrbit-A-v0"])
def test_slack_terminates_both_routes(env_id):
    """slack_terminates=True: the first slack step ends the episode as 'tether_slack' with the
    early-end costs (the bound's cost rate at the end, the penalty for the steps left), the same
    in both routes and in the vector env."""
    kw = dict(angle_bound=None, init_angle=0.0, slack_terminates=True, episode_steps=50)
    steps = []
    for fused in (True, False):
        env = gym.make(env_id, **kw)
        env.unwrapped.fused_step = fused
        env.reset(seed=0, options={"state": _slack_start(env)})
        steps.append(env.step(np.zeros(env.action_space.shape)))
    for obs, r, term, trunc, info in steps:
        assert term and not trunc and info["termination"] == "tether_slack"
        rules, task = env.unwrapped.rules, env.unwrapped.task
        k = task.omega0 * task.dt / 2
        assert info["penalty"] == pytest.approx(49 * 2 * k * rules.c_bound, rel=1e-12)
        assert info["slack_steps"] == 1
    assert steps[0][1] == pytest.approx(steps[1][1], rel=1e-12)
    # the vector env: copy 1 starts slack and ends, copy 0 starts at rest and runs on
    from tss_gym.envs.vector import make_vector
    vec = make_vector(env_id, 2, **kw)
    vec.reset(seed=0)
    vec.reset(seed=0, options={"state": _slack_start(env), "reset_mask": np.array([False, True])})
    _, rv, tv, _, iv = vec.step(np.zeros((2,) + env.action_space.shape))
    assert list(tv) == [False, True]
    assert iv["final_info"]["termination"][1] == "tether_slack"
    assert rv[1] == pytest.approx(steps[0][1], rel=1e-12)


def test_slack_terminates_default_and_bad_values():
    for env_id in tss_gym.ENV_IDS:
        assert gym.make(env_id).unwrapped.rules.slack_terminates is False, env_id
    for bad in ("yes", 1, None):
        with pytest.raises(ValueError, match="slack_terminates = .* must be True or False"):
            gym.make("tss_gym/ClimberTransfer-A-v0", slack_terminates=bad)


def test_termination_codes_keep_their_order():
    assert TERMINATION_REASONS[:3] == ("climber_limit", "angle_bound", "integration_failure")
    assert TERMINATION_REASONS[-1] == "tether_slack"


def test_vector_tension_matches_single_envs():
    from tss_gym.envs.vector import make_vector
    env_id = "tss_gym/ClimberTransit-C-v0"
    vec = make_vector(env_id, 3, info_tension=True)
    singles = [gym.make(env_id, info_tension=True) for _ in range(3)]
    _, iv = vec.reset(seed=5)
    for i, e in enumerate(singles):
        si = e.reset(seed=5 + i)[1]
        np.testing.assert_allclose(iv["tension"][i], si["tension"], rtol=1e-12)
    rng = np.random.default_rng(1)
    for _ in range(4):
        a = rng.uniform(-1, 1, (3, 2))
        iv = vec.step(a)[4]
        for i, e in enumerate(singles):
            si = e.step(a[i])[4]
            np.testing.assert_allclose(iv["tension"][i], si["tension"], rtol=1e-12)
            assert iv["slack_steps"][i] == si["slack_steps"]
    fast = make_vector(env_id, 3, info_kinematics=False)
    assert "tension" not in fast.reset(seed=0)[1]  # left out with the costly info
