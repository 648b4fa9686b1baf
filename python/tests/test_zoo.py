"""rl-zoo3 itself trains QuadSMC-v0 from the packaged hyperparameter file: its env-wrapper and
callback entries resolve to importable objects (docs/BENCHMARK.md, "rl-zoo3")."""

from __future__ import annotations

import subprocess
import sys

import pytest

from quadsmc.rl.zoo import hyperparams_file

pytest.importorskip("rl_zoo3")


def test_the_packaged_file_is_found_by_name_and_a_missing_one_is_named():
    assert hyperparams_file("ppo").name == "ppo.yml"
    with pytest.raises(ValueError, match="ppo_static"):
        hyperparams_file("nope")
    out = subprocess.run([sys.executable, "-m", "quadsmc.rl.zoo", "sac"], capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out == str(hyperparams_file("sac"))


def test_rl_zoo3_trains_with_the_packaged_ppo_file(tmp_path):
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "QuadSMC-v0",
           "--gym-packages", "quadsmc", "--conf-file", str(hyperparams_file("ppo")),
           "-n", "4096", "--eval-freq", "-1", "--log-folder", str(tmp_path), "--seed", "0",
           "--env-kwargs", "episode_seconds:2.0"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    run = tmp_path / "ppo" / "QuadSMC-v0_1"
    assert (run / "QuadSMC-v0.zip").is_file()
    # The file's VecNormalize setting and its memory wrapper were applied.
    assert (run / "QuadSMC-v0" / "vecnormalize.pkl").is_file()
    assert "VecErrorIntegral" in (run / "QuadSMC-v0" / "config.yml").read_text()
