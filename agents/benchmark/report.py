"""The benchmark report's data, from the CSV alone: per task the mean and the interquartile mean
over training seeds (a run's score: its mean test cost) with 95% stratified-bootstrap intervals,
the success rate, the paired win rate over tuned SDRE (per (run, episode) on the same starts,
:func:`paired_with_reference`), the optimum's mean cost and the optimality gap
(:func:`optimality_gaps`); every policy on exactly the optimum's and MPC's episodes
(:func:`same_episodes`); across tasks the IQM of log(cost / tuned SDRE) per (run, task) on the
shared episodes with its interval and its ratio profile (:func:`log_ratio_scores`), beside the
SDRE-normalised score (0 = zero torque, 1 = tuned SDRE) and its profile; the SDRE gain routes and
the solver baselines' outcomes; MPC's episode counts against the protocol's with the IPOPT time
the missing ones would take (:func:`mpc_protocol_shortfall`, which also reads ``mpc_tuning.json``'s
record); and the README's headline (:func:`headline`).

Numbers, lists and dicts only: ``python docs/_scripts/benchmark.py`` writes them as the tables
and the figure of docs/benchmark.md and the README.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.mpc.defaults import DEFAULT_MPC_HORIZON, MPC_COUNTS, PROTOCOL_MPC_VALIDATION_EPISODES
from ..evaluation import seeds as seed_ranges
from ..evaluation import stats
from ..evaluation.envs import task_family
from ..rl.hyperparams import base_algo, guidance_of
from .config import DEFAULT_MPC_EPISODES, LEARNED, MPC, OPTIMAL, REPORT_ORDER
from .store import ROUTE_NAMES, read_rows

#: the performance profile's thresholds of the normalised score
TAUS = np.linspace(-0.5, 1.5, 81)

#: the ratio profile's thresholds: cost <= tau x tuned SDRE's, tau from 1/4 to 10^4 (log-spaced)
RATIO_TAUS = np.logspace(np.log10(0.25), 4.0, 121)

#: the reference of the paired statistics and of the log-ratio aggregate
REFERENCE = "sdre_tuned"


def run_scores(rows) -> dict:
    """{(task, algo): {seed: mean test cost}} and success rates, from CSV rows."""
    costs, succ = {}, {}
    for r in rows:
        key = (r["task"], r["algo"])
        costs.setdefault(key, {}).setdefault(int(r["seed"]), []).append(float(r["cost"]))
        succ.setdefault(key, []).append(int(r["success"]))
    return ({k: {s: float(np.mean(v)) for s, v in d.items()} for k, d in costs.items()},
            {k: float(np.mean(v)) for k, v in succ.items()})


def _iqm_pooled(scores: dict) -> float:
    """``stats.iqm_over_runs`` written on a sort (the same middle half: ``trim_mean``'s cut at
    ``int(n / 4)`` from each end), for the bootstrap's thousands of replicates."""
    x = np.sort(np.concatenate([np.asarray(v, dtype=float).ravel() for v in scores.values()]))
    cut = int(0.25 * x.size)
    return float(x[cut:x.size - cut].mean())


def _interval(x, statistic, n_boot, seed=0):
    if len(x) < 2:
        v = float(statistic({"t": np.asarray(x, float)}))
        return v, math.nan, math.nan
    return stats.stratified_bootstrap({"t": np.asarray(x, float)}, statistic, n_boot, seed=seed)


def _episode_key(r) -> str:
    """The start an episode row was played from: its reset seed (rows written by ``evaluate``),
    else its index."""
    return str(r.get("episode_seed") or f"episode {r['episode']}")


