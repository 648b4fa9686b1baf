"""Training, the shipped policies and the benchmark (docs/BENCHMARK.md)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from quadsmc import _core
from quadsmc.control import controllers
from quadsmc.gym.env import make_config
from quadsmc.rl import benchmark

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")


def _numbers(x, path=""):
    """Every number in a JSON document, with its path."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _numbers(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _numbers(v, f"{path}[{i}]")
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield path, x


@pytest.mark.parametrize("task_id", ["hover", "random_0"])
def test_both_paths_measure_the_same_flight_the_same_way(task_id):
    # PID on the rotors at 100 Hz: the Rust runner and the env's recording + metrics_of, on a
    # paper scenario and on a random set-point (the runner flies the env's draw).
    task = next(t for t in benchmark.tasks(1, 0) if t["id"] == task_id)
    config = make_config(action_mode="rotor_speeds", control_hz=100.0, **task["env"])
    env_row = benchmark.rollout(controllers.make("pid", config), task["env"], seed=task["seed"],
                                action_mode="rotor_speeds", control_hz=100.0)
    pid = benchmark.Contender("pid", "controller", "runner", "rotor_speeds", 100.0,
                              gains="default", controller="pid")
    run_row = benchmark.fly_runner_batch(benchmark._runner_jobs(pid, [task], True))[0]
    assert not env_row["crashed"] and not run_row["crashed"]
    assert env_row["time_flown"] == pytest.approx(run_row["time_flown"])
    assert env_row["final_position_error"] == pytest.approx(
        run_row["final_position_error"], abs=1e-4)
    for a, b in zip(env_row["metrics"]["channels"], run_row["metrics"]["channels"]):
        assert a["ise"] == pytest.approx(b["ise"], rel=0.01, abs=1e-5)
    assert env_row["metrics"]["cf1"] == pytest.approx(run_row["metrics"]["cf1"], rel=0.01)


def test_metrics_of_refuses_bad_signals():
    e, w = np.zeros((10, 6)), np.zeros((10, 4))
    with pytest.raises(ValueError, match="errors"):
        _core.metrics_of(np.zeros((10, 5)), w, w, 0.001)
    with pytest.raises(ValueError, match="same number of rows"):
        _core.metrics_of(e, w[:9], w, 0.001)
    with pytest.raises(ValueError, match="dt"):
        _core.metrics_of(e, w, w, 0.0)


def test_smoke_training_flies_through_the_benchmark_path(tmp_path):
    from quadsmc.rl.train import train

    r = train("ppo", "all", str(tmp_path / "ppo"), timesteps=8192, n_envs=4, seed=3,
              eval_every=2048, max_minutes=None, verbose=False)
    rec = json.loads((tmp_path / "ppo" / "training.json").read_text())
    assert rec["timesteps"] >= 8192 and rec["seed"] == 3 and rec["wall_seconds"] > 0
    assert rec["hyperparams"]["policy"] == "MlpPolicy"
    for name in ("model.zip", "normalize.json", "learning_curve.csv"):
        assert (tmp_path / "ppo" / name).is_file(), name
    assert len(r.curve) >= 2
    policy = benchmark.LearnedPolicy.load(tmp_path / "ppo")
    row = benchmark.rollout(policy, {"scenario": "hover", "episode_seconds": 1.0}, seed=0)
    assert row["time_flown"] > 0
    assert row["metrics"] is None or math.isfinite(row["metrics"]["cf1"])


