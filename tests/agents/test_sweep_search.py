"""The sweep's search mode: pruning at milestones (ASHA on env steps), resuming after the driver
is killed (no finished trial retrained, the searcher's state kept), the committable summary and
its docs page."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("ray.tune", reason="the sweep extra (ray[tune]) is not installed")

from agents.evaluation import seeds  # noqa: E402
from agents.rl.hyperparams import parse_kv  # noqa: E402
from agents.rl.sweep import (SEARCH_SPACES, incumbent_point, main as sweep_main,  # noqa: E402
                             search_milestones)
from tests._docs_scripts import load_script  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV = "tss_gym/Libration-A-v0"
STEPS = 2048
#: a tiny search: 3 trials of 2,048 steps (64 steps a rollout), milestones at 512 and 1,024 steps
SEARCH = ["--env", ENV, "--algo", "ppo", "--seeds", "0", "--search", "optuna", "--samples", "3",
          "--timesteps", str(STEPS), "--validation-episodes", "2", "--prune-grace", "512",
          "--prune-factor", "2", "--max-concurrent", "2", "--env-kwargs", "episode_steps=12",
          "--hyperparams", "n_envs=4", "n_steps=16", "batch_size=32", "n_epochs=1",
          "eval_freq=0", "checkpoint_freq=256", "policy_kwargs.net_arch=[8]"]


class _Trial:
    def __init__(self, trial_id):
        self.trial_id = trial_id


def test_search_milestones_are_ashas_rungs_below_the_trial_steps():
    assert search_milestones(2048, 512, 2) == [512, 1024]
    assert search_milestones(9000, None, 3) == [1000, 3000]
    assert search_milestones(1000, 300, 2) == [300, 600]
    for bad in ({"grace": 0}, {"grace": 2048}, {"factor": 1}):
        with pytest.raises(ValueError, match="prune_"):
            search_milestones(2048, bad.get("grace", 512), bad.get("factor", 2))


def test_keep_best_milestones_fall_on_evaluation_steps_and_stay_ashas_rungs():
    """Aligned to the evaluation period, the grace rounds up and the rungs stay grace x factor^k
    (the rungs ASHA decides at), each a multiple of the period, below the trial's steps."""
    assert search_milestones(900_000, None, 3, align=65_536) == [131_072, 393_216]
    assert search_milestones(150_000, None, 3, align=10_000) == [20_000, 60_000]
    assert search_milestones(1000, 300, 3, align=400) == [400]  # 1,200 is past the end
    assert search_milestones(900_000, None, 3, align=None) == [100_000, 300_000]
    with pytest.raises(ValueError, match="prune_grace rounded up to eval_freq = 65536"):
        search_milestones(50_000, None, 3, align=65_536)  # no evaluation before the end


def test_the_pruning_scheduler_keeps_its_rungs_for_a_restored_driver(tmp_path):
    from ray.tune.schedulers import ASHAScheduler, TrialScheduler

    from agents.rl.tune_scheduler import ResumableASHA

    def scheduler(cls, **kw):
        s = cls(time_attr="num_timesteps", metric="validation_cost", mode="min", max_t=2048,
                grace_period=512, reduction_factor=2, **kw)
        return s

    def result(steps, cost):
        return {"num_timesteps": steps, "validation_cost": cost}

    state = tmp_path / "state.json"
    first = scheduler(ResumableASHA, state_path=state)
    for t in ("a", "b"):
        first.on_trial_add(None, _Trial(t))
    assert first.on_trial_result(None, _Trial("a"), result(512, 10.0)) == TrialScheduler.CONTINUE
    # worse than the only trial scored at the first milestone: stopped there
    assert first.on_trial_result(None, _Trial("b"), result(512, 12.0)) == TrialScheduler.STOP
    # a new driver (same state file): the rungs are back (cutoff: the median of 10 and 12), so
    # a worse trial is stopped at once,
    # a better one continues, and the pruned trial started again is stopped at its first result
    second = scheduler(ResumableASHA, state_path=state)
    for t in ("b", "c", "d"):
        second.on_trial_add(None, _Trial(t))
    assert second.on_trial_result(None, _Trial("c"), result(520, 11.5)) == TrialScheduler.STOP
    assert second.on_trial_result(None, _Trial("d"), result(512, 9.0)) == TrialScheduler.CONTINUE
    assert second.on_trial_result(None, _Trial("b"), result(512, 12.0)) == TrialScheduler.STOP
    assert sorted(json.loads(state.read_text())["stopped"]) == ["b", "c"]
    # what a plain ASHA of a restored driver does: it has forgotten the rungs and lets c run on
    plain = scheduler(ASHAScheduler)
    plain.on_trial_add(None, _Trial("c"))
    assert plain.on_trial_result(None, _Trial("c"), result(520, 11.5)) == TrialScheduler.CONTINUE


