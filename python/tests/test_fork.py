"""A forked child can use every parallel call after its parent did: rayon's pools do not
survive ``fork`` (threads are not copied), so the binding starts pools of the child's own
(python/src/pool.rs). Without that the child waits forever."""

from __future__ import annotations

import multiprocessing as mp
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import quadsmc
from quadsmc.control.tuning import tune

pytestmark = pytest.mark.skipif("fork" not in mp.get_all_start_methods(), reason="no fork here")

JOBS = [dict(scenario="hover", controller=c, duration=1.0, backend="analytic")
        for c in ("msmc", "smc", "pid", "se3")]


def _work() -> dict[str, Any]:
    """Each kind of parallel call: a batch of flights, a tuning run, vector envs on the global
    pool and on a private one."""
    out: dict[str, Any] = {}
    out["fly_batch"] = [f.metrics["cf1"] for f in quadsmc.fly_batch(JOBS)]
    report = tune("msmc", "hover", particles=4, iterations=2, seed=3, duration=1.0,
                  progress=False)
    out["tune"] = report["best_cost"]
    for threads in (None, 2):
        venv = gym.make_vec("QuadSMC-v0", num_envs=8, num_threads=threads)
        obs, _ = venv.reset(seed=5)
        for _ in range(3):
            obs, *_ = venv.step(np.zeros((8, 4), np.float32))
        out[f"vec/{threads}"] = obs.tolist()
        venv.close()
    return out


def _child(queue: Any) -> None:
    queue.put(_work())


def _in_forked_child(target: Any, what: str) -> Any:
    """What ``target(queue)`` puts in its queue, run in a forked child (fails if it hangs)."""
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=target, args=(queue,))
    child.start()
    child.join(120)
    if child.is_alive():
        child.kill()
        child.join()
        pytest.fail(f"the forked child hung {what}")
    assert child.exitcode == 0
    return queue.get(timeout=10)


def test_a_forked_child_runs_what_its_parent_ran() -> None:
    parent = _work()  # the parent's pools now have threads the child will not inherit
    assert _in_forked_child(_child, "in a parallel call") == parent


def _load_and_act(queue: Any) -> None:
    from quadsmc.rl.benchmark import shipped_run
    from quadsmc.rl.policy import LearnedPolicy

    policy = LearnedPolicy.load(shipped_run("ppo"))
    queue.put(policy(np.zeros((1, 24), np.float32)).tolist())


def test_a_forked_child_loads_a_policy_after_its_parent_ran_torch() -> None:
    pytest.importorskip("stable_baselines3")
    ctx = mp.get_context("fork")
    parent: Any = ctx.Queue()
    _load_and_act(parent)  # torch's thread pool now runs in the parent
    expected = parent.get(timeout=10)
    assert _in_forked_child(_load_and_act, "loading a policy") == expected
