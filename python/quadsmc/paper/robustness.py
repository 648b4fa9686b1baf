"""``quadsmc robustness``: every controller and shipped policy in wind, with the full
aerodynamics (docs/ROBUSTNESS.md).

The grid: the contenders (the four SMCs with their rotor-tuned gains, PID and SE(3) on the
rotors, flown as ``quadsmc benchmark`` flies its "tuned rotors" rows, and the shipped policies
through the env), the paper's ``circle`` and ``hover`` (20 s), and the wind conditions of
:func:`conditions` — calm, a constant wind, a sinusoid, a "1 − cos" gust and Dryden turbulence,
each at three levels (low, medium, high) — all with ``aero="full"``: Table 1's drag alone
(``aero="paper"``) is too small for a wind to move the vehicle. Dryden is stochastic and is
flown over several seeds; the other models are deterministic and are flown once.

Every flight is measured as the benchmark measures (:func:`quadsmc.rl.benchmark.fly_runner_batch`
and :func:`quadsmc.rl.policy.rollout`: the same termination — tilt past 90°, ground impact,
out of bounds, non-finite — and ``quadsmc._core.metrics_of``); a row keeps CF2 (eq 53), the
final position error, whether the flight crashed and how it ended.
:mod:`quadsmc.paper.robustness_report` writes the table and the figure.
"""

from __future__ import annotations

import fnmatch
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

from quadsmc import _core, files
from quadsmc._optional import require, require_rl
from quadsmc.paper.robustness_report import markdown, write_figure
from quadsmc.rl.benchmark import (
    SHIPPED,
    Air,
    Contender,
    LearnedPolicy,
    contenders,
    fly_runner_batch,
    gains_available,
    rollout,
    shipped_present,
    shipped_run,
)

__all__ = [
    "AERO",
    "CONTROLLERS",
    "LEVELS",
    "QUICK_CONDITIONS",
    "TASKS",
    "Condition",
    "condition",
    "conditions",
    "robustness_contenders",
    "run",
    "seed_list_text",
    "select",
    "summarise",
]

AERO = "full"
"""The aerodynamics every flight of the grid flies with (airframe and rotor drag)."""

TASKS: tuple[str, ...] = ("circle", "hover")
"""The paper's scenarios flown (20 s each)."""

CONTROLLERS: tuple[str, ...] = ("smc", "s-smc", "ssf-smc", "msmc", "pid", "se3")
"""The controllers, in the table's order (the SMCs with ``gains="rotors"``, PID and SE(3) with
``"default"``, all on the rotors)."""

LEVELS: tuple[str, ...] = ("low", "medium", "high")
"""The names of each model's three levels in the output."""

QUICK_CONDITIONS: tuple[str, ...] = ("calm", "constant_medium", "gust_medium", "dryden_low")
"""The conditions of ``--quick``."""


@dataclass(frozen=True)
class Condition:
    """One column of the table: a wind (``None``: calm) and whether it is stochastic."""

    id: str
    model: str
    level: Optional[str]
    wind: Optional[dict[str, Any]]
    label: str
    stochastic: bool = False

    def describe(self) -> dict[str, Any]:
        return {"id": self.id, "model": self.model, "level": self.level, "wind": self.wind,
                "label": self.label, "stochastic": self.stochastic}


def _x(v: float) -> list[float]:
    return [float(v), 0.0, 0.0]


def conditions() -> list[Condition]:
    """The grid's conditions: ``calm``; ``constant`` 2, 5, 8 m/s along x; ``sine`` amplitude 1,
    2.5, 4 m/s along x, period 5 s; ``gust`` ("1 − cos") peaks 3, 6, 9 m/s along x lasting 2 s
    from t = 8 s; ``dryden`` light, moderate, severe (MIL-F-8785C at its default 10 ft, mean 0).
    Levels ``low``, ``medium``, ``high`` in that order; ids ``<model>_<level>``."""
    out = [Condition("calm", "calm", None, None, "no wind")]
    for level, v in zip(LEVELS, (2.0, 5.0, 8.0)):
        out.append(Condition(f"constant_{level}", "constant", level,
                             {"model": "constant", "velocity": _x(v)}, f"{v:g} m/s along x"))
    for level, a in zip(LEVELS, (1.0, 2.5, 4.0)):
        out.append(Condition(f"sine_{level}", "sine", level,
                             {"model": "sine", "amplitude": _x(a), "period": [5.0, 5.0, 5.0],
                              "phase": [0.0, 0.0, 0.0], "mean": [0.0, 0.0, 0.0]},
                             f"±{a:g} m/s along x, period 5 s"))
    for level, a in zip(LEVELS, (3.0, 6.0, 9.0)):
        out.append(Condition(f"gust_{level}", "gust", level,
                             {"model": "gust", "amplitude": _x(a), "start": 8.0, "duration": 2.0,
                              "mean": [0.0, 0.0, 0.0]},
                             f"{a:g} m/s peak along x, 8–10 s"))
    for level, name in zip(LEVELS, ("light", "moderate", "severe")):
        out.append(Condition(f"dryden_{level}", "dryden", level,
                             {"model": "dryden", "intensity": name, "mean": [0.0, 0.0, 0.0]},
                             f"Dryden {name}", stochastic=True))
    return out