def optimality_gaps(rows) -> dict:
    """{(task, algo): {"gap", "optimal", "episodes", "pairs"}} over the episodes that have an
    optimum (an ``optimal`` row of the same task and start): ``gap`` the mean over the policy's
    (run, episode) pairs on those starts of ``(cost - optimal) / optimal``, ``optimal`` the mean
    optimum over the same pairs, ``episodes`` the number of those starts, ``pairs`` of pairs.
    Policies without such an episode are absent; the optimum's own gap is 0."""
    opt = {(r["task"], _episode_key(r)): float(r["cost"]) for r in rows if r["algo"] == OPTIMAL}
    acc = {}
    for r in rows:
        o = opt.get((r["task"], _episode_key(r)))
        if o is None or not o > 0:  # no optimum of this start (a zero optimum has no ratio)
            continue
        acc.setdefault((r["task"], r["algo"]), []).append(
            ((float(r["cost"]) - o) / o, o, _episode_key(r)))
    return {k: {"gap": float(np.mean([g for g, _, _ in v])),
                "optimal": float(np.mean([o for _, o, _ in v])),
                "episodes": len({e for _, _, e in v}), "pairs": len(v)}
            for k, v in acc.items()}


def _costs_by_episode(rows) -> dict:
    """{(task, algo): {episode key: [cost of each run]}}."""
    out = {}
    for r in rows:
        out.setdefault((r["task"], r["algo"]), {}).setdefault(_episode_key(r), []).append(
            float(r["cost"]))
    return out


def _mean_on(by_episode: dict, keys) -> float | None:
    """The mean cost of a deterministic baseline over the episodes ``keys`` (None if it lacks
    one of them)."""
    if not keys or any(k not in by_episode for k in keys):
        return None
    return float(np.mean([c for k in keys for c in by_episode[k]]))


def _costs_by_run(rows) -> dict:
    """{(task, algo): {seed: {episode key: cost}}}."""
    out = {}
    for r in rows:
        out.setdefault((r["task"], r["algo"]), {}).setdefault(int(r["seed"]), {})[
            _episode_key(r)] = float(r["cost"])
    return out


def paired_with_reference(rows, reference: str = REFERENCE) -> dict:
    """{(task, algo): (x, y)}: every (run, episode) cost ``x`` of a policy on an episode the
    reference also played, beside the reference's cost ``y`` on that very start (the
    reference is deterministic: one run). The reference itself is absent."""
    by_run = _costs_by_run(rows)
    out = {}
    for (t, a), runs in by_run.items():
        ref = by_run.get((t, reference))
        if a == reference or ref is None:
            continue
        (ref,) = ref.values()
        pairs = [(c, ref[k]) for seed in sorted(runs) for k, c in runs[seed].items() if k in ref]
        if pairs:
            out[(t, a)] = (np.array([x for x, _ in pairs]), np.array([y for _, y in pairs]))
    return out


def same_episodes(rows, on: str = OPTIMAL) -> list[dict]:
    """Per task, every policy on exactly the test episodes of ``on`` (the optimum's, or MPC's):
    [{"task", "on", "episodes": [episode key], "policies": {algo: {"runs", "mean", "gap",
    "incomplete"}}}], tasks sorted, policies in the report's order.

    ``mean``: the mean over the policy's runs of each run's mean cost over those episodes;
    ``gap``: the mean over its (run, episode) pairs of ``(cost - optimal) / optimal`` on them
    (None where the optimum lacks one of them); ``incomplete``: runs lacking one of the
    episodes, left out (counted, not hidden)."""
    by_run = _costs_by_run(rows)
    out = []
    for t in sorted({t for t, a in by_run if a == on}):
        (ref,) = by_run[(t, on)].values()
        keys = sorted(ref, key=_sort_key)
        opt = by_run.get((t, OPTIMAL))
        opt = next(iter(opt.values())) if opt else {}
        has_opt = all(k in opt and opt[k] > 0 for k in keys)
        algos = [a for a in REPORT_ORDER if (t, a) in by_run]
        algos += sorted({a for tt, a in by_run if tt == t} - set(algos))
        pols = {}
        for a in algos:
            runs = by_run[(t, a)]
            full = {s: c for s, c in runs.items() if all(k in c for k in keys)}
            if not full:
                continue
            means = [float(np.mean([c[k] for k in keys])) for c in full.values()]
            gap = (float(np.mean([stats.mean_relative_gap([c[k] for k in keys],
                                                          [opt[k] for k in keys])
                                  for c in full.values()])) if has_opt else None)
            pols[a] = {"runs": len(full), "mean": float(np.mean(means)), "gap": gap,
                       "incomplete": len(runs) - len(full)}
        out.append({"task": t, "on": on, "episodes": keys, "policies": pols})
    return out


