"""The benchmark protocol: training seeds enforced, test-seed evaluation into a CSV (the learned
runs, the baselines, MPC and the open-loop optimum on their first episodes), choices on validation
seeds only, and the report's tables with the optimality gap."""
from __future__ import annotations

import csv
import importlib.util
import json
import shutil

import gymnasium as gym
import numpy as np
import pytest
import torch

torch.set_num_threads(1)

import tss_gym  # noqa: E402,F401
from agents.benchmark import cli, episodes, store, tuning  # noqa: E402
from agents.benchmark import config as bconfig  # noqa: E402
from agents.benchmark import evaluate as bevaluate  # noqa: E402
from agents.benchmark import report as breport  # noqa: E402
from agents.evaluation import seeds  # noqa: E402
from agents.rl import training  # noqa: E402
from agents.rl.config import TrainConfig  # noqa: E402
from tests.docs_scripts import docs_script  # noqa: E402

docs_bench = docs_script("benchmark")


def bench_evaluate(*args, printer=print, **kwargs):
    """One benchmark evaluation of the :class:`BenchmarkConfig` of these arguments."""
    return bevaluate.evaluate(bconfig.BenchmarkConfig(*args, **kwargs), printer=printer)

ENV = "tss_gym/Libration-A-v0"
TASK = "Libration-A-v0"
TASK_KW = {"episode_steps": 40}  # the task evaluated (and trained) here: short episodes


def test_resume_into_validation_range_raises(monkeypatch, tmp_path):
    """A resumed run whose reset seeds reach the validation range raises before building envs."""
    n_envs = 8
    start = seeds.VALIDATION.start - 4  # copies 4..7 would reset from validation seeds
    monkeypatch.setattr(training, "read_checkpoint", lambda out: {"num_timesteps": start})

    def no_envs(*a, **k):
        raise AssertionError("envs built before the seed check")
    monkeypatch.setattr(training, "make_vec", no_envs)
    with pytest.raises(seeds.SeedRangeError, match="training range"):
        training.train(TrainConfig(ENV, "ppo", start + 1000, 0, tmp_path, n_envs=n_envs,
                                   resume=True), printer=lambda *a, **k: None)
    with pytest.raises(seeds.SeedRangeError):  # a fresh run from a seed at the range's end
        training.train(TrainConfig(ENV, "ppo", 1000, seeds.TRAINING.stop - 2, tmp_path / "b",
                                   n_envs=n_envs))


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    """A one-run sweep directory made by agents.sweep's trial (a PPO run of a few hundred steps)."""
    from agents.rl.sweep import run_trial
    out = tmp_path_factory.mktemp("sweep")
    run_trial({"env_id": ENV, "algo": "ppo", "seed": 0, "out": str(out), "timesteps": 256,
               "hyperparams": {"n_envs": 4, "n_steps": 32, "batch_size": 64, "n_epochs": 1,
                               "eval_freq": 0},
               "env_kwargs": TASK_KW, "validation_episodes": 3})
    return out


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


MPC_H = 10  # a short MPC horizon keeps the end-to-end evaluation fast


