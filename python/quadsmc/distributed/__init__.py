"""Ray: the tuner's batches as Ray tasks, Ray Tune over training, and sweeps (the ``ray`` extra).

* :mod:`quadsmc.distributed.executor`: :class:`~quadsmc.distributed.executor.RayExecutor`,
  :func:`~quadsmc.distributed.executor.train_grid`,
  :func:`~quadsmc.distributed.executor.bench_ray`;
* :mod:`quadsmc.distributed.sweep`: ``quadsmc sweep``, a resumable grid of jobs.

The executor's names are also this package's (``from quadsmc.distributed import RayExecutor``,
as when it was one module); they are imported on first use, and Ray only when one is called.
"""

from __future__ import annotations

from typing import Any

_EXECUTOR_NAMES = ("RayExecutor", "bench_ray", "connect", "print_bench", "train_grid")


def __getattr__(name: str) -> Any:
    if name in _EXECUTOR_NAMES:
        from quadsmc.distributed import executor

        return getattr(executor, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXECUTOR_NAMES])
