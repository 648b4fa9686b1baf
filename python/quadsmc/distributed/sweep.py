"""Sweeps: a grid of tuning or evaluation jobs run as Ray tasks (``quadsmc sweep SPEC``).

A spec (JSON, or TOML on Python 3.11+) names the grid's axes and the jobs' settings::

    {
      "kind": "tune",                       # or "evaluate": fly Table 2's gains
      "controllers": ["smc", "msmc"],       # tune: the sliding-mode ones only
      "scenarios": ["hover", "circle"],     # presets or .json/.toml scenario files
      "seeds": [0, 1],
      "actuators": ["ideal", "rotors"],     # ideal wrench, or rotor speeds with limits
      "backends": ["analytic"],             # the plant of the tuning and of the flights
      "tune": {"particles": 40, "iterations": 10, "method": "paper"},
      "cpus_per_job": 1,                    # Ray CPUs (and tuner threads) per job
      "max_retries": 3                      # reruns of a job whose worker died
    }

Every combination is one job with a stable id (a hash of its settings). A finished job's
result is written atomically to ``OUT/jobs/<id>.json`` by the driver as soon as it comes back;
a restarted sweep reads them and runs only the jobs without one. A job whose worker dies (a
node lost, a process killed) is run again by Ray up to ``max_retries`` times; an exception
raised by a job is not retried (it would fail the same way) and is reported in ``sweep.json``
with its message, and the job runs again on the next restart.

A tuning job tunes its controller (:func:`quadsmc.control.tuning.tune`, ``actuator`` ``ideal`` →
``wrench``, ``rotors`` → ``rotor_speeds``) and flies the tuned gains on its scenario; an
evaluation job flies the gains ``quadsmc reproduce`` flies (Table 2 for the sliding-mode
controllers, with either actuator). Both fly through ``_core.reproduce``, the paper
comparison's own code, so the results are gathered into the shape ``quadsmc reproduce``
writes (:mod:`quadsmc.paper.report`): one ``results.json`` and ``report.md`` per (kind, backend,
actuator, seed) group in ``OUT/<group>/``, plus ``OUT/sweep.json`` (every job, its status
and group) and ``OUT/sweep.md`` (the index).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Callable, Iterator, Mapping, Optional, Sequence

from quadsmc import _core, files

__all__ = ["Job", "Spec", "SweepResult", "check_spec", "gather", "job_status", "load_spec",
           "read_job", "run_job", "sweep", "sweep_lock"]

KINDS = ("tune", "evaluate")
ACTUATORS = {"ideal": "wrench", "rotors": "rotor_speeds"}
TUNABLE = ("smc", "s-smc", "ssf-smc", "msmc")
CONTROLLERS = (*TUNABLE, "pid", "se3")
_KEYS = {"kind", "controllers", "scenarios", "seeds", "actuators", "backends", "tune",
         "cpus_per_job", "max_retries"}


@dataclass(frozen=True)
class Job:
    """One point of the grid."""

    kind: str
    controller: str
    scenario: str
    seed: int
    actuator: str
    backend: str
    tune: Mapping[str, Any] = field(default_factory=dict)

    def config(self) -> dict[str, Any]:
        """The job's settings (what its id hashes)."""
        return {"kind": self.kind, "controller": self.controller, "scenario": self.scenario,
                "seed": self.seed, "actuator": self.actuator, "backend": self.backend,
                "tune": dict(self.tune) if self.kind == "tune" else {}}

    @property
    def id(self) -> str:
        """16 hex digits of the SHA-256 of the settings as canonical JSON: the same settings
        give the same id on every run and machine."""
        text = json.dumps(self.config(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def group(self) -> str:
        """The results file the job goes into: ``KIND-BACKEND-ACTUATOR-seedN``."""
        return f"{self.kind}-{self.backend}-{self.actuator}-seed{self.seed}"


@dataclass
class Spec:
    """A parsed sweep spec (see the module docstring)."""

    kind: str
    controllers: list[str]
    scenarios: list[str]
    seeds: list[int]
    actuators: list[str]
    backends: list[str]
    tune: dict[str, Any] = field(default_factory=dict)
    cpus_per_job: int = 1
    max_retries: int = 3

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Spec:
        """Checks ``d``; the error names the first bad key."""
        if not isinstance(d, Mapping):
            raise ValueError("a sweep spec must be a table/object of settings")
        unknown = sorted(set(d) - _KEYS)
        if unknown:
            raise ValueError(f"unknown sweep setting(s) {unknown} (expected some of: "
                             f"{', '.join(sorted(_KEYS))})")
        kind = d.get("kind", "tune")
        if kind not in KINDS:
            raise ValueError(f"invalid value for `kind`: {kind!r} (expected one of: "
                             f"{', '.join(KINDS)})")

        def names(key: str, default: Sequence[str], allowed: Optional[Sequence[str]]) -> list[str]:
            v = d.get(key, list(default))
            if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
                raise ValueError(f"invalid value for `{key}`: must be a non-empty list of names")
            bad = [x for x in v if allowed is not None and x not in allowed]
            if bad:
                raise ValueError(f"invalid value for `{key}`: {bad} (expected some of: "
                                 f"{', '.join(allowed or ())})")
            return list(v)

        seeds = d.get("seeds", [0])
        if (not isinstance(seeds, list) or not seeds
                or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**64
                           for s in seeds)):
            raise ValueError("invalid value for `seeds`: must be a non-empty list of integers "
                             "in [0, 2**64)")
        spec = cls(
            kind=kind,
            controllers=names("controllers", TUNABLE, TUNABLE if kind == "tune" else CONTROLLERS),
            scenarios=_scenarios(names("scenarios", ["hover"], None)),
            seeds=list(seeds),
            actuators=names("actuators", ["ideal"], list(ACTUATORS)),
            backends=names("backends", ["analytic"], ["analytic", "rapier"]),
            tune=_table("tune", d.get("tune", {})),
            cpus_per_job=d.get("cpus_per_job", 1),
            max_retries=d.get("max_retries", 3),
        )
        for key in ("cpus_per_job", "max_retries"):
            v = getattr(spec, key)
            if not isinstance(v, int) or isinstance(v, bool) or v < (1 if key == "cpus_per_job"
                                                                      else 0):
                raise ValueError(f"invalid value for `{key}`: {v!r}")
        clash = sorted(set(spec.tune) & {"controller", "scenario", "seed", "actuator", "backend",
                                         "progress", "callback", "executor", "threads"})
        if clash:
            raise ValueError(f"invalid value for `tune`: {clash} are set by the grid or the "
                             "sweep, not per job")
        if spec.kind == "evaluate" and spec.tune:
            raise ValueError("`tune` settings are for kind = \"tune\"")
        return spec

    def jobs(self) -> list[Job]:
        """Every job of the grid, in a fixed order (controllers fastest)."""
        return [Job(self.kind, c, s, seed, a, b, self.tune)
                for b, a, seed, s, c in itertools.product(
                    self.backends, self.actuators, self.seeds, self.scenarios, self.controllers)]


def _table(key: str, v: Any) -> dict[str, Any]:
    if not isinstance(v, Mapping):
        raise ValueError(f"invalid value for `{key}`: must be a table/object of settings")
    return dict(v)


def load_spec(path: str | Path) -> Spec:
    """Reads a spec file: ``.json``, or ``.toml`` (Python 3.11+, ``tomllib``); an error names
    the file."""
    path = Path(path)
    text = files.read_input(path)
    try:
        if path.suffix == ".toml":
            if sys.version_info < (3, 11):
                raise ValueError("TOML specs need Python 3.11+ (tomllib); use JSON")
            import tomllib

            try:
                data = tomllib.loads(text)
            except tomllib.TOMLDecodeError as e:
                raise ValueError(f"not valid TOML: {e}") from None
        else:
            try:
                data = json.loads(text)
            except json.JSONDecodeError as e:
                raise ValueError(f"not valid JSON: {e}") from None
        spec = Spec.from_dict(data)
        check_spec(spec)
        return spec
    except RecursionError:
        # json and tomllib recurse per level: a spec nested thousands deep is not a spec
        raise ValueError(f"{path}: nested too deeply to be a sweep spec") from None
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


class _Checked(Exception):
    """Raised by :func:`check_spec`'s executor: the tuner got as far as its first batch."""


def check_spec(spec: Spec) -> None:
    """Checks what :meth:`Spec.from_dict` cannot before any job runs: each distinct tuning
    set-up's ``tune`` options, by the core's own checks (a tuner whose executor stops it at
    its first batch of flights, so nothing is flown); the error names `tune`. A wrong option
    would otherwise fail every job, after the jobs before it had tuned in full."""
    if spec.kind != "tune":
        return
    from quadsmc.control.tuning import tune

    def stop(_problem: str, _positions: Any) -> list[str]:
        raise _Checked

    seen = set()
    for job in spec.jobs():
        key = (job.controller, job.scenario, job.actuator, job.backend)
        if key in seen:
            continue
        seen.add(key)
        try:
            tune(job.controller, job.scenario, backend=job.backend,
                 actuator=ACTUATORS[job.actuator], seed=job.seed, progress=False,
                 executor=stop, **job.tune)
        except _Checked:
            continue
        except (ValueError, TypeError) as e:
            raise ValueError(f"invalid value for `tune` ({job.controller} on {job.scenario}, "
                             f"{job.actuator}): {e}") from None


def read_job(path: Path, job: Job) -> Optional[dict[str, Any]]:
    """The record of ``job`` in ``path``, or ``None`` when there is none or it is unreadable
    (truncated by a crash, edited, another job's): such a job is not done."""
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, RecursionError, json.JSONDecodeError):
        return None
    if not isinstance(record, dict) or record.get("id") != job.id:
        return None
    # The id alone is not enough: an edited or half-written record with the right id must not
    # count as done (its merge would fail, or merge another job's numbers).
    results = record.get("results")
    if (record.get("job") != json.loads(json.dumps(job.config()))
            or not isinstance(results, dict)
            or not isinstance(results.get("meta"), dict)
            or not isinstance(results.get("scenarios"), dict)
            or not results["scenarios"]
            or not isinstance(record.get("wall_time_s"), (int, float))):
        return None
    return record


