"""A step whose RK4 stage carries the climber past a tether end, on both sides of the task's
``climber_stage_check`` (``EpisodeRules``).

With it (``FullOrbit-<F>-v2``, ``ClimberTransfer-<F>-v1``) the step ends alike on every route:
the compiled step (``rules.CompiledStep``), the numpy rules around the compiled RK4
(``fused_step = False``) and the pure-numpy route (``TSS_GYM_NUMBA=0``: ``_jit.ENABLED`` off).
The step has failed (no configuration lies past a tether end): the env keeps the step's start
state and time and terminates with ``'climber_limit'`` (``tss_gym/envs/rules.py``, rules 1-2).

Without it (the IDs they succeed, kept for reproduction) the compiled RK4 integrates through the
stage: the compiled step and the numpy rules return the end state so reached, a step later in
time, while the pure-numpy route keeps the start (its derivative refuses the stage). Step count
and rewards are the same on both sides (an ended step charges the bound's cost rate)."""
import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from tss_gym import _jit

needs_numba = pytest.mark.skipif(not _jit.ENABLED, reason="the compiled routes need numba")

#: the routes to the same episode; "pure numpy" also turns the compiled RK4 off
ROUTES = ("compiled", "numpy rules", "pure numpy")
#: rounding: the numpy rules sum the compiled step's terms in other orders (as in
#: test_fused_step); the pure-numpy equations against numba's, grown over the episode
RTOL = {"numpy rules": 1e-12, "pure numpy": 1e-9}
#: (ID with the check, the ID it succeeds, reset seed, the constant action's torques): FullOrbit
#: under +1 torques from the pins' seed; ClimberTransfer with zero action from a test seed of the
#: benchmark (agents.evaluation.seeds.TEST + 5). Each case's last step has such a stage
#: (checked below by the numpy derivative).
CASES = {"FullOrbit": ("tss_gym/FullOrbit-A-v2", "tss_gym/FullOrbit-A-v1", 123, 1.0),
         "ClimberTransfer": ("tss_gym/ClimberTransfer-A-v1", "tss_gym/ClimberTransfer-A-v0",
                             1_100_000_005, 0.0)}


def _action(env, torque: float) -> np.ndarray:
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    action[:2] = torque  # the two torques; the climber force stays 0
    return action


def _episode(env_id, seed, torque, route, monkeypatch):
    """Every step's (obs, reward, terminated, truncated, info) of the constant action."""
    env = gym.make(env_id)
    env.unwrapped.fused_step = route == "compiled"
    with monkeypatch.context() as m:
        if route == "pure numpy":
            m.setattr(_jit, "ENABLED", False)
        env.reset(seed=seed)
        action = _action(env, torque)
        steps, done = [], False
        while not done:
            steps.append(env.step(action))
            done = steps[-1][2] or steps[-1][3]
    assert (env.unwrapped._compiled is not False) == (route == "compiled")
    return env.unwrapped, steps


def _stage_passes_the_tether_end(env, t0, x0, action) -> bool:
    """Whether an RK4 stage of the step from (t0, x0) puts the climber outside (0, L)."""
    model, task = env.model, env.task
    Q = task.forces(np.asarray(action, dtype=float))
    h = env.dt / task.substeps
    L = model.params.tether_length
    x, t = np.array(x0, dtype=float), t0
    for _ in range(task.substeps):
        k1 = model.derivative(t, x, Q)
        stages = [x + h / 2 * k1]
        try:
            k2 = model.derivative(t + h / 2, stages[-1], Q)
            stages.append(x + h / 2 * k2)
            k3 = model.derivative(t + h / 2, stages[-1], Q)
            stages.append(x + h * k3)
            k4 = model.derivative(t + h, stages[-1], Q)
        except ValueError:  # the numpy derivative refuses the stage
            pass
        if any(not 0.0 < s[4] < L for s in stages):
            return True
        x, t = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h
    return False


def _assert_same(s1, s2, where, rtol):
    (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) = s1, s2
    np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-6, err_msg=where)  # float32
    assert r1 == pytest.approx(r2, rel=rtol), where
    assert (te1, tr1) == (te2, tr2), where
    assert set(i1) == set(i2), where
    for key, v2 in i2.items():
        v1 = i1[key]
        if isinstance(v2, (np.ndarray, float)):
            scale = float(np.max(np.abs(v2))) if np.size(v2) else 0.0  # of the quantity
            np.testing.assert_allclose(v1, v2, rtol=rtol, atol=rtol * scale,
                                       err_msg=f"{where}: {key}")
        else:
            assert v1 == v2, f"{where}: {key}"


def _last_step_is_the_case(env, steps, torque):
    """The last step started inside the climber's range and an RK4 stage of it left the tether."""
    before = steps[-2][4]
    p = env.model.params
    assert p.l_min <= before["state"][4] <= p.tether_length - p.l_min
    assert _stage_passes_the_tether_end(env, before["time"], before["state"], _action(env, torque))
    return before


