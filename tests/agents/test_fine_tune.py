"""Fine-tuning (``TrainConfig.init_from``, ``train.py --init-from``): a run starts from another
agent's policy weights, read without unpickling, and records which file it started from."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC

from agents.evaluation import make_env
from agents.rl import training as rl_training
from agents.rl.config import TrainConfig
from agents.pretrained.manifest import sha256 as file_sha256
from agents.rl.fine_tune import init_policy_from
from agents.rl.vec import make_vec

torch.set_num_threads(1)
ENV = "tss_gym/Libration-A-v0"
SHORT = {"episode_steps": 50}
SMALL = {"n_steps": 256, "batch_size": 128, "n_epochs": 2, "n_envs": 2}
SMALL_SAC = {"learning_starts": 200, "buffer_size": 2000, "batch_size": 32, "n_envs": 1,
             "policy_kwargs": {"net_arch": [32, 32]}}


def _trained(out, algo):
    hp, steps = (SMALL, 512) if algo == "ppo" else (SMALL_SAC, 300)
    _, info = rl_training.train(TrainConfig(ENV, algo, steps, 3, out, env_kwargs=SHORT,
                                            hyperparams=hp))
    return out / info["model"]


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """A small trained PPO agent: its zip."""
    return _trained(tmp_path_factory.mktemp("source"), "ppo")


def test_sac_weights_with_their_targets_are_the_sources(tmp_path):
    path = _trained(tmp_path, "sac")
    saved = SAC.load(path, device="cpu")
    fresh = SAC("MlpPolicy", make_vec(ENV, 1, 0, SHORT, "dummy"),
                policy_kwargs=saved.policy_kwargs, seed=11, device="cpu")
    init_policy_from(fresh, path)
    theirs = saved.policy.state_dict()
    assert any(k.startswith("critic_target") for k in theirs)
    for k, v in theirs.items():
        assert torch.equal(fresh.policy.state_dict()[k], v), k


def test_the_weights_are_the_sources_and_a_different_net_is_refused(source):
    saved = PPO.load(source, device="cpu")
    venv = make_vec(ENV, 2, 0, SHORT, "dummy")
    fresh = PPO("MlpPolicy", venv, policy_kwargs=saved.policy_kwargs, seed=11, device="cpu")
    key = next(iter(fresh.policy.state_dict()))
    assert not torch.equal(fresh.policy.state_dict()[key], saved.policy.state_dict()[key])
    record = init_policy_from(fresh, source)
    for k, v in saved.policy.state_dict().items():
        assert torch.equal(fresh.policy.state_dict()[k], v), k
    obs, _ = make_env(ENV, SHORT).reset(seed=5)
    np.testing.assert_array_equal(fresh.predict(obs, deterministic=True)[0],
                                  saved.predict(obs, deterministic=True)[0])
    assert record == {"path": str(source), "sha256": file_sha256(source)}
    narrow = PPO("MlpPolicy", venv, policy_kwargs={"net_arch": [16]}, device="cpu")
    with pytest.raises(ValueError, match="init_from .* differ"):
        init_policy_from(narrow, source)
    with pytest.raises(ValueError, match="init_from .* is not a file"):
        init_policy_from(fresh, source.parent / "missing.zip")


def test_a_run_records_its_start_and_guided_learners_refuse_it(source, tmp_path):
    rl_training.train(TrainConfig(ENV, "ppo", 512, 4, tmp_path / "ft", env_kwargs=SHORT,
                                  hyperparams=SMALL, init_from=str(source)))
    run = json.loads((tmp_path / "ft" / "run.json").read_text())
    assert run["init_from"] == {"path": str(source), "sha256": file_sha256(source)}
    with pytest.raises(ValueError, match="init_from .* plain learners"):
        rl_training.train(TrainConfig(ENV, "ppo_bc", 512, 4, tmp_path / "bc", env_kwargs=SHORT,
                                      hyperparams=SMALL, init_from=str(source)))
