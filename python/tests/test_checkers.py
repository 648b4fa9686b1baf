"""gymnasium's and stable-baselines3's environment checkers pass without warnings."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest
from conftest import MODES
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from quadsmc.gym.render import HEADLESS_WARNING


def _no_warnings(fn, *args, **kwargs) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn(*args, **kwargs)
    # check_env also tries render_mode="human"; on a machine without a display the env says
    # (once) that nothing can be shown: the one warning no code change can remove here.
    messages = [
        f"{w.category.__name__}: {w.message}"
        for w in caught
        if HEADLESS_WARNING not in str(w.message)
    ]
    assert not messages, messages


@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_check_env(mode):
    env = gym.make("QuadSMC-v0", action_mode=mode)
    _no_warnings(gym_check_env, env.unwrapped)


@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_check_env_rgb_array(mode):
    env = gym.make("QuadSMC-v0", action_mode=mode, render_mode="rgb_array")
    _no_warnings(gym_check_env, env.unwrapped)


@pytest.mark.parametrize("mode", MODES)
def test_sb3_check_env(mode):
    env = gym.make("QuadSMC-v0", action_mode=mode)
    _no_warnings(sb3_check_env, env.unwrapped, warn=True)


@pytest.mark.parametrize("backend", ["rapier", "analytic"])
def test_check_env_backends_and_noise(backend):
    env = gym.make("QuadSMC-v0", scenario="noise", backend=backend, randomize=0.2)
    _no_warnings(gym_check_env, env.unwrapped)
    _no_warnings(sb3_check_env, env.unwrapped, warn=True)
