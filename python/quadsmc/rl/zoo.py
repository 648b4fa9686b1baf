"""rl-zoo3's hyperparameter files as ``quadsmc train`` reads them: the file (the package's
``hyperparams/<name>.yml`` or a path), ``lin_<x>`` schedules, Python-literal dicts, and the
``vec_env_wrapper``/``callback`` class entries (imported by their dotted paths).

A hyperparameter file is input from anywhere: it is read with ``yaml.safe_load`` (no
``!!python`` tags), its numbers are checked (:func:`check_hyperparams`) and its class entries
resolved to SB3 callback or vec-env-wrapper classes or quadsmc's named factories only
(:func:`resolve_class`) before any of them is called, every error one line naming the file and
the key."""

from __future__ import annotations

import ast
import importlib
import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Optional

from quadsmc._optional import require, require_rl

__all__ = ["ENV_ID", "check_hyperparams", "check_policy_kwargs", "check_task", "class_specs",
           "hyperparams_file",
           "import_object", "literal", "load_hyperparams", "resolve_class", "schedule"]

ENV_ID = "QuadSMC-v0"
"""The env id the files key their hyperparameters by."""


def hyperparams_file(name: str) -> Path:
    """The path of the packaged hyperparameter file ``name`` (``"ppo"``, ``"ppo_static"``,
    ``"sac"``), for rl-zoo3's ``--conf-file``:

    ``python -m rl_zoo3.train --algo ppo --env QuadSMC-v0 --gym-packages quadsmc --conf-file
    "$(python -m quadsmc.rl.zoo ppo)"``"""
    package = resources.files("quadsmc.rl").joinpath("hyperparams")
    p = Path(str(package.joinpath(f"{name}.yml")))
    if not p.is_file():
        shipped = sorted(q.name[:-4] for q in package.iterdir() if q.name.endswith(".yml"))
        raise ValueError(f"no packaged hyperparameter file {name!r} (the package ships: "
                         f"{', '.join(shipped)})")
    return p


def load_hyperparams(algo: str, path: Optional[str] = None) -> dict[str, Any]:
    """The hyperparameters of ``algo`` for ``QuadSMC-v0`` from an rl-zoo3 YAML file: ``path``,
    or the package's ``hyperparams/<path>.yml`` when ``path`` is a bare name that is not a
    file here (``"ppo_static"``), or the package's ``hyperparams/<algo>.yml`` by default."""
    require_rl()
    yaml = require("yaml", "rl")

    package = resources.files("quadsmc.rl").joinpath("hyperparams")
    name = f"{algo}.yml" if path is None else path
    packaged = package.joinpath(name if name.endswith(".yml") else f"{name}.yml")
    source = path or name
    try:
        if path is not None and Path(path).is_file():
            text = Path(path).read_text()
        elif "/" not in name and packaged.is_file():
            text = packaged.read_text()
        else:
            shipped = sorted(p.name for p in package.iterdir() if p.name.endswith(".yml"))
            raise ValueError(
                f"hyperparameter file {path!r} not found (the package ships: "
                f"{', '.join(shipped)})"
            )
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"hyperparameter file {source}: cannot be read: {e}") from None
    try:
        # safe_load: plain YAML only; a !!python/... tag is a ConstructorError, not a call
        data = yaml.safe_load(text)
    except (yaml.YAMLError, RecursionError) as e:
        first = next((x.strip() for x in str(e).splitlines() if x.strip()), type(e).__name__)
        mark = getattr(e, "problem_mark", None)
        at = f" (line {mark.line + 1})" if mark is not None else ""
        raise ValueError(f"hyperparameter file {source}: not valid plain YAML{at}: {first}"
                         ) from None
    if not isinstance(data, dict) or ENV_ID not in data:
        raise ValueError(f"hyperparameter file {source} has no {ENV_ID} entry")
    entry = data[ENV_ID]
    if not isinstance(entry, dict) or not all(isinstance(k, str) for k in entry):
        raise ValueError(f"hyperparameter file {source}: its {ENV_ID} entry must be a mapping "
                         "of names to values")
    return dict(entry)


