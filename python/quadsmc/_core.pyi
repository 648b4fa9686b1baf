"""Type stubs of the native module ``quadsmc._core`` (the pyo3 crate ``quadsmc-python``)."""

from os import PathLike
from typing import Any, Callable, Mapping, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__all__ = [
    "ACTION_MODES",
    "ACT_DIM",
    "BACKENDS",
    "CHANNELS",
    "CONTROLLERS",
    "ENV_CHANNELS",
    "ENV_KEYWORDS",
    "FLY_KEYWORDS",
    "LIMITS",
    "OBS_DIM",
    "OBS_DIM_WIND",
    "OPTIONS",
    "PARAM_NAMES",
    "REPRODUCE_KEYWORDS",
    "SCENARIOS",
    "TUNE_KEYWORDS",
    "Controller",
    "Env",
    "EnvConfig",
    "VecEnv",
    "__version__",
    "bench_native",
    "bench_workload",
    "default_params",
    "evaluate_batch",
    "flight_job",
    "fly_batch",
    "fly_job",
    "metrics_of",
    "reproduce",
    "sample_wind",
    "scenario_json",
    "seed",
    "tune",
]

__version__: str
OBS_DIM: int
OBS_DIM_WIND: int
"""Length of the observation with ``observe_wind`` (``OBS_DIM`` + 3: the wind, m/s)."""
ACT_DIM: int
SCENARIOS: list[str]
ACTION_MODES: list[str]
BACKENDS: list[str]
PARAM_NAMES: list[str]
CHANNELS: list[str]
ENV_CHANNELS: list[str]
LIMITS: dict[str, float]
"""The bounded sizes and rates and their maxima (docs/LIMITS.md)."""
ENV_KEYWORDS: list[str]
"""``EnvConfig``'s keywords (the core's ``EnvOptions``), in signature order."""
FLY_KEYWORDS: list[str]
"""``flight_job``'s keywords (the core's ``FlyOptions``)."""
TUNE_KEYWORDS: list[str]
"""``tune``'s option keywords (the core's ``TuneOptions``)."""
REPRODUCE_KEYWORDS: list[str]
"""``reproduce``'s keywords (the core's ``ReproduceOptions``)."""
OPTIONS: dict[str, dict[str, Any]]
"""``{"env", "flight", "tune", "reproduce"}``: each front end's keywords and their defaults,
serialised from the option struct's ``Default`` (the one definition)."""
CONTROLLERS: list[str]

_ScenarioLike: TypeAlias = Union[str, PathLike[str], Mapping[str, Any]]
_ActionLike: TypeAlias = Union[npt.ArrayLike, Sequence[float]]
_Info: TypeAlias = dict[str, Any]
_WindLike: TypeAlias = Union[bool, str, Mapping[str, Any]]
_AeroLike: TypeAlias = Union[str, Mapping[str, Any]]
_VehicleLike: TypeAlias = Union[str, Mapping[str, Any]]

