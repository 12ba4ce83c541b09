"""The rerun on the final IDs (``agents/pretrained/rerun/``, docs/benchmark.md "The rerun on the
final IDs"): its rows follow the protocol exactly (every run seed 0-4, every baseline and run on
test episodes 0-99 and nothing else), every choice in it is the validation minimum of its own
records, the runs reset from disjoint seed blocks, and the agents replay their rows."""
from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import gymnasium as gym
import pytest

import tss_gym  # noqa: F401
from agents.benchmark.store import read_rows
from agents.evaluation.envs import BENCHMARK_IDS, task_name
from agents.evaluation.seeds import TEST
from tests.agents.test_benchmark_exact import _episode_cost

RERUN = Path(__file__).resolve().parents[2] / "agents" / "pretrained" / "rerun"
BASELINES = ("zero", "pd", "pd_tuned", "sdre", "sdre_tuned")
SOLVERS = ("mpc", "optimal")  # on the first test episodes only (at most the protocol's 5)
SEEDS = set(range(5))
EPISODES = list(range(100))


def _json(name):
    return json.loads((RERUN / name).read_text())


@pytest.fixture(scope="module")
def rows():
    return read_rows(RERUN / "benchmark.csv")


@pytest.fixture(scope="module")
def runs():
    """{run directory name: (run.json, validation.json)} of the compact sweep."""
    out = {}
    for rj in sorted((RERUN / "sweep" / "runs").glob("*/run.json")):
        out[rj.parent.name] = (json.loads(rj.read_text()),
                               json.loads((rj.parent / "validation.json").read_text()))
    return out


def _episodes(rows):
    by = defaultdict(list)
    for r in rows:
        by[(r["task"], r["algo"], int(r["seed"]))].append(int(r["episode"]))
    return by


def test_rows_cover_the_protocol_exactly(rows):
    """Every benchmark ID; per task every baseline once (seed -1) and every learned algorithm
    with seeds exactly 0-4, each on test episodes exactly 0-99 at the test range's seeds; MPC
    and the optimum (seed -1) on the first test episodes, each once, at most the protocol's 5."""
    from agents.benchmark.config import DEFAULT_MPC_EPISODES, DEFAULT_OPTIMAL_EPISODES
    by = _episodes(rows)
    tasks = {r["task"] for r in rows}
    assert tasks == {task_name(e) for e in BENCHMARK_IDS}
    most = {"mpc": DEFAULT_MPC_EPISODES, "optimal": DEFAULT_OPTIMAL_EPISODES}
    for task in tasks:
        algos = {a for (t, a, _) in by if t == task}
        assert set(BASELINES) <= algos, task
        for algo in algos:
            seeds = {s for (t, a, s) in by if t == task and a == algo}
            assert seeds == ({-1} if algo in BASELINES + SOLVERS else SEEDS), (task, algo)
            for s in seeds:
                episodes = sorted(by[(task, algo, s)])
                if algo in SOLVERS:
                    assert episodes == list(range(len(episodes))), (task, algo)
                    assert 1 <= len(episodes) <= most[algo], (task, algo)
                else:
                    assert episodes == EPISODES, (task, algo, s)
    for r in rows:
        assert int(r["episode_seed"]) == TEST.start + int(r["episode"])


def test_every_run_is_in_the_compact_sweep_with_its_agent(rows, runs):
    """A learned (task, algo, seed) of the CSV is a finished run of the compact sweep with its
    agent, its record and its validation score; the runs of a task reset from disjoint seed
    blocks (no start stream shared between two runs)."""
    learned = {(r["task"], r["algo"], int(r["seed"])) for r in rows
               if r["algo"] not in BASELINES + SOLVERS}
    have = {}
    for name, (run, val) in runs.items():
        assert (RERUN / "sweep" / "runs" / name / run["model"]).is_file(), name
        assert int(run["num_timesteps"]) >= int(run["timesteps"]), name
        assert val["validation_episodes"] >= 20 and val["validation_cost"] > 0, name
        have[(task_name(run["env_id"]), run["algo"], int(run["seed"]))] = run
    assert learned == set(have)
    blocks = defaultdict(list)
    for (task, algo, seed), run in have.items():
        assert run["seed_scheme"] == "block", (task, algo, seed)
        blocks[(task, algo)] += [(lo, hi) for lo, hi in run["reset_seeds"]]
    for key, spans in blocks.items():
        spans.sort()
        assert all(a[1] < b[0] for a, b in zip(spans, spans[1:])), (key, spans)


def test_picks_are_the_validation_minima(runs):
    """``picks.json``: per (task, algo) the seed of the lowest validation cost among its runs'
    ``validation.json`` (ties: the smaller seed), and those costs, each one."""
    picks = _json("picks.json")
    costs = defaultdict(dict)
    for run, val in runs.values():
        costs[f"{run['algo']}_{task_name(run['env_id'])}"][int(run["seed"])] = \
            val["validation_cost"]
    assert set(picks) == set(costs)
    for key, pick in picks.items():
        per_seed = {int(s): c for s, c in pick["validation_cost_per_seed"].items()}
        assert per_seed == costs[key], key
        best = min(per_seed.values())
        assert pick["seed"] == min(s for s, c in per_seed.items() if c == best), key
        assert pick["validation_cost"] == best