def test_evaluate_writes_rows_and_is_incremental(sweep_dir, tmp_path):
    out = tmp_path / "pre"
    n = 3
    solvers = {"optimal_episodes": 1, "mpc_episodes": 1, "mpc_horizon": MPC_H}
    if importlib.util.find_spec("casadi") is None:  # MPC and the optimum need the extra 'control'
        pytest.skip("casadi is not installed (extra 'control')")
    res = bench_evaluate(sweep_dir, out, n_episodes=n, validation_episodes=2,
                             grid=(0.0, 0.05), env_kwargs=TASK_KW, printer=lambda *a: None,
                             **solvers)
    rows = read_csv(out / "benchmark.csv")
    assert set(store.COLUMNS) <= set(rows[0])
    for col in ("task", "algo", "seed", "episode", "cost", "success", "terminated", "termination"):
        assert col in rows[0]
    algos = sorted({r["algo"] for r in rows})
    assert algos == sorted(bconfig.BASELINES + ("ppo", "mpc", "optimal"))
    assert len(rows) == n * (len(bconfig.BASELINES) + 1) + 2 == res["rows_added"]  # + ppo
    assert {int(r["episode_seed"]) for r in rows} == set(seeds.TEST.seeds(n))
    # the solver baselines: the first test episode only, seed -1
    opt, = [r for r in rows if r["algo"] == "optimal"]
    mpc, = [r for r in rows if r["algo"] == "mpc"]
    first = {r["algo"]: float(r["cost"]) for r in rows if r["episode"] == "0" and r["seed"] == "-1"}
    for r in (opt, mpc):
        assert (r["seed"], r["episode"], int(r["episode_seed"])) == ("-1", "0", seeds.TEST.start)
        assert r["terminated"] == "0" and int(r["steps"]) == TASK_KW["episode_steps"]
    # the optimum (never worse than its SDRE warm-start candidate) is below every baseline on
    # its episode, and its row is the env's replay of its actions
    assert opt["solver_status"] in ("optimal", "acceptable") or \
        opt["solver_status"].startswith("warm start kept")
    assert float(opt["cost"]) <= min(first.values())
    assert opt["warm_start"] and int(opt["solver_iterations"]) >= 1 and float(opt["solver_s"]) > 0
    # MPC: every decision is counted in exactly one outcome, a fallback being a failure
    assert int(mpc["mpc_horizon"]) == MPC_H
    n_dec = sum(int(mpc[f"mpc_{k}"]) for k in ("solved", "acceptable", "failed"))
    assert n_dec == int(mpc["steps"])
    assert int(mpc["mpc_failed"]) == int(mpc["mpc_fallback_shift"]) + int(mpc["mpc_fallback_sdre"])
    for r in rows:
        assert int(r["seed"]) == (0 if r["algo"] == "ppo" else -1)
        assert (r["termination"] == "") == (r["terminated"] == "0")
        if r["algo"].startswith("sdre"):  # every decision counted in exactly one route
            assert sum(int(r[f"route_{k}"]) for k in store.ROUTE_NAMES) == int(r["steps"])
    tuned = {r["sdre_alpha"] for r in rows if r["algo"] == "sdre_tuned"}
    tuning = json.loads((out / "sdre_tuning.json").read_text())[TASK]
    assert tuned == {str(tuning["chosen_alpha_per_s"])}
    assert [p["alpha_omega0"] for p in tuning["points"]] == [0.0, 0.05]
    # the same episodes, the same numbers: the zero and SDRE rows of alpha 0 are deterministic
    again = episodes.play_test_episodes(episodes.make_policy("sdre", ENV, TASK_KW), ENV, n, TASK_KW)
    assert [r["cost"] for r in again] == [float(r["cost"]) for r in rows if r["algo"] == "sdre"]
    # rerun: nothing new
    res2 = bench_evaluate(sweep_dir, out, n_episodes=n, validation_episodes=2,
                              grid=(0.0, 0.05), env_kwargs=TASK_KW, printer=lambda *a: None,
                              **solvers)
    assert res2["rows_added"] == 0 and len(read_csv(out / "benchmark.csv")) == len(rows)
    # the solver baselines are incremental per episode: N = 2 adds the second episode only
    res3 = bench_evaluate(sweep_dir, out, n_episodes=n, validation_episodes=2,
                              grid=(0.0, 0.05), env_kwargs=TASK_KW, printer=lambda *a: None,
                              **{**solvers, "optimal_episodes": 2, "mpc_episodes": 0})
    assert res3["rows_added"] == 1
    new, = read_csv(out / "benchmark.csv")[len(rows):]
    assert (new["algo"], new["episode"], int(new["episode_seed"])) == (
        "optimal", "1", seeds.TEST.start + 1)
    # MPC restricted to another task: no MPC row added here (the horizon is not even checked)
    res4 = bench_evaluate(sweep_dir, out, n_episodes=n, validation_episodes=2,
                              grid=(0.0, 0.05), env_kwargs=TASK_KW, printer=lambda *a: None,
                              **{**solvers, "mpc_episodes": 2, "mpc_horizon": MPC_H + 1,
                                 "mpc_tasks": ["tss_gym/FullOrbit-A-v0"]})
    assert res4["rows_added"] == 0
    # another MPC horizon than the rows' is refused, not mixed
    with pytest.raises(ValueError, match="mpc rows"):
        bench_evaluate(sweep_dir, out, n_episodes=n, validation_episodes=2, grid=(0.0, 0.05),
                           env_kwargs=TASK_KW, printer=lambda *a: None,
                           **{**solvers, "mpc_horizon": MPC_H + 1})
    # another grid whose choice differs from the rows already written: refused, not mixed
    other = 0.05 if tuning["chosen_alpha_omega0"] == 0.0 else 0.0
    with pytest.raises(ValueError, match="sdre_tuned rows"):
        bench_evaluate(sweep_dir, out, n_episodes=n, validation_episodes=2, grid=(other,),
                           env_kwargs=TASK_KW, printer=lambda *a: None)


def _two_seed_sweep(sweep_dir, tmp_path, seed1_minus_seed0: float):
    """A copy of the one-run sweep with a second run, seed 1, whose validation cost is seed 0's
    plus ``seed1_minus_seed0``: (sweep, seed 0's run dir, seed 1's, seed 1's record, seed 0's
    validation cost)."""
    sweep = tmp_path / "sweep"
    shutil.copytree(sweep_dir, sweep)
    src = next((sweep / "runs").iterdir())
    dst = src.with_name(src.name.replace("seed0", "seed1"))
    shutil.copytree(src, dst)
    info = json.loads((dst / "run.json").read_text())
    (dst / "run.json").write_text(json.dumps({**info, "seed": 1}))
    val0 = json.loads((src / "validation.json").read_text())["validation_cost"]
    (dst / "validation.json").write_text(json.dumps({"validation_cost": val0 + seed1_minus_seed0}))
    return sweep, src, dst, info, val0


