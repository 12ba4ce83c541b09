"""The compiled step (``tss_gym/envs/rules.py``, ``CompiledStep``) against the numpy route
(``TSSEnv._step_numpy``, the vector env's ``_advance_numpy``): same observations, rewards, ends and info on every registered ID,
through episode ends, failed integrations and bad actions."""
import gymnasium as gym
import numpy as np
import pytest

from tss_gym import _jit

pytestmark = pytest.mark.skipif(not _jit.ENABLED, reason="the compiled step needs numba")

RTOL = 1e-12  # rounding: the two routes sum the same terms in different orders


def _pair(env_id, **kw):
    fused, ref = gym.make(env_id, **kw), gym.make(env_id, **kw)
    ref.unwrapped.fused_step = False
    return fused, ref


def _assert_same_step(s1, s2, where):
    obs1, r1, te1, tr1, info1 = s1
    obs2, r2, te2, tr2, info2 = s2
    assert obs1.dtype == obs2.dtype == np.float32, where
    np.testing.assert_allclose(obs1, obs2, rtol=1e-6, atol=1e-6, err_msg=where)  # float32
    assert type(r1) is float and r1 == pytest.approx(r2, rel=RTOL, abs=1e-12), where
    assert (te1, tr1) == (te2, tr2), where
    assert set(info1) == set(info2), where
    for key, v2 in info2.items():
        v1 = info1[key]
        if isinstance(v2, np.ndarray):
            np.testing.assert_allclose(v1, v2, rtol=RTOL, atol=0, err_msg=f"{where}: {key}")
        elif isinstance(v2, float):
            assert v1 == pytest.approx(v2, rel=RTOL, abs=1e-12), f"{where}: {key}"
        else:
            assert v1 == v2, f"{where}: {key}"


def test_fused_route_is_taken(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.unwrapped._compiled  # every registered task is covered


def test_random_episodes_match(env_id):
    """Random actions, some beyond [-1, 1] (clipped), over enough steps that episodes end (a
    tight angle bound on the circular tasks) and restart."""
    kw = {"episode_steps": 100}
    if "FullOrbit" not in env_id:
        kw.update(angle_bound=0.03, init_angle=0.029)
    fused, ref = _pair(env_id, **kw)
    rng = np.random.default_rng(1)
    o1, _ = fused.reset(seed=5)
    o2, _ = ref.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    ends = set()
    for k in range(300):
        a = rng.uniform(-1.5, 1.5, fused.action_space.shape).astype(np.float32)
        s1, s2 = fused.step(a), ref.step(a)
        _assert_same_step(s1, s2, f"{env_id} step {k}")
        if s1[2] or s1[3]:
            ends.add(s1[4]["termination"] or "truncated")
            fused.reset(seed=k)
            ref.reset(seed=k)
    assert ("truncated" if "FullOrbit" in env_id else "angle_bound") in ends


@pytest.mark.parametrize("env_id", ["tss_gym/ClimberTransfer-A-v0", "tss_gym/ClimberTransfer-C-v0",
                                    "tss_gym/FullOrbit-A-v0", "tss_gym/FullOrbit-C-v0"])
@pytest.mark.parametrize("speed, reason", [(20.0, "climber_limit"), (800.0, "climber_limit")])
def test_climber_limit_and_failed_step_match(env_id, speed, reason):
    """Near the tether end: at 20 m/s the step ends inside the margin (climber_limit on a finite
    state); at 800 m/s the step carries the climber past the end (a failed integration classed
    as climber_limit, the last finite state kept)."""
    fused, ref = _pair(env_id, angle_bound=None)
    u = fused.unwrapped
    x = u.model.initial_state().copy()
    i, j = u.task.climber_index
    x[i], x[j] = u.params.tether_length - u.params.l_min - 1e3, speed
    fused.reset(seed=0, options={"state": x})
    ref.reset(seed=0, options={"state": x})
    a = np.zeros(fused.action_space.shape)
    s1, s2 = fused.step(a), ref.step(a)
    _assert_same_step(s1, s2, env_id)
    assert s1[2] and s1[4]["termination"] == reason
    if speed > 100:  # failed: the state and time are those before the step
        np.testing.assert_array_equal(s1[4]["state"], x)
        assert s1[4]["time"] == 0.0


def test_integration_failure_matches():
    """Absurd rates overflow the step (non-finite state): integration_failure, the last finite
    state kept, in both routes."""
    env_id = "tss_gym/Libration-A-v0"
    fused, ref = _pair(env_id, angle_bound=None)
    x = np.array([0.1, -0.1, 1e100, 1e100])
    fused.reset(seed=0, options={"state": x})
    ref.reset(seed=0, options={"state": x})
    a = np.ones(2)
    s1, s2 = fused.step(a), ref.step(a)
    assert s2[4]["termination"] == "integration_failure"
    _assert_same_step(s1, s2, env_id)
    np.testing.assert_array_equal(s1[4]["state"], x)


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf]])
def test_non_finite_action_raises_and_leaves_the_env_unchanged(bad):
    env = gym.make("tss_gym/Libration-C-v0")
    env.reset(seed=0)
    u = env.unwrapped
    x, steps = u._x.copy(), u._steps
    with pytest.raises(ValueError, match="action .* must be finite"):
        env.step(np.array(bad))
    np.testing.assert_array_equal(u._x, x)
    assert u._steps == steps
    env.step(np.zeros(2))  # still usable
    assert u._steps == steps + 1


