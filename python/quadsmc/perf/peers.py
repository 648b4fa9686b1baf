"""quadsmc against its peers, side by side in one run (``quadsmc bench --peers``).

The peers are RotorPy 3.0.0 and PyFlyt 0.29.0 from PyPI, each in its own virtual environment
under one cache directory (``.venv-peers/rotorpy``, ``.venv-peers/pyflyt`` by default), made on
first use. Each peer is measured by a small driver (``quadsmc/perf/peer_drivers``) running as a
subprocess in its venv and answering in JSON; quadsmc is measured in this process with the same
timing loops and the same pre-drawn random actions. Every repeat visits every measurement and,
within it, every contender (in a rotating order), so machine drift hits all alike; the figure
kept is the median of the repeats. Timings are reported, never asserted.

Measurements (each contender at its own defaults; docs/PERFORMANCE.md lists them):

* ``single``: one env, random actions, reset on episode end: agent and physics steps per second
  and simulated seconds per wall second;
* ``batched_N``: N envs stepped together (quadsmc's native vector env, rapier and analytic,
  against RotorPy's torch-batched env): env steps per second;
* ``closed_loop``: a controller flying a circle without RL (quadsmc MSMC and SE(3) on
  ``circle``, RotorPy's ``Environment`` with its SE(3) controller): simulated s per wall s;
* ``reset``: the wall time of one ``reset()`` of the single env, ms.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Optional, Sequence

import numpy as np

from quadsmc import files
from quadsmc.tables import rate

__all__ = [
    "PEERS",
    "PeerSpec",
    "default_peers_dir",
    "ensure_peer",
    "format_table",
    "run_peers",
    "write_outputs",
]

DRIVERS = Path(__file__).parent / "peer_drivers"


@dataclass(frozen=True)
class PeerSpec:
    """A peer simulator: what to install into its venv and what must import afterwards."""

    name: str
    label: str
    packages: tuple[str, ...]
    imports: tuple[str, ...]
    note: str = ""
    disk_gib: float = 1.0  # free space the install needs (its size plus pip's unpacking)


PEERS: dict[str, PeerSpec] = {
    "rotorpy": PeerSpec(
        "rotorpy",
        "RotorPy",
        # The batched (Gymnasium/SB3) env imports torch, torchdiffeq, roma, opt_einsum and
        # stable_baselines3, none of which rotorpy declares as a plain dependency.
        ("rotorpy==3.0.0", "torch", "torchdiffeq", "roma", "opt-einsum", "stable-baselines3"),
        ("rotorpy", "torch", "torchdiffeq", "roma", "stable_baselines3"),
        "torch from PyPI is the CUDA build: about 4 GB of wheels",
        disk_gib=8.0,
    ),
    "pyflyt": PeerSpec(
        "pyflyt",
        "PyFlyt",
        ("PyFlyt==0.29.0", "numpy<2", "pybullet"),
        ("PyFlyt.gym_envs", "pybullet"),
        "pybullet 3.2.7 ships a manylinux wheel for CPython 3.11 (no compile)",
        disk_gib=1.5,
    ),
}

# (measure, primary metric, unit, higher is better)
_PRIMARY = {
    "single": ("agent_steps_per_s", "agent steps/s", True),
    "batched": ("env_steps_per_s", "env steps/s", True),
    "closed_loop": ("sim_s_per_wall_s", "sim s / wall s", True),
    "reset": ("reset_ms", "ms", False),
}


def default_peers_dir() -> Path:
    """``$QUADSMC_PEERS_DIR``, else ``.venv-peers`` in the working directory."""
    return Path(os.environ.get("QUADSMC_PEERS_DIR", ".venv-peers"))


def _venv_python(venv: Path) -> Path:
    return venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _imports_ok(python: Path, spec: PeerSpec) -> Optional[str]:
    """None when every module of `spec` imports in `python`, else the error's last line."""
    code = "; ".join(f"import {m}" for m in spec.imports)
    try:
        r = subprocess.run([str(python), "-c", code], capture_output=True, text=True,
                           timeout=300, env=_driver_env())
    except (OSError, subprocess.TimeoutExpired) as e:
        return str(e)
    if r.returncode == 0:
        return None
    lines = (r.stderr or r.stdout).strip().splitlines()
    return lines[-1] if lines else f"exit code {r.returncode}"