def _sort_key(key: str):
    """Episode keys in the order of their reset seeds (a number) or their index."""
    return (0, int(key)) if key.isdigit() else (1, key)


#: the goal on every task: the best learned policy's IQM cost at most this multiple of tuned
#: SDRE's, the upper bound of its 95% interval included
GOAL_RATIO = 1.01


@dataclass(frozen=True)
class Goal:
    """What a task's learners must reach: the best learned policy's IQM cost's 95% interval with
    its upper bound at most ``ratio`` times tuned SDRE's cost (below it, ``strict``), with
    ``success`` a success rate at least tuned SDRE's, and with ``plain_success`` (a fraction) the
    plain learners (PPO, SAC: no guidance from a controller) reaching that success rate on one of
    them at least."""

    ratio: float = GOAL_RATIO
    strict: bool = False
    success: bool = False
    plain_success: float | None = None

    def met(self, upper: float, success: float, sdre_success: float,
            plain_success: float | None = None) -> bool:
        """``plain_success``: the highest success rate of the task's plain learners (None: none
        has rows)."""
        within = upper < self.ratio if self.strict else upper <= self.ratio
        plain = (self.plain_success is None
                 or (plain_success is not None and plain_success >= self.plain_success))
        return within and (not self.success or success >= sdre_success) and plain

    def describe(self) -> str:
        text = f"upper {'<' if self.strict else '<='} {self.ratio:g}x"
        text += ", success >= SDRE's" if self.success else ""
        if self.plain_success is not None:
            text += f", plain PPO/SAC success >= {self.plain_success:.0%}"
        return text


#: the paper's own task asks more (by task family, the ID without its version): a success rate
#: at least tuned SDRE's, on Suppression-A, whose optimum lies below SDRE-alpha's cost, a cost
#: below SDRE's with the interval excluding it, and from plain PPO or SAC (no guidance, after
#: their search) at least half the episodes a success
TASK_GOALS = {"Suppression-A": Goal(1.0, strict=True, success=True, plain_success=0.5),
              "Suppression-C": Goal(GOAL_RATIO, success=True, plain_success=0.5)}


def goal_of(task: str, bound: float = GOAL_RATIO) -> Goal:
    """The goal of ``task`` (an ID's name, e.g. ``Suppression-A-v1``): :data:`TASK_GOALS`' entry
    of its family, else the upper bound at most ``bound`` x tuned SDRE's cost."""
    return TASK_GOALS.get(task_family(task), Goal(bound))