@final
class EnvConfig:
    """An environment's validated, immutable configuration (picklable)."""

    def __new__(
        cls,
        scenario: Optional[_ScenarioLike] = None,
        *,
        action_mode: str = "rotor_speeds",
        control_hz: float = 100.0,
        physics_hz: float = 1000.0,
        episode_seconds: Optional[float] = None,
        backend: str = "rapier",
        params: Optional[Mapping[str, float]] = None,
        plant_params: Optional[Mapping[str, float]] = None,
        noise: Union[bool, str, Mapping[str, Any], None] = None,
        wind: Optional[_WindLike] = None,
        random_wind: Optional[Mapping[str, Any]] = None,
        observe_wind: bool = False,
        randomize: float = 0.0,
        vehicle: Optional[_VehicleLike] = None,
        omega_max: Optional[float] = None,
        motor_time_constant: Optional[float] = None,
        max_tilt_command: float = 0.6,
        hover_centred: bool = False,
        residual: Optional[Mapping[str, Any]] = None,
        ground: bool = True,
        aero: Optional[_AeroLike] = None,
        reward: Optional[Mapping[str, float]] = None,
        termination: Optional[Mapping[str, Any]] = None,
        task: Optional[Mapping[str, float]] = None,
    ) -> EnvConfig: ...
    @staticmethod
    def from_json(text: str) -> EnvConfig: ...
    def to_json(self) -> str: ...
    def __eq__(self, other: object, /) -> bool: ...
    @property
    def scenario(self) -> str: ...
    @property
    def action_mode(self) -> str: ...
    @property
    def backend(self) -> str: ...
    @property
    def physics_hz(self) -> float: ...
    @property
    def control_hz(self) -> float: ...
    @property
    def substeps(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def episode_rounding(self) -> Optional[float]:
        """Seconds between the episode (a whole number of control steps) and the length
        asked for; ``None`` when exact (``make_config`` warns otherwise)."""
    @property
    def episode_seconds(self) -> float: ...
    @property
    def params(self) -> dict[str, float]: ...
    @property
    def vehicle(self) -> str: ...
    @property
    def omega_max(self) -> float: ...
    @property
    def max_tilt_command(self) -> float: ...

@final
class Env:
    """One environment (``quadsmc_env::QuadEnv``); see ``quadsmc.QuadSMCEnv``."""

    def __new__(cls, config: EnvConfig) -> Env: ...
    def reset(self, seed: Optional[int] = None) -> tuple[npt.NDArray[np.float32], _Info]: ...
    def step(
        self, action: _ActionLike
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, _Info]: ...
    @property
    def config(self) -> EnvConfig: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def obs_dim(self) -> int:
        """Length of the observations: 24, or 27 with ``observe_wind``."""
    @property
    def hover_action(self) -> npt.NDArray[np.float32]: ...
    @property
    def end_reason(self) -> Optional[str]: ...
    def set_recording(self, on: bool) -> None: ...
    def recording(self) -> Optional[dict[str, Any]]: ...
    def state(self) -> dict[str, Any]: ...
    def reference_path(self, n: int = 200) -> npt.NDArray[np.float64]: ...
    def plant_params(self) -> dict[str, float]: ...

@final
class VecEnv:
    """``num_envs`` environments stepped together (GIL released; autoreset ``"same_step"``
    by default, or ``"next_step"``, ``"disabled"``)."""

    def __new__(
        cls,
        config: EnvConfig,
        num_envs: int,
        num_threads: Optional[int] = None,
        autoreset_mode: str = "same_step",
    ) -> VecEnv: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def num_threads(self) -> Optional[int]: ...
    @property
    def obs_dim(self) -> int:
        """Length of each env's observation row: 24, or 27 with ``observe_wind``."""
    @property
    def config(self) -> EnvConfig: ...
    @property
    def autoreset_mode(self) -> str: ...
    def reset(
        self,
        seed: Optional[int] = None,
        seeds: Optional[list[Optional[int]]] = None,
        mask: Optional[list[bool]] = None,
    ) -> tuple[npt.NDArray[np.float32], _Info]: ...
    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float32],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        _Info,
    ]: ...
    def state(self, index: int) -> dict[str, Any]: ...
    def reference_path(self, n: int = 200) -> npt.NDArray[np.float64]: ...
    def __len__(self) -> int: ...

