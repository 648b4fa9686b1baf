"""The benchmark's controllers as policies for the gym env.

Each class wraps a Rust controller of ``quadsmc-controllers`` (``quadsmc._core.Controller``)
built for one env configuration (nominal vehicle, scenario ε, control period, action mode) and
has ``predict(obs)`` like a stable-baselines3 policy::

    env = gym.make("QuadSMC-v0", scenario="hover")
    policy = quadsmc.control.controllers.SE3(env)
    obs, _ = env.reset(seed=0)
    policy.reset()
    while True:
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break

The observation carries what the controllers need (errors, ``R``, continuous yaw error, body
rates, reference acceleration and yaw rate/acceleration): the controller sees the measurement
rebuilt with the reference at the origin (see ``Controller.reconstruct``). Its command becomes
the env's normalised action for the action mode, clipped to ``[-1, 1]``:

* ``rotor_speeds``: the controller's rotor speeds (prioritised allocation: thrust, then roll and
  pitch, then yaw, within ``[0, ω_max]``);
* ``wrench``: its wrench ``U1..U4``, normalised (the paper's SMC gains ask for far more torque
  than the normalised range holds and do not fly there; PID and SE(3) do);
* ``attitude``: its thrust and attitude set-points, tracked by the env's MSMC attitude loop
  (not the controller's own attitude loops).

The controllers run at the env's control rate; the paper's run at 1 kHz
(``control_hz=1000``). ``quadsmc.fly`` flies them in Rust without the gym env.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional, Union

import numpy as np

from quadsmc import _core
from quadsmc.gym.env import make_config

__all__ = [
    "MSMC",
    "PID",
    "SE3",
    "SMC",
    "SSFSMC",
    "SSMC",
    "ControllerPolicy",
    "config_of",
    "make",
]

GainsLike = Union[None, str, Mapping[str, Any]]


def config_of(env: Any) -> _core.EnvConfig:
    """The ``EnvConfig`` of an env, a wrapped env, a vector env (gymnasium or SB3) or a config."""
    if isinstance(env, _core.EnvConfig):
        return env
    for candidate in (env, getattr(env, "unwrapped", None), getattr(env, "venv", None)):
        config = getattr(candidate, "config", None)
        if isinstance(config, _core.EnvConfig):
            return config
    inner = getattr(env, "venv", None)
    if inner is not None and inner is not env:
        return config_of(inner)
    raise TypeError(
        f"cannot find the QuadSMC configuration of {type(env).__name__}: pass a QuadSMC env "
        "(single, vector or SB3) or a quadsmc.EnvConfig"
    )


class ControllerPolicy:
    """A benchmark controller driving QuadSMC envs of one configuration.

    Args:
        env: the env (or vector env, or ``EnvConfig``) to drive; ``None`` builds the
            configuration from ``config_kwargs`` (the arguments of :class:`quadsmc.QuadSMCEnv`).
        gains: ``"paper"`` (Table 2, the sliding-mode controllers) / ``"default"`` (PID, SE(3)),
            ``"rotors"`` (the sliding-mode gains tuned for clamped rotors, flown with the rotor
            cascade: tilt-compensated thrust, tilt set-points clamped; PID and SE(3) keep their
            defaults), a gains ``.json`` file (sliding-mode) or a dict of gain fields
            overriding the preset (e.g. ``{"lambda": [...]}`` or ``{"position_kp": [...]}``).
    """

    kind: str = ""

    def __init__(
        self, env: Any = None, gains: GainsLike = None, **config_kwargs: Any
    ) -> None:
        if not self.kind:
            raise TypeError("use one of SMC, SSMC, SSFSMC, MSMC, PID, SE3 or make(name)")
        if env is not None and config_kwargs:
            raise TypeError("pass either env or configuration keyword arguments, not both")
        config = config_of(env) if env is not None else make_config(**config_kwargs)
        self.gains = dict(gains) if isinstance(gains, Mapping) else gains
        self._controller = _core.Controller(self.kind, config, self.gains)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """``(action, None)`` for an observation ``(24,)`` or a batch ``(n, 24)`` (one controller
        state per row; a change of batch size starts fresh controllers). ``episode_start`` (a
        bool or one per row) resets the controller of the rows whose episode starts with this
        observation; ``state`` and ``deterministic`` are accepted for SB3 compatibility
        (controllers are deterministic). Actions are float32 in ``[-1, 1]``; a diverged
        controller's NaN is passed on (the env refuses it)."""
        return self._controller.act(observation, episode_start), None

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action alone."""
        return self._controller.act(observation, None)

    def reset(self) -> None:
        """Forgets the controller state (call it when the env is reset)."""
        self._controller.reset()

    @property
    def name(self) -> str:
        """Display name (``"MSMC"``, ``"PID"``, ...)."""
        return self._controller.name

    @property
    def config(self) -> _core.EnvConfig:
        return self._controller.config

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self._controller.dt

    @property
    def spec(self) -> dict[str, Any]:
        """The controller's description (type and gains), as ``quadsmc.fly`` takes it."""
        import json

        return json.loads(self._controller.spec_json())

    def reconstruct(self, observation: np.ndarray) -> dict[str, np.ndarray]:
        """The measurement and reference the controller sees for an observation."""
        return self._controller.reconstruct(observation)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config!r})"


class SMC(ControllerPolicy):
    """Sliding-mode control with the sign reaching law (paper gains by default)."""

    kind = "smc"


class SSMC(ControllerPolicy):
    """S-SMC: the saturation reaching law (boundary layer μ)."""

    kind = "s-smc"


class SSFSMC(ControllerPolicy):
    """SSF-SMC: the smooth sign function law (ε from the scenario)."""

    kind = "ssf-smc"


class MSMC(ControllerPolicy):
    """MSMC: the paper's modified exponential reaching law."""

    kind = "msmc"


class PID(ControllerPolicy):
    """Cascaded PID baseline (default gains)."""

    kind = "pid"


class SE3(ControllerPolicy):
    """Geometric SE(3) baseline (Lee et al.; default gains scaled to the vehicle)."""

    kind = "se3"


_BY_NAME: dict[str, type[ControllerPolicy]] = {
    c.kind: c for c in (SMC, SSMC, SSFSMC, MSMC, PID, SE3)
}


def make(
    name: str, env: Any = None, gains: GainsLike = None, **config_kwargs: Any
) -> ControllerPolicy:
    """A controller by name: ``smc``, ``s-smc``, ``ssf-smc``, ``msmc``, ``pid``, ``se3``."""
    key = name.strip().lower().replace("_", "-")
    key = {"ssmc": "s-smc", "ssfsmc": "ssf-smc", "se(3)": "se3"}.get(key, key)
    if key not in _BY_NAME:
        raise ValueError(
            f"unknown controller {name!r} (expected one of: {', '.join(_BY_NAME)})"
        )
    return _BY_NAME[key](env, gains, **config_kwargs)


def _kind_and_gains(controller: Union[str, ControllerPolicy]) -> tuple[str, Optional[Any]]:
    if isinstance(controller, ControllerPolicy):
        return controller.kind, controller.gains
    return controller, None
