"""Seed sets: one training run per seed in ``OUT/seed_<n>`` (``quadsmc train --seeds``), found
again by :func:`seed_runs` and stood for by its median seed (:func:`median_run`)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

from quadsmc.rl.train import TrainResult, train
from quadsmc.rl.zoo import check_hyperparams, load_hyperparams

__all__ = ["SEED_DIR", "median_run", "seed_runs", "train_seeds"]

SEED_DIR = "seed_{}"
"""A seed set's run directories: ``OUT/seed_<n>`` (:func:`train_seeds`, :func:`seed_runs`)."""

# What must match for a finished run to stand for a seed of a set (the rest, such as the
# command line, may differ).
_SAME_RUN = ("algo", "task", "action_mode", "backend", "env_kwargs", "hyperparams", "seed",
             "timesteps_requested", "max_minutes")


def train_seeds(
    algo: str, task: str, out: str, *, seeds: Sequence[int], **kwargs: Any
) -> list[tuple[int, TrainResult]]:
    """:func:`train` once per seed of ``seeds``, one after another, into ``out/seed_<n>``
    (``kwargs``: :func:`train`'s). A seed whose directory holds a finished run of the same
    settings (its ``training.json``) is not trained again, so an interrupted set resumes where
    it stopped; the returned results are every seed's, in ``seeds``' order."""
    if not seeds:
        raise ValueError("seeds: name at least one seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds: each seed once, got {list(seeds)}")
    done: list[tuple[int, TrainResult]] = []
    verbose = kwargs.get("verbose", True)
    for i, seed in enumerate(seeds):
        d = Path(out) / SEED_DIR.format(seed)
        previous = _finished(d)
        if previous is not None:
            probe = _settings(algo, task, seed, kwargs)
            if all(previous.get(k) == probe.get(k) for k in probe):
                if verbose:
                    print(f"seed {seed} ({i + 1}/{len(seeds)}): finished already in {d}, "
                          "skipped", flush=True)
                done.append((seed, TrainResult(d, previous, reused=True)))
                continue
        if verbose:
            print(f"seed {seed} ({i + 1}/{len(seeds)}) into {d}", flush=True)
        done.append((seed, train(algo, task, str(d), seed=seed, **kwargs)))
    return done


def _settings(algo: str, task: str, seed: int, kw: Mapping[str, Any]) -> dict[str, Any]:
    """The record fields of :data:`_SAME_RUN` a run of these arguments would write (those
    knowable before it runs)."""
    max_minutes = kw.get("max_minutes", 15.0)
    if max_minutes is not None and max_minutes <= 0:
        max_minutes = None
    out = {
        "algo": algo, "task": task, "seed": seed,
        "action_mode": kw.get("action_mode", "rotor_speeds"),
        "backend": kw.get("backend", "analytic"),
        "env_kwargs": dict(kw.get("env_kwargs") or {}),
        "max_minutes": max_minutes,
        "hyperparams": check_and_record(algo, kw.get("hyperparams")),
    }
    if kw.get("timesteps") is not None:
        out["timesteps_requested"] = int(kw["timesteps"])
    return out


def check_and_record(algo: str, hyperparams: Optional[str]) -> dict[str, Any]:
    """The hyperparameters as a run records them (``training.json``'s ``hyperparams``)."""
    hp = load_hyperparams(algo, hyperparams)
    check_hyperparams(hp, hyperparams or f"{algo}.yml")
    return dict(hp)


def _finished(d: Path) -> Optional[dict[str, Any]]:
    """The record of the finished run in ``d``, or ``None`` (no run, or an unreadable one:
    trained again)."""
    try:
        rec = json.loads((d / "training.json").read_text())
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and (d / "model.zip").is_file() else None


def seed_runs(directory: Union[str, Path]) -> list[tuple[int, Path]]:
    """The runs of a seed set (``directory/seed_<n>`` holding a ``training.json``), by seed;
    empty when ``directory`` is a single run or holds none."""
    d = Path(directory)
    runs = []
    if d.is_dir():
        for sub in d.iterdir():
            name = sub.name
            if (name.startswith("seed_") and name[5:].isdigit()
                    and (sub / "training.json").is_file()):
                runs.append((int(name[5:]), sub))
    return sorted(runs)


def median_run(directory: Union[str, Path]) -> Path:
    """One run of ``directory``: itself, or for a seed set the median seed's by the validation
    error of the model it kept (``training.json``'s ``kept.validation_error``; of an even
    count the lower middle), the set's representative where one policy is flown (the
    robustness study)."""
    runs = seed_runs(directory)
    if not runs:
        return Path(directory)

    def validation(run: tuple[int, Path]) -> tuple[float, int]:
        rec = json.loads((run[1] / "training.json").read_text())
        v = (rec.get("kept") or {}).get("validation_error")
        return (float(v) if isinstance(v, (int, float)) else math.inf, run[0])

    ranked = sorted(runs, key=validation)
    return ranked[(len(ranked) - 1) // 2][1]
