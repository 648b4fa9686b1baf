"""Rendering: rgb_array frames off-screen, human mode headless-safe."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest


def test_rgb_array_frames():
    env = gym.make("QuadSMC-v0", scenario="circle", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.shape == (480, 640, 3)
    for _ in range(30):
        env.step(env.unwrapped.hover_action + 0.05)
    frame = env.render()
    assert frame.shape == (480, 640, 3)
    assert frame.std() > 10  # something is drawn
    assert not np.array_equal(first, frame)
    env.close()


@pytest.mark.filterwarnings("ignore:.*interactive matplotlib backend")
def test_human_mode_does_not_fail_headless():
    env = gym.make("QuadSMC-v0", render_mode="human")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.unwrapped.hover_action)
    assert env.render() is None
    env.close()
    env.close()


def test_render_without_mode_returns_none():
    env = gym.make("QuadSMC-v0", disable_env_checker=True)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="without a render_mode"):
        assert env.unwrapped.render() is None
