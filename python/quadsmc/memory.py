"""Policy memory: the running integral of the position error, appended to the observation.

A static policy (an MLP of the observation) has no way to cancel a steady offset: at its fixed
point the error it sees maps to the hover command, and nothing drives that error to zero. A PI
controller cancels it with an integral state; :class:`ErrorIntegral` gives a policy the same
state, computed from what it observes (the position error ``obs[0:3]``, noise included), so it
is part of the policy, not of the environment: the env and its observation space are unchanged.

``I_k = clip(I_{k-1} + e_k Δt, ±limit)`` per axis, with ``I`` zero before an episode's first
observation (``Δt`` the control period, ``limit`` in m·s against wind-up during the climb).
Training wraps the vector env with :func:`VecErrorIntegral` (rl-zoo3's ``vec_env_wrapper`` key
in the hyperparameter file); :class:`quadsmc.benchmark.LearnedPolicy` keeps one
:class:`ErrorIntegral` for the single env it flies, reset with the episode.

>>> import numpy as np
>>> mem = ErrorIntegral(n_envs=1, dt=0.01, limit=1.0)
>>> obs = np.zeros((1, 24), np.float32); obs[0, 0] = 0.5
>>> mem.start(obs).shape
(1, 27)
>>> round(float(mem.step(obs, np.array([False]))[0, 24]), 6)
0.01
"""

from __future__ import annotations

from typing import Any, Mapping, Optional

import numpy as np

from quadsmc._optional import require

__all__ = ["MEMORY_DIM", "ErrorIntegral", "VecErrorIntegral"]

#: Components :class:`ErrorIntegral` appends: the integral of the x, y, z position error.
MEMORY_DIM = 3


class ErrorIntegral:
    """The clipped running integral of the position error of ``n_envs`` envs, m·s.

    ``dt``: the control period, s (0.01 at the env's default 100 Hz); ``limit``: the bound on
    each axis, m·s (positive)."""

    def __init__(self, n_envs: int = 1, dt: float = 0.01, limit: float = 1.0) -> None:
        if not (isinstance(n_envs, int) and n_envs >= 1):
            raise ValueError(f"n_envs must be a positive int, got {n_envs!r}")
        for name, v in (("dt", dt), ("limit", limit)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and positive, got {v!r}")
        self.dt = float(dt)
        self.limit = float(limit)
        self.value = np.zeros((n_envs, MEMORY_DIM))

    def config(self) -> dict[str, float]:
        """What rebuilds it (``ErrorIntegral(**config)`` with ``n_envs``): its ``dt`` and
        ``limit``."""
        return {"dt": self.dt, "limit": self.limit}

    def _check(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs)
        if o.ndim != 2 or o.shape[0] != self.value.shape[0] or o.shape[1] < 3:
            raise ValueError(
                f"expected observations of shape ({self.value.shape[0]}, 24), got {o.shape}"
            )
        return o

    def _integrate(self, obs: np.ndarray, value: np.ndarray) -> np.ndarray:
        return np.clip(value + obs[:, :3].astype(np.float64) * self.dt, -self.limit, self.limit)

    def _out(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([obs, self.value.astype(obs.dtype)], axis=1)

    def start(self, obs: np.ndarray) -> np.ndarray:
        """Every env starts an episode at ``obs``: the integrals restart from it."""
        o = self._check(obs)
        self.value = self._integrate(o, np.zeros_like(self.value))
        return self._out(o)

    def step(self, obs: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """The next observations; ``starts[i]``: env ``i``'s is the first of a new episode
        (autoreset), so its integral restarts."""
        o = self._check(obs)
        previous = np.where(np.asarray(starts, dtype=bool)[:, None], 0.0, self.value)
        self.value = self._integrate(o, previous)
        return self._out(o)

    def terminal(self, i: int, obs: np.ndarray) -> np.ndarray:
        """Env ``i``'s last observation of the episode that just ended, augmented with the
        integral it would have had (before :meth:`step` restarts it)."""
        o = np.asarray(obs).reshape(1, -1)
        v = self._integrate(o, self.value[i : i + 1])
        return np.concatenate([o[0], v[0].astype(o.dtype)])


def VecErrorIntegral(venv: Any, dt: float = 0.01, limit: float = 1.0) -> Any:
    """``venv`` (an SB3 ``VecEnv`` of ``QuadSMC-v0``) with the observation augmented by
    :class:`ErrorIntegral` (24 + 3 components). Apply it below ``VecNormalize`` so the
    normaliser sees the integral too."""
    vec_env = require("stable_baselines3.common.vec_env", "rl")
    spaces = require("gymnasium.spaces", "rl")

    class _VecErrorIntegral(vec_env.VecEnvWrapper):  # type: ignore[misc, name-defined]
        def __init__(self, venv: Any) -> None:
            base = venv.observation_space
            n = base.shape[0] + MEMORY_DIM
            space = spaces.Box(-np.inf, np.inf, (n,), dtype=base.dtype)
            super().__init__(venv, observation_space=space)
            self.memory = ErrorIntegral(venv.num_envs, dt, limit)

        def reset(self) -> np.ndarray:
            return self.memory.start(self.venv.reset())

        def step_wait(self) -> Any:
            obs, rewards, dones, infos = self.venv.step_wait()
            for i in np.flatnonzero(dones):
                info: Mapping[str, Any] = infos[i]
                if "terminal_observation" in info:
                    infos[i]["terminal_observation"] = self.memory.terminal(
                        int(i), info["terminal_observation"]
                    )
            return self.memory.step(obs, dones), rewards, dones, infos

    return _VecErrorIntegral(venv)


def memory_from_record(record: Mapping[str, Any]) -> Optional[ErrorIntegral]:
    """The single-env memory of a policy from its ``training.json`` (``None`` if it has none)."""
    cfg = record.get("error_integral")
    return None if not cfg else ErrorIntegral(1, float(cfg["dt"]), float(cfg["limit"]))
