"""``quadsmc bench --ray``: the tuner's flights per second, locally and as Ray tasks by chunk
size, Ray's overhead per task, and an estimate for a cluster (docs/RAY.md)."""

from __future__ import annotations

import math
import os
import time
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from quadsmc import _core
from quadsmc.control.tuning import tune
from quadsmc.distributed.executor import RayExecutor, connect

__all__ = ["bench_ray", "print_bench"]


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
    ray.get([ex.task.remote(ref, empty, 1) for _ in range(8)])  # warm
    lat = [timed(lambda: ray.get(ex.task.remote(ref, empty, 1))) for _ in range(20)]
    thr = timed(lambda: ray.get([ex.task.remote(ref, empty, 1)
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
