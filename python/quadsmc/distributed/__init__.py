"""Ray: the tuner's batches as Ray tasks, Ray Tune over training, and sweeps (the ``ray`` extra).

* :mod:`quadsmc.distributed.executor`: :class:`~quadsmc.distributed.executor.RayExecutor`
  (the tuner's batches as Ray tasks), :func:`~quadsmc.distributed.executor.connect`,
  :func:`~quadsmc.distributed.executor.train_grid` (Ray Tune over training);
* :mod:`quadsmc.distributed.bench`: :func:`~quadsmc.distributed.bench.bench_ray`
  (``quadsmc bench --ray``);
* :mod:`quadsmc.distributed.sweep`: ``quadsmc sweep``, a resumable grid of jobs.

The names of the module ``quadsmc.distributed`` of the flat layout are also this package's
(``from quadsmc.distributed import RayExecutor``); they are imported on first use, and Ray only
when one is called.
"""

from __future__ import annotations

import importlib
from typing import Any

_NAMES = {"RayExecutor": "executor", "connect": "executor", "train_grid": "executor",
          "bench_ray": "bench", "print_bench": "bench"}
"""The old module's names and the module of this package that holds each."""


def __getattr__(name: str) -> Any:
    if name in _NAMES:
        module = importlib.import_module(f"quadsmc.distributed.{_NAMES[name]}")
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_NAMES])
