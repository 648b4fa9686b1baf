"""rl-zoo3's hyperparameter files as ``quadsmc train`` reads them: the file (the package's
``hyperparams/<name>.yml`` or a path), ``lin_<x>`` schedules, Python-literal dicts, and the
``vec_env_wrapper``/``callback`` class entries (imported by their dotted paths)."""

from __future__ import annotations

import ast
import importlib
from importlib import resources
from pathlib import Path
from typing import Any, Optional

from quadsmc._optional import require, require_rl

__all__ = ["ENV_ID", "class_specs", "import_object", "literal", "load_hyperparams", "schedule"]

ENV_ID = "QuadSMC-v0"
"""The env id the files key their hyperparameters by."""


def load_hyperparams(algo: str, path: Optional[str] = None) -> dict[str, Any]:
    """The hyperparameters of ``algo`` for ``QuadSMC-v0`` from an rl-zoo3 YAML file: ``path``,
    or the package's ``hyperparams/<path>.yml`` when ``path`` is a bare name that is not a
    file here (``"ppo_static"``), or the package's ``hyperparams/<algo>.yml`` by default."""
    require_rl()
    yaml = require("yaml", "rl")

    package = resources.files("quadsmc.rl").joinpath("hyperparams")
    name = f"{algo}.yml" if path is None else path
    packaged = package.joinpath(name if name.endswith(".yml") else f"{name}.yml")
    if path is not None and Path(path).is_file():
        text = Path(path).read_text()
    elif "/" not in name and packaged.is_file():
        text = packaged.read_text()
    else:
        shipped = sorted(p.name for p in package.iterdir() if p.name.endswith(".yml"))
        raise ValueError(
            f"hyperparameter file {path!r} not found (the package ships: {', '.join(shipped)})"
        )
    data = yaml.safe_load(text)
    if not isinstance(data, dict) or ENV_ID not in data:
        raise ValueError(f"hyperparameter file {path or algo + '.yml'} has no {ENV_ID} entry")
    return dict(data[ENV_ID])


def literal(v: Any) -> Any:
    """rl-zoo3 writes dicts as Python expressions in strings (``"dict(net_arch=[64])"``)."""
    if not isinstance(v, str):
        return v
    return eval_node(ast.parse(v, mode="eval").body)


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


def import_object(key: str, path: str) -> Any:
    module, _, name = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as e:
        raise ValueError(f"{key} {path!r} cannot be imported: {e}") from None


def eval_node(node: ast.expr) -> Any:
    """A literal, or ``dict(key=literal, ...)`` nested: no other code is evaluated."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ValueError("dict(...) in a hyperparameter takes keyword arguments only")
        return {k.arg: eval_node(k.value) for k in node.keywords}
    if isinstance(node, ast.List):
        return [eval_node(e) for e in node.elts]
    return ast.literal_eval(node)