def test_pick_uses_validation_never_test_rows(sweep_dir, tmp_path):
    """Two runs: seed 1 better on test rows, seed 0 better on validation: seed 0 is picked."""
    sweep, src, _, info, _ = _two_seed_sweep(sweep_dir, tmp_path, 1.0)
    out = tmp_path / "pre"
    out.mkdir()
    # test rows already in the CSV (so not re-evaluated) in which seed 1 is far better
    store.append_rows(out / "benchmark.csv", [
        {"task": TASK, "algo": a, "seed": s, "episode": 0, "cost": c, "success": 0,
         "terminated": 0, "termination": ""}
        for a, s, c in [("ppo", 0, 100.0), ("ppo", 1, 1.0)] + [(b, -1, 50.0)
                                                               for b in bconfig.BASELINES]])
    (out / "sdre_tuning.json").write_text(json.dumps({TASK: {
        "grid_omega0": [0.0], "validation_episodes": 2, "chosen_alpha_per_s": 0.0,
        "chosen_alpha_omega0": 0.0, "points": []}}))
    res = bench_evaluate(sweep, out, n_episodes=1, validation_episodes=2, grid=(0.0,),
                             env_kwargs=TASK_KW, ship=True, printer=lambda *a: None,
                             optimal_episodes=0, mpc_episodes=0)
    assert res["rows_added"] == 0
    assert res["picks"][f"ppo_{TASK}"]["seed"] == 0
    shipped = out / f"ppo_{TASK}.zip"
    assert shipped.read_bytes() == (src / info["model"]).read_bytes()
    assert json.loads((out / f"ppo_{TASK}.json").read_text())["seed"] == 0
    assert sorted(p.name for p in (out / "seeds").iterdir()) == [f"ppo_{TASK}_seed0.zip",
                                                                 f"ppo_{TASK}_seed1.zip"]


def test_ship_command_ships_the_validation_pick_only(sweep_dir, tmp_path):
    """``python -m agents.benchmark ship``: the run of the lowest validation cost (seed 1 here)
    goes to DEST/<algo>_<Task>.zip byte for byte with its record; no seed copies, and a sweep
    without scored runs is an error naming the flag."""
    from agents.benchmark.cli import main
    sweep, _, dst, info, val0 = _two_seed_sweep(sweep_dir, tmp_path, -1.0)
    (dst / info["model"]).write_bytes((dst / info["model"]).read_bytes() + b"\0")  # tell apart
    dest = tmp_path / "shipped"
    assert main(["ship", "--sweep", str(sweep), "--dest", str(dest)]) == 0
    assert (dest / f"ppo_{TASK}.zip").read_bytes() == (dst / info["model"]).read_bytes()
    record = json.loads((dest / f"ppo_{TASK}.json").read_text())
    assert (record["seed"], record["picked_on"]) == (1, "validation")
    assert record["validation_cost_per_seed"] == {"0": val0, "1": val0 - 1.0}
    assert not (dest / "seeds").exists()
    from agents.pretrained.manifest import verify
    verify(dest / f"ppo_{TASK}.zip", dest)
    verify(dest / f"ppo_{TASK}.json", dest)  # the completed record, not the one ship_run wrote
    empty = tmp_path / "empty"
    (empty / "runs").mkdir(parents=True)
    with pytest.raises(SystemExit, match="--sweep"):
        main(["ship", "--sweep", str(empty), "--dest", str(dest)])


def test_tuned_alpha_chosen_on_validation_seeds_only(monkeypatch):
    seen = []

    def fake_heldout(policy, env_id, n, first, env_kwargs=None):
        seen.extend(range(first, first + n))
        k = policy.alpha / policy.task.omega0
        return np.full(n, 1.0 + abs(k - 0.1))  # best at 0.1 omega0

    monkeypatch.setattr(episodes, "heldout_costs", fake_heldout)
    tk = tuning.tune_sdre_alpha(ENV, grid=(0.0, 0.05, 0.1, 0.2), n_episodes=4,
                                   env_kwargs=TASK_KW)
    assert seen and all(s in seeds.VALIDATION for s in seen)
    assert tk["chosen_alpha_omega0"] == 0.1
    assert [p["validation_cost"] for p in tk["points"]] == pytest.approx([1.1, 1.05, 1.0, 1.1])


