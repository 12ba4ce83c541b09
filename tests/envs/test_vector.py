"""The native vector env (tss_gym/envs/vector.py) against N single envs, and its SB3 adapter.

Reference: Gymnasium's own SyncVectorEnv of ``gym.make`` single envs, seeded ``seed + i`` and fed
the same actions, in the same autoreset mode. The batched kernel does per row the same arithmetic
as a single call and the cost/termination rules are the same functions, so agreement is to
rounding: relative 1e-12 on rewards and observations (float32 observations: exact or one ulp).
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import tss_gym
from agents.rl.sb3_vec import make_sb3_vec_env
from tss_gym import _jit
from tss_gym.envs.vector import TSSVectorEnv, make_vector

IDS = list(tss_gym.ENV_IDS)
MODES = [AutoresetMode.SAME_STEP, AutoresetMode.NEXT_STEP]
RTOL = 1e-12

# Short episodes and tight bounds, so that a few dozen steps see truncations, angle-bound
# terminations and (free climbers, full actions) climber-limit ends -- and their autoresets.
SHORT = {"Libration": dict(episode_steps=9, angle_bound=0.25, init_angle=0.2, init_rate=1.0),
         "ClimberTransit": dict(episode_steps=9, angle_bound=0.25, init_angle=0.2, init_rate=1.0),
         "ClimberTransfer": dict(episode_steps=12, climber_force_limit=5e4, init_angle=0.2),
         "FullOrbit": dict(episode_steps=12, climber_force_limit=5e4, angle_bound=0.6),
         # success_angle above the bound: episodes that run to their end succeed, others fail
         "Suppression": dict(episode_steps=9, angle_bound=0.25, init_angle=0.2, init_rate=1.0,
                             success_angle=0.22)}


def short_kwargs(env_id):
    return SHORT[env_id.split("/")[1].split("-")[0]]


def assert_same(step_v, step_s, where):
    obs_v, rew_v, term_v, trunc_v, info_v = step_v
    obs_s, rew_s, term_s, trunc_s, info_s = step_s
    assert obs_v.dtype == obs_s.dtype == np.float32
    np.testing.assert_allclose(obs_v, obs_s, rtol=1e-6, atol=1e-6, err_msg=where)
    np.testing.assert_allclose(rew_v, rew_s, rtol=RTOL, atol=0, err_msg=where)
    np.testing.assert_array_equal(term_v, term_s, err_msg=where)
    np.testing.assert_array_equal(trunc_v, trunc_s, err_msg=where)
    assert list(info_v["termination"]) == list(info_s["termination"]), where
    np.testing.assert_array_equal(info_v["step"], info_s["step"], err_msg=where)
    for key in ("state", "cost_state", "cost_action", "penalty", "time"):
        # Rounding is relative to each component's magnitude across the batch (a rate passing
        # through zero in one copy differs in its last bits of the others' scale, not of itself).
        v, s = np.asarray(info_v[key], dtype=float), np.asarray(info_s[key], dtype=float)
        tol = RTOL * (np.abs(s) + np.max(np.abs(s), axis=0, keepdims=True))
        assert np.all(np.abs(v - s) <= tol), f"{where} {key}: {v} != {s}"
    for key in ("success", "last_orbit_max_angle"):  # tasks with a success criterion
        assert (key in info_v) == (key in info_s), f"{where} {key}"
        if key in info_s:
            np.testing.assert_allclose(np.asarray(info_v[key], float),
                                       np.asarray(info_s[key], float), rtol=RTOL, err_msg=where)
    if "final_obs" in info_s:
        np.testing.assert_array_equal(info_v["_final_obs"], info_s["_final_obs"], err_msg=where)
        for i in np.flatnonzero(info_s["_final_obs"]):
            np.testing.assert_allclose(info_v["final_obs"][i], info_s["final_obs"][i], rtol=1e-6, atol=1e-6)
            fi_v, fi_s = info_v["final_info"], info_s["final_info"]
            assert fi_v["termination"][i] == fi_s["termination"][i], where
            np.testing.assert_allclose(fi_v["cost_state"][i], fi_s["cost_state"][i], rtol=RTOL)
            if "success" in fi_s:
                assert bool(fi_v["success"][i]) == bool(fi_s["success"][i]), where
    else:
        assert "final_obs" not in info_v, where


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize("env_id", IDS)
def test_matches_single_envs(env_id, mode):
    N, kw = 4, short_kwargs(env_id)
    vec = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point",
                       autoreset_mode=mode, **kw)
    assert isinstance(vec.unwrapped, TSSVectorEnv)
    assert vec.metadata["autoreset_mode"] == mode
    ref = SyncVectorEnv([lambda: gym.make(env_id, **kw) for _ in range(N)], autoreset_mode=mode)
    assert vec.single_observation_space == ref.single_observation_space
    assert vec.single_action_space == ref.single_action_space
    obs_v, info_v = vec.reset(seed=11)
    obs_s, info_s = ref.reset(seed=11)
    np.testing.assert_allclose(obs_v, obs_s, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(info_v["state"], info_s["state"], rtol=RTOL)
    rng = np.random.default_rng(5)
    ends = resets = 0
    for k in range(40):
        a = rng.uniform(-1.5, 1.5, (N, vec.single_action_space.shape[0]))  # some clipped
        sv, ss = vec.step(a), ref.step(a)
        assert_same(sv, ss, f"{env_id} step {k}")
        ends += int(np.sum(ss[2] | ss[3]))
        resets += int(np.sum(ss[4]["step"] == 0))
    assert ends > 0 and resets > 0  # the episodes did end and restart within the test
    vec.close()
    ref.close()


@pytest.mark.parametrize("env_id", ["tss_gym/ClimberTransfer-A-v0", "tss_gym/FullOrbit-C-v0"])
def test_failed_integration_matches(env_id):
    """A climber started fast near a tether end crosses it within a step: the integration fails
    in those rows only (climber_limit, last finite state kept), as in the single env."""
    N = 3
    kw = dict(episode_steps=20)
    single = gym.make(env_id, **kw).unwrapped
    x = single.model.initial_state().copy()
    i, j = single.task.climber_index
    L, lmin = single.params.tether_length, single.params.l_min
    x[i], x[j] = L - lmin - 1e3, 800.0  # 1 km inside the limit at 0.8 km/s: out within the step
    vec = make_vector(env_id, N, **kw)
    ref = SyncVectorEnv([lambda: gym.make(env_id, **kw) for _ in range(N)],
                        autoreset_mode=AutoresetMode.SAME_STEP)
    ov, _ = vec.reset(seed=2, options={"state": x})
    os_, _ = ref.reset(seed=2, options={"state": x})
    np.testing.assert_allclose(ov, os_, rtol=1e-6)
    a = np.zeros((N, 3))
    sv, ss = vec.step(a), ref.step(a)
    assert_same(sv, ss, env_id)
    assert all(ss[2]) and set(ss[4]["final_info"]["termination"]) == {"climber_limit"}
    for k in range(10):
        sv, ss = vec.step(a), ref.step(a)
        assert_same(sv, ss, f"{env_id} after the failure, step {k}")


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-C-v0", "tss_gym/ClimberTransit-A-v0",
                                    "tss_gym/ClimberTransfer-C-v0", "tss_gym/FullOrbit-A-v0"])
def test_compiled_equals_numpy(env_id):
    """The compiled kernel path and the pure-numpy path of the vector env agree to rounding
    (the compiled kernel uses fast-math: reassociation/FMA; 1e-9 relative over 25 steps of
    chaotic libration is rounding amplified, far below any physical difference)."""
    if not _jit.ENABLED:
        pytest.skip("numba not available (or TSS_GYM_NUMBA=0)")
    N, kw = 5, short_kwargs(env_id)
    fast = make_vector(env_id, N, compiled=True, **kw)
    slow = make_vector(env_id, N, compiled=False, **kw)
    of, _ = fast.reset(seed=3)
    os_, _ = slow.reset(seed=3)
    np.testing.assert_array_equal(of, os_)
    rng = np.random.default_rng(1)
    for k in range(25):
        a = rng.uniform(-1, 1, (N, fast.single_action_space.shape[0]))
        rf, rs = fast.step(a), slow.step(a)
        np.testing.assert_allclose(rf[1], rs[1], rtol=1e-9, err_msg=f"step {k}")
        np.testing.assert_array_equal(rf[2], rs[2])
        np.testing.assert_array_equal(rf[3], rs[3])
        np.testing.assert_allclose(rf[0], rs[0], rtol=1e-5, atol=1e-5)


def test_seeding_and_reset_mask():
    env_id = "tss_gym/ClimberTransfer-C-v0"
    vec = make_vector(env_id, 3, autoreset_mode=AutoresetMode.NEXT_STEP)
    o1, i1 = vec.reset(seed=[4, None, 9])
    singles = [gym.make(env_id) for _ in range(3)]
    np.testing.assert_allclose(o1[0], singles[0].reset(seed=4)[0], rtol=1e-6)
    np.testing.assert_allclose(o1[2], singles[2].reset(seed=9)[0], rtol=1e-6)
    assert vec.np_random_seed[0] == 4 and vec.np_random_seed[2] == 9
    # A partial reset redraws only the masked copies, each from its own generator.
    o2, i2 = vec.reset(options={"reset_mask": np.array([False, False, True])})
    np.testing.assert_array_equal(o2[:2], o1[:2])
    np.testing.assert_allclose(o2[2], singles[2].reset()[0], rtol=1e-6)
    assert list(i2["_state"]) == [False, False, True]


def test_bad_input():
    vec = make_vector("tss_gym/Libration-A-v0", 2)
    with pytest.raises(RuntimeError):
        vec.step(np.zeros((2, 2)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="actions has shape"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        vec.step(np.array([[0.0, math.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="num_envs"):
        make_vector("tss_gym/Libration-A-v0", 0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        make_vector("tss_gym/Libration-A-v0", 2, autoreset_mode="Disabled")
    with pytest.raises(ValueError, match="seeds"):
        vec.reset(seed=[1, 2, 3])


def test_info_kinematics_by_default_and_optional():
    """The single env's info keys by default (as SyncVectorEnv); ``info_kinematics=False``
    leaves out positions/velocities."""
    env_id = "tss_gym/FullOrbit-A-v0"
    vec = make_vector(env_id, 2)
    single = gym.make(env_id)
    _, iv = vec.reset(seed=1)
    _, is_ = single.reset(seed=1)
    assert {k for k in iv if not k.startswith("_")} == set(is_)
    assert "positions" not in make_vector(env_id, 2, info_kinematics=False).reset(seed=1)[1]
    a = np.array([[0.3, -0.2, 0.5], [0.0, 0.0, 0.0]])
    _, _, _, _, iv = vec.step(a)
    _, _, _, _, is_ = single.step(a[0])
    np.testing.assert_allclose(iv["positions"][0], is_["positions"], rtol=1e-12)
    np.testing.assert_allclose(iv["velocities"][0], is_["velocities"], rtol=1e-12)


# ---- stable-baselines3 ------------------------------------------------------------------------
def test_sb3_adapter_matches_dummy_vec_env():
    from stable_baselines3.common.env_util import make_vec_env

    env_id, N, seed = "tss_gym/Libration-A-v0", 3, 7
    kw = short_kwargs(env_id)
    native = make_sb3_vec_env(env_id, N, seed, kw)
    dummy = make_vec_env(lambda **k: gym.make(env_id, **k), n_envs=N, seed=seed, env_kwargs=kw)
    np.testing.assert_allclose(native.reset(), dummy.reset(), rtol=1e-6)
    rng = np.random.default_rng(0)
    saw_done = False
    for k in range(30):
        a = rng.uniform(-1, 1, (N, 2)).astype(np.float32)
        native.step_async(a)
        dummy.step_async(a)
        on, rn, dn, infn = native.step_wait()
        od, rd, dd, infd = dummy.step_wait()
        np.testing.assert_allclose(on, od, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(rn, rd, rtol=1e-6)
        np.testing.assert_array_equal(dn, dd)
        for i in np.flatnonzero(dd):
            saw_done = True
            np.testing.assert_allclose(infn[i]["terminal_observation"], infd[i]["terminal_observation"],
                                       rtol=1e-6, atol=1e-6)
            assert infn[i]["TimeLimit.truncated"] == infd[i]["TimeLimit.truncated"]
            assert infn[i]["termination"] == infd[i]["termination"]
    assert saw_done
    assert native.get_attr("dt") == [240.0] * N
    assert native.env_is_wrapped(gym.Wrapper) == [False] * N
    assert native.env_method("task") == [native.venv.task] * N
    with pytest.raises(AttributeError, match="share"):
        native.get_attr("_x")


def test_sb3_ppo_short_run():
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    torch.set_num_threads(1)
    venv = VecMonitor(make_sb3_vec_env("tss_gym/ClimberTransfer-A-v0", 4, 0, short_kwargs(
        "tss_gym/ClimberTransfer-A-v0")))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu",
                policy_kwargs=dict(net_arch=[16]))
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    assert len(model.ep_info_buffer) > 0  # episodes ended and were reset in the same step


def test_threaded_kernel_equals_serial(monkeypatch):
    """The opt-in threaded kernel (TSS_GYM_NUMBA_PARALLEL=1) does each row's arithmetic as the
    serial one: bitwise equal results."""
    if not _jit.ENABLED:
        pytest.skip("numba not available")
    vec = make_vector("tss_gym/ClimberTransit-C-v0", 300)
    vec.reset(seed=0)
    x, t = vec._x.copy(), np.linspace(0.0, 9000.0, 300)
    Q = np.random.default_rng(0).uniform(-1e5, 1e5, (300, 2))
    from tss_gym.dynamics import rk4_step
    monkeypatch.setattr(_jit, "PARALLEL_MIN_ROWS", None)
    serial = rk4_step(vec.model, t, x, Q, 240.0, 2)
    monkeypatch.setattr(_jit, "PARALLEL_MIN_ROWS", 1)
    threaded = rk4_step(vec.model, t, x, Q, 240.0, 2)
    np.testing.assert_array_equal(serial, threaded)
    # per-row start times: row i equals a single call at t[i] (to rounding: the one-state call
    # samples the climber profile through its scalar path, and fast-math may reassociate)
    for i in (0, 150, 299):
        np.testing.assert_allclose(serial[i], rk4_step(vec.model, t[i], x[i], Q[i], 240.0, 2),
                                   rtol=1e-12, atol=1e-12 * np.max(np.abs(serial[i])))
