"""The per-step extras are computed only when something reads them: the tether tensions when the
info asks for them (``info_tension=True``) or the slack rule needs them (``slack_terminates``);
when asked for they are the same numbers as before, and leaving them out changes nothing else."""
import gymnasium as gym
import numpy as np
import pytest

from tss_gym.envs import tension as tension_module
from tss_gym.envs.tension import tether_tensions
from tss_gym.envs.vector import make_vector

from .test_tension import _slack_start

IDS = ["tss_gym/Libration-C-v0", "tss_gym/ClimberTransfer-A-v0", "tss_gym/FullOrbit-A-v0"]


def _no_tensions(monkeypatch):
    """Make any tension computation fail loudly."""
    def refuse(*args, **kwargs):
        raise AssertionError("a tension was computed that nothing reads")
    monkeypatch.setattr(tension_module.TensionStep, "one", refuse)
    monkeypatch.setattr(tension_module.TensionStep, "__call__", refuse)


@pytest.mark.parametrize("env_id", IDS)
def test_single_env_computes_no_tension_by_default(env_id, monkeypatch):
    _no_tensions(monkeypatch)
    env = gym.make(env_id)
    _, info = env.reset(seed=0)
    assert "tension" not in info and "slack_steps" not in info
    for _ in range(5):
        info = env.step(env.action_space.sample())[4]
        assert "tension" not in info and "slack_steps" not in info


@pytest.mark.parametrize("kinematics", [True, False])
def test_vector_env_computes_no_tension_by_default(kinematics, monkeypatch):
    _no_tensions(monkeypatch)
    vec = make_vector("tss_gym/Libration-A-v0", 3, info_kinematics=kinematics)
    _, info = vec.reset(seed=0)
    assert "tension" not in info
    info = vec.step(np.zeros((3, 2)))[4]
    assert "tension" not in info and "slack_steps" not in info
    assert ("positions" in info) == kinematics


@pytest.mark.parametrize("env_id", IDS)
def test_asked_for_tensions_equal_the_reference(env_id):
    """info_tension=True: the tensions of the state after each step, as the complex-step
    reference computes them from that state, its time and its forces."""
    env = gym.make(env_id, info_tension=True)
    u = env.unwrapped
    _, info = env.reset(seed=2)
    assert info["slack_steps"] == 0
    rng = np.random.default_rng(0)
    for _ in range(6):
        info = env.step(rng.uniform(-1, 1, env.action_space.shape))[4]
        want = tether_tensions(u.model, info["time"], info["state"], info["forces"])
        np.testing.assert_allclose(info["tension"], want, rtol=1e-9)


@pytest.mark.parametrize("env_id", IDS)
def test_vector_tensions_on_request_equal_the_single_envs(env_id):
    vec = make_vector(env_id, 2, info_kinematics=False, info_tension=True)
    singles = [gym.make(env_id, info_tension=True) for _ in range(2)]
    _, iv = vec.reset(seed=4)
    for i, env in enumerate(singles):
        np.testing.assert_allclose(iv["tension"][i], env.reset(seed=4 + i)[1]["tension"],
                                   rtol=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(4):
        a = rng.uniform(-1, 1, (2,) + singles[0].action_space.shape)
        iv = vec.step(a)[4]
        assert "positions" not in iv
        for i, env in enumerate(singles):
            si = env.step(a[i])[4]
            np.testing.assert_allclose(iv["tension"][i], si["tension"], rtol=1e-12)
            assert iv["slack_steps"][i] == si["slack_steps"]


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-A-v0", "tss_gym/FullOrbit-C-v0"])
def test_trajectories_do_not_depend_on_the_tensions_asked_for(env_id):
    runs = []
    for ask in (False, True):
        env = gym.make(env_id, info_tension=ask)
        obs, _ = env.reset(seed=7)
        rows = [obs]
        rng = np.random.default_rng(5)
        for _ in range(20):
            obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            rows.append(np.append(obs, [r, term, trunc]))
            if term or trunc:
                obs, _ = env.reset()
        runs.append(np.concatenate([np.ravel(x) for x in rows]))
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("env_id", ["tss_gym/Libration-C-v0", "tss_gym/FullOrbit-A-v0"])
def test_slack_termination_without_the_tension_info(env_id):
    """slack_terminates=True computes the tensions its rule needs, also with the costly info
    left out (the trainer's configuration of the vector env), and the info then carries them."""
    kw = dict(angle_bound=None, init_angle=0.0, slack_terminates=True, episode_steps=50)
    single = gym.make(env_id, **kw)
    vec = make_vector(env_id, 2, info_kinematics=False, **kw)
    vec.reset(seed=0)
    start = _slack_start(single)
    vec.reset(seed=0, options={"state": start, "reset_mask": np.array([False, True])})
    _, rv, tv, _, iv = vec.step(np.zeros((2,) + single.action_space.shape))
    assert list(tv) == [False, True]
    assert iv["final_info"]["termination"][1] == "tether_slack"
    assert (iv["final_info"]["tension"][1] < 0).any()
    single.reset(seed=0, options={"state": start})
    _, rs, ts, _, info = single.step(np.zeros(single.action_space.shape))
    assert ts and info["termination"] == "tether_slack" and info["slack_steps"] == 1
    assert rv[1] == pytest.approx(rs, rel=1e-12)


def test_bad_info_tension_raises():
    for bad in ("yes", 1, None):
        with pytest.raises(ValueError, match="info_tension = .* must be True or False"):
            gym.make("tss_gym/Libration-A-v0", info_tension=bad)
        with pytest.raises(ValueError, match="info_tension = .* must be True or False"):
            make_vector("tss_gym/Libration-A-v0", 2, info_tension=bad)
