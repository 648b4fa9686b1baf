"""The vector env steps with the GIL released: Python threads run meanwhile."""

from __future__ import annotations

import threading
import time

import numpy as np

import quadsmc
from quadsmc import _core


def test_vector_step_releases_the_gil():
    n = 1024
    config = quadsmc.make_config(backend="rapier", control_hz=100, episode_seconds=1e4)
    venv = _core.VecEnv(config, n, 1)
    venv.reset(seed=0)
    actions = np.zeros((n, 4), np.float32)
    stop = threading.Event()
    stamps: list[float] = []

    def spin() -> None:
        k = 0
        while not stop.is_set():
            k += 1
            if k % 200 == 0:
                stamps.append(time.perf_counter())

    t = threading.Thread(target=spin)
    t.start()
    try:
        time.sleep(0.02)
        start = time.perf_counter()
        venv.step(actions)  # 10240 physics steps: tens of ms of Rust
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    span = end - start
    assert span > 0.02, span
    # Holding the GIL, the other thread could run at most one switch interval (5 ms) at either
    # end of the call; released, it runs throughout.
    middle = [s for s in stamps if start + 0.3 * span < s < end - 0.3 * span]
    assert len(middle) > 10, (len(middle), span)
