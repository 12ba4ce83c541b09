"""Aggregate statistics of a benchmark with intervals (Agarwal et al. 2021, "Deep RL at the
edge of the statistical precipice"; the estimators of ``rliable``, written on numpy/scipy).

Scores here are *costs* (lower is better) unless a function says otherwise. Conventions:

- a task's runs: a 1-D array of per-run scores (a run's score: its mean cost over the test
  episodes), or a 2-D array (runs, episodes) where a statistic needs the episodes;
- ``scores`` for several tasks: ``{task: array (runs,)}``; tasks may have different run counts;
- the **stratified bootstrap** resamples the runs of each task independently (with replacement,
  the task's run count kept), so every replicate has every task, and computes the statistic on
  the replicate; the interval is the percentile interval of ``n_boot`` replicates from a seeded
  generator (the same seed, the same interval).
"""
from __future__ import annotations

import numpy as np
from scipy import stats as _st


def iqm(x) -> float:
    """Interquartile mean: the mean of the middle 50% (``scipy.stats.trim_mean(x, 0.25)``;
    for n a multiple of 4 exactly the mean of the sorted middle half)."""
    x = np.asarray(x, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("iqm of an empty sample")
    return float(_st.trim_mean(x, 0.25))


def _check_scores(scores: dict) -> dict:
    if not scores:
        raise ValueError("scores must hold at least one task")
    out = {}
    for task, x in scores.items():
        a = np.asarray(x, dtype=float)
        if a.ndim != 1 or a.size == 0 or not np.isfinite(a).all():
            raise ValueError(f"scores[{task!r}] must be a non-empty 1-D finite array (one score "
                             f"per run); got shape {a.shape}")
        out[task] = a
    return out


def stratified_bootstrap(scores: dict, statistic, n_boot: int = 2000, confidence: float = 0.95,
                         seed: int = 0):
    """(point, low, high): ``statistic(scores)`` and its percentile interval over the stratified
    bootstrap replicates (see the module doc). ``statistic`` maps ``{task: array}`` to a float."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} must lie in (0, 1)")
    if int(n_boot) < 1:
        raise ValueError(f"n_boot = {n_boot!r} must be an integer in [1, inf)")
    scores = _check_scores(scores)
    rng = np.random.default_rng(seed)
    point = float(statistic(scores))
    reps = np.empty(int(n_boot))
    for b in range(int(n_boot)):
        rep = {t: x[rng.integers(0, x.size, x.size)] for t, x in scores.items()}
        reps[b] = statistic(rep)
    lo, hi = np.quantile(reps, [(1 - confidence) / 2, (1 + confidence) / 2])
    return point, float(lo), float(hi)


def mean_over_tasks(scores: dict) -> float:
    """Mean over tasks of each task's mean over runs."""
    return float(np.mean([np.mean(x) for x in scores.values()]))


def iqm_over_runs(scores: dict) -> float:
    """IQM of all runs of all tasks pooled (``rliable``'s aggregate IQM)."""
    return iqm(np.concatenate([np.asarray(x, dtype=float) for x in scores.values()]))


def probability_of_improvement(costs_x, costs_y) -> float:
    """P(X < Y): the probability that a run of X has a lower cost than a run of Y (ties count
    1/2), i.e. the Mann-Whitney U statistic over ``len(x) * len(y)``."""
    x = np.asarray(costs_x, dtype=float).ravel()
    y = np.asarray(costs_y, dtype=float).ravel()
    if x.size == 0 or y.size == 0:
        raise ValueError("probability_of_improvement needs two non-empty samples")
    diff = y[None, :] - x[:, None]
    return float(((diff > 0) + 0.5 * (diff == 0)).mean())


def average_probability_of_improvement(costs_x: dict, costs_y: dict) -> float:
    """Mean over the common tasks of :func:`probability_of_improvement` (``rliable``'s)."""
    tasks = sorted(set(costs_x) & set(costs_y))
    if not tasks:
        raise ValueError("the two score sets share no task")
    return float(np.mean([probability_of_improvement(costs_x[t], costs_y[t]) for t in tasks]))


def poi_interval(costs_x: dict, costs_y: dict, n_boot: int = 2000, confidence: float = 0.95,
                 seed: int = 0):
    """(point, low, high) of :func:`average_probability_of_improvement` with both sets
    resampled per task (independently, stratified)."""
    tasks = sorted(set(costs_x) & set(costs_y))
    joint = {("x", t): costs_x[t] for t in tasks} | {("y", t): costs_y[t] for t in tasks}

    def stat(s):
        return average_probability_of_improvement({t: s["x", t] for t in tasks},
                                                  {t: s["y", t] for t in tasks})
    return stratified_bootstrap(joint, stat, n_boot, confidence, seed)


def normalized_score(cost, zero_cost: float, reference_cost: float):
    """``(zero_cost - cost) / (zero_cost - reference_cost)``: 0 for zero torque's cost, 1 for
    the reference's (tuned SDRE), above 1 better than the reference (higher is better)."""
    span = float(zero_cost) - float(reference_cost)
    if not np.isfinite(span) or span == 0.0:
        raise ValueError(f"zero_cost - reference_cost = {span!r} must be finite and nonzero")
    return (float(zero_cost) - np.asarray(cost, dtype=float)) / span


def performance_profile(normalized: dict, taus) -> np.ndarray:
    """Fraction of all runs (pooled over tasks, each task weighted equally) whose normalized
    score exceeds each ``tau`` (higher scores better): (len(taus),)."""
    normalized = _check_scores(normalized)
    taus = np.asarray(taus, dtype=float)
    per_task = [np.mean(x[:, None] > taus[None, :], axis=0) for x in normalized.values()]
    return np.mean(per_task, axis=0)


# ------------------------------------------------------------------ costs relative to a yardstick
def log_cost_ratio(costs, reference_costs):
    """``log(cost / reference)`` of paired costs (the same episodes): 0 at the reference's cost,
    +log 2 at twice it, -log 2 at half; a diverging policy shows as a large positive score
    instead of saturating as :func:`normalized_score` does when zero torque diverges too (lower
    is better). Both must be positive and finite."""
    c = np.asarray(costs, dtype=float)
    r = np.asarray(reference_costs, dtype=float)
    for name, a in (("costs", c), ("reference_costs", r)):
        if not (np.isfinite(a).all() and (a > 0).all()):
            raise ValueError(f"{name} must be positive and finite; got {a.ravel()[:5]}...")
    return np.log(c) - np.log(r)


def ratio_profile(log_ratios: dict, taus) -> np.ndarray:
    """Fraction of all runs (each task weighted equally) whose cost is at most ``exp(tau)``
    times the reference's (``log_ratio <= tau``), for each ``tau``: (len(taus),)."""
    log_ratios = _check_scores(log_ratios)
    taus = np.asarray(taus, dtype=float)
    per_task = [np.mean(x[:, None] <= taus[None, :], axis=0) for x in log_ratios.values()]
    return np.mean(per_task, axis=0)


# ------------------------------------------------------------------------- paired (same starts)
def _paired(costs_x, costs_y):
    x = np.asarray(costs_x, dtype=float).ravel()
    y = np.asarray(costs_y, dtype=float).ravel()
    if x.size == 0 or x.shape != y.shape:
        raise ValueError(f"paired statistics need two non-empty samples of the same episodes; "
                         f"got {x.size} and {y.size} costs")
    return x, y


def paired_win_rate(costs_x, costs_y) -> float:
    """The fraction of the shared episodes (the same starts, in the same order) on which X costs
    less than Y; a tie counts 1/2."""
    x, y = _paired(costs_x, costs_y)
    return float(((x < y) + 0.5 * (x == y)).mean())


def paired_interval(costs_x, costs_y, statistic, n_boot: int = 2000, confidence: float = 0.95,
                    seed: int = 0):
    """(point, low, high) of ``statistic(x, y)`` with the **episodes** resampled as pairs (an
    episode's two costs stay together), a seeded percentile bootstrap."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} must lie in (0, 1)")
    if int(n_boot) < 1:
        raise ValueError(f"n_boot = {n_boot!r} must be an integer in [1, inf)")
    x, y = _paired(costs_x, costs_y)
    rng = np.random.default_rng(seed)
    reps = np.empty(int(n_boot))
    for b in range(int(n_boot)):
        i = rng.integers(0, x.size, x.size)
        reps[b] = statistic(x[i], y[i])
    lo, hi = np.quantile(reps, [(1 - confidence) / 2, (1 + confidence) / 2])
    return float(statistic(x, y)), float(lo), float(hi)


def mean_relative_gap(costs_x, costs_y) -> float:
    """Mean over the shared episodes of ``(x - y) / y`` (X's gap to Y on each start)."""
    x, y = _paired(costs_x, costs_y)
    if not (y > 0).all():
        raise ValueError("mean_relative_gap: the reference costs must be positive")
    return float(np.mean((x - y) / y))
