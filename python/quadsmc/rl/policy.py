"""A learned policy as the benchmark and training fly it, and the one way both measure a flight.

:class:`LearnedPolicy` is a trained SB3 model as a deterministic function ``obs → action`` with
its observation normaliser and memory; :func:`rollout` flies any such callable through one
episode of the env's native core with the physics-rate recording on, and :func:`measure` turns
the recorded signals into the benchmark's row (``quadsmc._core.metrics_of``).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Union

import numpy as np

from quadsmc import _core
from quadsmc._optional import require, require_rl
from quadsmc.gym.env import make_config
from quadsmc.rl.memory import ErrorIntegral, memory_from_record

__all__ = ["SUCCESS_RADIUS", "LearnedPolicy", "env_kwargs", "measure", "rollout"]

SUCCESS_RADIUS = 0.05
"""A task succeeds when flown to the end without a crash and the final position error is below
this, m."""


class LearnedPolicy:
    """A trained SB3 policy as a deterministic function ``obs (24,) → action (4,)``, with the
    observation normaliser it was trained with, its memory if it was trained with one
    (:class:`quadsmc.rl.memory.ErrorIntegral`: the integral of the position error, restarted by
    :meth:`reset`), and its env's action mode and rate."""

    def __init__(
        self,
        model: Any,
        mean: Optional[np.ndarray] = None,
        var: Optional[np.ndarray] = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        action_mode: str = "rotor_speeds",
        control_hz: float = 100.0,
        name: str = "policy",
        memory: Optional[ErrorIntegral] = None,
    ) -> None:
        torch = require("torch", "rl", "learned policies")

        self.model = model
        self.torch = torch
        self.mean = None if mean is None else np.asarray(mean, dtype=np.float64)
        self.std = None if var is None else np.sqrt(np.asarray(var, dtype=np.float64) + epsilon)
        self.clip_obs = clip_obs
        self.action_mode = action_mode
        self.control_hz = control_hz
        self.name = name
        self.memory = memory
        self._fresh = True

    @classmethod
    def from_model(
        cls,
        model: Any,
        norm: Any = None,
        action_mode: str = "rotor_speeds",
        name: str = "policy",
        memory: Optional[ErrorIntegral] = None,
    ) -> LearnedPolicy:
        """From a live SB3 model and its ``VecNormalize`` (or ``None``), e.g. during training.
        A ``VecNormalize`` that scales only the reward (``norm_obs=False``) leaves the
        observation as it is. ``memory``: a single-env copy of the training memory."""
        if norm is None or not norm.norm_obs:
            return cls(model, action_mode=action_mode, name=name, memory=memory)
        rms: Any = norm.obs_rms
        return cls(
            model,
            rms.mean.copy(),
            rms.var.copy(),
            norm.clip_obs,
            norm.epsilon,
            action_mode=action_mode,
            name=name,
            memory=memory,
        )

    @classmethod
    def load(cls, directory: Union[str, Path], name: Optional[str] = None) -> LearnedPolicy:
        """From a ``quadsmc train`` output directory (``model.zip``, ``normalize.json``,
        ``training.json``)."""
        require_rl()
        sb3 = require("stable_baselines3", "rl", "learned policies")
        PPO, SAC = sb3.PPO, sb3.SAC

        d = Path(directory)
        record = json.loads((d / "training.json").read_text())
        algo: Any = {"ppo": PPO, "sac": SAC}[record["algo"]]
        model = algo.load(d / "model.zip", device="cpu")
        norm_path = d / "normalize.json"
        kw: dict[str, Any] = {}
        if norm_path.exists():
            n = json.loads(norm_path.read_text())
            kw = {"mean": n["mean"], "var": n["var"], "clip_obs": n["clip_obs"],
                  "epsilon": n["epsilon"]}
        return cls(
            model,
            action_mode=record.get("action_mode", "rotor_speeds"),
            control_hz=record.get("control_hz", 100.0),
            name=name or d.name,
            memory=memory_from_record(record),
            **kw,
        )

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float64)
        if self.memory is not None:
            row = o.reshape(1, -1)
            fresh, self._fresh = self._fresh, False
            o = (self.memory.start(row) if fresh else self.memory.step(row, np.zeros(1)))[0]
        if self.mean is not None and self.std is not None:
            o = np.clip((o - self.mean) / self.std, -self.clip_obs, self.clip_obs)
        with self.torch.no_grad():
            t = self.torch.as_tensor(o, dtype=self.torch.float32).reshape(1, -1)
            a = self.model.policy._predict(t, deterministic=True).numpy().reshape(-1)
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def reset(self) -> None:
        """A new episode: the memory (if any) restarts at the next observation."""
        self._fresh = True


def env_kwargs(task: Mapping[str, Any], mode: str, control_hz: float, ground: bool) -> dict:
    kw = dict(task)
    kw.update(action_mode=mode, control_hz=control_hz, ground=ground)
    return kw


def rollout(
    policy: Callable[[np.ndarray], np.ndarray],
    task: Mapping[str, Any],
    *,
    seed: int = 0,
    action_mode: Optional[str] = None,
    control_hz: Optional[float] = None,
    ground: bool = True,
    metrics: str = "full",
) -> dict[str, Any]:
    """Flies ``policy`` (a callable ``obs → action``; ``reset()`` called if it has one) through
    one episode of the env built from ``task`` (env arguments: ``scenario``, ``task``, ...) and
    returns its row: metrics from the physics-rate record, crash, end reason, final error."""
    mode = str(action_mode or getattr(policy, "action_mode", "rotor_speeds"))
    hz = float(control_hz if control_hz is not None else getattr(policy, "control_hz", 100.0))
    config = make_config(**env_kwargs(task, mode, hz, ground))
    env = _core.Env(config)
    env.set_recording(True)
    obs, _ = env.reset(seed)
    reset = getattr(policy, "reset", None)
    if callable(reset):
        reset()
    terminated = truncated = False
    info: dict[str, Any] = {}
    t0 = time.perf_counter()
    while not (terminated or truncated):
        action = np.asarray(policy(obs), dtype=np.float32)
        if not np.all(np.isfinite(action)):
            info = {"end_reason": "non_finite_action", "time": info.get("time", 0.0)}
            terminated = True
            break
        obs, _, terminated, truncated, info = env.step(action)
    rec = env.recording()
    assert rec is not None
    return measure(
        rec["errors"], rec["wrench"], rec["rotor_speeds"], rec["dt"],
        duration=config.episode_seconds,
        crashed=bool(terminated),
        end_reason=str(info.get("end_reason", "time_limit")),
        metrics=metrics,
        seconds=time.perf_counter() - t0,
    )


def measure(
    errors: np.ndarray,
    wrench: np.ndarray,
    rotor_speeds: np.ndarray,
    dt: float,
    *,
    duration: float,
    crashed: bool,
    end_reason: str,
    metrics: str,
    seconds: float,
) -> dict[str, Any]:
    n = errors.shape[0]
    row: dict[str, Any] = {
        "crashed": crashed,
        "end_reason": end_reason,
        "time_flown": n * dt,
        "duration": duration,
        "wall_seconds": seconds,
    }
    finite = n > 0 and bool(np.all(np.isfinite(errors)))
    if n == 0 or not finite:
        row.update(final_position_error=None, metrics=None, success=False)
        return row
    m = _core.metrics_of(errors, wrench, rotor_speeds, dt, metrics=metrics)
    final = float(np.linalg.norm(errors[-1, 3:6]))
    row["final_position_error"] = final
    row["success"] = (not crashed) and final < SUCCESS_RADIUS
    row["metrics"] = m
    return row
