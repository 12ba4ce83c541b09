"""The Ray Tune sweep end to end: two tiny trials, then the same sweep again reuses them."""
import json
import os

import pytest

pytest.importorskip("ray.tune", reason="the sweep extra (ray[tune]) is not installed")

from agents.evaluation import seeds  # noqa: E402
from agents.rl.sweep import run_dir, run_trial, sweep  # noqa: E402

ENV = "tss_gym/Libration-A-v0"
KW = {"episode_steps": 12}
HP = {"n_envs": 8, "n_steps": 32, "batch_size": 64, "n_epochs": 1, "eval_freq": 0}


def test_tiny_sweep_runs_and_resumes(tmp_path):
    import ray
    try:
        recs = sweep([ENV], ["ppo"], [0, 1], tmp_path, timesteps=512, validation_episodes=2,
                     env_kwargs=KW, hyperparams=HP,
                     verbose=0)
        assert [r["seed"] for r in recs] == [0, 1]
        assert all(r["error"] is None and not r["reused"] for r in recs), recs
        for r in recs:
            run = run_dir(tmp_path, ENV, "ppo", r["seed"])
            val = json.loads((run / "validation.json").read_text())
            assert val["first_seed"] == seeds.VALIDATION.start and len(val["costs"]) == 2
            assert r["validation_cost"] == pytest.approx(sum(val["costs"]) / 2)
            assert (run / "run.json").exists() and r["num_timesteps"] >= 512
        stamps = {r["seed"]: (run_dir(tmp_path, ENV, "ppo", r["seed"]) / "run.json").stat().st_mtime_ns
                  for r in recs}
        again = sweep([ENV], ["ppo"], [0, 1], tmp_path, timesteps=512, validation_episodes=2,
                      env_kwargs=KW, hyperparams=HP,
                      verbose=0)
        # the finished trials are restored, not trained again
        assert [r["validation_cost"] for r in again] == [r["validation_cost"] for r in recs]
        for r in again:
            run = run_dir(tmp_path, ENV, "ppo", r["seed"])
            assert (run / "run.json").stat().st_mtime_ns == stamps[r["seed"]]
        # a trial started on a finished run (e.g. the sweep stopped before recording it)
        # reuses it and gives the same validation cost
        direct = run_trial({"env_id": ENV, "algo": "ppo", "seed": 1, "out": str(tmp_path),
                            "timesteps": 512, "validation_episodes": 2, "env_kwargs": KW,
                            "hyperparams": HP})
        assert direct["reused"] and direct["validation_cost"] == recs[1]["validation_cost"]
        assert json.loads((tmp_path / "sweep.json").read_text())["trials"][0]["seed"] == 0
        # the trials ran at this process's niceness, not Ray's worker default (where allowed)
        mine = os.getpriority(os.PRIO_PROCESS, 0)
        for r in recs:
            assert r["nice"] == mine if os.geteuid() == 0 else r["nice"] >= mine
        # another grid in the same directory is its own experiment: it trains its own trial, and
        # sweep.json keeps the first grid's trials beside it
        other = sweep([ENV], ["ppo"], [2], tmp_path, timesteps=512, validation_episodes=2,
                      env_kwargs=KW, hyperparams=HP, verbose=0)
        assert [(r["seed"], r["reused"]) for r in other] == [(2, False)]
        listed = json.loads((tmp_path / "sweep.json").read_text())["trials"]
        assert [r["seed"] for r in listed] == [0, 1, 2]
        assert listed[0]["validation_cost"] == recs[0]["validation_cost"]
    finally:
        ray.shutdown()


def test_sweep_rejects_seeds_outside_training():
    with pytest.raises(seeds.SeedRangeError):
        sweep([ENV], ["ppo"], [seeds.VALIDATION.start], "/nonexistent", timesteps=10)


def test_a_keep_best_trial_is_scored_as_the_policy_it_ships(tmp_path):
    """A trial of a keep_best run: its validation cost is the cost of the policy selected on the
    curve (the same validation starts), not of the last policy."""
    hp = {**HP, "eval_freq": 128, "eval_episodes": 2, "keep_best": True, "learning_rate": 3e-3}
    out = run_trial({"env_id": ENV, "algo": "ppo", "seed": 3, "out": str(tmp_path),
                     "timesteps": 1024, "validation_episodes": 2, "env_kwargs": KW,
                     "hyperparams": hp})
    run = json.loads((run_dir(tmp_path, ENV, "ppo", 3) / "run.json").read_text())
    low = min(p["cost"] for p in run["curve"])
    assert run["selected"]["cost"] == low and len(run["curve"]) >= 3
    assert out["validation_cost"] == pytest.approx(low, rel=1e-9)
    assert out["num_timesteps"] == run["num_timesteps"] >= 1024