def _command(out: Path) -> list[str]:
    return [sys.executable, "-m", "agents.sweep", *SEARCH, "--out", str(out)]


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), "RAY_DEDUP_LOGS": "0"}


def _kill_group(proc: subprocess.Popen, timeout: float = 20.0):
    """SIGKILL the process, then whatever of its session is left (Ray's processes it started)."""
    try:
        os.kill(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=timeout)
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.5)
        if time.time() > deadline - timeout / 2:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                return


def test_a_killed_search_resumes_without_retraining_and_exports(tmp_path):
    out = tmp_path / "sweep"
    log = tmp_path / "first_driver.log"
    with open(log, "w") as sink:
        proc = subprocess.Popen(_command(out), cwd=ROOT, env=_env(), start_new_session=True,
                                stdout=sink, stderr=subprocess.STDOUT)
    try:
        deadline, first = time.time() + 150, None
        while first is None:  # until sweep.json records a finished trial (written as they end)
            done = [t for t in _recorded(out) if t["status"] == "finished"]
            if done:
                first = Path(done[0]["run_dir"])
            elif proc.poll() is not None or time.time() > deadline:
                pytest.fail("the search ended or stalled before a trial finished: "
                            + log.read_text()[-3000:])
            time.sleep(0.2)
    finally:
        _kill_group(proc)
    stamp = (first / "run.json").stat().st_mtime_ns
    # killed mid-search: the trials that ended are recorded, each once, the others not as ended
    killed = _recorded(out)
    assert sum(t["status"] in ("finished", "pruned") for t in killed) >= 1
    assert {t["status"] for t in killed} <= {"finished", "pruned", "unfinished"}
    assert len({t["run_dir"] for t in killed if t.get("run_dir")}) == len(
        [t for t in killed if t.get("run_dir")])
    again = subprocess.run(_command(out), cwd=ROOT, env=_env(), capture_output=True, text=True,
                           timeout=240)
    assert again.returncode == 0, again.stderr[-3000:]
    trials = json.loads((out / "sweep.json").read_text())["trials"]
    assert len(trials) == 3, trials
    # the searcher went on from its saved state: three different samples (a fresh searcher with
    # the same seed would draw the first one again, and its run would be reused)
    assert len({json.dumps(t["sampled"], sort_keys=True) for t in trials}) == 3
    # one of them, the first suggested, is the yaml entry's own settings, recorded as such
    (spec,) = json.loads((out / "sweep.json").read_text())["experiments"].values()
    overrides = parse_kv(SEARCH[SEARCH.index("--hyperparams") + 1:])
    assert spec["first_point"]["point"] == incumbent_point(ENV, "ppo", overrides)[0]
    assert sum(all(t["sampled"][k] == pytest.approx(v, rel=1e-12)
                   for k, v in spec["first_point"]["point"].items()) for t in trials) == 1
    assert (first / "run.json").stat().st_mtime_ns == stamp  # not trained again
    by_dir = {Path(t["run_dir"]).name: t for t in trials}
    assert by_dir[first.name]["status"] == "finished"
    for t in trials:
        assert t["status"] in ("finished", "pruned"), t
        assert t["cpu_s"] > 0
        milestones = [p for p in t["milestones"] if not p.get("final")]
        assert [p["milestone"] for p in milestones] == [512, 1024][:len(milestones)]
        assert all(p["steps"] >= p["milestone"] for p in milestones)
        if t["status"] == "pruned":  # stopped at a milestone, its last one
            assert t["num_timesteps"] < STEPS and t["num_timesteps"] == milestones[-1]["steps"]
            assert t["validation_cost"] == milestones[-1]["validation_cost"]
        else:
            assert t["num_timesteps"] >= STEPS and len(milestones) == 2
            # a "1-" key trains its complement: the run's own hyperparameters say so
            hp = json.loads((Path(t["run_dir"]) / "run.json").read_text())["hyperparams"]
            assert hp["gamma"] == pytest.approx(1.0 - t["sampled"]["1-gamma"], rel=1e-12)
            assert hp["gae_lambda"] == pytest.approx(1.0 - t["sampled"]["1-gae_lambda"],
                                                     rel=1e-12)
            assert 0.98 <= hp["gamma"] <= 0.9999
            val = json.loads((Path(t["run_dir"]) / "validation.json").read_text())
            assert val["first_seed"] == seeds.VALIDATION.start and len(val["costs"]) == 2
            assert val["success"] is None and "validation_success" not in val  # no criterion
            assert t["milestones"][-1]["validation_cost"] == t["validation_cost"]
    _export_and_render(out, tmp_path, trials)