def job_status(out: Path, job: Job) -> str:
    """``done``, ``todo`` or ``damaged`` (a job file that :func:`read_job` cannot read)."""
    p = out / "jobs" / f"{job.id}.json"
    if not p.is_file():
        return "todo"
    return "done" if read_job(p, job) is not None else "damaged"


def _set_aside(out: Path, jobs: Sequence[Job]) -> list[Path]:
    """Moves each damaged job file to ``<id>.json.damaged`` (kept for a look, no longer read)
    and says so on stderr, naming it; its job runs again."""
    moved = []
    for job in jobs:
        p = out / "jobs" / f"{job.id}.json"
        if job_status(out, job) == "damaged":
            aside = p.with_name(p.name + ".damaged")
            os.replace(p, aside)
            print(f"quadsmc sweep: {p} is unreadable (truncated?); moved to {aside.name}, "
                  "the job runs again", file=sys.stderr)
            moved.append(aside)
    return moved


@contextmanager
def sweep_lock(out: Path) -> Iterator[None]:
    """Holds ``out/.sweep.lock`` (an advisory ``flock``, released when the process ends, even
    killed) while a sweep writes into ``out``: a second sweep into the same directory would
    run every job again beside the first. Busy: an ``OSError`` saying so."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / ".sweep.lock"
    f: IO[str] = open(path, "a+")
    try:
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock (a sweep there runs alone or clashes)
            yield
            return
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "another process"
            raise OSError(f"{out} is busy: another sweep ({holder}) is writing into it; "
                          "wait for it or choose another --out") from None
        f.seek(0)
        f.truncate()
        f.write(f"pid {os.getpid()}")
        f.flush()
        try:
            yield
        finally:
            f.seek(0)
            f.truncate()
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)
    finally:
        f.close()


def _scenarios(names: list[str]) -> list[str]:
    """``names`` (presets or scenario files), each loaded and checked now: a bad file is an
    error naming it before any job runs, not after a tuning (both the tuning and the
    evaluation fly files)."""
    for n in names:
        if n not in _core.SCENARIOS:
            try:
                _core.scenario_json(n)
            except ValueError as e:
                raise ValueError(f"invalid value for `scenarios`: {e}") from None
    return names


def run_job(job: Job, threads: int = 1) -> dict[str, Any]:
    """Runs one job here (what each Ray task calls) on ``threads`` threads and returns its
    record: ``job`` (the settings), ``results`` (``_core.reproduce``'s dict for the one
    scenario and controller), ``tuning`` (for a tuning job: best cost, evaluations, wall time,
    the gains) and ``wall_time_s``."""
    start = time.perf_counter()
    gains = None
    tuning = None
    if job.kind == "tune":
        from quadsmc.control.tuning import tune

        r = tune(job.controller, job.scenario, backend=job.backend,
                 actuator=ACTUATORS[job.actuator], seed=job.seed, threads=threads,
                 progress=False, **job.tune)
        gains = {job.controller: r["gains"]}
        tuning = {k: r[k] for k in ("best_cost", "evaluations", "wall_time_s",
                                    "evaluations_per_s", "method", "gains")}
    results, _series, _summary = _core.reproduce(
        backend=job.backend, actuation=job.actuator, scenarios=[job.scenario],
        controllers=[job.controller], seed=job.seed, gains=gains, variants=False,
        convergence=False)
    return {"id": job.id, "job": job.config(), "results": results, "tuning": tuning,
            "wall_time_s": time.perf_counter() - start}


@dataclass
class SweepResult:
    """What :func:`sweep` did."""

    out: Path
    jobs: list[Job]
    done: list[str]
    skipped: list[str]
    failed: dict[str, str]
    groups: dict[str, Path]
    wall_time_s: float = 0.0


def _merge(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One reproduce-shaped results dict from the records of one group."""
    metas = [r["results"]["meta"] for r in records]
    meta = dict(metas[0])
    mains = sorted({m["main"] for m in metas})
    if len(mains) > 1:
        # Each job's flight chose its own set-up (the first whose flights complete).
        meta["main"] = " / ".join(mains)
        meta["main_description"] = "; ".join(
            f"`{m}`: {next(x['main_description'] for x in metas if x['main'] == m)}"
            for m in mains)
        meta["main_reason"] = "per job, the first candidate whose flight completes."
    meta["gains_source"] = {}
    for m in metas:
        meta["gains_source"].update(m["gains_source"])
    meta["flights"] = sum(m["flights"] for m in metas)
    meta["wall_time_s"] = sum(r["wall_time_s"] for r in records)
    out: dict[str, Any] = {"meta": meta, "scenarios": {}, "variants": {}, "paper": {},
                           "gains": {}}
    for r in records:
        res = r["results"]
        for scen, by_ctrl in res["scenarios"].items():
            out["scenarios"].setdefault(scen, {}).update(by_ctrl)
        out["paper"].update(res.get("paper", {}))
        out["gains"].update(res.get("gains", {}))
        if "table2" in res:
            out.setdefault("table2", {}).update(res["table2"])
    tuned = {r["job"]["controller"] + "/" + r["job"]["scenario"]: r["tuning"]
             for r in records if r.get("tuning")}
    if tuned:
        meta["tuning"] = tuned
    return out


