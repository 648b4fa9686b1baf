"""The residual action mode from Python, seed sets (``quadsmc train --seeds``) and the
benchmark's aggregates over them."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import quadsmc
from quadsmc.rl import benchmark


class _Zero:
    """The policy that never corrects the base controller."""

    action_mode = "residual"
    control_hz = 100.0

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(4, dtype=np.float32)


@pytest.mark.parametrize("scenario", ["hover", "circle_disturbed", "noise", "param_minus"])
def test_a_zero_correction_flies_the_base_controller_of_the_runner_bit_for_bit(scenario):
    env = quadsmc._core.Env(quadsmc.make_config(scenario, action_mode="residual"))
    env.set_recording(True)
    env.reset(0)
    truncated = False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(np.zeros(4, dtype=np.float32))
        assert not terminated
    flight = quadsmc.fly(scenario, controller="ssf-smc", gains="rotors",
                         actuator="rotor_speeds", record_every=1)
    # Each physics step's rotor speeds, the whole flight's input: bit for bit.
    assert np.array_equal(env.recording()["rotor_speeds"], flight.rotor_speeds)
    # The benchmark's two paths score it alike (they sample the errors one step apart).
    env_row = benchmark.rollout(_Zero(), {"scenario": scenario}, seed=0)
    runner = benchmark.fly_runner("ssf-smc", {"scenario": scenario}, gains="rotors",
                                  actuator="rotor_speeds", seed=0)
    assert env_row["final_position_error"] == pytest.approx(
        runner["final_position_error"], abs=2e-3)
    # CF1 (step-response terms) is the benchmark's on hover only; CF2 on every scenario.
    for key in ("cf1", "cf2") if scenario == "hover" else ("cf2",):
        assert env_row["metrics"][key] == pytest.approx(runner["metrics"][key], rel=0.01), key


def test_the_residual_mode_passes_the_gymnasium_and_sb3_checkers():
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make("QuadSMC-v0", action_mode="residual",
                       residual={"controller": "msmc", "bound": 0.2}).unwrapped)
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(gym.make("QuadSMC-v0", action_mode="residual"))


def test_the_correction_is_bounded_by_the_documented_fraction():
    plain = gym.make("QuadSMC-v0", action_mode="residual", residual={"bound": 0.05},
                     omega_max=400.0, motor_time_constant=0.0,
                     scenario={"name": "at_setpoint", "initial_position": [1.0, 2.0, 2.0],
                               "initial_yaw": 5.0, "duration": 1.0,
                               "reference": {"x": {"type": "constant", "value": 1.0},
                                             "y": {"type": "constant", "value": 2.0},
                                             "z": {"type": "constant", "value": 2.0},
                                             "yaw": {"type": "constant", "value": 5.0}}})
    native = plain.unwrapped.native
    native.set_recording(True)

    def first_thrust(a0: float) -> float:
        native.reset(0)
        native.step(np.array([a0, 0, 0, 0], dtype=np.float32))
        return float(native.recording()["wrench"][0, 0])

    p = quadsmc.make_config().params
    half_range = 2 * p["b"] * 400.0**2  # U1 spans [0, 4 b ω_max²]
    delta = first_thrust(1.0) - first_thrust(0.0)
    assert delta == pytest.approx(0.05 * half_range, rel=1e-9)
    assert first_thrust(3.0) == first_thrust(1.0)  # clipped to the box


@pytest.mark.parametrize("bad, match", [
    ({"action_mode": "wrench", "residual": {}}, "residual"),
    ({"action_mode": "residual", "residual": {"bound": 0}}, "residual.bound"),
    ({"action_mode": "residual", "residual": {"controller": "lqr"}}, "residual.controller"),
    ({"action_mode": "residual", "residual": {"gains": "nope"}}, "residual.gains"),
    ({"action_mode": "residual", "residual": {"base": "msmc"}}, "base"),
])
def test_bad_residual_settings_name_the_field(bad, match):
    with pytest.raises((ValueError, TypeError), match=match):
        gym.make("QuadSMC-v0", **bad)


def test_a_seed_set_trains_resumes_and_is_aggregated_by_the_benchmark(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from quadsmc.cli import main

    out = tmp_path / "residual"
    args = ["train", "--seeds", "0-1", "--action-mode", "residual", "--task", "hover",
            "--timesteps", "2048", "--n-envs", "2", "--eval-every", "2048", "--quiet",
            "--env-kwargs", "residual:{'controller': 'msmc'}", "--out", str(out)]
    assert main(args) == 0
    for s in (0, 1):
        rec = json.loads((out / f"seed_{s}" / "training.json").read_text())
        assert rec["seed"] == s and rec["action_mode"] == "residual"
        assert rec["env_kwargs"]["residual"] == {"controller": "msmc"}
    capsys.readouterr()
    assert main([*args[:-2], "--out", str(out)]) == 0  # finished seeds are not retrained
    assert capsys.readouterr().out.count("not retrained") == 2

    doc = benchmark.run(tmp_path / "bm", policies=[("res", str(out))], n_random=1,
                        rates=(1000.0,), scenarios=["hover", "circle_disturbed"],
                        verbose=False, plots=False)
    names = [c["name"] for c in doc["contenders"]]
    assert "res seed 0" in names and "res seed 1" in names
    agg = {a["name"]: a for a in doc["aggregates"]}
    res = agg["res"]
    assert res["runs"] == 2 and res["seeds"] == [0, 1] and res["kind"] == "residual"
    assert res["paper_crash"]["tasks"] == 2 and len(res["paper_crash"]["ci"]) == 2
    # The base is the MSMC the policies were trained over, at 1 kHz on the rotors.
    assert res["tracking_cf2_over_base"]["base"] == "msmc tuned rotors 1000Hz"
    assert res["tracking_position_mse_over_base"]["base"] == "msmc tuned rotors 1000Hz"
    assert res["tracking_position_mse"]["tasks"] == 1  # circle_disturbed
    assert agg["msmc tuned rotors 1000Hz"]["runs"] == 1
    text = (tmp_path / "bm" / "benchmark.md").read_text()
    assert "## Learned contenders over their seeds" in text and "| res | 2 |" in text


@pytest.mark.parametrize("text, match", [
    ("4-2", "empty"), ("0,0", "twice"), ("a", "integer|expected"), ("0-", "expected"),
    ("0-1000", "at most"),
])
def test_bad_seed_lists_are_usage_errors(text, match, capsys):
    from quadsmc.cli import main

    with pytest.raises(SystemExit):
        main(["train", "--seeds", text, "--out", "unused"])
    assert "--seeds" in capsys.readouterr().err


def test_median_run_is_the_median_seed_by_validation(tmp_path):
    for seed, v in [(0, 0.3), (1, 0.01), (2, 0.2), (3, None), (4, 0.05)]:
        d = tmp_path / f"seed_{seed}"
        d.mkdir()
        (d / "training.json").write_text(json.dumps({"kept": {"validation_error": v}}))
    (tmp_path / "seed_x").mkdir()  # not a seed: ignored
    # 0.01 (1), 0.05 (4), 0.2 (2), 0.3 (0), none (3, last): the middle one is seed 2.
    assert benchmark.median_run(tmp_path) == tmp_path / "seed_2"
    single = tmp_path / "seed_1"
    assert benchmark.median_run(single) == single  # a run is its own representative