def goals(rows, n_boot: int = 2000, bound: float = GOAL_RATIO, untrained=()) -> list[dict]:
    """Per task, the learned policy of the lowest IQM over its runs of their mean test costs,
    that IQM with its 95% bootstrap interval over the runs and as a ratio to tuned SDRE's mean
    cost on the same episodes, its success rate beside tuned SDRE's, and whether it meets the
    task's goal (:func:`goal_of`; elsewhere the interval's upper bound, the point for one run,
    at most ``bound`` times tuned SDRE's cost). ``untrained``: (task, algo) pairs whose every run
    ships its untrained policy (a residual learner's is SDRE-alpha itself): listed, never the
    best.

    Returns [{"task", "sdre_cost", "sdre_success", "learned" (policies with rows), "untrained"
    (those left out), "best": None or {"algo", "runs", "iqm" (point, low, high), "ratio" (point,
    low, high), "success"}, "plain": None or {"algo", "success"} (the plain learner, PPO or SAC
    with no guidance, of the highest success rate; ties by the order of ``LEARNED``), "goal"
    (:class:`Goal`), "met"}].
    """
    scores, success = run_scores(rows)
    untrained = {tuple(k) for k in untrained}
    out = []
    for t in sorted({t for t, _ in scores}):
        if (t, REFERENCE) not in scores:
            continue
        (ref,) = scores[(t, REFERENCE)].values()
        cands = []
        for a in LEARNED:
            if (t, a) not in scores or (t, a) in untrained:
                continue
            x = np.array(list(scores[(t, a)].values()))
            iqm = _interval(x, stats.iqm_over_runs, n_boot)
            cands.append({"algo": a, "runs": len(x), "iqm": iqm,
                          "ratio": tuple(v / ref for v in iqm), "success": success[(t, a)]})
        best = min(cands, key=lambda c: c["iqm"][0]) if cands else None
        upper = None if best is None else (best["ratio"][0] if math.isnan(best["ratio"][2])
                                           else best["ratio"][2])
        plains = [c for c in cands if guidance_of(c["algo"]) is None]
        top = max(plains, key=lambda c: c["success"]) if plains else None
        plain = None if top is None else {"algo": top["algo"], "success": top["success"]}
        goal = goal_of(t, bound)
        out.append({"task": t, "sdre_cost": ref, "sdre_success": success[(t, REFERENCE)],
                    "learned": [c["algo"] for c in cands],
                    "untrained": [a for a in LEARNED if (t, a) in untrained and (t, a) in scores],
                    "best": best, "plain": plain, "goal": goal,
                    "met": upper is not None and goal.met(
                        upper, best["success"], success[(t, REFERENCE)],
                        None if plain is None else plain["success"])})
    return out


def log_ratio_scores(rows, reference: str = REFERENCE) -> dict:
    """{algo: {task: array (runs,)}}: per (run, task) ``log(run's mean cost / the reference's
    mean cost)`` over the episodes the run shares with the reference (mpc and optimal: their
    first M / N test episodes); 0 = the reference's cost, a diverging run a large positive
    score."""
    by_run = _costs_by_run(rows)
    out = {}
    for (t, a), runs in sorted(by_run.items()):
        ref = by_run.get((t, reference))
        if a == reference or ref is None:
            continue
        (ref,) = ref.values()
        scores = []
        for seed in sorted(runs):
            keys = [k for k in runs[seed] if k in ref]
            if keys:
                scores.append(float(stats.log_cost_ratio(np.mean([runs[seed][k] for k in keys]),
                                                         np.mean([ref[k] for k in keys]))))
        if scores:
            out.setdefault(a, {})[t] = np.array(scores)
    return out


def log_ratio_aggregate(scores: dict, n_boot: int = 2000) -> dict:
    """The IQM over every (run, task) of one policy's log ratios (pooled over tasks) with a 95%
    bootstrap interval: stratified over tasks where every task has two runs or more, else (one
    deterministic run a task) over the tasks; and the worst ratio, the runs above twice the
    reference's cost. {"tasks", "runs", "iqm" (point, low, high), "resampled", "worst",
    "above_2x"}."""
    pooled = np.concatenate(list(scores.values()))
    if all(len(v) >= 2 for v in scores.values()):
        q, resampled = stats.stratified_bootstrap(scores, _iqm_pooled, n_boot), "runs"
    elif len(pooled) >= 2:
        q = stats.stratified_bootstrap({"tasks": pooled}, _iqm_pooled, n_boot)
        resampled = "tasks"
    else:
        q, resampled = (stats.iqm(pooled), math.nan, math.nan), ""
    return {"tasks": len(scores), "runs": int(pooled.size), "iqm": tuple(q),
            "resampled": resampled, "worst": float(np.exp(pooled.max())),
            "above_2x": int((pooled > math.log(2.0)).sum())}