def gather(out: str | Path, jobs: Sequence[Job]) -> dict[str, Path]:
    """Writes ``results.json`` and ``report.md`` (:func:`quadsmc.paper.report.write_report`)
    for each group of the finished ``jobs`` found in ``out/jobs``; returns the group directories."""
    from quadsmc.paper.report import write_report

    out = Path(out)
    by_group: dict[str, list[dict[str, Any]]] = {}
    for job in jobs:
        record = read_job(out / "jobs" / f"{job.id}.json", job)
        if record is not None:
            by_group.setdefault(job.group, []).append(record)
    dirs = {}
    for group, records in sorted(by_group.items()):
        results = _merge(records)
        d = out / group
        d.mkdir(parents=True, exist_ok=True)
        files.write_text(d / "results.json", json.dumps(results, indent=1))
        write_report(results, d / "report.md")
        dirs[group] = d
    return dirs


def sweep(
    spec: Spec | Mapping[str, Any] | str | Path,
    out: str | Path,
    *,
    address: Optional[str] = None,
    progress: bool = True,
    job_fn: Optional[Callable[[Job, int], dict[str, Any]]] = None,
) -> SweepResult:
    """Runs the jobs of ``spec`` (a :class:`Spec`, its dict, or a spec file) that have no
    result in ``out/jobs`` yet as Ray tasks on the cluster at ``address`` (or a local one),
    writes each result as it arrives, and gathers them (:func:`gather`). ``job_fn(job,
    threads)`` replaces :func:`run_job` (it must return the same record shape). A tqdm bar
    counts the jobs unless ``progress`` is false.

    Every spec error (the tune options included, :func:`check_spec`) is raised before any
    job runs. ``out`` is locked for the sweep (:func:`sweep_lock`: a second sweep into it is
    an ``OSError``); an unreadable job file is moved aside (``<id>.json.damaged``) and its
    job run again; a ``cpus_per_job`` larger than the cluster is a ``ValueError`` at once."""
    start = time.perf_counter()
    if isinstance(spec, (str, Path)):
        spec = load_spec(spec)  # checked, the file named in any error
    else:
        spec = spec if isinstance(spec, Spec) else Spec.from_dict(spec)
        check_spec(spec)  # every spec error before any work
    jobs = spec.jobs()
    ids = [j.id for j in jobs]
    if len(set(ids)) != len(ids):
        raise ValueError("the spec lists the same job twice (a repeated name on an axis)")
    from quadsmc.distributed.executor import connect

    out = Path(out)
    ray = connect(address)  # before the lock: without Ray nothing is created in `out`
    with sweep_lock(out):
        return _sweep(spec, jobs, out, start, ray, progress, job_fn)


