"""The aggregate statistics over seeds (quadsmc.rl.stats) against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadsmc.rl import stats


def test_iqm_cuts_a_quarter_at_each_end() -> None:
    assert stats.iqm([1, 2, 3, 4, 5, 6, 7, 8]) == 4.5  # (3 + 4 + 5 + 6) / 4
    assert stats.iqm([1, 2, 3, 4, 100]) == 3.0  # 5 entries: 1 cut at each end
    assert stats.iqm([[1.0, 2.0], [3.0, 4.0]]) == 2.5  # over every entry of the matrix
    assert stats.iqm([7.0]) == 7.0


def test_iqm_is_scipys_trimmed_mean() -> None:
    scipy_stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(0)
    for shape in [(5, 1), (5, 7), (10, 8), (3, 3)]:
        x = rng.lognormal(size=shape)
        assert stats.iqm(x) == pytest.approx(
            scipy_stats.trim_mean(x, 0.25, axis=None), rel=1e-12)


def test_crashes_score_inf_and_dominate_beyond_a_quarter() -> None:
    assert stats.iqm([1.0, 2.0, 3.0, math.inf]) == 2.5  # the crash is trimmed
    assert stats.iqm([1.0, math.inf, math.inf, math.inf]) == math.inf


def test_bootstrap_interval_of_two_runs() -> None:
    # Means of two runs resampled: 0, 0.5, 1 with probabilities 1/4, 1/2, 1/4.
    lo, hi = stats.stratified_bootstrap([0.0, 1.0], lambda r: r.mean(axis=1), seed=3)
    assert (lo, hi) == (0.0, 1.0)
    a = stats.aggregate([[2.0], [2.0], [2.0]])
    assert a["iqm"] == 2.0 and a["iqm_ci"] == [2.0, 2.0]  # no spread, no interval


def test_bootstrap_resamples_runs_within_each_task() -> None:
    # Task 0 scores 0 on both runs, task 1 scores 10: a stratified replicate always holds two
    # 0s and two 10s (IQM 5); resampling across tasks would give [0, 0, 0, 0] too.
    a = stats.aggregate([[0.0, 10.0], [0.0, 10.0]])
    assert a["iqm"] == 5.0 and a["iqm_ci"] == [5.0, 5.0]


def test_rate_and_its_interval() -> None:
    r = stats.rate([[True, False], [False, False]])
    assert r["rate"] == 0.25
    # Task 0's resampled pair holds 0, 1 or 2 crashes; task 1's none: rates 0, 1/4, 1/2.
    assert r["ci"] == [0.0, 0.5]
    assert stats.rate([[False] * 8] * 5)["ci"] == [0.0, 0.0]


def test_intervals_are_seeded() -> None:
    x = np.random.default_rng(1).normal(size=(5, 8))
    assert stats.aggregate(x, seed=4) == stats.aggregate(x, seed=4)
    lo, hi = stats.aggregate(x)["iqm_ci"]
    assert lo <= stats.iqm(x) <= hi


def test_bad_scores_are_refused() -> None:
    with pytest.raises(ValueError, match="NaN"):
        stats.iqm([1.0, float("nan")])
    with pytest.raises(ValueError, match="shape"):
        stats.iqm([])
    with pytest.raises(ValueError, match="shape"):
        stats.iqm(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="reps"):
        stats.stratified_bootstrap([1.0], np.mean, reps=0)
    with pytest.raises(ValueError, match="same tasks"):
        stats.per_run([[1.0, 2.0], [1.0]])