def _recorded(out: Path) -> list[dict]:
    """The trials ``out/sweep.json`` lists now ([] before it exists or while it is written)."""
    try:
        return json.loads((out / "sweep.json").read_text())["trials"]
    except (FileNotFoundError, json.JSONDecodeError, KeyError):
        return []


def _export_and_render(out: Path, tmp_path: Path, trials: list[dict]):
    """The summary of the search directory, committed into a copy of the docs, rendered."""
    repo = tmp_path / "repo"
    summary_path = repo / "docs" / "data" / "tuning" / "libration_a_ppo.json"
    assert sweep_main(["--out", str(out), "--export", str(summary_path)]) == 0
    summary = json.loads(summary_path.read_text())
    assert str(tmp_path) not in summary_path.read_text()  # committable: no local paths
    (exp,) = summary["experiments"]
    assert exp["mode"] == "search" and exp["samples"] == 3 and exp["timesteps"] == STEPS
    assert exp["milestones"] == [512, 1024] and exp["pruning"]["reduction_factor"] == 2
    assert set(exp["space"]) == set(SEARCH_SPACES["ppo"])
    assert len(exp["trials"]) == 3
    finished = [t for t in trials if t["status"] == "finished"]
    best = min(finished, key=lambda t: t["validation_cost"])
    assert exp["chosen"] == Path(best["run_dir"]).name
    assert exp["total_steps"] == sum(t["num_timesteps"] for t in trials)
    for t in exp["trials"]:
        rec = next(r for r in trials if Path(r["run_dir"]).name == t["run"])
        assert (t["status"], t["steps"], t["cpu_s"], t["sampled"]) == (
            rec["status"], rec["num_timesteps"], rec["cpu_s"], rec["sampled"])
        assert [p["validation_cost"] for p in t["milestones"]] == [
            p["validation_cost"] for p in rec["milestones"]]
        # a finished trial carries its run's held-out curve; the others none
        curve = json.loads((Path(rec["run_dir"]) / "run.json").read_text()).get("curve") \
            if rec["status"] == "finished" else None
        assert t["curve"] == ([[p["steps"], float(f"{p['cost']:.6g}")] for p in curve]
                              if curve else None)
    (repo / "docs" / "tuning.md").write_text(
        "# t\n<!-- BEGIN tuning-budget -->\n<!-- END tuning-budget -->\n"
        "<!-- BEGIN tuning -->\n<!-- END tuning -->\n"
        "<!-- BEGIN imitation-margin -->\n<!-- END imitation-margin -->\n"
        "<!-- BEGIN training-budget -->\n<!-- END training-budget -->\n")
    tuning = load_script("tuning")
    assert tuning.FORMAT == summary["format"]
    empty = tuning.render(tmp_path)[("tuning.md", "tuning")]
    assert "No searches committed yet" in empty
    tuning.main(["--root", str(repo)])
    page = (repo / "docs" / "tuning.md").read_text()
    assert "No searches committed yet" not in page
    assert "Not measured yet: `docs/data/imitation_margin.json`" in page  # no such file here
    budget = [line for line in page.splitlines() if line.startswith("| Libration-A-v0 | ppo search")]
    assert len(budget) == 1 and f"| 3 | 2 | {exp['total_steps']:,} |" in budget[0]
    rows = [line for line in page.splitlines() if line[:3] in {f"| {i}" for i in range(1, 10)}]
    assert len(rows) == 3
    for row, t in zip(rows, exp["trials"]):
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[0].endswith("(chosen)") == (t["run"] == exp["chosen"])
        k = 1 + len(exp["space"])  # trial, then one column per searched value
        assert cells[k] == t["status"] and cells[k + 1] == f"{t['steps']:,}"
        costs = cells[k + 3:]
        at = {p["milestone"]: p["validation_cost"] for p in t["milestones"] if not p.get("final")}
        for cell, m in zip(costs[:2], (512, 1024)):
            assert cell == ("-" if m not in at else f"{at[m]:.4g}")
        final = [p["validation_cost"] for p in t["milestones"] if p.get("final")]
        assert costs[2] == (f"{final[0]:.4g}" if final else "-")


