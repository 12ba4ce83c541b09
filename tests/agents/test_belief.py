"""What a controller believes: the env's nominal parameters by default, never the drawn truth;
another belief (or the oracle) only when asked for with ``params``."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tss_gym  # noqa: F401
from agents import SDREPolicy
from agents.control.sdre.policy import task_of
from tss_gym.envs.vector import TSSVectorEnv

ENV = "tss_gym/ClimberTransfer-A-v0"


def _randomized(seed=3):
    env = gym.make(ENV, randomize={"m_B": 0.9})
    obs, info = env.reset(seed=seed)
    return env, obs, info


def test_default_belief_is_nominal_not_the_drawn_truth():
    env, obs, info = _randomized()
    u = env.unwrapped
    assert info["params"].m_B != u.nominal_params.m_B  # the truth was drawn
    assert u.params is info["params"]
    policy = SDREPolicy(env)
    assert policy.task.params == u.nominal_params
    assert task_of(env) is u.nominal_task
    # after another reset (another truth) the default belief is still the nominal one
    _, info2 = env.reset(seed=4)
    assert info2["params"].m_B != info["params"].m_B
    assert SDREPolicy(env).task.params == u.nominal_params


def test_explicit_belief_and_oracle_change_the_decision():
    env, obs, info = _randomized()
    u = env.unwrapped
    heavy = u.nominal_params.replace(m_B=3 * u.nominal_params.m_B)
    nominal, believer, oracle = (SDREPolicy(env), SDREPolicy(env, params=heavy),
                                 SDREPolicy(env, params=info["params"]))
    assert believer.task.params == heavy and oracle.task.params == info["params"]
    # the belief keeps everything else of the env's task: dt, limits, weights, observation
    for p in (believer, oracle):
        assert p.task.dt == nominal.task.dt and p.task.obs_names == nominal.task.obs_names
        np.testing.assert_array_equal(p.task.force_limits, nominal.task.force_limits)
        np.testing.assert_array_equal(p.task.Q, nominal.task.Q)
    a_nom = nominal.predict(obs)[0]
    a_heavy = believer.predict(obs)[0]
    assert not np.allclose(a_nom, a_heavy, atol=1e-6)  # the climber's mass enters the gain


def test_vector_env_belief():
    venv = TSSVectorEnv(type(gym.make(ENV).unwrapped), 2)
    assert task_of(venv) is venv.nominal_task
    heavy = venv.nominal_params.replace(m_B=2 * venv.nominal_params.m_B)
    task = task_of(venv, heavy)
    assert task.params == heavy and task.dt == venv.task.dt


def test_bad_belief_is_named():
    env, _, _ = _randomized()
    with pytest.raises(ValueError, match="params"):
        SDREPolicy(env, params={"m_B": 1.0})
    with pytest.raises(ValueError, match="params"):
        task_of(env.unwrapped.task, env.unwrapped.nominal_params)


def test_mpc_believes_the_nominal_model():
    pytest.importorskip("casadi")
    from agents import MPCPolicy
    env, obs, info = _randomized()
    u = env.unwrapped
    mpc = MPCPolicy(env, horizon=3)
    assert mpc.task.params == u.nominal_params and mpc.nlp.cmodel.params == u.nominal_params
    oracle = MPCPolicy(env, horizon=3, params=info["params"])
    assert oracle.task.params == info["params"] and oracle.nlp.cmodel.params == info["params"]
