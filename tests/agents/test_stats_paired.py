"""Paired statistics and the log-ratio aggregate, checked by hand."""
import math

import numpy as np
import pytest

from agents.evaluation.stats import (iqm, log_cost_ratio, mean_relative_gap, paired_interval,
                          paired_win_rate, probability_of_improvement, ratio_profile,
                          stratified_bootstrap)


def test_paired_win_rate_counts_episodes_not_pairs_of_runs():
    """A policy that beats the reference on every start wins 1.0 paired, while the unpaired
    Mann-Whitney statistic can say far less (the starts differ much more than the policies)."""
    ref = np.array([100.0, 200.0, 300.0, 400.0, 500.0])
    x = ref - 1.0
    assert paired_win_rate(x, ref) == 1.0
    assert probability_of_improvement(x, ref) == pytest.approx(0.6)  # 15 of 25 pairs
    assert paired_win_rate(ref, ref) == 0.5


def test_paired_statistics_refuse_unpaired_samples():
    with pytest.raises(ValueError, match="same episodes"):
        paired_win_rate([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="same episodes"):
        paired_win_rate([], [])


def test_paired_interval_keeps_pairs_together():
    rng = np.random.default_rng(1)
    ref = rng.uniform(100, 1000, 200)
    x = ref * 0.9  # 10% better on every start, whatever the start's difficulty
    point, lo, hi = paired_interval(x, ref, mean_relative_gap, n_boot=500)
    assert point == pytest.approx(-0.1) and lo == pytest.approx(-0.1) and hi == pytest.approx(-0.1)
    point, lo, hi = paired_interval(x, ref, paired_win_rate, n_boot=500)
    assert (point, lo, hi) == (1.0, 1.0, 1.0)
    again = paired_interval(x, ref, paired_win_rate, n_boot=500)
    assert again == (point, lo, hi)


def test_log_ratio_shows_a_divergence():
    ref = np.array([100.0, 100.0])
    assert log_cost_ratio([200.0, 50.0], ref) == pytest.approx([math.log(2), -math.log(2)])
    diverged = log_cost_ratio([1e20, 100.0], ref)
    assert diverged[0] == pytest.approx(math.log(1e18))
    with pytest.raises(ValueError, match="costs"):
        log_cost_ratio([np.inf, 1.0], ref)
    with pytest.raises(ValueError, match="reference_costs"):
        log_cost_ratio([1.0, 1.0], [0.0, 1.0])


def test_ratio_profile_by_hand():
    scores = {"a": np.array([0.0, math.log(2), math.log(40)]), "b": np.array([-0.1])}
    prof = ratio_profile(scores, [-0.2, 0.0, math.log(2), math.log(10)])
    np.testing.assert_allclose(prof, [0.0, (1 / 3 + 1) / 2, (2 / 3 + 1) / 2, (2 / 3 + 1) / 2])


def test_iqm_of_log_ratios_with_an_interval():
    scores = {"a": np.log([1.0, 1.1, 0.9, 1.0, 38.0]), "b": np.log([0.95, 1.0, 1.05, 1.0, 1.0])}
    pooled = lambda s: iqm(np.concatenate(list(s.values())))  # noqa: E731
    point, lo, hi = stratified_bootstrap(scores, pooled, n_boot=300)
    assert lo <= point <= hi
    assert abs(point) < 0.05  # the IQM trims the one diverged run
