"""``quadsmc tune``: a sliding-mode controller's gains tuned by the core
(:func:`quadsmc.control.tuning.tune`); the best gains and the report as JSON."""

from __future__ import annotations

import argparse
from typing import Any, Sequence

import numpy as np

import quadsmc
from quadsmc import files
from quadsmc.cli.argtypes import (
    add_air_arguments,
    air_options,
    finite_float,
    non_negative_int,
    positive_float,
    positive_int,
    writable_file,
)
from quadsmc.cli.reproduce import PAPER_CONTROLLERS

__all__ = ["add_parser", "run"]

# The defaults are the core's (`TuneOptions`), not copies of them.
DEFAULTS = quadsmc._core.OPTIONS["tune"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``quadsmc tune`` to the subcommands ``sub``."""
    t = sub.add_parser("tune", help="PSO-tune a sliding-mode controller's gains")
    t.add_argument("--controller", default="msmc", choices=PAPER_CONTROLLERS,
                   help="the sliding-mode controller to tune (default: msmc)")
    t.add_argument("--scenario", default="hover", help="preset name or .json/.toml file")
    t.add_argument("--backend", default=DEFAULTS["backend"], choices=quadsmc.BACKENDS,
                   help="plant flown by every candidate (default: analytic, the fast one)")
    t.add_argument("--actuator", default=DEFAULTS["actuator"], choices=["wrench", "rotor_speeds"],
                   help="ideal wrench U1..U4 (the paper's) or rotor speeds clamped to "
                        "[0, omega_max]")
    t.add_argument("--omega-max", type=float, default=None,
                   help="upper rotor speed, rad/s (default 400; with --actuator rotor_speeds)")
    t.add_argument("--motor-lag", type=float, default=None, metavar="SECONDS",
                   help="first-order motor time constant, s (default: instantaneous rotors)")
    t.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="override a Table 1 vehicle parameter (m, l, ix, b, d, ...); "
                        "repeatable")
    t.add_argument("--cascade", default=None, choices=["paper", "rotor"],
                   help="paper (U1 = Uz, no tilt clamp) or rotor (tilt-compensated thrust, "
                        "tilt clamped); default: paper for wrench, rotor for rotor_speeds")
    t.add_argument("--extra-scenario", action="append", default=[], metavar="SCENARIO",
                   help="fly this scenario too in every evaluation (cost: the mean over the "
                        "set); 'paper' adds all eight; repeatable")
    t.add_argument("--cost", default=None,
                   help="cf1, cf2 or e.g. 'cf1 + 0.001*energy.u1' (default: the paper's)")
    t.add_argument("--particles", type=positive_int, default=DEFAULTS["particles"],
                   help="swarm size (default: %(default)s); every method flies at most "
                        "particles x iterations candidates")
    t.add_argument("--iterations", type=positive_int, default=DEFAULTS["iterations"],
                   help="swarm iterations (default: %(default)s)")
    t.add_argument("--seed", type=non_negative_int, default=DEFAULTS["seed"],
                   help="search and noise seed (default: 0)")
    t.add_argument("--duration", type=positive_float, default=None, help="flight length, s")
    t.add_argument("--ground", action="store_true",
                   help="fly with the ground collider (off: the paper's model has no ground)")
    add_air_arguments(t, "; needs --ground")
    t.add_argument("--lower", type=finite_float, default=None, help="lower bound of every gain")
    t.add_argument("--upper", type=finite_float, default=None, help="upper bound of every gain")
    t.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of one gain or group (lambda, k, r), after --lower/--upper; "
                        "repeatable")
    t.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="pin a gain (or a group: lambda, k, r); repeatable")
    t.add_argument("--warm-start", action="store_true", help="seed the swarm with Table 2")
    t.add_argument("--initial-gains", default=None, metavar="FILE",
                   help="start from these SMC gains (a .json gains file of any law) instead: "
                   "particle 0, or the first mean of cmaes/auto (docs/VEHICLES.md)")
    t.add_argument("--method", default=DEFAULTS["method"],
                   help="search: paper (the paper's PSO, default), auto (best cold start: "
                        "CMA-ES on log-scaled gains), log-pso, feasible-pso, staged, restarts, "
                        "cmaes")
    t.add_argument("--threads", type=positive_int, default=None,
                   help="worker threads (default: one per core); results do not depend on it")
    t.add_argument("--executor", default="local", choices=["local", "ray"],
                   help="where the flights run: local (this machine's threads, default) or "
                        "ray (Ray tasks; needs pip install quadsmc[ray]); same result")
    t.add_argument("--address", default=None,
                   help="with --executor ray: the cluster ('auto', 'HOST:PORT' or "
                        "'ray://HOST:10001'; default: start a local one)")
    t.add_argument("--chunk-size", type=positive_int, default=None,
                   help="with --executor ray: flights per task (default: two chunks per CPU "
                        "of the cluster per iteration)")
    t.add_argument("--out", type=writable_file, default=None,
                   help="write the best gains (.json preset) here")
    t.add_argument("--report", type=writable_file, default=None,
                   help="write the full report (.json) here")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(func=run)

    return t


def _name_values(items: Sequence[str], flag: str) -> dict[str, float]:
    """``NAME=VALUE`` options (``--fix``, ``--param``) as a dict, in the order given."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"{flag} expects NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"{flag} {name}: {value!r} is not a number") from None
    return out


