"""Reward shaping from SDRE-alpha's value (agents/rl/shaping.py): the potential is minus the
LQR's cost-to-go (checked against the cost the linear closed loop accrues), the shaped VecEnv
adds exactly gamma Phi(s') - Phi(s) (per episode the terms telescope, through autoresets, time
limits and terminations), and a shaped run trains, records its spec and loads as a plain agent."""
from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg as sl

pytest.importorskip("stable_baselines3")
import gymnasium as gym  # noqa: E402
import torch  # noqa: E402

import tss_gym  # noqa: F401,E402
from agents import SDREPolicy  # noqa: E402
from agents.evaluation.loading import load_agent  # noqa: E402
from agents.rl.config import TrainConfig  # noqa: E402
from agents.rl.guided import shaping_spec  # noqa: E402
from agents.rl.hyperparams import get_hyperparams  # noqa: E402
from agents.rl.shaping import SDREPotential, ShapingSpec, make_shaped_vec_env  # noqa: E402
from agents.rl.training import train  # noqa: E402
from agents.rl.vec import make_vec  # noqa: E402

torch.set_num_threads(1)
ENV = "tss_gym/Libration-A-v0"
SUPPRESSION = "tss_gym/Suppression-A-v1"


def _phi_from_state(env, spec, t, x):
    """Phi from the true state (info['state']), not the observation: -scale w(t) e'Pe with P
    solved here by scipy on the controller's linearization at the reference."""
    c = SDREPolicy(env, alpha=spec.alpha).controller
    tt = np.zeros(1)
    fac = c.factorize(tt, env.unwrapped.task.reference(0.0)[None])
    P = sl.solve_continuous_are(fac.A[0] + c.alpha_s * np.eye(c.m), fac.B[0], c.Q, c.R)
    ref = env.unwrapped.task.reference(float(t))
    e = (np.asarray(x)[c.S] - ref[c.S]) / c.scale_S
    return -spec.scale * float(env.unwrapped.task.cost_weight(t)) * float(e @ P @ e)


def test_potential_is_the_lqr_cost_to_go():
    """On Suppression (alpha > 0: the weighted cost's LQR decays at alpha or faster), a small
    libration under the LQR gain of P accrues e'Pe in the env's own cost, to the error of the
    zero-order hold and the finite episode."""
    env = gym.make(SUPPRESSION)
    alpha = env.unwrapped.task.stability_alpha
    spec = ShapingSpec(alpha=alpha, gamma=1.0)
    pot = SDREPotential(env, spec)
    c = SDREPolicy(env, alpha=alpha).controller
    task = env.unwrapped.task
    obs, info = env.reset(seed=7)
    ref = task.reference(0.0)
    x = ref + 0.02 * (info["state"] - ref)  # deep in the linear regime
    obs, info = env.reset(seed=7, options={"state": x})
    tt = np.zeros(1)
    fac = c.factorize(tt, ref[None])
    K = np.linalg.solve(c.R, fac.B[0].T @ c.P_ref)
    cost, done = 0.0, False
    while not done:
        e = (info["state"][c.S] - ref[c.S]) / c.scale_S
        a = np.clip(-K @ e, -1.0, 1.0).astype(np.float32)
        assert np.all(np.abs(-K @ e) < 1.0)  # never saturated: the linear problem
        obs, reward, terminated, truncated, info = env.step(a)
        cost -= reward
        done = terminated or truncated
    value = -pot(env.reset(seed=7, options={"state": x})[0])[0]
    assert value == pytest.approx(cost, rel=0.03)
    assert value == pytest.approx(-_phi_from_state(env, spec, 0.0, x), rel=1e-4)  # float32 obs


@pytest.mark.parametrize("torque_limit, ends", [(None, "truncated"), (3.0e9, "terminated")])
def test_shaping_terms_telescope_per_episode(torque_limit, ends):
    """Constant torque on 2 copies: every step's shaping is the reward difference to the unshaped
    env, and over each episode sum_k gamma^k F_k = gamma^T Phi(s_T) - Phi(s_0) with Phi of the
    true states, Phi(s_T) = 0 where the episode terminated."""
    kw = {"episode_steps": 15} if torque_limit is None else {"torque_limit": torque_limit}
    spec = ShapingSpec(alpha=0.0, gamma=0.9, scale=0.5)
    single = gym.make(ENV, **kw)
    plain = make_vec(ENV, 2, 123, kw, "native")
    shaped = make_shaped_vec_env(make_vec(ENV, 2, 123, kw, "native"), spec, single)
    plain.reset()
    shaped.reset()
    action = np.ones((2, single.action_space.shape[0]), dtype=np.float32)
    # the first episode of copy 0 from its reset state
    probe = gym.make(ENV, **kw)
    _, info0 = probe.reset(seed=123)
    t, x, terms, k, done = info0["time"], info0["state"], 0.0, 0, False
    phi0 = _phi_from_state(single, spec, t, x)
    while not done:
        _, r_plain, d_plain, i_plain = plain.step(action)
        _, r_shaped, d_shaped, i_shaped = shaped.step(action)
        assert np.array_equal(d_plain, d_shaped)
        terms += spec.gamma ** k * float(r_shaped[0] - r_plain[0])
        _, _, terminated, truncated, info = probe.step(action[0])
        k, done = k + 1, terminated or truncated
    assert (ends == "terminated") == bool(terminated) and d_shaped[0]
    phi_end = 0.0 if terminated else _phi_from_state(single, spec, info["time"], info["state"])
    expected = spec.gamma ** k * phi_end - phi0
    assert terms == pytest.approx(expected, rel=1e-5, abs=1e-6 * abs(phi0))
    assert shaped.shaping_sum != 0.0


def test_spec_checks_and_the_learners_gamma():
    with pytest.raises(ValueError, match="potential"):
        ShapingSpec(potential="value_net")
    with pytest.raises(ValueError, match="gamma"):
        ShapingSpec(gamma=1.5)
    with pytest.raises(ValueError, match="scale"):
        ShapingSpec(scale=0.0)
    hp = get_hyperparams(ENV, "ppo_shaped", {"gamma": 0.97, "shaping_scale": 0.25})
    spec = shaping_spec(ENV, "ppo_shaped", hp)
    assert (spec.gamma, spec.scale, spec.potential) == (0.97, 0.25, "sdre_lqr")
    assert shaping_spec(ENV, "ppo", hp) is None
    assert ShapingSpec.from_dict(spec.as_dict()) == spec


def test_a_shaped_run_trains_records_its_spec_and_loads_as_a_plain_agent(tmp_path):
    hp = {"n_envs": 4, "n_steps": 16, "batch_size": 32, "n_epochs": 1, "gamma": 0.95}
    _, info = train(TrainConfig(ENV, "ppo_shaped", 128, 0, tmp_path, hyperparams=hp,
                                env_kwargs=None, eval_freq=0))
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["shaping"] == info["shaping"]
    assert record["shaping"]["gamma"] == 0.95 and record["shaping"]["potential"] == "sdre_lqr"
    env = gym.make(ENV)
    agent = load_agent(tmp_path / info["model"], env)
    obs, _ = env.reset(seed=5)
    action, _ = agent.predict(obs, deterministic=True)
    assert env.action_space.contains(np.asarray(action, dtype=np.float32))
