"""The ``quadsmc`` command: ``fly``, ``reproduce``, ``tune``, ``sweep``, ``bench``, ``train``,
``train-grid`` and ``benchmark`` over the library."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from quadsmc._cliargs import (
    MergeDict,
    env_kwarg,
    finite_float,
    list_of,
    non_negative_int,
    positive_float,
    positive_int,
    writable_dir,
    writable_file,
    write_atomic,
)

__all__ = ["main"]


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def _write_json(path: str, data: Any) -> None:
    p = write_atomic(path, json.dumps(data, indent=2, default=_json_default))
    print(f"wrote {p}")


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _table(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    cells = [[_fmt(r.get(c, "")) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    out = ["  ".join(c.ljust(w) for c, w in zip(columns, widths))]
    out.append("  ".join("-" * w for w in widths))
    out += ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(out)


# --- fly ---------------------------------------------------------------------------------
def _cmd_fly(args: argparse.Namespace) -> int:
    from quadsmc.flight import CHANNELS, fly

    flight = fly(
        args.scenario,
        args.controller,
        gains=args.gains,
        backend=args.backend,
        physics_hz=args.physics_hz,
        actuator=args.actuator,
        duration=args.duration,
        seed=args.seed,
        record_every=10 if args.plot else None,
    )
    status = "completed" if flight.completed else f"stopped early: {flight.stop}"
    print(
        f"{flight.controller} on {flight.scenario} ({flight.backend}, {flight.actuator}): "
        f"{flight.time_flown:.2f} s of {flight.duration:.2f} s, {status}"
    )
    if flight.metrics:
        m = flight.metrics
        rows = [
            {"channel": name, "ise": ch["ise"], "mse": ch["mse"], "iae": ch["iae"],
             "max_abs": ch["max_abs"], "final_abs": ch["final_abs"]}
            for name, ch in zip(CHANNELS, m["channels"])
        ]
        print(_table(rows, ["channel", "ise", "mse", "iae", "max_abs", "final_abs"]))
        print(f"CF1 {m['cf1']:.6g}  CF2 {m['cf2']:.6g}  chattering index "
              f"{m.get('chattering_index', float('nan')):.4g}")
        if flight.metrics_issue:
            print(f"metrics {flight.metrics_issue}")
    if args.json:
        _write_json(args.json, flight.__dict__)
    if args.plot:
        _plot_flight(flight, args.plot)
    return 0


def _plot_flight(flight: Any, path: str) -> None:
    from quadsmc.flight import CHANNELS
    from quadsmc.render import agg_figure

    fig = agg_figure(10, 6, dpi=100)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    s = flight.samples
    ax3.plot(*s["ref_position"].T, "--", color="tab:gray", label="reference")
    ax3.plot(*s["position"].T, color="tab:blue", label="flown")
    ax3.set_title(f"{flight.controller} on {flight.scenario}")
    ax3.legend()
    ax = fig.add_subplot(1, 2, 2)
    for i, name in enumerate(CHANNELS[2:], start=2):
        ax.plot(flight.time, flight.errors[:, i], label=f"e_{name}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("error")
    ax.legend()
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    write_atomic(path, buf.getvalue())
    print(f"wrote {path}")


# --- reproduce ---------------------------------------------------------------------------
PAPER_CONTROLLERS = ["smc", "s-smc", "ssf-smc", "msmc"]


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from quadsmc.report import reproduce

    scenarios = None if args.scenarios == "all" else args.scenarios.split(",")
    controllers = None if args.controllers == "all" else args.controllers.split(",")
    gains = None
    if args.tune:
        from quadsmc.tuning import tune

        gains = {}
        for c in controllers or PAPER_CONTROLLERS:
            if c not in PAPER_CONTROLLERS:
                continue  # PID and SE(3) have no PSO problem
            result = tune(c, "hover", backend=args.backend,
                          actuator="rotor_speeds" if args.actuation == "rotors" else "wrench",
                          particles=args.particles, iterations=args.iterations, seed=args.seed,
                          progress=not args.quiet)
            gains[c] = result["gains"]
    rep = reproduce(
        args.out,
        scenarios=scenarios,
        controllers=controllers,
        backend=args.backend,
        actuation=args.actuation,
        ground=args.ground,
        seed=args.seed,
        gains=gains,
        tilt_limit=args.tilt_limit,
        convergence=not args.no_convergence,
        variants=not args.no_variants,
        progress=not args.quiet,
    )
    print(rep.summary, end="")
    print(f"\nwrote {rep.results_path}, {rep.out / 'series.npz'}, {rep.report_path} and "
          f"{len(rep.figures)} figures in {rep.out / 'fig'} ({rep.wall_time_s:.1f} s)")
    return 0


# --- tune --------------------------------------------------------------------------------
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


def _cmd_tune(args: argparse.Namespace) -> int:
    from quadsmc.tuning import tune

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
        method=args.method,
        threads=args.threads,
        progress=not args.quiet,
        executor=args.executor,
        **{k: v for k, v in (("lower", args.lower), ("upper", args.upper),
                             ("address", args.address), ("chunk_size", args.chunk_size))
           if v is not None},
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
        _write_json(args.out, g)
    if args.report:
        _write_json(args.report, result)
    return 0


# --- sweep -------------------------------------------------------------------------------
def _cmd_sweep(args: argparse.Namespace) -> int:
    from quadsmc.sweep import load_spec, sweep

    spec = load_spec(args.spec)
    if args.dry_run:
        for job in spec.jobs():
            done = (Path(args.out) / "jobs" / f"{job.id}.json").is_file()
            print(f"{job.id}  {'done' if done else 'todo'}  {job.group}  {job.controller} "
                  f"{job.scenario}")
        return 0
    r = sweep(spec, args.out, address=args.address, progress=not args.quiet)
    print(f"{len(r.jobs)} jobs: {len(r.done)} run, {len(r.skipped)} already done, "
          f"{len(r.failed)} failed in {r.wall_time_s:.1f} s; wrote {Path(args.out) / 'sweep.md'}")
    for job_id, err in r.failed.items():
        print(f"  failed {job_id}: {err}", file=sys.stderr)
    return 1 if r.failed else 0


def _cmd_train_grid(args: argparse.Namespace) -> int:
    from quadsmc.distributed import train_grid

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
    _write_json(str(Path(args.out) / "grid.json"), rows)
    return 0


# --- bench -------------------------------------------------------------------------------
def _cmd_bench(args: argparse.Namespace) -> int:
    if args.ray:
        from quadsmc.distributed import bench_ray, print_bench

        r = bench_ray(address=args.address, chunk_sizes=args.chunk_sizes,
                      cores_per_node=args.cores_per_node)
        print_bench(r)
        if args.json:
            _write_json(args.json, r)
        return 0
    if args.peers:
        return _cmd_bench_peers(args)
    from quadsmc.bench import format_table, run_bench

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
    )
    print(format_table(rows))
    if args.json:
        _write_json(args.json, [r.__dict__ | {"physics_steps_per_s": r.physics_steps_per_s}
                                for r in rows])
    return 0


EXAMPLES = """\
examples:
  quadsmc fly --scenario circle --controller msmc --plot circle.png
  quadsmc reproduce --out out
  quadsmc tune --controller ssf-smc --particles 40 --iterations 20 --out ssf.json
