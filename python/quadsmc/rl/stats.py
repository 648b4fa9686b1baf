"""Aggregate statistics of learned contenders over training seeds, in the form the RL community
reports them (Agarwal et al., "Deep RL at the Edge of the Statistical Precipice", NeurIPS 2021,
the ``rliable`` library): the interquartile mean (IQM) of a score matrix of ``runs × tasks``
and its 95 % stratified-bootstrap percentile interval, and rates (crash, success) with the same
interval.

Written here, with numpy only, rather than taken from ``rliable``: its last release (1.2.0,
2024) requires ``arch < 8``, and ``arch`` 7.x fails to import beside pandas 3 (a
``deprecate_kwarg`` signature change), so depending on it would pin pandas below 3 in every RL
environment. The definitions are rliable's:

* **IQM**: the 25 % trimmed mean over every entry of the matrix (``scipy.stats.trim_mean(x,
  0.25, axis=None)``: ``⌊n/4⌋`` entries cut at each end of the ``n`` sorted scores);
* **stratified bootstrap**: a replicate resamples the runs with replacement *within each task*
  (``StratifiedBootstrap`` without task bootstrap), the statistic is computed on each replicate
  and the interval is the replicates' 2.5th and 97.5th percentiles (``method="percentile"``).

Lower is better for every score the benchmark aggregates (errors, CF2); a crashed flight scores
``inf`` (worse than any finite score), so the IQM stays finite while at most a quarter of the
flights crash and says ``inf`` beyond. A deterministic controller is one run: its interval is
its point.

>>> iqm([[1.0, 2.0], [3.0, 4.0]])  # 4 entries: 1 cut at each end
2.5
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

__all__ = ["REPS", "aggregate", "iqm", "per_run", "rate", "stratified_bootstrap"]

REPS = 10_000
"""Bootstrap replicates (rliable's default is 50 000; 10 000 puts the 2.5th and 97.5th
percentiles of five seeds within a few thousandths of their limit at a fifth of the cost)."""

CONFIDENCE = 0.95


def _matrix(scores: Any) -> np.ndarray:
    """``scores`` as a float matrix ``runs × tasks`` (a 1-D sequence is one task), checked."""
    x = np.asarray(scores, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] == 0 or x.shape[1] == 0:
        raise ValueError(f"scores must be a non-empty runs × tasks matrix, got shape {x.shape}")
    if np.isnan(x).any():
        raise ValueError("scores contain NaN (a crash scores inf, not NaN)")
    return x


def _iqm_rows(x: np.ndarray) -> np.ndarray:
    """The IQM of each row of ``x`` (a replicate's scores, flattened)."""
    n = x.shape[1]
    k = n // 4
    s = np.sort(x, axis=1)[:, k:n - k]
    with np.errstate(invalid="ignore"):  # inf - inf cannot arise: sorted, one sign
        return s.mean(axis=1)


def iqm(scores: Any) -> float:
    """The interquartile mean of every entry of ``scores`` (``runs × tasks``, or one task)."""
    x = _matrix(scores)
    return float(_iqm_rows(x.reshape(1, -1))[0])


def stratified_bootstrap(
    scores: Any,
    statistic: Callable[[np.ndarray], np.ndarray],
    *,
    reps: int = REPS,
    confidence: float = CONFIDENCE,
    seed: int = 0,
) -> tuple[float, float]:
    """The percentile interval of ``statistic`` over ``reps`` stratified-bootstrap replicates
    of ``scores`` (runs resampled with replacement within each task); ``statistic`` maps a
    ``reps × entries`` array of replicates to one value per replicate. Seeded: the same scores
    give the same interval."""
    x = _matrix(scores)
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    runs, tasks = x.shape
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, runs, size=(reps, runs, tasks))
    replicates = x[idx, np.arange(tasks)[None, None, :]].reshape(reps, runs * tasks)
    values = np.asarray(statistic(replicates), dtype=np.float64)
    tail = 100.0 * (1.0 - confidence) / 2.0
    # "lower"/"higher": the interval's ends are values some replicate took (exact on small
    # tables, and inf stays inf).
    lo = float(np.percentile(values, tail, method="lower"))
    hi = float(np.percentile(values, 100.0 - tail, method="higher"))
    return lo, hi


def aggregate(scores: Any, *, seed: int = 0, reps: int = REPS) -> dict[str, Any]:
    """IQM, mean and median of ``scores`` (``runs × tasks``) with the IQM's 95 % interval:
    ``{"runs", "tasks", "iqm", "iqm_ci", "mean", "median"}`` (``inf`` where crashes dominate)."""
    x = _matrix(scores)
    return {
        "runs": int(x.shape[0]),
        "tasks": int(x.shape[1]),
        "iqm": iqm(x),
        "iqm_ci": list(stratified_bootstrap(x, _iqm_rows, seed=seed, reps=reps)),
        "mean": float(x.mean()),
        "median": float(np.median(x)),
    }


def rate(flags: Any, *, seed: int = 0, reps: int = REPS) -> dict[str, Any]:
    """The share of true ``flags`` (``runs × tasks``: crashed, succeeded) with its 95 %
    stratified-bootstrap interval: ``{"runs", "tasks", "rate", "ci"}``."""
    x = _matrix(np.asarray(flags, dtype=bool).astype(np.float64))
    return {
        "runs": int(x.shape[0]),
        "tasks": int(x.shape[1]),
        "rate": float(x.mean()),
        "ci": list(stratified_bootstrap(x, lambda r: r.mean(axis=1), seed=seed, reps=reps)),
    }


def per_run(values: Sequence[Sequence[float]]) -> list[list[float]]:
    """``values`` (one list per run) as a rectangular ``runs × tasks`` list, refused when the
    runs flew different numbers of tasks."""
    lengths = {len(v) for v in values}
    if len(lengths) != 1:
        raise ValueError(f"every run must score the same tasks, got lengths {sorted(lengths)}")
    return [list(map(float, v)) for v in values]