def _driver_env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    # The peer's venv must not see this process's packages (quadsmc's .pth, its numpy).
    for var in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV"):
        env.pop(var, None)
    return env


@dataclass
class PeerStatus:
    """Whether a peer can be measured: its interpreter, or why it is skipped."""

    name: str
    python: Optional[Path] = None
    skipped: Optional[str] = None
    install_s: Optional[float] = None
    venv_mib: Optional[float] = None


def _du_mib(path: Path) -> float:
    total = 0
    for root, _, names in os.walk(path):
        for f in names:
            p = os.path.join(root, f)
            if not os.path.islink(p):
                total += os.lstat(p).st_size
    return total / 2**20


def ensure_peer(name: str, peers_dir: Path, install: bool,
                log: Callable[[str], None] = print) -> PeerStatus:
    """Finds peer `name`'s venv under `peers_dir`, making it (venv + pip install, no pip cache
    kept) when it is missing and `install` is true. A peer that cannot be had is skipped with
    the reason, never an error."""
    spec = PEERS[name]
    venv = peers_dir / name
    python = _venv_python(venv)
    status = PeerStatus(name)
    if python.exists():
        err = _imports_ok(python, spec)
        if err is None:
            status.python = python
            return status
        problem = f"{venv} is incomplete ({err})"
    else:
        problem = f"{venv} does not exist"
    if not install:
        status.skipped = (f"not installed: {problem}; run `quadsmc bench --peers` (installs "
                          f"it) or `make bench-peers`")
        return status
    venv.parent.mkdir(parents=True, exist_ok=True)
    free_gib = shutil.disk_usage(venv.parent).free / 2**30
    if free_gib < spec.disk_gib:
        status.skipped = (f"not installed: {problem}, and only {free_gib:.1f} GiB are free "
                          f"under {venv.parent} (the install needs about {spec.disk_gib:g} GiB)")
        return status
    log(f"installing {spec.label} into {venv} ({', '.join(spec.packages)}; {spec.note}) ...")
    venv.parent.mkdir(parents=True, exist_ok=True)
    logfile = peers_dir / f"{name}-install.log"
    t0 = time.perf_counter()
    try:
        with open(logfile, "w") as out:
            if not python.exists():
                subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True,
                               stdout=out, stderr=subprocess.STDOUT)
            subprocess.run([str(python), "-m", "pip", "install", "--no-cache-dir",
                            *spec.packages], check=True, stdout=out, stderr=subprocess.STDOUT,
                           env=_driver_env())
    except (OSError, subprocess.CalledProcessError) as e:
        status.skipped = f"install failed ({e}); see {logfile}"
        return status
    status.install_s = time.perf_counter() - t0
    err = _imports_ok(python, spec)
    if err is not None:
        status.skipped = f"installed but does not import ({err}); see {logfile}"
        return status
    status.venv_mib = _du_mib(venv)
    log(f"installed {spec.label} in {status.install_s:.0f} s ({status.venv_mib:,.0f} MiB)")
    status.python = python
    return status


