"""``quadsmc train``: PPO or SAC on the native vector env (:func:`quadsmc.rl.train.train`)."""

from __future__ import annotations

import argparse
from typing import Any

import quadsmc
from quadsmc.cli.argtypes import (
    MergeDict,
    at_most,
    env_kwarg,
    finite_float,
    non_negative_int,
    positive_int,
    seed_list,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``quadsmc train`` to the subcommands ``sub``."""
    tr = sub.add_parser("train", help="train PPO or SAC (stable-baselines3) on QuadSMC-v0 "
                        "(needs pip install quadsmc[rl])")
    tr.add_argument("--algo", default="ppo", choices=["ppo", "sac"],
                    help="stable-baselines3 algorithm (default: ppo)")
    tr.add_argument("--task", default="all", choices=["hover", "track", "all"],
                    help="hover: random start to random set-point; track: the paper's "
                         "references, randomised; all: both (default)")
    tr.add_argument("--out", default="runs/ppo", help="output directory")
    tr.add_argument("--timesteps", type=positive_int, default=None,
                    help="agent steps (default: the hyperparameter file's n_timesteps)")
    seeds = tr.add_mutually_exclusive_group()
    seeds.add_argument("--seed", type=non_negative_int, default=0,
                       help="training seed (default: 0)")
    seeds.add_argument("--seeds", type=seed_list, default=None, metavar="LIST",
                       help="train one run per seed, one after another, into OUT/seed_<n> "
                       "(e.g. 0-4 or 0,2,7); a seed whose directory holds a finished run of "
                       "the same settings is skipped, so an interrupted set resumes; "
                       "quadsmc benchmark --policy OUT flies every seed")
    tr.add_argument("--n-envs", type=at_most(positive_int, 4096), default=None,
                    help="native vector envs, at most 4096 (default: the hyperparameter "
                    "file's n_envs)")
    tr.add_argument("--hyperparams", default=None,
                    help="rl-zoo3 YAML file, or the name of a packaged one such as ppo_static "
                         "(default: the package's hyperparams/<algo>.yml)")
    tr.add_argument("--action-mode", default="rotor_speeds",
                    choices=list(quadsmc.ACTION_MODES),
                    help="what the policy commands (default: rotor_speeds)")
    tr.add_argument("--backend", default="analytic", choices=quadsmc.BACKENDS,
                    help="training plant (default analytic: rapier's force model by RK4, 20x "
                         "faster; evaluation flies rapier)")
    tr.add_argument("--max-minutes", type=finite_float, default=15.0,
                    help="stop at this wall time (default 15; 0: no cap)")
    tr.add_argument("--eval-every", type=positive_int, default=250_000,
                    help="agent steps between learning-curve points")
    tr.add_argument("--keep", choices=("best", "last"), default="best",
                    help="model.zip: the best learning-curve point on the validation tasks "
                         "(early stopping; the last one in last_model.zip) or the last "
                         "(default: best)")
    tr.add_argument("--env-kwargs", type=env_kwarg, nargs="+", default=None,
                    action=MergeDict, metavar="KEY:VALUE",
                    help="env arguments laid over every task part, as rl-zoo3's --env-kwargs "
                         "(VALUE a Python literal; a dict updates the part's dict), e.g. "
                         "--env-kwargs \"reward:{'yaw': 0.5}\"")
    tr.add_argument("--quiet", action="store_true", help="no progress output")
    tr.set_defaults(func=run)

    return tr


def run(args: argparse.Namespace) -> int:
    from quadsmc.rl.seeds import train_seeds
    from quadsmc.rl.train import train

    kw: dict[str, Any] = dict(
        timesteps=args.timesteps, n_envs=args.n_envs, hyperparams=args.hyperparams,
        action_mode=args.action_mode, backend=args.backend, max_minutes=args.max_minutes,
        eval_every=args.eval_every, keep=args.keep, env_kwargs=args.env_kwargs,
        command=args.argv, verbose=not args.quiet,
    )
    if args.seeds is not None:
        runs = train_seeds(args.algo, args.task, args.out, seeds=args.seeds, **kw)
        for seed, r in runs:
            _report(r, f"seed {seed}: " + ("(finished already, not retrained) " if r.reused
                                           else ""))
        print(f"{len(runs)} seeds in {args.out}")
        return 0
    _report(train(args.algo, args.task, args.out, seed=args.seed, **kw))
    return 0


def _report(r: Any, prefix: str = "") -> None:
    rec = r.record
    print(f"{prefix}trained {rec['algo']} on {rec['task']}: {rec['timesteps']} steps in "
          f"{rec['wall_seconds']:.0f} s ({rec['steps_per_second']:.0f} steps/s); "
          f"paper hover final error {rec['final_eval']['hover_final_error']:.4f} m; "
          f"wrote {r.out}")
