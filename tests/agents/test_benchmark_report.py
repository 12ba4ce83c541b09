"""The benchmark report compares like with like: every policy on exactly the optimum's (and
MPC's) episodes, the win rate over tuned SDRE paired on the same starts, and an across-task
aggregate (log cost ratio to tuned SDRE) in which a diverging run shows instead of saturating."""
from __future__ import annotations

import math

import numpy as np
import pytest

from agents.benchmark import report as breport
from agents.benchmark import store
from agents.evaluation import seeds, stats


def _row(task, algo, seed, episode, cost, **kw):
    return {"task": task, "algo": algo, "seed": seed, "episode": episode,
            "episode_seed": seeds.TEST.start + episode, "cost": cost, "success": 0,
            "terminated": 0, "termination": "", **kw}


def _write(tmp_path, rows):
    path = tmp_path / "b.csv"
    store.append_rows(path, rows)
    return path


def test_same_episodes_are_exactly_the_optimums_episodes():
    """Each policy's mean is over the optimum's episodes only (episodes 1 and 3 here, far
    cheaper than the others), per run first; a run lacking one of them is left out and
    counted."""
    t = "T-v0"
    rows = [_row(t, "optimal", -1, e, 5.0) for e in (1, 3)]
    cost = {0: 1e3, 1: 10.0, 2: 1e3, 3: 20.0}
    rows += [_row(t, "sdre_tuned", -1, e, c) for e, c in cost.items()]
    rows += [_row(t, "ppo", 0, e, c / 2) for e, c in cost.items()]
    rows += [_row(t, "ppo", 1, e, c) for e, c in cost.items()]
    rows += [_row(t, "ppo", 2, e, 1.0) for e in (0, 1, 2)]  # lacks episode 3
    (task,) = breport.same_episodes(rows, "optimal")
    assert task["episodes"] == [str(seeds.TEST.start + e) for e in (1, 3)]
    sdre = task["policies"]["sdre_tuned"]
    assert sdre["mean"] == pytest.approx(15.0, rel=1e-15)  # (10 + 20) / 2, not the 4-episode 507.5
    assert sdre["gap"] == pytest.approx(np.mean([(10 - 5) / 5, (20 - 5) / 5]), rel=1e-15)
    ppo = task["policies"]["ppo"]
    assert (ppo["runs"], ppo["incomplete"]) == (2, 1)
    assert ppo["mean"] == pytest.approx((7.5 + 15.0) / 2, rel=1e-15)
    assert task["policies"]["optimal"]["gap"] == 0.0
    # MPC's episodes: a subset of the optimum's, every policy's mean over exactly it
    rows += [_row(t, "mpc", -1, 3, 8.0)]
    (on_mpc,) = breport.same_episodes(rows, "mpc")
    assert on_mpc["episodes"] == [str(seeds.TEST.start + 3)]
    assert on_mpc["policies"]["sdre_tuned"]["mean"] == 20.0
    assert on_mpc["policies"]["mpc"]["gap"] == pytest.approx(0.6, rel=1e-15)


def _task_rows(task, sdre, zero, runs):
    rows = [_row(task, "sdre_tuned", -1, e, c, sdre_alpha=0.0) for e, c in enumerate(sdre)]
    rows += [_row(task, "zero", -1, e, c) for e, c in enumerate(zero)]
    for s, costs in enumerate(runs):
        rows += [_row(task, "ppo", s, e, c) for e, c in enumerate(costs)]
    return rows


def test_a_diverging_run_raises_the_log_ratio_instead_of_saturating(tmp_path):
    """Zero torque diverges (1e12) on both tasks: a PPO run at 1e6 x tuned SDRE's cost still
    scores ~1 on the SDRE-normalised score, but its log ratio is log(1e6), and with more such
    runs the IQM and its interval rise; the ratio profile stays below 1 at every tau."""
    rng = np.random.default_rng(0)
    sdre, zero = [10.0] * 4, [1e12] * 4

    def report(n_diverging):
        rows = []
        for task in ("A-v0", "B-v0"):
            runs = [10.0 * (1 + 0.1 * rng.uniform(size=4)) for _ in range(4)]
            for i in range(n_diverging):
                runs[i] = np.full(4, 1e7)
            rows += _task_rows(task, sdre, zero, runs)
        folder = tmp_path / f"d{n_diverging}"
        folder.mkdir()
        return breport.report(_write(folder, rows), n_boot=300)

    calm, one, three = report(0), report(1), report(3)

    def ppo(rep, key):
        return next(r for r in rep[key] if r["policy"] == "ppo")
    # the normalised score: a run at 1e6 x SDRE's cost scores ~1, like a run at SDRE's
    for rep in (calm, one):
        assert ppo(rep, "aggregate")["iqm"][0] == pytest.approx(1.0, abs=1e-4)
    assert ppo(one, "log_ratio")["worst"] == pytest.approx(1e6, rel=1e-12)
    assert ppo(one, "log_ratio")["above_2x"] == 2
    assert ppo(calm, "log_ratio")["above_2x"] == 0
    # with 3 of 4 runs diverging the IQM's middle half is diverging runs: it and its bounds rise
    q_calm, q_three = ppo(calm, "log_ratio")["iqm"], ppo(three, "log_ratio")["iqm"]
    assert q_calm[0] < 0.1 and q_three[0] > math.log(1e5)
    assert q_three[1] > q_calm[2] and q_three[2] > q_calm[2]
    # the profile: no tau up to 1e4 covers the diverging runs
    prof = np.array(one["ratio_profile"]["ppo"])
    assert prof.max() == pytest.approx(0.75) and np.all(np.diff(prof) >= 0)
    assert np.array(calm["ratio_profile"]["ppo"]).max() == 1.0