def run(args: argparse.Namespace) -> int:
    from quadsmc.control.tuning import tune

    fix = _name_values(args.fix, "--fix")
    bound = {}
    for item in args.bound:
        name, sep, rng = item.partition("=")
        lo, sep2, hi = rng.partition(":")
        try:
            if not (sep and sep2):
                raise ValueError
            bound[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise ValueError(f"--bound expects NAME=LO:HI, got {item!r}") from None
    params = _name_values(args.param, "--param")
    air = air_options(args, ground=args.ground)
    if args.omega_max is not None and args.actuator != "rotor_speeds":
        raise ValueError("--omega-max limits the rotors: it applies with --actuator "
                         "rotor_speeds, not the ideal wrench")
    result = tune(
        args.controller,
        args.scenario,
        backend=args.backend,
        actuator=args.actuator,
        omega_max=args.omega_max,
        motor_time_constant=args.motor_lag,
        params=params or None,
        extra_scenarios=args.extra_scenario or None,
        cascade=args.cascade,
        ground=args.ground,
        cost=args.cost,
        particles=args.particles,
        iterations=args.iterations,
        seed=args.seed,
        duration=args.duration,
        fix=fix or None,
        bound=bound or None,
        warm_start=args.warm_start,
        initial_gains=args.initial_gains,
        method=args.method,
        threads=args.threads,
        progress=not args.quiet,
        executor=args.executor,
        **{k: v for k, v in (("lower", args.lower), ("upper", args.upper),
                             ("address", args.address), ("chunk_size", args.chunk_size))
           if v is not None},
        **air,
    )
    print(
        f"best cost {result['best_cost']:.6g} after {result['evaluations']} flights in "
        f"{result['wall_time_s']:.1f} s on {result['threads']} threads"
    )
    g = result["gains"]
    for key in ("lambda", "k", "r"):
        print(f"  {key:<6} {np.round(g[key], 5).tolist()}")
    d = result["demand"]
    print(
        f"  rotors: peak {d['rotor_peak']:.0f} rad/s, RMS "
        f"{', '.join(f'{w:.0f}' for w in d['rotor_rms'])} rad/s, "
        f"{100 * d['saturation_share']:.1f} % of steps at omega_max = {d['omega_max']:g}"
    )
    if args.out:
        p = files.write_json(args.out, g, indent=2)
        print(f"wrote {p}")
    if args.report:
        p = files.write_json(args.report, result, indent=2)
        print(f"wrote {p}")
    return 0
