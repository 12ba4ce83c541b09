"""rl-baselines3-zoo compatibility: hyperparams/*.yml are agents/rl/hyperparams.yaml, and the zoo
trains with them."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from agents.rl.hyperparams import get_hyperparams
from agents.rl.zoo import (ZOO_ALGOS, zoo_entry, zoo_env_ids, zoo_files,
                             zoo_yaml)

ROOT = Path(__file__).resolve().parents[2]
ENV = "tss_gym/Libration-A-v0"


@pytest.mark.parametrize("zoo_algo", sorted(ZOO_ALGOS))
def test_committed_zoo_files_equal_a_fresh_generation(zoo_algo):
    path = ROOT / "hyperparams" / f"{zoo_algo}.yml"
    if zoo_algo not in zoo_files():
        assert not path.exists(), f"{path.name}: no entry trains this class any more"
        return
    assert path.read_text() == zoo_yaml(zoo_algo), (
        f"hyperparams/{zoo_algo}.yml is stale: run python -m agents.rl write-zoo")


def test_each_id_is_in_the_zoo_file_of_the_class_it_trains():
    import tss_gym
    for algo in ("ppo", "sac"):
        files = [z for z, (a, _) in ZOO_ALGOS.items() if a == algo]
        for env_id in (*tss_gym.ENV_IDS, *tss_gym.ROBUST_IDS):
            cls = get_hyperparams(env_id, algo).get("algo_class") or algo.upper()
            holders = [z for z in files if env_id in zoo_env_ids(z)]
            assert holders == [z for z in files if ZOO_ALGOS[z][1] == cls], (env_id, algo, holders)


def test_zoo_entry_translates_the_conventions():
    hp = get_hyperparams(ENV, "ppo", {"normalize": "reward",
                                      "policy_kwargs": {"activation_fn": "tanh"}})
    z = zoo_entry(hp)
    assert z["normalize"] == "dict(norm_obs=False, norm_reward=True)"
    assert z["policy_kwargs"].startswith("dict(") and "activation_fn=nn.Tanh" in z["policy_kwargs"]
    assert not {"vec", "eval_freq", "eval_episodes", "checkpoint_freq", "sdre_alpha"} & set(z)
    # no key of train.py's own reaches the zoo, whatever the entry sets (the guided learners'
    # keys have no zoo file)
    from agents.rl.hyperparams import GUIDED_KEYS, META_KEYS
    own = {k: True for k in META_KEYS if k not in GUIDED_KEYS}
    passed = set(zoo_entry({**hp, **own})) & set(META_KEYS)
    assert passed <= {"n_envs", "n_timesteps", "normalize", "policy", "env_kwargs"}, passed
    import torch.nn as nn
    pk = eval(z["policy_kwargs"], {"nn": nn})  # the zoo evaluates the string the same way
    assert pk["activation_fn"] is nn.Tanh and pk["net_arch"] == hp["policy_kwargs"]["net_arch"]
    # everything else is passed through unchanged
    for k in ("gamma", "n_steps", "batch_size", "n_envs", "learning_rate", "env_kwargs"):
        assert z[k] == hp[k], k


def _zoo_train(tmp_path, algo: str, n: int, env_id: str = ENV):
    # find_spec, not importorskip: importing rl_zoo3 replaces Gymnasium's TimeLimit process-wide
    # (rl_zoo3.gym_patches), which would leak into every later test in this worker
    if importlib.util.find_spec("rl_zoo3") is None:
        pytest.skip("rl_zoo3 is not installed")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id,
           "--gym-packages", "tss_gym", "-conf", str(ROOT / "hyperparams" / f"{algo}.yml"),
           "-n", str(n), "-f", str(tmp_path), "--seed", "0", "--num-threads", "1",
           "--verbose", "0"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (run,) = (tmp_path / algo).iterdir()
    return run


def test_rl_zoo3_trains_ppo_with_the_committed_file(tmp_path):
    from stable_baselines3 import PPO
    run = _zoo_train(tmp_path, "ppo", 4096)
    zoo = yaml.safe_load((ROOT / "hyperparams" / "ppo.yml").read_text())[ENV]
    model = PPO.load(run / "tss_gym-Libration-A-v0.zip", device="cpu")
    assert model.num_timesteps >= 4096
    # the zoo built the model from our file: the values arrived
    assert model.n_envs == zoo["n_envs"] and model.n_steps == zoo["n_steps"]
    assert model.batch_size == zoo["batch_size"] and model.n_epochs == zoo["n_epochs"]
    assert model.gamma == zoo["gamma"] and model.gae_lambda == zoo["gae_lambda"]
    saved = yaml.unsafe_load((run / "tss_gym-Libration-A-v0" / "config.yml").read_text())
    assert dict(saved)["env_kwargs"] == zoo["env_kwargs"]
    if "normalize" in zoo:  # reward normalization statistics were kept beside the agent
        assert (run / "tss_gym-Libration-A-v0" / "vecnormalize.pkl").exists()


def test_rl_zoo3_builds_sac_from_the_committed_file(tmp_path):
    from agents.evaluation.loading import algo_class
    zoo = yaml.safe_load((ROOT / "hyperparams" / "sac.yml").read_text())[ENV]
    n = 300  # construction and a few steps (before learning_starts): the file parses and applies
    run = _zoo_train(tmp_path, "sac", n)
    model = algo_class("sac").load(run / "tss_gym-Libration-A-v0.zip", device="cpu")
    assert model.num_timesteps >= n
    assert model.batch_size == zoo["batch_size"] and model.gamma == zoo["gamma"]
    assert model.gradient_steps == zoo["gradient_steps"] and model.n_envs == zoo["n_envs"]


def test_rl_zoo3_builds_tqc_from_the_committed_file(tmp_path):
    """An ID whose sac entry names sb3-contrib's TQC trains with the zoo's --algo tqc."""
    if "tqc" not in zoo_files():
        pytest.skip("no entry names TQC")
    from sb3_contrib import TQC
    env_id = zoo_env_ids("tqc")[0]
    zoo = yaml.safe_load((ROOT / "hyperparams" / "tqc.yml").read_text())[env_id]
    run = _zoo_train(tmp_path, "tqc", 300, env_id)
    name = env_id.replace("/", "-")
    model = TQC.load(run / f"{name}.zip", device="cpu")
    assert model.num_timesteps >= 300 and model.batch_size == zoo["batch_size"]
    import torch.nn as nn
    pk = eval(zoo["policy_kwargs"], {"nn": nn})
    assert model.policy.critic.n_quantiles == pk["n_quantiles"]