def test_p_better_is_the_paired_win_rate_on_the_same_starts(tmp_path):
    """PPO costs less than tuned SDRE on every start, but its hard starts cost more than SDRE's
    easy ones: the unpaired Mann-Whitney probability is below 1, the report's paired win rate
    is exactly 1 (and 0 for a policy that loses every pair)."""
    t = "T-v0"
    sdre = [10.0, 20.0, 100.0, 200.0]
    rows = [_row(t, "sdre_tuned", -1, e, c, sdre_alpha=0.0) for e, c in enumerate(sdre)]
    rows += [_row(t, "ppo", s, e, 0.9 * c) for s in range(2) for e, c in enumerate(sdre)]
    rows += [_row(t, "zero", -1, e, 1.1 * c) for e, c in enumerate(sdre)]
    unpaired = stats.probability_of_improvement([0.9 * c for c in sdre], sdre)
    assert unpaired < 0.7
    rep = breport.report(_write(tmp_path, rows), n_boot=200)
    by = {r["algo"]: r for r in rep["per_task"]}
    assert by["ppo"]["p_better"] == (1.0, 1.0, 1.0)
    assert by["zero"]["p_better"] == (0.0, 0.0, 0.0)
    assert by["sdre_tuned"]["p_better"] is None
    x, y = breport.paired_with_reference(store.read_rows(tmp_path / "b.csv"))[(t, "ppo")]
    assert len(x) == 8 and np.all(y == np.tile(sdre, 2))  # every run's episode beside SDRE's


def test_the_headline_shows_pd_and_keeps_the_solvers_apart(tmp_path):
    t = "T-v0"
    rows = [_row(t, "sdre_tuned", -1, e, 20.0, sdre_alpha=0.0) for e in range(3)]
    rows += [_row(t, "pd", -1, e, 15.0) for e in range(3)]
    rows += [_row(t, "optimal", -1, 0, 5.0), _row(t, "mpc", -1, 0, 6.0, mpc_horizon=30)]
    h = breport.headline(_write(tmp_path, rows), n_boot=50)
    (task,) = h["tasks"]
    assert set(task["policies"]) == {"pd", "sdre_tuned"}
    assert task["policies"]["pd"]["mean"][0] == 15.0
    assert h["mpc_horizons"] == {t: [30]}
    (on_opt,) = h["same_episodes"]["optimal"]
    assert on_opt["policies"]["pd"]["gap"] == pytest.approx(2.0, rel=1e-15)


def test_goals_take_the_best_learner_and_its_upper_bound():
    """Per task the learner of the lowest IQM over runs is the best, and the goal is met only
    when its interval's upper bound is within 1.01x tuned SDRE's cost: a learner below SDRE on
    average whose worst run is far above is not; success is reported beside SDRE's."""
    rows = []
    for t, ppo in (("Good-v0", [95.0, 96.0, 97.0, 98.0, 99.0]),
                   ("Spread-v0", [50.0, 60.0, 70.0, 80.0, 400.0])):
        rows += [_row(t, "sdre_tuned", -1, e, 100.0, success=1) for e in range(2)]
        for s, c in enumerate(ppo):
            rows += [_row(t, "ppo", s, e, c) for e in range(2)]
            rows += [_row(t, "sac", s, e, 2 * c, success=1) for e in range(2)]
    good, spread = breport.goals(rows, n_boot=200)
    assert good["best"]["algo"] == spread["best"]["algo"] == "ppo"
    assert good["learned"] == ["ppo", "sac"]
    p, lo, hi = good["best"]["ratio"]
    assert p == pytest.approx(0.97) and lo <= p <= hi <= 0.99
    assert good["met"] and good["best"]["success"] == 0.0 and good["sdre_success"] == 1.0
    assert spread["best"]["ratio"][0] == pytest.approx(0.7)
    assert spread["best"]["ratio"][2] > 1.01 and not spread["met"]


