"""The Gymnasium environment ``QuadSMC-v0`` over the Rust core (``quadsmc._core.Env``)."""

from __future__ import annotations

import os
import warnings
from typing import Any, Mapping, Optional, SupportsFloat, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from quadsmc import _core

__all__ = ["ENV_KEYWORDS", "QuadSMCEnv", "action_space", "make_config", "observation_space"]

ScenarioLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]

_F32_MAX = float(np.finfo(np.float32).max)


def observation_space(obs_dim: int = _core.OBS_DIM) -> spaces.Box:
    """The observation space of ``obs_dim`` floats: 24, or 27 with ``observe_wind`` (the env's
    ``obs_dim``). ``[-1, 1]`` for the rotation matrix, the largest finite float32 for the
    channels without a natural bound, the wind's included (Dryden turbulence is Gaussian, so it
    has none; the env never emits non-finite values)."""
    if obs_dim not in (_core.OBS_DIM, _core.OBS_DIM_WIND):
        raise ValueError(
            f"obs_dim must be {_core.OBS_DIM} or {_core.OBS_DIM_WIND} (with the wind), "
            f"got {obs_dim!r}"
        )
    low = np.full(obs_dim, -_F32_MAX, dtype=np.float32)
    high = np.full(obs_dim, _F32_MAX, dtype=np.float32)
    low[6:15] = -1.0
    high[6:15] = 1.0
    return spaces.Box(low, high, dtype=np.float32)


def action_space() -> spaces.Box:
    """The normalised action space ``Box(-1, 1, (4,), float32)`` of every action mode."""
    return spaces.Box(-1.0, 1.0, shape=(_core.ACT_DIM,), dtype=np.float32)


ENV_KEYWORDS: tuple[str, ...] = tuple(_core.ENV_KEYWORDS)
"""The environment's keyword arguments (those of ``EnvConfig``, after ``scenario``): one list,
kept by the native module; ``make_config``, ``QuadSMCEnv`` and ``QuadSMCVectorEnv`` take
exactly these, and the stub is tested against it."""


def make_config(scenario: ScenarioLike = "hover", **kwargs: Any) -> _core.EnvConfig:
    """A validated :class:`quadsmc._core.EnvConfig` from the arguments of :class:`QuadSMCEnv`
    (``scenario`` and the keywords :data:`ENV_KEYWORDS`, whose defaults are
    ``_core.OPTIONS["env"]``: the core's ``EnvOptions``, which checks them once).

    Raises ``ValueError`` naming the offending argument (out-of-range values) and ``TypeError``
    for unknown arguments and arguments of the wrong type.
    """
    if isinstance(scenario, os.PathLike):
        scenario = os.fspath(scenario)
    config = _core.EnvConfig(scenario, **kwargs)
    rounding = config.episode_rounding
    if rounding is not None:
        warnings.warn(
            f"the episode lasts a whole number of control steps: {config.max_steps} steps, "
            f"{rounding:+.3g} s from the seconds asked for",
            stacklevel=2,
        )
    return config


def check_seed(seed: Any) -> Optional[int]:
    """``None`` or the seed as a Python int in ``[0, 2**64)`` (the core's one seed check,
    ``_core.seed``), before gymnasium's seeding, whose error is not a ``ValueError``."""
    return _core.seed(seed)


def check_options(options: Optional[dict[str, Any]]) -> None:
    """``reset`` takes no options: a non-empty ``options`` is refused (``ValueError``), not
    ignored."""
    if options:
        raise ValueError(
            f"unknown reset option(s) {sorted(map(str, options))}: reset takes no options"
        )



def in_use(error: RuntimeError) -> RuntimeError:
    """``error`` as raised by a native env's method, said plainly when another thread was
    using the same env (pyo3's "Already borrowed"): an env is not thread-safe."""
    if "Already" in str(error) and "borrowed" in str(error):
        return RuntimeError(
            "this env is being stepped or reset by another thread: an env (single or vector) "
            "is not thread-safe; give each thread its own"
        )
    return error

