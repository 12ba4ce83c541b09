"""The interval estimators of ``agents.evaluation.stats`` against hand values and independent routes."""
import numpy as np
import pytest
from scipy import stats as st

from agents.evaluation import stats


def test_iqm_by_hand():
    assert stats.iqm([8, 1, 7, 2, 6, 3, 5, 4]) == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    assert stats.iqm([1, 2, 3, 100]) == pytest.approx(2.5)  # the outlier is trimmed
    with pytest.raises(ValueError):
        stats.iqm([])


def test_probability_of_improvement_by_hand_and_mann_whitney():
    assert stats.probability_of_improvement([1, 2], [3, 4]) == 1.0
    assert stats.probability_of_improvement([3, 4], [1, 2]) == 0.0
    assert stats.probability_of_improvement([1, 3], [2]) == 0.5
    assert stats.probability_of_improvement([2, 2], [2, 2]) == 0.5  # ties count half
    rng = np.random.default_rng(0)
    x, y = rng.normal(0, 1, 30), rng.normal(0.5, 1, 20)
    u = st.mannwhitneyu(y, x).statistic  # pairs where y > x (+ ties / 2)
    assert stats.probability_of_improvement(x, y) == pytest.approx(u / (30 * 20))


def test_stratified_bootstrap_keeps_every_task_and_is_seeded():
    seen = []

    def stat(s):
        seen.append({t: len(v) for t, v in s.items()})
        return stats.mean_over_tasks(s)
    scores = {"a": [1.0, 2.0, 3.0], "b": [10.0, 20.0, 30.0, 40.0, 50.0]}
    r1 = stats.stratified_bootstrap(scores, stat, n_boot=200, seed=3)
    assert all(d == {"a": 3, "b": 5} for d in seen)
    assert r1 == stats.stratified_bootstrap(scores, stats.mean_over_tasks, n_boot=200, seed=3)
    point, lo, hi = r1
    assert point == pytest.approx((2.0 + 30.0) / 2) and lo <= point <= hi
    const = stats.stratified_bootstrap({"a": [5.0] * 4}, stats.iqm_over_runs, n_boot=50)
    assert const == (5.0, 5.0, 5.0)
    with pytest.raises(ValueError, match="confidence"):
        stats.stratified_bootstrap(scores, stats.mean_over_tasks, confidence=1.5)
    with pytest.raises(ValueError, match="scores"):
        stats.stratified_bootstrap({"a": []}, stats.mean_over_tasks)


def test_bootstrap_interval_covers_the_true_mean():
    """95% percentile intervals of the mean of normal samples cover the true mean in roughly
    95% of repeated experiments (fixed seeds: deterministic)."""
    rng = np.random.default_rng(11)
    hits = 0
    trials = 120
    for k in range(trials):
        sample = {"t": rng.normal(3.0, 2.0, 40)}
        _, lo, hi = stats.stratified_bootstrap(sample, stats.mean_over_tasks, n_boot=400, seed=k)
        hits += lo <= 3.0 <= hi
    assert 0.88 <= hits / trials <= 0.99


def test_normalized_score_and_profile():
    np.testing.assert_allclose(stats.normalized_score([900.0, 500.0, 300.0], 900.0, 500.0),
                               [0.0, 1.0, 1.5])
    with pytest.raises(ValueError, match="nonzero"):
        stats.normalized_score(1.0, 2.0, 2.0)
    prof = stats.performance_profile({"a": [0.0, 1.0], "b": [2.0, 2.0, 2.0, 2.0]},
                                     [-1.0, 0.5, 1.5, 3.0])
    # each task weighs equally: task a has 2 runs, task b 4
    np.testing.assert_allclose(prof, [1.0, 0.75, 0.5, 0.0])


def test_poi_interval():
    x = {"a": [1.0, 2.0, 3.0], "b": [1.0, 1.5]}
    y = {"a": [4.0, 5.0, 6.0], "b": [2.0, 3.0]}
    assert stats.poi_interval(x, y, n_boot=100) == (1.0, 1.0, 1.0)
    p, lo, hi = stats.poi_interval(y, x, n_boot=100)
    assert p == lo == hi == 0.0
