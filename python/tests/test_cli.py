"""The `quadsmc` command runs the library code."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from typing import Any

import pytest

from quadsmc.cli import main


def test_fly(tmp_path, capsys):
    out = tmp_path / "flight.json"
    png = tmp_path / "flight.png"
    assert main(["fly", "--scenario", "hover", "--controller", "msmc", "--duration", "2",
                 "--json", str(out), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "MSMC on hover" in text and "CF1" in text
    data = json.loads(out.read_text())
    assert data["controller"] == "MSMC" and len(data["errors"]) == 2000
    assert png.stat().st_size > 10_000


def test_tune_tiny(tmp_path, capsys):
    gains = tmp_path / "g.json"
    assert main(["tune", "--controller", "msmc", "--particles", "6", "--iterations", "2",
                 "--duration", "1", "--warm-start", "--out", str(gains), "--quiet"]) == 0
    assert "best cost" in capsys.readouterr().out
    assert main(["fly", "--controller", str(gains), "--duration", "1"]) == 0


def test_bench_quick(capsys):
    assert main(["bench", "--backends", "analytic", "--substeps", "1", "--num-envs", "4",
                 "--seconds", "0.05", "--quiet"]) == 0
    text = capsys.readouterr().out
    for layer in ("rust", "raw", "gymnasium.make", "vector"):
        assert f"| {layer} |" in text
    assert text.startswith("workload: flight")


def test_bench_ground_workload_runs_every_layer_through_one_harness(capsys):
    assert main(["bench", "--backends", "analytic", "--substeps", "2", "--num-envs", "3",
                 "--seconds", "0.02", "--workload", "ground", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("workload: ground") and text.count("| analytic | 2 |") == 4
    from quadsmc import _core
    from quadsmc.gym.env import make_config

    r = _core.bench_native(make_config(backend="analytic", control_hz=500.0), "ground",
                           "vector", num_envs=3, physics_steps=60, repeats=2)
    assert (r["workload"], r["actions"], r["layer"], r["num_envs"], r["substeps"]) == (
        "ground", "random", "vector", 3, 2)
    assert len(r["samples"]) == 2 and all(s[1] >= 60 and s[1] % 6 == 0 for s in r["samples"])
    assert r["physics_steps_per_s"] > 0 and r["env_steps_per_s"] * 2 == r["physics_steps_per_s"]


def test_bad_arguments_are_reported(capsys):
    assert main(["fly", "--scenario", "nope"]) == 2
    assert "unknown scenario" in capsys.readouterr().err


def test_console_script_module():
    r = subprocess.run([sys.executable, "-m", "quadsmc", "--help"], capture_output=True,
                       text=True, check=True)
    for cmd in ("fly", "reproduce", "tune", "bench"):
        assert cmd in r.stdout


def test_every_option_has_help_and_the_epilog_shows_examples():
    import argparse

    from quadsmc.cli import parser as make_parser

    parser = make_parser()
    subparsers = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert len(subparsers) == 1
    commands = subparsers[0].choices
    assert set(commands) == {"fly", "reproduce", "tune", "sweep", "bench", "train", "train-grid",
                             "benchmark", "robustness"}
    missing = []
    for name, p in [("quadsmc", parser), *commands.items()]:
        for action in p._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            if not (action.help or "").strip():
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
    assert not missing, f"options without help: {missing}"
    # Each subcommand has a one-line help in the command list.
    assert all(a.help for a in subparsers[0]._choices_actions)
    text = parser.format_help()
    examples = text.split("examples:\n", 1)[1].strip().splitlines()
    assert len(examples) == 3 and all(e.strip().startswith("quadsmc ") for e in examples)
    # The examples are real commands: they parse.
    for e in examples:
        parser.parse_args(e.split()[1:])


# Bad arguments: one line, non-zero, before the work -------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["fly", "--seed", "-1"],
        ["fly", "--duration", "nan"],
        ["fly", "--physics-hz", "0"],
        ["tune", "--particles", "-3"],
        ["tune", "--iterations", "0"],
        ["bench", "--substeps", "0"],
        ["bench", "--seconds", "nan"],
        ["bench", "--num-envs", "1,,2"],
        ["bench", "--seconds", "1e9"],  # bounded: a typo must not measure for days
        ["benchmark", "--random", "100000"],
        ["train", "--n-envs", "100000"],
        ["robustness", "--seeds", "5000"],
    ],
)
def test_cli_bad_arguments(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code != 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and argv[1] in err, err


def test_cli_checks_outputs_before_flying(tmp_path: Any, capsys: Any) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    t = time.perf_counter()
    for argv in (
        ["fly", "--duration", "0.1", "--json", str(a_file / "out.json")],
        ["fly", "--duration", "0.1", "--json", str(tmp_path)],
        ["reproduce", "--out", str(a_file)],
        ["tune", "--report", str(a_file / "r.json")],
    ):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code != 0
        err = capsys.readouterr().err
        assert "cannot write" in err and "Traceback" not in err, err
    assert time.perf_counter() - t < 2.0  # refused before any flight


def test_cli_writes_atomically(tmp_path: Any) -> None:
    out = tmp_path / "sub" / "flight.json"
    assert main(["fly", "--duration", "0.05", "--json", str(out)]) == 0
    assert out.exists() and not list(out.parent.glob(".*.tmp"))


def test_a_closed_reader_stops_the_printing_not_the_run(tmp_path: Any) -> None:
    import subprocess
    import sys

    out = tmp_path / "f.json"
    py = f"'{sys.executable}' -m quadsmc"
    cmd = f"{py} fly --duration 1 --json '{out}' | head -c 3; {py} --help | head -1"
    r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=300)
    assert out.is_file() and out.stat().st_size > 0  # the run wrote its file
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr, r.stderr
    assert "Exception ignored" not in r.stderr, r.stderr
