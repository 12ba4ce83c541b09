"""The committed benchmark, checked exactly: every validation pick is its task's validation
minimum, the learned runs are seeds 0-4 with test episodes 0-99 each, every baseline covers
episodes 0-99, the tuned alpha and the MPC horizon are their validation minima and are what the
rows used, and a tuned-SDRE row with alpha > 0 replays to its cost. Read with the csv module
alone, so the checks do not share code with what wrote the files."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import gymnasium as gym
import pytest

import tss_gym

PRETRAINED = Path(__file__).resolve().parents[2] / "agents" / "pretrained"
LEARNED = ("ppo", "sac")
BASELINES = ("zero", "pd", "sdre", "sdre_tuned")
TASKS = [i.split("/")[1] for i in tss_gym.ENV_IDS if i.endswith("-v0")]


@pytest.fixture(scope="module")
def rows():
    with open(PRETRAINED / "benchmark.csv", newline="") as f:
        return list(csv.DictReader(f))


def _episode_cost(policy, env, seed: int) -> float:
    """Minus the return of one episode of ``policy`` on ``env`` from reset ``seed``."""
    obs, _ = env.reset(seed=seed)
    cost, done = 0.0, False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        cost, done = cost - float(reward), terminated or truncated
    return cost


def _json(name):
    return json.loads((PRETRAINED / name).read_text())


def test_every_pick_is_the_seed_with_the_lowest_validation_cost():
    picks = _json("picks.json")
    assert set(picks) == {f"{a}_{t}" for a in LEARNED for t in TASKS}
    for name, pick in picks.items():
        per_seed = {int(s): float(c) for s, c in pick["validation_cost_per_seed"].items()}
        assert sorted(per_seed) == [0, 1, 2, 3, 4], name
        best = min(per_seed, key=per_seed.get)
        assert int(pick["seed"]) == best, name
        assert float(pick["validation_cost"]) == per_seed[best], name
        shipped = json.loads((PRETRAINED / f"{name}.json").read_text())
        if "picked_from" in shipped:  # an ID the current benchmark shares: its pick ships
            assert (PRETRAINED / "seeds" / f"{name}_seed{best}.zip").is_file(), name
        else:
            assert int(shipped["seed"]) == best, name


@pytest.mark.parametrize("algo", LEARNED)
def test_learned_runs_are_seeds_0_to_4_with_episodes_0_to_99(rows, algo):
    for task in TASKS:
        runs = [r for r in rows if r["task"] == task and r["algo"] == algo]
        by_seed: dict = {}
        for r in runs:
            by_seed.setdefault(int(r["seed"]), []).append(int(r["episode"]))
        assert sorted(by_seed) == [0, 1, 2, 3, 4], (task, algo)
        for seed, episodes in by_seed.items():
            assert sorted(episodes) == list(range(100)), (task, algo, seed)


def test_every_baseline_covers_episodes_0_to_99_once(rows):
    for task in TASKS:
        for base in BASELINES:
            episodes = [int(r["episode"]) for r in rows if r["task"] == task and r["algo"] == base]
            assert sorted(episodes) == list(range(100)), (task, base)


def test_tuned_alpha_is_the_validation_minimum_and_the_rows_use_it(rows):
    tuning = _json("sdre_tuning.json")
    assert set(tuning) == set(TASKS)
    for task, t in tuning.items():
        best = min(t["points"], key=lambda p: p["validation_cost"])
        assert t["chosen_alpha_omega0"] == best["alpha_omega0"], task
        assert [p["alpha_omega0"] for p in t["points"]] == t["grid_omega0"], task
        used = {float(r["sdre_alpha"]) for r in rows if r["task"] == task and r["algo"] == "sdre_tuned"}
        assert len(used) == 1, task
        assert math.isclose(used.pop(), t["chosen_alpha_per_s"], rel_tol=1e-9), task


def test_mpc_horizon_is_the_validation_minimum():
    tuning = _json("mpc_tuning.json")
    assert set(tuning) == set(TASKS)
    for task, t in tuning.items():
        best = min(t["points"], key=lambda p: p["validation_cost"])
        assert t["chosen_horizon"] == best["horizon"], task
        assert sorted(p["horizon"] for p in t["points"]) == sorted(t["horizons"]), task


def test_a_tuned_sdre_row_with_positive_alpha_replays(rows):
    """Suppression-C's tuned alpha is 0.05 omega0: its test episode 2 replays to the CSV's cost
    with SDREPolicy at the row's alpha (and costs differently at alpha 0, so alpha matters)."""
    from agents import SDREPolicy

    (row,) = [r for r in rows if r["task"] == "Suppression-C-v0" and r["algo"] == "sdre_tuned"
              and int(r["episode"]) == 2]
    alpha = float(row["sdre_alpha"])
    assert alpha > 0
    costs = []
    for a in (alpha, 0.0):
        env = gym.make("tss_gym/Suppression-C-v0")
        costs.append(_episode_cost(SDREPolicy(env, alpha=a), env, int(row["episode_seed"])))
    assert costs[0] == pytest.approx(float(row["cost"]), rel=1e-6)
    assert costs[1] != pytest.approx(costs[0], rel=1e-3)


