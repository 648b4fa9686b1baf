"""Pickling, subprocess vector envs and a short PPO run on the native vector env."""

from __future__ import annotations

import pickle

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest

import quadsmc
from quadsmc import QuadSMCEnv, QuadSMCVectorEnv, _core

KW = {"scenario": "circle", "randomize": 0.1, "episode_seconds": 0.5}


def test_pickle_env_roundtrip():
    env = QuadSMCEnv(**KW)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.config == env.config
    a, _ = env.reset(seed=3)
    b, _ = clone.reset(seed=3)
    assert a.tobytes() == b.tobytes()
    for _ in range(5):
        a, b = env.step(env.hover_action)[0], clone.step(clone.hover_action)[0]
        assert a.tobytes() == b.tobytes()


def test_pickle_made_env():
    env = gym.make("QuadSMC-v0", **KW)
    clone = cloudpickle.loads(cloudpickle.dumps(env))
    assert clone.unwrapped.config == env.unwrapped.config


def test_pickle_native_objects():
    config = quadsmc.make_config(**KW, params={"m": 0.6512345678901234})
    back = pickle.loads(pickle.dumps(config))
    assert back == config and back.to_json() == config.to_json()
    assert back.params["m"] == 0.6512345678901234
    env = _core.Env(config)
    env2 = pickle.loads(pickle.dumps(env))
    assert env2.reset(1)[0].tobytes() == env.reset(1)[0].tobytes()
    venv = _core.VecEnv(config, 3, 1)
    venv2 = pickle.loads(pickle.dumps(venv))
    assert venv2.num_envs == 3 and venv2.num_threads == 1
    assert venv2.reset(seed=2)[0].tobytes() == venv.reset(seed=2)[0].tobytes()


def test_pickle_vector_env():
    v = QuadSMCVectorEnv(num_envs=2, **KW)
    v2 = pickle.loads(pickle.dumps(v))
    assert v2.reset(seed=0)[0].tobytes() == v.reset(seed=0)[0].tobytes()


def test_gymnasium_async_vector_env():
    venv = gym.make_vec("QuadSMC-v0", num_envs=2, vectorization_mode="async", **KW)
    try:
        obs, _ = venv.reset(seed=0)
        ref = QuadSMCEnv(**KW)
        assert obs[1].tobytes() == ref.reset(seed=1)[0].tobytes()
        venv.step(np.zeros((2, 4), np.float32))
    finally:
        venv.close()


def test_sb3_subproc_vec_env():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # The "quadsmc:" prefix makes the worker processes import quadsmc (which registers the id).
    venv = make_vec_env("quadsmc:QuadSMC-v0", n_envs=2, vec_env_cls=SubprocVecEnv, env_kwargs=KW)
    try:
        venv.seed(4)
        obs = venv.reset()
        ref = QuadSMCEnv(**KW)
        assert obs[0].tobytes() == ref.reset(seed=4)[0].tobytes()
        assert obs[1].tobytes() == ref.reset(seed=5)[0].tobytes()
        for _ in range(60):
            obs, rew, done, infos = venv.step(np.zeros((2, 4), np.float32))
        assert obs.shape == (2, 24)
    finally:
        venv.close()


def test_sb3_adapter_matches_native_and_reports_terminal_observation():
    from quadsmc.gym.sb3 import QuadSMCSB3VecEnv

    kw = dict(KW, episode_seconds=0.05)
    venv = QuadSMCSB3VecEnv(num_envs=3, **kw)
    venv.seed(10)
    obs = venv.reset()
    native = QuadSMCVectorEnv(num_envs=3, autoreset_mode="same_step", **kw)
    nobs, _ = native.reset(seed=10)
    assert obs.tobytes() == nobs.tobytes()
    acts = np.full((3, 4), 0.2, np.float32)
    for k in range(5):
        obs, rew, done, infos = venv.step(acts)
        nobs, nrew, nterm, ntrunc, ninfo = native.step(acts)
        assert obs.tobytes() == nobs.tobytes() and rew.tobytes() == nrew.tobytes()
        assert len(infos) == 3
    assert done.all()
    for i in range(3):
        assert infos[i]["terminal_observation"].tobytes() == ninfo["final_obs"][i].tobytes()
        assert infos[i]["TimeLimit.truncated"] is True
        assert infos[i]["end_reason"] == "time_limit"
        assert infos[i]["metrics"]["steps"] == 5
    assert venv.get_attr("render_mode") == [None] * 3
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 3
    assert len(venv.env_method("state", indices=[0, 2])) == 2


def test_ppo_trains_on_the_vector_env():
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO

    from quadsmc.gym.sb3 import make_sb3_vec_env

    torch.set_num_threads(1)
    venv = make_sb3_vec_env(num_envs=8, scenario="hover", episode_seconds=2.0)
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=4096)
    assert model.num_timesteps >= 4096
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (8, 4)


def test_sac_runs_on_the_gym_env():
    pytest.importorskip("torch")
    from stable_baselines3 import SAC

    env = gym.make("QuadSMC-v0", episode_seconds=1.0)
    model = SAC("MlpPolicy", env, learning_starts=100, batch_size=64, seed=0, device="cpu")
    model.learn(total_timesteps=300)