# The numbers SB3's PPO and SAC take, and what each must be: SB3 checks few of them, some
# only deep into training (n_steps: -5 fails as a numpy error) and some never (gamma: '0.99'
# is compared with a float mid-update). (kind, low, low included, high, high included).
_INT, _FLOAT = "integer", "number"
_NUMBERS: dict[str, tuple[str, float, bool, float, bool]] = {
    "n_envs": (_INT, 1, True, 1 << 16, True),
    "n_timesteps": (_INT, 1, True, 1e12, True),
    "n_steps": (_INT, 1, True, 1 << 24, True),
    "batch_size": (_INT, 1, True, 1 << 24, True),
    "n_epochs": (_INT, 1, True, 1 << 16, True),
    "buffer_size": (_INT, 1, True, 1 << 31, True),
    "learning_starts": (_INT, 0, True, 1e12, True),
    "gradient_steps": (_INT, -1, True, 1 << 16, True),
    "target_update_interval": (_INT, 1, True, 1 << 31, True),
    "sde_sample_freq": (_INT, -1, True, 1 << 31, True),
    "gamma": (_FLOAT, 0.0, True, 1.0, True),
    "gae_lambda": (_FLOAT, 0.0, True, 1.0, True),
    "tau": (_FLOAT, 0.0, False, 1.0, True),
    "vf_coef": (_FLOAT, 0.0, True, math.inf, False),
    "max_grad_norm": (_FLOAT, 0.0, False, math.inf, False),
    "target_kl": (_FLOAT, 0.0, False, math.inf, False),
    "clip_range_vf": (_FLOAT, 0.0, False, math.inf, False),
}
_SCHEDULES = ("learning_rate", "clip_range")  # a positive number or lin_<positive number>
_BOOLS = ("use_sde", "normalize_advantage", "optimize_memory_usage")


# SB3 arguments that write files elsewhere than the run's directory.
_PATH_KEYS = ("tensorboard_log",)


def check_hyperparams(hp: dict[str, Any], source: str) -> None:
    """Checks the numbers of ``hp`` (rl-zoo3's keys and SB3's PPO/SAC arguments) before
    anything is built; the error names ``source`` (the file) and the key. Keys it does not
    know are left to SB3 (an unknown argument is its ``TypeError``)."""
    def bad(key: str, v: Any, what: str) -> ValueError:
        return ValueError(f"hyperparameter file {source}: `{key}` must be {what}, got {v!r}")

    for key, v in hp.items():
        if key in _PATH_KEYS:
            raise ValueError(f"hyperparameter file {source}: `{key}` names a place to write "
                             "outside the run's --out; quadsmc train writes only there (its "
                             "learning curve is learning_curve.csv)")
        if key in _NUMBERS:
            kind, lo, lo_in, hi, hi_in = _NUMBERS[key]
            if v is None and key in ("target_kl", "clip_range_vf"):
                continue
            top = f"{int(hi)}" if kind == _INT else f"{hi:g}"
            what = (f"{'an' if kind == _INT else 'a'} {kind} in {'[' if lo_in else '('}{lo:g}, "
                    f"{top}{']' if hi_in else ')'}")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise bad(key, v, what)
            if kind == _INT and v != int(v):
                raise bad(key, v, what)
            if not ((v >= lo if lo_in else v > lo) and (v <= hi if hi_in else v < hi)):
                raise bad(key, v, what)
        elif key in _SCHEDULES:
            if isinstance(v, str):
                try:
                    schedule(key, v)  # checks lin_<number>
                except ValueError as e:
                    raise ValueError(f"hyperparameter file {source}: {e}") from None
                v = float(v[len("lin_"):])
            if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                    or v <= 0):
                raise bad(key, v, "a positive number or lin_<positive number>")
        elif key in _BOOLS and not isinstance(v, bool):
            raise bad(key, v, "true or false")
        elif key == "ent_coef":
            ok_str = isinstance(v, str) and (v == "auto" or v.startswith("auto_"))
            if ok_str:
                try:
                    ok_str = v == "auto" or float(v[len("auto_"):]) > 0
                except ValueError:
                    ok_str = False
            ok_num = (not isinstance(v, (bool, str)) and isinstance(v, (int, float))
                      and math.isfinite(v) and v >= 0)
            if not (ok_str or ok_num):
                raise bad(key, v, "a number >= 0, 'auto' or 'auto_<positive number>'")
        elif key == "train_freq":
            ok = (isinstance(v, int) and not isinstance(v, bool) and v >= 1) or (
                isinstance(v, list) and len(v) == 2 and isinstance(v[0], int)
                and not isinstance(v[0], bool) and v[0] >= 1 and v[1] in ("step", "episode"))
            if not ok:
                raise bad(key, v, "a positive integer or [n, 'step' | 'episode']")
        elif key == "policy" and v != "MlpPolicy":
            raise bad(key, v, "'MlpPolicy' (the env's observation is a flat vector)")


MAX_LAYER = 4096
"""Widest hidden layer a ``net_arch`` may ask for (and at most 16 layers)."""