def test_a_search_over_several_seeds_scores_a_trial_by_their_mean(tmp_path):
    """``--trial-seeds 2``: every trial that reaches its end trains seeds 0 and 1, each its own run
    scored on the validation starts, and the trial's cost (what the searcher learns and the
    choice uses) is their mean; the summary counts both runs' steps and shows the seeds."""
    out = tmp_path / "sweep"
    cmd = _command(out)
    cmd[cmd.index("--samples") + 1] = "1"
    cmd += ["--trial-seeds", "2", "--no-prune"]
    done = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    data = json.loads((out / "sweep.json").read_text())
    (spec,) = data["experiments"].values()
    assert spec["trial_seeds"] == [0, 1]
    assert len(data["trials"]) == 1
    for t in data["trials"]:
        assert t["status"] == "finished"
        costs = t["seed_costs"]
        assert [c["seed"] for c in costs] == [0, 1]
        own = [json.loads((out / "runs" / c["run"] / "validation.json").read_text())
               for c in costs]
        assert [v["validation_cost"] for v in own] == [c["validation_cost"] for c in costs]
        assert t["validation_cost"] == pytest.approx(sum(v["validation_cost"] for v in own) / 2,
                                                     rel=1e-12)
        assert costs[1]["run"] == costs[0]["run"].replace("_seed0_", "_seed1_")
        assert t["all_seeds_steps"] == sum(v["num_timesteps"] for v in own) >= 2 * STEPS
    summary = tmp_path / "summary.json"
    assert sweep_main(["--out", str(out), "--export", str(summary)]) == 0
    (exp,) = json.loads(summary.read_text())["experiments"]
    assert exp["total_steps"] == sum(t["all_seeds_steps"] for t in data["trials"])
    text = load_script("tuning").experiment_text(exp)
    assert "seeds 0, 1 for every trial not pruned" in text
    assert "The chosen trial's seeds (seed: validation cost): 0: " in text
    with pytest.raises(ValueError, match="trial_seeds > 1 needs --search"):
        from agents.rl.sweep import sweep
        sweep([ENV], ["ppo"], [0], tmp_path / "grid", trial_seeds=2)


def test_the_page_shows_the_chosen_trials_curve():
    """A search's section ends with its chosen trial's held-out curve (the search's best run over
    its training); a trial that is not chosen, or a summary without curves, adds none."""
    tuning = load_script("tuning")
    trial = {"run": "r1", "sampled": {}, "status": "finished", "steps": 40_000, "cpu_s": 9.0,
             "validation_cost": 310.0, "milestones": [],
             "curve": [[0, 3_300_000.0], [20_000, 1234.5], [40_000, 310.0]]}
    exp = {"name": "e", "mode": "search", "trials": [trial, {**trial, "run": "r2"}],
           "chosen": "r1", "status_counts": {"finished": 2}}
    text = tuning.experiment_text(exp)
    line = "The chosen trial's held-out cost during its training (env steps: cost): "
    assert text.count(line) == 1
    assert line + "0: 3,300,000, 20,000: 1234, 40,000: 310." in text
    assert line not in tuning.experiment_text({**exp, "chosen": None})
    assert line not in tuning.experiment_text(
        {**exp, "trials": [{**t, "curve": None} for t in exp["trials"]]})