def test_benchmark_train_retrains_the_shipped_policies_and_flies_them(tmp_path):
    from quadsmc.cli import main

    out = tmp_path / "bm"
    assert main(["benchmark", "--train", "--train-timesteps", "2048", "--quick", "--quiet",
                 "--out", str(out)]) == 0
    doc = json.loads((out / "benchmark.json").read_text())
    from quadsmc.rl.seeds import seed_runs

    flown = {c["name"]: c for c in doc["contenders"]}
    for name in benchmark.BENCHMARKED:
        d = out / "policies" / name
        sets = benchmark.SHIPPED_TRAINING[name].get("seeds")
        runs = seed_runs(d) if sets else [(None, d)]
        assert [s for s, _ in runs] == (sets or [None])  # every seed of a set retrained
        for seed, run in runs:
            rec = json.loads((run / "training.json").read_text())
            assert rec["timesteps"] >= 2048 and "--timesteps=2048" in rec["command"]
            row = flown[name if seed is None else f"{name} seed {seed}"]
            assert row["policy_dir"] == str(run)
            assert row["summary"]["paper"]["tasks"] > 0


def test_train_timesteps_without_train_is_refused(tmp_path):
    from quadsmc.cli import main

    with pytest.raises(SystemExit, match="--train"):
        main(["benchmark", "--train-timesteps", "10", "--quick", "--out", str(tmp_path)])


def test_hyperparameter_files_take_rl_zoo_schedules_and_refuse_other_strings():
    from quadsmc.rl.zoo import schedule as _schedule

    lr = _schedule("learning_rate", "lin_3e-4")
    assert lr(1.0) == pytest.approx(3e-4) and lr(0.5) == pytest.approx(1.5e-4) and lr(0.0) == 0
    assert _schedule("clip_range", 0.2) == 0.2
    with pytest.raises(ValueError, match="learning_rate"):
        _schedule("learning_rate", "cosine_3e-4")
    with pytest.raises(ValueError, match="lin_x"):
        _schedule("learning_rate", "lin_x")


def test_a_reward_only_normaliser_leaves_the_observation_alone(tmp_path, hyperparams):
    from quadsmc.rl.train import train

    hp = hyperparams("n_envs: 4", "policy: 'MlpPolicy'", "n_steps: 256", "batch_size: 256",
                     "learning_rate: lin_3e-4",
                     "normalize: \"{'norm_obs': False, 'norm_reward': True}\"")
    train("ppo", "hover", str(tmp_path / "p"), timesteps=1024, seed=0, hyperparams=hp,
          eval_every=10**9, max_minutes=None, verbose=False)
    assert not (tmp_path / "p" / "normalize.json").exists()
    policy = benchmark.LearnedPolicy.load(tmp_path / "p")
    assert policy.mean is None and policy.std is None


def test_sac_trains_too(tmp_path):
    from quadsmc.rl.train import train

    train("sac", "hover", str(tmp_path / "sac"), timesteps=600, n_envs=4, seed=0,
          eval_every=10**9, max_minutes=None, verbose=False,
          hyperparams=None)
    policy = benchmark.LearnedPolicy.load(tmp_path / "sac")
    assert policy(np.zeros(24, dtype=np.float32)).shape == (4,)


def _shipped(name):
    if not benchmark.shipped_present(name):
        pytest.fail(f"the shipped policy {name} is missing from "
                    f"{benchmark.shipped_policy_dir(name)}")
    return benchmark.LearnedPolicy.load(benchmark.shipped_run(name))


@pytest.mark.parametrize("name", benchmark.SHIPPED)
def test_shipped_policies_load_and_fly_the_paper_hover(name):
    policy = _shipped(name)
    hover = benchmark.rollout(policy, {"scenario": "hover"}, seed=0)
    assert hover["time_flown"] == pytest.approx(20.0)
    assert not hover["crashed"]
    assert math.isfinite(hover["final_position_error"])
    assert math.isfinite(hover["metrics"]["cf1"])


