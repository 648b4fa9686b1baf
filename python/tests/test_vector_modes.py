"""The native vector env in each gymnasium autoreset mode behaves as ``SyncVectorEnv`` over the
single envs in that mode, alone and under gymnasium's vector wrappers."""

from __future__ import annotations

import pickle
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.wrappers import vector as wv
from test_determinism import SEEDED, _compare_infos

import quadsmc
from quadsmc import QuadSMCEnv

N = 4
# 0.3 s episodes under a 0.2 m ceiling: env 0 climbs out (terminated) early, env 1 hovers to
# the time limit (truncated), envs 2 and 3 fly noisy thrust and end either way, at other steps.
KW: dict[str, Any] = dict(SEEDED, episode_seconds=0.3, termination={"altitude": [-1.0, 0.2]})
BIAS = np.array([0.6, 0.0, 0.15, 0.35], np.float32)[:, None]


def actions(rng: np.random.Generator, scale: float = 0.1) -> np.ndarray:
    hover = QuadSMCEnv(**KW).hover_action.astype(np.float32)
    return hover + BIAS + scale * rng.standard_normal((N, 4)).astype(np.float32)


class _Sync(SyncVectorEnv):
    """``SyncVectorEnv`` that leaves the caller's ``options`` alone: gymnasium 1.4's pops
    ``reset_mask`` out of the caller's dict, so a wrapper above it (``RecordEpisodeStatistics``)
    no longer sees the mask and restarts every env's statistics. The native env does not."""

    def reset(self, *, seed: Any = None, options: Any = None) -> Any:
        return super().reset(seed=seed, options=None if options is None else dict(options))


def pair(mode: AutoresetMode) -> tuple[gym.vector.VectorEnv, SyncVectorEnv]:
    native = gym.make_vec("QuadSMC-v0", num_envs=N, autoreset_mode=mode, **KW)
    sync = _Sync([lambda: QuadSMCEnv(**KW) for _ in range(N)], autoreset_mode=mode)
    return native, sync


def drive(native: Any, sync: Any, mode: AutoresetMode, steps: int, compare: Callable) -> dict:
    """Steps both with the same actions; in DISABLED mode resets the ended envs of both by
    mask. ``compare(a, b)`` checks one step's or reset's outputs. Returns what happened."""
    rng = np.random.default_rng(3)
    compare(native.reset(seed=7), sync.reset(seed=7))
    seen = {"terminated": 0, "truncated": 0, "masked_resets": 0}
    for _ in range(steps):
        a = actions(rng)
        out_n, out_s = native.step(a), sync.step(a)
        compare(out_n, out_s)
        seen["terminated"] += int(out_s[2].sum())
        seen["truncated"] += int(out_s[3].sum())
        done = out_s[2] | out_s[3]
        if mode == AutoresetMode.DISABLED and done.any():
            compare(
                native.reset(options={"reset_mask": done.copy()}),
                sync.reset(options={"reset_mask": done.copy()}),
            )
            seen["masked_resets"] += 1
    return seen


def exact(a: tuple, b: tuple) -> None:
    """Observations bit for bit, rewards as float32, flags, and the info (keys, masks, dtypes,
    values) exactly."""
    np.testing.assert_array_equal(a[0], b[0])
    assert a[0].tobytes() == b[0].astype(np.float32).tobytes()
    if len(a) == 2:
        _compare_infos(a[1], b[1])
        return
    np.testing.assert_array_equal(a[1], b[1].astype(np.float32))
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_array_equal(a[3], b[3])
    _compare_infos(a[4], b[4])


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_each_mode_is_sync_vector_env_in_that_mode(mode):
    native, sync = pair(mode)
    assert native.metadata["autoreset_mode"] == mode
    assert isinstance(native.metadata["autoreset_mode"], AutoresetMode)
    seen = drive(native, sync, mode, 60, exact)
    # Both kinds of episode end happened, several times, at different steps.
    assert seen["terminated"] >= 3 and seen["truncated"] >= 3, seen
    if mode == AutoresetMode.DISABLED:
        assert seen["masked_resets"] >= 3


def test_next_step_reset_step_ignores_the_action():
    native, _ = pair(AutoresetMode.NEXT_STEP)
    single = QuadSMCEnv(**KW)
    native.reset(seed=0)
    single.reset(seed=0)
    a = actions(np.random.default_rng(0))
    for _ in range(100):
        obs, rew, term, trunc, info = native.step(a)
        single.step(a[0])
        if term[0] or trunc[0]:
            break
    else:
        pytest.fail("env 0 never ended")
    # The ending step returned the last observation; the next one is the reset, whatever the
    # action (NaN-free garbage here), with reward 0 and no flags.
    first, reset_info = single.reset()
    wild = a.copy()
    wild[0] = [1.0, -1.0, 1.0, -1.0]
    obs, rew, term, trunc, info = native.step(wild)
    assert obs[0].tobytes() == first.tobytes()
    assert rew[0] == 0.0 and not term[0] and not trunc[0]
    assert info["time"][0] == reset_info["time"]
    assert not info.get("_end_reason", np.zeros(N, bool))[0]


def test_disabled_refuses_to_step_an_ended_env():
    native, _ = pair(AutoresetMode.DISABLED)
    native.reset(seed=0)
    a = actions(np.random.default_rng(0))
    for _ in range(100):
        _, _, term, trunc, _ = native.step(a)
        if (term | trunc).any():
            break
    i = int(np.flatnonzero(term | trunc)[0])
    with pytest.raises(ValueError, match=f"env {i}'s episode ended .* autoreset is disabled"):
        native.step(a)
    mask = term | trunc
    native.reset(options={"reset_mask": mask})
    native.step(a)


