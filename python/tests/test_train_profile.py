"""The training profile (quadsmc.perf.train_profile): shares of the wall time that add up."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("stable_baselines3")


def test_a_short_profile_splits_the_wall_time(tmp_path, capsys):
    from quadsmc.perf import train_profile

    out = tmp_path / "profile.json"
    assert train_profile.main(["--algos", "ppo", "--libraries", "sb3", "--steps", "2048",
                               "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())
    assert row["algo"] == "ppo" and row["library"] == "sb3" and row["agent_steps"] >= 2048
    shares = [row[k] for k in ("env_share", "rollout_share", "learner_share", "other_share")]
    assert all(0.0 <= s <= 1.0 for s in shares)
    assert sum(shares) == pytest.approx(1.0, abs=1e-6)
    assert row["env_share"] > 0 and row["learner_share"] > 0
    assert "ppo   sb3" in capsys.readouterr().out


def test_an_unknown_library_is_a_usage_error():
    from quadsmc.perf import train_profile

    with pytest.raises(SystemExit):
        train_profile.main(["--libraries", "tf"])