def policy_labels(rows) -> dict:
    """{(task, algo): label}: the algo, with the class in parentheses where its runs trained
    another one than the algo's own (``sac (TQC)``; a guided learner's own: its base algorithm's,
    ``ppo_residual`` trains PPO)."""
    classes = {}
    for r in rows:
        if r.get("algo_class"):
            classes.setdefault((r["task"], r["algo"]), set()).add(r["algo_class"])
    out = {}
    for (t, a), cls in classes.items():
        own = base_algo(a) if a in LEARNED else a
        other = sorted(c for c in cls if c.lower() != own.lower())
        if other:
            out[(t, a)] = f"{a} ({', '.join(other)})"
    return out



def report(csv_path, n_boot: int = 2000) -> dict:
    """The report of the CSV (see the module doc): {"per_task": [row], "aggregate": [row],
    "routes": [row], "solvers": [row], "gaps", "profile", "taus", "n_runs_episodes"}.

    A ``per_task`` row: ``task``, ``policy`` (its label), ``runs``, ``episodes`` (per run),
    ``mean`` and ``iqm`` (point, low, high; NaN bounds for one run), ``success`` (fraction),
    ``p_better`` (P(better than tuned SDRE), or None), ``optimal`` and ``gap`` (or None) with
    ``gap_episodes``. An ``aggregate`` row: ``policy``, ``tasks``, ``mean`` and ``iqm`` of the
    normalised score. ``profile``: {policy: fraction of runs with a score above each of ``taus``}.
    """
    rows = read_rows(csv_path)
    if not rows:
        raise ValueError(f"{csv_path}: no rows")
    scores, success = run_scores(rows)
    by_ep = _costs_by_episode(rows)
    gaps = optimality_gaps(rows)
    paired = paired_with_reference(rows)
    labels = policy_labels(rows)
    tasks = sorted({t for t, _ in scores})
    algos = [a for a in REPORT_ORDER if any((t, a) in scores for t in tasks)]
    algos += sorted({a for _, a in scores} - set(algos))
    n_eps = {(r["task"], r["algo"], int(r["seed"])) for r in rows}
    per_run = {}
    for r in rows:
        key = (r["task"], r["algo"])
        per_run.setdefault(key, {}).setdefault(int(r["seed"]), 0)
        per_run[key][int(r["seed"])] += 1
    per_task = []
    for t in tasks:
        for a in algos:
            if (t, a) not in scores:
                continue
            x = np.array(list(scores[(t, a)].values()))
            poi = None
            if (t, a) in paired:
                # per (run, episode) against tuned SDRE on the very same start, pairs resampled
                poi = stats.paired_interval(*paired[(t, a)], stats.paired_win_rate, n_boot)
            g = gaps.get((t, a))
            per_task.append({
                "task": t, "algo": a, "policy": labels.get((t, a), a), "runs": len(x),
                "episodes": list(per_run[(t, a)].values()),
                "mean": _interval(x, stats.mean_over_tasks, n_boot),
                "iqm": _interval(x, _iqm_pooled, n_boot),
                "success": success[(t, a)], "p_better": poi,
                "optimal": None if g is None else g["optimal"],
                "gap": None if g is None else g["gap"],
                "gap_episodes": None if g is None else g["episodes"]})
    # SDRE-normalised score: per task, 0 = zero torque's mean test cost, 1 = tuned SDRE's, both
    # on the policy's own episodes (all test episodes for the runs, the first M / N for mpc and
    # optimal)
    norm = {}
    for a in algos:
        if a in ("zero", "sdre_tuned"):
            continue
        per = {}
        for t in tasks:
            if (t, a) not in scores or (t, "zero") not in by_ep or (t, "sdre_tuned") not in by_ep:
                continue
            keys = list(by_ep[(t, a)])
            z = _mean_on(by_ep[(t, "zero")], keys)
            s = _mean_on(by_ep[(t, "sdre_tuned")], keys)
            if z is not None and s is not None and z != s:
                per[t] = stats.normalized_score(np.array(list(scores[(t, a)].values())), z, s)
        if per:
            norm[a] = per
    aggregate = []
    for a, per in norm.items():
        boot = all(len(v) >= 2 for v in per.values())
        m = (stats.stratified_bootstrap(per, stats.mean_over_tasks, n_boot) if boot
             else (stats.mean_over_tasks(per), math.nan, math.nan))
        q = (stats.stratified_bootstrap(per, _iqm_pooled, n_boot) if boot
             else (_iqm_pooled(per), math.nan, math.nan))
        aggregate.append({"policy": a, "tasks": len(per), "mean": tuple(m), "iqm": tuple(q)})
    profile = {a: stats.performance_profile(per, TAUS).tolist() for a, per in norm.items()}
    ratios = log_ratio_scores(rows)
    ratios = {a: ratios[a] for a in algos if a in ratios}
    log_ratio = [{"policy": a, **log_ratio_aggregate(per, n_boot)} for a, per in ratios.items()]
    ratio_profile = {a: stats.ratio_profile(per, np.log(RATIO_TAUS)).tolist()
                     for a, per in ratios.items()}
    return {"per_task": per_task, "aggregate": aggregate, "routes": route_counts(rows),
            "solvers": solver_outcomes(rows), "gaps": gaps, "profile": profile,
            "taus": TAUS.tolist(), "n_runs_episodes": len(n_eps),
            "log_ratio": log_ratio, "ratio_profile": ratio_profile,
            "ratio_taus": RATIO_TAUS.tolist(),
            "same_episodes": {OPTIMAL: same_episodes(rows, OPTIMAL), MPC: same_episodes(rows, MPC)},
            "mpc_horizons": mpc_horizons(rows)}