class QuadSMCEnv(gym.Env[np.ndarray, np.ndarray], EzPickle):
    r"""A quadcopter tracking the paper's (or your) reference, simulated by the Rust core.

    Description
    -----------

    The quadcopter of Mahmood, García and Al-Kaff (Drones 2025, Table 1) flies one *scenario*:
    a reference trajectory for ``x, y, z`` and yaw ``ψ``, optionally with the paper's sinusoidal
    disturbance, measurement noise and plant-parameter variation. The plant is a rapier3d rigid
    body over a ground plane (``backend="rapier"``) or the exact Newton–Euler integrator
    (``backend="analytic"``), both in f64 at ``physics_hz``. An environment step holds the action
    for ``physics_hz / control_hz`` physics steps (zero-order hold).

    The vehicle can fly through **wind** (``wind``, ``random_wind``: constant, sinusoidal,
    "1 − cos" gust or Dryden turbulence; uniform in space, a function of time) and, with
    ``aero="full"``, feel the airframe's parasitic drag and the rotors' drag on its airspeed
    and the ground effect; the paper's model (``aero="paper"``, the default) has only Table 1's
    linear drag, which a wind barely moves (docs/AERODYNAMICS.md).

    Scenarios (``quadsmc.SCENARIOS``): ``hover`` (hold (1, 2, 2) m, ψ = 5 rad), ``circle``,
    ``circle_disturbed``, ``input_variation``, ``half_input``, ``noise``, ``param_plus``,
    ``param_minus`` — the paper's flights — or a ``.json``/``.toml`` scenario file, or a dict in
    that format (``quadsmc.scenario_json("hover")`` prints one to start from).

    Action Space
    ------------

    ``Box(-1, 1, (4,), float32)`` in every mode. Components outside ``[-1, 1]`` are **clipped**
    to it by the env (the only change it makes to an action); the control penalty of the reward
    uses the clipped action. ``ω_max`` is ``omega_max`` (the vehicle's: 400 rad/s for the paper's,
    whose hover is ≈ 231 rad/s), ``b, d`` the thrust and drag coefficients of the nominal vehicle;
    rotor speeds map to ``[ω_min, ω_max]`` (``ω_min`` the vehicle's idle, 0 for the presets).

    ==================  ========================  ======================  ===================
    mode                a[0]                      a[1], a[2]              a[3]
    ==================  ========================  ======================  ===================
    ``rotor_speeds``    ω₁ = (a+1)/2 · ω_max      ω₂, ω₃                  ω₄
    ``wrench``          U1 = (a+1)/2 · 4bω_max²   U2, U3 = a · bω_max²    U4 = a · 2dω_max²
    ``thrust_moments``  U1 as in ``wrench``       U2, U3 as ``wrench``    U4 as in ``wrench``
    ``attitude``        U1 as in ``wrench``       φ_d, θ_d = a · φ_max    ψ_d = ψ_ref + a · π
    ``residual``        U1ᵇ + a · β · 2bω_max²    Uᵇ + a · β · bω_max²    U4ᵇ + a · β · 2dω_max²
    ==================  ========================  ======================  ===================

    (``rotor_speeds`` is the default; ``φ_max`` is ``max_tilt_command``; ``Uᵇ`` the base
    controller's wrench and ``β`` the bound of ``residual``.)

    In ``rotor_speeds`` mode the rotors (1 on +x, 2 on −y, 3 on −x, 4 on +y) produce the wrench
    through eq 24 and saturate physically. ``wrench`` applies ``U1..U4`` as an ideal wrench (the
    paper's model). ``thrust_moments`` asks the rotors for that wrench: the rotor mixer turns it
    into speeds clamped to ``[0, ω_max]`` (prioritised: roll and pitch, then thrust, then yaw),
    the path a controller's command takes on rotors. ``attitude`` mode tracks the roll/pitch/yaw
    set-points with the MSMC attitude loop of ``quadsmc-controllers`` at the physics rate (rotors
    clamped to ``[0, ω_max]``);
    ``max_tilt_command`` defaults to 0.6 rad. ``residual`` mode runs a base controller inside
    the env at the physics rate (``residual={"controller": "ssf-smc", "gains": "rotors",
    "bound": 0.1}`` by default: the rotor-tuned SSF-SMC of the vehicle flown) and adds the action
    as a correction of at most ``β`` of each wrench component's half-range to its wrench; the
    sum goes through the controller's own rotor allocation and clamping, so the action ``0``
    flies the base controller exactly (bit for bit its ``quadsmc.fly`` flight on rotors).
    ``env.unwrapped.hover_action`` is the action that holds a hover with the nominal vehicle
    (``0`` in ``residual`` mode: no correction).

    Observation Space
    -----------------

    ``Box((24,), float32)``, or ``Box((27,), float32)`` with ``observe_wind=True``
    (``env.unwrapped.native.obs_dim``), from the (noisy, when the scenario has noise)
    measurement:

    =====  ==============================================================  =============
    index  observation                                                     unit
    =====  ==============================================================  =============
    0–2    position error ``ξ − ξ_ref``                                    m
    3–5    velocity error ``ξ' − ξ_ref'``                                  m/s
    6–14   rotation matrix ``R`` (body → inertial), row-major              –
    15     yaw error ``ψ − ψ_ref``, continuous (not wrapped)               rad
    16–18  body rates ``Ω = (p, q, r)``                                    rad/s
    19–21  reference acceleration ``ξ_ref''``                              m/s²
    22–23  reference yaw rate and acceleration ``ψ_ref'``, ``ψ_ref''``     rad/s, rad/s²
    24–26  with ``observe_wind``: the true wind ``w``, inertial            m/s
    =====  ==============================================================  =============

    ``R`` is bounded by ``[-1, 1]``; the other channels have no natural bound and the space uses
    the largest finite float32. The frame is inertial with z up. The wind of rows 24–26 is the
    one the last physics step flew through (``info["wind"]``, as float32): an oracle a real
    vehicle would have to estimate.

    Rewards
    -------

    Per step, from the true state, with ``Δt = 1/control_hz``:

    ``r = −Δt (w_p|e_p|² + w_d|e_p| + w_g(1 − exp(−|e_p|/σ_g)) + w_v|e_v|² + w_ψ wrap(e_ψ)²
    + w_tilt(φ² + θ²)) − w_u Δt |a − a_hover|²``

    and ``r = −w_crash`` on the step that terminates the episode. Defaults: ``w_p = 1``,
    ``w_d = 0``, ``w_g = 0`` (``σ_g = 0.05`` m), ``w_v = 0.05``, ``w_ψ = 0.1``,
    ``w_tilt = 0``, ``w_u = 0.01``, ``w_crash = 10``; change them with
    ``reward={"position": ..., "distance": ..., "precision": ..., "precision_scale": ...,
    "velocity": ..., "yaw": ..., "tilt": ..., "control": ..., "crash": ...}``. The distance
    term ``w_d|e_p|`` does not fade near the goal as the squared one does (1 cm costs
    10⁻⁴ m²): a policy that must hold a set-point to the centimetre needs it. The precision
    term pulls ``w_g/σ_g`` per metre within a few ``σ_g`` of the goal but costs at most
    ``w_g`` per second anywhere, so a steep pull for the last centimetres does not make a
    far-off flight cost more than a crash.

    Starting State
    --------------

    At rest and level at the scenario's ``initial_position`` (the origin, on the ground, for the
    paper's flights) with yaw ``initial_yaw``; the reference starts at its ``t = 0`` value. The
    seed drives the measurement noise (unless the scenario fixes its own seed, as the paper's
    ``noise`` flight does), the Dryden turbulence (unless the wind fixes its own ``seed``), the
    random wind and the domain randomisation.

    Episode End
    -----------

    *Termination* (checked after every physics step): tilt above ``π/2``; touching the ground
    faster than 3 m/s; more than 50 m from the origin horizontally; altitude outside
    ``[-1, 50]`` m; a non-finite state, reference, noisy measurement or reward (``non_finite``:
    the observation is then all zeros, the reward ``-reward.crash``). Change the limits
    with ``termination={"max_tilt": ..., "max_impact_speed": ..., "max_horizontal": ...,
    "altitude": [min, max]}``.

    *Truncation*: after ``episode_seconds`` (the scenario's duration, 20 s for the presets:
    2000 steps at 100 Hz), rounded to whole control steps (with a warning when that changes
    it). The env truncates by itself; it is registered without a ``TimeLimit``.

    Stepping before ``reset()`` or after the episode ended raises ``ValueError``.

    Info
    ----

    Every step: ``time`` (s) and ``errors`` — the true ``[e_x, e_y, e_z, e_ψ]`` (float64, ψ
    continuous). On the last step of an episode also ``end_reason`` (``"tilt"``,
    ``"ground_impact"``, ``"out_of_bounds"``, ``"non_finite"`` or ``"time_limit"``) and
    ``metrics``: ``steps``, ``seconds``, ``total_reward`` and per channel ``[x, y, z, ψ]`` arrays
    ``ise`` (∫e² dt), ``iae`` (∫|e| dt), ``max_abs``, ``mse``, ``rmse``. ``reset`` returns
    ``time`` and ``errors``. Both carry ``wind``: the true wind, inertial m/s (float64, zeros in
    calm air), that the step's last physics step flew through (at ``reset``: at t = 0).
    With a physics step ``dt`` and ``n = physics_hz / control_hz``, step ``k`` (from 0) reports
    the wind at ``((k + 1) n − 1) dt``: ``quadsmc.sample_wind`` at those times gives the same
    numbers.

    Arguments
    ---------

    ::

        import gymnasium as gym
        import quadsmc  # registers QuadSMC-v0

        env = gym.make("QuadSMC-v0", scenario="circle", action_mode="wrench")

    * ``scenario``: a preset name, a ``.json``/``.toml`` file or a dict (default ``"hover"``).
    * ``action_mode``: ``"rotor_speeds"`` (default), ``"wrench"``, ``"thrust_moments"``,
      ``"attitude"`` or ``"residual"``.
    * ``residual``: the ``residual`` mode's base, a dict ``{"controller", "gains", "bound"}``:
      any of ``quadsmc.CONTROLLERS`` (default ``"ssf-smc"``), a gain set (``"rotors"``, the
      default, or ``"paper"``) or an SMC gains ``.json``, and ``β`` in ``(0, 1]`` (0.1). Refused
      with the other modes.
    * ``control_hz`` (100) and ``physics_hz`` (1000): the physics rate must be a whole multiple of
      the control rate.
    * ``episode_seconds``: episode length, s (default: the scenario's duration).
    * ``backend``: ``"rapier"`` (default) or ``"analytic"``.
    * ``params``: overrides of Table 1 for the nominal vehicle, e.g. ``{"m": 0.8}``: what the
      plant is before the scenario's variation and what the normalisation, the hover action and
      the attitude loop assume (names: ``quadsmc.PARAM_NAMES``).
    * ``noise``: ``None`` keeps the scenario's measurement noise, ``False`` removes it, ``True`` or
      ``"paper"`` adds the paper's (power 0.01, 0.3 s, seed 23341), a dict
      ``{"power", "sample_time", "seed"}`` sets one (``seed: None`` follows the episode seed).
    * ``randomize``: domain randomisation, in ``[0, 1)``: on every reset each plant parameter
      (not g) is scaled by an independent ``U[1 − r, 1 + r]``; the nominal model is unchanged.
    * ``task``: random tasks, a dict of half-widths (all 0 by default): ``start`` (m) and
      ``start_yaw`` (rad) draw the start around the scenario's, ``setpoint`` (m) and
      ``setpoint_yaw`` (rad), when either is > 0, replace the reference by a constant set-point
      drawn around the scenario's reference at t = 0 (a hover from a random start to a random
      set-point); drawn on every reset from the episode seed.
    * ``wind``: ``None`` keeps the scenario's wind, ``False``/``"off"``/``"none"`` removes it,
      ``"light"``/``"moderate"``/``"severe"`` is Dryden turbulence of that MIL-F-8785C
      intensity (calm mean), a dict sets one: ``{"model": "constant", "velocity": [vx, vy,
      vz]}``, ``{"model": "sine", "amplitude", "period", "phase", "mean"}`` (per axis),
      ``{"model": "gust", "amplitude", "start", "duration", "mean"}`` ("1 − cos") or
      ``{"model": "dryden", "intensity", "sigma", "length_scale", "altitude", "airspeed",
      "mean", "sample_time", "seed"}`` (m/s, s, m; ``seed: None`` follows the episode seed).
      Bad fields raise ``ValueError`` naming ``wind.<field>``. :func:`quadsmc.sample_wind`
      evaluates a spec.
    * ``random_wind``: a wind drawn on every reset from the episode seed, a dict ``{"models":
      [...], "speed": [min, max], "intensities": [...]}``: one of ``models`` (``constant``,
      ``sine``, ``gust``, ``dryden``) at a speed ``U[min, max]`` m/s (default ``[0, 5]``) along
      a random horizontal heading; ``dryden`` adds turbulence of one of ``intensities``
      (default light and moderate). No models (the default): off.
    * ``observe_wind``: append the true wind to the observation (27 floats; default off).
    * ``vehicle``: ``"paper"`` (default: Table 1, + frame), ``"crazyflie"`` (Crazyflie 2.x, X),
      ``"iris"`` (3DR Iris, X), a ``.toml``/``.json`` vehicle file or a dict of its fields
      (docs/VEHICLES.md). It sets the nominal parameters, the rotor layout, ``omega_max``, the
      motor lag and the aerodynamic coefficients; ``params``, ``omega_max``,
      ``motor_time_constant`` (``0``: none) and ``aero`` override them.
    * ``aero``: ``"paper"`` (the paper vehicle's default: Table 1's linear drag only),
      ``"full"`` (the other vehicles' default; plus the airframe's parasitic drag and the
      rotors' drag, on the airspeed) or a dict
      ``{"model", "ground_effect", "air_density", "drag_area", "rotor_drag",
      "rotor_radius"}``; ``ground_effect: True`` (needs ``ground``) adds the thrust gain near
      the ground. docs/AERODYNAMICS.md derives the coefficients.
    * ``render_mode``: ``None``, ``"rgb_array"`` (uint8 frames ``(480, 640, 3)``) or ``"human"``
      (a matplotlib window, redrawn at about 25 frames per simulated second). Both need the
      ``render`` extra (``pip install "quadsmc[render]"``); ``gymnasium.wrappers.RecordVideo``
      (or :func:`quadsmc.gym.render.record_video`) over ``rgb_array`` writes MP4s with the ``video``
      extra.
    * ``hover_centred``: ``True`` puts the hover at the action ``0``: rotor speeds (and the
      collective thrust) map ``[-1, 0]`` to ``[ω_min, ω_hover]`` (``[0, m g]``) and ``[0, 1]`` to
      ``[ω_hover, ω_max]``; default ``False``, linear over the box (the shipped policies').
    * Also: ``plant_params`` (overrides for the plant only: model mismatch), ``omega_max``,
      ``motor_time_constant`` (first-order motor lag, s), ``max_tilt_command``, ``ground``,
      ``reward`` and ``termination`` (dicts, see above).

    Rates, sizes and physical parameters have maxima (``quadsmc._core.LIMITS``,
    docs/LIMITS.md); ``reset`` takes no ``options``.

    Bad arguments raise ``ValueError`` (naming the argument) or ``TypeError``; bad actions
    (wrong shape → ``ValueError``, non-float dtype → ``TypeError``, NaN/inf → ``ValueError``) too.

    ``gymnasium.make_vec("QuadSMC-v0", num_envs=N, ...)`` builds the native vector env
    (:class:`quadsmc.QuadSMCVectorEnv`) with the same arguments plus ``autoreset_mode``
    (``AutoresetMode.NEXT_STEP`` by default, as gymnasium's; ``SAME_STEP`` as stable-baselines3
    expects, or ``DISABLED``; ``metadata["autoreset_mode"]`` says which), ``render_members``
    (the envs ``render_mode="rgb_array"`` tiles into one frame) and ``num_threads``. Physics and
    seeding do not depend on the mode: env ``i`` reset with ``seed + i`` is this env reset with
    ``seed + i``.

    Version History
    ---------------

    * v0: Initial version. The native vector env autoresets in ``autoreset_mode``, by default
      ``NEXT_STEP`` as gymnasium 1.x (it used to be same-step only: pass
      ``autoreset_mode=AutoresetMode.SAME_STEP`` for that behaviour). The reward's
      ``distance`` weight (``w_d``, default 0: the reward is unchanged), the
      ``thrust_moments`` action mode (a new mode: the others are unchanged) and the
      ``precision`` term (``w_g``, default 0: the reward is unchanged) were added later.
      Wind, turbulence and aerodynamics (``wind``, ``random_wind``, ``observe_wind``,
      ``aero``; ``info["wind"]``) were added later: their defaults (the scenario's wind, none
      for the paper's flights; 24 observations; the paper's aerodynamics) leave the dynamics,
      observations and rewards unchanged. ``vehicle`` and ``hover_centred`` were added later:
      their defaults (the paper's vehicle, the linear box) are the same env bit for bit.
      The ``residual`` action mode (a new mode: the others are unchanged) was added later.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 (gymnasium's convention: a class-level dict)
        "render_modes": ["human", "rgb_array"],
        "render_fps": 25,
    }

    def __init__(
        self,
        scenario: ScenarioLike = "hover",
        *,
        render_mode: Optional[str] = None,
        **kwargs: Any,
    ) -> None:
        EzPickle.__init__(self, scenario, render_mode=render_mode, **kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r} "
                f"(expected one of {self.metadata['render_modes']} or None)"
            )
        self.config = make_config(scenario, **kwargs)
        self._env = _core.Env(self.config)
        self.observation_space = observation_space(self._env.obs_dim)
        self.action_space = action_space()
        self.render_mode = render_mode
        self._renderer: Any = None
        if render_mode is not None:
            from quadsmc.gym.render import Renderer

            self._renderer = Renderer(self._env, human=render_mode == "human")

    # The hot path: one native call each (gymnasium.make adds OrderEnforcing and the passive
    # checker around them).
    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode; ``seed`` seeds it (``None``: the next episode of the generator)."""
        check_options(options)
        seed = check_seed(seed)
        super().reset(seed=seed)
        try:
            out = self._env.reset(seed)
        except RuntimeError as e:
            raise in_use(e) from None
        if self._renderer is not None:
            self._renderer.reset()
            if self.render_mode == "human":
                self._renderer.draw()
        return out

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One control step; see the class documentation."""
        try:
            out = self._env.step(action)
        except RuntimeError as e:
            raise in_use(e) from None
        if self._renderer is not None:
            self._renderer.record()
            if self.render_mode == "human":
                self._renderer.draw_if_due()
        return out

    def render(self) -> Optional[np.ndarray]:
        """An RGB frame (``rgb_array``) or a redraw of the window (``human``)."""
        if self._renderer is None:
            gym.logger.warn(
                "render() called without a render_mode; "
                'pass render_mode="rgb_array" or "human" to gymnasium.make'
            )
            return None
        if self.render_mode == "rgb_array":
            return self._renderer.frame()
        self._renderer.draw()
        return None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # Conveniences for controllers, plots and tests.
    @property
    def native(self) -> _core.Env:
        """The native environment (``quadsmc._core.Env``)."""
        return self._env

    @property
    def hover_action(self) -> np.ndarray:
        """The action that holds a hover with the nominal vehicle."""
        return self._env.hover_action

    @property
    def max_steps(self) -> int:
        """Steps per episode."""
        return self._env.max_steps

    def state(self) -> dict[str, Any]:
        """The true state, reference and actuator outputs now (see ``_core.Env.state``)."""
        return self._env.state()