def condition(name: str, wind: Union[str, Mapping[str, Any], None]) -> Condition:
    """A condition named ``name`` from a wind: a spec (``{"model": "constant", "velocity":
    [80, 0, 0]}``), a Dryden intensity (``light``, ``moderate``, ``severe``), or ``None``,
    ``"off"``, ``"none"`` for calm air. Its level is ``None``; it is stochastic when its model is
    ``dryden``. The core checks the spec here (``ValueError`` naming ``wind.<field>``), before
    anything flies."""
    if not name.strip():
        raise ValueError("a condition needs a name")
    spec: Optional[dict[str, Any]]
    if wind is None or wind in ("off", "none"):
        spec = None
    elif isinstance(wind, str):
        spec = {"model": "dryden", "intensity": wind}
    elif isinstance(wind, Mapping):
        spec = dict(wind)
    else:
        raise TypeError(f"condition {name!r}: a wind is a spec, a name or None, got "
                        f"{type(wind).__name__}")
    if spec is not None:
        _core.EnvConfig("hover", wind=spec, aero=AERO)
    model = "calm" if spec is None else str(spec["model"])
    label = "no wind" if spec is None else json.dumps(spec)
    return Condition(name.strip(), model, None, spec, label, stochastic=model == "dryden")


def select(names: Sequence[str], patterns: Optional[Sequence[str]], what: str) -> list[str]:
    """The ``names`` matching any of ``patterns`` (exact names or shell globs such as
    ``dryden_*``), in the order of ``names``; all of them for ``None``. A pattern that matches
    nothing is refused (``ValueError``)."""
    if patterns is None:
        return list(names)
    for p in patterns:
        if not fnmatch.filter(names, p):
            raise ValueError(f"no {what} matches {p!r} (known: {', '.join(names)})")
    return [n for n in names if any(fnmatch.fnmatchcase(n, p) for p in patterns)]


@dataclass
class Entry:
    """A contender as the grid flies it: its short id (the table's row) and how it flies."""

    id: str
    contender: Contender
    policy: Optional[LearnedPolicy] = field(default=None, repr=False)

    def describe(self) -> dict[str, Any]:
        return {"id": self.id, **self.contender.describe()}


def robustness_contenders(
    policies: Sequence[tuple[str, str]], control_hz: float = 100.0
) -> tuple[list[Contender], str]:
    """The controllers of :data:`CONTROLLERS` on the rotors at ``control_hz`` (the SMCs with
    the rotor-tuned gains, or Table 2's when that preset is missing), then the policies
    ``(name, directory)``: the benchmark's own rows (:func:`quadsmc.rl.benchmark.contenders`)
    less its ideal-actuation ones. Returns them and the SMC gains preset."""
    gains = "rotors" if gains_available("rotors") else "paper"
    rows = [c for c in contenders(policies, gains, (control_hz,)) if c.action_mode != "wrench"]
    ctrl = sorted((c for c in rows if c.kind == "controller"),
                  key=lambda c: CONTROLLERS.index(c.controller or ""))
    return ctrl + [c for c in rows if c.kind != "controller"], gains


def _policies(names: Sequence[str], say: Callable[[str], None]) -> tuple[list[tuple[str, str]],
                                                                          Optional[str]]:
    """The shipped policies ``names`` present on disk, or none (and why) when the ``rl`` extra
    is missing."""
    try:
        require_rl()
    except ImportError as e:
        why = f"policies skipped: {e}"
        say(why)
        return [], why
    # A shipped seed set flies its median seed (one policy per name in the grid).
    found = [(n, str(shipped_run(n))) for n in names if shipped_present(n)]
    missing = [n for n in names if n not in {f[0] for f in found}]
    if not missing:
        return found, None
    note = f"policies not shipped, skipped: {', '.join(missing)}"
    say(note)
    return found, note


def _row(e: Entry, task: str, c: Condition, seed: int, r: Mapping[str, Any]) -> dict[str, Any]:
    m = r.get("metrics")
    cf2 = None if m is None else float(m["cf2"])
    return {
        "contender": e.id, "task": task, "condition": c.id, "seed": seed,
        "crashed": bool(r["crashed"]), "end_reason": str(r["end_reason"]),
        "time_flown": float(r["time_flown"]),
        "cf2": cf2 if cf2 is None or np.isfinite(cf2) else None,
        "final_position_error": r.get("final_position_error"),
    }


