"""The benchmark's controllers from Python: as gym policies through predict, and flown in Rust."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from conftest import MODES

import quadsmc
from quadsmc.control import controllers


def run_policy(env, policy, seed: int = 0):
    obs, _ = env.reset(seed=seed)
    policy.reset()
    infos = []
    while True:
        action, state = policy.predict(obs)
        assert state is None and action.dtype == np.float32 and action.shape == (4,)
        obs, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        if terminated or truncated:
            return infos


@pytest.mark.parametrize("name", ["pid", "se3"])
@pytest.mark.parametrize("mode", ["rotor_speeds", "wrench", "thrust_moments"])
def test_controller_hovers_through_predict(name, mode):
    env = gym.make("QuadSMC-v0", scenario="hover", action_mode=mode)
    policy = controllers.make(name, env)
    infos = run_policy(env, policy)
    last = infos[-1]
    assert last["end_reason"] == "time_limit"
    assert np.all(np.abs(last["errors"][:3]) < 0.1), last["errors"]
    assert abs(last["errors"][3]) < 0.05


@pytest.mark.parametrize("name", ["smc", "s-smc", "ssf-smc", "msmc"])
def test_rotor_presets_hover_through_predict(name):
    """The `rotors` gains (tuned for clamped rotors, flown with the rotor cascade) take the
    paper's hover step from the ground through `predict`, at the 1 kHz they were tuned at."""
    env = gym.make("QuadSMC-v0", scenario="hover", action_mode="rotor_speeds", control_hz=1000)
    policy = controllers.make(name, env, gains="rotors")
    assert policy.spec["gains"]["name"].endswith("(rotors)")
    infos = run_policy(env, policy)
    last = infos[-1]
    assert last["end_reason"] == "time_limit", last["end_reason"]
    assert np.all(np.abs(last["errors"][:3]) < 0.05), last["errors"]


def test_se3_hovers_in_attitude_mode():
    env = gym.make("QuadSMC-v0", scenario="hover", action_mode="attitude")
    infos = run_policy(env, controllers.SE3(env))
    assert infos[-1]["end_reason"] == "time_limit"
    assert np.all(np.abs(infos[-1]["errors"][:3]) < 0.1)


@pytest.mark.parametrize("name", ["pid", "se3"])
def test_gym_loop_matches_the_rust_closed_loop(name):
    # At 1 kHz control the gym loop flies the same flight as quadsmc.fly with rotor actuators:
    # the observation carries everything the controller needs (up to float32 rounding).
    env = quadsmc.QuadSMCEnv(scenario="circle", control_hz=1000, episode_seconds=3)
    infos = run_policy(env, controllers.make(name, env))
    gym_errors = np.array([i["errors"] for i in infos])
    flight = quadsmc.fly("circle", name, actuator="rotor_speeds", duration=3)
    rust_errors = flight.errors[1:, [3, 4, 5, 2]]  # errors after each step: x, y, z, psi
    n = len(rust_errors)
    assert n == len(gym_errors) - 1
    np.testing.assert_allclose(gym_errors[:n], rust_errors, atol=1e-5)


def test_reconstruction_of_the_measurement():
    env = quadsmc.QuadSMCEnv(scenario="circle")
    policy = controllers.PID(env)
    obs, _ = env.reset(seed=0)
    for _ in range(150):
        obs, *_ = env.step(policy(obs))
    state = env.state()
    seen = policy.reconstruct(obs)
    np.testing.assert_allclose(seen["euler"][:2], state["euler"][:2], atol=1e-6)
    wrapped = np.angle(np.exp(1j * state["euler"][2]))
    np.testing.assert_allclose(seen["euler"][2], wrapped, atol=1e-6)
    np.testing.assert_allclose(
        seen["position"], state["position"] - state["ref_position"], atol=1e-6
    )
    assert seen["euler"][2] - seen["ref_yaw"][0] == pytest.approx(float(obs[15]), abs=1e-9)