@pytest.mark.parametrize("name", benchmark.BENCHMARKED)
def test_each_shipped_run_flies_the_paper_hover_as_its_record_says(name):
    # The learning curve's hover evaluation is the benchmark's own rollout of the paper hover
    # (no noise: the seed does not matter), so every shipped run, each seed of a set, ends it
    # exactly where its training record says the kept model did.
    from quadsmc.rl.seeds import seed_runs

    d = benchmark.shipped_policy_dir(name)
    runs = [p for _, p in seed_runs(d)] or [d]
    for run in runs:
        rec = json.loads((run / "training.json").read_text())
        kept = rec.get("kept") or rec["final_eval"]  # records before `keep`: the last model
        hover = benchmark.rollout(benchmark.LearnedPolicy.load(run), {"scenario": "hover"},
                                  seed=0, metrics="cheap")
        assert hover["crashed"] == kept["hover_crashed"], run
        # The live model against the one loaded from its files: float32 rounding apart.
        assert hover["final_position_error"] == pytest.approx(
            kept["hover_final_error"], rel=1e-5, abs=1e-7), run


def test_quick_benchmark_has_every_row_and_finite_numbers(tmp_path):
    from quadsmc.paper.report import _benchmark_link

    assert _benchmark_link(tmp_path) == ""
    doc = benchmark.run(tmp_path / "benchmark", n_random=1, rates=(100.0,),
                        scenarios=["hover", "circle_disturbed"], verbose=False)
    link = _benchmark_link(tmp_path)  # what the reproduction report appends
    assert all(c["name"] in link for c in doc["contenders"])
    tmp_path = tmp_path / "benchmark"
    names = {c["name"] for c in doc["contenders"]}
    for p in benchmark.BENCHMARKED:
        if benchmark.shipped_present(p):  # one run's row, or a seed set's rows
            assert p in names or any(n.startswith(f"{p} seed ") for n in names)
    assert "ppo_attitude" not in names  # shipped, but out of the table (docs/BENCHMARK.md)
    for c in benchmark.SMCS:
        assert f"{c} paper ideal" in names
        assert any(n.startswith(f"{c} ") and n.endswith("100Hz") for n in names)
    assert {"pid rotors 100Hz", "se3 rotors 100Hz"} <= names
    text = (tmp_path / "benchmark.json").read_text()
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-finite {c} in the JSON"))
    for path, v in _numbers(data):
        assert math.isfinite(v), path
    for c in data["contenders"]:
        assert len(c["flights"]) == 3
        assert c["action_mode"] and c["control_hz"] > 0
    assert (tmp_path / "benchmark.md").read_text().count("|") > 50


def test_a_missing_rl_stack_names_the_extra(monkeypatch):
    import sys

    from quadsmc.rl.train import require_rl

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import raises ImportError
    with pytest.raises(ImportError, match=r'pip install "quadsmc\[rl\]"'):
        require_rl()