def test_wrong_action_shape_raises():
    env = gym.make("tss_gym/ClimberTransfer-A-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action has shape \(2,\); expected \(3,\)"):
        env.step(np.zeros(2))


def test_list_and_float32_actions():
    fused, ref = _pair("tss_gym/ClimberTransit-A-v0")
    fused.reset(seed=2)
    ref.reset(seed=2)
    _assert_same_step(fused.step([0.3, -0.2]), ref.step(np.array([0.3, -0.2])), "list")
    _assert_same_step(fused.step(np.array([0.3, -0.2], np.float32)),
                      ref.step(np.array([0.3, -0.2], np.float32)), "float32")


def test_info_arrays_are_fresh_each_step():
    """The info of a step is not overwritten by the next (each step writes new arrays)."""
    env = gym.make("tss_gym/Libration-A-v0")
    env.reset(seed=0)
    info = env.step(np.ones(2))[4]
    kept = {k: v.copy() for k, v in info.items() if isinstance(v, np.ndarray)}
    info["state"][0] = 123.0  # the caller may write into it
    env.step(-np.ones(2))
    for k, v in kept.items():
        if k != "state":
            np.testing.assert_array_equal(info[k], v)
    assert env.unwrapped._x[0] != 123.0


def _vector_pair(env_id, n, **kw):
    from tss_gym.envs.vector import make_vector
    fused, ref = make_vector(env_id, n, **kw), make_vector(env_id, n, **kw)
    ref._compiled_step = False  # the batched numpy rules around the same compiled RK4
    return fused, ref


def _assert_same_vector_step(s1, s2, where):
    for k, (v1, v2) in enumerate(zip(s1[:4], s2[:4])):
        np.testing.assert_allclose(v1, v2, rtol=1e-6 if k == 0 else RTOL, atol=1e-9,
                                   err_msg=f"{where}: item {k}")
    i1, i2 = s1[4], s2[4]
    assert set(i1) == set(i2), where
    for key in ("state", "time", "forces", "cost_state", "cost_action", "penalty", "step",
                "positions", "velocities", "target"):
        if key in i2:
            np.testing.assert_allclose(i1[key], i2[key], rtol=RTOL, atol=0, err_msg=f"{where}: {key}")
    assert list(i1["termination"]) == list(i2["termination"]), where
    if "final_info" in i2:
        assert list(i1["final_info"]["termination"]) == list(i2["final_info"]["termination"])
        np.testing.assert_allclose(i1["final_info"]["state"], i2["final_info"]["state"], rtol=RTOL)