#: Picks whose committed test episode 0 does not replay: the agent tumbles on the free orbit, a
#: chaotic trajectory that amplifies last-bit differences of the arithmetic over 718 steps, and
#: the rows were made at an earlier revision. Strict: a replay that starts matching fails here.
NOT_REPLAYABLE = {"ppo_FullOrbit-A-v0", "ppo_FullOrbit-C-v0", "sac_FullOrbit-C-v0"}


@pytest.mark.parametrize("name", [
    pytest.param(f"{a}_{t}", marks=pytest.mark.xfail(
        strict=True, reason="tumbling free-orbit episode made at an earlier revision"))
    if f"{a}_{t}" in NOT_REPLAYABLE else f"{a}_{t}" for a in LEARNED for t in TASKS])
def test_every_shipped_pick_replays_its_csv_row(rows, name):
    """The -v0 pick (its seed's zip, which tests/agents/test_agent_files.py finds shipped where
    no later benchmark's pick replaced it) replays its test episode 0 to the CSV's cost, loaded
    by the class its rows name and without unpickling (agents.evaluation.sb3_zip)."""
    pytest.importorskip("stable_baselines3")
    from agents.pretrained.sb3_zip import load_for_acting
    from agents.evaluation.loading import algo_class

    algo, task = name.split("_", 1)
    seed = int(_json("picks.json")[name]["seed"])
    (row,) = [r for r in rows if r["task"] == task and r["algo"] == algo
              and int(r["seed"]) == seed and int(r["episode"]) == 0]
    cls = algo_class(algo, row["algo_class"] or None)
    env = gym.make(f"tss_gym/{task}")
    model = load_for_acting(PRETRAINED / "seeds" / f"{name}_seed{seed}.zip", cls, env=env)
    cost = _episode_cost(model, env, int(row["episode_seed"]))
    assert cost == pytest.approx(float(row["cost"]), rel=1e-6)


#: Why a free-orbit SDRE row may not replay on another machine: the full-model SDRE path
#: multiplies and solves with numpy and LAPACK, whose kernels OpenBLAS and numpy choose by CPU
#: (on an AVX2 machine, FullOrbit-A-v0's row replays to 1,051.06 against the CSV's 1,061.04, and
#: to 1,049.67 with ``OPENBLAS_CORETYPE=Bulldozer``); the free orbit grows their last-bit
#: differences to about 1% of the cost. Not strict: on the machine kind that made the rows the
#: replay is exact and the test passes.
MACHINE_DEPENDENT = ("full-model SDRE's matmul and LAPACK solves differ in their last bits "
                     "between CPU kernels; the rows were made on another machine kind")


@pytest.mark.parametrize("task", [
    pytest.param(t, marks=pytest.mark.xfail(strict=False, reason=MACHINE_DEPENDENT))
    for t in ("FullOrbit-A-v0", "FullOrbit-C-v0")])
def test_free_orbit_sdre_rows_replay(rows, task):
    """SDRE keeps the free orbit near its target, so its rows replay at this revision on the
    machine kind that made them."""
    from agents import SDREPolicy

    (row,) = [r for r in rows if r["task"] == task and r["algo"] == "sdre" and int(r["episode"]) == 0]
    env = gym.make(f"tss_gym/{task}")
    cost = _episode_cost(SDREPolicy(env, alpha=float(row["sdre_alpha"])), env,
                         int(row["episode_seed"]))
    assert cost == pytest.approx(float(row["cost"]), rel=1e-6)
