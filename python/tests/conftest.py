"""Shared fixtures: a headless matplotlib, the action modes."""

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
