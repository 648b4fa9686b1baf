"""Vehicles from Python: ``vehicle=`` on the env, the vector env, the flights and the tuner; the
env's scaling follows the vehicle; ``gains="rotors"`` is the flown vehicle's; bad vehicles are
refused naming the field; the CLI flies and benchmarks a vehicle."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import quadsmc
from quadsmc import _core
from quadsmc.cli import main

ROOT = Path(__file__).resolve().parents[2]
IRIS = ROOT / "env" / "vehicles" / "iris.toml"


def test_env_takes_a_vehicle_and_scales_to_it():
    env = gym.make("QuadSMC-v0", vehicle="crazyflie", backend="analytic")
    config = env.unwrapped.config
    assert config.vehicle == "crazyflie"
    assert config.omega_max == 2500.0
    # Hover: sqrt(m g / 4 b) of the Crazyflie, in the [0, omega_max] box.
    hover = np.sqrt(0.03 * 9.806 / (4 * 2.3e-8))
    np.testing.assert_allclose(env.unwrapped.hover_action, 2 * hover / 2500.0 - 1, rtol=1e-6)
    env.reset(seed=0)
    for _ in range(50):
        obs, _, terminated, truncated, _ = env.step(env.unwrapped.hover_action)
        assert not (terminated or truncated)
    assert obs.shape == (24,) and np.all(np.isfinite(obs))
    # The default is the paper's vehicle.
    assert gym.make("QuadSMC-v0").unwrapped.config.vehicle == "paper"


def test_vector_env_rows_are_the_single_env_with_a_vehicle():
    kw = dict(vehicle="iris", backend="analytic")
    venv = quadsmc.QuadSMCVectorEnv(num_envs=2, **kw)
    single = gym.make("QuadSMC-v0", **kw)
    obs, _ = venv.reset(seed=5)
    one, _ = single.reset(seed=5)
    np.testing.assert_array_equal(obs[0], one)
    a = np.tile(single.unwrapped.hover_action, (2, 1)).astype(np.float32)
    for _ in range(20):
        obs, *_ = venv.step(a)
        one, *_ = single.step(a[0])
    np.testing.assert_array_equal(obs[0], one)


def test_config_with_a_vehicle_round_trips():
    config = _core.EnvConfig("hover", vehicle="crazyflie")
    again = _core.EnvConfig.from_json(config.to_json())
    assert again == config and again.vehicle == "crazyflie"
    assert pickle.loads(pickle.dumps(config)) == config


def test_rotor_gains_are_the_vehicles_and_fly_it():
    flights = {}
    for vehicle in ("crazyflie", "iris"):
        f = quadsmc.fly("circle_disturbed", controller="ssf-smc", gains="rotors",
                        actuator="rotor_speeds", vehicle=vehicle, ground=False)
        assert f.stop is None, (vehicle, f.stop)
        flights[vehicle] = f
    # Another vehicle's gains are other gains.
    paper = quadsmc.fly("circle_disturbed", controller="ssf-smc", gains="rotors",
                        actuator="rotor_speeds", ground=False)
    assert paper.metrics["cf1"] != flights["crazyflie"].metrics["cf1"]


def test_a_vehicle_file_flies_like_its_preset(tmp_path):
    path = tmp_path / "my_iris.toml"
    path.write_text(IRIS.read_text())
    a = quadsmc.fly("hover", controller="pid", actuator="rotor_speeds", vehicle=str(path),
                    duration=2.0)
    b = quadsmc.fly("hover", controller="pid", actuator="rotor_speeds", vehicle="iris",
                    duration=2.0)
    assert a.metrics == b.metrics
    # A custom vehicle has no shipped rotor gains: the error says what to do.
    with pytest.raises(ValueError, match=r"custom.*tune"):
        quadsmc.fly("hover", controller="msmc", gains="rotors", actuator="rotor_speeds",
                    vehicle=str(path))


@pytest.mark.parametrize("vehicle, match", [
    ("zeppelin", "unknown vehicle.*zeppelin.*crazyflie"),
    ("missing.toml", "missing.toml"),
    ({"name": "x"}, "vehicle.*missing field"),
    (3, "vehicle"),
])
def test_bad_vehicles_are_refused_naming_it(vehicle, match):
    with pytest.raises((ValueError, TypeError), match=match):
        _core.EnvConfig("hover", vehicle=vehicle)


def test_bad_vehicle_fields_are_named(tmp_path):
    text = IRIS.read_text()
    for old, new, field in [
        ("mass = 1.535", "mass = -1.535", "vehicle.mass"),
        ("inertia = [0.029125", "inertia = [nan", "vehicle.inertia[0]"),
        ("omega_max = 1100.0", "omega_max = 700.0", "vehicle.motor.omega_max"),
        ('spin = "cw"', 'spin = "ccw"', "vehicle.rotors"),
    ]:
        path = tmp_path / "bad.toml"
        path.write_text(text.replace(old, new))
        with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
            _core.EnvConfig("hover", vehicle=str(path))


def test_tune_takes_a_vehicle_and_initial_gains():
    start = ROOT / "controllers" / "presets" / "rotors" / "crazyflie" / "msmc.json"
    r = quadsmc.tuning.tune("msmc", "hover", vehicle="crazyflie", actuator="rotor_speeds",
                            method="auto", particles=4, iterations=6, duration=2.0,
                            initial_gains=str(start))
    assert np.isfinite(r["best_cost"])
    # A budget below one CMA-ES generation is refused, not a run that ends with nothing.
    with pytest.raises(ValueError, match=r"iterations.*less than one"):
        quadsmc.tuning.tune("msmc", "hover", method="auto", particles=4, iterations=2)
    with pytest.raises(ValueError, match="initial_gains"):
        quadsmc.tuning.tune("msmc", "hover", initial_gains=str(start), warm_start=True,
                            particles=2, iterations=1)


def test_cli_flies_and_benchmarks_a_vehicle(tmp_path, capsys):
    assert main(["fly", "--vehicle", "crazyflie", "--controller", "msmc", "--gains", "rotors",
                 "--actuator", "rotor_speeds", "--duration", "1"]) == 0
    out = tmp_path / "bm"
    assert main(["benchmark", "--vehicle", "iris", "--quick", "--quiet",
                 "--out", str(out)]) == 0
    doc = json.loads((out / "benchmark.json").read_text())
    assert doc["settings"]["vehicle"] == "iris"
    names = [c["name"] for c in doc["contenders"]]
    # The shipped policies are the paper vehicle's: not flown on another.
    assert not any(n.startswith("ppo") for n in names)
    assert any("tuned rotors" in n for n in names)
    assert main(["fly", "--vehicle", "zeppelin", "--duration", "1"]) != 0
    assert "zeppelin" in capsys.readouterr().err


def test_hover_centred_puts_the_hover_at_zero():
    for mode in ("rotor_speeds", "wrench", "attitude"):
        env = gym.make("QuadSMC-v0", vehicle="iris", action_mode=mode, hover_centred=True,
                       backend="analytic")
        np.testing.assert_allclose(env.unwrapped.hover_action[0], 0.0, atol=1e-6)
        env.reset(seed=1)
        for _ in range(20):
            obs, _, terminated, _, _ = env.step(np.zeros(4, dtype=np.float32))
            assert not terminated
        # Held at zero the vehicle hovers where it started: barely moving.
        assert np.all(np.abs(obs[3:6]) < 0.5), obs[3:6]
    with pytest.raises(TypeError, match="hover_centred"):
        _core.EnvConfig("hover", hover_centred=1)


def test_a_scenario_file_names_its_vehicle(tmp_path):
    spec = json.loads(quadsmc.scenario_json("hover"))
    spec.update(name="cf_hover", duration=2.0, vehicle="crazyflie")
    path = tmp_path / "cf_hover.json"
    path.write_text(json.dumps(spec))
    assert _core.EnvConfig(str(path)).vehicle == "crazyflie"
    # The options' vehicle wins over the scenario's.
    assert _core.EnvConfig(str(path), vehicle="iris").vehicle == "iris"
    spec["vehicle"] = "blimp"
    path.write_text(json.dumps(spec))
    with pytest.raises(ValueError, match="blimp"):
        _core.EnvConfig(str(path))
