"""MPCPolicy (agents/mpc.py): a short episode on every ID (the circular-orbit tasks, Suppression
and the free orbit) stays inside the bounds, through the env's own step (no early end), every
decision solved; the env's cost weight is part of the horizon problem; the predict contract."""
import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("casadi", reason="casadi is not installed (extra 'control')")

import tss_gym  # noqa: E402,F401
from agents import MPCPolicy  # noqa: E402

ALL_IDS = list(tss_gym.ENV_IDS)
STEPS = 12


def _episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    cost, start, terminated, truncated, n = 0.0, True, False, False, 0
    worst, climber = 0.0, []
    task = env.unwrapped.task
    while not (terminated or truncated):
        a, _ = policy.predict(obs, episode_start=np.array([start]))
        start = False
        assert a.shape == env.action_space.shape and np.all(np.abs(a) <= 1.0)
        obs, r, terminated, truncated, info = env.step(a)
        x = info["state"]
        worst = max(worst, float(np.max(np.abs(x[list(task.angle_index)]))))
        if task.climber_index is not None:
            climber.append(float(x[task.climber_index[0]]))
        cost -= r
        n += 1
    return cost, terminated, n, worst, climber


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_mpc_short_episode_within_bounds(env_id):
    env = gym.make(env_id, episode_steps=STEPS)
    u = env.unwrapped
    mpc = MPCPolicy(env, horizon=8)
    cost, terminated, n, worst, climber = _episode(env, mpc, seed=1_100_000_000)
    assert not terminated and n == STEPS
    if u.angle_bound is not None:  # the free orbit has none by default
        assert worst <= u.angle_bound
    else:
        assert worst < np.radians(60.0)  # the circular tasks' bound, kept without being told
    if climber:  # the free climber stays inside its limits
        L, lmin = u.params.tether_length, u.params.l_min
        assert lmin <= min(climber) and max(climber) <= L - lmin
    assert mpc.stats["decisions"] == STEPS
    assert mpc.stats["fallback_sdre"] == 0, dict(mpc.stats)
    assert mpc.stats["solved"] + mpc.stats["acceptable"] == STEPS, dict(mpc.stats)


def test_the_envs_cost_weight_is_in_the_horizon_problem():
    """Suppression weights its cost by exp(2 stability_alpha t): the horizon problem's weights
    are the env's relative to the decision (rate stability_alpha + alpha), and the terminal
    cost is the Riccati solution of that rate (it grows with it)."""
    env = gym.make("tss_gym/Suppression-A-v0", episode_steps=STEPS)
    task, H = env.unwrapped.task, 6
    sa = task.stability_alpha
    assert sa > 0
    t = task.dt * np.arange(H + 1)
    for alpha in (0.0, sa):
        mpc = MPCPolicy(env, horizon=H, alpha=alpha)
        assert mpc.weight_alpha == pytest.approx(sa + alpha, rel=1e-15)
        want = task.cost_weight(t) ** ((sa + alpha) / sa)
        np.testing.assert_allclose(mpc.nlp.weights, want, rtol=1e-13, atol=0.0)
    unweighted = MPCPolicy(gym.make("tss_gym/Suppression-A-v0", episode_steps=STEPS,
                                    stability_alpha=0.0), horizon=H)
    assert unweighted.weight_alpha == 0.0
    P0, P1 = unweighted.terminal_weight(None), MPCPolicy(env, horizon=H).terminal_weight(None)
    assert np.trace(P1) > np.trace(P0)


def test_an_unavoidable_bound_crossing_is_reported_and_falls_back_to_sdre():
    """theta1 at 0.85 of the bound swinging outwards at 2 omega0: the torque limit cannot stop it
    (zero action crosses within the episode, and so must every policy), so the horizon problem is
    infeasible: the MPC says so in ``stats`` and applies the SDRE action."""
    from agents import SDREPolicy
    env = gym.make("tss_gym/Libration-A-v0", episode_steps=3)
    u = env.unwrapped
    x0 = np.zeros(4)
    x0[0], x0[2] = 0.85 * u.angle_bound, 2.0 * u.params.orbit_rate
    mpc, sdre = MPCPolicy(env, horizon=10), SDREPolicy(env)
    obs, _ = env.reset(options={"state": x0})
    a, _ = mpc.predict(obs, episode_start=np.array([True]))
    assert mpc.stats["failed"] == 1 and mpc.stats["fallback_sdre"] == 1, dict(mpc.stats)
    np.testing.assert_allclose(a, sdre.predict(obs)[0], rtol=1e-6, atol=1e-7)


def test_a_failed_shifted_start_is_solved_again_from_a_cold_start():
    """A shifted plan from which IPOPT cannot start (here: not a number) is not the end of the
    decision: the cold start solves it, counted as ``retry_cold`` and ``solved``, no fallback."""
    env = gym.make("tss_gym/Libration-A-v0", episode_steps=STEPS)
    mpc = MPCPolicy(env, horizon=6)
    obs, _ = env.reset(seed=1_100_000_000)
    mpc.predict(obs, episode_start=np.array([True]))
    w, mult = mpc._memory[0]
    mpc._memory[0] = (np.full_like(w, np.nan), mult)
    a, _ = mpc.predict(obs, episode_start=np.array([False]))
    assert mpc.stats["retry_cold"] == 1 and mpc.stats["solved"] == 2, dict(mpc.stats)
    assert mpc.stats["failed"] == 0 and mpc.stats["fallback_shift"] == 0, dict(mpc.stats)
    # the cold start's answer is the first decision's (the same state, the same problem)
    fresh = MPCPolicy(env, horizon=6)
    np.testing.assert_allclose(a, fresh.predict(obs, episode_start=np.array([True]))[0],
                               rtol=1e-6, atol=1e-6)


