"""Property-based tests (hypothesis): finite observations under any actions, seeds and kwargs;
clear errors for invalid kwargs and actions."""
import math
import os

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .conftest import ENV_IDS

# 25 examples keep the suite fast; TSS_HYPOTHESIS_EXAMPLES=500 for a thorough run.
SETTINGS = dict(deadline=None, max_examples=int(os.environ.get("TSS_HYPOTHESIS_EXAMPLES", 25)),
                suppress_health_check=[HealthCheck.too_slow])

ids = st.sampled_from(ENV_IDS)
kwargs = st.fixed_dictionaries({}, optional={
    "dt": st.floats(10.0, 3000.0),
    "substeps": st.integers(1, 4),
    "torque_limit": st.floats(1e3, 1e9),
    "init_angle": st.floats(0.0, 0.5),
    "init_rate": st.floats(0.0, 20.0),
})


@settings(**SETTINGS)
@given(env_id=ids, kw=kwargs, seed=st.integers(0, 2**31 - 1), data=st.data())
def test_observations_always_finite_and_in_space(env_id, kw, seed, data):
    env = gym.make(env_id, episode_steps=25, **kw)
    obs, info = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    n = env.action_space.shape[0]
    action = st.lists(st.floats(-10.0, 10.0), min_size=n, max_size=n)
    for _ in range(25):
        obs, r, te, tr, info = env.step(np.array(data.draw(action)))
        assert obs.dtype == np.float32 and np.all(np.isfinite(obs))
        assert env.observation_space.contains(obs)
        assert math.isfinite(r)
        assert np.all(np.isfinite(info["state"])) and np.all(np.isfinite(info["positions"]))
        if te or tr:
            assert info["termination"] in (None, "climber_limit", "angle_bound",
                                           "integration_failure")
            break


BAD_KWARGS = [
    ("dt", 0.0), ("dt", -240.0), ("dt", float("nan")), ("substeps", 0), ("substeps", 1.5),
    ("torque_limit", -1.0), ("torque_limit", 0.0), ("torque_limit", float("inf")),
    ("episode_steps", 0), ("init_angle", -0.1), ("init_angle", 2.0), ("init_rate", -1.0),
    ("angle_bound", -0.5), ("formulation", "B"), ("params", "paper"), ("R", 0.0), ("R", [1.0]),
    ("Q", -1.0), ("render_mode", "ansi"),
]


@settings(**SETTINGS)
@given(env_id=ids, bad=st.sampled_from(BAD_KWARGS))
def test_invalid_kwargs_raise_value_error_naming_them(env_id, bad):
    name, value = bad
    if name == "render_mode":
        # gym.make itself warns about a render mode outside metadata before the env raises;
        # that warning is gymnasium's and says the same thing as our error.
        with pytest.warns(UserWarning, match="not in the possible render_modes"):
            with pytest.raises(ValueError, match=name):
                gym.make(env_id, **{name: value})
        return
    with pytest.raises(ValueError, match=name):
        gym.make(env_id, **{name: value})


@pytest.mark.parametrize("env_id", [i for i in ENV_IDS if "Transfer" in i or "FullOrbit" in i])
@pytest.mark.parametrize("name,value", [("climber_force_limit", -5.0), ("climber_force_limit", 0.0),
                                        ("target_range", (0.9, 0.1)), ("target_range", (0.0, 0.5)),
                                        ("target_range", 0.5)])
def test_invalid_climber_kwargs(env_id, name, value):
    with pytest.raises(ValueError, match=name):
        gym.make(env_id, **{name: value})


def test_invalid_profile():
    from tss_gym.dynamics import ClimberProfile

    with pytest.raises(ValueError, match="profile"):
        gym.make("tss_gym/ClimberTransit-A-v0", profile="fast")
    with pytest.raises(ValueError, match="profile.l_end"):
        gym.make("tss_gym/ClimberTransit-A-v0", profile=ClimberProfile(l_end=9_990e3))


@settings(**SETTINGS)
@given(env_id=ids, shape=st.lists(st.integers(0, 4), min_size=0, max_size=2), seed=st.integers(0, 99))
def test_wrong_shape_actions_raise(env_id, shape, seed):
    env = gym.make(env_id)
    env.reset(seed=seed)
    if tuple(shape) == env.action_space.shape:
        shape = shape + [1]
    with pytest.raises(ValueError, match="action has shape"):
        env.unwrapped.step(np.zeros(shape))


@settings(**SETTINGS)
@given(env_id=ids, bad=st.sampled_from([float("nan"), float("inf"), -float("inf")]),
       pos=st.integers(0, 2))
def test_non_finite_actions_raise(env_id, bad, pos):
    env = gym.make(env_id)
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape)
    a[pos % a.size] = bad
    with pytest.raises(ValueError, match="must be finite"):
        env.unwrapped.step(a)


@pytest.mark.parametrize("options,match", [({"state": [0.0, 0.0]}, "shape"),
                                           ({"state": [np.nan, 0, 0, 0]}, "finite"),
                                           ({"state": [2.0, 0, 0, 0]}, "angle_bound"),
                                           ({"target": 1e6}, "target"),
                                           ({"seed": 3}, "options keys")])
def test_invalid_reset_options(options, match):
    env = gym.make("tss_gym/Libration-A-v0")
    with pytest.raises(ValueError, match=match):
        env.reset(options=options)


def test_invalid_target_and_climber_state_options():
    env = gym.make("tss_gym/ClimberTransfer-A-v0")
    with pytest.raises(ValueError, match="target"):
        env.reset(options={"target": 9_990e3})
    x = env.unwrapped.model.initial_state()
    x[4] = 10e3
    with pytest.raises(ValueError, match="l_min"):
        env.reset(options={"state": x})