class _Driver:
    """A peer's driver process: one JSON request line in, one JSON reply line out."""

    def __init__(self, name: str, python: Path, log_path: Path) -> None:
        self.name = name
        self._log = open(log_path, "w")
        self._proc = subprocess.Popen(
            [str(python), str(DRIVERS / f"{name}_driver.py")],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log, text=True,
            env=_driver_env(),
        )
        ready = self._read()
        if not ready.get("ready"):
            raise RuntimeError(f"{name} driver did not start: {ready}")
        self.config: dict[str, Any] = ready["config"]

    def _read(self) -> dict[str, Any]:
        assert self._proc.stdout is not None
        line = self._proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.name} driver exited (code {self._proc.poll()}); see "
                               f"{self._log.name}")
        reply: dict[str, Any] = json.loads(line)
        return reply

    def measure(self, measure: str, **kwargs: Any) -> dict[str, Any]:
        assert self._proc.stdin is not None
        self._proc.stdin.write(json.dumps({"measure": measure, **kwargs}) + "\n")
        self._proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        try:
            if self._proc.stdin is not None:
                self._proc.stdin.close()
            self._proc.wait(timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            self._proc.kill()
        self._log.close()


# --- quadsmc's side, in this process ----------------------------------------------------------
def _common() -> Any:
    # The drivers import it as a top-level module from their own directory; here it is the
    # package's.
    from quadsmc.perf.peer_drivers import timing

    return timing


class _Quadsmc:
    """quadsmc's measurements, with the drivers' timing loops (``peer_drivers/timing.py``)."""

    SUBSTEPS = 10  # QuadSMC-v0's defaults: physics 1 kHz, agent 100 Hz

    def __init__(self) -> None:
        import quadsmc

        self.c = _common()
        self.config = {
            "version": quadsmc.__version__,
            "env": "QuadSMC-v0 at its defaults (paper hover scenario, rotor_speeds actions)",
            "agent_hz": 100,
            "physics_hz": 1000,
            "physics_steps_per_agent_step": self.SUBSTEPS,
            "integrator": "rapier3d f64 (symplectic Euler, TGS contact solver, 1 iteration) "
                          "over a ground half-space; analytic: RK4 (f64)",
            "action": "rotor_speeds, random in [-1, 1]",
            "start": "on the ground at the origin, episode 20 s",
            "closed_loop": "quadsmc.fly('circle', controller) in Rust at 1 kHz, metrics off",
        }

    def single(self, seconds: float) -> dict[str, Any]:
        import gymnasium as gym

        env = gym.make("QuadSMC-v0")
        env.reset(seed=0)
        space: Any = env.action_space
        actions = self.c.action_block(space.low, space.high, space.shape)
        k = [0, 0]

        def step() -> None:
            _, _, term, trunc, _ = env.step(actions[k[0] % len(actions)])
            k[0] += 1
            if term or trunc:
                k[1] += 1
                env.reset()

        r = self.c.rate(step, 1.0, seconds, min_calls=20)
        return {"agent_steps_per_s": r["rate"], "physics_steps_per_s": r["rate"] * self.SUBSTEPS,
                "sim_s_per_wall_s": r["rate"] / 100.0, "episodes": k[1], "calls": r["calls"]}

    def batched(self, seconds: float, num_envs: int, backend: str = "rapier") -> dict[str, Any]:
        import gymnasium as gym

        venv = gym.make_vec("QuadSMC-v0", num_envs=num_envs, backend=backend)
        venv.reset(seed=0)
        space: Any = venv.single_action_space
        shape = (num_envs, *space.shape)
        actions = self.c.action_block(space.low, space.high, shape)
        k = [0, 0]

        def step() -> None:
            _, _, term, trunc, _ = venv.step(actions[k[0] % len(actions)])
            k[0] += 1
            k[1] += int(np.count_nonzero(term | trunc))

        r = self.c.rate(step, float(num_envs), seconds, min_calls=3)
        venv.close()
        # The same vector env without Python (the Rust harness, `ground` workload: this
        # scenario from the ground, random actions, same-step auto-reset): what the Python
        # layer costs, and the figure `vec_scaling` reports for this N.
        from quadsmc import _core
        from quadsmc.gym.env import make_config

        native = _core.bench_native(make_config(backend=backend), "ground", "vector",
                                    num_envs=num_envs, physics_steps=num_envs * self.SUBSTEPS,
                                    min_seconds=seconds)
        return {"env_steps_per_s": r["rate"], "physics_steps_per_s": r["rate"] * self.SUBSTEPS,
                "physics_steps_per_cpu_s": r["rate_per_cpu_s"] * self.SUBSTEPS,
                "native_env_steps_per_s": native["env_steps_per_s"],
                "native_physics_steps_per_cpu_s": native["physics_steps_per_cpu_s"],
                "episodes": k[1], "calls": r["calls"]}

    def reset(self, seconds: float) -> dict[str, Any]:
        import gymnasium as gym

        env = gym.make("QuadSMC-v0")
        env.reset(seed=0)
        r = self.c.mean_time(lambda: env.reset(), seconds)
        return {"reset_ms": 1e3 * r["seconds_per_call"], "calls": r["calls"]}

    def closed_loop(self, seconds: float, duration: float, controller: str) -> dict[str, Any]:
        import quadsmc

        def fly() -> None:
            quadsmc.fly("circle", controller, duration=duration, metrics="none")

        r = self.c.rate(fly, duration, seconds, min_calls=1)
        return {"sim_s_per_wall_s": r["rate"], "physics_steps_per_s": r["rate"] * 1000.0,
                "calls": r["calls"]}


# --- the run -----------------------------------------------------------------------------------
@dataclass
class _Case:
    """One (measurement, contender) pair and its samples."""

    measure: str  # single, batched_256, closed_loop, reset
    kind: str  # the key of _PRIMARY
    contender: str  # quadsmc, quadsmc/analytic, quadsmc/msmc, rotorpy, pyflyt, ...
    peer: Optional[str]  # None for quadsmc
    kwargs: dict[str, Any]
    samples: list[dict[str, Any]] = field(default_factory=list)
    error: Optional[str] = None


def _plan(num_envs: Sequence[int], duration: float) -> list[list[_Case]]:
    """The measurements, each a list of its contenders."""
    def case(measure: str, kind: str, contender: str, peer: Optional[str],
             **kw: Any) -> _Case:
        return _Case(measure, kind, contender, peer, kw)

    plan = [[case("single", "single", "quadsmc", None),
             case("single", "single", "pyflyt", "pyflyt"),
             case("single", "single", "rotorpy", "rotorpy")]]
    for n in num_envs:
        plan.append([case(f"batched_{n}", "batched", "quadsmc", None, num_envs=n),
                     case(f"batched_{n}", "batched", "quadsmc/analytic", None, num_envs=n,
                          backend="analytic"),
                     case(f"batched_{n}", "batched", "rotorpy", "rotorpy", num_envs=n)])
    plan.append([case("closed_loop", "closed_loop", "quadsmc/msmc", None, duration=duration,
                      controller="msmc"),
                 case("closed_loop", "closed_loop", "quadsmc/se3", None, duration=duration,
                      controller="se3"),
                 case("closed_loop", "closed_loop", "rotorpy/se3", "rotorpy",
                      duration=duration)])
    plan.append([case("reset", "reset", "quadsmc", None),
                 case("reset", "reset", "pyflyt", "pyflyt"),
                 case("reset", "reset", "rotorpy", "rotorpy")])
    return plan


def _median(case: _Case, key: str) -> Optional[float]:
    vals = [s[key] for s in case.samples if key in s]
    return float(statistics.median(vals)) if vals else None


def run_peers(
    peers: Iterable[str] = ("rotorpy", "pyflyt"),
    repeats: int = 3,
    seconds: float = 2.0,
    num_envs: Sequence[int] = (256, 4096),
    duration: float = 10.0,
    install: bool = True,
    peers_dir: Optional[Path] = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Measures quadsmc and every peer that is installed (or installable when `install`), in one
    run, alternating contenders; returns the report (``rows`` as in ``peers.json``)."""
    peers = list(peers)
    unknown = [p for p in peers if p not in PEERS]
    if unknown:
        raise ValueError(f"unknown peer(s) {unknown}; known: {sorted(PEERS)}")
    if repeats < 1 or seconds <= 0 or duration <= 0:
        raise ValueError("repeats must be >= 1, seconds and duration > 0")
    peers_dir = Path(peers_dir) if peers_dir is not None else default_peers_dir()
    status = {p: ensure_peer(p, peers_dir, install, log) for p in peers}
    for s in status.values():
        if s.skipped:
            log(f"skipping {PEERS[s.name].label}: {s.skipped}")
    drivers: dict[str, _Driver] = {}
    configs: dict[str, Any] = {}
    ours = _Quadsmc()
    configs["quadsmc"] = ours.config
    for p, s in status.items():
        if s.python is None:
            continue
        peers_dir.mkdir(parents=True, exist_ok=True)
        try:
            drivers[p] = _Driver(p, s.python, peers_dir / f"{p}-driver.log")
            configs[p] = drivers[p].config
        except (OSError, RuntimeError, ValueError) as e:
            s.skipped = f"driver failed to start: {e}"
            log(f"skipping {PEERS[p].label}: {s.skipped}")
    plan = _plan(num_envs, duration)
    load_before = os.getloadavg() if hasattr(os, "getloadavg") else None
    t_start = time.perf_counter()
    try:
        for r in range(repeats):
            for cases in plan:
                # Rotate the order each repeat so no contender always runs first.
                order = cases[r % len(cases):] + cases[: r % len(cases)]
                for c in order:
                    if c.error is not None:
                        continue
                    if c.peer is not None and c.peer not in drivers:
                        continue
                    if c.peer is None:
                        reply = {"ok": True, **getattr(ours, c.kind)(seconds, **c.kwargs)}
                    else:
                        reply = drivers[c.peer].measure(c.kind, seconds=seconds, **c.kwargs)
                    if reply.pop("ok"):
                        c.samples.append(reply)
                    else:
                        c.error = reply.get("error", "failed")
                        log(f"{c.contender} {c.measure}: {c.error}")
            log(f"repeat {r + 1}/{repeats} done ({time.perf_counter() - t_start:.0f} s)")
    finally:
        for d in drivers.values():
            d.close()
    rows = _rows(plan, status)
    return {
        "rows": rows,
        "configs": configs,
        "peers": {p: {"skipped": s.skipped, "install_s": s.install_s, "venv_mib": s.venv_mib,
                      "python": None if s.python is None else str(s.python)}
                  for p, s in status.items()},
        "run": {"repeats": repeats, "seconds_per_measurement": seconds,
                "closed_loop_duration_s": duration, "num_envs": list(num_envs),
                "wall_s": time.perf_counter() - t_start, "machine": platform.platform(),
                "cpus": os.cpu_count(), "load_average_before": load_before,
                "load_average_after": os.getloadavg() if hasattr(os, "getloadavg") else None},
    }


def _rows(plan: list[list[_Case]], status: dict[str, PeerStatus]) -> list[dict[str, Any]]:
    """One row per (measurement, contender): medians of every metric, the samples of the
    primary one and the ratios (how many times quadsmc is faster: > 1 means quadsmc wins)."""
    rows = []
    for cases in plan:
        key, unit, higher = _PRIMARY[cases[0].kind]
        ours = [c for c in cases if c.peer is None]
        for c in cases:
            value = _median(c, key)
            metrics = {k: _median(c, k) for k in (c.samples[0] if c.samples else {})
                       if isinstance(c.samples[0][k], (int, float))}
            row: dict[str, Any] = {
                "measure": c.measure, "contender": c.contender, "metric": key, "unit": unit,
                "higher_is_better": higher, "value": value,
                "samples": [s[key] for s in c.samples], "metrics": metrics,
                "params": c.kwargs, "status": "ok" if value is not None else "skipped",
            }
            if value is None:
                row["reason"] = c.error or (status[c.peer].skipped if c.peer else "no sample")
            if c.peer is None:
                row["ratios"] = {
                    p.contender: _ratio(value, _median(p, key), higher)
                    for p in cases if p.peer is not None
                }
            else:
                row["ratios"] = {q.contender: _ratio(_median(q, key), value, higher)
                                 for q in ours}
            rows.append(row)
    return rows


def _ratio(ours: Optional[float], theirs: Optional[float], higher: bool) -> Optional[float]:
    """How many times quadsmc is faster than the peer (None when either is missing)."""
    if ours is None or theirs is None or ours <= 0 or theirs <= 0:
        return None
    return ours / theirs if higher else theirs / ours


_LABELS = {
    "single": "single env, random actions",
    "closed_loop": "closed loop, circle, no RL",
    "reset": "`reset()` of the single env",
}


def format_table(report: dict[str, Any]) -> str:
    """The Markdown table: one line per quadsmc contender and metric, the peers beside it with
    quadsmc's speed-up over each (×)."""
    rows = report["rows"]
    peers = list(report["peers"])
    labels = [PEERS[p].label for p in peers]
    head = "| measure | unit | quadsmc | " + " | ".join(
        f"{lab} | quadsmc ÷ {lab}" for lab in labels) + " |"
    lines = [head, "|---|---|---:|" + "---:|---:|" * len(peers)]
    measures = list(dict.fromkeys(r["measure"] for r in rows))
    for m in measures:
        mrows = [r for r in rows if r["measure"] == m]
        ours = [r for r in mrows if r["contender"].startswith("quadsmc")]
        theirs = {r["contender"].split("/")[0]: r for r in mrows
                  if not r["contender"].startswith("quadsmc")}
        metrics = [(mrows[0]["metric"], mrows[0]["unit"])]
        if mrows[0]["metric"] in ("agent_steps_per_s", "env_steps_per_s"):
            metrics.append(("physics_steps_per_s", "physics steps/s"))
        if m == "single":
            metrics.append(("sim_s_per_wall_s", "sim s / wall s"))
        higher = mrows[0]["higher_is_better"]
        base = m.split("_")[0] if m.startswith("batched") else m
        label = _LABELS.get(base, f"batched, {m.split('_')[-1]} envs")
        for q in ours:
            name = q["contender"].replace("quadsmc/", "").replace("quadsmc", "rapier")
            for key, unit in metrics:
                ov = q["metrics"].get(key)
                cells = []
                for p in peers:
                    t = theirs.get(p)
                    tv = None if t is None else t["metrics"].get(key)
                    r = _ratio(ov, tv, higher)
                    cells.append(f"{rate(tv)} | {'–' if r is None else f'{r:.1f}×'}")
                lines.append(f"| {label} ({name}) | {unit} | {rate(ov)} | " + " | ".join(cells)
                             + " |")
    return "\n".join(lines)


def _config_table(report: dict[str, Any]) -> str:
    keys = ["version", "env", "agent_hz", "physics_hz", "physics_steps_per_agent_step",
            "integrator", "action", "start", "closed_loop"]
    names = list(report["configs"])
    lines = ["| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for k in keys:
        cells = [str(report["configs"][n].get(k, "–")) for n in names]
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def format_markdown(report: dict[str, Any]) -> str:
    """peers.md: the table, the skipped peers, each contender's configuration, the run."""
    run = report["run"]
    out = ["# quadsmc against its peers", "",
           f"{run['repeats']} alternating repeats of {run['seconds_per_measurement']} s per "
           f"measurement and contender, medians; closed loop: {run['closed_loop_duration_s']} s "
           f"flights. Machine: {run['machine']}, {run['cpus']} CPUs, load average "
           f"{_load(run['load_average_before'])} before, {_load(run['load_average_after'])} "
           "after. quadsmc ÷ peer is how many times quadsmc is faster.", "",
           format_table(report), ""]
    for p, s in report["peers"].items():
        if s["skipped"]:
            out += [f"* {PEERS[p].label} skipped: {s['skipped']}"]
    out += ["", "## Configurations", "", _config_table(report), ""]
    return "\n".join(out)


def _load(la: Optional[Sequence[float]]) -> str:
    return "–" if la is None else " / ".join(f"{x:.1f}" for x in la)


def write_outputs(report: dict[str, Any], out: Path) -> list[Path]:
    """Writes ``out/peers.json`` and ``out/peers.md``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    j, m = out / "peers.json", out / "peers.md"
    files.write_json(j, report, indent=2)
    files.write_text(m, format_markdown(report))
    return [j, m]
