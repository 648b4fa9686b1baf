"""Shared fixtures: a headless matplotlib, the available action modes."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
import pytest

import quadsmc


def attitude_available() -> bool:
    try:
        quadsmc.QuadSMCEnv(action_mode="attitude")
    except ValueError:
        return False
    return True


MODES = [
    "rotor_speeds",
    "wrench",
    pytest.param(
        "attitude",
        marks=pytest.mark.skipif(
            not attitude_available(), reason="the MSMC attitude loop is not in this build"
        ),
    ),
]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)