def _sweep(spec: Spec, jobs: list[Job], out: Path, start: float, ray: Any,
           progress: bool, job_fn: Optional[Callable[[Job, int], dict[str, Any]]]
           ) -> SweepResult:
    (out / "jobs").mkdir(parents=True, exist_ok=True)
    _set_aside(out, jobs)
    skipped = [j.id for j in jobs if job_status(out, j) == "done"]
    todo = [j for j in jobs if j.id not in set(skipped)]
    if todo:
        cpus = float(ray.cluster_resources().get("CPU", 0))
        if spec.cpus_per_job > cpus:
            # Ray would queue the tasks until a node that large joins: forever, silently
            raise ValueError(f"invalid value for `cpus_per_job`: {spec.cpus_per_job}, but the "
                             f"Ray cluster has {cpus:g} CPUs in all: no job could start")
    fn = job_fn or run_job
    task = ray.remote(num_cpus=spec.cpus_per_job, max_retries=spec.max_retries,
                      retry_exceptions=False)(fn)
    pending = {task.remote(j, spec.cpus_per_job): j for j in todo}
    done: list[str] = []
    failed: dict[str, str] = {}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), initial=len(skipped), desc="sweep", unit="job")
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
            for ref in ready:
                job = pending.pop(ref)
                try:
                    record = ray.get(ref)
                except Exception as e:  # the job's own error, or its retries spent
                    failed[job.id] = _reason(e)
                else:
                    files.write_text(out / "jobs" / f"{job.id}.json", json.dumps(record, indent=1))
                    done.append(job.id)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(failed=len(failed), refresh=False)
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if bar is not None:
            bar.close()
    groups = gather(out, jobs)
    result = SweepResult(out, jobs, done, skipped, failed, groups,
                         time.perf_counter() - start)
    _write_summary(result)
    return result


