"""``quadsmc benchmark``: learned policies against the controllers
(:func:`quadsmc.rl.benchmark.run`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadsmc.cli.argtypes import (
    add_air_arguments,
    air_options,
    at_most,
    non_negative_int,
    positive_int,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``quadsmc benchmark`` to the subcommands ``sub``."""
    bm = sub.add_parser("benchmark", help="policies against the SMCs, PID and SE(3) on the same "
                        "tasks and metrics (docs/BENCHMARK.md)")
    bm.add_argument("--out", default="out/benchmark", help="output directory")
    bm.add_argument("--policy", action="append", default=[], metavar="[NAME=]DIR",
                    help="a quadsmc train output directory, or a seed set's (train --seeds: "
                    "every seed flies and the set is aggregated over its seeds) (repeatable; "
                    "default: the shipped). "
                    "Its files are read as data: of model.zip only the weights (torch "
                    "weights_only) and plain JSON settings, nothing unpickled, so a crafted "
                    "directory cannot run code; SB3's own PPO.load would unpickle it")
    bm.add_argument("--train", action="store_true",
                    help="retrain the benchmarked shipped policies (ppo, ppo_rotors) first "
                    "(into OUT/policies)")
    bm.add_argument("--train-timesteps", type=positive_int, default=None, metavar="N",
                    help="with --train: agent steps per policy instead of the recorded budget "
                    "(a quick check of the pipeline; the training records say so)")
    bm.add_argument("--random", type=at_most(non_negative_int, 10_000), default=10,
                    help="random set-point tasks (at most 10000)")
    bm.add_argument("--seed", type=non_negative_int, default=0,
                    help="seed of the random tasks and the noise (default: 0)")
    bm.add_argument("--rotor-gains", default=None,
                    help="SMC gains preset on the rotors (default: rotors if present, else paper)")
    bm.add_argument("--no-ground", action="store_true", help="fly without the ground collider")
    bm.add_argument("--quick", action="store_true",
                    help="hover, circle_disturbed and 1 random task at 100 Hz (for tests)")
    bm.add_argument("--quiet", action="store_true", help="no progress output")
    add_air_arguments(bm)
    bm.set_defaults(func=run)
    return bm


def run(args: argparse.Namespace) -> int:
    from quadsmc.rl.benchmark import run, train_shipped

    # Checked before any training or flight (the same air for every contender).
    air = air_options(args, ground=not args.no_ground, ground_flag="drop --no-ground")
    policies = None
    if args.train:
        policies = train_shipped(args.out, quiet=args.quiet, timesteps=args.train_timesteps)
    elif args.train_timesteps is not None:
        raise SystemExit("quadsmc benchmark: --train-timesteps needs --train")
    if args.policy:
        policies = [tuple(p.split("=", 1)) if "=" in p else (Path(p).name, p)
                    for p in args.policy]
    rates: tuple[float, ...]
    if args.quick:
        n_random, rates, scen = 1, (100.0,), ["hover", "circle_disturbed"]
    else:
        n_random, rates, scen = args.random, (1000.0, 100.0), None
    doc = run(
        args.out, policies=policies, n_random=n_random, seed=args.seed,
        rotor_gains=args.rotor_gains, rates=rates, ground=not args.no_ground, scenarios=scen,
        verbose=not args.quiet, **air,
    )
    print(f"wrote {Path(args.out) / 'benchmark.json'}, benchmark.md, benchmark.png "
          f"({doc['wall_seconds']:.0f} s)")
    return 0
