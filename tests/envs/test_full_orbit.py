"""FullOrbit replays the model's free flight: zero action from the paper's section 4.1 state.

Measured accuracy (``python -m studies.env_measurements``): over the 137 steps (9.1 h) until the
climber reaches the end, RK4 at the default h = 120 s keeps max |E - E0| / |E0| at 3.9e-9 (A) /
8.7e-10 (C) and max |H - H0| / |H0| at 6.6e-9 / 4.6e-10; halving h cuts both by 10-11 times
(fourth order). The tests assert the documented bound 1e-8 and the order (at least 8x per halving).
"""
import gymnasium as gym
import numpy as np
import pytest

from tss_gym.dynamics import simulate
from tss_gym.dynamics.kinematics import angular_momentum_of, energy_of

DOCUMENTED_DRIFT = 1e-8  # relative to |E0|, |H0| at the default step (FullOrbitEnv docstring)


def _free_flight(formulation, substeps=2):
    env = gym.make(f"tss_gym/FullOrbit-{formulation}-v0", substeps=substeps).unwrapped
    x0 = env.model.initial_state()
    _, info = env.reset(options={"state": x0})
    p = env.params
    E = [energy_of(info["positions"], info["velocities"], p)]
    H = [angular_momentum_of(info["positions"], info["velocities"], p)]
    xs = [info["state"]]
    while True:
        _, _, te, tr, info = env.step(np.zeros(3))
        if te or tr:
            break
        E.append(energy_of(info["positions"], info["velocities"], p))
        H.append(angular_momentum_of(info["positions"], info["velocities"], p))
        xs.append(info["state"])
    return env, x0, np.array(xs), np.array(E), np.array(H), info


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_zero_action_conserves_energy_and_momentum(formulation):
    env, x0, xs, E, H, info = _free_flight(formulation)
    # the free flight goes on until the climber nears a tether end (docs/MODEL.md), well past an hour
    assert info["termination"] == "climber_limit"
    assert len(xs) > 15
    assert np.all(info["forces"] == 0.0)
    dE = np.abs(E - E[0]).max() / abs(E[0])
    dH = np.abs(H - H[0]).max() / abs(H[0])
    assert dE < DOCUMENTED_DRIFT and dH < DOCUMENTED_DRIFT
    # the drift is integration error: it shrinks at RK4's order when the step is halved
    _, _, xs4, E4, H4, _ = _free_flight(formulation, substeps=4)
    n = min(len(E), len(E4))
    assert np.abs(E4[:n] - E[0]).max() / abs(E[0]) < dE / 8
    assert np.abs(H4[:n] - H[0]).max() / abs(H[0]) < dH / 8


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_trajectory_equals_simulate_rk4(formulation):
    env, x0, xs, *_ = _free_flight(formulation)
    n = len(xs) - 1
    sim = simulate(env.model, x0, n * env.dt, env.dt, method="rk4", substeps=env.task.substeps)
    assert sim.status == "ok" and sim.x.shape == xs.shape
    np.testing.assert_array_equal(sim.x, xs)


def test_no_angle_bound_by_default_and_orbit_not_in_cost():
    env = gym.make("tss_gym/FullOrbit-A-v0").unwrapped
    assert env.angle_bound is None
    q = np.diag(env.task.Q)
    assert np.all(q[[0, 1, 5, 6]] == 0) and np.all(q[[2, 3, 4, 7, 8, 9]] == 1)
    assert list(env.task.force_index) == [2, 3, 4]
