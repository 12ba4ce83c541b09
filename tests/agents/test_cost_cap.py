"""The training-only cap on one env step's cost (``step_cost_cap``)."""
import dataclasses
import json
import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from agents.rl.cost_cap import INFO_KEY, StepCostCapWrapper, VecStepCostCap, check_cap  # noqa: E402


class _Scripted(gym.Env):
    """Rewards from a script, one per step; the episode ends after the script."""
    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, rewards):
        self.rewards, self.t = list(rewards), 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        r = self.rewards[self.t]
        self.t += 1
        return np.zeros(1, np.float32), r, self.t == len(self.rewards), False, {}


@pytest.mark.parametrize("bad", [0, -1.0, math.nan, math.inf, True, "1e5", [1.0]])
def test_a_cap_not_a_positive_number_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="step_cost_cap"):
        check_cap(bad)


def test_none_is_no_cap():
    assert check_cap(None) is None and check_cap(5) == 5.0


def test_the_single_env_wrapper_caps_only_the_steps_beyond_it():
    env = StepCostCapWrapper(_Scripted([-3.0, -2e11, -100.0]), cap=100.0)
    env.reset(seed=0)
    got = [env.step(np.zeros(1))[1::3] for _ in range(3)]
    assert [r for r, _ in got] == [-3.0, -100.0, -100.0]
    assert INFO_KEY not in got[0][1] and INFO_KEY not in got[2][1]  # -100 is not beyond the cap
    assert got[1][1][INFO_KEY] == 2e11


def test_the_vec_wrapper_counts_each_capped_step_and_the_largest():
    script = ([-1.0, -5e3, -2.0], [-7e4, -1.0, -2.0 ** 33])
    venv = VecStepCostCap(DummyVecEnv([lambda s=s: _Scripted(s) for s in script]), cap=1e3,
                          capped=2, largest=6e3)  # a resumed run's record carries on
    venv.reset()
    seen = []
    for _ in range(3):
        _, rewards, _, infos = venv.step(np.zeros((2, 1), np.float32))
        seen.append((rewards.tolist(), [i.get(INFO_KEY) for i in infos]))
    assert seen[0] == ([-1.0, -1e3], [None, 7e4])
    assert seen[1] == ([-1e3, -1.0], [5e3, None])
    assert seen[2] == ([-2.0, -1e3], [None, 2.0 ** 33])
    assert venv.record() == {"cap": 1e3, "capped_steps": 5, "largest_capped_cost": 2.0 ** 33}


def test_a_training_run_records_its_capped_steps(tmp_path):
    """The step of a diverged integration near the tether's end (FullOrbit-A-v2, training seed
    101's first rollout, whole episodes) is capped in training and counted in run.json; the same
    run without a cap records nothing."""
    from agents.rl.config import TrainConfig
    from agents.rl.training import train

    hp = {"env_kwargs": {"episode_steps": None}, "eval_freq": 0, "keep_best": False,
          "step_cost_cap": 1e5}
    cfg = TrainConfig(env_id="tss_gym/FullOrbit-A-v2", algo="ppo", timesteps=8192, seed=101,
                      out_dir=str(tmp_path / "capped"), hyperparams=hp, checkpoint_freq=0)
    _, info = train(cfg, printer=lambda *a: None)
    rec = json.loads((tmp_path / "capped" / "run.json").read_text())["step_cost_cap"]
    assert rec == info["step_cost_cap"]
    assert rec["cap"] == 1e5 and rec["capped_steps"] >= 1
    assert rec["largest_capped_cost"] > 1e3 * rec["cap"]  # far beyond any undiverged step
    # resumed, the run counts on from its checkpoint's record
    more = dataclasses.replace(cfg, timesteps=2 * 8192, resume=True)
    _, resumed = train(more, printer=lambda *a: None)
    assert resumed["num_timesteps"] == 2 * 8192
    assert resumed["step_cost_cap"]["capped_steps"] >= rec["capped_steps"]
    assert resumed["step_cost_cap"]["largest_capped_cost"] >= rec["largest_capped_cost"]


def test_the_zoo_gets_the_cap_as_its_env_wrapper():
    """rl-zoo3's ``env_wrapper`` form: a list of {"module.Class": kwargs}, the class imported by
    its dotted name (rl_zoo3.utils.get_wrapper_class; not imported here: it patches Gymnasium's
    TimeLimit process-wide)."""
    import importlib

    from agents.rl.hyperparams import get_hyperparams
    from agents.rl.zoo import zoo_entry

    z = zoo_entry({**get_hyperparams("tss_gym/FullOrbit-A-v2", "ppo"), "step_cost_cap": 1e5})
    assert "step_cost_cap" not in z
    ((name, kwargs),) = [next(iter(w.items())) for w in z["env_wrapper"]]
    module, cls = name.rsplit(".", 1)
    env = getattr(importlib.import_module(module), cls)(gym.make("tss_gym/FullOrbit-A-v2"),
                                                        **kwargs)
    assert isinstance(env, StepCostCapWrapper) and env.cap == 1e5