"""


def _cmd_bench_peers(args: argparse.Namespace) -> int:
    from quadsmc import peers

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


# --- train, benchmark (the rl extra) ------------------------------------------------------
def _cmd_train(args: argparse.Namespace) -> int:
    from quadsmc.train import train

    r = train(
        args.algo, args.task, args.out, timesteps=args.timesteps, seed=args.seed,
        n_envs=args.n_envs, hyperparams=args.hyperparams, action_mode=args.action_mode,
        backend=args.backend,
        max_minutes=args.max_minutes, eval_every=args.eval_every, keep=args.keep,
        env_kwargs=args.env_kwargs,
        command=args.argv,
        verbose=not args.quiet,
    )
    rec = r.record
    print(f"trained {rec['algo']} on {rec['task']}: {rec['timesteps']} steps in "
          f"{rec['wall_seconds']:.0f} s ({rec['steps_per_second']:.0f} steps/s); "
          f"paper hover final error {rec['final_eval']['hover_final_error']:.4f} m; "
          f"wrote {r.out}")
    return 0


def _cmd_benchmark(args: argparse.Namespace) -> int:
    from quadsmc.benchmark import run, train_shipped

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
        verbose=not args.quiet,
    )
    print(f"wrote {Path(args.out) / 'benchmark.json'}, benchmark.md, benchmark.png "
          f"({doc['wall_seconds']:.0f} s)")
    return 0


def _parser() -> argparse.ArgumentParser:
    import quadsmc

    p = argparse.ArgumentParser(
        prog="quadsmc",
        description="Quadcopter sliding-mode control simulator and benchmark.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"quadsmc {quadsmc.__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True)

    f = sub.add_parser("fly", help="fly one controller on one scenario (Rust, 1 kHz)")
    f.add_argument("--scenario", default="hover", help="preset name or .json/.toml file")
    f.add_argument("--controller", default="msmc",
                   help="smc, s-smc, ssf-smc, msmc, pid, se3 or an SMC gains .json")
    f.add_argument("--gains", default=None, help="gains .json file (sliding-mode controllers)")
    f.add_argument("--backend", default="rapier", choices=quadsmc.BACKENDS,
                   help="plant: the rapier rigid body or the analytic RK4 integrator")
    f.add_argument("--actuator", default="wrench", choices=["wrench", "rotor_speeds"],
                   help="wrench: ideal U1..U4; rotor_speeds: clamped rotor speeds")
    f.add_argument("--physics-hz", type=positive_float, default=1000.0,
                   help="physics (and control) rate, Hz (default: 1000)")
    f.add_argument("--duration", type=positive_float, default=None,
                   help="flight length, s (default: the scenario's)")
    f.add_argument("--seed", type=non_negative_int, default=0,
                   help="measurement-noise seed (default: 0)")
    f.add_argument("--json", type=writable_file, default=None,
                   help="write the flight (signals, metrics) here")
    f.add_argument("--plot", type=writable_file, default=None,
                   help="write a PNG of the path and errors here")
    f.set_defaults(func=_cmd_fly)

    r = sub.add_parser("reproduce", help="fly the paper's comparison; write results.json, "
                       "figures and report.md")
    r.add_argument("--out", type=writable_dir, default="out",
                   help="output directory (default: out)")
    r.add_argument("--scenarios", default="all", help="'all' or a comma-separated list")
    r.add_argument("--controllers", default="all",
                   help="'all' or a comma-separated list of smc, s-smc, ssf-smc, msmc, pid, se3")
    r.add_argument("--backend", default="rapier", choices=quadsmc.BACKENDS,
                   help="plant of the main section (default: rapier)")
    r.add_argument("--actuation", default="ideal", choices=["ideal", "rotors"],
                   help="ideal: the wrench as commanded (the paper's); rotors: clamped speeds")
    r.add_argument("--ground", action="store_true",
                   help="fly with the ground collider (off: the paper's model has no ground)")
    r.add_argument("--tilt-limit", type=positive_float, default=0.6,
                   help="set-point clamp of the tilt-limited candidates, rad")
    r.add_argument("--no-variants", action="store_true",
                   help="only the main section (no simplified model, no boundary variant)")
    r.add_argument("--no-convergence", action="store_true",
                   help="skip the study of hover at 1-10 kHz physics on both backends")
    r.add_argument("--tune", action="store_true",
                   help="PSO-tune each sliding-mode controller on hover first (CF1)")
    r.add_argument("--particles", type=positive_int, default=200,
                   help="swarm size of --tune (default: %(default)s)")
    r.add_argument("--iterations", type=positive_int, default=50,
                   help="PSO iterations of --tune (default: %(default)s)")
    r.add_argument("--seed", type=non_negative_int, default=0,
                   help="noise and tuning seed (default: 0)")
    r.add_argument("--quiet", action="store_true", help="no progress bars")
    r.set_defaults(func=_cmd_reproduce)

    t = sub.add_parser("tune", help="PSO-tune a sliding-mode controller's gains")
    t.add_argument("--controller", default="msmc", choices=PAPER_CONTROLLERS,
                   help="the sliding-mode controller to tune (default: msmc)")
    t.add_argument("--scenario", default="hover", help="preset name or .json/.toml file")
    t.add_argument("--backend", default="analytic", choices=quadsmc.BACKENDS,
                   help="plant flown by every candidate (default: analytic, the fast one)")
    t.add_argument("--actuator", default="wrench", choices=["wrench", "rotor_speeds"],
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
    t.add_argument("--particles", type=positive_int, default=200,
                   help="swarm size (default: %(default)s); every method flies at most "
                        "particles x iterations candidates")
    t.add_argument("--iterations", type=positive_int, default=50,
                   help="swarm iterations (default: %(default)s)")
    t.add_argument("--seed", type=non_negative_int, default=0,
                   help="search and noise seed (default: 0)")
    t.add_argument("--duration", type=positive_float, default=None, help="flight length, s")
    t.add_argument("--ground", action="store_true",
                   help="fly with the ground collider (off: the paper's model has no ground)")
    t.add_argument("--lower", type=finite_float, default=None, help="lower bound of every gain")
    t.add_argument("--upper", type=finite_float, default=None, help="upper bound of every gain")
    t.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of one gain or group (lambda, k, r), after --lower/--upper; "
                        "repeatable")
    t.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="pin a gain (or a group: lambda, k, r); repeatable")
    t.add_argument("--warm-start", action="store_true", help="seed the swarm with Table 2")
    t.add_argument("--method", default="paper",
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
    t.set_defaults(func=_cmd_tune)

    b = sub.add_parser("bench", help="steps per second of the env layers")
    b.add_argument("--backends", default="rapier,analytic",
                   help="comma-separated plants to measure (default: rapier,analytic)")
    b.add_argument("--substeps", type=list_of(positive_int), default=[1, 10],
                   help="comma-separated physics steps per env step (default: 1,10)")
    b.add_argument("--num-envs", type=list_of(positive_int), default=[1, 64, 1024],
                   help="comma-separated vector-env sizes (default: 1,64,1024)")
    b.add_argument("--threads", default=None, help="comma-separated thread counts or 'all'")
    b.add_argument("--seconds", type=positive_float, default=None,
                   help="time per measurement, s (default 1; with --peers 2, --quick 0.3)")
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
    b.set_defaults(func=_cmd_bench)

    s = sub.add_parser("sweep", help="a grid of tuning or evaluation jobs as Ray tasks, "
                       "resumable (docs/RAY.md; needs pip install quadsmc[ray])")
    s.add_argument("spec", help="the grid: a .json (or .toml, Python 3.11+) spec file")
    s.add_argument("--out", default="out/sweep",
                   help="output directory: jobs/<id>.json, one results.json and report.md per "
                        "group, sweep.json, sweep.md (default: out/sweep)")
    s.add_argument("--address", default=None,
                   help="the Ray cluster ('auto', 'HOST:PORT', 'ray://HOST:10001'; default: "
                        "start a local one)")
    s.add_argument("--dry-run", action="store_true",
                   help="list the jobs, their ids and whether they are done; run nothing")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_sweep)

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
    tr.add_argument("--seed", type=non_negative_int, default=0, help="training seed (default: 0)")
    tr.add_argument("--n-envs", type=positive_int, default=None,
                    help="native vector envs (default: the hyperparameter file's n_envs)")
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
    tr.set_defaults(func=_cmd_train)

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
    tg.set_defaults(func=_cmd_train_grid)

    bm = sub.add_parser("benchmark", help="policies against the SMCs, PID and SE(3) on the same "
                        "tasks and metrics (docs/BENCHMARK.md)")
    bm.add_argument("--out", default="out/benchmark", help="output directory")
    bm.add_argument("--policy", action="append", default=[], metavar="[NAME=]DIR",
                    help="a quadsmc train output directory (repeatable; default: the shipped)")
    bm.add_argument("--train", action="store_true",
                    help="retrain the shipped policies first (into OUT/policies)")
    bm.add_argument("--train-timesteps", type=positive_int, default=None, metavar="N",
                    help="with --train: agent steps per policy instead of the recorded budget "
                    "(a quick check of the pipeline; the training records say so)")
    bm.add_argument("--random", type=non_negative_int, default=10, help="random set-point tasks")
    bm.add_argument("--seed", type=non_negative_int, default=0,
                    help="seed of the random tasks and the noise (default: 0)")
    bm.add_argument("--rotor-gains", default=None,
                    help="SMC gains preset on the rotors (default: rotors if present, else paper)")
    bm.add_argument("--no-ground", action="store_true", help="fly without the ground collider")
    bm.add_argument("--quick", action="store_true",
                    help="hover, circle_disturbed and 1 random task at 100 Hz (for tests)")
    bm.add_argument("--quiet", action="store_true", help="no progress output")
    bm.set_defaults(func=_cmd_benchmark)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``quadsmc`` console script."""
    args = _parser().parse_args(argv)
    # the command as given, for the records that keep it (train)
    args.argv = ["quadsmc", *(sys.argv[1:] if argv is None else argv)]
    try:
        return int(args.func(args))
    except (ValueError, TypeError, ImportError) as e:
        print(f"quadsmc {args.command}: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"quadsmc {args.command}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"quadsmc {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