def test_report_on_small_csv(tmp_path):
    rows = []
    rng = np.random.default_rng(0)
    for task in ("A-v0", "B-v0"):
        base = {"zero": 100.0, "sdre_tuned": 20.0, "pd": 100.0, "sdre": 30.0}
        for algo, c in base.items():
            rows += [{"task": task, "algo": algo, "seed": -1, "episode": e, "cost": c,
                      "success": int(algo.startswith("sdre")), "terminated": 0,
                      "termination": "", "sdre_alpha": 0.0 if algo.startswith("sdre") else None,
                      "route_sign": 5 if algo.startswith("sdre") else None}
                     for e in range(4)]
        for s in range(3):
            rows += [{"task": task, "algo": "ppo", "seed": s, "episode": e,
                      "cost": 10.0 + rng.uniform(), "success": 1, "terminated": 0,
                      "termination": ""} for e in range(4)]
    csv_path = tmp_path / "b.csv"
    store.append_rows(csv_path, rows)
    root = tmp_path / "repo"
    (root / "docs").mkdir(parents=True)
    page = root / "docs" / "benchmark.md"
    page.write_text("intro\n" + "".join(f"<!-- BEGIN {b} -->\n<!-- END {b} -->\n" for b in
                                        ("benchmark-tasks", "benchmark-same-episodes",
                                         "benchmark-aggregate", "benchmark-sdre",
                                         "benchmark-solvers", "benchmark-mpc-protocol"))
                    + "outro\n")
    fig = tmp_path / "profile.png"
    rep = docs_bench.report(csv_path, n_boot=200, figure=fig)
    assert fig.stat().st_size > 0
    lines = [ln for ln in rep["per_task"].splitlines() if ln.startswith("|")]
    assert len(lines) == 2 + 2 * 5  # header + 5 policies x 2 tasks
    ppo = [ln for ln in lines if "| ppo |" in ln]
    # 3 runs of 4 episodes, P(better) 1 on every pair, no optimum in this CSV: no gap
    assert all("| 3 | 4 |" in ln and "| 100% |" in ln
               and ln.endswith("| 1.00 [1.00, 1.00] | - | - |") for ln in ppo)
    agg = {ln.split("|")[1].strip(): ln for ln in rep["aggregate"].splitlines()[2:] if "|" in ln}
    # pd costs what zero torque costs: normalised score 0; sdre: (100 - 30) / 80
    # (one deterministic run each: no interval); ppo: 3 seeds, an interval
    assert agg["pd"].split("|")[3].strip() == "0"
    assert agg["sdre"].split("|")[3].strip() == f"{70 / 80:.4g}"
    assert "[" in agg["ppo"].split("|")[3]
    assert "sdre_tuned" not in agg and "zero" not in agg
    assert rep["routes"].count("| 20 |") == 4  # 5 decisions x 4 episodes, per task and SDRE row
    docs_bench.write_docs(rep, None, "cmd", root=root)
    text = page.read_text()
    assert text.startswith("intro\n") and text.endswith("outro\n") and "| ppo |" in text


def _row(task, algo, seed, episode, cost, **kw):
    return {"task": task, "algo": algo, "seed": seed, "episode": episode,
            "episode_seed": seeds.TEST.start + episode, "cost": cost, "success": 0,
            "terminated": 0, "termination": "", **kw}


def test_optimality_gap_on_synthetic_rows(tmp_path):
    """The gap is the mean of (cost - optimal) / optimal over the episodes with an optimum only:
    the optimum's own gap is 0, a policy costing twice the optimum has gap 1, the episodes
    without an optimum (here far costlier) do not enter, a policy with none has no gap."""
    t = "T-v0"
    rows = [_row(t, "optimal", -1, e, c) for e, c in ((0, 10.0), (1, 40.0))]
    rows += [_row(t, "zero", -1, e, c) for e, c in enumerate((100.0, 100.0, 100.0, 100.0))]
    rows += [_row(t, "sdre_tuned", -1, e, c, sdre_alpha=0.0)
             for e, c in enumerate((20.0, 80.0, 1e3, 1e3))]
    # two runs: seed 0 at 1.5 x the optimum, seed 1 at it: mean gap 0.25 over 4 pairs
    rows += [_row(t, "ppo", 0, e, c) for e, c in enumerate((15.0, 60.0, 5.0, 5.0))]
    rows += [_row(t, "ppo", 1, e, c) for e, c in enumerate((10.0, 40.0, 5.0, 5.0))]
    rows += [_row(t, "mpc", -1, e, 30.0) for e in (2, 3)]  # no episode with an optimum
    gaps = breport.optimality_gaps(rows)
    assert gaps[(t, "optimal")]["gap"] == 0.0
    assert gaps[(t, "sdre_tuned")]["gap"] == pytest.approx(1.0, rel=1e-15)
    assert gaps[(t, "sdre_tuned")]["episodes"] == 2 and gaps[(t, "sdre_tuned")]["pairs"] == 2
    assert gaps[(t, "sdre_tuned")]["optimal"] == pytest.approx(25.0, rel=1e-15)
    assert gaps[(t, "ppo")]["gap"] == pytest.approx(0.25, rel=1e-15)
    assert (gaps[(t, "ppo")]["episodes"], gaps[(t, "ppo")]["pairs"]) == (2, 4)
    assert gaps[(t, "zero")]["gap"] == pytest.approx((9.0 + 1.5) / 2, rel=1e-15)
    assert (t, "mpc") not in gaps
    # the report: one row per policy with its episodes, the optimum's mean and the gap
    csv_path = tmp_path / "g.csv"
    store.append_rows(csv_path, rows)
    rep = docs_bench.report(csv_path, n_boot=50)
    by = {ln.split("|")[2].strip(): [c.strip() for c in ln.split("|")[1:-1]]
          for ln in rep["per_task"].splitlines() if ln.startswith(f"| {t} |")}
    assert list(by) == ["zero", "sdre_tuned", "mpc", "ppo", "optimal"]  # MPC beside SDRE
    assert by["sdre_tuned"][-2:] == ["25", "100.0% (2)"]
    assert by["ppo"][-1] == "25.0% (2)" and by["optimal"][-1] == "0.0% (2)"
    assert by["mpc"][-2:] == ["-", "-"] and by["mpc"][3] == "2"  # 2 episodes per run
    # P(better than tuned SDRE) on the policy's own episodes: mpc (30) vs SDRE's 1e3 there
    assert by["mpc"][7] == "1.00 [1.00, 1.00]"
    # normalised score on the same episodes: mpc's (100 - 30) / (100 - 1e3) < 0 on episodes 2-3
    agg = {ln.split("|")[1].strip(): ln for ln in rep["aggregate"].splitlines()[2:] if "|" in ln}
    assert agg["mpc"].split("|")[3].strip() == f"{(100 - 30) / (100 - 1e3):.4g}"
    assert agg["optimal"].split("|")[3].strip() == f"{(100 - 25) / (100 - 50):.4g}"


