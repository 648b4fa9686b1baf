"""The `quadsmc` command runs the library code."""

from __future__ import annotations

import json
import subprocess
import sys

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


def test_bad_arguments_are_reported(capsys):
    assert main(["fly", "--scenario", "nope"]) == 2
    assert "unknown scenario" in capsys.readouterr().err


def test_console_script_module():
    r = subprocess.run([sys.executable, "-m", "quadsmc", "--help"], capture_output=True,
                       text=True, check=True)
    for cmd in ("fly", "reproduce", "tune", "bench"):
        assert cmd in r.stdout