def test_batched_predict_drives_the_vector_env():
    n = 3
    venv = gym.make_vec(
        "QuadSMC-v0", num_envs=n, scenario="circle", episode_seconds=0.3,
        autoreset_mode="same_step",  # episode_start as SB3 passes it
    )
    policy = controllers.SE3(venv)
    obs, _ = venv.reset(seed=0)
    singles = [quadsmc.QuadSMCEnv(scenario="circle", episode_seconds=0.3) for _ in range(n)]
    single_pols = [controllers.SE3(e) for e in singles]
    sobs = [e.reset(seed=i)[0] for i, e in enumerate(singles)]
    start = np.ones(n, bool)
    for _ in range(70):  # more than two episodes
        actions, _ = policy.predict(obs, episode_start=start)
        assert actions.shape == (n, 4)
        obs, _, term, trunc, _ = venv.step(actions)
        start = term | trunc
        for i in range(n):
            a, _ = single_pols[i].predict(sobs[i])
            np.testing.assert_array_equal(a, actions[i])
            sobs[i], _, t, u, _ = singles[i].step(a)
            if t or u:
                sobs[i], _ = singles[i].reset()
                single_pols[i].reset()
            assert sobs[i].tobytes() == obs[i].tobytes()


def test_every_controller_builds_with_paper_or_default_gains():
    env = quadsmc.QuadSMCEnv()
    obs, _ = env.reset(seed=0)
    for cls, name in [
        (controllers.SMC, "SMC"),
        (controllers.SSMC, "S-SMC"),
        (controllers.SSFSMC, "SSF-SMC"),
        (controllers.MSMC, "MSMC"),
        (controllers.PID, "PID"),
        (controllers.SE3, "SE3"),
    ]:
        p = cls(env)
        assert p.name == name
        action, _ = p.predict(obs)
        assert np.all(np.abs(action) <= 1)
    assert controllers.MSMC(env, gains="paper").spec["gains"]["law"] == "modified_exponential"


def test_gains_overrides_and_files(tmp_path):
    env = quadsmc.QuadSMCEnv()
    lam = [100.0, 100.0, 50.0, 2.0, 2.0, 3.0]
    p = controllers.MSMC(env, gains={"lambda": lam})
    assert p.spec["gains"]["lambda"] == lam
    path = tmp_path / "g.json"
    import json

    path.write_text(json.dumps(p.spec["gains"]))
    q = controllers.MSMC(env, gains=str(path))
    assert q.spec == p.spec
    pid = controllers.PID(env, gains={"position_kp": [1.0, 1.0, 2.0]})
    assert pid.spec["gains"]["position_kp"] == [1.0, 1.0, 2.0]
    se3 = controllers.SE3(env, gains={"yaw_step_limit": 0.5})
    assert se3.spec["gains"]["yaw_step_limit"] == 0.5


def test_controller_pickles():
    env = quadsmc.QuadSMCEnv(scenario="circle")
    p = controllers.SE3(env, gains={"yaw_step_limit": 0.7})
    q = pickle.loads(pickle.dumps(p))
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(p.predict(obs)[0], q.predict(obs)[0])
    assert q.spec == p.spec


def test_controller_bad_input():
    env = quadsmc.QuadSMCEnv()
    with pytest.raises(ValueError, match="unknown controller 'lqr'"):
        controllers.make("lqr", env)
    with pytest.raises(ValueError, match="unknown controller `lqr`"):
        quadsmc._core.Controller("lqr", env.config)
    with pytest.raises(ValueError, match="unknown field `lamda`"):
        controllers.MSMC(env, gains={"lamda": [1.0] * 6})
    with pytest.raises(ValueError, match="lambda"):
        controllers.MSMC(env, gains={"lambda": [-1.0] * 6})
    with pytest.raises(ValueError, match="unknown gains `tuned`"):
        controllers.MSMC(env, gains="tuned")
    with pytest.raises(ValueError, match=r"cannot use `nope\.json`"):
        controllers.MSMC(env, gains="nope.json")
    with pytest.raises(TypeError, match="QuadSMC configuration"):
        controllers.PID(object())
    p = controllers.PID(env)
    with pytest.raises(ValueError, match="observation has shape"):
        p.predict(np.zeros(23, np.float32))
    with pytest.raises(TypeError, match="observation must be a floating-point array"):
        p.predict(np.zeros(24, np.int64))
    bad = np.zeros(24, np.float32)
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"observation\[3\] is not finite"):
        p.predict(bad)
    with pytest.raises(ValueError, match="episode_start has 2 entries for 3"):
        p.predict(np.zeros((3, 24), np.float32), episode_start=[True, False])