def test_suppression_asks_for_sdre_s_success_and_on_a_a_cost_below_it():
    """The same learner (0.97x tuned SDRE's cost, interval below 0.99x) meets the goal of a plain
    task, on Suppression-C only with SDRE's success rate, on Suppression-A only with its interval
    below 1x and that success."""
    below, near = [95.0, 96.0, 97.0, 98.0, 99.0], [99.8, 100.0, 100.3, 100.5, 100.7]

    def met(task, costs=below, success=1):
        rows = [_row(task, "sdre_tuned", -1, e, 100.0, success=1) for e in range(2)]
        for s, c in enumerate(costs):
            rows += [_row(task, "ppo", s, e, c, success=success) for e in range(2)]
        (g,) = breport.goals(rows, n_boot=200)
        return g["met"], g["goal"], g["best"]["ratio"]

    assert met("Libration-A-v0", success=0)[0] and met("Suppression-C-v1", success=1)[0]
    assert not met("Suppression-C-v1", success=0)[0]
    ok, goal, _ = met("Suppression-A-v1")
    assert ok and goal.strict and goal.describe() == (
        "upper < 1x, success >= SDRE's, plain PPO/SAC success >= 50%")
    assert not met("Suppression-A-v1", success=0)[0]
    # an interval above 1x and within 1.01x: met elsewhere, not below SDRE on Suppression-A
    ok, _, (p, lo, hi) = met("Libration-A-v0", near)
    assert ok and 1.0 < p and hi <= 1.01
    assert not met("Suppression-A-v1", near)[0]


def test_suppression_asks_a_plain_learner_for_half_the_episodes_a_success():
    """On Suppression a guided learner meeting cost and success is not enough: a plain learner
    (PPO or SAC, no guidance) must succeed on half the episodes; the most successful plain one is
    reported, a guided learner's success never counts for it, and a task without that goal
    ignores it."""
    def goal(task, plain_successes):
        rows = [_row(task, "sdre_tuned", -1, e, 100.0, success=1) for e in range(4)]
        for s, c in enumerate([95.0, 96.0, 97.0, 98.0, 99.0]):
            rows += [_row(task, "ppo_imitation", s, e, c, success=1) for e in range(4)]
        for algo, k in plain_successes.items():  # k of 4 episodes a success, on every run
            for s in range(3):
                rows += [_row(task, algo, s, e, 300.0, success=int(e < k)) for e in range(4)]
        (g,) = breport.goals(rows, n_boot=100)
        return g

    g = goal("Suppression-C-v1", {"ppo": 1, "sac": 2})
    assert g["best"]["algo"] == "ppo_imitation" and g["plain"] == {"algo": "sac", "success": 0.5}
    assert g["met"] and "plain PPO/SAC success >= 50%" in g["goal"].describe()
    g = goal("Suppression-C-v1", {"ppo": 1, "ppo_shaped": 4})  # shaping is guidance
    assert g["plain"] == {"algo": "ppo", "success": 0.25} and not g["met"]
    assert goal("Suppression-A-v1", {})["plain"] is None
    assert not goal("Suppression-A-v1", {})["met"]
    assert not goal("Suppression-A-v1", {"ppo": 1})["met"]
    assert goal("Suppression-A-v1", {"ppo": 3})["met"]
    assert goal("Libration-A-v0", {"ppo": 0})["met"]


def test_a_learner_that_ships_its_untrained_policy_is_never_the_best():
    """A residual learner whose runs all ship step 0 plays SDRE-alpha exactly: named, left out
    of the best, so the goal is not met by SDRE itself."""
    rows = [_row("T-v1", "sdre_tuned", -1, e, 100.0) for e in range(2)]
    for s in range(3):
        rows += [_row("T-v1", "ppo_residual", s, e, 100.0) for e in range(2)]
        rows += [_row("T-v1", "ppo", s, e, 150.0 + s) for e in range(2)]
    (g,) = breport.goals(rows, n_boot=100, untrained={("T-v1", "ppo_residual")})
    assert g["untrained"] == ["ppo_residual"] and g["learned"] == ["ppo"]
    assert g["best"]["algo"] == "ppo" and not g["met"]
    (h,) = breport.goals(rows, n_boot=100)
    assert h["best"]["algo"] == "ppo_residual" and h["met"]
