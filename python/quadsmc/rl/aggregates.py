"""The benchmark's rows stated over their runs (``benchmark.json``'s ``aggregates``): a seed
set's seeds together, a single policy or a controller as one run, in the form of
:mod:`quadsmc.rl.stats` (docs/BENCHMARK.md, "Seed sets and intervals")."""

from __future__ import annotations

import functools
import math
from typing import Any, Mapping, Optional, Sequence

from quadsmc import _core
from quadsmc.rl import stats
from quadsmc.tables import metric

__all__ = ["aggregates", "aggregates_markdown"]

SCENARIOS: list[str] = list(_core.SCENARIOS)


def _score(f: Mapping[str, Any], key: str) -> float:
    """A flight's score for the aggregates (lower is better): ``inf`` for a crash or a flight
    without metrics."""
    if f["crashed"]:
        return math.inf
    m = f.get("metrics") or {}
    if key == "final_position_error":
        v = f.get(key)
    elif key == "position_mse":  # Σ MSE over x, y, z: CF2 without its attitude terms
        ch = m.get("channels")
        v = None if not ch else float(sum(c["mse"] for c in ch[3:6]))
    else:
        v = m.get(key)
    return math.inf if v is None else float(v)


def _flight(run: Mapping[str, Any], task: str) -> Mapping[str, Any]:
    return next(f for f in run["flights"] if f["task"] == task)


def _table(runs: Sequence[Mapping[str, Any]], task_ids: Sequence[str],
           key: str) -> list[list[float]]:
    """Scores ``runs × tasks`` of ``key`` (:func:`_score`)."""
    return stats.per_run([[_score(_flight(r, t), key) for t in task_ids] for r in runs])


def _flags(runs: Sequence[Mapping[str, Any]], task_ids: Sequence[str],
           key: str) -> list[list[bool]]:
    """Flags ``runs × tasks`` of ``key`` (crashed, success)."""
    return [[bool(_flight(r, t)[key]) for t in task_ids] for r in runs]


def aggregates(results: Sequence[Mapping[str, Any]], seed: int = 0) -> list[dict[str, Any]]:
    """Every contender over its runs (a seed set's seeds, or one run for a single policy and
    for a deterministic controller), as :mod:`quadsmc.rl.stats` states them: the IQM with its
    95 % stratified-bootstrap interval of the final position error over the paper's scenarios,
    of hover's, and of CF2 over the seven tracking scenarios (a crash scores ``inf``); the
    paper crash rate and the random success rate with intervals; for a residual policy also
    CF2 over its base controller's at 1 kHz on the same task (tasks the base crashed are left
    out)."""
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in results:
        groups.setdefault(str(r.get("group") or r["name"]), []).append(r)
    by_name = {r["name"]: r for r in results}
    out = []
    for name, runs in groups.items():
        ids = [f["task"] for f in runs[0]["flights"]]
        paper = [t for t in ids if t in SCENARIOS]
        track = [t for t in paper if t != "hover"]
        random = [t for t in ids if t not in SCENARIOS]
        table = functools.partial(_table, runs)
        flags = functools.partial(_flags, runs)

        entry: dict[str, Any] = {
            "name": name, "kind": runs[0]["kind"], "runs": len(runs),
            "seeds": [r.get("seed") for r in runs],
        }
        if paper:
            entry["paper_final_position_error"] = stats.aggregate(
                table(paper, "final_position_error"), seed=seed)
            entry["paper_crash"] = stats.rate(flags(paper, "crashed"), seed=seed)
        if "hover" in paper:
            entry["hover_final_position_error"] = stats.aggregate(
                table(["hover"], "final_position_error"), seed=seed)
        if track:
            entry["tracking_cf2"] = stats.aggregate(table(track, "cf2"), seed=seed)
            entry["tracking_position_mse"] = stats.aggregate(
                table(track, "position_mse"), seed=seed)
        if random:
            entry["random_success"] = stats.rate(flags(random, "success"), seed=seed)
        base = by_name.get(f"{runs[0].get('base')} tuned rotors 1000Hz")
        if base is not None and track:
            for key in ("cf2", "position_mse"):
                base_score = {f["task"]: _score(f, key) for f in base["flights"]}
                kept = [t for t in track if 0 < base_score[t] < math.inf]
                if kept:
                    ratios = [[v / base_score[t] for v, t in zip(row, kept)]
                              for row in table(kept, key)]
                    entry[f"tracking_{key}_over_base"] = {
                        "base": base["name"], "tasks": kept,
                        **stats.aggregate(ratios, seed=seed),
                    }
        out.append(_finite_or_null(entry))
    return out


def _finite_or_null(x: Any) -> Any:
    """``x`` with every non-finite float as ``None`` (JSON ``null``: an IQM or mean that
    crashes dominate)."""
    if isinstance(x, dict):
        return {k: _finite_or_null(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite_or_null(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _interval(a: Optional[Mapping[str, Any]], digits: int = 3, key: str = "iqm",
              ci: str = "iqm_ci") -> str:
    """``IQM [lo, hi]`` (or a rate and its interval); the point alone for one run. In an
    aggregate ``None`` is an infinite score (crashes dominate): ``∞``."""
    if a is None:
        return "–"

    def show(v: Optional[float]) -> str:
        return "∞" if v is None else metric(v, digits)

    if a["runs"] == 1:
        return show(a[key])
    lo, hi = a[ci]
    return f"{show(a[key])} [{show(lo)}, {show(hi)}]"


def aggregates_markdown(aggs: Sequence[Mapping[str, Any]]) -> list[str]:
    """The table "Learned contenders over their seeds" of ``benchmark.md`` (with the residual
    policies' base controllers beside them); empty without learned contenders."""
    learned = [a for a in aggs if a["kind"] != "controller"]
    if not learned:
        return []
    # The base controllers of the residual policies, beside them (one run: their points).
    bases = {(a.get("tracking_cf2_over_base") or {}).get("base") for a in learned}
    learned += [a for a in aggs if a["kind"] == "controller" and a["name"] in bases]
    lines = [
        "", "## Learned contenders over their seeds", "",
        "IQM over seeds × tasks with its 95 % stratified-bootstrap interval (rliable's form; "
        "a crash scores inf); rates over seeds × tasks with the same interval. One seed: the "
        "point alone.", "",
        "| contender | seeds | paper: crash rate | hover final e_p (m) | paper final e_p (m) | "
        "tracking CF2 | CF2 / base | tracking position MSE (m²) | position MSE / base | "
        "random: success rate |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for a in learned:
        over = a.get("tracking_cf2_over_base")
        pos_over = a.get("tracking_position_mse_over_base")
        lines.append(
            f"| {a['name']} | {a['runs']} | "
            f"{_interval(a.get('paper_crash'), 2, 'rate', 'ci')} | "
            f"{_interval(a.get('hover_final_position_error'))} | "
            f"{_interval(a.get('paper_final_position_error'))} | "
            f"{_interval(a.get('tracking_cf2'))} | "
            f"{_interval(over, 3) + ' (' + over['base'] + ')' if over else '–'} | "
            f"{_interval(a.get('tracking_position_mse'))} | "
            f"{_interval(pos_over, 3) if pos_over else '–'} | "
            f"{_interval(a.get('random_success'), 2, 'rate', 'ci')} |")
    return lines
