"""``quadsmc bench``: steps per second of the env layers (:mod:`quadsmc.perf.bench`), against
the peers (``--peers``, :mod:`quadsmc.perf.peers`) or of the tuner on Ray (``--ray``)."""

from __future__ import annotations

import argparse
import sys
from typing import Any, Optional

from quadsmc import files
from quadsmc.cli.argtypes import (
    at_most,
    list_of,
    positive_float,
    positive_int,
    writable_file,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``quadsmc bench`` to the subcommands ``sub``."""
    b = sub.add_parser("bench", help="steps per second of the env layers")
    b.add_argument("--backends", default="rapier,analytic",
                   help="comma-separated plants to measure (default: rapier,analytic)")
    b.add_argument("--substeps", type=list_of(positive_int), default=[1, 10],
                   help="comma-separated physics steps per env step (default: 1,10)")
    b.add_argument("--num-envs", type=list_of(positive_int), default=[1, 64, 1024],
                   help="comma-separated vector-env sizes (default: 1,64,1024)")
    b.add_argument("--threads", default=None, help="comma-separated thread counts or 'all'")
    b.add_argument("--workload", choices=("flight", "ground"), default="flight",
                   help="flight: in the air at the hover action (default); ground: from the "
                        "ground with random actions (QuadSMC-v0's)")
    b.add_argument("--seconds", type=at_most(positive_float, 3600.0), default=None,
                   help="time per measurement, s, at most 3600 (default 1; with --peers 2, "
                   "--quick 0.3); Ctrl-C stops a measurement at once")
    b.add_argument("--json", type=writable_file, default=None,
                   help="write the measurements (.json) here")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.add_argument("--peers", action="store_true",
                   help="measure against RotorPy and PyFlyt side by side (docs/PERFORMANCE.md); "
                        "installs them under --peers-dir when missing")
    b.add_argument("--quick", action="store_true",
                   help="with --peers: one short repeat, N = 256, no install unless --install")
    b.add_argument("--peer", default="rotorpy,pyflyt", help="with --peers: which peers")
    b.add_argument("--peer-num-envs", default=None,
                   help="with --peers: batched sizes (default 256,4096; --quick 256)")
    b.add_argument("--repeats", type=positive_int, default=None,
                   help="with --peers: alternating repeats, median kept (default 3)")
    b.add_argument("--install", action=argparse.BooleanOptionalAction, default=None,
                   help="with --peers: make missing peer venvs (default: yes, --quick: no)")
    b.add_argument("--peers-dir", default=None,
                   help="with --peers: where the peer venvs live (default: $QUADSMC_PEERS_DIR "
                        "or .venv-peers)")
    b.add_argument("--out", default=None, help="with --peers: write DIR/peers.json, DIR/peers.md")
    b.add_argument("--ray", action="store_true",
                   help="the tuner's flights per second, local and as Ray tasks by chunk size, "
                        "Ray's overhead per task, and a cluster estimate (docs/RAY.md)")
    b.add_argument("--address", default=None,
                   help="with --ray: the cluster (default: start a local one)")
    b.add_argument("--chunk-sizes", type=list_of(positive_int), default=[10, 25, 50, 100],
                   help="with --ray: comma-separated flights per task (default: 10,25,50,100)")
    b.add_argument("--cores-per-node", type=positive_int, default=32,
                   help="with --ray: cores per node of the estimated cluster (default: 32)")
    b.set_defaults(func=run)

    return b


def run(args: argparse.Namespace) -> int:
    if args.ray:
        from quadsmc.distributed.bench import bench_ray, print_bench

        r = bench_ray(address=args.address, chunk_sizes=args.chunk_sizes,
                      cores_per_node=args.cores_per_node)
        print_bench(r)
        if args.json:
            p = files.write_json(args.json, r, indent=2)
            print(f"wrote {p}")
        return 0
    if args.peers:
        return _peers(args)
    from quadsmc.perf.bench import format_table, run_bench

    threads: list[Optional[int]] = [None]
    if args.threads:
        try:
            threads = [None if t == "all" else positive_int(t) for t in args.threads.split(",")]
        except argparse.ArgumentTypeError as e:
            raise ValueError(f"--threads: {e}") from None
    rows = run_bench(
        backends=args.backends.split(","),
        substeps=args.substeps,
        num_envs=args.num_envs,
        threads=threads,
        min_seconds=args.seconds if args.seconds is not None else 1.0,
        progress=not args.quiet,
        workload=args.workload,
    )
    print(format_table(rows))
    if args.json:
        p = files.write_json(args.json, [r.__dict__ | {"physics_steps_per_s": r.physics_steps_per_s}
                                         for r in rows], indent=2)
        print(f"wrote {p}")
    return 0


def _peers(args: argparse.Namespace) -> int:
    from quadsmc.perf import peers

    quick = args.quick
    report = peers.run_peers(
        peers=args.peer.split(","),
        repeats=args.repeats if args.repeats is not None else (1 if quick else 3),
        seconds=args.seconds if args.seconds is not None else (0.3 if quick else 2.0),
        num_envs=[int(n) for n in (args.peer_num_envs or ("256" if quick else "256,4096"))
                  .split(",")],
        duration=2.0 if quick else 10.0,
        # Quick mode (CI) never downloads the peers' gigabytes unless asked to.
        install=args.install if args.install is not None else not quick,
        peers_dir=args.peers_dir,
        log=(lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr)),
    )
    print(peers.format_table(report))
    for p, s in report["peers"].items():
        if s["skipped"]:
            print(f"{peers.PEERS[p].label} skipped: {s['skipped']}")
    if args.out:
        for path in peers.write_outputs(report, args.out):
            print(f"wrote {path}")
    return 0
