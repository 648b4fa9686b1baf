"""Bad input raises ValueError/TypeError naming the problem; nothing panics or hangs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import quadsmc
from quadsmc import QuadSMCEnv, QuadSMCVectorEnv, _core


@pytest.fixture
def env():
    e = QuadSMCEnv(episode_seconds=0.05)
    e.reset(seed=0)
    return e


@pytest.mark.parametrize(
    "action, match",
    [
        (np.zeros(3, np.float32), r"shape \(3,\), expected \(4,\)"),
        (np.zeros(5), r"shape \(5,\)"),
        (np.zeros((1, 4), np.float32), r"shape \(1, 4\), expected \(4,\)"),
        (np.zeros((2, 2)), r"shape \(2, 2\)"),
        ([0.1, 0.2], r"shape \(2,\)"),
        (0.5, r"shape \(\)"),
    ],
)
def test_wrong_action_shape(env, action, match):
    with pytest.raises(ValueError, match=match):
        env.step(action)


@pytest.mark.parametrize(
    "action, match",
    [
        (np.zeros(4, np.int64), "dtype int64"),
        (np.zeros(4, bool), "dtype bool"),
        (np.zeros(4, np.complex128), "dtype complex128"),
        (np.array(["a", "b", "c", "d"]), "dtype <U1"),
        (["a", "b", "c", "d"], "real numbers"),
        (None, "real numbers"),
        ({"a": 1}, "real numbers"),
    ],
)
def test_wrong_action_dtype(env, action, match):
    with pytest.raises(TypeError, match=match):
        env.step(action)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_non_finite_action(env, bad, dtype):
    a = np.zeros(4, dtype)
    a[2] = bad
    with pytest.raises(ValueError, match=r"action\[2\] is not finite"):
        env.step(a)
    # The env is untouched: a good action still works.
    env.step(np.zeros(4, dtype))


def test_accepted_action_forms(env):
    env.step([0.1, 0.1, 0.1, 0.1])
    env.step((0, 0, 0, 0))
    env.step(np.zeros(4, np.float16))
    env.step(np.zeros(8)[::2])  # non-contiguous
    env.step(np.float32(0.2) * np.ones(4, np.float32))


def test_out_of_range_actions_are_clipped_not_rejected():
    e1, e2 = QuadSMCEnv(), QuadSMCEnv()
    e1.reset(seed=0)
    e2.reset(seed=0)
    o1, r1, *_ = e1.step(np.array([5.0, -7.0, 1.0, 3.0]))
    o2, r2, *_ = e2.step(np.array([1.0, -1.0, 1.0, 1.0]))
    assert o1.tobytes() == o2.tobytes() and r1 == r2


def test_step_before_reset():
    e = QuadSMCEnv()
    with pytest.raises(ValueError, match=r"before reset"):
        e.step(np.zeros(4, np.float32))
    native = _core.Env(quadsmc.make_config())
    with pytest.raises(ValueError, match=r"before reset"):
        native.step(np.zeros(4, np.float32))


def test_step_after_the_end():
    e = QuadSMCEnv(episode_seconds=0.02)
    e.reset(seed=0)
    e.step(e.hover_action)
    *_, trunc, info = e.step(e.hover_action)
    assert trunc and info["end_reason"] == "time_limit"
    with pytest.raises(ValueError, match=r"after the episode ended \(time_limit\); call reset"):
        e.step(e.hover_action)
    e.reset()
    e.step(e.hover_action)


def test_gymnasium_order_enforcing():
    e = gym.make("QuadSMC-v0")
    with pytest.raises(gym.error.ResetNeeded):
        e.step(np.zeros(4, np.float32))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"scenario": "hovr"}, r"unknown scenario .*`hovr`.*hover"),
        ({"scenario": "missing.json"}, r"cannot read `missing.json`"),
        ({"action_mode": "thrust"}, r"unknown action mode `thrust`.*rotor_speeds, wrench"),
        ({"backend": "mujoco"}, r"unknown backend `mujoco`.*rapier, analytic"),
        ({"control_hz": 0}, r"control_hz.*> 0"),
        ({"control_hz": 300}, r"whole multiple"),
        ({"physics_hz": -1}, r"physics_hz"),
        ({"physics_hz": float("nan")}, r"physics_hz.*finite"),
        ({"episode_seconds": -2.0}, r"episode_seconds"),
        ({"params": {"m": -1.0}}, r"params\.m.*> 0"),
        ({"params": {"mass": 1.0}}, r"unknown parameter `mass`"),
        ({"params": {"ix": float("inf")}}, r"params\.ix.*finite"),
        ({"plant_params": {"mass": 1.0}}, r"plant_params.*unknown parameter `mass`"),
        ({"plant_params": {"m": -1.0}}, r"params\.m"),
        ({"randomize": 1.5}, r"randomize"),
        ({"randomize": -0.1}, r"randomize"),
        ({"noise": "loud"}, r"unknown noise `loud`"),
        ({"noise": {"power": -1, "sample_time": 0.1}}, r"noise\.power"),
        ({"noise": {"power": 0.1}}, r"invalid value for `noise`.*sample_time"),
        ({"noise": {"power": 0.1, "sample_time": 0.1, "colour": 1}}, r"unknown field `colour`"),
        ({"reward": {"positon": 1.0}}, r"invalid value for `reward`.*unknown field `positon`"),
        ({"reward": {"crash": -1.0}}, r"reward\.crash"),
        ({"reward": {"precision_scale": 0.0}}, r"reward\.precision_scale.*> 0"),
        ({"reward": {"crash": float("nan")}}, r"`reward\.crash`: must be finite, got NaN"),
        ({"noise": {"power": float("inf"), "sample_time": 1.0}}, r"`noise\.power`"),
        ({"termination": {"altitude": [5.0, 1.0]}}, r"termination\.altitude"),
        ({"omega_max": 0.0}, r"omega_max"),
        ({"motor_time_constant": -0.1}, r"motor_time_constant"),
        ({"render_mode": "ascii"}, r"unknown render_mode 'ascii'"),
        ({"scenario": {"name": "x"}}, r"reference"),
    ],
)
def test_bad_config_is_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        QuadSMCEnv(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"control_hz": "fast"},
        {"params": {"m": "heavy"}},
        {"params": [1, 2]},
        {"scenario": 42},
        {"reward": [1.0]},
        {"ground": "yes"},
        {"unknown_option": 1},
    ],
)
def test_bad_config_type_is_type_error(kwargs):
    with pytest.raises(TypeError):
        QuadSMCEnv(**kwargs)


def test_scenario_file_errors_name_the_field(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"name": "x", "reference": {"x": {"type": "constant", "value": 0}}}')
    with pytest.raises(ValueError, match=r"bad\.json.*missing field"):
        QuadSMCEnv(scenario=p)
    p = tmp_path / "bad.toml"
    p.write_text('name = "x"\nduration = -1\n[reference]\nx = {type = "constant", value = 0}\n'
                 'y = {type = "constant", value = 0}\nz = {type = "constant", value = 1}\n'
                 'yaw = {type = "constant", value = 0}\n')
    with pytest.raises(ValueError, match=r"duration"):
        QuadSMCEnv(scenario=str(p))


def test_scenario_file_and_dict_work(tmp_path):
    import json

    text = quadsmc.scenario_json("hover")
    p = tmp_path / "mine.json"
    p.write_text(text)
    a = QuadSMCEnv(scenario=p)
    b = QuadSMCEnv(scenario=json.loads(text))
    c = QuadSMCEnv(scenario="hover")
    oa, ob, oc = a.reset(seed=1)[0], b.reset(seed=1)[0], c.reset(seed=1)[0]
    assert oa.tobytes() == ob.tobytes() == oc.tobytes()


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, "7"])
def test_bad_seed(seed):
    e = QuadSMCEnv()
    with pytest.raises((ValueError, TypeError)):
        e.reset(seed=seed)
    # A negative or too large seed is a ValueError, a float or a string a TypeError; both name
    # `seed` (the one seed check, the binding's bridge).
    with pytest.raises(ValueError if isinstance(seed, int) else TypeError, match="`seed`"):
        e.native.reset(seed)


def test_vector_bad_input():
    v = QuadSMCVectorEnv(num_envs=3)
    with pytest.raises(ValueError, match="before reset"):
        v.step(np.zeros((3, 4), np.float32))
    v.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4,\), expected \(3, 4\)"):
        v.step(np.zeros(4, np.float32))
    with pytest.raises(ValueError, match=r"shape \(2, 4\), expected \(3, 4\)"):
        v.step(np.zeros((2, 4), np.float32))
    with pytest.raises(TypeError, match="dtype int32"):
        v.step(np.zeros((3, 4), np.int32))
    a = np.zeros((3, 4))
    a[1, 3] = np.nan
    with pytest.raises(ValueError, match=r"action\[1, 3\] is not finite"):
        v.step(a)
    v.step(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="num_envs"):
        QuadSMCVectorEnv(num_envs=0)
    with pytest.raises(TypeError, match="num_envs"):
        QuadSMCVectorEnv(num_envs=2.5)
    with pytest.raises(ValueError, match=r"num_envs must be <= 65536"):
        QuadSMCVectorEnv(num_envs=10**9)
    with pytest.raises(ValueError, match="num_threads"):
        QuadSMCVectorEnv(num_envs=2, num_threads=0)
    with pytest.raises(ValueError, match="got 2 seeds for 3 envs"):
        v.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="index 5 out of range"):
        v.state(5)
    with pytest.raises(ValueError, match="renders only render_mode='rgb_array'"):
        QuadSMCVectorEnv(num_envs=2, render_mode="human")
    with pytest.raises(ValueError, match="unknown scenario"):
        gym.make_vec("QuadSMC-v0", num_envs=2, scenario="nope")


def test_flights_too_long_to_record_are_refused():
    # A failed allocation would abort the interpreter: such flights are refused up front.
    too_long = r"1\.000e12 physics steps, more than the 5e7 a flight can record"
    with pytest.raises(ValueError, match=too_long):
        quadsmc.fly("hover", duration=1e9)
    with pytest.raises(ValueError, match="record_every"):
        quadsmc.fly("hover", duration=2e4, record_every=1)
    with pytest.raises(ValueError, match="duration"):
        quadsmc.fly_batch([{"scenario": "hover", "duration": 1e9}])
    with pytest.raises(ValueError, match="duration"):
        quadsmc.control.tuning.tune(duration=1e9, progress=False)
