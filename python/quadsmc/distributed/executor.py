"""Ray: the tuner's swarm on a cluster, and reinforcement-learning training over a grid.

Ray is optional (``pip install "quadsmc[ray]"``); this module and
:mod:`quadsmc.distributed.sweep` are the only ones that import it, and only when called.
docs/RAY.md has the set-up and the measurements.

* :class:`RayExecutor`: hands each batch of the tuner (a PSO iteration's swarm, a CMA-ES
  generation) to Ray tasks, split into chunks. The Rust core drives the search and calls the
  executor once per batch with the positions; each task calls ``_core.evaluate_batch`` on its
  chunk (the GIL released, the task's CPUs as threads) and returns the evaluations, which come
  back in order. Each evaluation is a deterministic flight, so a run gives the local
  executor's gains and history bit for bit. ``quadsmc.control.tuning.tune(executor="ray")`` and
  ``quadsmc tune --executor ray`` build one.
* :func:`connect`: joins a running cluster (``address``) or starts a local one.
* :func:`bench_ray`: flights per second, local and on Ray by chunk size, the overhead per
  task, and an estimate for a cluster (``quadsmc bench --ray``).
* :func:`train_grid`: Ray Tune over :func:`quadsmc.rl.train.train` (SB3 on the native vector env
  inside each trial), one trial per point of a grid of settings.
"""

from __future__ import annotations

import inspect
import math
import os
import time
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from quadsmc import _core
from quadsmc._optional import require

__all__ = ["RayExecutor", "bench_ray", "connect", "print_bench", "train_grid"]


def _ray() -> Any:
    return require("ray", "ray", "the Ray executor, sweeps and train_grid")


def connect(address: Optional[str] = None, num_cpus: Optional[int] = None) -> Any:
    """Connects this process to Ray: to the cluster at ``address`` (``"auto"``: the one this
    machine belongs to; ``"ray://host:10001"``: a remote one through Ray Client), or, with no
    address, to a local cluster of ``num_cpus`` CPUs (default: every core) started here. A
    connection already made is kept. Returns the ``ray`` module."""
    ray = _ray()
    if not ray.is_initialized():
        if address:
            ray.init(address=address)
        else:
            ray.init(num_cpus=num_cpus, include_dashboard=False)
    return ray


def _evaluate_chunk(problem: str, positions: np.ndarray, threads: int) -> str:
    """The body of one Ray task: the evaluations of ``positions`` for ``problem`` (JSON)."""
    return _core.evaluate_batch(problem, positions, threads=threads)