def test_every_pick_is_shipped_as_its_run(runs):
    """``agents/pretrained/<algo>_<Task>.zip`` of each pick (``python -m agents.benchmark ship
    --sweep agents/pretrained/rerun/sweep``): its run's agent byte for byte, its record naming
    the picked seed and the validation costs that chose it."""
    picks = _json("picks.json")
    for key, pick in picks.items():
        run, _ = runs[pick["run"]]
        shipped = RERUN.parent / f"{key}.zip"
        assert shipped.read_bytes() == (RERUN / "sweep" / "runs" / pick["run"]
                                        / run["model"]).read_bytes(), key
        record = json.loads(shipped.with_suffix(".json").read_text())
        assert (record["seed"], record["picked_on"]) == (pick["seed"], "validation"), key
        assert record["picked_from"] == f"agents/pretrained/rerun/sweep/runs/{pick['run']}/" \
            f"{run['model']}", key
        assert record["validation_cost_per_seed"] == pick["validation_cost_per_seed"], key


def test_tuned_baselines_are_the_validation_minima(rows):
    """SDRE's alpha and PD's gain scales: the grid point of the lowest validation cost (ties:
    the first), and the test rows carry that choice."""
    sdre, pd = _json("sdre_tuning.json"), _json("pd_tuning.json")
    for task, rec in sdre.items():
        pts = rec["points"]
        best = min(p["validation_cost"] for p in pts)
        first = next(p for p in pts if p["validation_cost"] == best)
        assert rec["chosen_alpha_omega0"] == first["alpha_omega0"], task
        alphas = {float(r["sdre_alpha"]) for r in rows
                  if r["task"] == task and r["algo"] == "sdre_tuned"}
        assert alphas == {float(first["alpha_per_s"])}, task
    for task, rec in pd.items():
        pts = rec["points"]
        best = min(p["validation_cost"] for p in pts)
        first = next(p for p in pts if p["validation_cost"] == best)
        assert (rec["chosen_kp_scale"], rec["chosen_kd_scale"]) == \
            (first["kp_scale"], first["kd_scale"]), task
        scales = {(float(r["pd_kp_scale"]), float(r["pd_kd_scale"])) for r in rows
                  if r["task"] == task and r["algo"] == "pd_tuned"}
        assert scales == {(first["kp_scale"], first["kd_scale"])}, task
    assert set(sdre) == set(pd) == {r["task"] for r in rows}


@pytest.mark.parametrize("key", sorted(json.loads((RERUN / "picks.json").read_text())))
def test_every_shipped_pick_replays_its_test_row(rows, runs, key):
    """Each shipped pick, loaded with one call as a user would (``load_agent(zip, env)``: the
    manifest checked, nothing unpickled, a residual agent on its SDRE-alpha base), replays its
    seed's test episode 0 to the CSV's cost."""
    pytest.importorskip("stable_baselines3")
    from agents.evaluation import load_agent

    pick = _json("picks.json")[key]
    run, _ = runs[pick["run"]]
    algo, task = run["algo"], task_name(run["env_id"])
    (row,) = [r for r in rows if r["task"] == task and r["algo"] == algo
              and int(r["seed"]) == pick["seed"] and int(r["episode"]) == 0]
    env = gym.make(f"tss_gym/{task}")
    policy = load_agent(str(RERUN.parent / f"{key}.zip"), env)
    cost = _episode_cost(policy, env, int(row["episode_seed"]))
    assert cost == pytest.approx(float(row["cost"]), rel=1e-6)


def test_tuned_sdre_rows_replay(rows):
    """Tuned-SDRE rows replay at their alpha: Libration-C's (alpha 0) and Suppression-A-v1's
    (alpha > 0, which the assertion checks)."""
    from agents import SDREPolicy
    for task in ("Libration-C-v0", "Suppression-A-v1"):
        (row,) = [r for r in rows if r["task"] == task and r["algo"] == "sdre_tuned"
                  and int(r["episode"]) == 1]
        env = gym.make(f"tss_gym/{task}")
        alpha = float(row["sdre_alpha"])
        assert (alpha > 0) == (task == "Suppression-A-v1")
        policy = SDREPolicy(env, alpha=alpha)
        cost = _episode_cost(policy, env, int(row["episode_seed"]))
        assert cost == pytest.approx(float(row["cost"]), rel=1e-6), task


def test_mpc_rows_use_the_validated_horizon(rows):
    """MPC's horizon per task is its validation minimum over at least the protocol's validation
    episodes per horizon (``mpc_tuning.json``), and every MPC test row of the task played it."""
    from agents.control.mpc.defaults import PROTOCOL_MPC_VALIDATION_EPISODES
    tuning = _json("mpc_tuning.json")
    played = {r["task"] for r in rows if r["algo"] == "mpc"}
    assert played <= set(tuning)
    for task, rec in tuning.items():
        pts = rec["points"]
        assert all(p["validation_episodes"] >= PROTOCOL_MPC_VALIDATION_EPISODES for p in pts), task
        best = min(pts, key=lambda p: p["validation_cost"])
        assert rec["chosen_horizon"] == best["horizon"], task
        horizons = {int(r["mpc_horizon"]) for r in rows if r["task"] == task and r["algo"] == "mpc"}
        assert horizons <= {best["horizon"]}, task