def test_old_csv_without_solver_columns_loads_and_is_extended(tmp_path):
    """A CSV written before the solver columns existed: read as before, and appending a row
    with them rewrites its header (old rows keep their values, the new columns empty)."""
    old_cols = store.COLUMNS[:store.COLUMNS.index("solver_status")]
    p = tmp_path / "old.csv"
    with p.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=old_cols)
        w.writeheader()
        w.writerow({k: "" for k in old_cols} | _row(TASK, "sdre", -1, 0, 7.5, route_sign=3))
    old = store.read_rows(p)
    assert old[0]["cost"] == "7.5" and "mpc_horizon" not in old[0]
    assert breport.optimality_gaps(old) == {}
    store.append_rows(p, [_row(TASK, "mpc", -1, 0, 5.0, mpc_horizon=30, mpc_solved=40)])
    rows = read_csv(p)
    assert list(rows[0]) == list(store.COLUMNS)
    assert rows[0]["cost"] == "7.5" and rows[0]["route_sign"] == "3" and rows[0]["mpc_horizon"] == ""
    assert rows[1]["mpc_horizon"] == "30" and rows[1]["mpc_solved"] == "40"
    bad = tmp_path / "bad.csv"  # a file of another layout is refused, not mixed
    bad.write_text("task,cost\nx,1\n")
    with pytest.raises(ValueError, match="prefix"):
        store.append_rows(bad, [_row(TASK, "mpc", -1, 0, 5.0)])


def test_cli_solver_options(monkeypatch):
    seen = {}

    def fake_evaluate(config, printer=print):
        keys = ("optimal_episodes", "mpc_episodes", "mpc_horizon", "mpc_tasks", "ship_seeds",
                "mpc_validation_episodes")
        seen.update(args=(config.sweep_dir,), kwargs={k: getattr(config, k) for k in keys})
        return {"rows_added": 0, "wall_s": 0.0}
    monkeypatch.setattr(cli, "evaluate", fake_evaluate)
    cli.main(["evaluate", "--sweep", "s", "--optimal-episodes", "2", "--mpc-episodes", "0",
                    "--mpc-horizon", "12"])
    assert seen["kwargs"] == {"optimal_episodes": 2, "mpc_episodes": 0, "mpc_horizon": 12,
                              "mpc_tasks": None, "ship_seeds": False,
                              "mpc_validation_episodes": bconfig.DEFAULT_MPC_VALIDATION_EPISODES}
    cli.main(["evaluate", "--sweep", "s", "--mpc-tasks", "Libration-A-v0"])
    assert seen["kwargs"] == {"optimal_episodes": bconfig.DEFAULT_OPTIMAL_EPISODES,
                              "mpc_episodes": bconfig.DEFAULT_MPC_EPISODES,
                              "mpc_horizon": bconfig.DEFAULT_MPC_HORIZON,
                              "mpc_tasks": ["Libration-A-v0"], "ship_seeds": False,
                              "mpc_validation_episodes": bconfig.DEFAULT_MPC_VALIDATION_EPISODES}
    cli.main(["evaluate", "--sweep", "s", "--mpc-horizon", "20", "40",
                    "--mpc-validation-episodes", "3"])
    assert seen["kwargs"]["mpc_horizon"] == (20, 40)
    assert seen["kwargs"]["mpc_validation_episodes"] == 3
    with pytest.raises(ValueError, match="optimal_episodes"):
        bevaluate._check_count("optimal_episodes", -1, 5)
    assert bevaluate._check_count("mpc_episodes", 9, 5) == 5  # at most the test episodes


