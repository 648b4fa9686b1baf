"""Ctrl-C: a long call (a vector-env step loop, a tuning run, the reproduction) raises a plain
``KeyboardInterrupt`` within a second of SIGINT, without a panic."""

from __future__ import annotations

import signal
import textwrap
import time

import pytest

LONG_CALLS = {
    "fly_batch": "quadsmc.fly_batch([dict(scenario='hover', duration=2000.0, backend='analytic')"
    " for _ in range(64)], metrics='cheap')",
    "fly": "quadsmc.fly('hover', duration=20000.0, backend='analytic', metrics='none')",
    "tune": "from quadsmc.control.tuning import tune; tune(particles=200, iterations=1000,"
    " progress=False)",
    "vector_step": "v = quadsmc.QuadSMCVectorEnv(num_envs=256, physics_hz=100000.0,"
    " control_hz=10.0, backend='analytic'); v.reset(seed=0);"
    " [v.step(np.zeros((256, 4), np.float32)) for _ in range(100)]",
    # One native measurement of a minute (quadsmc bench --seconds 60).
    "bench": "quadsmc._core.bench_native(quadsmc.make_config(), 'flight', 'env',"
    " physics_steps=1000, min_seconds=60.0)",
}


@pytest.mark.parametrize("name", sorted(LONG_CALLS))
def test_sigint_stops_long_calls_at_once(name: str, python_child) -> None:
    script = textwrap.dedent(
        f"""
        import sys, time
        import numpy as np
        import quadsmc
        print("ready", flush=True)
        try:
            {LONG_CALLS[name]}
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter(), flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    p = python_child(script)
    try:
        assert p.stdout is not None
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # well inside the call
        assert p.poll() is None, "the call ended before the signal"
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=10)
        latency = time.perf_counter() - sent
    finally:
        if p.poll() is None:
            p.kill()
    print(f"{name}: KeyboardInterrupt {latency * 1000:.0f} ms after SIGINT")
    assert p.returncode == 3, (out, err)
    assert "interrupted" in out
    assert "PanicException" not in err and "panicked" not in err, err
    assert latency < 1.0, f"{name}: {latency:.3f} s"


