"""Smoke test of an installed quadsmc wheel, run by `make wheel-smoke` in a fresh virtual
environment that has only the package and its own dependencies (numpy, gymnasium, tqdm): no
matplotlib, moviepy or stable-baselines3, no repository source on the path.

Exits non-zero (an assertion or exception) when anything a user does first is broken.
Not a pytest module (the test suite runs against `make develop`'s build).
"""

from __future__ import annotations

import json
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import quadsmc
from quadsmc import controllers

T0 = time.perf_counter()


def check(what: str) -> None:
    print(f"ok  {what}  ({time.perf_counter() - T0:.1f} s)", flush=True)


# The installed package, not the repository's python/ directory.
site = Path(sysconfig.get_paths()["purelib"]).resolve()
pkg = Path(quadsmc.__file__).resolve().parent
assert pkg.parent == site, f"quadsmc imported from {pkg}, not from {site}"
for data in ("py.typed", "_core.pyi", "rl/hyperparams/ppo.yml",
             "rl/hyperparams/ppo_residual.yml", "rl/policies/ppo/seed_1/model.zip",
             "rl/policies/ppo_residual/seed_0/model.zip", "perf/peer_drivers/timing.py"):
    assert (pkg / data).is_file(), f"{data} is missing from the wheel"
check(f"quadsmc {quadsmc.__version__} installed in {site}, py.typed, _core.pyi and the "
      "package data shipped")

# The env, single and vector, every autoreset mode.
env = gym.make("QuadSMC-v0", scenario="circle", action_mode="rotor_speeds")
obs, info = env.reset(seed=0)
assert obs.shape == (quadsmc.OBS_DIM,) and obs.dtype == np.float32
obs, reward, terminated, truncated, info = env.step(env.unwrapped.hover_action)
assert np.isfinite(reward) and not terminated and not truncated
env.close()
for mode in gym.vector.AutoresetMode:
    # 5-step episodes: all truncate at step 5; without autoreset step 6 is refused.
    venv = gym.make_vec("QuadSMC-v0", num_envs=4, autoreset_mode=mode, episode_seconds=0.05)
    assert venv.metadata["autoreset_mode"] == mode
    venv.reset(seed=1)
    hover = np.tile(env.unwrapped.hover_action, (4, 1))
    for _ in range(5):
        out = venv.step(hover)
    assert out[3].all(), out[3]
    try:
        venv.step(hover)
    except ValueError as e:
        assert mode == gym.vector.AutoresetMode.DISABLED and "autoreset is disabled" in str(e)
    else:
        assert mode != gym.vector.AutoresetMode.DISABLED
    venv.close()
check("gym.make + step; gym.make_vec in every autoreset mode")

# Every scenario preset ships (as JSON) and builds an env.
for name in quadsmc.SCENARIOS:
    spec = json.loads(quadsmc.scenario_json(name))
    quadsmc.make_config(spec)
check(f"{len(quadsmc.SCENARIOS)} scenario presets")

# Every controller preset flies, in Rust and as a policy in the env.
for name in quadsmc.CONTROLLERS:
    flight = quadsmc.fly("hover", name, duration=0.5, ground=False)
    assert flight.completed, (name, flight.stop)
    policy = controllers.make(name, env.unwrapped)
    action, _ = policy.predict(env.unwrapped.reset(seed=0)[0])
    assert action.shape == (quadsmc.ACT_DIM,)
check(f"every controller preset flies: {', '.join(quadsmc.CONTROLLERS)}")

# A tiny tuning run, its gains saved as a preset file and flown again.
# Warm-started from Table 2, so the best of so few flights still flies.
result = quadsmc.tuning.tune(
    "msmc", "hover", particles=4, iterations=2, duration=0.5, seed=0, warm_start=True,
    progress=False,
)
assert result["evaluations"] == 8 and np.isfinite(result["best_cost"])
with tempfile.TemporaryDirectory() as tmp:
    preset = Path(tmp) / "msmc.json"
    preset.write_text(json.dumps(result["gains"]))
    flight = quadsmc.fly(
        "hover", "msmc", gains=str(preset), duration=0.5, ground=False, backend="analytic"
    )
    assert flight.completed, flight.stop
check("tune (4 particles x 2 iterations), gains preset written and flown")

# The optional extras are absent here: each error names the extra that installs it.
for make_it, extra in (
    (lambda: gym.make("QuadSMC-v0", render_mode="rgb_array"), "render"),
    (lambda: __import__("quadsmc.gym.sb3"), "sb3"),
    (lambda: __import__("quadsmc.distributed.executor").distributed.executor.RayExecutor(), "ray"),
):
    try:
        make_it()
    except ImportError as e:
        assert f"quadsmc[{extra}]" in str(e), str(e)
    else:
        raise AssertionError(f"the {extra} extra seems installed; this venv should lack it")
check("missing extras name themselves (render, sb3, ray)")

# The console script.
cli = Path(sys.executable).with_name("quadsmc")
out = subprocess.run([str(cli), "--help"], capture_output=True, text=True, check=True).stdout
assert "examples:" in out, out
out = subprocess.run(
    [str(cli), "fly", "--scenario", "hover", "--controller", "pid", "--duration", "0.5"],
    capture_output=True, text=True, check=True,
).stdout
assert "on hover" in out, out
check("quadsmc --help, quadsmc fly")
print("wheel smoke test passed")