def _kept_the_start(steps) -> bool:
    """Whether the last step returned its start state, time and observation."""
    *_, (obs, _, _, _, info) = steps
    before = steps[-2]
    return (np.array_equal(info["state"], before[4]["state"])
            and info["time"] == before[4]["time"] and np.array_equal(obs, before[0]))


def test_the_checked_ids_are_their_predecessors_with_the_check():
    """Registration: each new ID is the ID it succeeds plus ``climber_stage_check=True`` (and so
    is its robust variant); the predecessors' registrations are untouched."""
    successions = [(f"{t}-{f}-v{n}", f"{t}-{f}-v{n - 1}") for t, n in (("ClimberTransfer", 1),
                                                                      ("FullOrbit", 2))
                   for f in "AC"]
    for new, old in successions:
        for prefix in ("tss_gym/", "tss_gym/Robust"):
            kw_new, kw_old = gym.spec(prefix + new).kwargs, gym.spec(prefix + old).kwargs
            assert kw_new == {**kw_old, "climber_stage_check": True}, prefix + new
            assert "climber_stage_check" not in kw_old, prefix + old
            assert gym.make(prefix + new).unwrapped.rules.climber_stage_check
            assert not gym.make(prefix + old).unwrapped.rules.climber_stage_check
    checked = {i for i in (*tss_gym.ENV_IDS, *tss_gym.ROBUST_IDS)
               if gym.spec(i).kwargs.get("climber_stage_check")}
    assert checked == {p + new for new, _ in successions for p in ("tss_gym/", "tss_gym/Robust")}


def test_the_check_needs_a_climber_that_is_a_state():
    from tss_gym.envs.task import EpisodeRules

    with pytest.raises(ValueError, match="unknown keyword.*'climber_stage_check'"):
        gym.make("tss_gym/Libration-A-v0", climber_stage_check=True)
    task = gym.make("tss_gym/Libration-A-v0").unwrapped.task
    with pytest.raises(ValueError, match="climber_stage_check = True needs a task whose climber"):
        EpisodeRules.for_task(task, 10, None, climber_stage_check=True)
    with pytest.raises(ValueError, match="climber_stage_check = 1 must be True or False"):
        gym.make("tss_gym/ClimberTransfer-A-v0", climber_stage_check=1)


def _on_every_route(env_id, seed, torque, monkeypatch):
    """The episode on every route of :data:`ROUTES`: ``(runs, env, steps)``, the last two the
    compiled route's."""
    runs = {route: _episode(env_id, seed, torque, route, monkeypatch) for route in ROUTES}
    env, ref = runs["compiled"]
    return runs, env, ref


@needs_numba
@pytest.mark.parametrize("case", sorted(CASES))
def test_with_the_check_the_routes_end_a_step_past_the_tether_end_alike(case, monkeypatch):
    env_id, _, seed, torque = CASES[case]
    runs, env, ref = _on_every_route(env_id, seed, torque, monkeypatch)
    assert env.rules.climber_stage_check
    for route in ROUTES[1:]:
        steps = runs[route][1]
        assert len(steps) == len(ref), route
        for k, (s1, s2) in enumerate(zip(ref, steps)):
            _assert_same(s1, s2, f"{route}, step {k + 1}", RTOL[route])
    *_, (obs, reward, terminated, truncated, info) = ref
    assert terminated and not truncated and info["termination"] == "climber_limit"
    _last_step_is_the_case(env, ref, torque)
    # failed: the start state and time kept, the observation that state's
    assert all(_kept_the_start(steps) for _, steps in runs.values())


@needs_numba
@pytest.mark.parametrize("case", sorted(CASES))
def test_without_the_check_the_compiled_rk4_integrates_through(case, monkeypatch):
    new_id, old_id, seed, torque = CASES[case]
    runs, env, ref = _on_every_route(old_id, seed, torque, monkeypatch)
    assert not env.rules.climber_stage_check
    before = _last_step_is_the_case(env, ref, torque)
    for route in ("compiled", "numpy rules"):  # the compiled RK4 under both
        steps = runs[route][1]
        *_, (obs, _, terminated, _, info) = steps
        assert terminated and not _kept_the_start(steps), route
        assert info["time"] == before["time"] + env.dt, route
        assert not np.array_equal(info["state"], before["state"]), route
    # the numpy RK4 refuses the stage and keeps the start, as the checked IDs do
    assert _kept_the_start(runs["pure numpy"][1])
    assert runs["pure numpy"][1][-1][4]["termination"] == "climber_limit"
    # the same episode as the new ID's until that last step: the same steps, rewards and (but
    # the last) observations on the compiled route
    _, new = _episode(new_id, seed, torque, "compiled", monkeypatch)
    assert len(new) == len(ref)
    assert [s[1] for s in new] == [s[1] for s in ref]
    for (o1, *_), (o2, *_) in zip(new[:-1], ref[:-1]):
        np.testing.assert_array_equal(o1, o2)