def test_reference_costs_are_the_baselines_on_the_validation_starts():
    """A search summary's baselines: SDRE-alpha and PD on the trials' validation starts, the
    same numbers as single-env rollouts from those reset seeds (the evaluation's own loop)."""
    import numpy as np

    from agents import PDPolicy, SDREPolicy
    from agents.evaluation.envs import make_env
    from agents.evaluation.rollout import evaluate_policy_on
    from agents.evaluation.seeds import VALIDATION
    from agents.rl.hyperparams import sdre_alpha_for
    from agents.rl.sweep_records import reference_costs

    env_id = "tss_gym/Libration-A-v0"
    refs = reference_costs(env_id, 2)
    alpha = sdre_alpha_for(env_id)
    assert refs["sdre_alpha"]["alpha"] == alpha
    env = make_env(env_id)
    for name, policy in (("sdre_alpha", SDREPolicy(env, alpha=alpha)), ("pd", PDPolicy(env))):
        single = evaluate_policy_on(policy, env_id, 2, VALIDATION.start)
        want = [e["cost"] for e in single["episodes"]]
        np.testing.assert_allclose(refs[name]["costs"], want, rtol=1e-9)
        assert refs[name]["mean_cost"] == np.mean(refs[name]["costs"])


def test_the_first_point_is_the_entry_clipped_into_the_space():
    point, clipped = incumbent_point("tss_gym/Suppression-A-v1", "ppo_shaped")
    assert point["1-gamma"] == pytest.approx(1 - 0.9995) and point["n_epochs"] == 5
    assert clipped == {"ent_coef": [0.0, SEARCH_SPACES["ppo"]["ent_coef"][1]]}  # 0: off the log range
    point, clipped = incumbent_point("tss_gym/Libration-A-v0", "sac", {"batch_size": 300})
    assert point["batch_size"] == 256 and clipped == {"batch_size": [300, 256]}  # the nearest choice


def test_a_learner_with_its_own_space_is_searched_there():
    """ppo_bc has its own space (steps below PPO's range); the other guided learners take their
    base algorithm's."""
    from agents.rl.sweep import search_space
    assert search_space("ppo_bc") is SEARCH_SPACES["ppo_bc"]
    assert search_space("ppo_residual") is SEARCH_SPACES["ppo"]
    assert SEARCH_SPACES["ppo_bc"]["learning_rate"][1] < SEARCH_SPACES["ppo"]["learning_rate"][1]
    point, clipped = incumbent_point("tss_gym/Suppression-A-v1", "ppo_bc",
                                     {"learning_rate": 3e-3})
    assert clipped["learning_rate"] == [3e-3, SEARCH_SPACES["ppo_bc"]["learning_rate"][2]]


def test_a_tie_keeps_the_point_the_search_started_from(tmp_path):
    """Trials of equal validation cost (each shipping its step-0 policy): the chosen one is the
    search's first point, not whichever the searcher listed first; a lower cost still wins."""
    from agents.rl.sweep_records import summary
    first = {"learning_rate": 1e-3, "n_epochs": 3}
    trial = lambda run, lr, cost: {"experiment": "e", "run_dir": str(tmp_path / run),  # noqa: E731
                                   "env_id": "tss_gym/Libration-A-v0", "status": "finished",
                                   "sampled": {"learning_rate": lr, "n_epochs": 3},
                                   "validation_cost": cost, "num_timesteps": 10, "cpu_s": 1.0}
    def chosen(trials):
        (tmp_path / "sweep.json").write_text(json.dumps({
            "experiments": {"e": {"mode": "search", "first_point": {"point": first}}},
            "trials": trials}))
        return summary(tmp_path, references=False)["experiments"][0]["chosen"]
    assert chosen([trial("a", 2e-4, 5.0), trial("b", 1e-3, 5.0), trial("c", 3e-4, 5.0)]) == "b"
    assert chosen([trial("a", 2e-4, 4.9), trial("b", 1e-3, 5.0)]) == "a"
    assert chosen([trial("a", 2e-4, 5.0), trial("c", 3e-4, 5.0)]) == "a"


def test_a_searched_complement_becomes_its_key():
    from agents.rl.hyperparams import hyperparams_of_sample
    assert hyperparams_of_sample({"1-gamma": 0.001, "n_epochs": 5}) == {
        "gamma": pytest.approx(0.999, rel=1e-15), "n_epochs": 5}
    with pytest.raises(ValueError, match="1-gamma"):
        hyperparams_of_sample({"1-gamma": 0.01, "gamma": 0.9})
