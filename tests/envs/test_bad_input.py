"""Bad keyword arguments of ``gym.make`` are refused with a ValueError that names the parameter
and its allowed form (never accepted by coercion, never a TypeError from deep inside)."""
import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from tss_gym.params import check_range


@pytest.mark.parametrize("env_id", tss_gym.ENV_IDS)
def test_unknown_keyword_is_named_with_the_allowed_ones(env_id):
    with pytest.raises(ValueError) as err:
        gym.make(env_id, bogus=1)
    msg = str(err.value)
    assert "'bogus'" in msg
    for allowed in ("dt", "obs_noise", "randomize", "render_mode", "torque_limit"):
        assert repr(allowed) in msg


@pytest.mark.parametrize("value", ["240", b"240", True, (240.0,), [240.0], None])
def test_dt_must_be_a_real_number(value):
    with pytest.raises(ValueError, match=r"dt = .* must be a real number"):
        gym.make("tss_gym/Libration-A-v0", dt=value)


def test_numpy_scalars_are_real_numbers():
    assert check_range("dt", np.float32(240.0), 0.0) == 240.0
    assert check_range("dt", np.int64(240), 0.0) == 240.0
    assert check_range("dt", np.array(240.0), 0.0) == 240.0
    with pytest.raises(ValueError, match="dt"):
        check_range("dt", np.array([240.0]), 0.0)
    with pytest.raises(ValueError, match="dt"):
        check_range("dt", np.bool_(True), 0.0)


def test_randomize_pair_names_the_key_and_the_expected_form():
    with pytest.raises(ValueError) as err:
        gym.make("tss_gym/Libration-A-v0", randomize={"m_D": (0.7, 1.3)})
    msg = str(err.value)
    assert "randomize['m_D']" in msg and "half-range" in msg and "[0, 1]" in msg


def test_randomize_string_is_refused_by_name():
    with pytest.raises(ValueError, match=r"randomize\['m_B'\] = '0.5' must be a real number"):
        gym.make("tss_gym/Libration-A-v0", randomize={"m_B": "0.5"})


def test_vector_env_refuses_an_unknown_keyword_too():
    from tss_gym.envs.vector import make_vector

    with pytest.raises(ValueError, match="'bogus'"):
        make_vector("tss_gym/Libration-A-v0", 2, bogus=1)


def test_the_allowed_keywords_are_accepted():
    """Every keyword the error lists as allowed is really accepted by some value (no list that
    drifts from the signature): the defaults, passed explicitly, build the same env."""
    from tss_gym.envs.libration import LibrationEnv

    assert {"dt", "substeps", "obs_noise", "action_delay", "j2"} <= LibrationEnv.keywords()
    env = gym.make("tss_gym/Libration-A-v0", dt=240.0, substeps=2, action_delay=0,
                   obs_noise=None, j2=0.0)
    ref = gym.make("tss_gym/Libration-A-v0")
    a, _ = env.reset(seed=3)
    b, _ = ref.reset(seed=3)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-A-v0", "tss_gym/ClimberTransit-C-v0",
                                    "tss_gym/FullOrbit-A-v0"])
def test_a_nan_state_has_no_observation(env_id):
    """A NaN state is refused, not encoded as 0 (which would read as on target); an infinite
    feature still clips to its bound."""
    task = gym.make(env_id).unwrapped.task
    x = np.zeros(task.state_dim)
    if task.climber_index is not None:
        x[task.climber_index[0]] = 0.5 * task.params.tether_length
    x[task.angle_index[0]] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        task.encode(0.0, x)
    with pytest.raises(ValueError, match="NaN"):
        task.encode(0.0, np.stack([np.nan_to_num(x), x]))
    x[task.angle_index[0]] = np.inf
    obs = task.encode(0.0, x)
    k = list(task.obs_index).index(task.angle_index[0])  # the angle's feature
    assert np.isfinite(obs).all() and obs[k] == task.obs_high[k]