def test_headline_on_synthetic_rows(tmp_path):
    """The README's headline: the runs' mean with its interval, PD's and tuned SDRE's means over
    every test episode; MPC and the optimum only in the tables on their own episodes, where
    every policy's mean and gap are over exactly those episodes."""
    t = "T-v0"
    rows = [_row(t, "optimal", -1, e, 10.0) for e in (0, 1)]
    rows += [_row(t, "sdre_tuned", -1, e, c, sdre_alpha=0.0)
             for e, c in enumerate((20.0, 20.0, 100.0, 100.0))]
    rows += [_row(t, "pd", -1, e, 30.0) for e in range(4)]
    rows += [_row(t, "ppo", s, e, c) for s, c in ((0, 15.0), (1, 10.0), (2, 20.0))
             for e in range(4)]
    rows += [_row(t, "mpc", -1, 0, 12.0, mpc_horizon=60)]
    csv_path = tmp_path / "h.csv"
    store.append_rows(csv_path, rows)
    text = docs_bench.headline(csv_path, n_boot=200)
    tables = text.split("\n\n")
    head = [c.strip() for c in tables[0].splitlines()[0].split("|")[1:-1]]
    assert head == ["task", "PPO (runs)", "PD", "tuned SDRE"]  # no MPC, no optimum beside them
    (line,) = [ln for ln in tables[0].splitlines() if ln.startswith(f"| {t} |")]
    cells = [c.strip() for c in line.split("|")[1:-1]]
    assert cells[1].startswith("15 [") and cells[1].endswith("(3)")  # mean of 15, 10, 20
    assert cells[2] == "30" and cells[3] == "60"  # tuned SDRE over all 4 episodes
    assert "all 4 test episodes" in text and "PD on 1 of 1 tasks" in text
    on_opt = text.split("On the optimum's episodes:")[1].split("On MPC's episodes:")[0]
    (line,) = [ln for ln in on_opt.splitlines() if ln.startswith(f"| {t} |")]
    cells = [c.strip() for c in line.split("|")[1:-1]]
    # episodes 0-1 only: tuned SDRE 20 there (not its 60 over all four), its gap +100%
    assert cells[1] == "2" and cells[3] == "20 (+100%)" and cells[-1] == "10"
    assert cells[4] == "15 (+50%)"  # ppo: (15-10)/10 averaged
    on_mpc = text.split("On MPC's episodes:")[1]
    (line,) = [ln for ln in on_mpc.splitlines() if ln.startswith(f"| {t} |")]
    cells = [c.strip() for c in line.split("|")[1:-1]]
    assert cells[1:3] == ["1", "60"]  # one episode, MPC's horizon
    assert "12 (+20%)" in cells and "20 (+100%)" in cells


def test_headline_of_the_current_benchmark(tmp_path):
    """With tuned PD rows the PD column is the tuned law's; a learner equal to tuned SDRE to
    float32 rounding counts as equal, not below; a guided learner's base class is not named as
    a successor; a learner missing on a task is counted under the table."""
    rows = []
    for t in ("T-v1", "U-v1"):
        rows += [_row(t, "sdre_tuned", -1, e, 100.0, sdre_alpha=0.0) for e in range(2)]
        rows += [_row(t, "pd", -1, e, 300.0) for e in range(2)]
        rows += [_row(t, "pd_tuned", -1, e, 90.0) for e in range(2)]
        rows += [_row(t, "ppo", s, e, 80.0 + s) for s in range(2) for e in range(2)]
    rows += [_row("T-v1", "ppo_residual", s, e, 100.0 - 1e-4, algo_class="PPO")
             for s in range(2) for e in range(2)]
    csv_path = tmp_path / "g.csv"
    store.append_rows(csv_path, rows)
    text = docs_bench.headline(csv_path, n_boot=50)
    head = [c.strip() for c in text.splitlines()[0].split("|")[1:-1]]
    assert head == ["task", "PPO (runs)", "PPO residual on SDRE (runs)", "tuned PD", "tuned SDRE"]
    (line,) = [ln for ln in text.splitlines() if ln.startswith("| T-v1 |")]
    cells = [c.strip() for c in line.split("|")[1:-1]]
    assert cells[2].endswith("(2)") and "(PPO)" not in line and cells[3] == "90"
    assert "PPO residual on SDRE on 0 of 1 tasks (1 equal to it)" in text
    assert "tuned PD on 2 of 2 tasks" in text and "PPO on 2 of 2 tasks" in text
    assert "-: no rows on that task (PPO residual on SDRE on 1 of 2 tasks)" in text


