"""`import quadsmc` registers QuadSMC-v0 with a vector entry point."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np

import quadsmc
from quadsmc import QuadSMCEnv, QuadSMCVectorEnv


def test_make_by_id():
    env = gym.make("QuadSMC-v0")
    assert isinstance(env.unwrapped, QuadSMCEnv)
    assert env.observation_space.shape == (24,)
    assert env.observation_space.dtype == np.float32
    assert env.action_space.shape == (4,)
    assert env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    env.close()


def test_make_with_module_prefix():
    env = gym.make("quadsmc:QuadSMC-v0", scenario="circle", action_mode="wrench")
    assert env.unwrapped.config.scenario == "circle"
    assert env.unwrapped.config.action_mode == "wrench"


def test_make_vec_is_native():
    venv = gym.make_vec("QuadSMC-v0", num_envs=3, scenario="hover")
    assert isinstance(venv, QuadSMCVectorEnv)
    assert venv.num_envs == 3
    assert venv.observation_space.shape == (3, 24)
    assert venv.action_space.shape == (3, 4)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = venv.reset(seed=1)
    assert obs.shape == (3, 24) and obs.dtype == np.float32
    venv.close()


def test_make_vec_sync_still_possible():
    venv = gym.make_vec("QuadSMC-v0", num_envs=2, vectorization_mode="sync")
    assert isinstance(venv, gym.vector.SyncVectorEnv)


def test_kwargs_reach_the_core():
    env = gym.make(
        "QuadSMC-v0",
        scenario="noise",
        control_hz=50,
        physics_hz=500,
        episode_seconds=3.0,
        backend="analytic",
        params={"m": 0.7},
        noise=False,
        randomize=0.1,
    )
    c = env.unwrapped.config
    assert c.control_hz == 50 and c.physics_hz == 500 and c.substeps == 10
    assert c.max_steps == 150 and c.backend == "analytic"
    assert c.params["m"] == 0.7
    assert json.loads(c.to_json())["scenario"]["noise"] is None
    assert json.loads(quadsmc.scenario_json("noise"))["noise"]["seed"] == 23341


def test_module_constants():
    assert quadsmc.OBS_DIM == 24 and quadsmc.ACT_DIM == 4
    assert "hover" in quadsmc.SCENARIOS
    assert quadsmc.ACTION_MODES == ["rotor_speeds", "wrench", "thrust_moments", "attitude",
                                    "residual"]
    assert quadsmc.BACKENDS == ["rapier", "analytic"]
    assert quadsmc.default_params()["m"] == 0.65
