"""A learned policy as the benchmark and training fly it, and the one way both measure a flight.

:class:`LearnedPolicy` is a trained SB3 model as a deterministic function ``obs → action`` with
its observation normaliser and memory; :func:`rollout` flies any such callable through one
episode of the env's native core with the physics-rate recording on, and :func:`measure` turns
the recorded signals into the benchmark's row (``quadsmc._core.metrics_of``).
"""

from __future__ import annotations

import io
import json
import math
import time
import zipfile
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Union

import numpy as np

from quadsmc import _core
from quadsmc._core import ACT_DIM, ACTION_MODES, OBS_DIM
from quadsmc._optional import require, require_rl
from quadsmc.gym.env import make_config
from quadsmc.rl.memory import ErrorIntegral, memory_from_record

__all__ = ["ALGOS", "SUCCESS_RADIUS", "LearnedPolicy", "env_kwargs", "load_model", "measure",
           "rollout"]

ALGOS = ("ppo", "sac")
"""The algorithms whose policies :func:`load_model` rebuilds."""

POLICY_ENV_OPTIONS = ("residual",)
"""Env arguments that belong to the policy rather than to the task it flies: the residual
mode's base controller (a policy trained over the SSF-SMC flies over the SSF-SMC)."""

SUCCESS_RADIUS = 0.05
"""A task succeeds when flown to the end without a crash and the final position error is below
this, m."""


