"""The shared cost means something: zero torque is clearly worse than a simple PD law.

The PD law (``agents.control.baselines.PDPolicy``) uses order-one gains on the scaled errors and
nothing else. Measured means over seeds 0-4 (``python -m studies.env_measurements``) give zero/PD
cost ratios of 2.5-3.5 on the circular libration tasks, 2.7-3.1 on FullOrbit and 4.7-12 on
ClimberTransfer (an unactuated climber drifts to a tether end). "Clearly worse" is asserted as a
ratio above 1.5 on seeds 0-2.
"""
import numpy as np

from agents.control.baselines import PDPolicy
from studies.env_measurements import episode_cost


def pd_law(env, obs, kp: float = 0.5, kd: float = 0.5, kp_l: float = 1.0, kd_l: float = 2.0):
    """The PD law as docs/envs.md states it, written out independently of ``PDPolicy``:
    ``a_k = -kp e_theta_k - kd e_theta_k_dot`` per angle and, where the climber is actuated,
    ``a_l = -kp_l e_l1 - kd_l e_l1_dot``; clipped to [-1, 1]."""
    task = env.unwrapped.task
    t, x = task.decode(obs)
    e = task.error(t, x, task.decode_target(obs))
    (i1, i2), (j1, j2) = task.angle_index, task.rate_index
    a = [-kp * e[i1] - kd * e[j1], -kp * e[i2] - kd * e[j2]]
    if task.n_act == 3:
        i, j = task.climber_index
        a.append(-kp_l * e[i] - kd_l * e[j])
    return np.clip(np.array(a), -1.0, 1.0)


def test_zero_torque_is_clearly_worse_than_pd(env_id):
    zero = np.mean([episode_cost(env_id, None, s)[0] for s in range(3)])
    pd = np.mean([episode_cost(env_id, PDPolicy, s)[0] for s in range(3)])
    assert pd > 0 and zero > 1.5 * pd


def test_action_cost_is_not_negligible():
    """Neither term of the cost is negligible: full torque on both angles costs 2 per unit tau,
    as much as a 0.1 rad (5.7 deg) angle error on both angles."""
    import gymnasium as gym

    task = gym.make("tss_gym/Libration-A-v0").unwrapped.task
    x = np.array([0.1, 0.1, 0.0, 0.0])
    assert task.running_cost(0.0, x, np.zeros(2)) == task.running_cost(0.0, np.zeros(4), np.ones(2))


def test_pd_policy_of_agents_is_the_measured_law():
    """``agents.control.baselines.PDPolicy`` (SB3 predict, batched) gives the actions of the env docs'
    PD law on single and batched observations."""
    import gymnasium as gym

    for env_id in ("tss_gym/Libration-C-v0", "tss_gym/ClimberTransfer-A-v0"):
        env = gym.make(env_id)
        pol = PDPolicy(env)
        obs = np.stack([env.reset(seed=s)[0] for s in range(3)])
        batched, _ = pol.predict(obs)
        for k in range(3):
            np.testing.assert_allclose(batched[k], pd_law(env, obs[k]), rtol=1e-6, atol=1e-7)
            np.testing.assert_allclose(pol.predict(obs[k])[0], batched[k], rtol=0, atol=0)
