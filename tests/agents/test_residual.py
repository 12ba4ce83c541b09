"""Residual agents on SDRE: step 0 is SDRE exactly, the critic warms up with the actor frozen,
the residual is bounded, and the acting policy reproduces the trainer's view."""
import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
import torch  # noqa: E402
from stable_baselines3 import PPO, SAC  # noqa: E402

import tss_gym  # noqa: F401,E402
from agents import SDREPolicy  # noqa: E402
from agents.rl.residual import (ResidualPolicy, ResidualSpec, actor_parameters, combine,  # noqa: E402
                                make_critic_warmup, make_residual_vec_env, zero_residual_head)
from agents.rl.sb3_vec import make_sb3_vec_env  # noqa: E402

ENV = "tss_gym/Libration-A-v0"
torch.set_num_threads(1)


def test_combine_bounds_the_residual_and_the_action():
    base = np.array([0.9, -0.2, 0.0])
    out = combine(base, [5.0, -5.0, 0.5], 0.3)
    np.testing.assert_allclose(out, [1.0, -0.5, 0.15], rtol=1e-6)
    assert out.dtype == np.float32


@pytest.mark.parametrize("bad, name", [(dict(base="pd"), "base"), (dict(alpha=-1.0), "alpha"),
                                       (dict(scale=0.0), "scale"), (dict(scale="0.3"), "scale")])
def test_spec_is_validated_by_name(bad, name):
    with pytest.raises(ValueError, match=name):
        ResidualSpec(**bad)
    with pytest.raises(ValueError, match="unknown keys"):
        ResidualSpec.from_dict({"bogus": 1})


def _model(algo, venv, **kw):
    if algo is PPO:
        return PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0,
                   device="cpu", **kw)
    return SAC("MlpPolicy", venv, learning_starts=8, batch_size=16, buffer_size=1000,
               seed=0, device="cpu", **kw)


@pytest.mark.parametrize("algo", [PPO, SAC])
def test_a_fresh_residual_agent_acts_as_sdre(algo):
    venv = make_residual_vec_env(make_sb3_vec_env(ENV, 4, seed=0), ResidualSpec(alpha=0.0))
    model = _model(algo, venv)
    zero_residual_head(model)
    obs = venv.reset()
    r, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(r, np.zeros_like(r))
    env = gym.make(ENV)
    policy = ResidualPolicy(model, ResidualSpec(alpha=0.0), env)
    sdre = SDREPolicy(env, alpha=0.0)
    costs = []
    for p in (policy, sdre):
        o, _ = env.reset(seed=1_000_000_003)
        cost, done = 0.0, False
        while not done:
            a, _ = p.predict(o)
            o, reward, term, trunc, _ = env.step(a)
            cost, done = cost - reward, term or trunc
        costs.append(cost)
    assert costs[0] == costs[1]


def _snapshot(params):
    return [p.detach().clone() for p in params]


def _changed(before, params):
    return any(not torch.equal(b, p.detach()) for b, p in zip(before, params))


@pytest.mark.parametrize("algo", [PPO, SAC])
@pytest.mark.parametrize("warmup, actor_moves", [(10_000, False), (0, True)])
def test_the_actor_waits_for_the_critic(algo, warmup, actor_moves):
    venv = make_residual_vec_env(make_sb3_vec_env(ENV, 4, seed=0), ResidualSpec())
    model = _model(algo, venv)
    zero_residual_head(model)
    actor = actor_parameters(model)
    actor_ids = {id(p) for p in actor}
    critic = [p for p in model.policy.parameters() if id(p) not in actor_ids]
    a0, c0 = _snapshot(actor), _snapshot(critic)
    callback = make_critic_warmup(warmup)
    model.learn(64, callback=callback)
    assert _changed(c0, critic)
    assert _changed(a0, actor) == actor_moves
    assert callback.frozen == (not actor_moves)


def test_warmup_steps_are_validated():
    with pytest.raises(ValueError, match="warmup_steps"):
        make_critic_warmup(-1)
    with pytest.raises(ValueError, match="warmup_steps"):
        make_critic_warmup(1.5)


def test_the_trainer_view_applies_the_bounded_residual():
    """One step of the wrapper equals the env stepped with clip(SDRE + scale * r)."""
    spec = ResidualSpec(scale=0.25)
    a = make_residual_vec_env(make_sb3_vec_env(ENV, 3, seed=5), spec)
    b = make_sb3_vec_env(ENV, 3, seed=5)
    oa, ob = a.reset(), b.reset()
    np.testing.assert_array_equal(oa, ob)
    r = np.array([[1.0, -1.0], [0.5, 0.0], [3.0, -3.0]], dtype=np.float32)
    base, _ = SDREPolicy(b, alpha=0.0).predict(ob)
    oa, ra, _, _ = a.step(r)
    ob, rb, _, _ = b.step(combine(base, r, 0.25))
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, rb)