@pytest.mark.parametrize("threaded", [False, True])
def test_vector_fused_step_matches_the_reference(env_id, threaded, monkeypatch):
    """The vector env's compiled step (serial, and the threaded chunks) against its numpy
    rules, with autoreset and kinematics, copies at different times (prescribed climber)."""
    monkeypatch.setattr(_jit, "PARALLEL_MIN_ROWS", 4 if threaded else None)
    kw = dict(episode_steps=25, info_kinematics=True)
    if "FullOrbit" not in env_id:
        kw.update(angle_bound=0.03, init_angle=0.029)
    fused, ref = _vector_pair(env_id, 9, **kw)
    o1, _ = fused.reset(seed=3)
    o2, _ = ref.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    done = 0
    for k in range(40):
        a = rng.uniform(-1.2, 1.2, fused.action_space.shape)
        s1, s2 = fused.step(a), ref.step(a)
        _assert_same_vector_step(s1, s2, f"{env_id} step {k}")
        done += int(np.sum(s1[2] | s1[3]))
    assert done > 0
    assert fused._compiled_step and ref._compiled_step is False


def test_vector_failed_rows_match():
    """Rows whose climber crosses the tether end within the step fail (the last finite state
    kept, climber_limit); the other rows step on."""
    env_id = "tss_gym/ClimberTransfer-C-v0"
    fused, ref = _vector_pair(env_id, 4, angle_bound=None, info_kinematics=True)
    x = fused.model.initial_state().copy()
    i, j = fused.task.climber_index
    x[i], x[j] = fused.params.tether_length - fused.params.l_min - 1e3, 800.0
    mask = np.array([True, False, True, False])
    for v in (fused, ref):
        v.reset(seed=0)
        v.reset(seed=0, options={"state": x, "reset_mask": mask})
    a = np.zeros((4, 3))
    s1, s2 = fused.step(a), ref.step(a)
    _assert_same_vector_step(s1, s2, env_id)
    assert list(s1[2]) == [True, False, True, False]
    assert list(s1[4]["final_info"]["termination"])[::2] == ["climber_limit"] * 2


def test_vector_non_finite_action_raises():
    from tss_gym.envs.vector import make_vector
    vec = make_vector("tss_gym/Libration-A-v0", 3)
    vec.reset(seed=0)
    x = vec._x.copy()
    a = np.zeros((3, 2))
    a[1, 0] = np.nan
    with pytest.raises(ValueError, match="actions must be finite"):
        vec.step(a)
    np.testing.assert_array_equal(vec._x, x)


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-A-v0", "tss_gym/ClimberTransit-C-v0"])
def test_direct_overload_call_gives_the_dispatchers_steps(env_id, monkeypatch):
    """The single env calls the kernel's compiled overload directly once it knows it; the steps
    are the dispatcher's, bit for bit, and a state of another layout or dtype takes the
    dispatcher."""
    from tss_gym.envs import rules

    def rollout(env):
        env.reset(seed=5)
        return [env.step(np.array([0.4 * np.sin(k), -0.3], dtype=np.float32)) for k in range(60)]

    direct = gym.make(env_id)
    steps = rollout(direct)
    step = direct.unwrapped._compiled
    assert step._entry is not None
    calls = []
    entry = step._entry
    step._entry = lambda *a: calls.append(1) or entry(*a)
    steps_again = rollout(direct)
    assert len(calls) == 60
    monkeypatch.setattr(rules._jit, "overload_entry", lambda kernel, args: None)
    dispatched = gym.make(env_id)
    steps_dispatched = rollout(dispatched)
    assert dispatched.unwrapped._compiled._entry is None
    for a, b, c in zip(steps, steps_again, steps_dispatched):
        assert np.array_equal(a[0], c[0]) and np.array_equal(b[0], c[0])
        assert a[1] == b[1] == c[1] and a[2:4] == c[2:4]
    calls.clear()
    seen = []  # the dispatcher's calls (a stub: no new overload compiled)
    monkeypatch.setattr(step, "_kernel", lambda *a: seen.append(a) or (0, False) + (0.0,) * 4)
    x = direct.unwrapped._x
    for x0 in (np.repeat(x, 2)[::2], x.astype(np.float32)):  # not contiguous; not float64
        step(x0, 0.0, 0.0, 1, None, np.zeros(2))
    step(x.copy(), 0.0, 0.0, 1, None, np.zeros(4)[::2])  # an action that is not contiguous
    assert not calls and len(seen) == 3
