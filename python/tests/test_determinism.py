"""Same seed, same flight, bit for bit; vector env i equals the single env seeded seed + i."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import quadsmc
from quadsmc import QuadSMCEnv, _core

# Randomised plant and noise that follows the episode seed: seeds matter.
SEEDED = {
    "scenario": "circle_disturbed",
    "randomize": 0.2,
    "noise": {"power": 0.01, "sample_time": 0.05, "seed": None},
}


def rollout(env, seed: int, actions: np.ndarray):
    obs, info = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


def actions_for(env, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    hover = env.unwrapped.hover_action
    return (hover + 0.05 * rng.standard_normal((n, 4))).astype(np.float32)


@pytest.mark.parametrize("backend", ["rapier", "analytic"])
def test_same_seed_same_flight(backend):
    env = gym.make("QuadSMC-v0", backend=backend, **SEEDED)
    acts = actions_for(env, 200)
    o1, r1 = rollout(env, 7, acts)
    o2, r2 = rollout(env, 7, acts)
    fresh = gym.make("QuadSMC-v0", backend=backend, **SEEDED)
    o3, r3 = rollout(fresh, 7, acts)
    assert o1.tobytes() == o2.tobytes() == o3.tobytes()
    assert r1.tobytes() == r2.tobytes() == r3.tobytes()
    o4, _ = rollout(env, 8, acts)
    assert not np.array_equal(o1, o4)


def test_unseeded_resets_continue_the_sequence():
    env = QuadSMCEnv(**SEEDED)
    env.reset(seed=3)
    a = env.reset()[0]
    env.reset(seed=3)
    b = env.reset()[0]
    assert a.tobytes() == b.tobytes()


def test_returned_arrays_are_fresh():
    env = QuadSMCEnv()
    o0, _ = env.reset(seed=0)
    o1, *_ = env.step(env.hover_action)
    assert o0 is not o1 and not np.shares_memory(o0, o1)


def short_episode_kwargs() -> dict:
    # 0.12 s episodes (12 steps) so that truncations and autoresets happen in the test.
    return dict(SEEDED, episode_seconds=0.12)


@pytest.mark.parametrize("num_envs", [1, 4])
def test_vector_env_matches_single_envs(num_envs):
    kw = short_episode_kwargs()
    venv = gym.make_vec(
        "QuadSMC-v0", num_envs=num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **kw
    )
    singles = [QuadSMCEnv(**kw) for _ in range(num_envs)]
    seed = 11
    vobs, vinfo = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert vobs[i].tobytes() == obs.tobytes()
        np.testing.assert_array_equal(vinfo["errors"][i], info["errors"])
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(40):
        acts = (0.16 + 0.1 * rng.standard_normal((num_envs, 4))).astype(np.float32)
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(acts)
        for i, env in enumerate(singles):
            obs, rew, term, trunc, info = env.step(acts[i])
            assert vrew[i] == np.float32(rew)
            assert vterm[i] == term and vtrunc[i] == trunc
            if term or trunc:
                ended += 1
                assert vinfo["_final_obs"][i]
                assert vinfo["final_obs"][i].tobytes() == obs.tobytes()
                assert vinfo["final_info"]["end_reason"][i] == info["end_reason"]
                np.testing.assert_array_equal(vinfo["final_info"]["errors"][i], info["errors"])
                for key in ("ise", "iae", "max_abs", "mse", "rmse"):
                    np.testing.assert_array_equal(
                        vinfo["final_info"]["metrics"][key][i], info["metrics"][key]
                    )
                obs, info = env.reset()
            else:
                assert "final_obs" not in vinfo or not vinfo["_final_obs"][i]
            assert vobs[i].tobytes() == obs.tobytes()
            np.testing.assert_array_equal(vinfo["errors"][i], info["errors"])
            assert vinfo["time"][i] == info["time"]
    assert ended >= num_envs * 3


def _compare_infos(a: dict, b: dict, path: str = "info") -> None:
    assert set(a) == set(b), (path, sorted(a), sorted(b))
    for k in a:
        va, vb = a[k], b[k]
        if isinstance(va, dict):
            _compare_infos(va, vb, f"{path}[{k}]")
        elif isinstance(va, np.ndarray) and va.dtype == object:
            assert vb.dtype == object and va.shape == vb.shape, (path, k)
            for x, y in zip(va, vb):
                if x is None:
                    assert y is None, (path, k)
                else:
                    np.testing.assert_array_equal(
                        np.asarray(x), np.asarray(y), err_msg=f"{path}[{k}]"
                    )
        else:
            va, vb = np.asarray(va), np.asarray(vb)
            assert va.dtype == vb.dtype and va.shape == vb.shape, (path, k, va.dtype, vb.dtype)
            np.testing.assert_array_equal(va, vb, err_msg=f"{path}[{k}]")


def test_vector_info_is_what_sync_vector_env_builds():
    kw = short_episode_kwargs()
    n = 3
    native = gym.make_vec("QuadSMC-v0", num_envs=n, autoreset_mode=AutoresetMode.SAME_STEP, **kw)
    sync = SyncVectorEnv(
        [lambda: QuadSMCEnv(**kw) for _ in range(n)], autoreset_mode=AutoresetMode.SAME_STEP
    )
    o1, i1 = native.reset(seed=5)
    o2, i2 = sync.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    _compare_infos(i1, i2)
    rng = np.random.default_rng(2)
    saw_final = False
    for _ in range(30):
        acts = (0.16 + 0.1 * rng.standard_normal((n, 4))).astype(np.float32)
        o1, r1, t1, u1, i1 = native.step(acts)
        o2, r2, t2, u2, i2 = sync.step(acts)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2.astype(np.float32))
        np.testing.assert_array_equal(t1, t2)
        np.testing.assert_array_equal(u1, u2)
        _compare_infos(i1, i2)
        saw_final |= "final_obs" in i1
    assert saw_final


def test_termination_final_obs():
    # Full thrust, a 0.5 m ceiling: out of bounds after a few steps.
    kw = {"termination": {"altitude": [-1.0, 0.5]}, "backend": "analytic"}
    venv = gym.make_vec("QuadSMC-v0", num_envs=2, autoreset_mode=AutoresetMode.SAME_STEP, **kw)
    single = QuadSMCEnv(**kw)
    venv.reset(seed=0)
    single.reset(seed=0)
    acts = np.array([[1.0] * 4, [0.0] * 4], dtype=np.float32)
    for _ in range(200):
        obs, rew, term, trunc, info = venv.step(acts)
        s_obs, s_rew, s_term, s_trunc, s_info = single.step(acts[0])
        if term[0]:
            assert s_term and s_info["end_reason"] == "out_of_bounds"
            assert info["final_info"]["end_reason"][0] == "out_of_bounds"
            assert info["final_info"]["end_reason"][1] is None
            assert info["final_obs"][0].tobytes() == s_obs.tobytes()
            assert info["final_obs"][1] is None
            assert rew[0] == np.float32(-10.0)
            first, _ = single.reset()
            assert obs[0].tobytes() == first.tobytes()
            break
    else:
        pytest.fail("never terminated")


def test_vector_reset_with_seed_list():
    kw = dict(SEEDED)
    venv = quadsmc.QuadSMCVectorEnv(num_envs=3, **kw)
    obs, _ = venv.reset(seed=[4, 9, None])
    e = QuadSMCEnv(**kw)
    assert obs[1].tobytes() == e.reset(seed=9)[0].tobytes()
    assert obs[0].tobytes() == e.reset(seed=4)[0].tobytes()


def test_thread_count_does_not_change_results():
    kw = short_episode_kwargs()
    outs = []
    for threads in (1, 2, None):
        v = _core.VecEnv(quadsmc.make_config(**kw), 16, threads)
        v.reset(seed=0)
        acc = []
        rng = np.random.default_rng(0)
        for _ in range(30):
            o, r, *_ = v.step((0.16 + 0.1 * rng.standard_normal((16, 4))).astype(np.float32))
            acc.append(o.tobytes() + r.tobytes())
        outs.append(b"".join(acc))
    assert outs[0] == outs[1] == outs[2]