class RayExecutor:
    """Evaluates the tuner's batches as Ray tasks.

    Args:
        address: the cluster (see :func:`connect`); ``None`` starts a local one unless Ray is
            already initialised.
        chunk_size: positions per task; ``None`` splits each batch into two chunks per task
            slot of the cluster (``CPUs / cpus_per_task``), which keeps every slot busy while
            the flights of a batch vary in length.
        cpus_per_task: CPUs Ray reserves for each task; the task flies its chunk on that many
            threads.
        max_retries: how often Ray runs a task again whose worker died (a node lost, a worker
            killed). An exception raised by the flights themselves is not retried: it is
            deterministic, and comes back as the exception it was (``ValueError`` for a bad
            problem), raised by ``tune``.

    ``tasks`` and ``task_seconds`` count what was submitted (the benchmark's overhead figure
    comes from them). Ctrl-C while a batch runs lets the batch's chunks land (at most 5 s) and
    raises ``KeyboardInterrupt``.
    """

    def __init__(
        self,
        address: Optional[str] = None,
        *,
        chunk_size: Optional[int] = None,
        cpus_per_task: int = 1,
        max_retries: int = 3,
    ) -> None:
        if chunk_size is not None and (not isinstance(chunk_size, int) or chunk_size < 1):
            raise ValueError(f"invalid value for `chunk_size`: must be an integer >= 1, got "
                             f"{chunk_size!r}")
        if not isinstance(cpus_per_task, int) or cpus_per_task < 1:
            raise ValueError(f"invalid value for `cpus_per_task`: must be an integer >= 1, "
                             f"got {cpus_per_task!r}")
        if not isinstance(max_retries, int) or max_retries < 0:
            raise ValueError(f"invalid value for `max_retries`: must be an integer >= 0, got "
                             f"{max_retries!r}")
        self._ray = connect(address)
        self.chunk_size = chunk_size
        self.cpus_per_task = cpus_per_task
        cpus = int(self._ray.cluster_resources().get("CPU", 1))
        self.slots = max(1, cpus // cpus_per_task)
        self.workers = cpus
        self._task = self._ray.remote(
            num_cpus=cpus_per_task, max_retries=max_retries, retry_exceptions=False
        )(_evaluate_chunk)
        self._problem: Optional[str] = None
        self._problem_ref: Any = None
        self.tasks = 0
        self.batches = 0
        self.task_seconds = 0.0

    def chunks(self, n: int) -> list[tuple[int, int]]:
        """The ``[start, end)`` ranges a batch of ``n`` positions is split into."""
        size = self.chunk_size or max(1, math.ceil(n / (2 * self.slots)))
        return [(i, min(n, i + size)) for i in range(0, n, size)]

    def __call__(self, problem: str, positions: np.ndarray) -> list[str]:
        """The evaluations of ``positions`` (float64 ``(n, dims)``) for ``problem`` (JSON), one
        JSON list per chunk, in order: what the Rust tuner asks of an executor."""
        ray = self._ray
        if problem != self._problem:
            # Once per problem (a method's stage may change it), not once per task.
            self._problem, self._problem_ref = problem, ray.put(problem)
        start = time.perf_counter()
        refs = [self._task.remote(self._problem_ref, positions[a:b], self.cpus_per_task)
                for a, b in self.chunks(len(positions))]
        self.tasks += len(refs)
        self.batches += 1
        try:
            out: list[str] = ray.get(refs)
        except KeyboardInterrupt:
            # No ray.cancel: cancelling (forced or not) a chunk whose reply is in flight trips
            # an internal check of Ray's task manager that aborts the driver at exit (about 1
            # run in 20 here). The chunks are short: let them land, then stop.
            try:
                ray.wait(refs, num_returns=len(refs), timeout=5.0)
            except Exception:  # best effort: the interrupt is what matters
                pass
            raise
        finally:
            self.task_seconds += time.perf_counter() - start
        return out


def train_grid(
    param_space: Mapping[str, Any],
    out: str | Path,
    *,
    address: Optional[str] = None,
    cpus_per_trial: int = 1,
    max_failures: int = 1,
    verbose: int = 0,
) -> list[dict[str, Any]]:
    """Trains one policy per point of ``param_space`` with Ray Tune, each trial running
    :func:`quadsmc.rl.train.train` (SB3 over the native vector env, on ``cpus_per_trial`` CPUs)
    into ``out/<trial>``. ``param_space`` holds :func:`~quadsmc.rl.train.train`'s arguments
    (``algo``, ``task``, ``timesteps``, ``seed``, ``n_envs``, ``backend``, ``action_mode``,
    ``hyperparams``, ``max_minutes``, ``eval_every``); a list value is a grid axis
    (``{"seed": [0, 1, 2], "algo": ["ppo", "sac"]}`` is six trials), a scalar is the same for
    every trial. A trial whose worker dies is restarted up to ``max_failures`` times.

    Returns one dict per trial: its settings (``config``), its output directory (``out``) and
    the training record's final evaluation (``final_eval``), ``timesteps`` and ``wall_seconds``.
    """
    connect(address)
    tune = require("ray.tune", "ray", "train_grid")
    train_mod = require("quadsmc.rl.train", "rl", "train_grid")
    allowed = set(inspect.signature(train_mod.train).parameters) - {"out", "command", "verbose"}
    unknown = sorted(set(param_space) - allowed)
    if unknown:
        raise ValueError(f"invalid value for `param_space`: unknown settings {unknown} "
                         f"(expected some of: {', '.join(sorted(allowed))})")
    space = {k: tune.grid_search(list(v)) if isinstance(v, (list, tuple)) else v
             for k, v in param_space.items()}
    base = Path(out).resolve()
    base.mkdir(parents=True, exist_ok=True)

    def trainable(config: dict[str, Any]) -> dict[str, Any]:
        from quadsmc.rl.train import train

        name = "-".join(f"{k}={config[k]}" for k in sorted(config)) or "trial"
        r = train(out=str(base / name), verbose=False, **config)
        return {"out": str(r.out), "final_eval": r.record.get("final_eval"),
                "wall_seconds": r.record.get("wall_seconds"),
                "timesteps": r.record.get("timesteps")}

    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": cpus_per_trial}),
        param_space=space,
        run_config=tune.RunConfig(
            name="quadsmc-train-grid",
            storage_path=str(base / "ray_results"),
            failure_config=tune.FailureConfig(max_failures=max_failures),
            verbose=verbose,
        ),
    )
    grid = tuner.fit()
    rows = []
    for res in grid:
        if res.error is not None:
            raise RuntimeError(f"training trial {res.config} failed: {res.error}")
        m = res.metrics
        rows.append({"config": res.config, "out": m["out"], "final_eval": m["final_eval"],
                     "wall_seconds": m["wall_seconds"], "timesteps": m["timesteps"]})
    return rows


class _Recorder:
    """An executor that flies locally and keeps the first problem and batch it saw."""

    def __init__(self) -> None:
        self.problem: Optional[str] = None
        self.positions: Optional[np.ndarray] = None

    def __call__(self, problem: str, positions: np.ndarray) -> list[str]:
        if self.problem is None:
            self.problem, self.positions = problem, np.array(positions)
        return [_core.evaluate_batch(problem, positions)]