def test_a_successor_class_is_named_beside_its_algo(tmp_path):
    """Runs of a task whose sac entry trains TQC are labelled ``sac (TQC)``; SAC runs, and rows
    written before the class column (blank), keep the plain name."""
    rows = [_row("T-v0", "sdre_tuned", -1, e, 20.0, sdre_alpha=0.0) for e in range(2)]
    rows += [_row("T-v0", "sac", s, e, 10.0 + s, algo_class="TQC") for s in range(2)
             for e in range(2)]
    rows += [_row("U-v0", "sac", s, e, 10.0 + s, algo_class="SAC") for s in range(2)
             for e in range(2)]
    rows += [_row("U-v0", "ppo", s, e, 10.0 + s) for s in range(2) for e in range(2)]
    csv_path = tmp_path / "c.csv"
    store.append_rows(csv_path, rows)
    assert breport.policy_labels(store.read_rows(csv_path)) == {("T-v0", "sac"): "sac (TQC)"}
    rep = docs_bench.report(csv_path, n_boot=50)
    assert "| T-v0 | sac (TQC) |" in rep["per_task"] and "| U-v0 | sac |" in rep["per_task"]
    text = docs_bench.headline(csv_path, n_boot=50).splitlines()
    col = [c.strip() for c in text[0].split("|")].index("SAC (runs)")
    (line,) = [ln for ln in text if ln.startswith("| T-v0 |")]
    assert line.split("|")[col].strip().endswith("(2) (TQC)")


def test_mpc_horizon_is_chosen_on_validation_episodes(monkeypatch, tmp_path):
    """tune_mpc_horizon plays validation seeds only, keeps every point, chooses the lowest cost,
    and resumes from a saved result without playing the saved points again."""
    pytest.importorskip("casadi", reason="casadi is not installed (extra 'control')")
    from agents.benchmark import tuning as tuning_module  # where the tuning finds rollout
    played = []
    real = tuning_module.rollout

    def spy(policy, env, seed, record=False):
        if hasattr(policy, "horizon"):  # the MPC's (SDRE's yardstick rollouts aside)
            played.append((policy.horizon, int(seed)))
        return real(policy, env, seed, record)
    monkeypatch.setattr(tuning_module, "rollout", spy)
    saved = []
    kw = {"episode_steps": 6}
    res = tuning.tune_mpc_horizon(ENV, (3, 6), 2, kw, save=saved.append)
    assert played == [(h, seeds.VALIDATION.start + i) for h in (3, 6) for i in range(2)]
    assert [p["horizon"] for p in res["points"]] == [3, 6]
    costs = {p["horizon"]: p["validation_cost"] for p in res["points"]}
    assert res["chosen_horizon"] == min(costs, key=lambda h: (costs[h], h))
    from agents.control.baselines import make_sdre
    env = gym.make(ENV, **kw)
    sdre = [tuning_module.rollout(make_sdre(env), env, seeds.VALIDATION.start + i)["cost"]
            for i in range(2)]
    assert res["sdre_validation_cost"] == pytest.approx(np.mean(sdre), rel=1e-12)
    played.clear()
    for p in res["points"]:
        assert p["decisions"] == 2 * kw["episode_steps"] == p["solved"] + p["acceptable"] + p["failed"]
        assert p["validation_cost"] == pytest.approx(np.mean(p["costs"]), rel=1e-12)
    # saved after every point; the first save has no choice yet
    assert len(saved) == 2 and "chosen_horizon" not in saved[0]
    played.clear()
    again = tuning.tune_mpc_horizon(ENV, (3, 6), 2, kw, previous=saved[0])
    assert played == [(6, seeds.VALIDATION.start), (6, seeds.VALIDATION.start + 1)]
    assert again["points"][0] == res["points"][0]
    assert again["points"][1]["costs"] == res["points"][1]["costs"]  # deterministic
    played.clear()  # another episode count is another tuning: nothing kept
    tuning.tune_mpc_horizon(ENV, (3,), 1, kw, previous=res)
    assert played == [(3, seeds.VALIDATION.start)]
    from agents.control.mpc.mpc import MPCPolicy
    assert all(p["rules"] == MPCPolicy.RULES for p in res["points"])
    monkeypatch.setattr(MPCPolicy, "RULES", MPCPolicy.RULES + 1)  # another formulation
    played.clear()
    tuning.tune_mpc_horizon(ENV, (3,), 2, kw, previous=res)
    assert played == [(3, seeds.VALIDATION.start), (3, seeds.VALIDATION.start + 1)]


