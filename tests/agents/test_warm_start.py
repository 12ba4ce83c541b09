"""The jump start from SDRE rollouts: returns to go by hand, masked tails, and a clone that acts
much closer to SDRE than the fresh agent did, with a critic fitted to SDRE's returns."""
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
import torch  # noqa: E402
from stable_baselines3 import PPO, SAC  # noqa: E402

import tss_gym  # noqa: F401,E402
from agents import SDREPolicy  # noqa: E402
from agents.rl.warm_start import clone, collect, returns_to_go  # noqa: E402
from agents.rl.sb3_vec import make_sb3_vec_env  # noqa: E402

torch.set_num_threads(1)
ENV = "tss_gym/Libration-A-v0"


def test_returns_to_go_by_hand():
    r = np.array([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]])
    d = np.array([[False, False], [True, False], [False, True]])
    ret, valid = returns_to_go(r, d, 0.5)
    np.testing.assert_allclose(ret[:, 0], [1.5, 1.0, 1.0])
    np.testing.assert_array_equal(valid[:, 0], [True, True, False])  # the last episode runs on
    np.testing.assert_allclose(ret[:, 1], [2 + 1 + 0.5, 2 + 1, 2])
    np.testing.assert_array_equal(valid[:, 1], [True, True, True])
    with pytest.raises(ValueError, match="gamma"):
        returns_to_go(r, d, 1.5)


def test_collect_refuses_a_bad_length():
    with pytest.raises(ValueError, match="n_steps"):
        collect(None, None, 0)


@pytest.mark.parametrize("algo", [PPO, SAC])
def test_the_clone_acts_like_sdre(algo):
    """Short episodes (50 steps) so the 120 collected steps hold whole episodes and a cut tail;
    the imitation error on other starts falls to a quarter of the fresh agent's at most."""
    short = {"episode_steps": 50}
    venv = make_sb3_vec_env(ENV, 16, seed=0, env_kwargs=short)
    teacher = SDREPolicy(venv, alpha=0.0)
    data = collect(venv, teacher, 120)
    kw = dict(n_steps=16, batch_size=32) if algo is PPO else dict(buffer_size=5000)
    model = algo("MlpPolicy", venv, seed=0, device="cpu", gamma=0.9, **kw)
    probe = collect(make_sb3_vec_env(ENV, 8, seed=123, env_kwargs=short), teacher, 50)
    obs = probe.obs.reshape(-1, probe.obs.shape[-1])
    target = probe.actions.reshape(-1, probe.actions.shape[-1])
    before = np.abs(model.predict(obs, deterministic=True)[0] - target).mean()
    report = clone(model, data, gamma=0.9, epochs=60, batch_size=128)
    after = np.abs(model.predict(obs, deterministic=True)[0] - target).mean()
    assert after < 0.25 * before, (before, after)
    assert report.critic_loss[1] < 0.5 * report.critic_loss[0]
    assert 0 < report.masked_steps <= 16 * 20  # the tails past the last whole episode
    if algo is SAC:
        assert model.replay_buffer.size() == 120
