"""``tune``'s options are the core's ``TuneOptions``: ``ground`` and ``bound`` from Python and the
command line, with the core's errors."""

from __future__ import annotations

import json

import pytest

from quadsmc.cli import main
from quadsmc.control import tuning

SMALL = {"particles": 4, "iterations": 2, "duration": 0.5, "progress": False}


def test_bound_and_ground_reach_the_problem():
    r = tuning.tune("smc", "hover", bound={"k": (0.0, 5.0)}, ground=True, **SMALL)
    assert all(0.0 <= v <= 5.0 for v in r["gains"]["k"])
    assert r["problem"]["sim"]["plant"]["ground"] is True
    assert all(b == [0.0, 5.0] for b in r["pso"]["bounds"][6:])
    default = tuning.tune("smc", "hover", **SMALL)
    assert default["problem"]["sim"]["plant"]["ground"] is False
    assert all(b == [0.0, 500.0] for b in default["pso"]["bounds"])


def test_bad_bounds_are_errors():
    with pytest.raises(ValueError, match="`q`"):
        tuning.tune("smc", "hover", bound={"q": (0.0, 1.0)}, **SMALL)
    with pytest.raises(TypeError, match="bound"):
        tuning.tune("smc", "hover", bound={"k": 3.0}, **SMALL)


def test_cli_takes_bound_and_ground(tmp_path, capsys):
    report = tmp_path / "r.json"
    assert main(["tune", "--controller", "smc", "--particles", "4", "--iterations", "2",
                 "--duration", "0.5", "--bound", "lambda=1:50", "--ground", "--upper", "20",
                 "--report", str(report), "--quiet"]) == 0
    r = json.loads(report.read_text())
    assert r["problem"]["sim"]["plant"]["ground"] is True
    assert r["pso"]["bounds"][:6] == [[1.0, 50.0]] * 6
    assert r["pso"]["bounds"][6:] == [[0.0, 20.0]] * 6
    assert main(["tune", "--bound", "lambda=1", "--quiet"]) != 0
    assert "--bound expects NAME=LO:HI" in capsys.readouterr().err


def test_method_from_python_and_cli(tmp_path):
    """`method` reaches the core: a cold-start method searches differently from the paper's
    PSO on the same seed and budget, and the report says which method ran and what the best
    gains ask of the rotors; a bad name is a ValueError listing the names."""
    common = dict(particles=6, iterations=2, seed=1, duration=2.0, progress=False)
    paper = tuning.tune("ssf-smc", "hover", **common)
    auto = tuning.tune("ssf-smc", "hover", method="auto", **common)
    assert paper["method"] == "paper" and auto["method"] == "auto"
    assert auto["best_position"] != paper["best_position"]
    for rep in (paper, auto):
        d = rep["demand"]
        assert len(d["rotor_rms"]) == 4
        assert all(d["rotor_peak"] >= rms > 0.0 for rms in d["rotor_rms"])
        assert 0.0 <= d["saturation_share"] <= 1.0
    with pytest.raises(ValueError, match="log-pso"):
        tuning.tune("ssf-smc", "hover", method="annealing", **common)
    out = tmp_path / "g.json"
    assert main(["tune", "--controller", "ssf-smc", "--particles", "4", "--iterations", "1",
                 "--method", "log-pso", "--out", str(out), "--quiet"]) == 0


def test_vehicle_actuator_and_scenario_set_from_python_and_cli(tmp_path):
    """`omega_max`, `motor_time_constant`, `params`, `extra_scenarios` and `cascade` reach the
    problem; the rotor actuator defaults to the rotor cascade; bad values name the option."""
    r = tuning.tune("ssf-smc", "hover", actuator="rotor_speeds", omega_max=550.0,
                    motor_time_constant=0.02, params={"m": 0.8},
                    extra_scenarios=["circle"], **SMALL)
    sim = r["problem"]["sim"]
    assert sim["actuator"]["mode"] == "rotor_speeds"
    assert sim["actuator"]["omega_max"] == 550.0
    assert sim["actuator"]["motor_time_constant"] == 0.02
    assert sim["nominal"]["m"] == 0.8
    assert [s["name"] for s in r["problem"]["extra_scenarios"]] == ["circle"]
    assert r["problem"]["cascade"]["tilt_limit"] == pytest.approx(0.6)
    assert r["demand"]["omega_max"] == 550.0
    assert r["demand"]["rotor_peak"] <= 550.0 + 1e-9
    paper = tuning.tune("ssf-smc", "hover", actuator="rotor_speeds", cascade="paper", **SMALL)
    assert paper["problem"]["cascade"]["tilt_limit"] is None
    with pytest.raises(ValueError, match="extra_scenarios"):
        tuning.tune("smc", "hover", extra_scenarios=["nowhere"], **SMALL)
    with pytest.raises(ValueError, match="omega_max"):
        tuning.tune("smc", "hover", omega_max=-3.0, **SMALL)
    with pytest.raises(ValueError, match="cascade"):
        tuning.tune("smc", "hover", cascade="sideways", **SMALL)

    report = tmp_path / "r.json"
    assert main(["tune", "--controller", "smc", "--particles", "4", "--iterations", "2",
                 "--duration", "0.5", "--actuator", "rotor_speeds", "--omega-max", "500",
                 "--motor-lag", "0.01", "--param", "m=0.7", "--extra-scenario", "paper",
                 "--report", str(report), "--quiet"]) == 0
    r = json.loads(report.read_text())
    assert r["problem"]["sim"]["actuator"]["omega_max"] == 500.0
    assert r["problem"]["sim"]["nominal"]["m"] == 0.7
    assert len(r["problem"]["extra_scenarios"]) == 7