def route_counts(rows) -> list[dict]:
    """Gain-route counts of the rows an SDRE decided in, per (task, algo, alpha), summed over
    episodes (and runs): the SDRE baselines' and the residual learners' (their base's routes);
    rows with an ``sdre_alpha``. [{"task", "policy", "alpha_per_s", "counts": {route:
    decisions}}]."""
    agg = {}
    for r in rows:
        if r.get("sdre_alpha") in (None, ""):
            continue
        key = (r["task"], r["algo"], r["sdre_alpha"])
        c = agg.setdefault(key, dict.fromkeys(ROUTE_NAMES, 0))
        for k in ROUTE_NAMES:
            c[k] += int(r[f"route_{k}"] or 0)
    return [{"task": t, "policy": a, "alpha_per_s": float(al), "counts": c}
            for (t, a, al), c in sorted(agg.items())]


def _counted(values) -> dict:
    c = {}
    for v in values:
        c[v] = c.get(v, 0) + 1
    return dict(sorted(c.items()))


def solver_outcomes(rows) -> list[dict]:
    """Per (task, solver baseline), its outcomes summed over its episodes: the optimum's status and
    warm-start counts; MPC's horizons, climber brakes (m/s^2) and decisions per outcome; both with
    the mean IPOPT iterations and time (s) per episode (NaN where the rows have none).
    [{"task", "policy", "episodes", "status" | "horizons", "brakes", "decisions", "warm_starts",
    "iterations_mean", "solve_s_mean"}]."""
    agg = {}
    for r in rows:
        if r["algo"] in (MPC, OPTIMAL):
            agg.setdefault((r["task"], r["algo"]), []).append(r)
    out = []
    for (t, a), rs in sorted(agg.items()):
        item = {"task": t, "policy": a, "episodes": len(rs)}
        if a == OPTIMAL:
            item["status"] = _counted(r.get("solver_status") or "?" for r in rs)
            item["warm_starts"] = _counted(r.get("warm_start") or "?" for r in rs)
        else:
            item["decisions"] = {k: sum(int(r.get(f"mpc_{k}") or 0) for r in rs) for k in MPC_COUNTS}
            item["horizons"] = sorted({r.get("mpc_horizon") or "?" for r in rs})
            item["brakes"] = [float(b) for b in
                              sorted({r.get("mpc_climber_brake") or "" for r in rs} - {""})]
        it = [float(r["solver_iterations"]) for r in rs if r.get("solver_iterations")]
        sec = [float(r["solver_s"]) for r in rs if r.get("solver_s")]
        item["iterations_mean"] = float(np.mean(it)) if it else math.nan
        item["solve_s_mean"] = float(np.mean(sec)) if sec else math.nan
        out.append(item)
    return out