def test_the_core_package_does_not_import_the_rl_stack():
    import subprocess
    import sys

    code = ("import sys, quadsmc, quadsmc.rl.benchmark, quadsmc.rl.train, quadsmc.cli; "
            "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    assert out.strip() == "[]"


def test_keep_best_ships_the_validation_minimum_and_it_flies_as_recorded(tmp_path, hyperparams):
    from quadsmc.rl.train import _HOVER, VALIDATION_SEEDS, train

    hp = hyperparams("n_envs: 4", "policy: 'MlpPolicy'", "n_steps: 128", "batch_size: 128",
                     "normalize: \"{'norm_obs': True, 'norm_reward': True}\"")
    r = train("ppo", "hover", str(tmp_path / "p"), timesteps=4096, seed=1, hyperparams=hp,
              eval_every=1024, max_minutes=None, verbose=False)
    rec = r.record
    vals = [p["validation_error"] for p in r.curve]
    assert len(vals) >= 4 and all(math.isfinite(v) for v in vals)
    best = int(np.argmin(vals))
    assert rec["keep"] == "best"
    assert rec["kept"]["steps"] == r.curve[best]["steps"]
    assert rec["kept"]["which"] == ("last" if best == len(vals) - 1 else "best")
    if rec["kept"]["which"] == "best":
        assert (tmp_path / "p" / "last_model.zip").is_file()
    # model.zip + normalize.json are the snapshot: flown again, the recorded validation error
    policy = benchmark.LearnedPolicy.load(tmp_path / "p")
    task = {k: v for k, v in _HOVER.items() if k != "randomize"}
    errors = []
    for s in VALIDATION_SEEDS:
        row = benchmark.rollout(policy, task, seed=s, metrics="cheap")
        errors.append(10.0 if row["crashed"] else row["final_position_error"])
    assert float(np.mean(errors)) == pytest.approx(rec["kept"]["validation_error"], rel=1e-6)


def test_an_unknown_keep_is_refused():
    from quadsmc.rl.train import train

    with pytest.raises(ValueError, match="keep"):
        train("ppo", "hover", "unused", keep="first", verbose=False)


def test_hyperparameter_files_are_found_by_package_name_and_missing_ones_are_named():
    from quadsmc.rl.train import load_hyperparams

    static = load_hyperparams("ppo", "ppo_static")
    assert "vec_env_wrapper" not in static
    assert load_hyperparams("ppo", "ppo_static.yml") == static
    assert "vec_env_wrapper" in load_hyperparams("ppo")
    with pytest.raises(ValueError, match=r"'nope'.*ppo_static\.yml"):
        load_hyperparams("ppo", "nope")


def test_env_kwargs_lay_over_every_task_part_and_reach_the_env_and_the_record(tmp_path):
    import copy

    from quadsmc.cli import main
    from quadsmc.rl import train as T

    before = copy.deepcopy(T.TASKS)
    parts = T.task_parts("all", {"reward": {"yaw": 0.5}, "episode_seconds": 0.05})
    assert T.TASKS == before  # the module's tasks are not touched
    for (share, kw), (share0, kw0) in zip(parts, before["all"]):
        assert share == share0 and kw["episode_seconds"] == 0.05
        assert kw["reward"] == {**kw0["reward"], "yaw": 0.5}  # the other reward terms stay
        assert kw["task"] == kw0["task"]
    # the built env flies them: 0.05 s episodes end at the 5th step in every part
    venv = T.make_task_env("all", 8, env_kwargs={"episode_seconds": 0.05})
    venv.seed(0)
    venv.reset()
    dones = [venv.step(np.zeros((8, 4), np.float32))[2] for _ in range(5)]
    assert not np.any(dones[:4]) and np.all(dones[4])

    out = tmp_path / "p"
    assert main(["train", "--task", "hover", "--timesteps", "512", "--n-envs", "4",
                 "--eval-every", "100000", "--max-minutes", "0", "--quiet", "--out", str(out),
                 "--env-kwargs", "reward:{'yaw': 0.5}", "episode_seconds:2.0"]) == 0
    rec = json.loads((out / "training.json").read_text())
    assert rec["env_kwargs"] == {"reward": {"yaw": 0.5}, "episode_seconds": 2.0}
    kw = rec["env_parts"][0]["env_kwargs"]
    assert kw["reward"]["yaw"] == 0.5 and kw["reward"]["crash"] == 200.0
    assert kw["episode_seconds"] == 2.0 and "--env-kwargs" in rec["command"]


@pytest.mark.parametrize(
    "items, match",
    [(["reward"], "KEY:VALUE"), (["reward:{'yaw': 0.5"], "not a Python literal"),
     (["a:1", "a:2"], "a given twice"), (["9x:1"], "KEY a name")],
)
def test_bad_env_kwargs_are_usage_errors_that_name_the_item(items, match, capsys):
    from quadsmc.cli import main

    with pytest.raises(SystemExit) as e:
        main(["train", "--out", "unused", "--env-kwargs", *items])
    assert e.value.code == 2 and match in capsys.readouterr().err


def test_an_unknown_env_kwarg_is_named_before_training(tmp_path, capsys):
    from quadsmc.cli import main

    assert main(["train", "--task", "hover", "--timesteps", "512", "--quiet",
                 "--out", str(tmp_path / "p"), "--env-kwargs", "nope:1"]) == 2
    assert "['nope']" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()  # nothing written