@pytest.mark.parametrize("mode", MODES)
def test_predict_actions_are_in_the_action_space(mode):
    env = gym.make("QuadSMC-v0", scenario="circle", action_mode=mode)
    for name in quadsmc.CONTROLLERS:
        p = controllers.make(name, env)
        obs, _ = env.reset(seed=1)
        for _ in range(20):
            a, _ = p.predict(obs)
            assert env.action_space.contains(a)
            obs, _, t, u, _ = env.step(a)
            if t or u:
                break


def test_fly_in_rust():
    f = quadsmc.fly("hover", "msmc")
    assert f.completed and f.steps == 20000 and f.errors.shape == (20000, 6)
    assert f.wrench.shape == (20000, 4) and f.time[-1] == pytest.approx(19.999)
    assert np.all(np.abs(f.errors[-1]) < 1e-3)
    assert f.cf1 > 0 and f.cf2 > 0 and len(f.metrics["channels"]) == 6
    assert f.samples is None
    g = quadsmc.fly("hover", controllers.MSMC(quadsmc.QuadSMCEnv()))
    assert g.errors.tobytes() == f.errors.tobytes()


def test_fly_options_and_samples():
    f = quadsmc.fly("circle", "se3", backend="analytic", actuator="rotor_speeds", duration=2.0,
                    record_every=100, metrics="cheap", control_hz=500)
    assert f.completed and f.backend == "analytic" and f.actuator == "rotor_speeds"
    assert f.samples["position"].shape == (20, 3) and f.samples["ref_position"].shape == (20, 3)
    g = quadsmc.fly("hover", "ssf-smc", stop="divergence", actuator="rotor_speeds")
    assert not g.completed and g.stop["reason"] in ("error_bound", "tilt", "ground_impact")


def test_fly_batch_matches_fly():
    jobs = [{"scenario": s, "controller": c, "duration": 1.0}
            for s in ("hover", "circle") for c in ("msmc", "pid")]
    batch = quadsmc.fly_batch(jobs, signals=True)
    for job, flight in zip(jobs, batch):
        single = quadsmc.fly(**job)
        assert flight.errors.tobytes() == single.errors.tobytes()
        assert flight.cf1 == single.cf1
    light = quadsmc.fly_batch(jobs)
    assert light[0].errors.shape == (0, 6) and light[0].cf1 == batch[0].cf1


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"scenario": "nope"}, "unknown scenario"),
        ({"controller": "lqr"}, "unknown controller"),
        ({"backend": "ode"}, "unknown backend"),
        ({"actuator": "jets"}, r"`actuator`: unknown actuator `jets` \(expected one of: wrench"),
        ({"physics_hz": 0.0}, "physics_hz"),
        ({"control_hz": 300.0}, "whole multiple"),
        ({"duration": -1.0}, "duration"),
        ({"stop": "early"}, "unknown stop"),
        ({"stop": {"max_tilt": 1.0, "wobble": 2}}, "unknown field `wobble`"),
        ({"metrics": "some"}, "unknown metrics"),
        ({"params": {"m": 0.0}}, "params.m"),
        ({"record_every": 0}, "record.every"),
    ],
)
def test_fly_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        quadsmc.fly(**kwargs)