def mpc_episode_times(rows, mpc_tuning: dict | None) -> dict:
    """{task: {"validation": {horizon: IPOPT s per validation episode}, "test": mean IPOPT s per
    test episode (None without test rows)}} of a benchmark's MPC records (its CSV rows and
    ``mpc_tuning.json``)."""
    out = {}
    for t, rec in (mpc_tuning or {}).items():
        out.setdefault(t, {"validation": {}, "test": None})["validation"] = {
            int(p["horizon"]): p["solve_s"] / p["validation_episodes"] for p in rec["points"]}
    tests = {}
    for r in rows:
        if r["algo"] == MPC and r.get("solver_s"):
            tests.setdefault(r["task"], []).append(float(r["solver_s"]))
    for t, secs in tests.items():
        out.setdefault(t, {"validation": {}, "test": None})["test"] = float(np.mean(secs))
    return out


def mpc_protocol_shortfall(rows, mpc_tuning: dict | None, fallback: dict | None = None) -> dict:
    """MPC's episodes against the protocol's targets, per task, and the IPOPT time (s, one core)
    the missing ones would take at the committed per-episode times.

    ``rows``: the CSV's rows (its ``mpc`` rows: one per test episode, with ``solver_s``);
    ``mpc_tuning``: ``mpc_tuning.json`` ({task: {"points": [{"horizon", "validation_episodes",
    "solve_s"}], "chosen_horizon"}}) or None. Targets: ``PROTOCOL_MPC_VALIDATION_EPISODES``
    validation episodes per horizon, ``DEFAULT_MPC_EPISODES`` test episodes. A missing validation
    episode is costed at its horizon's mean (its ``solve_s`` over its episodes), a missing test
    episode at the mean ``solver_s`` of the task's MPC test rows, or without any at the chosen
    horizon's validation time per episode (None where a task has neither).
    Returns {"validation_target", "test_target", "tasks": [{"task", "validation": {horizon:
    episodes}, "chosen_horizon", "test_episodes", "validation_missing", "test_missing",
    "validation_s", "test_s", "estimated_from"}], "validation_s", "test_s", "unknown",
    "done_s"} (``done_s``: the IPOPT
    time of the committed MPC episodes, validation and test). Every task of ``rows`` is listed:
    one MPC never played has every episode missing (``DEFAULT_MPC_HORIZON``'s horizons), costed
    at ``fallback[task]`` (:func:`mpc_episode_times`' record of another benchmark's task with the
    same dynamics, its ``"from"`` named in the task's ``estimated_from``) when given, else at an
    unknown time (None; ``unknown`` names those tasks)."""
    val_target, test_target = PROTOCOL_MPC_VALIDATION_EPISODES, DEFAULT_MPC_EPISODES
    tests = {}
    for r in rows:
        if r["algo"] == MPC:
            tests.setdefault(r["task"], []).append(float(r["solver_s"]) if r.get("solver_s")
                                                   else math.nan)
    tuning = mpc_tuning or {}
    out, done = [], 0.0
    for t in sorted(set(tests) | set(tuning) | {r["task"] for r in rows}):
        points = tuning.get(t, {}).get("points", [])
        val_missing = {p["horizon"]: max(0, val_target - p["validation_episodes"]) for p in points}
        val_s = sum(m * p["solve_s"] / p["validation_episodes"]
                    for p, m in zip(points, val_missing.values()) if m)
        other = (fallback or {}).get(t) if not points and t not in tests else None
        if not points and t not in tests:  # never tuned nor played: another record's times
            val_missing = {h: val_target for h in DEFAULT_MPC_HORIZON}
            per_h = (other or {}).get("validation", {})
            val_s = (sum(val_target * per_h[h] for h in DEFAULT_MPC_HORIZON)
                     if all(h in per_h for h in DEFAULT_MPC_HORIZON) else None)
        secs = tests.get(t, [])
        test_missing = max(0, test_target - len(secs))
        chosen = [p for p in points if p["horizon"] == tuning.get(t, {}).get("chosen_horizon")]
        per_test = (float(np.mean(secs)) if secs else  # else the chosen horizon's validation
                    chosen[0]["solve_s"] / chosen[0]["validation_episodes"] if chosen else
                    (other or {}).get("test"))
        test_s = test_missing * per_test if per_test is not None else (None if test_missing
                                                                       else 0.0)
        done += sum(p["solve_s"] for p in points) + float(np.nansum(secs))
        out.append({"task": t, "validation": {p["horizon"]: p["validation_episodes"]
                                              for p in points},
                    "chosen_horizon": tuning.get(t, {}).get("chosen_horizon"),
                    "test_episodes": len(secs), "validation_missing": sum(val_missing.values()),
                    "test_missing": test_missing, "validation_s": val_s, "test_s": test_s,
                    "estimated_from": (other or {}).get("from")})
    known = [r["test_s"] for r in out if r["test_s"] is not None]
    return {"validation_target": val_target, "test_target": test_target, "tasks": out,
            "validation_s": sum(r["validation_s"] for r in out if r["validation_s"] is not None),
            "test_s": sum(known), "unknown": [r["task"] for r in out
                                               if r["validation_s"] is None or r["test_s"] is None],
            "done_s": done}


