"""Where a training run's wall time goes, per algorithm and RL library, side by side in one run:
``python -m quadsmc.perf.train_profile --algos ppo,sac --libraries sb3,sbx --steps 100000``.

Each case trains ``quadsmc train``'s model (the packaged hyperparameters, the ``all`` task's
vector env on the analytic plant, VecNormalize) for ``steps`` agent steps and splits the wall
time into the **env** (the native vector env's steps, as SB3's ``step_wait`` sees them),
**rollout collection** other than the env (the policy's forward passes, the buffer, the
callbacks) and the **learner** (``train()``: the gradient steps). SBX (``pip install
sbx-rl``: the JAX implementations of the SB3 algorithms, same API) runs the same cases when
installed. Numbers, not assertions: the machine is shared.
"""

from __future__ import annotations

import argparse
import time
from typing import Any, Callable, Optional, Sequence

from quadsmc._optional import require, require_rl

__all__ = ["LIBRARIES", "main", "profile"]

LIBRARIES = ("sb3", "sbx")


def _timed(fn: Callable[..., Any], slot: list[float]) -> Callable[..., Any]:
    def wrapper(*a: Any, **k: Any) -> Any:
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            slot[0] += time.perf_counter() - t

    return wrapper


def profile(algo: str, library: str, steps: int, *, seed: int = 0, n_envs: int = 16,
            action_mode: str = "thrust_moments") -> dict[str, Any]:
    """One case: ``steps`` agent steps of ``algo`` from ``library``; the wall time in the env,
    the rest of rollout collection and the learner, and agent steps per second."""
    require_rl()
    from quadsmc.rl.train import make_task_env
    from quadsmc.rl.zoo import literal, load_hyperparams

    if library not in LIBRARIES:
        raise ValueError(f"unknown library {library!r} (expected one of: {', '.join(LIBRARIES)})")
    lib = require("stable_baselines3" if library == "sb3" else "sbx",
                  "rl" if library == "sb3" else "sbx")
    VecNormalize = require("stable_baselines3.common.vec_env", "rl").VecNormalize
    torch = require("torch", "rl")
    torch.set_num_threads(1)  # as quadsmc train
    hp = load_hyperparams(algo)
    for key in ("n_envs", "n_timesteps", "policy", "vec_env_wrapper", "callback", "normalize"):
        hp.pop(key, None)
    if "policy_kwargs" in hp:
        hp["policy_kwargs"] = literal(hp["policy_kwargs"], "policy_kwargs")
        if library == "sbx":  # SBX's MLP takes net_arch as a list or a dict, no log_std_init
            hp["policy_kwargs"].pop("log_std_init", None)
    venv = make_task_env("all", n_envs, action_mode, "analytic")
    env_time, rollout_time, learn_time = [0.0], [0.0], [0.0]
    venv.step_wait = _timed(venv.step_wait, env_time)
    venv = VecNormalize(venv, gamma=hp.get("gamma", 0.99))
    venv.seed(seed)
    kw = {"device": "cpu"} if library == "sb3" else {}
    model = getattr(lib, algo.upper())("MlpPolicy", venv, seed=seed, verbose=0, **hp, **kw)
    if hasattr(model, "collect_rollouts"):
        model.collect_rollouts = _timed(model.collect_rollouts, rollout_time)
    model.train = _timed(model.train, learn_time)
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, progress_bar=False)
    wall = time.perf_counter() - t0
    n = int(model.num_timesteps)
    env = env_time[0]
    # Both kinds call train() after collect_rollouts, not inside it.
    collect = max(0.0, rollout_time[0] - env)
    return {
        "algo": algo, "library": library, "agent_steps": n, "wall_seconds": wall,
        "agent_steps_per_second": n / wall, "env_share": env / wall,
        "rollout_share": collect / wall, "learner_share": learn_time[0] / wall,
        "other_share": max(0.0, 1.0 - (env + collect + learn_time[0]) / wall),
    }


def _available(library: str) -> bool:
    try:
        require("stable_baselines3" if library == "sb3" else "sbx", library)
    except ImportError:
        return False
    return True


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadsmc.perf.train_profile",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--algos", default="ppo,sac", help="comma-separated (default: ppo,sac)")
    ap.add_argument("--libraries", default="sb3,sbx",
                    help="comma-separated; those not installed are skipped (default: sb3,sbx)")
    ap.add_argument("--steps", type=int, default=100_000, help="agent steps per case")
    ap.add_argument("--sac-steps", type=int, default=30_000,
                    help="agent steps for SAC, learning from the 10 000th (sac.yml's "
                    "learning_starts) on (default: 30000)")
    ap.add_argument("--repeats", type=int, default=1, help="alternating repeats")
    ap.add_argument("--json", default=None, help="write the rows (.json) here")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        ap.error("--steps and --repeats must be >= 1")
    libraries = [x for x in args.libraries.split(",") if x]
    for lib in libraries:
        if lib not in LIBRARIES:
            ap.error(f"unknown library {lib!r} (expected: {', '.join(LIBRARIES)})")
    rows = []
    print(f"{'algo':<5} {'library':<8} {'agent steps/s':>13} {'env':>6} {'rollout':>8} "
          f"{'learner':>8} {'other':>6}")
    for rep in range(args.repeats):
        for algo in args.algos.split(","):
            for lib in libraries:
                if not _available(lib):
                    print(f"{algo:<5} {lib:<8} not installed (pip install "
                          f"{'sbx-rl' if lib == 'sbx' else 'stable-baselines3'})")
                    continue
                steps = args.steps if algo == "ppo" else args.sac_steps
                r = {**profile(algo, lib, steps), "repeat": rep}
                rows.append(r)
                print(f"{algo:<5} {lib:<8} {r['agent_steps_per_second']:>13.0f} "
                      f"{r['env_share']:>6.0%} {r['rollout_share']:>8.0%} "
                      f"{r['learner_share']:>8.0%} {r['other_share']:>6.0%}", flush=True)
    if args.json:
        from quadsmc import files

        files.write_json(args.json, rows, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
