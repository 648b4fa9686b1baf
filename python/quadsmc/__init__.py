"""quadsmc: a quadcopter sliding-mode-control simulator and benchmark.

A Rust core (rapier3d f64 plant, the paper's scenarios) with a Gymnasium front end::

    import gymnasium as gym
    import quadsmc  # registers QuadSMC-v0

    env = gym.make("QuadSMC-v0", scenario="hover")
    venv = gym.make_vec("QuadSMC-v0", num_envs=64)  # the native vector env
    flight = quadsmc.fly("circle", "msmc")  # the closed loop in Rust, 1 kHz

See :class:`quadsmc.QuadSMCEnv` for the environment's documentation.
"""

from __future__ import annotations

import gymnasium as gym

from quadsmc import _core, controllers, tuning
from quadsmc._core import (
    ACT_DIM,
    ACTION_MODES,
    BACKENDS,
    CHANNELS,
    CONTROLLERS,
    ENV_CHANNELS,
    OBS_DIM,
    PARAM_NAMES,
    SCENARIOS,
    EnvConfig,
    default_params,
    scenario_json,
)
from quadsmc.envs import QuadSMCEnv, make_config
from quadsmc.flight import Flight, fly, fly_batch
from quadsmc.vector import QuadSMCVectorEnv

__version__: str = _core.__version__

ENV_ID = "QuadSMC-v0"

__all__ = [
    "ACTION_MODES",
    "ACT_DIM",
    "BACKENDS",
    "CHANNELS",
    "CONTROLLERS",
    "ENV_CHANNELS",
    "ENV_ID",
    "OBS_DIM",
    "PARAM_NAMES",
    "SCENARIOS",
    "EnvConfig",
    "Flight",
    "QuadSMCEnv",
    "QuadSMCVectorEnv",
    "__version__",
    "controllers",
    "default_params",
    "fly",
    "fly_batch",
    "make_config",
    "scenario_json",
    "tuning",
]


def _register() -> None:
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="quadsmc.envs:QuadSMCEnv",
        vector_entry_point="quadsmc.vector:QuadSMCVectorEnv",
        # The env truncates by itself after `episode_seconds`: no TimeLimit wrapper.
        max_episode_steps=None,
        nondeterministic=False,
    )


_register()
