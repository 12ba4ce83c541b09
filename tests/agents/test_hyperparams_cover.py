"""Every registered ID has its entry in agents/rl/hyperparams.yaml (a missing one would train
with the defaults and compare against SDRE at alpha 0 without a word)."""
import tss_gym
from agents.rl.hyperparams import load_hyperparams_file


def test_every_registered_id_has_a_yaml_entry():
    tasks = load_hyperparams_file()["tasks"]
    ids = [i.split("/")[1] for i in list(tss_gym.ENV_IDS) + list(tss_gym.ROBUST_IDS)]
    assert sorted(set(ids) - set(tasks)) == []


def test_robust_entries_use_single_envs_and_suppression_its_alpha():
    tasks = load_hyperparams_file()["tasks"]
    for name, entry in tasks.items():
        if name.startswith("Robust"):
            assert entry["ppo"].get("vec") == "dummy" and entry["sac"].get("vec") == "dummy", name
        if "Suppression" in name:
            assert entry["sdre_alpha"] > 0, name