def _reason(e: BaseException) -> str:
    """One line saying why a job failed: the job's own exception (Ray wraps it in a
    ``RayTaskError`` whose ``cause`` it is), or Ray's (a worker that died, retries spent)."""
    cause = getattr(e, "cause", None)
    err = cause if isinstance(cause, BaseException) else e
    lines = [x for x in str(err).splitlines() if x.strip()]
    return f"{type(err).__name__}: {lines[0] if lines else ''}"


def _write_summary(r: SweepResult) -> None:
    """``sweep.json`` (every job: settings, status, group) and ``sweep.md`` (the index)."""
    rows = []
    for j in r.jobs:
        status = ("failed" if j.id in r.failed else "skipped" if j.id in r.skipped
                  else "done" if j.id in r.done else "missing")
        rows.append({"id": j.id, "status": status, "group": j.group, "job": j.config(),
                     **({"error": r.failed[j.id]} if j.id in r.failed else {})})
    files.write_text(r.out / "sweep.json", json.dumps(
        {"jobs": rows, "wall_time_s": r.wall_time_s,
         "groups": {g: str(p.relative_to(r.out)) for g, p in r.groups.items()}}, indent=1))
    md = [f"# Sweep\n\n{len(r.jobs)} jobs: {len(r.done)} run, {len(r.skipped)} already done, "
          f"{len(r.failed)} failed, in {r.wall_time_s:.1f} s.\n\n"]
    md += [f"- [`{g}`]({g}/report.md)\n" for g in r.groups]
    if r.failed:
        md.append("\n## Failed\n\n")
        md += [f"- `{i}`: {e}\n" for i, e in r.failed.items()]
    files.write_text(r.out / "sweep.md", "".join(md))
