"""Rendering: rgb_array frames off-screen, human mode headless-safe."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import quadsmc  # noqa: F401 (registers QuadSMC-v0 when this file runs alone)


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


@pytest.mark.parametrize("mode", ["same_step", "next_step"])
def test_vector_env_tiles_the_chosen_members(mode):
    venv = gym.make_vec(
        "QuadSMC-v0", num_envs=5, render_mode="rgb_array", render_members=[0, 2, 4],
        episode_seconds=0.1, autoreset_mode=mode,
    )
    assert venv.metadata["render_modes"] == ["rgb_array"]
    venv.reset(seed=0)
    frame = venv.render()
    # Three 480 × 640 tiles in a 2 × 2 grid, the fourth cell black.
    assert frame.dtype == np.uint8 and frame.shape == (960, 1280, 3)
    assert frame[480:, 640:].max() == 0
    for tile in (frame[:480, :640], frame[:480, 640:], frame[480:, :640]):
        assert tile.std() > 10
    # Each tile is that member drawn by the single env's renderer: env 2's tile is the single
    # env reset with seed 2 after the same steps.
    single = gym.make("QuadSMC-v0", render_mode="rgb_array", episode_seconds=0.1)
    single.reset(seed=2)
    a = np.tile(single.unwrapped.hover_action + 0.1, (5, 1)).astype(np.float32)
    pending = False  # next-step: the single env resets in the step after its episode ends
    for _ in range(15):  # past one autoreset (10 steps an episode)
        venv.step(a)
        if pending:
            single.reset()
            pending = False
            continue
        _, _, t, u, _ = single.step(a[2])
        if t or u:
            if mode == "same_step":
                single.reset()
            else:
                pending = True
    tiles = venv.render()
    ref = single.render()
    # Same state, path and reference; only the title's "env 2: " prefix differs.
    differ = np.any(tiles[480:, :640] != ref, axis=2)
    rows = np.flatnonzero(differ.any(axis=1))
    assert rows.size and rows.max() < 60, rows  # differences only in the title band
    venv.close()
    single.close()


def test_vector_render_members_are_checked():
    with pytest.raises(ValueError, match=r"render_members .* \[0, 2\), got \[2\]"):
        gym.make_vec("QuadSMC-v0", num_envs=2, render_mode="rgb_array", render_members=[2])


def test_record_video_writes_an_mp4(tmp_path):
    pytest.importorskip("moviepy", reason="the video extra (moviepy) is not installed")
    from quadsmc.gym.render import record_video

    env = gym.make("QuadSMC-v0", render_mode="rgb_array", episode_seconds=0.3)
    env = record_video(
        env, str(tmp_path / "videos"), episode_trigger=lambda e: True, name_prefix="quad"
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.unwrapped.hover_action)
        done = term or trunc
    env.close()
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == ["quad-episode-0.mp4"]
    assert videos[0].stat().st_size > 1000