@final
class Controller:
    """A benchmark controller as a policy for envs of one configuration."""

    def __new__(
        cls, name: str, config: EnvConfig, gains: Union[str, Mapping[str, Any], None] = None
    ) -> Controller: ...
    @staticmethod
    def from_spec(config: EnvConfig, spec: Union[str, Mapping[str, Any]]) -> Controller: ...
    @property
    def name(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def config(self) -> EnvConfig: ...
    def spec_json(self) -> str: ...
    def reset(self) -> None: ...
    def act(
        self, obs: npt.ArrayLike, episode_start: Union[bool, npt.ArrayLike, None] = None
    ) -> npt.NDArray[np.float32]: ...
    def reconstruct(self, obs: npt.ArrayLike) -> dict[str, npt.NDArray[np.float64]]: ...

def fly_job(job: Mapping[str, Any], *, metrics: Optional[str] = None) -> dict[str, Any]: ...
def flight_job(
    scenario: Optional[_ScenarioLike] = None,
    *,
    controller: str = "msmc",
    gains: Union[str, Mapping[str, Any], None] = None,
    backend: str = "rapier",
    physics_hz: float = 1000.0,
    control_hz: Optional[float] = None,
    actuator: str = "wrench",
    vehicle: Optional[_VehicleLike] = None,
    omega_max: Optional[float] = None,
    motor_time_constant: Optional[float] = None,
    duration: Optional[float] = None,
    seed: int = 0,
    record_every: Optional[int] = None,
    stop: Union[str, Mapping[str, Any], None] = None,
    params: Optional[Mapping[str, float]] = None,
    plant_params: Optional[Mapping[str, float]] = None,
    noise: Union[bool, str, Mapping[str, Any], None] = None,
    wind: Optional[_WindLike] = None,
    ground: bool = True,
    aero: Optional[_AeroLike] = None,
    metrics: str = "full",
) -> dict[str, Any]: ...
def fly_batch(
    jobs: list[dict[str, Any]], *, metrics: Optional[str] = None, signals: bool = False
) -> list[dict[str, Any]]: ...
def metrics_of(
    errors: npt.NDArray[np.float64],
    wrench: npt.NDArray[np.float64],
    rotor_speeds: npt.NDArray[np.float64],
    dt: float,
    *,
    metrics: Optional[str] = None,
) -> dict[str, Any]: ...
def tune(
    controller: str | None = None,
    scenario: _ScenarioLike | None = None,
    *,
    callback: Callable[[str, dict[str, float]], object] | None = None,
    executor: Callable[[str, npt.NDArray[np.float64]], list[str]] | None = None,
    backend: str = "analytic",
    actuator: str = "wrench",
    vehicle: _VehicleLike | None = None,
    omega_max: float | None = None,
    motor_time_constant: float | None = None,
    params: Mapping[str, float] | None = None,
    extra_scenarios: Sequence[str] | None = None,
    cascade: str | None = None,
    ground: bool = False,
    aero: _AeroLike | None = None,
    wind: _WindLike | None = None,
    cost: str | None = None,
    particles: int = 200,
    iterations: int = 50,
    seed: int = 0,
    duration: float | None = None,
    lower: float = 0.0,
    upper: float = 500.0,
    bound: Mapping[str, tuple[float, float]] | None = None,
    inertia: float = 0.8,
    cognitive: float = 0.8,
    social: float = 1.2,
    velocity_clamp: float | None = None,
    boundary: str = "absorb",
    fix: Mapping[str, float] | None = None,
    warm_start: bool = False,
    initial_gains: str | None = None,
    method: str = "paper",
    threads: int | None = None,
) -> dict[str, Any]: ...
def evaluate_batch(
    problem: str, positions: npt.NDArray[np.float64], *, threads: int | None = None
) -> str: ...
def reproduce(
    *,
    backend: str = "rapier",
    ground: bool = False,
    vehicle: _VehicleLike | None = None,
    aero: _AeroLike | None = None,
    wind: _WindLike | None = None,
    scenarios: list[str] | None = None,
    controllers: list[str] | None = None,
    actuation: str = "ideal",
    seed: int = 0,
    gains: Mapping[str, Mapping[str, Any]] | None = None,
    tilt_limit: float = 0.6,
    variants: bool = True,
    series: bool = True,
    convergence: bool = True,
    metrics: Mapping[str, Any] | None = None,
) -> tuple[dict[str, Any], list[dict[str, Any]], str]: ...
def bench_native(
    config: EnvConfig,
    workload: str = "flight",
    layer: str = "env",
    num_envs: int = 1,
    threads: Optional[int] = None,
    physics_steps: int = 1000,
    min_seconds: float = 0.0,
    repeats: int = 1,
) -> dict[str, Any]: ...
def bench_workload(workload: str) -> dict[str, str]: ...
def scenario_json(scenario: _ScenarioLike) -> str: ...
def default_params() -> dict[str, float]: ...
def sample_wind(
    spec: _WindLike, times: npt.ArrayLike, seed: Optional[int] = None
) -> npt.NDArray[np.float64]:
    """The wind of ``spec`` at ``times``, ``(len(times), 3)`` m/s (``quadsmc.sample_wind``)."""
def seed(seed: object) -> Optional[int]:
    """``None`` or the seed as an int in ``[0, 2**64)``: the one seed check."""
