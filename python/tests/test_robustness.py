"""The robustness benchmark (``quadsmc robustness``, docs/ROBUSTNESS.md): its output, its crash
accounting, and the issue's requirement that every contender flies light turbulence."""

from __future__ import annotations

import importlib.util
import json

import pytest

from quadsmc.cli import main
from quadsmc.paper import robustness
from quadsmc.rl.benchmark import SHIPPED, shipped_present

HAS_RL = all(importlib.util.find_spec(m) is not None
             for m in ("stable_baselines3", "torch", "yaml"))
SHIPPED_PRESENT = [n for n in SHIPPED if shipped_present(n)]


def test_the_grid_is_the_issues():
    conds = {c.id: c for c in robustness.conditions()}
    assert list(conds) == ["calm", *(f"{m}_{lvl}" for m in ("constant", "sine", "gust", "dryden")
                                    for lvl in ("low", "medium", "high"))]
    assert conds["calm"].wind is None
    assert [conds[f"constant_{lvl}"].wind["velocity"][0] for lvl in robustness.LEVELS] == [
        2.0, 5.0, 8.0]
    assert [conds[f"sine_{lvl}"].wind["amplitude"][0] for lvl in robustness.LEVELS] == [
        1.0, 2.5, 4.0]
    assert conds["sine_low"].wind["period"][0] == 5.0
    assert [conds[f"gust_{lvl}"].wind["amplitude"][0] for lvl in robustness.LEVELS] == [
        3.0, 6.0, 9.0]
    assert (conds["gust_low"].wind["start"], conds["gust_low"].wind["duration"]) == (8.0, 2.0)
    assert [conds[f"dryden_{lvl}"].wind["intensity"] for lvl in robustness.LEVELS] == [
        "light", "moderate", "severe"]
    assert [c.id for c in conds.values() if c.stochastic] == [
        "dryden_low", "dryden_medium", "dryden_high"]
    assert robustness.select(list(conds), ["gust_*", "calm"], "condition") == [
        "calm", "gust_low", "gust_medium", "gust_high"]
    with pytest.raises(ValueError, match="no condition matches 'nope'"):
        robustness.select(list(conds), ["nope"], "condition")


def test_condition():
    c = robustness.condition("storm", {"model": "constant", "velocity": [80, 0, 0]})
    assert c.wind == {"model": "constant", "velocity": [80, 0, 0]} and not c.stochastic
    assert c.model == "constant" and c.level is None
    d = robustness.condition("t", "severe")
    assert d.stochastic and d.wind == {"model": "dryden", "intensity": "severe"}
    assert robustness.condition("still", "off").wind is None
    with pytest.raises(ValueError, match="wind"):
        robustness.condition("x", {"model": "constant", "velocity": [101, 0, 0]})
    with pytest.raises(ValueError, match="wind"):
        robustness.condition("x", "gale")
    with pytest.raises(ValueError):
        robustness.condition(" ", None)


