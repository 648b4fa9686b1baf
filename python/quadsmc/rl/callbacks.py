"""Training callbacks for the hyperparameter file's ``callback`` key (rl-zoo3's format).

A Gaussian policy is trained with its exploration noise on and flown without it (the benchmark
flies the mean action). Where the plant is not linear in the action (rotors clamped to
``[0, ω_max]``, a prioritising mixer, tilt that takes thrust from the vertical) the mean of the
noisy flight is not the flight of the mean action, so a policy whose noisy flight holds the
set-point can settle off it when flown deterministically: the first heading-frame PPO hovered
9 cm low without noise and 3 cm low with its own noise on (docs/BENCHMARK.md).
:func:`ExplorationDecay` narrows the noise over the last part of training so the policy ends up
trained on the flight it will fly.

Late in a 15-minute PPO run the policy's error swings by 2-10x from one update to the next at a
constant learning rate. :func:`LearningRateDecay` holds the rate until a step count and then
lowers it geometrically: unlike rl-zoo3's ``lin_<x>``, which falls over the whole requested run
(and so slows the early learning a wall-time-capped run depends on), the run before ``start``
is the run without it.

In ``quadsmc/hyperparams/ppo.yml``::

    callback:
      - quadsmc.rl.callbacks.ExplorationDecay: {start: 3.0e6, end: 4.0e6, final_std: 0.05}
      - quadsmc.rl.callbacks.LearningRateDecay: {start: 3.0e6, end: 4.0e6, final_lr: 3.0e-5}
"""

from __future__ import annotations

import math
from typing import Any, Optional

from quadsmc._optional import require

__all__ = ["ExplorationDecay", "LearningRateDecay", "geometric", "std_cap"]


def geometric(steps: float, start: float, end: float, first: float, last: float) -> float:
    """The value after ``steps`` environment steps of a schedule that runs geometrically from
    ``first`` at step ``start`` to ``last`` at step ``end`` and holds ``last`` after (``first``
    before ``start``).

    >>> round(geometric(15, 10, 20, 0.4, 0.1), 6)
    0.2
    >>> geometric(5, 10, 20, 0.4, 0.1), geometric(30, 10, 20, 0.4, 0.1)
    (0.4, 0.1)
    """
    if steps <= start:
        return first
    if steps >= end:
        return last
    f = (steps - start) / (end - start)
    return math.exp((1.0 - f) * math.log(first) + f * math.log(last))


def std_cap(steps: float, start: float, end: float, start_std: float, final_std: float) -> float:
    """The largest action std allowed after ``steps`` environment steps: no cap (``inf``)
    before ``start``, then :func:`geometric` from ``start_std`` at ``start`` to ``final_std``
    at ``end``, and ``final_std`` after.

    >>> std_cap(0, 10, 20, 0.4, 0.1)
    inf
    >>> round(std_cap(15, 10, 20, 0.4, 0.1), 6)
    0.2
    >>> std_cap(30, 10, 20, 0.4, 0.1)
    0.1
    """
    if steps < start:
        return math.inf
    return geometric(steps, start, end, start_std, final_std)


def _check_window(name: str, start: float, end: float, final: tuple[str, float]) -> None:
    """The schedule arguments both decays share, refused by name: finite, ``start >= 0``,
    ``end`` after ``start``, a positive final value."""
    for what, v in (("start", start), ("end", end)):
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"{name}: {what} must be finite and >= 0, got {v!r}")
    if end <= start:
        raise ValueError(f"{name}: end ({end}) must be after start ({start})")
    what, v = final
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name}: {what} must be finite and > 0, got {v!r}")


def ExplorationDecay(start: float, end: float, final_std: float) -> Any:
    """An SB3 callback that caps a state-independent Gaussian policy's action std (``log_std``:
    PPO, A2C) from step ``start`` on: geometrically from each component's std at ``start`` down
    to ``final_std`` at step ``end`` (:func:`std_cap`), then held there. The cap is applied
    before every rollout, so the samples and their stored log-probabilities come from the
    capped policy; PPO's update may raise ``log_std`` again and the next cap takes it back.
    Before ``start`` it changes nothing: a run with it is the run without it up to ``start``."""
    start, end, final_std = float(start), float(end), float(final_std)
    _check_window("ExplorationDecay", start, end, ("final_std", final_std))
    BaseCallback = require("stable_baselines3.common.callbacks", "rl").BaseCallback
    torch = require("torch", "rl")

    class _ExplorationDecay(BaseCallback):  # type: ignore[misc, valid-type]
        def __init__(self) -> None:
            super().__init__()
            self.start_std: Any = None  # per component, taken when `start` is reached

        def _init_callback(self) -> None:
            if not isinstance(getattr(self.model.policy, "log_std", None), torch.nn.Parameter):
                raise ValueError(
                    "ExplorationDecay needs a policy with a state-independent log_std "
                    f"(PPO, A2C without use_sde); {type(self.model).__name__} has none"
                )

        def _on_rollout_start(self) -> None:
            if self.num_timesteps < start:
                return
            log_std = self.model.policy.log_std
            if self.start_std is None:
                self.start_std = log_std.detach().exp().tolist()
            caps = [
                std_cap(self.num_timesteps, start, end, s0, min(s0, final_std))
                for s0 in self.start_std
            ]
            with torch.no_grad():
                cap = torch.log(torch.tensor(caps, dtype=log_std.dtype))
                log_std.copy_(torch.minimum(log_std, cap))

        def _on_step(self) -> bool:
            return True

    return _ExplorationDecay()


def LearningRateDecay(start: float, end: float, final_lr: float) -> Any:
    """An SB3 callback that lowers the learning rate from step ``start`` on: geometrically from
    the run's rate at ``start`` down to ``final_lr`` at step ``end`` (:func:`geometric`), then
    held there. It sets the rate SB3 hands the optimiser before each update, so every update
    after ``start`` uses the rate of the steps it follows; before ``start`` it changes nothing
    (a run with it is the run without it up to ``start``). ``final_lr`` above the run's rate
    raises it instead (geometric either way)."""
    start, end, final_lr = float(start), float(end), float(final_lr)
    _check_window("LearningRateDecay", start, end, ("final_lr", final_lr))
    BaseCallback = require("stable_baselines3.common.callbacks", "rl").BaseCallback

    class _LearningRateDecay(BaseCallback):  # type: ignore[misc, valid-type]
        def __init__(self) -> None:
            super().__init__()
            self.start_lr: Optional[float] = None  # the run's rate when `start` is reached

        def _on_rollout_end(self) -> None:  # an update follows
            if self.num_timesteps < start:
                return
            if self.start_lr is None:
                progress = self.model._current_progress_remaining
                self.start_lr = float(self.model.lr_schedule(progress))
            lr = geometric(self.num_timesteps, start, end, self.start_lr, final_lr)
            self.model.lr_schedule = lambda _progress: lr

        def _on_step(self) -> bool:
            return True

    return _LearningRateDecay()
