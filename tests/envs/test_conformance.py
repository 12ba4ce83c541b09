"""Gymnasium conformance points beyond ``check_env``: the registered time limit and the wrappers
that read it, ``make_vec`` with wrappers and rendering, and the native vector env's info,
``final_info``, ``reset_mask`` and seeds against :class:`gymnasium.vector.SyncVectorEnv`."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers import TimeAwareObservation

import tss_gym

LIB = "tss_gym/Libration-C-v0"
SHORT = {"episode_steps": 6, "max_episode_steps": 6}


@pytest.mark.parametrize("env_id", sorted(tss_gym.ENV_IDS) + sorted(tss_gym.ROBUST_IDS))
def test_registered_time_limit_is_the_default_horizon(env_id):
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == env.unwrapped.episode_steps > 0


def test_time_aware_observation_wrapper():
    env = TimeAwareObservation(gym.make(LIB, **SHORT))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (5,) and obs[-1] == 0
    for k in range(1, 7):
        obs, _, term, trunc, _ = env.step(np.zeros(2, np.float32))
    assert obs[-1] == 6 and trunc and not term


def test_make_vec_with_wrappers_needing_the_time_limit():
    venv = gym.make_vec(LIB, 2, vectorization_mode="sync", wrappers=[TimeAwareObservation])
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, 5)
    venv.close()


def test_episode_steps_is_the_horizon_under_the_time_limit():
    """A shorter ``episode_steps`` truncates inside the registered (longer) TimeLimit."""
    env = gym.make(LIB, episode_steps=3)
    env.reset(seed=0)
    ends = [env.step(np.zeros(2, np.float32))[3] for _ in range(3)]
    assert ends == [False, False, True]


def test_make_vec_max_episode_steps_sets_the_horizon():
    venv = gym.make_vec(LIB, 2, vectorization_mode="vector_entry_point", max_episode_steps=4)
    assert venv.unwrapped.episode_steps == 4
    venv.reset(seed=0)
    for _ in range(4):
        _, _, term, trunc, _ = venv.step(np.zeros((2, 2)))
    assert trunc.all() and not term.any()


def test_vector_env_renders_every_copy():
    venv = gym.make_vec(LIB, 2, vectorization_mode="vector_entry_point", render_mode="rgb_array",
                        episode_steps=3)
    venv.reset(seed=0)
    venv.step(np.zeros((2, 2)))
    frames = venv.render()
    assert len(frames) == 2
    for f in frames:
        assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3
    assert not np.array_equal(frames[0], frames[1])  # different starts
    venv.close()


def _pair(env_id, n, **kw):
    native = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec(env_id, n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP}, **kw)
    return native, sync


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-A-v0", "tss_gym/ClimberTransfer-C-v0"])
def test_native_info_and_final_info_as_sync(env_id):
    """Same info keys and values as SyncVectorEnv by default, ``final_info`` rows of the copies
    that did not end hold zeros / None as SyncVectorEnv's, through staggered episode ends."""
    native, sync = _pair(env_id, 3, episode_steps=5, max_episode_steps=5)
    seeds = [0, 1, 2]
    on, inf_n = native.reset(seed=seeds)
    os_, inf_s = sync.reset(seed=seeds)
    np.testing.assert_allclose(on, os_, rtol=1e-6)
    assert set(inf_n) == set(inf_s)
    # stagger the copies: reset copy 1 alone two steps later
    n_act = native.single_action_space.shape[0]
    ended_rows = 0
    for k in range(9):
        a = np.full((3, n_act), 0.3 * (-1) ** k)
        if k == 2:
            mask = np.array([False, True, False])
            native.reset(options={"reset_mask": mask})
            sync.reset(options={"reset_mask": mask})
        sn, ss = native.step(a), sync.step(a)
        np.testing.assert_allclose(sn[0], ss[0], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(sn[1], ss[1], rtol=1e-9)
        np.testing.assert_array_equal(sn[2] | sn[3], ss[2] | ss[3])
        iN, iS = sn[4], ss[4]
        assert set(iN) == set(iS), k
        if "final_info" in iS:
            fN, fS = iN["final_info"], iS["final_info"]
            done = iS["_final_info"]
            np.testing.assert_array_equal(iN["_final_info"], done)
            assert set(fN) == set(fS)
            for key, v in fS.items():
                if key.startswith("_"):
                    np.testing.assert_array_equal(fN[key], v, err_msg=key)
                elif v.dtype == object:
                    assert list(fN[key]) == list(v), key
                else:
                    np.testing.assert_allclose(fN[key], v, rtol=1e-9, atol=1e-9, err_msg=key)
            assert np.all(fN["state"][~done] == 0.0)
            ended_rows += int(done.sum())
    assert ended_rows == 3  # copies 0 and 2 at step 5, copy 1 (reset at step 3) at step 8


def test_reset_mask_checks_as_sync():
    native, sync = _pair(LIB, 2)
    for venv in (native, sync):
        venv.reset(seed=0)
    for venv in (native, sync):
        with pytest.raises(ValueError):
            venv.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
        with pytest.raises(TypeError):
            venv.reset(options={"reset_mask": [True, False]})
        with pytest.raises(ValueError):
            venv.reset(options={"reset_mask": np.ones(3, dtype=bool)})


def test_np_random_seed_before_reset_is_integers():
    native, sync = _pair(LIB, 3)
    for venv in (native, sync):
        seeds = venv.np_random_seed
        assert len(seeds) == 3 and all(isinstance(s, int) for s in seeds)
    native.reset(seed=5)
    assert native.np_random_seed == (5, 6, 7)