class LearnedPolicy:
    """A trained SB3 policy as a deterministic function ``obs (24,) → action (4,)``, with the
    observation normaliser it was trained with, its memory if it was trained with one
    (:class:`quadsmc.rl.memory.ErrorIntegral`: the integral of the position error, restarted by
    :meth:`reset`), and its env's action mode, rate and ``env_options`` (the env arguments
    the policy was trained with beyond the task's: the ``residual`` mode's base controller)."""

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
        env_options: Optional[Mapping[str, Any]] = None,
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
        self.env_options = dict(env_options or {})
        self._fresh = True

    @classmethod
    def from_model(
        cls,
        model: Any,
        norm: Any = None,
        action_mode: str = "rotor_speeds",
        name: str = "policy",
        memory: Optional[ErrorIntegral] = None,
        env_options: Optional[Mapping[str, Any]] = None,
    ) -> LearnedPolicy:
        """From a live SB3 model and its ``VecNormalize`` (or ``None``), e.g. during training.
        A ``VecNormalize`` that scales only the reward (``norm_obs=False``) leaves the
        observation as it is. ``memory``: a single-env copy of the training memory."""
        if norm is None or not norm.norm_obs:
            return cls(model, action_mode=action_mode, name=name, memory=memory,
                       env_options=env_options)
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
            env_options=env_options,
        )

    @classmethod
    def load(cls, directory: Union[str, Path], name: Optional[str] = None) -> LearnedPolicy:
        """From a ``quadsmc train`` output directory (``model.zip``, ``normalize.json``,
        ``training.json``), read as data: nothing in it is unpickled (:func:`load_model`).
        A file that is missing, damaged or does not fit the others is a ``ValueError`` naming
        the file and the field."""
        require_rl()
        d = Path(directory)
        record = _json_object(d / "training.json")
        where = d / "training.json"
        algo = record.get("algo")
        if algo not in ALGOS:
            raise ValueError(f"{where}: unknown algorithm `algo` {algo!r} (expected one of: "
                             f"{', '.join(ALGOS)})")
        action_mode = record.get("action_mode", "rotor_speeds")
        if action_mode not in ACTION_MODES:
            raise ValueError(f"{where}: unknown `action_mode` {action_mode!r} (expected one "
                             f"of: {', '.join(ACTION_MODES)})")
        control_hz = _positive(where, "control_hz", record.get("control_hz", 100.0))
        try:
            memory = memory_from_record(record)
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{where}: invalid `error_integral`: {_one_line(e)}") from None
        env_kw = record.get("env_kwargs") or {}
        if not isinstance(env_kw, dict):
            raise ValueError(f"{where}: `env_kwargs` must be an object, got {env_kw!r}")
        env_options = {k: env_kw[k] for k in POLICY_ENV_OPTIONS if k in env_kw}
        obs_dim = OBS_DIM + (0 if memory is None else memory.dim)
        model = load_model(d / "model.zip", algo, obs_dim)
        norm_path = d / "normalize.json"
        kw: dict[str, Any] = _normalizer(norm_path, obs_dim) if norm_path.exists() else {}
        return cls(
            model,
            action_mode=action_mode,
            control_hz=control_hz,
            name=name or d.name,
            memory=memory,
            env_options=env_options,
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


class LoadedModel:
    """What :func:`load_model` gives: the rebuilt SB3 policy (``policy``, the object
    :class:`LearnedPolicy` calls, as on a live model) and the algorithm it came from."""

    def __init__(self, algo: str, policy: Any) -> None:
        self.algo = algo
        self.policy = policy


def load_model(path: Union[str, Path], algo: str, obs_dim: int = OBS_DIM) -> LoadedModel:
    """The policy of an SB3 ``model.zip`` without unpickling anything: ``SB3.load`` decodes
    the archive's ``data`` with cloudpickle (a crafted file runs code), so only its plain JSON
    entries are read here (``policy_kwargs``, ``use_sde``; an entry holding a pickled object
    is refused), the policy is built for ``algo`` (``MlpPolicy``, the env's
    ``obs_dim``-dimensional observation, its 4 actions in [-1, 1]) and ``policy.pth`` is
    loaded into it with ``torch.load(weights_only=True)`` (tensors only) and
    ``load_state_dict`` (every parameter, each of its shape). The same weights as
    ``SB3.load``, hence the same actions, bit for bit."""
    torch = require("torch", "rl", "learned policies")
    gym = require("gymnasium", "rl", "learned policies")
    policies = {
        "ppo": lambda: require("stable_baselines3.common.policies", "rl").ActorCriticPolicy,
        "sac": lambda: require("stable_baselines3.sac.policies", "rl").SACPolicy,
    }
    if algo not in policies:
        raise ValueError(f"unknown algorithm {algo!r} (expected one of: {', '.join(ALGOS)})")
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such model file (a quadsmc train directory holds "
                         "model.zip)")
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
            weights = z.read("policy.pth")
    except (zipfile.BadZipFile, KeyError, EOFError, OSError, UnicodeDecodeError,
            RecursionError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a readable SB3 model (truncated or damaged?): "
                         f"{_one_line(e)}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: its `data` is not a JSON object")
    policy_kwargs = data.get("policy_kwargs", {})
    if not isinstance(policy_kwargs, dict) or _pickled(policy_kwargs):
        raise ValueError(f"{path}: `policy_kwargs` holds a pickled object; quadsmc reads only "
                         "plain ones (numbers, lists, dicts of them) and unpickles nothing")
    use_sde = data.get("use_sde", False)
    if not isinstance(use_sde, bool):
        raise ValueError(f"{path}: `use_sde` must be true or false, got {use_sde!r}")
    inf = float("inf")
    obs_space = gym.spaces.Box(-inf, inf, (obs_dim,), np.float32)
    act_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
    try:
        # SAC keeps use_sde in policy_kwargs too (SB3 puts it there); PPO passes it apart
        kwargs = {"use_sde": use_sde, **policy_kwargs}
        if algo == "ppo":
            # The weights are replaced by the file's at once: skip the random orthogonal
            # initialisation, which in a process forked after torch ran waits for ever on
            # torch's thread pool (and costs time for nothing).
            kwargs["ortho_init"] = False
        policy = policies[algo]()(obs_space, act_space, lambda _: 0.0, **kwargs)
    except (TypeError, ValueError, KeyError, AssertionError, RuntimeError) as e:
        raise ValueError(f"{path}: its `policy_kwargs` do not build a {algo} policy: "
                         f"{_one_line(e)}") from None
    try:
        # weights_only: torch's restricted unpickler, tensors and plain containers only
        state = torch.load(io.BytesIO(weights), map_location="cpu", weights_only=True)
        policy.load_state_dict(state, strict=True)
    except Exception as e:  # torch raises RuntimeError, UnpicklingError, EOFError, ...
        raise ValueError(f"{path}: its policy.pth is not the weights of a {algo} policy "
                         f"with a {obs_dim}-dimensional observation (the algorithm or memory "
                         f"of training.json does not match the model, or the file is damaged): "
                         f"{_one_line(e)}") from None
    policy.set_training_mode(False)
    return LoadedModel(algo, policy)


def _pickled(v: Any) -> bool:
    """Whether SB3's JSON holds a cloudpickled object (a ``:serialized:`` entry) in ``v``."""
    if isinstance(v, dict):
        return ":serialized:" in v or any(_pickled(x) for x in v.values())
    if isinstance(v, list):
        return any(_pickled(x) for x in v)
    return False


def _one_line(e: BaseException) -> str:
    lines = [x.strip() for x in str(e).splitlines() if x.strip()]
    return f"{type(e).__name__}: {lines[0] if lines else ''}"


def _json_object(path: Path) -> dict[str, Any]:
    """The JSON object in ``path``; a missing, unreadable or non-object file is a
    ``ValueError`` naming it."""
    if not path.is_file():
        raise ValueError(f"{path}: no such file (a quadsmc train directory holds it)")
    try:
        value = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, RecursionError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not valid JSON (truncated?): {_one_line(e)}") from None
    if not isinstance(value, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(value).__name__}")
    return value


def _positive(path: Path, key: str, v: Any) -> float:
    if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
            or v <= 0):
        raise ValueError(f"{path}: `{key}` must be a finite positive number, got {v!r}")
    return float(v)


def _normalizer(path: Path, obs_dim: int) -> dict[str, Any]:
    """``normalize.json`` checked: ``mean`` and ``var`` of ``obs_dim`` finite numbers (``var``
    not negative: its square root scales the observation), ``clip_obs`` and ``epsilon``
    finite and positive. A NaN here would make every action NaN, silently."""
    n = _json_object(path)
    out: dict[str, Any] = {}
    for key in ("mean", "var"):
        if key not in n:
            raise ValueError(f"{path}: missing `{key}`")
        v = n[key]
        ok = (isinstance(v, list) and len(v) == obs_dim
              and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v))
        if not ok:
            raise ValueError(f"{path}: `{key}` must be a list of {obs_dim} numbers (the "
                             "policy's observation)")
        a = np.asarray(v, dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(a) | ((a < 0) if key == "var" else False))
        if bad.size:
            what = "finite and not negative" if key == "var" else "finite"
            raise ValueError(f"{path}: `{key}[{bad[0]}]` = {a[bad[0]]!r} (must be {what})")
        out[key] = v
    for key in ("clip_obs", "epsilon"):
        if key not in n:
            raise ValueError(f"{path}: missing `{key}`")
        out[key] = _positive(path, key, n[key])
    return out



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
    task = {**task, **getattr(policy, "env_options", {})}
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
