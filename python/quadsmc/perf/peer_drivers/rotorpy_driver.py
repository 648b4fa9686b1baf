"""RotorPy's side of ``quadsmc bench --peers``: run with the RotorPy venv's interpreter.

* RL env: ``rotorpy.learning.quadrotor_environments.QuadrotorEnv`` (an SB3 ``VecEnv``, torch
  batched; the registered ``Quadrotor-v0`` id cannot be made by ``gymnasium.make``), built as
  ``make_default_vec_env`` builds it: the Crazyflie, motor-speed commands, 5 s episodes, random
  starts, same-step auto-reset; 100 Hz, one fixed-step RK4 step (torchdiffeq) per agent step.
  The single env is the same env with one drone.
* Closed loop: ``rotorpy.environments.Environment`` with its ``SE3Control`` on a circle of 1 m
  radius at 0.2 Hz, the Crazyflie, 100 Hz, scipy ``solve_ivp`` (RK45) per step."""

from __future__ import annotations

import os
import sys
import time
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
import torch
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.environments import Environment
from rotorpy.learning.quadrotor_environments import make_default_vec_env
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor
from timing import action_block, mean_time, package_version, rate, serve

SIM_HZ = 100
CONTROL_MODE = "cmd_motor_speeds"


def _vec_env(num_envs: int):
    env = make_default_vec_env(num_envs, quad_params, CONTROL_MODE, torch.device("cpu"))
    env.reset(seed=0)
    return env


def _stepper(env: Any, num_envs: int):
    space = env.action_space
    actions = action_block(space.low, space.high, (num_envs, *space.shape))
    k = [0, 0]

    def step() -> None:
        _, _, dones, _ = env.step(actions[k[0] % len(actions)])
        k[0] += 1
        k[1] += int(np.count_nonzero(dones))

    return step, k


def single(seconds: float) -> dict:
    """One drone, random motor-speed commands, auto-reset: agent steps per second."""
    env = _vec_env(1)
    step, k = _stepper(env, 1)
    r = rate(step, 1.0, seconds, min_calls=20)
    return {"agent_steps_per_s": r["rate"], "physics_steps_per_s": r["rate"],
            "sim_s_per_wall_s": r["rate"] / SIM_HZ, "episodes": k[1], "calls": r["calls"]}


def batched(seconds: float, num_envs: int) -> dict:
    """`num_envs` drones stepped together: env steps (drones × steps) per second."""
    t0 = time.perf_counter()
    env = _vec_env(num_envs)
    build_s = time.perf_counter() - t0
    step, k = _stepper(env, num_envs)
    r = rate(step, float(num_envs), seconds, min_calls=3)
    return {"env_steps_per_s": r["rate"], "physics_steps_per_s": r["rate"],
            "episodes": k[1], "calls": r["calls"], "build_s": build_s,
            "torch_threads": torch.get_num_threads()}


def reset(seconds: float) -> dict:
    """Wall time of one ``reset()`` of the one-drone env."""
    env = _vec_env(1)
    r = mean_time(lambda: env.reset(), seconds)
    return {"reset_ms": 1e3 * r["seconds_per_call"], "calls": r["calls"]}


def closed_loop(seconds: float, duration: float) -> dict:
    """SE(3) on the circle for `duration` simulated seconds, repeated while `seconds` last:
    simulated seconds per wall second."""
    def fly() -> None:
        env = Environment(
            vehicle=Multirotor(quad_params),
            controller=SE3Control(quad_params),
            trajectory=ThreeDCircularTraj(radius=np.array([1.0, 1.0, 0.0]),
                                          freq=np.array([0.2, 0.2, 0.0])),
            sim_rate=SIM_HZ,
        )
        env.run(t_final=duration, plot=False, animate_bool=False, verbose=False)

    r = rate(fly, duration, seconds, min_calls=1)
    return {"sim_s_per_wall_s": r["rate"], "physics_steps_per_s": r["rate"] * SIM_HZ,
            "calls": r["calls"]}


if __name__ == "__main__":
    serve(
        "rotorpy",
        {
            "version": package_version("rotorpy"),
            "torch": torch.__version__,
            "vehicle": "Crazyflie (rotorpy.vehicles.crazyflie_params)",
            "agent_hz": SIM_HZ,
            "physics_hz": SIM_HZ,
            "physics_steps_per_agent_step": 1,
            "integrator": "RL env: fixed-step RK4 (torchdiffeq, torch batched); closed loop: "
                          "scipy solve_ivp RK45 (adaptive) per 10 ms step",
            "action": f"{CONTROL_MODE}, random in [-1, 1]",
            "start": "random position within 2 m, at rest, hover rotor speeds, episode 5 s",
            "closed_loop": "Environment + SE3Control, circle r = 1 m at 0.2 Hz",
        },
        {"single": single, "batched": batched, "reset": reset, "closed_loop": closed_loop},
    )
