"""Steps per second of the env layers: Rust alone, the raw native env, ``gymnasium.make``, and
the vector env, at 1 and 10 physics substeps per env step (``quadsmc bench``)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Optional

import gymnasium as gym
import numpy as np

from quadsmc import _core
from quadsmc.gym.env import make_config

__all__ = ["BenchRow", "format_table", "run_bench"]

# Long episodes: the measurement is of stepping, not of resets.
_EPISODE_SECONDS = 1e5


def bench_scenario() -> dict:
    """The paper's hover, started at its set-point (1, 2, 2) m, ψ = 5 rad: with the hover action
    the vehicle holds it in free flight (a vehicle resting on the ground would measure rapier's
    contact solver instead of flight)."""
    s = json.loads(_core.scenario_json("hover"))
    s["name"] = "hover_in_flight"
    s["initial_position"] = [1.0, 2.0, 2.0]
    s["initial_yaw"] = 5.0
    return s


@dataclass
class BenchRow:
    layer: str
    backend: str
    substeps: int
    num_envs: int
    threads: Optional[int]
    env_steps_per_s: float

    @property
    def physics_steps_per_s(self) -> float:
        return self.env_steps_per_s * self.substeps


def _timed(step: Callable[[], Any], per_call: int, min_seconds: float) -> float:
    """Calls `step` until `min_seconds` have passed; returns env steps per second."""
    step()  # warm up
    calls, start = 0, time.perf_counter()
    batch = 1
    while True:
        for _ in range(batch):
            step()
        calls += batch
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return calls * per_call / elapsed
        batch = min(batch * 2, 4096)


def _config(backend: str, substeps: int) -> _core.EnvConfig:
    control_hz = 1000.0 / substeps
    return make_config(
        bench_scenario(),
        backend=backend,
        physics_hz=1000.0,
        control_hz=control_hz,
        episode_seconds=_EPISODE_SECONDS,
    )


def _rust(backend: str, substeps: int, min_seconds: float) -> float:
    config = _config(backend, substeps)
    steps = 1000
    while True:
        seconds = _core.bench_native(config, steps)
        if seconds >= min_seconds:
            return steps / seconds
        steps = int(steps * max(2.0, 1.2 * min_seconds / max(seconds, 1e-6)))


def _raw(backend: str, substeps: int, min_seconds: float) -> float:
    env = _core.Env(_config(backend, substeps))
    env.reset(0)
    a = env.hover_action
    step = env.step
    return _timed(lambda: step(a), 1, min_seconds)


def _made(backend: str, substeps: int, min_seconds: float) -> float:
    env = gym.make(
        "QuadSMC-v0",
        scenario=bench_scenario(),
        backend=backend,
        physics_hz=1000.0,
        control_hz=1000.0 / substeps,
        episode_seconds=_EPISODE_SECONDS,
    )
    env.reset(seed=0)
    a = env.unwrapped.hover_action  # type: ignore[attr-defined]
    step = env.step
    return _timed(lambda: step(a), 1, min_seconds)


def _vector(
    backend: str, substeps: int, num_envs: int, threads: Optional[int], min_seconds: float
) -> float:
    venv = _core.VecEnv(_config(backend, substeps), num_envs, threads)
    venv.reset(seed=0)
    a = np.tile(_core.Env(venv.config).hover_action, (num_envs, 1))
    step = venv.step
    return _timed(lambda: step(a), num_envs, min_seconds)


def run_bench(
    backends: Iterable[str] = ("rapier", "analytic"),
    substeps: Iterable[int] = (1, 10),
    num_envs: Iterable[int] = (1, 64, 1024),
    threads: Iterable[Optional[int]] = (None,),
    min_seconds: float = 1.0,
    progress: bool = True,
) -> list[BenchRow]:
    """Measures every layer; `threads=None` is rayon's default (one thread per core)."""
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
            rate = _rust(backend, k, min_seconds)
        elif layer == "raw":
            rate = _raw(backend, k, min_seconds)
        elif layer == "gymnasium.make":
            rate = _made(backend, k, min_seconds)
        else:
            rate = _vector(backend, k, n, t, min_seconds)
        rows.append(BenchRow(layer, backend, k, n, t, rate))
    return rows


def format_table(rows: Iterable[BenchRow]) -> str:
    """A Markdown table of the rows."""
    lines = [
        "| layer | backend | substeps | N | threads | env steps/s | physics steps/s |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        threads = "all" if r.threads is None else str(r.threads)
        if r.layer != "vector":
            threads = "1"
        lines.append(
            f"| {r.layer} | {r.backend} | {r.substeps} | {r.num_envs} | {threads} | "
            f"{r.env_steps_per_s:,.0f} | {r.physics_steps_per_s:,.0f} |"
        )
    return "\n".join(lines)
