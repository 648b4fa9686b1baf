"""Shared fixtures: a headless matplotlib, the action modes, hyperparameter files."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
import pytest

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
