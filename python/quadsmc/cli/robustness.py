"""``quadsmc robustness``: every controller and shipped policy in wind, with the full
aerodynamics (:func:`quadsmc.paper.robustness.run`, docs/ROBUSTNESS.md)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Optional

from quadsmc.cli.argtypes import at_most, non_negative_int, positive_int, wind_spec

__all__ = ["add_parser", "run"]


def _names(text: str) -> list[str]:
    """A comma-separated list of names or globs."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected NAME[,NAME...]")
    return names


def _condition(text: str) -> tuple[str, Any]:
    """``NAME=SPEC``, SPEC as ``--wind`` takes it (a JSON object, a file, a Dryden name)."""
    name, sep, spec = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=SPEC, got {text!r}")
    return name.strip(), wind_spec(spec)


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``quadsmc robustness`` to the subcommands ``sub``."""
    r = sub.add_parser(
        "robustness", help="the SMCs, PID, SE(3) and the shipped policies in wind (constant, "
        "sine, gust, Dryden) with the full aerodynamics (docs/ROBUSTNESS.md)")
    r.add_argument("--out", default="out/robustness", help="output directory")
    r.add_argument("--contenders", type=_names, default=None, metavar="NAME[,NAME...]",
                   help="contenders to fly, names or globs (smc, s-smc, ssf-smc, msmc, pid, "
                   "se3, ppo, ppo_rotors, ppo_attitude; default: all)")
    r.add_argument("--conditions", type=_names, default=None, metavar="ID[,ID...]",
                   help="conditions to fly, ids or globs (calm, constant_low, ..., "
                   "dryden_high, 'gust_*'; none: only the --condition ones; default: all)")
    r.add_argument("--condition", type=_condition, action="append", default=[],
                   metavar="NAME=SPEC",
                   help="an extra condition, after the chosen ones: SPEC as --wind takes it, "
                   "a JSON wind spec, a .json/.toml file or light/moderate/severe (repeatable)")
    r.add_argument("--seeds", type=at_most(positive_int, 1000), default=None, metavar="N",
                   help="seeds of the Dryden conditions (default 5, --quick 1); the "
                   "deterministic winds are flown once")
    r.add_argument("--seed", type=non_negative_int, default=0, help="first seed (default 0)")
    r.add_argument("--rate", type=float, choices=(100.0, 1000.0), default=100.0,
                   help="the controllers' rate, Hz (default 100, the policies' rate)")
    r.add_argument("--tasks", type=_names, default=None, metavar="TASK[,TASK]",
                   help="circle, hover (default: both)")
    r.add_argument("--no-policies", action="store_true", help="fly the controllers only")
    r.add_argument("--no-plot", action="store_true", help="no robustness.png")
    r.add_argument("--quick", action="store_true",
                   help="1 seed and the conditions calm, constant_medium, gust_medium, "
                   "dryden_low (for tests)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=run)
    return r


def run(args: argparse.Namespace) -> int:
    from quadsmc.paper.robustness import QUICK_CONDITIONS, TASKS, condition
    from quadsmc.paper.robustness import run as fly

    seeds: int = args.seeds if args.seeds is not None else (1 if args.quick else 5)
    conds: Optional[list[str]] = args.conditions
    if conds is None and args.quick:
        conds = list(QUICK_CONDITIONS)
    extra = [condition(name, spec) for name, spec in args.condition]
    if conds == ["none"]:
        conds = []  # only the --condition ones
    doc = fly(
        args.out, contenders_=args.contenders, conditions_=conds, extra_conditions=extra,
        tasks=args.tasks or TASKS, seeds=seeds, seed=args.seed, control_hz=args.rate,
        policies=not args.no_policies, figure=not args.no_plot, progress=not args.quiet,
    )
    n = len(doc["flights"])
    crashed = sum(r["crashed"] for r in doc["flights"])
    out = Path(args.out)
    print(f"wrote {out / 'robustness.json'}, robustness.md"
          + ("" if args.no_plot else ", robustness.png")
          + f" ({n} flights, {crashed} crashed, {doc['wall_seconds']:.0f} s)")
    return 0
