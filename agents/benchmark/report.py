"""The benchmark report's data, from the CSV alone: per task the mean and the interquartile mean
over training seeds (a run's score: its mean test cost) with 95% stratified-bootstrap intervals,
the success rate, the probability of improvement over tuned SDRE (on the policy's own episodes),
the optimum's mean cost and the optimality gap (:func:`optimality_gaps`); across tasks the
SDRE-normalised score (0 = zero torque, 1 = tuned SDRE, per task from the baselines' mean test
costs on the policy's episodes) with its interval and its performance profile; the SDRE gain
routes and the solver baselines' outcomes; and the README's headline (:func:`headline`).

Numbers, lists and dicts only: ``python docs/_scripts/benchmark.py`` writes them as the tables
and the figure of docs/benchmark.md and the README.
"""
from __future__ import annotations

import math

import numpy as np

from ..control.mpc.defaults import MPC_COUNTS
from ..evaluation import seeds as seed_ranges
from ..evaluation import stats
from .config import LEARNED, MPC, OPTIMAL, REPORT_ORDER
from .store import ROUTE_NAMES, read_rows

#: the performance profile's thresholds of the normalised score
TAUS = np.linspace(-0.5, 1.5, 81)


def run_scores(rows) -> dict:
    """{(task, algo): {seed: mean test cost}} and success rates, from CSV rows."""
    costs, succ = {}, {}
    for r in rows:
        key = (r["task"], r["algo"])
        costs.setdefault(key, {}).setdefault(int(r["seed"]), []).append(float(r["cost"]))
        succ.setdefault(key, []).append(int(r["success"]))
    return ({k: {s: float(np.mean(v)) for s, v in d.items()} for k, d in costs.items()},
            {k: float(np.mean(v)) for k, v in succ.items()})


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


def policy_labels(rows) -> dict:
    """{(task, algo): label}: the algo, with the class in parentheses where its runs trained
    another one than the algo's own (``sac (TQC)``)."""
    classes = {}
    for r in rows:
        if r.get("algo_class"):
            classes.setdefault((r["task"], r["algo"]), set()).add(r["algo_class"])
    out = {}
    for (t, a), cls in classes.items():
        other = sorted(c for c in cls if c.lower() != a.lower())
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
        ref = by_ep.get((t, "sdre_tuned"))
        for a in algos:
            if (t, a) not in scores:
                continue
            x = np.array(list(scores[(t, a)].values()))
            poi = None
            if ref is not None and a != "sdre_tuned":
                # episode-level, pooled over the runs, against tuned SDRE on the same episodes
                mine = by_ep[(t, a)]
                xe = [c for v in mine.values() for c in v]
                ye = [c for k in mine if k in ref for c in ref[k]]
                poi = float(stats.probability_of_improvement(xe, ye)) if ye else None
            g = gaps.get((t, a))
            per_task.append({
                "task": t, "algo": a, "policy": labels.get((t, a), a), "runs": len(x),
                "episodes": list(per_run[(t, a)].values()),
                "mean": _interval(x, stats.mean_over_tasks, n_boot),
                "iqm": _interval(x, stats.iqm_over_runs, n_boot),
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
        q = (stats.stratified_bootstrap(per, stats.iqm_over_runs, n_boot) if boot
             else (stats.iqm_over_runs(per), math.nan, math.nan))
        aggregate.append({"policy": a, "tasks": len(per), "mean": tuple(m), "iqm": tuple(q)})
    profile = {a: stats.performance_profile(per, TAUS).tolist() for a, per in norm.items()}
    return {"per_task": per_task, "aggregate": aggregate, "routes": route_counts(rows),
            "solvers": solver_outcomes(rows), "gaps": gaps, "profile": profile,
            "taus": TAUS.tolist(), "n_runs_episodes": len(n_eps)}


def route_counts(rows) -> list[dict]:
    """Gain-route counts of the SDRE rows per (task, algo, alpha), summed over episodes:
    [{"task", "policy", "alpha_per_s", "counts": {route: decisions}}]."""
    agg = {}
    for r in rows:
        if r["algo"] not in ("sdre", "sdre_tuned"):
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


def headline(csv_path, n_boot: int = 2000) -> dict:
    """The README's headline from the CSV: per task the learned agents' mean test cost over their
    training runs with its 95% bootstrap interval, tuned SDRE's, MPC's and the optimum's, and the
    gaps to the optimum on the episodes that have one.

    Returns {"learned": [algo], "tasks": [{"task", "policies": {algo: {"runs", "mean" (point,
    low, high), "class" (another class than the algo's own, or ""), "episodes"}}, "gaps": {algo:
    gap or None}}], "test_episodes", "first_test_seed"}."""
    rows = read_rows(csv_path)
    scores, _ = run_scores(rows)
    gaps = optimality_gaps(rows)
    labels = policy_labels(rows)
    tasks = sorted({t for t, _ in scores})
    learned = [a for a in LEARNED if any((t, a) in scores for t in tasks)]
    out = []
    for t in tasks:
        pols = {}
        for a in list(learned) + ["sdre_tuned", MPC, OPTIMAL]:
            if (t, a) not in scores:
                continue
            x = np.array(list(scores[(t, a)].values()))
            pols[a] = {"runs": len(x),
                       "mean": (_interval(x, stats.mean_over_tasks, n_boot) if len(x) > 1
                                else (float(x[0]), math.nan, math.nan)),
                       "class": labels.get((t, a), a)[len(a):].strip(),  # "(TQC)"
                       "episodes": sum(1 for r in rows if r["task"] == t and r["algo"] == a)}
        out.append({"task": t, "policies": pols,
                    "gaps": {a: (gaps[(t, a)]["gap"] if (t, a) in gaps else None)
                             for a in list(learned) + ["sdre_tuned"]}})
    n_test = max((int(r["episode"]) for r in rows), default=-1) + 1
    return {"learned": learned, "tasks": out, "test_episodes": n_test,
            "first_test_seed": seed_ranges.TEST.start}
