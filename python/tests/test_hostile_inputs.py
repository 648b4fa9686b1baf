"""Hostile input files (issue 28): a policy directory, a hyperparameter file or a sweep spec
from anywhere runs no code of its own, and every bad one is a single line naming the file and
the field (exit code 2), never a traceback; a sweep's resume survives a damaged job file, two
sweeps do not share a directory, and a sweep that could never start says so at once."""

from __future__ import annotations

import base64
import json
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadsmc import _core
from quadsmc.cli import main

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

import torch
from stable_baselines3 import PPO, SAC

from quadsmc.rl.benchmark import SHIPPED, shipped_run
from quadsmc.rl.policy import LearnedPolicy, load_model


def one_line(capsys: Any, code: int, *names: str, expected: int = 2) -> str:
    """The command ended with ``expected`` and one stderr line naming each of ``names``."""
    err = capsys.readouterr().err.strip()
    assert code == expected, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for n in names:
        assert n in err, f"{n!r} not in {err!r}"
    return err


class _Touch:
    """A pickle that creates ``path`` when unpickled: the payload of a crafted file."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self) -> Any:
        return (Path.touch, (Path(self.path),))


def _rewrite(zip_path: Path, **members: bytes) -> None:
    """``zip_path`` with some members replaced."""
    with zipfile.ZipFile(zip_path) as z:
        content = {n: z.read(n) for n in z.namelist()}
    content.update(members)
    with zipfile.ZipFile(zip_path, "w") as z:
        for n, b in content.items():
            z.writestr(n, b)


@pytest.fixture
def policy_dir(tmp_path: Path) -> Path:
    """A copy of the shipped ``ppo_rotors`` (no memory) to damage."""
    d = tmp_path / "pol"
    shutil.copytree(shipped_run("ppo_rotors"), d)
    return d


# Untrusted inputs: nothing in a policy directory or hyperparameter file runs --------------
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policies_act_as_sb3_load_bit_for_bit(name: str) -> None:
    d = shipped_run(name)
    mine = LearnedPolicy.load(d)
    theirs = PPO.load(d / "model.zip", device="cpu")  # the shipped files are trusted
    dim = theirs.observation_space.shape[0]
    obs = torch.as_tensor(np.random.default_rng(3).normal(size=(8, dim)), dtype=torch.float32)
    with torch.no_grad():
        a = mine.model.policy._predict(obs, deterministic=True).numpy()
        b = theirs.policy._predict(obs, deterministic=True).numpy()
    assert a.tobytes() == b.tobytes()


def test_a_sac_policy_loads_without_pickle_bit_for_bit(tmp_path: Path) -> None:
    from quadsmc import QuadSMCEnv

    model = SAC("MlpPolicy", QuadSMCEnv(episode_seconds=0.05), buffer_size=10, seed=0,
                device="cpu", policy_kwargs={"net_arch": [8]})
    model.save(tmp_path / "model.zip")
    obs = torch.as_tensor(np.random.default_rng(1).normal(size=(5, 24)), dtype=torch.float32)
    with torch.no_grad():
        a = load_model(tmp_path / "model.zip", "sac").policy._predict(obs, True).numpy()
        b = model.policy._predict(obs, deterministic=True).numpy()
    assert a.tobytes() == b.tobytes()
    with pytest.raises(ValueError, match="not the weights of a ppo policy"):
        load_model(tmp_path / "model.zip", "ppo")


def test_pickled_payloads_in_model_zip_never_run(policy_dir: Path, tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    payload = {":type:": "x", ":serialized:": base64.b64encode(
        pickle.dumps(_Touch(marker))).decode()}
    zp = policy_dir / "model.zip"
    data = json.loads(zipfile.ZipFile(zp).read("data"))
    # In an entry the policy does not need (SB3.load would unpickle it): ignored.
    data["policy_class"] = payload
    _rewrite(zp, data=json.dumps(data).encode())
    LearnedPolicy.load(policy_dir)
    # In one it needs: refused.
    data["policy_kwargs"] = payload
    _rewrite(zp, data=json.dumps(data).encode())
    with pytest.raises(ValueError, match=r"policy_kwargs.*pickled"):
        LearnedPolicy.load(policy_dir)
    # As the weights: torch's weights_only unpickler refuses it.
    data["policy_kwargs"] = {"net_arch": {"pi": [64, 64], "vf": [64, 64]},
                             "log_std_init": -0.5}
    _rewrite(zp, data=json.dumps(data).encode(), **{"policy.pth": pickle.dumps(_Touch(marker))})
    with pytest.raises(ValueError, match=r"policy\.pth"):
        load_model(zp, "ppo")
    assert not marker.exists()


@pytest.mark.parametrize("entry", [
    "callback:\n    - subprocess.run: {args: [touch, MARKER]}",
    "callback:\n    - builtins.eval: {}",
    "vec_env_wrapper:\n    - subprocess.Popen: {args: [touch, MARKER]}",
    "callback:\n    - quadsmc.rl.policy.LearnedPolicy: {}",
])
def test_hyperparameter_entries_name_only_callbacks_and_wrappers(entry: str, tmp_path: Path,
                                                                 capsys: Any) -> None:
    marker = tmp_path / "ran"
    hp = tmp_path / "hp.yml"
    hp.write_text("QuadSMC-v0:\n  n_envs: 2\n  n_timesteps: 64\n  n_steps: 32\n  "
                  + entry.replace("MARKER", str(marker)) + "\n")
    code = main(["train", "--hyperparams", str(hp), "--out", str(tmp_path / "o"), "--quiet"])
    one_line(capsys, code, str(hp), "refused")
    assert not marker.exists() and not (tmp_path / "o").exists()


def test_the_benchmark_help_says_how_policies_are_read(capsys: Any) -> None:
    with pytest.raises(SystemExit):
        main(["benchmark", "--help"])
    assert "nothing unpickled" in " ".join(capsys.readouterr().out.split())


# One clear line: a damaged or mismatched policy directory -------------------------------
def _break_zip(d: Path) -> None:
    b = (d / "model.zip").read_bytes()
    (d / "model.zip").write_bytes(b[: len(b) // 2])


def _edit_json(name: str, change: Any) -> Any:
    def edit(d: Path) -> None:
        p = d / name
        doc = json.loads(p.read_text())
        change(doc)
        p.write_text(json.dumps(doc))
    return edit


def _set(key: str, value: Any) -> Any:
    return lambda doc: doc.__setitem__(key, value)


@pytest.mark.parametrize("damage, file, field", [
    (_break_zip, "model.zip", "truncated"),
    (lambda d: (d / "model.zip").unlink(), "model.zip", "no such model file"),
    (_edit_json("normalize.json", lambda doc: doc.pop("clip_obs")), "normalize.json",
     "clip_obs"),
    (lambda d: (d / "normalize.json").write_text('{"mean": [0.0,'), "normalize.json",
     "not valid JSON"),
    (_edit_json("normalize.json", lambda doc: doc["var"].__setitem__(3, float("nan"))),
     "normalize.json", "var[3]"),
    (_edit_json("normalize.json", lambda doc: doc["var"].__setitem__(5, -1.0)),
     "normalize.json", "var[5]"),
    (_edit_json("normalize.json", lambda doc: doc["mean"].pop()), "normalize.json", "mean"),
    (_edit_json("training.json", _set("algo", "dqn")), "training.json", "algo"),
    (_edit_json("training.json", _set("algo", "sac")), "model.zip", "sac"),
    (_edit_json("training.json", _set("control_hz", -100)), "training.json", "control_hz"),
    (_edit_json("training.json", _set("error_integral", {"dt": 0.01})), "training.json",
     "error_integral"),
])
def test_a_bad_policy_directory_is_one_line(policy_dir: Path, tmp_path: Path, capsys: Any,
                                            damage: Any, file: str, field: str) -> None:
    damage(policy_dir)
    code = main(["benchmark", "--policy", str(policy_dir), "--out", str(tmp_path / "b"),
                 "--quick", "--quiet"])
    err = one_line(capsys, code, file, field)
    assert "model.zip.zip" not in err


# One clear line: a bad hyperparameter file or task ---------------------------------------
@pytest.mark.parametrize("body, field", [
    ("QuadSMC-v0: [n_steps: 3", "not valid plain YAML"),
    ("QuadSMC-v0: !!python/object/apply:os.system ['touch MARKER']", "python/object"),
    ("QuadSMC-v0:\n  n_steps: -5", "`n_steps`"),
    ("QuadSMC-v0:\n  gamma: '0.99'", "`gamma`"),
    ("QuadSMC-v0:\n  batch_size: 1.5", "`batch_size`"),
    ("QuadSMC-v0:\n  learning_rate: lin_x", "learning_rate"),
    ("QuadSMC-v0:\n  policy_kwargs: \"dict(a=__import__('os').system('touch MARKER'))\"",
     "__import__('os')"),
    ("QuadSMC-v0:\n  normalize: \"{'norm_obs': open('MARKER', 'w')}\"", "`normalize`"),
    ("QuadSMC-v0: 3", "QuadSMC-v0"),
    ("QuadSMC-v0:\n  policy_kwargs: \"dict(net_arch=[-4, 64])\"", "`net_arch`"),
    ("QuadSMC-v0:\n  policy_kwargs: \"dict(net_arch=[1000000000])\"", "`net_arch`"),
    ("QuadSMC-v0:\n  policy_kwargs: \"dict(net_arch=dict(pi=[8], q=[8]))\"", "`net_arch`"),
    ("QuadSMC-v0:\n  policy_kwargs: \"dict(log_std_init=1e999)\"", "`log_std_init`"),
    ("QuadSMC-v0:\n  policy_kwargs: \"dict(ortho_init=1)\"", "`ortho_init`"),
    ("QuadSMC-v0:\n  policy_kwargs: \"dict(features_dim=3)\"", "PPO refuses"),
    ("QuadSMC-v0:\n  tensorboard_log: /tmp/elsewhere", "`tensorboard_log`"),
])
def test_a_bad_hyperparameter_file_is_one_line(body: str, field: str, tmp_path: Path,
                                               capsys: Any) -> None:
    marker = tmp_path / "ran"
    hp = tmp_path / "hp.yml"
    hp.write_text(body.replace("MARKER", str(marker)) + "\n")
    code = main(["train", "--hyperparams", str(hp), "--timesteps", "64", "--out",
                 str(tmp_path / "o"), "--quiet"])
    err = one_line(capsys, code, str(hp), field)
    assert "<ast." not in err and not marker.exists()


@pytest.mark.parametrize("task", ["{'start': 1e300}", "{'setpoint_yaw': 1e300}"])
def test_a_task_too_wide_for_the_observation_is_named(task: str, tmp_path: Path,
                                                      capsys: Any) -> None:
    code = main(["train", "--env-kwargs", f"task:{task}", "--out", str(tmp_path / "o"),
                 "--quiet"])
    one_line(capsys, code, "task.", "1e+300")


# Sweeps and resume ------------------------------------------------------------------------
class _Ref:
    """A finished task's object ref (hashable by identity, as Ray's)."""

    def __init__(self, value: Any) -> None:
        self.value = value


class _FakeRay:
    """Just enough of Ray for :func:`quadsmc.distributed.sweep.sweep`: tasks run at once,
    here, on a cluster of ``cpus`` CPUs."""

    def __init__(self, cpus: float = 2.0) -> None:
        self.cpus = cpus
        self.calls: list[str] = []

    def cluster_resources(self) -> dict[str, float]:
        return {"CPU": self.cpus}

    def remote(self, **_options: Any) -> Any:
        ray = self

        class Task:
            def __init__(self, fn: Any) -> None:
                self.fn = fn

            def remote(self, job: Any, threads: int) -> Any:
                ray.calls.append(job.id)
                return _Ref(self.fn(job, threads))

        return Task

    def wait(self, refs: list[Any], **_kw: Any) -> tuple[list[Any], list[Any]]:
        return refs[:1], refs[1:]

    def cancel(self, ref: Any, force: bool = False) -> None:
        pass

    def get(self, ref: Any) -> Any:
        return ref.value


@pytest.fixture
def fake_ray(monkeypatch: pytest.MonkeyPatch) -> _FakeRay:
    import quadsmc.distributed.executor as executor

    ray = _FakeRay()
    monkeypatch.setattr(executor, "connect", lambda address=None: ray)
    return ray


EVALUATE = {"kind": "evaluate", "controllers": ["msmc", "pid"], "scenarios": ["hover"]}


def test_spec_errors_surface_before_any_work(tmp_path: Path, fake_ray: _FakeRay,
                                             capsys: Any) -> None:
    from quadsmc.distributed.sweep import sweep

    scenario = tmp_path / "mine.json"
    scenario.write_text(_core.scenario_json("hover").replace('"duration":', '"duration": -'))
    for bad, field in [({"scenarios": [str(scenario)]}, "scenarios"),
                       ({"tune": {"particles": -1}}, "particles"),
                       ({"tune": {"method": "nope"}}, "method"),
                       ({"tune": [1]}, "tune")]:
        spec = tmp_path / "spec.json"
        spec.write_text(json.dumps({"kind": "tune", "controllers": ["smc"], **bad}))
        with pytest.raises(ValueError, match=field):
            sweep(spec, tmp_path / "out", progress=False)
        code = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"])
        one_line(capsys, code, str(spec), field)
    assert fake_ray.calls == [] and not (tmp_path / "out").exists()
    deep = tmp_path / "deep.json"
    deep.write_text('{"tune": ' + "[" * 100_000 + "]" * 100_000 + "}")
    one_line(capsys, main(["sweep", str(deep), "--dry-run"]), str(deep), "nested")


def test_a_damaged_job_file_is_named_set_aside_and_run_again(tmp_path: Path,
                                                             fake_ray: _FakeRay,
                                                             capsys: Any) -> None:
    from quadsmc.distributed.sweep import Spec, sweep

    out = tmp_path / "out"
    jobs = Spec.from_dict(EVALUATE).jobs()
    assert len(sweep(EVALUATE, out, progress=False).done) == 2
    job_file = out / "jobs" / f"{jobs[0].id}.json"
    text = job_file.read_text()
    job_file.write_text(text[: len(text) // 2])  # a crash mid-write of an older version
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(EVALUATE))
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(out), "--dry-run"]) == 0
    listing = capsys.readouterr().out
    assert f"{jobs[0].id}  damaged" in listing and f"{jobs[1].id}  done" in listing
    fake_ray.calls.clear()
    r = sweep(EVALUATE, out, progress=False)
    assert r.done == [jobs[0].id] and r.skipped == [jobs[1].id] and fake_ray.calls == r.done
    assert str(job_file) in capsys.readouterr().err
    assert (out / "jobs" / f"{jobs[0].id}.json.damaged").read_text() == text[: len(text) // 2]
    assert json.loads(job_file.read_text())["id"] == jobs[0].id


@pytest.mark.parametrize("edit", [
    lambda r: r["results"].clear(),  # the right id, nothing in it
    lambda r: r["results"].pop("scenarios"),
    lambda r: r["job"].update(seed=r["job"]["seed"] + 1),  # another job's settings
    lambda r: r.pop("wall_time_s"),
])
def test_a_record_with_the_right_id_but_wrong_content_is_not_done(
        edit: Any, tmp_path: Path, fake_ray: _FakeRay) -> None:
    from quadsmc.distributed.sweep import Spec, job_status, sweep

    out = tmp_path / "out"
    jobs = Spec.from_dict(EVALUATE).jobs()
    sweep(EVALUATE, out, progress=False)
    job_file = out / "jobs" / f"{jobs[0].id}.json"
    record = json.loads(job_file.read_text())
    edit(record)
    job_file.write_text(json.dumps(record))
    assert job_status(out, jobs[0]) == "damaged" and job_status(out, jobs[1]) == "done"
    fake_ray.calls.clear()
    assert sweep(EVALUATE, out, progress=False).done == [jobs[0].id]


def test_two_sweeps_do_not_share_a_directory(tmp_path: Path, fake_ray: _FakeRay,
                                             capsys: Any) -> None:
    from quadsmc.distributed.sweep import sweep, sweep_lock

    out = tmp_path / "out"
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(EVALUATE))
    with sweep_lock(out):
        with pytest.raises(OSError, match="busy"):
            sweep(EVALUATE, out, progress=False)
        one_line(capsys, main(["sweep", str(spec), "--out", str(out), "--quiet"]), str(out),
                 "busy", expected=1)
    assert fake_ray.calls == []
    assert len(sweep(EVALUATE, out, progress=False).done) == 2  # released


def test_a_job_larger_than_the_cluster_ends_at_once(tmp_path: Path, fake_ray: _FakeRay,
                                                    capsys: Any) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**EVALUATE, "cpus_per_job": 64}))
    code = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"])
    one_line(capsys, code, "cpus_per_job", "64", "2 CPUs")
    assert fake_ray.calls == []


def test_a_dry_run_into_a_closed_pipe_ends_quietly(tmp_path: Path) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**EVALUATE, "seeds": list(range(3000))}))
    p = subprocess.run(f"'{sys.executable}' -m quadsmc sweep '{spec}' --dry-run | head -1",
                       shell=True, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and len(p.stdout.splitlines()) == 1
    assert p.stderr == "", p.stderr