def _near_end_state(u, side: int, gap: float, speed: float):
    """The radial configuration at rest except the climber: ``gap`` m inside the limit at the
    tether end ``side`` (+1: D's end, -1: A's end), moving towards that end at ``speed`` m/s."""
    task, p = u.task, u.params
    i, j = task.climber_index
    l1 = p.tether_length - p.l_min - gap if side > 0 else p.l_min + gap
    x = (task.model.initial_state(l1=l1) if task.state_dim == 10
         else task.model.initial_state())
    x = np.array(x, dtype=float)
    x[i], x[j] = l1, side * speed
    return x


CLIMBER_IDS = ["tss_gym/ClimberTransfer-A-v0", "tss_gym/ClimberTransfer-C-v0",
               "tss_gym/FullOrbit-A-v0"]


@pytest.mark.parametrize("env_id", CLIMBER_IDS)
@pytest.mark.parametrize("side", [1, -1])
def test_the_default_climber_brake_is_a_deceleration_the_climber_force_delivers(env_id, side):
    """From the radial configuration, the climber 200 km inside a limit and moving towards it at
    the speed whose stopping distance at ``default_climber_brake`` is 0.9 of the gap: the full
    opposite force stops it inside the limit (the env runs on); with zero force it crosses."""
    from agents.control.mpc.mpc import default_climber_brake
    env = gym.make(env_id, episode_steps=12)
    u = env.unwrapped
    b = default_climber_brake(u.task)
    assert b is not None and 0 < b < u.task.force_limits[-1] / u.params.m_B
    gap = 200e3
    x0 = _near_end_state(u, side, gap, np.sqrt(2 * b * 0.9 * gap))
    for a2, crosses in ((-side, False), (0.0, True)):
        env.reset(options={"state": x0})
        ended, turned = False, False
        for _ in range(12):
            _, _, terminated, truncated, info = env.step(np.array([0.0, 0.0, a2], dtype=np.float32))
            turned |= side * info["state"][u.task.climber_index[1]] < 0
            if terminated:
                ended = info.get("termination") == "climber_limit"
                break
        assert ended == crosses, (a2, info.get("termination"))
        if not crosses:
            assert turned  # stopped and came back


def test_libration_has_no_climber_brake():
    from agents.control.mpc.mpc import default_climber_brake
    env = gym.make("tss_gym/Libration-A-v0")
    assert default_climber_brake(env.unwrapped.task) is None
    assert MPCPolicy(env, horizon=2).climber_brake is None


@pytest.mark.parametrize("bad", ["fast", -0.1, 0.0, float("nan")])
def test_a_bad_climber_brake_is_refused_by_name(bad):
    env = gym.make("tss_gym/ClimberTransfer-A-v0")
    with pytest.raises(ValueError, match="climber_brake"):
        MPCPolicy(env, horizon=2, climber_brake=bad)


def test_the_plan_ends_where_the_climber_can_stop():
    """The terminal climber constraint holds at the solution and binds: at a small deceleration
    (1e-5 m/s^2) the plan must end with the climber slow enough to stop before the limit, which
    the unconstrained plan from the same state does not."""
    env = gym.make("tss_gym/ClimberTransfer-A-v0", episode_steps=STEPS)
    u = env.unwrapped
    i, j = u.task.climber_index
    hi = u.params.tether_length - u.params.l_min
    x0 = _near_end_state(u, 1, 1_000e3, 40.0)
    obs, _ = env.reset(options={"state": x0, "target": float(x0[i])})
    stops = {}
    for brake in (1e-5, None):
        mpc = MPCPolicy(env, horizon=4, climber_brake=brake)
        mpc.predict(obs, episode_start=np.array([True]))
        assert mpc.stats["solved"] == 1, dict(mpc.stats)
        X, _ = mpc.plan()
        np.testing.assert_allclose(X[0], x0, rtol=1e-6, atol=1e-9)  # as the float32 obs says
        v = X[-1, j]
        stops[brake] = X[-1, i] + v * abs(v) / (2 * 1e-5)
    assert stops[1e-5] <= hi * (1 + 1e-6)
    assert stops[None] > hi  # without it the same plan ends unable to stop


def test_the_terminal_weight_follows_a_prescribed_climber():
    """With a prescribed climber the horizon's end sees the climber elsewhere: the terminal
    weight is the LQR at the reference at that time (P_ref at t = 0, another P once the climber
    has moved); with a static model it is P_ref whatever the time."""
    from agents.control.sdre.controller import SDREController
    env = gym.make("tss_gym/ClimberTransit-A-v0")
    task = env.unwrapped.task
    mpc = MPCPolicy(env, horizon=4)
    S = SDREController(task).S
    P0 = mpc.terminal_weight(None, 0.0)[np.ix_(S, S)]
    np.testing.assert_allclose(P0, SDREController(task).P_ref, rtol=1e-12, atol=0)
    t_mid = 0.5 * task.time_horizon
    l1 = task.model.l1(np.array([0.0, t_mid]), np.zeros((2, task.state_dim)))
    assert abs(l1[1] - l1[0]) > 0.1 * task.params.tether_length  # the climber has moved
    P_mid = mpc.terminal_weight(None, t_mid)[np.ix_(S, S)]
    np.testing.assert_allclose(P_mid, SDREController(task).lqr_at(t_mid), rtol=1e-12, atol=0)
    assert np.max(np.abs(P_mid - P0)) > 1e-3 * np.max(np.abs(P0))
    lib = gym.make("tss_gym/Libration-A-v0")
    m2 = MPCPolicy(lib, horizon=4)
    np.testing.assert_array_equal(m2.terminal_weight(None, 1.0e4), m2.terminal_weight(None))
