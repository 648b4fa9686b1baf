"""What every contender's driver shares: the timing loops and the JSON-lines protocol.

A driver runs in its contender's own interpreter (a peer's virtual environment, which has no
quadsmc), so this module needs nothing but the standard library and numpy. The protocol: the
driver prints one JSON line ``{"ready": true, "contender": ..., "config": {...}}`` and then
answers each request line ``{"measure": NAME, "seconds": S, ...}`` on stdin with one JSON line
``{"ok": true, ...}`` or ``{"ok": false, "error": "..."}``; an empty line or EOF ends it."""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
from typing import Any, Callable, Mapping

import numpy as np

# Random actions are drawn ahead of time in blocks of this many, from one seeded generator, for
# every contender alike: the measurement is of the simulator, not of the action sampler
# (Gymnasium's Box.sample() costs about as much as one quadsmc step).
ACTION_BLOCK = 4096


def action_block(low: Any, high: Any, shape: tuple, seed: int = 0) -> np.ndarray:
    """`ACTION_BLOCK` uniform random actions in [low, high] (float32), shape (block, *shape)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(low, high, size=(ACTION_BLOCK, *shape)).astype(np.float32)


def rate(call: Callable[[], Any], per_call: float, seconds: float, min_calls: int = 2) -> dict:
    """Calls `call` (after one warm-up call) until `seconds` have passed and at least `min_calls`
    calls were made; returns the rate `per_call × calls / elapsed` and what it is made of, with
    the process CPU time (``cpu_s``, every thread) and the rate per CPU second.

    The one Python timing loop: every contender of ``quadsmc bench --peers`` and every Python
    layer of ``quadsmc bench`` (native rates come from the Rust harness, ``_core.bench_native``).
    Calls run in batches between clock reads, doubled while a batch stays under 1/16 of
    `seconds` (the clock stays out of microsecond calls, a slow call overshoots little)."""
    call()
    calls, batch = 0, 1
    cpu0, start = time.process_time(), time.perf_counter()
    while True:
        for _ in range(batch):
            call()
        calls += batch
        elapsed = time.perf_counter() - start
        if elapsed >= seconds and calls >= min_calls:
            cpu = time.process_time() - cpu0  # 0 when the calls took under a clock tick
            return {"rate": per_call * calls / elapsed, "calls": calls, "elapsed_s": elapsed,
                    "cpu_s": cpu,
                    "rate_per_cpu_s": per_call * calls / cpu if cpu > 0 else float("nan")}
        if 2 * batch * elapsed / calls <= seconds / 16:
            batch *= 2


def mean_time(call: Callable[[], Any], seconds: float, min_calls: int = 3) -> dict:
    """Wall time of one `call` (s), averaged over as many calls as fit in `seconds` (at least
    `min_calls`, after one warm-up call)."""
    r = rate(call, 1.0, seconds, min_calls)
    return {"seconds_per_call": 1.0 / r["rate"], "calls": r["calls"], "elapsed_s": r["elapsed_s"]}


def package_version(name: str) -> str:
    """The installed version of distribution `name`."""
    from importlib.metadata import version

    return version(name)


def serve(contender: str, config: Mapping[str, Any],
          measures: Mapping[str, Callable[..., dict]]) -> None:
    """Announces the driver and answers measurement requests until EOF (see the module doc)."""
    # Native libraries (pybullet) print to file descriptor 1: keep a private copy of it for the
    # protocol and point fd 1 (and sys.stdout) at stderr.
    out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    print(json.dumps({"ready": True, "contender": contender, "config": dict(config)}), file=out,
          flush=True)
    for line in sys.stdin:
        line = line.strip()
        if not line:
            break
        try:
            req = json.loads(line)
            name = req.pop("measure")
            if name not in measures:
                raise ValueError(f"unknown measure {name!r}; known: {sorted(measures)}")
            reply = {"ok": True, **measures[name](**req)}
        except Exception as e:
            reply = {"ok": False, "error": f"{type(e).__name__}: {e}",
                     "traceback": traceback.format_exc(limit=5)}
        print(json.dumps(reply), file=out, flush=True)
