"""The committed benchmark CSV against the committed agents: a shipped agent replays its test
episode to the CSV's cost, every task has the protocol's runs, and no row used a non-test seed."""
from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import pytest

import tss_gym
from agents import SDREPolicy
from agents.benchmark.store import read_rows
from agents.evaluation.seeds import TEST

PRETRAINED = Path(__file__).resolve().parents[2] / "agents" / "pretrained"
CSV = PRETRAINED / "benchmark.csv"
#: The IDs the committed benchmark covers: the -v0 ones (its agents were trained on them; the
#: -v1 IDs join this list when their rows are committed).
BENCHMARKED_IDS = [env_id for env_id in tss_gym.ENV_IDS if env_id.endswith("-v0")]


@pytest.fixture(scope="module")
def rows():
    return read_rows(CSV)


def _episode_cost(policy, env_id, seed):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    cost, done = 0.0, False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        cost -= float(reward)
        done = terminated or truncated
    return cost


def test_committed_seed_agent_replays_its_csv_row(rows):
    """The validation pick of PPO on Libration-A (picks.json) replays test episode 0 to the CSV."""
    from stable_baselines3 import PPO
    pick = json.loads((PRETRAINED / "picks.json").read_text())["ppo_Libration-A-v0"]
    seed = int(pick["seed"])
    assert pick["validation_cost"] == min(pick["validation_cost_per_seed"].values())
    (row,) = [r for r in rows if r["task"] == "Libration-A-v0" and r["algo"] == "ppo"
              and int(r["seed"]) == seed and int(r["episode"]) == 0]
    model = PPO.load(PRETRAINED / "seeds" / f"ppo_Libration-A-v0_seed{seed}.zip", device="cpu")
    cost = _episode_cost(model, "tss_gym/Libration-A-v0", int(row["episode_seed"]))
    assert cost == pytest.approx(float(row["cost"]), rel=1e-6)


def test_sdre_baseline_replays_its_csv_row(rows):
    (row,) = [r for r in rows if r["task"] == "ClimberTransit-C-v0" and r["algo"] == "sdre"
              and int(r["episode"]) == 3]
    env = gym.make("tss_gym/ClimberTransit-C-v0")
    cost = _episode_cost(SDREPolicy(env), "tss_gym/ClimberTransit-C-v0", int(row["episode_seed"]))
    assert cost == pytest.approx(float(row["cost"]), rel=1e-6)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_every_task_has_five_seeds_of_100_test_episodes(rows, algo):
    for env_id in BENCHMARKED_IDS:
        task = env_id.split("/")[1]
        runs = [r for r in rows if r["task"] == task and r["algo"] == algo]
        seeds = {int(r["seed"]) for r in runs}
        assert len(seeds) >= 5, task
        for s in seeds:
            assert sorted(int(r["episode"]) for r in runs if int(r["seed"]) == s) == list(range(100))
            # every seed's agent is committed beside the CSV
            assert (PRETRAINED / "seeds" / f"{algo}_{task}_seed{s}.zip").exists(), (task, s)
        for base in ("zero", "pd", "sdre", "sdre_tuned"):
            assert sum(r["task"] == task and r["algo"] == base for r in rows) == 100, (task, base)


def test_a_successor_class_seed_agent_replays_its_csv_row(rows):
    """Libration-C's sac runs train TQC (the yaml's algo_class): the CSV names the class, and the
    validation pick's agent, loaded by that class, replays test episode 1 to the CSV."""
    from agents.evaluation.loading import algo_class
    from agents.rl.hyperparams import get_hyperparams
    cls = algo_class("sac", get_hyperparams("tss_gym/Libration-C-v0", "sac").get("algo_class"))
    pick = json.loads((PRETRAINED / "picks.json").read_text())["sac_Libration-C-v0"]
    seed = int(pick["seed"])
    (row,) = [r for r in rows if r["task"] == "Libration-C-v0" and r["algo"] == "sac"
              and int(r["seed"]) == seed and int(r["episode"]) == 1]
    assert row["algo_class"] == cls.__name__
    model = cls.load(PRETRAINED / "seeds" / f"sac_Libration-C-v0_seed{seed}.zip", device="cpu")
    cost = _episode_cost(model, "tss_gym/Libration-C-v0", int(row["episode_seed"]))
    assert cost == pytest.approx(float(row["cost"]), rel=1e-6)


def test_rows_are_test_seeds_only(rows):
    for r in rows:
        assert TEST.start <= int(r["episode_seed"]) < TEST.stop
        assert int(r["episode_seed"]) == TEST.start + int(r["episode"])


def test_every_task_has_mpc_rows_at_its_validated_horizon(rows):
    """MPC ran on every task, at the horizon its validation episodes chose (mpc_tuning.json),
    with the climber constraint exactly where the climber is a state, every decision counted in
    one outcome."""
    from agents.control.mpc.mpc import MPCPolicy
    tuning = json.loads((PRETRAINED / "mpc_tuning.json").read_text())
    for env_id in BENCHMARKED_IDS:
        task = env_id.split("/")[1]
        mpc = [r for r in rows if r["task"] == task and r["algo"] == "mpc"]
        assert mpc, task
        chosen = tuning[task]["chosen_horizon"]
        climber = gym.make(env_id).unwrapped.task.climber_index is not None
        for r in mpc:
            assert int(r["mpc_horizon"]) == chosen, task
            assert bool(r["mpc_climber_brake"]) == climber, task
            assert int(r["mpc_rules"]) == MPCPolicy.RULES, task
            assert int(r["episode_seed"]) == TEST.start + int(r["episode"])
            decided = sum(int(r[f"mpc_{k}"]) for k in ("solved", "acceptable", "failed"))
            assert decided == int(r["steps"]), task
