"""The policy memory (quadsmc.rl.memory): the integral of the position error a policy observes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadsmc.rl.memory import MEMORY_DIM, ErrorIntegral, memory_from_record, to_heading_frame


def _obs(n, ex):
    o = np.zeros((n, 24), np.float32)
    o[:, 0] = ex
    return o


def test_the_integral_accumulates_clips_and_restarts_per_env():
    mem = ErrorIntegral(n_envs=2, dt=0.1, limit=0.25)
    out = mem.start(_obs(2, [1.0, -1.0]))
    assert out.shape == (2, 24 + MEMORY_DIM) and out.dtype == np.float32
    np.testing.assert_allclose(out[:, 24], [0.1, -0.1], rtol=1e-6)
    out = mem.step(_obs(2, [1.0, -1.0]), np.array([False, False]))
    np.testing.assert_allclose(out[:, 24], [0.2, -0.2], rtol=1e-6)
    out = mem.step(_obs(2, [1.0, -1.0]), np.array([False, True]))
    # env 0 hits the bound; env 1 started a new episode at this observation
    np.testing.assert_allclose(out[:, 24], [0.25, -0.1], rtol=1e-6)
    np.testing.assert_array_equal(out[:, :24], _obs(2, [1.0, -1.0]))
    assert np.all(out[:, 25:] == 0)


def test_a_bound_per_axis_clips_each_axis_at_its_own_and_is_recorded():
    mem = ErrorIntegral(n_envs=1, dt=1.0, limit=[0.3, 0.3, 1.0])
    o = np.zeros((1, 24), np.float32)
    o[0, :3] = [0.5, -0.5, 0.5]
    np.testing.assert_allclose(mem.start(o)[0, 24:], [0.3, -0.3, 0.5], rtol=1e-6)
    np.testing.assert_allclose(mem.step(o, np.zeros(1))[0, 24:], [0.3, -0.3, 1.0], rtol=1e-6)
    again = memory_from_record({"error_integral": json.loads(json.dumps(mem.config()))})
    assert again is not None and again.config() == mem.config()
    assert mem.config()["limit"] == [0.3, 0.3, 1.0]


def test_with_a_radius_an_axis_integrates_only_near_the_goal_and_holds_otherwise():
    mem = ErrorIntegral(n_envs=1, dt=1.0, limit=10.0, radius=0.2)
    o = np.zeros((1, 24), np.float32)
    o[0, :3] = [-2.0, 0.1, -0.15]  # x 2 m off; y, z near
    np.testing.assert_allclose(mem.start(o)[0, 24:], [0.0, 0.1, -0.15], rtol=1e-6)
    o[0, :3] = [-0.1, 0.3, -0.05]  # x arrives, y leaves: y holds its integral
    np.testing.assert_allclose(mem.step(o, np.zeros(1))[0, 24:], [-0.1, 0.1, -0.2], rtol=1e-6)
    # without the radius the climb winds x up to the bound
    plain = ErrorIntegral(n_envs=1, dt=1.0, limit=1.0)
    o[0, :3] = [-2.0, 0.1, -0.2]
    assert plain.start(o)[0, 24] == -1.0
    again = memory_from_record({"error_integral": json.loads(json.dumps(mem.config()))})
    assert again is not None and again.config() == mem.config() and again.radius == 0.2
    assert "radius" not in plain.config()  # records without it rebuild as before


def test_the_fine_integral_works_near_the_goal_beside_the_wound_up_one():
    mem = ErrorIntegral(n_envs=1, dt=1.0, limit=0.3, fine_radius=0.1, fine_limit=0.15)
    assert mem.dim == 6
    o = np.zeros((1, 24), np.float32)
    o[0, :3] = [-2.0, 0.05, -0.08]  # the first integral winds up on x; the fine one holds x
    out = mem.start(o)
    assert out.shape == (1, 30)
    np.testing.assert_allclose(out[0, 24:], [-0.3, 0.05, -0.08, 0.0, 0.05, -0.08], rtol=1e-6)
    o[0, :3] = [-0.05, 0.12, -0.08]  # x arrives, y leaves the fine radius, z hits fine_limit
    np.testing.assert_allclose(
        mem.step(o, np.zeros(1))[0, 24:], [-0.3, 0.17, -0.16, -0.05, 0.05, -0.15], rtol=1e-6
    )
    again = memory_from_record({"error_integral": json.loads(json.dumps(mem.config()))})
    assert again is not None and again.config() == mem.config() and again.dim == 6


def test_the_heading_frame_turns_the_fine_integral_too():
    o = np.zeros((1, 30))
    o[0, 6:15] = [0, -1, 0, 1, 0, 0, 0, 0, 1]  # ψ = 90°
    o[0, 24:30] = [1.0, 0.0, 0.5, 2.0, 0.0, 0.25]  # both integrals east: to the right
    h = np.round(to_heading_frame(o)[0], 9) + 0.0
    assert h[24:30].tolist() == [0.0, -1.0, 0.5, 0.0, -2.0, 0.25]


def test_the_squashed_error_is_steep_near_the_goal_bounded_far_off_and_in_the_heading_frame():
    mem = ErrorIntegral(n_envs=1, dt=1.0, limit=0.3, frame="heading", error_scale=0.05)
    assert mem.dim == 6 and mem.value.shape == (1, 3)  # the integral alone is state
    o = np.zeros((1, 24), np.float32)
    o[0, 6:15] = [0, -1, 0, 1, 0, 0, 0, 0, 1]  # ψ = 90°
    o[0, :3] = [0.01, 0.0, -3.0]  # 1 cm east (1 cm to the right), 3 m low
    out = mem.start(o)
    assert out.shape == (1, 30)
    np.testing.assert_allclose(out[0, :2], [0.0, -0.01], atol=1e-7)
    np.testing.assert_allclose(out[0, 27:], [0.0, np.tanh(-0.2), -1.0], atol=1e-6)
    np.testing.assert_allclose(out[0, 24:27], [0.0, -0.01, -0.3], atol=1e-7)  # turned too
    # beside the fine integral it comes last; a record rebuilds it
    both = ErrorIntegral(1, 0.01, 0.3, fine_radius=0.1, fine_limit=0.1, error_scale=0.05)
    assert both.dim == 9 and both.start(np.zeros((1, 24), np.float32)).shape == (1, 33)
    again = memory_from_record({"error_integral": json.loads(json.dumps(both.config()))})
    assert again is not None and again.config() == both.config() and again.dim == 9


def test_the_terminal_observation_carries_the_integral_before_the_restart():
    mem = ErrorIntegral(n_envs=1, dt=0.5, limit=10.0)
    mem.start(_obs(1, [2.0]))  # 1.0
    last = mem.terminal(0, _obs(1, [2.0])[0])
    assert last.shape == (27,) and last[24] == pytest.approx(2.0)
    assert mem.value[0, 0] == pytest.approx(1.0)  # terminal() does not advance the memory


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"n_envs": 0}, "n_envs"),
        ({"dt": 0.0}, "dt"),
        ({"limit": float("nan")}, "limit"),
        ({"limit": -1.0}, "limit"),
        ({"limit": [0.3, 0.3]}, "limit"),
        ({"limit": [0.3, 0.0, 1.0]}, "limit"),
        ({"frame": "body"}, "frame"),
        ({"radius": 0.0}, "radius"),
        ({"radius": float("inf")}, "radius"),
        ({"radius": "0.2"}, "radius"),
        ({"fine_radius": 0.1}, "fine_radius and fine_limit go together"),
        ({"fine_limit": 0.1}, "fine_radius and fine_limit go together"),
        ({"fine_radius": -0.1, "fine_limit": 0.1}, "fine_radius"),
        ({"fine_radius": 0.1, "fine_limit": float("nan")}, "fine_limit"),
        ({"error_scale": 0.0}, "error_scale"),
        ({"error_scale": float("nan")}, "error_scale"),
    ],
)
def test_bad_settings_are_refused_by_name(kw, match):
    with pytest.raises(ValueError, match=match):
        ErrorIntegral(**kw)


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _state_obs(rng, turn):
    """An observation of a random tilted state, and the same state turned by ``turn`` about z."""
    e, v, acc = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    phi, theta = rng.uniform(-0.5, 0.5, size=2)
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    tilt = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]]) @ np.array(
        [[ct, 0, st], [0, 1, 0], [-st, 0, ct]]
    )
    rates, rest = rng.normal(size=3), rng.normal(size=3)
    out = []
    for a in (0.0, turn):
        q = _rot_z(a)
        o = np.zeros(24)
        o[0:3], o[3:6], o[6:15] = q @ e, q @ v, (q @ _rot_z(1.0) @ tilt).ravel()
        o[15], o[16:19], o[19:22], o[22:24] = rest[0], rates, q @ acc, rest[1:]
        out.append(o)
    return out


def test_the_heading_frame_sees_a_flight_turned_about_z_as_the_same_flight():
    rng = np.random.default_rng(3)
    turn = 2.3
    a, b = ErrorIntegral(1, 0.1, 5.0, "heading"), ErrorIntegral(1, 0.1, 5.0, "heading")
    plain = ErrorIntegral(1, 0.1, 5.0)
    for k in range(4):
        o, o_turned = _state_obs(rng, turn)
        if k == 0:
            ha, hb, p = a.start(o[None])[0], b.start(o_turned[None])[0], plain.start(o[None])[0]
        else:
            go = np.zeros(1)
            ha, hb = a.step(o[None], go)[0], b.step(o_turned[None], go)[0]
            p = plain.step(o[None], go)[0]
        np.testing.assert_allclose(ha, hb, atol=1e-9)
        # the same information: lengths, heights and the yaw error are the inertial frame's
        for i in (0, 3, 19, 24):
            assert np.linalg.norm(ha[i : i + 3]) == pytest.approx(np.linalg.norm(p[i : i + 3]))
            assert ha[i + 2] == p[i + 2]
        assert ha[15] == p[15] and np.all(ha[16:19] == p[16:19])
        # the attitude keeps its tilt (R_zz) and loses its heading (R_10 = 0, R_00 > 0)
        assert ha[14] == pytest.approx(p[14]) and abs(ha[9]) < 1e-12 and ha[6] > 0


def test_the_heading_frame_is_recorded_and_rebuilt():
    mem = ErrorIntegral(1, 0.01, 0.3, "heading")
    again = memory_from_record({"error_integral": json.loads(json.dumps(mem.config()))})
    assert again is not None and again.config() == mem.config()
    # records written before the option are inertial
    old = memory_from_record({"error_integral": {"dt": 0.01, "limit": 0.3}})
    assert old is not None and old.frame == "inertial"
    o = np.zeros((1, 27))
    o[0, 6:15], o[0, :2] = np.eye(3).ravel(), [1.0, 2.0]
    np.testing.assert_array_equal(to_heading_frame(o), o)  # ψ = 0: nothing turns


def test_a_wrong_observation_shape_is_refused():
    mem = ErrorIntegral(n_envs=2)
    with pytest.raises(ValueError, match="shape"):
        mem.start(np.zeros((3, 24), np.float32))


def test_the_vec_wrapper_augments_steps_resets_and_terminal_observations():
    pytest.importorskip("stable_baselines3")
    from quadsmc.gym.sb3 import QuadSMCSB3VecEnv
    from quadsmc.rl.memory import VecErrorIntegral

    base = QuadSMCSB3VecEnv(num_envs=2, scenario="hover", episode_seconds=0.05)
    fine = VecErrorIntegral(base, dt=0.01, limit=1.0, fine_radius=0.1, fine_limit=0.1)
    assert fine.observation_space.shape == (30,) and fine.memory.dim == 6
    squashed = VecErrorIntegral(base, dt=0.01, limit=1.0, error_scale=0.05)
    assert squashed.observation_space.shape == (30,)
    venv = VecErrorIntegral(base, dt=0.01, limit=1.0)
    assert venv.observation_space.shape == (27,)
    venv.seed(0)
    obs = venv.reset()
    np.testing.assert_allclose(obs[:, 24:], obs[:, :3] * 0.01, rtol=1e-6)
    total = obs[:, 24:].astype(np.float64).copy()
    for k in range(5):  # the 5th step ends the 0.05 s episodes
        o, _, dones, infos = venv.step(np.zeros((2, 4), np.float32))
        if k < 4:
            total += o[:, :3] * 0.01
            np.testing.assert_allclose(o[:, 24:], total, rtol=1e-4, atol=1e-7)
    assert dones.all()
    for i in range(2):
        last = infos[i]["terminal_observation"]
        assert last.shape == (27,)
        np.testing.assert_allclose(last[24:], total[i] + last[:3] * 0.01, rtol=1e-4, atol=1e-7)
    # after the autoreset the integral starts again from the new episode's first observation
    np.testing.assert_allclose(o[:, 24:], o[:, :3] * 0.01, rtol=1e-6)


def test_a_policy_trained_with_memory_records_it_and_flies_with_it(tmp_path, hyperparams):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("yaml")
    from quadsmc.rl import benchmark
    from quadsmc.rl.train import train

    hp = hyperparams(
        "n_envs: 4",
        "policy: 'MlpPolicy'",
        "n_steps: 256",
        "batch_size: 256",
        "vec_env_wrapper:\n    - quadsmc.rl.memory.VecErrorIntegral: {limit: 0.5, frame: heading}",
        "normalize: \"{'norm_obs': True, 'norm_reward': True}\"",
    )
    train(
        "ppo",
        "hover",
        str(tmp_path / "p"),
        timesteps=1024,
        seed=0,
        hyperparams=hp,
        eval_every=512,
        max_minutes=None,
        verbose=False,
    )
    rec = json.loads((tmp_path / "p" / "training.json").read_text())
    assert rec["error_integral"] == {"dt": 0.01, "limit": 0.5, "frame": "heading"}
    assert len(json.loads((tmp_path / "p" / "normalize.json").read_text())["mean"]) == 27
    policy = benchmark.LearnedPolicy.load(tmp_path / "p")
    assert policy.memory is not None and policy.memory.config() == rec["error_integral"]
    a = benchmark.rollout(policy, {"scenario": "hover", "episode_seconds": 0.5}, seed=0)
    b = benchmark.rollout(policy, {"scenario": "hover", "episode_seconds": 0.5}, seed=0)
    # reset() restarts the memory: the same flight twice, bit for bit
    assert a["final_position_error"] == b["final_position_error"]


def test_an_unknown_vec_env_wrapper_is_named(tmp_path, hyperparams):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("yaml")
    from quadsmc.rl.train import train

    hp = hyperparams("policy: 'MlpPolicy'", "vec_env_wrapper: quadsmc.rl.memory.Nope")
    with pytest.raises(ValueError, match=r"quadsmc\.rl\.memory\.Nope"):
        train(
            "ppo",
            "hover",
            str(tmp_path / "p"),
            timesteps=64,
            n_envs=2,
            hyperparams=hp,
            max_minutes=None,
            verbose=False,
        )


def test_the_docstring_examples_of_memory_and_train_hold():
    import doctest

    import quadsmc.rl.memory
    import quadsmc.rl.train

    for module in (quadsmc.rl.memory, quadsmc.rl.train):
        result = doctest.testmod(module)
        assert result.attempted > 0 and result.failed == 0, (module.__name__, result)
