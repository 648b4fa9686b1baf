"""PyFlyt's side of ``quadsmc bench --peers``: run with the PyFlyt venv's interpreter.

PyFlyt/QuadX-Hover-v4 at its defaults: the agent at 40 Hz, the QuadX flight controller at
120 Hz (flight mode 0: body rates and thrust), pybullet at 240 Hz, so 6 physics steps per agent
step. PyFlyt has no batched env and no closed-loop runner without an agent."""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import gymnasium as gym
import PyFlyt
import PyFlyt.gym_envs  # noqa: F401  (registers PyFlyt/QuadX-Hover-v4)
from timing import action_block, mean_time, package_version, rate, serve

ENV_ID = "PyFlyt/QuadX-Hover-v4"
AGENT_HZ = 40
PHYSICS_HZ = 240
SUBSTEPS = PHYSICS_HZ // AGENT_HZ


def _env():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    return env


def single(seconds: float) -> dict:
    """Random actions, reset at every episode end: agent steps per second."""
    env = _env()
    space = env.action_space
    actions = action_block(space.low, space.high, space.shape)
    k = [0, 0]  # action index, episodes ended

    def step() -> None:
        _, _, term, trunc, _ = env.step(actions[k[0] % len(actions)])
        k[0] += 1
        if term or trunc:
            k[1] += 1
            env.reset()

    r = rate(step, 1.0, seconds, min_calls=20)
    env.close()
    return {"agent_steps_per_s": r["rate"], "physics_steps_per_s": r["rate"] * SUBSTEPS,
            "sim_s_per_wall_s": r["rate"] / AGENT_HZ, "episodes": k[1], "calls": r["calls"]}


def reset(seconds: float) -> dict:
    """Wall time of one ``reset()``."""
    env = _env()
    r = mean_time(lambda: env.reset(), seconds)
    env.close()
    return {"reset_ms": 1e3 * r["seconds_per_call"], "calls": r["calls"]}


if __name__ == "__main__":
    serve(
        "pyflyt",
        {
            "version": package_version("PyFlyt"),
            "env": ENV_ID,
            "agent_hz": AGENT_HZ,
            "control_hz": 120,
            "physics_hz": PHYSICS_HZ,
            "physics_steps_per_agent_step": SUBSTEPS,
            "integrator": "Bullet (pybullet 3.2.7): semi-implicit Euler, sequential-impulse "
                          "contacts",
            "action": "flight mode 0: body rates and collective thrust, random in the action "
                      "box",
            "start": "on the ground pad, episode 10 s",
        },
        {"single": single, "reset": reset},
    )