def bench_ray(
    *,
    address: Optional[str] = None,
    batch: int = 200,
    chunk_sizes: Sequence[int] = (10, 25, 50, 100),
    overhead_tasks: int = 200,
    nodes: Sequence[int] = (1, 2, 4, 8, 16, 32),
    cores_per_node: int = 32,
) -> dict[str, Any]:
    """Measures the tuner's throughput (flights per second) with the local executor and with
    Ray tasks of each chunk size, Ray's overhead per task, and estimates a paper-size run
    (4 controllers × 200 particles × 50 iterations) on ``nodes`` nodes of
    ``cores_per_node`` cores from those numbers.

    The batch is ``batch`` copies of MSMC's Table 2 gains on the hover scenario (analytic
    plant, 20 s at 1 kHz): every flight runs its full length, the most a PSO flight costs, so
    the estimate is an upper bound (a real swarm's diverging candidates stop early)."""
    from quadsmc.control.tuning import tune

    rec = _Recorder()
    tune("msmc", "hover", particles=1, iterations=1, warm_start=True, progress=False,
         executor=rec)
    assert rec.problem is not None and rec.positions is not None
    problem = rec.problem
    xs = np.tile(rec.positions[:1], (batch, 1))
    out: dict[str, Any] = {"batch": batch, "flight": "msmc hover, analytic, 20 s at 1 kHz"}

    def timed(fn: Any) -> float:
        t = time.perf_counter()
        fn()
        return time.perf_counter() - t

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)
    one = timed(lambda: _core.evaluate_batch(problem, xs[: max(1, batch // 4)], threads=1))
    per_core = max(1, batch // 4) / one
    local = batch / timed(lambda: _core.evaluate_batch(problem, xs))
    out["local"] = {"cores": cores, "flights_per_s": local, "flights_per_s_per_core": per_core}

    ray = connect(address)
    rows = []
    for c in chunk_sizes:
        ex = RayExecutor(chunk_size=c)
        ex(problem, xs[: min(batch, c * ex.slots)])  # start the workers, put the problem
        s = timed(lambda ex=ex: ex(problem, xs))
        tasks = len(ex.chunks(batch))
        rows.append({"chunk_size": c, "tasks": tasks, "flights_per_s": batch / s,
                     "vs_local": (batch / s) / local,
                     # Wall time beyond the flights' own (at the single-thread rate, every slot
                     # busy), per task: what Ray and an uneven last round add. Negative when
                     # the machine is busy and the workers got more of it than the local run.
                     "excess_s_per_task": (s - batch / (per_core * ex.slots)) * ex.slots / tasks})
    out["ray"] = rows
    out["ray_cpus"] = int(ray.cluster_resources().get("CPU", 1))

    ex = RayExecutor()
    ref = ray.put(problem)
    empty = xs[:0]
    ray.get([ex._task.remote(ref, empty, 1) for _ in range(8)])  # warm
    lat = [timed(lambda: ray.get(ex._task.remote(ref, empty, 1))) for _ in range(20)]
    thr = timed(lambda: ray.get([ex._task.remote(ref, empty, 1)
                                 for _ in range(overhead_tasks)]))
    out["empty_task"] = {"round_trip_s": float(np.median(lat)),
                         "throughput_s_per_task": thr / overhead_tasks}

    # The estimate: 4 runs of 50 iterations; each iteration's 200 flights in chunks over the
    # cluster's cores, every task paying the measured overhead.
    o = out["empty_task"]["round_trip_s"]
    est = []
    for n in nodes:
        slots = n * cores_per_node
        flights = 4 * batch  # the four controllers' swarms, run side by side
        chunk = max(1, math.ceil(flights / slots))
        rounds = math.ceil(math.ceil(flights / chunk) / slots)
        iteration = rounds * (chunk / per_core + o)
        est.append({"nodes": n, "cores": slots, "chunk_size": chunk,
                    "iteration_s": iteration, "run_s": 50 * iteration})
    out["estimate"] = {"cores_per_node": cores_per_node, "flights": 4 * batch * 50,
                       "rows": est}
    return out


def print_bench(r: Mapping[str, Any]) -> None:
    """Prints :func:`bench_ray`'s measurements as a table."""
    loc = r["local"]
    print(f"batch of {r['batch']} flights ({r['flight']})")
    print(f"local (rayon, {loc['cores']} cores): {loc['flights_per_s']:.1f} flights/s "
          f"({loc['flights_per_s_per_core']:.1f} per core)")
    print(f"ray ({r['ray_cpus']} CPUs):")
    print("  chunk  tasks  flights/s  vs local  excess/task")
    for row in r["ray"]:
        print(f"  {row['chunk_size']:5d}  {row['tasks']:5d}  {row['flights_per_s']:9.1f}  "
              f"{row['vs_local']:8.2f}  {1e3 * row['excess_s_per_task']:9.1f} ms")
    e = r["empty_task"]
    print(f"empty task: round trip {1e3 * e['round_trip_s']:.2f} ms, "
          f"{1e3 * e['throughput_s_per_task']:.2f} ms per task when {r['ray_cpus']} run at once")
    est = r["estimate"]
    print(f"estimate, paper-size run for 4 controllers ({est['flights']} flights), "
          f"{est['cores_per_node']} cores per node, full-length flights:")
    print("  nodes  cores  chunk  s/iteration  run")
    for row in est["rows"]:
        print(f"  {row['nodes']:5d}  {row['cores']:5d}  {row['chunk_size']:5d}  "
              f"{row['iteration_s']:11.2f}  {row['run_s']:6.0f} s")