def test_the_quick_variant_writes_the_documented_files(tmp_path):
    out = tmp_path / "r"
    rc = main(["robustness", "--quick", "--no-policies", "--quiet", "--contenders", "msmc,pid,ppo",
               "--conditions", "calm,dryden_low", "--seeds", "2", "--out", str(out)])
    assert rc == 0
    doc = json.loads((out / "robustness.json").read_text())
    assert doc["schema"] == "quadsmc-robustness/1"
    assert doc["settings"]["aero"] == "full" and doc["settings"]["tasks"] == ["circle", "hover"]
    assert "one flight" in doc["settings"]["seeds_note"]
    assert "--no-policies" in doc["settings"]["policies_skipped"]
    assert [c["id"] for c in doc["contenders"]] == ["msmc", "pid"]
    msmc = doc["contenders"][0]
    assert (msmc["gains"], msmc["action_mode"], msmc["control_hz"]) == (
        "rotors", "rotor_speeds", 100.0)
    assert {c["id"]: c["seeds"] for c in doc["conditions"]} == {"calm": [0], "dryden_low": [0, 1]}
    # 2 contenders × 2 tasks × (1 calm + 2 Dryden seeds)
    assert len(doc["flights"]) == 12
    for f in doc["flights"]:
        assert set(f) == {"contender", "task", "condition", "seed", "crashed", "end_reason",
                          "time_flown", "cf2", "final_position_error"}
    assert len(doc["summary"]) == 8
    for s in doc["summary"]:
        assert s["n"] == (2 if s["condition"] == "dryden_low" else 1)
        assert s["crash_rate"] == s["crashes"] / s["n"]
        assert {"mean_cf2", "mean_final_position_error", "completed", "end_reasons"} <= set(s)
    md = (out / "robustness.md").read_text()
    assert "## circle: CF2" in md and "## hover: final position error" in md
    assert "| msmc |" in md and "dryden low" in md
    if importlib.util.find_spec("matplotlib") is not None:
        assert (out / "robustness.png").stat().st_size > 10_000


def test_a_wind_no_one_survives_is_counted_as_crashes(tmp_path):
    # 80 m/s (the models allow up to 100): ~400 N of drag on a 0.65 kg vehicle.
    storm = robustness.condition("storm", {"model": "constant", "velocity": [80, 0, 0]})
    who = ["smc", "msmc", "pid", "se3"] + (SHIPPED_PRESENT[:1] if HAS_RL else [])
    doc = robustness.run(tmp_path, contenders_=who, conditions_=["calm"],
                         extra_conditions=[storm], tasks=["hover"], seeds=1, figure=False,
                         progress=False)
    summ = {(s["contender"], s["condition"]): s for s in doc["summary"]}
    for w in who:
        calm, s = summ[(w, "calm")], summ[(w, "storm")]
        assert calm["crashes"] == 0, (w, calm)
        assert (s["n"], s["crashes"], s["crash_rate"], s["completed"]) == (1, 1, 1.0, 0), (w, s)
        assert s["mean_cf2"] is None and s["mean_final_position_error"] is None
        assert "time_limit" not in s["end_reasons"], (w, s)
    for f in doc["flights"]:
        if f["condition"] == "storm":
            assert f["crashed"] and f["time_flown"] < 20.0 and f["end_reason"] != "time_limit"
    md = (tmp_path / "robustness.md").read_text()
    assert "**crashed**" in md


# The issue's requirement: every contender of the table (controllers and policies) completes
# light turbulence on the circle, at every seed the benchmark flies by default.
@pytest.mark.skipif(not HAS_RL, reason="the policies need the rl extra")
def test_every_contender_completes_light_turbulence_on_the_circle(tmp_path):
    doc = robustness.run(tmp_path, conditions_=["dryden_low"], tasks=["circle"], seeds=5,
                         figure=False, progress=False)
    assert [c["id"] for c in doc["contenders"]] == [*robustness.CONTROLLERS, *SHIPPED_PRESENT]
    failed = {s["contender"]: s["end_reasons"] for s in doc["summary"] if s["crashes"]}
    assert not failed, f"crashed in light turbulence on the circle: {failed}"


def test_a_seed_gives_the_same_flights(tmp_path):
    kw = dict(contenders_=["msmc", "se3"], conditions_=["dryden_high", "gust_high"],
              tasks=["hover"], seeds=2, figure=False, progress=False)
    a = robustness.run(tmp_path / "a", **kw)
    b = robustness.run(tmp_path / "b", **kw)
    assert a["flights"] == b["flights"]
    c = robustness.run(tmp_path / "c", seed=7, **kw)
    dryden = [f["cf2"] for f in a["flights"] if f["condition"] == "dryden_high"]
    assert dryden != [f["cf2"] for f in c["flights"] if f["condition"] == "dryden_high"]
