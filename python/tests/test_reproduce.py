"""`quadsmc reproduce`: results.json's schema, the figures, the report's numbers = the JSON's."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadsmc.cli import main
from quadsmc.paper import report

SCENARIOS = ["hover", "circle_disturbed"]
FLIGHT_KEYS = {"ise", "mse", "iae", "overshoot", "settling_time", "cf1", "cf2", "chattering",
               "control_energy", "completed", "stop", "time_flown", "max_tilt",
               "peak_rotor_speed", "min_thrust", "max_setpoint"}
CHANNEL_KEYS = ("ise", "mse", "iae", "overshoot", "settling_time")


@pytest.fixture(scope="module")
def rep(tmp_path_factory: pytest.TempPathFactory) -> report.Reproduction:
    out = tmp_path_factory.mktemp("repro")
    return report.reproduce(out, scenarios=SCENARIOS, progress=False, convergence=False)


def check_flight(r: dict[str, Any]) -> None:
    assert set(r) == FLIGHT_KEYS
    for k in CHANNEL_KEYS:
        assert list(r[k]) == report.CHANNELS, k
        assert all(isinstance(v, float) and math.isfinite(v) for v in r[k].values()), k
    assert list(r["control_energy"]) == ["u1", "u2", "u3", "u4"]
    assert isinstance(r["completed"], bool)
    assert (r["stop"] is None) == r["completed"]
    assert r["cf1"] > 0 and r["cf2"] > 0 and r["chattering"] >= 0


def test_results_json_schema(rep: report.Reproduction) -> None:
    data = json.loads(rep.results_path.read_text())
    assert data == json.loads(json.dumps(rep.results))
    assert set(data) >= {"meta", "scenarios", "variants", "paper", "gains"}
    meta = data["meta"]
    for k in ("main", "main_description", "main_reason", "backend", "actuation", "physics_hz",
              "control_hz", "gains_source", "seed", "version", "wall_time_s", "flights"):
        assert k in meta, k
    assert meta["backend"] == "rapier" and meta["actuation"] == "ideal"
    assert meta["main"] in ("literal", "tilt_limit", "tilt_compensated")
    assert list(data["scenarios"]) == SCENARIOS
    for scen in data["scenarios"].values():
        assert list(scen) == report.CONTROLLERS
        for r in scen.values():
            check_flight(r)
    assert list(data["paper"]) == report.CONTROLLERS[:4]
    assert data["paper"]["msmc"]["cf1"] == 2.9630
    assert list(data["gains"]) == report.CONTROLLERS[:4]
    assert {"simplified", "exp_inv_eps"} <= set(data["variants"])
    for name, v in data["variants"].items():
        assert v["description"], name
        for scen in v["scenarios"].values():
            for r in scen.values():
                check_flight(r)
    # The printed boundary only for the two smooth laws, Table 3's two scenarios.
    exp = data["variants"]["exp_inv_eps"]["scenarios"]
    assert list(exp) == SCENARIOS and all(list(c) == ["ssf-smc", "msmc"] for c in exp.values())
    assert "convergence" not in data


def test_every_flight_of_the_main_section_completes(rep: report.Reproduction) -> None:
    for scen, flights in rep.results["scenarios"].items():
        for c, r in flights.items():
            assert r["completed"], (scen, c, r["stop"])
            assert r["time_flown"] == pytest.approx(20.0)
            assert r["max_tilt"] < math.pi / 2


def test_series(rep: report.Reproduction) -> None:
    assert len(rep.series) == len(SCENARIOS) * 6
    s = rep.series[0]
    n = len(s["t"])
    assert n == 2000 and s["dt"] == pytest.approx(0.01)
    assert s["outputs"].shape == (n, 6) and s["targets"].shape == (n, 6)
    assert s["wrench"].shape == (n, 4) and s["rotor_speeds"].shape == (n, 4)
    assert s["zoom_wrench"].shape == (len(s["zoom_t"]), 4) and len(s["zoom_t"]) == 250
    # Hover: the reference is the step's set-point, and the flight gets there.
    hover = next(x for x in rep.series if x["scenario"] == "hover" and x["controller"] == "msmc")
    np.testing.assert_allclose(hover["targets"][-1, 2:], [5, 1, 2, 2])
    np.testing.assert_allclose(hover["outputs"][-1, 3:], [1, 2, 2], atol=0.02)
    npz = np.load(rep.out / "series.npz")
    np.testing.assert_array_equal(npz["hover/msmc/outputs"], hover["outputs"])


def test_figures_are_valid_pngs(rep: report.Reproduction) -> None:
    import matplotlib.image as mpimg

    names = {p.name for p in rep.figures}
    for scen in SCENARIOS:
        for kind in ("tracking", "controls", "path3d"):
            assert f"{kind}_{scen}.png" in names
    assert "cf_table3.png" in names
    for p in rep.figures:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p
        img = mpimg.imread(p)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200, p
        # Not blank: the figure has drawn content.
        assert float(np.std(img[..., :3])) > 0.01, p


def md_rows(text: str, section: str) -> list[list[str]]:
    """The cells of the Markdown table rows under the heading `section` (up to the next one)."""
    body = text.split(section, 1)[1]
    body = re.split(r"\n#{1,3} ", body, maxsplit=1)[0]
    rows = []
    for line in body.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def test_report_numbers_equal_the_json(rep: report.Reproduction) -> None:
    text = rep.report_path.read_text()
    data = rep.results
    main, paper = data["scenarios"], data["paper"]
    rows = md_rows(text, "## Table 3, rebuilt")
    checked = 0
    for scen, metric, cf, pkey in (("hover", "ise", "cf1", "hover_ise"),
                                   ("circle_disturbed", "mse", "cf2", "circle_mse")):
        title = "Hover" if scen == "hover" else "Disturbed circle"
        block = text.split(f"**{title}", 1)[1].split("\n\n", 2)[1]
        lines = [r for r in md_rows("## x\n" + block, "## x") if r[0] != "controller"]
        label = None
        for cells in lines:
            label = cells[0] or label
            key = next(k for k, v in report.LABELS.items() if v == label)
            kind, values = cells[1], cells[2:]
            if kind == "ours":
                want = [main[scen][key][metric][c] for c in report.CHANNELS] + [main[scen][key][cf]]
            elif kind == "literal":
                lit = data["variants"]["literal"]["scenarios"][scen][key]
                want = [lit[metric][c] for c in report.CHANNELS] + [lit[cf]]
            elif kind == "paper":
                want = [paper[key][pkey][c] for c in report.CHANNELS] + [paper[key][cf]]
            else:
                want = [main[scen][key][metric][c] / paper[key][pkey][c]
                        for c in report.CHANNELS] + [main[scen][key][cf] / paper[key][cf]]
            assert values == [report.fmt(w) for w in want], (scen, label, kind)
            checked += len(values)
    literal_rows = 4 if "literal" in data["variants"] else 0
    assert checked == 2 * (4 * 3 + literal_rows + 2) * 7
    assert rows  # the section has tables
    every = [r for r in md_rows(text, "## Every scenario") if r[0] != "scenario"]
    assert len(every) == 12
    for cells in every:
        key = next(k for k, v in report.LABELS.items() if v == cells[1])
        r = main[cells[0]][key]
        assert cells[2:5] == [report.fmt(r["cf1"]), report.fmt(r["cf2"]),
                              report.fmt(r["chattering"])]
        assert cells[5] == report.fmt(math.degrees(r["max_tilt"]))
    for p in rep.figures:  # every figure is embedded, by a path relative to the report
        if p.name.startswith(("tracking", "controls", "path3d", "cf_")):
            assert f"]({p.relative_to(rep.out).as_posix()})" in text, p.name
    assert "MODEL.md" not in text and "shared/" not in text


def test_rankings_and_pi(rep: report.Reproduction) -> None:
    text = rep.report_path.read_text()
    main, paper = rep.results["scenarios"], rep.results["paper"]
    rows = [r for r in md_rows(text, "## Rankings") if r[0].startswith("MSMC vs")]
    assert len(rows) == 2 * 5
    for cells in rows[:5]:
        key = next(k for k, v in report.LABELS.items() if f"MSMC vs {v}" == cells[0])
        pi = (1 - main["hover"]["msmc"]["cf1"] / main["hover"][key]["cf1"]) * 100
        assert cells[1] == report.fmt(pi)
        if key in paper:
            assert cells[2] == report.fmt((1 - paper["msmc"]["cf1"] / paper[key]["cf1"]) * 100)


def test_convergence_study_in_results(tmp_path: Path) -> None:
    rep = report.reproduce(tmp_path, scenarios=["hover"], controllers=["ssf-smc"],
                           variants=False, progress=False)
    conv = rep.results["convergence"]
    assert conv["scenario"] == "hover" and conv["control_hz"] == 1000
    rows = {(r["controller"], r["backend"], r["physics_hz"]): r for r in conv["rows"]}
    for backend in ("rapier", "analytic"):
        for hz in (1000, 2000, 4000, 10000):
            r = rows[("ssf-smc", backend, hz)]
            assert r["completed"] and math.isfinite(r["cf1"]), (backend, hz)
    # The hover flight of the main section is the 1 kHz rapier row of the study, bit for bit.
    assert rows[("ssf-smc", "rapier", 1000)]["cf1"] == rep.results["scenarios"]["hover"][
        "ssf-smc"]["cf1"] or rep.results["meta"]["main"] != "literal"
    rows_md = md_rows((tmp_path / "report.md").read_text(), "## Convergence in the time step")
    assert len(rows_md) == 1 + len(conv["rows"])


def test_convergence_is_rendered(tmp_path: Path, rep: report.Reproduction) -> None:
    conv = {"scenario": "hover", "control_hz": 1000, "rows": [
        {"controller": "msmc", "backend": "rapier", "physics_hz": 1000, "cf1": 4.43,
         "ise": dict(zip(report.CHANNELS, [0.01, 0.09, 0.2, 0.3, 1.0, 0.8])), "completed": True},
        {"controller": "msmc", "backend": "analytic", "physics_hz": 4000, "cf1": 6.76,
         "ise": dict(zip(report.CHANNELS, [0.02, 0.33, 0.2, 0.3, 1.0, 0.8])), "completed": True},
    ]}
    results = dict(rep.results, convergence=conv)
    path = tmp_path / "report.md"
    report.write_report(results, path)
    rows = md_rows(path.read_text(), "## Convergence in the time step")
    assert rows[0][:4] == ["controller", "backend", "physics [Hz]", "CF1"]
    assert rows[1][:4] == ["msmc", "rapier", "1000", "4.43"]
    assert rows[2][1:5] == ["analytic", "4000", "6.76", "0.02"] and rows[2][-1] == "yes"


def test_cli_writes_the_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o"
    assert main(["reproduce", "--out", str(out), "--scenarios", "hover,circle_disturbed",
                 "--controllers", "msmc,pid", "--no-variants", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "Table 3" in text and "report.md" in text
    data = json.loads((out / "results.json").read_text())
    assert list(data["scenarios"]["hover"]) == ["msmc", "pid"]
    # Only the candidates tried before the main one, no other variant.
    assert set(data["variants"]) <= {"literal", "tilt_limit"}
    assert (out / "report.md").is_file() and (out / "fig" / "tracking_hover.png").is_file()


def test_same_seed_same_results(tmp_path: Path) -> None:
    a = report.reproduce(tmp_path / "a", scenarios=["noise"], controllers=["ssf-smc"],
                         variants=False, progress=False)
    b = report.reproduce(tmp_path / "b", scenarios=["noise"], controllers=["ssf-smc"],
                         variants=False, progress=False)
    for r in (a.results, b.results):
        r["meta"].pop("wall_time_s")
    assert a.results == b.results


@pytest.mark.parametrize("kwargs, match", [
    ({"scenarios": ["nope"]}, "unknown scenario"),
    ({"controllers": ["lqr"]}, "unknown controller"),
    ({"actuation": "magic"}, "unknown actuation"),
    ({"backend": "ode"}, "backend"),
    ({"tilt_limit": -1.0}, "tilt_limit"),
    ({"scenarios": []}, "scenarios"),
])
def test_bad_input(tmp_path: Path, kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        report.reproduce(tmp_path, progress=False, **kwargs)


def test_tune_then_reproduce(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t"
    assert main(["reproduce", "--out", str(out), "--scenarios", "hover,circle_disturbed",
                 "--controllers", "msmc", "--no-variants", "--tune", "--particles", "4",
                 "--iterations", "1", "--quiet"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert data["meta"]["gains_source"] == {"msmc": "tuned"}
    assert data["table2"]["msmc"]["lambda"][0] == 153.14592
    assert data["gains"]["msmc"]["lambda"] != data["table2"]["msmc"]["lambda"]
    text = (out / "report.md").read_text()
    rows = [r for r in md_rows(text, "## Tuned gains beside Table 2") if r[0] != "controller"]
    assert rows[0][1] == "lambda tuned"
    assert rows[0][2:] == [report.fmt(v) for v in data["gains"]["msmc"]["lambda"]]
    assert rows[1][2:] == [report.fmt(v) for v in data["table2"]["msmc"]["lambda"]]
