"""The ``tuning-budget`` block of docs/tuning.md (``docs/_scripts/tuning.py``) against its records:
each search's env steps and CPU time are its trials' sums, MPC's IPOPT time and env steps are its
points' sums, and every task's SDRE alpha grid is listed with its size."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests._docs_scripts import load_script

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rows():
    return load_script("tuning").budget_rows(ROOT)


def test_every_search_is_its_trials_sums(rows):
    """One row per search (a task may have several, e.g. at two training budgets), each with
    its trial count, env steps and CPU time summed over its trials."""
    files = sorted((ROOT / "docs" / "data" / "tuning").glob("*.json"))
    assert files
    want = []
    for f in files:
        for exp in json.loads(f.read_text())["experiments"]:
            # an errored trial records no steps or CPU time: it adds nothing
            want.append((exp["env_ids"][0].split("/")[-1], ", ".join(exp["algos"]),
                         len(exp["trials"]), sum(t["steps"] or 0 for t in exp["trials"]),
                         f"{sum(t['cpu_s'] or 0.0 for t in exp['trials']):.6g}"))
    kinds = re.compile(r"([a-z_]+(?:, [a-z_]+)*) (?:search|grid) \(")  # a grid: one setting
    got = [(r[0], kinds.match(r[1]).group(1), r[2], r[4], f"{r[5]:.6g}")
           for r in rows if kinds.match(r[1])]
    assert sorted(got) == sorted(want)


@pytest.mark.parametrize("folder, suffix", [("rerun", ""), ("", " (the -v0 benchmark)")])
def test_baseline_grids_are_listed_with_their_sizes(rows, folder, suffix):
    """Each benchmark's SDRE alpha grid, PD gain grid and MPC horizons: one row per task with
    its record's size, validation episodes and compute (the -v0 benchmark's labelled so)."""
    base = ROOT / "agents" / "pretrained" / folder

    def one(task, label):
        (row,) = [r for r in rows if r[0] == task and r[1] == label + suffix]
        return row

    for task, t in json.loads((base / "sdre_tuning.json").read_text()).items():
        row = one(task, "SDRE-alpha: alpha grid")
        assert row[2] == len(t["grid_omega0"]) and row[3] == t["validation_episodes"]
    pd_path = base / "pd_tuning.json"
    for task, t in (json.loads(pd_path.read_text()).items() if pd_path.exists() else ()):
        row = one(task, "PD: gain grid")
        assert row[2] == len(t["points"]) and row[3] == t["validation_episodes"]
    for task, t in json.loads((base / "mpc_tuning.json").read_text()).items():
        row = one(task, "MPC: horizons (IPOPT time)")
        assert row[5] == pytest.approx(sum(p["solve_s"] for p in t["points"]))
        assert row[4] == sum(p["decisions"] for p in t["points"])


def _write_run(root: Path, name: str, seed: int, curve: list[tuple[int, float]], keep_best=True):
    run = {"env_id": "tss_gym/Libration-A-v0", "algo": "ppo", "seed": seed, "keep_best": keep_best,
           "num_timesteps": curve[-1][0],
           "curve": [{"steps": s, "cost": c} for s, c in curve]}
    path = root / "agents" / "pretrained" / "rerun" / "sweep" / "runs" / name / "run.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(run))


def test_training_budget_splits_each_curve_at_the_searchs_trained_steps(tmp_path):
    """Per seed, the best validation cost among the checkpoints within the steps the search's
    trials trained (its 3 trial seeds' steps divided among them) and over the whole run; a run
    without keep_best (its agent is its last policy) is left out."""
    tuning = load_script("tuning")
    exp = {"mode": "search", "timesteps": 1000, "env_ids": ["tss_gym/Libration-A-v0"],
           "algos": ["ppo"], "trial_seeds": [100, 101, 102],
           "trials": [{"steps": 3 * 1024}, {"steps": 512}]}
    data = tmp_path / "docs" / "data" / "tuning"
    data.mkdir(parents=True)
    (data / "s.json").write_text(json.dumps({"experiments": [exp]}))
    assert tuning.search_trial_steps(tmp_path) == {("Libration-A-v0", "ppo"): 1024}
    _write_run(tmp_path, "a", 0, [(0, 9.0), (512, 5.0), (1024, 6.0), (2048, 4.0), (3072, 4.5)])
    _write_run(tmp_path, "b", 1, [(0, 9.0), (1024, 3.0), (2048, 7.0)])
    _write_run(tmp_path, "c", 2, [(0, 1.0), (2048, 0.5)], keep_best=False)
    text = tuning.training_budget_text(tmp_path)
    (row,) = [line for line in text.splitlines() if line.startswith("| Libration-A-v0 | ppo |")]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2] == "0, 1"  # seed 2 ships its last policy: not a keep_best run
    assert cells[3] == "1,024" and cells[4] == "2,048 / 3,072"
    assert cells[5] == "5 / 3"  # seed 0's 4.0 comes after 1,024 steps
    assert cells[6] == "4 (2,048) / 3 (1,024)"
    assert cells[7] == "4 / 3.5"
    # ties keep the earlier checkpoint, as keep_best does
    assert tuning.best_within([{"steps": 0, "cost": 2.0}, {"steps": 9, "cost": 2.0}])["steps"] == 0


def test_the_runs_table_names_a_selection_rule_other_than_the_cost(tmp_path):
    """docs/benchmark.md's runs table: each run's selected step, and the rule when it is not
    keep_best's default (the lowest validation cost), which must match training's own names."""
    from agents.rl.training import KEEP_BEST_RULES
    bench = load_script("run_tables")
    assert bench.COST_RULE == KEEP_BEST_RULES["cost"]
    for seed, rule in ((0, "cost"), (1, "success")):
        run = {"env_id": "tss_gym/Suppression-C-v1", "algo": "ppo", "seed": seed,
               "num_timesteps": 4096, "cpu_s": 3600.0, "eval_cpu_s": 0.0,
               "selected": {"rule": KEEP_BEST_RULES[rule], "steps": 2048 * (seed + 1)}}
        path = tmp_path / "runs" / f"ppo_Suppression-C-v1_seed{seed}" / "run.json"
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps(run))
    (row,) = [line for line in bench.runs_compute_table(tmp_path).splitlines()
              if line.startswith("| Suppression-C-v1 | ppo |")]
    assert f"| 2k / 4k ({KEEP_BEST_RULES['success']}) | no cap | 2.00 |" in row


def test_the_runs_table_counts_the_capped_training_steps(tmp_path):
    """A run with a step cost cap shows its capped steps by seed and the cap; a run without one
    of the same row says so."""
    bench = load_script("run_tables")
    records = {0: {"cap": 1e5, "capped_steps": 0, "largest_capped_cost": 0.0},
               1: None, 2: {"cap": 1e5, "capped_steps": 1234, "largest_capped_cost": 1e11}}
    for seed, rec in records.items():
        run = {"env_id": "tss_gym/FullOrbit-A-v2", "algo": "ppo", "seed": seed,
               "num_timesteps": 4096, "cpu_s": 36.0, "eval_cpu_s": 0.0,
               **({"step_cost_cap": rec} if rec else {})}
        path = tmp_path / "runs" / f"ppo_FullOrbit-A-v2_seed{seed}" / "run.json"
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps(run))
    (row,) = [line for line in bench.runs_compute_table(tmp_path).splitlines()
              if line.startswith("| FullOrbit-A-v2 | ppo |")]
    assert "| 0 / no cap / 1,234 (cap 1e+05 per step) |" in row


def test_a_grid_chooses_nothing_and_shows_its_seeds_mean(tmp_path):
    """A grid (one setting on several seeds) is listed as a grid, names each trial's seed, and
    reports the seeds' mean and worst final cost and how many lie above SDRE-alpha's: no trial
    of it is "chosen"."""
    tuning = load_script("tuning")
    trials = [{"run": f"r{s}", "seed": s, "sampled": None, "status": "finished", "steps": 900,
               "cpu_s": 10.0, "validation_cost": c, "curve": None,
               "milestones": [{"milestone": 900, "steps": 900, "validation_cost": c,
                               "final": True}]}
              for s, c in ((100, 900.0), (101, 2932.0), (102, 880.0))]
    trials.append({"run": "r103", "seed": 103, "sampled": None, "status": "error", "steps": None,
                   "cpu_s": None, "validation_cost": None, "milestones": [], "error": "x"})
    exp = {"name": "tune_x", "mode": "grid", "env_ids": ["tss_gym/FullOrbit-A-v2"],
           "algos": ["ppo"], "seeds": [100, 101, 102, 103], "timesteps": 900,
           "validation_episodes": 2,
           "hyperparams": {"step_cost_cap": 1e5}, "trials": trials,
           "references": {"sdre_alpha": {"alpha": 0.0, "mean_cost": 1000.0, "costs": [1, 2]},
                          "pd": {"mean_cost": 950.0, "costs": [1, 2]}},
           "status_counts": {"finished": 3, "error": 1}, "total_steps": 2700,
           "total_cpu_s": 30.0, "chosen": None}
    text = tuning.experiment_text(exp)
    assert "(chosen)" not in text
    num = tuning._num
    assert (f"mean final cost {num(4712 / 3)}, worst {num(2932.0)}; 1 of 3 above SDRE-alpha's "
            "cost." in text)
    assert "grid: one setting on each of seeds 100, 101, 102, 103" in text
    rows = [line for line in text.splitlines() if line.startswith("| 1 ")]
    assert rows and rows[0].startswith("| 1 | 100 | finished |") and rows[0].endswith("| 900 |")
    data = tmp_path / "docs" / "data" / "tuning"
    data.mkdir(parents=True)
    (data / "g.json").write_text(json.dumps({"experiments": [exp]}))
    (row,) = [r for r in tuning.budget_rows(tmp_path) if r[0] == "FullOrbit-A-v2"]
    assert row[1] == "ppo grid (1 error, 3 finished; 900 env steps per trial; `step_cost_cap=100000.0`)"
    assert row[6] == f"mean validation cost {num(4712 / 3)} over 3 seeds"


def test_the_settings_table_lists_what_the_rows_trained_otherwise_than_the_yaml(tmp_path):
    """docs/benchmark.md's settings block: a run recorded with the yaml's settings (its env
    steps asked for by --timesteps counted as n_timesteps) adds
    nothing; a run whose learning rate differs is listed with both values."""
    from agents.rl.hyperparams import get_hyperparams
    bench = load_script("run_tables")
    env_id = "tss_gym/Libration-C-v0"
    hp = get_hyperparams(env_id, "ppo")
    for seed, lr in ((0, hp["learning_rate"]), (1, 1.0e-5)):
        run = {"env_id": env_id, "algo": "ppo", "seed": seed, "timesteps": hp["n_timesteps"],
               "hyperparams": {**hp, "n_timesteps": 900000, "learning_rate": lr}}
        path = tmp_path / "runs" / f"ppo_Libration-C-v0_seed{seed}" / "run.json"
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps(run))
    text = bench.settings_drift_table(tmp_path)
    rows = [line for line in text.splitlines() if line.startswith("| Libration-C-v0 |")]
    assert rows == [f"| Libration-C-v0 | ppo | `learning_rate` | {json.dumps(hp['learning_rate'])}"
                    f" / 1e-05 | {json.dumps(hp['learning_rate'])} |"]
    assert "1 of 1 (task, algo) groups" in text
    (tmp_path / "runs" / "ppo_Libration-C-v0_seed1" / "run.json").unlink()
    assert bench.settings_drift_table(tmp_path).startswith("Every one of the 1 (task, algo)")
