"""The package's layout: its import graph has no cycles, no module imports another's private
names, no source file is over about 600 lines without saying why, and the module paths of the
flat layout still import (as the very modules they moved to)."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path
from typing import Iterator, Optional

import pytest

import quadsmc

PACKAGE = Path(quadsmc.__file__).resolve().parent

SHARED = {"quadsmc._core", "quadsmc._optional", "quadsmc.files", "quadsmc.tables"}
"""Modules whose names every module may use: the native module, the optional-import helper, the
argument checks of the wrappers, and the two shared modules (output files; tables and numbers)."""

MAX_LINES = 600
"""A source file longer than this says why in its first docstring (with the words "600 lines")."""

SEPARATE = ("peer_drivers",)
"""Folders of scripts that run in other interpreters (the peers' venvs), not package modules."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _sources() -> dict[str, Path]:
    """Every module of the package by dotted name (the scripts of :data:`SEPARATE` left out)."""
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))
            if not any(s in p.relative_to(PACKAGE).parts for s in SEPARATE)}


MODULES = _sources()
NATIVE = {"quadsmc._core"}
"""Modules that are not Python source (the native extension)."""


def _is_package(name: str) -> bool:
    return MODULES.get(name, Path()).name == "__init__.py"


def _resolve(module: str, level: int, importer: str) -> str:
    if level == 0:
        return module
    base = importer.split(".")
    if not _is_package(importer):
        base = base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join([*base, module] if module else base)


class Import:
    """One import in a module: the module it reaches, the name taken from it (if any), the line."""

    def __init__(self, target: str, name: Optional[str], line: int) -> None:
        self.target, self.name, self.line = target, name, line