_POLICY_BOOLS = ("ortho_init", "squash_output", "use_expln", "full_std",
                 "share_features_extractor", "normalize_images", "use_sde")


def check_policy_kwargs(pk: Any, source: str) -> None:
    """Checks ``policy_kwargs`` (already read by :func:`literal`) before SB3 sees it:
    ``net_arch`` a list of layer widths in ``[1, MAX_LAYER]`` (at most 16) or a dict of such
    lists under ``pi``/``vf``/``qf``, ``log_std_init`` a finite number in ``[-20, 5]``,
    ``n_critics`` an integer in ``[1, 10]``, the flags booleans; the error names the file and
    the entry. Other keys are left to SB3 (its error is then named too)."""
    where = f"hyperparameter file {source}: `policy_kwargs`"
    if not isinstance(pk, dict):
        raise ValueError(f"{where} must be a dict, got {pk!r}")

    def layers(v: Any, name: str) -> None:
        ok = isinstance(v, list) and len(v) <= 16 and all(
            isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= MAX_LAYER for w in v)
        if not ok:
            raise ValueError(f"{where}: `{name}` must be a list of at most 16 layer widths in "
                             f"[1, {MAX_LAYER}], got {v!r}")

    for key, v in pk.items():
        if key == "net_arch":
            if isinstance(v, dict):
                for k, arch in v.items():
                    if k not in ("pi", "vf", "qf"):
                        raise ValueError(f"{where}: `net_arch` keys are pi, vf and qf, got {k!r}")
                    layers(arch, f"net_arch.{k}")
            else:
                layers(v, "net_arch")
        elif key == "log_std_init":
            if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                    or not -20.0 <= v <= 5.0):
                raise ValueError(f"{where}: `log_std_init` must be a number in [-20, 5], got "
                                 f"{v!r}")
        elif key == "n_critics":
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 10:
                raise ValueError(f"{where}: `n_critics` must be an integer in [1, 10], got {v!r}")
        elif key in _POLICY_BOOLS and not isinstance(v, bool):
            raise ValueError(f"{where}: `{key}` must be true or false, got {v!r}")


def literal(v: Any, key: str = "hyperparameter") -> Any:
    """rl-zoo3 writes dicts as Python expressions in strings (``"dict(net_arch=[64])"``):
    literals and ``dict(...)`` of them are read, any other code is refused (naming ``key``),
    never run."""
    if not isinstance(v, str):
        return v
    try:
        return eval_node(ast.parse(v, mode="eval").body)
    except SyntaxError as e:
        raise ValueError(f"{key}: {v!r} is not a Python literal: {e.msg}") from None
    except RecursionError:
        raise ValueError(f"{key}: nested too deeply") from None
    except _NotLiteral as e:
        raise ValueError(f"{key}: only literals and dict(...) of them are read, not "
                         f"{e.args[0]!r} in {v!r}") from None


def schedule(key: str, v: Any) -> Any:
    """rl-zoo3's ``lin_<x>``: a value falling linearly from ``x`` to 0 over the run (SB3 calls
    it with the remaining progress, 1 → 0); a number stays a number."""
    if isinstance(v, str):
        if not v.startswith("lin_"):
            raise ValueError(f"hyperparameter {key}: {v!r} is neither a number nor lin_<number>")
        try:
            x = float(v[len("lin_"):])
        except ValueError:
            raise ValueError(f"hyperparameter {key}: cannot read the number in {v!r}") from None

        def linear(progress_remaining: float) -> float:
            return progress_remaining * x

        return linear
    return v


def class_specs(key: str, spec: Any) -> list[tuple[str, dict[str, Any]]]:
    """rl-zoo3's ``vec_env_wrapper`` and ``callback`` entries: a class path, a
    ``{path: kwargs}`` dict, or a list of those (wrappers applied in order, below
    ``VecNormalize``)."""
    if spec is None:
        return []
    items = spec if isinstance(spec, list) else [spec]
    out: list[tuple[str, dict[str, Any]]] = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            ((path, kw),) = item.items()
            out.append((str(path), dict(kw or {})))
        else:
            raise ValueError(
                f"{key} entries are 'module.Class' or {{'module.Class': {{kwargs}}}}, "
                f"got {item!r}"
            )
    return out


#: The packages a ``callback`` or ``vec_env_wrapper`` entry may name a class of: importing a
#: module runs its code, so a module outside them (``./evil.py`` beside the file, ``this``) is
#: refused before it is imported, not after.
IMPORTABLE = ("stable_baselines3", "sb3_contrib", "quadsmc")