def test_evaluate_runs_mpc_at_the_validated_horizon(sweep_dir, tmp_path, monkeypatch):
    pytest.importorskip("casadi", reason="casadi is not installed (extra 'control')")
    out = tmp_path / "pre"
    bench_evaluate(sweep_dir, out, n_episodes=1, validation_episodes=2, grid=(0.0,),
                       env_kwargs=TASK_KW, printer=lambda *a: None, optimal_episodes=0,
                       mpc_episodes=1, mpc_horizon=(8, 4), mpc_validation_episodes=1)
    tuning = json.loads((out / "mpc_tuning.json").read_text())[TASK]
    assert tuning["horizons"] == [4, 8] and tuning["validation_episodes"] == 1
    assert tuning["first_validation_seed"] == seeds.VALIDATION.start
    mpc, = [r for r in read_csv(out / "benchmark.csv") if r["algo"] == "mpc"]
    assert int(mpc["mpc_horizon"]) == tuning["chosen_horizon"]
    assert mpc["mpc_climber_brake"] == ""  # Libration's climber is not a state
    assert int(mpc["episode_seed"]) == seeds.TEST.start
    from agents.control.mpc.mpc import MPCPolicy
    assert int(mpc["mpc_rules"]) == MPCPolicy.RULES
    # rows of another formulation of the horizon problem are refused, not mixed
    monkeypatch.setattr(MPCPolicy, "RULES", MPCPolicy.RULES + 1)
    with pytest.raises(ValueError, match="mpc rows"):
        bench_evaluate(sweep_dir, out, n_episodes=1, validation_episodes=2, grid=(0.0,),
                           env_kwargs=TASK_KW, printer=lambda *a: None, optimal_episodes=0,
                           mpc_episodes=1, mpc_horizon=tuning["chosen_horizon"])


def test_tune_mpc_cli_merges_tasks_into_one_file(monkeypatch, tmp_path):
    """``tune-mpc`` saves each task's tuning into OUT/mpc_tuning.json beside the others (as
    evaluations of other tasks running beside it do), resuming from the task's saved entry."""
    calls = []

    def fake(env_id, horizons, n_episodes, env_kwargs, previous=None, save=None, printer=None):
        calls.append((env_id, tuple(horizons), n_episodes, previous))
        res = {"env_id": env_id, "horizons": list(horizons), "points": [
            {"horizon": h, "validation_cost": float(h), "validation_episodes": n_episodes}
            for h in horizons], "chosen_horizon": min(horizons)}
        save(res)
        return res
    monkeypatch.setattr(tuning, "tune_mpc_horizon", fake)
    out = tmp_path / "pre"
    cli.main(["tune-mpc", "--env", "tss_gym/Libration-A-v0", "tss_gym/Libration-C-v0",
                    "--out", str(out), "--mpc-horizon", "7", "3", "--mpc-validation-episodes", "2"])
    saved = json.loads((out / "mpc_tuning.json").read_text())
    assert sorted(saved) == ["Libration-A-v0", "Libration-C-v0"]
    assert saved["Libration-C-v0"]["chosen_horizon"] == 3
    assert [c[:3] for c in calls] == [("tss_gym/Libration-A-v0", (7, 3), 2),
                                      ("tss_gym/Libration-C-v0", (7, 3), 2)]
    assert calls[0][3] is None
    cli.main(["tune-mpc", "--env", "tss_gym/Libration-A-v0", "--out", str(out)])
    assert calls[-1][3] == saved["Libration-A-v0"]  # resumed from its own entry
    assert sorted(json.loads((out / "mpc_tuning.json").read_text())) == sorted(saved)


def test_remove_rows_of_one_task_and_policy(tmp_path):
    p = tmp_path / "b.csv"
    store.append_rows(p, [_row(TASK, "mpc", -1, 0, 5.0, mpc_horizon=30),
                              _row(TASK, "sdre", -1, 0, 6.0),
                              _row("Libration-C-v0", "mpc", -1, 0, 7.0, mpc_horizon=30)])
    assert cli.main(["remove", "--csv", str(p), "--task", ENV, "--algo", "mpc"]) == 0
    rows = read_csv(p)
    assert [(r["task"], r["algo"]) for r in rows] == [(TASK, "sdre"), ("Libration-C-v0", "mpc")]
    assert list(rows[0]) == store.COLUMNS and rows[1]["mpc_horizon"] == "30"
    assert store.remove_rows(p, TASK, "mpc") == 0


def test_untrained_learners_are_the_ones_whose_every_run_ships_step_0(tmp_path):
    """docs/benchmark.md leaves out of the best learners the (task, algo) whose runs all selected
    their untrained policy; one run that moved keeps the learner in."""
    for name, algo, step in (("a0", "ppo_residual", 0), ("a1", "ppo_residual", 0),
                             ("b0", "ppo", 0), ("b1", "ppo", 65536), ("c0", "sac", None)):
        run = tmp_path / "runs" / name
        run.mkdir(parents=True)
        sel = {} if step is None else {"selected": {"steps": step}}
        (run / "run.json").write_text(json.dumps({"env_id": "tss_gym/T-v1", "algo": algo, **sel}))
    assert docs_bench.untrained_learners(tmp_path) == {("T-v1", "ppo_residual")}