def mpc_horizons(rows) -> dict:
    """{task: [MPC's horizon of its test rows]} (one value per task under the CSV's rules)."""
    out = {}
    for r in rows:
        if r["algo"] == MPC:
            out.setdefault(r["task"], set()).add(int(r.get("mpc_horizon") or 0))
    return {t: sorted(h) for t, h in sorted(out.items())}


def headline(csv_path, n_boot: int = 2000) -> dict:
    """The README's headline from the CSV: per task the mean test cost over all test episodes
    of the learned agents (over their training runs, with a 95% bootstrap interval), of the PD
    law and of tuned SDRE; and, apart, every policy on the optimum's and on MPC's episodes
    (:func:`same_episodes`), never beside the means over all test episodes.

    The PD column is the tuned PD law (``pd_tuned``) where the CSV has it, else the default
    gains' (``pd``).

    Returns {"learned": [algo], "baselines": [the PD column's algo, "sdre_tuned"], "tasks":
    [{"task", "policies": {algo: {"runs", "mean" (point, low, high), "class" (another class
    than the algo's own, or ""), "episodes"}}}], "same_episodes": {"optimal": [...], "mpc":
    [...]}, "mpc_horizons", "test_episodes", "first_test_seed"}."""
    rows = read_rows(csv_path)
    scores, _ = run_scores(rows)
    labels = policy_labels(rows)
    tasks = sorted({t for t, _ in scores})
    learned = [a for a in LEARNED if any((t, a) in scores for t in tasks)]
    baselines = ["pd_tuned" if any(a == "pd_tuned" for _, a in scores) else "pd", REFERENCE]
    out = []
    for t in tasks:
        pols = {}
        for a in list(learned) + baselines:
            if (t, a) not in scores:
                continue
            x = np.array(list(scores[(t, a)].values()))
            pols[a] = {"runs": len(x),
                       "mean": (_interval(x, stats.mean_over_tasks, n_boot) if len(x) > 1
                                else (float(x[0]), math.nan, math.nan)),
                       "class": labels.get((t, a), a)[len(a):].strip(),  # "(TQC)"
                       "episodes": sum(1 for r in rows if r["task"] == t and r["algo"] == a)}
        out.append({"task": t, "policies": pols})
    n_test = max((int(r["episode"]) for r in rows), default=-1) + 1
    return {"learned": learned, "baselines": baselines, "tasks": out, "test_episodes": n_test,
            "same_episodes": {OPTIMAL: same_episodes(rows, OPTIMAL), MPC: same_episodes(rows, MPC)},
            "mpc_horizons": mpc_horizons(rows), "first_test_seed": seed_ranges.TEST.start}
