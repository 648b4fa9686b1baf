"""Steps per second of the env layers: Rust alone, the raw native env, ``gymnasium.make``, and
the vector env, at 1 and 10 physics substeps per env step (``quadsmc bench``).

Every layer flies one workload of the Rust throughput harness (``quadsmc_env::bench``):
``flight`` (default: in the air at 2 m under the hover action, the paper's disturbance on x, y,
z) or ``ground`` (``QuadSMC-v0``'s: from the ground, uniform random actions), episodes reset as
they end. The ``rust`` row is that harness (``_core.bench_native``, the loop ``cargo run
--example bench`` and ``--example vec_scaling`` run); the Python rows time Python calls with the
one Python timing loop the peers comparison uses too (``peer_drivers/timing.py``)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Optional

import gymnasium as gym
import numpy as np

from quadsmc import _core, tables
from quadsmc.gym.env import make_config
from quadsmc.perf.peer_drivers import timing

__all__ = ["BenchRow", "bench_scenario", "format_table", "run_bench"]

WORKLOADS = ("flight", "ground")


def bench_scenario(workload: str = "flight") -> dict:
    """The scenario of a harness workload (``_core.bench_workload``), as a dict."""
    return json.loads(_core.bench_workload(workload)["scenario"])


@dataclass
class BenchRow:
    layer: str
    backend: str
    substeps: int
    num_envs: int
    threads: Optional[int]
    env_steps_per_s: float
    workload: str = "flight"
    physics_steps_per_cpu_s: float = float("nan")

    @property
    def physics_steps_per_s(self) -> float:
        return self.env_steps_per_s * self.substeps


def _kwargs(workload: str, backend: str, substeps: int) -> dict[str, Any]:
    return {"scenario": bench_scenario(workload), "backend": backend, "physics_hz": 1000.0,
            "control_hz": 1000.0 / substeps}


def _config(workload: str, backend: str, substeps: int) -> _core.EnvConfig:
    return make_config(**_kwargs(workload, backend, substeps))


def _actions(workload: str, hover: Any, num_envs: Optional[int]) -> np.ndarray:
    """The workload's actions, cycled: the hover action, or a block of random ones."""
    if _core.bench_workload(workload)["actions"] == "hover":
        a = np.asarray(hover, dtype=np.float32)
        return (a if num_envs is None else np.tile(a, (num_envs, 1)))[None]
    shape = (4,) if num_envs is None else (num_envs, 4)
    return timing.action_block(-1.0, 1.0, shape)


def _single(env: Any, actions: np.ndarray) -> Callable[[], None]:
    """One env step with the next action; a reset when the episode ends."""
    k = [0]
    step, reset, n = env.step, env.reset, len(actions)

    def call() -> None:
        r = step(actions[k[0] % n])
        k[0] += 1
        if r[2] or r[3]:
            reset()

    return call


def _rust(workload: str, backend: str, substeps: int, min_seconds: float) -> tuple[float, float]:
    r = _core.bench_native(_config(workload, backend, substeps), workload, "env",
                           physics_steps=1000, min_seconds=min_seconds)
    return r["env_steps_per_s"], r["physics_steps_per_cpu_s"] / substeps


def _raw(workload: str, backend: str, substeps: int, min_seconds: float) -> tuple[float, float]:
    env = _core.Env(_config(workload, backend, substeps))
    env.reset(0)
    r = timing.rate(_single(env, _actions(workload, env.hover_action, None)), 1, min_seconds)
    return r["rate"], r["rate_per_cpu_s"]


def _made(workload: str, backend: str, substeps: int, min_seconds: float) -> tuple[float, float]:
    env = gym.make("QuadSMC-v0", **_kwargs(workload, backend, substeps))
    env.reset(seed=0)
    hover = env.unwrapped.hover_action  # type: ignore[attr-defined]
    r = timing.rate(_single(env, _actions(workload, hover, None)), 1, min_seconds)
    return r["rate"], r["rate_per_cpu_s"]


def _vector(workload: str, backend: str, substeps: int, num_envs: int, threads: Optional[int],
            min_seconds: float) -> tuple[float, float]:
    venv = _core.VecEnv(_config(workload, backend, substeps), num_envs, threads)
    venv.reset(seed=0)
    actions = _actions(workload, _core.Env(venv.config).hover_action, num_envs)
    k = [0]
    step, n = venv.step, len(actions)

    def call() -> None:
        step(actions[k[0] % n])
        k[0] += 1

    r = timing.rate(call, num_envs, min_seconds)
    return r["rate"], r["rate_per_cpu_s"]


def run_bench(
    backends: Iterable[str] = ("rapier", "analytic"),
    substeps: Iterable[int] = (1, 10),
    num_envs: Iterable[int] = (1, 64, 1024),
    threads: Iterable[Optional[int]] = (None,),
    min_seconds: float = 1.0,
    progress: bool = True,
    workload: str = "flight",
) -> list[BenchRow]:
    """Measures every layer on `workload` (``flight`` or ``ground``); `threads=None` is rayon's
    default (one thread per core)."""
    if workload not in WORKLOADS:
        raise ValueError(f"workload must be one of {WORKLOADS}, got {workload!r}")
    plan: list[tuple[str, str, int, int, Optional[int]]] = []
    for backend in backends:
        for k in substeps:
            plan += [("rust", backend, k, 1, None), ("raw", backend, k, 1, None)]
            plan.append(("gymnasium.make", backend, k, 1, None))
            for n in num_envs:
                for t in threads:
                    plan.append(("vector", backend, k, n, t))
    rows = []
    it: Iterable = plan
    if progress:
        from tqdm import tqdm

        it = tqdm(plan, desc="bench", unit="case", leave=False)
    for layer, backend, k, n, t in it:
        if layer == "rust":
            rate, cpu = _rust(workload, backend, k, min_seconds)
        elif layer == "raw":
            rate, cpu = _raw(workload, backend, k, min_seconds)
        elif layer == "gymnasium.make":
            rate, cpu = _made(workload, backend, k, min_seconds)
        else:
            rate, cpu = _vector(workload, backend, k, n, t, min_seconds)
        rows.append(BenchRow(layer, backend, k, n, t, rate, workload, cpu * k))
    return rows


def format_table(rows: Iterable[BenchRow]) -> str:
    """A Markdown table of the rows, after a line naming their workload(s)."""
    rows = list(rows)
    workloads = sorted({r.workload for r in rows})
    lines = [
        f"workload: {', '.join(workloads)}",
        "",
        "| layer | backend | substeps | N | threads | env steps/s | physics steps/s "
        "| physics steps/CPU s |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        threads = "all" if r.threads is None else str(r.threads)
        if r.layer != "vector":
            threads = "1"
        lines.append(
            f"| {r.layer} | {r.backend} | {r.substeps} | {r.num_envs} | {threads} | "
            f"{tables.count(r.env_steps_per_s)} | {tables.count(r.physics_steps_per_s)} | "
            f"{tables.count(r.physics_steps_per_cpu_s)} |"
        )
    return "\n".join(lines)
