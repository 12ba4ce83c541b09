"""studies.benchmarks.time_to_sdre: the first curve point at a level (the docs' table), and runs
imported from a sweep."""
from __future__ import annotations

import json

from studies.benchmarks import time_to_sdre as tts
from tests._docs_scripts import load_script

tts_docs = load_script("time_to_sdre")  # the table of docs/agents.md

ENV = "tss_gym/Libration-C-v0"


def _sweep_run(tmp_path, eval_episodes=20):
    run = tmp_path / "runs" / "sac_Libration-C-v0_seed0"
    run.mkdir(parents=True)
    curve = [{"steps": 0, "learn_s": 0.0, "learn_cpu_s": 0.0, "cost": 600.0},
             {"steps": 10_000, "learn_s": 30.0, "learn_cpu_s": 20.0, "cost": 205.0},
             {"steps": 20_000, "learn_s": 60.0, "learn_cpu_s": 40.0, "cost": 199.0}]
    (run / "run.json").write_text(json.dumps({
        "curve": curve, "eval_episodes": eval_episodes, "wall_s": 61.0, "cpu_s": 41.0,
        "num_timesteps": 20_000, "n_envs": 8, "vec": "native", "eval_freq": 10_000,
        "hyperparams": {"algo_class": "TQC"}, "command": "python -m agents.sweep"}))


def test_first_reach_is_the_first_point_at_or_below():
    curve = [{"cost": 3.0}, {"cost": 2.0}, {"cost": 1.0}, {"cost": 2.0}]
    assert tts_docs.first_reach(curve, 2.0) is curve[1]
    assert tts_docs.first_reach(curve, 0.5) is None


def test_a_sweep_run_is_imported_with_its_class_and_marked(tmp_path):
    _sweep_run(tmp_path)
    assert tts.sweep_run(tmp_path, ENV, "sac", 1, 20) is None  # no such seed
    assert tts.sweep_run(tmp_path, ENV, "sac", 0, 10) is None  # other held-out episodes
    r = tts.sweep_run(tmp_path, ENV, "sac", 0, 20)
    assert r["algo_class"] == "TQC" and r["source"] == "sweep" and r["cpu_s"] == 41.0
    data = {"sdre": {ENV: {"cost": 200.0, "n_episodes": 20}}, "runs": {"sac|x|0": r},
            "settings": tts.read_json(tmp_path / "none.json")["settings"]}
    (row,) = [ln for ln in tts_docs.table(data).splitlines() if ln.startswith("| Libration-C-v0")]
    # SDRE 200: reached at 20k steps; within 2% (204) not yet at 10k (205)
    assert "| TQC (seed 0) |" in row and "60 s / 40 s CPU (20,000 steps)" in row
    assert row.count("60 s / 40 s CPU (20,000 steps)") == 2 and "| 61 s / 41 s CPU (20,000) |" in row
    assert row.endswith("| sweep / sweep |")


def test_the_seeds_table_counts_failed_runs_and_spreads_the_others():
    """Per (task, algorithm): a failed seed is named and counted among the seeds, the others'
    figures are their median [lowest, highest]."""
    def run(seed, costs):
        curve = [{"steps": 1000 * (i + 1), "learn_s": 10.0 * (i + 1), "cost": c}
                 for i, c in enumerate(costs)]
        return {"env_id": ENV, "algo": "ppo", "algo_class": "PPO", "seed": seed, "curve": curve,
                "wall_s": curve[-1]["learn_s"], "cpu_s": curve[-1]["learn_s"],
                "num_timesteps": curve[-1]["steps"]}
    data = {"sdre": {ENV: {"cost": 100.0}},
            "settings": {"within": 0.02, "eval_freq": {"ppo": 1000, "sac": 1000}},
            "runs": {"a": run(0, [300.0, 90.0]), "b": run(1, [300.0, 200.0, 80.0]),
                     "c": run(2, [150.0, 120.0]),
                     "d": {"env_id": ENV, "algo": "ppo", "algo_class": "PPO", "seed": 3,
                           "failed": "train.py exited with 1"}}}
    rows = [r for r in tts_docs.seeds_table(data).splitlines() if r.startswith("| Libration-C")]
    assert len(rows) == 1
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[2] == "0, 1, 2, 3 (failed: 3)"
    assert cells[4] == "0.900x [0.800x, 1.200x]"  # final costs 90, 80, 120 over 100
    assert cells[5] == "2 of 4"
    # reached at the 2nd point (20 s, 2,000 steps) and the 3rd (30 s, 3,000 steps)
    assert cells[6] == "25 [20, 30]" and cells[8] == "2,500 [2,000, 3,000]"
    every = tts_docs.table(data)
    assert "failed: train.py exited with 1" in every