def _mean(xs: Sequence[float]) -> Optional[float]:
    return float(np.mean(xs)) if xs else None


def summarise(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per contender × task × condition (in the order first met): ``n`` flights, ``crashes``,
    ``crash_rate``, the mean and spread (standard deviation over the seeds) of CF2 and the mean
    final position error over the flights flown to the end (``None`` when none was), and the
    end reasons counted."""
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["contender"], r["task"], r["condition"]), []).append(r)
    out = []
    for (who, task, cond), g in groups.items():
        ok = [r for r in g if not r["crashed"]]
        cf2 = [r["cf2"] for r in ok if r["cf2"] is not None]
        fin = [r["final_position_error"] for r in ok if r["final_position_error"] is not None]
        reasons: dict[str, int] = {}
        for r in g:
            reasons[r["end_reason"]] = reasons.get(r["end_reason"], 0) + 1
        out.append({
            "contender": who, "task": task, "condition": cond, "n": len(g),
            "crashes": len(g) - len(ok), "crash_rate": (len(g) - len(ok)) / len(g),
            "completed": len(ok), "mean_cf2": _mean(cf2),
            "std_cf2": float(np.std(cf2)) if len(cf2) > 1 else None,
            "mean_final_position_error": _mean(fin),
            "max_final_position_error": max(fin) if fin else None,
            "end_reasons": reasons,
        })
    return out


Job = tuple[Entry, str, Condition, int]


def _air(c: Condition, seed: int) -> dict[str, Any]:
    """The ``wind=``/``aero=`` options of a flight, the benchmark's (:class:`Air`): a Dryden
    wind pinned to the flight's seed, so the runner and the env (which would seed it from the
    episode's draw) meet the same turbulence."""
    return Air(c.wind, AERO).options(seed, True)


def _runner_job(e: Entry, task: str, c: Condition, seed: int) -> dict[str, Any]:
    k = e.contender
    return dict(controller=k.controller, scenario=task, gains=k.gains, actuator=k.action_mode,
                control_hz=k.control_hz, ground=True, seed=seed, **_air(c, seed))


def _fly_policy(e: Entry, task: str, c: Condition, seed: int) -> dict[str, Any]:
    assert e.policy is not None
    env: dict[str, Any] = {"scenario": task, **_air(c, seed)}
    return rollout(e.policy, env, seed=seed, action_mode=e.contender.action_mode,
                   control_hz=e.contender.control_hz, ground=True, metrics="cheap")


def _fly(jobs: Sequence[Job], progress: bool) -> list[dict[str, Any]]:
    """Flies every job (the controllers in parallel batches in Rust, the policies one by one
    through the env) with a progress bar; rows in the order of ``jobs``."""
    from tqdm import tqdm

    rows: list[Optional[dict[str, Any]]] = [None] * len(jobs)
    runner = [i for i, j in enumerate(jobs) if j[0].contender.path == "runner"]
    env = [i for i, j in enumerate(jobs) if j[0].contender.path != "runner"]
    chunk = max(4, 4 * (os.cpu_count() or 1))
    with tqdm(total=len(jobs), desc="robustness", unit="flight", disable=not progress) as bar:
        for s in range(0, len(runner), chunk):
            idx = runner[s:s + chunk]
            flown = fly_runner_batch([_runner_job(*jobs[i]) for i in idx], metrics="cheap")
            for i, r in zip(idx, flown):
                rows[i] = _row(*jobs[i], r)
            bar.update(len(idx))
        if env:
            # One observation at a time: torch's intra-op threads only contend with the
            # runner's pool and any other load (and slow each step down many times over).
            torch = require("torch", "rl", "learned policies")
            threads = torch.get_num_threads()
            torch.set_num_threads(1)
            try:
                for i in env:
                    rows[i] = _row(*jobs[i], _fly_policy(*jobs[i]))
                    bar.update()
            finally:
                torch.set_num_threads(threads)
    return [r for r in rows if r is not None]


def run(
    out: Union[str, Path] = "out/robustness",
    *,
    contenders_: Optional[Sequence[str]] = None,
    conditions_: Optional[Sequence[str]] = None,
    extra_conditions: Sequence[Condition] = (),
    tasks: Sequence[str] = TASKS,
    seeds: int = 5,
    seed: int = 0,
    control_hz: float = 100.0,
    policies: bool = True,
    figure: bool = True,
    progress: bool = True,
    say: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Flies the grid and writes ``robustness.json``, ``robustness.md`` and (with matplotlib)
    ``robustness.png`` into ``out``; returns the JSON document.

    Args:
        contenders_: names or globs of the contenders (controller names of
            :data:`CONTROLLERS`, policy names of ``quadsmc.rl.benchmark.SHIPPED``); all if
            ``None``.
        conditions_: ids or globs of :func:`conditions` (``calm``, ``dryden_*``, ...); all if
            ``None`` (none when only ``extra_conditions`` are wanted: pass ``[]``).
        extra_conditions: more columns (:func:`condition`), after the chosen ones.
        seeds: seeds of a stochastic (Dryden) condition: ``seed, seed + 1, ...``; a
            deterministic condition is flown once, at ``seed``.
        control_hz: the controllers' rate (the shipped policies fly at their own, 100 Hz).
        policies: fly the shipped policies (skipped, with a message, when the ``rl`` extra
            is missing).
    """
    t0 = time.perf_counter()
    if seeds < 1:
        raise ValueError(f"seeds must be at least 1, got {seeds}")
    for t in tasks:
        if t not in TASKS:
            raise ValueError(f"unknown task {t!r} (known: {', '.join(TASKS)})")
    grid = conditions()
    chosen = set(select([c.id for c in grid], conditions_, "condition"))
    conds = [c for c in grid if c.id in chosen] + list(extra_conditions)
    if len({c.id for c in conds}) != len(conds):
        raise ValueError(f"condition ids repeat: {[c.id for c in conds]}")
    if not conds:
        raise ValueError("no condition to fly")
    files.check_writable_dir(Path(out))  # refused now, not after the flights
    known = [*CONTROLLERS, *SHIPPED]
    wanted = select(known, contenders_, "contender")
    skipped = None
    pols: list[tuple[str, str]] = []
    wanted_policies = [n for n in wanted if n in SHIPPED]
    if policies and wanted_policies:
        pols, skipped = _policies(wanted_policies, say)
    elif wanted_policies:
        skipped = "policies not flown (--no-policies)"
    rows_, gains = robustness_contenders(pols, control_hz)
    entries = []
    for c in rows_:
        cid = c.controller if c.kind == "controller" else c.name
        if cid in wanted:
            pol = LearnedPolicy.load(c.policy_dir, c.name) if c.policy_dir else None
            entries.append(Entry(str(cid), c, pol))
    if not entries:
        raise ValueError("no contender to fly" + (f" ({skipped})" if skipped else ""))
    seed_list = {c.id: [seed + i for i in range(seeds)] if c.stochastic else [seed]
                 for c in conds}
    jobs: list[Job] = [(e, t, c, s) for e in entries for t in tasks for c in conds
                       for s in seed_list[c.id]]
    flights = _fly(jobs, progress)
    doc: dict[str, Any] = {
        "schema": "quadsmc-robustness/1",
        "settings": {
            "aero": AERO, "tasks": list(tasks), "duration_s": 20.0, "ground": True,
            "physics_hz": 1000.0, "controllers_control_hz": control_hz,
            "smc_gains": gains, "seed": seed, "seeds": seeds,
            "seeds_note": (f"stochastic (Dryden) conditions: {seeds} seed(s) "
                           f"{seed_list_text(seed, seeds)}; deterministic conditions (calm, "
                           f"constant, sine, gust): one flight, seed {seed}"),
            "policies_skipped": skipped,
            "crash": "the flight ended before its 20 s: tilt past 90°, ground impact faster "
                     "than 3 m/s, out of bounds (50 m), or non-finite",
            "means": "mean CF2 and final position error over the flights flown to the end",
        },
        "conditions": [{**c.describe(), "seeds": seed_list[c.id]} for c in conds],
        "contenders": [e.describe() for e in entries],
        "summary": summarise(flights),
        "flights": flights,
        "wall_seconds": time.perf_counter() - t0,
    }
    # The three files as one run (files.run_directory): a failure part-way keeps the previous
    # run's, and a run without the figure leaves no robustness.png of an earlier one.
    with files.run_directory(Path(out), OUTPUTS) as stage:
        files.write_json(stage / "robustness.json", doc, indent=1)
        if figure:
            try:
                write_figure(doc, stage / "robustness.png")
            except ImportError as e:
                say(f"no figure: {e}")
        files.write_text(stage / "robustness.md", markdown(doc))
    return doc


OUTPUTS = ("robustness.json", "robustness.png", "robustness.md")
"""What :func:`run` writes into its directory, in the order the files are put in place."""


def seed_list_text(seed: int, seeds: int) -> str:
    """``0–4`` (or ``3`` for one seed): the seeds flown, for the output."""
    return f"{seed}" if seeds == 1 else f"{seed}–{seed + seeds - 1}"
