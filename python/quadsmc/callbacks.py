"""Training callbacks for the hyperparameter file's ``callback`` key (rl-zoo3's format).

A Gaussian policy is trained with its exploration noise on and flown without it (the benchmark
flies the mean action). Where the plant is not linear in the action (rotors clamped to
``[0, ω_max]``, a prioritising mixer, tilt that takes thrust from the vertical) the mean of the
noisy flight is not the flight of the mean action, so a policy whose noisy flight holds the
set-point can settle off it when flown deterministically: the first heading-frame PPO hovered
9 cm low without noise and 3 cm low with its own noise on (docs/BENCHMARK.md).
:func:`ExplorationDecay` narrows the noise over the last part of training so the policy ends up
trained on the flight it will fly.

In ``quadsmc/hyperparams/ppo.yml``::

    callback:
      - quadsmc.callbacks.ExplorationDecay: {start: 3.0e6, end: 4.0e6, final_std: 0.05}
"""

from __future__ import annotations

import math
from typing import Any

from quadsmc._optional import require

__all__ = ["ExplorationDecay", "std_cap"]


def std_cap(steps: float, start: float, end: float, start_std: float, final_std: float) -> float:
    """The largest action std allowed after ``steps`` environment steps: no cap (``inf``)
    before ``start``, then geometric from ``start_std`` at ``start`` to ``final_std`` at ``end``,
    and ``final_std`` after.

    >>> std_cap(0, 10, 20, 0.4, 0.1)
    inf
    >>> round(std_cap(15, 10, 20, 0.4, 0.1), 6)
    0.2
    >>> std_cap(30, 10, 20, 0.4, 0.1)
    0.1
    """
    if steps < start:
        return math.inf
    if steps >= end:
        return final_std
    f = (steps - start) / (end - start)
    return math.exp((1.0 - f) * math.log(start_std) + f * math.log(final_std))


def ExplorationDecay(start: float, end: float, final_std: float) -> Any:
    """An SB3 callback that caps a state-independent Gaussian policy's action std (``log_std``:
    PPO, A2C) from step ``start`` on: geometrically from each component's std at ``start`` down
    to ``final_std`` at step ``end`` (:func:`std_cap`), then held there. The cap is applied
    before every rollout, so the samples and their stored log-probabilities come from the
    capped policy; PPO's update may raise ``log_std`` again and the next cap takes it back.
    Before ``start`` it changes nothing: a run with it is the run without it up to ``start``."""
    start, end, final_std = float(start), float(end), float(final_std)
    for name, v in (("start", start), ("end", end), ("final_std", final_std)):
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"ExplorationDecay: {name} must be finite and >= 0, got {v!r}")
    if end <= start:
        raise ValueError(f"ExplorationDecay: end ({end}) must be after start ({start})")
    if final_std <= 0:
        raise ValueError(f"ExplorationDecay: final_std must be > 0, got {final_std}")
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
