"""``quadsmc train-grid``: one training run per point of a grid, with Ray Tune
(:func:`quadsmc.distributed.executor.train_grid`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from quadsmc import files
from quadsmc.cli.argtypes import (
    non_negative_int,
    positive_int,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``quadsmc train-grid`` to the subcommands ``sub``."""
    tg = sub.add_parser("train-grid", help="train one policy per point of a grid with Ray Tune "
                        "(needs pip install quadsmc[rl,ray])")
    tg.add_argument("grid", help="JSON object of train settings; a list is a grid axis, e.g. "
                    '{"seed": [0, 1], "timesteps": 100000}')
    tg.add_argument("--out", default="runs/grid", help="output directory (one per trial)")
    tg.add_argument("--address", default=None,
                    help="the Ray cluster (default: start a local one)")
    tg.add_argument("--cpus-per-trial", type=positive_int, default=1,
                    help="CPUs Ray reserves per trial (default: 1)")
    tg.add_argument("--max-failures", type=non_negative_int, default=1,
                    help="restarts of a trial whose worker died (default: 1)")
    tg.set_defaults(func=run)

    return tg


def run(args: argparse.Namespace) -> int:
    from quadsmc.distributed.executor import train_grid

    try:
        grid = json.loads(Path(args.grid).read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{args.grid}: not valid JSON: {e}") from e
    if not isinstance(grid, dict):
        raise ValueError(f"{args.grid}: expected an object of train() settings")
    rows = train_grid(grid, args.out, address=args.address, cpus_per_trial=args.cpus_per_trial,
                      max_failures=args.max_failures)
    for row in rows:
        print(f"{row['out']}: {row['timesteps']} steps in {row['wall_seconds']:.0f} s, "
              f"final eval {row['final_eval']}")
    p = files.write_json(str(Path(args.out) / "grid.json"), rows, indent=2)
    print(f"wrote {p}")
    return 0
