"""Optional dependencies: a missing one is an ImportError that names the extra installing it,
raised where the feature is asked for (simulated by hiding the module)."""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import quadsmc
from quadsmc._optional import EXTRAS, require
from quadsmc.paper.report import reproduce

PACKAGE = Path(quadsmc.__file__).parent


def hide(monkeypatch: pytest.MonkeyPatch, top: str) -> None:
    """Makes ``import top`` (and its submodules) fail as if it were not installed."""
    for name in [m for m in sys.modules if m == top or m.startswith(top + ".")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, top, None)  # import of `top` halted: an ImportError


def test_require_names_the_extra():
    with pytest.raises(ImportError, match=r'pip install "quadsmc\[video\]"') as e:
        require("no_such_module_here", extra="video", purpose="testing")
    assert "no_such_module_here is needed for testing" in str(e.value)
    assert isinstance(e.value.__cause__, ImportError)
    assert require("numpy.linalg", extra="render").__name__ == "numpy.linalg"


def test_rendering_without_matplotlib_names_the_render_extra(monkeypatch):
    hide(monkeypatch, "matplotlib")
    for make in (
        lambda: gym.make("QuadSMC-v0", render_mode="rgb_array"),
        lambda: gym.make("QuadSMC-v0", render_mode="human"),
        lambda: gym.make_vec("QuadSMC-v0", num_envs=2, render_mode="rgb_array"),
        # Before flying anything: the figures come last.
        lambda: reproduce("unused", scenarios=["hover"], progress=False),
    ):
        with pytest.raises(ImportError, match=r'pip install "quadsmc\[render\]"'):
            make()
    # Without rendering nothing needs it.
    env = gym.make("QuadSMC-v0")
    env.reset(seed=0)
    env.step(env.unwrapped.hover_action)


def test_video_without_moviepy_names_the_video_extra(monkeypatch):
    from quadsmc.gym.render import record_video

    hide(monkeypatch, "moviepy")
    env = gym.make("QuadSMC-v0", render_mode="rgb_array")
    with pytest.raises(ImportError, match=r'pip install "quadsmc\[video\]"'):
        record_video(env, "unused")


def test_sb3_adapter_without_sb3_names_the_sb3_extra(monkeypatch):
    hide(monkeypatch, "stable_baselines3")
    monkeypatch.delitem(sys.modules, "quadsmc.gym.sb3", raising=False)
    with pytest.raises(ImportError, match=r'pip install "quadsmc\[sb3\]"'):
        importlib.import_module("quadsmc.gym.sb3")


def test_every_optional_import_goes_through_require():
    """No module imports an optional dependency directly, except after ``require`` at the top
    of ``sb3.py`` (a base class needs the real import); each optional module has an extra in
    pyproject.toml."""
    pyproject = (PACKAGE.parent / "pyproject.toml").read_text()
    for top, extra in EXTRAS.items():
        assert f"\n{extra} = [" in pyproject, extra
    for path in sorted(PACKAGE.glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.partition(".")[0]
                if top in EXTRAS:
                    assert path.name == "sb3.py" and top == "stable_baselines3", (
                        f"{path.name}:{node.lineno} imports {name} without require()"
                    )


def test_ray_features_without_ray_name_the_ray_extra(monkeypatch):
    from quadsmc.control.tuning import tune
    from quadsmc.distributed.executor import RayExecutor
    from quadsmc.distributed.sweep import sweep

    hide(monkeypatch, "ray")
    for make in (
        lambda: tune(particles=2, iterations=1, progress=False, executor="ray"),
        lambda: RayExecutor(),
        lambda: sweep({"controllers": ["msmc"]}, "unused"),
    ):
        with pytest.raises(ImportError, match=r'pip install "quadsmc\[ray\]"'):
            make()
    # Importing the modules needs no Ray: only calling them does.
    assert "ray" not in {m.partition(".")[0] for m in sys.modules if sys.modules[m] is not None
                         and m.startswith("ray")}
