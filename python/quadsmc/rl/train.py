"""``quadsmc train``: PPO and SAC from stable-baselines3 on ``QuadSMC-v0`` over the native vector
env, with a training record (seed, command, wall time, learning curve) beside the model.

Needs the ``rl`` extra (``pip install quadsmc[rl]``: stable-baselines3, torch, PyYAML); the core
package never imports them. Hyperparameters are rl-zoo3 YAML files keyed by env id
(``quadsmc/rl/hyperparams/ppo.yml``, ``sac.yml``); the tasks' env arguments are :data:`TASKS`.
Of rl-zoo3's keys beyond the algorithm's own it reads ``n_envs``, ``n_timesteps``, ``policy``,
``normalize``, ``vec_env_wrapper`` (e.g. :func:`quadsmc.rl.memory.VecErrorIntegral`, the
policy's integral of the position error) and ``callback`` (e.g.
:func:`quadsmc.rl.callbacks.ExplorationDecay`, which narrows the action noise late in training);
``env_kwargs`` (``--env-kwargs``, rl-zoo3's option)
lays env arguments over every part of the task (:func:`task_parts`).

A run writes into ``out``:

* ``model.zip`` — the SB3 model: with ``keep="best"`` (the default) the one of the
  learning-curve point with the lowest validation error (:data:`VALIDATION_SEEDS`: four random
  hover tasks the benchmark does not fly; early stopping, as rl-zoo3's ``best_model.zip``),
  and the last one in ``last_model.zip``; with ``keep="last"`` the last;
* ``normalize.json`` — the observation normaliser's running mean and variance (VecNormalize's
  statistics, plain numbers: no pickle) of that model, when the hyperparameters normalise the
  observation;
* ``training.json`` — algorithm, task, env arguments, hyperparameters, the policy's memory
  (``error_integral``), seed, the exact command, steps, wall time, steps per second, library
  versions, the final evaluation and which model was kept (``kept``);
* ``learning_curve.csv`` / ``learning_curve.png`` — per evaluation (taken between updates):
  steps, wall time, the training episodes' mean return, the deterministic policy's final
  position error and crash on the paper's hover (20 s), flown by the benchmark's own rollout,
  and its validation error.

The files appear together when the run ends (:func:`quadsmc.files.run_directory`): a run that
fails leaves the directory as it was, and retraining into it removes the files of
:data:`OUTPUTS` the new run does not write.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import math
import platform
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from quadsmc import files
from quadsmc._optional import require, require_rl
from quadsmc.gym.env import make_config
from quadsmc.rl.zoo import (
    check_hyperparams,
    check_policy_kwargs,
    check_task,
    class_specs,
    literal,
    load_hyperparams,
    resolve_class,
    schedule,
)

__all__ = [
    "ALGOS", "TASKS", "TrainResult", "load_hyperparams", "require_rl", "task_parts", "train",
]

ALGOS = ("ppo", "sac")
ENV_ID = "QuadSMC-v0"

# The reward's yaw term on the continuous error: the turn the controllers make (ψ from 0 to
# ψd = 5 or 10 rad the long way) and the one Table 3's ψ ISE counts. A crash costs 200, not the
# default 10: 3 m and 10 rad of error cost 19 per second, so with 10 an early crash is the
# cheapest way out of a 20 s episode (a first run learnt exactly that). The distance term
# (1 per metre per second) keeps a pull to the set-point where the squared one fades: without
# it PPO settled 0.25-0.4 m off the paper's hover set-point.
_REWARD = {"wrap_yaw": False, "crash": 200.0, "distance": 1.0}

_HOVER: dict[str, Any] = {
    "scenario": "hover",
    "episode_seconds": 20.0,
    "randomize": 0.05,
    "reward": _REWARD,
    # Start within ±1 m of the origin (on or above the ground) and ±1 rad; set-point within
    # ±1.5 m of the paper's (1, 2, 2) and ±6 rad of its 5 rad yaw.
    "task": {"start": 1.0, "start_yaw": 1.0, "setpoint": 1.5, "setpoint_yaw": 6.0},
}


def _track(scenario: str) -> dict[str, Any]:
    return {
        "scenario": scenario,
        "randomize": 0.1,
        "reward": _REWARD,
        "task": {"start": 0.3, "start_yaw": 0.5},
    }


TASKS: dict[str, list[tuple[float, dict[str, Any]]]] = {
    # (share of the vector env's envs, env arguments)
    "hover": [(1.0, _HOVER)],
    "track": [
        (0.4, _track("input_variation")),
        (0.3, _track("circle_disturbed")),
        (0.3, _track("noise")),
    ],
    "all": [
        (0.5, _HOVER),
        (0.2, _track("input_variation")),
        (0.15, _track("circle_disturbed")),
        (0.15, _track("noise")),
    ],
}
"""Training tasks: (a) ``hover``, from a random start to a random set-point (20 s episodes, the
paper's length, domain randomisation ±5 %); (b) ``track``, the paper's disturbed references
from a randomised start with ±10 % parameters; ``all``, both in one vector env. Each entry is a
share of the ``n_envs`` envs and the env arguments (:class:`quadsmc.QuadSMCEnv`'s) of that
share. Every task's reward has the distance term and a crash penalty of 200."""


class MultiTaskVecEnv:
    """Several native vector envs (one per task share) as one SB3 ``VecEnv``: env indices run
    through the shares in order; ``seed(s)`` seeds env ``i`` with ``s + i`` across all."""

    def __new__(cls, parts: Sequence[Any]) -> Any:
        VecEnv = require("stable_baselines3.common.vec_env", "rl").VecEnv

        class _MultiTask(VecEnv):  # type: ignore[misc, valid-type]
            def __init__(self, parts: Sequence[Any]) -> None:
                self.parts = list(parts)
                n = sum(p.num_envs for p in self.parts)
                self._offsets = np.cumsum([0] + [p.num_envs for p in self.parts])
                super().__init__(n, self.parts[0].observation_space, self.parts[0].action_space)

            def reset(self) -> np.ndarray:
                out = []
                for k, p in enumerate(self.parts):
                    seeds = self._seeds[self._offsets[k] : self._offsets[k + 1]]
                    p._seeds = list(seeds)
                    out.append(p.reset())
                self.reset_infos = [d for p in self.parts for d in p.reset_infos]
                self._reset_seeds()
                return np.concatenate(out)

            def step_async(self, actions: np.ndarray) -> None:
                for k, p in enumerate(self.parts):
                    p.step_async(actions[self._offsets[k] : self._offsets[k + 1]])

            def step_wait(self) -> Any:
                res = [p.step_wait() for p in self.parts]
                return (
                    np.concatenate([r[0] for r in res]),
                    np.concatenate([r[1] for r in res]),
                    np.concatenate([r[2] for r in res]),
                    [d for r in res for d in r[3]],
                )

            def close(self) -> None:
                for p in self.parts:
                    p.close()

            def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
                return [getattr(self.parts[0], attr_name)] * len(self._idx(indices))

            def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
                raise AttributeError("the native envs are configured once, at construction")

            def env_method(self, method_name: str, *a: Any, indices: Any = None, **k: Any) -> Any:
                raise AttributeError(f"no per-env method {method_name!r}")

            def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list[bool]:
                return [False] * len(self._idx(indices))

            def _idx(self, indices: Any) -> list[int]:
                if indices is None:
                    return list(range(self.num_envs))
                return [indices] if isinstance(indices, int) else list(indices)

        return _MultiTask(parts)


def task_parts(
    task: str, env_kwargs: Optional[Mapping[str, Any]] = None
) -> list[tuple[float, dict[str, Any]]]:
    """The (share, env arguments) parts of ``task`` (:data:`TASKS`) with ``env_kwargs`` (rl-zoo3's
    ``--env-kwargs``) laid over every part: a dict value (``reward``, ``task``) updates the
    part's dict key by key, any other value replaces it.

    >>> task_parts("hover", {"reward": {"yaw": 0.5}})[0][1]["reward"]["yaw"]
    0.5
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r} (expected one of: {', '.join(TASKS)})")
    parts = []
    for share, kw in TASKS[task]:
        merged = copy.deepcopy(kw)
        for key, value in (env_kwargs or {}).items():
            if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
                merged[key] = {**merged[key], **value}
            else:
                merged[key] = copy.deepcopy(value)
        parts.append((share, merged))
    return parts


def make_task_env(
    task: str,
    n_envs: int,
    action_mode: str = "rotor_speeds",
    backend: str = "analytic",
    env_kwargs: Optional[Mapping[str, Any]] = None,
) -> Any:
    """The training vector env of ``task`` (:data:`TASKS`, with ``env_kwargs`` laid over its
    parts: :func:`task_parts`) with ``n_envs`` envs on ``backend``, in an SB3 ``VecMonitor``."""
    from quadsmc.gym.sb3 import QuadSMCSB3VecEnv

    VecMonitor = require("stable_baselines3.common.vec_env", "rl").VecMonitor

    shares = task_parts(task, env_kwargs)
    counts = [max(1, round(share * n_envs)) for share, _ in shares]
    counts[0] += n_envs - sum(counts)
    if counts[0] < 1:
        raise ValueError(f"n_envs={n_envs} is too few for the {len(shares)} parts of {task!r}")
    parts = [
        QuadSMCSB3VecEnv(num_envs=c, action_mode=action_mode, backend=backend, **kw)
        for c, (_, kw) in zip(counts, shares)
    ]
    venv = parts[0] if len(parts) == 1 else MultiTaskVecEnv(parts)
    return VecMonitor(venv)


@dataclass
class TrainResult:
    """What a training run produced (also in ``out/training.json``)."""

    out: Path
    record: dict[str, Any]
    curve: list[dict[str, float]] = field(default_factory=list)
    reused: bool = False  # a seed set's finished run, not trained again (train_seeds)


def _policy(model: Any, norm: Any, action_mode: str, memory: Optional[Any],
            env_kwargs: Optional[Mapping[str, Any]] = None) -> Any:
    """The live model as the benchmark flies it, with a single-env copy of the memory and the
    env arguments that are the policy's (the residual mode's base)."""
    from quadsmc.rl.memory import ErrorIntegral
    from quadsmc.rl.policy import POLICY_ENV_OPTIONS, LearnedPolicy

    single = None if memory is None else ErrorIntegral(1, **memory.config())
    options = {k: v for k, v in (env_kwargs or {}).items() if k in POLICY_ENV_OPTIONS}
    return LearnedPolicy.from_model(model, norm, action_mode=action_mode, memory=single,
                                    env_options=options)


def _hover_eval(policy: Any, seed: int) -> dict[str, Any]:
    from quadsmc.rl.policy import rollout

    r = rollout(policy, {"scenario": "hover"}, seed=seed, metrics="cheap")
    return {"hover_final_error": r["final_position_error"], "hover_crashed": r["crashed"]}


#: Validation tasks (``keep="best"``): hover tasks drawn like training's (``TASKS["hover"]``,
#: nominal plant) from seeds the benchmark does not use, flown on rapier.
VALIDATION_SEEDS = (5000, 5001, 5002, 5003)
KEEP = ("best", "last")
# What a learning-curve point says of the policy (the record's final_eval and kept).
_EVAL_KEYS = ("hover_final_error", "hover_crashed", "validation_error")


def _validation_eval(policy: Any) -> float:
    """Mean final position error over the validation tasks, m; a crash counts 10 m."""
    from quadsmc.rl.policy import rollout

    task = {k: v for k, v in _HOVER.items() if k != "randomize"}
    errors = []
    for s in VALIDATION_SEEDS:  # rollout resets the policy's memory for each flight
        r = rollout(policy, task, seed=s, metrics="cheap")
        errors.append(10.0 if r["crashed"] else float(r["final_position_error"]))
    return float(np.mean(errors))


def train(
    algo: str = "ppo",
    task: str = "all",
    out: str = "runs/ppo",
    *,
    timesteps: Optional[int] = None,
    seed: int = 0,
    n_envs: Optional[int] = None,
    hyperparams: Optional[str] = None,
    action_mode: str = "rotor_speeds",
    backend: str = "analytic",
    max_minutes: Optional[float] = 15.0,
    eval_every: int = 250_000,
    keep: str = "best",
    env_kwargs: Optional[Mapping[str, Any]] = None,
    command: Optional[Sequence[str]] = None,
    verbose: bool = True,
) -> TrainResult:
    """Trains ``algo`` (``ppo`` or ``sac``) on ``task`` (:data:`TASKS`) and writes the model and
    its record into ``out``. ``timesteps`` and ``n_envs`` override the hyperparameter file's;
    ``max_minutes`` stops the run at that wall time (the record says so); ``action_mode`` is
    the env's (``attitude``: the policy commands thrust and attitude to the MSMC inner loop).
    ``backend``: the training plant, ``analytic`` by default (the same force model as rapier,
    integrated by RK4, 20x faster); the learning curve's evaluation and the benchmark fly
    rapier. ``keep``: which model ``model.zip`` holds, ``best`` (the learning-curve point with
    the lowest validation error, :data:`VALIDATION_SEEDS`: early stopping on tasks the
    benchmark does not fly) or ``last``; with ``best`` the last one is ``last_model.zip``.
    ``env_kwargs``: env arguments laid over every task part (rl-zoo3's ``--env-kwargs``, e.g.
    ``{"reward": {"yaw": 0.5}}``: :func:`task_parts`); the validation tasks stay as they are."""
    require_rl()
    stable_baselines3 = require("stable_baselines3", "rl")
    torch = require("torch", "rl")
    PPO, SAC = stable_baselines3.PPO, stable_baselines3.SAC
    BaseCallback = require("stable_baselines3.common.callbacks", "rl").BaseCallback
    VecNormalize = require("stable_baselines3.common.vec_env", "rl").VecNormalize

    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r} (expected one of: {', '.join(ALGOS)})")
    if keep not in KEEP:
        raise ValueError(f"unknown keep {keep!r} (expected one of: {', '.join(KEEP)})")
    hp = load_hyperparams(algo, hyperparams)
    source = hyperparams or f"{algo}.yml"
    # The whole file is checked before any entry of it is called or any env built.
    check_hyperparams(hp, source)
    hp_record = dict(hp)
    if timesteps is None and "n_timesteps" not in hp:
        raise ValueError(f"hyperparameter file {source}: no `n_timesteps` (or pass timesteps)")
    total = int(timesteps if timesteps is not None else hp.pop("n_timesteps"))
    hp.pop("n_timesteps", None)
    n = int(n_envs if n_envs is not None else hp.pop("n_envs", 16))
    hp.pop("n_envs", None)
    policy_name = hp.pop("policy", "MlpPolicy")
    where = f"hyperparameter file {source}"
    normalize = literal(hp.pop("normalize", False), f"{where}: `normalize`")
    if not isinstance(normalize, (bool, dict)):
        raise ValueError(f"{where}: `normalize` must be true, false or a dict of VecNormalize "
                         f"arguments, got {normalize!r}")
    wrappers = [(resolve_class("vec_env_wrapper", path, source), kw)
                for path, kw in class_specs("vec_env_wrapper", hp.pop("vec_env_wrapper", None))]
    callback_specs = [(path, resolve_class("callback", path, source), kw)
                      for path, kw in class_specs("callback", hp.pop("callback", None))]
    if "policy_kwargs" in hp:
        hp["policy_kwargs"] = literal(hp["policy_kwargs"], f"{where}: `policy_kwargs`")
        check_policy_kwargs(hp["policy_kwargs"], source)
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = schedule(key, hp[key])
    callbacks = []
    for path, make, kw in callback_specs:  # only the classes resolve_class let through
        try:
            callbacks.append(make(**kw))
        except TypeError as e:
            raise ValueError(f"{where}: callback {path!r}: {e}") from None
    parts = task_parts(task, env_kwargs)
    for _, kw in parts:  # a bad env argument is named before any work
        check_task(kw.get("task"))
        make_config(**kw, action_mode=action_mode, backend=backend)
    out_dir = Path(out)
    # Refused now, not after the training; the directory itself is made only with the run's
    # files (run_directory below), so a run that fails (a bad hyperparameter the algorithm
    # refuses) leaves none behind.
    files.check_writable_dir(out_dir)

    torch.manual_seed(seed)
    torch.set_num_threads(1)  # the env's rayon pool has the cores; small nets gain nothing
    venv = make_task_env(task, n, action_mode, backend, env_kwargs)
    memory = None
    for wrap, kw in wrappers:
        venv = wrap(venv, **kw)
        memory = getattr(venv, "memory", memory)
    norm = None
    if normalize:
        kw = normalize if isinstance(normalize, dict) else {}
        venv = norm = VecNormalize(venv, **kw)
    venv.seed(seed)
    cls = {"ppo": PPO, "sac": SAC}[algo]
    try:
        model = cls(policy_name, venv, seed=seed, verbose=0, device="cpu", **hp)
    except (TypeError, ValueError, AssertionError) as e:  # what SB3 says of an argument
        venv.close()
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ValueError(f"{where}: {algo.upper()} refuses its arguments: {first}") from None

    t0 = time.perf_counter()
    curve: list[dict[str, float]] = []
    if max_minutes is not None and max_minutes <= 0:
        max_minutes = None  # no cap: a run of --timesteps steps, the same on any machine
    deadline = None if max_minutes is None else t0 + 60.0 * max_minutes

    class _Curve(BaseCallback):  # type: ignore[misc, valid-type]
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = eval_every
            self.stopped_at_deadline = False
            self.best: Optional[dict[str, Any]] = None
            self.updated = True

        def _point(self) -> None:
            rets = [e["r"] for e in self.model.ep_info_buffer] if self.model.ep_info_buffer else []
            policy = _policy(self.model, norm, action_mode, memory, env_kwargs)
            point = {
                "steps": float(self.num_timesteps),
                "seconds": time.perf_counter() - t0,
                "episode_return": float(np.mean(rets)) if rets else math.nan,
                **_hover_eval(policy, seed),
                "validation_error": _validation_eval(policy),
            }
            curve.append(point)
            best = self.best
            if best is None or point["validation_error"] < best["point"]["validation_error"]:
                # a snapshot: the model's parameters and the normaliser's statistics now
                self.best = {
                    "point": point,
                    "params": copy.deepcopy(self.model.get_parameters()),
                    "normalize": _normalize_stats(norm),
                }
            if verbose:
                print(
                    f"  {point['steps']:>10.0f} steps  {point['seconds']:6.0f} s  "
                    f"return {point['episode_return']:8.3f}  "
                    f"hover final error {point['hover_final_error']:.4f} m  "
                    f"validation {point['validation_error']:.4f} m"
                    f"{'  CRASH' if point['hover_crashed'] else ''}",
                    flush=True,
                )

        # Points are taken between updates (at a rollout's start), so each measures the model
        # as it is then, the one a snapshot or the final save holds; `updated` says an update
        # came after the last point.
        def _on_rollout_start(self) -> None:
            if self.num_timesteps >= self.next_eval:
                while self.next_eval <= self.num_timesteps:
                    self.next_eval += eval_every
                self._point()
                self.updated = False

        def _on_rollout_end(self) -> None:
            self.updated = True  # an update follows a completed rollout

        def _on_step(self) -> bool:
            if deadline is not None and time.perf_counter() > deadline:
                self.stopped_at_deadline = True
                return False
            return True

    cb = _Curve()
    # The learning curve's points come first: a point measures the model before any callback
    # of the hyperparameter file changes it for the next rollout.
    model.learn(total_timesteps=total, callback=[cb, *callbacks], progress_bar=False)
    wall = time.perf_counter() - t0
    steps = int(model.num_timesteps)
    if not curve or cb.updated:
        cb._point()
    final = {k: curve[-1][k] for k in _EVAL_KEYS}

    with files.run_directory(out_dir, OUTPUTS) as stage:
        record = _save(stage, model, norm, cb.best, curve, keep, steps, final, {
            "algo": algo,
            "task": task,
            "env_id": ENV_ID,
            "action_mode": action_mode,
            "control_hz": 100.0,
            "backend": backend,
            "eval_backend": "rapier",
            "env_kwargs": dict(env_kwargs or {}),  # laid over the parts below
            "env_parts": [{"share": share, "env_kwargs": kw} for share, kw in parts],
            "n_envs": n,
            "hyperparams": hp_record,
            # The policy's memory (quadsmc.rl.memory): LearnedPolicy.load rebuilds it from this.
            "error_integral": None if memory is None else memory.config(),
            "seed": seed,
            "command": " ".join(shlex.quote(a) for a in (command or sys.argv)),
            "timesteps_requested": total,
            "timesteps": steps,
            "stopped_at_deadline": cb.stopped_at_deadline,
            "max_minutes": max_minutes,
            "wall_seconds": wall,
            "steps_per_second": steps / wall if wall > 0 else math.nan,
            "final_eval": final,
        }, {
            "versions": {
                "python": platform.python_version(),
                "stable_baselines3": stable_baselines3.__version__,
                "torch": torch.__version__,
                "numpy": np.__version__,
            },
            "machine": {"cpus": _cpus(), "platform": platform.platform()},
        })
    return TrainResult(out_dir, record, curve)


OUTPUTS = ("last_model.zip", "normalize_last.json", "learning_curve.csv", "learning_curve.png",
           "model.zip", "normalize.json", "training.json")
"""Every file a run writes into its directory, in the order they are put in place (the record
last): :func:`quadsmc.files.run_directory`. Those a run does not write (``normalize.json``
without normalisation, ``last_model.zip`` when the last model is kept) are removed, so the
loader never pairs a model with an earlier run's statistics."""


def _save(
    out_dir: Path,
    model: Any,
    norm: Any,
    best: Optional[dict[str, Any]],
    curve: list[dict[str, Any]],
    keep: str,
    steps: int,
    final: dict[str, Any],
    record: dict[str, Any],
    tail: dict[str, Any],
) -> dict[str, Any]:
    """Writes the run's files (:data:`OUTPUTS`) into ``out_dir``; returns the record
    (``record``, which model was kept, then ``tail``)."""
    kept: dict[str, Any] = {"which": "last", "steps": steps, **final}
    stats = _normalize_stats(norm)
    if keep == "best" and best is not None and best["point"] is not curve[-1]:
        model.save(out_dir / "last_model.zip")
        if stats is not None:
            files.write_json(out_dir / "normalize_last.json", stats, indent=1)
        model.set_parameters(best["params"])
        stats = best["normalize"]
        p = best["point"]
        kept = {"which": "best", "steps": p["steps"], **{k: p[k] for k in _EVAL_KEYS}}
    model.save(out_dir / "model.zip")
    if stats is not None:
        files.write_json(out_dir / "normalize.json", stats, indent=1)
    record = {
        **record,
        # what model.zip holds: the last model or the best on the validation tasks
        "keep": keep,
        "kept": kept,
        "validation_seeds": list(VALIDATION_SEEDS),
        **tail,
    }
    _write_curve(curve, out_dir)
    files.write_json(out_dir / "training.json", record, indent=2)
    return record


def _normalize_stats(norm: Any) -> Optional[dict[str, Any]]:
    """VecNormalize's observation statistics as plain numbers (``normalize.json``), or
    ``None`` when the observation is not normalised."""
    if norm is None or not norm.norm_obs:
        return None
    rms: Any = norm.obs_rms
    return {
        "mean": rms.mean.tolist(),
        "var": rms.var.tolist(),
        "clip_obs": norm.clip_obs,
        "epsilon": norm.epsilon,
    }


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _write_curve(curve: list[dict[str, Any]], out_dir: Path) -> None:
    keys = ["steps", "seconds", "episode_return", "hover_final_error", "hover_crashed",
            "validation_error"]
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=keys)
    w.writeheader()
    for p in curve:
        w.writerow({k: p[k] for k in keys})
    files.write_text(out_dir / "learning_curve.csv", text.getvalue(), newline="")
    try:
        matplotlib = require("matplotlib", "render")
        matplotlib.use("Agg")
        plt = require("matplotlib.pyplot", "render")
    except ImportError:  # the figure is optional (the render extra)
        return
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
    steps = [p["steps"] / 1e6 for p in curve]
    ax[0].plot(steps, [p["episode_return"] for p in curve])
    ax[0].set(xlabel="agent steps (M)", ylabel="training episode return")
    ax[1].semilogy(steps, [max(p["hover_final_error"], 1e-4) for p in curve], label="paper hover")
    ax[1].semilogy(steps, [max(p["validation_error"], 1e-4) for p in curve],
                   label="validation (mean of 4)")
    ax[1].legend(fontsize=8)
    ax[1].axhline(0.02, color="k", lw=0.8, ls="--")
    ax[1].set(xlabel="agent steps (M)", ylabel="final |e_p| (m)")
    fig.tight_layout()
    files.save_figure(fig, out_dir / "learning_curve.png", dpi=110)
    plt.close(fig)


def record_of(directory: str) -> Mapping[str, Any]:
    """The ``training.json`` of a trained policy's directory."""
    return json.loads((Path(directory) / "training.json").read_text())
