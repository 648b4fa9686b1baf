"""`quadsmc bench --peers --quick`: what CI runs. Timings are reported, never asserted; the
peers are looked for in an empty directory, so they are skipped with a clear message."""

import json

import pytest

from quadsmc.cli import main
from quadsmc.perf import peers

EXPECTED = {
    ("single", "quadsmc"), ("single", "pyflyt"), ("single", "rotorpy"),
    ("batched_8", "quadsmc"), ("batched_8", "quadsmc/analytic"), ("batched_8", "rotorpy"),
    ("closed_loop", "quadsmc/msmc"), ("closed_loop", "quadsmc/se3"),
    ("closed_loop", "rotorpy/se3"),
    ("reset", "quadsmc"), ("reset", "pyflyt"), ("reset", "rotorpy"),
}


def test_quick_mode_skips_missing_peers_and_writes_complete_json(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["bench", "--peers", "--quick", "--seconds", "0.05", "--peer-num-envs", "8",
                 "--peers-dir", str(tmp_path / "none"), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "RotorPy skipped: not installed" in text and "PyFlyt skipped: not installed" in text
    report = json.loads((out / "peers.json").read_text())
    rows = report["rows"]
    assert {(r["measure"], r["contender"]) for r in rows} == EXPECTED
    for r in rows:
        assert set(r) >= {"measure", "contender", "metric", "unit", "value", "samples",
                          "ratios", "status"}
        if r["contender"].startswith("quadsmc"):
            assert r["status"] == "ok" and r["value"] > 0 and len(r["samples"]) == 1
            assert r["ratios"] and all(v is None for v in r["ratios"].values())
        else:
            assert r["status"] == "skipped" and "not installed" in r["reason"]
            assert r["value"] is None
    assert set(report["peers"]) == {"rotorpy", "pyflyt"}
    assert {"physics_hz", "integrator"} <= set(report["configs"]["quadsmc"])
    md = (out / "peers.md").read_text()
    assert "| measure |" in md and "skipped" in md and "## Configurations" in md


def test_ratios_say_how_many_times_quadsmc_is_faster():
    assert peers._ratio(10.0, 2.0, True) == 5.0  # rates: ours / theirs
    assert peers._ratio(0.5, 2.0, False) == 4.0  # times (reset ms): theirs / ours
    assert peers._ratio(None, 2.0, True) is None


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="unknown peer"):
        peers.run_peers(peers=["gazebo"], install=False)
    assert main(["bench", "--peers", "--quick", "--peer", "gazebo", "--quiet"]) == 2


def test_driver_protocol_survives_native_prints(tmp_path):
    # A driver like the peers' (same timing.serve) whose measurement writes to file
    # descriptor 1 the way pybullet does: the protocol channel must stay clean JSON.
    import subprocess
    import sys

    script = tmp_path / "fake_driver.py"
    script.write_text(
        "import os, sys\n"
        f"sys.path.insert(0, {str(peers.DRIVERS)!r})\n"
        "from timing import rate, serve\n"
        "def noisy(seconds):\n"
        "    os.write(1, b'argv[0]=\\n')\n"
        "    r = rate(lambda: None, 1.0, seconds)\n"
        "    return {'agent_steps_per_s': r['rate']}\n"
        "serve('fake', {'physics_hz': 1}, {'single': noisy})\n"
    )
    requests = '{"measure": "single", "seconds": 0.01}\n{"measure": "nope"}\n'
    r = subprocess.run([sys.executable, str(script)], input=requests, capture_output=True,
                       text=True, timeout=60, check=True)
    lines = [json.loads(line) for line in r.stdout.splitlines()]
    assert lines[0] == {"ready": True, "contender": "fake", "config": {"physics_hz": 1}}
    assert lines[1]["ok"] and lines[1]["agent_steps_per_s"] > 0
    assert not lines[2]["ok"] and "unknown measure 'nope'" in lines[2]["error"]
    assert len(lines) == 3 and "argv[0]=" in r.stderr


def test_no_install_without_the_disk_space(tmp_path, monkeypatch):
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(peers.shutil, "disk_usage", lambda _: usage(0, 0, 2**30))
    status = peers.ensure_peer("rotorpy", tmp_path, install=True, log=lambda s: None)
    assert status.python is None and "only 1.0 GiB are free" in (status.skipped or "")
    assert not (tmp_path / "rotorpy").exists()
