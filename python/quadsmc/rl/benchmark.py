"""``quadsmc benchmark``: learned policies against the sliding-mode controllers and the
baselines, on the same vehicle, the same seeded tasks and the same metrics (docs/BENCHMARK.md).

Two ways to fly, one way to measure:

* policies (and controllers in the ``env`` path) fly the Gym env's native core
  (``quadsmc._core.Env``, what ``gymnasium.make("QuadSMC-v0")`` wraps) and record every physics
  step (``Env.set_recording``);
* controllers in the ``runner`` path fly the Rust closed-loop runner (``quadsmc.fly``), needed for
  Table 2's gains with ideal, unlimited actuation (the env's normalised wrench cannot hold them).

Both give the same physics-rate signals — errors ``[φ, θ, ψ, x, y, z]`` from the true state
(φ and θ against level, since a policy commands no attitude set-point), the applied wrench and
rotor speeds — and the same Rust function turns them into metrics
(``quadsmc._core.metrics_of``: ISE/MSE per channel, CF1/CF2, chattering index, control energy).

The module is a little over 600 lines: the contenders, the tasks, both flight paths, the files
and the shipped policies' training are one concept; the statement over seeds is
:mod:`quadsmc.rl.aggregates`, the seed sets :mod:`quadsmc.rl.seeds`.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from quadsmc import _core, files
from quadsmc._optional import require, require_rl
from quadsmc.gym.env import make_config
from quadsmc.rl.aggregates import aggregates, aggregates_markdown
from quadsmc.rl.policy import (
    SUCCESS_RADIUS,
    LearnedPolicy,
    env_kwargs,
    measure,
    rollout,
)
from quadsmc.rl.seeds import median_run, seed_runs
from quadsmc.tables import metric

__all__ = [
    "BENCHMARKED",
    "SCENARIOS",
    "Contender",
    "LearnedPolicy",
    "contenders",
    "median_run",
    "rollout",
    "run",
    "shipped_policy_dir",
    "shipped_present",
    "shipped_run",
]

SCENARIOS: list[str] = list(_core.SCENARIOS)
CHANNELS: list[str] = list(_core.CHANNELS)

# Episode termination, the same for both paths (the env's defaults): tilt past 90°, ground
# impact faster than 3 m/s.
_MAX_TILT = math.pi / 2
_MAX_IMPACT = 3.0


def shipped_policy_dir(name: str) -> Path:
    """The directory of a policy shipped with the package (``quadsmc/rl/policies/<name>``): one
    run, or a seed set (``seed_<n>/`` runs, :func:`quadsmc.rl.seeds.seed_runs`)."""
    from importlib import resources

    return Path(str(resources.files("quadsmc.rl").joinpath(f"policies/{name}")))


def shipped_present(name: str) -> bool:
    """Whether the shipped policy ``name`` is on disk (a run's ``model.zip`` or a seed set)."""
    d = shipped_policy_dir(name)
    return (d / "model.zip").is_file() or bool(seed_runs(d))


def shipped_run(name: str) -> Path:
    """The directory of one run of the shipped policy ``name`` (:func:`median_run`)."""
    return median_run(shipped_policy_dir(name))


_RUNNER_STOP = {
    "max_tilt": _MAX_TILT,
    "max_impact_speed": _MAX_IMPACT,
    # The env's bounds: 50 m horizontally (per axis here) and altitude within [-1, 50] m.
    "max_abs_error": [1e9, 1e9, 1e9, 50.0, 50.0, 50.0],
}


def _runner_row(f: Any, metrics: str, seconds: float) -> dict[str, Any]:
    """A runner flight (with samples every physics step) measured as :func:`rollout` does."""
    assert f.samples is not None
    errors = np.array(f.errors, dtype=np.float64)
    n = min(errors.shape[0], f.samples["euler"].shape[0])
    errors = errors[:n]
    errors[:, 0:2] = f.samples["euler"][:n, 0:2]
    stop = f.stop or {}
    return measure(
        errors, np.ascontiguousarray(f.wrench[:n]), np.ascontiguousarray(f.rotor_speeds[:n]),
        f.dt, duration=f.duration, crashed=not f.completed,
        end_reason="time_limit" if f.completed else str(stop.get("reason", stop)),
        metrics=metrics, seconds=seconds,
    )


def fly_runner(
    controller: str,
    task: Mapping[str, Any],
    *,
    gains: Any = None,
    actuator: str = "wrench",
    control_hz: Optional[float] = None,
    ground: bool = True,
    seed: int = 0,
    metrics: str = "full",
) -> dict[str, Any]:
    """Flies a controller in the Rust runner on ``task["scenario"]`` (a preset name or a
    scenario dict) and returns its row, measured as :func:`rollout` measures."""
    return fly_runner_batch([dict(controller=controller, scenario=task["scenario"], gains=gains,
                                  actuator=actuator, control_hz=control_hz, ground=ground,
                                  seed=seed)], metrics)[0]


def fly_runner_batch(jobs: Sequence[Mapping[str, Any]], metrics: str = "full") -> list[dict]:
    """Several runner flights in parallel (Rust, all cores); each job has :func:`fly_runner`'s
    arguments."""
    from quadsmc.control.flight import fly_batch

    t0 = time.perf_counter()
    prepared = [{**j, "record_every": 1, "stop": _RUNNER_STOP} for j in jobs]
    flights = fly_batch(prepared, metrics="cheap", signals=True)
    per = (time.perf_counter() - t0) / max(1, len(jobs))
    return [_runner_row(f, metrics, per) for f in flights]


@dataclass
class Contender:
    """One row of the benchmark: how it acts, through which path, at which rate."""

    name: str
    kind: str  # "policy", "controller" or "residual"
    path: str  # "env" or "runner"
    action_mode: str  # the env's action mode / the runner's actuator
    control_hz: float
    gains: Optional[str] = None
    controller: Optional[str] = None
    policy_dir: Optional[str] = None
    group: Optional[str] = None  # a seed set's name: its seeds' rows aggregate under it
    seed: Optional[int] = None  # the training seed of a seed set's row
    base: Optional[str] = None  # the residual mode's base controller, by name

    def describe(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if v is not None}


SMCS = ["smc", "s-smc", "ssf-smc", "msmc"]
RESIDUAL_DEFAULT_BASE = "ssf-smc"  # the env's default `residual.controller`


def contenders(
    policies: Sequence[tuple[str, str]],
    rotor_gains: Optional[str] = "rotors",
    rates: Sequence[float] = (1000.0, 100.0),
) -> list[Contender]:
    """The benchmark's rows: each policy ``(name, directory)`` (env path); the four SMCs with
    Table 2's gains and ideal actuation (1 kHz), and with ``rotor_gains`` on the rotors at each
    rate in ``rates``; PID and SE(3) on the rotors at each rate (controllers: runner path)."""
    out: list[Contender] = []
    for name, d in policies:
        runs: list[tuple[Optional[int], Path]] = [*seed_runs(d)] or [(None, Path(d))]
        for seed, run_dir in runs:
            rec = json.loads((run_dir / "training.json").read_text())
            mode = rec.get("action_mode", "rotor_speeds")
            base = None
            if mode == "residual":
                base = str(((rec.get("env_kwargs") or {}).get("residual") or {}).get(
                    "controller", RESIDUAL_DEFAULT_BASE))
            out.append(Contender(
                name if seed is None else f"{name} seed {seed}",
                "residual" if mode in ("attitude", "residual") else "policy", "env", mode,
                float(rec.get("control_hz", 100.0)), policy_dir=str(run_dir),
                group=name, seed=seed if seed is not None else rec.get("seed"), base=base,
            ))
    for c in SMCS:
        out.append(Contender(f"{c} paper ideal", "controller", "runner", "wrench", 1000.0,
                             gains="paper", controller=c))
    for hz in rates:
        for c in SMCS:
            if rotor_gains is not None:
                label = "tuned" if rotor_gains == "rotors" else rotor_gains
                out.append(Contender(f"{c} {label} rotors {hz:g}Hz", "controller", "runner",
                                     "rotor_speeds", hz, gains=rotor_gains, controller=c))
        for c in ("pid", "se3"):
            out.append(Contender(f"{c} rotors {hz:g}Hz", "controller", "runner", "rotor_speeds", hz,
                                 gains="default", controller=c))
    return out


def tasks(n_random: int, seed: int) -> list[dict[str, Any]]:
    """The benchmark's tasks: the paper's eight scenarios (20 s, each with its own disturbance,
    noise and parameter change) and ``n_random`` hover flights from a random start (±1 m, on or
    above the ground) to a random set-point (±1.5 m around the paper's (1, 2, 2), ±3 rad yaw
    around 5 rad), 10 s each, drawn from ``seed``."""
    out: list[dict[str, Any]] = [
        {"id": s, "env": {"scenario": s}, "seed": seed} for s in SCENARIOS
    ]
    for i in range(n_random):
        out.append({
            "id": f"random_{i}",
            "env": {
                "scenario": "hover",
                "episode_seconds": 10.0,
                "task": {"start": 1.0, "start_yaw": 0.5, "setpoint": 1.5, "setpoint_yaw": 3.0},
            },
            "seed": seed + 1000 + i,
        })
    return out


def _drawn_scenario(task_env: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """The scenario the env flies for ``task_env`` at ``seed`` (its random start and set-point
    drawn), as a scenario dict the runner takes."""
    env = _core.Env(make_config(**task_env))
    env.reset(seed)
    st = env.state()
    s = json.loads(_core.scenario_json(task_env.get("scenario", "hover")))
    if task_env.get("task"):
        rp, ry = st["ref_position"], float(st["ref_yaw"])
        s["reference"] = {
            k: {"type": "constant", "value": float(v)}
            for k, v in zip(("x", "y", "z", "yaw"), (*rp, ry))
        }
        s["initial_position"] = [float(v) for v in st["position"]]
        s["initial_yaw"] = float(st["euler"][2])
    if task_env.get("episode_seconds") is not None:
        s["duration"] = float(task_env["episode_seconds"])
    s["name"] = f"{s['name']}_drawn"
    return s


def gains_available(name: str, vehicle: Any = None) -> bool:
    """Whether every sliding-mode controller has a gains preset ``name`` (for ``vehicle``)."""
    config = make_config("hover", **({} if vehicle is None else {"vehicle": vehicle}))
    for c in SMCS:
        try:
            _core.Controller(c, config, name)
        except ValueError:
            return False
    return True


@dataclass(frozen=True)
class Air:
    """The wind and aerodynamics every contender flies (``None``: the scenario's wind, the
    paper's aerodynamics), the same options for the runner and the env."""

    wind: Any = None
    aero: Any = None
    vehicle: Any = None

    def options(self, seed: int, ground: bool) -> dict[str, Any]:
        """The ``wind=``/``aero=`` options of one flight seeded with ``seed``.

        The runner seeds the turbulence with the flight's seed and the env with the episode's
        (drawn from ``reset(seed)``), so unpinned turbulence would differ between the paths:
        a Dryden wind without its own ``seed`` gets the task's, and every contender meets the
        same gusts. A flight without the ground (the ideal rows: the paper's world) flies
        without ground effect, which needs one."""
        out: dict[str, Any] = {}
        wind = self.wind
        if isinstance(wind, str) and wind not in ("off", "none"):
            wind = {"model": "dryden", "intensity": wind}  # what the name means
        if isinstance(wind, Mapping) and wind.get("model") == "dryden" and wind.get(
                "seed") is None:
            wind = {**wind, "seed": seed}
        if wind is not None:
            out["wind"] = wind
        aero = self.aero
        if not ground and isinstance(aero, Mapping) and aero.get("ground_effect"):
            aero = {**aero, "ground_effect": False}
        if aero is not None:
            out["aero"] = aero
        if self.vehicle is not None:
            out["vehicle"] = self.vehicle
        return out


def _runner_jobs(c: Contender, tasks_: Sequence[Mapping[str, Any]], ground: bool,
                 air: Air = Air()) -> list[dict]:
    jobs = []
    for task in tasks_:
        env_kw, seed = dict(task["env"]), int(task["seed"])
        scenario: Any = env_kw["scenario"] if set(env_kw) == {"scenario"} else _drawn_scenario(
            env_kw, seed)
        jobs.append(dict(controller=c.controller, scenario=scenario, gains=c.gains,
                         actuator=c.action_mode, control_hz=c.control_hz, ground=ground,
                         seed=seed, **air.options(seed, ground)))
    return jobs


def _fly_env(c: Contender, task: Mapping[str, Any], ground: bool, metrics: str,
             learned: dict[str, LearnedPolicy], air: Air = Air()) -> dict[str, Any]:
    seed = int(task["seed"])
    env_kw = {**task["env"], **air.options(seed, ground)}
    if c.policy_dir is not None:
        policy: Any = learned[c.name]
    else:
        from quadsmc.control.controllers import make

        config = make_config(**env_kwargs(env_kw, c.action_mode, c.control_hz, ground))
        policy = make(c.controller or "", config, gains=c.gains)
    return rollout(policy, env_kw, seed=seed, action_mode=c.action_mode,
                   control_hz=c.control_hz, ground=ground, metrics=metrics)


def _flights(c: Contender, tasks_: Sequence[Mapping[str, Any]], ground: bool, metrics: str,
             learned: dict[str, LearnedPolicy], air: Air = Air()) -> list[dict[str, Any]]:
    if c.path == "runner":
        # Table 2 with ideal actuation flies the paper's world: no ground (docs/PAPER.md §1).
        g = False if c.action_mode == "wrench" else ground
        rows = fly_runner_batch(_runner_jobs(c, tasks_, g, air), metrics)
    else:
        rows = [_fly_env(c, t, ground, metrics, learned, air) for t in tasks_]
    for r, t in zip(rows, tasks_):
        r["task"] = t["id"]
    return rows


def _summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Aggregates: over the paper's scenarios and over the random set-points separately, the
    success and crash rates and the mean final position error (over flights flown to the end);
    hover's CF1, the mean CF2 of the seven trajectory scenarios, and the mean chattering index
    and control energy over the paper's scenarios flown to the end."""

    def ok(r: Mapping[str, Any]) -> bool:
        return not r["crashed"] and r.get("metrics") is not None

    def mean(xs: list[float]) -> Optional[float]:
        return float(np.mean(xs)) if xs else None

    def rates(group: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        n = len(group)
        return {
            "tasks": n,
            "success_rate": sum(bool(r["success"]) for r in group) / n if n else None,
            "crash_rate": sum(bool(r["crashed"]) for r in group) / n if n else None,
            "mean_final_position_error": mean(
                [r["final_position_error"] for r in group if ok(r)]),
        }

    paper = [r for r in rows if r["task"] in SCENARIOS]
    random = [r for r in rows if r["task"] not in SCENARIOS]
    done = [r for r in paper if ok(r)]
    hover = next((r for r in paper if r["task"] == "hover"), None)
    track = [r for r in done if r["task"] != "hover"]
    return {
        "paper": rates(paper),
        "random": rates(random),
        "hover_cf1": hover["metrics"]["cf1"] if hover is not None and ok(hover) else None,
        "hover_final_position_error": (
            hover["final_position_error"] if hover is not None and ok(hover) else None),
        "mean_tracking_cf2": mean([r["metrics"]["cf2"] for r in track]),
        "tracking_completed": len(track),
        "mean_chattering_index": mean([r["metrics"]["chattering_index"] for r in done]),
        "mean_control_energy": mean(
            [float(sum(r["metrics"]["control"]["energy"])) for r in done]),
    }


SHIPPED = ("ppo", "ppo_rotors", "ppo_residual", "ppo_attitude")
"""Policies shipped under ``quadsmc/rl/policies/`` (the robustness study flies them all)."""

BENCHMARKED = ("ppo", "ppo_rotors", "ppo_residual")
"""The shipped policies the benchmark flies by default (and ``--train`` retrains).
``ppo_attitude`` left the table: it crashes in 1 of the 8 paper scenarios and ends the paper
hover 0.26 m off, short of the bar a contender must clear (no crash, hover < 5 cm); it stays
shipped as the robustness study's record (docs/BENCHMARK.md, "The hybrid policy")."""


def run(
    out: Union[str, Path] = "out/benchmark",
    *,
    policies: Optional[Sequence[tuple[str, str]]] = None,
    n_random: int = 10,
    seed: int = 0,
    rotor_gains: Optional[str] = None,
    rates: Sequence[float] = (1000.0, 100.0),
    ground: bool = True,
    scenarios: Optional[Sequence[str]] = None,
    metrics: str = "full",
    plots: bool = True,
    verbose: bool = True,
    wind: Any = None,
    aero: Any = None,
    vehicle: Any = None,
) -> dict[str, Any]:
    """Flies every contender through every task and writes ``benchmark.json`` (schema in
    docs/BENCHMARK.md), ``benchmark.md`` and plots into ``out``. ``policies`` are
    ``(name, directory)`` pairs (default: the shipped ones); ``rotor_gains`` the SMC gains preset
    flown on the rotors (default ``"rotors"`` when it exists, else ``"paper"``). ``wind`` and
    ``aero`` (the env's options) are flown by every contender on both paths, Dryden
    turbulence seeded by each task's seed (:class:`Air`). ``vehicle`` is flown by every
    contender (the SMCs' ``rotors`` gains are that vehicle's); the shipped policies were
    trained on the paper's vehicle, so another vehicle flies only the ``policies`` given."""
    t0 = time.perf_counter()
    air = Air(wind, aero, vehicle)
    if vehicle is not None:
        make_config("hover", vehicle=vehicle)  # a bad vehicle is refused before anything flies
    out = Path(out)
    files.check_writable_dir(out)  # refused now, not after the flights; nothing made yet
    if policies is None:
        policies = [] if vehicle not in (None, "paper") else [
            (n, str(shipped_policy_dir(n))) for n in BENCHMARKED if shipped_present(n)]
    if rotor_gains is None:
        rotor_gains = "rotors" if gains_available("rotors", vehicle) else "paper"
    rows = contenders(policies, rotor_gains, rates)
    learned: dict[str, LearnedPolicy] = {}
    if policies:
        require_rl()
        learned = {c.name: LearnedPolicy.load(c.policy_dir, c.name)
                   for c in rows if c.policy_dir is not None}
    all_tasks = tasks(n_random, seed)
    if scenarios is not None:
        keep = set(scenarios)
        all_tasks = [t for t in all_tasks if t["id"] in keep or t["id"] not in SCENARIOS]
    results: list[dict[str, Any]] = []
    for c in rows:
        tc = time.perf_counter()
        flights = _flights(c, all_tasks, ground, metrics, learned, air)
        entry = {**c.describe(), "summary": _summary(flights), "flights": flights,
                 "wall_seconds": time.perf_counter() - tc}
        results.append(entry)
        if verbose:
            s = entry["summary"]
            print(f"  {c.name:<24} paper: crash {s['paper']['crash_rate']:.2f}, hover final "
                  f"{metric(s['hover_final_position_error'], 3)} m; random: success "
                  f"{metric(s['random']['success_rate'], 2)}  ({entry['wall_seconds']:.1f} s)",
                  flush=True)
    doc = {
        "schema": "quadsmc-benchmark/1",
        "settings": {
            "seed": seed, "n_random": n_random, "ground": ground, "rates": list(rates),
            "rotor_gains": rotor_gains, "rotor_gains_are_tuned": rotor_gains == "rotors",
            "success_radius": SUCCESS_RADIUS, "channels": CHANNELS,
            "physics_hz": 1000.0, "metrics": metrics, "wind": wind, "aero": aero,
            "vehicle": vehicle,
        },
        "tasks": all_tasks,
        "contenders": results,
        "aggregates": aggregates(results, seed=seed),
        "wall_seconds": time.perf_counter() - t0,
    }
    # The three files or none: a failure part-way keeps the previous run's, and a run without
    # plots leaves no benchmark.png of an earlier one.
    with files.run_directory(out, OUTPUTS) as stage:
        files.write_json(stage / "benchmark.json", doc, indent=1)
        if plots:
            write_plots(doc, stage)
        files.write_text(stage / "benchmark.md", markdown(doc))
    return doc


OUTPUTS = ("benchmark.json", "benchmark.png", "benchmark.md")
"""What :func:`run` writes into its directory (``policies/``, ``--train``'s, is each training's
own), in the order the files are put in place: :func:`quadsmc.files.run_directory`."""


def markdown(doc: Mapping[str, Any]) -> str:
    """The benchmark as Markdown: the summary table, then hover and the disturbed circle per
    contender (per-channel ISE/MSE, CF1/CF2)."""
    s = doc["settings"]
    lines = [
        "# Benchmark: learned policies against the sliding-mode controllers",
        "",
        f"Tasks: the paper's {len(SCENARIOS)} scenarios and {s['n_random']} random set-points "
        f"(seed {s['seed']}); ground {'on' if s['ground'] else 'off'}; physics 1 kHz; "
        f"success = flown to the end without a crash and final |e_p| < {s['success_radius']} m. "
        f"Rotor SMC gains: `{s['rotor_gains']}`"
        + ("" if s["rotor_gains_are_tuned"] else
           " (Table 2's: the rotor-tuned presets were not available)") + ". "
        "φ and θ channels: the attitude itself (against level), for every contender. "
        "Means over the flights flown to the end."
        + "".join(f" {k.capitalize()}: `{json.dumps(s[k])}`." for k in ("vehicle", "wind", "aero")
                  if s.get(k) is not None),
        "",
        "| contender | kind | path | action mode | control rate | paper: crash | paper: "
        "success | hover final e_p (m) | hover CF1 | tracking CF2 (mean) | random: success | "
        "random: crash | random: final e_p (m) | chattering (rad/s) | energy |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in doc["contenders"]:
        m = c["summary"]
        p, r = m["paper"], m["random"]
        lines.append(
            f"| {c['name']} | {c['kind']} | {c['path']} | {c['action_mode']} | "
            f"{c['control_hz']:g} Hz | {metric(p['crash_rate'], 2)} | "
            f"{metric(p['success_rate'], 2)} | "
            f"{metric(m['hover_final_position_error'], 3)} | {metric(m['hover_cf1'])} | "
            f"{metric(m['mean_tracking_cf2'])} ({m['tracking_completed']}) | "
            f"{metric(r['success_rate'], 2)} | {metric(r['crash_rate'], 2)} | "
            f"{metric(r['mean_final_position_error'], 3)} | "
            f"{metric(m['mean_chattering_index'], 3)} | "
            f"{metric(m['mean_control_energy'])} |"
        )
    lines += aggregates_markdown(doc.get("aggregates") or [])
    for scen, key, cost in (("hover", "ise", "cf1"), ("circle_disturbed", "mse", "cf2")):
        lines += ["", f"## {scen}: {key.upper()} per channel and {cost.upper()}", "",
                  "| contender | end | final e_p (m) | " + " | ".join(CHANNELS)
                  + f" | {cost.upper()} |",
                  "|---|---|---|" + "---|" * (len(CHANNELS) + 1)]
        for c in doc["contenders"]:
            r = next((f for f in c["flights"] if f["task"] == scen), None)
            if r is None:
                continue
            m = r.get("metrics")
            vals = ([metric(ch[key]) for ch in m["channels"]] + [metric(m[cost])]) if m else \
                ["–"] * (len(CHANNELS) + 1)
            end = r["end_reason"] + (f" at {r['time_flown']:.2f} s" if r["crashed"] else "")
            lines.append(f"| {c['name']} | {end} | {metric(r['final_position_error'], 3)} | "
                         + " | ".join(vals) + " |")
    lines += ["", f"Wall time: {doc['wall_seconds']:.0f} s.", ""]
    return "\n".join(lines)


def write_plots(doc: Mapping[str, Any], out: Path) -> list[Path]:
    """Bar charts: success/crash rates and mean final error per contender."""
    try:
        matplotlib = require("matplotlib", "render")
        matplotlib.use("Agg")
        plt = require("matplotlib.pyplot", "render")
    except ImportError:
        return []
    cs = doc["contenders"]
    names = [c["name"] for c in cs]
    y = np.arange(len(cs))
    fig, ax = plt.subplots(1, 2, figsize=(10, 0.3 * len(cs) + 1.5), sharey=True)
    ax[0].barh(y - 0.2, [c["summary"]["paper"]["crash_rate"] or 0.0 for c in cs], 0.4,
               label="crash, paper scenarios")
    ax[0].barh(y + 0.2, [c["summary"]["random"]["success_rate"] or 0.0 for c in cs], 0.4,
               label="success, random set-points")
    ax[0].set(yticks=y, yticklabels=names, xlabel="rate over tasks")
    ax[0].legend(fontsize=7)
    for k, key, lab in ((-0.2, "paper", "paper scenarios"), (0.2, "random", "random")):
        err = [c["summary"][key]["mean_final_position_error"] or np.nan for c in cs]
        ax[1].barh(y + k, err, 0.4, label=lab)
    ax[1].legend(fontsize=7)
    ax[1].set(xscale="log", xlabel="mean final position error (m), flights flown to the end")
    ax[1].invert_yaxis()
    fig.tight_layout()
    p = out / "benchmark.png"
    files.save_figure(fig, p, dpi=110)
    plt.close(fig)
    return [p]


SHIPPED_TRAINING: dict[str, dict[str, Any]] = {
    # A seed set (`seeds`) is trained with `quadsmc train --seeds`, at the step budget the
    # recipe had alone on this machine in 15 minutes (the shipped seed 1 was that run itself).
    "ppo": {"algo": "ppo", "task": "all", "seeds": [0, 1, 2, 3, 4],
            "action_mode": "thrust_moments", "eval_every": 100_000,
            "env_kwargs": {"reward": {"yaw": 0.5}}, "timesteps": 4_358_160, "max_minutes": None},
    "ppo_rotors": {"algo": "ppo", "task": "all", "seed": 0, "hyperparams": "ppo_static"},
    "ppo_residual": {"algo": "ppo", "task": "all", "seeds": [0, 1, 2],
                     "action_mode": "residual", "hyperparams": "ppo_residual",
                     "eval_every": 250_000, "env_kwargs": {"reward": {"yaw": 0.5}},
                     "max_minutes": 12.0},
    "ppo_attitude": {"algo": "ppo", "task": "all", "seed": 0, "action_mode": "attitude",
                     "hyperparams": "ppo_static"},
}
"""How each shipped policy was trained (``quadsmc train`` arguments; the record of each run is
its ``training.json``)."""


def train_shipped(
    out: Union[str, Path], quiet: bool = False, timesteps: Optional[int] = None
) -> list[tuple[str, str]]:
    """Retrains the benchmarked shipped policies into ``out/policies/<name>`` with their
    recorded arguments (a seed set seed by seed; ``timesteps``: that many agent steps each
    instead of the recorded budget, with no wall-time cap); returns ``(name, directory)``
    pairs for :func:`run`."""
    from quadsmc.rl.seeds import train_seeds
    from quadsmc.rl.train import train

    done = []
    for name in BENCHMARKED:
        kw = dict(SHIPPED_TRAINING[name])
        d = Path(out) / "policies" / name
        seeds = kw.pop("seeds", None)
        args = ["quadsmc", "train", f"--algo={kw['algo']}", f"--task={kw['task']}",
                f"--seeds={','.join(map(str, seeds))}" if seeds else f"--seed={kw['seed']}",
                f"--out={d}"]
        if "action_mode" in kw:
            args.append(f"--action-mode={kw['action_mode']}")
        if "hyperparams" in kw:
            args.append(f"--hyperparams={kw['hyperparams']}")
        if "eval_every" in kw:
            args.append(f"--eval-every={kw['eval_every']}")
        if "env_kwargs" in kw:
            args += ["--env-kwargs", *(f"{k}:{v!r}" for k, v in kw["env_kwargs"].items())]
        if timesteps is not None:
            kw.update(timesteps=timesteps, max_minutes=None, eval_every=max(1, timesteps))
        if kw.get("timesteps") is not None:
            args.append(f"--timesteps={kw['timesteps']}")
        if "max_minutes" in kw:
            args.append(f"--max-minutes={kw['max_minutes'] or 0}")
        if seeds:
            train_seeds(out=str(d), seeds=seeds, command=args, verbose=not quiet, **kw)
        else:
            train(out=str(d), command=args, verbose=not quiet, **kw)
        done.append((name, str(d)))
    return done
