"""quadsmc.rl.callbacks and the hyperparameter file's ``callback`` key."""

from __future__ import annotations

import doctest
import math

import pytest

pytest.importorskip("stable_baselines3")

import quadsmc.rl.callbacks
from quadsmc.rl.callbacks import ExplorationDecay, LearningRateDecay, geometric, std_cap
from quadsmc.rl.train import train

_BASE = ("n_envs: 4", "policy: 'MlpPolicy'", "n_steps: 128", "batch_size: 128",
         "policy_kwargs: \"dict(log_std_init=-0.5)\"")


def _decay(start: float, end: float, std: float) -> str:
    return ("callback:\n    - quadsmc.rl.callbacks.ExplorationDecay: "
            f"{{start: {start}, end: {end}, final_std: {std}}}")


def _lr_decay(start: float, end: float, lr: float) -> str:
    return ("callback:\n    - quadsmc.rl.callbacks.LearningRateDecay: "
            f"{{start: {start}, end: {end}, final_lr: {lr}}}")


def _train(tmp_path, hyperparams, name, *lines, timesteps=4096):
    from stable_baselines3 import PPO

    hp = hyperparams(*_BASE, *lines)
    train("ppo", "hover", str(tmp_path / name), timesteps=timesteps, seed=3, hyperparams=hp,
          eval_every=10**9, max_minutes=None, verbose=False)
    return PPO.load(tmp_path / name / "model.zip", device="cpu")


def test_the_cap_runs_geometrically_from_the_start_std_to_the_final_one():
    assert doctest.testmod(quadsmc.rl.callbacks).failed == 0
    assert std_cap(9.99, 10, 20, 0.4, 0.1) == math.inf
    assert std_cap(10, 10, 20, 0.4, 0.1) == pytest.approx(0.4)
    caps = [std_cap(s, 10, 20, 0.4, 0.1) for s in range(10, 21)]
    ratios = [b / a for a, b in zip(caps, caps[1:])]
    assert ratios == pytest.approx([ratios[0]] * 10) and ratios[0] < 1
    assert caps[-1] == pytest.approx(0.1)


def test_the_decay_narrows_the_policy_std_and_before_its_start_changes_nothing(
        tmp_path, hyperparams):
    import torch

    plain = _train(tmp_path, hyperparams, "plain")
    late = _train(tmp_path, hyperparams, "late", _decay(1e9, 2e9, 0.05))
    early = _train(tmp_path, hyperparams, "early", _decay(1024, 3072, 0.05))
    for a, b in zip(plain.policy.parameters(), late.policy.parameters()):
        assert torch.equal(a, b)  # bit for bit: the callback waits for its start
    std = early.policy.log_std.detach().exp()
    # the last update after the last cap may widen it a little, nowhere near the 0.6 it had
    assert float(std.max()) < 0.08, std
    assert float(plain.policy.log_std.detach().exp().min()) > 0.4


def test_the_learning_rate_decay_lowers_the_rate_and_before_its_start_changes_nothing(
        tmp_path, hyperparams):
    import torch

    assert geometric(20, 10, 20, 3e-4, 3e-5) == pytest.approx(3e-5)
    plain = _train(tmp_path, hyperparams, "plain")
    late = _train(tmp_path, hyperparams, "late", _lr_decay(1e9, 2e9, 1e-5))
    early = _train(tmp_path, hyperparams, "early", _lr_decay(1024, 3072, 1e-5))
    for a, b in zip(plain.policy.parameters(), late.policy.parameters()):
        assert torch.equal(a, b)  # bit for bit: the callback waits for its start
    assert [g["lr"] for g in plain.policy.optimizer.param_groups] == [3e-4]
    # the last update (after 4096 steps, past `end`) ran at the final rate
    assert [g["lr"] for g in early.policy.optimizer.param_groups] == [pytest.approx(1e-5)]
    assert not all(torch.equal(a, b)
                   for a, b in zip(plain.policy.parameters(), early.policy.parameters()))


@pytest.mark.parametrize("kwargs, match", [
    ({"start": 10, "end": 5, "final_lr": 1e-5}, "LearningRateDecay: end"),
    ({"start": 0, "end": 10, "final_lr": -1e-5}, "final_lr"),
    ({"start": math.inf, "end": 10, "final_lr": 1e-5}, "start"),
])
def test_bad_learning_rate_decay_arguments_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LearningRateDecay(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    ({"start": 10, "end": 10, "final_std": 0.1}, "end"),
    ({"start": -1, "end": 10, "final_std": 0.1}, "start"),
    ({"start": 0, "end": 10, "final_std": 0.0}, "final_std"),
    ({"start": 0, "end": math.nan, "final_std": 0.1}, "end"),
])
def test_bad_decay_arguments_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ExplorationDecay(**kwargs)


def test_a_policy_without_log_std_is_refused_by_name(tmp_path, hyperparams):
    hp = hyperparams("n_envs: 2", "policy: 'MlpPolicy'", "learning_starts: 10",
                     _decay(0, 100, 0.1))
    with pytest.raises(ValueError, match=r"state-independent log_std.*SAC"):
        train("sac", "hover", str(tmp_path / "s"), timesteps=64, seed=0, hyperparams=hp,
              eval_every=10**9, max_minutes=None, verbose=False)


@pytest.mark.parametrize("line, match", [
    ("callback: quadsmc.rl.callbacks.Nope",
     "callback 'quadsmc.rl.callbacks.Nope' cannot be imported"),
    ("callback: [1]", "callback entries are"),
])
def test_a_bad_callback_entry_is_named_before_training(tmp_path, hyperparams, line, match):
    with pytest.raises(ValueError, match=match):
        train("ppo", "hover", str(tmp_path / "p"), timesteps=64, seed=0,
              hyperparams=hyperparams(*_BASE, line), max_minutes=None, verbose=False)
    assert not (tmp_path / "p").exists()
