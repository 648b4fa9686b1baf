"""Ray: the tuner's executor, sweeps and training grids on a local cluster this file starts
(``ray.init(num_cpus=2)``, once for the module)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

ray = pytest.importorskip("ray", reason="ray is not installed (pip install 'quadsmc[ray]')")

import cloudpickle  # noqa: E402  (installed with ray)

from quadsmc import _core  # noqa: E402
from quadsmc.control.tuning import tune  # noqa: E402
from quadsmc.distributed.executor import RayExecutor  # noqa: E402
from quadsmc.distributed.sweep import Job, Spec, load_spec, run_job, sweep  # noqa: E402

# The job functions below run in Ray workers, which cannot import this test module.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

SMALL = {"particles": 8, "iterations": 3, "duration": 1.0, "upper": 50.0, "progress": False}
SWEEP_TUNE = {"particles": 4, "iterations": 2, "duration": 0.5, "upper": 50.0}


@pytest.fixture(scope="module", autouse=True)
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _same_run(a: dict, b: dict) -> None:
    assert a["gains"] == b["gains"]
    assert a["best_cost"] == b["best_cost"]  # floats: bit for bit
    assert a["history"] == b["history"]
    assert a["evaluations"] == b["evaluations"]


@pytest.mark.parametrize("method", ["paper", "cmaes"])
def test_ray_executor_gives_the_local_gains_bit_for_bit(method):
    local = tune("msmc", "hover", seed=3, method=method, **SMALL)
    ex = RayExecutor(chunk_size=3)
    far = tune("msmc", "hover", seed=3, method=method, executor=ex, **SMALL)
    _same_run(local, far)
    assert ex.batches == len(far["history"]) >= 2 and ex.tasks >= 2 * ex.batches
    assert far["executor"] == "RayExecutor" and far["threads"] == 2
    by_name = tune("msmc", "hover", seed=3, method=method, executor="ray", **SMALL)
    _same_run(local, by_name)
    assert by_name["executor"] == "ray"


def test_a_failing_task_is_a_clear_python_error():
    ex = RayExecutor(chunk_size=2)
    # The problem tune hands its executor, then positions of the wrong width.
    seen: dict = {}

    def spy(problem: str, positions: np.ndarray) -> list[str]:
        seen["problem"] = problem
        return ex(problem, positions)

    tune("msmc", "hover", seed=0, executor=spy, **{**SMALL, "iterations": 1})
    with pytest.raises(ValueError, match=r"positions.*columns"):
        ex(seen["problem"], np.zeros((4, 3)))
    with pytest.raises(ValueError, match="problem"):
        ex('{"not": "a problem"}', np.zeros((1, 18)))

    def broken(problem: str, positions: np.ndarray) -> list[str]:
        raise RuntimeError("cluster went away")

    with pytest.raises(RuntimeError, match="cluster went away"):
        tune("msmc", "hover", executor=broken, **SMALL)
    with pytest.raises(ValueError, match="chunk_size"):
        RayExecutor(chunk_size=0)
    with pytest.raises(ValueError, match="executor"):
        tune("msmc", "hover", executor="dask", **SMALL)


def test_evaluate_batch_matches_the_local_flights():
    seen: dict = {}

    def spy(problem: str, positions: np.ndarray) -> list[str]:
        seen.setdefault("batches", []).append((problem, np.array(positions)))
        return [_core.evaluate_batch(problem, positions, threads=1)]

    tune("msmc", "hover", seed=1, executor=spy, **SMALL)
    problem, xs = seen["batches"][0]
    whole = json.loads(_core.evaluate_batch(problem, xs))
    parts = [json.loads(_core.evaluate_batch(problem, xs[i:i + 3])) for i in range(0, len(xs), 3)]
    assert whole == [e for p in parts for e in p]
    assert len(whole) == len(xs) and {"cost", "outcome"} <= set(whole[0])


SPEC = {"kind": "tune", "controllers": ["smc", "msmc"], "scenarios": ["hover"],
        "seeds": [0, 1], "tune": SWEEP_TUNE, "max_retries": 2}


def test_sweep_of_four_jobs_completes_and_a_restart_skips_them(tmp_path):
    r = sweep(SPEC, tmp_path, progress=False)
    assert len(r.jobs) == 4 and len(r.done) == 4 and not r.failed and not r.skipped
    for job in r.jobs:
        rec = json.loads((tmp_path / "jobs" / f"{job.id}.json").read_text())
        assert rec["job"] == job.config()
        assert rec["tuning"]["evaluations"] == 8
    # One reproduce-shaped results.json (and report.md) per seed.
    assert sorted(r.groups) == ["tune-analytic-ideal-seed0", "tune-analytic-ideal-seed1"]
    res = json.loads((tmp_path / "tune-analytic-ideal-seed0" / "results.json").read_text())
    assert set(res["scenarios"]["hover"]) == {"smc", "msmc"}
    assert res["meta"]["gains_source"] == {"smc": "tuned", "msmc": "tuned"}
    assert "cf1" in res["scenarios"]["hover"]["msmc"]
    assert (tmp_path / "tune-analytic-ideal-seed0" / "report.md").read_text().startswith("# ")
    # The tuned gains are what the same tuning gives here.
    job = r.jobs[1]
    here = tune(job.controller, job.scenario, seed=job.seed, progress=False, **SWEEP_TUNE)
    rec = json.loads((tmp_path / "jobs" / f"{job.id}.json").read_text())
    assert rec["tuning"]["gains"] == here["gains"]

    mtimes = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "jobs").iterdir()}
    again = sweep(SPEC, tmp_path, progress=False)
    assert again.done == [] and sorted(again.skipped) == sorted(j.id for j in r.jobs)
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "jobs").iterdir()} == mtimes
    summary = json.loads((tmp_path / "sweep.json").read_text())
    assert [j["status"] for j in summary["jobs"]] == ["skipped"] * 4

    # A half-done sweep runs only what is missing.
    first = r.jobs[0]
    (tmp_path / "jobs" / f"{first.id}.json").unlink()
    third = sweep(SPEC, tmp_path, progress=False)
    assert third.done == [first.id] and len(third.skipped) == 3


def crash_once(marker: Path):
    """A job function that kills its own worker process on its first attempt at the ``msmc``
    seed-1 job (the marker file, created before dying, says the attempt happened) and runs
    the job otherwise."""

    def run(job: Job, threads: int) -> dict:
        if job.controller == "msmc" and job.seed == 1 and not marker.exists():
            marker.write_text(str(os.getpid()))
            os._exit(1)
        return run_job(job, threads)

    return run


def test_a_killed_worker_is_retried_and_the_sweep_is_complete(tmp_path):
    marker = tmp_path / "crashed"
    r = sweep(SPEC, tmp_path / "out", progress=False, job_fn=crash_once(marker))
    assert marker.exists(), "the crashing attempt never ran"
    assert not r.failed and len(r.done) == 4
    assert all((tmp_path / "out" / "jobs" / f"{j.id}.json").is_file() for j in r.jobs)
    res = json.loads((tmp_path / "out" / "tune-analytic-ideal-seed1" / "results.json").read_text())
    assert set(res["scenarios"]["hover"]) == {"smc", "msmc"}


def test_without_retries_a_killed_worker_fails_its_job_only(tmp_path):
    marker = tmp_path / "crashed"
    spec = {**SPEC, "max_retries": 0}
    r = sweep(spec, tmp_path, progress=False, job_fn=crash_once(marker))
    assert marker.exists() and len(r.failed) == 1 and len(r.done) == 3
    (bad,) = r.failed
    assert [j.controller for j in r.jobs if j.id == bad] == ["msmc"]
    assert "died" in r.failed[bad] or "Worker" in r.failed[bad], r.failed[bad]
    summary = json.loads((tmp_path / "sweep.json").read_text())
    assert sorted(j["status"] for j in summary["jobs"]) == ["done"] * 3 + ["failed"]
    # The restart runs the failed job (the marker now lets it through) and nothing else.
    again = sweep(spec, tmp_path, progress=False, job_fn=crash_once(marker))
    assert again.done == [bad] and not again.failed


def test_a_job_that_raises_is_reported_and_not_retried(tmp_path):
    calls = tmp_path / "calls"

    def bad_smc(job: Job, threads: int) -> dict:
        if job.controller == "smc" and job.seed == 0:
            with calls.open("a") as f:
                f.write("x")
            raise ValueError("invalid value for `gains`: made up")
        return run_job(job, threads)

    r = sweep(SPEC, tmp_path / "out", progress=False, job_fn=bad_smc)
    assert len(r.done) == 3 and list(r.failed.values()) == [
        "ValueError: invalid value for `gains`: made up"]
    assert calls.read_text() == "x"  # an exception is not retried
    assert "made up" in (tmp_path / "out" / "sweep.md").read_text()


def test_evaluation_sweep_and_spec_errors(tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"kind": "evaluate", "controllers": ["msmc", "pid"],
                                "scenarios": ["hover"], "backends": ["analytic"]}))
    r = sweep(spec, tmp_path / "out", progress=False)
    assert len(r.done) == 2
    res = json.loads((tmp_path / "out" / "evaluate-analytic-ideal-seed0" / "results.json")
                     .read_text())
    assert set(res["scenarios"]["hover"]) == {"msmc", "pid"}
    # The same flight as quadsmc reproduce's.
    ref, _, _ = _core.reproduce(backend="analytic", scenarios=["hover"], controllers=["msmc"],
                                variants=False, convergence=False)
    assert res["scenarios"]["hover"]["msmc"] == ref["scenarios"]["hover"]["msmc"]
    for bad, match in [({"kind": "train"}, "kind"), ({"controllers": ["pid"]}, "controllers"),
                       ({"seeds": [-1]}, "seeds"), ({"actuators": ["jets"]}, "actuators"),
                       ({"tune": {"seed": 3}}, "tune"), ({"colour": 1}, "colour")]:
        with pytest.raises(ValueError, match=match):
            Spec.from_dict(bad)
    toml = tmp_path / "spec.toml"
    toml.write_text('kind = "tune"\ncontrollers = ["smc"]\nseeds = [0, 1]\n[tune]\nparticles = 4\n')
    if sys.version_info >= (3, 11):
        s = load_spec(toml)
        assert len(s.jobs()) == 2 and s.tune == {"particles": 4}
    # Ids are stable: the same settings, the same id; another seed, another id.
    a, b = Spec.from_dict(SPEC).jobs()[:2]
    assert a.id == Spec.from_dict(json.loads(json.dumps(SPEC))).jobs()[0].id
    assert a.id != b.id


def test_train_grid_tiny_run(tmp_path):
    pytest.importorskip("stable_baselines3")
    from quadsmc.distributed.executor import train_grid

    rows = train_grid({"seed": [0, 1], "timesteps": 512, "n_envs": 4, "task": "hover",
                       "eval_every": 256, "max_minutes": 2.0}, tmp_path)
    assert sorted(r["config"]["seed"] for r in rows) == [0, 1]
    for r in rows:
        record = json.loads((Path(r["out"]) / "training.json").read_text())
        assert record["timesteps"] >= 512 and record["seed"] == r["config"]["seed"]
        assert (Path(r["out"]) / "model.zip").is_file()
    with pytest.raises(ValueError, match="unknown settings"):
        train_grid({"learning_rate": [1e-3]}, tmp_path)


def test_ctrl_c_stops_a_ray_tuning_run(python_child):
    import signal
    import textwrap
    import time

    script = textwrap.dedent(
        """
        import sys, time
        import ray
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        from quadsmc.control.tuning import tune
        print("ready", flush=True)
        try:
            tune(particles=200, iterations=1000, upper=50.0, progress=False, executor="ray")
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    p = python_child(script)
    try:
        assert p.stdout is not None
        assert p.stdout.readline().strip() == "ready"
        time.sleep(2.0)
        assert p.poll() is None, "the run ended before the signal"
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        latency = time.perf_counter() - sent
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 3, (out, err[-2000:])
    assert "interrupted" in out
    assert "panicked" not in err
    print(f"ray tune: KeyboardInterrupt handled, exit {latency:.2f} s after SIGINT")


def test_cli_tune_on_ray_and_sweep(tmp_path, capsys):
    from quadsmc.cli import main

    args = ["tune", "--particles", "6", "--iterations", "2", "--duration", "0.5", "--upper", "50",
            "--quiet"]
    assert main([*args, "--report", str(tmp_path / "local.json")]) == 0
    assert main([*args, "--executor", "ray", "--chunk-size", "2",
                 "--report", str(tmp_path / "ray.json")]) == 0
    local = json.loads((tmp_path / "local.json").read_text())
    far = json.loads((tmp_path / "ray.json").read_text())
    assert local["gains"] == far["gains"] and far["executor"] == "ray"
    assert main([*args, "--chunk-size", "2"]) == 2
    assert "executor='ray'" in capsys.readouterr().err

    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**SPEC, "seeds": [0]}))
    out = tmp_path / "sweep"
    assert main(["sweep", str(spec), "--out", str(out), "--dry-run"]) == 0
    assert capsys.readouterr().out.count("todo") == 2
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "2 jobs: 2 run" in capsys.readouterr().out
    assert main(["sweep", str(spec), "--out", str(out), "--dry-run"]) == 0
    assert capsys.readouterr().out.count("done") == 2