def import_object(key: str, path: str) -> Any:
    module, _, name = path.rpartition(".")
    if module.split(".")[0] not in IMPORTABLE:
        raise ValueError(f"{key} {path!r} refused: only classes of {', '.join(IMPORTABLE)} may be "
                         "named (importing another module would run its code)")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as e:
        raise ValueError(f"{key} {path!r} cannot be imported: {e}") from None


def _named(key: str) -> list[Any]:
    """quadsmc's own factories a ``key`` entry may name: functions (the SB3 classes they make
    are defined on the call, SB3 being optional), hence not recognisable by their base."""
    if key == "callback":
        from quadsmc.rl import callbacks

        return [callbacks.ExplorationDecay, callbacks.LearningRateDecay]
    from quadsmc.rl import memory

    return [memory.VecErrorIntegral]


def resolve_class(key: str, path: str, source: Optional[str] = None) -> Callable[..., Any]:
    """What a ``callback`` or ``vec_env_wrapper`` entry names, if it is one: a class deriving
    from SB3's ``BaseCallback`` (``VecEnvWrapper``), or one of quadsmc's named factories
    (:func:`quadsmc.rl.callbacks.ExplorationDecay`, ``LearningRateDecay``,
    :func:`quadsmc.rl.memory.VecErrorIntegral`). Anything else (``os.system``, ``eval``,
    ``subprocess.Popen``) is refused before it is called; the error names ``source`` (the
    file)."""
    if key == "callback":
        base = require("stable_baselines3.common.callbacks", "rl").BaseCallback
        kind = "a stable_baselines3 BaseCallback subclass"
    else:
        base = require("stable_baselines3.common.vec_env", "rl").VecEnvWrapper
        kind = "a stable_baselines3 VecEnvWrapper subclass"
    where = "" if source is None else f"hyperparameter file {source}: "
    try:
        obj = import_object(key, path)
    except ValueError as e:
        raise ValueError(f"{where}{e}") from None
    if any(obj is f for f in _named(key)):
        return obj  # type: ignore[no-any-return]
    if isinstance(obj, type) and issubclass(obj, base):
        return obj
    names = ", ".join(f"{f.__module__}.{f.__name__}" for f in _named(key))
    raise ValueError(f"{where}{key} {path!r} is not {kind} nor one of quadsmc's ({names}): refused")


class _NotLiteral(Exception):
    """A node :func:`eval_node` does not evaluate (its source in ``args[0]``)."""


def eval_node(node: ast.expr) -> Any:
    """A literal, or ``dict(key=literal, ...)`` nested: no other code is evaluated."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args or any(k.arg is None for k in node.keywords):
            raise _NotLiteral(ast.unparse(node))  # dict(...) takes keyword arguments only
        return {k.arg: eval_node(k.value) for k in node.keywords}
    if isinstance(node, ast.List):
        return [eval_node(e) for e in node.elts]
    try:
        return ast.literal_eval(node)
    except ValueError:
        # literal_eval's message shows the node's repr (<ast.Call object at 0x...>): say
        # the source instead
        raise _NotLiteral(ast.unparse(node)) from None


# Bounds of the task half-widths a policy is trained on, m and rad: the env takes any finite
# width, but a start 1e300 m away fills the float32 observation with ±3.4e38 and the
# normaliser and the net with NaN (an "invalid loss" deep in torch, naming nothing).
# The core's bound (MAX_TASK_WIDTH, `RandomTask::validate`), checked here too so that the
# message says why before any env is built.
_TASK_LIMITS = {"start": 1e3, "setpoint": 1e3, "start_yaw": 1e3, "setpoint_yaw": 1e3}


def check_task(task: Any) -> None:
    """Refuses a training task's half-width past :data:`_TASK_LIMITS` (naming it)."""
    if not isinstance(task, Mapping):
        return  # make_config names a task of the wrong type
    for key, v in task.items():
        limit = _TASK_LIMITS.get(str(key))
        if limit is None or isinstance(v, bool) or not isinstance(v, (int, float)):
            continue  # make_config names an unknown key or a non-number
        if not (math.isfinite(v) and 0 <= v <= limit):
            raise ValueError(f"env argument task.{key} = {v!r}: a training task's half-width "
                             f"must be in [0, {limit:g}] (a larger one overflows the "
                             "observation)")


if __name__ == "__main__":  # python -m quadsmc.rl.zoo NAME: the packaged file's path
    import sys

    try:
        print(hyperparams_file(sys.argv[1] if len(sys.argv) > 1 else "ppo"))
    except ValueError as e:
        sys.exit(f"python -m quadsmc.rl.zoo: {e}")
