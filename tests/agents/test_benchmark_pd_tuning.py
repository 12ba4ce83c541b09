"""The tuned PD baseline's gains, chosen like SDRE's alpha: on validation seeds only, the lowest
mean validation cost of the stated (kp scale, kd scale) grid, with what the tuning spent."""
from __future__ import annotations

import numpy as np
import pytest

import tss_gym  # noqa: F401
from agents.benchmark import episodes, tuning
from agents.control.baselines import PD_DEFAULT_GAINS, PD_GAIN_SCALES, PDPolicy
from agents.evaluation import seeds
from agents.evaluation.envs import make_env
from agents.evaluation.rollout import rollout

ENV = "tss_gym/Libration-A-v0"
TASK_KW = {"episode_steps": 40}


def test_pd_gains_are_chosen_on_validation_seeds_only(monkeypatch):
    """A fake validation cost lowest at an interior grid point (kp x 2, kd x 0.5): that point is
    chosen, every point is recorded with its gains, and only validation seeds were played."""
    seen = []

    def fake_heldout(policy, env_id, n, first, env_kwargs=None):
        seen.extend(range(first, first + n))
        kp = policy.kp / PD_DEFAULT_GAINS["kp"]
        kd = policy.kd / PD_DEFAULT_GAINS["kd"]
        assert policy.kp_l / PD_DEFAULT_GAINS["kp_l"] == pytest.approx(kp, rel=1e-15)
        assert policy.kd_l / PD_DEFAULT_GAINS["kd_l"] == pytest.approx(kd, rel=1e-15)
        return np.full(n, 1.0 + abs(np.log2(kp) - 1.0) + abs(np.log2(kd) + 1.0))

    monkeypatch.setattr(episodes, "heldout_costs", fake_heldout)
    res = tuning.tune_pd_gains(ENV, n_episodes=3, env_kwargs=TASK_KW)
    assert seen and all(s in seeds.VALIDATION for s in seen)
    assert not any(s in seeds.TEST for s in seen)
    assert len(seen) == 3 * len(PD_GAIN_SCALES) ** 2  # every point on the same 3 episodes
    assert set(seen) == set(seeds.VALIDATION.seeds(3))
    assert res["grid_kp_scale"] == res["grid_kd_scale"] == list(PD_GAIN_SCALES)
    assert [(p["kp_scale"], p["kd_scale"]) for p in res["points"]] == [
        (kp, kd) for kp in PD_GAIN_SCALES for kd in PD_GAIN_SCALES]
    assert (res["chosen_kp_scale"], res["chosen_kd_scale"]) == (2.0, 0.5)
    best = min(res["points"], key=lambda p: p["validation_cost"])
    assert (best["kp_scale"], best["kd_scale"]) == (2.0, 0.5)
    assert res["chosen_gains"] == {"kp": 1.0, "kd": 0.25, "kp_l": 2.0, "kd_l": 1.0}
    assert res["first_validation_seed"] == seeds.VALIDATION.start
    assert res["validation_episodes"] == 3


def test_real_pd_tuning_picks_the_validation_minimum_and_counts_its_steps(monkeypatch):
    """On the real validation episodes: the choice is the lowest point; the env steps are the
    batched episodes' (every copy steps until the longest episode ends), counted against
    single-env rollouts of the same seeds; the CPU time is positive."""
    played = []
    real = episodes.heldout_costs

    def spy(policy, env_id, n, first, env_kwargs=None):
        played.extend(range(first, first + n))
        return real(policy, env_id, n, first, env_kwargs)

    monkeypatch.setattr(episodes, "heldout_costs", spy)
    grid = (0.5, 2.0)
    n = 2
    res = tuning.tune_pd_gains(ENV, grid, grid, n, TASK_KW)
    assert played and all(s in seeds.VALIDATION for s in played)
    costs = {(p["kp_scale"], p["kd_scale"]): p["validation_cost"] for p in res["points"]}
    assert len(costs) == 4
    assert (res["chosen_kp_scale"], res["chosen_kd_scale"]) == min(costs, key=costs.get)
    env = make_env(ENV, TASK_KW)
    steps = 0
    for (kp, kd), cost in costs.items():
        eps = [rollout(PDPolicy.scaled(env, kp, kd), env, seeds.VALIDATION.start + i)
               for i in range(n)]
        assert cost == pytest.approx(np.mean([e["cost"] for e in eps]), rel=1e-9)
        steps += n * max(e["steps"] for e in eps)
    assert res["env_steps"] == steps
    assert res["cpu_s"] > 0


def test_bad_gain_scales_raise():
    env = make_env(ENV, TASK_KW)
    with pytest.raises(ValueError, match=r"kd_scale = -1.0 must be a real number in \(0, inf\)"):
        PDPolicy.scaled(env, 1.0, -1.0)
    with pytest.raises(ValueError, match="kp_scales"):
        tuning.tune_pd_gains(ENV, (), (1.0,), 1, TASK_KW)
    with pytest.raises(ValueError, match="pd_tuned needs pd_scales"):
        episodes.make_policy("pd_tuned", ENV, TASK_KW)


def test_cli_pd_grid_options():
    from agents.benchmark import cli
    args = cli.build_parser().parse_args(["evaluate", "--sweep", "s"])
    config = cli.config_from_args(args)
    assert config.pd_kp_scales == config.pd_kd_scales == PD_GAIN_SCALES
    args = cli.build_parser().parse_args(["evaluate", "--sweep", "s", "--pd-kp-scales", "1", "3",
                                          "--pd-kd-scales", "0.5"])
    config = cli.config_from_args(args)
    assert (config.pd_kp_scales, config.pd_kd_scales) == ((1.0, 3.0), (0.5,))
