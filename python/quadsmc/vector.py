"""The native vector env: ``gymnasium.make_vec("QuadSMC-v0", num_envs=N)``."""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadsmc import _args, _core
from quadsmc.envs import (
    action_space,
    check_options,
    check_seed,
    make_config,
    observation_space,
)

__all__ = ["QuadSMCVectorEnv"]


class QuadSMCVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`quadsmc.QuadSMCEnv` stepped together by the Rust core.

    One ``step`` call steps every env in parallel (rayon, all cores, the GIL released) and
    returns fresh numpy arrays (one copy from the core's contiguous buffers):
    observations ``(N, 24)`` float32, rewards ``(N,)`` **float32**, ``terminated`` and
    ``truncated`` ``(N,)`` bool.

    Autoreset is **same-step** (``metadata["autoreset_mode"] == AutoresetMode.SAME_STEP``): an
    env whose episode ends in a step is reset within it, so its row of the returned
    observations is the first of the next episode; the last observation of the ended episode
    is in ``info["final_obs"][i]`` (an object array, ``None`` for envs that did not end;
    ``info["_final_obs"]`` is the mask) and its last info in ``info["final_info"]`` (arrays with
    ``_key`` masks: ``time``, ``errors``, ``end_reason``, ``metrics``). The info is exactly what
    ``gymnasium.vector.SyncVectorEnv(..., autoreset_mode=SAME_STEP)`` over the single envs
    returns.

    Seeding: ``reset(seed=s)`` resets env ``i`` with ``s + i``, so env ``i`` follows the single
    env reset with ``s + i`` bit for bit; ``seed`` may also be a list of per-env seeds.

    Arguments: those of :class:`quadsmc.QuadSMCEnv` (without ``render_mode``), plus
    ``num_envs`` and ``num_threads`` (a private thread pool of that size; default: rayon's
    global pool, one thread per core). Each step hands the work to the pool and waits, which
    costs tens of µs: the vector env pays off from a few dozen envs on (one env is stepped on
    the calling thread).
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 (gymnasium's convention)
        "autoreset_mode": AutoresetMode.SAME_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        num_envs: int = 1,
        num_threads: Optional[int] = None,
        render_mode: Optional[str] = None,
        **kwargs: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                f"the vector env does not render (render_mode={render_mode!r}); "
                "render a single QuadSMC-v0 env instead"
            )
        num_envs = _args.count("num_envs", num_envs)
        if num_threads is not None:
            num_threads = _args.count("num_threads", num_threads)
        self.config = make_config(**kwargs)
        self._kwargs = dict(kwargs)
        self._venv = _core.VecEnv(self.config, int(num_envs), num_threads)
        self.num_envs = int(num_envs)
        self.num_threads = num_threads
        self.render_mode = None
        self.single_observation_space = observation_space()
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[Optional[int]]]] = None,
        options: Optional[dict[str, Any]] = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every env (env ``i`` with ``seed + i``, or ``seed[i]`` for a list)."""
        check_options(options)
        if isinstance(seed, (list, tuple)):
            seeds = [check_seed(s) for s in seed]
            super().reset(seed=None)
            return self._venv.reset(seeds=seeds)
        seed = check_seed(seed)
        if seed is not None and seed + self.num_envs > 2**64:
            raise ValueError(
                f"invalid value for `seed`: env i is reset with seed + i, and {seed} + "
                f"{self.num_envs - 1} is past 2**64 - 1 (pass a list of seeds instead)"
            )
        super().reset(seed=seed)
        return self._venv.reset(seed)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every env with its row of ``actions`` (``(num_envs, 4)``)."""
        return self._venv.step(actions)

    def close_extras(self, **kwargs: Any) -> None:
        pass

    @property
    def native(self) -> _core.VecEnv:
        """The native vector env (``quadsmc._core.VecEnv``)."""
        return self._venv

    def state(self, index: int) -> dict[str, Any]:
        """The true state of env ``index``."""
        return self._venv.state(index)

    def __getstate__(self) -> dict[str, Any]:
        return {"num_envs": self.num_envs, "num_threads": self.num_threads, **self._kwargs}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state)  # type: ignore[misc]

    def __repr__(self) -> str:
        return f"QuadSMCVectorEnv({self.config!r}, num_envs={self.num_envs})"