def _imports(importer: str, tree: ast.AST) -> Iterator[Import]:
    """The package's modules ``importer`` imports, at module level or in a function, by
    statement, ``importlib.import_module("...")`` or ``require("...")`` (the optional import)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield Import(alias.name, None, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node.module or "", node.level, importer)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in MODULES or sub in NATIVE:
                    yield Import(sub, None, node.lineno)
                else:
                    yield Import(base, alias.name, node.lineno)
        elif (isinstance(node, ast.Call) and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and getattr(node.func, "attr", getattr(node.func, "id", None))
              in ("import_module", "require")):
            yield Import(node.args[0].value, None, node.lineno)


def _trees() -> dict[str, ast.AST]:
    return {name: ast.parse(path.read_text(), str(path)) for name, path in MODULES.items()}


TREES = _trees()


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {name: set() for name in MODULES}
    for name, tree in TREES.items():
        for imp in _imports(name, tree):
            if imp.target in MODULES and imp.target != name:
                graph[name].add(imp.target)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle through each strongly connected component of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return components


def test_the_import_graph_is_found():
    graph = _graph()
    # The graph sees module-level and function-level imports both.
    assert "quadsmc.gym.env" in graph["quadsmc.gym.vector"]
    assert "quadsmc.gym.render" in graph["quadsmc.gym.env"]  # imported in a method
    assert "quadsmc.rl.train" in graph["quadsmc.distributed.executor"]  # by require("...")
    assert "quadsmc.gym.env" in graph["quadsmc"]


def test_no_import_cycles():
    cycles = _cycles(_graph())
    assert not cycles, "modules that import each other (directly or through others): " + "; ".join(
        " <-> ".join(c) for c in cycles)
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def _private_uses(importer: str, tree: ast.AST) -> Iterator[str]:
    """The other modules' private names ``importer`` uses: ``from m import _x``, an import of a
    private module ``m._x`` from outside its package, or ``m._x`` on an imported module ``m``."""
    package = importer if _is_package(importer) else importer.rpartition(".")[0]
    modules: dict[str, str] = {}  # local name -> module, for the attribute check
    for imp in _imports(importer, tree):
        if imp.target in SHARED or not imp.target.startswith("quadsmc"):
            continue
        if imp.name is not None and imp.name.startswith("_") and imp.target != importer:
            yield f"line {imp.line}: from {imp.target} import {imp.name}"
        head, _, last = imp.target.rpartition(".")
        if imp.name is None and last.startswith("_") and not package.startswith(head):
            yield f"line {imp.line}: the private module {imp.target}"
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = _resolve(node.module or "", node.level, importer)
            for alias in node.names:
                if f"{base}.{alias.name}" in MODULES:
                    modules[alias.asname or alias.name] = f"{base}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.asname and alias.name in MODULES:
                    modules[alias.asname] = alias.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in modules and node.attr.startswith("_")
                and not node.attr.startswith("__") and modules[node.value.id] not in SHARED
                and modules[node.value.id] != importer):
            yield f"line {node.lineno}: {modules[node.value.id]}.{node.attr}"


def test_no_module_uses_another_modules_private_names():
    found = {name: list(_private_uses(name, tree)) for name, tree in TREES.items()}
    found = {name: uses for name, uses in found.items() if uses}
    assert not found, f"private names used across modules: {found}"


def test_the_private_name_check_sees_each_form():
    tree = ast.parse("from quadsmc.control.tuning import _spin\nfrom quadsmc.gym import env\n"
                     "def f():\n    return env._F32_MAX\n")
    uses = list(_private_uses("quadsmc.paper.report", tree))
    assert uses == ["line 1: from quadsmc.control.tuning import _spin",
                    "line 4: quadsmc.gym.env._F32_MAX"], uses


def test_no_source_file_is_long_without_a_reason():
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        lines = path.read_text().count("\n")
        if lines > MAX_LINES:
            doc = ast.get_docstring(ast.parse(path.read_text())) or ""
            if "600 lines" not in doc:
                long.append(f"{path.relative_to(PACKAGE)}: {lines} lines")
    assert not long, f"over {MAX_LINES} lines, with no reason at the top: {long}"


def test_the_top_level_holds_only_the_shared_modules():
    top = {p.name for p in PACKAGE.glob("*.py")}
    assert top <= {"__init__.py", "__main__.py", "_optional.py", "files.py",
                   "tables.py"}, top


@pytest.mark.parametrize("old, new", sorted(quadsmc.MOVED.items()))
def test_an_old_module_path_is_the_module_it_moved_to(old, new):
    module = importlib.import_module(old)
    assert module is importlib.import_module(new)
    assert sys.modules[old] is module
    assert module.__name__ == new and module.__spec__.name == new
    assert getattr(sys.modules[old.rpartition(".")[0]], old.rpartition(".")[2]) is module


def test_old_names_import_in_every_form_and_nothing_heavy_comes_with_them():
    code = (
        "import sys\n"
        "import quadsmc.envs, quadsmc.memory, quadsmc.callbacks\n"
        "from quadsmc.vector import QuadSMCVectorEnv\n"
        "from quadsmc import controllers, tuning, flight\n"
        "from quadsmc.distributed import RayExecutor, train_grid, bench_ray\n"
        "import quadsmc.distributed.executor as ex\n"
        "assert RayExecutor is ex.RayExecutor and train_grid is ex.train_grid\n"
        "assert quadsmc.envs.QuadSMCEnv is quadsmc.QuadSMCEnv\n"
        "assert QuadSMCVectorEnv is quadsmc.QuadSMCVectorEnv\n"
        "assert controllers is sys.modules['quadsmc.control.controllers']\n"
        "assert tuning.tune is quadsmc.tuning.tune and flight.fly is quadsmc.fly\n"
        "import quadsmc.memory as m\n"
        "heavy = [h for h in ('torch', 'stable_baselines3', 'ray', 'matplotlib')\n"
        "         if h in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_names_the_shipped_files_record_resolve():
    import pickle

    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    # A pickle and a gym entry point of the flat layout name quadsmc.envs:QuadSMCEnv.
    assert load_env_creator("quadsmc.envs:QuadSMCEnv") is quadsmc.QuadSMCEnv
    assert load_env_creator("quadsmc.vector:QuadSMCVectorEnv") is quadsmc.QuadSMCVectorEnv
    assert gym.spec("QuadSMC-v0").entry_point == "quadsmc.gym.env:QuadSMCEnv"
    old = pickle.dumps(quadsmc.QuadSMCEnv(scenario="hover"), protocol=0).replace(
        b"quadsmc.gym.env", b"quadsmc.envs")
    assert b"quadsmc.envs" in old
    assert type(pickle.loads(old)) is quadsmc.QuadSMCEnv
    # hyperparams/ppo.yml and the shipped training.json name these.
    from quadsmc.rl.callbacks import LearningRateDecay
    from quadsmc.rl.memory import VecErrorIntegral

    assert importlib.import_module("quadsmc.memory").VecErrorIntegral is VecErrorIntegral
    assert importlib.import_module("quadsmc.callbacks").LearningRateDecay is LearningRateDecay


def test_python_dash_m_runs_a_moved_module_by_its_old_name():
    r = subprocess.run([sys.executable, "-m", "quadsmc.scaling"], capture_output=True, text=True)
    new = subprocess.run([sys.executable, "-m", "quadsmc.perf.scaling"], capture_output=True,
                         text=True)
    assert r.returncode == new.returncode != 0
    assert r.stderr == new.stderr and "usage: python -m quadsmc.perf.scaling" in r.stderr
