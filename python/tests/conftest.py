"""Shared fixtures and helpers: a headless matplotlib, the action modes, bounded property tests
and the refusal check (``FEW``, ``refused``), hyperparameter files, a Python
child process to interrupt."""

from __future__ import annotations

import os
import time
from typing import Any, Callable

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# Few hypothesis examples, each call bounded: a property file adds well under a minute.
FEW = settings(
    max_examples=15,
    deadline=5000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def refused(call: Callable[[], Any], field: str, kinds: tuple = (ValueError, TypeError)) -> None:
    """``call`` raises one of ``kinds`` whose message names ``field``, within 2 s."""
    t = time.perf_counter()
    with pytest.raises(kinds) as e:
        call()
    assert field in str(e.value), f"{field!r} not in {e.value!r}"
    assert time.perf_counter() - t < 2.0


# Every action mode, attitude included: an attitude env that cannot be built is a failure.
MODES = ["rotor_speeds", "wrench", "thrust_moments", "attitude"]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)


@pytest.fixture
def hyperparams(tmp_path):
    """Writes ``tmp_path/ppo.yml``, an rl-zoo3 file whose ``QuadSMC-v0`` entry has the given
    lines, and returns its path."""

    def write(*lines: str) -> str:
        path = tmp_path / "ppo.yml"
        path.write_text("QuadSMC-v0:\n" + "".join(f"  {line}\n" for line in lines))
        return str(path)

    return write


@pytest.fixture
def python_child():
    """Starts ``python -c script`` with piped text output and SIGINT at its default, as a
    terminal starts it: a background job of a shell without job control inherits SIGINT
    ignored, and Python then installs no KeyboardInterrupt handler."""
    import signal
    import subprocess
    import sys

    def start(script: str) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )

    return start