def test_reset_mask_is_checked_as_sync_vector_env_checks_it():
    native = quadsmc.QuadSMCVectorEnv(num_envs=3)
    native.reset(seed=0)
    with pytest.raises(TypeError, match="numpy array"):
        native.reset(options={"reset_mask": [True, False, True]})
    with pytest.raises(ValueError, match="shape"):
        native.reset(options={"reset_mask": np.ones(2, bool)})
    with pytest.raises(TypeError, match="dtype"):
        native.reset(options={"reset_mask": np.ones(3, int)})
    with pytest.raises(ValueError, match="at least one True"):
        native.reset(options={"reset_mask": np.zeros(3, bool)})
    fresh = quadsmc.QuadSMCVectorEnv(num_envs=3)
    with pytest.raises(ValueError, match="reset every env once"):
        fresh.reset(options={"reset_mask": np.array([True, False, False])})


def test_autoreset_mode_names_and_errors():
    for mode, name in quadsmc.gym.vector.AUTORESET_NAMES.items():
        for spelling in (mode, mode.value, name):
            v = quadsmc.QuadSMCVectorEnv(num_envs=1, autoreset_mode=spelling)
            assert v.autoreset_mode == mode and v.native.autoreset_mode == name
            w = pickle.loads(pickle.dumps(v))
            assert w.metadata["autoreset_mode"] == mode
    with pytest.raises(ValueError, match="unknown autoreset_mode 'sometimes'"):
        gym.make_vec("QuadSMC-v0", num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="unknown autoreset mode `later`"):
        quadsmc._core.VecEnv(quadsmc.make_config(), 2, None, "later")
    # The class default is gymnasium's; the SB3 adapter asks for same-step itself.
    assert quadsmc.QuadSMCVectorEnv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert gym.make_vec("QuadSMC-v0", num_envs=1).metadata["autoreset_mode"] == (
        AutoresetMode.NEXT_STEP
    )
    sb3 = pytest.importorskip("quadsmc.gym.sb3")
    assert sb3.QuadSMCSB3VecEnv(num_envs=1)._venv.autoreset_mode == "same_step"


# --- gymnasium's vector wrappers --------------------------------------------------------------
def normalize_observation(env: Any) -> Any:
    return wv.NormalizeObservation(env)


def normalize_reward(env: Any) -> Any:
    return wv.NormalizeReward(env, gamma=0.9)


def record_episode_statistics(env: Any) -> Any:
    return wv.RecordEpisodeStatistics(env)


def clip_action(env: Any) -> Any:
    return wv.ClipAction(env)


WRAPPERS = [normalize_observation, normalize_reward, record_episode_statistics, clip_action]


def close(a: tuple, b: tuple) -> None:
    """As `exact`, but the wrappers' float statistics of float32 (native) against float64
    (sync) rewards agree to float32 precision only; the episode's wall time is not compared."""
    np.testing.assert_allclose(a[0], b[0], rtol=1e-5, atol=1e-6)
    info_a, info_b = a[-1], b[-1]
    if len(a) == 5:
        np.testing.assert_allclose(a[1], b[1], rtol=1e-5, atol=1e-6)
        np.testing.assert_array_equal(a[2], b[2])
        np.testing.assert_array_equal(a[3], b[3])
    assert ("episode" in info_a) == ("episode" in info_b)
    if "episode" in info_a:
        np.testing.assert_array_equal(info_a["_episode"], info_b["_episode"])
        np.testing.assert_array_equal(info_a["episode"]["l"], info_b["episode"]["l"])
        np.testing.assert_allclose(info_a["episode"]["r"], info_b["episode"]["r"], rtol=1e-5)
    strip = ("episode", "_episode")
    _compare_infos(
        {k: v for k, v in info_a.items() if k not in strip},
        {k: v for k, v in info_b.items() if k not in strip},
    )


@pytest.mark.parametrize("mode", list(AutoresetMode))
@pytest.mark.parametrize("wrap", WRAPPERS)
def test_gymnasium_vector_wrappers_see_the_same_env(wrap, mode):
    native, sync = pair(mode)
    try:
        ws = wrap(sync)
    except ValueError as e:
        # The wrapper refuses this mode (NormalizeObservation wants NEXT_STEP): it must refuse
        # the native env alike, for the same reason.
        with pytest.raises(ValueError) as got:
            wrap(native)
        assert str(got.value) == str(e)
        assert mode != AutoresetMode.NEXT_STEP
        return
    wn = wrap(native)
    # ClipAction: actions outside [-1, 1] reach the env clipped; the rest see in-range actions.
    seen = drive(wn, ws, mode, 60, close)
    assert seen["terminated"] >= 3 and seen["truncated"] >= 3, seen
    if wrap is record_episode_statistics:
        assert len(wn.return_queue) == len(ws.return_queue) >= 6
        np.testing.assert_allclose(list(wn.return_queue), list(ws.return_queue), rtol=1e-5)
        assert list(wn.length_queue) == list(ws.length_queue)
    if wrap is normalize_observation:
        np.testing.assert_allclose(wn.obs_rms.mean, ws.obs_rms.mean, rtol=1e-6)
        np.testing.assert_allclose(wn.obs_rms.var, ws.obs_rms.var, rtol=1e-6)
    if wrap is normalize_reward:
        np.testing.assert_allclose(wn.return_rms.var, ws.return_rms.var, rtol=1e-4)


def test_clip_action_clips_before_the_native_env():
    native, sync = pair(AutoresetMode.NEXT_STEP)
    wn, ws = wv.ClipAction(native), wv.ClipAction(sync)
    wn.reset(seed=1)
    ws.reset(seed=1)
    big = np.full((N, 4), 3.0, np.float32)
    big[:, 1] = -5.0
    exact(wn.step(big), ws.step(big))
